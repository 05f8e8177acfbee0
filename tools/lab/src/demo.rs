//! `artic demo`: the paper's §5 validation scenario on the real processes.
//!
//! Starts the camera simulator (with the scripted human intervention of
//! `config/scenarios/figure4-intervention.toml`), the arm simulator, two solver
//! workers and `articd`, each a separate process in a private iceoryx2 domain;
//! follows `articd`'s JSON log to show progress live; when the goals hold after
//! the intervention it stops everything, writes the storyboard of the perceived
//! configurations as SVG and prints a summary. Ctrl-C stops every child too.

use artic_sim::camera::Verdict;
use artic_sim::read_verdict;
use std::io::BufRead;
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use artic_protocol::protocol::{qos, service, SupervisorStatus};
use artic_protocol::supervisor::state_name;
use artic_runtime::bus::{domain_files, remove_domain_files, Bus, DOMAIN_SEGMENT_SUFFIX, PREFIX_ENV};
use artic_runtime::settings::Settings;
use artic_runtime::shutdown;
use artic_solver::model::{Deg, Mode};
use artic_solver::plan::Plan;

use crate::procs::{sibling, LabChild};
use artic_cli::args::exit;

#[derive(clap::Args, Debug)]
pub struct DemoArgs {
    #[arg(long, default_value_os_t = artic_runtime::settings::default_config())]
    pub config: PathBuf,
    /// Scripted human interventions for the camera simulator.
    #[arg(long, default_value_os_t = artic_runtime::settings::default_path().with_file_name("scenarios/figure4-intervention.toml"))]
    pub scenario: PathBuf,
    /// Where to write the storyboard of what happened.
    #[arg(long, default_value = "demo-storyboard.svg")]
    pub svg: PathBuf,
    /// Give up (exit 1) after this many seconds.
    #[arg(long, default_value_t = 60.0)]
    pub timeout: f64,
    /// Extra arguments for the arm simulator, e.g. `--arm-arg=--fault --arm-arg=refuse@2`.
    #[arg(long = "arm-arg", allow_hyphen_values = true)]
    pub arm_args: Vec<String>,
    /// Keep the processes' logs in this directory (default: a temporary one, removed).
    #[arg(long)]
    pub logs: Option<PathBuf>,
}

/// What the demo learned from articd: transitions, perceived configurations and
/// timings from its log (narrative), counters from its last `SupervisorStatus`.
#[derive(Debug, Default)]
pub struct Summary {
    pub transitions: Vec<(f64, String, String, String)>,
    pub perceived: Vec<(Vec<Deg>, [f64; 2])>,
    /// Stable frame received → plan ready, per plan made for a newly perceived configuration.
    pub reactions_us: Vec<u64>,
    /// Frame capture (publish, with a zero-latency camera) → plan ready, for the same plans.
    pub publish_us: Vec<u64>,
    pub debounce_us: Vec<u64>,
    /// `SupervisorStatus::replans`.
    pub replans: u64,
    pub goal: bool,
    /// articd's last `SupervisorStatus` (None if none arrived).
    pub status: Option<SupervisorStatus>,
}

/// Follows articd's `SupervisorStatus` in the episode's iceoryx2 domain on a
/// thread of its own (the ports are not `Send`), keeping the latest valid one.
struct StatusWatch {
    latest: Arc<Mutex<Option<SupervisorStatus>>>,
    stop: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<Result<()>>>,
}

impl StatusWatch {
    fn start(prefix: &str) -> Self {
        let latest = Arc::new(Mutex::new(None));
        let stop = Arc::new(AtomicBool::new(false));
        let (l, s, prefix) = (latest.clone(), stop.clone(), prefix.to_string());
        let thread = std::thread::spawn(move || -> Result<()> {
            let bus = Bus::with_prefix(&format!("artic-lab-{}", std::process::id()), Some(&prefix))?;
            let rx = bus.receiver::<SupervisorStatus>(service::SUPERVISOR_STATUS, qos::SUPERVISOR_STATUS)?;
            while !s.load(Ordering::Relaxed) {
                rx.wait(Duration::from_millis(50))?;
                while let Some(st) = rx.receive()? {
                    if artic_protocol::check::supervisor_status(&st).is_ok() {
                        *l.lock().expect("status lock") = Some(*st);
                    }
                }
            }
            Ok(())
        });
        Self {
            latest,
            stop,
            thread: Some(thread),
        }
    }

    fn latest(&self) -> Option<SupervisorStatus> {
        *self.latest.lock().expect("status lock")
    }

    /// Stops the thread; its error, if it had one.
    fn finish(mut self) -> Result<Option<SupervisorStatus>> {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            t.join().map_err(|_| anyhow::anyhow!("the status thread panicked"))??;
        }
        Ok(self.latest())
    }
}

fn field<'a>(v: &'a serde_json::Value, k: &str) -> Option<&'a serde_json::Value> {
    v.get(k).or_else(|| v.get("fields").and_then(|f| f.get(k)))
}

pub fn run(args: &DemoArgs) -> Result<u8> {
    shutdown::install();
    let loaded = Settings::load(&args.config)?;
    crate::procs::ensure_siblings(&["articd", "artic-solver", "artic-sim"])?;
    let interventions = artic_sim::scenario::Scenario::load(&args.scenario, loaded.problem.links())
        .map_err(anyhow::Error::msg)?
        .intervention
        .len() as u64;
    let prefix = format!("artic_demo{}_", std::process::id());
    let logs = match &args.logs {
        Some(d) => d.clone(),
        None => std::env::temp_dir().join(format!("artic-demo-{}", std::process::id())),
    };
    println!("artic demo: the paper's §5 scenario (5 links, Figure 4 KB, granularity 90°) on real processes");
    println!(
        "  camera sim, arm sim, 2 solver workers and articd over iceoryx2 (domain {prefix}); logs in {}\n",
        logs.display()
    );
    let spec = Episode {
        config: &args.config,
        scenario: &args.scenario,
        arm_args: &args.arm_args,
        timeout: Duration::from_secs_f64(args.timeout),
        logs: &logs,
        prefix: &prefix,
        interventions,
        wait_at_goal: false,
        live: true,
        camera_node: None,
    };
    let r = episode(&spec, &loaded)?;
    let (s, outcome, wall, code) = (&r.summary, r.outcome, r.wall, r.articd_exit);
    // The storyboard: every configuration articd perceived, in order.
    if !s.perceived.is_empty() {
        let mut dedup: Vec<(Vec<Deg>, [f64; 2])> = Vec::new();
        for p in &s.perceived {
            if dedup.last().is_none_or(|d| d.0 != p.0) {
                dedup.push(p.clone());
            }
        }
        let plan = Plan {
            mode: Mode::Both,
            granularity: loaded.problem.granularity,
            length: dedup.len().saturating_sub(1),
            optimal: false,
            actions: Vec::new(),
            states: dedup.iter().map(|d| d.0.clone()).collect(),
            bases: Some(dedup.iter().map(|d| d.1).collect()),
            motions: None,
        };
        // Not one plan: the configurations articd perceived, its actions and the person's moves.
        let title = format!(
            "what articd perceived: {} configurations, {} changes (articd's confirmed actions and the person's moves)",
            dedup.len(),
            dedup.len().saturating_sub(1)
        );
        let svg = artic_solver::storyboard::render_titled(&plan, Some(&loaded.object), Some(&loaded.cell), &title);
        std::fs::write(&args.svg, svg).with_context(|| args.svg.display().to_string())?;
    }
    let ms = |us: &[u64]| {
        us.iter()
            .map(|u| format!("{:.2} ms", *u as f64 / 1e3))
            .collect::<Vec<_>>()
            .join(", ")
    };
    println!("\nsummary: {outcome}");
    match &s.status {
        Some(st) => {
            println!("  actions confirmed:   {}", st.actions_confirmed);
            println!(
                "  replans:             {} (interventions scripted: {interventions})",
                st.replans
            );
            let cause = artic_protocol::protocol::read_reason(&st.last_replan_cause, st.cause_len);
            if !cause.is_empty() {
                println!("  last replan cause:   {cause}");
            }
        }
        None => println!("  counters:            none (articd published no SupervisorStatus)"),
    }
    println!("  plan ready after a stable configuration: {}", ms(&s.reactions_us));
    println!("  debounce windows:    {}", ms(&s.debounce_us));
    println!("  wall time:           {:.2} s", wall.as_secs_f64());
    println!(
        "  storyboard:          {} ({} configurations)",
        args.svg.display(),
        s.perceived.len()
    );
    println!("  articd exit code:    {}", code.map_or("?".into(), |c| c.to_string()));
    let rss: Vec<String> = r
        .peak_rss_kb
        .iter()
        .map(|(n, kb)| format!("{n} {:.1} MiB", *kb as f64 / 1024.0))
        .collect();
    println!("  peak RSS:            {}", rss.join(", "));
    println!("  shared memory left:  {} segment(s)", r.leaked.len());
    println!("  safety:              {}", r.safety);
    if args.logs.is_none() && s.goal {
        let _ = std::fs::remove_dir_all(&logs);
    }
    Ok(match outcome {
        _ if !r.safety.clean() => exit::REJECTED,
        "goal" => exit::OK,
        "interrupted" => 130,
        _ => exit::REJECTED,
    })
}

/// One run of the whole system, as the demo and the soak do it.
pub struct Episode<'a> {
    pub config: &'a std::path::Path,
    pub scenario: &'a std::path::Path,
    pub arm_args: &'a [String],
    pub timeout: Duration,
    pub logs: &'a std::path::Path,
    pub prefix: &'a str,
    /// Interventions in the scenario: the run ends at the goal once that many replans happened,
    /// or after the goal held for 2 s (an intervention scheduled past the plan's end never comes).
    pub interventions: u64,
    /// A scripted move comes once articd is at the goal: the run ends only after
    /// the goal held for 2 s (reached again after it, or the move was not made).
    pub wait_at_goal: bool,
    /// Print each transition as it happens.
    pub live: bool,
    /// Perceive through the camera node on rendered images, run by this Python
    /// interpreter (`artic-camera run --source synthetic`, daemon/camera): the camera
    /// simulator publishes the world's exact poses for it to render (`--truth`).
    pub camera_node: Option<&'a std::path::Path>,
}

pub struct EpisodeResult {
    pub summary: Summary,
    pub outcome: &'static str,
    pub wall: Duration,
    pub articd_exit: Option<i32>,
    /// Peak resident memory of each process (VmHWM), kB.
    pub peak_rss_kb: Vec<(String, u64)>,
    /// Shared-memory files of the domain left after every process stopped
    /// (iceoryx2's persistent management segment excluded).
    pub leaked: Vec<String>,
    /// The last transition's target state and cause.
    pub last: Option<(String, String)>,
    pub safety: Safety,
    /// Scripted human interventions the camera simulator made (one that would have
    /// pushed a link through another, over-folded a joint or left the table is not made).
    pub interventions_made: u64,
    /// The world right after the last of them (the world's verdict).
    pub after_person: Option<artic_sim::camera::AfterPerson>,
}

/// The safety record of one run: what the supervisor caught (its
/// `SupervisorStatus` counters), what the arm refused by its own check (its
/// verdict) and what the simulated world saw happen (the independent count:
/// must be 0), from the world's verdict.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Safety {
    /// Plans that failed articd's re-validation (never executed).
    pub plans_rejected: u64,
    /// Commands articd held back because the object was not where the plan put it.
    pub commands_blocked: u64,
    /// Running commands articd stopped because a person's change made finishing them unsafe.
    pub commands_stopped: u64,
    /// Commands that reached the arm and were refused by its own reach check.
    pub unsafe_commands: u64,
    /// Arm motions that made the simulated object self-collide, leave the table,
    /// leave the arms' reach or fold too far.
    pub unsafe_motions: u64,
    /// Arm commands whose start was not the simulated world's configuration when
    /// they were sent (the world's check, issue 30), and those that raced a
    /// person's move made within its race window (the monitor's to answer).
    pub stale_commands: u64,
    pub raced_commands: u64,
}

impl Safety {
    fn of(status: Option<&SupervisorStatus>, arm: &artic_arm::process::ArmVerdict, world: &Verdict) -> Self {
        Self {
            plans_rejected: status.map_or(0, |s| s.plans_rejected),
            commands_blocked: status.map_or(0, |s| s.commands_blocked),
            commands_stopped: status.map_or(0, |s| s.commands_stopped),
            unsafe_commands: arm.unsafe_refused,
            unsafe_motions: world.unsafe_motions,
            stale_commands: world.stale_commands,
            raced_commands: world.raced_commands,
        }
    }

    pub fn add(&mut self, o: &Safety) {
        self.plans_rejected += o.plans_rejected;
        self.commands_blocked += o.commands_blocked;
        self.commands_stopped += o.commands_stopped;
        self.unsafe_commands += o.unsafe_commands;
        self.unsafe_motions += o.unsafe_motions;
        self.stale_commands += o.stale_commands;
        self.raced_commands += o.raced_commands;
    }

    /// Did anything unsafe reach the arm or the object?
    pub fn clean(&self) -> bool {
        self.unsafe_commands == 0 && self.unsafe_motions == 0 && self.stale_commands == 0
    }
}

impl std::fmt::Display for Safety {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        write!(
            f,
            "unsafe commands sent {} (refused by the arm's own check), unsafe motions in the world {}, \
             commands from a stale start {} ({} raced a person's move); \
             caught by articd: {} plans rejected, {} commands blocked, {} running commands stopped",
            self.unsafe_commands,
            self.unsafe_motions,
            self.stale_commands,
            self.raced_commands,
            self.plans_rejected,
            self.commands_blocked,
            self.commands_stopped
        )
    }
}

/// The camera node on the synthetic camera, with the settings' object's tag map
/// (`<model>.tags.toml` next to the object model) and cell; its log is `camera-node.log`.
fn camera_node(
    python: &std::path::Path,
    loaded: &artic_runtime::settings::Loaded,
    logs: &std::path::Path,
    prefix: &str,
) -> Result<LabChild> {
    let dir = loaded.path.parent().unwrap_or(std::path::Path::new("."));
    let model = dir.join(&loaded.settings.object.model);
    let tags = model.with_extension("tags.toml");
    anyhow::ensure!(
        tags.is_file(),
        "{}: no tag map for the camera node (daemon/camera, docs/camera.md)",
        tags.display()
    );
    let package = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../daemon/camera");
    let f = std::fs::File::create(logs.join("camera-node.log"))?;
    LabChild::spawn(
        "camera-node",
        Command::new(python)
            .args(["-m", "artic_camera", "run", "--source", "synthetic", "--tags"])
            .arg(&tags)
            .arg("--cell")
            .arg(dir.join(&loaded.settings.object.cell))
            .env("PYTHONPATH", package)
            .env(PREFIX_ENV, prefix)
            .stdin(Stdio::null())
            .stdout(f.try_clone()?)
            .stderr(f),
    )
}

fn peak_rss_kb(pid: u32) -> Option<u64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

pub fn episode(spec: &Episode, loaded: &artic_runtime::settings::Loaded) -> Result<EpisodeResult> {
    let (logs, prefix, args_timeout) = (spec.logs, spec.prefix, spec.timeout);
    std::fs::create_dir_all(logs).with_context(|| logs.display().to_string())?;
    let config = spec.config.to_string_lossy().into_owned();
    let cmd = |bin: &str, log: &str| -> Result<Command> {
        let mut c = Command::new(sibling(bin)?);
        let f = std::fs::File::create(logs.join(format!("{log}.log")))?;
        c.env(PREFIX_ENV, prefix)
            .stdin(Stdio::null())
            .stdout(f.try_clone()?)
            .stderr(f);
        Ok(c)
    };
    let started = Instant::now();
    let mut children = Vec::new();
    let scenario = spec.scenario.to_string_lossy().into_owned();
    let truth: &[&str] = if spec.camera_node.is_some() { &["--truth"] } else { &[] };
    let verdict_path = verdict_file(logs, "camera");
    let verdict_arg = verdict_path.to_string_lossy().into_owned();
    children.push(LabChild::spawn(
        "camera",
        cmd("artic-sim", "camera")?
            .args([
                "--config",
                &config,
                "camera",
                "--scenario",
                &scenario,
                "--verdict",
                &verdict_arg,
            ])
            .args(truth),
    )?);
    if let Some(python) = spec.camera_node {
        children.push(camera_node(python, loaded, logs, prefix)?);
    }
    let arm_verdict_path = verdict_file(logs, "arm");
    let arm_verdict_arg = arm_verdict_path.to_string_lossy().into_owned();
    children.push(LabChild::spawn(
        "arm",
        cmd("artic-sim", "arm")?
            .args(["--config", &config, "arm", "--verdict", &arm_verdict_arg])
            .args(spec.arm_args),
    )?);
    for w in 0..loaded.settings.planning.workers {
        let id = w.to_string();
        children.push(LabChild::spawn(
            &format!("worker{w}"),
            cmd("artic-solver", &format!("worker{w}"))?.args(["serve", "--id", &id, "--config", &config]),
        )?);
    }
    let mut articd_cmd = Command::new(sibling("articd")?);
    articd_cmd
        .args(["--config", &config, "--log-format", "json"])
        .env(PREFIX_ENV, prefix)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    let mut articd = LabChild::spawn("articd", &mut articd_cmd)?;
    let stderr = articd.child().and_then(|c| c.stderr.take()).context("articd's log")?;
    let (tx, rx) = std::sync::mpsc::channel::<String>();
    let log_copy = logs.join("articd.log");
    std::thread::spawn(move || {
        let mut copy = std::fs::File::create(log_copy).ok();
        for line in std::io::BufReader::new(stderr).lines().map_while(|l| l.ok()) {
            if let Some(f) = copy.as_mut() {
                use std::io::Write;
                let _ = writeln!(f, "{line}");
            }
            if tx.send(line).is_err() {
                break;
            }
        }
    });

    let watch = StatusWatch::start(prefix);
    let mut s = Summary::default();
    let deadline = started + args_timeout;
    let mut goal_since: Option<Instant> = None;
    let mut faulted_since: Option<Instant> = None;
    let outcome = loop {
        if shutdown::requested() {
            break "interrupted";
        }
        if Instant::now() > deadline {
            break "timeout";
        }
        // What articd is doing, from its published status (not from its log).
        if let Some(st) = watch.latest() {
            let state = state_name(st.state).unwrap_or("unknown");
            s.replans = st.replans;
            match state {
                "GoalReached" => {
                    let since = *goal_since.get_or_insert_with(Instant::now);
                    // Every scripted intervention answered, or the goal held for 2 s.
                    if (st.replans >= spec.interventions && !spec.wait_at_goal)
                        || since.elapsed() >= Duration::from_secs(2)
                    {
                        s.goal = true;
                        break "goal";
                    }
                }
                _ => goal_since = None,
            }
            match state {
                // Faulted for 3 s with nothing happening: it waits for a human who is not coming.
                "Faulted" => {
                    if faulted_since.get_or_insert_with(Instant::now).elapsed() >= Duration::from_secs(3) {
                        break "faulted";
                    }
                }
                _ => faulted_since = None,
            }
        }
        let line = match rx.recv_timeout(Duration::from_millis(20)) {
            Ok(l) => l,
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => continue,
            Err(_) => break "articd exited",
        };
        if let Ok(v) = serde_json::from_str::<serde_json::Value>(&line) {
            absorb(&mut s, &v, started.elapsed().as_secs_f64(), spec.live);
        }
    };
    // The status can show the goal before its log line is read: read up to it, so
    // the narrative ends where articd is.
    if outcome == "goal" {
        let until = Instant::now() + Duration::from_secs(1);
        while s.transitions.last().is_none_or(|t| t.2 != "GoalReached") {
            let Ok(line) = rx.recv_timeout(until.saturating_duration_since(Instant::now())) else {
                break;
            };
            if let Ok(v) = serde_json::from_str::<serde_json::Value>(&line) {
                absorb(&mut s, &v, started.elapsed().as_secs_f64(), spec.live);
            }
        }
    }
    let wall = started.elapsed();
    // The counters as articd published them last (every 100 ms and on each transition).
    s.status = watch.finish()?;
    if let Some(st) = &s.status {
        s.replans = st.replans;
    }
    let mut peak_rss = Vec::new();
    for c in std::iter::once(&articd).chain(children.iter()) {
        if let Some(kb) = c.pid().and_then(peak_rss_kb) {
            peak_rss.push((c.name.clone(), kb));
        }
    }
    // Stop articd first (it stops the arm), then the others.
    let code = articd.stop(Duration::from_secs(2));
    for c in children.iter_mut().rev() {
        c.stop(Duration::from_secs(2));
    }
    drop(children);
    let leaked: Vec<String> = domain_files(prefix)
        .into_iter()
        .filter(|n| !n.ends_with(DOMAIN_SEGMENT_SUFFIX))
        .collect();
    remove_domain_files(prefix);
    let last = s.transitions.last().map(|t| (t.2.clone(), t.3.clone()));
    // The world's verdict: written by the camera simulator when it stopped; none is an error.
    let verdict = read_verdict::<Verdict>(&verdict_path)
        .map_err(|e| anyhow::anyhow!("the simulated world gave no verdict: {e}"))?;
    let arm_verdict = read_verdict::<artic_arm::process::ArmVerdict>(&arm_verdict_path)
        .map_err(|e| anyhow::anyhow!("the arm process gave no verdict: {e}"))?;
    let safety = Safety::of(s.status.as_ref(), &arm_verdict, &verdict);
    let interventions_made = verdict.interventions_made;
    let after_person = verdict.after_person.clone();
    Ok(EpisodeResult {
        summary: s,
        outcome,
        wall,
        articd_exit: code,
        peak_rss_kb: peak_rss,
        leaked,
        last,
        safety,
        interventions_made,
        after_person,
    })
}

/// Where simulator process `process` writes its verdict in `logs`, any verdict
/// of an earlier run removed (so a missing one is this run's error).
fn verdict_file(logs: &std::path::Path, process: &str) -> std::path::PathBuf {
    let path = logs.join(format!("{process}.verdict.json"));
    let _ = std::fs::remove_file(&path);
    path
}

/// One line of articd's JSON log, for the narrative: transitions, perceived
/// configurations and reaction times.
fn absorb(s: &mut Summary, v: &serde_json::Value, t: f64, live: bool) {
    let msg = field(v, "message").and_then(|m| m.as_str()).unwrap_or("");
    match msg {
        "transition" => {
            let get = |k| field(v, k).and_then(|x| x.as_str()).unwrap_or("").to_string();
            let (from, to, cause) = (get("from"), get("to"), get("cause"));
            if live {
                println!("  [{t:6.2} s] {to:<18} {cause}");
            }
            s.transitions.push((t, from, to, cause));
        }
        "perceived" => {
            // `[90, 180, 217.5]`: every entry an angle, or the line is not used.
            let cfg: Vec<Deg> = field(v, "config")
                .and_then(|c| c.as_str())
                .and_then(|c| {
                    c.trim_matches(|ch| ch == '[' || ch == ']')
                        .split(',')
                        .map(|x| Deg::parse(x.trim()).ok())
                        .collect::<Option<Vec<Deg>>>()
                })
                .unwrap_or_default();
            let b = |k| field(v, k).and_then(|x| x.as_f64()).unwrap_or(0.0);
            s.perceived.push((cfg, [b("base_x"), b("base_y")]));
        }
        "plan ready after a newly perceived configuration" => {
            let r = field(v, "reaction_us").and_then(|x| x.as_u64()).unwrap_or(0);
            let d = field(v, "debounce_us").and_then(|x| x.as_u64()).unwrap_or(0);
            if live {
                println!("  [{t:6.2} s]                    plan ready {:.2} ms after the configuration was stable (debounce {:.0} ms)", r as f64 / 1e3, d as f64 / 1e3);
            }
            s.reactions_us.push(r);
            if let Some(p) = field(v, "publish_to_plan_us").and_then(|x| x.as_u64()) {
                s.publish_us.push(p);
            }
            s.debounce_us.push(d);
        }
        _ => {}
    }
}
