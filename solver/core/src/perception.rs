//! Perception to knowledge base: one frame of tag poses → a configuration.
//!
//! The paper's assumption A4 ("the perceived configuration is one of the
//! discrete states") made concrete, and widened to off-grid starts
//! ([`crate::offgrid`]). A frame is a *valid configuration* when every link's
//! tag is present, lies flat on the table and the links join up at their
//! joints; otherwise it is rejected with the reason (an operator reads it in
//! the log), and the planner never sees it. A valid frame is read as
//! - a **grid** configuration when each link's yaw is within `grid_deg` of a
//!   multiple of the granularity (as the paper's discrete states), else
//! - an **off-grid** one, joint by joint: each joint's angle (joint 0: link 1's
//!   yaw; joint j: link j+1's yaw minus link j's) within `grid_deg` of the grid
//!   snaps to it, any other is kept exactly (to the millidegree) — so a person
//!   turning one link leaves one joint off the grid, not every link after it.
//!
//! `grid_deg` is half of `angle_deg`, the tolerance of everything that watches
//! motion (the debounce, the motion monitor): a real offset the grid reading
//! hides (an arm stopped 2° into a turn) plus tag noise must stay within what
//! the monitor accepts, or every command from there would be stopped as a
//! person's move.
//!
//! Tag convention (docs/ipc.md): one tag per link, at the link's centre (the
//! midpoint of its two joints, at the height of the link's axis, `thickness / 2`
//! above the table top), its x axis along the link from its first joint to its
//! second. The absolute link angle of the knowledge base is the tag's yaw.
//!
//! Poses are nalgebra's (`Isometry3`, `UnitQuaternion`, `Point3`); the wire's
//! plain numbers are converted at the protocol boundary ([`Tag::from_xyzw`],
//! [`Tag::xyzw`]), after the IPC layer has validated them (finite numbers, unit
//! quaternions, known and distinct links).

use std::fmt;

use nalgebra::{Isometry3, Point3, Quaternion, Translation3, UnitQuaternion, Vector3};

use crate::angle::Deg;
use crate::geometry::{ObjectModel, P2};

/// One observed tag: link id (1-based) and its pose in the table frame (its
/// centre, metres, and its orientation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tag {
    pub link: u16,
    pub pose: Isometry3<f64>,
}

impl Tag {
    /// A tag lying flat at `position` with its x axis at `yaw_deg` (counter-clockwise from the table's +x).
    pub fn flat(link: u16, position: [f64; 3], yaw_deg: f64) -> Self {
        Self {
            link,
            pose: Isometry3::from_parts(Translation3::from(position), flat_rotation(yaw_deg)),
        }
    }

    /// From the wire's numbers: a position and a quaternion in (x, y, z, w)
    /// order, normalised here (the IPC layer has checked its norm).
    pub fn from_xyzw(link: u16, position: [f64; 3], [x, y, z, w]: [f64; 4]) -> Self {
        Self {
            link,
            pose: Isometry3::from_parts(
                Translation3::from(position),
                UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)),
            ),
        }
    }

    /// The centre, metres.
    pub fn position(&self) -> [f64; 3] {
        self.pose.translation.vector.into()
    }

    /// The orientation in the wire's (x, y, z, w) order.
    pub fn xyzw(&self) -> [f64; 4] {
        xyzw(&self.pose.rotation)
    }

    /// [`yaw_deg`] of the tag's orientation.
    pub fn yaw_deg(&self) -> f64 {
        yaw_deg(&self.pose.rotation)
    }
}

/// How far a frame may be from the ideal discrete state and still count as it.
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct Tolerances {
    /// Largest |yaw − nearest multiple of the granularity| read as that grid
    /// angle, degrees (and, off the grid, the same for each joint). Kept tight
    /// (3°, six standard deviations of a typical tag's yaw noise): a link a few
    /// degrees off its grid angle is displaced centimetres at the tip of a long
    /// object, so anything further off is read as it is — an off-grid
    /// configuration, planned from exactly.
    pub angle_deg: f64,
    /// Largest |angle − grid angle| read as on the grid, degrees (at most half
    /// of `angle_deg`): closer than this, a yaw (or a joint) is that grid angle.
    pub grid_deg: f64,
    /// Largest tilt of a tag's z axis from the table normal, degrees.
    pub tilt_deg: f64,
    /// Largest |z − thickness/2| of a tag centre, metres.
    pub height_m: f64,
    /// Largest distance between the end of link i and the start of link i+1, metres.
    pub joint_gap_m: f64,
}

impl Default for Tolerances {
    fn default() -> Self {
        Self {
            angle_deg: 3.0,
            grid_deg: 1.5,
            tilt_deg: 10.0,
            height_m: 0.03,
            joint_gap_m: 0.03,
        }
    }
}

impl Tolerances {
    /// Every tolerance positive and finite, the angle one below half a step.
    pub fn check(&self, granularity: u16) -> Result<(), String> {
        for (name, v) in [
            ("angle_deg", self.angle_deg),
            ("grid_deg", self.grid_deg),
            ("tilt_deg", self.tilt_deg),
            ("height_m", self.height_m),
            ("joint_gap_m", self.joint_gap_m),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("{name} must be a positive number, got {v}"));
            }
        }
        if self.grid_deg * 2.0 > self.angle_deg {
            return Err(format!(
                "grid_deg {} must be at most half of angle_deg ({}): an offset the grid reading hides, plus noise, must stay within what the motion monitor accepts",
                self.grid_deg, self.angle_deg
            ));
        }
        if self.angle_deg * 2.0 >= f64::from(granularity) {
            return Err(format!(
                "angle_deg {} must be below half the granularity ({granularity}°), or a yaw could snap to two angles",
                self.angle_deg
            ));
        }
        Ok(())
    }
}

/// A frame read as a configuration.
#[derive(Clone, Debug, PartialEq)]
pub struct Perceived {
    /// Absolute link angles: grid angles, or exact ones off the grid.
    pub angles: Vec<Deg>,
    /// Joint 0 on the table, metres (from link 1's tag).
    pub base: P2,
    /// Largest error of what was snapped to the grid (yaws, or joints off the grid), degrees.
    pub max_angle_error_deg: f64,
}

impl Perceived {
    /// Is every angle on the grid of `granularity` degrees?
    pub fn on_grid(&self, granularity: u16) -> bool {
        self.angles
            .iter()
            .all(|a| a.milli() % crate::angle::grid_milli(granularity) == 0)
    }
}

/// Why a frame is not a valid discrete state.
#[derive(Clone, Debug, PartialEq)]
pub enum NotDiscrete {
    /// No tag for this link in the frame.
    Missing { link: u16 },
    /// A tag for a link the object does not have.
    UnknownLink { link: u16 },
    /// The link is tilted out of the table plane.
    OutOfPlane { link: u16, tilt_deg: f64 },
    /// The link is above (lifted) or below the table plane.
    OffTable { link: u16, height_m: f64 },
    /// Link `link` and link `link + 1` do not meet at their joint.
    Disconnected { link: u16, gap_m: f64 },
}

impl fmt::Display for NotDiscrete {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            NotDiscrete::Missing { link } => write!(f, "link {link}: no tag in this frame"),
            NotDiscrete::UnknownLink { link } => write!(f, "tag for link {link}, which the object does not have"),
            NotDiscrete::OutOfPlane { link, tilt_deg } => {
                write!(f, "link {link}: tilted {tilt_deg:.1}° out of the table plane")
            }
            NotDiscrete::OffTable { link, height_m } => {
                write!(f, "link {link}: {:.1} cm off the table plane", height_m * 100.0)
            }
            NotDiscrete::Disconnected { link, gap_m } => {
                write!(f, "links {link} and {}: joint gap {:.1} cm", link + 1, gap_m * 100.0)
            }
        }
    }
}

/// Yaw of an orientation: the direction of its x axis seen from above,
/// counter-clockwise from the table's +x, degrees in [0, 360).
pub fn yaw_deg(q: &UnitQuaternion<f64>) -> f64 {
    let x = q * Vector3::x();
    x.y.atan2(x.x).to_degrees().rem_euclid(360.0)
}

/// Angle between an orientation's z axis and the table's normal, degrees.
pub fn tilt_deg(q: &UnitQuaternion<f64>) -> f64 {
    (q * Vector3::z()).z.clamp(-1.0, 1.0).acos().to_degrees()
}

/// The norm of a quaternion in the wire's (x, y, z, w) order (1 for an orientation).
pub fn norm_xyzw([x, y, z, w]: [f64; 4]) -> f64 {
    Quaternion::new(w, x, y, z).norm()
}

/// An orientation in the wire's (x, y, z, w) order.
pub fn xyzw(q: &UnitQuaternion<f64>) -> [f64; 4] {
    q.coords.into()
}

/// The orientation of a tag lying flat with the given yaw (degrees).
pub fn flat_rotation(yaw_deg: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw_deg.to_radians())
}

/// Reads one frame as a discrete state of `object` at `granularity` degrees.
pub fn perceive(
    tags: &[Tag],
    object: &ObjectModel,
    granularity: u16,
    tol: &Tolerances,
) -> Result<Perceived, NotDiscrete> {
    let n = object.links();
    let mut by_link: Vec<Option<&Tag>> = vec![None; n];
    for t in tags {
        match by_link.get_mut(usize::from(t.link).wrapping_sub(1)) {
            Some(slot) => *slot = Some(t),
            None => return Err(NotDiscrete::UnknownLink { link: t.link }),
        }
    }
    let g = f64::from(granularity);
    let mut yaws_deg = Vec::with_capacity(n);
    for (i, slot) in by_link.iter().enumerate() {
        let link = i as u16 + 1;
        let t = slot.ok_or(NotDiscrete::Missing { link })?;
        let tilt = tilt_deg(&t.pose.rotation);
        if tilt > tol.tilt_deg {
            return Err(NotDiscrete::OutOfPlane { link, tilt_deg: tilt });
        }
        let height = t.pose.translation.z - object.thickness / 2.0;
        if height.abs() > tol.height_m {
            return Err(NotDiscrete::OffTable { link, height_m: height });
        }
        yaws_deg.push(t.yaw_deg());
    }
    // The grid angle nearest to `x` degrees and the error, when within the tolerance.
    let snap = |x: f64| {
        let steps = (x / g).round();
        let err = (x - steps * g).abs();
        (err <= tol.grid_deg).then_some((steps * g, err))
    };
    let mut max_err: f64 = 0.0;
    let angles: Vec<Deg> = match yaws_deg.iter().map(|&y| snap(y)).collect::<Option<Vec<_>>>() {
        Some(grid) => grid
            .into_iter()
            .map(|(a, err)| {
                max_err = max_err.max(err);
                Deg::nearest(a)
            })
            .collect(),
        None => {
            // Off the grid: joint by joint, each snapped when within the tolerance.
            let mut out = Vec::with_capacity(n);
            let mut abs = 0.0;
            for i in 0..n {
                let joint = if i == 0 {
                    yaws_deg[0]
                } else {
                    yaws_deg[i] - yaws_deg[i - 1]
                };
                let joint = match snap(joint) {
                    Some((a, err)) => {
                        max_err = max_err.max(err);
                        a
                    }
                    None => joint,
                };
                abs += joint;
                out.push(Deg::nearest(abs));
            }
            out
        }
    };
    // Joint points from the measured poses: each link's two ends, half its
    // length either side of its tag along the tag's yaw (the link lies flat: a
    // tilt within the tolerance is the tag's noise).
    let ends: Vec<(P2, P2)> = by_link
        .iter()
        .zip(&yaws_deg)
        .zip(&object.lengths)
        .map(|((t, &yaw), &len)| {
            let t = t.expect("every link checked above");
            let link = Isometry3::from_parts(t.pose.translation, flat_rotation(yaw));
            let end = |x: f64| {
                let p = link * Point3::new(x, 0.0, 0.0);
                [p.x, p.y]
            };
            (end(-len / 2.0), end(len / 2.0))
        })
        .collect();
    for (i, w) in ends.windows(2).enumerate() {
        let gap = (w[0].1[0] - w[1].0[0]).hypot(w[0].1[1] - w[1].0[1]);
        if gap > tol.joint_gap_m {
            return Err(NotDiscrete::Disconnected {
                link: i as u16 + 1,
                gap_m: gap,
            });
        }
    }
    Ok(Perceived {
        angles,
        base: ends[0].0,
        max_angle_error_deg: max_err,
    })
}

/// Accepts a configuration only after `frames` consecutive frames agree on it
/// over at least `still_ns`.
///
/// Frames agree when every link's angle is within `tolerance` of the first
/// frame of the run (the noise of an off-grid reading; grid readings are
/// snapped, so they agree only when equal), and the configuration reported is
/// that first frame's, so a still object is one configuration however its tags
/// flicker. The time makes "still" independent of the camera rate: a link
/// turning faster than `tolerance` per `still_ns` is never still, however many
/// frames a fast camera takes of it. Pure: times arrive as arguments.
#[derive(Clone, Debug)]
pub struct Debouncer {
    frames: usize,
    tolerance: Deg,
    still_ns: u64,
    /// The run's first frame and when it arrived; frames counted; reported yet?
    candidate: Option<(Vec<Deg>, u64)>,
    seen: usize,
    reported: bool,
}

/// Are `a` and `b` within `tolerance` of each other, link by link (the short way round)?
pub fn within(a: &[Deg], b: &[Deg], tolerance: Deg) -> bool {
    a.len() == b.len()
        && a.iter().zip(b).all(|(x, y)| {
            crate::angle::short_way(i64::from(x.milli()) - i64::from(y.milli())).abs() <= i64::from(tolerance.milli())
        })
}

impl Debouncer {
    /// `frames` ≥ 1; 1 frame and 0 ns accept every valid frame at once.
    pub fn new(frames: usize, tolerance: Deg, still_ns: u64) -> Self {
        Self {
            frames: frames.max(1),
            tolerance,
            still_ns,
            candidate: None,
            seen: 0,
            reported: false,
        }
    }

    /// Feeds one frame's result (received at `now_ns`); returns the
    /// configuration on the frame that makes it stable. An invalid frame resets
    /// the count (a moving link is not a state).
    pub fn push(&mut self, frame: Option<&[Deg]>, now_ns: u64) -> Option<Vec<Deg>> {
        let Some(cfg) = frame else {
            self.candidate = None;
            self.seen = 0;
            return None;
        };
        match &self.candidate {
            Some((c, _)) if within(c, cfg, self.tolerance) => self.seen += 1,
            _ => {
                self.candidate = Some((cfg.to_vec(), now_ns));
                self.seen = 1;
                self.reported = false;
            }
        }
        let (c, since) = self.candidate.as_ref().expect("a candidate");
        let stable = self.seen >= self.frames && now_ns.saturating_sub(*since) >= self.still_ns;
        if stable && !self.reported {
            self.reported = true;
            return Some(c.clone());
        }
        None
    }

    /// Frames the debounce needs.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// The current run of agreeing frames: when its first frame arrived, and how
    /// many frames it has (this one included); `None` after an invalid frame.
    pub fn run(&self) -> Option<(u64, usize)> {
        self.candidate.as_ref().map(|(_, since)| (*since, self.seen))
    }
}

/// Lets short runs of frames that miss a tag (a detection dropped, a tag
/// occluded for an instant) pass as "nothing new", instead of as motion.
///
/// A longer run is not passed over: a hand moving a link covers its tag, so
/// after `allowed` consecutive frames missing a tag the object counts as not
/// discrete again. Any other result ends the run.
#[derive(Clone, Debug)]
pub struct MissingTags {
    allowed: usize,
    run: usize,
}

impl MissingTags {
    /// `allowed` = 0 passes over none (every missing tag is a non-discrete frame).
    pub fn new(allowed: usize) -> Self {
        Self { allowed, run: 0 }
    }

    /// Whether to pass over this frame's result: it misses a tag, and fewer
    /// than `allowed` frames before it in a row did.
    pub fn pass_over<T>(&mut self, result: &Result<T, NotDiscrete>) -> bool {
        if matches!(result, Err(NotDiscrete::Missing { .. })) {
            self.run += 1;
            self.run <= self.allowed
        } else {
            self.run = 0;
            false
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn short_runs_of_missing_tags_are_passed_over_and_long_ones_are_not() {
        let missing: Result<(), NotDiscrete> = Err(NotDiscrete::Missing { link: 2 });
        let between: Result<(), NotDiscrete> = Err(NotDiscrete::OffTable { link: 2, height_m: 0.1 });
        let mut m = MissingTags::new(2);
        // Two in a row are passed over, the third is not, nor any after it.
        let run: Vec<bool> = (0..4).map(|_| m.pass_over(&missing)).collect();
        assert_eq!(run, [true, true, false, false]);
        // A valid frame ends the run: two more are passed over.
        assert!(!m.pass_over(&Ok(())));
        assert!(m.pass_over(&missing) && m.pass_over(&missing) && !m.pass_over(&missing));
        // Any other reason is never passed over, and ends the run.
        assert!(!m.pass_over(&between));
        assert!(m.pass_over(&missing));
        let mut none = MissingTags::new(0);
        assert!(!none.pass_over(&missing));
    }

    fn object(n: usize) -> ObjectModel {
        ObjectModel::uniform("t", n, 0.2, 0.03)
    }

    /// Tags of a chain with the given real-valued yaws (independent of `perceive`).
    fn tags(obj: &ObjectModel, base: P2, yaws: &[f64]) -> Vec<Tag> {
        let mut p = base;
        let mut out = Vec::new();
        for (i, (&y, &len)) in yaws.iter().zip(&obj.lengths).enumerate() {
            let (s, c) = y.to_radians().sin_cos();
            let q = p;
            p = [p[0] + len * c, p[1] + len * s];
            // A turn of y about z, written out (x, y, z, w).
            let h = y.to_radians() / 2.0;
            out.push(Tag::from_xyzw(
                i as u16 + 1,
                [(q[0] + p[0]) / 2.0, (q[1] + p[1]) / 2.0, obj.thickness / 2.0],
                [0.0, 0.0, h.sin(), h.cos()],
            ));
        }
        out
    }

    #[test]
    fn yaw_tilt_and_the_wire_order_match_the_written_out_formulas() {
        // Oracle: the ZYX yaw and the z axis's z component of a unit quaternion
        // (x, y, z, w), written out; random orientations, tilted ones included.
        let mut rng = crate::rng::Rng::new(11);
        for _ in 0..2000 {
            let raw = [0; 4].map(|_| rng.gaussian(1.0));
            let norm = raw.iter().map(|v| v * v).sum::<f64>().sqrt();
            let [x, y, z, w] = raw.map(|v| v / norm);
            let t = Tag::from_xyzw(1, [0.1, -0.2, 0.3], raw);
            let want_yaw = (2.0 * (w * z + x * y))
                .atan2(1.0 - 2.0 * (y * y + z * z))
                .to_degrees()
                .rem_euclid(360.0);
            let d = (t.yaw_deg() - want_yaw).abs();
            assert!(d.min(360.0 - d) < 1e-9, "yaw {} vs {want_yaw}", t.yaw_deg());
            let want_tilt = (1.0 - 2.0 * (x * x + y * y)).clamp(-1.0, 1.0).acos().to_degrees();
            assert!(
                (tilt_deg(&t.pose.rotation) - want_tilt).abs() < 1e-5,
                "acos is steep near 0: 1e-16 in z is 1e-6°"
            );
            // The wire order round-trips (up to the quaternion's sign).
            let back = t.xyzw();
            let same = back.iter().zip([x, y, z, w]).all(|(a, b)| (a - b).abs() < 1e-12);
            let negated = back.iter().zip([x, y, z, w]).all(|(a, b)| (a + b).abs() < 1e-12);
            assert!(same || negated, "{back:?} vs {:?}", [x, y, z, w]);
            assert_eq!(t.position(), [0.1, -0.2, 0.3]);
        }
        // A flat tag: no tilt, its yaw, and (0, 0, sin(yaw/2), cos(yaw/2)).
        for yaw in [0.0, 37.5, 90.0, 181.0, 359.9] {
            let t = Tag::flat(2, [0.0; 3], yaw);
            assert!((t.yaw_deg() - yaw).abs() < 1e-9 && tilt_deg(&t.pose.rotation) < 1e-5);
            let h = f64::to_radians(yaw) / 2.0;
            let q = t.xyzw();
            assert!(q[0] == 0.0 && q[1] == 0.0 && (q[2] - h.sin()).abs() < 1e-15 && (q[3] - h.cos()).abs() < 1e-15);
        }
    }

    #[test]
    fn figure4_start_is_read_back() {
        let obj = object(5);
        let t = tags(&obj, [0.7, 0.3], &[90.0, 180.0, 180.0, 270.0, 270.0]);
        let p = perceive(&t, &obj, 90, &Tolerances::default()).unwrap();
        assert_eq!(p.angles, [90, 180, 180, 270, 270]);
        assert!(p.on_grid(90));
        assert!((p.base[0] - 0.7).abs() < 1e-9 && (p.base[1] - 0.3).abs() < 1e-9);
    }

    #[test]
    fn each_rejection_names_its_link() {
        let obj = object(3);
        let tol = Tolerances::default();
        let good = tags(&obj, [0.5, 0.0], &[0.0, 90.0, 90.0]);
        assert!(perceive(&good, &obj, 90, &tol).is_ok());

        let missing: Vec<Tag> = good.iter().copied().filter(|t| t.link != 2).collect();
        assert_eq!(
            perceive(&missing, &obj, 90, &tol),
            Err(NotDiscrete::Missing { link: 2 })
        );

        let mut unknown = good.clone();
        unknown[0].link = 9;
        assert_eq!(
            perceive(&unknown, &obj, 90, &tol),
            Err(NotDiscrete::UnknownLink { link: 9 })
        );

        let mut tilted = good.clone();
        let h = 20f64.to_radians() / 2.0;
        tilted[2] = Tag::from_xyzw(3, tilted[2].position(), [h.sin(), 0.0, 0.0, h.cos()]);
        assert!(matches!(
            perceive(&tilted, &obj, 90, &tol),
            Err(NotDiscrete::OutOfPlane { link: 3, .. })
        ));

        let mut lifted = good.clone();
        lifted[1].pose.translation.z += 0.1;
        assert!(matches!(
            perceive(&lifted, &obj, 90, &tol),
            Err(NotDiscrete::OffTable { link: 2, .. })
        ));

        let mut apart = good.clone();
        apart[2].pose.translation.x += 0.1;
        assert!(matches!(
            perceive(&apart, &obj, 90, &tol),
            Err(NotDiscrete::Disconnected { link: 2, .. })
        ));
    }

    #[test]
    fn tolerances_are_checked_against_the_granularity() {
        assert!(Tolerances::default().check(90).is_ok());
        assert!(Tolerances::default().check(20).is_ok());
        assert!(Tolerances::default().check(5).unwrap_err().contains("angle_deg"));
        let bad = Tolerances {
            height_m: f64::NAN,
            ..Tolerances::default()
        };
        assert!(bad.check(90).unwrap_err().contains("height_m"));
    }

    fn deg(a: &[f64]) -> Vec<Deg> {
        a.iter().map(|&d| Deg::nearest(d)).collect()
    }

    #[test]
    fn debounce_needs_consecutive_agreeing_frames() {
        let tol = Deg::nearest(3.0);
        let mut d = Debouncer::new(3, tol, 0);
        let (a, b) = (deg(&[90.0, 180.0]), deg(&[90.0, 270.0]));
        assert_eq!(d.push(Some(&a), 0), None);
        assert_eq!(d.push(Some(&a), 0), None);
        assert_eq!(d.push(None, 0), None);
        assert_eq!(d.push(Some(&a), 0), None);
        assert_eq!(d.push(Some(&b), 0), None);
        assert_eq!(d.push(Some(&b), 0), None);
        assert_eq!(d.push(Some(&b), 0), Some(b.clone()));
        // Stable already: no second report until it changes.
        assert_eq!(d.push(Some(&b), 0), None);
        // Off the grid, noise within the tolerance is one configuration: the first frame's.
        let mut d = Debouncer::new(3, tol, 0);
        let noisy = [deg(&[90.0, 217.5]), deg(&[90.0, 219.9]), deg(&[90.0, 215.1])];
        assert_eq!(d.push(Some(&noisy[0]), 0), None);
        assert_eq!(d.push(Some(&noisy[1]), 0), None);
        assert_eq!(d.push(Some(&noisy[2]), 0), Some(noisy[0].clone()));
        // 3.1° away from the first frame: a new run.
        let mut d = Debouncer::new(2, tol, 0);
        assert_eq!(d.push(Some(&deg(&[0.0, 217.5])), 0), None);
        assert_eq!(d.push(Some(&deg(&[0.0, 220.6])), 0), None);
        assert_eq!(d.push(Some(&deg(&[0.0, 220.6])), 0), Some(deg(&[0.0, 220.6])));
        // A fast camera on a slowly turning link (0.2° a frame): enough frames agree,
        // but never for 60 ms, so it is never still; once it stops, it is.
        let ms = 1_000_000;
        let mut d = Debouncer::new(3, tol, 60 * ms);
        for i in 0..200u64 {
            let turning = deg(&[0.0, 200.0 + 0.2 * i as f64]);
            assert_eq!(d.push(Some(&turning), i * ms), None, "frame {i}");
        }
        let stopped = deg(&[0.0, 240.0]);
        let reports: Vec<(u64, Vec<Deg>)> = (200..300u64)
            .filter_map(|i| d.push(Some(&stopped), i * ms).map(|c| (i, c)))
            .collect();
        // One report, within the tolerance of where it stopped (the run may have
        // begun in the last 3° of the turn), 60 ms after that run began.
        assert_eq!(reports.len(), 1, "{reports:?}");
        assert!(
            reports[0].0 <= 260 && within(&reports[0].1, &stopped, tol),
            "{reports:?}"
        );
        assert!(within(&deg(&[359.0]), &deg(&[1.0]), Deg::nearest(2.0)));
        assert!(!within(&deg(&[359.0]), &deg(&[1.0]), Deg::nearest(1.9)));
    }

    #[test]
    fn an_off_grid_frame_is_read_joint_by_joint() {
        let obj = object(4);
        let tol = Tolerances::default();
        // A person turned link 2 by 37.5° (joint 1); link 4's tag reads 1° off its
        // joint's grid angle, link 1's 1.4° off the table's: both snap.
        let t = tags(&obj, [0.5, 0.0], &[1.4, 38.9, 38.9, 129.9]);
        let p = perceive(&t, &obj, 90, &tol).unwrap();
        assert_eq!(p.angles, deg(&[0.0, 37.5, 37.5, 127.5]));
        assert!(!p.on_grid(90));
        assert!((p.max_angle_error_deg - 1.4).abs() < 1e-9, "{}", p.max_angle_error_deg);
        // Within grid_deg of the grid everywhere: a grid configuration, as the paper's.
        let t = tags(&obj, [0.5, 0.0], &[1.4, 88.6, 91.0, 180.0]);
        assert_eq!(perceive(&t, &obj, 90, &tol).unwrap().angles, [0, 90, 90, 180]);
        // An arm stopped 2.2° into a turn of link 1 (soak seed 2026, episode 116 of
        // 117c761: read on the grid, the 7 × 20 cm object's far end was 5 cm from
        // where the plan put it): read as it lies.
        let t = tags(&obj, [0.5, 0.0], &[2.2, 92.2, 92.2, 182.2]);
        assert_eq!(
            perceive(&t, &obj, 90, &tol).unwrap().angles,
            deg(&[2.2, 92.2, 92.2, 182.2])
        );
        assert!(Tolerances { grid_deg: 1.6, ..tol }
            .check(90)
            .unwrap_err()
            .contains("half of angle_deg"));
    }

    proptest! {
        /// Any discrete configuration, rendered with noise below the tolerances, reads back exactly.
        #[test]
        fn noisy_discrete_frames_read_back(
            g in prop::sample::select(vec![10u16, 30, 45, 90]),
            raw in prop::collection::vec(0u16..360, 1..12),
            noise in prop::collection::vec(-1.0f64..1.0, 12),
            bx in -1.0f64..1.0, by in -1.0f64..1.0,
        ) {
            let obj = object(raw.len());
            let tol = Tolerances { angle_deg: f64::from(g) * 0.4, grid_deg: f64::from(g) * 0.2, ..Tolerances::default() };
            let angles: Vec<u16> = raw.iter().map(|a| a / g * g).collect();
            let yaws: Vec<f64> = angles.iter().zip(&noise).map(|(&a, &e)| f64::from(a) + e * tol.grid_deg * 0.9).collect();
            let p = perceive(&tags(&obj, [bx, by], &yaws), &obj, g, &tol).unwrap();
            prop_assert_eq!(p.angles, angles);
            prop_assert!(p.max_angle_error_deg <= tol.grid_deg);
        }
    }
}
