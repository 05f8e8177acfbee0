//! The other artic binaries, found next to the running one (`cargo build` and
//! the install both put them together): the lab starts articd, the workers and
//! the simulators; `artic demo` starts `artic-lab`.

use std::path::PathBuf;
use std::process::Command;

/// Every binary of the workspace, for messages and first-run builds.
pub const ALL: [&str; 5] = ["artic", "artic-lab", "articd", "artic-solver", "artic-sim"];

/// A workspace binary next to the running one.
pub fn sibling(name: &str) -> Result<PathBuf, String> {
    let exe = std::env::current_exe().map_err(|e| format!("cannot find the running binary: {e}"))?;
    let p = exe.with_file_name(name);
    if !p.exists() {
        return Err(format!(
            "{} not found next to {} (build the workspace: cargo build --release --workspace)",
            p.display(),
            exe.display()
        ));
    }
    Ok(p)
}

/// Makes sure the other artic binaries exist next to this one. When they are
/// missing and this binary runs from this checkout's `target/` (as after
/// `cargo run --bin artic`, which builds only `artic`), builds every binary of
/// the workspace with cargo in the same profile; elsewhere, says what to install.
pub fn ensure(names: &[&str]) -> Result<(), String> {
    build_if_needed(names, false)
}

/// [`ensure`], and under cargo (`cargo run --bin artic -- demo`, which builds
/// only `artic`) also brings the other binaries of this checkout up to date —
/// otherwise they are whatever an older build left (a no-op build when they
/// are fresh). Once per run: the processes started afterwards inherit
/// [`FRESH`] and skip it.
pub fn ensure_fresh(names: &[&str]) -> Result<(), String> {
    build_if_needed(names, true)
}

/// Set once the binaries were brought up to date in this run.
pub const FRESH: &str = "ARTIC_BINARIES_FRESH";

fn build_if_needed(names: &[&str], refresh: bool) -> Result<(), String> {
    let exe = std::env::current_exe().map_err(|e| format!("cannot find the running binary: {e}"))?;
    let missing: Vec<&str> = names
        .iter()
        .copied()
        .filter(|n| !exe.with_file_name(n).exists())
        .collect();
    let fresh = std::env::var_os("CARGO").is_some() && std::env::var_os(FRESH).is_none();
    if missing.is_empty() && !(refresh && fresh) {
        return Ok(());
    }
    let checkout = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let dir = exe.parent().map(std::path::Path::to_path_buf).unwrap_or_default();
    let in_checkout = checkout
        .join("target")
        .canonicalize()
        .ok()
        .is_some_and(|t| dir.starts_with(&t));
    if !in_checkout {
        if missing.is_empty() {
            return Ok(());
        }
        return Err(format!(
            "{} not found next to {} (install the artic binaries together: {})",
            missing.join(", "),
            exe.display(),
            ALL.join(", ")
        ));
    }
    let release = dir.file_name().is_some_and(|n| n == "release");
    if missing.is_empty() {
        eprintln!("artic: bringing the other artic binaries up to date…");
    } else {
        eprintln!("artic: building {} (first run)…", missing.join(", "));
    }
    let mut cmd = Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()));
    cmd.current_dir(&checkout).args(["build", "--workspace", "--bins"]);
    if release {
        cmd.arg("--release");
    }
    let status = cmd
        .status()
        .map_err(|e| format!("running cargo to build the other artic binaries: {e}"))?;
    if !status.success() {
        return Err(format!("building {} failed", ALL.join(", ")));
    }
    // The processes started from here need not build again.
    std::env::set_var(FRESH, "1");
    Ok(())
}
