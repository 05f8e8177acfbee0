//! artic-daemon: the operator CLI `artic` (and, with the supervisor issue, `articd`).
//!
//! `main` only parses the command line and calls [`cli::run`]; tests drive the
//! same code through the built binary.

pub mod backend;
pub mod bench;
pub mod cli;
pub mod demo;
pub mod geobench;
pub mod ipcbench;
pub mod loopbench;
pub mod poses;
pub mod procs;
pub mod scaling;
pub mod soak;
pub mod status;
pub mod storyboard;
pub mod supervisor;
pub mod worker;
