//! A reachability map: which grasp points of a table plane an arm reaches with
//! its gripper pointing down, per gripper yaw (issue 32 §2: the planner looks
//! grasps up in it; exact IK confirms the chosen plan).
//!
//! The map is a grid over a rectangle of the plane z = `z` of the base frame,
//! `step` apart, times `yaws` gripper yaws evenly over a half turn (a parallel
//! gripper grasping at yaw θ grasps at θ + 180° too). A cell is reachable when
//! [`crate::ik::solve`] finds joint angles within the limits for the gripper
//! pointing down at the grid point with that yaw.
//!
//! Built row by row, each point's IK seeded with its neighbour's solution (so
//! the joint angles of neighbouring cells are close: the seed of a continuous
//! path), and with the arm's reach bound ([`Chain::reach_bound`]) deciding the
//! far points at once: beyond it no configuration reaches, so no IK is run.
//! Exact where it says reachable (a solution was found and checked).
//! Conservative where it says unreachable: built with [`MAP_OPTIONS`] (16
//! restarts, not the 128 of exact IK — a refusal costs every restart, and the
//! neighbour's seed finds the reachable points), it may miss a grasp exact IK
//! reaches, never the other way; the property test holds it against exact IK
//! at random cells and bounds the misses.

use nalgebra::Vector3;

use crate::ik::{self, gripper_down, Options};
use crate::Chain;

/// The IK options a map is built with: the default ones with 16 restarts.
pub const MAP_OPTIONS: Options = Options {
    restarts: 16,
    ..Options::DEFAULT
};

/// One arm's map (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct ReachMap {
    /// The grid's first point (x, y) and spacing, metres; the plane's height.
    pub origin: [f64; 2],
    pub step: f64,
    pub z: f64,
    pub nx: usize,
    pub ny: usize,
    /// Gripper yaws, radians: k · π / yaws.
    pub yaws: usize,
    /// Reachable per (ix, iy, yaw), x fastest: `reachable[(iy · nx + ix) · yaws + k]`.
    pub reachable: Vec<bool>,
    /// IK solves run while building (the others were decided by the reach bound).
    pub solves: usize,
}

impl ReachMap {
    /// The map of `chain` over the rectangle `min`–`max` (x, y) at height `z`.
    pub fn build(chain: &Chain, min: [f64; 2], max: [f64; 2], z: f64, step: f64, yaws: usize, o: &Options) -> Self {
        assert!(step > 0.0 && yaws > 0 && min[0] <= max[0] && min[1] <= max[1]);
        let nx = ((max[0] - min[0]) / step + 1e-9).floor() as usize + 1;
        let ny = ((max[1] - min[1]) / step + 1e-9).floor() as usize + 1;
        let (centre, radius) = chain.reach_bound();
        let mid = chain.middle();
        let mut reachable = vec![false; nx * ny * yaws];
        let mut solves = 0;
        for k in 0..yaws {
            let yaw = k as f64 * std::f64::consts::PI / yaws as f64;
            // The last solution found, the seed of the next point.
            let mut seed = mid.clone();
            for iy in 0..ny {
                for ix in 0..nx {
                    let p = [min[0] + ix as f64 * step, min[1] + iy as f64 * step, z];
                    if (Vector3::from(p) - centre).norm() > radius {
                        continue;
                    }
                    solves += 1;
                    if let Ok(q) = ik::solve(chain, &gripper_down(p, yaw), &seed, o) {
                        reachable[(iy * nx + ix) * yaws + k] = true;
                        seed = q;
                    }
                }
            }
        }
        Self {
            origin: min,
            step,
            z,
            nx,
            ny,
            yaws,
            reachable,
            solves,
        }
    }

    /// The cell of grid point (ix, iy) and yaw index k.
    pub fn at(&self, ix: usize, iy: usize, k: usize) -> bool {
        self.reachable[(iy * self.nx + ix) * self.yaws + k]
    }

    /// The share of grid points reachable at some yaw and at every yaw.
    pub fn shares(&self) -> (f64, f64) {
        let n = self.nx * self.ny;
        let (mut some, mut all) = (0, 0);
        for c in self.reachable.chunks(self.yaws) {
            some += usize::from(c.iter().any(|&r| r));
            all += usize::from(c.iter().all(|&r| r));
        }
        (some as f64 / n as f64, all as f64 / n as f64)
    }
}
