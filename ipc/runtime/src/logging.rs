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

/// Rate-limits a warning per reason: the first occurrence of a reason is
/// reported at once, later ones at most once per `every_ns` with how many were
/// passed over since (a burst of bad frames is one line a second, not 30).
/// Pure: the time is an argument.
#[derive(Clone, Debug)]
pub struct Throttle {
    every_ns: u64,
    /// Per reason: when it was last reported, and how many since.
    reasons: std::collections::HashMap<&'static str, (u64, u64)>,
}

impl Throttle {
    pub fn new(every_ns: u64) -> Self {
        Self {
            every_ns,
            reasons: std::collections::HashMap::new(),
        }
    }

    /// One occurrence of `reason` at `now_ns`: `Some(n)` when it is to be
    /// reported now, `n` counting it and those passed over since the last report.
    pub fn hit(&mut self, reason: &'static str, now_ns: u64) -> Option<u64> {
        match self.reasons.get_mut(reason) {
            None => {
                self.reasons.insert(reason, (now_ns, 0));
                Some(1)
            }
            Some((last, n)) => {
                *n += 1;
                if now_ns.saturating_sub(*last) < self.every_ns {
                    return None;
                }
                let count = *n;
                *last = now_ns;
                *n = 0;
                Some(count)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Throttle;

    #[test]
    fn a_burst_is_reported_once_per_interval_with_its_count() {
        let mut t = Throttle::new(1000);
        assert_eq!(t.hit("stale", 0), Some(1));
        assert_eq!(t.hit("stale", 10), None);
        assert_eq!(t.hit("version", 20), Some(1), "reasons are limited apart");
        assert_eq!(t.hit("stale", 999), None);
        // Exactly one interval after the last report: reported, with the two passed over.
        assert_eq!(t.hit("stale", 1000), Some(3));
        assert_eq!(t.hit("stale", 1500), None);
        assert_eq!(t.hit("stale", 2000), Some(2));
    }
}
