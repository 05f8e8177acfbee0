//! Who may join a running system (issue 7, security). iceoryx2 0.10 creates
//! every shared-memory segment and socket owner-only (0600) and makes a
//! service's static file read-only to its owner (0400) once complete; the only
//! other mode it offers (`dev_permissions`) opens everything to every user. So
//! a client joins by running as the service's user, not by group membership
//! (docs/reliability.md). Checked here with two real unprivileged users of the
//! machine (`daemon` and `nobody`), processes started as each. It needs root
//! (to start processes as those users): ignored by `cargo test`, run explicitly
//! (`cargo test -p artic-tests --test permissions -- --ignored`) by `.ci/run`,
//! and then it fails, not skips, when it is not root or a user is missing.

use std::ffi::CString;
use std::os::unix::fs::{MetadataExt, PermissionsExt};
use std::os::unix::process::CommandExt;

use artic_runtime::bus::{domain_files, remove_domain_files, DOMAIN_SEGMENT_SUFFIX, ROOT_ENV};
use artic_tests::{Domain, Proc};

fn user(name: &str) -> Option<(u32, u32)> {
    let c = CString::new(name).ok()?;
    // SAFETY: getpwnam returns a pointer to static storage or null; read at once.
    let pw = unsafe { libc::getpwnam(c.as_ptr()) };
    (!pw.is_null()).then(|| unsafe { ((*pw).pw_uid, (*pw).pw_gid) })
}

#[test]
#[ignore = "needs root: starts processes as the users daemon and nobody (run by .ci/run)"]
fn another_user_can_neither_subscribe_to_nor_publish_on_the_systems_services() {
    // SAFETY: geteuid has no preconditions.
    assert_eq!(
        unsafe { libc::geteuid() },
        0,
        "running processes as two other users needs root"
    );
    let (Some(owner), Some(other)) = (user("daemon"), user("nobody")) else {
        panic!("the users `daemon` and `nobody` must both exist");
    };
    let d = Domain::new("permissions");
    // A root directory for this domain's iceoryx2 files that both users may enter
    // (like /tmp: world-writable, sticky).
    let root = d.dir.join("iceoryx2");
    std::fs::create_dir_all(&root).unwrap();
    std::fs::set_permissions(&root, std::fs::Permissions::from_mode(0o1777)).unwrap();
    let as_user = |who: (u32, u32), bin: &str, log: &str, args: &[&str]| {
        let mut c = d.command(bin, log);
        c.env(ROOT_ENV, &root).uid(who.0).gid(who.1).args(args);
        c
    };
    let run = |mut c: std::process::Command| c.status().unwrap().code();
    let mut camera = as_user(owner, "artic-sim", "camera", &["camera", "--rate-hz", "50"]);
    let _camera = Proc::from_child(camera.spawn().unwrap(), "camera");

    // The owner's own user reads the stream: `artic poses` exits 0 only when
    // frames arrived (it waits up to 10 s for them), so this also shows that the
    // camera publishes before another user tries.
    let same = as_user(
        owner,
        "artic",
        "poses-owner",
        &["poses", "--frames", "5", "--seconds", "10"],
    );
    assert_eq!(run(same), Some(0), "{}", d.log("poses-owner"));
    // Another user can neither subscribe nor publish.
    let reader = as_user(
        other,
        "artic",
        "poses-other",
        &["poses", "--frames", "5", "--seconds", "3"],
    );
    assert_ne!(run(reader), Some(0), "{}", d.log("poses-other"));
    assert!(
        d.log("poses-other").contains("InsufficientPermissions"),
        "{}",
        d.log("poses-other")
    );
    let writer = as_user(other, "artic-sim", "camera-other", &["camera", "--frames", "10"]);
    assert_ne!(run(writer), Some(0), "{}", d.log("camera-other"));
    assert!(
        d.log("camera-other").contains("InsufficientPermissions"),
        "{}",
        d.log("camera-other")
    );

    // What is on disk: every segment of the domain 0600 and the owner's — except
    // iceoryx2's per-domain management segment, which it creates 0666 by design
    // (docs/reliability.md records this).
    let files = domain_files(&d.prefix);
    assert!(files.len() > 1);
    for f in files {
        let m = std::fs::metadata(format!("/dev/shm/{f}")).unwrap();
        let want = if f.ends_with(DOMAIN_SEGMENT_SUFFIX) {
            0o666
        } else {
            0o600
        };
        assert_eq!((m.uid(), m.mode() & 0o777), (owner.0, want), "/dev/shm/{f}");
    }
    let services: Vec<_> = std::fs::read_dir(root.join("services")).unwrap().flatten().collect();
    assert!(!services.is_empty());
    for e in services {
        let m = e.metadata().unwrap();
        assert_eq!((m.uid(), m.mode() & 0o777), (owner.0, 0o400), "{:?}", e.path());
    }
    drop(_camera);
    remove_domain_files(&d.prefix);
}
