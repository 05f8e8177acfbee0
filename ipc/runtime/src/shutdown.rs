//! Signal handling for the artic processes: the signal ladder.
//!
//! First SIGINT/SIGTERM: [`requested`] turns true and the process's loop stops
//! gracefully (iceoryx2 ports dropped, resources released). Second: the process
//! exits at once with status 128 + signal (resources left for dead-node cleanup).

use std::sync::atomic::{AtomicUsize, Ordering};

static SIGNALS: AtomicUsize = AtomicUsize::new(0);

extern "C" fn on_signal(sig: libc::c_int) {
    // Only async-signal-safe operations: an atomic add and _exit.
    if SIGNALS.fetch_add(1, Ordering::SeqCst) >= 1 {
        // SAFETY: _exit is async-signal-safe and ends the process without running destructors.
        unsafe { libc::_exit(128 + sig) };
    }
}

/// Installs the handler for SIGINT and SIGTERM (idempotent).
pub fn install() {
    for sig in [libc::SIGINT, libc::SIGTERM] {
        // SAFETY: a zeroed sigaction with a valid handler and empty mask is a valid argument;
        // the handler above only performs async-signal-safe operations.
        unsafe {
            let mut sa: libc::sigaction = std::mem::zeroed();
            sa.sa_sigaction = on_signal as extern "C" fn(libc::c_int) as usize;
            libc::sigemptyset(&mut sa.sa_mask);
            libc::sigaction(sig, &sa, std::ptr::null_mut());
        }
    }
}

/// Whether a stop was requested (a first signal arrived, or [`request`] was called).
pub fn requested() -> bool {
    SIGNALS.load(Ordering::SeqCst) > 0
}

/// Requests a stop from inside the process (as a first signal would).
pub fn request() {
    SIGNALS.fetch_max(1, Ordering::SeqCst);
}
