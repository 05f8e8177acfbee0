//! Joint trajectories: a joint path (the waypoints [`crate::ik::follow`]
//! solved) timed within the joints' velocity and acceleration limits, from
//! rest to rest (issue 32 §3). The shape is ROS 2's
//! `trajectory_msgs/JointTrajectory` (joint names; points with positions,
//! velocities and a time from start), so a robot's trajectory controller can
//! take it as it is.
//!
//! # The motion
//! The joints move along the polyline through the waypoints: between
//! waypoints k − 1 and k, q = q_{k−1} + s · d_k, where s is the path
//! parameter in *seconds at full speed* (the segment is τ_k = max_j |Δq_kj| /
//! v_j long, so the segment's slowest-to-finish joint is at its velocity limit
//! when ṡ = 1) and d_k = Δq_k / τ_k (|d_kj| ≤ v_j, equality for that joint).
//! The path speed ṡ(t) is piecewise constant-acceleration:
//!
//! - **velocity**: ṡ ≤ 1, so |q̇_j| = ṡ |d_kj| ≤ v_j everywhere;
//! - **acceleration**: |s̈| ≤ A = min_j a_j / v_j, so |q̈_j| = |s̈| |d_kj| ≤ a_j
//!   inside every segment;
//! - **at a waypoint** the direction d changes, so q̇ jumps by ṡ |d_{k+1} −
//!   d_k|: ṡ there is capped so that no joint's jump exceeds a_j · T_c, the
//!   acceleration limit over one controller period [`Limits::corner_period`]
//!   (a controller spreads the jump over its period). A waypoint where the path
//!   turns back (d reverses) is passed nearly at rest; a densely sampled smooth
//!   path (a turn's arc every degree) at full speed;
//! - **rest** at the first and the last waypoint.
//!
//! The fastest ṡ within these bounds is the classic two-pass profile: ṡ² at
//! each waypoint capped, then limited forward (ṡ²_k ≤ ṡ²_{k−1} + 2 A τ_k) and
//! backward (ṡ²_k ≤ ṡ²_{k+1} + 2 A τ_{k+1}); inside a segment ṡ accelerates at
//! A, cruises at 1 if it reaches it, and decelerates at A into the next
//! waypoint's speed. [`Trajectory::sample`] is that motion exactly; its
//! [`Trajectory::points`] (the waypoints and the profile's switch points, with
//! their velocities) are what goes on the wire.

/// Per-joint limits, in the order of the path's joints.
#[derive(Clone, Debug, PartialEq)]
pub struct Limits {
    /// rad/s, each > 0 (the URDF's `velocity`, times a speed scale).
    pub velocity: Vec<f64>,
    /// rad/s², each > 0 (Baxter's URDF states none: a setting).
    pub acceleration: Vec<f64>,
    /// Seconds, ≥ 0: the velocity jump allowed at a waypoint is what the
    /// acceleration limit gives over this time (0: the path stops at every
    /// waypoint where it changes direction).
    pub corner_period: f64,
}

/// Why a path cannot be timed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum TrajectoryError {
    #[error("the path has no waypoint")]
    Empty,
    #[error("waypoint {index} has {got} joint values, the limits {want}")]
    Length { index: usize, got: usize, want: usize },
    #[error("waypoint {index}, joint {joint}: {value} is not a finite angle")]
    NotFinite { index: usize, joint: usize, value: f64 },
    #[error("joint {joint}: {what} {value} is not a positive finite limit")]
    BadLimit {
        joint: usize,
        what: &'static str,
        value: f64,
    },
    #[error("corner period {0} s is not a finite time ≥ 0")]
    BadPeriod(f64),
    #[error("{velocity} velocity limits but {acceleration} acceleration limits")]
    LimitCount { velocity: usize, acceleration: usize },
}

/// One segment of the timed path (waypoint k − 1 to k).
#[derive(Clone, Debug, PartialEq)]
struct Segment {
    /// Its start time, seconds.
    t0: f64,
    /// Path length τ (seconds at full speed) and direction d (rad per path second).
    len: f64,
    dir: Vec<f64>,
    /// Path speeds at its start, its peak and its end; the durations of its
    /// acceleration, cruise and deceleration.
    v0: f64,
    peak: f64,
    v1: f64,
    t_acc: f64,
    t_cruise: f64,
    t_dec: f64,
}

impl Segment {
    fn duration(&self) -> f64 {
        self.t_acc + self.t_cruise + self.t_dec
    }

    /// Path parameter and path speed `tau` seconds into the segment.
    fn at(&self, tau: f64, a: f64) -> (f64, f64) {
        let tau = tau.clamp(0.0, self.duration());
        let s_acc = self.v0 * self.t_acc + a * self.t_acc * self.t_acc / 2.0;
        let (s, v) = if tau <= self.t_acc {
            (self.v0 * tau + a * tau * tau / 2.0, self.v0 + a * tau)
        } else if tau <= self.t_acc + self.t_cruise {
            (s_acc + self.peak * (tau - self.t_acc), self.peak)
        } else {
            let u = tau - self.t_acc - self.t_cruise;
            (
                s_acc + self.peak * self.t_cruise + self.peak * u - a * u * u / 2.0,
                self.peak - a * u,
            )
        };
        (s.clamp(0.0, self.len), v.max(0.0))
    }
}

/// A timed path (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectory {
    /// The waypoints, consecutive duplicates removed.
    waypoints: Vec<Vec<f64>>,
    segments: Vec<Segment>,
    /// The path acceleration A.
    accel: f64,
}

/// A point of a trajectory: `trajectory_msgs/JointTrajectoryPoint`'s
/// positions (rad), velocities (rad/s) and time from start (s).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Point {
    pub positions: Vec<f64>,
    pub velocities: Vec<f64>,
    pub time_from_start: f64,
}

/// Two waypoints closer than this (radians, every joint) are one.
const SAME: f64 = 1e-12;

impl Trajectory {
    /// The fastest motion along `path` within `limits`, from rest to rest.
    pub fn new(path: &[Vec<f64>], limits: &Limits) -> Result<Self, TrajectoryError> {
        let n = limits.velocity.len();
        if limits.acceleration.len() != n {
            return Err(TrajectoryError::LimitCount {
                velocity: n,
                acceleration: limits.acceleration.len(),
            });
        }
        for (joint, (&v, &a)) in limits.velocity.iter().zip(&limits.acceleration).enumerate() {
            for (what, value) in [("velocity", v), ("acceleration", a)] {
                if !(value.is_finite() && value > 0.0) {
                    return Err(TrajectoryError::BadLimit { joint, what, value });
                }
            }
        }
        if !(limits.corner_period.is_finite() && limits.corner_period >= 0.0) {
            return Err(TrajectoryError::BadPeriod(limits.corner_period));
        }
        if path.is_empty() {
            return Err(TrajectoryError::Empty);
        }
        let mut waypoints: Vec<Vec<f64>> = Vec::with_capacity(path.len());
        for (index, q) in path.iter().enumerate() {
            if q.len() != n {
                return Err(TrajectoryError::Length {
                    index,
                    got: q.len(),
                    want: n,
                });
            }
            if let Some((joint, &value)) = q.iter().enumerate().find(|(_, a)| !a.is_finite()) {
                return Err(TrajectoryError::NotFinite { index, joint, value });
            }
            let same = waypoints
                .last()
                .is_some_and(|p| p.iter().zip(q).all(|(a, b)| (a - b).abs() <= SAME));
            if !same {
                waypoints.push(q.clone());
            }
        }
        let accel = limits
            .velocity
            .iter()
            .zip(&limits.acceleration)
            .map(|(v, a)| a / v)
            .fold(f64::INFINITY, f64::min);
        // Segment lengths (seconds at full speed) and directions.
        let (lens, dirs): (Vec<f64>, Vec<Vec<f64>>) = waypoints
            .windows(2)
            .map(|w| {
                let len = w[0]
                    .iter()
                    .zip(&w[1])
                    .zip(&limits.velocity)
                    .map(|((a, b), v)| (b - a).abs() / v)
                    .fold(0.0, f64::max);
                let dir = w[0].iter().zip(&w[1]).map(|(a, b)| (b - a) / len).collect();
                (len, dir)
            })
            .unzip();
        // ṡ² at each waypoint: at rest at the ends, capped at the corners.
        let m = waypoints.len();
        let mut w2 = vec![1.0_f64; m];
        w2[0] = 0.0;
        w2[m - 1] = 0.0;
        for k in 1..m.saturating_sub(1) {
            let cap = dirs[k - 1]
                .iter()
                .zip(&dirs[k])
                .zip(&limits.acceleration)
                .map(|((a, b), acc)| {
                    let jump = (b - a).abs();
                    if jump > 0.0 {
                        acc * limits.corner_period / jump
                    } else {
                        f64::INFINITY
                    }
                })
                .fold(1.0, f64::min);
            w2[k] = cap * cap;
        }
        for k in 1..m {
            w2[k] = w2[k].min(w2[k - 1] + 2.0 * accel * lens[k - 1]);
        }
        for k in (0..m.saturating_sub(1)).rev() {
            w2[k] = w2[k].min(w2[k + 1] + 2.0 * accel * lens[k]);
        }
        let mut t0 = 0.0;
        let mut segments = Vec::with_capacity(m.saturating_sub(1));
        for (k, (len, dir)) in lens.into_iter().zip(dirs).enumerate() {
            let (v0, v1) = (w2[k].sqrt(), w2[k + 1].sqrt());
            // Where accelerating from v0 and decelerating into v1 meet, at most full speed.
            let peak = ((w2[k] + w2[k + 1]) / 2.0 + accel * len)
                .sqrt()
                .min(1.0)
                .max(v0.max(v1));
            let (t_acc, t_dec) = ((peak - v0) / accel, (peak - v1) / accel);
            let ramps = (2.0 * peak * peak - w2[k] - w2[k + 1]) / (2.0 * accel);
            let t_cruise = ((len - ramps) / peak).max(0.0);
            let seg = Segment {
                t0,
                len,
                dir,
                v0,
                peak,
                v1,
                t_acc,
                t_cruise,
                t_dec,
            };
            t0 += seg.duration();
            segments.push(seg);
        }
        Ok(Self {
            waypoints,
            segments,
            accel,
        })
    }

    /// Seconds from the first waypoint to the last.
    pub fn duration(&self) -> f64 {
        self.segments.last().map_or(0.0, |s| s.t0 + s.duration())
    }

    /// The waypoints it passes (the path's, consecutive duplicates removed).
    pub fn waypoints(&self) -> &[Vec<f64>] {
        &self.waypoints
    }

    /// Positions and velocities at `t` seconds from start (clamped into the
    /// trajectory: at rest at the first waypoint before, at the last after).
    pub fn sample(&self, t: f64) -> (Vec<f64>, Vec<f64>) {
        let rest = |q: &Vec<f64>| (q.clone(), vec![0.0; q.len()]);
        let Some(last) = self.segments.last() else {
            return rest(&self.waypoints[0]);
        };
        if t >= last.t0 + last.duration() {
            return rest(self.waypoints.last().expect("a waypoint"));
        }
        // The last segment starting at or before t.
        let k = self.segments.partition_point(|s| s.t0 <= t).saturating_sub(1);
        let seg = &self.segments[k];
        let (s, v) = seg.at(t - seg.t0, self.accel);
        let q = self.waypoints[k].iter().zip(&seg.dir).map(|(a, d)| a + s * d).collect();
        let qd = seg.dir.iter().map(|d| v * d).collect();
        (q, qd)
    }

    /// The points that describe it: every waypoint, and inside a segment where
    /// the profile switches (acceleration to cruise, cruise or peak to
    /// deceleration). A waypoint's velocity where the direction changes is the
    /// mean of the two sides'.
    pub fn points(&self) -> Vec<Point> {
        let mut out = Vec::new();
        let point = |positions: Vec<f64>, velocities: Vec<f64>, t: f64| Point {
            positions,
            velocities,
            time_from_start: t,
        };
        let n = self.waypoints[0].len();
        out.push(point(self.waypoints[0].clone(), vec![0.0; n], 0.0));
        for (k, seg) in self.segments.iter().enumerate() {
            for tau in [seg.t_acc, seg.t_acc + seg.t_cruise] {
                // Switch points strictly inside the segment only.
                if tau > 1e-9 && tau < seg.duration() - 1e-9 {
                    let (q, qd) = self.sample(seg.t0 + tau);
                    if out.last().is_none_or(|p: &Point| p.time_from_start < seg.t0 + tau) {
                        out.push(point(q, qd, seg.t0 + tau));
                    }
                }
            }
            let end = seg.t0 + seg.duration();
            let velocities = match self.segments.get(k + 1) {
                Some(next) => seg
                    .dir
                    .iter()
                    .zip(&next.dir)
                    .map(|(a, b)| seg.v1 * (a + b) / 2.0)
                    .collect(),
                None => vec![0.0; n],
            };
            out.push(point(self.waypoints[k + 1].clone(), velocities, end));
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn limits(v: &[f64], a: &[f64], period: f64) -> Limits {
        Limits {
            velocity: v.to_vec(),
            acceleration: a.to_vec(),
            corner_period: period,
        }
    }

    /// One joint, one segment: the closed-form fastest rest-to-rest motion
    /// (a trapezoid when the distance allows full speed, else a triangle).
    #[test]
    fn a_single_move_takes_the_trapezoid_or_triangle_time() {
        for (d, v, a) in [(1.0, 1.5, 2.0), (0.1, 1.5, 2.0), (1.125, 1.5, 2.0), (3.0, 4.0, 0.5)] {
            let t = Trajectory::new(&[vec![0.0], vec![d]], &limits(&[v], &[a], 0.01)).unwrap();
            // Full speed is reached when d ≥ v²/a (exactly at it for 1.125 m with v 1.5, a 2).
            let want = if d >= v * v / a {
                d / v + v / a
            } else {
                2.0 * (d / a).sqrt()
            };
            assert!(
                (t.duration() - want).abs() < 1e-12,
                "{d} {v} {a}: {} vs {want}",
                t.duration()
            );
            let (q, qd) = t.sample(t.duration() / 2.0);
            assert!((q[0] - d / 2.0).abs() < 1e-9 && qd[0] <= v + 1e-12, "{q:?} {qd:?}");
        }
    }

    /// A path that turns straight back stops at the turn; a straight path
    /// sampled finely does not slow down at its waypoints.
    #[test]
    fn corners_are_passed_as_fast_as_the_jump_allows() {
        let l = limits(&[1.0], &[2.0], 0.01);
        let back = Trajectory::new(&[vec![0.0], vec![1.0], vec![0.0]], &l).unwrap();
        // The direction reverses: |Δd| = 2, so ṡ ≤ 2 · 0.01 / 2 = 0.01 there.
        let (_, qd) = back.sample(back.segments[1].t0);
        assert!(qd[0].abs() <= 0.01 + 1e-12, "{qd:?}");
        let fine: Vec<Vec<f64>> = (0..=100).map(|i| vec![f64::from(i) / 50.0]).collect();
        let straight = Trajectory::new(&fine, &l).unwrap();
        let one = Trajectory::new(&[vec![0.0], vec![2.0]], &l).unwrap();
        assert!((straight.duration() - one.duration()).abs() < 1e-9);
    }

    #[test]
    fn bad_input_is_named() {
        let l = limits(&[1.0, 1.0], &[1.0, 1.0], 0.01);
        assert_eq!(Trajectory::new(&[], &l), Err(TrajectoryError::Empty));
        assert!(matches!(
            Trajectory::new(&[vec![0.0, 0.0], vec![1.0]], &l),
            Err(TrajectoryError::Length {
                index: 1,
                got: 1,
                want: 2
            })
        ));
        assert!(matches!(
            Trajectory::new(&[vec![0.0, f64::NAN]], &l),
            Err(TrajectoryError::NotFinite { index: 0, joint: 1, .. })
        ));
        assert_eq!(
            Trajectory::new(&[vec![0.0]], &limits(&[1.0], &[1.0, 2.0], 0.0)),
            Err(TrajectoryError::LimitCount {
                velocity: 1,
                acceleration: 2
            })
        );
        let zero = limits(&[1.0, 0.0], &[1.0, 1.0], 0.01);
        assert!(matches!(
            Trajectory::new(&[vec![0.0, 0.0]], &zero),
            Err(TrajectoryError::BadLimit {
                joint: 1,
                what: "velocity",
                ..
            })
        ));
        let period = limits(&[1.0, 1.0], &[1.0, 1.0], -1.0);
        assert_eq!(
            Trajectory::new(&[vec![0.0, 0.0]], &period),
            Err(TrajectoryError::BadPeriod(-1.0))
        );
        // One waypoint (or the same one repeated): no motion, at rest.
        let still = Trajectory::new(&[vec![0.5, 0.5], vec![0.5, 0.5]], &l).unwrap();
        assert_eq!(still.duration(), 0.0);
        assert_eq!(still.points().len(), 1);
    }

    /// Waypoint steps aimed at the boundaries: zero (a duplicate), tiny, equal
    /// (a straight continuation), reversed, and arbitrary.
    fn path() -> impl Strategy<Value = (Vec<Vec<f64>>, Limits)> {
        (1usize..=4, 1usize..=12).prop_flat_map(|(dof, n)| {
            let step = prop_oneof![Just(0.0), Just(1e-9), -1.0..1.0f64, Just(0.3), Just(-0.3),];
            (
                prop::collection::vec(prop::collection::vec(step, dof), n),
                prop::collection::vec(0.2..4.0f64, dof),
                prop::collection::vec(0.2..8.0f64, dof),
                prop_oneof![Just(0.0), 0.0..0.05f64],
            )
                .prop_map(|(steps, v, a, period)| {
                    let mut q = vec![0.0; steps[0].len()];
                    let mut path = vec![q.clone()];
                    for s in steps {
                        for (x, d) in q.iter_mut().zip(s) {
                            *x += d;
                        }
                        path.push(q.clone());
                    }
                    (path, limits(&v, &a, period))
                })
        })
    }

    proptest! {
        /// Checked from samples alone (finite differences, not the profile's
        /// own numbers): rest at both ends, every waypoint passed in order, the
        /// velocity limits everywhere, the acceleration limits inside segments,
        /// and jumps at waypoints within a_j · T_c.
        #[test]
        fn a_timed_path_keeps_every_limit((path, l) in path()) {
            let t = Trajectory::new(&path, &l).unwrap();
            let total = t.duration();
            let (q0, v0) = t.sample(0.0);
            prop_assert_eq!(&q0, &path[0]);
            prop_assert!(v0.iter().all(|&v| v == 0.0));
            let (qe, ve) = t.sample(total);
            prop_assert!(qe.iter().zip(path.last().unwrap()).all(|(a, b)| (a - b).abs() < 1e-9));
            prop_assert!(ve.iter().all(|&v| v == 0.0));
            // Every waypoint at its point's time.
            let points = t.points();
            prop_assert!(points.windows(2).all(|w| w[0].time_from_start < w[1].time_from_start));
            let mut next = 0;
            for p in &points {
                if next < t.waypoints().len() && p.positions == t.waypoints()[next] {
                    let (q, _) = t.sample(p.time_from_start);
                    prop_assert!(q.iter().zip(&p.positions).all(|(a, b)| (a - b).abs() < 1e-9));
                    next += 1;
                }
            }
            prop_assert_eq!(next, t.waypoints().len());
            if total == 0.0 {
                // Every waypoint the same: nothing moves.
                prop_assert_eq!(t.waypoints().len(), 1);
                return Ok(());
            }
            // Fine samples: velocities, and accelerations between samples of one segment.
            let steps = 4000;
            let dt = total / f64::from(steps);
            let mut prev: Option<(f64, Vec<f64>, Vec<f64>)> = None;
            for i in 0..=steps {
                let time = dt * f64::from(i);
                let (q, qd) = t.sample(time);
                for (j, v) in qd.iter().enumerate() {
                    prop_assert!(v.abs() <= l.velocity[j] * (1.0 + 1e-9), "joint {} at {} s: {} rad/s", j, time, v);
                }
                if let Some((pt, pq, pqd)) = &prev {
                    let h = time - pt;
                    // Each waypoint between the samples allows its corner's jump.
                    let corners = t.segments.iter().filter(|s| s.t0 > *pt && s.t0 <= time).count() as f64;
                    for j in 0..q.len() {
                        let mean = (q[j] - pq[j]) / h;
                        prop_assert!(mean.abs() <= l.velocity[j] * (1.0 + 1e-9) + 1e-9);
                        let acc = (qd[j] - pqd[j]).abs();
                        let allowed = l.acceleration[j] * (h + corners * l.corner_period);
                        prop_assert!(acc <= allowed * (1.0 + 1e-6) + 1e-9, "joint {} at {} s: Δv {} over {} s", j, time, acc, h);
                    }
                }
                prev = Some((time, q, qd));
            }
        }
    }
}
