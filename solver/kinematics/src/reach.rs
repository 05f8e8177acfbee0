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
//!
//! # The cache
//! A build takes seconds per arm, so [`ReachMap::cached`] keeps each map in a
//! file named by its key: a 64-bit FNV-1a digest of the URDF's text, the arm,
//! the grid (rectangle, height, step, yaws), the IK options and the file
//! format's version ([`MapSpec::key`]) — the build is deterministic, so one
//! key is one map. Another URDF or cell is another file; a file under the
//! right name that does not read back as that map is an error naming it (it
//! is never silently rebuilt over).

use std::path::{Path, PathBuf};

use nalgebra::Vector3;

use crate::ik::{self, gripper_down, Options};
use crate::{Baxter, Chain, ModelError, Side};

/// The IK options a map is built with: the default ones with 16 restarts.
pub const MAP_OPTIONS: Options = Options {
    restarts: 16,
    ..Options::DEFAULT
};

/// The first line of a map file: its format and version.
const FORMAT: &str = "artic reach map 1";

/// How [`ReachMap::cached`] got its map.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Cache {
    /// Read from this file.
    Read(PathBuf),
    /// Built, and saved in this file.
    Built(PathBuf),
    /// Built, but it could not be saved in this file, for this reason.
    NotSaved(PathBuf, String),
}

/// What a map is built from, besides the URDF and the IK options.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MapSpec {
    pub side: Side,
    /// The rectangle (x, y), metres, its height, the grid step and the yaws.
    pub min: [f64; 2],
    pub max: [f64; 2],
    pub z: f64,
    pub step: f64,
    pub yaws: usize,
}

/// FNV-1a, 64 bits.
pub(crate) fn fnv1a(bytes: &[u8], mut h: u64) -> u64 {
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// FNV-1a's offset basis: the digest of nothing.
pub(crate) const FNV_START: u64 = 0xcbf2_9ce4_8422_2325;

impl MapSpec {
    /// The cache key of this map of the URDF whose digest is `urdf` (see the module docs).
    pub fn key(&self, urdf: u64, o: &Options) -> u64 {
        let mut h = fnv1a(FORMAT.as_bytes(), urdf);
        h = fnv1a(self.side.prefix().as_bytes(), h);
        let numbers = [
            self.min[0],
            self.min[1],
            self.max[0],
            self.max[1],
            self.z,
            self.step,
            o.position_tol,
            o.angle_tol,
            o.damping,
            o.max_step,
        ];
        for v in numbers {
            h = fnv1a(&v.to_bits().to_le_bytes(), h);
        }
        for n in [self.yaws, o.max_iterations, o.restarts] {
            h = fnv1a(&(n as u64).to_le_bytes(), h);
        }
        h
    }
}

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

    /// The map of `spec`'s arm of `baxter`.
    pub fn of(baxter: &Baxter, spec: &MapSpec, o: &Options) -> Self {
        Self::build(
            baxter.arm(spec.side),
            spec.min,
            spec.max,
            spec.z,
            spec.step,
            spec.yaws,
            o,
        )
    }

    /// Is the gripper pointing down at `p` (x, y) with `yaw` reachable by the
    /// map's nearest cell (nearest grid point, nearest yaw modulo a half
    /// turn)? `false` off the grid (more than half a step outside it).
    pub fn lookup(&self, p: [f64; 2], yaw: f64) -> bool {
        let cell = |v: f64, o: f64, n: usize| {
            let i = ((v - o) / self.step).round();
            (i >= 0.0 && i < n as f64).then_some(i as usize)
        };
        let (Some(ix), Some(iy)) = (cell(p[0], self.origin[0], self.nx), cell(p[1], self.origin[1], self.ny)) else {
            return false;
        };
        let half = std::f64::consts::PI;
        let k = (yaw.rem_euclid(half) / half * self.yaws as f64).round() as usize % self.yaws;
        self.at(ix, iy, k)
    }

    /// The map as text (see [`ReachMap::from_text`]), under `key`.
    pub fn to_text(&self, key: u64, side: Side) -> String {
        let mut bits = String::with_capacity(self.reachable.len() / 4 + 1);
        for chunk in self.reachable.chunks(4) {
            let nibble = chunk
                .iter()
                .enumerate()
                .fold(0u32, |a, (i, &r)| a | (u32::from(r) << i));
            bits.push(char::from_digit(nibble, 16).expect("a nibble"));
        }
        format!(
            "{FORMAT}\nkey {key:016x}\nside {}\norigin {:?} {:?}\nstep {:?}\nz {:?}\ngrid {} {} {}\nsolves {}\nbits {bits}\n",
            side.prefix(),
            self.origin[0],
            self.origin[1],
            self.step,
            self.z,
            self.nx,
            self.ny,
            self.yaws,
            self.solves
        )
    }

    /// A map written by [`ReachMap::to_text`], with its key.
    pub fn from_text(text: &str) -> Result<(u64, Self), String> {
        let mut lines = text.lines();
        if lines.next() != Some(FORMAT) {
            return Err(format!("the first line is not {FORMAT:?}"));
        }
        fn one<T: std::str::FromStr>(name: &str, w: &[&str], i: usize) -> Result<T, String> {
            w.get(i)
                .and_then(|v| v.parse().ok())
                .ok_or_else(|| format!("`{name}`: value {} missing or unreadable", i + 1))
        }
        fn field<'a>(lines: &mut std::str::Lines<'a>, name: &str) -> Result<Vec<&'a str>, String> {
            let line = lines.next().ok_or_else(|| format!("no line `{name}`"))?;
            let mut words = line.split_whitespace();
            if words.next() != Some(name) {
                return Err(format!("expected `{name} …`, found {line:?}"));
            }
            Ok(words.collect())
        }
        let mut field = |name: &str| field(&mut lines, name);
        let key = field("key")?;
        let key = u64::from_str_radix(key.first().copied().unwrap_or(""), 16).map_err(|e| format!("`key`: {e}"))?;
        field("side")?;
        let origin = field("origin")?;
        let step = field("step")?;
        let z = field("z")?;
        let grid = field("grid")?;
        let solves = field("solves")?;
        let bits = field("bits")?;
        let (nx, ny, yaws): (usize, usize, usize) =
            (one("grid", &grid, 0)?, one("grid", &grid, 1)?, one("grid", &grid, 2)?);
        let cells = nx * ny * yaws;
        let hex = bits.first().copied().unwrap_or("");
        if hex.len() != cells.div_ceil(4) {
            return Err(format!("`bits`: {} hex digits for {cells} cells", hex.len()));
        }
        let mut reachable = Vec::with_capacity(cells);
        for c in hex.chars() {
            let nibble = c
                .to_digit(16)
                .ok_or_else(|| format!("`bits`: {c:?} is not a hex digit"))?;
            for i in 0..4 {
                if reachable.len() < cells {
                    reachable.push((nibble >> i) & 1 == 1);
                }
            }
        }
        Ok((
            key,
            Self {
                origin: [one("origin", &origin, 0)?, one("origin", &origin, 1)?],
                step: one("step", &step, 0)?,
                z: one("z", &z, 0)?,
                nx,
                ny,
                yaws,
                reachable,
                solves: one("solves", &solves, 0)?,
            },
        ))
    }

    /// The map of `spec` from the cache directory `dir`, built and saved there
    /// when it is not yet (see the module docs), and how it was obtained.
    pub fn cached(dir: &Path, baxter: &Baxter, spec: &MapSpec, o: &Options) -> Result<(Self, Cache), ModelError> {
        let key = spec.key(baxter.digest, o);
        let path = dir.join(format!("reach-{}-{key:016x}.map", spec.side.prefix()));
        let shown = path.display().to_string();
        match std::fs::read_to_string(&path) {
            Ok(text) => {
                let invalid = |message: String| ModelError::Invalid {
                    path: shown.clone(),
                    message: format!("{message} (a damaged reachability map: delete it to rebuild)"),
                };
                let (found, map) = Self::from_text(&text).map_err(invalid)?;
                if found != key {
                    return Err(invalid(format!("its key is {found:016x}, its name says {key:016x}")));
                }
                Ok((map, Cache::Read(path)))
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                let map = Self::of(baxter, spec, o);
                let saved = std::fs::create_dir_all(dir).and_then(|()| {
                    // Written whole, then renamed: a reader never sees half a map.
                    let tmp = dir.join(format!(".reach-{key:016x}.{}.tmp", std::process::id()));
                    std::fs::write(&tmp, map.to_text(key, spec.side))?;
                    std::fs::rename(&tmp, &path)
                });
                let how = match saved {
                    Ok(()) => Cache::Built(path),
                    Err(e) => Cache::NotSaved(path, e.to_string()),
                };
                Ok((map, how))
            }
            Err(e) => Err(ModelError::Invalid {
                path: shown,
                message: e.to_string(),
            }),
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A map with a pattern in its bits (not a multiple of 4 cells).
    fn pattern() -> ReachMap {
        let (nx, ny, yaws) = (3, 2, 3);
        ReachMap {
            origin: [0.1, -0.8],
            step: 0.02,
            z: -0.1,
            nx,
            ny,
            yaws,
            reachable: (0..nx * ny * yaws).map(|i| i % 3 == 0 || i == 17).collect(),
            solves: 17,
        }
    }

    #[test]
    fn a_map_reads_back_as_written() {
        let m = pattern();
        let text = m.to_text(0xdead_beef, Side::Right);
        assert_eq!(ReachMap::from_text(&text), Ok((0xdead_beef, m.clone())));
        // Damaged: a digit too few, a wrong digit, a wrong first line.
        let bits = text.lines().find(|l| l.starts_with("bits ")).unwrap();
        let cut = text.replace(bits, &bits[..bits.len() - 1]);
        assert!(ReachMap::from_text(&cut).unwrap_err().contains("hex digits"));
        let wrong = text.replace(bits, &format!("{}g", &bits[..bits.len() - 1]));
        assert!(ReachMap::from_text(&wrong).unwrap_err().contains("not a hex digit"));
        assert!(ReachMap::from_text(&text.replace("map 1", "map 0")).is_err());
    }

    #[test]
    fn lookup_takes_the_nearest_cell() {
        let m = pattern();
        // Cell (ix 1, iy 1, k 2): index (1·3 + 1)·3 + 2 = 14 → 14 % 3 ≠ 0: unreachable; k 1 → 13: no; k 0 → 12: yes.
        assert!(m.lookup([0.12, -0.78], 0.0));
        assert!(!m.lookup([0.12, -0.78], 2.0 * std::f64::consts::PI / 3.0));
        // Yaw modulo a half turn, and just under half a yaw step rounds down.
        assert!(m.lookup([0.12, -0.78], std::f64::consts::PI));
        assert!(m.lookup([0.12 + 0.0099, -0.78 - 0.0099], std::f64::consts::PI / 6.0 - 1e-9));
        // Off the grid by more than half a step: no.
        assert!(!m.lookup([0.1 - 0.0101, -0.8], 0.0));
        assert!(m.lookup([0.1 - 0.0099, -0.8], 0.0));
        assert!(!m.lookup([0.1 + 3.0 * 0.02, -0.8], 0.0));
    }

    #[test]
    fn keys_differ_with_what_the_map_is_built_from() {
        let spec = MapSpec {
            side: Side::Left,
            min: [0.1, -0.8],
            max: [1.1, 0.8],
            z: -0.1,
            step: 0.02,
            yaws: 6,
        };
        let o = MAP_OPTIONS;
        let k = spec.key(1, &o);
        assert_eq!(k, spec.key(1, &o));
        assert_ne!(k, spec.key(2, &o), "another URDF");
        assert_ne!(
            k,
            MapSpec {
                side: Side::Right,
                ..spec
            }
            .key(1, &o)
        );
        assert_ne!(
            k,
            MapSpec {
                z: -0.1 + 1e-12,
                ..spec
            }
            .key(1, &o)
        );
        assert_ne!(k, MapSpec { yaws: 7, ..spec }.key(1, &o));
        assert_ne!(k, spec.key(1, &Options { restarts: 17, ..o }));
    }
}
