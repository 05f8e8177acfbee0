//! `articd`: the artic supervisor daemon. See the `articd` library.

use clap::Parser;

fn main() -> std::process::ExitCode {
    match articd::shell::main(articd::shell::Cli::parse()) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            tracing::error!("{e:#}");
            eprintln!("articd: {e:#}");
            std::process::ExitCode::from(2)
        }
    }
}
