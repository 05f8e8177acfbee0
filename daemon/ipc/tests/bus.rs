//! The bus in one process (two nodes, two threads): topics, plan request-response,
//! history for late subscribers. Multi-process tests live in tests/.

use std::time::Duration;

use artic_ipc::bus::Bus;
use artic_ipc::protocol::*;
use iceoryx2::prelude::ZeroCopySend;

fn prefix(test: &str) -> String {
    format!("artic_t{}_{test}_", std::process::id())
}

/// Removes the domain's persistent iceoryx2 management segment when the test ends
/// (declared first, so it drops after every port and node).
struct Cleanup(String);

impl Drop for Cleanup {
    fn drop(&mut self) {
        artic_ipc::bus::remove_domain_files(&self.0);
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
    // Our type under the right name, but a peer writing version 2: the version check drops it.
    let tx = bus.sender::<TagPoseFrame>(service::TAG_POSES, qos::TAG_POSES).unwrap();
    let rx = bus
        .receiver::<TagPoseFrame>(service::TAG_POSES, qos::TAG_POSES)
        .unwrap();
    tx.send_with(|f| f.version = 2).unwrap();
    let f = rx.receive().unwrap().unwrap();
    let e = artic_ipc::check::frame(&f, &artic_ipc::check::FrameLimits::new(5), f.capture_time_ns).unwrap_err();
    assert_eq!(e.kind(), artic_ipc::check::RejectKind::Version);
}
