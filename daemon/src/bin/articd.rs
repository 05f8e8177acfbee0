//! `articd`: the artic supervisor daemon. See `artic_daemon::supervisor`.

use clap::Parser;

fn main() -> std::process::ExitCode {
    match artic_daemon::supervisor::shell::main(artic_daemon::supervisor::shell::Cli::parse()) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            tracing::error!("{e:#}");
            eprintln!("articd: {e:#}");
            std::process::ExitCode::from(2)
        }
    }
}
