//! Off-grid starts: the action model for an object a person (or a stopped
//! arm) left anywhere, not only on the grid (docs/geometry.md, "Off-grid starts").
//!
//! Angles are exact, in millidegrees ([`Deg`]). A *joint* is on the grid when
//! its relative angle is a multiple of the granularity g — joint 0 is link 1
//! against the table (link 1's absolute angle), joint j lies between links j
//! and j+1. A person turning link k about its joint puts joint k−1 off the
//! grid (links k..n all get off-grid absolute angles); a turn stopped halfway
//! does the same to the turned joint.
//!
//! The model (the planners and the validator's replay follow it):
//! 1. **About a joint off the grid, a partial move.** A move whose joint is off
//!    the grid turns it to the adjacent grid angle in the move's direction —
//!    less than one step, one arm motion. Forward and backward moves turn the
//!    same links as on the grid (J..n, or 1..J about p(J)); a backward partial
//!    move therefore turns link 1, and can put joint 0 off the grid, which a
//!    partial move of link 1 (forward) may mend.
//! 2. **About a joint on the grid, the paper's step** (±g), whatever the other
//!    joints are. So partial and full moves interleave: a plan may first move
//!    a link away from the table's edge or out of the arms' way and only then
//!    bring a joint onto the grid.
//!
//! Full steps never change an offset (they turn by multiples of g), so the
//! partial moves of a plan, in their order, have the same amounts wherever
//! the full steps fall between them. A start on the grid has no partial move:
//! the model is the paper's exactly, and the closed form of [`crate::exact`]
//! still plans it.
//!
//! The heuristic of a state off the grid is [`bound`]: the fewest moves over
//! every sequence of partial moves made first, then the relaxed grid distance
//! with the joints still off the grid frozen — admissible and consistent
//! because any plan can be reordered, in the angle model, into its partial
//! moves followed by its full steps (see [`bound`]).
//!
//! This module is pure arithmetic on integers (no rounding anywhere): a
//! partial move lands exactly on the grid.

use std::collections::{HashSet, VecDeque};

use smallvec::SmallVec;

pub use crate::angle::grid_milli;
use crate::model::{Deg, Mode, Move, Problem};
use crate::search::{SearchError, SearchLimits, SearchSpace};

/// The configuration of the off-grid model: each link's absolute angle as grid
/// steps (`steps`, rounded down) plus an offset below one step (`off`,
/// millidegrees).
///
/// Canonical: a configuration on the grid has an empty `off`, so grid states
/// compare and hash as the paper's configurations.
#[derive(Debug, PartialEq, Eq, Hash)]
pub struct Angles {
    /// Link i's absolute angle rounded down to the grid, in steps (link i at index i − 1).
    pub steps: SmallVec<[u16; 8]>,
    /// Link i's offset above `steps`, millidegrees in `0..g`; empty when every offset is 0.
    pub off: SmallVec<[u32; 8]>,
}

/// By copies of the slices (the derived clone goes element by element: a
/// tenth of the geometric search's time).
impl Clone for Angles {
    fn clone(&self) -> Self {
        Self {
            steps: copied(&self.steps),
            off: match self.off.is_empty() {
                true => SmallVec::new(),
                false => SmallVec::from_slice(&self.off),
            },
        }
    }
}

/// A copy of `s`: up to 8 steps by a copy of known length (a call of
/// `memcpy` per clone was a twentieth of the geometric search's time).
#[inline]
pub(crate) fn copied(s: &[u16]) -> SmallVec<[u16; 8]> {
    fn first<const N: usize>(s: &[u16]) -> SmallVec<[u16; 8]> {
        let mut buf = [0u16; 8];
        buf[..N].copy_from_slice(&s[..N]);
        SmallVec::from_buf_and_len(buf, N)
    }
    match s.len() {
        1 => first::<1>(s),
        2 => first::<2>(s),
        3 => first::<3>(s),
        4 => first::<4>(s),
        5 => first::<5>(s),
        6 => first::<6>(s),
        7 => first::<7>(s),
        8 => first::<8>(s),
        _ => SmallVec::from_slice(s),
    }
}

impl Angles {
    /// A configuration on the grid (steps).
    pub fn grid(steps: &[u16]) -> Self {
        Self {
            steps: steps.into(),
            off: SmallVec::new(),
        }
    }

    /// The configuration of absolute angles `deg` at granularity `g`, as a start.
    pub fn start(deg: &[Deg], g: u16) -> Self {
        Self::from_milli(deg.iter().map(|d| d.milli()), g)
    }

    fn from_milli(milli: impl Iterator<Item = u32>, g: u16) -> Self {
        let gm = grid_milli(g);
        let mut steps = SmallVec::new();
        let mut off: SmallVec<[u32; 8]> = SmallVec::new();
        for m in milli {
            steps.push((m / gm) as u16);
            off.push(m % gm);
        }
        if off.iter().all(|&o| o == 0) {
            off.clear();
        }
        Self { steps, off }
    }

    pub fn links(&self) -> usize {
        self.steps.len()
    }

    /// Is every joint on the grid?
    pub fn on_grid(&self) -> bool {
        self.off.is_empty()
    }

    /// Link `i`'s (0-based) offset above the grid, millidegrees.
    pub fn offset(&self, i: usize) -> u32 {
        self.off.get(i).copied().unwrap_or(0)
    }

    /// Link `i`'s (0-based) absolute angle, millidegrees.
    pub fn milli(&self, i: usize, g: u16) -> u32 {
        u32::from(self.steps[i]) * grid_milli(g) + self.offset(i)
    }

    /// Link `i`'s (0-based) absolute angle.
    pub fn deg(&self, i: usize, g: u16) -> Deg {
        Deg::from_milli(i64::from(self.milli(i, g)))
    }

    /// Every link's absolute angle.
    pub fn degrees(&self, g: u16) -> Vec<Deg> {
        (0..self.links()).map(|i| self.deg(i, g)).collect()
    }

    /// How far joint `j` is above the grid, millidegrees in `0..g` (0: on the grid).
    pub fn joint_offset(&self, j: usize, g: u16) -> u32 {
        let gm = grid_milli(g);
        match j {
            0 => self.offset(0),
            _ => (self.offset(j) + gm - self.offset(j - 1)) % gm,
        }
    }

    /// The joints off the grid.
    pub fn off_grid_joints(&self, g: u16) -> Vec<usize> {
        (0..self.links()).filter(|&j| self.joint_offset(j, g) != 0).collect()
    }

    /// The move `mv` under the model: how far the turned links rotate
    /// (millidegrees, signed as `mv.delta`) and the configuration after it;
    /// about a joint on the grid one step, about one off it the partial move
    /// onto the grid in the move's direction (so every move is allowed; the
    /// `Option` is kept for the search's successor function).
    pub fn turn(&self, mv: Move, g: u16) -> Option<(i32, Angles)> {
        let gm = grid_milli(g) as i32;
        let rho = self.joint_offset(mv.joint(), g) as i32;
        let amount = if rho == 0 {
            i32::from(mv.delta) * gm
        } else {
            // The joint changes by amount (forward) or −amount (backward): to
            // the grid angle above when that change is positive, else below.
            let sign = mv.joint_change() * i32::from(mv.delta);
            let change = if mv.joint_change() > 0 { gm - rho } else { -rho };
            change * sign
        };
        let n = self.links();
        let turned = mv.turned(n);
        let turn = i64::from(Deg::TURN);
        let milli = (0..n).map(|i| {
            let a = i64::from(self.milli(i, g));
            let a = if turned.contains(&i) { a + i64::from(amount) } else { a };
            a.rem_euclid(turn) as u32
        });
        Some((amount, Self::from_milli(milli, g)))
    }

    /// Is `mv` a partial move here (its joint off the grid)?
    pub fn is_partial(&self, mv: Move, g: u16) -> bool {
        self.joint_offset(mv.joint(), g) != 0
    }

    /// Do the goals (steps) hold? A goal link must lie exactly on its grid angle.
    pub fn meets(&self, goals: &[Option<u16>]) -> bool {
        goals
            .iter()
            .enumerate()
            .all(|(i, goal)| goal.is_none_or(|goal| self.offset(i) == 0 && self.steps[i] == goal))
    }

    /// Is every goal link's angle on the grid? Without partial moves offsets
    /// never change, so otherwise full steps alone never meet the goals.
    pub fn goal_links_on_grid(&self, goals: &[Option<u16>]) -> bool {
        goals
            .iter()
            .enumerate()
            .all(|(i, goal)| goal.is_none() || self.offset(i) == 0)
    }
}

/// The heuristic of the off-grid model at `s`: the least, over every sequence
/// of partial moves made from `s` (the moves `moves`, each about a joint off
/// the grid, the empty sequence included), of its length plus `frozen` of the
/// state it ends in — where `frozen(t)` is a lower bound on the full steps from
/// `t` that is an exact distance of a graph in which the joints off the grid
/// at `t` never turn and every other joint (joint 0 always) turns by steps
/// ([`crate::exact`]'s relaxations are), or `None` when it proves no plan.
///
/// **Admissible.** In the angle model a full step changes no offset, so a
/// plan's partial moves, taken in their order, have the same amounts wherever
/// its full steps fall; moving them all to the front gives a sequence of
/// partial moves π, then the full steps, which turn only joints on the grid
/// after π (a joint j ≥ 1 on the grid stays there: only its own partial move
/// changes its offset) or joint 0 (free in `frozen`'s graph). So the plan is at
/// least |π| + `frozen`(π(s)). Geometry only removes moves.
///
/// **Consistent.** For a full step s → s′ every sequence π′ from s′ applies
/// from s with the same amounts, and π′(s) and π′(s′) differ by that step, an
/// edge of `frozen`'s graph: h(s) ≤ 1 + h(s′). For a partial move p, p·π′ is a
/// sequence from s: h(s) ≤ 1 + h(s′).
///
/// Finite: a partial move puts its joint on the grid; only joint 0 leaves it
/// (by a backward partial move), so a sequence has at most 2n moves.
pub fn bound(s: &Angles, moves: &[Move], g: u16, mut frozen: impl FnMut(&Angles) -> Option<u32>) -> Option<u32> {
    let mut best: Option<u32> = None;
    let mut seen: HashSet<Angles> = HashSet::from([s.clone()]);
    let mut queue: VecDeque<(Angles, u32)> = VecDeque::from([(s.clone(), 0)]);
    while let Some((t, d)) = queue.pop_front() {
        if best.is_some_and(|b| d >= b) {
            // Breadth first: every later state is at least d moves away.
            break;
        }
        if let Some(f) = frozen(&t) {
            best = Some(best.map_or(d + f, |b| b.min(d + f)));
        }
        for &mv in moves {
            if t.is_partial(mv, g) {
                if let Some((_, next)) = t.turn(mv, g) {
                    if seen.insert(next.clone()) {
                        queue.push_back((next, d + 1));
                    }
                }
            }
        }
    }
    best
}

/// The start of `problem` in the off-grid model: its off-grid angles, or its grid start.
pub fn start_of(problem: &Problem) -> Angles {
    match &problem.off_grid {
        Some(deg) => Angles::start(deg, problem.granularity),
        None => Angles::grid(&problem.initial),
    }
}

/// The angle-only model from an off-grid start, for A*.
///
/// Heuristic: on the grid the closed-form optimum; off it [`bound`] with, as
/// the frozen distance, "no plan" when a goal link is off the grid (its offset
/// never changes by full steps) and else the closed-form optimum of the grid
/// model on the steps — a relaxation (it may turn joints left off the grid,
/// and offsets of non-goal links do not matter to it) and an exact distance of
/// the grid model's graph.
pub struct AngleSpace<'a> {
    pub problem: &'a Problem,
    pub mode: Mode,
    moves: Vec<Move>,
}

impl<'a> AngleSpace<'a> {
    pub fn new(problem: &'a Problem, mode: Mode) -> Self {
        Self {
            problem,
            mode,
            moves: Move::all(mode, problem.links()),
        }
    }
}

impl SearchSpace for AngleSpace<'_> {
    type State = Angles;

    fn successors(&self, s: &Angles, out: &mut Vec<(Move, Angles)>) {
        for &mv in &self.moves {
            if let Some((_, next)) = s.turn(mv, self.problem.granularity) {
                out.push((mv, next));
            }
        }
    }

    fn heuristic(&self, s: &Angles) -> Option<u32> {
        let frozen = |t: &Angles| {
            if !t.goal_links_on_grid(&self.problem.goals) {
                return None;
            }
            crate::exact::distance(self.problem.steps(), &t.steps, &self.problem.goals, self.mode).ok()
        };
        if s.on_grid() {
            return frozen(s);
        }
        bound(s, &self.moves, self.problem.granularity, frozen)
    }

    fn is_goal(&self, s: &Angles) -> bool {
        s.meets(&self.problem.goals)
    }
}

/// A shortest plan (moves) of the angle-only model from the problem's
/// off-grid start, by A* over [`AngleSpace`].
pub fn plan(problem: &Problem, mode: Mode, limits: SearchLimits) -> Result<Vec<Move>, SearchError> {
    let space = AngleSpace::new(problem, mode);
    crate::search::astar(&space, start_of(problem), limits).map(|found| found.moves)
}

/// The configurations a plan passes through under the model, from `start`
/// (`None` at the first move the model does not allow).
pub fn replay(start: &Angles, moves: &[Move], g: u16) -> Option<Vec<(i32, Angles)>> {
    let mut s = start.clone();
    let mut out = Vec::with_capacity(moves.len());
    for &mv in moves {
        let (amount, next) = s.turn(mv, g)?;
        out.push((amount, next.clone()));
        s = next;
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Side;

    fn deg(a: &[f64]) -> Vec<Deg> {
        a.iter().map(|&d| Deg::nearest(d)).collect()
    }

    #[test]
    fn a_person_turning_link_2_puts_only_joint_1_off_the_grid() {
        // 90° grid, link 2 turned from 0 to 37.5 about joint 1: links 2 and 3 move.
        let s = Angles::start(&deg(&[0.0, 37.5, 37.5]), 90);
        assert_eq!(s.off_grid_joints(90), [1]);
        // One partial move back (link 2 forward, −1) brings links 2 and 3 back.
        let (amount, back) = s.turn(Move::new(2, Side::Forward, -1), 90).unwrap();
        assert_eq!(amount, -37_500);
        assert_eq!(back, Angles::grid(&[0, 0, 0]));
        // Or on to the next grid angle (+52.5°).
        let (amount, on) = s.turn(Move::new(2, Side::Forward, 1), 90).unwrap();
        assert_eq!(amount, 52_500);
        assert_eq!(on, Angles::grid(&[0, 1, 1]));
        // A full step about joint 2 (on the grid) keeps the offsets.
        let (amount, after) = s.turn(Move::new(3, Side::Forward, 1), 90).unwrap();
        assert_eq!(amount, 90_000);
        assert_eq!(after.degrees(90), deg(&[0.0, 37.5, 127.5]));
        // Joint 1 can still be brought onto the grid after it, by the same amount.
        let (amount, later) = after.turn(Move::new(2, Side::Forward, 1), 90).unwrap();
        assert_eq!(amount, 52_500);
        assert_eq!(later, Angles::grid(&[0, 1, 2]));
    }

    #[test]
    fn a_backward_partial_move_turns_link_1_and_a_forward_one_of_link_1_mends_it() {
        let s = Angles::start(&deg(&[0.0, 30.0, 30.0]), 90);
        // Hold link 2, turn link 1 (links 1..1 about p(1)) +30°: joint 1 closes to 0.
        let (amount, b) = s.turn(Move::new(1, Side::Backward, 1), 90).unwrap();
        assert_eq!(amount, 30_000);
        assert_eq!(b.degrees(90), deg(&[30.0, 30.0, 30.0]));
        assert_eq!(b.off_grid_joints(90), [0]);
        let (amount, f) = b.turn(Move::new(1, Side::Forward, -1), 90).unwrap();
        assert_eq!(amount, -30_000);
        assert_eq!(f, Angles::grid(&[0, 0, 0]));
        // Backward the other way: joint 1 opens to 90 (link 1 turns −60°).
        let (amount, o) = s.turn(Move::new(1, Side::Backward, -1), 90).unwrap();
        assert_eq!(amount, -60_000);
        assert_eq!(o.degrees(90), deg(&[300.0, 30.0, 30.0]));
    }

    #[test]
    fn goals_need_the_exact_grid_angle() {
        let s = Angles::start(&deg(&[0.0, 0.001]), 90);
        assert!(!s.meets(&[None, Some(0)]));
        assert!(s.meets(&[Some(0), None]));
        let (_, full) = s.turn(Move::new(1, Side::Forward, 1), 90).unwrap();
        assert!(!full.goal_links_on_grid(&[None, Some(1)]));
        assert!(full.goal_links_on_grid(&[Some(1), None]));
    }

    #[test]
    fn grid_starts_follow_the_papers_moves() {
        let mut cfg = vec![0u16, 3, 2, 1];
        let mut s = Angles::grid(&cfg);
        for mv in Move::all(Mode::Both, 4) {
            mv.apply(&mut cfg, 4);
            s = s.turn(mv, 90).unwrap().1;
            assert_eq!(s, Angles::grid(&cfg));
        }
    }
}
