//! Faults on the real processes (issue 7, first part): the arm, the camera or
//! articd itself killed with SIGKILL mid-episode. Each test names the state the
//! supervisor must be in, and the goal is still reached after recovery.

use std::time::Duration;

use artic_ipc::bus::Bus;
use artic_ipc::protocol::{qos, service, SupervisorStatus};
use artic_tests::{config_dir, eventually, Domain, Proc};

/// Settings with a slow grasp (1 s), so a kill right after `Executing` starts
/// hits the arm before it has turned anything.
fn settings(d: &Domain) -> String {
    let dir = config_dir().display().to_string();
    let text = std::fs::read_to_string(config_dir().join("artic.toml"))
        .unwrap()
        .replace("\"objects/", &format!("\"{dir}/objects/"))
        .replace("\"cells/", &format!("\"{dir}/cells/"))
        .replace("\"kb/", &format!("\"{dir}/kb/"))
        .replace("grasp_s = 0.2", "grasp_s = 1.0");
    let p = d.dir.join("artic.toml");
    std::fs::write(&p, text).unwrap();
    p.to_string_lossy().into_owned()
}

struct System<'a> {
    d: &'a Domain,
    cfg: String,
    procs: Vec<Proc>,
    status: artic_ipc::bus::Receiver<SupervisorStatus>,
    _bus: Bus,
}

impl<'a> System<'a> {
    fn start(d: &'a Domain) -> Self {
        let cfg = settings(d);
        let procs = vec![
            d.spawn("artic-sim", "camera", &["--config", &cfg, "camera"]),
            d.spawn("artic-sim", "arm", &["--config", &cfg, "arm"]),
            d.spawn("artic-solver", "worker0", &["serve", "--id", "0", "--config", &cfg]),
            d.spawn("artic-solver", "worker1", &["serve", "--id", "1", "--config", &cfg]),
            d.spawn("articd", "articd", &["--config", &cfg]),
        ];
        let bus = Bus::with_prefix("faults-test", Some(&d.prefix)).unwrap();
        let status = bus
            .receiver::<SupervisorStatus>(service::SUPERVISOR_STATUS, qos::SUPERVISOR_STATUS)
            .unwrap();
        Self {
            d,
            cfg,
            procs,
            status,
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
        eventually(timeout, || {
            self.status.wait(Duration::from_millis(20)).unwrap();
            let mut hit = None;
            while let Some(s) = self.status.receive().unwrap() {
                if s.state == code {
                    hit = Some(*s);
                }
            }
            hit
        })
        .unwrap_or_else(|| panic!("never in state {code}:\n{}", self.d.log("articd")))
    }
}

const EXECUTING: u8 = 5;
const GOAL_REACHED: u8 = 7;
const PAUSED: u8 = 8;
const FAULTED: u8 = 9;

#[test]
fn the_arm_killed_mid_action_faults_then_recovers_when_it_is_back() {
    let d = Domain::new("kill-arm");
    let mut s = System::start(&d);
    s.wait_state(EXECUTING, Duration::from_secs(30));
    s.kill("arm");
    s.wait_state(FAULTED, Duration::from_secs(5));
    assert!(
        d.log("articd").contains("the arm process disconnected"),
        "{}",
        d.log("articd")
    );
    s.restart("arm", "artic-sim", &["arm"]);
    s.wait_state(GOAL_REACHED, Duration::from_secs(60));
    assert!(d.log("articd").contains("the arm process is back: re-perceiving"));
}

#[test]
fn the_camera_killed_pauses_then_recovers_when_it_is_back() {
    let d = Domain::new("kill-camera");
    let mut s = System::start(&d);
    s.wait_state(EXECUTING, Duration::from_secs(30));
    s.kill("camera");
    let paused = s.wait_state(PAUSED, Duration::from_secs(5));
    assert_eq!(paused.steps, 0, "the plan is dropped when paused");
    assert!(
        d.log("articd").contains("no valid tag poses for"),
        "{}",
        d.log("articd")
    );
    // A restarted camera simulates the object afresh (from the KB's start): the
    // supervisor plans from whatever it perceives.
    s.restart("camera", "artic-sim", &["camera"]);
    s.wait_state(GOAL_REACHED, Duration::from_secs(60));
    assert!(d.log("articd").contains("tag poses are back: re-perceiving"));
}

#[test]
fn articd_killed_and_restarted_carries_on_from_the_perceived_state() {
    let d = Domain::new("kill-articd");
    let mut s = System::start(&d);
    s.wait_state(EXECUTING, Duration::from_secs(30));
    s.kill("articd");
    s.restart("articd", "articd", &[]);
    let log2 = || d.log("articd-2");
    s.wait_state(GOAL_REACHED, Duration::from_secs(60));
    // It removed the dead articd's iceoryx2 resources, and planned from what it saw
    // (a new plan from request 1), not from the old one.
    assert!(
        log2().contains("removed the resources of dead iceoryx2 nodes"),
        "{}",
        log2()
    );
    assert!(
        log2().contains("a stable configuration; plan requested for"),
        "{}",
        log2()
    );
}
