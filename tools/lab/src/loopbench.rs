//! `artic loopbench`: the supervisor's loop latency on the real processes, at
//! one or more camera rates.
//!
//! One run per rate: the settings' object starts at its goal; a scripted person
//! flicks the tip link by ±90° every `--every` seconds; each time articd must
//! perceive the change (validation, perception, debounce), check consistency and
//! the goals, request a plan, have it made and re-validated — and the arm undoes
//! the flick. Measured per replan, from articd's log: frame capture → plan ready
//! (the camera runs with zero capture latency, so capture = publish), and stable
//! frame received → plan ready; per frame, capture → received (articd's
//! `frame_lag`, a constant-memory histogram): a supervisor that falls behind the
//! camera shows a lag growing to the length of the run, and fewer frames
//! accepted than published.

use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::{bail, Context, Result};
use artic_runtime::settings::Settings;
use artic_solver::kb::KbFormat;
use artic_solver::model::Problem;

use crate::demo::{episode, Episode};
use crate::soak::quantile;
use artic_cli::args::exit;

#[derive(clap::Args, Debug)]
pub struct LoopBenchArgs {
    #[arg(long, default_value_os_t = artic_runtime::settings::default_config())]
    pub config: PathBuf,
    /// Camera rates, Hz, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "30,1000")]
    pub rate_hz: Vec<f64>,
    /// Human interventions (so replans) per rate.
    #[arg(long, default_value_t = 100)]
    pub interventions: usize,
    /// Seconds between interventions (the arm must undo one before the next).
    #[arg(long, default_value_t = 1.5)]
    pub every: f64,
    /// Keep the processes' logs here (default: a temporary directory, removed).
    #[arg(long)]
    pub logs: Option<PathBuf>,
    /// Perceive through the camera node (daemon/camera) on rendered images, run by
    /// this Python interpreter (one with `pip install './daemon/camera[synthetic]'`):
    /// capture → plan ready then includes rendering, detection and pose estimation.
    #[arg(long)]
    pub camera_node: Option<PathBuf>,
}

/// `p50 / p99 / max` of microsecond samples, in ms.
fn ms3(xs: &mut [u64]) -> String {
    if xs.is_empty() {
        return "- / - / -".into();
    }
    let max = xs.iter().max().copied().unwrap_or(0);
    format!(
        "{:.2} / {:.2} / {:.2}",
        quantile(xs, 0.5) / 1e3,
        quantile(xs, 0.99) / 1e3,
        max as f64 / 1e3
    )
}

/// The value of `key=` in the last log line containing `marker` (plain or JSON logs).
fn log_field(path: &Path, marker: &str, key: &str) -> Option<String> {
    let text = std::fs::read_to_string(path).ok()?;
    let line = text.lines().rev().find(|l| l.contains(marker))?;
    if let Ok(v) = serde_json::from_str::<serde_json::Value>(line) {
        return v
            .get(key)
            .and_then(|x| x.as_str().map(str::to_string).or_else(|| Some(x.to_string())));
    }
    let rest = &line[line.find(&format!("{key}="))? + key.len() + 1..];
    Some(rest.split_whitespace().next()?.to_string())
}

pub fn run(args: &LoopBenchArgs) -> Result<u8> {
    artic_runtime::shutdown::install();
    crate::procs::ensure_siblings(&["articd", "artic-solver", "artic-sim"])?;
    if args.interventions == 0 || !(args.every.is_finite() && args.every > 0.0) {
        bail!("--interventions must be at least 1 and --every a positive number of seconds");
    }
    let base = Settings::load(&args.config)?;
    let goal: Vec<u16> = base
        .problem
        .goal_degrees()
        .into_iter()
        .collect::<Option<_>>()
        .context("loopbench needs a KB with a goal for every link (it starts at the goal)")?;
    let n = goal.len();
    let root = args
        .logs
        .clone()
        .unwrap_or_else(|| std::env::temp_dir().join(format!("artic-loopbench-{}", std::process::id())));
    println!(
        "artic loopbench: {} links at their goal, {} flicks of link {n} by ±90° every {} s, per camera rate",
        n, args.interventions, args.every
    );
    println!("\n| camera rate | replans | capture → plan ready ms p50 / p99 / max | stable frame received → plan ready ms p50 / p99 / max | debounce ms p50 | frame capture → received µs p50 / p99 / max | frames published | frames accepted by articd |");
    println!("|---:|---:|---:|---:|---:|---:|---:|---:|");
    let mut ok = true;
    for &rate in &args.rate_hz {
        let dir = root.join(format!("rate-{rate}"));
        std::fs::create_dir_all(&dir)?;
        let kb = dir.join("kb.lp");
        let problem = Problem::from_degrees(base.problem.granularity, &goal, &base.problem.goal_degrees())?;
        std::fs::write(&kb, problem.to_kb().write(KbFormat::Paper))?;
        let scenario = dir.join("scenario.toml");
        let mut text = String::new();
        for i in 0..args.interventions {
            let delta = if i % 2 == 0 { 90 } else { -90 };
            text += &format!(
                "[[intervention]]\nat_s = {:.3}\nlink = {n}\ndelta_deg = {delta}\n",
                1.0 + i as f64 * args.every
            );
        }
        std::fs::write(&scenario, text)?;
        let cfg = dir.join("artic.toml");
        let overrides = [
            ("object", "kb", toml::Value::String(kb.display().to_string())),
            ("camera", "rate_hz", toml::Value::Float(rate)),
            ("camera", "latency_ms", toml::Value::Float(0.0)),
        ];
        std::fs::write(&cfg, artic_runtime::settings::rewrite(&args.config, &overrides)?)?;
        let loaded = Settings::load(&cfg)?;
        let prefix = format!("artic_loop{}_{}_", std::process::id(), rate as u64);
        let spec = Episode {
            config: &cfg,
            scenario: &scenario,
            arm_args: &[],
            timeout: Duration::from_secs_f64(10.0 + args.every * args.interventions as f64 + 10.0),
            logs: &dir,
            prefix: &prefix,
            interventions: args.interventions as u64,
            wait_at_goal: false,
            live: false,
            camera_node: args.camera_node.as_deref(),
        };
        let r = episode(&spec, &loaded)?;
        let mut s = r.summary;
        let lag = log_field(&dir.join("articd.log"), "articd stopped", "frame_lag").unwrap_or_default();
        let accepted = log_field(&dir.join("articd.log"), "articd stopped", "frames").unwrap_or_default();
        let published = if args.camera_node.is_some() {
            // The node's closing line: "camera stopped: frames=N published=M …".
            log_field(&dir.join("camera-node.log"), "camera stopped", "published").unwrap_or_default()
        } else {
            log_field(&dir.join("camera.log"), "camera simulator stopped", "frames").unwrap_or_default()
        };
        let debounce = if s.debounce_us.is_empty() {
            "-".into()
        } else {
            format!("{:.1}", quantile(&mut s.debounce_us, 0.5) / 1e3)
        };
        println!(
            "| {rate} Hz | {} | {} | {} | {debounce} | {lag} | {published} | {accepted} |",
            s.publish_us.len(),
            ms3(&mut s.publish_us),
            ms3(&mut s.reactions_us),
        );
        if r.outcome != "goal" || s.publish_us.len() < args.interventions || !r.safety.clean() {
            ok = false;
            eprintln!(
                "  {rate} Hz: {} with {} of {} replans timed ({}); logs in {}",
                r.outcome,
                s.publish_us.len(),
                args.interventions,
                r.safety,
                dir.display()
            );
        }
        if r.outcome == "interrupted" {
            break;
        }
    }
    if args.logs.is_none() && ok {
        let _ = std::fs::remove_dir_all(&root);
    }
    Ok(if ok { exit::OK } else { exit::REJECTED })
}
