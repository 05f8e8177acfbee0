//! Baxter's arms from its URDF (issue 32 §1), against an independent oracle:
//! `tests/outsider/baxter_fk.py`, forward kinematics written from the URDF
//! specification alone (Python, standard library only) by someone who did not
//! read this crate.
//!
//! They need Baxter's description (`python3 tools/fetch-robot.py`): ignored by
//! `cargo test`, run by CI with `cargo test -p artic-kinematics -- --ignored`.

use std::io::{BufRead, BufReader, Write};
use std::path::Path;
use std::process::{Command, Stdio};

use artic_kinematics::ik::{self, gripper_down, Options};
use artic_kinematics::motion::NEUTRAL;
use artic_kinematics::{baxter_urdf, description_dir, Baxter, Chain, Side};
use nalgebra::{Isometry3, Matrix3, Vector3};

fn baxter() -> Baxter {
    Baxter::load(&baxter_urdf(&description_dir())).unwrap_or_else(|e| panic!("{e}"))
}

/// A small deterministic generator (SplitMix64): uniform in [0, 1).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }

    /// A configuration within `chain`'s limits; a quarter of the joints exactly
    /// at a limit (the boundary).
    fn config(&mut self, chain: &Chain) -> Vec<f64> {
        chain
            .variables()
            .map(|j| match (self.next() * 8.0) as u32 {
                0 => j.lower,
                1 => j.upper,
                _ => j.lower + (j.upper - j.lower) * self.next(),
            })
            .collect()
    }
}

/// The oracle's poses of `links` at joint values `joints`.
struct Oracle {
    child: std::process::Child,
    out: BufReader<std::process::ChildStdout>,
}

impl Oracle {
    fn start() -> Self {
        let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/outsider/baxter_fk.py");
        let mut child = Command::new("python3")
            .arg(script)
            .arg("--urdf")
            .arg(baxter_urdf(&description_dir()))
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .spawn()
            .expect("python3 runs the oracle");
        let out = BufReader::new(child.stdout.take().unwrap());
        Self { child, out }
    }

    fn poses(&mut self, joints: &[(&str, f64)], links: &[&str]) -> Vec<Isometry3<f64>> {
        let req = serde_json::json!({
            "joints": joints.iter().map(|(n, q)| (n.to_string(), serde_json::json!(q))).collect::<serde_json::Map<_, _>>(),
            "links": links,
        });
        let stdin = self.child.stdin.as_mut().unwrap();
        writeln!(stdin, "{req}").unwrap();
        stdin.flush().unwrap();
        let mut line = String::new();
        self.out.read_line(&mut line).unwrap();
        let v: serde_json::Value = serde_json::from_str(&line).unwrap_or_else(|e| panic!("{e}: {line:?}"));
        links
            .iter()
            .map(|l| {
                let p = &v["links"][l];
                let f = |x: &serde_json::Value| x.as_f64().unwrap();
                let t = Vector3::new(f(&p["position"][0]), f(&p["position"][1]), f(&p["position"][2]));
                let r = Matrix3::from_fn(|i, j| f(&p["rotation"][i][j]));
                let rot = nalgebra::Rotation3::from_matrix_unchecked(r);
                Isometry3::from_parts(t.into(), nalgebra::UnitQuaternion::from_rotation_matrix(&rot))
            })
            .collect()
    }
}

impl Drop for Oracle {
    fn drop(&mut self) {
        drop(self.child.stdin.take());
        let _ = self.child.wait();
    }
}

/// Distance between two poses: metres, degrees.
fn apart(a: &Isometry3<f64>, b: &Isometry3<f64>) -> (f64, f64) {
    let e = ik::pose_error(a, b);
    (e.fixed_rows::<3>(0).norm(), e.fixed_rows::<3>(3).norm().to_degrees())
}

#[test]
#[ignore = "needs Baxter's URDF: python3 tools/fetch-robot.py (CI runs these with --ignored)"]
fn every_link_frame_matches_the_independent_oracle_at_random_configurations() {
    let b = baxter();
    let mut oracle = Oracle::start();
    let mut rng = Rng(32);
    for side in Side::BOTH {
        let chain = b.arm(side);
        assert_eq!(chain.dof(), 7, "{side:?}: {:?}", chain.names());
        for _ in 0..200 {
            let q = rng.config(chain);
            let frames = chain.frames(&q);
            let links: Vec<&str> = frames.iter().map(|f| f.0).collect();
            let joints: Vec<(&str, f64)> = chain.names().into_iter().zip(q.iter().copied()).collect();
            let theirs = oracle.poses(&joints, &links);
            for ((link, ours), theirs) in frames.iter().zip(&theirs) {
                let (dp, da) = apart(ours, theirs);
                assert!(dp < 1e-9 && da < 1e-7, "{side:?} {link} at {q:?}: {dp} m, {da}° apart");
            }
        }
    }
}

#[test]
#[ignore = "needs Baxter's URDF: python3 tools/fetch-robot.py (CI runs these with --ignored)"]
fn the_arms_mount_where_the_cell_says_and_mirror_each_other() {
    let b = baxter();
    // The cell's arm bases (config/cells/baxter.toml): the mounts projected onto the table.
    for (side, y) in [(Side::Left, 0.219645), (Side::Right, -0.219645)] {
        let mount = b.arm(side).frames(&[0.0; 7])[1];
        assert_eq!(mount.0, format!("{}_arm_mount", side.prefix()));
        let p = mount.1.translation.vector;
        assert!((p - Vector3::new(0.024645, y, 0.118588)).norm() < 1e-12, "{p}");
    }
    // Mirrored in the xz-plane: s0, e0, w0, w2 turn the other way, s1, e1, w1 the same.
    let sign = [-1.0, 1.0, -1.0, 1.0, -1.0, 1.0, -1.0];
    let m = Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, 1.0));
    let mut rng = Rng(7);
    for _ in 0..200 {
        let q = rng.config(&b.left);
        let mirrored: Vec<f64> = q.iter().zip(sign).map(|(a, s)| a * s).collect();
        let l = b.left.fk(&q);
        let r = b.right.fk(&mirrored);
        // The URDF writes π/2 as 1.57079632679: the arms mirror each other to about 1e-11 m.
        let lp = m * l.translation.vector;
        assert!(
            (lp - r.translation.vector).norm() < 1e-9,
            "{q:?}: {lp} vs {}",
            r.translation.vector
        );
        let lr = m * l.rotation.to_rotation_matrix().matrix() * m;
        let rr = r.rotation.to_rotation_matrix().into_inner();
        assert!((lr - rr).norm() < 1e-9, "{q:?}");
    }
}

/// FK(IK(x)) = x within the solver's tolerance (10 µm, 10 µrad; the planner
/// needs 0.1 mm and 0.1°) on random reachable targets — poses of random
/// configurations with k = 0…3 joints exactly at a limit — solved from the
/// middle of the joint ranges, never outside the joint limits. A local method
/// with restarts misses a few (measured: 10 of 800, most with joints at their
/// limits, where the pose is at the edge of the workspace and its solutions
/// are few): at least 99 % of those with at most one joint at a limit and
/// 97 % of the others are solved, and every miss is answered `Unreached`,
/// never with angles that miss the pose.
#[test]
#[ignore = "needs Baxter's URDF: python3 tools/fetch-robot.py (CI runs these with --ignored)"]
fn inverse_kinematics_round_trips_on_random_reachable_targets_within_the_limits() {
    let b = baxter();
    let o = Options::default();
    let mut rng = Rng(11);
    let mut failed = Vec::new();
    let mut tried = [0usize; 4];
    let mut missed = [0usize; 4];
    for side in Side::BOTH {
        let chain = b.arm(side);
        let mid = chain.middle();
        for n in 0..400 {
            let at_limit = n % 4;
            let mut q: Vec<f64> = chain
                .variables()
                .map(|j| j.lower + (j.upper - j.lower) * rng.next())
                .collect();
            // `at_limit` distinct joints put exactly at one of their limits.
            let mut joints: Vec<usize> = (0..q.len()).collect();
            for k in 0..at_limit {
                let pick = k + (rng.next() * (q.len() - k) as f64) as usize;
                joints.swap(k, pick);
                let j = chain.variables().nth(joints[k]).unwrap();
                q[joints[k]] = if rng.next() < 0.5 { j.lower } else { j.upper };
            }
            tried[at_limit] += 1;
            let target = chain.fk(&q);
            match ik::solve(chain, &target, &mid, &o) {
                Ok(sol) => {
                    assert!(chain.within_limits(&sol), "{side:?}: {sol:?} outside the limits");
                    let (dp, da) = apart(&chain.fk(&sol), &target);
                    assert!(dp <= 1e-4 && da <= 0.1, "{side:?}: {dp} m, {da}° from the target");
                }
                Err(e) => {
                    missed[at_limit] += 1;
                    failed.push(format!("{side:?} ({at_limit} at a limit) {q:?}: {e}"));
                }
            }
        }
    }
    eprintln!("tried {tried:?}, missed {missed:?} (by joints at a limit: 0, 1, 2, 3)");
    let inner = (tried[0] + tried[1], missed[0] + missed[1]);
    let edge = (tried[2] + tried[3], missed[2] + missed[3]);
    assert!(
        inner.1 * 100 <= inner.0 && edge.1 * 100 <= 3 * edge.0,
        "missed {missed:?} of {tried:?}:\n{}",
        failed.join("\n")
    );
}

/// Grasps the planner asks for: the gripper pointing down at table height.
/// A target no configuration within the limits reaches is answered
/// `Unreached`, never a solution that misses it.
#[test]
#[ignore = "needs Baxter's URDF: python3 tools/fetch-robot.py (CI runs these with --ignored)"]
fn gripper_down_grasps_are_solved_or_refused_never_missed() {
    let b = baxter();
    let o = Options::default();
    let (mut solved, mut refused) = (0, 0);
    for side in Side::BOTH {
        let chain = b.arm(side);
        let mid = chain.middle();
        for x in [0.4, 0.6, 0.8, 1.0, 1.4] {
            for y in [-0.6, -0.3, 0.0, 0.3, 0.6] {
                let target = gripper_down([x, y, -0.1], 0.0);
                match ik::solve(chain, &target, &mid, &o) {
                    Ok(sol) => {
                        solved += 1;
                        assert!(chain.within_limits(&sol));
                        let (dp, da) = apart(&chain.fk(&sol), &target);
                        assert!(dp <= 1e-4 && da <= 0.1, "{side:?} ({x}, {y}): {dp} m, {da}°");
                    }
                    Err(e) => {
                        refused += 1;
                        assert!(e.position_m > o.position_tol || e.angle_deg.to_radians() > o.angle_tol);
                    }
                }
            }
        }
    }
    // 1.4 m ahead is beyond the arm's 1.21 m reach: refused; the near middle is reached.
    assert!(solved > 0 && refused > 0, "solved {solved}, refused {refused}");
}

/// The reach bound holds: no configuration's gripper leaves its sphere.
#[test]
#[ignore = "needs Baxter's URDF: python3 tools/fetch-robot.py (CI runs these with --ignored)"]
fn no_configuration_reaches_beyond_the_reach_bound() {
    let b = baxter();
    let mut rng = Rng(5);
    for side in Side::BOTH {
        let chain = b.arm(side);
        let (centre, radius) = chain.reach_bound();
        let mut farthest = 0.0f64;
        for _ in 0..20_000 {
            let q = rng.config(chain);
            farthest = farthest.max((chain.fk(&q).translation.vector - centre).norm());
        }
        assert!(farthest <= radius, "{side:?}: {farthest} > {radius}");
        // Not vacuous: stretched-out configurations come within 5 % of it.
        assert!(farthest > 0.95 * radius, "{side:?}: {farthest} of {radius}");
    }
}

/// The reachability map against exact IK: at random cells (points of the
/// table and yaws on the map's grid), a cell the map calls reachable is solved
/// by exact IK from the middle of the ranges; one it calls unreachable may be
/// reached by exact IK (the map is conservative) in at most 1 in 20 cells.
#[test]
#[ignore = "needs Baxter's URDF: python3 tools/fetch-robot.py (CI runs these with --ignored)"]
fn the_reachability_map_agrees_with_exact_inverse_kinematics() {
    use artic_kinematics::reach::ReachMap;
    let b = baxter();
    let o = Options::default();
    let chain = &b.left;
    // A coarse map of the cell's table at z = -0.1 m (10 cm, 3 yaws) to keep the test short.
    let map = ReachMap::build(
        chain,
        [0.1, -0.8],
        [1.1, 0.8],
        -0.1,
        0.1,
        3,
        &artic_kinematics::reach::MAP_OPTIONS,
    );
    let (some, all) = map.shares();
    assert!(some > 0.2 && some < 0.9, "reachable somewhere at some yaw: {some}");
    assert!(all <= some);
    assert!(
        map.solves < map.nx * map.ny * map.yaws,
        "the reach bound decided no point"
    );
    let mid = chain.middle();
    let mut rng = Rng(3);
    let (mut disagree, mut missed) = (Vec::new(), Vec::new());
    for _ in 0..200 {
        let (ix, iy, k) = (
            (rng.next() * map.nx as f64) as usize,
            (rng.next() * map.ny as f64) as usize,
            (rng.next() * map.yaws as f64) as usize,
        );
        let p = [
            map.origin[0] + ix as f64 * map.step,
            map.origin[1] + iy as f64 * map.step,
            map.z,
        ];
        let yaw = k as f64 * std::f64::consts::PI / map.yaws as f64;
        let exact = ik::solve(chain, &gripper_down(p, yaw), &mid, &o).is_ok();
        match (map.at(ix, iy, k), exact) {
            (true, false) => disagree.push(format!("{p:?} yaw {yaw:.2}: the map reaches it, exact IK does not")),
            (false, true) => missed.push(format!("{p:?} yaw {yaw:.2}")),
            _ => {}
        }
    }
    assert!(disagree.is_empty(), "{}", disagree.join("\n"));
    assert!(
        missed.len() * 20 <= 200,
        "the map misses {} of 200: {missed:?}",
        missed.len()
    );
    eprintln!("the map missed {} of 200 random cells exact IK reaches", missed.len());
}

/// A turn's arc: the gripper pointing down, carried 90° about a pivot on the
/// table with its yaw turning along, sampled every degree: solved as one
/// continuous joint path (each pose from the previous one), every pose within
/// 0.1 mm and 0.1°; an arc that leaves the arm's reach breaks, at the pose
/// where it does.
#[test]
#[ignore = "needs Baxter's URDF: python3 tools/fetch-robot.py (CI runs these with --ignored)"]
fn a_turn_is_followed_by_a_continuous_joint_path_or_broken_where_it_leaves_reach() {
    let b = baxter();
    let o = Options::default();
    let chain = &b.left;
    let mid = chain.middle();
    let arc = |pivot: [f64; 2], r: f64, from_deg: f64, z: f64| -> Vec<Isometry3<f64>> {
        (0..=90)
            .map(|d| {
                let a = (from_deg + f64::from(d)).to_radians();
                gripper_down([pivot[0] + r * a.cos(), pivot[1] + r * a.sin(), z], a)
            })
            .collect()
    };
    // In front of the left arm, a 10 cm radius: reachable all along.
    let poses = arc([0.7, 0.3], 0.1, 0.0, -0.1);
    let path = ik::follow(chain, &poses, &mid, 0.2, &o).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(path.len(), poses.len());
    for (q, pose) in path.iter().zip(&poses) {
        assert!(chain.within_limits(q));
        let (dp, da) = apart(&chain.fk(q), pose);
        assert!(dp <= 1e-4 && da <= 0.1, "{dp} m, {da}°");
    }
    // An arc from the same start (0.7, 0.3) about a pivot 0.8 m to the right,
    // out to (1.5, -0.5): beyond the reach bound at its end, so it breaks — not
    // at its start, and before it leaves the bound.
    let (centre, radius) = chain.reach_bound();
    let far: Vec<Isometry3<f64>> = (0..=90)
        .map(|d| {
            let a = f64::from(90 - d).to_radians();
            gripper_down([0.7 + 0.8 * a.cos(), -0.5 + 0.8 * a.sin(), -0.1], a)
        })
        .collect();
    assert!((far[90].translation.vector - centre).norm() > radius);
    match ik::follow(chain, &far, &mid, 0.2, &o) {
        Ok(_) => panic!("an arc to {:?} was followed", far[90].translation.vector),
        Err(e) => {
            assert!(e.at > 0, "{e}");
            assert!((far[e.at - 1].translation.vector - centre).norm() <= radius, "{e}");
        }
    }
}

fn srdf_pairs() -> std::collections::HashSet<(String, String)> {
    let path = description_dir().join("baxter_description/srdf/baxter_manipulation.srdf");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    artic_kinematics::bodies::disabled_pairs(&text)
}

/// The arms' bodies: every arm link of the chain has its capsule; at random
/// configurations each capsule pair's distance is that of an independent
/// search (a ternary search along one axis, the exact point–segment distance
/// to the other) less the radii, and the arms' least distance is at most the
/// least over the capsule pairs the SRDF does not skip.
#[test]
#[ignore = "needs Baxter's URDF: python3 tools/fetch-robot.py (CI runs these with --ignored)"]
fn arm_bodies_are_the_urdf_primitives_and_their_distance_is_the_closed_form() {
    use artic_kinematics::bodies::{arms_apart, Primitive};
    let b = baxter();
    let skip = srdf_pairs();
    assert!(skip.len() >= 2 * 398 - 10, "{} pairs", skip.len());
    for side in Side::BOTH {
        let links: std::collections::HashSet<&str> = b.bodies(side).bodies.iter().map(|x| x.link.as_str()).collect();
        for l in [
            "upper_shoulder",
            "lower_shoulder",
            "upper_elbow",
            "lower_elbow",
            "upper_forearm",
            "lower_forearm",
            "wrist",
            "hand_link",
        ] {
            assert!(
                links.contains(format!("{}_{l}", side.prefix()).as_str()),
                "{side:?} {l}: {links:?}"
            );
        }
    }
    let mut rng = Rng(21);
    let (mut pairs_checked, mut worst) = (0, 0.0f64);
    for _ in 0..100 {
        let (ql, qr) = (rng.config(&b.left), rng.config(&b.right));
        let (pl, pr) = (b.left_bodies.placed(&b.left, &ql), b.right_bodies.placed(&b.right, &qr));
        let mut least = f64::INFINITY;
        for (tl, bl) in &pl {
            for (tr, br) in &pr {
                let (
                    Primitive::Capsule {
                        half_length: hl,
                        radius: rl,
                    },
                    Primitive::Capsule {
                        half_length: hr,
                        radius: rr,
                    },
                ) = (&bl.shape, &br.shape)
                else {
                    continue;
                };
                let ends = |t: &Isometry3<f64>, h: f64| {
                    (
                        t * nalgebra::Point3::new(0.0, 0.0, -h),
                        t * nalgebra::Point3::new(0.0, 0.0, h),
                    )
                };
                let (a0, a1) = ends(tl, *hl);
                let (b0, b1) = ends(tr, *hr);
                let axes = artic_kinematics::bodies::segment_distance(a0.coords, a1.coords, b0.coords, b1.coords);
                // The closed form against a search: the distance from a point moving
                // along one segment to the other segment is convex in its parameter, so
                // a ternary search finds the least (point-to-segment distance exact).
                let to_b = |u: f64| {
                    let p = a0.coords + (a1.coords - a0.coords) * u;
                    let d = b1.coords - b0.coords;
                    let t = ((p - b0.coords).dot(&d) / d.dot(&d)).clamp(0.0, 1.0);
                    (p - (b0.coords + d * t)).norm()
                };
                let (mut lo, mut hi) = (0.0f64, 1.0f64);
                for _ in 0..200 {
                    let (m1, m2) = (lo + (hi - lo) / 3.0, hi - (hi - lo) / 3.0);
                    if to_b(m1) <= to_b(m2) {
                        hi = m2;
                    } else {
                        lo = m1;
                    }
                }
                let searched = to_b((lo + hi) / 2.0);
                assert!((searched - axes).abs() < 1e-9, "search {searched}, closed form {axes}");
                let want = (axes - rl - rr).max(0.0);
                let got = artic_kinematics::bodies::distance((tl, &bl.shape), (tr, &br.shape));
                assert!(
                    (got - want).abs() < 1e-9,
                    "{} – {}: {got}, searched {want}",
                    bl.link,
                    br.link
                );
                // parry's own answer for the same pair, for the record (docs/arm-model.md).
                let p = artic_kinematics::bodies::parry_distance((tl, &bl.shape), (tr, &br.shape));
                worst = worst.max((p - want).abs());
                pairs_checked += 1;
                if !skip.contains(&(bl.link.clone(), br.link.clone())) {
                    least = least.min(want);
                }
            }
        }
        let (d, _) = arms_apart((&b.left, &b.left_bodies, &ql), (&b.right, &b.right_bodies, &qr), &skip);
        // The least over all primitives (boxes of the fingers too) is at most the capsules' least.
        assert!(d <= least + 1e-9, "{d} > {least}");
    }
    assert!(pairs_checked > 1000, "{pairs_checked}");
    eprintln!("{pairs_checked} capsule pairs: parry3d's distance up to {worst:.2e} m from the searched one");
}

/// Both grippers sent down to the same point collide (distance 0); grippers
/// 40 cm apart in front of the robot, solved from Rethink's neutral pose
/// (elbows out), do not — solved from the middle of the joint ranges, the
/// elbows meet (which solution IK picks decides whether the arms collide).
#[test]
#[ignore = "needs Baxter's URDF: python3 tools/fetch-robot.py (CI runs these with --ignored)"]
fn grippers_at_one_point_collide_and_apart_they_do_not() {
    use artic_kinematics::bodies::arms_apart;
    let b = baxter();
    let skip = srdf_pairs();
    let o = Options::default();
    let solve = |c: &Chain, p: [f64; 3]| ik::solve(c, &gripper_down(p, 0.0), &c.middle(), &o).unwrap();
    let (ql, qr) = (solve(&b.left, [0.7, 0.0, -0.1]), solve(&b.right, [0.7, 0.0, -0.1]));
    let (d, pair) = arms_apart((&b.left, &b.left_bodies, &ql), (&b.right, &b.right_bodies, &qr), &skip);
    assert_eq!(d, 0.0, "{pair:?}");
    let (ql, qr) = (solve(&b.left, [0.7, 0.2, -0.1]), solve(&b.right, [0.7, -0.2, -0.1]));
    let (d, pair) = arms_apart((&b.left, &b.left_bodies, &ql), (&b.right, &b.right_bodies, &qr), &skip);
    eprintln!("from the middle of the ranges: {d} m between {pair:?}");
    // Rethink's neutral pose, both arms.
    let from = |c: &Chain, p: [f64; 3]| ik::solve(c, &gripper_down(p, 0.0), &NEUTRAL, &o).unwrap();
    let (ql, qr) = (from(&b.left, [0.7, 0.2, -0.1]), from(&b.right, [0.7, -0.2, -0.1]));
    let (d, pair) = arms_apart((&b.left, &b.left_bodies, &ql), (&b.right, &b.right_bodies, &qr), &skip);
    assert!(d > 0.05, "{d} between {pair:?}");
}

/// The action of the validation scenario's shape: a link of `length` along +y
/// from the joint at (0.7, 0.1) turned by +90° about it by the left arm, the
/// link on the other side (along −y) held by the right arm; grasps where
/// docs/geometry.md puts them (the turned link's middle, the held link 5 cm
/// from the joint), the grippers' yaws along the links.
fn turn_about(length: f64) -> artic_kinematics::motion::Turn {
    use artic_kinematics::motion::{Grasp, Turn};
    let pivot = [0.7, 0.1];
    Turn {
        turn: Grasp {
            side: Side::Left,
            point: [pivot[0], pivot[1] + length / 2.0],
            yaw: std::f64::consts::FRAC_PI_2,
        },
        hold: Some(Grasp {
            side: Side::Right,
            point: [pivot[0], pivot[1] - 0.05_f64.min(length / 2.0)],
            yaw: std::f64::consts::FRAC_PI_2,
        }),
        pivot,
        delta: std::f64::consts::FRAC_PI_2,
    }
}

#[test]
#[ignore = "needs Baxter's URDF: python3 tools/fetch-robot.py (CI runs these with --ignored)"]
fn an_action_becomes_continuous_joint_trajectories_within_the_limits() {
    use artic_kinematics::motion::{self, ArmStep, Phase, Settings};
    let b = baxter();
    let s = Settings::at(-0.1);
    let t = turn_about(0.2);
    let m = motion::plan(&b, &t, [&NEUTRAL, &NEUTRAL], &s).unwrap_or_else(|e| panic!("{e}"));
    let phases: Vec<Phase> = m.phases.iter().map(|p| p.phase).collect();
    assert_eq!(
        phases,
        [
            Phase::Approach,
            Phase::Descend,
            Phase::Close,
            Phase::Turn,
            Phase::Open,
            Phase::Retreat
        ]
    );
    for side in Side::BOTH {
        let chain = b.arm(side);
        let limits = s.limits(chain);
        // The arm's joint path phase by phase: continuous, within the limits.
        let mut at = NEUTRAL.to_vec();
        for p in &m.phases {
            match (p.arm(side), p.phase) {
                (ArmStep::Gripper { close }, ph) => assert_eq!(*close, ph == Phase::Close, "{side:?} {ph:?}"),
                (ArmStep::Still, ph) => assert!(side == Side::Right && ph == Phase::Turn, "{side:?} still in {ph:?}"),
                (ArmStep::Move { trajectory }, ph) => {
                    let path = trajectory.waypoints();
                    assert_eq!(path[0], at, "{side:?} {ph:?} starts where the arm is");
                    for w in path.windows(2) {
                        let jump = w[0].iter().zip(&w[1]).map(|(a, c)| (a - c).abs()).fold(0.0, f64::max);
                        let bound = if ph == Phase::Approach { s.free_step } else { s.max_jump };
                        assert!(jump <= bound + 1e-12, "{side:?} {ph:?}: a joint turns {jump} rad");
                    }
                    assert!(path.iter().all(|q| chain.within_limits(q)), "{side:?} {ph:?}");
                    // The trajectory: from the path's start to its end, within the scaled limits.
                    let steps = 400;
                    for i in 0..=steps {
                        let (q, qd) = trajectory.sample(trajectory.duration() * f64::from(i) / f64::from(steps));
                        assert!(chain.within_limits(&q), "{side:?} {ph:?}: {q:?}");
                        for (v, lim) in qd.iter().zip(&limits.velocity) {
                            assert!(v.abs() <= lim * (1.0 + 1e-9), "{side:?} {ph:?}: {v} rad/s over {lim}");
                        }
                    }
                    assert_eq!(&trajectory.sample(trajectory.duration()).0, path.last().unwrap());
                    at = path.last().unwrap().clone();
                }
            }
        }
        assert_eq!(
            m.end[match side {
                Side::Left => 0,
                Side::Right => 1,
            }],
            at
        );
    }
    // The poses: the grasps at the bottom of the descents, the arc's end
    // turned by the action (position, and yaw modulo the gripper's half turn).
    let descend = |side: Side| match m.phases[1].arm(side) {
        ArmStep::Move { trajectory } => trajectory.waypoints().last().unwrap().clone(),
        other => panic!("{other:?}"),
    };
    let grasp = |chain: &Chain, q: &[f64], p: [f64; 2], yaw: f64| {
        let f = chain.fk(q);
        let yaws = [yaw, yaw + std::f64::consts::PI];
        let best = yaws
            .iter()
            .map(|&y| apart(&f, &gripper_down([p[0], p[1], s.grasp_z], y)))
            .fold((f64::INFINITY, f64::INFINITY), |a, c| {
                if c.0 + c.1 < a.0 + a.1 {
                    c
                } else {
                    a
                }
            });
        assert!(best.0 <= 1e-4 && best.1 <= 0.1, "{:?}: {best:?}", f.translation.vector);
    };
    let h = t.hold.unwrap();
    grasp(&b.left, &descend(Side::Left), t.turn.point, t.turn.yaw);
    grasp(&b.right, &descend(Side::Right), h.point, h.yaw);
    let turned = match m.phases[3].arm(Side::Left) {
        ArmStep::Move { trajectory } => trajectory.waypoints().last().unwrap().clone(),
        other => panic!("{other:?}"),
    };
    // (0.7, 0.2) a quarter turn about (0.7, 0.1): (0.6, 0.1).
    grasp(&b.left, &turned, [0.6, 0.1], t.turn.yaw + t.delta);
    // The retreat ends the clearance above.
    let top = b.left.fk(&m.end[0]).translation.vector;
    assert!(
        (top - Vector3::new(0.6, 0.1, s.grasp_z + s.clearance)).norm() <= 1e-4,
        "{top}"
    );
    // As the controllers take it (JSON, FollowJointTrajectory's field names):
    // the left arm's four moves and two gripper commands, the right arm's three
    // and two, each starting where the phases before it end.
    for (side, moves) in [(Side::Left, 4), (Side::Right, 3)] {
        let c = serde_json::to_value(m.commands(&b, side)).unwrap();
        let names: Vec<&str> = c["joint_names"]
            .as_array()
            .unwrap()
            .iter()
            .map(|n| n.as_str().unwrap())
            .collect();
        assert_eq!(names, b.arm(side).names());
        let kinds: Vec<&str> = c["commands"]
            .as_array()
            .unwrap()
            .iter()
            .map(|k| k["kind"].as_str().unwrap())
            .collect();
        assert_eq!(
            kinds.iter().filter(|k| **k == "trajectory").count(),
            moves,
            "{side:?}: {kinds:?}"
        );
        assert_eq!(
            kinds.iter().filter(|k| **k == "gripper").count(),
            2,
            "{side:?}: {kinds:?}"
        );
        let mut start = 0.0;
        for k in c["commands"].as_array().unwrap() {
            let phase = k["phase"].as_str().unwrap();
            let at = k["start"].as_f64().unwrap();
            let before: f64 = m
                .phases
                .iter()
                .take_while(|p| format!("{:?}", p.phase).to_lowercase() != phase)
                .map(|p| p.duration)
                .sum();
            assert!(
                (at - before).abs() < 1e-12 && at >= start,
                "{side:?} {phase}: {at} vs {before}"
            );
            start = at;
            if let Some(points) = k["points"].as_array() {
                let t: Vec<f64> = points.iter().map(|p| p["time_from_start"].as_f64().unwrap()).collect();
                assert!(t[0] == 0.0 && t.windows(2).all(|w| w[0] < w[1]), "{side:?} {phase}");
                assert!(points.iter().all(|p| p["positions"].as_array().unwrap().len() == 7));
            }
        }
    }
}

/// The case the physics trial found (issue 32): turning 10 cm links put
/// Baxter's forearms into each other. The arm model's check of that action
/// refuses it (the arms' bodies closer than the clearance), and a grasp
/// beyond the arm's reach has no motion. (20 cm links, which worked in the
/// physics trial, are refused too for now: the first IK solutions this
/// motion layer takes put the forearms together — docs/arm-model.md.)
#[test]
#[ignore = "needs Baxter's URDF: python3 tools/fetch-robot.py (CI runs these with --ignored)"]
fn the_arm_model_refuses_turning_10_cm_links_and_grasps_out_of_reach() {
    use artic_kinematics::motion::{ArmProblem, Model, MotionError, Settings};
    let b = baxter();
    let model = Model {
        baxter: &b,
        skip: srdf_pairs(),
        settings: Settings::at(-0.1),
        table_z: -0.115,
        arm_clearance: 0.01,
        table_clearance: 0.0,
        dt: 0.02,
    };
    match model.check(&turn_about(0.1), [&NEUTRAL, &NEUTRAL]) {
        Err(ArmProblem::ArmsClose(c, _)) => {
            eprintln!("10 cm links: {c:?}");
            assert!(c.distance < 0.01, "{c:?}");
        }
        other => panic!("10 cm links: {other:?}"),
    }
    eprintln!(
        "20 cm links: {:?}",
        model.check(&turn_about(0.2), [&NEUTRAL, &NEUTRAL]).err()
    );
    // The turned link's middle 1.6 m in front of the robot: no IK reaches it.
    let mut far = turn_about(0.2);
    far.turn.point = [1.6, 0.2];
    far.pivot = [1.6, 0.1];
    far.hold = None;
    match model.check(&far, [&NEUTRAL, &NEUTRAL]) {
        Err(ArmProblem::NoMotion(MotionError::Broken { side: Side::Left, .. })) => {}
        other => panic!("a grasp 1.6 m away: {other:?}"),
    }
}

/// The validation turn's arms stay over a table just below the grasp (the
/// grippers, at the object, left out from the descent on); a table 10 cm
/// above the grasps is found.
#[test]
#[ignore = "needs Baxter's URDF: python3 tools/fetch-robot.py (CI runs these with --ignored)"]
fn the_arm_bodies_stay_over_the_table_and_a_table_too_high_is_found() {
    use artic_kinematics::bodies::is_gripper;
    use artic_kinematics::motion::{self, Settings};
    let b = baxter();
    let s = Settings::at(-0.1);
    let m = motion::plan(&b, &turn_about(0.2), [&NEUTRAL, &NEUTRAL], &s).unwrap_or_else(|e| panic!("{e}"));
    // The fingertips' centre at the link's mid-height: a 3 cm link's top 1.5 cm above it.
    let table = s.grasp_z - 0.015;
    let low = m.lowest(&b, table, 0.02);
    eprintln!("table at {table} m: {low:?}");
    assert!(low.clearance > 0.0, "{low:?}");
    let high = m.lowest(&b, s.grasp_z + 0.1, 0.02);
    assert!(high.clearance < 0.0, "{high:?}");
    assert!(high.link.is_some(), "{high:?}");
    // From the descent on, the grippers are left out: what is lowest then is an arm link.
    assert!(
        !low.phase.at_grasp() || !is_gripper(low.link.as_deref().unwrap()),
        "{low:?}"
    );
}

#[test]
#[ignore = "needs Baxter's URDF: python3 tools/fetch-robot.py (CI runs these with --ignored)"]
fn a_reachability_map_is_built_once_and_read_back_under_its_key() {
    use artic_kinematics::reach::{Cache, MapSpec, ReachMap, MAP_OPTIONS};
    let b = baxter();
    let dir = std::env::temp_dir().join(format!("artic-reach-cache-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    // A coarse map (10 cm, 2 yaws) of the front of the table: quick to build.
    let spec = MapSpec {
        side: Side::Left,
        min: [0.4, -0.2],
        max: [0.9, 0.6],
        z: -0.1,
        step: 0.1,
        yaws: 2,
    };
    let (built, how) = ReachMap::cached(&dir, &b, &spec, &MAP_OPTIONS).unwrap();
    let Cache::Built(path) = how else { panic!("{how:?}") };
    assert_eq!(built, ReachMap::of(&b, &spec, &MAP_OPTIONS));
    assert!(built.reachable.iter().any(|&r| r) && !built.reachable.iter().all(|&r| r));
    let (read, how) = ReachMap::cached(&dir, &b, &spec, &MAP_OPTIONS).unwrap();
    assert_eq!(how, Cache::Read(path.clone()));
    assert_eq!(read, built);
    // Another height is another map, in another file.
    let lower = MapSpec { z: -0.2, ..spec };
    let (_, how) = ReachMap::cached(&dir, &b, &lower, &MAP_OPTIONS).unwrap();
    assert!(matches!(&how, Cache::Built(p) if *p != path), "{how:?}");
    // A damaged file is an error naming it, not silently rebuilt.
    let text = std::fs::read_to_string(&path).unwrap();
    std::fs::write(&path, &text[..text.len() - 3]).unwrap();
    let e = ReachMap::cached(&dir, &b, &spec, &MAP_OPTIONS).unwrap_err().to_string();
    assert!(
        e.contains(&path.display().to_string()) && e.contains("delete it"),
        "{e}"
    );
    // Every grid point's lookup is its cell, and it agrees with exact IK where it says reachable.
    for iy in 0..read.ny {
        for ix in 0..read.nx {
            for k in 0..read.yaws {
                let p = [spec.min[0] + ix as f64 * spec.step, spec.min[1] + iy as f64 * spec.step];
                let yaw = k as f64 * std::f64::consts::PI / read.yaws as f64;
                assert_eq!(read.lookup(p, yaw), read.at(ix, iy, k));
                if read.at(ix, iy, k) {
                    let pose = gripper_down([p[0], p[1], spec.z], yaw);
                    assert!(
                        ik::solve(&b.left, &pose, &b.left.middle(), &Options::default()).is_ok(),
                        "{p:?} {yaw}"
                    );
                }
            }
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
