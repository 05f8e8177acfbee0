//! `artic-sim` refuses bad input before touching shared memory (exit 2, reason named).
//! (This file also makes `cargo test --workspace` build the binary for tests/.)

use std::process::Command;

fn sim(args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_artic-sim"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn bad_faults_and_configs_exit_2_naming_the_problem() {
    let (code, err) = sim(&["arm", "--fault", "melt@1"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("slip, refuse, stall or ghost"), "{err}");
    let (code, err) = sim(&["--config", "/nonexistent/artic.toml", "camera"]);
    assert_eq!(code, 2);
    assert!(err.contains("/nonexistent/artic.toml"), "{err}");
    let (code, err) = sim(&["camera", "--rate-hz", "0", "--frames", "1"]);
    assert_eq!(code, 2);
    assert!(err.contains("--rate-hz"), "{err}");
}
