//! Closed forms over a rotation: where a point turning about a pivot passes a
//! direction, the swept margin and box of a turning link, where a circle meets
//! a segment, and whether two turning cores touch ([`sweep_hits`]) or come
//! closer than a clearance ([`sweep_closer`]) — every check decided over the
//! whole arc, not on samples (docs/geometry.md).

use crate::geometry::{dist, tol, Cell, P2};

use super::{Turn, ANGLE_SLACK};

/// Does the direction `beta` lie on the arc from the direction `a0` turning by
/// `delta` (radians, either sign)?
pub(super) fn passes(a0: f64, delta: f64, beta: f64) -> bool {
    let tau = std::f64::consts::TAU;
    if delta >= 0.0 {
        (beta - a0).rem_euclid(tau) <= delta
    } else {
        (a0 - beta).rem_euclid(tau) <= -delta
    }
}

/// [`passes`] for directions given as vectors: does `w` lie on the arc that
/// starts in direction `d` and ends in direction `e` turning by `delta`? Up to a
/// quarter turn (every grid step of 90° or less, and every partial move)
/// decided without an angle — `w` is on the turning side of `d`, on the other
/// side of `e`, and within a quarter turn of both; longer turns by the angles.
/// (At the arc's ends either answer gives the same extreme.)
pub(super) fn passes_dir(d: P2, e: P2, delta: f64, w: P2) -> bool {
    if delta.abs() > std::f64::consts::FRAC_PI_2 {
        return passes(d[1].atan2(d[0]), delta, w[1].atan2(w[0]));
    }
    let cross = |a: P2, b: P2| a[0] * b[1] - a[1] * b[0];
    let dot = |a: P2, b: P2| a[0] * b[0] + a[1] * b[1];
    let sign = if delta >= 0.0 { 1.0 } else { -1.0 };
    sign * cross(d, w) >= 0.0 && sign * cross(w, e) >= 0.0 && dot(d, w) >= 0.0 && dot(e, w) >= 0.0
}

/// A point's arc about a pivot: radius, start and end.
#[derive(Clone, Copy)]
pub(super) struct Arc {
    pub(super) pivot: P2,
    pub(super) radius: f64,
    /// From the pivot to the point at the start.
    pub(super) d: P2,
    /// From the pivot to the point at the end.
    pub(super) e: P2,
    pub(super) delta: f64,
}

impl Arc {
    /// `p` turning about `pivot` by `delta`; `trig` its (sin, cos).
    pub(super) fn of(p: P2, pivot: P2, delta: f64, trig: (f64, f64)) -> Self {
        let d = [p[0] - pivot[0], p[1] - pivot[1]];
        let end = crate::geometry::rotate_by(p, pivot, trig);
        Self {
            pivot,
            radius: d[0].hypot(d[1]),
            d,
            e: [end[0] - pivot[0], end[1] - pivot[1]],
            delta,
        }
    }

    /// max over the arc of cos(α − β), α the point's direction and β that of
    /// the unit vector `w`.
    pub(super) fn max_cos(&self, w: P2) -> f64 {
        if self.radius == 0.0 || passes_dir(self.d, self.e, self.delta, w) {
            1.0
        } else {
            (self.d[0] * w[0] + self.d[1] * w[1]).max(self.e[0] * w[0] + self.e[1] * w[1]) / self.radius
        }
    }

    /// max over the arc of u·x, for a unit vector `u`.
    pub(super) fn max_along(&self, u: P2) -> f64 {
        u[0] * self.pivot[0] + u[1] * self.pivot[1] + self.radius * self.max_cos(u)
    }

    /// The largest distance from `q` to a point of the arc.
    pub(super) fn max_dist(&self, q: P2) -> f64 {
        let d = [self.pivot[0] - q[0], self.pivot[1] - q[1]];
        let c = d[0].hypot(d[1]);
        let cos = if c == 0.0 {
            1.0
        } else {
            self.max_cos([d[0] / c, d[1] / c])
        };
        (c * c + self.radius * self.radius + 2.0 * self.radius * c * cos)
            .max(0.0)
            .sqrt()
    }

    /// Is every point of the arc within `limit` of `q`? (The whole circle's
    /// bound first: it decides most cases without an angle.)
    pub(super) fn within(&self, q: P2, limit: f64) -> bool {
        dist(self.pivot, q) + self.radius <= limit || self.max_dist(q) <= limit
    }

    /// Is every point of the arc at least `limit` from `q`?
    pub(super) fn apart(&self, q: P2, limit: f64) -> bool {
        (dist(self.pivot, q) - self.radius).abs() >= limit || self.min_dist(q) >= limit
    }

    /// Is u·x ≤ `limit` all along the arc (`u` a unit vector)?
    pub(super) fn below(&self, u: P2, limit: f64) -> bool {
        u[0] * self.pivot[0] + u[1] * self.pivot[1] + self.radius <= limit || self.max_along(u) <= limit
    }

    /// The smallest distance from `q` to a point of the arc.
    pub(super) fn min_dist(&self, q: P2) -> f64 {
        let d = [q[0] - self.pivot[0], q[1] - self.pivot[1]];
        let c = d[0].hypot(d[1]);
        let cos = if c == 0.0 {
            1.0
        } else {
            self.max_cos([d[0] / c, d[1] / c])
        };
        (c * c + self.radius * self.radius - 2.0 * self.radius * c * cos)
            .max(0.0)
            .sqrt()
    }
}

/// The smallest margin (docs/geometry.md) of the corners over their arcs.
pub(super) fn swept_margin(cell: &Cell, corners: &[P2], pivot: P2, delta: f64, trig: (f64, f64)) -> f64 {
    corners.iter().fold(f64::MAX, |m, &c| {
        let (lo, hi) = swept_box(c, pivot, delta, trig);
        m.min(box_margin(cell, lo, hi))
    })
}

/// The axis-aligned box of corner `c`'s arc about `pivot` turning by `delta`
/// (`trig` its sin and cos): the arc's ends, grown to the circle's extreme
/// where the arc passes the direction of a table side (0, π/2, π, −π/2).
pub(super) fn swept_box(c: P2, pivot: P2, delta: f64, trig: (f64, f64)) -> (P2, P2) {
    let axes = [[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]];
    let d = [c[0] - pivot[0], c[1] - pivot[1]];
    let end = crate::geometry::rotate_by(c, pivot, trig);
    let e = [end[0] - pivot[0], end[1] - pivot[1]];
    let (mut lo, mut hi) = (
        [c[0].min(end[0]), c[1].min(end[1])],
        [c[0].max(end[0]), c[1].max(end[1])],
    );
    let r = d[0].hypot(d[1]);
    for (i, w) in axes.into_iter().enumerate() {
        if passes_dir(d, e, delta, w) {
            match i {
                0 => hi[0] = pivot[0] + r,
                1 => hi[1] = pivot[1] + r,
                2 => lo[0] = pivot[0] - r,
                _ => lo[1] = pivot[1] - r,
            }
        }
    }
    (lo, hi)
}

/// The margin of the axis-aligned box `lo`–`hi`: how far inside the table it lies.
pub(super) fn box_margin(cell: &Cell, lo: P2, hi: P2) -> f64 {
    (cell.table_max[0] - hi[0])
        .min(lo[0] - cell.table_min[0])
        .min(cell.table_max[1] - hi[1])
        .min(lo[1] - cell.table_min[1])
}

/// Do the corners keep a margin of at least `limit` over their arcs? Decided per
/// corner by its whole circle when that suffices, else by [`swept_margin`].
pub(super) fn keeps_margin(
    cell: &Cell,
    corners: impl IntoIterator<Item = P2>,
    pivot: P2,
    turn: Turn,
    limit: f64,
) -> bool {
    corners.into_iter().all(|c| {
        let r = dist(c, pivot);
        let circle = box_margin(cell, [pivot[0] - r, pivot[1] - r], [pivot[0] + r, pivot[1] + r]);
        circle >= limit || swept_margin(cell, &[c], pivot, turn.delta, turn.trig) >= limit
    })
}

/// The points where the circle about `c` of radius `r` meets the segment `a`–`b`.
pub(super) fn circle_segment(c: P2, r: f64, a: P2, b: P2) -> impl Iterator<Item = P2> {
    let d = [b[0] - a[0], b[1] - a[1]];
    let f = [a[0] - c[0], a[1] - c[1]];
    let qa = d[0] * d[0] + d[1] * d[1];
    let qb = 2.0 * (f[0] * d[0] + f[1] * d[1]);
    let qc = f[0] * f[0] + f[1] * f[1] - r * r;
    let disc = qb * qb - 4.0 * qa * qc;
    let roots = if qa == 0.0 || disc < 0.0 {
        [None, None]
    } else {
        let s = disc.sqrt();
        [Some((-qb - s) / (2.0 * qa)), Some((-qb + s) / (2.0 * qa))]
    };
    roots
        .into_iter()
        .flatten()
        .filter(|t| (-1e-12..=1.0 + 1e-12).contains(t))
        .map(move |t| [a[0] + t * d[0], a[1] + t * d[1]])
}

/// Is the angle from `from` to `to` (about `pivot`) within the turn by `delta`?
pub(super) fn within_turn(pivot: P2, from: P2, to: P2, delta: f64) -> bool {
    let (u, v) = (
        [from[0] - pivot[0], from[1] - pivot[1]],
        [to[0] - pivot[0], to[1] - pivot[1]],
    );
    // The angle from u to v in (−π, π], then in the turning sense: [0, 2π) or (−2π, 0].
    let angle = (u[0] * v[1] - u[1] * v[0]).atan2(u[0] * v[0] + u[1] * v[1]);
    let tau = std::f64::consts::TAU;
    let psi = if delta >= 0.0 && angle < 0.0 {
        angle + tau
    } else if delta < 0.0 && angle > 0.0 {
        angle - tau
    } else {
        angle
    };
    // Contacts a hair before the start (ψ just below 2π in the turning sense) count too.
    let wrapped = (delta >= 0.0 && psi > tau - ANGLE_SLACK) || (delta < 0.0 && psi < -tau + ANGLE_SLACK);
    let psi = if wrapped { 0.0 } else { psi };
    psi.abs() <= delta.abs() + ANGLE_SLACK
}

/// Do the convex quads `moving` (turning by `delta` about `pivot`) and `fixed`
/// meet at some angle of the turn? Exact: disjoint at the start, they first
/// touch where a vertex of one crosses an edge of the other.
pub(super) fn sweep_hits(moving: &[P2; 4], fixed: &[P2; 4], pivot: P2, delta: f64) -> bool {
    if crate::geometry::intersect(moving, fixed) {
        return true;
    }
    arcs_cross(moving, edges(fixed), pivot, delta, true) || arcs_cross(fixed, edges(moving), pivot, delta, false)
}

/// A quad's edges.
fn edges(q: &[P2; 4]) -> impl Iterator<Item = (P2, P2)> + Clone + '_ {
    (0..4).map(move |i| (q[i], q[(i + 1) % 4]))
}

/// Does the arc of one of `vertices` about `pivot` cross one of the segments
/// `segments` within the turn? `moving`: the vertices turn by `delta` and the
/// segments stay; else the segments belong to the turning quad and the fixed
/// vertices, seen from it, turn by −`delta` — the vertex is reached at q when
/// turning q by φ ∈ [0, delta] reaches it.
fn arcs_cross(
    vertices: &[P2; 4],
    segments: impl Iterator<Item = (P2, P2)> + Clone,
    pivot: P2,
    delta: f64,
    moving: bool,
) -> bool {
    vertices.iter().any(|&v| {
        let r = dist(v, pivot);
        segments.clone().any(|(a, b)| {
            circle_segment(pivot, r, a, b).any(|q| {
                if moving {
                    within_turn(pivot, v, q, delta)
                } else {
                    within_turn(pivot, q, v, delta)
                }
            })
        })
    })
}

/// Does the relative angle `rel` changing by `delta` (radians) stay within `max_fold` all the way?
pub(super) fn fold_path_ok(rel: f64, delta: f64, max_fold: f64) -> bool {
    // Unwrap rel into (-180°, 180°]; the path is the interval [rel, rel + delta].
    let r = crate::geometry::relative_deg(rel.to_degrees());
    let end = r + delta.to_degrees();
    let (lo, hi) = (r.min(end), r.max(end));
    lo >= -max_fold - tol::NUM && hi <= max_fold + tol::NUM
}

/// The points where the circle about `c1` of radius `r1` meets the circle
/// about `c2` of radius `r2` (none for concentric circles).
pub(super) fn circle_circle(c1: P2, r1: f64, c2: P2, r2: f64) -> impl Iterator<Item = P2> {
    let d = dist(c1, c2);
    let points = if d == 0.0 || d > r1 + r2 || d < (r1 - r2).abs() {
        [None, None]
    } else {
        // Along the centres' line to the chord, then across it.
        let a = (r1 * r1 - r2 * r2 + d * d) / (2.0 * d);
        let h = (r1 * r1 - a * a).max(0.0).sqrt();
        let u = [(c2[0] - c1[0]) / d, (c2[1] - c1[1]) / d];
        let m = [c1[0] + a * u[0], c1[1] + a * u[1]];
        [
            Some([m[0] - h * u[1], m[1] + h * u[0]]),
            Some([m[0] + h * u[1], m[1] - h * u[0]]),
        ]
    };
    points.into_iter().flatten()
}

/// The edges of a convex quad moved out and in by `r` along their normals.
fn offset_edges(q: &[P2; 4], r: f64) -> impl Iterator<Item = (P2, P2)> + Clone + '_ {
    edges(q).flat_map(move |(a, b)| {
        let len = dist(a, b).max(f64::MIN_POSITIVE);
        let n = [-(b[1] - a[1]) / len * r, (b[0] - a[0]) / len * r];
        [1.0, -1.0].map(|s| ([a[0] + s * n[0], a[1] + s * n[1]], [b[0] + s * n[0], b[1] + s * n[1]]))
    })
}

/// Do the convex quads `moving` (turning by `delta` about `pivot`) and
/// `fixed` come within `r` (> 0) of each other at some angle of the turn?
/// Exact, as [`sweep_hits`]: the distance of two convex polygons is attained
/// between a vertex of one and an edge or a vertex of the other, so, more than
/// `r` apart at the start, they first come within `r` where a vertex of one
/// crosses an edge of the other moved out by `r` (its parallel at that
/// distance, either side), or the circle of radius `r` about a vertex of the
/// other.
pub(super) fn sweep_closer(moving: &[P2; 4], fixed: &[P2; 4], pivot: P2, delta: f64, r: f64) -> bool {
    if crate::geometry::polygon_distance(moving, fixed) <= r {
        return true;
    }
    // A moving vertex's arc reaches a fixed vertex's circle (the same in either frame).
    let circles = moving.iter().any(|&v| {
        let rho = dist(v, pivot);
        fixed
            .iter()
            .any(|&u| circle_circle(pivot, rho, u, r).any(|q| within_turn(pivot, v, q, delta)))
    });
    circles
        || arcs_cross(moving, offset_edges(fixed, r), pivot, delta, true)
        || arcs_cross(fixed, offset_edges(moving, r), pivot, delta, false)
}
