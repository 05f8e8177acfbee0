//! The ASP backend on the real clingo solver against the native solver core.
//! Built and run with `--features clingo`.
#![cfg(feature = "clingo")]

use std::collections::BTreeSet;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use artic_solver::asp::{self, AspOptions, AspOutcome, Strategy as Asp};
use artic_solver::consistency;
use artic_solver::kb::KnowledgeBase;
use artic_solver::model::{Mode, Problem};
use artic_solver::{exact, goal, validate};
use proptest::prelude::*;

fn fig4() -> Problem {
    Problem::from_degrees(90, &[90, 180, 180, 270, 270], &[270, 270, 180, 270, 270].map(Some)).unwrap()
}

fn opts() -> AspOptions {
    AspOptions::default()
}

/// How far `clingo_and_native_agree` searches when the closed form says no plan exists.
const NO_PLAN_HORIZON: u32 = 6;

fn run(p: &Problem, mode: Mode, strategy: Asp) -> AspOutcome {
    asp::plan(p, mode, strategy, &opts(), None, &mut |_| {}).unwrap()
}

fn assert_valid(p: &Problem, mode: Mode, moves: &[artic_solver::Move]) {
    validate::validate_moves(p, mode, moves).unwrap_or_else(|e| panic!("clingo {mode} plan invalid: {e}"));
}

/// Native violations of the paper's rules, flattened to (rule, atom) pairs.
fn native_pairs(kb: &KnowledgeBase) -> Vec<(String, String)> {
    let mut out: Vec<(String, String)> = consistency::check(kb)
        .violations
        .into_iter()
        .filter(|v| v.rule.starts_with('c'))
        .flat_map(|v| v.atoms.into_iter().map(move |a| (v.rule.clone(), a)))
        .collect();
    out.sort();
    out
}

#[test]
fn figure4_with_every_strategy() {
    let p = fig4();
    for strategy in [Asp::Incremental, Asp::Restart, Asp::Optsat] {
        for (mode, want) in [(Mode::Forward, 4), (Mode::Both, 2), (Mode::Backward, 2)] {
            match run(&p, mode, strategy) {
                AspOutcome::Plan { moves, optimal, .. } => {
                    assert_eq!(moves.len(), want, "{strategy:?} {mode}");
                    assert!(optimal, "{strategy:?} proves optimality");
                    assert_valid(&p, mode, &moves);
                }
                other => panic!("{strategy:?} {mode}: {other:?}"),
            }
        }
    }
    match run(&p, Mode::Forward, Asp::Choice) {
        AspOutcome::Plan { moves, optimal, .. } => {
            assert!(!optimal, "choice never claims optimality");
            assert!(moves.len() >= 4);
            assert_valid(&p, Mode::Forward, &moves);
        }
        other => panic!("choice: {other:?}"),
    }
}

#[test]
fn infeasible_backward_ends_at_the_horizon_bound() {
    let p = Problem::from_degrees(90, &[0, 0], &[None, Some(90)]).unwrap();
    assert_eq!(
        run(&p, Mode::Backward, Asp::Incremental),
        AspOutcome::NoPlanUpTo { horizon: 2 }
    );
    assert_eq!(
        run(&p, Mode::Backward, Asp::Choice),
        AspOutcome::NoPlanUpTo { horizon: 2 }
    );
}

#[test]
fn deadline_and_cancel_end_a_hard_solve_cleanly() {
    // 6 links at 30°: each step grounds quickly, but the search takes clingo far
    // longer than the deadline (grounding itself cannot be interrupted, so the
    // instance must not be one whose grounding alone is slow).
    let p = Problem::from_degrees(
        30,
        &[0, 90, 180, 270, 30, 300, 120, 210],
        &[
            Some(180),
            Some(330),
            Some(60),
            Some(150),
            Some(240),
            Some(90),
            Some(0),
            Some(300),
        ],
    )
    .unwrap();
    let native = exact::distance(p.steps(), &p.initial, &p.goals, Mode::Forward).unwrap();
    assert!(native >= 14, "the instance must be hard enough: {native}");
    let o = AspOptions {
        timeout: Some(Duration::from_millis(300)),
        ..opts()
    };
    // The deadline is checked by its outcome (no wall-clock bound here: one horizon's
    // grounding cannot be interrupted, and without the deadline this solve runs for
    // minutes — a hang CI's time limit names).
    let out = asp::plan(&p, Mode::Forward, Asp::Incremental, &o, None, &mut |_| {}).unwrap();
    assert!(matches!(out, AspOutcome::TimedOut { .. }), "{out:?}");

    let cancel = AtomicBool::new(false);
    let out = std::thread::scope(|s| {
        s.spawn(|| {
            std::thread::sleep(Duration::from_millis(200));
            cancel.store(true, Ordering::Relaxed);
        });
        asp::plan(&p, Mode::Both, Asp::Restart, &opts(), Some(&cancel), &mut |_| {}).unwrap()
    });
    assert!(matches!(out, AspOutcome::Cancelled { .. }), "{out:?}");
}

#[test]
fn progress_reports_each_horizon() {
    let mut seen = Vec::new();
    asp::plan(&fig4(), Mode::Forward, Asp::Incremental, &opts(), None, &mut |p| {
        seen.push(p.horizon)
    })
    .unwrap();
    assert_eq!(seen, [0, 1, 2, 3, 4]);
}

/// KBs violating each paper rule: the ASP checker reports exactly the native pairs.
#[test]
fn consistency_encoding_matches_native_rule_by_rule() {
    let base = "angle(0). angle(180). #const granularity = 180. time(0..timemax). joint(1..2). isLinked(1,2). hasAngle(1,0,0). hasAngle(2,180,0). goal(2,0).";
    let cases = [
        format!("{base} isLinked(0,1)."),
        format!("{base} isLinked(2,3)."),
        format!("{base} isLinked(2,2)."),
        format!("{base} hasAngle(7,0,0)."),
        format!("{base} hasAngle(1,90,0)."),
        format!("{base} #const timemax = 2. hasAngle(1,180,5)."),
        format!("{base} goal(9,0)."),
        format!("{base} goal(1,90)."),
        format!("{base} goal(2,180)."),
        format!("{base} hasAngle(1,180,0)."),
        format!("{base} joint(3)."),
        base.replace("time(0..timemax).", ""),
        base.replace("angle(0).", ""),
        base.replace("angle(180).", ""),
        format!("{base} angle(45)."),
        base.replace("#const granularity = 180.", ""),
        base.replace("granularity = 180", "granularity = 7"),
        base.replace("granularity = 180", "granularity = -90"),
        base.replace("granularity = 180", "granularity = 0"),
    ];
    let mut rules_seen = BTreeSet::new();
    for text in &cases {
        let kb = KnowledgeBase::from_asp("case", text).unwrap();
        let asp_pairs = asp::violations(&kb, &opts()).unwrap();
        assert_eq!(asp_pairs, native_pairs(&kb), "{text}");
        rules_seen.extend(asp_pairs.into_iter().map(|(r, _)| r));
    }
    for rule in [
        "c1a", "c1b", "c2", "c3a", "c3b", "c3c", "c4a", "c4b", "c6", "c8", "c9", "c10", "c13", "c14",
    ] {
        assert!(rules_seen.contains(rule), "no case violates {rule}");
    }
    let fig = KnowledgeBase::from_asp("fig4", include_str!("../../../config/kb/figure4.lp")).unwrap();
    assert!(asp::check(&fig, &opts()).unwrap().consistent);
}

#[test]
fn goal_encoding_matches_the_native_goal_checker() {
    let p = fig4();
    for cfg in [p.initial.clone(), vec![3, 3, 2, 3, 3], vec![3, 0, 2, 3, 1]] {
        let unmet: Vec<u16> = asp::unmet_goals(&p, &cfg, &opts())
            .unwrap()
            .into_iter()
            .map(|(j, _)| j)
            .collect();
        let native: Vec<u16> = goal::unmet(&p.goals, &cfg).into_iter().map(|j| j as u16).collect();
        assert_eq!(unmet, native);
    }
}

#[test]
fn a_missing_encoding_is_a_clear_error() {
    let o = AspOptions {
        encoding: Some("/nonexistent/forward.lp".into()),
        ..opts()
    };
    let e = asp::plan(&fig4(), Mode::Forward, Asp::Incremental, &o, None, &mut |_| {}).unwrap_err();
    assert!(e.to_string().contains("/nonexistent/forward.lp"), "{e}");
}

fn small_instance() -> impl Strategy<Value = Problem> {
    (prop::sample::select(vec![60u16, 72, 90, 120, 180]), 1usize..=6).prop_flat_map(|(g, n)| {
        let k = 360 / g;
        (
            Just(g),
            prop::collection::vec(0..k, n),
            prop::collection::vec(prop::option::weighted(0.7, 0..k), n),
        )
            .prop_map(|(g, init, goals)| {
                let init: Vec<u16> = init.iter().map(|a| a * g).collect();
                let goals: Vec<Option<u16>> = goals.iter().map(|a| a.map(|a| a * g)).collect();
                Problem::from_degrees(g, &init, &goals).unwrap()
            })
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, .. ProptestConfig::default() })]

    /// Clingo (incremental) and the native closed form give equal plan lengths in
    /// every mode, and every clingo plan validates.
    #[test]
    fn clingo_and_native_agree(p in small_instance()) {
        for mode in Mode::ALL {
            let native = exact::distance(p.steps(), &p.initial, &p.goals, mode).ok();
            // Up to the native optimum when there is one (clingo must find a plan of
            // exactly that length, and prove none shorter); up to NO_PLAN_HORIZON when
            // there is none. Proving "no plan" up to the default bound (goal links ×
            // K/2, 18 for six links at 60°) can take clingo many minutes.
            let max_horizon = Some(native.map_or(NO_PLAN_HORIZON, |d| d.max(1)));
            let opts = AspOptions { max_horizon, ..opts() };
            match asp::plan(&p, mode, Asp::Incremental, &opts, None, &mut |_| {}).unwrap() {
                AspOutcome::Plan { moves, optimal, .. } => {
                    prop_assert!(optimal);
                    prop_assert_eq!(Some(moves.len() as u32), native, "{} {:?}", mode, p);
                    assert_valid(&p, mode, &moves);
                }
                AspOutcome::NoPlanUpTo { .. } => prop_assert_eq!(native, None, "{} {:?}", mode, p),
                other => prop_assert!(false, "{other:?}"),
            }
        }
    }

    /// Random KBs, consistent or not: the ASP consistency encoding and the native
    /// checker report the same (rule, atom) pairs for the paper's rules.
    #[test]
    fn consistency_agrees_on_random_kbs(
        joints in prop::collection::btree_set(-1i64..5, 0..5),
        angles in prop::collection::btree_set(prop::sample::select(vec![0i64, 45, 90, 180, 270, 400]), 0..5),
        links in prop::collection::btree_set((-1i64..5, -1i64..5), 0..4),
        has in prop::collection::btree_set((0i64..5, prop::sample::select(vec![0i64, 90, 180, 45]), -1i64..3), 0..6),
        goals in prop::collection::btree_set((0i64..5, prop::sample::select(vec![0i64, 90, 135])), 0..4),
        g in prop::option::of(prop::sample::select(vec![90i64, 45, 7, 0, -30])),
        timed in any::<bool>(),
    ) {
        let mut kb = KnowledgeBase { granularity: g, joints, angles, links, has_angle: has, goals, ..Default::default() };
        if timed {
            kb.times.insert(artic_solver::kb::TimeRange { from: 0, to: artic_solver::kb::TimeBound::Timemax });
        }
        prop_assert_eq!(asp::violations(&kb, &opts()).unwrap(), native_pairs(&kb));
    }
}

/// The printed Figure 5's r14 (`not changeAngle(J1,_,_,T)`, arity 4) lets a
/// moved link keep its old angle as well as the new one. The guard u1 (one
/// angle per link and step) turns that into "no plan" instead of a wrong plan;
/// the corrected r14 (arity 5) plans. Also exercises `--encoding FILE`.
#[test]
fn printed_r14_arity_bug_is_caught_by_the_guard() {
    let fixed = std::fs::read_to_string(opts().encodings.mode_file(Mode::Forward)).unwrap();
    let printed = fixed.replace("not changeAngle(J1,_,_,_,t),", "not changeAngle(J1,_,_,t),");
    assert_ne!(printed, fixed);
    let dir = std::env::temp_dir().join(format!("artic-r14-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("forward-printed.lp");
    std::fs::write(&path, printed).unwrap();
    let o = AspOptions {
        encoding: Some(path),
        max_horizon: Some(6),
        ..opts()
    };
    let out = asp::plan(&fig4(), Mode::Forward, Asp::Incremental, &o, None, &mut |_| {}).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(out, AspOutcome::NoPlanUpTo { horizon: 6 });
    assert!(matches!(
        run(&fig4(), Mode::Forward, Asp::Incremental),
        AspOutcome::Plan { .. }
    ));
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, .. ProptestConfig::default() })]

    /// The other shortest-plan strategies agree with the closed form too, and
    /// `choice` plans are valid and never shorter than the optimum.
    #[test]
    fn other_strategies_agree(p in small_instance().prop_filter("small", |p| p.links() <= 4)) {
        for mode in [Mode::Forward, Mode::Both] {
            let native = exact::distance(p.steps(), &p.initial, &p.goals, mode).unwrap() as usize;
            for strategy in [Asp::Restart, Asp::Optsat, Asp::Choice] {
                match run(&p, mode, strategy) {
                    AspOutcome::Plan { moves, optimal, .. } => {
                        assert_valid(&p, mode, &moves);
                        if strategy == Asp::Choice {
                            prop_assert!(moves.len() >= native);
                        } else {
                            prop_assert!(optimal, "{:?}", strategy);
                            prop_assert_eq!(moves.len(), native, "{:?} {} {:?}", strategy, mode, p);
                        }
                    }
                    other => prop_assert!(false, "{:?} {}: {:?}", strategy, mode, other),
                }
            }
        }
    }
}
