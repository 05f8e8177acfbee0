//! artic-runtime: what every artic process shares at run time.
//!
//! - [`bus`]: opening the protocol's services (`artic-protocol`) with its QoS, zero-copy send/receive;
//! - [`pool`]: plan requests to the solver workers, with retry on another worker;
//! - [`settings`]: `config/artic.toml`, shared by every process;
//! - [`logging`]: the processes' log output (human or JSON lines);
//! - [`shutdown`]: the signal ladder shared by the processes;
//! - [`latency`]: a constant-memory latency histogram (frame lag, reaction times);
//! - [`siblings`]: the other artic binaries, found next to the running one.
//!
//! No planning and no policy here: the processes (sim/, the solver workers, the
//! supervisor) decide what to send.

pub mod bus;
pub mod latency;
pub mod logging;
pub mod pool;
pub mod settings;
pub mod shutdown;
pub mod siblings;

pub use bus::{Bus, BusError};
