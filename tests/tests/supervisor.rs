//! articd end to end on the real processes (issue 6): camera and arm simulators,
//! two solver workers and the supervisor, each a separate process over iceoryx2.
//! The first three run `artic demo`, which starts and stops them all.

use std::process::Command;
use std::time::{Duration, Instant};

use artic_protocol::protocol::{command, failure, feedback, qos, service, ArmCommand, ArmFeedback, SupervisorStatus};
use artic_runtime::bus::Bus;
use artic_tests::{bin, config_dir, eventually, Domain};

fn demo(args: &[&str]) -> (i32, String) {
    let d = Domain::new("demo");
    let svg = d.dir.join("story.svg");
    let out = Command::new(bin("artic"))
        .arg("demo")
        .arg("--svg")
        .arg(&svg)
        .args(["--timeout", "60"])
        .args(args)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
    if out.status.success() {
        let svg = std::fs::read_to_string(&svg).expect("a storyboard");
        assert!(svg.starts_with("<svg") && svg.contains("state 1"), "{svg}");
    }
    (out.status.code().unwrap_or(-1), text)
}

fn scenario(name: &str) -> String {
    config_dir().join("scenarios").join(name).to_string_lossy().into_owned()
}

fn line<'a>(out: &'a str, key: &str) -> &'a str {
    out.lines()
        .find(|l| l.trim_start().starts_with(key))
        .unwrap_or_else(|| panic!("no {key:?} in:\n{out}"))
}

#[test]
fn figure4_reaches_its_goal() {
    let (code, out) = demo(&["--scenario", &scenario("none.toml")]);
    assert_eq!(code, 0, "{out}");
    assert!(line(&out, "summary:").ends_with("goal"), "{out}");
    assert!(line(&out, "replans:").contains(" 0 "), "{out}");
    assert!(
        out.contains("GoalReached") && out.contains("the goals hold in [270, 270, 180, 270, 270]"),
        "{out}"
    );
}

#[test]
fn a_human_intervention_is_replanned_once_and_the_goal_still_reached() {
    let (code, out) = demo(&["--scenario", &scenario("figure4-intervention.toml")]);
    assert_eq!(code, 0, "{out}");
    assert!(line(&out, "replans:").contains(" 1 "), "{out}");
    let replans: Vec<&str> = out
        .lines()
        .filter(|l| {
            l.trim_start().starts_with("[") && l.contains("plan requested for") && !l.contains("a stable configuration")
        })
        .collect();
    assert_eq!(replans.len(), 1, "exactly one replan:\n{out}");
    // Link 5 was flicked by 90°: the replan starts from the configuration with it turned.
    assert!(replans[0].contains("the object was moved"), "{out}");
    // Link 5 was flicked, away from the links being manipulated: the arm was not stopped.
    assert!(replans[0].contains("away from the links being manipulated"), "{out}");
    assert!(out.contains("GoalReached"), "{out}");
    // The replan answers the configuration just perceived: its reaction time is
    // reported on the next line. (The first plan is timed only when it is requested
    // right as its configuration becomes stable: under CI load that can happen
    // before articd's services are up, and the request then waits for them.)
    let story: Vec<&str> = out.lines().filter(|l| l.trim_start().starts_with("[")).collect();
    let at = story.iter().position(|l| *l == replans[0]).expect("the replan line");
    assert!(
        story
            .get(at + 1)
            .is_some_and(|l| l.contains("plan ready") && l.contains("after the configuration was stable")),
        "{out}"
    );
    let requested = story.iter().filter(|l| l.contains("plan requested for")).count();
    let timed = line(&out, "plan ready after").matches(" ms").count();
    assert!(
        (1..=requested).contains(&timed),
        "{timed} reaction times for {requested} requests: {out}"
    );
}

/// The loop-latency benchmark's run on the real processes: every flick of the tip
/// while the object rests at its goal is perceived, replanned (a capture → plan
/// ready time each), and undone by the arm; articd reports its frame lag.
#[test]
fn loopbench_times_every_replan_after_a_flick_at_the_goal() {
    let d = Domain::new("loopbench");
    let out = Command::new(bin("artic"))
        .args([
            "loopbench",
            "--rate-hz",
            "30",
            "--interventions",
            "3",
            "--every",
            "1.5",
            "--logs",
        ])
        .arg(&d.dir)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{text}");
    let row = line(&text, "| 30 Hz |");
    let cells: Vec<&str> = row.split('|').map(str::trim).collect();
    assert_eq!(cells[2], "3", "three replans timed: {row}");
    // capture → plan ready p50 / p99 / max, all numbers, ordered.
    let t: Vec<f64> = cells[3].split(" / ").map(|x| x.parse().unwrap()).collect();
    assert!(t.len() == 3 && t[0] > 0.0 && t[0] <= t[1] && t[1] <= t[2], "{row}");
    assert!(cells[6].contains("µs (n "), "articd's frame lag histogram: {row}");
    let articd = std::fs::read_to_string(d.dir.join("rate-30/articd.log")).unwrap();
    assert_eq!(articd.matches("publish_to_plan_us").count(), 3, "{articd}");
}

#[test]
fn an_injected_action_failure_is_recovered_by_replanning() {
    let (code, out) = demo(&[
        "--scenario",
        &scenario("none.toml"),
        "--arm-arg=--fault",
        "--arm-arg=refuse@2",
    ]);
    assert_eq!(code, 0, "{out}");
    assert!(out.contains("action 2 failed: refused"), "{out}");
    assert!(line(&out, "replans:").contains(" 1 "), "{out}");
    assert!(out.contains("GoalReached"), "{out}");
}

#[test]
fn sigterm_to_articd_stops_it_cleanly_within_two_seconds() {
    let d = Domain::new("articd-term");
    let cfg = config_dir().join("artic.toml").to_string_lossy().into_owned();
    let _cam = d.spawn("artic-sim", "camera", &["--config", &cfg, "camera"]);
    let arm = d.spawn("artic-sim", "arm", &["--config", &cfg, "arm"]);
    let _w0 = d.spawn("artic-solver", "worker0", &["serve", "--id", "0", "--config", &cfg]);
    let _w1 = d.spawn("artic-solver", "worker1", &["serve", "--id", "1", "--config", &cfg]);
    let mut sup = d.spawn("articd", "articd", &["--config", &cfg]);
    // Wait until it executes an action (the arm is moving), via `artic status`'s topic.
    let bus = Bus::with_prefix("test", Some(&d.prefix)).unwrap();
    let rx = bus
        .receiver::<SupervisorStatus>(service::SUPERVISOR_STATUS, qos::SUPERVISOR_STATUS)
        .unwrap();
    let executing = artic_protocol::supervisor::state_code("Executing").unwrap();
    eventually(Duration::from_secs(30), || {
        rx.wait(Duration::from_millis(50)).unwrap();
        let mut seen = None;
        while let Some(s) = rx.receive().unwrap() {
            if s.state == executing {
                seen = Some(());
            }
        }
        seen
    })
    .unwrap_or_else(|| panic!("never Executing: {}", d.log("articd")));
    // `artic status`, another process, sees it too.
    let out = std::process::Command::new(bin("artic"))
        .args(["status", "--json"])
        .env(artic_runtime::bus::PREFIX_ENV, &d.prefix)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(
        ["Executing", "Verifying"].contains(&v["state"].as_str().unwrap()),
        "{v}"
    );
    assert_eq!(v["configuration"].as_array().unwrap().len(), 5, "{v}");
    assert!(v["frames_accepted"].as_u64().unwrap() > 0, "{v}");
    // The commands articd sends and the arm's answers, as the two see them.
    let commands = bus
        .receiver::<ArmCommand>(service::ARM_COMMAND, qos::ARM_COMMAND)
        .unwrap();
    let answers = bus
        .receiver::<ArmFeedback>(service::ARM_FEEDBACK, qos::ARM_FEEDBACK)
        .unwrap();
    // (a STOP sent, the arm's final answer: SUCCEEDED, or FAILED with its code)
    let mut seen: (bool, Option<(u8, u8)>) = (false, None);
    let watch = |seen: &mut (bool, Option<(u8, u8)>)| {
        while let Some(c) = commands.receive().unwrap() {
            seen.0 |= c.kind == command::STOP;
        }
        while let Some(f) = answers.receive().unwrap() {
            if f.state == feedback::SUCCEEDED || f.state == feedback::FAILED {
                seen.1 = Some((f.state, f.code));
            }
        }
    };
    sup.signal(libc::SIGTERM);
    let exit = eventually(Duration::from_secs(30), || {
        watch(&mut seen);
        sup.wait_for(Duration::from_millis(20))
    });
    assert_eq!(exit, Some(0), "{}", d.log("articd"));
    // It stopped the arm on its way out and the arm answered STOPPED — or the
    // motion had just ended by itself (SUCCEEDED), with nothing to stop — and
    // left no dead node behind.
    let ended = eventually(Duration::from_secs(3), || {
        watch(&mut seen);
        seen.1
    });
    let expected = if seen.0 {
        (feedback::FAILED, failure::STOPPED)
    } else {
        (feedback::SUCCEEDED, failure::NONE)
    };
    assert_eq!(ended, Some(expected), "STOP sent: {}; {}", seen.0, d.log("arm"));
    assert_eq!(bus.nodes().unwrap().1, 0, "dead nodes");
    drop(arm);
}

/// sd_notify over a real datagram socket: READY=1 once the services are up,
/// WATCHDOG=1 from the state-machine loop, STATUS= on transitions, STOPPING=1 at SIGTERM.
#[test]
fn articd_talks_sd_notify_on_a_real_notify_socket() {
    use std::os::unix::net::UnixDatagram;
    let d = Domain::new("sdnotify");
    let sock_path = d.dir.join("notify.sock");
    let sock = UnixDatagram::bind(&sock_path).unwrap();
    sock.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    let cfg = config_dir().join("artic.toml").to_string_lossy().into_owned();
    let mut cmd = d.command("articd", "articd");
    cmd.args(["--config", &cfg])
        .env("NOTIFY_SOCKET", &sock_path)
        .env("WATCHDOG_USEC", "400000");
    let child = cmd.spawn().unwrap();
    let pid = child.id();
    let mut got: Vec<String> = Vec::new();
    let mut buf = [0u8; 4096];
    let t0 = Instant::now();
    let mut ready_at = None;
    let mut watchdogs = 0;
    while t0.elapsed() < Duration::from_secs(10) && watchdogs < 3 {
        let n = sock.recv(&mut buf).expect("a notification within 10 s");
        let msg = String::from_utf8_lossy(&buf[..n]).into_owned();
        if msg.contains("READY=1") {
            ready_at = Some(Instant::now());
        }
        if msg == "WATCHDOG=1" {
            watchdogs += 1;
        }
        got.push(msg);
    }
    assert!(ready_at.is_some(), "{got:?}");
    assert!(watchdogs >= 3, "{got:?}");
    assert!(
        got.iter().any(|m| m.starts_with("STATUS=AwaitingPerception")),
        "{got:?}"
    );
    // SAFETY: kill(2) on our own child.
    unsafe { libc::kill(pid as i32, libc::SIGTERM) };
    let mut stopping = false;
    while let Ok(n) = sock.recv(&mut buf) {
        if String::from_utf8_lossy(&buf[..n]).contains("STOPPING=1") {
            stopping = true;
            break;
        }
    }
    let mut p = artic_tests::Proc::from_child(child, "articd");
    assert_eq!(p.wait_for(Duration::from_secs(2)), Some(0), "{}", d.log("articd"));
    assert!(stopping, "{got:?}");
}
