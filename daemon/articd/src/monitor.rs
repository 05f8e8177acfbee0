//! The motion monitor: while an arm command runs, the object may move only as
//! the command moves it.
//!
//! Perception sees discrete states only, and during a rotation the turned part
//! is between angles, so a person who moves a link mid-rotation would stay
//! unseen until the motion ends — too late if finishing it makes the object
//! collide with itself or leave the table. The monitor reads every frame's link
//! yaws while a command runs, as joint angles (joint 0: link 1's absolute angle;
//! joint j: link j+1 relative to link j), and checks that
//! - every joint the command does not turn stays where it was (within the
//!   perception tolerance), and
//! - the turned joint stays on the command's arc and moves no faster than the
//!   arm turns (plus the tolerance) since the last frame that was consistent.
//!
//! A deviation far beyond perception noise (more than [`Monitor::decisive_deg`]:
//! three times the tolerance, and at least a quarter of a step — a person's
//! hand, not a noisy tag) is acted on at the first frame. A smaller one must
//! be seen in `confirm` frames in a row (settings:
//! `supervisor.monitor_confirm_frames`, default 2: one noisy or mis-detected
//! frame is tolerated; 1 acts at the first, and then stops on perception noise too).
//! A frame that does not show every tag cannot be judged: it is
//! [`Verdict::Blind`], and the arm holds until a frame shows the object again
//! (a hand over the tags may be moving links; a person's change behind it is
//! then judged at the first complete frame, before the arm has moved on).
//! Pure: the wiring feeds it frames (through the guard) and turns its verdict into a stop.

use artic_solver::model::{Deg, Side};
use artic_solver::perception::Tag;
use artic_solver::plan::Action;

/// Angle in (−180, 180].
fn wrap(a: f64) -> f64 {
    let x = (a + 180.0).rem_euclid(360.0) - 180.0;
    if x == -180.0 {
        180.0
    } else {
        x
    }
}

fn joints(yaws: &[f64]) -> Vec<f64> {
    (0..yaws.len())
        .map(|j| if j == 0 { yaws[0] } else { wrap(yaws[j] - yaws[j - 1]) })
        .collect()
}

/// The arm moves in steps at its feedback rate and the camera samples at its own,
/// and on a loaded machine a frame can show motion from well before its capture
/// time: the speed check allows this much extra time (0.15 s at 180°/s: 27°,
/// still well below a person's 90° turn).
const TIMING_SLACK_S: f64 = 0.15;

/// Why a frame is inconsistent, and by how many degrees.
type Deviation = (String, f64);

#[derive(Clone, Debug)]
pub struct Monitor {
    pub command: u64,
    before: Vec<f64>,
    /// The joint the command turns, and its signed travel (degrees).
    acting: usize,
    travel: f64,
    /// Does the move turn link 1 (a backward move), so joint 0 too?
    turns_joint0: bool,
    /// Joints bounding the held and the turned link: a change there, or before them
    /// (which turns the links on the other side), is always a stop.
    near: std::ops::RangeInclusive<usize>,
    granularity: f64,
    /// The configuration the command left from (absolute degrees), with any
    /// accepted change by a person applied.
    start: Vec<Deg>,
    /// The last consistent frame: progress along the arc (degrees) and capture time (ns).
    last: Option<(f64, u64)>,
    strikes: u32,
    /// Inconsistent frames in a row that stop the command (at least 1).
    confirm: u32,
    tolerance_deg: f64,
    speed_deg_s: f64,
}

impl Monitor {
    /// For `action` leaving from `before` (degrees) at `granularity`.
    pub fn new(
        command: u64,
        action: &Action,
        before: &[Deg],
        granularity: u16,
        tolerance_deg: f64,
        speed_deg_s: f64,
        confirm: u32,
    ) -> Self {
        let mv = action.to_move(granularity);
        let g = f64::from(granularity);
        // The turned joint's travel: one step, or a partial move's amount (the
        // turned links rotate by it; a backward move closes the joint by it).
        let turned = f64::from(action.turned_milli()) / f64::from(Deg::MILLI);
        let travel = if mv.side == Side::Forward { turned } else { -turned };
        let (acting, near) = (mv.joint(), mv.near_joints());
        let start = before.to_vec();
        let before: Vec<f64> = before.iter().map(|&a| a.degrees()).collect();
        Self {
            command,
            before: joints(&before),
            acting,
            travel,
            turns_joint0: mv.side == Side::Backward,
            near,
            granularity: g,
            start,
            last: None,
            strikes: 0,
            confirm: confirm.max(1),
            tolerance_deg,
            speed_deg_s,
        }
    }

    /// Deviations larger than this (degrees) are acted on at the first frame:
    /// three times the perception tolerance, and at least a quarter of a step.
    pub fn decisive_deg(&self) -> f64 {
        (3.0 * self.tolerance_deg).max(self.granularity / 4.0)
    }

    /// Why `yaws` (degrees, per link) is not a configuration this command can have
    /// produced after its last consistent frame, if it is not, and by how many
    /// degrees it is off.
    fn inconsistent(&self, yaws: &[f64], capture_ns: u64) -> Result<(f64, Option<(usize, i32)>), Deviation> {
        let now = joints(yaws);
        let tol = self.tolerance_deg;
        let mut moved = None;
        for (j, (&b, &x)) in self.before.iter().zip(&now).enumerate() {
            if j == self.acting || (j == 0 && self.turns_joint0) {
                continue;
            }
            let off = wrap(x - b);
            if off.abs() > tol {
                let steps = (off / self.granularity).round();
                let clean = (off - steps * self.granularity).abs() <= tol;
                // Only a joint beyond both grippers can be taken as a person turning the
                // free end (the links after it): anywhere else the links on the other side
                // move, or a gripper is fought.
                if j <= *self.near.end() || !clean || moved.is_some() {
                    return Err((
                        format!("joint {j} moved by {off:.0}°, and the command does not turn it"),
                        off.abs(),
                    ));
                }
                moved = Some((j, (steps * self.granularity) as i32));
            }
        }
        let turned = wrap(now[self.acting] - self.before[self.acting]);
        if self.turns_joint0 {
            // A backward move turns link 1 with the links it turns: joint 0 turns by
            // as much as the acting joint closes, no more (a person turning the whole
            // object during it moves the pivot, and the arm would push on from there).
            let off = wrap(now[0] - self.before[0] + turned);
            if off.abs() > tol {
                return Err((
                    format!("joint 0 moved by {off:.0}° more than the command turns it"),
                    off.abs(),
                ));
            }
        }
        // How far along the arc, in the turn's direction: a merged motion may turn
        // more than 180°, so not the short way; up to half the rest of the circle
        // behind the start counts as behind it.
        let arc = self.travel.abs();
        let ahead = (turned * self.travel.signum()).rem_euclid(360.0);
        let progress = if ahead > (arc + 360.0) / 2.0 {
            ahead - 360.0
        } else {
            ahead
        };
        // Speed first: a jump along the arc is judged by its size, not by how far it
        // happens to end outside the arc.
        if let Some((p0, t0)) = self.last {
            let dt = capture_ns.saturating_sub(t0) as f64 / 1e9;
            let allowed = self.speed_deg_s * (dt + TIMING_SLACK_S) + tol;
            if (progress - p0).abs() > allowed {
                return Err((
                    format!(
                        "joint {} moved {:.0}° in {:.0} ms, faster than the arm turns ({:.0}°/s)",
                        self.acting,
                        (progress - p0).abs(),
                        dt * 1e3,
                        self.speed_deg_s
                    ),
                    (progress - p0).abs() - allowed + tol,
                ));
            }
        }
        if progress < -tol || progress > arc + tol {
            return Err((
                format!("joint {} is {progress:.0}° along a {arc:.0}° turn", self.acting),
                if progress < 0.0 { -progress } else { progress - arc },
            ));
        }
        Ok((progress, moved))
    }

    /// The start configuration with a person's turn of `joint` by `delta` degrees
    /// applied (the links beyond the joint turn with it).
    pub fn start_with(&self, joint: usize, delta: i32) -> Vec<Deg> {
        let mut cfg = self.start.clone();
        for a in &mut cfg[joint..] {
            *a = Deg::from_milli(i64::from(a.milli()) + i64::from(delta) * i64::from(Deg::MILLI));
        }
        cfg
    }

    /// The person's change was judged safe to finish the command with: from now on
    /// it is part of what the command may see.
    pub fn accept(&mut self, joint: usize, delta: i32) {
        self.start = self.start_with(joint, delta);
        self.before[joint] = wrap(self.before[joint] + f64::from(delta));
        self.strikes = 0;
    }

    /// One frame of tag poses (a frame missing a tag is not judged: `Blind`). After
    /// `confirm` inconsistent frames in a row, or at once when the frame is off by
    /// more than [`Monitor::decisive_deg`]: `Stop(why)`, or `Moved` when a person turned
    /// one joint beyond both grippers by whole steps — the caller decides whether
    /// the command may finish with that change ([`Monitor::accept`]) or must stop.
    pub fn frame(&mut self, tags: &[Tag], capture_ns: u64) -> Verdict {
        let mut yaws = vec![None; self.before.len()];
        for t in tags {
            if let Some(slot) = yaws.get_mut(usize::from(t.link).wrapping_sub(1)) {
                *slot = Some(t.yaw_deg());
            }
        }
        let Some(yaws) = yaws.into_iter().collect::<Option<Vec<f64>>>() else {
            return Verdict::Blind;
        };
        match self.inconsistent(&yaws, capture_ns) {
            Ok((progress, None)) => {
                self.last = Some((progress, capture_ns));
                self.strikes = 0;
                Verdict::Fine
            }
            Ok((progress, Some((joint, delta)))) => {
                self.strikes += 1;
                if self.strikes >= self.confirm || f64::from(delta.abs()) > self.decisive_deg() {
                    self.last = Some((progress, capture_ns));
                    Verdict::Moved { joint, delta }
                } else {
                    Verdict::Fine
                }
            }
            Err((why, off)) => {
                self.strikes += 1;
                if self.strikes >= self.confirm || off > self.decisive_deg() {
                    Verdict::Stop(why)
                } else {
                    Verdict::Fine
                }
            }
        }
    }
}

/// What one frame says about the running command.
#[derive(Clone, Debug, PartialEq)]
pub enum Verdict {
    Fine,
    /// A tag is missing: the motion cannot be watched (the arm must hold).
    Blind,
    /// A person turned `joint` by `delta` degrees (whole steps), beyond both grippers.
    Moved {
        joint: usize,
        delta: i32,
    },
    /// The object does not move as the command moves it.
    Stop(String),
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;
    use artic_sim::world::World;
    use artic_solver::geometry::ObjectModel;
    use artic_solver::model::Move;
    use proptest::prelude::*;

    fn object(n: usize) -> ObjectModel {
        ObjectModel::uniform("t", n, 0.2, 0.03)
    }

    /// The 90° turn of `link` from `from`: forward (link − 1 held) or backward, up or down.
    /// Whole degrees as exact angles.
    pub(crate) fn deg(a: &[u16]) -> Vec<Deg> {
        a.iter().map(|&x| Deg::whole(x)).collect()
    }

    /// `steps` equal turns of `link` from `from`, as the one arm motion articd sends.
    fn merged(link: u16, forward: bool, from: u16, up: bool, steps: u16) -> Action {
        let step = |k: u16| {
            let at = (if up { from + 90 * k } else { from + 360 - 90 * k }) % 360;
            action(link, forward, at, up)
        };
        let motion = artic_solver::plan::first_motion(&(0..steps).map(step).collect::<Vec<_>>()).unwrap();
        assert_eq!(motion.steps(), usize::from(steps));
        motion
    }

    pub(crate) fn action(link: u16, forward: bool, from: u16, up: bool) -> Action {
        let side = if forward { Side::Forward } else { Side::Backward };
        Action::of_move(1, Move::new(link, side, if up { 1 } else { -1 }), from, 90)
    }

    /// Soak seed 2026 (`--interventions any`), episode 120: while the arm turns link 1
    /// of the 3 × 40 cm object from 180° to 270° holding link 2, a person turns the
    /// whole object back by 44.5° and a hand hides every tag for one frame. The
    /// acting joint does not change, so only joint 0 shows it — which the monitor
    /// did not check for backward moves (they turn link 1): the arm pushed link 1
    /// off the table from the moved pivot. The monitor must stop it.
    #[test]
    fn a_person_turning_the_whole_object_during_a_backward_move_behind_a_hand_is_stopped() {
        // Link 1 turns from 180° to 270° holding link 2 (about p(1)).
        let a = action(1, false, 180, true);
        let start: Vec<u16> = vec![180, 270, 0];
        let obj = ObjectModel::uniform("3x40", 3, 0.4, 0.03);
        let mut m = Monitor::new(1, &a, &deg(&start), 90, 3.0, 180.0, 2);
        let mut w = World::new(obj, [0.5, 0.0], &start);
        let step = 180.0 / 30.0;
        let mut t = 0u64;
        let mut verdicts = Vec::new();
        // The arm grasps for 0.2 s (six frames) before it turns.
        for f in 0..20 {
            if f >= 6 {
                w.rotate(1, Side::Backward, step);
            }
            t += 33_333_333;
            if f == 6 {
                w.rotate(1, Side::Forward, -44.5);
                verdicts.push(m.frame(&[], t));
                continue;
            }
            verdicts.push(m.frame(&w.perception_tags(), t));
        }
        let stop = verdicts.iter().position(|v| matches!(v, Verdict::Stop(_)));
        assert!(stop.is_some_and(|f| f <= 9), "{verdicts:?}");
    }

    proptest! {
        /// Against the simulated world: the command's own motion, frame by frame at
        /// 30 Hz and the arm's speed, is never stopped; a person turning any joint by
        /// 90° part-way through is acted on at the first frame that shows it, whatever `confirm`.
        #[test]
        fn the_commands_own_motion_passes_and_a_persons_turn_is_stopped(
            start in proptest::collection::vec(0u16..4, 5),
            link in 2u16..=5,
            forward in any::<bool>(),
            up in any::<bool>(),
            person in 0usize..5,
            person_up in any::<bool>(),
            at in 1usize..14,
            confirm in 1u32..=2,
            steps in 1u16..=3,
        ) {
            let forward = forward || link == 5; // link 5 has no link 6 to hold
            let start: Vec<u16> = start.iter().map(|s| s * 90).collect();
            // One step, or a merged motion of 2–3 steps (180°, 270°: not the short way).
            let a = merged(link, forward, start[usize::from(link) - 1], up, steps);
            let side = if forward { Side::Forward } else { Side::Backward };
            let sign = if up { 1.0 } else { -1.0 };
            let speed = 180.0;
            let step = speed / 30.0; // degrees per frame
            let arc = 90.0 * f64::from(steps);
            // The command alone.
            let mut m = Monitor::new(1, &a, &deg(&start), 90, 10.0, speed, confirm);
            let mut w = World::new(object(5), [0.5, 0.0], &start);
            let mut t = 0u64;
            for _ in 0..(arc / step) as usize {
                w.rotate(link, side, sign * step);
                t += 33_333_333;
                prop_assert_eq!(m.frame(&w.perception_tags(), t), Verdict::Fine);
            }
            // With a person turning one joint by 90° after `at` frames (links from
            // `person + 1` on turn with it, as a forward move of that link would).
            let mut m = Monitor::new(1, &a, &deg(&start), 90, 10.0, speed, confirm);
            let mut w = World::new(object(5), [0.5, 0.0], &start);
            let mut t = 0u64;
            let mut stopped_after = None;
            for f in 0..(arc / step) as usize {
                w.rotate(link, side, sign * step);
                if f == at {
                    if person == 0 {
                        w.rotate(1, Side::Backward, if person_up { 90.0 } else { -90.0 });
                    } else {
                        w.rotate(person as u16 + 1, Side::Forward, if person_up { 90.0 } else { -90.0 });
                    }
                }
                t += 33_333_333;
                if m.frame(&w.perception_tags(), t) != Verdict::Fine {
                    stopped_after = Some(f);
                    break;
                }
            }
            // A 90° turn is far beyond the noise: acted on at the first frame that shows it.
            prop_assert_eq!(stopped_after, Some(at), "person at frame {}, confirm {}", at, confirm);
        }
    }

    /// Before the grippers a person's turn moves the links on the other side (and
    /// the base): never taken for a change the command may finish with.
    #[test]
    fn a_turn_before_the_grippers_stops_at_once() {
        let start = [0u16, 90, 90, 180, 180];
        // Backward: link 4 held, link 3 turned; joint 1 (links 1–2) is before them.
        let a = action(3, false, 90, true);
        let mut m = Monitor::new(1, &a, &deg(&start), 90, 10.0, 180.0, 2);
        let mut w = World::new(object(5), [0.5, 0.0], &start);
        w.rotate(2, Side::Forward, 90.0);
        assert!(matches!(m.frame(&w.perception_tags(), 1), Verdict::Stop(_)));
    }

    #[test]
    fn a_small_deviation_must_be_confirmed_and_a_missing_tag_is_not_judged() {
        let start = [0u16, 90, 90, 180, 180];
        let a = action(3, true, 90, true);
        let mut m = Monitor::new(1, &a, &deg(&start), 90, 10.0, 180.0, 2);
        // Off by 20°: beyond the 10° tolerance, below the decisive 30° (3 × tolerance).
        assert_eq!(m.decisive_deg(), 30.0);
        let w = World::new(object(5), [0.5, 0.0], &start);
        let mut bad = World::new(object(5), [0.5, 0.0], &start);
        bad.rotate(5, Side::Forward, 20.0);
        assert_eq!(m.frame(&w.perception_tags(), 1), Verdict::Fine);
        assert_eq!(m.frame(&bad.perception_tags(), 2), Verdict::Fine, "one glitch");
        assert_eq!(m.frame(&w.perception_tags(), 3), Verdict::Fine);
        assert_eq!(
            m.frame(&bad.perception_tags()[..4], 4),
            Verdict::Blind,
            "tag 5 missing: not judged"
        );
        assert_eq!(m.frame(&bad.perception_tags(), 5), Verdict::Fine);
        let why = m.frame(&bad.perception_tags(), 6);
        assert!(
            matches!(&why, Verdict::Stop(w) if w.contains("joint 4 moved by 20°")),
            "{why:?}"
        );
        // With confirm 1 the first such frame stops.
        let mut m = Monitor::new(1, &a, &deg(&start), 90, 10.0, 180.0, 1);
        assert!(matches!(m.frame(&bad.perception_tags(), 1), Verdict::Stop(_)));
    }

    #[test]
    fn a_persons_whole_step_turn_is_judged_at_the_first_frame() {
        let start = [0u16, 90, 90, 180, 180];
        let a = action(3, true, 90, true);
        let mut m = Monitor::new(1, &a, &deg(&start), 90, 10.0, 180.0, 2);
        let w = World::new(object(5), [0.5, 0.0], &start);
        let mut bad = World::new(object(5), [0.5, 0.0], &start);
        bad.rotate(5, Side::Forward, 90.0);
        assert_eq!(m.frame(&w.perception_tags(), 1), Verdict::Fine);
        // Joint 4 is beyond both grippers (link 2 held, link 3 turned): the caller decides.
        assert_eq!(
            m.frame(&bad.perception_tags(), 2),
            Verdict::Moved { joint: 4, delta: 90 }
        );
        assert_eq!(m.start_with(4, 90), vec![0, 90, 90, 180, 270]);
        m.accept(4, 90);
        assert_eq!(m.frame(&bad.perception_tags(), 3), Verdict::Fine, "accepted");
        // At the grippers (joint 1, between the held link and the one before): a stop.
        let mut grip = World::new(object(5), [0.5, 0.0], &start);
        grip.rotate(2, Side::Forward, 90.0);
        let mut m = Monitor::new(1, &a, &deg(&start), 90, 10.0, 180.0, 2);
        let why = m.frame(&grip.perception_tags(), 1);
        assert!(
            matches!(&why, Verdict::Stop(w) if w.contains("joint 1 moved by 90°")),
            "{why:?}"
        );
    }
}
