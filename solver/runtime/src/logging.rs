//! Logs for operators: human-readable lines on stderr by default; one JSON object
//! per line with `--log-format json` (for `artic logs` and machines); native
//! journald records with `--log-format journald` (structured fields such as
//! `EPISODE`, `PLAN`, `STEP`, `FROM`, `TO`, `CAUSE` — `journalctl -o verbose`).
//! The level comes from `ARTIC_LOG` (a tracing filter such as `info` or
//! `artic_daemon=debug`), default `info`.

use clap::ValueEnum;

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ValueEnum)]
pub enum LogFormat {
    #[default]
    Human,
    Json,
    Journald,
}

/// Installs the global subscriber (once per process). Falls back to human lines
/// on stderr, and says so, when journald's socket is not there.
pub fn init(format: LogFormat) {
    use tracing_subscriber::prelude::*;
    use tracing_subscriber::EnvFilter;
    let filter = || EnvFilter::try_from_env("ARTIC_LOG").unwrap_or_else(|_| EnvFilter::new("info"));
    let human = || {
        // Colours only on a terminal: log files and pipes get plain `key=value` text.
        use std::io::IsTerminal;
        tracing_subscriber::fmt::layer()
            .with_target(false)
            .with_ansi(std::io::stderr().is_terminal())
            .with_writer(std::io::stderr)
    };
    let _ = match format {
        LogFormat::Human => tracing_subscriber::registry().with(filter()).with(human()).try_init(),
        LogFormat::Json => tracing_subscriber::registry()
            .with(filter())
            .with(
                tracing_subscriber::fmt::layer()
                    .json()
                    .flatten_event(true)
                    .with_current_span(true)
                    .with_writer(std::io::stderr),
            )
            .try_init(),
        LogFormat::Journald => match tracing_journald::layer() {
            Ok(j) => tracing_subscriber::registry()
                .with(filter())
                .with(j.with_syslog_identifier("artic".into()))
                .try_init(),
            Err(e) => {
                let r = tracing_subscriber::registry().with(filter()).with(human()).try_init();
                tracing::warn!("journald is not available ({e}): logging to stderr");
                r
            }
        },
    };
}
