//! artic-lab: the benchmarks, the soak and the demo — everything that measures
//! artic or shows it, on the real processes. Run as `artic <command>` (the
//! operator CLI hands these commands to `artic-lab`) or `artic-lab <command>`.
//!
//! - [`bench`]: the paper's benchmark sets, planned, validated and timed;
//! - [`geobench`], [`scaling`]: the geometric planner and planning time by size;
//! - [`ipcbench`], [`loopbench`]: latencies between the real processes;
//! - [`soak`]: randomized episodes end to end, reliability figures;
//! - [`demo`]: the main job, the paper's §5 scenario;
//! - [`procs`]: the child processes they start.
//!
//! The lab depends on everything (the simulators, the operator CLI's argument
//! types); nothing but its own binary depends on it.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

pub mod bench;
pub mod demo;
pub mod geobench;
pub mod ipcbench;
pub mod loopbench;
pub mod procs;
pub mod scaling;
pub mod soak;

#[derive(Parser, Debug)]
#[command(
    name = "artic-lab",
    bin_name = "artic",
    version,
    about = "The artic lab: benchmarks, soak and demo on the real processes"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Plan, validate and time every instance under DIR; a table per size class.
    Bench(bench::BenchArgs),
    /// Time the geometric planner on generated collision-free start/goal pairs.
    Geobench(geobench::GeoBenchArgs),
    /// The main job: the paper's §5 scenario on the real processes (camera, arm, workers, articd).
    Demo(demo::DemoArgs),
    /// Randomized episodes end to end on the real processes; reliability figures.
    Soak(soak::SoakArgs),
    /// Measure latencies between real processes over iceoryx2 (tag poses, plan round trips).
    Ipcbench(ipcbench::IpcBenchArgs),
    /// Supervisor loop latency on the real processes: tag-pose capture → plan ready, per camera rate.
    Loopbench(loopbench::LoopBenchArgs),
    /// Planning time from 3 to 64 links and 90° to 1°, angle-only and with geometry (tables and an SVG).
    Scaling(scaling::ScalingArgs),
}

/// Runs a lab command on parsed arguments; exit codes as `artic`'s (`artic_cli::exit`).
pub fn run(cli: Cli) -> ExitCode {
    let result = match cli.command {
        Command::Bench(args) => bench::run(&args),
        Command::Geobench(args) => geobench::run(&args),
        Command::Demo(args) => demo::run(&args),
        Command::Soak(args) => soak::run(&args),
        Command::Ipcbench(args) => ipcbench::run(&args),
        Command::Loopbench(args) => loopbench::run(&args),
        Command::Scaling(args) => scaling::run(&args),
    };
    match result {
        Ok(code) => ExitCode::from(code),
        Err(e) => {
            eprintln!("artic: {e:#}");
            ExitCode::from(artic_cli::exit::UNREADABLE)
        }
    }
}
