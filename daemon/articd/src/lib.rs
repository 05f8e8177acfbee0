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
//! - [`wiring`]: the parts above and the machine joined, pure: frames, feedback, plan outcomes and the time in, arm commands, plan requests and the status out;
//! - [`shell`]: I/O only — the ports, the WaitSet, the worker pool, signals and the watchdog around [`wiring`];
//! - [`sdnotify`]: systemd readiness, watchdog and status notifications.

pub mod guard;
pub mod machine;
pub mod monitor;
pub mod perceiver;
pub mod planning;
pub mod sdnotify;
pub mod shell;
pub mod wiring;
