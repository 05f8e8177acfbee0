//! End-to-end tests across the artic binaries live in `tests/tests/`.
//!
//! This library is their harness: it finds the built binaries, gives each test
//! its own iceoryx2 domain (resource prefix) so parallel tests never meet, and
//! owns the child processes — SIGTERM, a grace period, then SIGKILL when a test
//! ends, so no process outlives its test.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// A built workspace binary (`cargo test --workspace` builds them all).
pub fn bin(name: &str) -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    let dir = exe.parent().and_then(Path::parent).expect("target/<profile>/deps");
    let p = dir.join(name);
    assert!(
        p.exists(),
        "{} is not built: run `cargo test --workspace` (it builds every binary)",
        p.display()
    );
    p
}

/// The repository's `config/` directory.
pub fn config_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../config")
}

static DOMAINS: AtomicUsize = AtomicUsize::new(0);

/// One iceoryx2 domain (resource prefix) and a scratch directory for one test.
pub struct Domain {
    pub prefix: String,
    pub dir: PathBuf,
}

impl Domain {
    pub fn new(test: &str) -> Self {
        let n = DOMAINS.fetch_add(1, Ordering::SeqCst);
        let prefix = format!("artic_e{}_{n}_", std::process::id());
        let dir = std::env::temp_dir().join(format!("artic-e2e-{}-{n}-{test}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("scratch dir");
        Self { prefix, dir }
    }

    /// A command for `bin` in this domain; stdout and stderr go to `<dir>/<log>.log`.
    pub fn command(&self, bin_name: &str, log: &str) -> Command {
        self.program(&bin(bin_name), log)
    }

    /// A command for any program (an interpreter, a script) in this domain, logging as [`Self::command`].
    pub fn program(&self, program: &Path, log: &str) -> Command {
        let mut c = Command::new(program);
        let out = std::fs::File::create(self.dir.join(format!("{log}.log"))).expect("log file");
        let err = out.try_clone().expect("log file");
        c.env(artic_runtime::bus::PREFIX_ENV, &self.prefix)
            .stdin(Stdio::null())
            .stdout(out)
            .stderr(err);
        c
    }

    /// Starts `bin` with `args`; the process is stopped when the returned handle drops.
    pub fn spawn(&self, bin_name: &str, log: &str, args: &[&str]) -> Proc {
        let child = self.command(bin_name, log).args(args).spawn().expect("spawn");
        Proc {
            child: Some(child),
            name: log.to_owned(),
        }
    }

    /// What a process wrote so far.
    pub fn log(&self, log: &str) -> String {
        std::fs::read_to_string(self.dir.join(format!("{log}.log"))).unwrap_or_default()
    }

    /// Shared-memory files of this domain left in /dev/shm.
    pub fn shm_files(&self) -> Vec<String> {
        artic_runtime::bus::domain_files(&self.prefix)
    }
}

impl Drop for Domain {
    fn drop(&mut self) {
        // Processes the test killed left dead nodes, whose files iceoryx2 keeps in its
        // node directory until a node of the same domain removes them: make one.
        drop(artic_runtime::bus::Bus::with_prefix(
            "artic-test-cleanup",
            Some(&self.prefix),
        ));
        // iceoryx2 keeps one persistent management segment per domain; remove ours.
        artic_runtime::bus::remove_domain_files(&self.prefix);
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.dir);
        } else {
            eprintln!("logs kept in {}", self.dir.display());
        }
    }
}

/// A child process owned by a test.
pub struct Proc {
    child: Option<Child>,
    pub name: String,
}

impl Proc {
    /// Takes ownership of a child spawned by hand (from [`Domain::command`]).
    pub fn from_child(child: Child, name: &str) -> Self {
        Self {
            child: Some(child),
            name: name.to_owned(),
        }
    }

    pub fn pid(&self) -> u32 {
        self.child.as_ref().map_or(0, Child::id)
    }

    pub fn signal(&self, sig: i32) {
        if let Some(c) = &self.child {
            // SAFETY: kill(2) on the pid of a child we spawned and have not reaped.
            unsafe { libc::kill(c.id() as i32, sig) };
        }
    }

    /// Waits up to `timeout` for the process to exit; its status code (signal → 128 + n).
    pub fn wait_for(&mut self, timeout: Duration) -> Option<i32> {
        use std::os::unix::process::ExitStatusExt;
        let c = self.child.as_mut()?;
        let until = Instant::now() + timeout;
        while Instant::now() < until {
            if let Some(s) = c.try_wait().expect("try_wait") {
                self.child = None;
                return Some(s.code().unwrap_or_else(|| 128 + s.signal().unwrap_or(0)));
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        None
    }

    /// SIGTERM, then SIGKILL after `grace`; returns the exit code.
    pub fn stop(&mut self, grace: Duration) -> Option<i32> {
        self.signal(libc::SIGTERM);
        if let Some(code) = self.wait_for(grace) {
            return Some(code);
        }
        self.signal(libc::SIGKILL);
        self.wait_for(Duration::from_secs(5))
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        if self.child.is_some() {
            self.stop(Duration::from_secs(2));
        }
    }
}

/// Polls `f` every 5 ms until it returns `Some` or `timeout` passes.
pub fn eventually<T>(timeout: Duration, mut f: impl FnMut() -> Option<T>) -> Option<T> {
    let until = Instant::now() + timeout;
    loop {
        if let Some(v) = f() {
            return Some(v);
        }
        if Instant::now() >= until {
            return None;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// Running a command-line binary once and reading what it printed: shared by
/// the CLI's, the lab's and articd's own tests.
pub mod cli {
    use std::path::{Path, PathBuf};
    use std::process::{Command, Output};

    /// Runs `exe` with `args` to completion.
    pub fn run(exe: &str, args: &[&str]) -> Output {
        Command::new(exe).args(args).output().expect("the binary runs")
    }

    pub fn code(o: &Output) -> i32 {
        o.status.code().expect("exited normally")
    }

    pub fn stdout(o: &Output) -> String {
        String::from_utf8_lossy(&o.stdout).into_owned()
    }

    pub fn stderr(o: &Output) -> String {
        String::from_utf8_lossy(&o.stderr).into_owned()
    }

    /// The first line of a printed table that starts with `prefix`.
    pub fn table_row(o: &Output, prefix: &str) -> String {
        stdout(o)
            .lines()
            .find(|l| l.starts_with(prefix))
            .map(str::to_string)
            .unwrap_or_else(|| panic!("no row {prefix:?} in:\n{}", stdout(o)))
    }

    /// The repository's root directory.
    pub fn repo() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
    }

    /// A scratch directory, removed when dropped.
    pub struct TempDir(pub PathBuf);

    impl TempDir {
        pub fn new(name: &str) -> Self {
            let dir = std::env::temp_dir().join(format!("artic-cli-{name}-{}", std::process::id()));
            std::fs::create_dir_all(&dir).unwrap();
            Self(dir)
        }

        /// Writes `text` to `name` in the directory; its path.
        pub fn file(&self, name: &str, text: &str) -> String {
            let p = self.0.join(name);
            std::fs::write(&p, text).unwrap();
            p.display().to_string()
        }
    }

    impl Drop for TempDir {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

/// The tests' Python virtual environment, `target/py` (`.ci/run` installs into it).
pub fn py_venv() -> PathBuf {
    bin("artic")
        .parent()
        .and_then(|p| p.parent())
        .expect("target dir")
        .join("py")
}

/// A Python interpreter with the official `iceoryx2` package: `$ARTIC_PYTHON`, else
/// `target/py` (a venv), made and the package installed from PyPI when missing.
pub fn python_with_iceoryx2() -> PathBuf {
    if let Ok(p) = std::env::var("ARTIC_PYTHON") {
        return p.into();
    }
    let venv = py_venv();
    let py = venv.join("bin/python");
    let has = |py: &PathBuf| {
        Command::new(py)
            .args(["-c", "import iceoryx2"])
            .status()
            .is_ok_and(|s| s.success())
    };
    if !has(&py) {
        let ok = Command::new("python3")
            .arg("-m")
            .arg("venv")
            .arg(&venv)
            .status()
            .is_ok_and(|s| s.success())
            && Command::new(&py)
                .args(["-m", "pip", "install", "--quiet", "iceoryx2==0.10.0"])
                .status()
                .is_ok_and(|s| s.success());
        assert!(
            ok && has(&py),
            "could not install the iceoryx2 Python package into {}",
            venv.display()
        );
    }
    py
}

/// Every path below `dir` (files and directories, not under `target/` or hidden
/// directories) that `keep` accepts, sorted.
pub fn walk(dir: &Path, keep: impl Fn(&Path) -> bool) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut dirs = vec![dir.to_path_buf()];
    while let Some(d) = dirs.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            let name = p.file_name().unwrap().to_string_lossy().to_string();
            if p.is_dir() && !name.starts_with('.') && name != "target" {
                dirs.push(p.clone());
            }
            if keep(&p) {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}
