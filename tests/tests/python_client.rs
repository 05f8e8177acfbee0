//! The Python client example (official `iceoryx2` package from PyPI, ctypes
//! structures) publishes tag poses that `artic poses`, a separate Rust process,
//! receives over shared memory: valid frames read as Figure 4's start, and one
//! frame of each malformed kind is dropped and counted under its reason.
//!
//! The test installs the package into `target/py` (a venv) when it is missing;
//! `ARTIC_PYTHON` names another interpreter that has it
//! ([`artic_tests::python_with_iceoryx2`]).

use std::process::Command;
use std::time::Duration;

use artic_tests::Domain;

#[test]
fn python_frames_reach_artic_and_malformed_ones_are_counted() {
    let py = artic_tests::python_with_iceoryx2();
    let d = Domain::new("python");
    let mut watcher = d.spawn(
        "artic",
        "poses",
        &["poses", "--frames", "18", "--seconds", "60", "--json"],
    );
    let script = artic_tests::config_dir().join("../sim/python/publish_tag_poses.py");
    let out = Command::new(py)
        .arg(script)
        .args([
            "--frames",
            "10",
            "--rate-hz",
            "100",
            "--malformed",
            "--wait-subscribers",
            "1",
        ])
        .env(artic_runtime::bus::PREFIX_ENV, &d.prefix)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(watcher.wait_for(Duration::from_secs(30)), Some(0), "{}", d.log("poses"));
    let log = d.log("poses");
    let lines: Vec<serde_json::Value> = log
        .lines()
        .filter(|l| l.starts_with('{'))
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let summary = lines.last().expect("a summary line");
    assert_eq!(summary["frames"], 18, "{log}");
    assert_eq!(summary["accepted"], 10, "{log}");
    for kind in [
        "version",
        "count",
        "non_finite",
        "quaternion",
        "unknown_link",
        "duplicate_link",
        "stale",
        "future",
    ] {
        assert_eq!(summary["dropped"][kind], 1, "{kind}: {log}");
    }
    let ok: Vec<&serde_json::Value> = lines.iter().filter(|l| l["verdict"] == "ok").collect();
    assert_eq!(ok.len(), 10, "{log}");
    assert!(
        ok.iter()
            .all(|l| l["detail"] == "[90, 180, 180, 270, 270]" && l["source"] == 42),
        "{log}"
    );
}
