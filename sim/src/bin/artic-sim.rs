//! `artic-sim camera|arm`: the simulated camera and arm processes.

use std::path::PathBuf;

use anyhow::Result;
use artic_runtime::logging::{self, LogFormat};
use artic_runtime::settings::Settings;
use artic_runtime::shutdown;
use artic_sim::arm::Fault;
use artic_sim::camera::{self, CameraOptions, ClockJump};
use clap::{Parser, Subcommand};

#[derive(Parser, Debug)]
#[command(name = "artic-sim", version, about = "artic's simulated camera and arm processes")]
struct Cli {
    /// Settings file (object, cell, KB, [camera] and [arm] sections).
    #[arg(long, global = true, default_value_os_t = artic_runtime::settings::default_config())]
    config: PathBuf,
    #[arg(long, global = true, value_enum, default_value_t = LogFormat::Human)]
    log_format: LogFormat,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Publish the simulated object's tag poses until SIGINT/SIGTERM.
    Camera {
        /// Frames per second (default: [camera] rate_hz).
        #[arg(long)]
        rate_hz: Option<f64>,
        /// Noise seed (default: [camera] seed).
        #[arg(long)]
        seed: Option<u64>,
        /// Source id written into every frame.
        #[arg(long, default_value_t = 1)]
        source_id: u64,
        /// Stop after this many frames.
        #[arg(long)]
        frames: Option<u64>,
        /// No noise, no missing tags.
        #[arg(long)]
        ideal: bool,
        /// Capture-to-publish latency, ms (default: [camera] latency_ms).
        #[arg(long)]
        latency_ms: Option<f64>,
        /// Fault injection: after this many seconds, repeat the last frame (stale timestamps).
        #[arg(long)]
        freeze_after: Option<f64>,
        /// Fault injection: the camera clock jumps, AT_S:OFFSET_MS:FOR_S (e.g. 2:+5000:3).
        #[arg(long)]
        clock_jump: Option<ClockJump>,
        /// Fault injection: every Nth frame misses one tag (the link taking turns).
        #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
        drop_tag_every: Option<u64>,
        /// Scripted human interventions (default: [camera] scenario).
        #[arg(long)]
        scenario: Option<PathBuf>,
        /// Publish the exact poses on artic/v1/sim/tag_truth for a synthetic camera
        /// (artic-camera --source synthetic) instead of tag poses; a hidden tag keeps its pose, valid 0.
        #[arg(long)]
        truth: bool,
        /// Write the world's verdict (unsafe motions, stale commands, interventions…) here as JSON on stopping.
        #[arg(long)]
        verdict: Option<std::path::PathBuf>,
    },
    /// Execute arm commands on the simulated object until SIGINT/SIGTERM.
    Arm {
        /// Inject a fault: KIND@N with KIND slip, refuse, stall or ghost, N the command number.
        #[arg(long = "fault")]
        faults: Vec<Fault>,
        /// Write the arm's verdict (commands its own safety check refused) here as JSON on stopping.
        #[arg(long)]
        verdict: Option<std::path::PathBuf>,
    },
}

fn run(cli: Cli) -> Result<()> {
    logging::init(cli.log_format);
    tracing::info!(
        config = %cli.config.display(),
        from = artic_runtime::settings::config_origin(&cli.config),
        "settings"
    );
    shutdown::install();
    let mut loaded = Settings::load(&cli.config)?;
    match cli.command {
        Command::Camera {
            rate_hz,
            seed,
            source_id,
            frames,
            ideal,
            latency_ms,
            freeze_after,
            clock_jump,
            drop_tag_every,
            scenario,
            truth,
            verdict,
        } => {
            if scenario.is_some() {
                loaded.settings.camera.scenario = scenario;
            }
            camera::run(
                &loaded,
                &CameraOptions {
                    rate_hz,
                    seed,
                    source_id,
                    frames,
                    ideal,
                    latency_ms,
                    freeze_after_s: freeze_after,
                    clock_jump,
                    drop_tag_every,
                    truth,
                    verdict,
                },
            )
        }
        Command::Arm { faults, verdict } => artic_sim::arm::serve(&loaded, faults, verdict.as_deref()),
    }
}

fn main() -> std::process::ExitCode {
    match run(Cli::parse()) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        // A stop requested while starting interrupts iceoryx2 calls: that is a stop, not a failure.
        Err(e) if shutdown::requested() => {
            tracing::info!(interrupted = %format!("{e:#}"), "stopped during start-up");
            std::process::ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("artic-sim: {e:#}");
            std::process::ExitCode::from(2)
        }
    }
}
