//! artic-ipc: the protocol between the artic processes, over iceoryx2.
//!
//! - [`protocol`]: payload types, service names, QoS — the single source of truth
//!   (docs/ipc.md documents the same layout for C, C++ and Python peers);
//! - [`check`]: validation of every received message (dropped and counted when invalid);
//! - [`convert`]: payloads ↔ the solver core's types;
//! - [`latency`]: a constant-memory latency histogram (frame lag, reaction times);
//! - [`bus`]: opening the services with the protocol's QoS, zero-copy send/receive;
//! - [`logging`]: the processes' log output (human or JSON lines);
//! - [`pool`]: plan requests to the worker pool, with retry on another worker;
//! - [`settings`]: `config/artic.toml`, shared by every process;
//! - [`shutdown`]: the signal ladder shared by the processes.
//!
//! No planning and no policy here: the processes (sim/, the solver workers, the
//! supervisor) decide what to send.

pub mod bus;
pub mod check;
pub mod convert;
pub mod latency;
pub mod logging;
pub mod pool;
pub mod protocol;
pub mod settings;
pub mod shutdown;

pub use bus::{Bus, BusError};
pub use protocol::PROTOCOL_VERSION;
