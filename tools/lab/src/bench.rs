//! `artic bench DIR`: plan every instance under DIR, validate every plan, and
//! print a table per size class (links × orientations).
//!
//! Timing method: planning alone is timed per instance as the best of
//! `--repeat` runs (parsing and checking excluded); the "whole set" line times
//! one pass of parse → check → plan → validate over every instance and mode.
//! This is a benchmark, never a test: nothing here asserts on time.

use std::collections::BTreeMap;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{bail, Context, Result};
use artic_solver::kb::KnowledgeBase;
use artic_solver::model::{Mode, Move, Problem};
use artic_solver::plan::Plan;
use artic_solver::search::{self, Heuristic, SearchLimits, Unconstrained};
use artic_solver::{exact, validate};
use clap::{Args, ValueEnum as _};

use artic_cli::args::{exit, BackendArg, ModeArg, PlannerArg, StrategyArg};

#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Directory searched recursively for `.asp` / `.lp` instances.
    pub dir: PathBuf,
    /// Mode(s) to plan in; repeat the flag for several (default: all three).
    #[arg(long, value_enum)]
    pub mode: Vec<ModeArg>,
    #[arg(long, value_enum, default_value_t = PlannerArg::Exact)]
    pub planner: PlannerArg,
    /// Planning runs per instance; the fastest is reported.
    #[arg(long, default_value_t = 5)]
    pub repeat: u32,
    /// Backends to run side by side, comma-separated: `native`, `clingo`.
    #[arg(long, value_enum, value_delimiter = ',', default_value = "native")]
    pub backend: Vec<BackendArg>,
    /// Clingo: per-instance time limit in seconds (the child process is killed 5 s after it).
    #[arg(long, default_value_t = 60.0)]
    pub timeout: f64,
    /// Clingo: strategy.
    #[arg(long, value_enum, default_value_t = StrategyArg::Incremental)]
    pub strategy: StrategyArg,
    /// Only the first N instances (by file name) of each directory.
    #[arg(long)]
    pub per_class: Option<usize>,
}

struct Sample {
    /// Index into the instance files.
    instance: usize,
    class: (usize, u16),
    mode: Mode,
    time: Duration,
    length: Option<usize>,
    /// Arm motions of the plan after merging (`Plan::arm_motions`).
    motions: Option<usize>,
}

fn instances(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).with_context(|| format!("{}: cannot list", d.display()))? {
            let path = entry?.path();
            if path.is_dir() {
                stack.push(path);
            } else if matches!(path.extension().and_then(|e| e.to_str()), Some("asp" | "lp")) {
                out.push(path);
            }
        }
    }
    out.sort();
    Ok(out)
}

fn plan_once(problem: &Problem, mode: Mode, planner: PlannerArg) -> Option<Vec<Move>> {
    match planner {
        PlannerArg::Exact => exact::plan(problem.steps(), &problem.initial, &problem.goals, mode).ok(),
        PlannerArg::Astar => search::plan(problem, mode, Heuristic::Exact, &Unconstrained, SearchLimits::default())
            .ok()
            .map(|f| f.moves),
    }
}

/// Validates a plan by the independent validator; `Err` names the instance.
fn check_plan(path: &Path, problem: &Problem, mode: Mode, moves: &[Move]) -> Result<()> {
    validate::validate_moves(problem, mode, moves)
        .map_err(|e| anyhow::anyhow!("{}: {mode} plan is invalid: {e}", path.display()))?;
    Ok(())
}

fn percentile(sorted: &[Duration], p: f64) -> Duration {
    let idx = ((p * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len()) - 1;
    sorted[idx]
}

fn micros(d: Duration) -> String {
    format!("{:.2}", d.as_secs_f64() * 1e6)
}

struct Progress {
    on: bool,
    total: usize,
}

impl Progress {
    fn tick(&self, done: usize, what: &str) {
        if self.on && (done == self.total || done.is_multiple_of((self.total / 100).max(1))) {
            let width = 30;
            let filled = done * width / self.total.max(1);
            eprint!(
                "\r{what} [{}{}] {done}/{}",
                "#".repeat(filled),
                ".".repeat(width - filled),
                self.total
            );
            if done == self.total {
                eprintln!();
            }
        }
    }
}

pub fn run(args: &BenchArgs) -> Result<u8> {
    if args.backend.contains(&BackendArg::Clingo) && !cfg!(feature = "clingo") {
        // Fail before measuring anything, as `artic plan --backend clingo` does (exit 2).
        anyhow::bail!(artic_solver::planner::NO_CLINGO);
    }
    let modes: Vec<Mode> = if args.mode.is_empty() {
        Mode::ALL.to_vec()
    } else {
        args.mode.iter().map(|&m| m.into()).collect()
    };
    if args.repeat == 0 {
        bail!("--repeat must be at least 1");
    }
    let mut files = instances(&args.dir)?;
    if let Some(n) = args.per_class {
        let mut taken: BTreeMap<PathBuf, usize> = BTreeMap::new();
        files.retain(|f| {
            let c = taken
                .entry(f.parent().map(Path::to_path_buf).unwrap_or_default())
                .or_default();
            *c += 1;
            *c <= n
        });
    }
    if !(args.timeout.is_finite() && args.timeout > 0.0) {
        bail!("--timeout must be a positive number of seconds");
    }
    if files.is_empty() {
        bail!("{}: no .asp or .lp instances found", args.dir.display());
    }
    let progress = Progress {
        on: std::io::stderr().is_terminal(),
        total: files.len(),
    };

    // Pass 1: the whole pipeline, timed as a whole; `repeat` passes, first and best kept.
    let mut texts = Vec::with_capacity(files.len());
    for f in &files {
        texts.push(std::fs::read_to_string(f).with_context(|| format!("{}: cannot read", f.display()))?);
    }
    let mut problems = Vec::with_capacity(files.len());
    let mut passes = Vec::new();
    for pass in 0..args.repeat {
        problems.clear();
        let started = Instant::now();
        for (i, (f, text)) in files.iter().zip(&texts).enumerate() {
            let kb = KnowledgeBase::from_asp(&f.display().to_string(), text)?;
            let problem =
                Problem::from_kb(&kb).map_err(|r| anyhow::anyhow!("{}: inconsistent KB:\n{r}", f.display()))?;
            for &mode in &modes {
                if let Some(moves) = plan_once(&problem, mode, args.planner) {
                    check_plan(f, &problem, mode, &moves)?;
                }
            }
            problems.push(problem);
            if pass == 0 {
                progress.tick(i + 1, "pipeline");
            }
        }
        passes.push(started.elapsed());
    }

    // Pass 2: planning alone, best of `repeat`.
    let mut samples = Vec::new();
    for (i, problem) in problems.iter().enumerate() {
        for &mode in &modes {
            let mut best = Duration::MAX;
            let mut moves = None;
            for _ in 0..args.repeat {
                let t = Instant::now();
                moves = plan_once(problem, mode, args.planner);
                best = best.min(t.elapsed());
            }
            samples.push(Sample {
                instance: i,
                class: (problem.links(), problem.steps()),
                mode,
                time: best,
                length: moves.as_ref().map(Vec::len),
                motions: moves.map(|m| Plan::from_moves(problem, mode, &m, true).arm_motions()),
            });
        }
        progress.tick(i + 1, "timing");
    }
    if args.backend.contains(&BackendArg::Native) {
        print_table(&samples, &modes);
        if modes.contains(&Mode::Forward) && modes.contains(&Mode::Both) {
            print_quality(&samples);
        }
        print_reported(&args.dir, &samples);
    }
    if args.backend.contains(&BackendArg::Clingo) {
        let runs = clingo_runs(args, &files, &problems, &modes, &samples)?;
        print_side_by_side(&samples, &runs, &modes, args);
    }
    let best = passes.iter().min().copied().unwrap_or_default();
    println!(
        "\nwhole set: {} instances × {} mode(s), {:?} planner: parse + check + plan + validate in {:.1} ms \
         (first pass; best of {}: {:.1} ms)",
        files.len(),
        modes.len(),
        args.planner,
        passes[0].as_secs_f64() * 1e3,
        passes.len(),
        best.as_secs_f64() * 1e3,
    );
    Ok(exit::OK)
}

/// One row per size class, one column group per mode: time median / p99 / max
/// (µs), plan length mean / max, and how many instances have no plan.
fn print_table(samples: &[Sample], modes: &[Mode]) {
    let mut header = String::from("| links | orientations | instances |");
    let mut rule = String::from("|---:|---:|---:|");
    for m in modes {
        header.push_str(&format!(
            " {m} µs median / p99 / max | {m} length mean / max | {m} no plan |"
        ));
        rule.push_str("---:|---:|---:|");
    }
    println!("{header}\n{rule}");
    let mut by_class: BTreeMap<(usize, u16), Vec<&Sample>> = BTreeMap::new();
    for s in samples {
        by_class.entry(s.class).or_default().push(s);
    }
    let row = |label: (String, String), group: &[&Sample]| {
        let mut line = format!("| {} | {} | {} |", label.0, label.1, group.len() / modes.len());
        for &mode in modes {
            let mut times: Vec<Duration> = group.iter().filter(|s| s.mode == mode).map(|s| s.time).collect();
            times.sort();
            let lengths: Vec<usize> = group
                .iter()
                .filter(|s| s.mode == mode)
                .filter_map(|s| s.length)
                .collect();
            let mean = if lengths.is_empty() {
                0.0
            } else {
                lengths.iter().sum::<usize>() as f64 / lengths.len() as f64
            };
            let max_len = lengths.iter().max().map_or("-".to_string(), |m| m.to_string());
            line.push_str(&format!(
                " {} / {} / {} | {} / {max_len} | {} |",
                micros(percentile(&times, 0.5)),
                micros(percentile(&times, 0.99)),
                micros(*times.last().expect("non-empty")),
                if lengths.is_empty() {
                    "-".to_string()
                } else {
                    format!("{mean:.1}")
                },
                times.len() - lengths.len(),
            ));
        }
        println!("{line}");
    };
    for ((links, k), group) in &by_class {
        row((links.to_string(), k.to_string()), group);
    }
    let all: Vec<&Sample> = samples.iter().collect();
    row(("all".into(), "all".into()), &all);
}

/// Plan quality: forward-only against mixed (`both`) plans of the same
/// instances, per number of orientations — actions, and arm motions after
/// merging consecutive turns of one link in one direction with the same hold.
fn print_quality(samples: &[Sample]) {
    let mut by_k: BTreeMap<u16, Vec<(usize, usize, usize, usize)>> = BTreeMap::new();
    let forward: BTreeMap<usize, &Sample> = samples
        .iter()
        .filter(|s| s.mode == Mode::Forward)
        .map(|s| (s.instance, s))
        .collect();
    for b in samples.iter().filter(|s| s.mode == Mode::Both) {
        let Some(f) = forward.get(&b.instance) else { continue };
        if let (Some(fl), Some(fm), Some(bl), Some(bm)) = (f.length, f.motions, b.length, b.motions) {
            by_k.entry(b.class.1).or_default().push((fl, fm, bl, bm));
        }
    }
    println!("\nPlan quality, forward vs both (instances with a plan in both modes):\n");
    println!("| orientations | instances | forward actions mean | both actions mean | both shorter by | instances shorter with both | forward arm motions mean | both arm motions mean | motions / actions (both) |");
    println!("|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    let row = |label: String, rows: &[(usize, usize, usize, usize)]| {
        let n = rows.len().max(1) as f64;
        let sum = |f: fn(&(usize, usize, usize, usize)) -> usize| rows.iter().map(f).sum::<usize>() as f64;
        let (fl, fm, bl, bm) = (sum(|r| r.0), sum(|r| r.1), sum(|r| r.2), sum(|r| r.3));
        println!(
            "| {label} | {} | {:.1} | {:.1} | {:.1} % | {} | {:.1} | {:.1} | {:.2} |",
            rows.len(),
            fl / n,
            bl / n,
            if fl > 0.0 { 100.0 * (1.0 - bl / fl) } else { 0.0 },
            rows.iter().filter(|r| r.2 < r.0).count(),
            fm / n,
            bm / n,
            if bl > 0.0 { bm / bl } else { 0.0 },
        );
    };
    for (k, rows) in &by_k {
        row(k.to_string(), rows);
    }
    let all: Vec<_> = by_k.values().flatten().copied().collect();
    row("all".into(), &all);
}

/// One row of the original study's LaTeX tables (`reported/N_K_{times,actions}.txt`):
/// the values after `Clingo &`, one per instance 1..10 (some rows have fewer).
fn reported_row(path: &Path) -> Option<Vec<f64>> {
    let text = std::fs::read_to_string(path).ok()?;
    let line = text.lines().find(|l| l.trim_start().starts_with("Clingo"))?;
    // `Clingo & 0.000 & 0.010 & ... & 0.100\\ \hline`: each value ends at a backslash, if any.
    line.split('&')
        .skip(1)
        .map(|v| v.split('\\').next().unwrap_or("").trim().parse::<f64>().ok())
        .collect()
}

/// The study's limit was 3600 s; a few rows report 3599.x s with a plan (the
/// incumbent at the limit, not a proven optimum): counted as time-outs.
const TIME_OUT_S: f64 = 3599.0;

/// Next to our forward times, per size class, the original study's reported
/// Clingo results (`DIR/../reported/`, when present): instances it solved (a
/// plan, under its 3600 s limit) and its CPU times on those.
fn print_reported(dir: &Path, samples: &[Sample]) {
    let Some(reported) = dir.parent().map(|p| p.join("reported")).filter(|p| p.is_dir()) else {
        return;
    };
    let mut classes: BTreeMap<(usize, u16), Vec<&Sample>> = BTreeMap::new();
    for s in samples.iter().filter(|s| s.mode == Mode::Forward) {
        classes.entry(s.class).or_default().push(s);
    }
    let mut lines = Vec::new();
    let (mut all_solved, mut all_rows, mut all_times) = (0usize, 0usize, Vec::<f64>::new());
    let mut ours: Vec<&Sample> = Vec::new();
    for ((n, k), group) in &classes {
        let (Some(times), Some(actions)) = (
            reported_row(&reported.join(format!("{n}_{k}_times.txt"))),
            reported_row(&reported.join(format!("{n}_{k}_actions.txt"))),
        ) else {
            continue;
        };
        let mut solved: Vec<f64> = times
            .iter()
            .zip(&actions)
            .filter(|(t, a)| **a >= 0.0 && **t < TIME_OUT_S)
            .map(|(t, _)| *t)
            .collect();
        solved.sort_by(f64::total_cmp);
        all_solved += solved.len();
        all_rows += times.len().min(actions.len());
        all_times.extend(&solved);
        ours.extend(group.iter().copied());
        let native_max = group.iter().map(|s| s.time).max().unwrap_or_default();
        let native_solved = group.iter().filter(|s| s.length.is_some()).count();
        let stat = |v: &[f64]| {
            if v.is_empty() {
                "- / - / -".to_string()
            } else {
                format!(
                    "{:.2} / {:.2} / {:.2}",
                    v.iter().sum::<f64>() / v.len() as f64,
                    v[(v.len() - 1) / 2],
                    v[v.len() - 1]
                )
            }
        };
        lines.push(format!(
            "| {n} | {k} | {} | {} | {} | {native_solved} of {} | {} |",
            times.len().min(actions.len()),
            solved.len(),
            stat(&solved),
            group.len(),
            micros(native_max),
        ));
    }
    if lines.is_empty() {
        return;
    }
    println!(
        "\nThe original study's reported Clingo results ({}) next to ours (forward):\n",
        reported.display()
    );
    println!("| links | orientations | reported instances | reported Clingo solved | reported Clingo s mean / median / max (solved) | native solved | native max µs |");
    println!("|---:|---:|---:|---:|---:|---:|---:|");
    for l in lines {
        println!("{l}");
    }
    all_times.sort_by(f64::total_cmp);
    println!(
        "| all | all | {all_rows} | {all_solved} | {:.2} / {:.2} / {:.2} | {} of {} | {} |",
        all_times.iter().sum::<f64>() / all_times.len().max(1) as f64,
        all_times
            .get(all_times.len().saturating_sub(1) / 2)
            .copied()
            .unwrap_or(0.0),
        all_times.last().copied().unwrap_or(0.0),
        ours.iter().filter(|s| s.length.is_some()).count(),
        ours.len(),
        micros(ours.iter().map(|s| s.time).max().unwrap_or_default()),
    );
    println!("(the paper, §5: ≈400 instances solved up to 14 links, 1.5 s average, 2.2 s maximum, on its own encoding and machine)");
}

/// One clingo run of one instance in one mode, in a child `artic plan` process.
struct ClingoRun {
    class: (usize, u16),
    mode: Mode,
    /// Wall time of the child when it returned a plan.
    solved: Option<Duration>,
    length: Option<usize>,
    /// Native optimum (None when the mode has no plan).
    native: Option<usize>,
}

/// Runs `artic plan --backend clingo` per instance and mode as a child process,
/// killed 5 s after the time limit, so that an uninterruptible grounding cannot
/// stall the benchmark. The child validates its plan before printing it.
fn clingo_runs(
    args: &BenchArgs,
    files: &[PathBuf],
    problems: &[Problem],
    modes: &[Mode],
    samples: &[Sample],
) -> Result<Vec<ClingoRun>> {
    crate::procs::ensure_siblings(&["artic"])?;
    let exe = crate::procs::sibling("artic")?;
    let strategy = args
        .strategy
        .to_possible_value()
        .map(|v| v.get_name().to_string())
        .unwrap_or_default();
    let progress = Progress {
        on: std::io::stderr().is_terminal(),
        total: files.len(),
    };
    let mut runs = Vec::new();
    let mut native = samples.iter();
    for (i, (f, problem)) in files.iter().zip(problems).enumerate() {
        for &mode in modes {
            let native_len = native.next().and_then(|s| s.length);
            let started = Instant::now();
            let mut child = std::process::Command::new(&exe)
                .args([
                    "plan",
                    &f.display().to_string(),
                    "--backend",
                    "clingo",
                    "--mode",
                    mode.name(),
                ])
                .args([
                    "--strategy",
                    &strategy,
                    "--timeout",
                    &args.timeout.to_string(),
                    "--format",
                    "json",
                ])
                .stdout(std::process::Stdio::piped())
                .stderr(std::process::Stdio::piped())
                .spawn()
                .context("cannot start artic plan --backend clingo")?;
            let hard = Duration::from_secs_f64(args.timeout + 5.0);
            let status = loop {
                if let Some(st) = child.try_wait()? {
                    break Some(st);
                }
                if started.elapsed() > hard {
                    let _ = child.kill();
                    let _ = child.wait();
                    break None;
                }
                std::thread::sleep(Duration::from_millis(5));
            };
            let elapsed = started.elapsed();
            let mut out = String::new();
            if let Some(mut stdout) = child.stdout.take() {
                use std::io::Read as _;
                let _ = stdout.read_to_string(&mut out);
            }
            let length = match status {
                Some(st) if st.success() => {
                    let v: serde_json::Value = serde_json::from_str(&out)
                        .with_context(|| format!("{}: clingo plan is not JSON", f.display()))?;
                    v["length"].as_u64().map(|l| l as usize)
                }
                Some(st) if st.code() == Some(i32::from(exit::REJECTED)) => {
                    bail!("{}: clingo produced an invalid {mode} plan", f.display())
                }
                Some(st) if st.code() == Some(i32::from(exit::UNREADABLE)) => {
                    // A usage or environment error is not a time-out: stop with its reason.
                    let mut err = String::new();
                    if let Some(mut stderr) = child.stderr.take() {
                        use std::io::Read as _;
                        let _ = stderr.read_to_string(&mut err);
                    }
                    bail!("{}: artic plan --backend clingo failed: {}", f.display(), err.trim())
                }
                _ => None,
            };
            runs.push(ClingoRun {
                class: (problem.links(), problem.steps()),
                mode,
                solved: length.map(|_| elapsed),
                length,
                native: native_len,
            });
        }
        progress.tick(i + 1, "clingo");
    }
    Ok(runs)
}

fn seconds(d: Duration) -> String {
    format!("{:.3}", d.as_secs_f64())
}

/// Native and clingo per size class and mode: solved counts, times and ratio.
fn print_side_by_side(samples: &[Sample], runs: &[ClingoRun], modes: &[Mode], args: &BenchArgs) {
    println!(
        "\nnative vs clingo ({:?} strategy, {} s limit per instance; clingo times are wall times of a child process)\n",
        args.strategy, args.timeout
    );
    println!("| links | orientations | mode | instances | native solved | native median µs | clingo solved | clingo median s | clingo max s | median clingo / native | length differs |");
    println!("|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|");
    let mut classes: Vec<(usize, u16)> = runs.iter().map(|r| r.class).collect();
    classes.sort();
    classes.dedup();
    let mut total = (0, 0, 0, 0);
    for class in classes {
        for &mode in modes {
            let mut nat: Vec<Duration> = samples
                .iter()
                .filter(|s| s.class == class && s.mode == mode)
                .map(|s| s.time)
                .collect();
            nat.sort();
            let nat_solved = samples
                .iter()
                .filter(|s| s.class == class && s.mode == mode && s.length.is_some())
                .count();
            let rs: Vec<&ClingoRun> = runs.iter().filter(|r| r.class == class && r.mode == mode).collect();
            let mut cl: Vec<Duration> = rs.iter().filter_map(|r| r.solved).collect();
            cl.sort();
            let differs = rs.iter().filter(|r| r.length.is_some() && r.length != r.native).count();
            total = (
                total.0 + rs.len(),
                total.1 + nat_solved,
                total.2 + cl.len(),
                total.3 + differs,
            );
            let (median, max, ratio) = if cl.is_empty() {
                ("-".to_string(), "-".to_string(), "-".to_string())
            } else {
                let m = percentile(&cl, 0.5);
                let ratio = m.as_secs_f64() / percentile(&nat, 0.5).as_secs_f64().max(1e-9);
                (
                    seconds(m),
                    seconds(*cl.last().expect("non-empty")),
                    format!("{ratio:.0}×"),
                )
            };
            println!(
                "| {} | {} | {mode} | {} | {nat_solved} | {} | {} | {median} | {max} | {ratio} | {differs} |",
                class.0,
                class.1,
                rs.len(),
                micros(percentile(&nat, 0.5)),
                cl.len(),
            );
        }
    }
    println!(
        "| all | all | all | {} | {} | | {} | | | | {} |",
        total.0, total.1, total.2, total.3
    );
}
