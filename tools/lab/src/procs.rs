//! Child processes of `artic demo`, `artic soak` and `artic ipcbench`: found
//! next to the running binary, stopped with SIGTERM, then SIGKILL after a grace
//! period, and sent SIGTERM by the kernel if their parent dies first.

use std::path::PathBuf;
use std::process::{Child, Command};
use std::time::{Duration, Instant};

use anyhow::{Context, Result};

/// A workspace binary next to the running one.
pub fn sibling(name: &str) -> Result<PathBuf> {
    artic_runtime::siblings::sibling(name).map_err(anyhow::Error::msg)
}

/// Makes sure the other artic binaries exist next to this one (builds them on a first run from the checkout).
pub fn ensure_siblings(names: &[&str]) -> Result<()> {
    artic_runtime::siblings::ensure(names).map_err(anyhow::Error::msg)
}

/// A child process of the lab (demo, soak, benchmarks), named for its log and stopped when dropped.
pub struct LabChild {
    pub name: String,
    child: Option<Child>,
}

impl LabChild {
    /// Starts `cmd`; the child gets SIGTERM if the thread that started it dies
    /// (`PR_SET_PDEATHSIG`), so a parent killed by a signal it cannot handle
    /// (SIGKILL) leaves no simulator or worker behind.
    pub fn spawn(name: &str, cmd: &mut Command) -> Result<Self> {
        use std::os::unix::process::CommandExt;
        // SAFETY: the closure runs between fork and exec and only makes two
        // async-signal-safe calls (prctl, getppid).
        let parent = std::process::id() as libc::pid_t;
        unsafe {
            cmd.pre_exec(move || {
                if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM) != 0 {
                    return Err(std::io::Error::last_os_error());
                }
                // The parent may have died before prctl took effect.
                if libc::getppid() != parent {
                    libc::_exit(1);
                }
                Ok(())
            });
        }
        let child = cmd.spawn().with_context(|| format!("starting {name}"))?;
        Ok(Self {
            name: name.to_owned(),
            child: Some(child),
        })
    }

    pub fn pid(&self) -> Option<u32> {
        self.child.as_ref().map(Child::id)
    }

    pub fn child(&mut self) -> Option<&mut Child> {
        self.child.as_mut()
    }

    /// SIGTERM, wait up to `grace`, then SIGKILL; the exit code (128 + signal when killed).
    pub fn stop(&mut self, grace: Duration) -> Option<i32> {
        use std::os::unix::process::ExitStatusExt;
        let mut c = self.child.take()?;
        // SAFETY: kill(2) on the pid of our own child, not yet reaped.
        unsafe { libc::kill(c.id() as i32, libc::SIGTERM) };
        let until = Instant::now() + grace;
        loop {
            if let Ok(Some(s)) = c.try_wait() {
                return Some(s.code().unwrap_or_else(|| 128 + s.signal().unwrap_or(0)));
            }
            if Instant::now() >= until {
                let _ = c.kill();
                return c
                    .wait()
                    .ok()
                    .map(|s| s.code().unwrap_or_else(|| 128 + s.signal().unwrap_or(0)));
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }
}

impl Drop for LabChild {
    fn drop(&mut self) {
        self.stop(Duration::from_secs(2));
    }
}
