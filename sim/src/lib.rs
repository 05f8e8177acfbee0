//! artic-sim: the simulated camera and arm processes (the arm boundary a real
//! robot driver implements is `artic-arm`).
//!
//! - [`world`]: the simulated object (continuous angles, base point);
//! - [`camera`]: `artic-sim camera`, tag poses with noise, latency and scripted
//!   human interventions ([`scenario`]);
//! - [`arm`]: the simulated arm, an `artic_arm::ArmDriver` (time model, faults), and `artic-sim arm`.

pub mod arm;
pub mod camera;
pub mod scenario;
pub mod world;

use std::path::Path;

/// Writes a simulator process's verdict (the world's, [`camera::Verdict`], or the
/// arm's, `artic_arm::process::ArmVerdict`) as JSON at `path` when it stops; `whose`
/// names it in the error.
pub fn write_verdict(path: &Path, verdict: &impl serde::Serialize, whose: &str) -> anyhow::Result<()> {
    use anyhow::Context;
    let text = serde_json::to_string_pretty(verdict)?;
    std::fs::write(path, text + "\n").with_context(|| format!("writing {whose} verdict to {}", path.display()))
}

/// The verdict written at `path` by [`write_verdict`].
pub fn read_verdict<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
}
