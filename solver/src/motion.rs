//! Planner-side geometry: which moves can a dual-arm robot really execute?
//!
//! [`GeoSpace`] is the search space of the geometric planner: states are link
//! angles *and* the object's base point p(0) (backward moves turn links 1..J
//! about p(J), so p(0) moves), and a move is kept only when
//! - the end state has no self-collision between non-adjacent links, every link
//!   is on the table (`edge_clearance` inside its edge) and no two adjacent links fold beyond `max_fold_deg`;
//! - the whole rotation is collision-free and on the table ("swept" check);
//! - an arm assignment exists: one arm holds the held link next to the joint
//!   (`HOLD_OFFSET` from it), the other grasps the turned link at its middle and
//!   follows the arc, both within
//!   reach, grippers at least `min_gripper_spacing` apart and not crossed (the
//!   left gripper stays on the left).
//!
//! Shape queries use parry3d (0.31, glam-based): links are thin cuboids on the
//! table plane; [`pose`] and [`cuboid`] are the only conversion points. The
//! rotation is checked by *proven-conservative sampling*: between two sampled
//! angles a point at distance r from the pivot moves along an arc whose chord to
//! the nearest sample is at most r·Δ/2 (Δ the sample spacing in radians), so
//! inflating the moving cuboids by `SWEEP_MARGIN ≥ r_max·Δ/2` covers every
//! intermediate pose. (parry's non-linear time of impact would do the same job;
//! its `Failed`/`OutOfIterations` outcomes would have to be treated as hits, and
//! sampling keeps the argument short.) The validator re-checks plans with the
//! separate code of [`crate::geometry`].
//!
//! The heuristic is the angle-only optimum, admissible because geometry only
//! removes moves.

use parry3d::math::{Pose, Vector};
use parry3d::query::intersection_test;
use parry3d::shape::Cuboid;

use crate::geometry::{Cell, ObjectModel, P2};
use crate::model::{Mode, Move, Problem, Side};
use crate::search::{self, Heuristic, SearchError, SearchLimits, SearchSpace};

/// Inflation of the moving links in the swept check, metres (also the sampling bound).
pub const SWEEP_MARGIN: f64 = 0.002;
/// Shrink of static shapes so that touching is not a collision (positive area only), metres.
const TOUCH: f64 = 1e-4;
/// How far from the joint the holding arm grips the held link, metres.
pub const HOLD_OFFSET: f64 = 0.05;
/// Base points are hashed on a 10 nm grid.
const GRID: f64 = 1e-8;

/// Which arm does what in one action.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ArmSide {
    Left,
    Right,
}

/// How one action is executed: arms, grasp points (at the start) and pivot.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Execution {
    /// The arm holding the held link (`None` when link 1 turns about the fixed reference).
    pub arm_hold: Option<ArmSide>,
    pub arm_turn: ArmSide,
    pub grasp_hold: Option<P2>,
    pub grasp_turn: P2,
    pub pivot: P2,
}

/// The boundary to parry: a pose on the table plane.
pub fn pose(center: P2, angle_rad: f64) -> Pose {
    Pose::new(
        Vector::new(center[0] as f32, center[1] as f32, 0.0),
        Vector::new(0.0, 0.0, angle_rad as f32),
    )
}

/// The boundary to parry: a link of `length` × `width` (plus `margin` all round) as a thin cuboid.
pub fn cuboid(length: f64, width: f64, margin: f64) -> Cuboid {
    Cuboid::new(Vector::new(
        (length / 2.0 + margin) as f32,
        (width / 2.0 + margin) as f32,
        0.005,
    ))
}

/// A geometric state: angles (steps) and base point on the 10 nm grid.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct GeoState {
    pub angles: Vec<u16>,
    pub base: [i64; 2],
}

impl GeoState {
    pub fn new(angles: Vec<u16>, base: P2) -> Self {
        Self {
            angles,
            base: [(base[0] / GRID).round() as i64, (base[1] / GRID).round() as i64],
        }
    }

    pub fn base(&self) -> P2 {
        [self.base[0] as f64 * GRID, self.base[1] as f64 * GRID]
    }
}

/// The geometric search space (see the module docs).
pub struct GeoSpace<'a> {
    pub problem: &'a Problem,
    pub mode: Mode,
    pub object: &'a ObjectModel,
    pub cell: &'a Cell,
    /// `Exact` (the angle-only optimum) for planning; `Zero` gives breadth-first search, the test oracle.
    pub heuristic: Heuristic,
    moves: Vec<Move>,
}

struct Placed {
    /// Joint points p(0..=n).
    pts: Vec<P2>,
    /// Absolute angle of each link, radians.
    theta: Vec<f64>,
}

impl<'a> GeoSpace<'a> {
    pub fn new(problem: &'a Problem, mode: Mode, object: &'a ObjectModel, cell: &'a Cell) -> Self {
        Self {
            problem,
            mode,
            object,
            cell,
            heuristic: Heuristic::Exact,
            moves: Move::all(mode, problem.links()),
        }
    }

    fn rad(&self, steps: u16) -> f64 {
        (f64::from(steps) * f64::from(self.problem.granularity)).to_radians()
    }

    fn place(&self, angles: &[u16], base: P2) -> Placed {
        let mut pts = vec![base];
        let theta: Vec<f64> = angles.iter().map(|&a| self.rad(a)).collect();
        for (len, t) in self.object.lengths.iter().zip(&theta) {
            let p = *pts.last().expect("base");
            pts.push([p[0] + len * t.cos(), p[1] + len * t.sin()]);
        }
        Placed { pts, theta }
    }

    fn link_pose(&self, pl: &Placed, i: usize) -> Pose {
        let c = [
            (pl.pts[i][0] + pl.pts[i + 1][0]) / 2.0,
            (pl.pts[i][1] + pl.pts[i + 1][1]) / 2.0,
        ];
        pose(c, pl.theta[i])
    }

    /// Is the shape on the table, at least `clearance` inside its edge?
    fn on_table(&self, shape: &Cuboid, at: &Pose, clearance: f64) -> bool {
        let bb = shape.aabb(at);
        let (lo, hi) = (self.cell.table_min, self.cell.table_max);
        let slack = TOUCH - clearance;
        f64::from(bb.mins.x) >= lo[0] - slack
            && f64::from(bb.mins.y) >= lo[1] - slack
            && f64::from(bb.maxs.x) <= hi[0] + slack
            && f64::from(bb.maxs.y) <= hi[1] + slack
    }

    /// Are all links at least `clearance` inside the table edge?
    fn clear_of_edge(&self, pl: &Placed, clearance: f64) -> bool {
        (0..pl.theta.len()).all(|i| {
            let shape = cuboid(self.object.lengths[i], self.object.thickness, -TOUCH);
            self.on_table(&shape, &self.link_pose(pl, i), clearance)
        })
    }

    /// Static validity of a placed configuration (self-collision, table with
    /// `clearance`, fold).
    fn state_ok(&self, angles: &[u16], pl: &Placed, clearance: f64) -> bool {
        let n = angles.len();
        let shapes: Vec<Cuboid> = (0..n)
            .map(|i| cuboid(self.object.lengths[i], self.object.thickness, -TOUCH))
            .collect();
        let poses: Vec<Pose> = (0..n).map(|i| self.link_pose(pl, i)).collect();
        for i in 0..n {
            if !self.on_table(&shapes[i], &poses[i], clearance) {
                return false;
            }
            for j in i + 2..n {
                if hits(&poses[i], &shapes[i], &poses[j], &shapes[j]) {
                    return false;
                }
            }
        }
        (1..n).all(|i| fold_deg(pl.theta[i] - pl.theta[i - 1]) <= self.cell.max_fold_deg + 1e-9)
    }

    /// The swept check and arm assignment of `mv` from `pl`; `None` when not executable.
    /// The sweep keeps the cell's edge clearance, unless `pl` itself is closer to the
    /// edge (a perceived start): then it only has to stay on the table.
    fn motion_ok(&self, pl: &Placed, mv: Move) -> Option<Execution> {
        let n = pl.theta.len();
        let clearance = if self.clear_of_edge(pl, self.cell.edge_clearance) {
            self.cell.edge_clearance
        } else {
            0.0
        };
        let turned = mv.turned(n);
        let pivot = match mv.side {
            Side::Forward => pl.pts[mv.link as usize - 1],
            Side::Backward => pl.pts[mv.link as usize],
        };
        let delta = f64::from(mv.delta) * f64::from(self.problem.granularity).to_radians();
        // The held/turned joint's fold must not pass through the limit during the turn.
        let (a, b) = match mv.side {
            Side::Forward => (mv.link as usize - 1, mv.link as usize),
            Side::Backward => (mv.link as usize, mv.link as usize + 1),
        };
        if a >= 1 && b <= n {
            let rel = pl.theta[b - 1] - pl.theta[a - 1];
            let signed = if mv.side == Side::Forward { delta } else { -delta };
            if !fold_path_ok(rel, signed, self.cell.max_fold_deg) {
                return None;
            }
        }
        let r_max = turned
            .clone()
            .flat_map(|i| [pl.pts[i], pl.pts[i + 1]])
            .map(|p| dist(p, pivot) + self.object.thickness)
            .fold(0.0, f64::max);
        let samples = ((r_max * delta.abs()) / (2.0 * SWEEP_MARGIN)).ceil().max(1.0) as usize;
        let statics: Vec<usize> = (0..n).filter(|i| !turned.contains(i)).collect();
        let static_shapes: Vec<(Pose, Cuboid)> = statics
            .iter()
            .map(|&i| {
                (
                    self.link_pose(pl, i),
                    cuboid(self.object.lengths[i], self.object.thickness, -TOUCH),
                )
            })
            .collect();
        for k in 1..=samples {
            let phi = delta * k as f64 / samples as f64;
            for m in turned.clone() {
                let c = rotate(
                    [
                        (pl.pts[m][0] + pl.pts[m + 1][0]) / 2.0,
                        (pl.pts[m][1] + pl.pts[m + 1][1]) / 2.0,
                    ],
                    pivot,
                    phi,
                );
                let at = pose(c, pl.theta[m] + phi);
                let shape = cuboid(self.object.lengths[m], self.object.thickness, SWEEP_MARGIN);
                if !self.on_table(&shape, &at, clearance) {
                    return None;
                }
                for (s, (sp, ss)) in statics.iter().zip(&static_shapes) {
                    if s.abs_diff(m) >= 2 && hits(&at, &shape, sp, ss) {
                        return None;
                    }
                }
            }
        }
        self.assign_arms(pl, mv, pivot, delta, samples)
    }

    /// Tries both assignments; the first that reaches and keeps the grippers apart wins.
    fn assign_arms(&self, pl: &Placed, mv: Move, pivot: P2, delta: f64, samples: usize) -> Option<Execution> {
        let mid = |i: usize| {
            [
                (pl.pts[i][0] + pl.pts[i + 1][0]) / 2.0,
                (pl.pts[i][1] + pl.pts[i + 1][1]) / 2.0,
            ]
        };
        let turn0 = mid(mv.link as usize - 1);
        let held = mv.hold() as usize;
        // The holding arm grips the held link next to the joint: at most HOLD_OFFSET
        // from the pivot (half the link when it is shorter).
        let hold = (held >= 1 && held <= pl.theta.len()).then(|| {
            let other = if held < mv.link as usize {
                pl.pts[held - 1]
            } else {
                pl.pts[held]
            };
            let len = dist(other, pivot).max(f64::MIN_POSITIVE);
            let t = (HOLD_OFFSET.min(len / 2.0)) / len;
            [
                pivot[0] + (other[0] - pivot[0]) * t,
                pivot[1] + (other[1] - pivot[1]) * t,
            ]
        });
        let arcs: Vec<P2> = (0..=samples)
            .map(|k| rotate(turn0, pivot, delta * k as f64 / samples as f64))
            .collect();
        for (hold_arm, turn_arm) in [(ArmSide::Left, ArmSide::Right), (ArmSide::Right, ArmSide::Left)] {
            let reach = |side: ArmSide, p: P2| {
                let arm = if side == ArmSide::Left {
                    self.cell.left
                } else {
                    self.cell.right
                };
                dist(p, arm.base) + SWEEP_MARGIN <= arm.reach
            };
            let ok = arcs.iter().all(|&t| {
                reach(turn_arm, t)
                    && hold.is_none_or(|h| {
                        let (left, right) = if hold_arm == ArmSide::Left { (h, t) } else { (t, h) };
                        reach(hold_arm, h) && dist(h, t) >= self.cell.min_gripper_spacing && left[1] >= right[1]
                    })
            });
            if ok {
                return Some(Execution {
                    arm_hold: hold.map(|_| hold_arm),
                    arm_turn: turn_arm,
                    grasp_hold: hold,
                    grasp_turn: turn0,
                    pivot,
                });
            }
        }
        None
    }

    /// The state after `mv` (backward moves keep p(J) and move the base).
    fn apply(&self, s: &GeoState, pl: &Placed, mv: Move) -> GeoState {
        let mut angles = s.angles.clone();
        mv.apply(&mut angles, self.problem.steps());
        let base = match mv.side {
            Side::Forward => s.base(),
            Side::Backward => {
                let pivot = pl.pts[mv.link as usize];
                let phi = f64::from(mv.delta) * f64::from(self.problem.granularity).to_radians();
                rotate(pl.pts[0], pivot, phi)
            }
        };
        GeoState::new(angles, base)
    }

    /// Is the state itself executable (for the start)? Also by the closed-form
    /// check the plan's validator applies (`geometry::check_configuration`): the
    /// two differ within their tolerances at the table edge, and a start only
    /// this planner accepts would give a plan the validator (articd) refuses.
    pub fn valid(&self, s: &GeoState) -> bool {
        self.state_ok(&s.angles, &self.place(&s.angles, s.base()), 0.0)
            && crate::geometry::check_configuration(self.object, self.cell, s.base(), &self.problem.degrees(&s.angles))
                .is_empty()
    }

    /// How each move of a plan is executed, replayed from `start`; `None` if a move is not executable.
    pub fn executions(&self, start: &GeoState, moves: &[Move]) -> Option<Vec<(Execution, GeoState)>> {
        let mut s = start.clone();
        let mut out = Vec::with_capacity(moves.len());
        for &mv in moves {
            let pl = self.place(&s.angles, s.base());
            let ex = self.motion_ok(&pl, mv)?;
            s = self.apply(&s, &pl, mv);
            out.push((ex, s.clone()));
        }
        Some(out)
    }
}

impl SearchSpace for GeoSpace<'_> {
    type State = GeoState;

    /// Candidates only: every move's end state, unchecked ([`Self::edge_ok`] checks).
    fn successors(&self, s: &GeoState, out: &mut Vec<(Move, GeoState)>) {
        let pl = self.place(&s.angles, s.base());
        for &mv in &self.moves {
            out.push((mv, self.apply(s, &pl, mv)));
        }
    }

    fn lazy(&self) -> bool {
        true
    }

    fn edge_ok(&self, from: &GeoState, mv: Move, to: &GeoState) -> bool {
        self.state_ok(&to.angles, &self.place(&to.angles, to.base()), self.cell.edge_clearance)
            && self.motion_ok(&self.place(&from.angles, from.base()), mv).is_some()
    }

    fn heuristic(&self, s: &GeoState) -> Option<u32> {
        search::lower_bound(self.problem, self.mode, self.heuristic, &s.angles)
    }

    fn is_goal(&self, s: &GeoState) -> bool {
        crate::goal::goals_met(&self.problem.goals, &s.angles)
    }
}

/// A shortest executable plan from the problem's initial angles with base point `base`,
/// and how each action is executed. Shortest among executable plans: A* with the
/// angle-only optimum as admissible heuristic.
pub fn plan(space: &GeoSpace, base: P2, limits: SearchLimits) -> Result<Vec<(Move, Execution, GeoState)>, SearchError> {
    let start = GeoState::new(space.problem.initial.clone(), base);
    if !space.valid(&start) {
        return Err(SearchError::StartRejected);
    }
    let found = search::astar(space, start.clone(), limits)?;
    let executions = space
        .executions(&start, &found.moves)
        .expect("every move A* kept is executable");
    Ok(found
        .moves
        .into_iter()
        .zip(executions)
        .map(|(m, (e, s))| (m, e, s))
        .collect())
}

/// The written plan of a geometric plan: angles and states as usual, plus per
/// action the arms, grasp points and pivot, per state the base point (all
/// rounded to the micrometre), and the number of arm motions after merging.
pub fn to_plan(problem: &Problem, mode: Mode, base: P2, steps: &[(Move, Execution, GeoState)]) -> crate::plan::Plan {
    let um = |p: P2| p.map(|x| (x * 1e6).round() / 1e6 + 0.0);
    let moves: Vec<Move> = steps.iter().map(|(m, _, _)| *m).collect();
    let mut plan = crate::plan::Plan::from_moves(problem, mode, &moves, true);
    let mut bases = vec![um(base)];
    for (action, (_, ex, state)) in plan.actions.iter_mut().zip(steps) {
        action.arm_hold = ex.arm_hold;
        action.arm_turn = Some(ex.arm_turn);
        action.grasp_hold = ex.grasp_hold.map(um);
        action.grasp_turn = Some(um(ex.grasp_turn));
        action.pivot = Some(um(ex.pivot));
        bases.push(um(state.base()));
    }
    plan.bases = Some(bases);
    plan.motions = Some(plan.arm_motions());
    plan
}

fn hits(p1: &Pose, s1: &Cuboid, p2: &Pose, s2: &Cuboid) -> bool {
    // Cuboid–cuboid is always supported; treat an unsupported pair as a hit (conservative).
    intersection_test(p1, s1, p2, s2).map_or(true, |r| r.intersecting)
}

fn dist(a: P2, b: P2) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

fn rotate(p: P2, pivot: P2, phi: f64) -> P2 {
    let (s, c) = phi.sin_cos();
    let d = [p[0] - pivot[0], p[1] - pivot[1]];
    [pivot[0] + c * d[0] - s * d[1], pivot[1] + s * d[0] + c * d[1]]
}

/// The fold (0..=180°) of a relative angle in radians.
fn fold_deg(rel: f64) -> f64 {
    let d = rel.to_degrees().rem_euclid(360.0);
    d.min(360.0 - d)
}

/// Does the relative angle `rel` changing by `delta` (radians) stay within `max_fold` all the way?
fn fold_path_ok(rel: f64, delta: f64, max_fold: f64) -> bool {
    // Unwrap rel into (-180°, 180°]; the path is the interval [rel, rel + delta].
    let r = {
        let d = rel.to_degrees().rem_euclid(360.0);
        if d > 180.0 {
            d - 360.0
        } else {
            d
        }
    };
    let end = r + delta.to_degrees();
    let (lo, hi) = (r.min(end), r.max(end));
    lo >= -max_fold - 1e-9 && hi <= max_fold + 1e-9
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Arm;

    fn cell() -> Cell {
        Cell {
            table_min: [-2.0, -2.0],
            table_max: [2.0, 2.0],
            left: Arm {
                base: [-0.5, 1.0],
                reach: 5.0,
            },
            right: Arm {
                base: [-0.5, -1.0],
                reach: 5.0,
            },
            min_gripper_spacing: 0.0,
            max_fold_deg: 150.0,
            object_base: [0.0, 0.0],
            edge_clearance: 0.0,
        }
    }

    #[test]
    fn a_start_at_the_table_edge_is_accepted_exactly_when_the_validator_accepts_it() {
        // Found by the soak: a start perceived within 0.1 mm outside the edge was
        // planned from, and every plan refused by articd's re-validation.
        let p = Problem::from_degrees(90, &[0, 0, 0], &[None, None, None]).unwrap();
        let o = ObjectModel::uniform("t", 3, 0.2, 0.03);
        let c = cell();
        let space = GeoSpace::new(&p, Mode::Both, &o, &c);
        for k in -50..=50 {
            let d = f64::from(k) * 1e-5;
            // Straight along +x with its tip d beyond the x = 2 edge; along -x from the -2 edge.
            for (steps, base) in [
                (vec![0, 0, 0], [2.0 + d - 0.6, 0.0]),
                (vec![2, 2, 2], [-2.0 - d + 0.6, 0.0]),
            ] {
                let validator = crate::geometry::check_configuration(&o, &c, base, &p.degrees(&steps)).is_empty();
                let s = GeoState::new(steps, base);
                assert_eq!(space.valid(&s), validator, "tip {d:e} m beyond the edge, {s:?}");
            }
        }
    }

    #[test]
    fn fold_path_limits() {
        let d = |x: f64| x.to_radians();
        assert!(fold_path_ok(d(120.0), d(30.0), 150.0));
        assert!(!fold_path_ok(d(150.0), d(60.0), 150.0), "passes through 180");
        assert!(fold_path_ok(d(-150.0), d(60.0), 150.0));
        assert!(!fold_path_ok(d(-120.0), d(-45.0), 150.0));
    }

    #[test]
    fn backward_moves_keep_the_pivot_and_move_the_base() {
        let p = Problem::from_degrees(90, &[0, 0], &[None, None]).unwrap();
        let o = ObjectModel::uniform("t", 2, 0.2, 0.03);
        let c = cell();
        let space = GeoSpace::new(&p, Mode::Both, &o, &c);
        let s = GeoState::new(vec![0, 0], [0.0, 0.0]);
        let pl = space.place(&s.angles, s.base());
        let next = space.apply(&s, &pl, Move::new(1, Side::Backward, 1));
        // Link 1 turns about p(1) = (0.2, 0): p(0) goes to (0.2, -0.2).
        let b = next.base();
        assert!((b[0] - 0.2).abs() < 1e-9 && (b[1] + 0.2).abs() < 1e-9, "{b:?}");
        assert_eq!(next.angles, [1, 0]);
    }

    #[test]
    fn a_turn_into_a_link_is_refused_and_a_turn_away_is_not() {
        // Three links folded as a U: link 3 lies above link 1, 0.1 m away.
        let p = Problem::from_degrees(90, &[0, 90, 180], &[None, None, Some(270)]).unwrap();
        let o = ObjectModel {
            name: "t".into(),
            lengths: vec![0.2, 0.1, 0.2],
            thickness: 0.03,
        };
        let c = cell();
        let space = GeoSpace::new(&p, Mode::Forward, &o, &c);
        let s = GeoState::new(vec![0, 1, 2], [0.0, 0.0]);
        assert!(space.valid(&s));
        let pl = space.place(&s.angles, s.base());
        // 180° → 270° (+1): link 3 swings down about p(2) = (0.2, 0.1) across the end of link 1.
        assert!(space.motion_ok(&pl, Move::new(3, Side::Forward, 1)).is_none());
        // 180° → 90° (-1): link 3 swings up, away from link 1: fine.
        assert!(space.motion_ok(&pl, Move::new(3, Side::Forward, -1)).is_some());
    }
}
