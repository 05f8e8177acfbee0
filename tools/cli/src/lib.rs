//! artic-cli: the operator's `artic` command — `check`, `plan`, `validate`,
//! `convert`, `status`, `logs`, `poses` ([`commands`]). The lab's commands
//! (`artic demo`, `artic bench …`) are run by `artic-lab` (crate `artic-lab`),
//! which this crate does not depend on.
//!
//! Each binary's `main` only parses the command line and calls into this
//! library; tests drive the same code through the built binary.

pub mod args;
pub mod backend;
pub mod commands;
pub mod poses;
pub mod status;

pub use args::exit;
