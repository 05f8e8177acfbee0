//! The 960 public CAP instances (`../shared/benchmarks/cap/asp/`, written by the
//! paper's authors, not by us) through the whole solver: parse, check, plan in
//! every mode, validate, write back and re-read; the search planner agrees with
//! the closed form; and where the original study's numbers do not depend on the
//! wrap-around rules (two orientations), our forward optima equal its reported
//! Clingo plan lengths.

use std::path::{Path, PathBuf};

use artic_solver::kb::{KbFormat, KnowledgeBase};
use artic_solver::model::{Mode, Problem};
use artic_solver::search::{self, Heuristic, SearchLimits, Unconstrained};
use artic_solver::{exact, validate};

fn cap() -> PathBuf {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/benchmarks/cap");
    assert!(
        dir.is_dir(),
        "the CAP benchmark set is expected at {} (shared/ beside the repository)",
        dir.display()
    );
    dir
}

fn instance(class: &str, i: usize) -> PathBuf {
    cap().join(format!("asp/{class}/{class}_n{i}.asp"))
}

fn classes() -> Vec<String> {
    let mut out: Vec<String> = std::fs::read_dir(cap().join("asp"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    out.sort();
    out
}

fn load(path: &Path) -> (KnowledgeBase, Problem) {
    let kb = KnowledgeBase::load(path).unwrap_or_else(|e| panic!("{e}"));
    let problem = Problem::from_kb(&kb).unwrap_or_else(|r| panic!("{}: {r}", path.display()));
    (kb, problem)
}

fn valid(problem: &Problem, mode: Mode, moves: &[artic_solver::Move]) -> Result<(), String> {
    validate::validate_moves(problem, mode, moves)
        .map(|_| ())
        .map_err(|e| e.to_string())
}

#[test]
fn every_instance_plans_validates_and_round_trips() {
    let classes = classes();
    assert_eq!(classes.len(), 96, "12 sizes x 8 orientation counts");
    let mut count = 0;
    for class in &classes {
        for i in 1..=10 {
            let path = instance(class, i);
            let (kb, problem) = load(&path);
            let back = KnowledgeBase::from_asp("cap form", &kb.write(KbFormat::Cap)).unwrap();
            assert_eq!(back, kb, "{}", path.display());
            let (n, k) = class.split_once('_').unwrap();
            assert_eq!(
                (problem.links().to_string(), problem.steps().to_string()),
                (n.to_string(), k.to_string())
            );
            for mode in Mode::ALL {
                match exact::plan(problem.steps(), &problem.initial, &problem.goals, mode) {
                    Ok(moves) => {
                        valid(&problem, mode, &moves).unwrap_or_else(|e| panic!("{} {mode}: {e}", path.display()))
                    }
                    Err(_) => {
                        // Only backward mode can fail, and only when the last link must move.
                        assert_eq!(mode, Mode::Backward, "{}", path.display());
                        let last = problem.links() - 1;
                        assert_ne!(problem.goals[last], Some(problem.initial[last]), "{}", path.display());
                    }
                }
            }
            count += 1;
        }
    }
    assert_eq!(count, 960);
}

/// A* with the closed form as heuristic finds plans of the same length, and the
/// weaker max-link heuristic agrees on the small classes.
#[test]
fn search_planner_agrees_with_closed_form() {
    for class in classes() {
        let (links, k): (usize, usize) = {
            let (a, b) = class.split_once('_').unwrap();
            (a.parse().unwrap(), b.parse().unwrap())
        };
        for i in 1..=10 {
            let (_, problem) = load(&instance(&class, i));
            let mut modes = vec![Mode::Forward];
            if links <= 6 && k <= 12 {
                modes.push(Mode::Both);
            }
            for mode in modes {
                let want = exact::distance(problem.steps(), &problem.initial, &problem.goals, mode).unwrap() as usize;
                let found = search::plan(
                    &problem,
                    mode,
                    Heuristic::Exact,
                    &Unconstrained,
                    SearchLimits::default(),
                )
                .unwrap();
                assert_eq!(found.moves.len(), want, "{class} n{i} {mode}");
                valid(&problem, mode, &found.moves).unwrap();
                if links <= 4 && k <= 6 {
                    let weak = search::plan(
                        &problem,
                        mode,
                        Heuristic::MaxLink,
                        &Unconstrained,
                        SearchLimits::default(),
                    )
                    .unwrap();
                    assert_eq!(weak.moves.len(), want, "{class} n{i} {mode} (max-link heuristic)");
                }
            }
        }
    }
}

/// The original study's Clingo plan lengths (`reported/N_2_actions.txt`): with two
/// orientations a step up and a step down are the same move, so the missing
/// wrap-around rules cannot matter, and its shortest plans must equal ours.
#[test]
fn two_orientation_optima_match_the_reported_clingo_lengths() {
    let mut compared = 0;
    for n in 3..=14 {
        let class = format!("{n}_2");
        let Ok(text) = std::fs::read_to_string(cap().join(format!("reported/{class}_actions.txt"))) else {
            continue;
        };
        let Some(row) = text.lines().find(|l| l.trim_start().starts_with("Clingo")) else {
            continue;
        };
        let cells: Vec<&str> = row
            .split('&')
            .skip(1)
            .map(|c| {
                c.trim()
                    .trim_end_matches("\\\\ \\hline")
                    .trim()
                    .trim_end_matches("\\\\")
                    .trim()
            })
            .collect();
        for (i, cell) in cells.iter().take(10).enumerate() {
            let Ok(reported) = cell.parse::<i64>() else { continue };
            if reported <= 0 {
                continue; // -1: no plan within the study's time limit; 0: not run
            }
            let (_, problem) = load(&instance(&class, i + 1));
            let ours = exact::distance(problem.steps(), &problem.initial, &problem.goals, Mode::Forward).unwrap();
            assert_eq!(i64::from(ours), reported, "{class} n{}", i + 1);
            compared += 1;
        }
    }
    assert!(compared >= 40, "only {compared} reported lengths compared");
}
