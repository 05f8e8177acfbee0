//! The lab's commands (`artic-lab`, run by `artic demo`, `artic bench …`): exit
//! codes and tables. The demo itself runs end to end in tests/tests/supervisor.rs.

use std::process::Output;

use artic_tests::cli::{code, repo, run, stderr, stdout, table_row, TempDir};

fn lab(args: &[&str]) -> Output {
    run(env!("CARGO_BIN_EXE_artic-lab"), args)
}

#[test]
fn demo_refuses_a_bad_scenario_before_starting_anything() {
    // The demo itself runs end to end in tests/tests/supervisor.rs.
    let out = lab(&["demo", "--scenario", "/nonexistent/scenario.toml"]);
    assert_eq!(code(&out), 2, "{}", stderr(&out));
    assert!(stderr(&out).contains("/nonexistent/scenario.toml"), "{}", stderr(&out));
}

#[test]
fn bench_plans_and_validates_a_directory() {
    let t = TempDir::new("bench");
    std::fs::create_dir_all(t.0.join("sub")).unwrap();
    std::fs::copy(repo().join("config/kb/figure4.lp"), t.0.join("sub/fig4.lp")).unwrap();
    std::fs::copy(repo().join("config/kb/partial-goals.lp"), t.0.join("partial.lp")).unwrap();
    let dir = t.0.display().to_string();
    let out = lab(&["bench", &dir, "--repeat", "1"]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let text = stdout(&out);
    assert!(text.contains("| 5 | 4 | 1 |"), "{text}");
    assert!(text.contains("| 5 | 8 | 1 |"), "{text}");
    assert!(text.contains("whole set: 2 instances × 3 mode(s)"), "{text}");
    // Plan quality: both instances have forward and mixed plans; mixed is never longer.
    let all = text
        .lines()
        .skip_while(|l| !l.starts_with("Plan quality"))
        .find(|l| l.starts_with("| all |"))
        .expect("a plan quality table");
    let cells: Vec<&str> = all.split('|').map(str::trim).collect();
    assert_eq!(cells[2], "2", "{all}");
    let (fwd, both): (f64, f64) = (cells[3].parse().unwrap(), cells[4].parse().unwrap());
    assert!(both <= fwd, "{all}");
    // partial-goals has no backward plan (link 5 must turn): counted, not an error.
    let row = text.lines().find(|l| l.starts_with("| 5 | 8 |")).unwrap();
    assert!(row.ends_with("| 0 |"), "{row}");
    let empty = TempDir::new("bench-empty");
    assert_eq!(code(&lab(&["bench", &empty.0.display().to_string()])), 2);
}

#[test]
fn geobench_plans_generated_pairs() {
    let out = lab(&[
        "geobench",
        "--links",
        "3",
        "--granularity",
        "90",
        "--pairs",
        "2",
        "--walk",
        "4",
    ]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let row = table_row(&out, "| 3 | 90 |");
    assert!(
        row.starts_with("| 3 | 90 | 2 | 2 |"),
        "both generated pairs are solvable: {row}"
    );
    assert_eq!(code(&lab(&["geobench", "--granularity", "7"])), 2);
    // Presets on random valid pairs: every pair is optimal, proven none or budget-limited.
    let out = lab(&[
        "geobench",
        "--objects",
        "3x40",
        "--granularity",
        "90",
        "--pairs",
        "4",
        "--modes",
        "both",
    ]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let row = table_row(&out, "| 3x40 | 90 | both | 4 |");
    let cells: Vec<&str> = row.split('|').map(str::trim).collect();
    let classes: usize = cells[5..8].iter().map(|c| c.parse::<usize>().unwrap()).sum();
    assert_eq!(classes, 4, "{row}");
}

#[test]
fn scaling_prints_both_tables_and_plots_every_granularity() {
    let t = TempDir::new("scaling");
    let svg = t.0.join("scaling.svg");
    let out = lab(&[
        "scaling",
        "--links",
        "3,7",
        "--granularity",
        "90,10",
        "--instances",
        "3",
        "--geo-links",
        "3,5",
        "--geo-granularity",
        "90",
        "--pairs",
        "2",
        "--walk",
        "4",
        "--svg",
        &svg.display().to_string(),
    ]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let text = stdout(&out);
    for row in [
        "| 3 | 90 |",
        "| 7 | 90 |",
        "| 3 | 10 |",
        "| 7 | 10 |",
        "| 5 | 90 | 2 | 2 |",
    ] {
        assert!(text.lines().any(|l| l.starts_with(row)), "{row} in {text}");
    }
    let plot = std::fs::read_to_string(&svg).unwrap();
    // Two curves left (90°, 10°), one right (90°).
    assert_eq!(plot.matches("<polyline").count(), 3, "{plot}");
    assert!(plot.contains(">10°<") && plot.contains(">90°<"), "{plot}");
    assert_eq!(code(&lab(&["scaling", "--geo-granularity", "7"])), 2);
}

/// In a default build the clingo backend is refused with the way to get it.
#[cfg(not(feature = "clingo"))]
#[test]
fn bench_refuses_clingo_without_the_feature() {
    // Not a table with "clingo solved 0" and exit 0: the refusal `artic plan` gives.
    let bench_dir = repo().join("config/kb").display().to_string();
    let out = lab(&["bench", &bench_dir, "--backend", "native,clingo"]);
    assert_eq!(code(&out), 2);
    assert!(stderr(&out).contains("--features clingo"), "{}", stderr(&out));
}
