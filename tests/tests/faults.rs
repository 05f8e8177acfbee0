//! Faults on the real processes (issue 7, first part): the arm, the camera or
//! articd itself killed with SIGKILL mid-episode. Each test names the state the
//! supervisor must be in, and the goal is still reached after recovery.

use artic_sim::camera::Verdict;
use std::time::Duration;

use artic_protocol::protocol::drop_reason as reason;
use artic_protocol::protocol::{qos, service, SupervisorStatus, WorkerStatus};
use artic_protocol::supervisor::FaultKind;
use artic_runtime::bus::Bus;
use artic_tests::{config_dir, eventually, Domain, Proc};
use toml::Value;

/// Settings with a slow grasp (1 s), so a kill right after `Executing` starts
/// hits the arm before it has turned anything.
/// The checkout's settings with absolute paths, the arm's grasp slowed to 1 s (so that
/// a fault lands mid-action), and `edits` (section, key, value) applied.
fn settings(d: &Domain, edits: &[(&str, &str, Value)]) -> String {
    let mut all = vec![("arm", "grasp_s", Value::Float(1.0))];
    all.extend(edits.iter().cloned());
    let text = artic_runtime::settings::rewrite(&config_dir().join("artic.toml"), &all).unwrap();
    let p = d.dir.join("artic.toml");
    std::fs::write(&p, text).unwrap();
    p.to_string_lossy().into_owned()
}

fn kb(name: &str) -> Value {
    Value::String(config_dir().join("kb").join(name).display().to_string())
}

struct System<'a> {
    d: &'a Domain,
    cfg: String,
    procs: Vec<Proc>,
    status: artic_runtime::bus::Receiver<SupervisorStatus>,
    /// Every fault code in the statuses read so far (by `wait_status`).
    seen: std::cell::RefCell<std::collections::BTreeSet<u8>>,
    _bus: Bus,
}

impl<'a> System<'a> {
    fn start(d: &'a Domain) -> Self {
        Self::start_with(d, &[], &[], &[], [&[], &[]])
    }

    /// Starts everything with extra arguments for the camera, the arm and each worker.
    fn start_with(
        d: &'a Domain,
        edits: &[(&str, &str, Value)],
        cam: &[&str],
        arm: &[&str],
        workers: [&[&str]; 2],
    ) -> Self {
        let cfg = settings(d, edits);
        let with = |base: &[&str], extra: &[&str]| -> Vec<String> {
            base.iter().chain(extra).map(|s| s.to_string()).collect()
        };
        let spawn = |bin: &str, log: &str, args: Vec<String>| {
            let a: Vec<&str> = args.iter().map(String::as_str).collect();
            d.spawn(bin, log, &a)
        };
        let bus = Bus::with_prefix("faults-test", Some(&d.prefix)).unwrap();
        let workers_rx = bus
            .receiver::<WorkerStatus>(service::WORKER_STATUS, qos::WORKER_STATUS)
            .unwrap();
        let mut procs = vec![
            spawn(
                "artic-sim",
                "camera",
                with(&["--config", &cfg, "camera", "--verdict", &verdict_path(d)], cam),
            ),
            spawn("artic-sim", "arm", with(&["--config", &cfg, "arm"], arm)),
            spawn(
                "artic-solver",
                "worker0",
                with(&["serve", "--id", "0", "--config", &cfg], workers[0]),
            ),
            spawn(
                "artic-solver",
                "worker1",
                with(&["serve", "--id", "1", "--config", &cfg], workers[1]),
            ),
        ];
        // articd starts once both workers are serving, so its first request goes to
        // worker 0 (idle workers first, lowest id first), as the tests script it.
        let mut seen = std::collections::BTreeSet::new();
        let up = eventually(Duration::from_secs(30), || {
            workers_rx.wait(Duration::from_millis(20)).unwrap();
            while let Some(w) = workers_rx.receive().unwrap() {
                seen.insert(w.worker_id);
            }
            (seen.len() == 2).then_some(())
        });
        assert!(up.is_some(), "workers never reported their status: {seen:?}");
        procs.push(d.spawn("articd", "articd", &["--config", &cfg]));
        let status = bus
            .receiver::<SupervisorStatus>(service::SUPERVISOR_STATUS, qos::SUPERVISOR_STATUS)
            .unwrap();
        Self {
            d,
            cfg,
            procs,
            status,
            seen: Default::default(),
            _bus: bus,
        }
    }

    fn index(&self, name: &str) -> usize {
        self.procs.iter().position(|p| p.name == name).unwrap()
    }

    fn kill(&mut self, name: &str) {
        let i = self.index(name);
        let p = &mut self.procs[i];
        p.signal(libc::SIGKILL);
        assert_eq!(p.wait_for(Duration::from_secs(2)), Some(128 + libc::SIGKILL));
    }

    fn restart(&mut self, name: &str, bin: &str, args: &[&str]) {
        let i = self.index(name);
        let log = format!("{name}-2");
        let mut all: Vec<&str> = vec!["--config", &self.cfg];
        all.extend_from_slice(args);
        self.procs[i] = self.d.spawn(bin, &log, &all);
        self.procs[i].name = name.to_owned();
    }

    /// Waits for a status in state `code`; returns it.
    fn wait_state(&self, code: u8, timeout: Duration) -> SupervisorStatus {
        self.wait_status(timeout, |s| s.state == code)
            .unwrap_or_else(|| panic!("never in state {code}:\n{}", self.d.log("articd")))
    }

    /// Waits for a status that satisfies `want`; returns it.
    fn wait_status(&self, timeout: Duration, want: impl Fn(&SupervisorStatus) -> bool) -> Option<SupervisorStatus> {
        eventually(timeout, || {
            self.status.wait(Duration::from_millis(20)).unwrap();
            let mut hit = None;
            while let Some(s) = self.status.receive().unwrap() {
                self.seen.borrow_mut().insert(s.fault);
                if want(&s) {
                    hit = Some(*s);
                }
            }
            hit
        })
    }

    /// Was articd seen `Faulted` with `kind`, in the statuses read so far?
    fn saw_fault(&self, kind: FaultKind) -> bool {
        self.seen.borrow().contains(&kind.code())
    }
}

/// Where the camera simulator writes the world's verdict when it stops.
fn verdict_path(d: &Domain) -> String {
    d.dir.join("camera.verdict.json").display().to_string()
}

/// The world's verdict, once the camera simulator has stopped (after `drop(System)`).
fn verdict(d: &Domain) -> Verdict {
    artic_sim::read_verdict::<Verdict>(std::path::Path::new(&verdict_path(d)))
        .unwrap_or_else(|e| panic!("no verdict: {e}\n{}", d.log("camera")))
}

/// A state's code in `SupervisorStatus::state`, by its name in docs/supervisor.md.
fn code(name: &str) -> u8 {
    artic_protocol::supervisor::state_code(name).expect("a state name")
}

/// A person turns the link the arm is rotating, just after the rotation starts.
/// Perception cannot see it (the link is between angles), the motion monitor can:
/// the arm is stopped before finishing the turn pushes the link off the table.
/// Without the monitor the simulated world logs an unsafe motion (soak seed 2026,
/// episode 12).
#[test]
fn a_person_moving_the_turned_link_mid_rotation_stops_the_arm() {
    let d = Domain::new("flick-mid-rotation");
    let edits = [
        (
            "object",
            "model",
            Value::String(config_dir().join("objects/3x40.toml").display().to_string()),
        ),
        ("object", "kb", kb("3x40-flick.lp")),
    ];
    let scenario = config_dir()
        .join("scenarios/flick-mid-rotation.toml")
        .display()
        .to_string();
    let s = System::start_with(&d, &edits, &["--scenario", &scenario], &[], [&[], &[]]);
    let stopped = s.wait_status(Duration::from_secs(30), |st| st.commands_stopped > 0);
    assert!(stopped.is_some(), "{}", d.log("articd"));
    // The arm has handled the stop (it logs what it achieved; every motion it made
    // was sent before), and the camera has applied those motions once it has
    // published a few more frames.
    let arm_done = eventually(Duration::from_secs(30), || {
        d.log("arm").contains("achieved_deg").then_some(())
    });
    assert!(arm_done.is_some(), "{}", d.log("arm"));
    let seen = s
        .wait_status(Duration::from_secs(30), |_| true)
        .expect("a status")
        .frames_accepted;
    let later = s.wait_status(Duration::from_secs(30), |st| st.frames_accepted >= seen + 3);
    assert!(later.is_some(), "the camera stopped publishing");
    drop(s);
    let v = verdict(&d);
    assert_eq!((v.interventions_made, v.interventions_not_made), (1, 0), "{v:?}");
    assert_eq!(v.unsafe_motions, 0, "{}", d.log("camera"));
}

/// Issue 15 §2–3 on the real processes: a person undoing action 1 while a hand
/// hides the tags, a link left between grid angles, two links changed in one
/// frame. Each time articd plans from what it perceives once the object is still
/// (off the grid too) and reaches the goal with no person, and the simulated
/// world sees no unsafe motion.
#[test]
fn a_persons_moves_hidden_or_off_the_grid_are_planned_from_what_is_perceived() {
    for (name, file, stopped) in [
        ("undo-hidden", "undo-hidden.toml", true),
        ("off-grid-turn", "off-grid-turn.toml", false),
        ("two-links", "two-links-one-frame.toml", false),
    ] {
        let d = Domain::new(name);
        let scenario = config_dir().join("scenarios").join(file).display().to_string();
        let s = System::start_with(&d, &[], &["--scenario", &scenario], &[], [&[], &[]]);
        let done = s.wait_state(code("GoalReached"), Duration::from_secs(60));
        let log = d.log("articd");
        assert!(done.replans >= 1, "{name}: {log}");
        if stopped {
            assert!(done.commands_stopped >= 1, "{name}: {log}");
        }
        assert!(!s.saw_fault(FaultKind::NotValid), "{name}: {log}");
        drop(s);
        let v = verdict(&d);
        assert!(
            v.interventions_made >= 1 && v.interventions_not_made == 0,
            "{name}: {v:?}"
        );
        assert_eq!(v.unsafe_motions, 0, "{name}: {}", d.log("camera"));
    }
}

/// Issue 30: camera faults around the end of a motion — a gap after a person's
/// flick, a burst of malformed frames there, decoy frames whose clock runs
/// backwards — never produce a command from a configuration that is gone: the
/// simulated world checks every command's start against itself
/// (`stale_commands`), and articd reaches its goal.
#[test]
fn camera_gaps_bad_bursts_and_backwards_clocks_never_produce_a_stale_command() {
    for (name, file) in [
        ("camera-gap", "camera-gap-after-flick.toml"),
        ("bad-burst", "bad-burst-after-flick.toml"),
        ("backwards", "backwards-decoy.toml"),
    ] {
        let d = Domain::new(name);
        let scenario = config_dir().join("scenarios").join(file).display().to_string();
        // The gap must outlast the turn, the release and the arm's report, and stay under
        // the camera time-out (1 s): the arm's default grasp (0.2 s), not this file's 1 s.
        let fast_grasp = [("arm", "grasp_s", Value::Float(0.2))];
        let edits: &[(&str, &str, Value)] = if name == "camera-gap" { &fast_grasp } else { &[] };
        let s = System::start_with(&d, edits, &["--scenario", &scenario], &[], [&[], &[]]);
        let done = s.wait_state(code("GoalReached"), Duration::from_secs(60));
        let by = done.frames_dropped_by;
        match name {
            "bad-burst" => {
                // Every kind the burst carries was dropped under its own reason.
                for r in [
                    reason::VERSION,
                    reason::NON_FINITE,
                    reason::QUATERNION,
                    reason::DUPLICATE_LINK,
                    reason::UNKNOWN_LINK,
                    reason::COUNT,
                ] {
                    assert!(by[r] > 0, "{name}: reason {r} not counted: {by:?}");
                }
            }
            "backwards" => assert!(by[reason::BACKWARDS] > 10, "{name}: {by:?}"),
            _ => assert!(done.frames_superseded + done.frames_accepted > 0),
        }
        assert_eq!(done.frames_dropped, by.iter().sum::<u64>(), "{name}");
        drop(s);
        let v = verdict(&d);
        assert_eq!(v.camera_faults, 1, "{name}: the fault was never injected: {v:?}");
        assert_eq!(
            (v.stale_commands, v.unsafe_motions),
            (0, 0),
            "{name}: {v:?}\n{}",
            d.log("articd")
        );
        assert!(v.commands_checked > 0, "{name}: {v:?}");
    }
}

/// Issue 15 §5: the intervention kinds of the soak, each scripted once
/// (config/scenarios/): a person undoing the last action while a hand hides its
/// tags; a person moving a link off the grid once articd is at its goal; tags
/// hidden until articd faults and a second move while it is Faulted. articd
/// reaches the goal each time without a person's help, and the world sees no
/// unsafe motion.
#[test]
fn undo_at_the_goal_and_while_faulted_are_planned_from_what_is_perceived() {
    let goal = code("GoalReached");
    for name in ["undo-last-action", "at-goal", "while-faulted"] {
        let d = Domain::new(name);
        let scenario = config_dir()
            .join(format!("scenarios/{name}.toml"))
            .display()
            .to_string();
        let s = System::start_with(&d, &[], &["--scenario", &scenario], &[], [&[], &[]]);
        let done = match name {
            // A second episode: the object left its goal and came back.
            "at-goal" => s.wait_status(Duration::from_secs(60), |st| st.state == goal && st.episode >= 2),
            // Faulted (the tags hidden for good, as far as articd can tell), then the goal.
            "while-faulted" => {
                let faulted = s.wait_state(code("Faulted"), Duration::from_secs(60));
                assert_eq!(
                    FaultKind::from_code(faulted.fault),
                    Some(FaultKind::NotValid),
                    "{}",
                    d.log("articd")
                );
                s.wait_status(Duration::from_secs(60), |st| st.state == goal)
            }
            _ => s.wait_status(Duration::from_secs(60), |st| st.state == goal),
        }
        .unwrap_or_else(|| panic!("{name}: no goal\n{}", d.log("articd")));
        if name == "undo-last-action" {
            assert!(done.replans >= 1, "{name}: {}", d.log("articd"));
        }
        drop(s);
        let v = verdict(&d);
        let scripted = if name == "while-faulted" { 2 } else { 1 };
        assert_eq!(
            (v.interventions_made, v.interventions_not_made),
            (scripted, 0),
            "{name}: {v:?}"
        );
        assert_eq!(v.unsafe_motions, 0, "{name}: {}", d.log("camera"));
    }
}

#[test]
fn the_arm_killed_mid_action_faults_then_recovers_when_it_is_back() {
    let d = Domain::new("kill-arm");
    let mut s = System::start(&d);
    s.wait_state(code("Executing"), Duration::from_secs(30));
    s.kill("arm");
    let lost = s.wait_state(code("Faulted"), Duration::from_secs(5));
    assert_eq!(
        FaultKind::from_code(lost.fault),
        Some(FaultKind::ArmLost),
        "{}",
        d.log("articd")
    );
    s.restart("arm", "artic-sim", &["arm"]);
    // Back: re-perceive (AwaitingPerception), then plan from what is seen.
    s.wait_state(code("AwaitingPerception"), Duration::from_secs(10));
    s.wait_state(code("GoalReached"), Duration::from_secs(60));
}

#[test]
fn the_camera_killed_pauses_then_recovers_when_it_is_back() {
    let d = Domain::new("kill-camera");
    let mut s = System::start(&d);
    s.wait_state(code("Executing"), Duration::from_secs(30));
    s.kill("camera");
    let paused = s.wait_state(code("Paused"), Duration::from_secs(5));
    assert_eq!(paused.steps, 0, "the plan is dropped when paused");
    // A restarted camera simulates the object afresh (from the KB's start): the
    // supervisor re-perceives and plans from whatever it perceives.
    s.restart("camera", "artic-sim", &["camera"]);
    s.wait_state(code("AwaitingPerception"), Duration::from_secs(10));
    s.wait_state(code("GoalReached"), Duration::from_secs(60));
}

#[test]
fn articd_killed_and_restarted_carries_on_from_the_perceived_state() {
    let d = Domain::new("kill-articd");
    let mut s = System::start(&d);
    s.wait_state(code("Executing"), Duration::from_secs(30));
    s.kill("articd");
    s.restart("articd", "articd", &[]);
    let log2 = || d.log("articd-2");
    s.wait_state(code("GoalReached"), Duration::from_secs(60));
    // It removed the dead articd's iceoryx2 resources, and planned from what it saw
    // (a new plan from request 1), not from the old one.
    assert!(
        log2().contains("removed the resources of dead iceoryx2 nodes"),
        "{}",
        log2()
    );
    // The new articd's own plans: counted from 1, none of the old one's.
    let done = s.wait_state(code("GoalReached"), Duration::from_secs(5));
    assert!(done.plans >= 1 && done.episode == 1, "{}", log2());
}

#[test]
fn a_frozen_camera_is_stale_and_pauses() {
    let d = Domain::new("frozen");
    let s = System::start_with(&d, &[], &["--freeze-after", "1.5"], &[], [&[], &[]]);
    s.wait_state(code("Paused"), Duration::from_secs(30));
    // Paused, the frozen frames keep coming: dropped as stale and counted.
    let dropped = s.wait_status(Duration::from_secs(30), |st| {
        st.state == code("Paused") && st.frames_dropped > 0
    });
    let dropped = dropped.expect("stale frames are dropped and counted");
    assert!(
        dropped.frames_dropped_by[reason::STALE] > 0,
        "{:?}",
        dropped.frames_dropped_by
    );
}

#[test]
fn a_tag_missing_from_every_third_frame_is_passed_over_and_the_goal_reached() {
    // No three frames in a row are whole, so the 3-frame debounce is never
    // satisfied unless frames missing a tag are passed over (perception.missing_tag_frames).
    let d = Domain::new("dropped-tags");
    let s = System::start_with(&d, &[], &["--drop-tag-every", "3"], &[], [&[], &[]]);
    s.wait_state(code("GoalReached"), Duration::from_secs(60));
    drop(s);
    // The same camera with none passed over: the object is never stable, nothing is planned.
    let d = Domain::new("dropped-tags-strict");
    let strict = [("perception", "missing_tag_frames", Value::Integer(0))];
    let s = System::start_with(&d, &strict, &["--drop-tag-every", "3"], &[], [&[], &[]]);
    let frames = eventually(Duration::from_secs(30), || {
        s.status.wait(Duration::from_millis(20)).unwrap();
        let mut accepted = None;
        while let Some(st) = s.status.receive().unwrap() {
            // Never Planning (3) … GoalReached (7) from frames never whole 3 in a row.
            assert!(!(3..=7).contains(&st.state), "state {}: {}", st.state, d.log("articd"));
            accepted = Some(st.frames_accepted).filter(|&n| n > 150);
        }
        accepted
    });
    assert!(frames.is_some(), "articd accepted frames: {}", d.log("articd"));
}

#[test]
fn a_camera_at_ten_times_the_rate_is_kept_up_with() {
    let d = Domain::new("fast-camera");
    let s = System::start_with(&d, &[], &["--rate-hz", "300"], &[], [&[], &[]]);
    let done = s.wait_state(code("GoalReached"), Duration::from_secs(60));
    assert!(done.frames_accepted > 300, "{}", done.frames_accepted);
    // A frame read more than perception.max_frame_age_ms (500 ms) after its capture
    // is dropped as stale: none dropped means articd never fell that far behind.
    assert_eq!(done.frames_dropped, 0, "frames dropped (stale: a backlog)");
}

#[test]
fn success_reported_without_motion_is_caught_and_replanned() {
    let d = Domain::new("ghost");
    let s = System::start_with(&d, &[], &[], &["--fault", "ghost@1"], [&[], &[]]);
    let done = s.wait_state(code("GoalReached"), Duration::from_secs(60));
    let log = d.log("articd");
    // Never confirmed: perception, from frames captured after the arm's report, still
    // shows the action's start, so articd replans (a second plan adopted) rather than
    // counting the ghost action as done.
    assert!(done.replans >= 1 && done.plans >= 2, "{log}");
    assert_eq!(u64::from(done.steps), u64::from(done.step), "{log}");
}

/// Issue 15 §2: an arm stopped mid-rotation (a stall caught by the command
/// time-out, a slipped grasp) leaves the object off the grid; once it is still
/// articd plans from where it lies — a partial move onto the grid first — and
/// reaches the goal with no person, and the world never sees an unsafe motion.
#[test]
fn a_stalled_or_slipped_action_is_planned_from_where_it_stopped_and_the_goal_reached() {
    for (name, fault) in [("stall", "stall@1"), ("slip", "slip@1")] {
        let d = Domain::new(name);
        let edits = [
            ("supervisor", "command_timeout_ms", Value::Integer(2500)),
            ("supervisor", "recovery_timeout_ms", Value::Integer(1500)),
        ];
        let s = System::start_with(&d, &edits, &[], &["--fault", fault], [&[], &[]]);
        let done = s.wait_state(code("GoalReached"), Duration::from_secs(60));
        let log = d.log("articd");
        assert!(done.arm_failures >= 1, "{name}: {log}");
        // (An earlier Faulted is possible — the first plan ready before the arm
        // process is up — but never one that waits for a person.)
        assert!(!s.saw_fault(FaultKind::NotValid), "{name}: {log}");
        drop(s);
        // The world saw a partial move commanded: a plan from off the grid.
        let v = verdict(&d);
        assert!(v.partial_commands >= 1, "{name}: no partial move: {v:?}\n{log}");
        assert_eq!(v.unsafe_motions, 0, "{name}: {}", d.log("camera"));
    }
}

#[test]
fn a_hung_worker_is_bypassed_and_garbage_workers_fault() {
    let d = Domain::new("hung-worker");
    let edits = [("planning", "timeout_ms", Value::Integer(800))];
    let s = System::start_with(&d, &edits, &[], &[], [&["--fault", "hang"], &[]]);
    s.wait_state(code("GoalReached"), Duration::from_secs(60));
    drop(s);
    let d = Domain::new("garbage-workers");
    let s = System::start_with(&d, &edits, &[], &[], [&["--fault", "garbage"], &["--fault", "garbage"]]);
    let faulted = s.wait_state(code("Faulted"), Duration::from_secs(30));
    let log = d.log("articd");
    assert_eq!(
        FaultKind::from_code(faulted.fault),
        Some(FaultKind::PlanRequestsFailed),
        "{log}"
    );
    assert!(faulted.plan_failures >= 3 && faulted.plans == 0, "{log}");
}

#[test]
fn an_unsafe_plan_is_rejected_and_the_next_worker_plans_a_safe_one() {
    // The committed instance whose angle-only optimum (6 forward actions) makes the
    // object overlap itself; worker 0 answers with exactly that plan dressed up as a
    // geometric one. Re-validation rejects it, worker 1's 8-action plan is executed,
    // and the simulated world never sees an unsafe motion.
    let d = Domain::new("unsafe-plan");
    let edits = [
        ("object", "kb", kb("self-collision.lp")),
        ("planning", "mode", Value::String("forward".into())),
    ];
    let s = System::start_with(&d, &edits, &[], &[], [&["--fault", "unsafe"], &[]]);
    let done = s.wait_state(code("GoalReached"), Duration::from_secs(60));
    let log = d.log("articd");
    assert!(done.plans_rejected >= 1, "{log}");
    assert_eq!(done.commands_blocked, 0, "{log}");
    drop(s);
    // The world saw (and checked) every command sent: the 8 of the safe plan.
    let v = verdict(&d);
    assert_eq!(
        v.commands_checked,
        8,
        "the 8-action safe plan ran: {v:?}\n{}",
        d.log("arm")
    );
    assert_eq!((v.unsafe_motions, v.stale_commands), (0, 0), "{}", d.log("camera"));
}

#[test]
fn a_camera_clock_jump_drops_its_frames_pauses_then_recovers() {
    // The camera's clock 5 s ahead, or 5 s behind, for its first 3 s: frames from
    // the future and stale frames are dropped and counted, the supervisor pauses
    // (nothing moves before a valid frame) and carries on to the goal once the
    // clock is back. (A jump mid-action would stop the arm between discrete
    // states: the stalled-arm test covers what follows.)
    for (name, jump) in [("clock-ahead", "0:+5000:3"), ("clock-behind", "0:-5000:3")] {
        let d = Domain::new(name);
        let s = System::start_with(&d, &[], &["--clock-jump", jump], &[], [&[], &[]]);
        s.wait_state(code("Paused"), Duration::from_secs(30));
        // Paused (the first status may come before any frame), the jumped frames
        // are dropped and counted.
        let paused = code("Paused");
        let dropped = s.wait_status(Duration::from_secs(30), |st| {
            st.state == paused && st.frames_dropped > 0
        });
        assert!(dropped.is_some(), "{name}");
        // Back from Paused (the status shows it) to the goal.
        s.wait_state(code("GoalReached"), Duration::from_secs(60));
    }
}

#[test]
fn processes_killed_while_starting_leave_nothing_that_blocks_the_next_start() {
    // SIGKILL at several moments of start-up — before, during and after the
    // iceoryx2 node and services are created — then a normal start must reach
    // the goal (a service left half-created must not block it).
    let d = Domain::new("kill-at-start");
    let cfg = settings(&d, &[]);
    for (i, delay_ms) in [2u64, 10, 25, 50, 80, 120, 200].into_iter().enumerate() {
        let mut procs = vec![
            d.spawn("articd", &format!("articd-start-{i}"), &["--config", &cfg]),
            d.spawn("artic-sim", &format!("camera-start-{i}"), &["--config", &cfg, "camera"]),
            d.spawn("artic-sim", &format!("arm-start-{i}"), &["--config", &cfg, "arm"]),
        ];
        std::thread::sleep(Duration::from_millis(delay_ms));
        for p in &mut procs {
            p.signal(libc::SIGKILL);
            p.wait_for(Duration::from_secs(2));
        }
    }
    let s = System::start(&d);
    s.wait_state(code("GoalReached"), Duration::from_secs(60));
}
