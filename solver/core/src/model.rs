//! The planning model: configurations, manipulation modes and moves.
//!
//! A configuration is the tuple of *absolute* link angles (paper eq. (1)),
//! stored in granularity steps: link `i` (1-based) is `cfg[i-1]`, a value in
//! `0..K` with `K = 360 / granularity`.
//!
//! Moves (paper §4.3 and §6), each turning by exactly one step, with wrap-around
//! (paper rules r8/r9):
//! - **forward** move of link `J`: hold link `J-1` (link 1 is held by the fixed
//!   reference, joint 0), turn links `J..=n`;
//! - **backward** move of link `J` (`J < n`): hold link `J+1`, turn links `1..=J`.
//!
//! This module is pure data and arithmetic: no search, no I/O.

use std::fmt;

use serde::{Deserialize, Serialize};

use crate::consistency::{self, Report};
use crate::kb::{KnowledgeBase, TimeBound, TimeRange};

/// Absolute link angles in granularity steps; link `i` at index `i - 1`.
pub type Config = Vec<u16>;

pub use crate::angle::Deg;

/// Which arm does what in one action.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ArmSide {
    Left,
    Right,
}

/// Which moves a plan may use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// The paper's base encoding (Figure 5): turn link J holding J-1.
    Forward,
    /// Turn link J holding J+1 (paper §6).
    Backward,
    /// The union of both.
    Both,
}

impl Mode {
    pub const ALL: [Mode; 3] = [Mode::Forward, Mode::Backward, Mode::Both];

    pub fn name(self) -> &'static str {
        match self {
            Mode::Forward => "forward",
            Mode::Backward => "backward",
            Mode::Both => "both",
        }
    }

    pub fn parse_name(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|m| m.name() == s)
    }

    pub fn allows(self, side: Side) -> bool {
        matches!(
            (self, side),
            (Mode::Both, _) | (Mode::Forward, Side::Forward) | (Mode::Backward, Side::Backward)
        )
    }
}

impl fmt::Display for Mode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Which part of the object a move turns.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Side {
    /// Links `J..=n` turn about joint `J-1 / J`; link `J-1` is held.
    Forward,
    /// Links `1..=J` turn about joint `J / J+1`; link `J+1` is held.
    Backward,
}

/// One action: turn `link` by one granularity step (`delta` is +1 or -1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Move {
    pub link: u16,
    pub side: Side,
    pub delta: i8,
}

impl Move {
    pub fn new(link: u16, side: Side, delta: i8) -> Self {
        debug_assert!(delta == 1 || delta == -1);
        Self { link, side, delta }
    }

    /// The held link: `link - 1` forward (0 is the fixed reference), `link + 1` backward.
    pub fn hold(self) -> u16 {
        match self.side {
            Side::Forward => self.link - 1,
            Side::Backward => self.link + 1,
        }
    }

    /// The joint this move turns — joint 0 is link 1 against the table, joint j
    /// lies between links j and j+1 at joint point p(j), which is the pivot:
    /// `link − 1` forward, `link` backward.
    pub fn joint(self) -> usize {
        match self.side {
            Side::Forward => usize::from(self.link) - 1,
            Side::Backward => usize::from(self.link),
        }
    }

    /// How the turned joint's relative angle changes, in steps: a forward move
    /// opens it by `delta`, a backward move (links 1..J turning) closes it.
    pub fn joint_change(self) -> i32 {
        match self.side {
            Side::Forward => i32::from(self.delta),
            Side::Backward => -i32::from(self.delta),
        }
    }

    /// The joints at the ends of the held and the turned link — those the
    /// grippers hold still or turn (forward: link−2..=link, backward: link−1..=link+1).
    pub fn near_joints(self) -> std::ops::RangeInclusive<usize> {
        let l = usize::from(self.link);
        match self.side {
            Side::Forward => l.saturating_sub(2)..=l,
            Side::Backward => l - 1..=l + 1,
        }
    }

    /// The 0-based index range of the links this move turns, for an `n`-link object.
    pub fn turned(self, n: usize) -> std::ops::Range<usize> {
        let j = self.link as usize;
        match self.side {
            Side::Forward => j - 1..n,
            Side::Backward => 0..j,
        }
    }

    /// Does this move exist for an `n`-link object?
    pub fn exists(self, n: usize) -> bool {
        let j = self.link as usize;
        match self.side {
            Side::Forward => (1..=n).contains(&j),
            Side::Backward => j >= 1 && j < n,
        }
    }

    /// Applies the move to `cfg` (angles in steps modulo `k`).
    pub fn apply(self, cfg: &mut [u16], k: u16) {
        let step = if self.delta > 0 { 1 } else { k - 1 };
        let range = self.turned(cfg.len());
        for a in &mut cfg[range] {
            let b = *a + step;
            *a = if b >= k { b - k } else { b };
        }
    }

    /// Every move of `mode` for an `n`-link object, in a fixed order.
    pub fn all(mode: Mode, n: usize) -> Vec<Move> {
        let mut out = Vec::new();
        for side in [Side::Forward, Side::Backward] {
            if !mode.allows(side) {
                continue;
            }
            for j in 1..=n as u16 {
                for delta in [1, -1] {
                    let m = Move::new(j, side, delta);
                    if m.exists(n) {
                        out.push(m);
                    }
                }
            }
        }
        out
    }
}

/// A validated planning problem: what a consistent KB says.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Problem {
    /// Degrees per step; divides 360.
    pub granularity: u16,
    /// The initial configuration (steps).
    pub initial: Config,
    /// Goal angle (steps) per link, `None` where the KB sets no goal.
    pub goals: Vec<Option<u16>>,
    /// An off-grid start ([`crate::offgrid`]): every link's absolute angle,
    /// exactly. `initial` then holds them rounded to the nearest grid angle, for
    /// display only: planners read the start through [`crate::offgrid::start_of`]
    /// (or refuse it, naming the planner that can), never `initial` alone.
    pub off_grid: Option<Vec<Deg>>,
}

/// A problem given directly (not through a KB) that does not make sense.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum ModelError {
    #[error("granularity {0} does not divide 360 into whole steps")]
    Granularity(u16),
    #[error("the object has no links")]
    NoLinks,
    #[error("{what} has {got} entries but the object has {n} links")]
    Length { what: &'static str, got: usize, n: usize },
    #[error("{what} of link {link} is {angle}°, not a multiple of {granularity}° in 0..359")]
    Angle {
        what: &'static str,
        link: usize,
        angle: u16,
        granularity: u16,
    },
}

impl Problem {
    /// Steps per full turn, `K = 360 / granularity`.
    pub fn steps(&self) -> u16 {
        360 / self.granularity
    }

    pub fn links(&self) -> usize {
        self.initial.len()
    }

    /// Builds a problem from angles in degrees.
    pub fn from_degrees(granularity: u16, initial: &[u16], goals: &[Option<u16>]) -> Result<Self, ModelError> {
        if granularity == 0 || !360u16.is_multiple_of(granularity) {
            return Err(ModelError::Granularity(granularity));
        }
        if initial.is_empty() {
            return Err(ModelError::NoLinks);
        }
        if goals.len() != initial.len() {
            return Err(ModelError::Length {
                what: "goals",
                got: goals.len(),
                n: initial.len(),
            });
        }
        let to_steps = |what, link, a: u16| {
            if a >= 360 || !a.is_multiple_of(granularity) {
                Err(ModelError::Angle {
                    what,
                    link,
                    angle: a,
                    granularity,
                })
            } else {
                Ok(a / granularity)
            }
        };
        let initial = initial
            .iter()
            .enumerate()
            .map(|(i, &a)| to_steps("initial angle", i + 1, a))
            .collect::<Result<_, _>>()?;
        let goals = goals
            .iter()
            .enumerate()
            .map(|(i, g)| g.map(|a| to_steps("goal", i + 1, a)).transpose())
            .collect::<Result<_, _>>()?;
        Ok(Self {
            granularity,
            initial,
            goals,
            off_grid: None,
        })
    }

    /// The problem with the start `deg` (absolute angles, any millidegree): a
    /// grid start when every angle lies on the grid, else an off-grid one.
    pub fn with_start(mut self, deg: &[Deg]) -> Result<Self, ModelError> {
        if deg.len() != self.links() {
            return Err(ModelError::Length {
                what: "the start",
                got: deg.len(),
                n: self.links(),
            });
        }
        let gm = crate::angle::grid_milli(self.granularity);
        let nearest = |d: &Deg| ((d.milli() + gm / 2) / gm % u32::from(self.steps())) as u16;
        self.initial = deg.iter().map(nearest).collect();
        self.off_grid = deg.iter().any(|d| d.milli() % gm != 0).then(|| deg.to_vec());
        Ok(self)
    }

    /// The start's absolute angles (exact, off the grid or not).
    pub fn start_deg(&self) -> Vec<Deg> {
        match &self.off_grid {
            Some(deg) => deg.clone(),
            None => self.initial.iter().map(|&s| Deg::whole(s * self.granularity)).collect(),
        }
    }

    /// Checks the KB (paper §4.2) and, when consistent, reads the problem from it.
    pub fn from_kb(kb: &KnowledgeBase) -> Result<Self, Report> {
        let report = consistency::check(kb);
        if !report.consistent {
            return Err(report);
        }
        // A consistent KB has joints 1..n, one start angle each, at most one goal each,
        // and angles that are multiples of a granularity dividing 360 (rules c8, c6, k1, k4, k5).
        let g = kb.granularity.expect("k4 guarantees a granularity") as u16;
        let n = kb.joints.len();
        let mut initial = vec![0u16; n];
        for &(j, a, t) in &kb.has_angle {
            if t == 0 {
                initial[(j - 1) as usize] = (a as u16) / g;
            }
        }
        let mut goals = vec![None; n];
        for &(j, a) in &kb.goals {
            goals[(j - 1) as usize] = Some((a as u16) / g);
        }
        let grid = Self {
            granularity: g,
            initial,
            goals,
            off_grid: None,
        };
        if kb.off_grid.is_empty() {
            return Ok(grid);
        }
        // c8: every link has exactly one start angle, written on the grid or not.
        let mut start = grid.start_deg();
        for &(j, a) in &kb.off_grid {
            start[(j - 1) as usize] = a;
        }
        Ok(grid.with_start(&start).expect("one start angle per link"))
    }

    /// The KB of this problem in the paper's form (with `time(0..timemax)`).
    pub fn to_kb(&self) -> KnowledgeBase {
        let g = i64::from(self.granularity);
        let n = self.links() as i64;
        KnowledgeBase {
            granularity: Some(g),
            timemax: None,
            joints: (1..=n).collect(),
            angles: (0..i64::from(self.steps())).map(|s| s * g).collect(),
            links: (1..n).map(|j| (j, j + 1)).collect(),
            times: [TimeRange {
                from: 0,
                to: TimeBound::Timemax,
            }]
            .into_iter()
            .collect(),
            has_angle: self
                .start_deg()
                .iter()
                .enumerate()
                .filter_map(|(i, a)| {
                    a.as_whole()
                        .filter(|a| i64::from(*a) % g == 0)
                        .map(|a| (i as i64 + 1, i64::from(a), 0))
                })
                .collect(),
            off_grid: self
                .start_deg()
                .into_iter()
                .enumerate()
                .filter(|(_, a)| a.as_whole().is_none_or(|a| i64::from(a) % g != 0))
                .map(|(i, a)| (i as i64 + 1, a))
                .collect(),
            goals: self
                .goals
                .iter()
                .enumerate()
                .filter_map(|(i, a)| a.map(|a| (i as i64 + 1, i64::from(a) * g)))
                .collect(),
        }
    }

    /// Degrees of a configuration given in steps.
    pub fn degrees(&self, cfg: &[u16]) -> Vec<u16> {
        cfg.iter().map(|&a| a * self.granularity).collect()
    }

    /// The goal per link in degrees (`None` where the KB sets no goal).
    pub fn goal_degrees(&self) -> Vec<Option<u16>> {
        self.goals.iter().map(|o| o.map(|s| s * self.granularity)).collect()
    }
}

/// How the ASP backend (`asp`, feature `clingo`) searches for a plan
/// (docs/encodings.md). Here, not there, so that builds without clingo can
/// name it (plan requests carry it).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Strategy {
    Incremental,
    Restart,
    Optsat,
    Choice,
}

impl Strategy {
    pub const ALL: [Strategy; 4] = [
        Strategy::Incremental,
        Strategy::Restart,
        Strategy::Optsat,
        Strategy::Choice,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Strategy::Incremental => "incremental",
            Strategy::Restart => "restart",
            Strategy::Optsat => "optsat",
            Strategy::Choice => "choice",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moves_turn_the_documented_links() {
        let mut c = vec![0, 0, 0, 0];
        Move::new(2, Side::Forward, 1).apply(&mut c, 4);
        assert_eq!(c, [0, 1, 1, 1]);
        Move::new(3, Side::Backward, -1).apply(&mut c, 4);
        assert_eq!(c, [3, 0, 0, 1]);
        assert_eq!(Move::new(1, Side::Forward, 1).hold(), 0);
        assert_eq!(Move::new(3, Side::Backward, 1).hold(), 4);
        assert!(!Move::new(4, Side::Backward, 1).exists(4));
        assert_eq!(Move::all(Mode::Forward, 4).len(), 8);
        assert_eq!(Move::all(Mode::Backward, 4).len(), 6);
        assert_eq!(Move::all(Mode::Both, 4).len(), 14);
    }

    #[test]
    fn from_degrees_rejects_nonsense() {
        assert_eq!(Problem::from_degrees(7, &[0], &[None]), Err(ModelError::Granularity(7)));
        assert_eq!(Problem::from_degrees(90, &[], &[]), Err(ModelError::NoLinks));
        assert!(matches!(
            Problem::from_degrees(90, &[45], &[None]),
            Err(ModelError::Angle { .. })
        ));
        assert!(matches!(
            Problem::from_degrees(90, &[0], &[]),
            Err(ModelError::Length { .. })
        ));
        let p = Problem::from_degrees(90, &[0, 270], &[None, Some(90)]).unwrap();
        assert_eq!(p.initial, [0, 3]);
        assert_eq!(Problem::from_kb(&p.to_kb()).unwrap(), p);
    }
}
