//! One action's arm motion (issue 32 §3): the grasps, the pivot and the turn
//! become gripper poses per phase, the poses joint paths by IK with
//! joint-space continuity, and each path a joint trajectory
//! ([`crate::trajectory`]).
//!
//! # The phases
//! Every action is the same six phases, both arms together (a phase ends when
//! both arms have finished it):
//!
//! 1. **Approach** — each arm that grasps moves in joint space, along the
//!    straight line from where it is to its configuration above its grasp
//!    ([`Settings::clearance`] over it, gripper down);
//! 2. **Descend** — straight down onto the grasp, gripper down (a Cartesian
//!    line, [`Settings::line_step`] between poses);
//! 3. **Close** — the grippers close;
//! 4. **Turn** — the turning arm's gripper follows the arc about the pivot,
//!    its yaw turning with the link ([`Settings::arc_step`] between poses);
//!    the holding arm stays;
//! 5. **Open**;
//! 6. **Retreat** — straight up, [`Settings::clearance`].
//!
//! An arm that takes no part (the other arm when link 1 turns about the fixed
//! reference) stays where it is.
//!
//! # Continuity
//! The turn decides the turning arm's grasp configuration: its arc is followed
//! first ([`ik::follow`], which tries starts until the whole arc holds); the
//! descent is then followed *up* from that configuration and reversed, and the
//! retreat up from the arc's end, so the arm's whole joint path is continuous
//! (no joint turns more than [`Settings::max_jump`] between consecutive poses,
//! and every pose is reached to IK's tolerance). The holding arm's grasp is
//! solved from where it is, its descent followed up from it, its retreat the
//! descent reversed. A parallel gripper grasps the same way at yaw θ and θ +
//! π: each grasp tries θ first, then θ + π.
//!
//! Not here: what the approach's joint-space line passes through (only its
//! ends are IK poses; [`Motion::closest`] checks its samples against the other
//! arm), and the table (the arm bodies' clearance from it).

use std::collections::HashSet;

use nalgebra::Isometry3;

use crate::bodies::{arms_apart, is_gripper};
use crate::ik::{self, gripper_down, Options};
use crate::trajectory::{Limits, Trajectory, TrajectoryError};
use crate::{Baxter, Chain, Side};

/// Rethink's neutral pose (s0 0, s1 −0.55, e0 0, e1 0.75, w0 0, w1 1.26, w2
/// 0): the elbows out, the grippers down in front of the robot. The same for
/// both arms (the joints the mirror turns the other way are 0); where an arm
/// starts when nothing else is known.
pub const NEUTRAL: [f64; 7] = [0.0, -0.55, 0.0, 0.75, 0.0, 1.26, 0.0];

/// A grasp: which arm, where on the table plane (base frame, metres), and the
/// gripper's yaw (radians about +z, as [`gripper_down`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grasp {
    pub side: Side,
    pub point: [f64; 2],
    pub yaw: f64,
}

/// One action as the arms execute it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Turn {
    /// The turning arm's grasp at the start of the turn.
    pub turn: Grasp,
    /// The holding arm's grasp; `None` when the fixed reference holds.
    pub hold: Option<Grasp>,
    pub pivot: [f64; 2],
    /// Radians, counter-clockwise seen from above.
    pub delta: f64,
}

/// How motions are made.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    /// The gripper frame's height at a grasp (base frame, metres).
    pub grasp_z: f64,
    /// How far above the grasp the approach ends and the retreat goes, metres.
    pub clearance: f64,
    /// Metres between poses of a straight move; radians between poses of an arc.
    pub line_step: f64,
    pub arc_step: f64,
    /// The largest turn of any joint between consecutive poses, radians.
    pub max_jump: f64,
    /// The approach's joint-space line is sampled this finely (radians, the
    /// largest joint change between samples) for checks.
    pub free_step: f64,
    /// A fraction (0, 1] of the URDF's joint velocity limits.
    pub speed_scale: f64,
    /// rad/s², every joint (Baxter's URDF gives none).
    pub acceleration: f64,
    /// Seconds: see [`Limits::corner_period`].
    pub corner_period: f64,
    /// Seconds a gripper takes to open or close.
    pub gripper_time: f64,
    pub ik: Options,
}

impl Settings {
    /// The defaults, with the gripper at `grasp_z`: 10 cm clearance, poses
    /// every 5 mm and every degree, joints at a quarter of their velocity
    /// limits and 1 rad/s², a 10 ms controller period, 0.5 s per gripper
    /// motion.
    pub fn at(grasp_z: f64) -> Self {
        Self {
            grasp_z,
            clearance: 0.10,
            line_step: 0.005,
            arc_step: 1f64.to_radians(),
            max_jump: 0.2,
            free_step: 0.02,
            speed_scale: 0.25,
            acceleration: 1.0,
            corner_period: 0.01,
            gripper_time: 0.5,
            ik: Options::DEFAULT,
        }
    }

    /// The trajectory limits of `chain`'s joints.
    pub fn limits(&self, chain: &Chain) -> Limits {
        Limits {
            velocity: chain.variables().map(|j| j.velocity * self.speed_scale).collect(),
            acceleration: vec![self.acceleration; chain.dof()],
            corner_period: self.corner_period,
        }
    }
}

/// The phases of every action, in order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    Approach,
    Descend,
    Close,
    Turn,
    Open,
    Retreat,
}

/// One arm's part of a phase.
#[derive(Clone, Debug, PartialEq)]
pub enum ArmStep {
    /// The joints follow the trajectory's waypoints (the poses' IK solutions,
    /// or the approach's samples).
    Move { trajectory: Trajectory },
    /// The gripper closes (`true`) or opens.
    Gripper { close: bool },
    /// The arm stays where it is.
    Still,
}

/// One phase for both arms.
#[derive(Clone, Debug, PartialEq)]
pub struct PhaseMotion {
    pub phase: Phase,
    pub left: ArmStep,
    pub right: ArmStep,
    /// Seconds: the longer arm's part.
    pub duration: f64,
}

impl PhaseMotion {
    pub fn arm(&self, side: Side) -> &ArmStep {
        match side {
            Side::Left => &self.left,
            Side::Right => &self.right,
        }
    }
}

/// An action's motion, from the arms' configurations at its start.
#[derive(Clone, Debug, PartialEq)]
pub struct Motion {
    pub phases: Vec<PhaseMotion>,
    /// Each arm's configuration at the start and at the end (left, right).
    pub start: [Vec<f64>; 2],
    pub end: [Vec<f64>; 2],
}

/// Why an action has no motion.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum MotionError {
    #[error("one arm ({0:?}) cannot both hold and turn")]
    SameArm(Side),
    #[error("the {side:?} arm cannot reach its grasp at ({x:.3}, {y:.3}) with the gripper down: {why}", x = .point[0], y = .point[1])]
    Unreachable {
        side: Side,
        point: [f64; 2],
        why: ik::Unreached,
    },
    #[error("the {side:?} arm cannot follow its {phase:?} continuously: {why}")]
    Broken { side: Side, phase: Phase, why: ik::Broken },
    #[error("the {side:?} arm's {phase:?}: {why}")]
    Timing {
        side: Side,
        phase: Phase,
        why: TrajectoryError,
    },
}

fn index(side: Side) -> usize {
    match side {
        Side::Left => 0,
        Side::Right => 1,
    }
}

/// `p` turned by `phi` about `pivot` (the table plane).
fn rotate(p: [f64; 2], pivot: [f64; 2], phi: f64) -> [f64; 2] {
    let (s, c) = phi.sin_cos();
    let (x, y) = (p[0] - pivot[0], p[1] - pivot[1]);
    [pivot[0] + c * x - s * y, pivot[1] + s * x + c * y]
}

/// Gripper-down poses on the vertical line over `point` at `yaw`, from height
/// `from` to `to`, at most `step` apart (both ends included).
fn vertical(point: [f64; 2], yaw: f64, from: f64, to: f64, step: f64) -> Vec<Isometry3<f64>> {
    let n = (((to - from).abs() / step).ceil() as usize).max(1);
    (0..=n)
        .map(|i| {
            let z = from + (to - from) * i as f64 / n as f64;
            gripper_down([point[0], point[1], z], yaw)
        })
        .collect()
}

/// The straight joint-space line from `a` to `b`, no joint changing more than
/// `step` between samples (both ends included).
fn joint_line(a: &[f64], b: &[f64], step: f64) -> Vec<Vec<f64>> {
    let widest = a.iter().zip(b).map(|(x, y)| (y - x).abs()).fold(0.0, f64::max);
    let n = ((widest / step).ceil() as usize).max(1);
    (0..=n)
        .map(|i| {
            let t = i as f64 / n as f64;
            a.iter().zip(b).map(|(x, y)| x + (y - x) * t).collect()
        })
        .collect()
}

/// A joint path: configurations in order.
type Path = Vec<Vec<f64>>;

/// One grasping arm's joint paths: approach, descend, turn (empty for the
/// holding arm), retreat.
struct ArmPaths {
    approach: Path,
    descend: Path,
    turn: Path,
    retreat: Path,
}

/// The descent onto `grasp` (a configuration at the grasp pose over `point`
/// at `yaw`), followed up from it and reversed, and the approach to its top.
fn descent(
    chain: &Chain,
    side: Side,
    start: &[f64],
    point: [f64; 2],
    yaw: f64,
    grasp: Vec<f64>,
    s: &Settings,
) -> Result<(Path, Path), MotionError> {
    let up = vertical(point, yaw, s.grasp_z, s.grasp_z + s.clearance, s.line_step);
    let mut descend = ik::follow_from(chain, &up, grasp, s.max_jump, &s.ik).map_err(|why| MotionError::Broken {
        side,
        phase: Phase::Descend,
        why,
    })?;
    descend.reverse();
    let approach = joint_line(start, &descend[0], s.free_step);
    Ok((approach, descend))
}

/// The turning arm's paths: the arc first (it chooses the grasp configuration).
fn turning_paths(chain: &Chain, start: &[f64], t: &Turn, s: &Settings) -> Result<ArmPaths, MotionError> {
    let g = t.turn;
    let n = ((t.delta.abs() / s.arc_step).ceil() as usize).max(1);
    let mut last = None;
    for yaw in [g.yaw, g.yaw + std::f64::consts::PI] {
        let arc: Vec<Isometry3<f64>> = (0..=n)
            .map(|i| {
                let phi = t.delta * i as f64 / n as f64;
                let p = rotate(g.point, t.pivot, phi);
                gripper_down([p[0], p[1], s.grasp_z], yaw + phi)
            })
            .collect();
        let turn = match ik::follow(chain, &arc, start, s.max_jump, &s.ik) {
            Ok(path) => path,
            Err(why) => {
                last = Some(MotionError::Broken {
                    side: g.side,
                    phase: Phase::Turn,
                    why,
                });
                continue;
            }
        };
        let end = rotate(g.point, t.pivot, t.delta);
        let up = vertical(end, yaw + t.delta, s.grasp_z, s.grasp_z + s.clearance, s.line_step);
        let paths = descent(chain, g.side, start, g.point, yaw, turn[0].clone(), s).and_then(|(approach, descend)| {
            let last_q = turn.last().expect("an arc of two poses or more").clone();
            let retreat =
                ik::follow_from(chain, &up, last_q, s.max_jump, &s.ik).map_err(|why| MotionError::Broken {
                    side: g.side,
                    phase: Phase::Retreat,
                    why,
                })?;
            Ok(ArmPaths {
                approach,
                descend,
                turn,
                retreat,
            })
        });
        match paths {
            Ok(p) => return Ok(p),
            Err(e) => last = Some(e),
        }
    }
    Err(last.expect("two yaws tried"))
}

/// The holding arm's paths.
fn holding_paths(chain: &Chain, start: &[f64], g: &Grasp, s: &Settings) -> Result<ArmPaths, MotionError> {
    let mut last = None;
    for yaw in [g.yaw, g.yaw + std::f64::consts::PI] {
        let pose = gripper_down([g.point[0], g.point[1], s.grasp_z], yaw);
        let grasp = match ik::solve(chain, &pose, start, &s.ik) {
            Ok(q) => q,
            Err(why) => {
                last = Some(MotionError::Unreachable {
                    side: g.side,
                    point: g.point,
                    why,
                });
                continue;
            }
        };
        match descent(chain, g.side, start, g.point, yaw, grasp, s) {
            Ok((approach, descend)) => {
                let mut retreat = descend.clone();
                retreat.reverse();
                return Ok(ArmPaths {
                    approach,
                    descend,
                    turn: Vec::new(),
                    retreat,
                });
            }
            Err(e) => last = Some(e),
        }
    }
    Err(last.expect("two yaws tried"))
}

/// The motion of action `t` for `baxter`'s arms from configurations `start`
/// (left, right).
pub fn plan(baxter: &Baxter, t: &Turn, start: [&[f64]; 2], s: &Settings) -> Result<Motion, MotionError> {
    if t.hold.is_some_and(|h| h.side == t.turn.side) {
        return Err(MotionError::SameArm(t.turn.side));
    }
    let mut paths: [Option<ArmPaths>; 2] = [None, None];
    let ts = t.turn.side;
    paths[index(ts)] = Some(turning_paths(baxter.arm(ts), start[index(ts)], t, s)?);
    if let Some(h) = &t.hold {
        paths[index(h.side)] = Some(holding_paths(baxter.arm(h.side), start[index(h.side)], h, s)?);
    }
    let mut phases = Vec::new();
    for phase in [
        Phase::Approach,
        Phase::Descend,
        Phase::Close,
        Phase::Turn,
        Phase::Open,
        Phase::Retreat,
    ] {
        let mut steps = Vec::with_capacity(2);
        let mut duration: f64 = 0.0;
        for side in Side::BOTH {
            let step = match (&paths[index(side)], phase) {
                (None, _) => ArmStep::Still,
                (Some(_), Phase::Close) => ArmStep::Gripper { close: true },
                (Some(_), Phase::Open) => ArmStep::Gripper { close: false },
                (Some(p), _) => {
                    let path = match phase {
                        Phase::Approach => &p.approach,
                        Phase::Descend => &p.descend,
                        Phase::Turn => &p.turn,
                        _ => &p.retreat,
                    };
                    if path.is_empty() {
                        ArmStep::Still
                    } else {
                        let trajectory = Trajectory::new(path, &s.limits(baxter.arm(side)))
                            .map_err(|why| MotionError::Timing { side, phase, why })?;
                        ArmStep::Move { trajectory }
                    }
                }
            };
            duration = duration.max(match &step {
                ArmStep::Move { trajectory } => trajectory.duration(),
                ArmStep::Gripper { .. } => s.gripper_time,
                ArmStep::Still => 0.0,
            });
            steps.push(step);
        }
        let right = steps.pop().expect("two arms");
        let left = steps.pop().expect("two arms");
        phases.push(PhaseMotion {
            phase,
            left,
            right,
            duration,
        });
    }
    let end = |side: Side| match &paths[index(side)] {
        Some(p) => p.retreat.last().expect("a retreat of two poses or more").clone(),
        None => start[index(side)].to_vec(),
    };
    Ok(Motion {
        phases,
        start: [start[0].to_vec(), start[1].to_vec()],
        end: [end(Side::Left), end(Side::Right)],
    })
}

/// Where the arms come closest during a motion.
#[derive(Clone, Debug, PartialEq)]
pub struct Closest {
    /// Metres between the two arms' bodies (0: they touch or overlap).
    pub distance: f64,
    pub phase: Phase,
    /// Seconds into that phase.
    pub at: f64,
    /// The two links (left arm's, right arm's).
    pub links: Option<(String, String)>,
}

/// Where an arm's bodies come lowest over the table during a motion.
#[derive(Clone, Debug, PartialEq)]
pub struct Lowest {
    /// Metres above the table top (negative: below it).
    pub clearance: f64,
    pub phase: Phase,
    /// Seconds into that phase.
    pub at: f64,
    pub side: Side,
    pub link: Option<String>,
}

impl Phase {
    /// Is the gripper at its grasp or on the vertical line above it (where it
    /// may touch the object and, through it, come close to the table)?
    pub fn at_grasp(self) -> bool {
        !matches!(self, Phase::Approach)
    }
}

/// One arm's part of a motion as a robot's controllers take it: per phase in
/// which the arm moves, a joint trajectory in the shape of ROS 2's
/// `control_msgs/FollowJointTrajectory` goal (`joint_names`, `points` with
/// `positions`, `velocities`, `time_from_start` counted from the phase's
/// start); per phase in which its gripper works, a gripper command. `start`:
/// seconds from the action's start (phases run one after the other, both
/// arms together).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ArmCommands {
    pub joint_names: Vec<String>,
    pub commands: Vec<ArmCommand>,
}

/// See [`ArmCommands`].
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ArmCommand {
    Trajectory {
        phase: Phase,
        start: f64,
        points: Vec<crate::trajectory::Point>,
    },
    Gripper {
        phase: Phase,
        start: f64,
        close: bool,
    },
}

impl Motion {
    /// `side`'s commands (see [`ArmCommands`]); none when it takes no part.
    pub fn commands(&self, baxter: &Baxter, side: Side) -> ArmCommands {
        let mut start = 0.0;
        let mut commands = Vec::new();
        for p in &self.phases {
            match p.arm(side) {
                ArmStep::Move { trajectory } => commands.push(ArmCommand::Trajectory {
                    phase: p.phase,
                    start,
                    points: trajectory.points(),
                }),
                ArmStep::Gripper { close } => commands.push(ArmCommand::Gripper {
                    phase: p.phase,
                    start,
                    close: *close,
                }),
                ArmStep::Still => {}
            }
            start += p.duration;
        }
        ArmCommands {
            joint_names: baxter.arm(side).names().into_iter().map(String::from).collect(),
            commands,
        }
    }

    /// Seconds, all phases.
    pub fn duration(&self) -> f64 {
        self.phases.iter().map(|p| p.duration).sum()
    }

    /// Each arm's configuration `tau` seconds into phase `k` (an arm whose
    /// part ended waits where it ended; a still arm where it was).
    pub fn configuration(&self, k: usize, tau: f64) -> [Vec<f64>; 2] {
        let at = |side: Side| {
            // Where this arm was when phase k began: the end of its last move before.
            let mut q = self.start[index(side)].clone();
            for p in &self.phases[..k] {
                if let ArmStep::Move { trajectory } = p.arm(side) {
                    q = trajectory.waypoints().last().expect("a path has poses").clone();
                }
            }
            match self.phases[k].arm(side) {
                ArmStep::Move { trajectory } => trajectory.sample(tau).0,
                _ => q,
            }
        };
        [at(Side::Left), at(Side::Right)]
    }

    /// Both arms' configurations every `dt` seconds of every phase and at each
    /// phase's end: (phase, seconds into it, [left, right]).
    fn samples(&self, dt: f64) -> impl Iterator<Item = (Phase, f64, [Vec<f64>; 2])> + '_ {
        assert!(dt > 0.0, "a positive sampling interval");
        self.phases.iter().enumerate().flat_map(move |(k, p)| {
            let n = ((p.duration / dt).ceil() as usize).max(1);
            (0..=n).map(move |i| {
                let tau = p.duration * i as f64 / n as f64;
                (p.phase, tau, self.configuration(k, tau))
            })
        })
    }

    /// The least distance between the arms' bodies (pairs in `skip` left out),
    /// sampled every `dt` seconds of every phase and at each phase's end.
    pub fn closest(&self, baxter: &Baxter, skip: &HashSet<(String, String)>, dt: f64) -> Closest {
        let mut best = Closest {
            distance: f64::INFINITY,
            phase: Phase::Approach,
            at: 0.0,
            links: None,
        };
        for (phase, tau, [ql, qr]) in self.samples(dt) {
            let (d, links) = arms_apart(
                (&baxter.left, &baxter.left_bodies, &ql),
                (&baxter.right, &baxter.right_bodies, &qr),
                skip,
            );
            if d < best.distance {
                best = Closest {
                    distance: d,
                    phase,
                    at: tau,
                    links,
                };
            }
        }
        best
    }

    /// The least height of the arms' bodies over the table top at `table_z`
    /// (base frame), sampled as [`Motion::closest`]; the grippers' links
    /// ([`is_gripper`]) are left out from the descent to the retreat, where
    /// the gripper is at or over its grasp.
    pub fn lowest(&self, baxter: &Baxter, table_z: f64, dt: f64) -> Lowest {
        let mut best = Lowest {
            clearance: f64::INFINITY,
            phase: Phase::Approach,
            at: 0.0,
            side: Side::Left,
            link: None,
        };
        for (phase, tau, qs) in self.samples(dt) {
            for side in Side::BOTH {
                let except = |link: &str| phase.at_grasp() && is_gripper(link);
                let (z, link) = baxter.bodies(side).lowest(baxter.arm(side), &qs[index(side)], except);
                if z - table_z < best.clearance {
                    best = Lowest {
                        clearance: z - table_z,
                        phase,
                        at: tau,
                        side,
                        link,
                    };
                }
            }
        }
        best
    }
}

/// The arm model's test of one action: a motion exists, and along it the
/// arms' bodies stay `arm_clearance` apart and `table_clearance` over the table
/// top (the grippers left out at their grasps), sampled every `dt` seconds.
#[derive(Clone, Debug)]
pub struct Model<'a> {
    pub baxter: &'a Baxter,
    /// The SRDF's pairs that never need a check.
    pub skip: HashSet<(String, String)>,
    pub settings: Settings,
    /// The table top's height, base frame, metres.
    pub table_z: f64,
    pub arm_clearance: f64,
    pub table_clearance: f64,
    pub dt: f64,
}

/// Why the arm model cannot execute an action.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ArmProblem {
    #[error("{0}")]
    NoMotion(MotionError),
    #[error(
        "the arms come {:.1} mm close ({} and {}), {:.2} s into the {:?} (at least {:.0} mm)",
        .0.distance * 1e3,
        .0.links.as_ref().map_or("?", |l| l.0.as_str()),
        .0.links.as_ref().map_or("?", |l| l.1.as_str()),
        .0.at,
        .0.phase,
        .1 * 1e3
    )]
    ArmsClose(Closest, f64),
    #[error(
        "the {:?} arm's {} comes {:.1} mm over the table, {:.2} s into the {:?} (at least {:.0} mm)",
        .0.side,
        .0.link.as_deref().unwrap_or("?"),
        .0.clearance * 1e3,
        .0.at,
        .0.phase,
        .1 * 1e3
    )]
    Table(Lowest, f64),
}

impl Model<'_> {
    /// The motion of `t` from `start` (left, right) when the model can
    /// execute it, else why not (the first problem: no motion, then the arms,
    /// then the table).
    pub fn check(&self, t: &Turn, start: [&[f64]; 2]) -> Result<Motion, ArmProblem> {
        let m = plan(self.baxter, t, start, &self.settings).map_err(ArmProblem::NoMotion)?;
        let c = m.closest(self.baxter, &self.skip, self.dt);
        if c.distance < self.arm_clearance {
            return Err(ArmProblem::ArmsClose(c, self.arm_clearance));
        }
        let low = m.lowest(self.baxter, self.table_z, self.dt);
        if low.clearance < self.table_clearance {
            return Err(ArmProblem::Table(low, self.table_clearance));
        }
        Ok(m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_include_both_ends_and_keep_their_step() {
        let l = joint_line(&[0.0, 1.0], &[0.1, 0.0], 0.3);
        assert_eq!(l.first().unwrap(), &vec![0.0, 1.0]);
        assert_eq!(l.last().unwrap(), &vec![0.1, 0.0]);
        assert_eq!(l.len(), 5, "1 rad in steps of at most 0.3: 4 steps");
        assert!(l
            .windows(2)
            .all(|w| w[0].iter().zip(&w[1]).all(|(a, b)| (a - b).abs() <= 0.3 + 1e-12)));
        // No motion: the one point, twice (a path of two poses).
        assert_eq!(joint_line(&[0.5], &[0.5], 0.1).len(), 2);
        let v = vertical([0.7, 0.3], 0.0, -0.1, 0.0, 0.03);
        assert_eq!(v.len(), 5);
        assert!((v[0].translation.vector.z + 0.1).abs() < 1e-12 && v[4].translation.vector.z.abs() < 1e-12);
        let r = rotate([1.0, 0.0], [0.0, 0.0], std::f64::consts::FRAC_PI_2);
        assert!((r[0]).abs() < 1e-12 && (r[1] - 1.0).abs() < 1e-12);
    }
}
