//! Off-grid starts (issue 15 §1) against an independent oracle: breadth-first
//! search over exact angles (millidegrees), with the action model written out
//! again here from docs/geometry.md ("Off-grid starts"), not taken from
//! `artic_solver::offgrid`:
//!
//! - an action turns link J holding J−1 (forward, links J..n turn) or J+1
//!   (backward, links 1..J turn);
//! - when the turned link's angle relative to the held link (the table, 0°,
//!   for link 1 forward) is a multiple of the step g, it turns by one step;
//! - otherwise (before or after full steps) it turns by the least amount in
//!   the move's direction that makes that relative angle a multiple of g (a
//!   partial move);
//! - a goal link must be exactly at its goal angle.
//!
//! Per instance: the planner's length equals the breadth-first length, "no
//! plan" is confirmed by an exhausted search, and every plan is replayed by the
//! validator (its own replay of partial moves) — also written as ASP and read
//! back. Generator: a grid configuration disturbed the ways a person or a
//! stopped arm disturbs it — one link turned about its joint by an arbitrary
//! amount (uniform millidegrees, and the boundaries: 1 m° off the grid, half a
//! step, one m° short of the next step), two such turns, the whole object
//! turned; full and partial goals; all three modes; 90°, 60° and 45°.

mod common;

use std::collections::{HashSet, VecDeque};

use artic_solver::model::{Deg, Mode, Problem};
use artic_solver::plan::{read_plan, Action, Plan, PlanFile};
use artic_solver::planner::{self, Method, PlanError, Request};
use artic_solver::rng::Rng;
use artic_solver::search::SearchLimits;
use artic_solver::validate::validate;

const TURN: i64 = 360_000;

/// A state: absolute angles (millidegrees).
type State = Vec<i64>;

fn act(g: i64, angles: &State, (link, hold, dir): (usize, usize, i64)) -> State {
    let (amount, _) = common::turn(g, angles, link, hold, dir);
    let turned = if hold < link { link..=angles.len() } else { 1..=link };
    let mut next = angles.clone();
    for i in turned {
        next[i - 1] = (next[i - 1] + amount).rem_euclid(TURN);
    }
    next
}

enum Oracle {
    Length(usize),
    None,
}

fn bfs(g: i64, start: &[i64], goals: &[Option<i64>], mode: Mode) -> Oracle {
    let moves = common::actions(mode, start.len());
    let is_goal = |a: &[i64]| goals.iter().zip(a).all(|(goal, a)| goal.is_none_or(|goal| goal == *a));
    let first: State = start.to_vec();
    let mut seen: HashSet<State> = HashSet::from([first.clone()]);
    let mut queue = VecDeque::from([(first, 0)]);
    while let Some((s, d)) = queue.pop_front() {
        if is_goal(&s) {
            return Oracle::Length(d);
        }
        for &m in &moves {
            let next = act(g, &s, m);
            if seen.insert(next.clone()) {
                queue.push_back((next, d + 1));
            }
        }
    }
    Oracle::None
}

/// A disturbed start: milli-degree angles of a grid configuration after a person's turns.
fn disturbed(rng: &mut Rng, g: i64, n: usize) -> Vec<i64> {
    let steps = TURN / g;
    let mut angles: Vec<i64> = (0..n).map(|_| rng.below(steps as usize) as i64 * g).collect();
    let amount = |rng: &mut Rng| -> i64 {
        let sign = if rng.below(2) == 0 { 1 } else { -1 };
        sign * match rng.below(5) {
            0 => 1,
            1 => g / 2,
            2 => g - 1,
            3 => g + 1 + rng.below((g - 1) as usize) as i64,
            _ => 1 + rng.below((g - 1) as usize) as i64,
        }
    };
    let turns = 1 + rng.below(2);
    for _ in 0..turns {
        // Link k turns about its joint (k = 1: the whole object turns).
        let k = 1 + rng.below(n);
        let a = amount(rng);
        for angle in &mut angles[k - 1..] {
            *angle = (*angle + a).rem_euclid(TURN);
        }
    }
    angles
}

fn problem(g: u16, start: &[i64], goals: &[Option<u16>]) -> Problem {
    let deg: Vec<Deg> = start.iter().map(|&m| Deg::from_milli(m)).collect();
    let grid = vec![0; start.len()];
    let goals_deg: Vec<Option<u16>> = goals.iter().map(|o| o.map(|s| s * g)).collect();
    Problem::from_degrees(g, &grid, &goals_deg)
        .unwrap()
        .with_start(&deg)
        .unwrap()
}

fn check_plan(p: &Problem, mode: Mode, plan: &Plan) {
    validate(p, mode, &PlanFile::from(plan)).unwrap_or_else(|e| panic!("{e}\n{}", plan.to_json()));
    // The ASP form carries partial moves too (decimals), and validates the same.
    let asp = read_plan(&plan.to_asp()).unwrap();
    validate(p, mode, &asp).unwrap_or_else(|e| panic!("ASP form: {e}\n{}", plan.to_asp()));
}

#[test]
fn off_grid_plans_are_as_short_as_breadth_first_search() {
    let mut rng = Rng::new(15);
    let (mut plans, mut none, mut partial_first, mut partial_merged) = (0, 0, 0, 0);
    for case in 0..3000 {
        let g: u16 = [90, 60, 45][case % 3];
        let n = if g == 45 { 2 + rng.below(2) } else { 2 + rng.below(3) };
        let mode = Mode::ALL[rng.below(3)];
        let k = 360 / g;
        let gm = i64::from(g) * 1000;
        let start = disturbed(&mut rng, gm, n);
        let goals: Vec<Option<u16>> = (0..n)
            .map(|_| (rng.below(3) != 0).then(|| rng.below(usize::from(k)) as u16))
            .collect();
        let p = problem(g, &start, &goals);
        let oracle = bfs(
            gm,
            &start,
            &goals.iter().map(|o| o.map(|s| i64::from(s) * gm)).collect::<Vec<_>>(),
            mode,
        );
        let request = Request {
            limits: SearchLimits::default(),
            ..Request::exact(&p, mode)
        };
        let answer = planner::plan(&request);
        let what = format!("case {case}: {g}° {mode}, start {:?}, goals {goals:?}", p.start_deg());
        match (oracle, answer) {
            (Oracle::Length(d), Ok(plan)) => {
                assert_eq!(plan.length, d, "{what}\n{}", plan.to_json());
                assert!(plan.optimal);
                check_plan(&p, mode, &plan);
                plans += 1;
                partial_first += usize::from(plan.actions.first().is_some_and(|a| a.is_partial(g)));
                partial_merged += check_motions(&plan.actions, g, &what);
            }
            (Oracle::None, Err(PlanError::NoPlan(_))) => none += 1,
            (Oracle::Length(d), other) => {
                panic!("{what}: breadth-first search finds {d} actions, the planner {other:?}")
            }
            (Oracle::None, other) => panic!("{what}: no plan exists, the planner says {other:?}"),
        }
    }
    eprintln!("{plans} plans, {none} none, {partial_first} partial first, {partial_merged} partial moves merged with full steps");
    // The generator reaches both outcomes, plans that begin with a partial move,
    // and partial moves executed in one motion with the full steps after them.
    assert!(
        plans > 1000 && none > 50 && partial_first > 500 && partial_merged > 100,
        "{plans} plans, {none} none, {partial_first} partial first, {partial_merged} merged"
    );
}

/// Issue 15 §4: the arm motions of a plan (`plan::merge`) against a count
/// written here from the rule (consecutive actions of one link, the same held
/// link, the same sense, each starting where the last ended): as many motions,
/// each the sum of its actions' turns, split back into exactly the plan.
/// Returns how many motions merge a partial move with full steps.
fn check_motions(actions: &[Action], g: u16, what: &str) -> usize {
    let turn = |a: &Action| {
        let d = (i64::from(a.to.milli()) - i64::from(a.from.milli())).rem_euclid(360_000);
        if d > 180_000 {
            d - 360_000
        } else {
            d
        }
    };
    let joins = actions
        .windows(2)
        .filter(|w| {
            (w[0].link, w[0].hold) == (w[1].link, w[1].hold)
                && turn(&w[0]).signum() == turn(&w[1]).signum()
                && w[0].to == w[1].from
        })
        .count();
    let motions = artic_solver::plan::merge(actions);
    assert_eq!(motions.len(), actions.len() - joins, "{what}: {actions:?}");
    let mut i = 0;
    let mut partial_merged = 0;
    for m in &motions {
        let n = m.steps();
        let sum: i64 = actions[i..i + n].iter().map(turn).sum();
        assert_eq!(i64::from(m.turned_milli()), sum, "{what}: motion {m:?}");
        assert_eq!(m.split(g), actions[i..i + n].to_vec(), "{what}: motion {m:?}");
        partial_merged += usize::from(n > 1 && actions[i].is_partial(g));
        i += n;
    }
    assert_eq!(i, actions.len());
    partial_merged
}

#[test]
fn a_start_on_the_grid_written_with_decimals_is_a_grid_start() {
    let p = problem(90, &[90_000, 180_000], &[Some(0), None]);
    assert_eq!(p.off_grid, None);
    assert_eq!(p.initial, [1, 2]);
    let plan = planner::plan(&Request::exact(&p, Mode::Forward)).unwrap();
    assert_eq!(plan.length, 1);
}

#[test]
fn the_clingo_backend_refuses_an_off_grid_start_and_names_the_native_one() {
    let p = problem(90, &[37_500, 0], &[Some(0), None]);
    let request = Request {
        method: Method::Clingo(Default::default()),
        ..Request::exact(&p, Mode::Forward)
    };
    match planner::plan(&request) {
        Err(PlanError::Invalid(why)) => assert!(why.contains("native"), "{why}"),
        other => panic!("{other:?}"),
    }
}
