//! An action's arm motion, timed (issue 32 §3): the validation scenario's turn
//! (a link along +y from the joint at (0.7, 0.1), turned +90° by the left arm,
//! the other side held by the right arm) for links of 10, 20 and 40 cm, from
//! Rethink's neutral pose — how long `motion::plan` takes, how long the
//! motion's phases last, and how close the arms' bodies come; then a
//! reachability map's cache (build, then read).
//!
//!     cargo run --release -p artic-kinematics --example motion
//!
//! Needs Baxter's description (`python3 tools/fetch-robot.py`).

use std::time::Instant;

use artic_kinematics::bodies::disabled_pairs;
use artic_kinematics::motion::{self, Grasp, Settings, Turn};
use artic_kinematics::reach::{MapSpec, ReachMap, MAP_OPTIONS};
use artic_kinematics::{baxter_urdf, description_dir, Baxter, Side};

fn main() {
    let dir = description_dir();
    let b = Baxter::load(&baxter_urdf(&dir)).unwrap_or_else(|e| {
        eprintln!("error: {e}");
        std::process::exit(2)
    });
    let srdf =
        std::fs::read_to_string(dir.join("baxter_description/srdf/baxter_manipulation.srdf")).unwrap_or_else(|e| {
            eprintln!("error: the SRDF: {e} (python3 tools/fetch-robot.py fetches it)");
            std::process::exit(2)
        });
    let skip = disabled_pairs(&srdf);
    let neutral = [0.0, -0.55, 0.0, 0.75, 0.0, 1.26, 0.0];
    let s = Settings::at(-0.1);
    println!("| link | plan (ms) | phases (s): approach, descend, close, turn, open, retreat | total (s) | arms' closest (mm), where |");
    println!("|---|---|---|---|---|");
    for length in [0.1, 0.2, 0.4] {
        let pivot = [0.7, 0.1];
        let half = std::f64::consts::FRAC_PI_2;
        let t = Turn {
            turn: Grasp {
                side: Side::Left,
                point: [pivot[0], pivot[1] + length / 2.0],
                yaw: half,
            },
            hold: Some(Grasp {
                side: Side::Right,
                point: [pivot[0], pivot[1] - f64::min(0.05, length / 2.0)],
                yaw: half,
            }),
            pivot,
            delta: half,
        };
        let start = Instant::now();
        let m = motion::plan(&b, &t, [&neutral, &neutral], &s);
        let ms = start.elapsed().as_secs_f64() * 1e3;
        match m {
            Ok(m) => {
                let phases: Vec<String> = m.phases.iter().map(|p| format!("{:.2}", p.duration)).collect();
                let c = m.closest(&b, &skip, 0.02);
                println!(
                    "| {:.0} cm | {ms:.1} | {} | {:.2} | {:.1}, {:?} {:.2} s in ({:?}) |",
                    length * 100.0,
                    phases.join(", "),
                    m.duration(),
                    c.distance * 1e3,
                    c.phase,
                    c.at,
                    c.links
                );
            }
            Err(e) => println!("| {:.0} cm | {ms:.1} | {e} | | |", length * 100.0),
        }
    }
    let cache = std::env::temp_dir().join(format!("artic-reach-example-{}", std::process::id()));
    println!();
    println!(
        "| map (left arm, table of config/cells/baxter.toml, z −0.10 m, 2 cm × 6 yaws) | seconds | file (bytes) |"
    );
    println!("|---|---|---|");
    let spec = MapSpec {
        side: Side::Left,
        min: [0.10, -0.80],
        max: [1.10, 0.80],
        z: -0.1,
        step: 0.02,
        yaws: 6,
    };
    for what in ["built and saved", "read back"] {
        let start = Instant::now();
        let (_, how) = ReachMap::cached(&cache, &b, &spec, &MAP_OPTIONS).unwrap_or_else(|e| {
            eprintln!("error: {e}");
            std::process::exit(2)
        });
        let secs = start.elapsed().as_secs_f64();
        let path = match how {
            artic_kinematics::reach::Cache::Read(p) | artic_kinematics::reach::Cache::Built(p) => p,
            artic_kinematics::reach::Cache::NotSaved(p, why) => {
                eprintln!("error: not saved in {}: {why}", p.display());
                std::process::exit(2)
            }
        };
        let bytes = std::fs::metadata(&path).map_or(0, |m| m.len());
        println!("| {what} | {secs:.3} | {bytes} |");
    }
    let _ = std::fs::remove_dir_all(&cache);
}
