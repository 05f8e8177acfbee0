//! Baxter's arms from its own description (issue 32 §1): the URDF's joint
//! chains from the robot's `base` frame to each gripper, forward kinematics,
//! and inverse kinematics for the grasps the planner asks for.
//!
//! The description is not part of this repository: `python3
//! tools/fetch-robot.py` fetches it (example-robot-data 6.0.0, BSD-3-Clause)
//! into `target/robots`, or where `ARTIC_ROBOTS` points ([`description_dir`]).
//!
//! Frames: the URDF's root link `base` is the cell's robot frame (x forward, y
//! to the robot's left, z up, metres; config/cells/baxter.toml). A joint's
//! `origin` places its frame in its parent link's frame (`rpy` as fixed-axis
//! roll, pitch, yaw: R = Rz·Ry·Rx); a revolute joint turns its child about its
//! `axis` in that frame by q radians. [`Chain`] is one arm's joints, fixed ones
//! included, from `base` to the gripper's frame (`left_gripper`,
//! `right_gripper`: the fingertips' centre, 0.1327 m beyond the gripper base,
//! z along the fingers).
//!
//! Inverse kinematics ([`ik`]) is damped least squares on the full pose error
//! (position and orientation), with joint limits, from a seed and then from a
//! fixed set of seeds; why our own and not the `k` crate: docs/arm-model.md.

use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Matrix6xX, Translation3, Unit, UnitQuaternion, Vector3};

pub mod bodies;
pub mod ik;
pub mod motion;
pub mod reach;
pub mod trajectory;

/// Where the robot descriptions are: `ARTIC_ROBOTS`, else `target/robots` of
/// this repository (where `tools/fetch-robot.py` puts them).
pub fn description_dir() -> PathBuf {
    match std::env::var_os("ARTIC_ROBOTS") {
        Some(d) => PathBuf::from(d),
        None => Path::new(env!("CARGO_MANIFEST_DIR")).join("../../target/robots"),
    }
}

/// The URDF of Baxter in `dir` (see [`description_dir`]).
pub fn baxter_urdf(dir: &Path) -> PathBuf {
    dir.join("baxter_description/urdf/baxter.urdf")
}

/// A description that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    #[error(
        "{path}: {message} (Baxter's description is fetched with `python3 tools/fetch-robot.py`, into \
         target/robots, or set ARTIC_ROBOTS to where it is)"
    )]
    Missing { path: String, message: String },
    #[error("{path}: {message}")]
    Invalid { path: String, message: String },
}

/// One arm.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Side {
    Left,
    Right,
}

impl Side {
    pub const BOTH: [Side; 2] = [Side::Left, Side::Right];

    /// The prefix of this arm's links and joints in Baxter's URDF.
    pub fn prefix(self) -> &'static str {
        match self {
            Side::Left => "left",
            Side::Right => "right",
        }
    }
}

/// One joint of a chain.
#[derive(Clone, Debug)]
pub struct Joint {
    pub name: String,
    /// The link it moves.
    pub child: String,
    /// The joint frame in the parent link's frame.
    pub origin: Isometry3<f64>,
    /// Revolute: the axis in the joint frame; `None` for a fixed joint.
    pub axis: Option<Unit<Vector3<f64>>>,
    /// Radians, radians per second (revolute joints).
    pub lower: f64,
    pub upper: f64,
    pub velocity: f64,
}

/// The joints from the root link to a tip link, in order; the revolute ones
/// are the chain's variables, in order ([`Chain::names`]).
#[derive(Clone, Debug)]
pub struct Chain {
    pub root: String,
    pub tip: String,
    pub joints: Vec<Joint>,
    /// Index in `joints` of each revolute joint.
    revolute: Vec<usize>,
}

/// The pose of a URDF `<origin>`: translation, then R = Rz(yaw)·Ry(pitch)·Rx(roll).
fn origin(pose: &urdf_rs::Pose) -> Isometry3<f64> {
    let [x, y, z] = pose.xyz.0;
    let [roll, pitch, yaw] = pose.rpy.0;
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(roll, pitch, yaw),
    )
}

impl Chain {
    /// The chain from `root` to `tip` in `robot`: every joint on the way must be
    /// fixed or revolute (with limits lower < upper).
    pub fn from_urdf(robot: &urdf_rs::Robot, root: &str, tip: &str) -> Result<Self, String> {
        let mut joints = Vec::new();
        let mut link = tip.to_owned();
        while link != root {
            let j = robot
                .joints
                .iter()
                .find(|j| j.child.link == link)
                .ok_or_else(|| format!("no joint leads to link {link:?} (on the way from {root:?} to {tip:?})"))?;
            let axis = match j.joint_type {
                urdf_rs::JointType::Fixed => None,
                urdf_rs::JointType::Revolute => {
                    let [x, y, z] = j.axis.xyz.0;
                    let axis = Unit::try_new(Vector3::new(x, y, z), 1e-9)
                        .ok_or_else(|| format!("joint {:?} has a zero axis", j.name))?;
                    if j.limit.lower.partial_cmp(&j.limit.upper) != Some(std::cmp::Ordering::Less) {
                        return Err(format!(
                            "joint {:?}: limits {} ≥ {}",
                            j.name, j.limit.lower, j.limit.upper
                        ));
                    }
                    Some(axis)
                }
                ref t => {
                    return Err(format!(
                        "joint {:?} is {t:?}: only fixed and revolute joints are modelled",
                        j.name
                    ))
                }
            };
            joints.push(Joint {
                name: j.name.clone(),
                child: j.child.link.clone(),
                origin: origin(&j.origin),
                axis,
                lower: j.limit.lower,
                upper: j.limit.upper,
                velocity: j.limit.velocity,
            });
            link = j.parent.link.clone();
            if joints.len() > robot.joints.len() {
                return Err(format!("the joints from {root:?} to {tip:?} form a loop"));
            }
        }
        joints.reverse();
        let revolute = (0..joints.len()).filter(|&i| joints[i].axis.is_some()).collect();
        Ok(Self {
            root: root.to_owned(),
            tip: tip.to_owned(),
            joints,
            revolute,
        })
    }

    /// Number of revolute joints (the length of a configuration).
    pub fn dof(&self) -> usize {
        self.revolute.len()
    }

    /// The revolute joints' names, in configuration order.
    pub fn names(&self) -> Vec<&str> {
        self.revolute.iter().map(|&i| self.joints[i].name.as_str()).collect()
    }

    /// The revolute joints, in configuration order.
    pub fn variables(&self) -> impl Iterator<Item = &Joint> {
        self.revolute.iter().map(|&i| &self.joints[i])
    }

    /// Is `q` within every joint's limits?
    pub fn within_limits(&self, q: &[f64]) -> bool {
        q.len() == self.dof() && self.variables().zip(q).all(|(j, &a)| j.lower <= a && a <= j.upper)
    }

    /// Every joint at the middle of its range (the seed with no other to go by).
    pub fn middle(&self) -> Vec<f64> {
        self.variables().map(|j| (j.lower + j.upper) / 2.0).collect()
    }

    /// `q` clamped into the joints' limits.
    pub fn clamp(&self, q: &mut [f64]) {
        for (j, a) in self.variables().zip(q.iter_mut()) {
            *a = a.clamp(j.lower, j.upper);
        }
    }

    /// Every link's frame in the root's frame at configuration `q` (radians, one
    /// per revolute joint): (link name, pose), root to tip.
    pub fn frames(&self, q: &[f64]) -> Vec<(&str, Isometry3<f64>)> {
        assert_eq!(q.len(), self.dof(), "a configuration of {} joints", self.dof());
        let mut t = Isometry3::identity();
        let mut k = 0;
        let mut out = Vec::with_capacity(self.joints.len());
        for j in &self.joints {
            t *= j.origin;
            if let Some(axis) = j.axis {
                t *= UnitQuaternion::from_axis_angle(&axis, q[k]);
                k += 1;
            }
            out.push((j.child.as_str(), t));
        }
        out
    }

    /// A sphere no configuration's tip leaves: the first revolute joint's
    /// origin (which no joint moves) and the sum of the lengths of the joint
    /// origins beyond it (the triangle inequality along the chain).
    pub fn reach_bound(&self) -> (Vector3<f64>, f64) {
        let first = self.revolute.first().copied().unwrap_or(self.joints.len());
        let centre = self.joints[..=first.min(self.joints.len() - 1)]
            .iter()
            .fold(Isometry3::identity(), |t, j| t * j.origin)
            .translation
            .vector;
        let radius = self.joints[first + 1..]
            .iter()
            .map(|j| j.origin.translation.vector.norm())
            .sum();
        (centre, radius)
    }

    /// The tip's pose in the root's frame at `q`.
    pub fn fk(&self, q: &[f64]) -> Isometry3<f64> {
        self.frames(q).last().map_or_else(Isometry3::identity, |f| f.1)
    }

    /// The tip's pose and the geometric Jacobian at `q`: rows 0–2 the tip's
    /// linear velocity, rows 3–5 its angular velocity (root frame), one column
    /// per revolute joint.
    pub fn jacobian(&self, q: &[f64]) -> (Isometry3<f64>, Matrix6xX<f64>) {
        let frames = self.frames(q);
        let tip = frames.last().map_or_else(Isometry3::identity, |f| f.1);
        let p = tip.translation.vector;
        let mut jac = Matrix6xX::zeros(self.dof());
        for (col, &i) in self.revolute.iter().enumerate() {
            let f = frames[i].1;
            let axis = f.rotation * self.joints[i].axis.expect("a revolute joint").into_inner();
            let lin = axis.cross(&(p - f.translation.vector));
            jac.fixed_view_mut::<3, 1>(0, col).copy_from(&lin);
            jac.fixed_view_mut::<3, 1>(3, col).copy_from(&axis);
        }
        (tip, jac)
    }
}

/// Baxter's two arms, each from `base` to its gripper frame, with their
/// collision bodies.
#[derive(Clone, Debug)]
pub struct Baxter {
    /// FNV-1a digest of the URDF's text (the reachability maps' cache key).
    pub digest: u64,
    pub left: Chain,
    pub right: Chain,
    pub left_bodies: bodies::ArmBodies,
    pub right_bodies: bodies::ArmBodies,
}

impl Baxter {
    /// Reads the URDF at `path` (see [`baxter_urdf`]).
    pub fn load(path: &Path) -> Result<Self, ModelError> {
        let shown = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| ModelError::Missing {
            path: shown.clone(),
            message: e.to_string(),
        })?;
        Self::parse(&text).map_err(|message| ModelError::Invalid { path: shown, message })
    }

    /// From a URDF's text.
    pub fn parse(text: &str) -> Result<Self, String> {
        let robot = urdf_rs::read_from_string(text).map_err(|e| e.to_string())?;
        let arm = |side: Side| Chain::from_urdf(&robot, "base", &format!("{}_gripper", side.prefix()));
        let (left, right) = (arm(Side::Left)?, arm(Side::Right)?);
        Ok(Self {
            digest: reach::fnv1a(text.as_bytes(), reach::FNV_START),
            left_bodies: bodies::ArmBodies::from_urdf(&robot, &left)?,
            right_bodies: bodies::ArmBodies::from_urdf(&robot, &right)?,
            left,
            right,
        })
    }

    pub fn bodies(&self, side: Side) -> &bodies::ArmBodies {
        match side {
            Side::Left => &self.left_bodies,
            Side::Right => &self.right_bodies,
        }
    }

    pub fn arm(&self, side: Side) -> &Chain {
        match side {
            Side::Left => &self.left,
            Side::Right => &self.right,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two revolute joints (z, then y) and a fixed tip 0.5 m along x.
    const TWO: &str = r#"<robot name="two">
      <link name="base"/><link name="a"/><link name="b"/><link name="tip"/>
      <joint name="j1" type="revolute"><parent link="base"/><child link="a"/>
        <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 0 1"/>
        <limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
      <joint name="j2" type="revolute"><parent link="a"/><child link="b"/>
        <origin xyz="0.3 0 0" rpy="0.5 0 0"/><axis xyz="0 1 0"/>
        <limit lower="-1" upper="1.5" effort="1" velocity="2"/></joint>
      <joint name="t" type="fixed"><parent link="b"/><child link="tip"/>
        <origin xyz="0.5 0 0" rpy="0 0 0"/></joint>
    </robot>"#;

    fn two() -> Chain {
        Chain::from_urdf(&urdf_rs::read_from_string(TWO).unwrap(), "base", "tip").unwrap()
    }

    #[test]
    fn a_chain_is_its_joints_from_root_to_tip() {
        let c = two();
        assert_eq!(c.names(), ["j1", "j2"]);
        assert_eq!(c.joints.len(), 3);
        // At zero: 0.3 + 0.5 along x, 0.1 up.
        let p = c.fk(&[0.0, 0.0]).translation.vector;
        assert!((p - Vector3::new(0.8, 0.0, 0.1)).norm() < 1e-12, "{p}");
        // j1 a quarter turn: the arm points along y.
        let p = c.fk(&[std::f64::consts::FRAC_PI_2, 0.0]).translation.vector;
        assert!((p - Vector3::new(0.0, 0.8, 0.1)).norm() < 1e-12, "{p}");
        assert!(c.within_limits(&[2.0, -1.0]) && !c.within_limits(&[2.0001, 0.0]));
    }

    /// The Jacobian's columns are the tip's velocity per joint: against central differences.
    #[test]
    fn the_jacobian_is_the_derivative_of_the_tip_pose() {
        let c = two();
        for q in [[0.3, -0.4], [-1.2, 1.1], [0.0, 0.0]] {
            let (_, jac) = c.jacobian(&q);
            for i in 0..2 {
                let h = 1e-6;
                let (mut a, mut b) = (q, q);
                a[i] += h;
                b[i] -= h;
                let d = ik::pose_error(&c.fk(&b), &c.fk(&a)) / (2.0 * h);
                let col = jac.column(i);
                assert!((col - d).norm() < 1e-6, "joint {i} at {q:?}: {col} vs {d}");
            }
        }
    }

    #[test]
    fn inverse_kinematics_reaches_a_reachable_tip_position() {
        let c = two();
        let target = c.fk(&[0.7, 0.9]);
        // Two joints cannot set a whole pose in general, but this one is reachable.
        let q = ik::solve(&c, &target, &[0.0, 0.0], &ik::Options::default()).unwrap();
        let e = ik::pose_error(&c.fk(&q), &target);
        assert!(e.norm() < 1e-5, "{q:?}: {e}");
        // A pose 2 m away is not: answered, not missed.
        let far = Isometry3::translation(2.0, 0.0, 0.0);
        assert!(ik::solve(&c, &far, &[0.0, 0.0], &ik::Options::default()).is_err());
    }

    #[test]
    fn a_missing_description_names_the_command_that_fetches_it() {
        let e = Baxter::load(Path::new("/nonexistent/baxter.urdf"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("tools/fetch-robot.py") && e.contains("/nonexistent/baxter.urdf"),
            "{e}"
        );
    }

    #[test]
    fn joints_the_model_cannot_use_are_named() {
        let prismatic = TWO.replace(r#"name="j2" type="revolute""#, r#"name="j2" type="prismatic""#);
        let e = Chain::from_urdf(&urdf_rs::read_from_string(&prismatic).unwrap(), "base", "tip").unwrap_err();
        assert!(e.contains("j2") && e.contains("Prismatic"), "{e}");
        let e = Chain::from_urdf(&urdf_rs::read_from_string(TWO).unwrap(), "base", "nowhere").unwrap_err();
        assert!(e.contains("nowhere"), "{e}");
    }
}
