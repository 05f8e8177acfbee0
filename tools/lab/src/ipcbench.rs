//! `artic ipcbench`: latencies across real processes over iceoryx2.
//!
//! 1. Tag poses: starts `artic-sim camera` (no noise, zero simulated latency) at
//!    `--rate-hz` and measures, per frame, receive time − capture time: the
//!    publish → wake-up → receive latency between two processes.
//! 2. Plans: starts `artic-solver serve` and measures request → reply round trips
//!    for the 5-link scenario of the settings (angle-only and with geometry), plus
//!    the worker's own solve time, so the IPC share is visible.
//!
//! A benchmark, not a test: it asserts nothing about times.

use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::Result;
use artic_protocol::convert;
use artic_protocol::protocol::{monotonic_ns, qos, service, status, TagPoseFrame};
use artic_runtime::bus::{remove_domain_files, Bus, PREFIX_ENV};
use artic_runtime::pool::{Pool, PoolOutcome};
use artic_runtime::settings::Settings;
use artic_solver::model::Mode;

use crate::procs::{sibling, LabChild};
use artic_cli::args::exit;

#[derive(clap::Args, Debug)]
pub struct IpcBenchArgs {
    #[arg(long, default_value_os_t = artic_runtime::settings::default_config())]
    pub config: PathBuf,
    /// Frames to measure.
    #[arg(long, default_value_t = 3000)]
    pub frames: u64,
    /// Camera frame rate.
    #[arg(long, default_value_t = 1000.0)]
    pub rate_hz: f64,
    /// Plan requests to measure per kind (angle-only, geometry).
    #[arg(long, default_value_t = 500)]
    pub requests: u64,
}

fn spawn(name: &str, args: &[&str], prefix: &str) -> Result<LabChild> {
    LabChild::spawn(
        name,
        Command::new(sibling(name)?)
            .args(args)
            .env(PREFIX_ENV, prefix)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null()),
    )
}

fn percentiles(mut xs: Vec<f64>) -> String {
    if xs.is_empty() {
        return "no samples".into();
    }
    xs.sort_by(f64::total_cmp);
    let q = |p: f64| xs[((xs.len() - 1) as f64 * p).round() as usize];
    format!(
        "n {:>5}  p50 {:>8.1} µs  p99 {:>8.1} µs  max {:>8.1} µs",
        xs.len(),
        q(0.5),
        q(0.99),
        q(1.0)
    )
}

pub fn run(args: &IpcBenchArgs) -> Result<u8> {
    let loaded = Settings::load(&args.config)?;
    crate::procs::ensure_siblings(&["artic-solver", "artic-sim"])?;
    let prefix = format!("artic_bench{}_", std::process::id());
    let config = args.config.to_string_lossy().into_owned();
    let bus = Bus::with_prefix("artic-ipcbench", Some(&prefix))?;

    // 1. Tag poses.
    let rx = bus.receiver::<TagPoseFrame>(service::TAG_POSES, qos::TAG_POSES)?;
    let rate = args.rate_hz.to_string();
    let frames = (args.frames + 50).to_string();
    let cam = spawn(
        "artic-sim",
        &[
            "--config",
            &config,
            "camera",
            "--ideal",
            "--latency-ms",
            "0",
            "--rate-hz",
            &rate,
            "--frames",
            &frames,
        ],
        &prefix,
    )?;
    let mut lat = Vec::new();
    let mut skipped = 0;
    let until = Instant::now() + Duration::from_secs_f64(30.0 + args.frames as f64 / args.rate_hz * 2.0);
    while (lat.len() as u64) < args.frames && Instant::now() < until {
        rx.wait(Duration::from_millis(100))?;
        while let Some(f) = rx.receive()? {
            let now = monotonic_ns();
            // The first frames include the subscriber's connection set-up.
            if skipped < 20 {
                skipped += 1;
                continue;
            }
            lat.push(now.saturating_sub(f.capture_time_ns) as f64 / 1e3);
        }
    }
    println!(
        "tag poses at {} Hz, publish → receive (other process): {}",
        args.rate_hz,
        percentiles(lat)
    );

    // 2. Plan round trips.
    let worker = spawn("artic-solver", &["serve", "--id", "0", "--config", &config], &prefix)?;
    let mut pool = Pool::new(&bus, 1)?;
    let ready = Instant::now() + Duration::from_secs(20);
    while pool.idle().is_empty() {
        anyhow::ensure!(Instant::now() < ready, "the worker did not start");
        std::thread::sleep(Duration::from_millis(10));
        pool.poll_status()?;
    }
    let problem = &loaded.problem;
    let base = loaded.cell.object_base;
    let mut id = 0;
    for (label, geometry) in [("angle-only", 0u8), ("geometry", 1)] {
        let (mut rtt, mut solve) = (Vec::new(), Vec::new());
        for _ in 0..args.requests {
            id += 1;
            let t = Instant::now();
            let out = pool.request(
                id,
                |r| {
                    convert::fill_request(r, problem, Mode::Both);
                    r.geometry = geometry;
                    r.base = base;
                },
                problem.links(),
                Duration::from_secs(5),
                Instant::now() + Duration::from_secs(5),
            )?;
            let took = t.elapsed();
            match out {
                PoolOutcome::Reply { reply, .. } if reply.status == status::PLAN => {
                    rtt.push(took.as_secs_f64() * 1e6);
                    solve.push(reply.solve_time_ns as f64 / 1e3);
                }
                other => anyhow::bail!("request {id}: {other:?}"),
            }
        }
        println!(
            "plan request → reply, 5-link Figure 4, both modes, {label}: {}",
            percentiles(rtt)
        );
        println!(
            "  of which the worker's solve time:                       {}",
            percentiles(solve)
        );
    }
    drop(rx);
    drop(pool);
    drop(worker);
    drop(cam);
    // The persistent management segment of this benchmark's own domain.
    remove_domain_files(&prefix);
    Ok(exit::OK)
}
