//! `artic-solver serve --id N`: one solver worker process. See the `artic_worker` library.

use clap::Parser;

fn main() -> std::process::ExitCode {
    match artic_worker::main(artic_worker::Cli::parse()) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        // A stop requested while starting interrupts iceoryx2 calls: that is a stop, not a failure.
        Err(e) if artic_runtime::shutdown::requested() => {
            tracing::info!(interrupted = %format!("{e:#}"), "stopped during start-up");
            std::process::ExitCode::SUCCESS
        }
        Err(e) => {
            tracing::error!("{e:#}");
            eprintln!("artic-solver: {e:#}");
            std::process::ExitCode::from(2)
        }
    }
}
