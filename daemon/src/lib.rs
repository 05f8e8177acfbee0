//! artic-daemon: the operator CLI `artic`, the supervisor `articd`
//! ([`supervisor`]), the solver worker `artic-solver serve` ([`worker`]) and the
//! lab (`bench`, `geobench`, `scaling`, `ipcbench`, `loopbench`, `soak`, `demo`).
//!
//! Each binary's `main` only parses the command line and calls into this
//! library; tests drive the same code through the built binaries.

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
