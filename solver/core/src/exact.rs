//! The fast exact planner: shortest plans in closed form, without search.
//!
//! # Why it is exact
//!
//! Every move adds ±1 (mod K, K = 360/granularity) to the absolute angles of a
//! fixed set of links: forward link J adds to links J..n, backward link J to
//! links 1..J. These additions **commute**: the end configuration depends only
//! on how often each move is used with each sign, not on the order. So with
//! angles alone (no geometry) the shortest plan length is the optimum of an
//! integer program — choose a net count `c_m ∈ ℤ` per move so that the goals
//! hold mod K, minimising `Σ|c_m|` — and any ordering of the chosen moves is a
//! shortest plan. Let `Δ_j = goal_j − θ_j (mod K)` for the goal links
//! `s_1 < s_2 < … < s_m`, and `circ(x) = min(x mod K, K − x mod K)`.
//!
//! **Forward.** The change of link j is the prefix sum `Σ_{J≤j} c_J`. Only the
//! differences between consecutive goal links are constrained: the moves of
//! links in `(s_{k−1}, s_k]` must add up to `D_k = Δ_{s_k} − Δ_{s_{k−1}}`
//! (`Δ_{s_0} = 0`), and one move changes one such sum by one. So the optimum is
//! `Σ_k circ(D_k)`, reached by turning link `s_k` by the shorter way round.
//! Links after the last goal never need to move.
//!
//! **Backward.** Mirror image with suffix sums over `J ∈ [j, n−1]`: link n can
//! never turn (no link n+1 holds it), so a goal on link n that does not hold
//! already makes the problem infeasible; otherwise the optimum is `Σ circ(D_k)`
//! over the goals taken from the top down, turning link `s_k` holding `s_k+1`.
//!
//! **Both.** Forward link J and backward link J−1 both change the angle at the
//! joint between links J−1 and J; they differ by a rotation of the whole object.
//! Write `X_k` for the net change of the joint angles inside segment k
//! (`(s_{k−1}, s_k]`, k ≥ 2) and `β_k` for the part of it done by backward
//! moves, which also rotates the goal links below the segment by `−β_k`. A joint
//! moved both ways, two joints of one segment, or a joint outside the segments
//! can always be replaced by moves of one joint per segment plus whole-object
//! rotations (forward link `s_1`) of no greater cost. What remains is: choose
//! `X_k ≡ D_k (mod K)` with `|X_k| < K` (a full turn costs K and saves at most
//! K/2), any `β_k` between 0 and `X_k` at no extra cost, and pay
//! `circ(Δ_{s_1} + Σβ_k)` whole-object steps. The total
//! `Σ|X_k| + circ(Δ_{s_1} + Σβ_k)` is minimised exactly by a dynamic programme
//! over the residue `Σβ_k mod K` (m·K states, O(m·K²) time), which also
//! recovers the plan. Both representatives of `X_k` are tried: the longer way
//! round can pay for itself through β (e.g. K = 10, D = 4, X = −6).
//!
//! Every plan this module returns is checked in the tests by replay, and every
//! length against breadth-first search on random instances.
//!
//! This module must stay pure arithmetic: no search, no allocation per move.

use crate::model::{Mode, Move, Side};
use smallvec::SmallVec;

/// A DP row or scratch buffer: on the stack up to 10° steps (K = 36 uses
/// at most 6 K entries), so that a heuristic call allocates nothing.
type Buf = SmallVec<[u32; 256]>;

/// A run of identical moves: turn `link` on `side` by `amount` steps (sign = direction).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Turn {
    pub link: u16,
    pub side: Side,
    pub amount: i32,
}

/// Why the exact planner found no plan: the argument is the whole proof.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum Infeasible {
    #[error(
        "link {link} (the last link) must turn by {steps} step(s) to reach its goal, but in backward mode \
         nothing turns the last link: every backward move holds the next link, and there is none"
    )]
    LastLinkBackward { link: u16, steps: i32 },
}

fn residue(k: u16, x: i32) -> i32 {
    // Nearly always within one turn: no division then.
    let k = i32::from(k);
    if (0..k).contains(&x) {
        x
    } else if (-k..0).contains(&x) {
        x + k
    } else {
        x.rem_euclid(k)
    }
}

/// The shorter way round for a change of `r` (mod `k`) steps: in `(-k/2, k/2]`.
fn shortest(k: u16, r: i32) -> i32 {
    let r = residue(k, r);
    let k = i32::from(k);
    if 2 * r <= k {
        r
    } else {
        r - k
    }
}

/// The goal links (0-based) with `Δ_j = goal − current (mod k)`.
fn deltas<'a>(k: u16, cfg: &'a [u16], goals: &'a [Option<u16>]) -> impl Iterator<Item = (usize, i32)> + 'a {
    goals
        .iter()
        .enumerate()
        .filter_map(move |(i, g)| g.map(|g| (i, residue(k, i32::from(g) - i32::from(cfg[i])))))
}

/// The optimal turns from `cfg` to `goals` in `mode`.
pub fn turns(k: u16, cfg: &[u16], goals: &[Option<u16>], mode: Mode) -> Result<Vec<Turn>, Infeasible> {
    match mode {
        Mode::Forward => Ok(forward(k, cfg, goals)),
        Mode::Backward => backward(k, cfg, goals),
        Mode::Both => {
            let goal: Vec<(usize, i32)> = deltas(k, cfg, goals).collect();
            Ok(both(k, &goal, |_| UNBOUNDED).expect("unbounded segments are always feasible"))
        }
    }
}

/// The optimal plan length, or why there is none.
pub fn distance(k: u16, cfg: &[u16], goals: &[Option<u16>], mode: Mode) -> Result<u32, Infeasible> {
    Ok(turns(k, cfg, goals, mode)?
        .iter()
        .map(|t| t.amount.unsigned_abs())
        .sum())
}

/// An optimal plan as single-step moves, turns in link order.
pub fn plan(k: u16, cfg: &[u16], goals: &[Option<u16>], mode: Mode) -> Result<Vec<Move>, Infeasible> {
    Ok(expand(&turns(k, cfg, goals, mode)?))
}

/// Expands turns into single-step moves.
pub fn expand(turns: &[Turn]) -> Vec<Move> {
    let mut out = Vec::with_capacity(turns.iter().map(|t| t.amount.unsigned_abs() as usize).sum());
    for t in turns {
        let delta = if t.amount > 0 { 1 } else { -1 };
        for _ in 0..t.amount.unsigned_abs() {
            out.push(Move::new(t.link, t.side, delta));
        }
    }
    out
}

fn push(out: &mut Vec<Turn>, link: usize, side: Side, amount: i32) {
    if amount != 0 {
        out.push(Turn {
            link: link as u16,
            side,
            amount,
        });
    }
}

fn forward(k: u16, cfg: &[u16], goals: &[Option<u16>]) -> Vec<Turn> {
    let mut out = Vec::new();
    let mut prev = 0;
    for (i, d) in deltas(k, cfg, goals) {
        push(&mut out, i + 1, Side::Forward, shortest(k, d - prev));
        prev = d;
    }
    out
}

fn backward(k: u16, cfg: &[u16], goals: &[Option<u16>]) -> Result<Vec<Turn>, Infeasible> {
    let n = cfg.len();
    let mut out = Vec::new();
    let mut prev = 0;
    let all: Vec<(usize, i32)> = deltas(k, cfg, goals).collect();
    for &(i, d) in all.iter().rev() {
        let amount = shortest(k, d - prev);
        if i + 1 == n && amount != 0 {
            return Err(Infeasible::LastLinkBackward {
                link: n as u16,
                steps: amount,
            });
        }
        push(&mut out, i + 1, Side::Backward, amount);
        prev = d;
    }
    out.reverse();
    Ok(out)
}

/// Unreachable residue in the DP (kept far from overflow when costs are added).
const INF: u32 = u32::MAX / 4;

/// No bound on a segment's joint change.
const UNBOUNDED: (i32, i32) = (i32::MIN / 4, i32::MAX / 4);

/// The segment options: `X ≡ r (mod k)` the short or the long way round, those within `[lo, hi]`.
fn options(k: u16, r: i32, (lo, hi): (i32, i32)) -> ([i32; 2], usize) {
    let all: &[i32] = if r == 0 { &[0] } else { &[r, r - i32::from(k)] };
    let mut out = ([0, 0], 0);
    for &x in all {
        if (lo..=hi).contains(&x) {
            out.0[out.1] = x;
            out.1 += 1;
        }
    }
    out
}

/// The optimum of the angle model in which joint i (between links i and i+1,
/// 1-based; `limits[i]`, index 0 unused) can only be turned while its fold stays
/// within ±`limits[i]` steps, and never through 180° (`limits[i] < k / 2`): a
/// joint inside its limit moves on the interval [−limit, limit], a joint beyond
/// it (or with a negative limit) never moves. `None` when no plan exists in that
/// model. The geometric planner's limits come from the fold limit and the
/// gripper spacing, both conditions on one joint alone.
///
/// Why it is exact: the module's argument holds with one change. A joint's
/// relative angle now lives on an interval instead of a circle, so the net
/// change `x_j` of joint j is bounded, `lo_j = −limit − r_j ≤ x_j ≤ limit − r_j =
/// hi_j` (r_j its current value; `lo_j = hi_j = 0` for a frozen joint), and a
/// segment's change X is feasible exactly when it lies in [Σlo_j, Σhi_j] (split
/// X among the segment's joints with one sign; each has 0 in its interval).
/// Joint 0 (link 1 against the table) stays circular. So forward and backward
/// pay, per segment, the least |X| of the feasible representatives of D, and
/// both mode runs the same dynamic programme over the feasible options only.
/// Checked against breadth-first search over the bounded model in the tests.
pub fn distance_folded(k: u16, cfg: &[u16], goals: &[Option<u16>], mode: Mode, limits: &[i32]) -> Option<u32> {
    // Bounds of joint i (between links i−1 and i, 0-based, i ≥ 1).
    let mut bounds: SmallVec<[(i32, i32); 16]> = SmallVec::new();
    bounds.push((0, 0));
    for i in 1..cfg.len() {
        let r = shortest(k, i32::from(cfg[i]) - i32::from(cfg[i - 1]));
        let f = limits[i];
        bounds.push(if r.abs() <= f { (-f - r, f - r) } else { (0, 0) });
    }
    // The summed bounds of joints lo+1..=hi.
    let sum = |lo: usize, hi: usize| {
        bounds[lo + 1..=hi]
            .iter()
            .fold((0, 0), |(a, b), &(l, h)| (a + l, b + h))
    };
    let least = |r: i32, b: (i32, i32)| {
        let (opts, count) = options(k, r, b);
        opts[..count].iter().map(|x| x.unsigned_abs()).min()
    };
    let mut goal: SmallVec<[(usize, i32); 16]> = SmallVec::new();
    for g in deltas(k, cfg, goals) {
        goal.push(g);
    }
    match mode {
        Mode::Forward => {
            let mut total = 0;
            let mut prev: Option<(usize, i32)> = None;
            for &(i, d) in &goal {
                total += match prev {
                    None => shortest(k, d).unsigned_abs(),
                    Some((j, pd)) => least(residue(k, d - pd), sum(j, i))?,
                };
                prev = Some((i, d));
            }
            Some(total)
        }
        Mode::Backward => {
            // Link n never turns; joint changes above goal link s sum to −Δ_s (mod k).
            let n = cfg.len();
            let mut total = 0;
            let mut above: (usize, i32) = (n - 1, 0);
            for &(i, d) in goal.iter().rev() {
                let (top, td) = above;
                let target = residue(k, td - d);
                total += if i == top {
                    (target == 0).then_some(0)?
                } else {
                    least(target, sum(i, top))?
                };
                above = (i, d);
            }
            Some(total)
        }
        Mode::Both => {
            let mut segs: SmallVec<[(i32, i32); 16]> = SmallVec::new();
            for w in goal.windows(2) {
                segs.push(sum(w[0].0, w[1].0));
            }
            both_distance(k, &goal, |seg| segs[seg])
        }
    }
}

/// `out[t] = min_{0 ≤ i < w} src[(t + a + i) mod k]`, in O(k + w): the
/// rotated sequence cut into blocks of w, each window the suffix minimum of
/// one block and the prefix minimum of the next. `scratch` is reused.
fn window_min(src: &[u32], a: i32, w: usize, out: &mut [u32], scratch: &mut Buf) {
    let k = src.len();
    if w >= k {
        let m = src.iter().copied().min().unwrap_or(INF);
        out.fill(m);
        return;
    }
    let base = a.rem_euclid(k as i32) as usize;
    let len = k + w - 1;
    // ext[j] = src[(base + j) mod k]; then prefix and suffix minima per block.
    scratch.clear();
    while scratch.len() < len {
        let from = (base + scratch.len()) % k;
        let take = (k - from).min(len - scratch.len());
        scratch.extend_from_slice(&src[from..from + take]);
    }
    scratch.resize(3 * len, INF);
    let (ext, rest) = scratch.split_at_mut(len);
    let (prefix, suffix) = rest.split_at_mut(len);
    for (block, p) in ext.chunks(w).zip(prefix.chunks_mut(w)) {
        let mut run = INF;
        for (&v, p) in block.iter().zip(p) {
            run = run.min(v);
            *p = run;
        }
    }
    for (block, s) in ext.chunks(w).zip(suffix.chunks_mut(w)) {
        let mut run = INF;
        for (&v, s) in block.iter().zip(s.iter_mut()).rev() {
            run = run.min(v);
            *s = run;
        }
    }
    for (t, o) in out.iter_mut().enumerate().take(k) {
        *o = suffix[t].min(prefix[t + w - 1]);
    }
}

/// One step of [`both`]'s dynamic programme: `next` (filled with INF) gets,
/// per residue, the least cost from `layer` over the segment options `opts`.
fn next_layer(layer: &[u32], opts: &[i32], next: &mut [u32], window: &mut [u32], scratch: &mut Buf) {
    for &x in opts {
        // β ∈ [min(0,x), max(0,x)]: residue t comes from g = t - β.
        window_min(layer, -x.max(0), x.unsigned_abs() as usize + 1, window, scratch);
        for (n, &m) in next.iter_mut().zip(window.iter()) {
            *n = (*n).min(m.saturating_add(x.unsigned_abs()));
        }
    }
}

/// Up to this many segments, [`both_distance`] keeps the DP's reachable
/// residues as at most 2^6 intervals; beyond, it runs [`both`]'s rows of K.
const INTERVAL_SEGMENTS: usize = 6;

/// The cost of [`both`]'s optimum alone (no turns walked back): the same
/// dynamic programme over the goal links `goal` (from [`deltas`]).
///
/// With few segments, by intervals: after the first s segments, each choice of
/// options so far reaches every residue g in an interval [lo, hi] (mod K) at
/// cost v = Σ|X|, and option x of the next segment turns it into [lo +
/// min(0, x), hi + max(0, x)] at v + |x| (β ∈ [min(0, x), max(0, x)]). The
/// least of v + circ(c + g) over an interval is 0 when c + [lo, hi] holds a
/// multiple of K, else at one of its ends (circ rises to K/2 and falls between
/// multiples). A residue row is the minimum over the intervals covering it, so
/// the two agree (tested against [`both`]).
fn both_distance(k: u16, goal: &[(usize, i32)], bounds: impl Fn(usize) -> (i32, i32)) -> Option<u32> {
    let Some(&(_, c)) = goal.first() else {
        return Some(0);
    };
    let segments = goal.len() - 1;
    if segments > INTERVAL_SEGMENTS {
        return both(k, goal, bounds).map(|t| t.iter().map(|t| t.amount.unsigned_abs()).sum());
    }
    type Pieces = SmallVec<[(i32, i32, u32); 64]>;
    let (mut one, mut two): (Pieces, Pieces) = (smallvec::smallvec![(0, 0, 0)], Pieces::new());
    let (mut pieces, mut grown) = (&mut one, &mut two);
    for seg in 0..segments {
        let (opts, count) = options(k, residue(k, goal[seg + 1].1 - goal[seg].1), bounds(seg));
        grown.clear();
        for &(lo, hi, v) in pieces.iter() {
            for &x in &opts[..count] {
                grown.push((lo + x.min(0), hi + x.max(0), v + x.unsigned_abs()));
            }
        }
        std::mem::swap(&mut pieces, &mut grown);
    }
    let least_turn = |from: i32, len: i32| {
        let y = residue(k, from);
        if y == 0 || y + len >= i32::from(k) {
            0
        } else {
            shortest(k, y).unsigned_abs().min(shortest(k, y + len).unsigned_abs())
        }
    };
    pieces.iter().map(|&(lo, hi, v)| v + least_turn(c + lo, hi - lo)).min()
}

/// Both mode: the dynamic programme over `Σβ mod K` described in the module docs.
/// `layers[s][g]` is the least `Σ|X|` over the first `s` segments with `Σβ ≡ g`.
/// `goal`: the goal links (from [`deltas`]); `bounds(seg)`: the range allowed
/// for segment `seg`'s joint change; `None` when no segment option is feasible.
fn both(k: u16, goal: &[(usize, i32)], bounds: impl Fn(usize) -> (i32, i32)) -> Option<Vec<Turn>> {
    let Some(&(s1, c)) = goal.first() else {
        return Some(Vec::new());
    };
    let ku = usize::from(k);
    let segments = goal.len() - 1;
    let r_of = |seg: usize| residue(k, goal[seg + 1].1 - goal[seg].1);
    let mut layers: Vec<Vec<u32>> = Vec::with_capacity(segments + 1);
    let mut first = vec![INF; ku];
    first[0] = 0;
    layers.push(first);
    let mut scratch = Buf::with_capacity(6 * ku);
    let mut window: Buf = smallvec::smallvec![INF; ku];
    for seg in 0..segments {
        let (opts, count) = options(k, r_of(seg), bounds(seg));
        let mut next = vec![INF; ku];
        next_layer(&layers[seg], &opts[..count], &mut next, &mut window, &mut scratch);
        layers.push(next);
    }
    let last = &layers[segments];
    let (mut g, _) = (0..ku)
        .map(|res| {
            (
                res,
                last[res].saturating_add(shortest(k, c + res as i32).unsigned_abs()),
            )
        })
        .min_by_key(|&(_, total)| total)
        .expect("k >= 1");
    if last[g] >= INF {
        return None;
    }
    let mut out = Vec::new();
    push(&mut out, s1 + 1, Side::Forward, shortest(k, c + g as i32));
    // Walk back: find a predecessor residue, X and β that realise each layer's cost.
    for seg in (0..segments).rev() {
        let want = layers[seg + 1][g];
        let (opts, count) = options(k, r_of(seg), bounds(seg));
        let (x, beta) = opts[..count]
            .iter()
            .find_map(|&x| {
                (x.min(0)..=x.max(0)).find_map(|beta| {
                    let from = (g as i32 - beta).rem_euclid(i32::from(k)) as usize;
                    (layers[seg][from].saturating_add(x.unsigned_abs()) == want).then_some((x, beta))
                })
            })
            .expect("every finite DP value has a predecessor");
        let link = goal[seg + 1].0 + 1;
        push(&mut out, link - 1, Side::Backward, -beta);
        push(&mut out, link, Side::Forward, x - beta);
        g = (g as i32 - beta).rem_euclid(i32::from(k)) as usize;
    }
    debug_assert_eq!(g, 0);
    out.sort_by_key(|t| (t.link, t.side));
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn replay(k: u16, cfg: &[u16], moves: &[Move]) -> Vec<u16> {
        let mut c = cfg.to_vec();
        for m in moves {
            m.apply(&mut c, k);
        }
        c
    }

    #[test]
    fn figure4_forward_is_4_and_both_is_2() {
        // Paper Figure 4, in 90° steps.
        let cfg = [1, 2, 2, 3, 3];
        let goals = [Some(3), Some(3), Some(2), Some(3), Some(3)];
        assert_eq!(distance(4, &cfg, &goals, Mode::Forward), Ok(4));
        assert_eq!(distance(4, &cfg, &goals, Mode::Both), Ok(2));
        for mode in [Mode::Forward, Mode::Both] {
            let p = plan(4, &cfg, &goals, mode).unwrap();
            assert_eq!(replay(4, &cfg, &p), [3, 3, 2, 3, 3]);
        }
        // Link 5 already has its goal, so backward works too.
        assert_eq!(distance(4, &cfg, &goals, Mode::Backward), Ok(2));
        let goals = [None, None, None, None, Some(0)];
        assert_eq!(
            distance(4, &cfg, &goals, Mode::Backward),
            Err(Infeasible::LastLinkBackward { link: 5, steps: 1 })
        );
    }

    #[test]
    fn longer_way_round_pays_off_in_both_mode() {
        // K = 10: link 1 must turn by 3 and the joint by 4. The short way (+4, any
        // backward share 0..4) leaves link 1 three steps off; the long way (-6)
        // done with 3 backward steps turns link 1 by the 3 it needs: 6 < 7.
        let cfg = [0, 0];
        let goals = [Some(3), Some(7)];
        let d = distance(10, &cfg, &goals, Mode::Both).unwrap();
        assert_eq!(d, 6);
        let p = plan(10, &cfg, &goals, Mode::Both).unwrap();
        assert_eq!(p.len(), 6);
        assert_eq!(replay(10, &cfg, &p), [3, 7]);
    }

    #[test]
    fn window_minima_are_the_minima_of_the_windows() {
        let mut rng = crate::rng::Rng::new(5);
        let mut scratch = Buf::new();
        for _ in 0..2000 {
            let k = 1 + rng.below(40);
            let src: Vec<u32> = (0..k).map(|_| rng.below(9) as u32).collect();
            let a = rng.below(3 * k) as i32 - k as i32;
            let w = 1 + rng.below(k + 2);
            let mut out = vec![0; k];
            window_min(&src, a, w, &mut out, &mut scratch);
            for (t, &o) in out.iter().enumerate() {
                let want = (0..w)
                    .map(|i| src[(t as i32 + a + i as i32).rem_euclid(k as i32) as usize])
                    .min()
                    .unwrap();
                assert_eq!(o, want, "{src:?} a {a} w {w} t {t}");
            }
        }
    }

    #[test]
    fn both_distance_is_the_cost_of_both() {
        let mut rng = crate::rng::Rng::new(16);
        for case in 0..3000 {
            let k = [4u16, 8, 12, 36][case % 4];
            // Up to 8 segments (beyond 6 it is `both` itself).
            let n = 1 + rng.below(9);
            let cfg: Vec<u16> = (0..n).map(|_| rng.below(usize::from(k)) as u16).collect();
            let goals: Vec<Option<u16>> = (0..n)
                .map(|_| (rng.below(3) > 0).then(|| rng.below(usize::from(k)) as u16))
                .collect();
            let bounds: Vec<(i32, i32)> = (0..n)
                .map(|_| {
                    let lo = -(rng.below(usize::from(k)) as i32);
                    (lo, lo + rng.below(usize::from(k) + 1) as i32)
                })
                .collect();
            let goal: Vec<(usize, i32)> = deltas(k, &cfg, &goals).collect();
            let full = both(k, &goal, |seg| bounds[seg]).map(|t| t.iter().map(|t| t.amount.unsigned_abs()).sum());
            assert_eq!(
                both_distance(k, &goal, |seg| bounds[seg]),
                full,
                "{cfg:?} {goals:?} {bounds:?}"
            );
        }
    }

    #[test]
    fn no_goals_means_empty_plan() {
        for mode in Mode::ALL {
            assert_eq!(distance(8, &[1, 2, 3], &[None, None, None], mode), Ok(0));
        }
    }
}
