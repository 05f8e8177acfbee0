//! `articd`: the reactive supervisor daemon.
//!
//! - [`machine`]: the pure state machine (states, events, commands);
//! - `shell` (to come): the tokio shell and the IPC thread that feed it.

pub mod machine;
