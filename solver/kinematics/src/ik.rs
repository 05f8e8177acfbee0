//! Inverse kinematics: joint angles that put an arm's gripper at a pose.
//!
//! Damped least squares on the six-dimensional pose error (position in metres,
//! orientation as the rotation vector of target · current⁻¹, radians): each
//! step is dq = Jᵀ (J Jᵀ + λ² I)⁻¹ e, at most [`Options::max_step`] long, then
//! clamped into the joint limits — so a solution is within the limits by
//! construction. A solve starts from the caller's seed (the previous
//! waypoint's solution, for a continuous joint path) and, when that does not
//! converge, from [`Options::restarts`] fixed seeds spread over the joint
//! ranges (deterministic: the same target gets the same answer).
//!
//! Converged means within [`Options::position_tol`] and
//! [`Options::angle_tol`] of the target; the default tolerances (1 µm,
//! 1 µrad) are far inside what the planner needs (0.1 mm, 0.1°).

use nalgebra::{Isometry3, Matrix6, UnitQuaternion, Vector3, Vector6};

use crate::Chain;

/// How a solve runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// Iterations per seed.
    pub max_iterations: usize,
    /// Metres, radians.
    pub position_tol: f64,
    pub angle_tol: f64,
    /// λ of the damped least squares (metres ~ radians): larger is steadier near
    /// singularities, slower elsewhere.
    pub damping: f64,
    /// Largest joint step per iteration (radians, the step's norm).
    pub max_step: f64,
    /// Fixed seeds tried after the caller's.
    pub restarts: usize,
}

impl Options {
    /// The defaults (also [`Options::default`]), usable in constants.
    pub const DEFAULT: Options = Options {
        max_iterations: 300,
        position_tol: 1e-5,
        angle_tol: 1e-5,
        damping: 0.05,
        max_step: 0.3,
        restarts: 128,
    };
}

impl Default for Options {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// A descent that has not cut its residual by STALL_GAIN (relative) in
/// STALL_ITERATIONS iterations is stuck and gives way to the next seed: a
/// descent that converges gains far more per iteration, even in its slow
/// last steps (measured: with it the round-trip test misses the same poses,
/// and the reachability-map test, mostly refusals, ran in 30 s instead of 245).
const STALL_GAIN: f64 = 1e-3;
const STALL_ITERATIONS: usize = 25;

/// No solution within the limits from any seed.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[error("no joint angles within the limits reach the pose: closest {position_m:.4} m and {angle_deg:.2}° away")]
pub struct Unreached {
    /// The best residual over all seeds.
    pub position_m: f64,
    pub angle_deg: f64,
}

/// A gripper pose pointing straight down (its z axis along −z of the base
/// frame) at `point`, turned by `yaw` (radians, about +z) from the pose whose
/// x axis is the base's +x.
pub fn gripper_down(point: [f64; 3], yaw: f64) -> Isometry3<f64> {
    let down = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    let turn = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw);
    Isometry3::from_parts(Vector3::from(point).into(), turn * down)
}

/// The pose error of `current` toward `target`: translation, then the rotation
/// vector of target · current⁻¹ (base frame).
pub fn pose_error(current: &Isometry3<f64>, target: &Isometry3<f64>) -> Vector6<f64> {
    let dp = target.translation.vector - current.translation.vector;
    let dr = (target.rotation * current.rotation.inverse()).scaled_axis();
    Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z)
}

/// One damped-least-squares descent from `seed`: the configuration reached and
/// its residual (metres, radians).
///
/// The damping shrinks with the error (λ² = [`Options::damping`]² · min(1, |e|
/// / 1 cm), as Levenberg–Marquardt), so the last steps are Gauss–Newton and
/// converge fast; a joint at a limit that the step would push beyond it is
/// taken out of the step (its Jacobian column zeroed and the step solved
/// again), so the other joints do not wait on a motion the limit forbids.
fn descend(chain: &Chain, target: &Isometry3<f64>, seed: &[f64], o: &Options) -> (Vec<f64>, f64, f64) {
    let mut q = seed.to_vec();
    chain.clamp(&mut q);
    let limits: Vec<(f64, f64)> = chain.variables().map(|j| (j.lower, j.upper)).collect();
    let mut best = (q.clone(), f64::INFINITY, f64::INFINITY);
    // The iteration of the last real gain (the best residual down by STALL_GAIN).
    let (mut gained_at, mut gained) = (0, f64::INFINITY);
    for it in 0..=o.max_iterations {
        let (tip, mut j) = chain.jacobian(&q);
        let e = pose_error(&tip, target);
        let (pe, ae) = (e.fixed_rows::<3>(0).norm(), e.fixed_rows::<3>(3).norm());
        if pe + ae < best.1 + best.2 {
            best = (q.clone(), pe, ae);
        }
        if pe <= o.position_tol && ae <= o.angle_tol {
            break;
        }
        if pe + ae < gained * (1.0 - STALL_GAIN) {
            (gained_at, gained) = (it, pe + ae);
        } else if it - gained_at >= STALL_ITERATIONS {
            // Stuck in a local minimum (or against the limits): the next seed.
            break;
        }
        // 1 while the pose is a centimetre or more away, toward 0 as it converges.
        let far = (e.norm() / 0.01).min(1.0);
        let lambda2 = o.damping * o.damping * far;
        let damping = Matrix6::identity() * lambda2;
        let mut dq = None;
        // At most one pass per joint: each pass locks the joints it would push past a limit.
        for _ in 0..=q.len() {
            let jjt: Matrix6<f64> = &j * j.transpose() + damping;
            let Some(chol) = jjt.cholesky() else { break };
            let step = j.transpose() * chol.solve(&e);
            let blocked: Vec<usize> = (0..q.len())
                .filter(|&i| {
                    let (lo, hi) = limits[i];
                    (q[i] <= lo && step[i] < 0.0) || (q[i] >= hi && step[i] > 0.0)
                })
                .filter(|&i| j.column(i).norm() > 0.0)
                .collect();
            if blocked.is_empty() {
                dq = Some(step);
                break;
            }
            for i in blocked {
                j.column_mut(i).fill(0.0);
            }
        }
        let Some(mut dq) = dq else { break };
        let n = dq.norm();
        if n > o.max_step {
            dq *= o.max_step / n;
        }
        for (a, d) in q.iter_mut().zip(dq.iter()) {
            *a += d;
        }
        chain.clamp(&mut q);
    }
    best
}

/// The fixed seeds: each joint's range sampled by a low-discrepancy sequence
/// (the golden-ratio Kronecker sequence, offset per joint), `n` of them.
fn seeds(chain: &Chain, n: usize) -> impl Iterator<Item = Vec<f64>> + '_ {
    const PHI: f64 = 0.618_033_988_749_894_9;
    (1..=n).map(move |k| {
        chain
            .variables()
            .enumerate()
            .map(|(i, j)| {
                let u = (k as f64 * PHI + i as f64 * std::f64::consts::FRAC_1_PI).fract();
                // Within the middle 80 % of the range: limits are where descents stall.
                j.lower + (j.upper - j.lower) * (0.1 + 0.8 * u)
            })
            .collect()
    })
}

/// Joint angles within the limits that put `chain`'s tip at `target`, from
/// `seed` first (then the fixed seeds): the first converged solution.
pub fn solve(chain: &Chain, target: &Isometry3<f64>, seed: &[f64], o: &Options) -> Result<Vec<f64>, Unreached> {
    let mut closest = Unreached {
        position_m: f64::INFINITY,
        angle_deg: f64::INFINITY,
    };
    for s in std::iter::once(seed.to_vec()).chain(seeds(chain, o.restarts)) {
        let (q, pe, ae) = descend(chain, target, &s, o);
        if pe <= o.position_tol && ae <= o.angle_tol {
            return Ok(q);
        }
        if pe + ae < closest.position_m + closest.angle_deg.to_radians() {
            closest = Unreached {
                position_m: pe,
                angle_deg: ae.to_degrees(),
            };
        }
    }
    Err(closest)
}

/// A joint path that follows `poses` continuously: each pose solved from the
/// previous pose's solution alone (no restart — a restart could land on
/// another IK branch), and no joint turning more than `max_jump` radians
/// between consecutive poses. Poses should be close (a turn's arc sampled
/// every degree or so).
///
/// The first pose has many solutions (the arm is redundant, and its wrist can
/// be anywhere in its range): one that leaves a joint too little room for the
/// turn breaks the path where that joint meets its limit. So the first pose is
/// solved from `seed` and then from each fixed seed, and the path is followed
/// from each distinct start in turn: the first path that holds is the answer;
/// when none does, the break that came farthest.
pub fn follow(
    chain: &Chain,
    poses: &[Isometry3<f64>],
    seed: &[f64],
    max_jump: f64,
    o: &Options,
) -> Result<Vec<Vec<f64>>, Broken> {
    let Some(first) = poses.first() else {
        return Ok(Vec::new());
    };
    let mut farthest: Option<Broken> = None;
    for s in std::iter::once(seed.to_vec()).chain(seeds(chain, o.restarts)) {
        let (q0, pe, ae) = descend(chain, first, &s, o);
        if pe > o.position_tol || ae > o.angle_tol {
            continue;
        }
        match follow_from(chain, poses, q0, max_jump, o) {
            Ok(path) => return Ok(path),
            Err(b) => {
                if farthest.as_ref().is_none_or(|f| b.at > f.at) {
                    farthest = Some(b);
                }
            }
        }
    }
    Err(farthest.unwrap_or_else(|| Broken {
        at: 0,
        why: solve(chain, first, seed, o)
            .err()
            .map_or_else(|| "no start".into(), |e| e.to_string()),
    }))
}

/// [`follow`] from `q0`, a solution of the first pose (the joint path then
/// starts exactly where the caller's previous motion ended).
pub fn follow_from(
    chain: &Chain,
    poses: &[Isometry3<f64>],
    q0: Vec<f64>,
    max_jump: f64,
    o: &Options,
) -> Result<Vec<Vec<f64>>, Broken> {
    let alone = Options { restarts: 0, ..*o };
    let mut path = Vec::with_capacity(poses.len());
    path.push(q0);
    for (i, pose) in poses.iter().enumerate().skip(1) {
        let prev = path.last().expect("the first pose's solution");
        let q = solve(chain, pose, prev, &alone).map_err(|e| Broken {
            at: i,
            why: e.to_string(),
        })?;
        let jump = prev.iter().zip(&q).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        if jump > max_jump {
            return Err(Broken {
                at: i,
                why: format!(
                    "a joint turns {jump:.3} rad between poses {} and {i} (limit {max_jump})",
                    i - 1
                ),
            });
        }
        path.push(q);
    }
    Ok(path)
}

/// Where a path stopped being continuous, and why.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("the joint path breaks at pose {at}: {why}")]
pub struct Broken {
    pub at: usize,
    pub why: String,
}
