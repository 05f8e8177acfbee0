//! The worker process's own start-up checks (it serves plans end to end in
//! tests/tests/ipc_processes.rs).

use artic_tests::cli::{code, repo, run, stderr, TempDir};

/// Settings the worker cannot serve are refused with the key named, exit 2,
/// before it opens any service.
#[test]
fn a_worker_refuses_settings_it_cannot_serve() {
    let t = TempDir::new("worker-config");
    let edits = [("planning", "workers", toml::Value::Integer(0))];
    let bad = t.file(
        "bad.toml",
        &artic_runtime::settings::rewrite(&repo().join("config/artic.toml"), &edits).unwrap(),
    );
    let out = run(
        env!("CARGO_BIN_EXE_artic-solver"),
        &["serve", "--id", "0", "--config", &bad],
    );
    assert_eq!(code(&out), 2, "{}", stderr(&out));
    assert!(stderr(&out).contains("planning.workers"), "{}", stderr(&out));
    let out = run(env!("CARGO_BIN_EXE_artic-solver"), &["serve", "--config", &bad]);
    assert_eq!(code(&out), 2, "--id is required: {}", stderr(&out));
}
