//! Geometry of the object on the table and of the robot cell (first part of the
//! geometry issue): the object and cell models read from TOML, the placement of
//! the links for a configuration, and exact checks of one configuration —
//! self-collision, folding, table and reach — with rule ids g1…g4.
//!
//! Frame: the robot frame, x forward, y to the robot's left, metres; angles are
//! absolute link angles in degrees, counter-clockwise from +x. Link i is the
//! rectangle of length λ_i and width = thickness centred on the segment from
//! joint point p(i−1) to p(i); p(0) is the object's base point.
//!
//! This is the validator's side of the one definition of "executable"
//! (docs/geometry.md, "Executable: the one definition"): plain f64 geometry
//! (separating axes and point–segment distances on rectangles), and every
//! rotation checked over its whole arc by *conservative advancement* — the
//! condition is evaluated at an angle, and the next angle is as far as the
//! condition's slack divided by the fastest speed of a moving point, so nothing
//! between two evaluations can violate it. The planner (`motion.rs`) checks
//! the same definition with different code (closed-form arc extremes and
//! contact events); the property tests hold the two against each other. The
//! tolerances live in [`tol`] and nowhere else. This module must never plan.

use nalgebra::{Point2, UnitComplex, Vector2};
use serde::{Deserialize, Serialize};

/// An articulated object: per-link lengths and a common thickness (metres).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectModel {
    pub name: String,
    /// Length of links 1..n, metres.
    pub lengths: Vec<f64>,
    /// Width of every link, metres.
    pub thickness: f64,
}

/// One arm: where its shoulder is on the table plane and how far it reaches.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Arm {
    pub base: [f64; 2],
    pub reach: f64,
}

/// The robot cell: table, two arms, limits.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Cell {
    /// Table rectangle `[x_min, y_min]` – `[x_max, y_max]`, metres.
    pub table_min: [f64; 2],
    pub table_max: [f64; 2],
    pub left: Arm,
    pub right: Arm,
    /// Smallest distance between the two grippers, metres.
    pub min_gripper_spacing: f64,
    /// Largest fold between adjacent links, degrees (180 would put a link back onto its neighbour).
    pub max_fold_deg: f64,
    /// Where the object's base point p(0) lies unless perception says otherwise.
    pub object_base: [f64; 2],
    /// Clearance the planner keeps between the object and the table edge in every
    /// state and motion it creates, metres (default 0). The start state is what
    /// perception reports and is only required to be on the table; this margin
    /// absorbs the error of the perceived base point, so that a replan from a
    /// noisy perception of a planned state does not find its start off the table.
    #[serde(default)]
    pub edge_clearance: f64,
    /// Distance the planner keeps between the cores of non-adjacent links in
    /// every motion it creates, metres (default 0): perception reads a joint
    /// off the grid to within about a degree (tag yaw noise), so the object in
    /// the world can lie millimetres from where a plan from that reading
    /// places it, and a plan that passes two links closer than that can fold
    /// the real object through itself. From a state already tighter (a
    /// perceived start), a motion may not bring links closer than that
    /// state's own least distance (rule 2 of docs/geometry.md).
    #[serde(default)]
    pub link_clearance: f64,
}

/// A model file that cannot be used, naming the key.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    #[error("{path}: {message}")]
    Read { path: String, message: String },
    #[error("{path}: key `{key}`: {message}")]
    Invalid { path: String, key: String, message: String },
}

fn read_toml<T: serde::de::DeserializeOwned>(path: &std::path::Path) -> Result<T, ModelError> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| ModelError::Read {
        path: name.clone(),
        message: e.to_string(),
    })?;
    toml::from_str(&text).map_err(|e| ModelError::Read {
        path: name,
        message: e.to_string(),
    })
}

fn positive(path: &str, key: &str, v: f64) -> Result<(), ModelError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(ModelError::Invalid {
            path: path.into(),
            key: key.into(),
            message: format!("must be a positive number of metres, got {v}"),
        })
    }
}

impl ObjectModel {
    /// `links` links of the same `length`, all `thickness` wide (not validated).
    pub fn uniform(name: impl Into<String>, links: usize, length: f64, thickness: f64) -> Self {
        Self {
            name: name.into(),
            lengths: vec![length; links],
            thickness,
        }
    }

    /// Reads and validates an object file (`config/objects/*.toml`).
    pub fn load(path: &std::path::Path) -> Result<Self, ModelError> {
        let m: Self = read_toml(path)?;
        m.validate(&path.display().to_string())?;
        Ok(m)
    }

    pub fn validate(&self, path: &str) -> Result<(), ModelError> {
        if self.lengths.is_empty() {
            return Err(ModelError::Invalid {
                path: path.into(),
                key: "lengths".into(),
                message: "the object needs at least one link".into(),
            });
        }
        let keys = (0..self.lengths.len()).map(|i| format!("lengths[{i}]"));
        for (key, v) in keys
            .zip(self.lengths.iter().copied())
            .chain([("thickness".into(), self.thickness)])
        {
            positive(path, &key, v)?;
            if v <= 2.0 * tol::TOUCH {
                return Err(ModelError::Invalid {
                    path: path.into(),
                    key,
                    message: format!("must exceed {} m (twice tol::TOUCH), got {v}", 2.0 * tol::TOUCH),
                });
            }
        }
        Ok(())
    }

    pub fn links(&self) -> usize {
        self.lengths.len()
    }

    /// Does this object fit a KB of `links` links? The error says which differ.
    pub fn fits(&self, links: usize) -> Result<(), String> {
        if self.links() == links {
            Ok(())
        } else {
            Err(format!(
                "the object {} has {} links but the KB has {links}",
                self.name,
                self.links()
            ))
        }
    }
}

impl Cell {
    /// Reads and validates a cell file (`config/cells/*.toml`).
    pub fn load(path: &std::path::Path) -> Result<Self, ModelError> {
        let c: Self = read_toml(path)?;
        c.validate(&path.display().to_string())?;
        Ok(c)
    }

    pub fn validate(&self, path: &str) -> Result<(), ModelError> {
        let bad = |key: &str, message: String| {
            Err(ModelError::Invalid {
                path: path.into(),
                key: key.into(),
                message,
            })
        };
        for (key, v) in [
            ("table_min", self.table_min),
            ("table_max", self.table_max),
            ("object_base", self.object_base),
            ("left.base", self.left.base),
            ("right.base", self.right.base),
        ] {
            if !v.iter().all(|x| x.is_finite()) {
                return bad(key, format!("must be finite, got {v:?}"));
            }
        }
        if self.table_min[0] >= self.table_max[0] || self.table_min[1] >= self.table_max[1] {
            return bad(
                "table_max",
                format!(
                    "must exceed table_min in x and y: {:?} vs {:?}",
                    self.table_max, self.table_min
                ),
            );
        }
        positive(path, "left.reach", self.left.reach)?;
        positive(path, "right.reach", self.right.reach)?;
        if !(self.min_gripper_spacing.is_finite() && self.min_gripper_spacing >= 0.0) {
            return bad(
                "min_gripper_spacing",
                format!(
                    "must be a non-negative number of metres, got {}",
                    self.min_gripper_spacing
                ),
            );
        }
        let half = (self.table_max[0] - self.table_min[0]).min(self.table_max[1] - self.table_min[1]) / 2.0;
        for (key, v) in [
            ("edge_clearance", self.edge_clearance),
            ("link_clearance", self.link_clearance),
        ] {
            if !(v.is_finite() && v >= 0.0 && v < half) {
                return bad(
                    key,
                    format!("must be a non-negative number of metres below half the table's width ({half}), got {v}"),
                );
            }
        }
        if !(self.max_fold_deg.is_finite() && self.max_fold_deg > 0.0 && self.max_fold_deg < 180.0) {
            return bad(
                "max_fold_deg",
                format!("must lie strictly between 0 and 180 degrees, got {}", self.max_fold_deg),
            );
        }
        Ok(())
    }
}

/// How far from the joint the holding arm grips the held link (half the link
/// when it is shorter than twice this), metres — rule 5 of docs/geometry.md.
pub const HOLD_OFFSET: f64 = 0.05;

/// A point on the table plane.
pub type P2 = [f64; 2];

/// The joint points p(0..=n) of a configuration: base point plus absolute angles (degrees).
/// Angles are grid degrees (`u16`), exact angles ([`crate::model::Deg`]) or any real degrees.
pub fn joint_points<A: Copy + Into<f64>>(object: &ObjectModel, base: P2, angles_deg: &[A]) -> Vec<P2> {
    let mut pts = Vec::with_capacity(angles_deg.len() + 1);
    let mut p = base;
    pts.push(p);
    for (&len, &a) in object.lengths.iter().zip(angles_deg) {
        let along = UnitComplex::new(a.into().to_radians()) * Vector2::new(len, 0.0);
        p = (Point2::from(p) + along).into();
        pts.push(p);
    }
    pts
}

/// The four corners of the rectangle of a link from `a` to `b` with width `w`.
pub fn link_corners(a: P2, b: P2, w: f64) -> [P2; 4] {
    let d = [b[0] - a[0], b[1] - a[1]];
    let len = (d[0] * d[0] + d[1] * d[1]).sqrt().max(f64::MIN_POSITIVE);
    let n = [-d[1] / len * w / 2.0, d[0] / len * w / 2.0];
    [
        [a[0] + n[0], a[1] + n[1]],
        [b[0] + n[0], b[1] + n[1]],
        [b[0] - n[0], b[1] - n[1]],
        [a[0] - n[0], a[1] - n[1]],
    ]
}

/// The core of the link from `a` to `b` of width `w`: its rectangle shrunk by
/// [`tol::TOUCH`] on every side.
pub fn core_corners(a: P2, b: P2, w: f64) -> [P2; 4] {
    shrunk_corners(a, b, w, tol::TOUCH)
}

/// The rectangle of the link from `a` to `b` of width `w`, shrunk by `m` on
/// every side (grown when `m` is negative).
pub fn shrunk_corners(a: P2, b: P2, w: f64, m: f64) -> [P2; 4] {
    let d = [b[0] - a[0], b[1] - a[1]];
    let len = (d[0] * d[0] + d[1] * d[1]).sqrt().max(f64::MIN_POSITIVE);
    let u = [d[0] / len * m, d[1] / len * m];
    link_corners([a[0] + u[0], a[1] + u[1]], [b[0] - u[0], b[1] - u[1]], w - 2.0 * m)
}

/// The middle of the segment `a`–`b` (where the turning arm grasps a link).
pub fn midpoint(a: P2, b: P2) -> P2 {
    [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0]
}

/// Where the holding arm grasps the held link (rule 5 of docs/geometry.md): on
/// its centre line from the joint `pivot` towards its other end `other`,
/// [`HOLD_OFFSET`] from the joint or half the link (`length`) when shorter.
pub fn hold_grasp(pivot: P2, other: P2, length: f64) -> P2 {
    let t = HOLD_OFFSET.min(length / 2.0) / length;
    [
        pivot[0] + (other[0] - pivot[0]) * t,
        pivot[1] + (other[1] - pivot[1]) * t,
    ]
}

/// The definition's grasp points of `mv` from the joint points `pts` (rule 5 of
/// docs/geometry.md): the turned link's middle, and — unless link 1 turns about
/// the fixed reference — the held link's [`hold_grasp`] from the pivot.
pub fn grasps(object: &ObjectModel, pts: &[P2], mv: crate::model::Move) -> (P2, Option<P2>) {
    let link = usize::from(mv.link);
    let held = usize::from(mv.hold());
    let turn = midpoint(pts[link - 1], pts[link]);
    let hold = (1..pts.len()).contains(&held).then(|| {
        let other = match mv.side {
            crate::model::Side::Forward => pts[held - 1],
            crate::model::Side::Backward => pts[held],
        };
        hold_grasp(pts[mv.joint()], other, object.lengths[held - 1])
    });
    (turn, hold)
}

/// Do two convex polygons (closed) intersect? Separating axes.
pub fn intersect(a: &[P2], b: &[P2]) -> bool {
    for poly in [a, b] {
        for i in 0..poly.len() {
            let p = poly[i];
            let q = poly[(i + 1) % poly.len()];
            let axis = [-(q[1] - p[1]), q[0] - p[0]];
            let project = |v: &P2| v[0] * axis[0] + v[1] * axis[1];
            let (amin, amax) = a
                .iter()
                .map(project)
                .fold((f64::MAX, f64::MIN), |(lo, hi), x| (lo.min(x), hi.max(x)));
            let (bmin, bmax) = b
                .iter()
                .map(project)
                .fold((f64::MAX, f64::MIN), |(lo, hi), x| (lo.min(x), hi.max(x)));
            if amax < bmin || bmax < amin {
                return false;
            }
        }
    }
    true
}

fn point_segment_distance(p: P2, a: P2, b: P2) -> f64 {
    let d = [b[0] - a[0], b[1] - a[1]];
    let l2 = d[0] * d[0] + d[1] * d[1];
    let t = if l2 > 0.0 {
        (((p[0] - a[0]) * d[0] + (p[1] - a[1]) * d[1]) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let c = [a[0] + t * d[0], a[1] + t * d[1]];
    ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2)).sqrt()
}

/// The distance between two convex polygons, 0 when they intersect (for
/// disjoint convex polygons it is attained between a vertex and an edge).
pub fn polygon_distance(a: &[P2], b: &[P2]) -> f64 {
    if intersect(a, b) {
        return 0.0;
    }
    let mut best = f64::MAX;
    for (p, q) in [(a, b), (b, a)] {
        for &v in p {
            for i in 0..q.len() {
                best = best.min(point_segment_distance(v, q[i], q[(i + 1) % q.len()]));
            }
        }
    }
    best
}

/// Do the links `a` and `b` (core corners) collide: closer than [`tol::NUM`]?
pub fn cores_collide(a: &[P2], b: &[P2]) -> bool {
    polygon_distance(a, b) <= tol::NUM
}

/// The margin of the corners: the smallest distance of any inside the table's
/// edge (negative outside).
pub fn margin<'a>(cell: &Cell, corners: impl IntoIterator<Item = &'a P2>) -> f64 {
    corners.into_iter().fold(f64::MAX, |m, c| {
        m.min(c[0] - cell.table_min[0])
            .min(cell.table_max[0] - c[0])
            .min(c[1] - cell.table_min[1])
            .min(cell.table_max[1] - c[1])
    })
}

/// The margin a move from a state with margin `m` must keep (rule 3 of
/// docs/geometry.md): min(edge clearance, m), never below −TABLE, so that margins
/// cannot creep past the table tolerance by NUM per move.
pub fn required_margin(cell: &Cell, m: f64) -> f64 {
    cell.edge_clearance.min(m.max(-tol::TABLE))
}

/// The least distance between the cores of two non-adjacent links of a placed
/// configuration (joint points `pts`), or `limit` when every such pair is at
/// least `limit` apart (pairs whose bounding discs are that far apart are not
/// measured); `f64::INFINITY` as `limit` measures every pair.
pub fn link_distance(object: &ObjectModel, pts: &[P2], limit: f64) -> f64 {
    let n = pts.len() - 1;
    let w = object.thickness;
    let mut best = limit;
    // Each core lies within the disc about its link's middle of radius its half diagonal.
    let r = |k: usize| (object.lengths[k] / 2.0).hypot(w / 2.0);
    for i in 0..n {
        for j in i + 2..n {
            if dist(midpoint(pts[i], pts[i + 1]), midpoint(pts[j], pts[j + 1])) - r(i) - r(j) >= best {
                continue;
            }
            let d = polygon_distance(
                &core_corners(pts[i], pts[i + 1], w),
                &core_corners(pts[j], pts[j + 1], w),
            );
            best = best.min(d);
        }
    }
    best
}

/// The distance the moving links' cores must stay more than from the cores of
/// the non-adjacent static links in a move from a state whose own least such
/// distance is `own` (rule 2 of docs/geometry.md): min(link clearance, own)
/// less `NUM`, and never less than `NUM` (rule g1) — so with no clearance, the
/// cores only have to stay apart.
pub fn required_link_distance(cell: &Cell, own: f64) -> f64 {
    (cell.link_clearance.min(own) - tol::NUM).max(tol::NUM)
}

/// [`required_link_distance`] of a placed configuration (joint points `pts`).
pub fn state_link_distance(object: &ObjectModel, cell: &Cell, pts: &[P2]) -> f64 {
    if cell.link_clearance <= 2.0 * tol::NUM {
        return tol::NUM;
    }
    required_link_distance(cell, link_distance(object, pts, cell.link_clearance))
}

/// The margin of a placed configuration (joint points `pts`).
pub fn state_margin(object: &ObjectModel, cell: &Cell, pts: &[P2]) -> f64 {
    let rects: Vec<[P2; 4]> = (0..pts.len() - 1)
        .map(|i| link_corners(pts[i], pts[i + 1], object.thickness))
        .collect();
    margin(cell, rects.iter().flatten())
}

/// A perceived configuration (base point `base`, absolute angles `angles_deg`)
/// that lies beyond the table's edge (rule g2 fails) by at most `within` metres,
/// moved onto the table: the base point translated by the least amount, along x
/// and y, that brings every corner inside the edge (margin ≥ 0). `None` when it
/// is on the table already (margin ≥ −`TABLE`), lies further out than `within`,
/// or is wider than the table. Returns the new base point and how far out it lay.
/// docs/geometry.md, "A start at the table's edge".
pub fn onto_table<A: Copy + Into<f64>>(
    object: &ObjectModel,
    cell: &Cell,
    base: P2,
    angles_deg: &[A],
    within: f64,
) -> Option<(P2, f64)> {
    let pts = joint_points(object, base, angles_deg);
    let corners: Vec<P2> = pts
        .windows(2)
        .flat_map(|w| link_corners(w[0], w[1], object.thickness))
        .collect();
    let beyond = -margin(cell, &corners);
    if beyond <= tol::TABLE + tol::NUM || beyond > within + tol::NUM {
        return None;
    }
    let mut moved = base;
    for axis in 0..2 {
        let lo = corners.iter().map(|c| c[axis]).fold(f64::MAX, f64::min);
        let hi = corners.iter().map(|c| c[axis]).fold(f64::MIN, f64::max);
        let under = (cell.table_min[axis] - lo).max(0.0);
        let over = (hi - cell.table_max[axis]).max(0.0);
        if under > 0.0 && over > 0.0 {
            return None;
        }
        moved[axis] += under - over;
    }
    Some((moved, beyond))
}

/// A geometric violation of one configuration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GeometryViolation {
    /// `g1` self-collision, `g2` off the table, `g3` out of both arms' reach, `g4` fold beyond the limit.
    pub rule: String,
    /// The links involved (1-based).
    pub links: Vec<usize>,
    pub message: String,
}
/// The tolerances of the executable predicate (docs/geometry.md): the planner,
/// the validator and perception use these and no others.
pub mod tol {
    /// Every link rectangle is shrunk by this on every side to its *core*; two
    /// links collide when their cores do (touching, or overlapping by less than
    /// 0.1 mm, is not a collision). Metres.
    pub const TOUCH: f64 = 5e-5;
    /// A state is on the table when no corner is more than this outside the
    /// table's edge (perception's tolerance for a start on the edge). Metres.
    pub const TABLE: f64 = 1e-4;
    /// Every other comparison is decided with this slack so that equality is
    /// allowed whatever the rounding: metres (and degrees for folds). Cores
    /// closer than this count as colliding.
    pub const NUM: f64 = 1e-9;
}

/// Every geometric violation of the configuration `angles_deg` with base point `base`.
pub fn check_configuration<A: Copy + Into<f64>>(
    object: &ObjectModel,
    cell: &Cell,
    base: P2,
    angles_deg: &[A],
) -> Vec<GeometryViolation> {
    let angles: Vec<f64> = angles_deg.iter().map(|&a| a.into()).collect();
    check_placed(object, cell, &joint_points(object, base, angles_deg), &angles)
}

/// The violations that keep a goal configuration `angles_deg` from ever being
/// reached from base point `base` in `mode`: folding through itself or beyond
/// the limit (g1, g4) wherever its base ends up, and in forward mode, where the
/// base stays put, every rule at `base`. Empty: the goal may be reachable.
pub fn goal_never_executable(
    object: &ObjectModel,
    cell: &Cell,
    base: P2,
    angles_deg: &[u16],
    mode: crate::model::Mode,
) -> Vec<GeometryViolation> {
    check_configuration(object, cell, base, angles_deg)
        .into_iter()
        .filter(|v| v.rule == "g1" || v.rule == "g4" || mode == crate::model::Mode::Forward)
        .collect()
}

/// Every geometric violation of a placed configuration with any real angles
/// (for example the simulated world between discrete states): joint points
/// p(0..=n) and the absolute link angles in degrees. Rules g1–g4 of
/// docs/geometry.md, with the tolerances of [`tol`].
pub fn check_placed(object: &ObjectModel, cell: &Cell, pts: &[P2], angles_deg: &[f64]) -> Vec<GeometryViolation> {
    let mut out = Vec::new();
    let n = angles_deg.len();
    let cores: Vec<[P2; 4]> = (0..n)
        .map(|i| core_corners(pts[i], pts[i + 1], object.thickness))
        .collect();
    for i in 0..n {
        for j in i + 2..n {
            if cores_collide(&cores[i], &cores[j]) {
                out.push(GeometryViolation {
                    rule: "g1".into(),
                    links: vec![i + 1, j + 1],
                    message: format!("Links {} and {} overlap (self-collision).", i + 1, j + 1),
                });
            }
        }
    }
    for i in 0..n {
        let m = margin(cell, &link_corners(pts[i], pts[i + 1], object.thickness));
        if m < -tol::TABLE - tol::NUM {
            out.push(GeometryViolation {
                rule: "g2".into(),
                links: vec![i + 1],
                message: format!(
                    "Link {} is not entirely on the table ({:.1} mm beyond its edge).",
                    i + 1,
                    -m * 1e3
                ),
            });
        }
    }
    for i in 0..n {
        if !reachable(cell, midpoint(pts[i], pts[i + 1])) {
            out.push(GeometryViolation {
                rule: "g3".into(),
                links: vec![i + 1],
                message: format!("The middle of link {} is out of both arms' reach.", i + 1),
            });
        }
    }
    for i in 0..n.saturating_sub(1) {
        let fold = relative_deg(angles_deg[i + 1] - angles_deg[i]).abs();
        if fold > cell.max_fold_deg + tol::NUM {
            out.push(GeometryViolation {
                rule: "g4".into(),
                links: vec![i + 1, i + 2],
                message: format!(
                    "Links {} and {} are folded by {fold}°, more than the {}° allowed.",
                    i + 1,
                    i + 2,
                    cell.max_fold_deg
                ),
            });
        }
    }
    out
}

/// A relative angle in degrees, unwrapped to (−180°, 180°].
pub fn relative_deg(rel: f64) -> f64 {
    let d = rel.rem_euclid(360.0);
    if d > 180.0 {
        d - 360.0
    } else {
        d
    }
}

/// Is `p` within some arm's reach (rule g3)?
pub fn reachable(cell: &Cell, p: P2) -> bool {
    [cell.left, cell.right]
        .iter()
        .any(|arm| dist(p, arm.base) <= arm.reach + tol::NUM)
}

/// The distance between two points.
pub fn dist(a: P2, b: P2) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

/// Most evaluations [`advance`] makes before it gives up on one condition.
const MAX_ADVANCE_STEPS: usize = 10_000_000;
/// A step this small (radians) means the slack is about to reach zero: a point
/// moves less than a picometre, so the condition is within 1 pm of its
/// tolerance boundary, and counts as failing (without this, the steps of a
/// violation approached from outside shrink forever).
const MIN_ADVANCE_STEP: f64 = 1e-12;

/// Conservative advancement: does `slack(φ) > 0` hold for every φ between 0 and
/// `delta`, where `slack` changes by at most `speed` per radian? Evaluates at
/// φ = 0, then steps by `slack / speed` (nothing in between can reach zero) and
/// ends with φ = `delta`. Callers add [`tol::NUM`] to their slack, so equality
/// passes; a step below [`MIN_ADVANCE_STEP`] fails. `Err(φ)`: the condition fails at φ (or could not be
/// decided within [`MAX_ADVANCE_STEPS`], reported at the angle reached).
fn advance(delta: f64, speed: f64, mut slack: impl FnMut(f64) -> f64) -> Result<(), f64> {
    let (total, sign) = (delta.abs(), delta.signum());
    let speed = speed.max(f64::MIN_POSITIVE);
    let mut phi = 0.0;
    for _ in 0..MAX_ADVANCE_STEPS {
        let s = slack(sign * phi);
        if s.is_nan() || s <= 0.0 {
            return Err(sign * phi);
        }
        if phi >= total {
            return Ok(());
        }
        if s / speed < MIN_ADVANCE_STEP {
            return Err(sign * phi);
        }
        phi = (phi + s / speed).min(total);
    }
    Err(sign * phi)
}

/// Conservative advancement for a smooth condition: `slack(φ)` returns the
/// slack and its derivative in φ, and |slack''| ≤ `curvature`. From φ, the
/// slack stays positive while s + s'·h − curvature·h²/2 > 0 (Taylor with the
/// bound), so the next angle is φ + h at that quadratic's root: long steps
/// where the slack grows, and never past a zero. Same contract as [`advance`].
fn advance_smooth(delta: f64, curvature: f64, mut slack: impl FnMut(f64) -> (f64, f64)) -> Result<(), f64> {
    let (total, sign) = (delta.abs(), delta.signum());
    let c = curvature.max(f64::MIN_POSITIVE);
    let mut phi = 0.0;
    for _ in 0..MAX_ADVANCE_STEPS {
        let (s, ds) = slack(sign * phi);
        if s.is_nan() || s <= 0.0 {
            return Err(sign * phi);
        }
        if phi >= total {
            return Ok(());
        }
        let d = sign * ds;
        // The positive root of s + d h − c h² / 2, in the form without cancellation.
        let root = (d * d + 2.0 * c * s).sqrt();
        let h = if d <= 0.0 { 2.0 * s / (root - d) } else { (d + root) / c };
        if h < MIN_ADVANCE_STEP {
            return Err(sign * phi);
        }
        phi = (phi + h).min(total);
    }
    Err(sign * phi)
}

/// A point turning about `pivot`: where it is at φ and its velocity d/dφ.
fn turning(p: P2, pivot: P2, phi: f64) -> (P2, P2) {
    let q = rotate_point(p, pivot, phi);
    (q, [-(q[1] - pivot[1]), q[0] - pivot[0]])
}

/// Can the named arms execute a turn by `delta` radians about `pivot`: the
/// turning arm's grasp within its reach all along the arc, the holding arm's
/// grasp within its reach, two different arms, the grippers at least
/// `min_gripper_spacing` apart and the left one not to the right of the right
/// one all along the arc (rule 5 of docs/geometry.md)? `None` when yes, else
/// why not. Needs nothing but the action itself, so the arm process checks
/// every command with it too.
pub fn arms_problem(
    cell: &Cell,
    turn: Option<(crate::model::ArmSide, P2)>,
    hold: Option<(crate::model::ArmSide, P2)>,
    pivot: P2,
    delta: f64,
) -> Option<String> {
    use crate::model::ArmSide;
    let arm = |side| match side {
        ArmSide::Left => cell.left,
        ArmSide::Right => cell.right,
    };
    if let Some((side, grasp)) = hold {
        let d = dist(grasp, arm(side).base) - arm(side).reach;
        if d > tol::NUM {
            return Some(format!(
                "the holding arm ({side:?}) cannot reach its grasp: {:.0} mm beyond its reach",
                d * 1e3
            ));
        }
        if turn.is_some_and(|(t, _)| t == side) {
            return Some("one arm cannot both hold and turn".into());
        }
    }
    let (side, grasp) = turn?;
    let rho = dist(grasp, pivot);
    let at = |phi: f64| rotate_point(grasp, pivot, phi);
    // |t(φ) − q|² and its derivative; its second derivative is bounded by 2ρ|pivot − q|.
    let squared = |phi: f64, q: P2| {
        let (t, v) = turning(grasp, pivot, phi);
        let d = [t[0] - q[0], t[1] - q[1]];
        (d[0] * d[0] + d[1] * d[1], 2.0 * (d[0] * v[0] + d[1] * v[1]))
    };
    let a = arm(side);
    let reach = (a.reach + tol::NUM).powi(2);
    let reach_curv = 2.0 * rho * dist(pivot, a.base);
    if let Err(phi) = advance_smooth(delta, reach_curv, |phi| {
        let (d2, dd2) = squared(phi, a.base);
        (reach - d2, -dd2)
    }) {
        return Some(format!(
            "the turning arm ({side:?}) cannot follow the arc: {:.0} mm beyond its reach {:.1}° into the turn",
            (dist(at(phi), a.base) - a.reach) * 1e3,
            phi.to_degrees()
        ));
    }
    let (_, h) = hold?;
    let spacing = (cell.min_gripper_spacing - tol::NUM).max(0.0).powi(2);
    if let Err(phi) = advance_smooth(delta, 2.0 * rho * dist(pivot, h), |phi| {
        let (d2, dd2) = squared(phi, h);
        // Strictly positive slack is required: a spacing of 0 always holds.
        (d2 - spacing + f64::MIN_POSITIVE, dd2)
    }) {
        return Some(format!(
            "the grippers come {:.1} mm close, {:.1}° into the turn (at least {:.0} mm)",
            dist(at(phi), h) * 1e3,
            phi.to_degrees(),
            cell.min_gripper_spacing * 1e3
        ));
    }
    // Left gripper's y ≥ right gripper's y − NUM all along the arc.
    let order = |phi: f64| {
        let (t, v) = turning(grasp, pivot, phi);
        match side {
            ArmSide::Right => (h[1] - t[1] + tol::NUM, -v[1]),
            ArmSide::Left => (t[1] - h[1] + tol::NUM, v[1]),
        }
    };
    if let Err(phi) = advance_smooth(delta, rho, order) {
        return Some(format!(
            "the grippers cross {:.1}° into the turn (the left one would be right of the right one)",
            phi.to_degrees()
        ));
    }
    None
}

/// `p` rotated by `phi` radians about `pivot`.
pub fn rotate_point(p: P2, pivot: P2, phi: f64) -> P2 {
    rotate_by(p, pivot, phi.sin_cos())
}

/// [`rotate_point`] by the angle whose (sin, cos) is given: the offset from
/// the pivot times cos + i·sin (the arithmetic of nalgebra's `UnitComplex`
/// rotation, written out: no conversions on the planner's most frequent call).
pub fn rotate_by(p: P2, pivot: P2, (s, c): (f64, f64)) -> P2 {
    let (x, y) = (p[0] - pivot[0], p[1] - pivot[1]);
    [pivot[0] + (c * x - s * y), pivot[1] + (s * x + c * y)]
}

/// The validator's check of one rotation (rules 2 and 3 of docs/geometry.md):
/// links `turned` (0-based) of the configuration with joint points `pts` rotate
/// by `delta` radians about `pivot`. Over the whole arc, the moving links keep a
/// margin of at least `required − NUM` (the caller passes min(edge clearance,
/// margin of the state)) and their cores stay more than `link_required` (the
/// caller passes [`state_link_distance`]) from the cores of the non-adjacent
/// static links. Returns the first problem.
#[allow(clippy::too_many_arguments)]
pub fn swept_problem(
    object: &ObjectModel,
    cell: &Cell,
    pts: &[P2],
    turned: std::ops::Range<usize>,
    pivot: P2,
    delta: f64,
    required: f64,
    link_required: f64,
) -> Option<String> {
    let n = pts.len() - 1;
    let w = object.thickness;
    let moving = |phi: f64, m: usize| (rotate_point(pts[m], pivot, phi), rotate_point(pts[m + 1], pivot, phi));
    let speed = |m: usize| {
        link_corners(pts[m], pts[m + 1], w)
            .iter()
            .map(|&c| dist(c, pivot))
            .fold(0.0, f64::max)
    };
    for m in turned.clone() {
        // The table, per corner and side: x_max − x and the others, each a smooth
        // function of φ with |f''| ≤ the corner's radius.
        for corner in link_corners(pts[m], pts[m + 1], w) {
            let rho = dist(corner, pivot);
            for side in 0..4 {
                let slack = |phi: f64| {
                    let (c, v) = turning(corner, pivot, phi);
                    let (value, rate) = match side {
                        0 => (c[0] - cell.table_min[0], v[0]),
                        1 => (cell.table_max[0] - c[0], -v[0]),
                        2 => (c[1] - cell.table_min[1], v[1]),
                        _ => (cell.table_max[1] - c[1], -v[1]),
                    };
                    (value - required + tol::NUM, rate)
                };
                if let Err(phi) = advance_smooth(delta, rho, slack) {
                    return Some(format!(
                        "link {} leaves the table (or its edge clearance) {:.1}° into the turn",
                        m + 1,
                        phi.to_degrees()
                    ));
                }
            }
        }
        for s in (0..n).filter(|s| !turned.contains(s) && s.abs_diff(m) >= 2) {
            let fixed = core_corners(pts[s], pts[s + 1], w);
            let apart = |phi: f64| {
                let (a, b) = moving(phi, m);
                polygon_distance(&core_corners(a, b, w), &fixed) - link_required
            };
            if let Err(phi) = advance(delta, speed(m), apart) {
                let (a, b) = moving(phi, m);
                let d = polygon_distance(&core_corners(a, b, w), &fixed);
                return Some(if link_required <= tol::NUM || d <= tol::NUM {
                    format!(
                        "link {} sweeps through link {} {:.1}° into the turn",
                        m + 1,
                        s + 1,
                        phi.to_degrees()
                    )
                } else {
                    format!(
                        "link {} comes {:.2} mm close to link {} {:.1}° into the turn (the link clearance asks for more than {:.2} mm)",
                        m + 1,
                        d * 1e3,
                        s + 1,
                        phi.to_degrees(),
                        link_required * 1e3
                    )
                });
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn object() -> ObjectModel {
        ObjectModel::uniform("t", 5, 0.2, 0.03)
    }

    fn cell() -> Cell {
        Cell {
            table_min: [0.0, -1.0],
            table_max: [2.0, 1.0],
            left: Arm {
                base: [0.0, 0.3],
                reach: 1.6,
            },
            right: Arm {
                base: [0.0, -0.3],
                reach: 1.6,
            },
            min_gripper_spacing: 0.1,
            max_fold_deg: 150.0,
            object_base: [0.5, 0.0],
            edge_clearance: 0.0,
            link_clearance: 0.0,
        }
    }

    #[test]
    fn joint_points_follow_the_angles() {
        let p = joint_points(&object(), [0.5, 0.0], &[0, 90, 180, 270, 0]);
        let want = [[0.5, 0.0], [0.7, 0.0], [0.7, 0.2], [0.5, 0.2], [0.5, 0.0], [0.7, 0.0]];
        for (a, b) in p.iter().zip(want) {
            assert!((a[0] - b[0]).abs() < 1e-12 && (a[1] - b[1]).abs() < 1e-12, "{p:?}");
        }
    }

    #[test]
    fn links_collide_only_when_their_cores_meet() {
        let core = |a: P2, b: P2| core_corners(a, b, 0.1);
        let a = core([0.0, 0.0], [1.0, 0.0]);
        assert!(cores_collide(&a, &core([0.5, -0.5], [0.5, 0.5])), "crossing");
        assert!(
            !cores_collide(&a, &core([0.0, 0.1], [1.0, 0.1])),
            "touching side by side"
        );
        assert!(
            !cores_collide(&a, &core([0.0, 0.1 - 1.9 * tol::TOUCH], [1.0, 0.1 - 1.9 * tol::TOUCH])),
            "overlapping by less than 2 TOUCH"
        );
        assert!(
            cores_collide(&a, &core([0.0, 0.1 - 2.1 * tol::TOUCH], [1.0, 0.1 - 2.1 * tol::TOUCH])),
            "overlapping by more than 2 TOUCH"
        );
        assert!(!cores_collide(&a, &core([2.0, 0.0], [3.0, 0.0])), "apart");
        assert!(!cores_collide(&a, &core([1.0, 0.0], [2.0, 0.0])), "end to end");
        assert!(cores_collide(&a, &core([0.2, 0.05], [0.8, 0.05])), "half on top");
        let d = polygon_distance(&a, &core([0.0, 0.3], [1.0, 0.3]));
        assert!((d - (0.2 + 2.0 * tol::TOUCH)).abs() < 1e-12, "{d}");
    }

    #[test]
    fn conservative_advancement_finds_a_violation_between_any_two_samples() {
        // A point at radius 1 turning by 90° from (1, 0) about the origin: its
        // y reaches 1; a limit of 0.999 is crossed only in the last 2.6°.
        let at = |phi: f64| rotate_point([1.0, 0.0], [0.0, 0.0], phi);
        let half = std::f64::consts::FRAC_PI_2;
        assert!(advance(half, 1.0, |phi| 0.999 - at(phi)[1]).is_err());
        assert!(
            advance(half, 1.0, |phi| 1.0 + tol::NUM - at(phi)[1]).is_ok(),
            "equality passes"
        );
        // Its x peaks at 1 in the middle of a turn from −45° to +45°: not at the ends.
        let at = |phi: f64| rotate_point(rotate_point([1.0, 0.0], [0.0; 2], -half / 2.0), [0.0; 2], phi);
        assert!(advance(half, 1.0, |phi| 0.9999 - at(phi)[0]).is_err());
        assert!(
            advance(-half, 1.0, |phi| 0.9999 - at(phi)[0]).is_ok(),
            "turning the other way"
        );
        // The same with the second-order steps: value and derivative of x.
        let x = |phi: f64| {
            let (p, v) = turning(rotate_point([1.0, 0.0], [0.0; 2], -half / 2.0), [0.0; 2], phi);
            (p[0], v[0])
        };
        assert!(advance_smooth(half, 1.0, |phi| (0.9999 - x(phi).0, -x(phi).1)).is_err());
        assert!(advance_smooth(half, 1.0, |phi| (1.0 + tol::NUM - x(phi).0, -x(phi).1)).is_ok());
        assert!(advance_smooth(-half, 1.0, |phi| (0.9999 - x(phi).0, -x(phi).1)).is_ok());
        let y = |phi: f64| turning([1.0, 0.0], [0.0; 2], phi);
        assert!(advance_smooth(half, 1.0, |phi| (0.999 - y(phi).0[1], -y(phi).1[1])).is_err());
    }

    #[test]
    fn a_straight_object_on_the_table_is_fine_and_each_rule_fires() {
        let (o, c) = (object(), cell());
        assert!(check_configuration(&o, &c, c.object_base, &[0, 0, 0, 0, 0]).is_empty());
        // Square spiral: link 5 lies on link 1 (g1 for links 1 and 5).
        let v = check_configuration(&o, &c, c.object_base, &[0, 90, 180, 270, 0]);
        assert!(v.iter().any(|x| x.rule == "g1" && x.links == [1, 5]), "{v:?}");
        // Folded back by 180°: g4, and link 3 lies on link 1.
        let v = check_configuration(&o, &c, c.object_base, &[0, 180, 0, 0, 0]);
        assert!(v.iter().any(|x| x.rule == "g4" && x.links == [1, 2]), "{v:?}");
        // Pointing off the table edge at y = 1 m from far left.
        let v = check_configuration(&o, &c, [0.5, 0.9], &[90, 90, 90, 90, 90]);
        assert!(v.iter().any(|x| x.rule == "g2"), "{v:?}");
        // Far away from both arms.
        let far = Cell {
            table_max: [5.0, 1.0],
            ..c.clone()
        };
        let v = check_configuration(&o, &far, [3.0, 0.0], &[0, 0, 0, 0, 0]);
        assert!(v.iter().all(|x| x.rule == "g3") && v.len() == 5, "{v:?}");
    }

    proptest::proptest! {
        /// A configuration placed so that it lies `out` beyond one or two edges
        /// (the generator aims at the boundaries: exactly `TABLE`, exactly the
        /// tolerance, just over each): moved exactly onto the edge (margin 0, g2
        /// holds, angles untouched, each axis moved by its own overhang) when the
        /// overhang is within the tolerance and over `TABLE`; else left alone.
        #[test]
        fn a_configuration_just_beyond_the_edge_is_moved_exactly_onto_it(
            angles in proptest::collection::vec(0u32..360_000, 5),
            corner in 0usize..4,
            two_edges in proptest::bool::ANY,
            out_kind in 0usize..6,
            out_any in 0.0f64..0.02,
        ) {
            let (o, c) = (object(), cell());
            let within = 0.008;
            let out = [tol::TABLE, tol::TABLE * 1.01, within, within + 1e-6, 0.0, out_any][out_kind];
            let angles: Vec<f64> = angles.iter().map(|&m| f64::from(m) / 1000.0).collect();
            // Place it in the table's middle, then push it out over the edge(s) of `corner`.
            let pts = joint_points(&o, [0.0, 0.0], &angles);
            let corners: Vec<P2> = pts.windows(2).flat_map(|w| link_corners(w[0], w[1], o.thickness)).collect();
            let lo = |k: usize| corners.iter().map(|p| p[k]).fold(f64::MAX, f64::min);
            let hi = |k: usize| corners.iter().map(|p| p[k]).fold(f64::MIN, f64::max);
            let mid = |k: usize| (c.table_min[k] + c.table_max[k]) / 2.0 - (lo(k) + hi(k)) / 2.0;
            let mut base = [mid(0), mid(1)];
            let sides = [(corner & 1, corner & 2 != 0), ((corner & 1) ^ 1, corner & 2 != 0)];
            for &(axis, high) in &sides[..1 + usize::from(two_edges)] {
                base[axis] = if high { c.table_max[axis] - hi(axis) + out } else { c.table_min[axis] - lo(axis) - out };
            }
            let before = -margin(&c, &corners.iter().map(|p| [p[0] + base[0], p[1] + base[1]]).collect::<Vec<_>>());
            let got = onto_table(&o, &c, base, &angles, within);
            let g2 = |b: P2| check_configuration(&o, &c, b, &angles).iter().any(|v| v.rule == "g2");
            if before > tol::TABLE + tol::NUM && before <= within + tol::NUM {
                let (moved, beyond) = got.expect("moved onto the table");
                proptest::prop_assert!((beyond - before).abs() < 1e-12);
                let m = state_margin(&o, &c, &joint_points(&o, moved, &angles));
                proptest::prop_assert!(m.abs() < 1e-9, "margin {m} after the move");
                proptest::prop_assert!(!g2(moved));
                for (axis, _) in &sides[..1 + usize::from(two_edges)] {
                    let d = (moved[*axis] - base[*axis]).abs();
                    proptest::prop_assert!((d - out).abs() < 1e-9, "axis {axis} moved {d}, out {out}");
                }
            } else {
                proptest::prop_assert!(got.is_none(), "{got:?} for {before} beyond");
                proptest::prop_assert_eq!(g2(base), before > tol::TABLE + tol::NUM);
            }
        }
    }

    #[test]
    fn an_object_wider_than_the_table_is_not_moved() {
        let (o, mut c) = (object(), cell());
        c.table_max[0] = 0.9995;
        c.table_min[0] = 0.0005;
        // Straight along x: 1 m long on a 0.999 m table, 0.5 mm out at either end.
        assert_eq!(onto_table(&o, &c, [0.0, 0.0], &[0, 0, 0, 0, 0], 0.008), None);
        assert!(onto_table(&o, &c, [0.0, 0.0], &[90, 90, 90, 90, 90], 0.008).is_none());
    }

    #[test]
    fn models_are_validated_naming_the_key() {
        let mut o = object();
        o.lengths[2] = -0.1;
        let e = o.validate("o.toml").unwrap_err().to_string();
        assert!(e.contains("lengths[2]"), "{e}");
        let mut c = cell();
        c.max_fold_deg = 180.0;
        assert!(c.validate("c.toml").unwrap_err().to_string().contains("max_fold_deg"));
        let mut c = cell();
        c.table_max = [-1.0, 1.0];
        assert!(c.validate("c.toml").unwrap_err().to_string().contains("table_max"));
        assert!(ObjectModel {
            lengths: vec![],
            ..object()
        }
        .validate("o")
        .unwrap_err()
        .to_string()
        .contains("lengths"));
    }

    #[test]
    fn shipped_presets_load() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config");
        for (name, links) in [("3x40", 3), ("7x20", 7), ("5-link", 5)] {
            let o = ObjectModel::load(&dir.join(format!("objects/{name}.toml"))).unwrap();
            assert_eq!(o.links(), links);
            assert!((o.thickness - 0.03).abs() < 1e-12);
        }
        let c = Cell::load(&dir.join("cells/baxter.toml")).unwrap();
        let o = ObjectModel::load(&dir.join("objects/5-link.toml")).unwrap();
        // The paper's Figure 4 start configuration is a valid placement in the default cell.
        let v = check_configuration(&o, &c, c.object_base, &[90, 180, 180, 270, 270]);
        assert!(v.is_empty(), "{v:?}");
    }
}
