//! The exact search planner: A* over configurations.
//!
//! [`astar`] works on any [`SearchSpace`]; [`AngleSpace`] is the paper's model
//! (angles only) with optional extra [`Constraints`] on states and moves — the
//! hook the geometry layer uses for collision and reach. Plans are shortest as
//! long as the heuristic is admissible and consistent; the heuristics offered
//! here are:
//! - [`Heuristic::Exact`]: the closed-form optimum of [`crate::exact`], i.e. the
//!   true distance when there are no extra constraints. Constraints only remove
//!   states and moves, so it stays a lower bound, and as an exact distance of the
//!   relaxed graph it satisfies `h(s) ≤ 1 + h(s')` (consistent).
//! - [`Heuristic::MaxLink`]: the largest circular distance of one goal link to
//!   its goal — one move changes each link angle by at most one step.
//! - [`Heuristic::Zero`]: plain uniform-cost search (breadth-first in effect).
//!
//! Pitfall: without constraints the exact heuristic makes A* walk straight down
//! an optimal path; with tight constraints the search may grow, so
//! [`SearchLimits::max_expansions`] bounds memory and time.

use std::collections::hash_map::Entry;
use std::collections::VecDeque;
use std::hash::Hash;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use rustc_hash::FxHashMap;

use crate::exact;
use crate::model::{Config, Mode, Move, Problem};

/// A state space for A*: successors with unit cost, a heuristic and a goal test.
pub trait SearchSpace {
    type State: Clone + Eq + Hash;
    /// Appends `(move, successor)` for every allowed move from `s`.
    fn successors(&self, s: &Self::State, out: &mut Vec<(Move, Self::State)>);
    /// A lower bound on the remaining moves; `None` when no plan exists from `s`.
    fn heuristic(&self, s: &Self::State) -> Option<u32>;
    fn is_goal(&self, s: &Self::State) -> bool;
}

/// A space searched lazily ([`astar_lazy`]): cheap candidate successors, each
/// edge checked by [`LazySpace::edge_ok`] only when the search is about to
/// expand its end state. Plans stay shortest: a rejected edge is just dropped,
/// and every other way into the same state stays in the queue. The search
/// stores only the move of a generated edge and recomputes its end state by
/// [`LazySpace::successor`] when the edge is popped.
pub trait LazySpace: SearchSpace {
    /// What the edge checks need of an expanded state (its placement, say),
    /// computed once by [`LazySpace::prepare`] when it is expanded and kept
    /// with it.
    type Prepared;
    /// What duplicate detection hashes: equal exactly when the states are equal
    /// (a compact form of the state, say).
    type Key: Eq + Hash;
    /// A candidate successor as the search first meets it: what its key and
    /// heuristic need (its state is made by [`LazySpace::successor`] only
    /// when its edge is popped).
    type Candidate;
    fn key(&self, s: &Self::State) -> Self::Key;
    fn prepare(&self, s: &Self::State) -> Self::Prepared;
    /// Appends `(move, candidate successor)` for every move the space may allow from `s`, unchecked.
    fn candidates(&self, s: &Self::State, prep: &Self::Prepared, out: &mut Vec<(Move, Self::Candidate)>);
    /// [`LazySpace::key`] of the candidate's state.
    fn candidate_key(&self, c: &Self::Candidate) -> Self::Key;
    /// [`SearchSpace::heuristic`] of the candidate's state.
    fn candidate_heuristic(&self, c: &Self::Candidate) -> Option<u32>;
    /// The candidate successor of `s` by `mv`.
    fn successor(&self, s: &Self::State, prep: &Self::Prepared, mv: Move) -> Self::State;
    /// May `mv` be made from `from`?
    fn edge_ok(&self, from: &Self::State, prep: &Self::Prepared, mv: Move) -> bool;
}

/// Extra restrictions on the angle-only model (geometry adds collision and reach).
pub trait Constraints {
    /// May the object be in this configuration?
    fn state_ok(&self, _cfg: &[u16]) -> bool {
        true
    }
    /// May this move be made (the whole motion from `from` to `to`)?
    fn move_ok(&self, _from: &[u16], _mv: Move, _to: &[u16]) -> bool {
        true
    }
}

/// No restriction: the paper's model.
pub struct Unconstrained;
impl Constraints for Unconstrained {}

/// Lower bounds offered for [`AngleSpace`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Heuristic {
    Exact,
    MaxLink,
    Zero,
}

/// The angle-only model of a [`Problem`] in a [`Mode`], with constraints.
pub struct AngleSpace<'a> {
    pub problem: &'a Problem,
    pub mode: Mode,
    pub heuristic: Heuristic,
    pub constraints: &'a dyn Constraints,
    moves: Vec<Move>,
}

impl<'a> AngleSpace<'a> {
    pub fn new(problem: &'a Problem, mode: Mode, heuristic: Heuristic, constraints: &'a dyn Constraints) -> Self {
        Self {
            problem,
            mode,
            heuristic,
            constraints,
            moves: Move::all(mode, problem.links()),
        }
    }
}

impl SearchSpace for AngleSpace<'_> {
    type State = Config;

    fn successors(&self, s: &Config, out: &mut Vec<(Move, Config)>) {
        let k = self.problem.steps();
        for &mv in &self.moves {
            let mut next = s.clone();
            mv.apply(&mut next, k);
            if self.constraints.state_ok(&next) && self.constraints.move_ok(s, mv, &next) {
                out.push((mv, next));
            }
        }
    }

    fn heuristic(&self, s: &Config) -> Option<u32> {
        lower_bound(self.problem, self.mode, self.heuristic, s)
    }

    fn is_goal(&self, s: &Config) -> bool {
        crate::goal::goals_met(&self.problem.goals, s)
    }
}

/// The lower bound `heuristic` on the moves left from the angles `s` (`None`: no plan at all).
pub fn lower_bound(problem: &Problem, mode: Mode, heuristic: Heuristic, s: &[u16]) -> Option<u32> {
    let k = problem.steps();
    match heuristic {
        Heuristic::Exact => exact::distance(k, s, &problem.goals, mode).ok(),
        Heuristic::MaxLink => Some(
            problem
                .goals
                .iter()
                .zip(s)
                .filter_map(|(g, &a)| g.map(|g| circular(k, a, g)))
                .max()
                .unwrap_or(0),
        ),
        Heuristic::Zero => Some(0),
    }
}

/// The shorter way round from `a` to `b` (steps modulo `k`).
pub(crate) fn circular(k: u16, a: u16, b: u16) -> u32 {
    let d = (i32::from(b) - i32::from(a)).rem_euclid(i32::from(k));
    d.min(i32::from(k) - d) as u32
}

/// Bounds on a search: time (through `cancel`) and memory (states and edges kept).
#[derive(Clone, Copy, Debug)]
pub struct SearchLimits {
    /// States expanded before giving up (each is kept: about 200 bytes with geometry).
    pub max_expansions: usize,
    /// Edges generated before giving up (lazy spaces keep 16 bytes per edge).
    pub max_generated: usize,
    /// Set by another thread to stop the search (checked at every expansion: one with
    /// geometry on a long object can take milliseconds), for
    /// callers with a deadline: the solver itself reads no clock.
    pub cancel: Option<&'static AtomicBool>,
    /// Where the search publishes how many states it has expanded (every 256),
    /// for a caller that reports progress.
    pub progress: Option<&'static AtomicUsize>,
}

impl SearchLimits {
    /// The default budget: at most 30 000 expanded states and 500 000
    /// generated edges. It trades proofs for time: a larger budget proves more
    /// of the hardest class (the 3 × 40 cm object at 10° in both mode) and
    /// raises its p99; this one keeps every preset class within the geometric
    /// targets (p99 < 100 ms, none over 1 s or 256 MiB) — the current figures
    /// and the command that measures them are in docs/benchmarks.md.
    pub const DEFAULT_EXPANSIONS: usize = 30_000;
    pub const DEFAULT_GENERATED: usize = 500_000;
}

impl Default for SearchLimits {
    fn default() -> Self {
        Self {
            max_expansions: Self::DEFAULT_EXPANSIONS,
            max_generated: Self::DEFAULT_GENERATED,
            cancel: None,
            progress: None,
        }
    }
}

/// A found plan with search statistics.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Found {
    pub moves: Vec<Move>,
    pub expanded: usize,
    pub generated: usize,
}

#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum SearchError {
    #[error("the initial configuration violates a constraint")]
    StartRejected,
    #[error("no plan exists: the search exhausted every reachable configuration ({expanded} expanded)")]
    Exhausted { expanded: usize },
    #[error(
        "search stopped after {expanded} expanded states and {generated} generated edges without a plan \
         (budget reached; a plan may still exist)"
    )]
    LimitReached { expanded: usize, generated: usize },
    #[error("search cancelled after {expanded} expansions (deadline)")]
    Cancelled { expanded: usize },
}

/// The open list: entries popped by lowest f, then lowest h (deepest), then
/// first pushed. A bucket queue, since f and h are small integers: O(1) per
/// push and (amortised, f never far below the lowest open f) per pop.
#[derive(Default)]
struct Open {
    /// `buckets[f][h]`: the entries with that f and h, oldest first.
    buckets: Vec<Vec<VecDeque<u32>>>,
    /// Per f: no entry has a lower h.
    lowest_h: Vec<usize>,
    /// No entry has a lower f.
    f: usize,
    len: usize,
}

impl Open {
    fn push(&mut self, f: u32, h: u32, id: u32) {
        let (f, h) = (f as usize, h as usize);
        if self.buckets.len() <= f {
            self.buckets.resize_with(f + 1, Vec::new);
            self.lowest_h.resize(f + 1, usize::MAX);
        }
        let row = &mut self.buckets[f];
        if row.len() <= h {
            row.resize_with(h + 1, VecDeque::new);
        }
        row[h].push_back(id);
        self.lowest_h[f] = self.lowest_h[f].min(h);
        self.f = self.f.min(f);
        self.len += 1;
    }

    fn pop(&mut self) -> Option<u32> {
        self.pop_with_f().map(|(_, id)| id)
    }

    /// The next entry and its f.
    fn pop_with_f(&mut self) -> Option<(u32, u32)> {
        if self.len == 0 {
            return None;
        }
        loop {
            let row = &mut self.buckets[self.f];
            let h = &mut self.lowest_h[self.f];
            while *h < row.len() {
                if let Some(id) = row[*h].pop_front() {
                    self.len -= 1;
                    return Some((self.f as u32, id));
                }
                *h += 1;
            }
            *h = usize::MAX;
            self.f += 1;
        }
    }
}

struct Node<S> {
    state: S,
    parent: u32,
    mv: Option<Move>,
    g: u32,
    closed: bool,
}

/// A* from `start`; returns a shortest plan when the heuristic is admissible and consistent.
pub fn astar<S: SearchSpace>(space: &S, start: S::State, limits: SearchLimits) -> Result<Found, SearchError> {
    let mut nodes: Vec<Node<S::State>> = Vec::new();
    let mut index: FxHashMap<S::State, u32> = FxHashMap::default();
    // Lowest f first, then lowest h (deepest), then first pushed.
    let mut open = Open::default();
    let Some(h0) = space.heuristic(&start) else {
        return Err(SearchError::Exhausted { expanded: 0 });
    };
    nodes.push(Node {
        state: start.clone(),
        parent: u32::MAX,
        mv: None,
        g: 0,
        closed: false,
    });
    index.insert(start, 0);
    open.push(h0, h0, 0);
    let mut expanded = 0usize;
    let mut generated = 1usize;
    let mut succ = Vec::new();
    while let Some(id) = open.pop() {
        let id = id as usize;
        if nodes[id].closed {
            continue;
        }
        if space.is_goal(&nodes[id].state) {
            let mut moves = Vec::new();
            let mut cur = id;
            while let Some(mv) = nodes[cur].mv {
                moves.push(mv);
                cur = nodes[cur].parent as usize;
            }
            moves.reverse();
            return Ok(Found {
                moves,
                expanded,
                generated,
            });
        }
        check_budget(&limits, expanded, generated)?;
        nodes[id].closed = true;
        expanded += 1;
        let g = nodes[id].g + 1;
        succ.clear();
        space.successors(&nodes[id].state, &mut succ);
        for (mv, next) in succ.drain(..) {
            let Some(h) = space.heuristic(&next) else { continue };
            let next_id = match index.entry(next) {
                Entry::Occupied(e) => {
                    let nid = *e.get() as usize;
                    if nodes[nid].closed || nodes[nid].g <= g {
                        continue;
                    }
                    nodes[nid].g = g;
                    nodes[nid].parent = id as u32;
                    nodes[nid].mv = Some(mv);
                    nid
                }
                Entry::Vacant(e) => {
                    let nid = nodes.len();
                    nodes.push(Node {
                        state: e.key().clone(),
                        parent: id as u32,
                        mv: Some(mv),
                        g,
                        closed: false,
                    });
                    e.insert(nid as u32);
                    generated += 1;
                    nid
                }
            };
            open.push(g + h, h, next_id as u32);
        }
    }
    Err(SearchError::Exhausted { expanded })
}

impl SearchLimits {
    /// Was the search cancelled (its deadline passed)? `Err` says after how many expansions.
    pub fn check_cancel(&self, expanded: usize) -> Result<(), SearchError> {
        match self.cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
            true => Err(SearchError::Cancelled { expanded }),
            false => Ok(()),
        }
    }
}

/// The budget and the cancel flag, checked before each expansion.
fn check_budget(limits: &SearchLimits, expanded: usize, generated: usize) -> Result<(), SearchError> {
    if expanded >= limits.max_expansions || generated >= limits.max_generated {
        return Err(SearchError::LimitReached { expanded, generated });
    }
    limits.check_cancel(expanded)?;
    if expanded.is_multiple_of(256) {
        if let Some(p) = limits.progress {
            p.store(expanded, Ordering::Relaxed);
        }
    }
    Ok(())
}

/// A generated edge of the lazy search: the expanded state it leaves, its move
/// and the path length at its end. Its end state is recomputed when it is popped.
struct Edge {
    from: u32,
    mv: Move,
    g: u32,
}

/// A* over a lazy space: edges are checked when their end state is about to be
/// expanded; only expanded states are stored (once in `closed` with what
/// [`LazySpace::prepare`] made of them, once as keys of `index`), generated
/// edges as 12 bytes each (and 4 in the open list). Open edges are not merged
/// per state: an edge into an expanded state is skipped when popped, and the
/// first edge into a state that passes [`LazySpace::edge_ok`] expands it —
/// with a consistent heuristic, at its shortest distance.
pub fn astar_lazy<S: LazySpace>(space: &S, start: S::State, limits: SearchLimits) -> Result<Found, SearchError> {
    astar_lazy_within(space, start, limits, u32::MAX).map_err(|s| s.error)
}

/// Why [`astar_lazy_within`] stopped without a plan.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Stopped {
    pub error: SearchError,
    /// The lowest f of an edge left out for exceeding `max_f`. `None`: none
    /// was, so `Exhausted` means that no plan exists at all; otherwise only
    /// that none has at most `max_f` moves.
    pub cut: Option<u32>,
    /// Every plan has at least this many moves: the f of the last edge popped
    /// (A* pops in increasing f, and a consistent heuristic's f never
    /// decreases along a path, so a shorter plan would have been found).
    pub layer: u32,
}

/// [`astar_lazy`] for plans of at most `max_f` moves: edges whose f (path
/// length + heuristic) exceeds it are not queued.
pub fn astar_lazy_within<S: LazySpace>(
    space: &S,
    start: S::State,
    limits: SearchLimits,
    max_f: u32,
) -> Result<Found, Stopped> {
    LazySearch::new(start, max_f).run(space, limits)
}

/// The state of an [`astar_lazy_within`] search, which [`LazySearch::run`]
/// takes up again where it stopped (with a larger budget, say).
pub struct LazySearch<S: LazySpace> {
    closed: Vec<Closed<S::State, S::Prepared>>,
    index: FxHashMap<S::Key, u32>,
    edges: Vec<Edge>,
    open: Open,
    /// The state to expand next, reached by edge `via` (u32::MAX: the start) at path length g.
    current: Option<(S::State, u32, u32)>,
    started: bool,
    max_f: u32,
    cut: Option<u32>,
    layer: u32,
}

struct Closed<S, P> {
    state: S,
    prep: P,
    /// The edge that reached it (u32::MAX for the start).
    via: u32,
}

impl<S: LazySpace> LazySearch<S> {
    pub fn new(start: S::State, max_f: u32) -> Self {
        Self {
            closed: Vec::new(),
            index: FxHashMap::default(),
            edges: Vec::new(),
            open: Open::default(),
            current: Some((start, u32::MAX, 0)),
            started: false,
            max_f,
            cut: None,
            layer: 0,
        }
    }

    /// Searches on until a plan is found, none is left (within `max_f`), or
    /// `limits` (counted over every run) stop it; after a stop by the budget,
    /// a later run goes on from there.
    pub fn run(&mut self, space: &S, limits: SearchLimits) -> Result<Found, Stopped> {
        self.search(space, limits).map_err(|error| Stopped {
            error,
            cut: self.cut,
            layer: self.layer,
        })
    }

    /// States expanded so far, over every run.
    pub fn expanded(&self) -> usize {
        self.closed.len()
    }

    /// Every plan has at least this many moves (see [`Stopped::layer`]).
    pub fn layer(&self) -> u32 {
        self.layer
    }

    fn path(&self, mut edge: u32) -> Vec<Move> {
        let mut moves = Vec::new();
        while edge != u32::MAX {
            let e = &self.edges[edge as usize];
            moves.push(e.mv);
            edge = self.closed[e.from as usize].via;
        }
        moves.reverse();
        moves
    }

    fn search(&mut self, space: &S, limits: SearchLimits) -> Result<Found, SearchError> {
        if !self.started {
            self.started = true;
            let start = &self.current.as_ref().expect("a new search has its start").0;
            match space.heuristic(start) {
                None => {
                    self.current = None;
                    return Err(SearchError::Exhausted { expanded: 0 });
                }
                Some(h) if h > self.max_f => {
                    self.cut = Some(h);
                    self.layer = h;
                    self.current = None;
                    return Err(SearchError::Exhausted { expanded: 0 });
                }
                Some(h) => self.layer = h,
            }
            if space.is_goal(start) {
                return Ok(Found {
                    moves: Vec::new(),
                    expanded: 0,
                    generated: 1,
                });
            }
        }
        let mut succ = Vec::new();
        loop {
            if self.current.is_some() {
                check_budget(&limits, self.closed.len(), self.edges.len())?;
                let (state, via, g) = self.current.take().expect("checked");
                let id = self.closed.len() as u32;
                self.index.insert(space.key(&state), id);
                let prep = space.prepare(&state);
                succ.clear();
                space.candidates(&state, &prep, &mut succ);
                self.closed.push(Closed { state, prep, via });
                for (mv, next) in succ.drain(..) {
                    if self.index.contains_key(&space.candidate_key(&next)) {
                        continue;
                    }
                    let Some(h) = space.candidate_heuristic(&next) else {
                        continue;
                    };
                    let f = (g + 1).saturating_add(h);
                    if f > self.max_f {
                        self.cut = Some(self.cut.map_or(f, |c| c.min(f)));
                        continue;
                    }
                    self.open.push(f, h, self.edges.len() as u32);
                    self.edges.push(Edge { from: id, mv, g: g + 1 });
                }
            }
            let Some((f, e)) = self.open.pop_with_f() else {
                return Err(SearchError::Exhausted {
                    expanded: self.closed.len(),
                });
            };
            self.layer = f;
            let edge = &self.edges[e as usize];
            let from = &self.closed[edge.from as usize];
            let next = space.successor(&from.state, &from.prep, edge.mv);
            if self.index.contains_key(&space.key(&next)) || !space.edge_ok(&from.state, &from.prep, edge.mv) {
                continue;
            }
            if space.is_goal(&next) {
                return Ok(Found {
                    moves: self.path(e),
                    expanded: self.closed.len(),
                    generated: self.edges.len() + 1,
                });
            }
            self.current = Some((next, e, edge.g));
        }
    }
}

/// A* on the angle model of `problem` from its initial configuration.
pub fn plan(
    problem: &Problem,
    mode: Mode,
    heuristic: Heuristic,
    constraints: &dyn Constraints,
    limits: SearchLimits,
) -> Result<Found, SearchError> {
    if !constraints.state_ok(&problem.initial) {
        return Err(SearchError::StartRejected);
    }
    let space = AngleSpace::new(problem, mode, heuristic, constraints);
    astar(&space, problem.initial.clone(), limits)
}

#[cfg(test)]
mod tests {
    use super::*;

    struct NoLink1Moves;
    impl Constraints for NoLink1Moves {
        fn move_ok(&self, _from: &[u16], mv: Move, _to: &[u16]) -> bool {
            mv.link != 1
        }
    }

    #[test]
    fn figure4_by_search() {
        let p = Problem::from_degrees(90, &[90, 180, 180, 270, 270], &[270, 270, 180, 270, 270].map(Some)).unwrap();
        for h in [Heuristic::Exact, Heuristic::MaxLink, Heuristic::Zero] {
            assert_eq!(
                plan(&p, Mode::Forward, h, &Unconstrained, SearchLimits::default())
                    .unwrap()
                    .moves
                    .len(),
                4
            );
            assert_eq!(
                plan(&p, Mode::Both, h, &Unconstrained, SearchLimits::default())
                    .unwrap()
                    .moves
                    .len(),
                2
            );
        }
    }

    #[test]
    fn constraints_lengthen_or_forbid_plans() {
        // Forward without moving link 1, link 1 can never change: no plan.
        let p = Problem::from_degrees(90, &[0, 0], &[Some(90), None]).unwrap();
        let r = plan(
            &p,
            Mode::Forward,
            Heuristic::Exact,
            &NoLink1Moves,
            SearchLimits::default(),
        );
        assert!(matches!(r, Err(SearchError::Exhausted { .. })), "{r:?}");
        // Both mode forbids backward link 1 too, and with 2 links nothing else turns link 1.
        let found = plan(&p, Mode::Both, Heuristic::Exact, &NoLink1Moves, SearchLimits::default());
        assert!(matches!(found, Err(SearchError::Exhausted { .. })), "{found:?}");
        let p = Problem::from_degrees(90, &[0, 0, 0], &[Some(90), Some(0), None]).unwrap();
        assert_eq!(
            plan(&p, Mode::Both, Heuristic::Zero, &Unconstrained, SearchLimits::default())
                .unwrap()
                .moves
                .len(),
            1
        );
        struct NoBackward1;
        impl Constraints for NoBackward1 {
            fn move_ok(&self, _f: &[u16], mv: Move, _t: &[u16]) -> bool {
                !(mv.link == 1 && mv.side == crate::model::Side::Backward)
            }
        }
        // Without backward link 1: forward link 1 then forward link 2 back: 2 moves.
        assert_eq!(
            plan(&p, Mode::Both, Heuristic::Exact, &NoBackward1, SearchLimits::default())
                .unwrap()
                .moves
                .len(),
            2
        );
    }

    /// The same constraint checked lazily (on expansion) gives plans of the same length.
    #[test]
    fn lazy_edge_checks_keep_plans_shortest() {
        struct Forbid;
        impl Constraints for Forbid {
            fn move_ok(&self, from: &[u16], mv: Move, _to: &[u16]) -> bool {
                // An arbitrary, state-dependent restriction.
                !((mv.link == 2 && from[0].is_multiple_of(2)) || (mv.link == 1 && mv.delta < 0))
            }
        }
        struct Lazy<'a>(AngleSpace<'a>);
        impl SearchSpace for Lazy<'_> {
            type State = Config;
            fn successors(&self, s: &Config, out: &mut Vec<(Move, Config)>) {
                self.0.successors(s, out);
                out.retain(|(mv, next)| Forbid.move_ok(s, *mv, next));
            }
            fn heuristic(&self, s: &Config) -> Option<u32> {
                self.0.heuristic(s)
            }
            fn is_goal(&self, s: &Config) -> bool {
                self.0.is_goal(s)
            }
        }
        impl LazySpace for Lazy<'_> {
            type Prepared = ();
            type Key = Config;
            type Candidate = Config;
            fn key(&self, s: &Config) -> Config {
                s.clone()
            }
            fn prepare(&self, _: &Config) {}
            fn candidates(&self, s: &Config, _: &(), out: &mut Vec<(Move, Config)>) {
                self.0.successors(s, out);
            }
            fn candidate_key(&self, c: &Config) -> Config {
                c.clone()
            }
            fn candidate_heuristic(&self, c: &Config) -> Option<u32> {
                self.0.heuristic(c)
            }
            fn successor(&self, s: &Config, _: &(), mv: Move) -> Config {
                let mut next = s.clone();
                mv.apply(&mut next, self.0.problem.steps());
                next
            }
            fn edge_ok(&self, from: &Config, _: &(), mv: Move) -> bool {
                let to = self.successor(from, &(), mv);
                Forbid.move_ok(from, mv, &to)
            }
        }
        for (init, goal) in [([0, 0, 0], [3, 1, 2]), ([1, 2, 3], [0, 0, 0]), ([2, 0, 1], [2, 3, 3])] {
            let p = Problem::from_degrees(90, &init.map(|a| a * 90), &goal.map(|a| Some(a * 90))).unwrap();
            for mode in Mode::ALL {
                let eager = plan(&p, mode, Heuristic::Exact, &Forbid, SearchLimits::default()).map(|f| f.moves.len());
                let lazy = astar_lazy(
                    &Lazy(AngleSpace::new(&p, mode, Heuristic::Exact, &Unconstrained)),
                    p.initial.clone(),
                    SearchLimits::default(),
                )
                .map(|f| f.moves.len());
                let bfs = plan(&p, mode, Heuristic::Zero, &Forbid, SearchLimits::default()).map(|f| f.moves.len());
                assert_eq!(eager.clone().ok(), bfs.clone().ok(), "{mode} {init:?}");
                assert_eq!(lazy.ok(), bfs.ok(), "{mode} {init:?}");
            }
        }
    }

    #[test]
    fn limit_is_reported() {
        let p = Problem::from_degrees(10, &[0; 6], &[Some(180); 6]).unwrap();
        let bfs = |limits| plan(&p, Mode::Forward, Heuristic::Zero, &Unconstrained, limits);
        let r = bfs(SearchLimits {
            max_expansions: 10,
            ..SearchLimits::default()
        });
        assert!(
            matches!(r, Err(SearchError::LimitReached { expanded: 10, generated }) if generated > 10),
            "{r:?}"
        );
        // The edge budget binds too (memory), before the state budget.
        let r = bfs(SearchLimits {
            max_generated: 30,
            ..SearchLimits::default()
        });
        assert!(
            matches!(r, Err(SearchError::LimitReached { expanded, generated }) if generated >= 30 && expanded < 10),
            "{r:?}"
        );
    }
}
