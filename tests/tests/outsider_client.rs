//! The outsider's camera client (`tests/outsider/ipc_client.py`), written from
//! docs/ipc.md alone, drives the real processes: it publishes the Figure 4 start,
//! follows the arm from `arm_command` and `arm_feedback` as docs/ipc.md says,
//! turns link 5 by 90° while the arm makes action 2, and articd replans and
//! reaches its goal. A change to the protocol that the page does not tell an
//! outsider about breaks this test.

use std::time::Duration;

use artic_tests::{config_dir, Domain};

#[test]
fn a_client_written_from_the_protocol_page_reaches_the_goal_after_a_persons_move() {
    let py = artic_tests::python_with_iceoryx2();
    let d = Domain::new("outsider-client");
    let c = config_dir().join("artic.toml").to_string_lossy().into_owned();
    let _arm = d.spawn("artic-sim", "arm", &["--config", &c, "arm"]);
    let _w0 = d.spawn("artic-solver", "worker0", &["serve", "--id", "0", "--config", &c]);
    let _w1 = d.spawn("artic-solver", "worker1", &["serve", "--id", "1", "--config", &c]);
    let _sup = d.spawn("articd", "articd", &["--config", &c]);
    let script = config_dir().join("../tests/outsider/ipc_client.py");
    let mut client = artic_tests::Proc::from_child(
        d.program(&py, "client")
            .arg("-u")
            .arg(script)
            .args(["--seconds", "90", "--person", "during:2", "--exit-at-goal"])
            .spawn()
            .expect("the client starts"),
        "client",
    );
    let code = client.wait_for(Duration::from_secs(120));
    let log = d.log("client");
    assert_eq!(code, Some(0), "client:\n{log}\narticd:\n{}", d.log("articd"));
    // The client's own report (its exit code says it saw the goal reached in the status).
    assert!(log.contains("goal reached after the person's move"), "{log}");
}
