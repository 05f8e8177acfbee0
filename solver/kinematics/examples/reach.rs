//! How much of the table Baxter's grippers reach pointing down (issue 32):
//! for table heights z, the share of grasp points of the cell's table on a
//! 5 cm grid that inverse kinematics reaches with the gripper down, over
//! gripper yaws every 30°, per arm, and the time per solve; then the
//! reachability map of each arm (`reach::ReachMap`: 2 cm, 6 yaws) with its
//! build time and size.
//!
//!     cargo run --release -p artic-kinematics --example reach -- [Z ...]
//!
//! Needs Baxter's description (`python3 tools/fetch-robot.py`).

use std::time::Instant;

use artic_kinematics::ik::{self, gripper_down, Options};
use artic_kinematics::{baxter_urdf, description_dir, Baxter, Side};

fn main() {
    let b = Baxter::load(&baxter_urdf(&description_dir())).unwrap_or_else(|e| {
        eprintln!("error: {e}");
        std::process::exit(2)
    });
    let heights: Vec<f64> = std::env::args()
        .skip(1)
        .filter(|a| a != "--")
        .map(|a| a.parse().expect("a height in metres"))
        .collect();
    let heights = if heights.is_empty() {
        vec![-0.3, -0.2, -0.1, 0.0]
    } else {
        heights
    };
    let o = Options::default();
    // The table of config/cells/baxter.toml: x 0.10–1.10, y −0.80–0.80.
    let xs: Vec<f64> = (0..=20).map(|i| 0.10 + 0.05 * f64::from(i)).collect();
    let ys: Vec<f64> = (0..=32).map(|i| -0.80 + 0.05 * f64::from(i)).collect();
    println!("| z (m) | arm | points reached at every yaw | at some yaw | solves | µs per solve (reached / not) |");
    println!("|---|---|---|---|---|---|");
    for &z in &heights {
        for side in Side::BOTH {
            let chain = b.arm(side);
            let mid = chain.middle();
            let (mut all, mut some, mut n) = (0, 0, 0);
            let (mut t_ok, mut n_ok, mut t_no, mut n_no) = (0.0, 0, 0.0, 0);
            for &x in &xs {
                for &y in &ys {
                    let mut reached = 0;
                    for k in 0..6 {
                        let yaw = f64::from(k) * 30f64.to_radians();
                        let t = Instant::now();
                        let ok = ik::solve(chain, &gripper_down([x, y, z], yaw), &mid, &o).is_ok();
                        let us = t.elapsed().as_secs_f64() * 1e6;
                        if ok {
                            reached += 1;
                            t_ok += us;
                            n_ok += 1;
                        } else {
                            t_no += us;
                            n_no += 1;
                        }
                    }
                    n += 1;
                    all += usize::from(reached == 6);
                    some += usize::from(reached > 0);
                }
            }
            println!(
                "| {z:.2} | {side:?} | {:.0} % | {:.0} % | {} | {:.0} / {:.0} |",
                100.0 * all as f64 / n as f64,
                100.0 * some as f64 / n as f64,
                n * 6,
                t_ok / n_ok.max(1) as f64,
                t_no / n_no.max(1) as f64
            );
        }
    }
    println!();
    println!("| z (m) | arm | map cells (2 cm × 6 yaws) | IK solves (the rest beyond the reach bound) | reachable at some yaw | build (s) |");
    println!("|---|---|---|---|---|---|");
    for &z in &heights {
        for side in Side::BOTH {
            let t = Instant::now();
            let map = artic_kinematics::reach::ReachMap::build(
                b.arm(side),
                [0.10, -0.80],
                [1.10, 0.80],
                z,
                0.02,
                6,
                &artic_kinematics::reach::MAP_OPTIONS,
            );
            let (some, _) = map.shares();
            println!(
                "| {z:.2} | {side:?} | {} | {} | {:.0} % | {:.1} |",
                map.reachable.len(),
                map.solves,
                100.0 * some,
                t.elapsed().as_secs_f64()
            );
        }
    }
}
