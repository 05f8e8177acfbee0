//! Property tests of the planners against an independent oracle: breadth-first
//! search over configurations, with the move rules written out again here from
//! the paper (not taken from `artic_solver::model`). Every plan is also replayed
//! by the validator.

use std::collections::{HashSet, VecDeque};

use artic_solver::exact;
use artic_solver::model::{Mode, Problem};
use artic_solver::search::{self, Heuristic, SearchLimits, Unconstrained};
use artic_solver::validate::validate_moves;
use proptest::prelude::*;

/// The links (0-based ranges) each move turns, by the paper: forward link J turns
/// J..n holding J-1; backward link J (J < n) turns 1..J holding J+1.
fn oracle_moves(mode: Mode, n: usize) -> Vec<std::ops::Range<usize>> {
    let mut out = Vec::new();
    if mode != Mode::Backward {
        for j in 1..=n {
            out.push(j - 1..n);
        }
    }
    if mode != Mode::Forward {
        for j in 1..n {
            out.push(0..j);
        }
    }
    out
}

/// Shortest plan length by breadth-first search, `None` when no goal state is reachable.
fn bfs(k: u16, start: &[u16], goals: &[Option<u16>], mode: Mode) -> Option<usize> {
    bfs_folded(k, start, goals, mode, None)
}

/// The relative angle between links i-1 and i (steps), in (-k/2, k/2].
fn joint(k: u16, c: &[u16], i: usize) -> i32 {
    let d = (i32::from(c[i]) - i32::from(c[i - 1])).rem_euclid(i32::from(k));
    if 2 * d > i32::from(k) {
        d - i32::from(k)
    } else {
        d
    }
}

/// Breadth-first search in which, with `limits = Some(l)`, joint i (between
/// links i and i+1) turns only while its fold stays within ±l[i] steps (never
/// through 180°); a joint beyond its limit never moves.
fn bfs_folded(k: u16, start: &[u16], goals: &[Option<u16>], mode: Mode, limits: Option<&[i32]>) -> Option<usize> {
    let folded_ok = |before: &[u16], after: &[u16]| {
        limits.is_none_or(|l| {
            (1..after.len()).all(|i| {
                let (a, b) = (joint(k, before, i), joint(k, after, i));
                a == b || (a.abs() <= l[i] && b.abs() <= l[i] && (a - b).abs() <= 1)
            })
        })
    };

    let is_goal = |c: &[u16]| goals.iter().zip(c).all(|(g, a)| g.is_none_or(|g| g == *a));
    let moves = oracle_moves(mode, start.len());
    let mut seen: HashSet<Vec<u16>> = HashSet::new();
    let mut queue = VecDeque::new();
    seen.insert(start.to_vec());
    queue.push_back((start.to_vec(), 0usize));
    while let Some((c, d)) = queue.pop_front() {
        if is_goal(&c) {
            return Some(d);
        }
        for range in &moves {
            for step in [1, k - 1] {
                let mut next = c.clone();
                for a in &mut next[range.clone()] {
                    *a = (*a + step) % k;
                }
                if folded_ok(&c, &next) && seen.insert(next.clone()) {
                    queue.push_back((next, d + 1));
                }
            }
        }
    }
    None
}

/// Granularities (degrees) with `360 / g` steps small enough for exhaustive search.
const GRANULARITIES: &[u16] = &[360, 180, 120, 90, 72, 60, 45, 36];

fn instance() -> impl Strategy<Value = Problem> {
    (prop::sample::select(GRANULARITIES), 1usize..=5).prop_flat_map(|(g, n)| {
        let k = 360 / g;
        // Keep K^n below ~10^4 for the oracle.
        let n = if k > 4 { n.min(4) } else { n };
        let angle = 0..k;
        (
            Just(g),
            prop::collection::vec(angle.clone(), n),
            prop::collection::vec(prop::option::weighted(0.7, angle), n),
        )
            .prop_map(|(g, init, goals)| {
                let deg = |a: u16| a * g;
                Problem::from_degrees(
                    g,
                    &init.iter().map(|&a| deg(a)).collect::<Vec<_>>(),
                    &goals.iter().map(|a| a.map(deg)).collect::<Vec<_>>(),
                )
                .expect("generated problems are well formed")
            })
    })
}

fn check_plan(p: &Problem, mode: Mode, moves: &[artic_solver::Move]) -> Result<(), TestCaseError> {
    validate_moves(p, mode, moves).map_err(|e| TestCaseError::fail(format!("{mode} plan invalid: {e}\n{p:?}")))?;
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, .. ProptestConfig::default() })]

    /// Exact method, A* with the exact heuristic and A* with the max-link heuristic
    /// all agree with breadth-first search, in every mode, with full and partial goals.
    #[test]
    fn planners_agree_with_bfs(p in instance()) {
        let k = p.steps();
        for mode in Mode::ALL {
            let oracle = bfs(k, &p.initial, &p.goals, mode);
            let fast = exact::distance(k, &p.initial, &p.goals, mode).ok().map(|d| d as usize);
            prop_assert_eq!(fast, oracle, "exact distance, {} mode, {:?}", mode, p);
            match exact::plan(k, &p.initial, &p.goals, mode) {
                Ok(moves) => {
                    prop_assert_eq!(Some(moves.len()), oracle);
                    check_plan(&p, mode, &moves)?;
                }
                Err(_) => prop_assert_eq!(oracle, None),
            }
            for h in [Heuristic::Exact, Heuristic::MaxLink] {
                match search::plan(&p, mode, h, &Unconstrained, SearchLimits::default()) {
                    Ok(found) => {
                        prop_assert_eq!(Some(found.moves.len()), oracle, "A* {:?}, {} mode", h, mode);
                        check_plan(&p, mode, &found.moves)?;
                    }
                    Err(e) => prop_assert_eq!(oracle, None, "A* {:?} failed: {}", h, e),
                }
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 600, .. ProptestConfig::default() })]

    /// The fold-limited closed form (the geometric planner's heuristic) is the
    /// exact distance of the angle model with joints confined to ±limit steps
    /// (frozen beyond it), by breadth-first search over that model; limits are
    /// drawn per joint from "never turns" to the largest below 180°, the
    /// boundary included.
    #[test]
    fn the_fold_limited_optimum_agrees_with_bfs(p in instance(), l in prop::collection::vec(-1i32..8, 5)) {
        let k = p.steps();
        let limits: Vec<i32> = l.iter().map(|&x| x.min((i32::from(k) - 1) / 2)).collect();
        for mode in Mode::ALL {
            let oracle = bfs_folded(k, &p.initial, &p.goals, mode, Some(&limits));
            let fast = exact::distance_folded(k, &p.initial, &p.goals, mode, &limits).map(|d| d as usize);
            prop_assert_eq!(fast, oracle, "limits {:?}, {} mode, {:?}", limits, mode, p);
        }
    }
}

/// The paper's Figure 4 example: forward optimum 4 (Figure 6 shows one such plan), both 2.
#[test]
fn figure4_optima() {
    let p = Problem::from_degrees(90, &[90, 180, 180, 270, 270], &[270, 270, 180, 270, 270].map(Some)).unwrap();
    assert_eq!(bfs(4, &p.initial, &p.goals, Mode::Forward), Some(4));
    assert_eq!(bfs(4, &p.initial, &p.goals, Mode::Both), Some(2));
    assert_eq!(exact::distance(4, &p.initial, &p.goals, Mode::Forward), Ok(4));
    assert_eq!(exact::distance(4, &p.initial, &p.goals, Mode::Both), Ok(2));
}

/// Partial goals on links 2 and 5 only plan optimally.
#[test]
fn partial_goals_on_links_2_and_5() {
    let p = Problem::from_degrees(45, &[0, 90, 180, 270, 315], &[None, Some(225), None, None, Some(0)]).unwrap();
    for mode in [Mode::Forward, Mode::Both] {
        let oracle = bfs(p.steps(), &p.initial, &p.goals, mode).unwrap();
        assert_eq!(
            exact::distance(p.steps(), &p.initial, &p.goals, mode).unwrap() as usize,
            oracle
        );
    }
    // Backward: link 5 must turn, which backward moves never do.
    assert_eq!(bfs(p.steps(), &p.initial, &p.goals, Mode::Backward), None);
    assert!(exact::distance(p.steps(), &p.initial, &p.goals, Mode::Backward).is_err());
}

/// Past the paper: 64 links at 1° plan, and the plan validates.
#[test]
fn sixty_four_links_at_one_degree() {
    let n = 64;
    let init: Vec<u16> = (0..n).map(|i| (i * 37 % 360) as u16).collect();
    let goals: Vec<Option<u16>> = (0..n).map(|i| Some((i * 101 % 360) as u16)).collect();
    let p = Problem::from_degrees(1, &init, &goals).unwrap();
    for mode in [Mode::Forward, Mode::Both] {
        let moves = exact::plan(p.steps(), &p.initial, &p.goals, mode).unwrap();
        check_plan(&p, mode, &moves).unwrap();
    }
    // The search planner scales too when its heuristic is exact (here: a shorter plan, 16 links).
    let p = Problem::from_degrees(1, &init[..16], &goals[..16]).unwrap();
    let moves = exact::plan(p.steps(), &p.initial, &p.goals, Mode::Forward).unwrap();
    let found = search::plan(
        &p,
        Mode::Forward,
        Heuristic::Exact,
        &Unconstrained,
        SearchLimits::default(),
    )
    .unwrap();
    assert_eq!(found.moves.len(), moves.len());
}
