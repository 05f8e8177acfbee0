//! Planner-side geometry: which moves can a dual-arm robot really execute?
//!
//! [`GeoSpace`] is the search space of the geometric planner: states are link
//! angles *and* the object's base point p(0) (backward moves turn links 1..J
//! about p(J), so p(0) moves). It keeps exactly the moves that docs/geometry.md
//! ("Executable: the one definition") calls executable — fold path, swept
//! self-collision of the link cores, swept table margin with the edge-clearance
//! rule, the end state's reach, and an arm assignment — each decided over the
//! **whole** rotation, not on samples:
//! - a point turning about the pivot is on a circle, so the extreme of any
//!   linear function (table sides, the grippers' y) or of the distance to a
//!   fixed point (reach, gripper spacing) over the arc is at an end of the arc
//!   or where the arc passes the direction of that function ([`max_cos`]);
//! - two convex cores first touch when a vertex of one meets an edge of the
//!   other, so a swept collision is a vertex arc crossing an edge, in the frame
//!   of either link ([`sweep_hits`]).
//!
//! The validator ([`crate::geometry`], [`crate::validate`]) decides the same
//! definition with other code (conservative advancement, separating axes); the
//! property tests hold the two against each other and against breadth-first
//! search over the validator's moves.
//!
//! parry3d (0.31, glam-based) is the broad phase: [`pose`] and [`cuboid`] are
//! the only conversion points, and a pair is handed to the exact test unless
//! parry proves it at least [`BROAD_SLACK`] apart (f32 rounding is far below
//! that), so parry never changes an answer.
//!
//! One module per concern: `parry` (that boundary), `arc` (the closed forms over
//! a rotation), `cache` (the per-key caches), this module (the search space,
//! [`GeoSpace`]), `staged` (the searches: [`plan`], [`plan_staged`]),
//! `base_bound` (the base-point bound) and `relaxed` (the proof that no plan
//! exists where the search runs out of budget: [`unreachable_anywhere`]).
//!
//! The self-collision part of a sweep depends only on the object's shape (its
//! joint angles) and the move, not on where the object lies: it is cached per
//! (shape, move), so the many placements of one shape that both-mode search
//! visits are swept once.
//!
//! The heuristic is the closed-form optimum of the angle model with per-joint
//! turn limits ([`crate::exact::distance_folded`], limits from [`turn_limits`]):
//! every executable plan turns each joint only within the fold limit and the
//! fold at which its grippers keep their spacing, and never through 180°, so
//! that relaxed model's optimum is admissible and, as an exact distance of a
//! graph containing every executable move, consistent. In both and backward
//! mode a second bound knows where the object lies ([`base_bound`]): the
//! searches by bounded length of [`plan_staged`] take it as well.

use std::cell::RefCell;

use parry3d::query::distance;
use parry3d::shape::Ball;
use rustc_hash::FxHashMap;
use smallvec::SmallVec;

pub use crate::geometry::HOLD_OFFSET;
use crate::geometry::{dist, link_corners, midpoint, shrunk_corners, tol, Cell, ObjectModel, P2};
use crate::model::{Deg, Mode, Move, Problem, Side};
use crate::offgrid::Angles;
use crate::search::{self, Heuristic, LazySpace, SearchError, SearchLimits, SearchSpace};

/// Base points are hashed on a 10 nm grid.
const GRID: f64 = 1e-8;

/// `(x / GRID).round() as i64`, without the library call of `f64::round`
/// (a tenth of the candidates' cost): half away from zero, exact below 2^52.
fn grid_cell(x: f64) -> i64 {
    let y = x / GRID;
    let t = y as i64;
    let r = y - t as f64;
    t.saturating_add(i64::from(r >= 0.5))
        .saturating_sub(i64::from(r <= -0.5))
}

/// The cell of base point `base` (duplicate detection's grid).
fn cell_of(base: P2) -> [i64; 2] {
    [grid_cell(base[0]), grid_cell(base[1])]
}

/// Angular slack of the contact-event test, radians (a contact this close to
/// either end of the arc counts).
const ANGLE_SLACK: f64 = 1e-12;

use crate::model::ArmSide;

mod arc;
mod base_bound;
mod cache;
mod parry;
mod relaxed;
mod staged;

use arc::*;
use cache::*;
pub use parry::{cuboid, pose, BROAD_SLACK};
pub use relaxed::{relaxed_cell, unreachable_anywhere};
pub use staged::{plan, plan_staged, PLAIN_FIRST};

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

/// A geometric state: angles (grid steps, plus exact offsets off the grid —
/// [`crate::offgrid`]) and the exact base point. Two states are the same state
/// when their angles are equal and their base points fall in the same cell of
/// a 10 nm grid (the search's duplicate detection); every check uses the exact
/// base point, which a plan's replay reproduces.
#[derive(Clone, Debug)]
pub struct GeoState {
    /// Inline up to 8 links.
    pub angles: Angles,
    cell: [i64; 2],
    base: P2,
}

impl PartialEq for GeoState {
    fn eq(&self, other: &Self) -> bool {
        self.cell == other.cell && self.angles == other.angles
    }
}

impl Eq for GeoState {}

impl std::hash::Hash for GeoState {
    fn hash<H: std::hash::Hasher>(&self, h: &mut H) {
        self.angles.hash(h);
        self.cell.hash(h);
    }
}

impl GeoState {
    /// A state on the grid: angles in steps.
    pub fn new(angles: impl Into<SmallVec<[u16; 8]>>, base: P2) -> Self {
        Self::at(Angles::grid(&angles.into()), base)
    }

    /// A state with any angles of the off-grid model.
    pub fn at(angles: Angles, base: P2) -> Self {
        Self {
            angles,
            cell: cell_of(base),
            base,
        }
    }

    pub fn base(&self) -> P2 {
        self.base
    }
}

/// The geometric search space (see the module docs).
pub struct GeoSpace<'a> {
    pub problem: &'a Problem,
    pub mode: Mode,
    pub object: &'a ObjectModel,
    pub cell: &'a Cell,
    /// `Exact` (the turn-limited angle optimum) for planning; `Zero` gives breadth-first search.
    pub heuristic: Heuristic,
    /// States are told apart by their angles alone (the base point is left out
    /// of [`LazySpace::key`]): exact only when no check depends on where the
    /// object lies, as with [`relaxed_cell`]'s cell ([`unreachable_anywhere`]).
    base_free: bool,
    moves: Vec<Move>,
    /// Per joint (between links i and i+1, index i; 0 unused): the fold, in steps,
    /// within which the joint can be turned at all — the fold limit, and the
    /// gripper spacing, which shrinks with the fold of the turned joint alone.
    turn_limits: Vec<i32>,
    /// Swept self-collision per (shape, move) ([`GeoSpace::sweep_key`]): 1 when the sweep is clear.
    sweeps: RefCell<Cache<u8>>,
    /// The heuristic per (packed) angles.
    bounds: RefCell<Cache<u8>>,
    /// The heuristic per angles off the grid ([`crate::offgrid::bound`]).
    off_bounds: RefCell<FxHashMap<Angles, Option<u32>>>,
    /// Bits of one packed angle (steps), and of a move's slot in [`GeoSpace::sweep_key`].
    angle_bits: u32,
    slot_bits: u32,
    /// cos and sin of each grid angle (steps), as `place` would compute them.
    trig: Vec<(f64, f64)>,
    /// (sin, cos) of a move's turn, for `delta` −1 and +1.
    turn: [(f64, f64); 2],
}

/// One move's turn from a state (see [`GeoSpace::turn_of`]).
#[derive(Clone, Copy)]
struct Turn {
    /// Radians, signed as the move's direction.
    delta: f64,
    /// (sin, cos) of `delta`.
    trig: (f64, f64),
    /// A full grid step (not a partial move from off the grid).
    full: bool,
}

/// A state placed on the table: what the move checks need of it, computed
/// once per expanded state ([`LazySpace::prepare`]).
pub struct Placed {
    /// Joint points p(0..=n).
    pts: SmallVec<[P2; 9]>,
    /// Absolute angle of each link, radians.
    theta: SmallVec<[f64; 8]>,
    /// The margin the moving links must keep (rule 3): min(clearance, the state's own margin).
    required: f64,
    /// The distance the moving links' cores must stay more than from the
    /// static ones (rule 2): [`crate::geometry::state_link_distance`].
    link_required: f64,
}

/// The joints' turn limits of [`GeoSpace::turn_limits`]: the largest fold k
/// steps (k ≤ the fold limit) at which the grippers of a turn of that joint are
/// still `min_gripper_spacing` apart. The holding grasp is a from the pivot on
/// one link, the turning grasp b on the other, so their distance² is
/// a² + b² + 2ab·cos(fold): it shrinks as the fold grows, and a turn keeps the
/// spacing exactly when both its end folds do. Forward moves turn joint i
/// holding link i, backward moves holding link i+1 (other a and b); both mode
/// takes the looser. −1: the joint can never turn. The spacing is compared with
/// 2·NUM of extra slack, so the limits are never tighter than the definition.
fn turn_limits(problem: &Problem, mode: Mode, object: &ObjectModel, cell: &Cell) -> Vec<i32> {
    let g = f64::from(problem.granularity);
    let fold = ((cell.max_fold_deg + tol::NUM) / g).floor() as i32;
    let s = (cell.min_gripper_spacing - 2.0 * tol::NUM).max(0.0);
    let limit = |held: f64, turned: f64| {
        let (a, b) = (HOLD_OFFSET.min(held / 2.0), turned / 2.0);
        (0..=fold)
            .take_while(|&k| a * a + b * b + 2.0 * a * b * (f64::from(k) * g).to_radians().cos() >= s * s)
            .last()
            .unwrap_or(-1)
    };
    let l = &object.lengths;
    let mut out = vec![fold; l.len()];
    for i in 1..l.len() {
        let forward = limit(l[i - 1], l[i]);
        let backward = limit(l[i], l[i - 1]);
        out[i] = match mode {
            Mode::Forward => forward,
            Mode::Backward => backward,
            Mode::Both => forward.max(backward),
        };
    }
    out
}

impl<'a> GeoSpace<'a> {
    pub fn new(problem: &'a Problem, mode: Mode, object: &'a ObjectModel, cell: &'a Cell) -> Self {
        let turn_limits = turn_limits(problem, mode, object, cell);
        let n = problem.links();
        let angle_bits = 32 - (u32::from(problem.steps()) - 1).leading_zeros();
        let slot_bits = 32 - (4 * n as u32 - 1).leading_zeros();
        Self {
            problem,
            mode,
            object,
            cell,
            heuristic: Heuristic::Exact,
            base_free: false,
            moves: Move::all(mode, problem.links()),
            turn_limits,
            sweeps: RefCell::new(Cache::new(angle_bits * (n as u32 - 1) + slot_bits)),
            bounds: RefCell::new(Cache::new(angle_bits * n as u32)),
            off_bounds: RefCell::new(FxHashMap::default()),
            angle_bits,
            slot_bits,
            trig: (0..problem.steps())
                .map(|k| {
                    let t = (f64::from(k) * f64::from(problem.granularity)).to_radians();
                    (t.cos(), t.sin())
                })
                .collect(),
            turn: [-1.0, 1.0].map(|d: f64| (d * f64::from(problem.granularity).to_radians()).sin_cos()),
        }
    }

    /// (sin, cos) of `mv`'s turn (as `delta(mv).sin_cos()`).
    fn turn_trig(&self, mv: Move) -> (f64, f64) {
        self.turn[usize::from(mv.delta > 0)]
    }

    fn rad(&self, steps: u16) -> f64 {
        (f64::from(steps) * f64::from(self.problem.granularity)).to_radians()
    }

    fn place(&self, angles: &Angles, base: P2) -> Placed {
        let n = angles.links();
        let mut pts = SmallVec::with_capacity(n + 1);
        pts.push(base);
        let mut p = base;
        for (i, len) in self.object.lengths.iter().enumerate().take(n) {
            p = self.next_joint(p, *len, angles, i);
            pts.push(p);
        }
        let w = self.object.thickness;
        // The least over the links: the least over all corners.
        let margin = pts
            .windows(2)
            .map(|j| crate::geometry::margin(self.cell, &link_corners(j[0], j[1], w)))
            .fold(f64::MAX, f64::min);
        let mut theta = SmallVec::new();
        for i in 0..n {
            theta.push(self.theta(angles, i));
        }
        let link_required = crate::geometry::state_link_distance(self.object, self.cell, &pts);
        Placed {
            theta,
            pts,
            required: crate::geometry::required_margin(self.cell, margin),
            link_required,
        }
    }

    /// Link `i`'s (0-based) absolute angle, radians: from the grid's tables on
    /// the grid, as [`Deg::radians`] (the validator's conversion) off it.
    fn theta(&self, angles: &Angles, i: usize) -> f64 {
        match angles.offset(i) {
            0 => self.rad(angles.steps[i]),
            _ => angles.deg(i, self.problem.granularity).radians(),
        }
    }

    /// The end of link `i` (0-based, of `len`) that starts at `p`.
    fn next_joint(&self, p: P2, len: f64, angles: &Angles, i: usize) -> P2 {
        let (cos, sin) = match angles.offset(i) {
            0 => self.trig[usize::from(angles.steps[i])],
            _ => {
                let t = self.theta(angles, i);
                (t.cos(), t.sin())
            }
        };
        [p[0] + len * cos, p[1] + len * sin]
    }

    fn pivot(pl: &Placed, mv: Move) -> P2 {
        pl.pts[mv.joint()]
    }

    /// How far `mv` turns from `angles` (radians, signed as `mv.delta`), and
    /// (sin, cos) of it; `None` when the off-grid model does not allow it.
    fn turn_of(&self, angles: &Angles, mv: Move) -> Option<Turn> {
        if angles.on_grid() {
            return Some(self.full_turn(mv));
        }
        let (milli, _) = angles.turn(mv, self.problem.granularity)?;
        Some(self.turn_by(mv, milli))
    }

    /// A full grid step of `mv`, from the tables.
    fn full_turn(&self, mv: Move) -> Turn {
        Turn {
            delta: f64::from(mv.delta) * f64::from(self.problem.granularity).to_radians(),
            trig: self.turn_trig(mv),
            full: true,
        }
    }

    /// `mv` turning its links by `milli` millidegrees: a full step as [`Self::full_turn`],
    /// a partial move computed.
    fn turn_by(&self, mv: Move, milli: i32) -> Turn {
        if milli.unsigned_abs() == crate::offgrid::grid_milli(self.problem.granularity) {
            return self.full_turn(mv);
        }
        let delta = (f64::from(milli) / f64::from(Deg::MILLI)).to_radians();
        Turn {
            delta,
            trig: delta.sin_cos(),
            full: false,
        }
    }

    /// `count` angles (steps) packed into 128 bits, when they fit.
    fn pack(&self, count: usize, angles: impl Iterator<Item = u16>) -> Option<u128> {
        let bits = self.angle_bits;
        (bits as usize * count <= 128).then(|| angles.fold(0u128, |key, a| (key << bits) | u128::from(a)))
    }

    /// The absolute angles, packed.
    /// The base point's part of a state's key: its cell, or nothing when
    /// states are told apart by their angles alone ([`relaxed`]).
    fn cell_key(&self, base: P2) -> [i64; 2] {
        if self.base_free {
            [0; 2]
        } else {
            cell_of(base)
        }
    }

    fn angles_key(&self, angles: &[u16]) -> Option<u128> {
        self.pack(angles.len(), angles.iter().copied())
    }

    /// The absolute angles packed as `key` ([`Self::angles_key`]).
    fn unpack(&self, key: u128) -> SmallVec<[u16; 8]> {
        let (bits, n) = (self.angle_bits as usize, self.problem.links());
        let mask = (1u128 << bits) - 1;
        (0..n).map(|i| ((key >> (bits * (n - 1 - i))) & mask) as u16).collect()
    }

    /// The object's shape (joint angles relative to link 1), packed (on the grid only).
    fn shape_key(&self, angles: &Angles) -> Option<u128> {
        if !angles.on_grid() {
            return None;
        }
        let angles = &angles.steps[..];
        let k = self.problem.steps();
        let rel = angles[1..].iter().map(|&a| (a + k - angles[0]) % k);
        self.pack(angles.len() - 1, rel)
    }

    /// The object's shape and `mv`, packed (on the grid only): the key of the
    /// sweep cache — the shape, then the move's slot (side, link, direction) in
    /// `slot_bits`.
    fn sweep_key(&self, angles: &Angles, mv: Move) -> Option<u128> {
        let n = angles.links();
        let slot_bits = self.slot_bits;
        let slot = match mv.side {
            Side::Forward => 0,
            Side::Backward => 2 * n,
        } + 2 * (usize::from(mv.link) - 1)
            + usize::from(mv.delta > 0);
        let shape = self.shape_key(angles)?;
        (self.angle_bits * (n as u32 - 1) + slot_bits <= 128).then(|| (shape << slot_bits) | slot as u128)
    }

    /// Rule 2: do the cores of the moving links stay more than the state's
    /// required distance ([`Placed::link_required`]) from the cores of the
    /// non-adjacent static links over the whole turn? (Depends on the shape only.)
    fn sweep_clear(&self, pl: &Placed, mv: Move, pivot: P2, delta: f64) -> bool {
        let n = pl.theta.len();
        let turned = mv.turned(n);
        let w = self.object.thickness;
        // No clearance: cores grown by NUM/2, so cores closer than NUM collide
        // (rule g1). A clearance q: the cores themselves, closer than q somewhere.
        let q = pl.link_required;
        let touch = q <= tol::NUM;
        let grow = if touch { tol::NUM / 2.0 } else { 0.0 };
        let core = |i: usize| shrunk_corners(pl.pts[i], pl.pts[i + 1], w, tol::TOUCH - grow);
        let broad = if touch { BROAD_SLACK } else { BROAD_SLACK + q };
        for m in turned.clone() {
            let moving = core(m);
            let reach = moving
                .iter()
                .map(|c| (c[0] - pivot[0]).hypot(c[1] - pivot[1]))
                .fold(0.0, f64::max);
            let ball = Ball::new((reach + BROAD_SLACK) as f32);
            for s in (0..n).filter(|s| !turned.contains(s) && s.abs_diff(m) >= 2) {
                // Broad phase: the static core farther from the pivot than any moving point.
                let at = pose(midpoint(pl.pts[s], pl.pts[s + 1]), pl.theta[s]);
                let shape = cuboid(self.object.lengths[s], w, -tol::TOUCH);
                let apart = distance(&pose(pivot, 0.0), &ball, &at, &shape).map_or(0.0, |d| f64::from(d.distance));
                if apart > broad {
                    continue;
                }
                let hit = if touch {
                    sweep_hits(&moving, &core(s), pivot, delta)
                } else {
                    sweep_closer(&moving, &core(s), pivot, delta, q)
                };
                if hit {
                    return false;
                }
            }
        }
        true
    }

    /// Rule 3's most frequent refusal, decided cheaply: does a joint point of
    /// the links `mv` turns end inside the required margin? Every link's
    /// corners lie on both sides of its joint points, so a corner then ends at
    /// least as far out; with NUM of slack this refuses only what the arcs of
    /// [`keeps_margin`] refuse. The search applies it to candidate edges
    /// before they are queued.
    fn ends_off_table(&self, pl: &Placed, mv: Move, turn: Turn) -> bool {
        let turned = mv.turned(pl.theta.len());
        let pivot = Self::pivot(pl, mv);
        let limit = pl.required - 2.0 * tol::NUM;
        // The joint points of the turned links but the pivot (which stays).
        let points = &pl.pts[turned.start..turned.end + 1];
        let moving = match mv.side {
            Side::Forward => &points[1..],
            Side::Backward => &points[..points.len() - 1],
        };
        moving.iter().any(|&p| {
            let p = crate::geometry::rotate_by(p, pivot, turn.trig);
            box_margin(self.cell, p, p) < limit
        })
    }

    /// The checks of `mv` from `pl` (rules 1–5 of docs/geometry.md, the end
    /// state's reach included); `None` when not executable. `angles` are `pl`'s.
    fn motion_ok(&self, angles: &Angles, pl: &Placed, mv: Move) -> Option<Execution> {
        let turn = self.turn_of(angles, mv)?;
        if self.ends_off_table(pl, mv, turn) {
            return None;
        }
        self.motion_ok_but_ends(angles, pl, mv, turn)
    }

    /// [`Self::motion_ok`] for a move whose joint points are known to end on
    /// the table ([`Self::ends_off_table`] false): the candidates the search
    /// queued.
    fn motion_ok_but_ends(&self, angles: &Angles, pl: &Placed, mv: Move, turn: Turn) -> Option<Execution> {
        let n = pl.theta.len();
        let turned = mv.turned(n);
        let pivot = Self::pivot(pl, mv);
        let delta = turn.delta;
        if !self.fold_ok(pl, mv, turn) {
            return None;
        }
        // Rule 2 when it is known for this shape (a hash lookup): the same shape
        // and move sweep alike anywhere.
        let key = self.sweep_key(angles, mv);
        let cached = key.and_then(|key| self.sweeps.borrow().get(key)).map(|v| v == 1);
        if cached == Some(false) {
            return None;
        }
        // Rule 4: the moved links' middles stay within reach (the rest of the end
        // state is covered by rules 1–3 and the start state).
        for i in turned.clone() {
            let mid = crate::geometry::rotate_by(midpoint(pl.pts[i], pl.pts[i + 1]), pivot, turn.trig);
            if !crate::geometry::reachable(self.cell, mid) {
                return None;
            }
        }
        // Rule 5: an arm assignment.
        let ex = self.assign_arms(pl, mv, pivot, turn)?;
        // Rule 3: the moving links keep min(clearance, the state's margin).
        let w = self.object.thickness;
        let moving = turned.clone().flat_map(|i| link_corners(pl.pts[i], pl.pts[i + 1], w));
        if !keeps_margin(self.cell, moving, pivot, turn, pl.required - tol::NUM) {
            return None;
        }
        // Rule 2, computed once per shape and move.
        let clear = cached.unwrap_or_else(|| {
            let clear = self.sweep_clear(pl, mv, pivot, delta);
            if let Some(key) = key {
                self.sweeps.borrow_mut().insert(key, u8::from(clear));
            }
            clear
        });
        clear.then_some(ex)
    }

    /// Rule 1: the fold at the turned joint does not pass through the limit.
    fn fold_ok(&self, pl: &Placed, mv: Move, turn: Turn) -> bool {
        let (a, b) = (mv.joint(), mv.joint() + 1);
        if a == 0 || b > pl.theta.len() {
            return true;
        }
        let rel = pl.theta[b - 1] - pl.theta[a - 1];
        let signed = match (turn.full, mv.side) {
            (true, _) => f64::from(mv.joint_change()) * f64::from(self.problem.granularity).to_radians(),
            (false, Side::Forward) => turn.delta,
            (false, Side::Backward) => -turn.delta,
        };
        fold_path_ok(rel, signed, self.cell.max_fold_deg)
    }

    /// Rule 5: the first assignment (hold left, turn right), then (hold right,
    /// turn left), that reaches and keeps the grippers apart and uncrossed.
    fn assign_arms(&self, pl: &Placed, mv: Move, pivot: P2, turn: Turn) -> Option<Execution> {
        let (turn0, hold) = crate::geometry::grasps(self.object, &pl.pts, mv);
        let arc = Arc::of(turn0, pivot, turn.delta, turn.trig);
        let arm = |side: ArmSide| match side {
            ArmSide::Left => self.cell.left,
            ArmSide::Right => self.cell.right,
        };
        for (hold_arm, turn_arm) in [(ArmSide::Left, ArmSide::Right), (ArmSide::Right, ArmSide::Left)] {
            let t = arm(turn_arm);
            if !arc.within(t.base, t.reach + tol::NUM) {
                continue;
            }
            if let Some(h) = hold {
                let a = arm(hold_arm);
                if dist(h, a.base) > a.reach + tol::NUM || !self.grippers_ok(&arc, h, turn_arm) {
                    continue;
                }
            }
            return Some(Execution {
                arm_hold: hold.map(|_| hold_arm),
                arm_turn: turn_arm,
                grasp_hold: hold,
                grasp_turn: turn0,
                pivot,
            });
        }
        None
    }

    /// Rule 5 without the arms' reach: the turning grasp on `arc` stays
    /// `min_gripper_spacing` from the holding grasp `h` and, turned by
    /// `turn_arm`, does not cross it (the left gripper's y ≥ the right
    /// gripper's y − NUM).
    fn grippers_ok(&self, arc: &Arc, h: P2, turn_arm: ArmSide) -> bool {
        arc.apart(h, self.cell.min_gripper_spacing - tol::NUM)
            && match turn_arm {
                ArmSide::Right => arc.below([0.0, 1.0], h[1] + tol::NUM),
                ArmSide::Left => arc.below([0.0, -1.0], -h[1] + tol::NUM),
            }
    }

    /// The state after `mv` (backward moves keep p(J) and move the base);
    /// `pivot` is p(J) for backward moves (unused for forward ones).
    /// `None` when the off-grid model does not allow `mv` from `s`.
    fn apply(&self, s: &GeoState, pivot: impl FnOnce() -> P2, mv: Move) -> Option<GeoState> {
        let (angles, trig) = if s.angles.on_grid() {
            let mut angles = s.angles.clone();
            mv.apply(&mut angles.steps, self.problem.steps());
            (angles, self.turn_trig(mv))
        } else {
            let (milli, next) = s.angles.turn(mv, self.problem.granularity)?;
            (next, self.turn_by(mv, milli).trig)
        };
        Some(GeoState::at(angles, Self::moved_base(s.base(), pivot, mv, trig)))
    }

    /// The base point p(0) after `mv` turning by (sin, cos) `trig`: kept by a
    /// forward move, turned about p(J) (`pivot`) by a backward one.
    fn moved_base(base: P2, pivot: impl FnOnce() -> P2, mv: Move, trig: (f64, f64)) -> P2 {
        match mv.side {
            Side::Forward => base,
            Side::Backward => crate::geometry::rotate_by(base, pivot(), trig),
        }
    }

    /// Is the state executable (rules g1–g4)? Decided by the validator's own
    /// check of a state (`geometry::check_configuration`), so a start is
    /// accepted exactly when the validator accepts it; planned states are
    /// covered by the move checks.
    pub fn valid(&self, s: &GeoState) -> bool {
        crate::geometry::check_configuration(
            self.object,
            self.cell,
            s.base(),
            &s.angles.degrees(self.problem.granularity),
        )
        .is_empty()
    }

    /// How each move of a plan is executed, replayed from `start`; `None` if a move is not executable.
    pub fn executions(&self, start: &GeoState, moves: &[Move]) -> Option<Vec<(Execution, GeoState)>> {
        let mut s = start.clone();
        let mut out = Vec::with_capacity(moves.len());
        for &mv in moves {
            let pl = self.place(&s.angles, s.base());
            let ex = self.motion_ok(&s.angles, &pl, mv)?;
            s = self.apply(&s, || pl.pts[mv.link as usize], mv)?;
            out.push((ex, s.clone()));
        }
        Some(out)
    }

    /// Is `mv` executable from `s`?
    pub fn executable(&self, s: &GeoState, mv: Move) -> bool {
        self.motion_ok(&s.angles, &self.place(&s.angles, s.base()), mv)
            .is_some()
    }
}

impl SearchSpace for GeoSpace<'_> {
    type State = GeoState;

    /// The executable moves (the planner searches lazily: [`LazySpace`]).
    fn successors(&self, s: &GeoState, out: &mut Vec<(Move, GeoState)>) {
        let pl = self.place(&s.angles, s.base());
        for &mv in &self.moves {
            if self.motion_ok(&s.angles, &pl, mv).is_some() {
                out.extend(self.apply(s, || pl.pts[mv.link as usize], mv).map(|next| (mv, next)));
            }
        }
    }

    /// The heuristic depends on the angles alone: cached per (packed) angles on
    /// the grid, since both-mode search meets the same angles at many base
    /// points. Off the grid: [`crate::offgrid::bound`] (the fewest moves over
    /// the partial moves made first, then the same bound with the joints still
    /// off the grid frozen, and no plan while a goal link is off the grid),
    /// cached per angles.
    fn heuristic(&self, s: &GeoState) -> Option<u32> {
        if s.angles.on_grid() {
            return self.grid_bound(&s.angles.steps);
        }
        if self.heuristic != Heuristic::Exact {
            return Some(0);
        }
        if let Some(&h) = self.off_bounds.borrow().get(&s.angles) {
            return h;
        }
        let h = crate::offgrid::bound(&s.angles, &self.moves, self.problem.granularity, |t| {
            self.frozen_bound(t)
        });
        self.off_bounds.borrow_mut().insert(s.angles.clone(), h);
        h
    }

    fn is_goal(&self, s: &GeoState) -> bool {
        s.angles.meets(&self.problem.goals)
    }
}

impl GeoSpace<'_> {
    /// The bound of [`crate::offgrid::bound`] at `t` with no partial move: on
    /// the grid the grid bound; off it, none while a goal link is off the grid
    /// (full steps never change an offset), else the turn-limited optimum with
    /// the joints off the grid frozen (joint 0 stays circular: a relaxation).
    fn frozen_bound(&self, t: &Angles) -> Option<u32> {
        if t.on_grid() {
            return self.grid_bound(&t.steps);
        }
        if !t.goal_links_on_grid(&self.problem.goals) {
            return None;
        }
        let mut limits = self.turn_limits.clone();
        for j in t.off_grid_joints(self.problem.granularity) {
            if j >= 1 {
                limits[j] = -1;
            }
        }
        crate::exact::distance_folded(self.problem.steps(), &t.steps, &self.problem.goals, self.mode, &limits)
    }

    /// The heuristic of a state on the grid with angles `steps` (cached).
    fn grid_bound(&self, steps: &[u16]) -> Option<u32> {
        self.grid_bound_keyed(|| SmallVec::from_slice(steps), self.angles_key(steps))
    }

    /// [`Self::grid_bound`] of the angles packed as `key`, made by `steps`
    /// when the bound is not cached.
    fn grid_bound_keyed(&self, steps: impl FnOnce() -> SmallVec<[u16; 8]>, key: Option<u128>) -> Option<u32> {
        let compute = || {
            let steps = steps();
            match self.heuristic {
                Heuristic::Exact => crate::exact::distance_folded(
                    self.problem.steps(),
                    &steps,
                    &self.problem.goals,
                    self.mode,
                    &self.turn_limits,
                ),
                h => search::lower_bound(self.problem, self.mode, h, &steps),
            }
        };
        let Some(key) = key else {
            return compute();
        };
        // 0: no plan; 1 + h (bounds above 253 are not kept).
        if let Some(v) = self.bounds.borrow().get(key) {
            return v.checked_sub(1).map(u32::from);
        }
        let h = compute();
        match h {
            None => self.bounds.borrow_mut().insert(key, 0),
            Some(h) if h <= 253 => self.bounds.borrow_mut().insert(key, h as u8 + 1),
            Some(_) => {}
        }
        h
    }
}

/// A state's identity in the search ([`LazySpace::key`]): on the grid, its
/// packed angles and base cell; any other state, itself.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum GeoKey {
    Grid(u128, [i64; 2]),
    /// Boxed: the hash table's entries stay small.
    Any(Box<GeoState>),
}

/// A candidate successor ([`LazySpace::Candidate`]): on the grid, its packed
/// angles and base point (what its key and heuristic need); any other state,
/// itself (boxed: candidates are moved about by the dozen per expansion).
pub enum GeoCandidate {
    Grid { angles: u128, base: P2 },
    Any(Box<GeoState>),
}

impl LazySpace for GeoSpace<'_> {
    type Prepared = Placed;
    type Key = GeoKey;
    type Candidate = GeoCandidate;

    fn key(&self, s: &GeoState) -> GeoKey {
        match self.angles_key(&s.angles.steps) {
            Some(k) if s.angles.on_grid() => GeoKey::Grid(k, self.cell_key(s.base)),
            _ if self.base_free => GeoKey::Any(Box::new(GeoState::at(s.angles.clone(), [0.0; 2]))),
            _ => GeoKey::Any(Box::new(s.clone())),
        }
    }

    fn prepare(&self, s: &GeoState) -> Placed {
        self.place(&s.angles, s.base())
    }

    /// Every move's end state, checked only by [`Self::ends_off_table`]
    /// ([`LazySpace::edge_ok`] checks the rest).
    fn candidates(&self, s: &GeoState, pl: &Placed, out: &mut Vec<(Move, GeoCandidate)>) {
        let grid = s.angles.on_grid() && self.angles_key(&s.angles.steps).is_some();
        for &mv in &self.moves {
            if grid {
                // As `apply` on the grid: the angles moved a full step, the base turned about p(J).
                let turn = self.full_turn(mv);
                if self.ends_off_table(pl, mv, turn) {
                    continue;
                }
                let base = Self::moved_base(s.base(), || pl.pts[mv.link as usize], mv, turn.trig);
                let mut next = crate::offgrid::copied(&s.angles.steps);
                mv.apply(&mut next, self.problem.steps());
                let angles = self.angles_key(&next).expect("moved angles pack as the angles do");
                out.push((mv, GeoCandidate::Grid { angles, base }));
                continue;
            }
            if self
                .turn_of(&s.angles, mv)
                .is_some_and(|turn| self.ends_off_table(pl, mv, turn))
            {
                continue;
            }
            if let Some(next) = self.apply(s, || pl.pts[mv.link as usize], mv) {
                out.push((mv, GeoCandidate::Any(Box::new(next))));
            }
        }
    }

    fn candidate_key(&self, c: &GeoCandidate) -> GeoKey {
        match c {
            GeoCandidate::Grid { angles, base } => GeoKey::Grid(*angles, self.cell_key(*base)),
            GeoCandidate::Any(s) => self.key(s),
        }
    }

    fn candidate_heuristic(&self, c: &GeoCandidate) -> Option<u32> {
        match c {
            GeoCandidate::Grid { angles, .. } => self.grid_bound_keyed(|| self.unpack(*angles), Some(*angles)),
            GeoCandidate::Any(s) => self.heuristic(s),
        }
    }

    fn successor(&self, s: &GeoState, pl: &Placed, mv: Move) -> GeoState {
        self.apply(s, || pl.pts[mv.link as usize], mv)
            .expect("the move was generated from this state")
    }

    /// Every queued edge passed [`Self::ends_off_table`] in [`Self::candidates`].
    fn edge_ok(&self, from: &GeoState, pl: &Placed, mv: Move) -> bool {
        self.turn_of(&from.angles, mv)
            .and_then(|turn| self.motion_ok_but_ends(&from.angles, pl, mv, turn))
            .is_some()
    }
}

/// The written plan of a geometric plan: angles and states as usual, plus per
/// action the arms, grasp points and pivot, per state the base point (full
/// precision), and the number of arm motions after merging.
pub fn to_plan(problem: &Problem, mode: Mode, base: P2, steps: &[(Move, Execution, GeoState)]) -> crate::plan::Plan {
    // Full precision (not rounded): the arm process checks every command's arms
    // with these points, and a rounded point could turn an allowed equality
    // (grippers at equal y) into a refusal. Only −0 is written as 0.
    let written = |p: P2| p.map(|x| x + 0.0);
    let moves: Vec<Move> = steps.iter().map(|(m, _, _)| *m).collect();
    let mut plan = crate::plan::Plan::from_moves(problem, mode, &moves, true);
    let mut bases = vec![written(base)];
    for (action, (_, ex, state)) in plan.actions.iter_mut().zip(steps) {
        action.arm_hold = ex.arm_hold;
        action.arm_turn = Some(ex.arm_turn);
        action.grasp_hold = ex.grasp_hold.map(written);
        action.grasp_turn = Some(written(ex.grasp_turn));
        action.pivot = Some(written(ex.pivot));
        bases.push(written(state.base()));
    }
    plan.bases = Some(bases);
    plan.motions = Some(plan.arm_motions());
    plan
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Arm;

    #[test]
    fn grid_cells_are_rounded_base_points() {
        let mut rng = crate::rng::Rng::new(3);
        let halves = (-40..40).map(|i| (f64::from(i) + 0.5) * GRID);
        let wide: Vec<f64> = (0..20_000).map(|_| (rng.uniform() - 0.5) * 4.0).collect();
        let near: Vec<f64> = (0..20_000).map(|_| (rng.uniform() - 0.5) * 1e-6).collect();
        let ends = [0.0, -0.0, GRID / 2.0, -GRID / 2.0, f64::NAN];
        for x in halves.chain(wide).chain(near).chain(ends) {
            assert_eq!(grid_cell(x), (x / GRID).round() as i64, "{x:e}");
        }
    }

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
            link_clearance: 0.0,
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
    fn arc_extremes_match_dense_sampling() {
        // The closed forms against 20 000 samples of the arc (which can only
        // under-estimate an extreme, by at most r·(1 − cos(Δ/40 000))).
        let c = cell();
        let mut rng = crate::rng::Rng::new(5);
        for _ in 0..500 {
            let p = [rng.uniform() * 2.0 - 1.0, rng.uniform() * 2.0 - 1.0];
            let q = [rng.uniform() * 2.0 - 1.0, rng.uniform() * 2.0 - 1.0];
            let delta = (rng.uniform() * 2.0 - 1.0) * std::f64::consts::PI;
            let arc = Arc::of(q, p, delta, delta.sin_cos());
            let b = [rng.uniform(), rng.uniform()];
            let samples: Vec<P2> = (0..=20_000)
                .map(|k| crate::geometry::rotate_point(q, p, delta * f64::from(k) / 20_000.0))
                .collect();
            let slack = arc.radius * (1.0 - (delta / 40_000.0).cos()) + 1e-12;
            let sampled_margin = crate::geometry::margin(&c, &samples);
            let m = swept_margin(&c, &[q], p, delta, delta.sin_cos());
            assert!(
                m <= sampled_margin + 1e-12 && m >= sampled_margin - slack,
                "{m} vs {sampled_margin}"
            );
            let far = samples.iter().map(|&x| dist(x, b)).fold(0.0, f64::max);
            let near = samples.iter().map(|&x| dist(x, b)).fold(f64::MAX, f64::min);
            // Squared distances: |t − b|² = c² + r² + 2rc·cos(·) deviates by at most 2rc(1 − cos θ).
            let sq = 2.0 * arc.radius * dist(p, b) * (1.0 - (delta / 40_000.0).cos()) + 1e-12;
            assert!(
                (arc.max_dist(b).powi(2) - far * far).abs() <= sq,
                "{} vs {far}",
                arc.max_dist(b)
            );
            assert!(
                (arc.min_dist(b).powi(2) - near * near).abs() <= sq,
                "{} vs {near}",
                arc.min_dist(b)
            );
            let top = samples.iter().map(|x| x[1]).fold(f64::MIN, f64::max);
            assert!((arc.max_along([0.0, 1.0]) - top).abs() <= slack);
        }
    }

    #[test]
    fn caches_keep_every_value_in_both_forms() {
        let flat = Cache::<u8>::FLAT_BITS;
        for bits in [4, flat, flat + 1, 100] {
            let mut c: Cache<u8> = Cache::new(bits);
            assert_eq!(matches!(c, Cache::Flat(_)), bits <= flat, "{bits} bits");
            let last = (1u128 << bits) - 1;
            for (key, value) in [(0, 0), (3, 1), (9, 254), (last, 7)] {
                assert_eq!(c.get(key), None, "{bits} bits, key {key}: not known yet");
                c.insert(key, value);
                assert_eq!(c.get(key), Some(value), "{bits} bits, key {key}");
            }
            assert_eq!(c.get(1), None);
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
    fn a_search_taken_up_again_finds_what_one_run_finds() {
        // Pair 39 of `artic geobench --objects 3x40 --granularity 30 --modes both --seed 1`:
        // a plan of many states.
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config");
        let o = ObjectModel::load(&root.join("objects/3x40.toml")).unwrap();
        let c = Cell::load(&root.join("cells/baxter.toml")).unwrap();
        let p = Problem::from_degrees(30, &[240, 150, 60], &[Some(30), Some(180), Some(180)]).unwrap();
        let space = GeoSpace::new(&p, Mode::Both, &o, &c);
        let start = GeoState::new(p.initial.clone(), c.object_base);
        let once = search::astar_lazy(&space, start.clone(), SearchLimits::default()).unwrap();
        assert!(once.expanded > 200, "{} expanded", once.expanded);
        let mut chunked = search::LazySearch::new(start, u32::MAX);
        let mut budget = 0;
        let found = loop {
            budget += 7;
            let limits = SearchLimits {
                max_expansions: budget,
                ..SearchLimits::default()
            };
            match chunked.run(&space, limits) {
                Ok(found) => break found,
                Err(s) => assert!(matches!(s.error, SearchError::LimitReached { .. }), "{s:?}"),
            }
        };
        assert_eq!(found, once);
    }

    #[test]
    fn backward_moves_keep_the_pivot_and_move_the_base() {
        let p = Problem::from_degrees(90, &[0, 0], &[None, None]).unwrap();
        let o = ObjectModel::uniform("t", 2, 0.2, 0.03);
        let c = cell();
        let space = GeoSpace::new(&p, Mode::Both, &o, &c);
        let s = GeoState::new(vec![0, 0], [0.0, 0.0]);
        let mv = Move::new(1, Side::Backward, 1);
        let next = space.successor(&s, &space.prepare(&s), mv);
        assert_eq!(
            next,
            space.apply(&s, || space.place(&s.angles, s.base()).pts[1], mv).unwrap()
        );
        // Link 1 turns about p(1) = (0.2, 0): p(0) goes to (0.2, -0.2).
        let b = next.base();
        assert!((b[0] - 0.2).abs() < 1e-9 && (b[1] + 0.2).abs() < 1e-9, "{b:?}");
        assert_eq!(next.angles.steps[..], [1, 0]);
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
        // 180° → 270° (+1): link 3 swings down about p(2) = (0.2, 0.1) across the end of link 1.
        assert!(!space.executable(&s, Move::new(3, Side::Forward, 1)));
        // 180° → 90° (-1): link 3 swings up, away from link 1: fine.
        assert!(space.executable(&s, Move::new(3, Side::Forward, -1)));
    }

    /// Packed angles unpack to themselves, for the widths of 90°…1° grids and
    /// 1…8 links (every angle value, the largest included).
    #[test]
    fn packed_angles_unpack_to_themselves() {
        let c = cell();
        let mut rng = crate::rng::Rng::new(3);
        for g in [90u16, 45, 10, 1] {
            let k = 360 / g;
            for n in 1..=8 {
                let o = ObjectModel {
                    name: "t".into(),
                    lengths: vec![0.1; n],
                    thickness: 0.02,
                };
                let p = Problem::from_degrees(g, &vec![0; n], &vec![None; n]).unwrap();
                let space = GeoSpace::new(&p, Mode::Both, &o, &c);
                for case in 0..50 {
                    let a: Vec<u16> = (0..n)
                        .map(|_| {
                            if case == 0 {
                                k - 1
                            } else {
                                rng.below(usize::from(k)) as u16
                            }
                        })
                        .collect();
                    let Some(key) = space.angles_key(&a) else {
                        panic!("{n} links at {g}° do not pack");
                    };
                    assert_eq!(space.unpack(key)[..], a[..], "{n} links at {g}°");
                }
            }
        }
    }
}
