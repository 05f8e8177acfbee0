//! The real processes over iceoryx2 (issue 5): camera simulator, arm simulator and
//! two solver workers, each a separate process in its own test domain.

use std::time::{Duration, Instant};

use artic_protocol::check::{self, FrameLimits, RejectKind};
use artic_protocol::convert;
use artic_protocol::protocol::*;
use artic_runtime::bus::Bus;
use artic_runtime::pool::{Pool, PoolOutcome};
use artic_runtime::settings::Settings;
use artic_solver::model::Mode;
use artic_solver::perception::{perceive, Tolerances};
use artic_solver::plan::Plan;
use artic_tests::{eventually, Domain};

const FIG4_START: [u16; 5] = [90, 180, 180, 270, 270];

type Edit<T> = Box<dyn Fn(&mut T)>;

fn client(d: &Domain) -> Bus {
    Bus::with_prefix("test-client", Some(&d.prefix)).unwrap()
}

fn wait_idle(pool: &mut Pool, n: usize) {
    eventually(Duration::from_secs(20), || {
        pool.poll_status().unwrap();
        (pool.idle().len() >= n).then_some(())
    })
    .unwrap_or_else(|| panic!("{n} workers never reported idle: {:?}", pool.workers.keys()));
}

fn figure4() -> artic_solver::model::Problem {
    Settings::load(&artic_runtime::settings::default_path())
        .unwrap()
        .problem
}

/// Figure 4, forward, through `pool`: each worker gets `attempt`, all within `within` from now.
fn request_figure4(pool: &mut Pool, id: u64, attempt: Duration, within: Duration) -> PoolOutcome {
    let problem = figure4();
    pool.request(
        id,
        |r| convert::fill_request(r, &problem, Mode::Forward),
        5,
        attempt,
        Instant::now() + within,
    )
    .unwrap()
}

#[test]
fn a_pose_stream_reaches_a_subscriber_and_reads_as_figure4() {
    let d = Domain::new("poses");
    let _cam = d.spawn("artic-sim", "camera", &["camera", "--rate-hz", "100"]);
    let bus = client(&d);
    let rx = bus
        .receiver::<TagPoseFrame>(service::TAG_POSES, qos::TAG_POSES)
        .unwrap();
    let loaded = Settings::load(&artic_runtime::settings::default_path()).unwrap();
    let mut frames = 0;
    let mut last_seq = None;
    let read = eventually(Duration::from_secs(20), || {
        rx.wait(Duration::from_millis(50)).unwrap();
        while let Some(f) = rx.receive().unwrap() {
            frames += 1;
            assert!(last_seq.is_none_or(|s| f.sequence > s), "sequence numbers increase");
            last_seq = Some(f.sequence);
            let tags =
                check::frame(&f, &FrameLimits::new(5), monotonic_ns()).expect("the simulator's frames are valid");
            if let Ok(p) = perceive(&tags, &loaded.object, 90, &Tolerances::default()) {
                if frames >= 10 {
                    return Some(p.angles);
                }
            }
        }
        None
    });
    assert_eq!(read.expect("ten frames, the last readable").as_slice(), FIG4_START);
}

#[test]
fn a_plan_request_is_answered_by_one_of_two_workers() {
    let d = Domain::new("pool");
    let _w0 = d.spawn("artic-solver", "worker0", &["serve", "--id", "0"]);
    let _w1 = d.spawn("artic-solver", "worker1", &["serve", "--id", "1"]);
    let bus = client(&d);
    let mut pool = Pool::new(&bus, 2).unwrap();
    wait_idle(&mut pool, 2);
    let problem = figure4();
    let loaded = Settings::load(&artic_runtime::settings::default_path()).unwrap();
    let mut answered_by = Vec::new();
    for (id, mode, geometry) in [
        (1, Mode::Forward, 0),
        (2, Mode::Both, 0),
        (3, Mode::Both, 1),
        (4, Mode::Forward, 1),
    ] {
        let out = pool
            .request(
                id,
                |r| {
                    convert::fill_request(r, &problem, mode);
                    r.geometry = geometry;
                    r.base = loaded.cell.object_base;
                },
                5,
                Duration::from_secs(5),
                Instant::now() + Duration::from_secs(10),
            )
            .unwrap();
        let PoolOutcome::Reply { reply, worker, .. } = out else {
            panic!("{out:?}")
        };
        assert_eq!(
            reply.status,
            status::PLAN,
            "{}",
            read_reason(&reply.reason, reply.reason_len)
        );
        answered_by.push(worker);
        // The reply is a plan the independent validator accepts, of the optimal length.
        let plan = Plan {
            actions: convert::reply_actions(&reply),
            ..Plan::from_moves(&problem, mode, &[], true)
        };
        let moves = plan.moves();
        artic_solver::validate::validate_moves(&problem, mode, &moves).expect("a valid plan");
        let optimum = artic_solver::exact::distance(problem.steps(), &problem.initial, &problem.goals, mode).unwrap();
        // Angle-only plans are shortest; executable plans can need detours, never fewer moves.
        if geometry == 0 {
            assert_eq!(moves.len(), optimum as usize, "{mode}");
        } else {
            assert!(moves.len() >= optimum as usize, "{mode}: {} < {optimum}", moves.len());
        }
        if geometry == 1 {
            assert!(plan.actions.iter().all(|a| a.arm_turn.is_some() && a.pivot.is_some()));
            // Collision-free and reachable, by the independent geometric validator.
            artic_solver::validate::validate_geometry(
                &problem,
                &artic_solver::plan::PlanFile::from(&plan),
                &loaded.object,
                &loaded.cell,
                loaded.cell.object_base,
            )
            .expect("an executable plan");
        }
    }
    assert!(answered_by.iter().all(|&w| w < 2));
}

#[test]
fn a_worker_killed_mid_request_yields_the_other_workers_reply() {
    let d = Domain::new("kill");
    let mut slow = d.spawn("artic-solver", "worker0", &["serve", "--id", "0", "--delay-ms", "5000"]);
    let _ok = d.spawn("artic-solver", "worker1", &["serve", "--id", "1"]);
    let bus = client(&d);
    let mut pool = Pool::new(&bus, 2).unwrap();
    wait_idle(&mut pool, 2);
    // Make worker 0 the first choice: it looks idle and is first in order. It is
    // killed once it has the request (its status says BUSY with request 7),
    // while it works on it.
    let pid = slow.pid();
    let prefix = &d.prefix;
    let out = std::thread::scope(|scope| {
        let (ready, watching) = std::sync::mpsc::channel();
        let killer = scope.spawn(move || {
            // Its own subscriber (ports stay on their thread), open before the request is sent.
            let bus = Bus::with_prefix("test-killer", Some(prefix.as_str())).unwrap();
            let status = bus
                .receiver::<WorkerStatus>(service::WORKER_STATUS, qos::WORKER_STATUS)
                .unwrap();
            ready.send(()).unwrap();
            let got = eventually(Duration::from_secs(20), || {
                while let Some(s) = status.receive().unwrap() {
                    if s.worker_id == 0 && s.state == worker::BUSY && s.request_id == 7 {
                        return Some(());
                    }
                }
                None
            });
            // SAFETY: kill(2) on the pid of our own child process.
            unsafe { libc::kill(pid as i32, libc::SIGKILL) };
            got
        });
        watching.recv().unwrap();
        let out = request_figure4(&mut pool, 7, Duration::from_secs(1), Duration::from_secs(5));
        assert!(killer.join().unwrap().is_some(), "worker 0 never got the request");
        out
    });
    assert_eq!(slow.wait_for(Duration::from_secs(2)), Some(128 + libc::SIGKILL));
    let PoolOutcome::Reply {
        reply,
        worker,
        attempts,
    } = out
    else {
        panic!("{out:?}")
    };
    assert_eq!((worker, attempts, reply.status), (1, 2, status::PLAN));
}

#[test]
fn a_request_sent_before_any_worker_serves_waits_for_one_within_its_deadline() {
    let d = Domain::new("late");
    let bus = client(&d);
    let mut pool = Pool::new(&bus, 2).unwrap();
    // Nobody serves: the request is sent again until its deadline, then says why.
    let deadline = Instant::now() + Duration::from_millis(600);
    let problem = figure4();
    let out = pool
        .request(
            3,
            |r| convert::fill_request(r, &problem, Mode::Forward),
            5,
            Duration::from_millis(500),
            deadline,
        )
        .unwrap();
    let PoolOutcome::NoAnswer { tried } = out else {
        panic!("{out:?}")
    };
    // Not a timing: the pool gives up only when no round fits before the deadline
    // it was given (rounds are UNSERVED_PAUSE apart).
    assert!(
        Instant::now() + artic_runtime::pool::UNSERVED_PAUSE >= deadline,
        "gave up while another round fitted before its deadline"
    );
    let why: Vec<&str> = tried.iter().map(|(_, w)| w.as_str()).collect();
    assert_eq!(
        why,
        [artic_runtime::bus::NOT_SERVING; 2],
        "one round's reasons, not one per retry"
    );
    // A worker that starts while the request waits answers it.
    let (out, _worker) = std::thread::scope(|scope| {
        let spawner = scope.spawn(|| {
            std::thread::sleep(Duration::from_millis(300));
            d.spawn("artic-solver", "worker1", &["serve", "--id", "1"])
        });
        let out = request_figure4(&mut pool, 4, Duration::from_secs(1), Duration::from_secs(20));
        (out, spawner.join().unwrap())
    });
    let PoolOutcome::Reply { reply, worker, .. } = out else {
        panic!("{out:?}")
    };
    assert_eq!((worker, reply.status, reply.request_id), (1, status::PLAN, 4));
}

#[test]
fn hung_and_garbage_workers_end_in_a_timeout_not_a_hang() {
    let d = Domain::new("faulty");
    let _w0 = d.spawn("artic-solver", "worker0", &["serve", "--id", "0", "--fault", "hang"]);
    let _w1 = d.spawn("artic-solver", "worker1", &["serve", "--id", "1", "--fault", "garbage"]);
    let bus = client(&d);
    let mut pool = Pool::new(&bus, 2).unwrap();
    wait_idle(&mut pool, 2);
    // Bounded by the request's own deadline (3 s), checked by its outcome: no answer.
    let out = request_figure4(&mut pool, 9, Duration::from_millis(500), Duration::from_secs(3));
    let PoolOutcome::NoAnswer { tried } = out else {
        panic!("{out:?}")
    };
    let why: Vec<&str> = tried.iter().map(|(_, w)| w.as_str()).collect();
    assert!(
        why.iter().any(|w| w.contains("no reply")) && why.iter().any(|w| w.contains("invalid reply")),
        "{why:?}"
    );
    assert_eq!(pool.replies.dropped(RejectKind::Version), 1);
}

#[test]
fn malformed_plan_requests_are_answered_invalid_and_counted() {
    let d = Domain::new("badreq");
    let mut w = d.spawn("artic-solver", "worker0", &["serve", "--id", "0"]);
    let bus = client(&d);
    let mut pool = Pool::new(&bus, 1).unwrap();
    wait_idle(&mut pool, 1);
    let problem = figure4();
    let cases: Vec<(&str, Edit<PlanRequest>)> = vec![
        ("version", Box::new(|r| r.version = 1)),
        ("mode", Box::new(|r| r.mode = 9)),
        ("granularity", Box::new(|r| r.granularity = 7)),
        ("capacity", Box::new(|r| r.links = 65)),
        ("start_mdeg", Box::new(|r| r.start_mdeg[0] = 360_000)),
        ("base", Box::new(|r| r.base[0] = f64::NAN)),
    ];
    for (i, (what, edit)) in cases.iter().enumerate() {
        let out = pool
            .request(
                100 + i as u64,
                |r| {
                    convert::fill_request(r, &problem, Mode::Forward);
                    edit(r);
                },
                5,
                Duration::from_secs(2),
                Instant::now() + Duration::from_secs(4),
            )
            .unwrap();
        let PoolOutcome::Reply { reply, .. } = out else {
            panic!("{what}: {out:?}")
        };
        let reason = read_reason(&reply.reason, reply.reason_len);
        assert_eq!(reply.status, status::INVALID, "{what}: {reason}");
        assert!(reason.contains(what), "{what}: {reason}");
    }
    // Still serving after all of them.
    let out = request_figure4(&mut pool, 200, Duration::from_secs(2), Duration::from_secs(4));
    assert!(
        matches!(out, PoolOutcome::Reply { ref reply, .. } if reply.status == status::PLAN),
        "{out:?}"
    );
    assert_eq!(w.stop(Duration::from_secs(2)), Some(0));
    let log = d.log("worker0");
    assert_eq!(
        log.matches("invalid plan request dropped").count(),
        cases.len(),
        "{log}"
    );
}

/// The arm command sender and feedback receiver of a client.
fn arm_ports(
    bus: &Bus,
) -> (
    artic_runtime::bus::Sender<ArmCommand>,
    artic_runtime::bus::Receiver<ArmFeedback>,
) {
    let tx = bus
        .sender::<ArmCommand>(service::ARM_COMMAND, qos::ARM_COMMAND)
        .unwrap();
    let fb = bus
        .receiver::<ArmFeedback>(service::ARM_FEEDBACK, qos::ARM_FEEDBACK)
        .unwrap();
    (tx, fb)
}

/// Until the arm process subscribes (a zero-id probe, which it drops as invalid, reaches it).
/// Waits for the arm process: it subscribes to the commands, then publishes its
/// feedback — a feedback publisher means its command subscriber is there (the
/// camera simulator subscribes to the commands too, so a subscriber alone does not).
fn wait_for_arm(tx: &artic_runtime::bus::Sender<ArmCommand>, fb: &artic_runtime::bus::Receiver<ArmFeedback>) {
    eventually(Duration::from_secs(20), || {
        (tx.send_with(|c| c.command_id = 0).unwrap() > 0 && fb.senders() > 0).then_some(())
    })
    .expect("the arm subscribes");
}

fn command(id: u64, from: u16, to: u16) -> impl Fn(&mut ArmCommand) {
    move |c| {
        c.kind = command::EXECUTE;
        c.command_id = id;
        c.timeout_ms = 5000;
        c.action = ActionRecord {
            step: 1,
            link: 4,
            hold: 3,
            from_mdeg: u32::from(from) * 1000,
            to_mdeg: u32::from(to) * 1000,
            ..Default::default()
        };
    }
}

/// Waits for the final feedback (SUCCEEDED or FAILED) of `id`.
fn outcome(rx: &artic_runtime::bus::Receiver<ArmFeedback>, id: u64) -> ArmFeedback {
    eventually(Duration::from_secs(10), || {
        rx.wait(Duration::from_millis(20)).unwrap();
        while let Some(f) = rx.receive().unwrap() {
            check::arm_feedback(&f).expect("valid feedback");
            if f.command_id == id && (f.state == feedback::SUCCEEDED || f.state == feedback::FAILED) {
                return Some(*f);
            }
        }
        None
    })
    .unwrap_or_else(|| panic!("no final feedback for command {id}"))
}

#[test]
fn the_arm_moves_the_simulated_object_and_malformed_commands_are_dropped() {
    let d = Domain::new("arm");
    let _cam = d.spawn("artic-sim", "camera", &["camera", "--rate-hz", "100", "--ideal"]);
    let _arm = d.spawn(
        "artic-sim",
        "arm",
        &["arm", "--fault", "slip@2", "--fault", "refuse@3", "--fault", "stall@4"],
    );
    let bus = client(&d);
    let (tx, fb) = arm_ports(&bus);
    let poses = bus
        .receiver::<TagPoseFrame>(service::TAG_POSES, qos::TAG_POSES)
        .unwrap();
    let loaded = Settings::load(&artic_runtime::settings::default_path()).unwrap();
    let seen = |want: [u16; 5]| {
        eventually(Duration::from_secs(10), || {
            poses.wait(Duration::from_millis(20)).unwrap();
            let mut hit = None;
            while let Some(f) = poses.receive().unwrap() {
                let tags = check::frame(&f, &FrameLimits::new(5), monotonic_ns()).unwrap();
                if let Ok(p) = perceive(&tags, &loaded.object, 90, &Tolerances::default()) {
                    if p.angles == want {
                        hit = Some(());
                    }
                }
            }
            hit
        })
    };
    seen(FIG4_START).expect("the start configuration");
    // Wait until the arm is connected, then send malformed commands of each kind.
    wait_for_arm(&tx, &fb);
    let malformed: Vec<Edit<ArmCommand>> = vec![
        Box::new(|c| {
            command(51, 270, 0)(c);
            c.version = 3;
        }),
        Box::new(|c| {
            command(52, 270, 0)(c);
            c.action.link = 6;
        }),
        Box::new(|c| {
            command(53, 270, 0)(c);
            c.action.pivot = [f64::INFINITY, 0.0];
        }),
        Box::new(|c| {
            command(54, 270, 0)(c);
            c.kind = 7;
        }),
    ];
    for m in &malformed {
        tx.send_with(|c| m(c)).unwrap();
    }
    // Command 1 (valid): link 4 from 270° to 0°, forward: links 4 and 5 turn.
    tx.send_with(command(1, 270, 0)).unwrap();
    let done = outcome(&fb, 1);
    assert_eq!((done.state, done.achieved_deg), (feedback::SUCCEEDED, 90.0));
    seen([90, 180, 180, 0, 0]).expect("the camera shows the arm's rotation");
    // Command 2 slips halfway: the object is left between discrete states.
    tx.send_with(command(2, 0, 90)).unwrap();
    let slip = outcome(&fb, 2);
    assert_eq!((slip.state, slip.code), (feedback::FAILED, failure::SLIP));
    assert!((slip.achieved_deg - 45.0).abs() < 1e-6, "{}", slip.achieved_deg);
    // Command 3 is refused; command 4 stalls and runs into its timeout.
    tx.send_with(command(3, 45, 90)).unwrap();
    let refused = outcome(&fb, 3);
    assert_eq!(
        (refused.state, refused.code, refused.achieved_deg),
        (feedback::FAILED, failure::REFUSED, 0.0)
    );
    tx.send_with(|c| {
        command(4, 45, 90)(c);
        c.timeout_ms = 400;
    })
    .unwrap();
    let stalled = outcome(&fb, 4);
    assert_eq!((stalled.state, stalled.code), (feedback::FAILED, failure::TIMEOUT));
    assert!(read_reason(&stalled.reason, stalled.reason_len).contains("400 ms"));
    let log = d.log("arm");
    // The four malformed commands, each dropped with its reason (the arm answers
    // nothing for them: its log is where they show). The zero-id probes of
    // `wait_for_arm` are dropped too, as many as reached the arm before it was seen.
    let dropped = log
        .lines()
        .filter(|l| l.contains("invalid arm command dropped") && !l.contains("command_id: 0 is reserved"))
        .count();
    assert_eq!(dropped, 4, "{log}");
}

/// HOLD pauses a running motion where it is (the simulated object stops turning,
/// and the held time does not count against the timeout); RESUME finishes it.
#[test]
fn a_held_motion_stands_still_and_resumes_to_the_end() {
    let d = Domain::new("hold");
    let _cam = d.spawn("artic-sim", "camera", &["camera", "--rate-hz", "100", "--ideal"]);
    let _arm = d.spawn("artic-sim", "arm", &["arm"]);
    let bus = client(&d);
    let (tx, fb) = arm_ports(&bus);
    let poses = bus
        .receiver::<TagPoseFrame>(service::TAG_POSES, qos::TAG_POSES)
        .unwrap();
    // Link 4's yaw in each new frame.
    let yaws = |n: usize| -> Vec<f64> {
        let mut out = Vec::new();
        while out.len() < n {
            poses.wait(Duration::from_millis(20)).unwrap();
            while let Some(f) = poses.receive().unwrap() {
                let tags = check::frame(&f, &FrameLimits::new(5), monotonic_ns()).unwrap();
                out.push(tags[3].yaw_deg());
            }
        }
        out
    };
    wait_for_arm(&tx, &fb);
    // 0.9 s of motion (grasp, 90° at 180°/s, release) with a 1.2 s timeout.
    tx.send_with(|c| {
        command(1, 270, 0)(c);
        c.timeout_ms = 1200;
    })
    .unwrap();
    // Once link 4 is on its way (270° → 360°), hold.
    eventually(Duration::from_secs(10), || {
        yaws(1).into_iter().any(|y| (280.0..350.0).contains(&y)).then_some(())
    })
    .expect("link 4 turning");
    tx.send_with(|c| {
        c.kind = command::HOLD;
        c.command_id = 2;
    })
    .unwrap();
    // Frames in flight may still show motion; then 150 frames (1.5 s at 100 Hz, more
    // than the timeout) of a still link.
    let _ = yaws(5);
    let held = yaws(150);
    let (lo, hi) = held
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &y| (a.min(y), b.max(y)));
    assert!(hi - lo < 1e-6, "link 4 moved while held: {lo:.2}°..{hi:.2}°");
    assert!((280.0..350.0).contains(&lo), "held mid-turn: {lo:.2}°");
    assert!(fb.receive().unwrap().into_iter().all(|f| f.state != feedback::FAILED));
    tx.send_with(|c| {
        c.kind = command::RESUME;
        c.command_id = 3;
    })
    .unwrap();
    let done = outcome(&fb, 1);
    assert_eq!(
        (done.state, done.achieved_deg),
        (feedback::SUCCEEDED, 90.0),
        "{}",
        read_reason(&done.reason, done.reason_len)
    );
}

#[test]
fn a_past_deadline_is_answered_timeout_and_busy_is_reported() {
    let d = Domain::new("deadline");
    let _w = d.spawn("artic-solver", "worker0", &["serve", "--id", "0", "--delay-ms", "300"]);
    let bus = client(&d);
    let mut pool = Pool::new(&bus, 1).unwrap();
    wait_idle(&mut pool, 1);
    let c = bus.plan_client(0).unwrap();
    let problem = figure4();
    let pending = c
        .send_with(|r| {
            convert::fill_request(r, &problem, Mode::Forward);
            r.request_id = 5;
            r.deadline_ns = monotonic_ns() - 1;
        })
        .unwrap();
    // While it works (the injected delay), the worker says BUSY with this request.
    eventually(Duration::from_secs(5), || {
        pool.poll_status().unwrap();
        pool.workers
            .get(&0)
            .filter(|s| s.state == worker::BUSY && s.request_id == 5)
            .map(|_| ())
    })
    .expect("a BUSY status for request 5");
    let reply = eventually(Duration::from_secs(5), || pending.receive().unwrap()).expect("a reply");
    assert_eq!(
        reply.status,
        status::TIMEOUT,
        "{}",
        read_reason(&reply.reason, reply.reason_len)
    );
}

#[test]
fn sigterm_stops_every_process_cleanly_and_a_killed_ones_resources_are_reclaimed() {
    let d = Domain::new("shutdown");
    let bus = client(&d);
    let mut procs = vec![
        d.spawn("artic-sim", "camera", &["camera"]),
        d.spawn("artic-sim", "arm", &["arm"]),
        d.spawn("artic-solver", "worker0", &["serve", "--id", "0"]),
    ];
    eventually(Duration::from_secs(20), || (bus.nodes().unwrap().0 == 4).then_some(())).expect("three nodes and ours");
    for p in &mut procs {
        assert_eq!(
            p.stop(Duration::from_secs(2)),
            Some(0),
            "{}: {}",
            p.name,
            d.log(&p.name)
        );
    }
    assert_eq!(bus.nodes().unwrap(), (1, 0), "only our node is left");

    // SIGKILL leaves a dead node behind; the next process to start removes it.
    let rx = bus
        .receiver::<TagPoseFrame>(service::TAG_POSES, qos::TAG_POSES)
        .unwrap();
    let frame_from = |source: &str| {
        eventually(Duration::from_secs(20), || {
            rx.wait(Duration::from_millis(50)).unwrap();
            rx.receive().unwrap().map(|_| ())
        })
        .unwrap_or_else(|| panic!("no frames from {source}"))
    };
    let mut cam = d.spawn("artic-sim", "camera", &["camera"]);
    frame_from("the camera");
    cam.signal(libc::SIGKILL);
    assert_eq!(cam.wait_for(Duration::from_secs(2)), Some(128 + libc::SIGKILL));
    assert_eq!(bus.nodes().unwrap(), (1, 1), "a dead node");
    let _cam2 = d.spawn("artic-sim", "camera2", &["camera"]);
    frame_from("the restarted camera");
    assert_eq!(bus.nodes().unwrap(), (2, 0), "the new camera removed the dead node");
    assert!(d
        .log("camera2")
        .contains("removed the resources of dead iceoryx2 nodes"));
    drop(rx);
}

/// A clingo request is planned by clingo in a clingo build, and refused with the
/// reason otherwise — never silently answered by another backend.
#[test]
fn clingo_requests_use_clingo_or_say_why_not() {
    let d = Domain::new("clingo");
    let _w = d.spawn("artic-solver", "worker0", &["serve", "--id", "0"]);
    let bus = client(&d);
    let mut pool = Pool::new(&bus, 1).unwrap();
    wait_idle(&mut pool, 1);
    assert_eq!(pool.workers[&0].clingo, u8::from(cfg!(feature = "clingo")));
    let problem = figure4();
    let out = pool
        .request(
            1,
            |r| {
                convert::fill_request(r, &problem, Mode::Forward);
                r.backend = backend::CLINGO;
            },
            5,
            Duration::from_secs(20),
            Instant::now() + Duration::from_secs(25),
        )
        .unwrap();
    let PoolOutcome::Reply { reply, .. } = out else {
        panic!("{out:?}")
    };
    let reason = read_reason(&reply.reason, reply.reason_len);
    if cfg!(feature = "clingo") {
        assert_eq!(reply.status, status::PLAN, "{reason}");
        assert_eq!(reply.length, 4, "Figure 4's forward optimum");
    } else {
        assert_eq!(reply.status, status::ERROR);
        assert!(reason.contains("without clingo"), "{reason}");
    }
}

#[test]
fn the_arm_refuses_a_command_its_arms_cannot_reach_by_its_own_check() {
    // The arm checks every command with execution fields itself (independently of
    // the supervisor): reach along the arc, reach of the holding grasp, two arms.
    let d = Domain::new("arm-safety");
    let _arm = d.spawn("artic-sim", "arm", &["arm"]);
    let bus = client(&d);
    let (tx, fb) = arm_ports(&bus);
    wait_for_arm(&tx, &fb);
    let with_execution = |id: u64, grasp_turn: [f64; 2], arm_hold: u8, hold_at: [f64; 2]| {
        move |c: &mut ArmCommand| {
            command(id, 270, 0)(c);
            c.action.has_execution = 1;
            c.action.arm_turn = artic_protocol::protocol::arm::RIGHT;
            c.action.arm_hold = arm_hold;
            c.action.pivot = [0.5, 0.2];
            c.action.grasp_turn = grasp_turn;
            c.action.grasp_hold = hold_at;
        }
    };
    // Turning +90° about (0.5, 0.2) takes the right arm's grasp from (0.6, 0.2) up to
    // (0.5, 0.3): the left arm holds above it, at least the gripper spacing away.
    let hold_at = [0.40, 0.40];
    // Reachable: accepted and executed.
    tx.send_with(with_execution(
        1,
        [0.6, 0.2],
        artic_protocol::protocol::arm::LEFT,
        hold_at,
    ))
    .unwrap();
    assert_eq!(outcome(&fb, 1).state, feedback::SUCCEEDED);
    // The turning grasp 2.5 m out, one arm asked to hold and turn, and the right
    // gripper rising past the left one holding at y = 0.2: refused.
    for (id, grasp, hold, at) in [
        (2, [3.0, 0.2], artic_protocol::protocol::arm::LEFT, hold_at),
        (3, [0.6, 0.2], artic_protocol::protocol::arm::RIGHT, hold_at),
        (4, [0.6, 0.2], artic_protocol::protocol::arm::LEFT, [0.40, 0.2]),
    ] {
        tx.send_with(with_execution(id, grasp, hold, at)).unwrap();
        let f = outcome(&fb, id);
        let why = read_reason(&f.reason, f.reason_len);
        assert_eq!((f.state, f.code), (feedback::FAILED, failure::REFUSED), "{why}");
        assert!(why.starts_with("unsafe: "), "{why}");
    }
    let log = d.log("arm");
    assert_eq!(log.matches("unsafe command refused").count(), 3, "{log}");
}
