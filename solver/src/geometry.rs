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
//! The checks here are plain closed-form geometry (separating axes on
//! rectangles), written to be read and trusted; the planner's swept-motion
//! checks (parry3d) are to come and must stay a separate code path so that the
//! two can catch each other's bugs. This module must never plan.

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
        for (i, &l) in self.lengths.iter().enumerate() {
            positive(path, &format!("lengths[{i}]"), l)?;
        }
        positive(path, "thickness", self.thickness)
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
        if !(self.edge_clearance.is_finite() && self.edge_clearance >= 0.0 && self.edge_clearance < half) {
            return bad(
                "edge_clearance",
                format!(
                    "must be a non-negative number of metres below half the table's width ({half}), got {}",
                    self.edge_clearance
                ),
            );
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

/// A point on the table plane.
pub type P2 = [f64; 2];

/// The joint points p(0..=n) of a configuration: base point plus absolute angles (degrees).
pub fn joint_points(object: &ObjectModel, base: P2, angles_deg: &[u16]) -> Vec<P2> {
    let mut pts = Vec::with_capacity(angles_deg.len() + 1);
    let mut p = base;
    pts.push(p);
    for (&len, &a) in object.lengths.iter().zip(angles_deg) {
        let t = f64::from(a).to_radians();
        p = [p[0] + len * t.cos(), p[1] + len * t.sin()];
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

/// Do two convex polygons overlap with positive area? Separating-axis test:
/// touching edges (overlap ≤ `eps` along some axis) do not count.
pub fn overlap(a: &[P2], b: &[P2], eps: f64) -> bool {
    for poly in [a, b] {
        for i in 0..poly.len() {
            let p = poly[i];
            let q = poly[(i + 1) % poly.len()];
            let axis = [-(q[1] - p[1]), q[0] - p[0]];
            let norm = (axis[0] * axis[0] + axis[1] * axis[1]).sqrt();
            if norm == 0.0 {
                continue;
            }
            let project = |v: &P2| (v[0] * axis[0] + v[1] * axis[1]) / norm;
            let (amin, amax) = a
                .iter()
                .map(project)
                .fold((f64::MAX, f64::MIN), |(lo, hi), x| (lo.min(x), hi.max(x)));
            let (bmin, bmax) = b
                .iter()
                .map(project)
                .fold((f64::MAX, f64::MIN), |(lo, hi), x| (lo.min(x), hi.max(x)));
            if amax.min(bmax) - amin.max(bmin) <= eps {
                return false;
            }
        }
    }
    true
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

/// Tolerance for "positive area" overlaps and boundary contacts: 0.1 mm.
pub const EPS: f64 = 1e-4;

/// Every geometric violation of the configuration `angles_deg` with base point `base`.
pub fn check_configuration(object: &ObjectModel, cell: &Cell, base: P2, angles_deg: &[u16]) -> Vec<GeometryViolation> {
    let angles: Vec<f64> = angles_deg.iter().map(|&a| f64::from(a)).collect();
    check_placed(object, cell, &joint_points(object, base, angles_deg), &angles)
}

/// Every geometric violation of a placed configuration with any real angles
/// (for example the simulated world between discrete states): joint points
/// p(0..=n) and the absolute link angles in degrees.
pub fn check_placed(object: &ObjectModel, cell: &Cell, pts: &[P2], angles_deg: &[f64]) -> Vec<GeometryViolation> {
    let mut out = Vec::new();
    let rects: Vec<[P2; 4]> = (0..angles_deg.len())
        .map(|i| link_corners(pts[i], pts[i + 1], object.thickness))
        .collect();
    let n = rects.len();
    for i in 0..n {
        for j in i + 2..n {
            if overlap(&rects[i], &rects[j], EPS) {
                out.push(GeometryViolation {
                    rule: "g1".into(),
                    links: vec![i + 1, j + 1],
                    message: format!("Links {} and {} overlap (self-collision).", i + 1, j + 1),
                });
            }
        }
    }
    for (i, r) in rects.iter().enumerate() {
        let inside = r.iter().all(|c| {
            c[0] >= cell.table_min[0] - EPS
                && c[0] <= cell.table_max[0] + EPS
                && c[1] >= cell.table_min[1] - EPS
                && c[1] <= cell.table_max[1] + EPS
        });
        if !inside {
            out.push(GeometryViolation {
                rule: "g2".into(),
                links: vec![i + 1],
                message: format!("Link {} is not entirely on the table.", i + 1),
            });
        }
    }
    let reachable = |p: P2| {
        [cell.left, cell.right]
            .iter()
            .any(|arm| ((p[0] - arm.base[0]).powi(2) + (p[1] - arm.base[1]).powi(2)).sqrt() <= arm.reach + EPS)
    };
    for i in 0..n {
        let mid = [(pts[i][0] + pts[i + 1][0]) / 2.0, (pts[i][1] + pts[i + 1][1]) / 2.0];
        if !reachable(mid) {
            out.push(GeometryViolation {
                rule: "g3".into(),
                links: vec![i + 1],
                message: format!("The middle of link {} is out of both arms' reach.", i + 1),
            });
        }
    }
    for i in 0..n.saturating_sub(1) {
        let rel = (angles_deg[i + 1] - angles_deg[i]).rem_euclid(360.0);
        let fold = rel.min(360.0 - rel);
        if fold > cell.max_fold_deg + 1e-9 {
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

/// Margin of the validator's swept check, metres: the moving links are inflated
/// by this much and sampled densely enough that every intermediate pose lies
/// within it (a point at radius r moves at most r·Δ/2 from the nearest of
/// samples Δ apart).
pub const VALIDATOR_SWEEP_MARGIN: f64 = 0.002;

/// Can the named arms execute a turn by `delta` radians about `pivot`: the
/// turning arm's grasp within its reach all along the arc (17 samples; reach is
/// a disc, convex, so the samples bound the arc to within the chord), the
/// holding arm's grasp within its reach, and two different arms? `None` when
/// yes, else why not. Needs nothing but the action itself, so the arm process
/// checks every command with it too.
pub fn arms_problem(
    cell: &Cell,
    turn: Option<(crate::motion::ArmSide, P2)>,
    hold: Option<(crate::motion::ArmSide, P2)>,
    pivot: P2,
    delta: f64,
) -> Option<String> {
    let arm = |side| match side {
        crate::motion::ArmSide::Left => cell.left,
        crate::motion::ArmSide::Right => cell.right,
    };
    let far = |p: P2, a: Arm| ((p[0] - a.base[0]).powi(2) + (p[1] - a.base[1]).powi(2)).sqrt() - a.reach;
    if let Some((side, grasp)) = turn {
        for k in 0..=16 {
            let p = rotate_point(grasp, pivot, delta * f64::from(k) / 16.0);
            let d = far(p, arm(side));
            if d > 1e-9 {
                return Some(format!(
                    "the turning arm ({side:?}) cannot follow the arc: {:.0} mm beyond its reach",
                    d * 1e3
                ));
            }
        }
    }
    if let Some((side, grasp)) = hold {
        let d = far(grasp, arm(side));
        if d > 1e-9 {
            return Some(format!(
                "the holding arm ({side:?}) cannot reach its grasp: {:.0} mm beyond its reach",
                d * 1e3
            ));
        }
        if turn.is_some_and(|(t, _)| t == side) {
            return Some("one arm cannot both hold and turn".into());
        }
    }
    None
}

/// `p` rotated by `phi` radians about `pivot`.
pub fn rotate_point(p: P2, pivot: P2, phi: f64) -> P2 {
    let (s, c) = phi.sin_cos();
    let d = [p[0] - pivot[0], p[1] - pivot[1]];
    [pivot[0] + c * d[0] - s * d[1], pivot[1] + s * d[0] + c * d[1]]
}

/// The rectangle of the segment `a`–`b` grown by `m` on every side.
fn grown(a: P2, b: P2, w: f64, m: f64) -> [P2; 4] {
    let d = [b[0] - a[0], b[1] - a[1]];
    let len = (d[0] * d[0] + d[1] * d[1]).sqrt().max(f64::MIN_POSITIVE);
    let u = [d[0] / len * m, d[1] / len * m];
    link_corners([a[0] - u[0], a[1] - u[1]], [b[0] + u[0], b[1] + u[1]], w + 2.0 * m)
}

/// The validator's check of one rotation: links `turned` (0-based) of the
/// configuration with joint points `pts` rotate by `delta` radians about
/// `pivot`. Every sampled pose of the grown moving links must stay on the
/// table and clear of the non-adjacent static links. Returns the first problem.
pub fn swept_problem(
    object: &ObjectModel,
    cell: &Cell,
    pts: &[P2],
    turned: std::ops::Range<usize>,
    pivot: P2,
    delta: f64,
) -> Option<String> {
    let n = pts.len() - 1;
    let dist = |p: P2| ((p[0] - pivot[0]).powi(2) + (p[1] - pivot[1]).powi(2)).sqrt();
    let r = turned
        .clone()
        .flat_map(|i| [pts[i], pts[i + 1]])
        .map(dist)
        .fold(0.0, f64::max)
        + object.thickness;
    let samples = ((r * delta.abs()) / (2.0 * VALIDATOR_SWEEP_MARGIN)).ceil().max(1.0) as usize;
    let statics: Vec<(usize, [P2; 4])> = (0..n)
        .filter(|i| !turned.contains(i))
        .map(|i| (i, link_corners(pts[i], pts[i + 1], object.thickness)))
        .collect();
    for k in 1..=samples {
        let phi = delta * k as f64 / samples as f64;
        for m in turned.clone() {
            let rect = grown(
                rotate_point(pts[m], pivot, phi),
                rotate_point(pts[m + 1], pivot, phi),
                object.thickness,
                VALIDATOR_SWEEP_MARGIN,
            );
            let inside = rect.iter().all(|c| {
                c[0] >= cell.table_min[0] - EPS
                    && c[0] <= cell.table_max[0] + EPS
                    && c[1] >= cell.table_min[1] - EPS
                    && c[1] <= cell.table_max[1] + EPS
            });
            if !inside {
                return Some(format!("link {} leaves the table during the turn", m + 1));
            }
            for (s, srect) in &statics {
                if s.abs_diff(m) >= 2 && overlap(&rect, srect, EPS) {
                    return Some(format!("link {} sweeps through link {} during the turn", m + 1, s + 1));
                }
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
    fn overlap_needs_positive_area() {
        let a = link_corners([0.0, 0.0], [1.0, 0.0], 0.1);
        assert!(
            overlap(&a, &link_corners([0.5, -0.5], [0.5, 0.5], 0.1), EPS),
            "crossing"
        );
        assert!(
            !overlap(&a, &link_corners([0.0, 0.1], [1.0, 0.1], 0.1), EPS),
            "touching side by side"
        );
        assert!(!overlap(&a, &link_corners([2.0, 0.0], [3.0, 0.0], 0.1), EPS), "apart");
        assert!(
            overlap(&a, &link_corners([0.2, 0.05], [0.8, 0.05], 0.1), EPS),
            "half on top"
        );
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
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../config");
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
