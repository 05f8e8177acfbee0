//! `articd`: the artic supervisor daemon — its command line. See the `articd` library.

use std::path::PathBuf;

use anyhow::Result;
use artic_runtime::logging::{self, LogFormat};
use artic_runtime::settings::Settings;
use clap::Parser;

#[derive(Parser, Debug)]
#[command(
    name = "articd",
    version,
    about = "The artic supervisor daemon: perceive → check → plan → execute → replan"
)]
struct Cli {
    /// Settings file.
    #[arg(long, default_value_os_t = artic_runtime::settings::default_config())]
    config: PathBuf,
    /// Check the settings (and the models and KB they name), print a summary, exit.
    #[arg(long)]
    check_config: bool,
    #[arg(long, value_enum, default_value_t = LogFormat::Human)]
    log_format: LogFormat,
}

/// Exit codes: 0 clean stop, 2 bad settings or a start-up failure.
fn run(cli: Cli) -> Result<()> {
    let loaded = Settings::load(&cli.config)?;
    if cli.check_config {
        let s = &loaded.settings;
        println!(
            "{}: ok — {} links, granularity {}°, mode {}, backend {:?}, geometry {}, {} workers",
            cli.config.display(),
            loaded.problem.links(),
            loaded.problem.granularity,
            s.planning.mode,
            s.planning.backend,
            s.planning.geometry,
            s.planning.workers
        );
        return Ok(());
    }
    logging::init(cli.log_format);
    tracing::info!(
        config = %cli.config.display(),
        from = artic_runtime::settings::config_origin(&cli.config),
        "settings loaded"
    );
    articd::shell::run(loaded)
}

fn main() -> std::process::ExitCode {
    match run(Cli::parse()) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            tracing::error!("{e:#}");
            eprintln!("articd: {e:#}");
            std::process::ExitCode::from(2)
        }
    }
}
