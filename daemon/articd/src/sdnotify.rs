//! systemd's notify protocol (`sd_notify(3)`): datagrams to `$NOTIFY_SOCKET`.
//!
//! `READY=1` once the services are up, `WATCHDOG=1` from the state-machine loop
//! (every half `$WATCHDOG_USEC`), `STATUS=…` on state changes, `STOPPING=1` at
//! shutdown. Without `$NOTIFY_SOCKET` (not under systemd) every call is a no-op.

use std::os::unix::net::UnixDatagram;
use std::time::Duration;

pub struct Notifier {
    socket: Option<(UnixDatagram, std::os::unix::net::SocketAddr)>,
}

impl Notifier {
    /// From the environment; an unusable `$NOTIFY_SOCKET` is reported, not ignored.
    pub fn from_env() -> std::io::Result<Self> {
        let Some(path) = std::env::var_os("NOTIFY_SOCKET") else {
            return Ok(Self { socket: None });
        };
        let path = path.to_string_lossy().into_owned();
        let addr = if let Some(name) = path.strip_prefix('@') {
            use std::os::linux::net::SocketAddrExt;
            std::os::unix::net::SocketAddr::from_abstract_name(name.as_bytes())?
        } else {
            std::os::unix::net::SocketAddr::from_pathname(&path)?
        };
        Ok(Self {
            socket: Some((UnixDatagram::unbound()?, addr)),
        })
    }

    /// Sends one notification (lines `KEY=value`).
    pub fn notify(&self, state: &str) -> std::io::Result<()> {
        match &self.socket {
            Some((s, addr)) => s.send_to_addr(state.as_bytes(), addr).map(|_| ()),
            None => Ok(()),
        }
    }

    /// The watchdog ping interval: half of `$WATCHDOG_USEC`, when set for this process.
    pub fn watchdog_interval() -> Option<Duration> {
        let usec: u64 = std::env::var("WATCHDOG_USEC").ok()?.parse().ok()?;
        if let Some(pid) = std::env::var("WATCHDOG_PID").ok().and_then(|p| p.parse::<u32>().ok()) {
            if pid != std::process::id() {
                return None;
            }
        }
        (usec > 0).then(|| Duration::from_micros(usec / 2))
    }
}
