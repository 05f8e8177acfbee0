//! The planner's broad phase (`motion.rs`, rule 2) skips the exact swept test
//! of a static link when parry3d says a ball about the pivot is more than
//! `motion::BROAD_SLACK` from that link's cuboid. That is safe only if parry
//! never says a ball is farther than it is. Here parry's ball–cuboid distance,
//! through the planner's own conversion points (`motion::pose`,
//! `motion::cuboid`), is held against the exact distance of a point to a
//! rectangle in the plane (the cuboid is a thin slab about z = 0 and the ball's
//! centre lies on z = 0, so the 3-D distance is the plane's), on random pairs
//! aimed at touching: balls whose surface is within a millimetre of the
//! rectangle, inside it, and around its corners.

use artic_solver::motion::{cuboid, pose, BROAD_SLACK};
use artic_solver::rng::Rng;
use parry3d::query::distance;
use parry3d::shape::Ball;

/// The distance from point `p` to the rectangle of centre `c`, half extents
/// `hx`, `hy`, turned by `theta` (0 inside).
fn to_rectangle(p: [f64; 2], c: [f64; 2], hx: f64, hy: f64, theta: f64) -> f64 {
    let (s, k) = theta.sin_cos();
    let (dx, dy) = (p[0] - c[0], p[1] - c[1]);
    // Into the rectangle's frame.
    let (u, v) = (k * dx + s * dy, -s * dx + k * dy);
    let (ox, oy) = ((u.abs() - hx).max(0.0), (v.abs() - hy).max(0.0));
    ox.hypot(oy)
}

#[test]
fn parry_never_puts_a_ball_farther_from_a_link_than_it_is() {
    let mut rng = Rng::new(2026);
    let mut worst_over = 0.0f64;
    let mut near = 0;
    for i in 0..200_000 {
        let length = 0.05 + 0.5 * rng.uniform();
        let width = 0.01 + 0.05 * rng.uniform();
        let margin = -0.001 * rng.uniform();
        let c = [rng.uniform(), rng.uniform() - 0.5];
        let theta = (rng.uniform() - 0.5) * 2.0 * std::f64::consts::PI;
        let (hx, hy) = (length / 2.0 + margin, width / 2.0 + margin);
        // A centre anywhere around the rectangle, out to its length away.
        let p = [
            c[0] + (rng.uniform() - 0.5) * 3.0 * length,
            c[1] + (rng.uniform() - 0.5) * 3.0 * length,
        ];
        let d = to_rectangle(p, c, hx, hy, theta);
        // Radii aimed at touching: the exact distance give or take a millimetre (every
        // third pair), or anything up to it.
        let r = if i % 3 == 0 {
            (d + (rng.uniform() - 0.5) * 0.002).max(1e-4)
        } else {
            (d * rng.uniform()).max(1e-4)
        };
        let exact = (d - r).max(0.0);
        let got = distance(
            &pose(p, 0.0),
            &Ball::new(r as f32),
            &pose(c, theta),
            &cuboid(length, width, margin),
        )
        .map_or(0.0, |x| f64::from(x.distance));
        if exact < 0.01 {
            near += 1;
        }
        worst_over = worst_over.max(got - exact);
        assert!(
            got <= exact + BROAD_SLACK / 2.0,
            "pair {i}: parry {got}, exact {exact} (ball {p:?} r {r}, rectangle {c:?} {hx}×{hy} at {theta})"
        );
    }
    assert!(near > 10_000, "only {near} pairs near touching");
    eprintln!("parry over the exact distance by at most {worst_over:.2e} m");
}
