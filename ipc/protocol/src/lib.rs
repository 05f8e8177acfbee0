//! artic-protocol: the messages between the artic processes, over iceoryx2.
//!
//! - [`protocol`]: payload types, service names, QoS — the single source of truth
//!   (docs/ipc.md documents the same layout for C, C++ and Python peers);
//! - [`check`]: validation of every received message (dropped and counted when invalid);
//! - [`convert`]: payloads ↔ the solver core's types (wire codes become enums here);
//! - [`supervisor`]: the codes of the supervisor's state and fault kind, by name.
//!
//! No I/O here: `artic-runtime` opens the services with these settings.

pub mod check;
pub mod convert;
pub mod protocol;
pub mod supervisor;

pub use protocol::PROTOCOL_VERSION;
