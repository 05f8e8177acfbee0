//! `artic poses`: watch the tag-pose stream as the supervisor sees it.
//!
//! For whoever writes a camera node: every frame is validated exactly as the
//! supervisor validates it (protocol checks, then perception against the
//! settings' object, granularity and tolerances) and printed with its verdict;
//! at the end, the counters of accepted and dropped frames by reason.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use artic_protocol::check::{self, DropCounters};
use artic_protocol::protocol::{monotonic_ns, qos, service, TagPoseFrame};
use artic_runtime::bus::Bus;
use artic_runtime::settings::Settings;
use artic_solver::perception::perceive;

use crate::exit;

#[derive(clap::Args, Debug)]
pub struct PosesArgs {
    /// Settings file (object, granularity, perception tolerances).
    #[arg(long, default_value_os_t = artic_runtime::settings::default_config())]
    pub config: PathBuf,
    /// Stop after this many frames (valid or not).
    #[arg(long)]
    pub frames: Option<u64>,
    /// Stop after this many seconds.
    #[arg(long, default_value_t = 10.0)]
    pub seconds: f64,
    /// One JSON object per frame, then one with the counters.
    #[arg(long)]
    pub json: bool,
}

/// Exit 0 when at least one frame arrived, 3 when none did.
pub fn run(args: &PosesArgs) -> Result<u8> {
    anyhow::ensure!(
        args.seconds.is_finite() && args.seconds > 0.0,
        "--seconds must be positive"
    );
    let loaded = Settings::load(&args.config)?;
    let per = &loaded.settings.perception;
    let limits = per.frame_limits(loaded.problem.links());
    let tol = per.tolerances();
    let g = loaded.problem.granularity;
    let bus = Bus::new(&format!("artic-poses-{}", std::process::id())).context("starting an iceoryx2 node")?;
    let rx = bus.receiver::<TagPoseFrame>(service::TAG_POSES, qos::TAG_POSES)?;
    let mut counters = DropCounters::default();
    let mut not_discrete = 0u64;
    let mut seen = 0u64;
    let until = Instant::now() + Duration::from_secs_f64(args.seconds);
    artic_runtime::shutdown::install();
    while Instant::now() < until && args.frames.is_none_or(|n| seen < n) && !artic_runtime::shutdown::requested() {
        rx.wait(Duration::from_millis(50))?;
        while let Some(f) = rx.receive()? {
            seen += 1;
            let (verdict, detail) = match counters.record(check::frame(&f, &limits, monotonic_ns())) {
                Err(e) => (format!("dropped ({})", e.kind().name()), e.to_string()),
                Ok(tags) => match perceive(&tags, &loaded.object, g, &tol) {
                    Ok(p) if p.on_grid(g) => ("ok".to_string(), format!("{:?}", p.angles)),
                    Ok(p) => ("ok, off the grid".to_string(), format!("{:?}", p.angles)),
                    Err(why) => {
                        not_discrete += 1;
                        ("not a valid configuration".to_string(), why.to_string())
                    }
                },
            };
            if args.json {
                println!(
                    "{}",
                    serde_json::json!({"sequence": f.sequence, "source": f.source_id, "verdict": verdict, "detail": detail})
                );
            } else {
                println!("frame {} from {}: {verdict}: {detail}", f.sequence, f.source_id);
            }
            if args.frames.is_some_and(|n| seen >= n) {
                break;
            }
        }
    }
    if args.json {
        let dropped: serde_json::Map<String, serde_json::Value> = check::RejectKind::ALL
            .iter()
            .map(|k| (k.name().to_string(), counters.dropped(*k).into()))
            .collect();
        println!(
            "{}",
            serde_json::json!({"frames": seen, "accepted": counters.accepted, "not_discrete": not_discrete, "dropped": dropped})
        );
    } else {
        println!("{seen} frames: {counters}; {not_discrete} accepted frames were not a discrete state");
    }
    Ok(if seen > 0 { exit::OK } else { exit::NO_PLAN })
}
