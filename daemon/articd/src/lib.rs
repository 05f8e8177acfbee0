//! `articd`: the reactive supervisor daemon — perceive → check → plan →
//! execute → replan (docs/supervisor.md, docs/architecture.md).
//!
//! Everything but [`shell`] and [`sdnotify`] is pure (no I/O, no clock, no
//! threads) and tested without processes. This crate depends on the solver,
//! the protocol and the runtime only: not on the simulators, not on the lab.
//!
//! - [`machine`]: the pure state machine (states, events, commands), docs/supervisor.md;
//! - [`perceiver`]: validated frames → `Perceived` / `NotDiscrete` events (debounce, missing tags, camera gaps);
//! - [`guard`]: may an arm command start, must the running one stop (verdicts go to the machine as events);
//! - [`planning`]: plan requests and what a reply means (re-validation, clingo → native fallback);
//! - [`monitor`]: while a command runs, the object may move only as it moves it (the guard's frame check);
//! - [`shell`]: I/O only — the core thread (ports, the parts above, the machine) and tokio for signals;
//! - [`sdnotify`]: systemd readiness, watchdog and status notifications.

pub mod guard;
pub mod machine;
pub mod monitor;
pub mod perceiver;
pub mod planning;
pub mod sdnotify;
pub mod shell;
