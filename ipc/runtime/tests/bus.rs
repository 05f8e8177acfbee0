//! The bus in one process (two nodes, two threads): topics, plan request-response,
//! history for late subscribers. Multi-process tests live in tests/.

use std::time::Duration;

use artic_protocol::protocol::*;
use artic_runtime::bus::Bus;
use iceoryx2::prelude::ZeroCopySend;

fn prefix(test: &str) -> String {
    format!("artic_t{}_{test}_", std::process::id())
}

/// Removes the domain's persistent iceoryx2 management segment when the test ends
/// (declared first, so it drops after every port and node).
struct Cleanup(String);

impl Drop for Cleanup {
    fn drop(&mut self) {
        artic_runtime::bus::remove_domain_files(&self.0);
    }
}

#[test]
fn a_frame_arrives_zero_copy_and_history_reaches_late_subscribers() {
    let p = prefix("frame");
    let _c = Cleanup(p.clone());
    let bus = Bus::with_prefix("cam", Some(&p)).unwrap();
    let tx = bus.sender::<TagPoseFrame>(service::TAG_POSES, qos::TAG_POSES).unwrap();
    let rx = bus
        .receiver::<TagPoseFrame>(service::TAG_POSES, qos::TAG_POSES)
        .unwrap();
    tx.send_with(|f| {
        f.sequence = 7;
        f.count = 1;
        f.tags[0].link = 3;
    })
    .unwrap();
    rx.wait(Duration::from_millis(100)).unwrap();
    let s = rx.receive().unwrap().expect("a sample");
    assert_eq!(
        (s.sequence, s.count, s.tags[0].link, s.version),
        (7, 1, 3, PROTOCOL_VERSION)
    );
    drop(s);
    assert!(rx.receive().unwrap().is_none());

    // A subscriber that connects later gets the last frame (history 1).
    let late = bus
        .receiver::<TagPoseFrame>(service::TAG_POSES, qos::TAG_POSES)
        .unwrap();
    tx.update_connections().unwrap();
    assert_eq!(late.receive().unwrap().map(|s| s.sequence), Some(7));
}

#[test]
fn a_plan_request_is_answered_across_threads() {
    let p = prefix("plan");
    let _c = Cleanup(p.clone());
    let p2 = p.clone();
    let (ready_tx, ready_rx) = std::sync::mpsc::channel();
    let server = std::thread::spawn(move || {
        let bus = Bus::with_prefix("worker", Some(&p2)).unwrap();
        let srv = bus.plan_server(0).unwrap();
        ready_tx.send(()).unwrap();
        for _ in 0..100 {
            srv.wait(Duration::from_millis(50)).unwrap();
            if let Some(req) = srv.receive().unwrap() {
                let id = req.request_id;
                srv.reply_with(&req, |r| {
                    r.status = status::NO_PLAN;
                    r.request_id = id;
                    r.worker_id = 0;
                })
                .unwrap();
                return id;
            }
        }
        panic!("no request arrived");
    });
    ready_rx.recv().unwrap();
    let bus = Bus::with_prefix("client", Some(&p)).unwrap();
    let client = bus.plan_client(0).unwrap();
    let pending = client.send_with(|r| r.request_id = 42).unwrap();
    let mut reply = None;
    for _ in 0..100 {
        client.wait(Duration::from_millis(50)).unwrap();
        if let Some(r) = pending.receive().unwrap() {
            reply = Some(r);
            break;
        }
    }
    let reply = reply.expect("a reply");
    assert_eq!((reply.request_id, reply.status), (42, status::NO_PLAN));
    assert_eq!(server.join().unwrap(), 42);
}

#[test]
fn requests_without_a_worker_fail_at_once() {
    let _c = Cleanup(prefix("none"));
    let bus = Bus::with_prefix("lonely", Some(&prefix("none"))).unwrap();
    let client = bus.plan_client(3).unwrap();
    let e = client.send_with(|r| r.request_id = 1).err().expect("no worker");
    assert!(e.to_string().contains("no worker"), "{e}");
}

/// A payload that claims our type name with another layout.
#[derive(Debug, Default, ZeroCopySend)]
#[type_name("artic.TagPoseFrame.v1")]
#[repr(C)]
struct Impostor {
    version: u32,
    count: u32,
}

#[test]
fn a_foreign_type_on_our_service_name_is_refused_by_iceoryx2() {
    use iceoryx2::prelude::*;
    use iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenOrCreateError;
    let p = prefix("foreign");
    let _c = Cleanup(p.clone());
    let bus = Bus::with_prefix("ours", Some(&p)).unwrap();
    let _rx = bus
        .receiver::<TagPoseFrame>(service::TAG_POSES, qos::TAG_POSES)
        .unwrap();
    let name = ServiceName::new(service::TAG_POSES).unwrap();
    let open = |r: Result<(), PublishSubscribeOpenOrCreateError>| format!("{:?}", r.expect_err("refused"));
    let wrong_type = bus
        .node()
        .service_builder(&name)
        .publish_subscribe::<u64>()
        .open_or_create();
    assert!(open(wrong_type.map(|_| ())).contains("IncompatibleTypes"));
    let wrong_layout = bus
        .node()
        .service_builder(&name)
        .publish_subscribe::<Impostor>()
        .open_or_create();
    assert!(open(wrong_layout.map(|_| ())).contains("IncompatibleTypes"));
    // Our type under the right name, but a peer writing version 1: the version check drops it.
    let tx = bus.sender::<TagPoseFrame>(service::TAG_POSES, qos::TAG_POSES).unwrap();
    let rx = bus
        .receiver::<TagPoseFrame>(service::TAG_POSES, qos::TAG_POSES)
        .unwrap();
    tx.send_with(|f| f.version = 1).unwrap();
    let f = rx.receive().unwrap().unwrap();
    let e =
        artic_protocol::check::frame(&f, &artic_protocol::check::FrameLimits::new(5), f.capture_time_ns).unwrap_err();
    assert_eq!(e.kind(), artic_protocol::check::RejectKind::Version);
}

// A process SIGKILLed while iceoryx2 creates a segment leaves it unfinished.
// iceoryx2 0.10's creation order (iceoryx2-cal `dynamic_storage/posix_shared_memory.rs`,
// iceoryx2 `service/builder/mod.rs`): a segment is made empty and write-only, then
// sized, initialised and made readable; a service's static description is written
// and made read-only before its dynamic segment is made. The tests below rebuild the
// state each kill point leaves — a kill cannot be aimed at a microsecond window.

const SHM: &str = "/dev/shm";

/// Runs `f` on a thread of its own and waits at most `limit`: a hang fails the test.
fn within<T: Send + 'static>(limit: Duration, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    rx.recv_timeout(limit)
        .unwrap_or_else(|_| panic!("still waiting after {limit:?}: it hangs"))
}

/// Leaves `path` as a creator killed after making it (`empty`) or after sizing it
/// (not `empty`) leaves it, `age` ago.
fn unfinish(path: &std::path::Path, empty: bool, age: Duration) {
    use std::os::unix::fs::PermissionsExt;
    let f = std::fs::OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(false)
        .open(path)
        .unwrap();
    if empty {
        f.set_len(0).unwrap();
    } else {
        // Sized and zeroed: the version word iceoryx2 sets last is still 0.
        let len = f.metadata().unwrap().len().max(16);
        f.set_len(0).unwrap();
        f.set_len(len).unwrap();
    }
    f.set_permissions(std::fs::Permissions::from_mode(0o200)).unwrap();
    f.set_modified(std::time::SystemTime::now() - age).unwrap();
}

fn is_finished(path: &std::path::Path) -> bool {
    use std::os::unix::fs::PermissionsExt;
    let m = std::fs::metadata(path).unwrap();
    m.len() > 0 && m.permissions().mode() & 0o400 != 0
}

#[test]
fn a_node_counter_its_creator_never_finished_does_not_block_the_domain() {
    let old = Duration::from_secs(10);
    for (case, empty, age) in [
        ("empty", true, old),
        ("unreadable", false, old),
        ("young", true, Duration::ZERO),
    ] {
        let p = prefix(&format!("counter_{case}"));
        let _c = Cleanup(p.clone());
        drop(Bus::with_prefix("first", Some(&p)).unwrap());
        let counter = artic_runtime::bus::domain_files(&p)
            .into_iter()
            .find(|f| f.ends_with(artic_runtime::bus::DOMAIN_SEGMENT_SUFFIX))
            .expect("the domain's node counter segment");
        let path = std::path::Path::new(SHM).join(counter);
        unfinish(&path, empty, age);
        let p2 = p.clone();
        let created = within(Duration::from_secs(10), move || {
            Bus::with_prefix("second", Some(&p2)).map(|b| b.nodes().unwrap())
        });
        assert_eq!(created.unwrap_or_else(|e| panic!("{case}: {e}")), (1, 0), "{case}");
        assert!(is_finished(&path), "{case}: the counter segment is whole again");
    }
}

#[test]
fn a_service_its_creator_never_finished_is_removed_and_made_again() {
    use std::os::unix::fs::PermissionsExt;
    let service_dir = iceoryx2::config::Config::global_config()
        .global
        .service_dir()
        .to_string();
    // Killed while writing the description (still writable, no dynamic segment);
    // after it, before the dynamic segment was made (None) or while making it (Some(empty)).
    let cases = [
        ("writing", true, None),
        ("none", false, None),
        ("empty", false, Some(true)),
        ("unreadable", false, Some(false)),
    ];
    for (case, writing, dynamic) in cases {
        let p = prefix(&format!("service_{case}"));
        let _c = Cleanup(p.clone());
        let (statics, dynamics) = {
            let bus = Bus::with_prefix("creator", Some(&p)).unwrap();
            let _tx = bus.sender::<TagPoseFrame>(service::TAG_POSES, qos::TAG_POSES).unwrap();
            let statics: Vec<_> = std::fs::read_dir(&service_dir)
                .unwrap()
                .flatten()
                .filter(|e| e.file_name().to_string_lossy().starts_with(&p))
                .map(|e| {
                    (
                        e.path(),
                        std::fs::read(e.path()).unwrap(),
                        e.metadata().unwrap().permissions(),
                    )
                })
                .collect();
            let dynamics: Vec<_> = artic_runtime::bus::domain_files(&p)
                .into_iter()
                .filter(|f| f.ends_with(".dynamic"))
                .collect();
            (statics, dynamics)
            // The last port goes: iceoryx2 removes both services (data and event).
        };
        assert_eq!(statics.len(), 2, "{case}: the topic and its event service");
        assert!(!dynamics.is_empty(), "{case}");
        for (path, bytes, perm) in &statics {
            assert!(perm.mode() & 0o200 == 0, "{case}: a finished description is read-only");
            std::fs::write(path, bytes).unwrap();
            if writing {
                let f = std::fs::File::options().write(true).open(path).unwrap();
                f.set_permissions(std::fs::Permissions::from_mode(0o600)).unwrap();
                // Killed just now: still young when the next process starts, and
                // older than the creation timeout once opening it has waited that long.
                f.set_modified(std::time::SystemTime::now()).unwrap();
            } else {
                std::fs::set_permissions(path, perm.clone()).unwrap();
            }
        }
        if let Some(empty) = dynamic {
            for d in &dynamics {
                unfinish(&std::path::Path::new(SHM).join(d), empty, Duration::from_secs(10));
            }
        }
        let p2 = p.clone();
        let sequence = within(Duration::from_secs(30), move || {
            let bus = Bus::with_prefix("next", Some(&p2))?;
            let tx = bus.sender::<TagPoseFrame>(service::TAG_POSES, qos::TAG_POSES)?;
            let rx = bus.receiver::<TagPoseFrame>(service::TAG_POSES, qos::TAG_POSES)?;
            tx.send_with(|f| f.sequence = 9)?;
            rx.wait(Duration::from_millis(100))?;
            Ok::<_, artic_runtime::bus::BusError>(rx.receive()?.map(|s| s.sequence))
        });
        assert_eq!(sequence.unwrap_or_else(|e| panic!("{case}: {e}")), Some(9), "{case}");
    }
}

/// A wait whose time is already up returns at once: iceoryx2's IPC events take
/// a timeout under a microsecond as none at all (a zero `SO_RCVTIMEO`), and a
/// process that ran late (its deadline passed, the time left zero) blocked
/// until the next notification — the arm froze mid-motion, the camera
/// simulator stopped publishing. Nobody notifies here: without the bus's own
/// guard these waits never return.
#[test]
fn a_wait_with_no_time_left_does_not_block() {
    let p = prefix("zero-wait");
    let _c = Cleanup(p.clone());
    within(Duration::from_secs(30), move || {
        let bus = Bus::with_prefix("late", Some(&p)).unwrap();
        let _tx = bus.sender::<TagPoseFrame>(service::TAG_POSES, qos::TAG_POSES).unwrap();
        let rx = bus
            .receiver::<TagPoseFrame>(service::TAG_POSES, qos::TAG_POSES)
            .unwrap();
        for t in [Duration::ZERO, Duration::from_nanos(1), Duration::from_nanos(999)] {
            rx.wait(t).unwrap();
        }
        // A microsecond is a real timeout: it passes with nothing received.
        rx.wait(Duration::from_micros(1)).unwrap();
        assert!(rx.receive().unwrap().is_none());
    });
}
