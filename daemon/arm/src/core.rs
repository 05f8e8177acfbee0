//! The arm process's decisions, pure: commands and the time in, feedback and
//! rotation increments out ([`ArmCore`]). No I/O and no clock: every time
//! arrives as an argument (CLOCK_MONOTONIC ns), so it is tested without
//! processes (below, and the property test against a model of docs/ipc.md's
//! arm contract). [`crate::process::run`] is the I/O around it.
//!
//! The rules (docs/ipc.md, "Arm commands"):
//! - one motion at a time: an EXECUTE while one runs is refused ("busy");
//! - the arm's own safety check ([`safety_problem`]) before anything moves: a
//!   command that fails it is refused ("unsafe: …") and the driver never sees it;
//! - ACCEPTED when the driver starts it, PROGRESS at most every feedback period,
//!   then one SUCCEEDED or FAILED (with a code and reason) per accepted command;
//! - STOP ends the running motion at once (the driver is stopped in the same
//!   call, FAILED/STOPPED reported, nothing stepped after it);
//! - HOLD pauses it where it is (the driver is not stepped, the time-out is
//!   paused) until RESUME or STOP; both are ignored without a motion;
//! - a motion past its `timeout_ms` (held time excluded) is stopped, FAILED/TIMEOUT.

use artic_protocol::check::{self, DropCounters, Reject};
use artic_protocol::convert;
use artic_protocol::protocol::{command, failure, feedback, ArmCommand};
use artic_solver::geometry::Cell;
use artic_solver::model::Side;

use crate::{signed_delta, Action, ArmDriver, Step};

/// How often a running motion is stepped, ns: the driver's control period as
/// the process sees it (a STOP or HOLD is acted on within it).
pub const STEP_NS: u64 = 5_000_000;

/// One feedback message to send (the process stamps its time).
#[derive(Clone, Debug, PartialEq)]
pub struct Feedback {
    pub command_id: u64,
    /// [`feedback`] state.
    pub state: u8,
    /// [`failure`] code (`NONE` unless FAILED).
    pub code: u8,
    pub progress: f64,
    pub achieved_deg: f64,
    pub reason: String,
}

/// What the core asks the process to do.
#[derive(Clone, Debug, PartialEq)]
pub enum Output {
    Feedback(Feedback),
    /// A rotation increment of the running command's links (for the simulator's
    /// object-motion service).
    Rotated {
        command_id: u64,
        link: u16,
        side: Side,
        deg: f64,
    },
}

#[derive(Clone, Debug)]
struct Running {
    command_id: u64,
    /// The action's signed rotation (what the driver claims on success).
    total: f64,
    /// When it started, moved on by every held interval (so `now − started` is
    /// the time it has been allowed to move).
    started_ns: u64,
    timeout_ns: u64,
    achieved: f64,
    last_feedback_ns: u64,
    last_step_ns: u64,
    /// Held (HOLD) since: the driver is not stepped, and the time-out is paused.
    held_since_ns: Option<u64>,
}

/// The arm process's state and rules, with the time as an argument.
pub struct ArmCore {
    links: usize,
    cell: Cell,
    feedback_period_ns: u64,
    running: Option<Running>,
    /// Commands by what the protocol check made of them.
    pub counters: DropCounters,
    /// EXECUTE commands refused by the safety check.
    pub unsafe_refused: u64,
}

impl ArmCore {
    /// An idle arm for an object of `links` links in `cell`, reporting
    /// progress at most `feedback_hz` times a second.
    pub fn new(links: usize, cell: Cell, feedback_hz: f64) -> Self {
        Self {
            links,
            cell,
            feedback_period_ns: (1e9 / feedback_hz) as u64,
            running: None,
            counters: DropCounters::default(),
            unsafe_refused: 0,
        }
    }

    /// Whether a motion runs (held or not).
    pub fn busy(&self) -> bool {
        self.running.is_some()
    }

    /// The running command, if any.
    pub fn running(&self) -> Option<u64> {
        self.running.as_ref().map(|r| r.command_id)
    }

    /// When the core next wants [`Self::tick`]: the next control step of a
    /// running, unheld motion; `None` while idle or held (only a command wakes it).
    pub fn poll_timeout(&self) -> Option<u64> {
        self.running
            .as_ref()
            .filter(|r| r.held_since_ns.is_none())
            .map(|r| r.last_step_ns + STEP_NS)
    }

    /// One command received at `now_ns`. `Err`: the protocol check dropped it
    /// (counted; nothing else happens).
    pub fn command(
        &mut self,
        cmd: &ArmCommand,
        now_ns: u64,
        driver: &mut dyn ArmDriver,
        out: &mut Vec<Output>,
    ) -> Result<(), Reject> {
        self.counters.record(check::arm_command(cmd, self.links))?;
        match cmd.kind {
            command::HOLD => {
                if let Some(r) = self.running.as_mut().filter(|r| r.held_since_ns.is_none()) {
                    r.held_since_ns = Some(now_ns);
                    tracing::info!(command = r.command_id, "held");
                }
            }
            command::RESUME => {
                if let Some(r) = self.running.as_mut() {
                    if let Some(since) = r.held_since_ns.take() {
                        // The held time does not count against the command's time-out.
                        let held = now_ns.saturating_sub(since);
                        r.started_ns += held;
                        r.last_step_ns = now_ns;
                        tracing::info!(command = r.command_id, held_ms = held / 1_000_000, "resumed");
                    }
                }
            }
            command::STOP => {
                if let Some(r) = self.running.take() {
                    let achieved = driver.stop();
                    tracing::info!(command = r.command_id, achieved_deg = achieved, "stopped");
                    out.push(failed(
                        r.command_id,
                        failure::STOPPED,
                        0.0,
                        achieved,
                        "stopped by a STOP command",
                    ));
                }
            }
            _ => self.execute(cmd, now_ns, driver, out),
        }
        Ok(())
    }

    fn execute(&mut self, cmd: &ArmCommand, now_ns: u64, driver: &mut dyn ArmDriver, out: &mut Vec<Output>) {
        let id = cmd.command_id;
        if self.running.is_some() {
            out.push(failed(id, failure::REFUSED, 0.0, 0.0, "busy with another command"));
            return;
        }
        let action = convert::action(&cmd.action);
        if let Some(why) = safety_problem(&self.cell, &action) {
            self.unsafe_refused += 1;
            tracing::error!(command = id, unsafe_refused = self.unsafe_refused, reason = %why, "unsafe command refused");
            out.push(failed(id, failure::REFUSED, 0.0, 0.0, &format!("unsafe: {why}")));
            return;
        }
        if let Err(why) = driver.start(&action) {
            tracing::warn!(command = id, reason = %why, "refused");
            out.push(failed(id, failure::REFUSED, 0.0, 0.0, &why));
            return;
        }
        tracing::info!(command = id, step = cmd.action.step, link = cmd.action.link, from = %action.from, to = %action.to, "executing");
        out.push(Output::Feedback(Feedback {
            command_id: id,
            state: feedback::ACCEPTED,
            code: failure::NONE,
            progress: 0.0,
            achieved_deg: 0.0,
            reason: String::new(),
        }));
        self.running = Some(Running {
            command_id: id,
            total: signed_delta(&action),
            started_ns: now_ns,
            timeout_ns: u64::from(cmd.timeout_ms) * 1_000_000,
            achieved: 0.0,
            last_feedback_ns: now_ns,
            last_step_ns: now_ns,
            held_since_ns: None,
        });
    }

    /// Steps a running, unheld motion by the time since its last step.
    pub fn tick(&mut self, now_ns: u64, driver: &mut dyn ArmDriver, out: &mut Vec<Output>) {
        let Some(r) = self.running.as_mut() else { return };
        if r.held_since_ns.is_some() {
            return;
        }
        let dt = now_ns.saturating_sub(r.last_step_ns) as f64 * 1e-9;
        r.last_step_ns = now_ns;
        let id = r.command_id;
        let mut applied = 0.0;
        let step = driver.step(dt, &mut |link, side, deg| {
            applied += deg;
            out.push(Output::Rotated {
                command_id: id,
                link,
                side,
                deg,
            });
        });
        r.achieved += applied;
        match step {
            Step::Moving { progress } => {
                if now_ns.saturating_sub(r.started_ns) > r.timeout_ns {
                    driver.stop();
                    let reason = format!("not finished within {} ms", r.timeout_ns / 1_000_000);
                    tracing::warn!(command = id, %reason, "timeout");
                    out.push(failed(id, failure::TIMEOUT, progress, r.achieved, &reason));
                    self.running = None;
                } else if now_ns.saturating_sub(r.last_feedback_ns) >= self.feedback_period_ns {
                    out.push(Output::Feedback(Feedback {
                        command_id: id,
                        state: feedback::PROGRESS,
                        code: failure::NONE,
                        progress,
                        achieved_deg: r.achieved,
                        reason: String::new(),
                    }));
                    r.last_feedback_ns = now_ns;
                }
            }
            Step::Done => {
                tracing::info!(command = id, "succeeded");
                out.push(Output::Feedback(Feedback {
                    command_id: id,
                    state: feedback::SUCCEEDED,
                    code: failure::NONE,
                    progress: 1.0,
                    achieved_deg: r.total,
                    reason: String::new(),
                }));
                self.running = None;
            }
            Step::Failed {
                failure,
                reason,
                achieved_deg,
            } => {
                tracing::warn!(command = id, ?failure, %reason, "failed");
                out.push(failed(id, failure.code(), 0.0, achieved_deg, &reason));
                self.running = None;
            }
        }
    }

    /// The process is shutting down: a running motion is stopped and reported.
    pub fn shutdown(&mut self, driver: &mut dyn ArmDriver, out: &mut Vec<Output>) {
        if let Some(r) = self.running.take() {
            let achieved = driver.stop();
            out.push(failed(
                r.command_id,
                failure::STOPPED,
                0.0,
                achieved,
                "arm process shutting down",
            ));
        }
    }
}

fn failed(command_id: u64, code: u8, progress: f64, achieved_deg: f64, reason: &str) -> Output {
    Output::Feedback(Feedback {
        command_id,
        state: feedback::FAILED,
        code,
        progress,
        achieved_deg,
        reason: reason.to_string(),
    })
}

/// The arm's own check of a command, independent of the supervisor: with
/// execution fields, the named arms must reach their grasps (the turning one
/// all along the arc about the pivot) and be two different arms.
/// (`artic_solver::geometry::arms_problem`; the action alone suffices; an action
/// without execution fields has no pivot and is not checked.)
pub fn safety_problem(cell: &Cell, a: &Action) -> Option<String> {
    let pivot = a.pivot?;
    let delta = signed_delta(a).to_radians();
    artic_solver::geometry::arms_problem(
        cell,
        a.arm_turn.zip(a.grasp_turn),
        a.arm_hold.zip(a.grasp_hold),
        pivot,
        delta,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use artic_protocol::protocol::ActionRecord;
    use artic_solver::model::ArmSide;

    /// A driver that turns at `speed` °/s and records what it was asked.
    #[derive(Default)]
    struct TestArm {
        speed: f64,
        /// Target rotation and rotation so far of the running action.
        running: Option<(f64, f64)>,
        /// Fails (slip) once this many degrees are turned.
        slip_at: Option<f64>,
        starts: usize,
        /// `start` while an action was running: two motions at once.
        started_while_busy: usize,
        /// `step` with no action running.
        stepped_idle: usize,
        stops: usize,
    }

    impl ArmDriver for TestArm {
        fn start(&mut self, a: &Action) -> Result<(), String> {
            self.starts += 1;
            if self.running.is_some() {
                self.started_while_busy += 1;
            }
            self.running = Some((signed_delta(a), 0.0));
            Ok(())
        }
        fn step(&mut self, dt: f64, rotated: &mut dyn FnMut(u16, Side, f64)) -> Step {
            let Some((total, done)) = self.running.as_mut() else {
                self.stepped_idle += 1;
                return Step::Done;
            };
            let left = *total - *done;
            let d = left.signum() * (self.speed * dt).min(left.abs());
            *done += d;
            rotated(2, Side::Forward, d);
            if self.slip_at.is_some_and(|s| done.abs() >= s) {
                let achieved = *done;
                self.running = None;
                return Step::Failed {
                    failure: crate::Failure::Slip,
                    reason: "slipped".into(),
                    achieved_deg: achieved,
                };
            }
            if (*total - *done).abs() < 1e-9 {
                self.running = None;
                return Step::Done;
            }
            Step::Moving {
                progress: *done / *total,
            }
        }
        fn stop(&mut self) -> f64 {
            self.stops += 1;
            self.running.take().map_or(0.0, |(_, d)| d)
        }
        fn busy(&self) -> bool {
            self.running.is_some()
        }
    }

    /// The shipped Baxter cell.
    fn cell() -> Cell {
        Cell::load(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/cells/baxter.toml")).unwrap()
    }

    /// Link 2 turned −90° about (0.7, 0.1), held by the left arm on link 1, turned
    /// by the right arm (below it all along); `reach` places the turning grasp
    /// that far from the pivot (2 m: beyond both arms).
    fn action(reach: f64) -> ActionRecord {
        convert::record(&Action {
            step: 1,
            link: 2,
            hold: 1,
            from: 0.into(),
            to: 270.into(),
            arm_hold: Some(ArmSide::Left),
            arm_turn: Some(ArmSide::Right),
            grasp_hold: Some([0.7, 0.15]),
            grasp_turn: Some([0.7 + reach, 0.1]),
            pivot: Some([0.7, 0.1]),
            merged: None,
        })
    }

    fn cmd(kind: u8, id: u64, reach: f64, timeout_ms: u32) -> ArmCommand {
        ArmCommand {
            kind,
            command_id: id,
            timeout_ms,
            action: action(reach),
            ..Default::default()
        }
    }

    fn feedback_of(out: &[Output]) -> Vec<(u64, u8, u8)> {
        out.iter()
            .filter_map(|o| match o {
                Output::Feedback(f) => Some((f.command_id, f.state, f.code)),
                Output::Rotated { .. } => None,
            })
            .collect()
    }

    const MS: u64 = 1_000_000;

    #[test]
    fn a_command_runs_to_success_with_progress_at_the_feedback_rate() {
        let mut core = ArmCore::new(3, cell(), 50.0);
        let mut arm = TestArm {
            speed: 180.0,
            ..Default::default()
        };
        let mut out = Vec::new();
        core.command(&cmd(command::EXECUTE, 7, 0.1, 10_000), 0, &mut arm, &mut out)
            .unwrap();
        assert_eq!(feedback_of(&out), [(7, feedback::ACCEPTED, failure::NONE)]);
        let mut t = 0;
        while core.busy() {
            t = core.poll_timeout().expect("a running motion wants steps");
            core.tick(t, &mut arm, &mut out);
        }
        // 90° at 180°/s: 0.5 s, in 5 ms steps; PROGRESS every 20 ms.
        assert_eq!(t, 500 * MS);
        let fb = feedback_of(&out);
        assert_eq!(fb.last(), Some(&(7, feedback::SUCCEEDED, failure::NONE)));
        let progress = fb.iter().filter(|f| f.1 == feedback::PROGRESS).count();
        assert_eq!(progress, 24, "{fb:?}");
        let turned: f64 = out
            .iter()
            .map(|o| match o {
                Output::Rotated { deg, .. } => *deg,
                Output::Feedback(_) => 0.0,
            })
            .sum();
        assert!((turned + 90.0).abs() < 1e-9);
        assert_eq!(core.poll_timeout(), None);
    }

    #[test]
    fn unsafe_busy_and_invalid_commands_never_move_the_arm() {
        let mut core = ArmCore::new(3, cell(), 50.0);
        let mut arm = TestArm {
            speed: 90.0,
            ..Default::default()
        };
        let mut out = Vec::new();
        core.command(&cmd(command::EXECUTE, 1, 2.0, 1000), 0, &mut arm, &mut out)
            .unwrap();
        let Some(Output::Feedback(f)) = out.first() else {
            panic!("{out:?}")
        };
        assert_eq!((f.state, f.code), (feedback::FAILED, failure::REFUSED));
        assert!(f.reason.starts_with("unsafe: "), "{}", f.reason);
        assert_eq!((arm.starts, core.unsafe_refused, core.busy()), (0, 1, false));
        out.clear();
        core.command(&cmd(command::EXECUTE, 2, 0.1, 1000), 0, &mut arm, &mut out)
            .unwrap();
        core.command(&cmd(command::EXECUTE, 3, 0.1, 1000), MS, &mut arm, &mut out)
            .unwrap();
        assert_eq!(
            feedback_of(&out),
            [
                (2, feedback::ACCEPTED, failure::NONE),
                (3, feedback::FAILED, failure::REFUSED)
            ]
        );
        assert_eq!((arm.starts, arm.started_while_busy), (1, 0));
        assert!(core
            .command(&cmd(command::EXECUTE, 0, 0.1, 1000), MS, &mut arm, &mut out)
            .is_err());
        assert!(core
            .command(&cmd(command::EXECUTE, 4, 0.1, 0), MS, &mut arm, &mut out)
            .is_err());
        assert_eq!(arm.starts, 1);
    }

    #[test]
    fn hold_pauses_the_motion_and_its_time_out_and_stop_ends_it_at_once() {
        let mut core = ArmCore::new(3, cell(), 50.0);
        let mut arm = TestArm {
            speed: 90.0,
            ..Default::default()
        };
        let mut out = Vec::new();
        // 90° at 90°/s takes 1 s; the time-out is 1.2 s; held for 5 s in between.
        core.command(&cmd(command::EXECUTE, 1, 0.1, 1200), 0, &mut arm, &mut out)
            .unwrap();
        core.tick(500 * MS, &mut arm, &mut out);
        core.command(&cmd(command::HOLD, 1, 0.1, 1), 500 * MS, &mut arm, &mut out)
            .unwrap();
        assert_eq!(core.poll_timeout(), None);
        core.tick(3000 * MS, &mut arm, &mut out);
        core.command(&cmd(command::RESUME, 1, 0.1, 1), 5500 * MS, &mut arm, &mut out)
            .unwrap();
        core.tick(5900 * MS, &mut arm, &mut out);
        assert!(core.busy(), "{:?}", feedback_of(&out));
        assert!((arm.running.unwrap().1 + 81.0).abs() < 1e-9, "{:?}", arm.running);
        // STOP: FAILED/STOPPED in the same call, the driver stopped, nothing stepped after.
        out.clear();
        core.command(&cmd(command::STOP, 1, 0.1, 1), 5900 * MS, &mut arm, &mut out)
            .unwrap();
        assert_eq!(feedback_of(&out), [(1, feedback::FAILED, failure::STOPPED)]);
        assert_eq!((arm.stops, core.busy(), core.poll_timeout()), (1, false, None));
        core.tick(6000 * MS, &mut arm, &mut out);
        assert_eq!(arm.stepped_idle, 0);
    }

    #[test]
    fn a_motion_past_its_time_out_is_stopped() {
        let mut core = ArmCore::new(3, cell(), 50.0);
        let mut arm = TestArm {
            speed: 10.0,
            ..Default::default()
        };
        let mut out = Vec::new();
        core.command(&cmd(command::EXECUTE, 9, 0.1, 100), 0, &mut arm, &mut out)
            .unwrap();
        while let Some(t) = core.poll_timeout() {
            core.tick(t, &mut arm, &mut out);
        }
        let fb = feedback_of(&out);
        assert_eq!(fb.last(), Some(&(9, feedback::FAILED, failure::TIMEOUT)), "{fb:?}");
        assert_eq!(arm.stops, 1);
    }

    proptest::proptest! {
        /// Random sequences of commands (safe or not, any kind, repeated ids)
        /// and time steps, against the arm contract: never two motions at once;
        /// the driver started only by a safe EXECUTE while idle; a STOP of a
        /// running motion ends it in the same call; every accepted command gets
        /// exactly one terminal report, after its ACCEPTED, and none other does;
        /// nothing is stepped while held or idle.
        #[test]
        fn the_arm_core_keeps_the_contract(
            ops in proptest::collection::vec((0u8..7, 0u64..400, proptest::bool::ANY, 0.0f64..0.02), 1..60),
            speed in 30.0f64..400.0,
            slip in proptest::option::of(10.0f64..80.0),
        ) {
            let mut core = ArmCore::new(3, cell(), 50.0);
            let mut arm = TestArm { speed, slip_at: slip, ..Default::default() };
            let mut out = Vec::new();
            let (mut now, mut next_id) = (0u64, 1u64);
            let mut accepted: Vec<u64> = Vec::new();
            let mut ended: Vec<u64> = Vec::new();
            let mut held = false;
            for (op, dt_ms, safe, _) in ops {
                now += dt_ms * MS;
                let before = core.running();
                let starts = arm.starts;
                let stepped_idle = arm.stepped_idle;
                let running_before = arm.running.map(|r| r.1);
                match op {
                    0 | 1 => {
                        let id = next_id;
                        next_id += 1;
                        core.command(&cmd(command::EXECUTE, id, if safe { 0.1 } else { 2.0 }, 300), now, &mut arm, &mut out).unwrap();
                        let started = arm.starts > starts;
                        proptest::prop_assert_eq!(started, safe && before.is_none());
                        if started {
                            held = false;
                        }
                    }
                    2 => {
                        core.command(&cmd(command::STOP, 1, 0.1, 1), now, &mut arm, &mut out).unwrap();
                        proptest::prop_assert!(!core.busy() && arm.running.is_none());
                    }
                    3 => {
                        core.command(&cmd(command::HOLD, 1, 0.1, 1), now, &mut arm, &mut out).unwrap();
                        held |= core.busy();
                    }
                    4 => {
                        core.command(&cmd(command::RESUME, 1, 0.1, 1), now, &mut arm, &mut out).unwrap();
                        held = false;
                    }
                    _ => {
                        core.tick(now, &mut arm, &mut out);
                        if held {
                            proptest::prop_assert_eq!(arm.running.map(|r| r.1), running_before, "stepped while held");
                        }
                    }
                }
                proptest::prop_assert_eq!(arm.started_while_busy, 0);
                proptest::prop_assert_eq!(arm.stepped_idle, stepped_idle);
                proptest::prop_assert_eq!(core.busy(), arm.running.is_some());
                for o in out.drain(..) {
                    if let Output::Feedback(f) = o {
                        match f.state {
                            feedback::ACCEPTED => accepted.push(f.command_id),
                            feedback::SUCCEEDED | feedback::FAILED if accepted.contains(&f.command_id) && !ended.contains(&f.command_id) => ended.push(f.command_id),
                            feedback::FAILED => {
                                // A refusal: never accepted.
                                proptest::prop_assert_eq!(f.code, failure::REFUSED);
                                proptest::prop_assert!(!accepted.contains(&f.command_id));
                            }
                            feedback::PROGRESS => proptest::prop_assert!(accepted.contains(&f.command_id) && !ended.contains(&f.command_id)),
                            s => proptest::prop_assert!(false, "terminal report {} twice for {}", s, f.command_id),
                        }
                    }
                }
                if !core.busy() {
                    held = false;
                }
            }
            core.shutdown(&mut arm, &mut out);
            for o in out.drain(..) {
                if let Output::Feedback(f) = o {
                    proptest::prop_assert_eq!(f.state, feedback::FAILED);
                    ended.push(f.command_id);
                }
            }
            accepted.sort_unstable();
            ended.sort_unstable();
            proptest::prop_assert_eq!(accepted, ended);
        }
    }
}
