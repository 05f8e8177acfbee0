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
//! there), k ≤ U. Its users ([`super::plan`]) search for plans of at most U
//! moves and raise U while none is found.

use super::{Cache, GeoSpace, Side};
use crate::geometry::{link_corners, rotate_by, tol, P2};
use crate::offgrid::Angles;

/// Margin of rounding left in every fit box, metres: each move may lower the
/// required margin by `NUM` (rule 3's comparison), and shifts add rounding
/// errors of 1e-16 m; plans are far shorter than the thousand moves it covers.
const SLACK: f64 = 1e-6;

/// In the index: angles met and refused (they fit nowhere, fold beyond the
/// limit, or lie on no plan of at most the limit's moves).
const OUTSIDE: u32 = u32::MAX - 1;

/// An axis-aligned box of base points.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Bx {
    lo: P2,
    hi: P2,
}

impl Bx {
    fn meet(self, o: Bx) -> Option<Bx> {
        let lo = [self.lo[0].max(o.lo[0]), self.lo[1].max(o.lo[1])];
        let hi = [self.hi[0].min(o.hi[0]), self.hi[1].min(o.hi[1])];
        (lo[0] <= hi[0] && lo[1] <= hi[1]).then_some(Bx { lo, hi })
    }

    fn nonempty(self) -> Option<Bx> {
        self.meet(self)
    }

    fn join(self, o: Bx) -> Bx {
        Bx {
            lo: [self.lo[0].min(o.lo[0]), self.lo[1].min(o.lo[1])],
            hi: [self.hi[0].max(o.hi[0]), self.hi[1].max(o.hi[1])],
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

/// The bound for plans of at most `limit` moves (see the module docs).
pub(super) struct BaseBound {
    limit: u32,
    /// Packed angles → index of the angles in `changes`, or [`OUTSIDE`].
    index: Cache<u32>,
    /// The packed angles in `index`.
    keys: Vec<u128>,
    /// Per angles: (k, R_k) at every k where R_k grows, in increasing k.
    changes: Vec<Vec<(u32, Bx)>>,
    /// The work of building it, in first visits of angles.
    work: usize,
}

impl BaseBound {
    /// The bound from `start` (angles on the grid) for plans of at most
    /// `limit` moves, states keeping margin `required`; `None` when more than
    /// `max_angles` angles would take part.
    /// `reuse`: the index of an earlier bound of the same query
    /// ([`Self::into_index`]), so that a flat one is not allocated again.
    pub(super) fn build(
        space: &GeoSpace,
        start: &[u16],
        required: f64,
        limit: u32,
        max_angles: usize,
        reuse: Option<Cache<u32>>,
    ) -> Option<Self> {
        let k = space.problem.steps();
        let n = start.len();
        let moves = &space.moves;
        let w = space.object.thickness;
        let (tmin, tmax) = (space.cell.table_min, space.cell.table_max);
        let r = required - SLACK;
        let mut pts: Vec<P2> = Vec::new();
        // Appends the joint points of `a` (from base 0) to `pts`; the fit box
        // of `a` (`None`: the shape folds beyond the limit or fits nowhere).
        let place = |a: &[u16], pts: &mut Vec<P2>| -> Option<Bx> {
            let at = pts.len();
            let mut p = [0.0, 0.0];
            pts.push(p);
            for (&step, &len) in a.iter().zip(&space.object.lengths) {
                let (cos, sin) = space.trig[usize::from(step)];
                p = [p[0] + len * cos, p[1] + len * sin];
                pts.push(p);
            }
            let folds_ok = a.windows(2).all(|j| {
                f64::from(crate::search::circular(k, j[0], j[1]) * u32::from(space.problem.granularity))
                    <= space.cell.max_fold_deg + tol::NUM
            });
            let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
            for c in pts[at..].windows(2).flat_map(|j| link_corners(j[0], j[1], w)) {
                for x in 0..2 {
                    lo[x] = lo[x].min(c[x]);
                    hi[x] = hi[x].max(c[x]);
                }
            }
            let b = Bx {
                lo: [tmin[0] + r - lo[0], tmin[1] + r - lo[1]],
                hi: [tmax[0] - r - hi[0], tmax[1] - r - hi[1]],
            };
            let fit = b.nonempty().filter(|_| folds_ok);
            if fit.is_none() {
                pts.truncate(at);
            }
            fit
        };
        // The angles of plans of at most `limit` moves, breadth first: those
        // that fit somewhere and whose depth + angle bound is within the limit.
        let mut index = reuse.unwrap_or_else(|| Cache::keeping_all(space.angle_bits * n as u32));
        let mut keys: Vec<u128> = Vec::new();
        let mut angles: Vec<u16> = Vec::new();
        let mut depth: Vec<u32> = Vec::new();
        let mut fit: Vec<Option<Bx>> = Vec::new();
        if space.grid_bound(start).is_none_or(|h0| h0 > limit) {
            return Some(Self::empty(limit));
        }
        let Some(f0) = place(start, &mut pts) else {
            return Some(Self::empty(limit));
        };
        let key0 = space.angles_key(start)?;
        index.insert(key0, 0);
        keys.push(key0);
        angles.extend_from_slice(start);
        depth.push(0);
        fit.push(Some(f0));
        let mut next = vec![0u16; n];
        let mut head = 0;
        while head < depth.len() {
            let d = depth[head];
            if d < limit {
                for &mv in moves {
                    next.copy_from_slice(&angles[head * n..(head + 1) * n]);
                    mv.apply(&mut next, k);
                    let key = space.angles_key(&next)?;
                    if index.get(key).is_some() {
                        continue;
                    }
                    // Angles are first met at their least depth: a refusal is final.
                    let Some(f) = place(&next, &mut pts) else {
                        index.insert(key, OUTSIDE);
                        keys.push(key);
                        continue;
                    };
                    match space.grid_bound(&next) {
                        Some(h) if d + 1 + h <= limit => {}
                        _ => {
                            pts.truncate(pts.len() - (n + 1));
                            index.insert(key, OUTSIDE);
                            keys.push(key);
                            continue;
                        }
                    }
                    if depth.len() >= max_angles {
                        return None;
                    }
                    index.insert(key, depth.len() as u32);
                    keys.push(key);
                    angles.extend_from_slice(&next);
                    depth.push(d + 1);
                    fit.push(Some(f));
                }
            }
            head += 1;
        }
        let count = depth.len();
        let m = moves.len();
        let mut succ: Vec<(u32, P2)> = Vec::with_capacity(count * m);
        for i in 0..count {
            for &mv in moves {
                next.copy_from_slice(&angles[i * n..(i + 1) * n]);
                mv.apply(&mut next, k);
                let j = space
                    .angles_key(&next)
                    .and_then(|key| index.get(key))
                    .filter(|&j| j != OUTSIDE);
                let shift = match mv.side {
                    Side::Forward => [0.0, 0.0],
                    Side::Backward => rotate_by([0.0, 0.0], pts[i * (n + 1) + mv.link as usize], space.turn_trig(mv)),
                };
                succ.push((j.unwrap_or(u32::MAX), shift));
            }
        }
        // The layers R_0..R_limit.
        let goals = &space.problem.goals;
        let mut cur: Vec<Option<Bx>> = (0..count)
            .map(|i| {
                let a = &angles[i * n..(i + 1) * n];
                fit[i].filter(|_| Angles::grid(a).meets(goals))
            })
            .collect();
        let mut changes: Vec<Vec<(u32, Bx)>> = cur.iter().map(|b| b.iter().map(|&b| (0, b)).collect()).collect();
        // The angles whose box grew at the last layer. Moves come in inverse
        // pairs, so the angles that can reach a changed one are its successors.
        let mut grown: Vec<u32> = (0..count as u32).filter(|&i| cur[i as usize].is_some()).collect();
        let mut dirty = vec![false; count];
        let mut todo: Vec<u32> = Vec::new();
        let mut updates: Vec<(u32, Bx)> = Vec::new();
        let mut layer_visits = 0;
        for layer in 1..=limit {
            if grown.is_empty() {
                break;
            }
            todo.clear();
            for &j in &grown {
                for &(i, _) in &succ[j as usize * m..(j as usize + 1) * m] {
                    // R_layer of angles first reached at depth d matters only up to limit − d.
                    if i != u32::MAX && !dirty[i as usize] && depth[i as usize] + layer <= limit {
                        dirty[i as usize] = true;
                        todo.push(i);
                    }
                }
            }
            updates.clear();
            layer_visits += todo.len();
            for &i in &todo {
                let i = i as usize;
                dirty[i] = false;
                let Some(f) = fit[i] else { continue };
                let mut acc = cur[i];
                for &(j, shift) in &succ[i * m..(i + 1) * m] {
                    let Some(rj) = cur.get(j as usize).copied().flatten() else {
                        continue;
                    };
                    if let Some(c) = f.meet(rj.back(shift)) {
                        acc = Some(acc.map_or(c, |a| a.join(c)));
                    }
                }
                if let Some(b) = acc.filter(|&b| Some(b) != cur[i]) {
                    updates.push((i as u32, b));
                }
            }
            grown.clear();
            for &(i, b) in &updates {
                cur[i as usize] = Some(b);
                changes[i as usize].push((layer, b));
                grown.push(i);
            }
        }
        Some(Self {
            limit,
            index,
            keys,
            changes,
            // A layer visit meets boxes only: a tenth of a first visit (placing the
            // angles and their angle bounds), as measured on the 3 × 40 cm object.
            work: count + layer_visits / 10,
        })
    }

    fn empty(limit: u32) -> Self {
        Self {
            limit,
            // Keys of no fixed width: an empty map.
            index: Cache::keeping_all(u32::MAX),
            keys: Vec::new(),
            changes: Vec::new(),
            work: 0,
        }
    }

    /// The least k ≤ the limit with `base` in R_k(angles); `None`: no plan of
    /// at most the limit's moves passes through the state.
    pub(super) fn bound(&self, key: u128, base: P2) -> Option<u32> {
        let i = self.index.get(key).filter(|&i| i != OUTSIDE)?;
        self.changes[i as usize]
            .iter()
            .find(|(_, b)| b.contains(base))
            .map(|&(k, _)| k)
    }

    /// Its index, emptied, for the next bound of the query.
    pub(super) fn into_index(mut self) -> Cache<u32> {
        self.index.forget(&self.keys);
        self.index
    }

    /// The work of building it, in first visits of angles (about the cost of
    /// expanding a state).
    pub(super) fn work(&self) -> usize {
        self.work
    }

    pub(super) fn limit(&self) -> u32 {
        self.limit
    }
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
            .join("../config")
            .join(path)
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
            let object = ObjectModel::load(&config(&format!("objects/{name}.toml"))).unwrap();
            let n = object.lengths.len();
            let k = 360 / g;
            let start: Vec<u16> = (0..n).map(|_| rng.below(usize::from(k)) as u16).collect();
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
            // The second bound reuses the first one's index, as the planner does.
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
                reuse = Some(bound.into_index());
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
}
