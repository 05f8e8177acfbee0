//! `artic geobench`: planning time with geometry on, per size class, on
//! generated start/goal pairs.
//!
//! Generator: the object (n links of `--link-length` metres, 3 cm thick) starts
//! straight, pointing along −y from 10 cm inside the table's left edge (x at the
//! table's middle); the start is reached from there
//! and the goal from the start by random walks of executable moves (each step a
//! move the geometric planner itself would allow), so every pair is
//! collision-free, on the table and solvable. Seeded, so a run is repeatable.
//!
//! Cell: long objects do not fit the Baxter table, so by default the cell is
//! synthetic and scaled to the object of length L: a table of 2L × (L + 0.4 m),
//! two arms 0.3 m apart at its near edge reaching 2L, the Baxter cell's gripper
//! spacing and fold limit. It measures how the search scales, not one robot.
//! A benchmark, never a test: nothing here asserts on time.

use artic_solver::rng::Rng;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{bail, Result};
use artic_solver::geometry::{Cell, ObjectModel};
use artic_solver::model::{Mode, Move, Problem};
use artic_solver::motion::{self, GeoSpace, GeoState};
use artic_solver::search::{SearchError, SearchLimits, SearchSpace};
use clap::Args;

use artic_cli::args::{exit, ModeArg};

#[derive(Args, Debug)]
pub struct GeoBenchArgs {
    /// Link counts, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "3,5,7,10,14")]
    pub links: Vec<usize>,
    /// Granularities in degrees, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "90,45,30,10")]
    pub granularity: Vec<u16>,
    /// Start/goal pairs per size class.
    #[arg(long, default_value_t = 10)]
    pub pairs: usize,
    /// Random-walk length from straight to start, and from start to goal.
    #[arg(long, default_value_t = 12)]
    pub walk: usize,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Link length, metres (the paper's objects: 0.2 and 0.4).
    #[arg(long, default_value_t = 0.2)]
    pub link_length: f64,
    /// Robot cell; default: a synthetic cell scaled to the object (see below).
    #[arg(long)]
    pub cell: Option<std::path::PathBuf>,
    #[arg(long, value_enum, default_value_t = ModeArg::Forward)]
    pub mode: ModeArg,
    /// Search limit per pair (expansions); a pair hitting it counts as unsolved.
    #[arg(long, default_value_t = 200_000)]
    pub max_expansions: usize,
    /// Instead of generated objects: these presets (config/objects/NAME.toml) in the
    /// Baxter cell (or --cell), on random valid start/goal pairs, each planned by a
    /// separate `artic plan` process at its default budget: planning time as the
    /// process reports it (`--stats`: the planner alone), the process's wall time
    /// (with its start, reading the KB and the independent re-check), peak memory
    /// the process's maximum RSS.
    #[arg(long, value_delimiter = ',')]
    pub objects: Vec<String>,
    /// Modes for --objects, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "forward,backward,both")]
    pub modes: Vec<ModeArg>,
    /// With --objects: keep the generated KBs (`OBJECT-GRANULARITY-MODE-I.json`) in this folder.
    #[arg(long)]
    pub keep: Option<std::path::PathBuf>,
}

fn walk(space: &GeoSpace, from: &GeoState, steps: usize, rng: &mut Rng) -> GeoState {
    let mut s = from.clone();
    let mut succ: Vec<(Move, GeoState)> = Vec::new();
    for _ in 0..steps {
        succ.clear();
        space.successors(&s, &mut succ);
        if succ.is_empty() {
            break;
        }
        s = succ.swap_remove(rng.below(succ.len())).1;
    }
    s
}

pub fn run(args: &GeoBenchArgs) -> Result<u8> {
    if !args.objects.is_empty() {
        return presets(args);
    }
    let baxter = Cell::load(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/cells/baxter.toml"))?;
    let given = args.cell.as_deref().map(Cell::load).transpose()?;
    if !(args.link_length.is_finite() && args.link_length > 0.0) || args.pairs == 0 {
        bail!("--link-length must be positive and --pairs at least 1");
    }
    if let Some(g) = args.granularity.iter().find(|&&g| g == 0 || 270 % g != 0) {
        bail!("--granularity {g}: the generator starts at 270°, so the granularity must divide 270 (and 360)");
    }
    let mode: Mode = args.mode.into();
    let mut rng = Rng::new(args.seed.max(1).wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1);
    println!("| links | granularity | pairs | optimal | proven none | budget | median ms | p90 ms | max ms | mean length | mean angle-only optimum |");
    println!("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for &n in &args.links {
        for &g in &args.granularity {
            let c = measure(
                &Class {
                    links: n,
                    granularity: g,
                    pairs: args.pairs,
                    walk: args.walk,
                    link_length: args.link_length,
                    mode,
                    max_expansions: args.max_expansions,
                    pair_timeout: None,
                },
                given.as_ref(),
                &baxter,
                &mut rng,
            )?;
            let ms = |d: Duration| format!("{:.2}", d.as_secs_f64() * 1e3);
            println!(
                "| {n} | {g} | {} | {} | {} | {} | {} | {} | {} | {:.1} | {:.1} |",
                args.pairs,
                c.times.len(),
                c.none,
                c.budget,
                c.quantile(0.5).map_or("-".into(), ms),
                c.quantile(0.9).map_or("-".into(), ms),
                c.times.last().copied().map_or("-".into(), ms),
                c.lengths as f64 / c.times.len().max(1) as f64,
                f64::from(c.optima) / args.pairs as f64,
            );
        }
    }
    Ok(exit::OK)
}

static CANCEL: AtomicBool = AtomicBool::new(false);

/// One size class of generated pairs.
pub struct Class {
    pub links: usize,
    pub granularity: u16,
    pub pairs: usize,
    pub walk: usize,
    pub link_length: f64,
    pub mode: Mode,
    pub max_expansions: usize,
    /// Give up on a pair after this long (it counts as unsolved).
    pub pair_timeout: Option<Duration>,
}

/// What one size class measured: the planning time of each solved pair (sorted),
/// the plan lengths and angle-only optima summed.
pub struct Measured {
    pub times: Vec<Duration>,
    pub lengths: usize,
    pub optima: u32,
    /// Pairs proven to have no executable plan (the search exhausted every state).
    pub none: usize,
    /// Pairs stopped by the budget or the time limit (a plan may exist).
    pub budget: usize,
}

impl Measured {
    /// The `q`-quantile of the solved pairs' times (nearest rank).
    pub fn quantile(&self, q: f64) -> Option<Duration> {
        let n = self.times.len();
        (n > 0).then(|| self.times[((q * n as f64).ceil() as usize).clamp(1, n) - 1])
    }
}

/// Generates `class.pairs` start/goal pairs (see the module docs) and times the
/// geometric planner on each; `cell` or the synthetic cell scaled to the object.
pub fn measure(class: &Class, cell: Option<&Cell>, baxter: &Cell, rng: &mut Rng) -> Result<Measured> {
    let (n, g, mode) = (class.links, class.granularity, class.mode);
    let object = ObjectModel::uniform(format!("{n}-link"), n, class.link_length, 0.03);
    object.validate("generated object")?;
    let total = class.link_length * n as f64;
    let cell = cell.cloned().unwrap_or_else(|| Cell {
        table_min: [0.1, -total / 2.0 - 0.2],
        table_max: [0.1 + 2.0 * total, total / 2.0 + 0.2],
        left: artic_solver::geometry::Arm {
            base: [0.0, 0.15],
            reach: 2.0 * total + 0.2,
        },
        right: artic_solver::geometry::Arm {
            base: [0.0, -0.15],
            reach: 2.0 * total + 0.2,
        },
        object_base: [0.1 + total, total / 2.0 + 0.1],
        edge_clearance: 0.0,
        ..baxter.clone()
    });
    let mut m = Measured {
        times: Vec::new(),
        lengths: 0,
        optima: 0,
        none: 0,
        budget: 0,
    };
    for _ in 0..class.pairs {
        let down = 270 / g;
        let straight = Problem::from_degrees(g, &vec![down * g; n], &vec![None; n])?;
        let walker = GeoSpace::new(&straight, mode, &object, &cell);
        let origin = [(cell.table_min[0] + cell.table_max[0]) / 2.0, cell.table_max[1] - 0.1];
        let start = walk(&walker, &GeoState::new(vec![down; n], origin), class.walk, rng);
        let goal = walk(&walker, &start, class.walk, rng);
        let degrees = |a: &[u16]| a.iter().map(|x| x * g).collect::<Vec<u16>>();
        let problem = Problem::from_degrees(
            g,
            &degrees(&start.angles.steps),
            &degrees(&goal.angles.steps).into_iter().map(Some).collect::<Vec<_>>(),
        )?;
        let space = GeoSpace::new(&problem, mode, &object, &cell);
        // A watchdog thread cancels the search at the pair's deadline.
        CANCEL.store(false, Ordering::Relaxed);
        let (done, wait) = std::sync::mpsc::channel::<()>();
        let watchdog = class.pair_timeout.map(|limit| {
            std::thread::spawn(move || {
                if let Err(std::sync::mpsc::RecvTimeoutError::Timeout) = wait.recv_timeout(limit) {
                    CANCEL.store(true, Ordering::Relaxed);
                }
            })
        });
        let t = Instant::now();
        let result = motion::plan(
            &space,
            start.base(),
            SearchLimits {
                max_expansions: class.max_expansions,
                cancel: Some(&CANCEL),
                ..SearchLimits::default()
            },
        );
        let took = t.elapsed();
        drop(done);
        if let Some(w) = watchdog {
            let _ = w.join();
        }
        m.optima += artic_solver::exact::distance(problem.steps(), &problem.initial, &problem.goals, mode).unwrap_or(0);
        match result {
            Ok(steps) => {
                m.lengths += steps.len();
                m.times.push(took);
            }
            Err(SearchError::Exhausted { .. }) => m.none += 1,
            Err(SearchError::LimitReached { .. } | SearchError::Cancelled { .. }) => m.budget += 1,
            Err(SearchError::StartRejected) => bail!("a generated start was rejected (generator bug)"),
        }
    }
    m.times.sort();
    Ok(m)
}

/// One planned pair of [`presets`]: the outcome class, the planner's own time
/// (`artic plan --stats`), the process's wall time and peak RSS.
struct Run {
    outcome: Outcome,
    planning: Duration,
    wall: Duration,
    peak_kib: i64,
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Outcome {
    Optimal,
    NotProven,
    None,
    Budget,
}

/// `artic plan` on one KB in a child process, timed, with the child's peak RSS
/// (wait4) and the planning time it reports (`--stats`).
fn plan_in_child(exe: &std::path::Path, plan_args: &[String], out: &std::path::Path) -> Result<Run> {
    let stats = out.with_extension("stats.json");
    let _ = std::fs::remove_file(&stats);
    let t = Instant::now();
    let child = std::process::Command::new(exe)
        .args(plan_args)
        .arg("-o")
        .arg(out)
        .arg("--stats")
        .arg(&stats)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()?;
    let pid = child.id() as libc::pid_t;
    let mut status = 0;
    // SAFETY: an all-zero rusage is a valid value; wait4 fills it for our own child.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: pid is our child, not yet waited for; the pointers are to live locals.
    if unsafe { libc::wait4(pid, &mut status, 0, &mut usage) } != pid {
        bail!("wait4 failed: {}", std::io::Error::last_os_error());
    }
    let wall = t.elapsed();
    if !libc::WIFEXITED(status) {
        bail!("artic plan {plan_args:?} was killed (status {status})");
    }
    let outcome = match libc::WEXITSTATUS(status) {
        0 => {
            let plan: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out)?)?;
            if plan["optimal"] == serde_json::Value::Bool(true) {
                Outcome::Optimal
            } else {
                Outcome::NotProven
            }
        }
        3 => Outcome::None,
        4 => Outcome::Budget,
        code => bail!("artic plan {plan_args:?} exited {code}"),
    };
    let reported: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&stats)?)?;
    let Some(ms) = reported["planning_ms"].as_f64() else {
        bail!("artic plan {plan_args:?} reported no planning time: {reported}");
    };
    Ok(Run {
        outcome,
        planning: Duration::from_secs_f64(ms / 1e3),
        wall,
        peak_kib: usage.ru_maxrss,
    })
}

/// `--objects`: presets in a real cell on random valid start/goal pairs, one
/// `artic plan` process per pair (see [`GeoBenchArgs::objects`]).
fn presets(args: &GeoBenchArgs) -> Result<u8> {
    use artic_solver::geometry::check_configuration;
    use artic_solver::kb::KbFormat;
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let cell_path = args
        .cell
        .clone()
        .unwrap_or_else(|| root.join("config/cells/baxter.toml"));
    let cell = Cell::load(&cell_path)?;
    crate::procs::ensure_siblings(&["artic"])?;
    let exe = crate::procs::sibling("artic")?;
    let dir = args
        .keep
        .clone()
        .unwrap_or_else(|| std::env::temp_dir().join(format!("artic-geobench-{}", std::process::id())));
    std::fs::create_dir_all(&dir)?;
    let mut rng = Rng::new(args.seed.max(1).wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1);
    println!(
        "| object | granularity | mode | pairs | optimal | proven none | budget | median ms | p99 ms | max ms | process median ms | process max ms | peak MiB |"
    );
    println!("|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for name in &args.objects {
        let object_path = root.join(format!("config/objects/{name}.toml"));
        let object = ObjectModel::load(&object_path)?;
        let n = object.links();
        for &g in &args.granularity {
            if g == 0 || 360 % g != 0 {
                bail!("--granularity {g} does not divide 360");
            }
            for &mode in &args.modes {
                let mode: Mode = mode.into();
                let mut runs = Vec::with_capacity(args.pairs);
                for i in 0..args.pairs {
                    let mut draw = || loop {
                        let a: Vec<u16> = (0..n).map(|_| rng.below(usize::from(360 / g)) as u16 * g).collect();
                        if check_configuration(&object, &cell, cell.object_base, &a).is_empty() {
                            break a;
                        }
                    };
                    let (start, goal) = (draw(), draw());
                    let problem = Problem::from_degrees(g, &start, &goal.iter().map(|&a| Some(a)).collect::<Vec<_>>())?;
                    let kb = dir.join(format!("{name}-{g}-{mode}-{i}.json"));
                    std::fs::write(&kb, problem.to_kb().write(KbFormat::Json))?;
                    let plan_args: Vec<String> = [
                        "plan",
                        &kb.display().to_string(),
                        "--object",
                        &object_path.display().to_string(),
                        "--cell",
                        &cell_path.display().to_string(),
                        "--mode",
                        mode.name(),
                    ]
                    .map(String::from)
                    .to_vec();
                    runs.push(plan_in_child(&exe, &plan_args, &dir.join("plan.json"))?);
                }
                let sorted = |of: fn(&Run) -> Duration| {
                    let mut t: Vec<Duration> = runs.iter().map(of).collect();
                    t.sort();
                    t
                };
                let (times, walls) = (sorted(|r| r.planning), sorted(|r| r.wall));
                let q = |t: &[Duration], p: f64| t[((p * t.len() as f64).ceil() as usize).clamp(1, t.len()) - 1];
                let count = |o: Outcome| runs.iter().filter(|r| r.outcome == o).count();
                let ms = |d: Duration| format!("{:.1}", d.as_secs_f64() * 1e3);
                let not_proven = count(Outcome::NotProven);
                if not_proven > 0 {
                    bail!("{not_proven} plans not marked optimal (the geometric planner proves every plan it returns)");
                }
                println!(
                    "| {name} | {g} | {mode} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {:.1} |",
                    runs.len(),
                    count(Outcome::Optimal),
                    count(Outcome::None),
                    count(Outcome::Budget),
                    ms(q(&times, 0.5)),
                    ms(q(&times, 0.99)),
                    ms(*times.last().expect("pairs >= 1")),
                    ms(q(&walls, 0.5)),
                    ms(*walls.last().expect("pairs >= 1")),
                    runs.iter().map(|r| r.peak_kib).max().unwrap_or(0) as f64 / 1024.0,
                );
            }
        }
    }
    if args.keep.is_none() {
        std::fs::remove_dir_all(&dir)?;
    }
    Ok(exit::OK)
}
