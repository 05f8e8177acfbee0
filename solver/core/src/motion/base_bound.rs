//! A lower bound that knows where the object lies: per angles, the base points
//! from which the goal can still be reached within k moves, over-approximated
//! by one box per k ([`BaseBound`]).
//!
//! The angle heuristic depends on the angles alone, so both-mode search
//! expands every placement of a shape that a different order of backward moves
//! leaves at a different base point — dozens to hundreds per shape on the
//! 3 × 40 cm object at 10°, nearly all in the last f-layers. Whether the goal
//! is near depends on the base point through the table: a shape that fits at
//! one base point runs off the table at another.
//!
//! The relaxation. A state (A, b) (angles, base point) of any plan keeps a
//! margin of at least r = min(clearance, the start's margin) (rule 3 keeps
//! every margin above the one before it, or above the clearance), so b lies in
//! the box `fit(A)` of base points at which every link corner keeps r; a move
//! m from A shifts the base by a vector D(A, m) that depends on the angles
//! alone (0 for forward moves; for a backward move, the base point's turn
//! about the pivot). Keeping only these two conditions — the start and the end
//! state of each move fit, the shift is D — and dropping everything else
//! (sweeps, self-collision, arms, reach, folds), the set of base points of A
//! from which a goal can be reached within k moves is contained in
//!
//!   R_0(A) = fit(A) for goal angles A (else empty),
//!   R_k(A) = hull(R_{k−1}(A) ∪ ⋃_m fit(A) ∩ (R_{k−1}(A·m) − D(A, m))),
//!
//! the hull keeping one box per angles and k. `h(A, b)` = the least k with b
//! in R_k(A) is then admissible, and consistent along every executable edge
//! (b ∈ fit(A) and b + D ∈ R_k(A·m) put b in R_{k+1}(A)).
//!
//! Computed for plans of at most U moves ([`BaseBound::build`]): only over the
//! angles A with d(start, A) + h_angle(A) ≤ U (breadth-first depth over every
//! move, and the angle heuristic — every state of such a plan has its angles
//! there), k ≤ U; R_k(A) is kept empty for k < h_angle(A) and stops growing at
//! k = U − d(start, A) (a state of such a plan with k moves left lies at
//! least d(start, A) moves from the start). Its users ([`super::plan`])
//! search for plans of at most U moves and raise U while none is found. What
//! does not depend on U — the angles met, their fit boxes, angle bounds,
//! shifts and the angles each move leads to — an [`Atlas`] keeps across the
//! bounds of a query, and the bound for U + 1 takes the layers of U as they
//! are up to each angles' old cap ([`layers`]).

use super::{Cache, GeoSpace, Side};
use crate::geometry::{link_corners, rotate_by, tol, P2};
use crate::offgrid::Angles;
use smallvec::SmallVec;

/// Margin of rounding left in every fit box, metres: each move may lower the
/// required margin by `NUM` (rule 3's comparison), and shifts add rounding
/// errors of 1e-16 m; plans are far shorter than the thousand moves it covers.
const SLACK: f64 = 1e-6;

/// The larger of two coordinates (no NaN among them: one comparison, where
/// `f64::max` also orders NaN).
fn max(a: f64, b: f64) -> f64 {
    if a > b {
        a
    } else {
        b
    }
}

fn min(a: f64, b: f64) -> f64 {
    if a < b {
        a
    } else {
        b
    }
}

/// An axis-aligned box of base points.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Bx {
    lo: P2,
    hi: P2,
}

impl Bx {
    /// The empty box (it meets nothing and joins as nothing).
    const EMPTY: Bx = Bx {
        lo: [f64::INFINITY; 2],
        hi: [f64::NEG_INFINITY; 2],
    };

    fn meet(self, o: Bx) -> Option<Bx> {
        let lo = [max(self.lo[0], o.lo[0]), max(self.lo[1], o.lo[1])];
        let hi = [min(self.hi[0], o.hi[0]), min(self.hi[1], o.hi[1])];
        (lo[0] <= hi[0] && lo[1] <= hi[1]).then_some(Bx { lo, hi })
    }

    fn nonempty(self) -> Option<Bx> {
        self.meet(self)
    }

    fn join(self, o: Bx) -> Bx {
        Bx {
            lo: [min(self.lo[0], o.lo[0]), min(self.lo[1], o.lo[1])],
            hi: [max(self.hi[0], o.hi[0]), max(self.hi[1], o.hi[1])],
        }
    }

    /// The box of b with b + d in `self`.
    fn back(self, d: P2) -> Bx {
        Bx {
            lo: [self.lo[0] - d[0], self.lo[1] - d[1]],
            hi: [self.hi[0] - d[0], self.hi[1] - d[1]],
        }
    }

    fn contains(&self, p: P2) -> bool {
        (self.lo[0]..=self.hi[0]).contains(&p[0]) && (self.lo[1]..=self.hi[1]).contains(&p[1])
    }
}

/// In an [`Atlas`]'s index and its moves' ends: angles that fit nowhere on the
/// table (or fold beyond the limit).
const NOWHERE: u32 = u32::MAX - 1;

/// A move's end not looked up yet.
const UNKNOWN: u32 = u32::MAX;

/// A move's end looked up and not placed: `UNPLACED + h` (its angle bound,
/// [`NO_BOUND`] when there is none). Slots are below.
const UNPLACED: u32 = 0xFFF0_0000;
const NO_BOUND: u32 = 0xFFFF;

/// A move's end ([`Atlas::end`]).
enum End {
    /// Its slot, or [`NOWHERE`].
    Met(u32),
    /// Not placed; its angle bound ([`NO_BOUND`]: none).
    New(u32),
}

/// What the bounds of one query share, whatever their limit: per angles met,
/// their fit box, angle bound, whether they meet the goals and their joint
/// points (for the base shifts), per move the angles it leads to (looked up
/// once).
pub(super) struct Atlas {
    /// The margin r of the fit boxes, less [`SLACK`].
    r: f64,
    /// Packed angles → slot, or [`NOWHERE`].
    index: Cache<u32>,
    /// Per slot, the angles (one row of links each).
    angles: Vec<u16>,
    fit: Vec<Bx>,
    /// The angle bound; `u32::MAX`: no plan in the angle model.
    h: Vec<u32>,
    goal: Vec<bool>,
    /// Per slot and move: the slot of the end, [`NOWHERE`], [`UNKNOWN`] or
    /// `UNPLACED + h`.
    ends: Vec<u32>,
    /// Per slot, joint points 1..=n from base point 0 (for the shifts D(A, m)).
    pts: Vec<P2>,
    /// Per move (index in the space's moves), the index of its inverse.
    inverse: Vec<usize>,
}

impl Atlas {
    /// An empty atlas for states keeping margin `required`.
    pub(super) fn new(space: &GeoSpace, required: f64) -> Self {
        Self {
            r: required - SLACK,
            index: Cache::keeping_all(),
            angles: Vec::new(),
            fit: Vec::new(),
            h: Vec::new(),
            goal: Vec::new(),
            ends: Vec::new(),
            pts: Vec::new(),
            inverse: space
                .moves
                .iter()
                .map(|mv| {
                    let back = crate::model::Move::new(mv.link, mv.side, -mv.delta);
                    space
                        .moves
                        .iter()
                        .position(|&o| o == back)
                        .expect("moves come in inverse pairs")
                })
                .collect(),
        }
    }

    fn len(&self) -> usize {
        self.fit.len()
    }

    /// The slot of angles `a` (on the grid), placed when first met; `None`
    /// when they do not pack.
    fn slot(&mut self, space: &GeoSpace, a: &[u16]) -> Option<u32> {
        let key = space.angles_key(a)?;
        if let Some(s) = self.index.get(key) {
            return Some(s);
        }
        let s = match self.place(space, a) {
            Some(s) => s,
            None => NOWHERE,
        };
        self.index.insert(key, s);
        Some(s)
    }

    /// Adds angles `a` with their fit box (`None`: the shape folds beyond the
    /// limit or fits nowhere), joint points and angle bound.
    fn place(&mut self, space: &GeoSpace, a: &[u16]) -> Option<u32> {
        let k = space.problem.steps();
        let folds_ok = a.windows(2).all(|j| {
            f64::from(crate::search::circular(k, j[0], j[1]) * u32::from(space.problem.granularity))
                <= space.cell.max_fold_deg + tol::NUM
        });
        if !folds_ok {
            return None;
        }
        // The joint points from base 0.
        let mut pts: SmallVec<[P2; 9]> = SmallVec::with_capacity(a.len() + 1);
        let mut p = [0.0, 0.0];
        pts.push(p);
        for (&step, &len) in a.iter().zip(&space.object.lengths) {
            let (cos, sin) = space.trig[usize::from(step)];
            p = [p[0] + len * cos, p[1] + len * sin];
            pts.push(p);
        }
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for c in pts
            .windows(2)
            .flat_map(|j| link_corners(j[0], j[1], space.object.thickness))
        {
            for x in 0..2 {
                lo[x] = lo[x].min(c[x]);
                hi[x] = hi[x].max(c[x]);
            }
        }
        let (tmin, tmax, r) = (space.cell.table_min, space.cell.table_max, self.r);
        let fit = Bx {
            lo: [tmin[0] + r - lo[0], tmin[1] + r - lo[1]],
            hi: [tmax[0] - r - hi[0], tmax[1] - r - hi[1]],
        }
        .nonempty()?;
        let s = self.len() as u32;
        self.angles.extend_from_slice(a);
        self.fit.push(fit);
        self.h.push(space.grid_bound(a).unwrap_or(u32::MAX));
        self.goal.push(Angles::grid(a).meets(&space.problem.goals));
        self.ends.resize(self.ends.len() + space.moves.len(), UNKNOWN);
        self.pts.extend_from_slice(&pts[1..]);
        Some(s)
    }

    /// The base shift D(A, m) of move `m` (index in the space's moves) from slot `s`.
    fn shift(&self, space: &GeoSpace, s: usize, m: usize) -> P2 {
        let mv = space.moves[m];
        match mv.side {
            Side::Forward => [0.0, 0.0],
            // Base point 0 turned about the pivot, joint point `link` (≥ 1).
            Side::Backward => {
                let n = space.problem.links();
                let pivot = self.pts[s * n + mv.link as usize - 1];
                rotate_by([0.0, 0.0], pivot, space.turn_trig(mv))
            }
        }
    }

    /// The end of move `m` (index in the space's moves) from slot `s`.
    #[inline]
    fn end(&mut self, space: &GeoSpace, s: u32, m: usize) -> End {
        let v = self.ends[s as usize * space.moves.len() + m];
        if v < UNPLACED || v == NOWHERE {
            return End::Met(v);
        }
        self.look_up(space, s, m, v)
    }

    /// [`Self::end`] when the end was not placed (`v`: what `ends` holds).
    #[cold]
    fn look_up(&mut self, space: &GeoSpace, s: u32, m: usize, v: u32) -> End {
        let at = s as usize * space.moves.len() + m;
        let next = self.end_angles(space, s, m);
        // Placed since (from another slot)?
        let key = space.angles_key(&next).expect("the moves of packed angles pack");
        if let Some(e) = self.index.get(key) {
            self.ends[at] = e;
            return End::Met(e);
        }
        if v != UNKNOWN {
            return End::New(v - UNPLACED);
        }
        let h = space.grid_bound(&next).map_or(NO_BOUND, |h| h.min(NO_BOUND - 1));
        self.ends[at] = UNPLACED + h;
        End::New(h)
    }

    /// The angles at the end of move `m` from slot `s`.
    fn end_angles(&self, space: &GeoSpace, s: u32, m: usize) -> SmallVec<[u16; 8]> {
        let n = space.problem.links();
        let mut next = crate::offgrid::copied(&self.angles[s as usize * n..(s as usize + 1) * n]);
        space.moves[m].apply(&mut next, space.problem.steps());
        next
    }
}

/// The bound for plans of at most `limit` moves (see the module docs).
pub(super) struct BaseBound {
    atlas: Atlas,
    /// Per slot of the atlas, `changes[starts[slot]..starts[slot + 1]]`:
    /// (k, R_k) at every k where R_k grows, in increasing k (none: on no plan
    /// of at most `limit` moves).
    starts: Vec<u32>,
    changes: Vec<(u32, Bx)>,
    /// Its limit, and what the next bound of the query starts from
    /// ([`Self::build`]'s `reuse`).
    layers: Layers,
    /// The work of building it ([`Self::work`]).
    work: usize,
}

/// (slot, k, R_k): the box of an angle tuple grew at layer k.
type Growth = (u32, u32, Bx);

/// The layers of a bound as computed: per slot its breadth-first depth
/// (`u32::MAX`: on no plan of at most the limit's moves) and the log of
/// (slot, k, R_k) at every k where R_k grows, in increasing k.
#[derive(Default)]
struct Layers {
    limit: u32,
    depth: Vec<u32>,
    log: Vec<Growth>,
}

impl BaseBound {
    /// The bound from `start` (angles on the grid) for plans of at most
    /// `limit` moves, states keeping margin `required`; `None` when more than
    /// `max_angles` angles would take part.
    /// `reuse`: an earlier bound of the same query, so that angles met before
    /// are not placed again, and, when its limit is below `limit`, the layers
    /// are computed again only where they can differ from its own.
    pub(super) fn build(
        space: &GeoSpace,
        start: &[u16],
        required: f64,
        limit: u32,
        max_angles: usize,
        reuse: Option<BaseBound>,
    ) -> Option<Self> {
        let (mut atlas, before) = match reuse {
            Some(b) => (b.atlas, Some(b.layers).filter(|l| l.limit < limit)),
            None => (Atlas::new(space, required), None),
        };
        debug_assert_eq!(atlas.r, required - SLACK, "an atlas serves one query");
        let placed = atlas.len();
        let s0 = atlas.slot(space, start)?;
        if s0 == NOWHERE || atlas.h[s0 as usize] > limit {
            return Some(Self {
                atlas,
                starts: Vec::new(),
                changes: Vec::new(),
                layers: Layers {
                    limit,
                    ..Layers::default()
                },
                work: 0,
            });
        }
        let (depth, order) = reach(space, &mut atlas, s0, limit, max_angles)?;
        let log = layers(space, &mut atlas, &depth, &order, limit, before.as_ref());
        // Freed before the table by slot is made, which then takes its pages
        // (already written: a page written the first time costs 2.7 µs here).
        drop(before);
        // Placing new angles (and their angle bounds) costs about an expansion; a
        // visit of angles met before, or of the angles that reach a grown box
        // (every growth is walked, the ones taken from the layers of a smaller
        // limit too), a tenth of it (as measured on the 3 × 40 cm object).
        let work = (atlas.len() - placed) + (order.len() + log.len()) / 10;
        let (starts, changes) = by_slot(depth.len(), &log);
        Some(Self {
            atlas,
            starts,
            changes,
            layers: Layers { limit, depth, log },
            work,
        })
    }

    /// The least k ≤ the limit with `base` in R_k(angles); `None`: no plan of
    /// at most the limit's moves passes through the state.
    pub(super) fn bound(&self, key: u128, base: P2) -> Option<u32> {
        let i = self.atlas.index.get(key)? as usize;
        let (&from, &to) = (self.starts.get(i)?, self.starts.get(i + 1)?);
        self.changes[from as usize..to as usize]
            .iter()
            .find(|(_, b)| b.contains(base))
            .map(|&(k, _)| k)
    }

    /// The work of building it, in expanded states: one per angle placed
    /// (about the cost of expanding a state), a tenth per angle the build
    /// walks and per growth of a box.
    pub(super) fn work(&self) -> usize {
        self.work
    }

    pub(super) fn limit(&self) -> u32 {
        self.layers.limit
    }
}

/// The angles of plans of at most `limit` moves from slot `s0`, breadth first:
/// those that fit somewhere and whose depth + angle bound is within the limit.
/// Per slot its depth (`u32::MAX`: not among them), and the slots in
/// breadth-first order; `None` when more than `max_angles` take part (or
/// angles do not pack).
fn reach(space: &GeoSpace, atlas: &mut Atlas, s0: u32, limit: u32, max_angles: usize) -> Option<(Vec<u32>, Vec<u32>)> {
    let m = space.moves.len();
    let mut depth = vec![u32::MAX; atlas.len()];
    depth[s0 as usize] = 0;
    let mut order = vec![s0];
    let mut head = 0;
    while head < order.len() {
        let i = order[head];
        head += 1;
        let d = depth[i as usize];
        if d >= limit {
            continue;
        }
        // An end not placed is placed only when its angle bound lets it lie on such a plan.
        let refused = |h: u32| h == NO_BOUND || d + 1 + h > limit;
        for mv in 0..m {
            let v = atlas.ends[i as usize * m + mv];
            // Not placed and refused: were it placed since (from another slot),
            // its slot has that bound and is refused below; no need to look it up.
            if (UNPLACED..=UNPLACED + NO_BOUND).contains(&v) && refused(v - UNPLACED) {
                continue;
            }
            let j = match atlas.end(space, i, mv) {
                End::Met(j) => j,
                End::New(h) if refused(h) => continue,
                End::New(_) => {
                    let j = atlas.slot(space, &atlas.end_angles(space, i, mv))?;
                    atlas.ends[i as usize * m + mv] = j;
                    j
                }
            };
            if j == NOWHERE {
                continue;
            }
            let j = j as usize;
            if j >= depth.len() {
                depth.resize(atlas.len(), u32::MAX);
            }
            if (d + 1).saturating_add(atlas.h[j]) > limit {
                continue;
            }
            // The way back, for the layers' walk from j to the angles that
            // reach it (j's own look-up of it may have been skipped above).
            atlas.ends[j * m + atlas.inverse[mv]] = i;
            if depth[j] != u32::MAX {
                continue;
            }
            if order.len() >= max_angles {
                return None;
            }
            depth[j] = d + 1;
            order.push(j as u32);
        }
    }
    Some((depth, order))
}

/// The layers R_0..R_limit over the slots of `order` (those with a depth):
/// (slot, k, R_k) at every k where R_k grows, in increasing k.
///
/// R_k(A) is empty below A's angle bound h(A) (no plan reaches a goal from A
/// in fewer moves, so this only tightens the relaxation), and stops growing
/// at k = limit − depth(A) (its cap).
///
/// `before`: the layers of a smaller limit U over the same atlas. Up to its cap
/// of A, R_k(A) is `before`'s, so only the layers beyond are computed. By
/// induction on k: R_k(A) depends on R_(k−1) of A and of the angles B it
/// reaches. If R_(k−1)(B) is not empty, h(B) ≤ k − 1 ≤ U − depth(A) − 1, so the
/// breadth-first pass of U admitted B from A: B had a depth of at most
/// depth(A) + 1 there and a cap of at least k − 1 (and the move A → B was
/// looked up). If it is empty, so is `before`'s (contained in it).
fn layers(
    space: &GeoSpace,
    atlas: &mut Atlas,
    depth: &[u32],
    order: &[u32],
    limit: u32,
    before: Option<&Layers>,
) -> Vec<Growth> {
    let m = space.moves.len();
    let count = depth.len();
    let (old_log, old_depth, old_limit): (&[Growth], &[u32], u32) =
        before.map_or((&[], &[], 0), |b| (&b.log, &b.depth, b.limit));
    // Per slot, the first and last layer computed here (last 0: never).
    let last: Vec<u32> = depth.iter().map(|&d| limit.saturating_sub(d)).collect();
    let first: Vec<u32> = (0..count)
        .map(|i| {
            let after_old = old_depth
                .get(i)
                .filter(|&&d| d != u32::MAX)
                .map_or(0, |&d| old_limit - d + 1);
            atlas.h[i].max(after_old)
        })
        .collect();
    let mut cur = vec![Bx::EMPTY; count];
    let mut log: Vec<Growth> = Vec::with_capacity(old_log.len() * 2 + order.len());
    // The angles whose box grew at the last layer.
    let mut grown: Vec<u32> = Vec::new();
    for &i in order {
        if atlas.goal[i as usize] {
            let b = atlas.fit[i as usize];
            cur[i as usize] = b;
            log.push((i, 0, b));
            grown.push(i);
        }
    }
    // `before`'s changes beyond layer 0 (its goals are among these).
    let mut next_old = old_log.iter().take_while(|e| e.1 == 0).count();
    // Angles whose first layer is their angle bound, reached before it: computed then.
    let mut later: Vec<Vec<u32>> = vec![Vec::new(); limit as usize + 1];
    let mut waiting = vec![false; count];
    let mut pending = 0;
    let mut dirty = vec![false; count];
    let mut todo: Vec<u32> = Vec::new();
    let mut updates: Vec<(u32, Bx)> = Vec::new();
    for layer in 1..=limit {
        if grown.is_empty() && pending == 0 && next_old == old_log.len() {
            break;
        }
        // Moves come in inverse pairs, so the angles that can reach a changed
        // one are its ends.
        todo.clear();
        for &j in &grown {
            // The breadth-first pass looked up the ends of the angles it
            // expanded (depth below the limit) that may lie on a plan within
            // it, and set the way back of each move it took; the others' ends
            // are looked up here.
            let expanded = depth[j as usize] < limit;
            for mv in 0..m {
                let i = match expanded {
                    true => atlas.ends[j as usize * m + mv],
                    false => match atlas.end(space, j, mv) {
                        End::Met(i) => i,
                        End::New(_) => continue,
                    },
                } as usize;
                let Some(&end) = last.get(i) else {
                    continue;
                };
                if layer > end || dirty[i] {
                    continue;
                }
                if layer >= first[i] {
                    dirty[i] = true;
                    todo.push(i as u32);
                } else if first[i] == atlas.h[i] && !waiting[i] {
                    waiting[i] = true;
                    pending += 1;
                    later[first[i] as usize].push(i as u32);
                }
            }
        }
        for i in std::mem::take(&mut later[layer as usize]) {
            pending -= 1;
            if !dirty[i as usize] {
                dirty[i as usize] = true;
                todo.push(i);
            }
        }
        updates.clear();
        for &i in &todo {
            let i = i as usize;
            dirty[i] = false;
            let f = atlas.fit[i];
            let mut acc = cur[i];
            // At least one layer to compute: its depth is below the limit, its
            // ends were looked up breadth first.
            for (mv, &j) in atlas.ends[i * m..(i + 1) * m].iter().enumerate() {
                if let Some(c) = cur
                    .get(j as usize)
                    .and_then(|rj| f.meet(rj.back(atlas.shift(space, i, mv))))
                {
                    acc = acc.join(c);
                }
            }
            if acc != cur[i] {
                updates.push((i as u32, acc));
            }
        }
        // Up to their caps there, `before`'s boxes.
        while let Some(&(i, _, b)) = old_log.get(next_old).filter(|e| e.1 == layer) {
            updates.push((i, b));
            next_old += 1;
        }
        grown.clear();
        for &(i, b) in &updates {
            cur[i as usize] = b;
            log.push((i, layer, b));
            grown.push(i);
        }
    }
    log
}

/// `log`'s changes by slot, over `count` slots: per slot `i`,
/// `changes[starts[i]..starts[i + 1]]` (a stable counting sort keeps k increasing).
fn by_slot(count: usize, log: &[Growth]) -> (Vec<u32>, Vec<(u32, Bx)>) {
    let mut starts = vec![0u32; count + 1];
    for &(i, _, _) in log {
        starts[i as usize + 1] += 1;
    }
    for i in 0..count {
        starts[i + 1] += starts[i];
    }
    let mut fill = starts.clone();
    let mut changes = vec![(0, Bx::EMPTY); log.len()];
    for &(i, k, b) in log {
        changes[fill[i as usize] as usize] = (k, b);
        fill[i as usize] += 1;
    }
    (starts, changes)
}

#[cfg(test)]
mod tests {
    use super::super::{plan_staged, GeoSpace, GeoState};
    use super::*;
    use crate::geometry::{Cell, ObjectModel};
    use crate::model::{Mode, Problem};
    use crate::rng::Rng;
    use crate::search::SearchLimits;

    fn config(path: &str) -> std::path::PathBuf {
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../config")
            .join(path)
    }

    /// Preset `name` at granularity `g` and a random start on its grid:
    /// the object, the steps per turn and the start.
    fn random_start(rng: &mut Rng, name: &str, g: u16) -> (ObjectModel, u16, Vec<u16>) {
        let object = ObjectModel::load(&config(&format!("objects/{name}.toml"))).unwrap();
        let k = 360 / g;
        let start = (0..object.lengths.len())
            .map(|_| rng.below(usize::from(k)) as u16)
            .collect();
        (object, k, start)
    }

    /// An angle −2…2 steps from `a` (of `k` per turn).
    fn near(rng: &mut Rng, a: u16, k: u16) -> u16 {
        (a + k - 2 + rng.below(5) as u16) % k
    }

    /// Along shortest plans (found by the plain A*, which the property tests
    /// hold against breadth-first search), from starts at random places and
    /// starts moved onto the table edge or into the clearance: the bound
    /// never exceeds the moves left, never drops by more than one per move,
    /// and is often above the angle bound (it is not vacuous).
    #[test]
    fn the_bound_never_exceeds_the_moves_left_of_a_shortest_plan() {
        let cell = Cell::load(&config("cells/baxter.toml")).unwrap();
        let mut rng = Rng::new(7);
        let (mut plans, mut above) = (0, 0);
        for case in 0..3000 {
            let (name, g) = [("3x40", 10u16), ("3x40", 30), ("7x20", 90), ("5-link", 45)][case % 4];
            let (object, _, start) = random_start(&mut rng, name, g);
            let n = start.len();
            let mut base = [
                cell.table_min[0] + rng.uniform() * (cell.table_max[0] - cell.table_min[0]),
                cell.table_min[1] + rng.uniform() * (cell.table_max[1] - cell.table_min[1]),
            ];
            let mode = [Mode::Both, Mode::Backward, Mode::Forward][rng.below(3)];
            let degrees: Vec<u16> = start.iter().map(|&a| a * g).collect();
            let probe = Problem::from_degrees(g, &degrees, &vec![None; n]).unwrap();
            let walker = GeoSpace::new(&probe, mode, &object, &cell);
            // Half of the starts: one edge's margin exactly 0, the clearance, or just inside it.
            if rng.below(2) == 0 {
                let pts = crate::geometry::joint_points(&object, base, &probe.degrees(&start));
                let corners: Vec<P2> = pts
                    .windows(2)
                    .flat_map(|j| link_corners(j[0], j[1], object.thickness))
                    .collect();
                let target = [0.0, cell.edge_clearance, cell.edge_clearance - 1e-4][rng.below(3)];
                let axis = rng.below(2);
                let (lo, hi) = corners.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), c| {
                    (l.min(c[axis]), h.max(c[axis]))
                });
                base[axis] += if rng.below(2) == 0 {
                    cell.table_min[axis] + target - lo
                } else {
                    cell.table_max[axis] - target - hi
                };
            }
            let mut s = GeoState::new(start.clone(), base);
            if !walker.valid(&s) {
                continue;
            }
            // A goal a short walk of executable moves away.
            for _ in 0..2 + rng.below(10) {
                let moves: Vec<_> = walker
                    .moves
                    .iter()
                    .copied()
                    .filter(|&mv| walker.executable(&s, mv))
                    .collect();
                if moves.is_empty() {
                    break;
                }
                let mv = moves[rng.below(moves.len())];
                s = walker.executions(&s, &[mv]).unwrap().pop().unwrap().1;
            }
            let goals: Vec<Option<u16>> = s.angles.steps.iter().map(|&a| Some(a * g)).collect();
            let p = Problem::from_degrees(g, &degrees, &goals).unwrap();
            let space = GeoSpace::new(&p, mode, &object, &cell);
            let limits = SearchLimits {
                max_expansions: 20_000,
                ..SearchLimits::default()
            };
            let Ok(steps) = plan_staged(&space, base, limits, usize::MAX) else {
                continue;
            };
            let len = steps.len() as u32;
            let states: Vec<GeoState> = std::iter::once(GeoState::new(start.clone(), base))
                .chain(steps.into_iter().map(|(_, _, s)| s))
                .collect();
            let first = GeoState::new(start.clone(), base);
            let required = space.place(&first.angles, base).required;
            // The second bound reuses the first one, as the planner does.
            let mut reuse = None;
            for slack in [0, 2] {
                let bound = BaseBound::build(&space, &start, required, len + slack, usize::MAX, reuse.take()).unwrap();
                let mut before: Option<u32> = None;
                for (j, st) in states.iter().enumerate() {
                    let key = space.angles_key(&st.angles.steps).unwrap();
                    let h = bound.bound(key, st.base());
                    let left = len - j as u32;
                    assert!(
                        h.is_some_and(|h| h <= left),
                        "{name} {g}° {mode}: state {j} of {len} ({st:?}): bound {h:?}, {left} moves left"
                    );
                    if let (Some(b), Some(h)) = (before, h) {
                        assert!(
                            b <= h + 1,
                            "{name} {g}° {mode}: the bound drops from {b} to {h} at state {j}"
                        );
                    }
                    before = h;
                }
                reuse = Some(bound);
            }
            plans += 1;
            let bound = BaseBound::build(&space, &start, required, len, usize::MAX, None).unwrap();
            let key = space.angles_key(&start).unwrap();
            if bound.bound(key, base) > space.grid_bound(&start) {
                above += 1;
            }
        }
        eprintln!("{plans} plans, the bound above the angle bound at {above} starts");
        assert!(
            plans >= 200 && above * 20 >= plans,
            "{plans} plans, {above} above the angle bound"
        );
    }

    /// Every (k, R_k) of a bound, by the packed angles of its slot.
    fn boxes(space: &GeoSpace, b: &BaseBound) -> std::collections::BTreeMap<u128, Vec<(u32, [u64; 4])>> {
        let n = space.problem.links();
        (0..b.starts.len().saturating_sub(1))
            .filter(|&i| b.starts[i] < b.starts[i + 1])
            .map(|i| {
                let key = space.angles_key(&b.atlas.angles[i * n..(i + 1) * n]).unwrap();
                let changes = b.changes[b.starts[i] as usize..b.starts[i + 1] as usize]
                    .iter()
                    .map(|&(k, x)| {
                        (
                            k,
                            [
                                x.lo[0].to_bits(),
                                x.lo[1].to_bits(),
                                x.hi[0].to_bits(),
                                x.hi[1].to_bits(),
                            ],
                        )
                    })
                    .collect();
                (key, changes)
            })
            .collect()
    }

    /// A bound built from the one of a smaller limit (the layers computed
    /// again only where they can differ) is the bound built afresh, box for
    /// box: limits raised by one (as the planner does) and by more, from
    /// random starts and goals of the 3 × 40 cm object at 10° and the 5-link
    /// one at 45°, in both mode.
    #[test]
    fn a_bound_built_on_a_smaller_one_is_the_bound_built_afresh() {
        let cell = Cell::load(&config("cells/baxter.toml")).unwrap();
        let mut rng = Rng::new(11);
        let (mut compared, mut boxes_seen) = (0, 0);
        for case in 0..240 {
            let (name, g) = [("3x40", 10u16), ("5-link", 45), ("7x20", 90)][case % 3];
            let (object, k, start) = random_start(&mut rng, name, g);
            // Goals anywhere, or a few steps per link from the start (bounds of
            // many limits within the planner's most angles on 7 links).
            let close = rng.below(2) == 0;
            let goal: Vec<Option<u16>> = start
                .iter()
                .map(|&a| {
                    let b = match close {
                        true => near(&mut rng, a, k),
                        false => rng.below(usize::from(k)) as u16,
                    };
                    Some(b * g)
                })
                .collect();
            let degrees: Vec<u16> = start.iter().map(|&a| a * g).collect();
            let p = Problem::from_degrees(g, &degrees, &goal).unwrap();
            let space = GeoSpace::new(&p, Mode::Both, &object, &cell);
            let Some(h) = space.grid_bound(&start) else {
                continue;
            };
            let required = cell.edge_clearance * [1.0, 0.5][rng.below(2)];
            let steps = [1, 1, 2, 1, 3][rng.below(5)];
            let mut reuse: Option<BaseBound> = None;
            let mut limit = h;
            for _ in 0..4 {
                // Beyond the planner's most angles: not compared.
                let Some(grown) = BaseBound::build(&space, &start, required, limit, 50_000, reuse.take()) else {
                    break;
                };
                let fresh = BaseBound::build(&space, &start, required, limit, 50_000, None).unwrap();
                let (a, b) = (boxes(&space, &grown), boxes(&space, &fresh));
                assert_eq!(
                    a.len(),
                    b.len(),
                    "{name} {g}° from {start:?}, limit {limit}: angles with boxes"
                );
                for (key, changes) in &b {
                    assert_eq!(
                        a.get(key),
                        Some(changes),
                        "{name} {g}° from {start:?}, limit {limit}: the boxes of angles {key:#x}"
                    );
                }
                compared += 1;
                boxes_seen += b.values().map(Vec::len).sum::<usize>();
                reuse = Some(grown);
                limit += steps;
            }
        }
        eprintln!("{compared} bounds compared, {boxes_seen} boxes");
        assert!(
            compared >= 150 && boxes_seen >= 20_000,
            "{compared} bounds, {boxes_seen} boxes"
        );
    }

    /// The recurrence of the module docs computed directly: every layer, every
    /// angles within the limit, every move whose end is within (looked up by
    /// its angles), R_k empty below the angle bound and kept beyond the cap.
    /// Its (slot, k, R_k) at every growth, by slot and k.
    fn recurrence(space: &GeoSpace, atlas: &Atlas, depth: &[u32], limit: u32) -> Vec<Growth> {
        let count = depth.len();
        let within = |j: usize| j < count && depth[j] != u32::MAX;
        let ends: Vec<Vec<(usize, usize)>> = (0..count)
            .map(|i| match within(i) {
                false => Vec::new(),
                true => (0..space.moves.len())
                    .filter_map(|mv| {
                        let key = space.angles_key(&atlas.end_angles(space, i as u32, mv))?;
                        let j = atlas.index.get(key)? as usize;
                        within(j).then_some((mv, j))
                    })
                    .collect(),
            })
            .collect();
        let mut r = vec![Bx::EMPTY; count];
        let mut log = Vec::new();
        for i in (0..count).filter(|&i| within(i) && atlas.goal[i]) {
            r[i] = atlas.fit[i];
            log.push((i as u32, 0, r[i]));
        }
        for k in 1..=limit {
            let prev = r.clone();
            for i in (0..count).filter(|&i| within(i) && atlas.h[i] <= k && k <= limit - depth[i]) {
                let mut acc = prev[i];
                for &(mv, j) in &ends[i] {
                    if let Some(c) = atlas.fit[i].meet(prev[j].back(atlas.shift(space, i, mv))) {
                        acc = acc.join(c);
                    }
                }
                if acc != prev[i] {
                    r[i] = acc;
                    log.push((i as u32, k, acc));
                }
            }
        }
        log.sort_by_key(|e| (e.0, e.1));
        log
    }

    /// The layers, computed afresh and on those of a limit one smaller, are the
    /// recurrence computed directly ([`recurrence`]) — also with the angle
    /// bounds of a third of the angles raised by two: the exact bound rises by
    /// at most one along a move, these do not, so that angles are reached
    /// before their bound (their boxes are computed once it comes).
    #[test]
    fn the_layers_are_their_recurrence() {
        let cell = Cell::load(&config("cells/baxter.toml")).unwrap();
        let mut rng = Rng::new(5);
        let (mut compared, mut entries, mut raised) = (0, 0, 0);
        for case in 0..240 {
            let (name, g) = [("3x40", 10u16), ("5-link", 45), ("3x40", 30)][case % 3];
            let (object, k, start) = random_start(&mut rng, name, g);
            let goal: Vec<Option<u16>> = start.iter().map(|&a| Some(near(&mut rng, a, k) * g)).collect();
            let degrees: Vec<u16> = start.iter().map(|&a| a * g).collect();
            let p = Problem::from_degrees(g, &degrees, &goal).unwrap();
            let space = GeoSpace::new(&p, Mode::Both, &object, &cell);
            let Some(h) = space.grid_bound(&start) else {
                continue;
            };
            // An atlas with the angles of a larger limit placed.
            let Some(b) = BaseBound::build(&space, &start, cell.edge_clearance, h + 4, 50_000, None) else {
                continue;
            };
            let mut atlas = b.atlas;
            let s0 = atlas.slot(&space, &start).unwrap();
            if s0 == NOWHERE {
                continue;
            }
            if case % 2 == 1 {
                for i in (1..atlas.len()).step_by(3) {
                    if !atlas.goal[i] && atlas.h[i] != u32::MAX {
                        atlas.h[i] += 2;
                    }
                }
                raised += 1;
            }
            let limit = atlas.h[s0 as usize] + 2;
            let sorted = |mut log: Vec<Growth>| {
                log.sort_by_key(|e| (e.0, e.1));
                log
            };
            let (d1, o1) = reach(&space, &mut atlas, s0, limit, usize::MAX).unwrap();
            let l1 = layers(&space, &mut atlas, &d1, &o1, limit, None);
            assert_eq!(
                sorted(l1.clone()),
                recurrence(&space, &atlas, &d1, limit),
                "{name} {g}° from {start:?}, limit {limit}"
            );
            let before = Layers {
                limit,
                depth: d1,
                log: l1,
            };
            let (d2, o2) = reach(&space, &mut atlas, s0, limit + 1, usize::MAX).unwrap();
            let want = recurrence(&space, &atlas, &d2, limit + 1);
            let fresh = sorted(layers(&space, &mut atlas, &d2, &o2, limit + 1, None));
            assert_eq!(fresh, want, "{name} {g}° from {start:?}, limit {limit} + 1, afresh");
            let grown = sorted(layers(&space, &mut atlas, &d2, &o2, limit + 1, Some(&before)));
            assert_eq!(
                grown, want,
                "{name} {g}° from {start:?}, limit {limit} + 1, on limit {limit}"
            );
            compared += 1;
            entries += want.len();
        }
        assert!(
            compared >= 40 && raised >= 20 && entries >= 5_000,
            "{compared} compared ({raised} with raised bounds), {entries} boxes"
        );
    }
}
