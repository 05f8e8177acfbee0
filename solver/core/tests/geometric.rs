//! The geometric planner against an independent oracle, on thousands of
//! generated instances aimed at the boundaries of the definition of
//! "executable" (docs/geometry.md): breadth-first search whose every move is
//! decided by the **validator's** code (`validate::geometric_step`:
//! conservative advancement and separating axes, not the planner's arc
//! extremes and contact events), with its own move enumeration and goal test.
//!
//! Per instance: the planner's answer is replayed by both validators; a plan's
//! length must equal the breadth-first length, "no plan" must be confirmed by
//! an exhausted breadth-first search, and a rejected start must be rejected by
//! the validator's state check. Every planned state keeps min(edge clearance,
//! the margin of the state before it), and its links min(link clearance, the
//! state before it's least link distance) − NUM apart.
//!
//! Generator: presets 3x40, 5-link, 7x20 and a 4-link object, 90°/45°/30°,
//! forward/backward/both; starts anywhere on the table and, for half of them,
//! moved so that their margin to one table edge is exactly 0, exactly the edge
//! clearance, or a hair inside either; goals reached from the start by a short
//! random walk of moves the validator accepts (full or partial goals); for a
//! quarter of them the cell's gripper spacing is set to exactly the spacing the
//! walk's first move ends with, or its fold limit to exactly a fold the start
//! has; for a quarter, the link clearance to exactly the start's own least
//! distance between non-adjacent links, a hair either side of it, or 5 mm or
//! 1 cm. Grippers at equal y and folds at the limit come with grid angles.

mod common;

use std::collections::{HashSet, VecDeque};
use std::path::Path;

use artic_solver::geometry::{
    check_configuration, dist, hold_grasp, joint_points, link_corners, link_distance, margin, midpoint,
    required_link_distance, required_margin, Cell, ObjectModel, P2,
};
use artic_solver::model::{Deg, Mode, Problem};
use artic_solver::motion::{self, GeoSpace};
use artic_solver::plan::{Action, PlanFile};
use artic_solver::rng::Rng;
use artic_solver::search::{SearchError, SearchLimits};
use artic_solver::validate::{geometric_step, validate, validate_geometry};

fn preset(name: &str) -> ObjectModel {
    if name == "4x25" {
        return ObjectModel::uniform("4x25", 4, 0.25, 0.03);
    }
    ObjectModel::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../../config/objects/{name}.toml"))).unwrap()
}

fn baxter() -> Cell {
    Cell::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/cells/baxter.toml")).unwrap()
}

struct Instance {
    object: ObjectModel,
    cell: Cell,
    g: u16,
    mode: Mode,
    /// Degrees, exact (off the grid for the off-grid runs).
    start: Vec<Deg>,
    base: P2,
    goals: Vec<Option<u16>>,
}

/// A state of the search: base point and angles.
type State = (P2, Vec<Deg>);

/// One move as a written action — a step, or a partial move onto the grid
/// (common::turn) — checked and applied by the validator.
fn step(inst: &Instance, (base, angles): &State, (link, hold, dir): (usize, usize, i64)) -> Option<State> {
    let milli: Vec<i64> = angles.iter().map(|a| i64::from(a.milli())).collect();
    let g = i64::from(inst.g) * 1000;
    let (amount, _) = common::turn(g, &milli, link, hold, dir);
    let from = angles[link - 1];
    let action = Action {
        step: 1,
        link: link as u16,
        hold: hold as u16,
        from,
        to: Deg::from_milli(i64::from(from.milli()) + amount),
        ..Action::default()
    };
    let (base, after) = geometric_step(inst.g, &inst.object, &inst.cell, *base, angles, &action).ok()?;
    Some((base, after))
}

fn key((base, angles): &State) -> (Vec<Deg>, [i64; 2]) {
    (angles.clone(), base.map(|x| (x * 1e7).round() as i64))
}

fn goal_met(goals: &[Option<u16>], angles: &[Deg]) -> bool {
    goals.iter().zip(angles).all(|(g, a)| g.is_none_or(|g| *a == g))
}

#[derive(Debug, PartialEq)]
enum Oracle {
    Length(usize),
    None,
    /// Depth or state budget reached first.
    Undecided,
}

/// Breadth-first search up to `max_depth` actions and `budget` states.
fn bfs(inst: &Instance, max_depth: usize, budget: usize) -> Oracle {
    let moves = common::actions(inst.mode, inst.start.len());
    let mut seen = HashSet::new();
    let mut queue = VecDeque::new();
    let first: State = (inst.base, inst.start.clone());
    seen.insert(key(&first));
    queue.push_back((first, 0usize));
    let mut cut = false;
    while let Some((s, d)) = queue.pop_front() {
        if goal_met(&inst.goals, &s.1) {
            return Oracle::Length(d);
        }
        if d == max_depth {
            cut = true;
            continue;
        }
        for &mv in &moves {
            if let Some(next) = step(inst, &s, mv) {
                if seen.insert(key(&next)) {
                    if seen.len() > budget {
                        return Oracle::Undecided;
                    }
                    queue.push_back((next, d + 1));
                }
            }
        }
    }
    if cut {
        Oracle::Undecided
    } else {
        Oracle::None
    }
}

fn state_margin(o: &ObjectModel, c: &Cell, base: P2, deg: &[Deg]) -> f64 {
    let pts = joint_points(o, base, deg);
    let rects: Vec<[P2; 4]> = pts.windows(2).map(|w| link_corners(w[0], w[1], o.thickness)).collect();
    margin(c, rects.iter().flatten())
}

/// Moves `base` so that the state's margin to table edge `edge` (0: x min, 1: x max,
/// 2: y min, 3: y max) is exactly `m`.
fn at_margin(o: &ObjectModel, c: &Cell, base: P2, deg: &[Deg], edge: usize, m: f64) -> P2 {
    let pts = joint_points(o, base, deg);
    let corners: Vec<P2> = pts
        .windows(2)
        .flat_map(|w| link_corners(w[0], w[1], o.thickness))
        .collect();
    let (axis, high) = (edge / 2, edge % 2 == 1);
    let mut b = base;
    if high {
        let ext = corners.iter().map(|p| p[axis]).fold(f64::MIN, f64::max);
        b[axis] += c.table_max[axis] - m - ext;
    } else {
        let ext = corners.iter().map(|p| p[axis]).fold(f64::MAX, f64::min);
        b[axis] += c.table_min[axis] + m - ext;
    }
    b
}

/// A person's turn of a random link about its joint (link 1: the whole object),
/// by an arbitrary amount: 1 m°, half a step, one m° short of a step, or uniform.
fn disturb(rng: &mut Rng, start: &mut [Deg], g: u16) {
    let g = i64::from(g) * 1000;
    let sign = if rng.below(2) == 0 { 1 } else { -1 };
    let amount = sign
        * match rng.below(4) {
            0 => 1,
            1 => g / 2,
            2 => g - 1,
            _ => 1 + rng.below((g - 1) as usize) as i64,
        };
    let k = rng.below(start.len());
    for a in &mut start[k..] {
        *a = Deg::from_milli(i64::from(a.milli()) + amount);
    }
}

fn generate(rng: &mut Rng, object: &ObjectModel, g: u16, mode: Mode, off_grid: bool) -> Option<Instance> {
    let mut cell = baxter();
    let n = object.links();
    let k = 360 / g;
    let (lo, hi) = (cell.table_min, cell.table_max);
    let (start, mut base) = (0..2000).find_map(|_| {
        let mut start: Vec<Deg> = (0..n)
            .map(|_| Deg::whole(rng.below(usize::from(k)) as u16 * g))
            .collect();
        if off_grid {
            disturb(rng, &mut start, g);
        }
        let base = [
            lo[0] + rng.uniform() * (hi[0] - lo[0]),
            lo[1] + rng.uniform() * (hi[1] - lo[1]),
        ];
        check_configuration(object, &cell, base, &start)
            .is_empty()
            .then_some((start, base))
    })?;
    if rng.below(2) == 0 {
        let c = cell.edge_clearance;
        let m = [0.0, c, c - 1e-5, 1e-5, -0.5e-4, -artic_solver::geometry::tol::TABLE][rng.below(6)];
        base = at_margin(object, &cell, base, &start, rng.below(4), m);
        if !check_configuration(object, &cell, base, &start).is_empty() {
            return None;
        }
    }
    if rng.below(4) == 0 {
        // A link clearance (rule 2): exactly the start's own least distance
        // between non-adjacent cores, a hair either side of it, or 5 mm / 1 cm.
        let own = link_distance(object, &joint_points(object, base, &start), f64::INFINITY);
        let c = [0.005, 0.01, own, own + 1e-5, own - 1e-5][rng.below(5)];
        if (0.0..0.5).contains(&c) {
            cell.link_clearance = c;
        }
    }
    let mut inst = Instance {
        object: object.clone(),
        cell: cell.clone(),
        g,
        mode,
        start: start.clone(),
        base,
        goals: vec![None; n],
    };
    // The goal: a short random walk of moves the validator accepts.
    let length = 1 + rng.below(if n >= 7 { 2 } else { 3 });
    let moves = common::actions(mode, n);
    let mut s: State = (base, start.clone());
    for i in 0..length {
        let next: Vec<_> = moves
            .iter()
            .filter_map(|&mv| step(&inst, &s, mv).map(|s| (mv, s)))
            .collect();
        if next.is_empty() {
            break;
        }
        let (mv, after) = next[rng.below(next.len())].clone();
        let s_after = after;
        if i == 0 && rng.below(8) == 0 && mv.1 >= 1 && mv.1 <= n {
            // Gripper spacing exactly as the first move ends it (hold grasp to turn grasp).
            let (link, hold) = (mv.0, mv.1);
            let pts = joint_points(object, s_after.0, &s_after.1);
            let pivot = if hold < link { pts[link - 1] } else { pts[link] };
            let other = if hold < link { pts[hold - 1] } else { pts[hold] };
            let h = hold_grasp(pivot, other, object.lengths[hold - 1]);
            cell.min_gripper_spacing = dist(midpoint(pts[link - 1], pts[link]), h);
        }
        s = s_after;
    }
    let a = s.1;
    if rng.below(8) == 0 && n >= 2 {
        // The fold limit exactly at the start's largest fold (if below 180°).
        let fold = (1..n)
            .map(|i| {
                let d = (start[i].degrees() - start[i - 1].degrees()).rem_euclid(360.0);
                d.min(360.0 - d)
            })
            .fold(0.0, f64::max);
        if fold > 0.0 && fold < 180.0 {
            cell.max_fold_deg = fold;
        }
    }
    inst.cell = cell;
    let partial = rng.below(3) == 0;
    // Goals on grid angles only (a walk that leaves a link off the grid sets no goal there).
    let on_grid = |x: Deg| x.as_whole().filter(|d| d % g == 0);
    inst.goals = a
        .iter()
        .map(|&x| on_grid(x).filter(|_| !partial || rng.below(2) == 0))
        .collect();
    if inst.goals.iter().all(Option::is_none) {
        // The walk left every link off the grid: the last link to the grid angle below it.
        let below = (a[n - 1].milli() / (u32::from(g) * 1000)) as u16 * g;
        inst.goals[n - 1] = Some(below);
    }
    Some(inst)
}

/// Plans one instance and holds the answer against the oracle; the outcome's
/// name. `plain_first`: [`motion::plan_staged`]'s plain A* stage (0: the search
/// by bounded length with the base bound from the start).
fn check(inst: &Instance, plain_first: usize) -> Result<&'static str, String> {
    let n = inst.start.len();
    let p = Problem::from_degrees(inst.g, &vec![0; n], &inst.goals)
        .unwrap()
        .with_start(&inst.start)
        .unwrap();
    let space = GeoSpace::new(&p, inst.mode, &inst.object, &inst.cell);
    let limits = SearchLimits {
        max_expansions: 200_000,
        ..SearchLimits::default()
    };
    // The relaxation's proof that no plan exists (motion::unreachable_anywhere)
    // must never meet a plan, the planner's or breadth-first search's.
    let relaxed = motion::unreachable_anywhere(&p, inst.mode, &inst.object, &inst.cell, inst.base, limits);
    match motion::plan_staged(&space, inst.base, limits, plain_first) {
        Ok(_) if relaxed.is_some() => Err("the relaxation proves no plan, the planner found one".into()),
        Ok(steps) => {
            let plan = motion::to_plan(&p, inst.mode, inst.base, &steps);
            let file = PlanFile::from(&plan);
            validate(&p, inst.mode, &file).map_err(|e| format!("angle validator: {e}"))?;
            validate_geometry(&p, &file, &inst.object, &inst.cell, inst.base)
                .map_err(|e| format!("geometric validator: {e}"))?;
            merged_motions_are_one_grasp(&plan.actions, &inst.cell)?;
            // Every state keeps min(clearance, the margin of the state before it).
            let mut required =
                inst.cell
                    .edge_clearance
                    .min(state_margin(&inst.object, &inst.cell, inst.base, &inst.start));
            for (i, (_, _, s)) in steps.iter().enumerate() {
                let m = state_margin(&inst.object, &inst.cell, s.base(), &s.angles.degrees(inst.g));
                if m < required - 1e-9 {
                    return Err(format!("state {} has margin {m}, below {required}", i + 1));
                }
                required = required_margin(&inst.cell, m);
            }
            // And more than min(link clearance, the state before it's own least link distance) − NUM.
            let own = |base: P2, angles: &[Deg]| {
                link_distance(&inst.object, &joint_points(&inst.object, base, angles), f64::INFINITY)
            };
            let mut link_required = required_link_distance(&inst.cell, own(inst.base, &inst.start));
            for (i, (_, _, s)) in steps.iter().enumerate() {
                let d = own(s.base(), &s.angles.degrees(inst.g));
                if d <= link_required {
                    return Err(format!(
                        "state {} has links {d} m apart, not more than {link_required}",
                        i + 1
                    ));
                }
                link_required = required_link_distance(&inst.cell, d);
            }
            match bfs(inst, steps.len(), 400_000) {
                Oracle::Length(l) if l == steps.len() => Ok("same length"),
                other => Err(format!(
                    "planner: {} actions, breadth-first search: {other:?}",
                    steps.len()
                )),
            }
        }
        Err(SearchError::Exhausted { .. }) => match bfs(inst, usize::MAX, 60_000) {
            Oracle::None if relaxed.is_some() => Ok("no plan, confirmed, the relaxation too"),
            Oracle::None => Ok("no plan, confirmed"),
            Oracle::Undecided if relaxed.is_some() => Ok("no plan, oracle undecided, the relaxation proves none"),
            Oracle::Undecided => Ok("no plan, oracle undecided"),
            Oracle::Length(l) => Err(format!("planner: no plan; breadth-first search: {l} actions")),
        },
        Err(SearchError::StartRejected) => {
            if check_configuration(&inst.object, &inst.cell, inst.base, &inst.start).is_empty() {
                Err("the planner rejects a start the validator accepts".into())
            } else {
                Ok("start rejected by both")
            }
        }
        Err(SearchError::LimitReached { .. }) if relaxed.is_some() => match bfs(inst, usize::MAX, 60_000) {
            Oracle::Length(l) => Err(format!(
                "the relaxation proves no plan; breadth-first search: {l} actions"
            )),
            Oracle::None => Ok("budget reached, relaxation proves no plan, confirmed"),
            Oracle::Undecided => Ok("budget reached, relaxation proves no plan, oracle undecided"),
        },
        Err(SearchError::LimitReached { .. }) => Ok("budget reached"),
        Err(e) => Err(format!("planner: {e}")),
    }
}

/// Issue 15 §4: every arm motion articd sends for a plan (`plan::merge`) is one
/// grasp — each later action's grasp on the turned link is the first's, turned
/// with it about the same pivot — and the arm process's own reach check
/// (`arms_problem`, over the whole arc) accepts it.
fn merged_motions_are_one_grasp(actions: &[Action], cell: &Cell) -> Result<(), String> {
    let mut i = 0;
    for m in artic_solver::plan::merge(actions) {
        let run = &actions[i..i + m.steps()];
        i += m.steps();
        let (Some(pivot), Some(grasp)) = (m.pivot, m.grasp_turn) else {
            continue;
        };
        let mut turned = 0i64;
        for a in run {
            let at = artic_solver::geometry::rotate_point(grasp, pivot, (turned as f64 / 1000.0).to_radians());
            let g = a.grasp_turn.ok_or("an action without its grasp")?;
            let p = a.pivot.ok_or("an action without its pivot")?;
            if (at[0] - g[0]).hypot(at[1] - g[1]) > 1e-9 || (p[0] - pivot[0]).hypot(p[1] - pivot[1]) > 1e-9 {
                return Err(format!("motion {m:?}: action {} grasps at {g:?}, not {at:?}", a.step));
            }
            turned += i64::from(a.turned_milli());
        }
        let delta = (f64::from(m.turned_milli()) / 1000.0).to_radians();
        if let Some(why) = artic_solver::geometry::arms_problem(
            cell,
            m.arm_turn.zip(m.grasp_turn),
            m.arm_hold.zip(m.grasp_hold),
            pivot,
            delta,
        ) {
            return Err(format!("motion {m:?} refused by the arm's check: {why}"));
        }
    }
    Ok(())
}

/// `instances` per object × granularity × mode; panics with every disagreement.
fn run(objects: &[&str], instances: usize, seed: u64, off_grid: bool) {
    run_with(objects, instances, seed, off_grid, motion::PLAIN_FIRST);
}

fn run_with(objects: &[&str], instances: usize, seed: u64, off_grid: bool, plain_first: usize) {
    let mut rng = Rng::new(seed);
    let mut outcomes: std::collections::BTreeMap<&str, usize> = Default::default();
    let mut failures = Vec::new();
    for name in objects {
        let object = preset(name);
        for g in [90, 45, 30] {
            for mode in Mode::ALL {
                for _ in 0..instances {
                    let Some(inst) = generate(&mut rng, &object, g, mode, off_grid) else {
                        *outcomes.entry("no valid start generated").or_default() += 1;
                        continue;
                    };
                    match check(&inst, plain_first) {
                        Ok(what) => *outcomes.entry(what).or_default() += 1,
                        Err(why) => failures.push(format!(
                            "{name} {g}° {mode}: start {:?} base {:?} goals {:?} spacing {} fold {}: {why}",
                            inst.start, inst.base, inst.goals, inst.cell.min_gripper_spacing, inst.cell.max_fold_deg
                        )),
                    }
                }
            }
        }
    }
    eprintln!("{objects:?}: {outcomes:?}");
    assert!(
        failures.is_empty(),
        "{} disagreements:\n{}",
        failures.len(),
        failures.join("\n")
    );
    let compared = outcomes.get("same length").copied().unwrap_or(0);
    let total: usize = outcomes.values().sum();
    // Off the grid, goals of walks that end off the grid are often out of reach:
    // fewer lengths to compare, but each "no plan" confirmed by the oracle.
    let confirmed: usize = outcomes
        .iter()
        .filter(|(k, _)| k.starts_with("no plan, confirmed"))
        .map(|(_, v)| v)
        .sum();
    let (share, decided) = if off_grid { (5, 9) } else { (7, 0) };
    assert!(
        compared * 10 >= total * share && (compared + confirmed) * 10 >= total * decided,
        "too few instances compared on length: {outcomes:?}"
    );
}

#[test]
fn three_by_forty_plans_are_shortest() {
    run(&["3x40"], 60, 1, false);
}

#[test]
fn four_link_plans_are_shortest() {
    run(&["4x25"], 60, 2, false);
}

#[test]
fn five_link_plans_are_shortest() {
    run(&["5-link"], 60, 3, false);
}

#[test]
fn seven_link_plans_are_shortest() {
    run(&["7x20"], 40, 4, false);
}

/// The search by bounded length with the base bound (`motion::plan_staged`
/// with no plain stage): the answers at the default stage are rarely its.
#[test]
fn bounded_three_by_forty_plans_are_shortest() {
    run_with(&["3x40"], 40, 21, false, 0);
}

#[test]
fn bounded_four_link_plans_are_shortest() {
    run_with(&["4x25"], 40, 22, false, 0);
}

#[test]
fn bounded_five_link_plans_are_shortest() {
    run_with(&["5-link"], 40, 23, false, 0);
}

#[test]
fn bounded_seven_link_plans_are_shortest() {
    run_with(&["7x20"], 30, 24, false, 0);
}

/// Issue 15 §1: starts a person left off the grid, plans with partial moves.
#[test]
fn off_grid_three_by_forty_plans_are_shortest() {
    run(&["3x40"], 60, 11, true);
}

#[test]
fn off_grid_four_link_plans_are_shortest() {
    run(&["4x25"], 60, 12, true);
}

#[test]
fn off_grid_five_link_plans_are_shortest() {
    run(&["5-link"], 40, 13, true);
}

/// Issue 30's soak, episode 385 (seed 30), as articd perceived it: the 5-link
/// object off the grid at joints 0 and 2, link 5's tip at the table's edge. Its
/// goal needs a whole-object partial turn (joint 0), which from here pushes link
/// 5 over the edge: only after link 5 has turned away may it come. The planner
/// finds the plan breadth-first search finds, the validators accept it, and a
/// partial move in it follows a full step.
#[test]
fn an_off_grid_start_at_the_edge_makes_its_partial_move_after_turning_away_from_it() {
    let object = preset("5-link");
    let inst = Instance {
        object,
        cell: baxter(),
        g: 90,
        mode: Mode::Both,
        start: [185.45, 185.45, 271.086, 271.086, 181.086].map(Deg::nearest).to_vec(),
        base: [0.6988499550260955, 0.33346034711863454],
        goals: [270, 270, 0, 270, 270].map(Some).to_vec(),
    };
    assert_eq!(check(&inst, motion::PLAIN_FIRST), Ok("same length"));
    let p = Problem::from_degrees(90, &[0; 5], &inst.goals)
        .unwrap()
        .with_start(&inst.start)
        .unwrap();
    let space = GeoSpace::new(&p, inst.mode, &inst.object, &inst.cell);
    let steps = motion::plan_staged(&space, inst.base, SearchLimits::default(), motion::PLAIN_FIRST).unwrap();
    let plan = motion::to_plan(&p, inst.mode, inst.base, &steps);
    let partial: Vec<bool> = plan.actions.iter().map(|a| a.is_partial(90)).collect();
    assert!(
        partial.windows(2).any(|w| !w[0] && w[1]),
        "no partial move after a full step: {:?}",
        plan.actions
    );
}

/// Issue 30's soak (seed 30, episode 2): the 7 × 20 cm object at its goal, a
/// person turned link 6 by +49.3°. In both mode the full search meets millions
/// of base points and runs out of budget; the relaxation (a table and reach
/// that never limit a move, `motion::unreachable_anywhere`) proves that no plan
/// exists, and the planner says so.
#[test]
fn a_goal_out_of_reach_off_the_grid_is_proven_so_when_the_budget_runs_out() {
    use artic_solver::planner::{self, Geometry, PlanError, Request};
    let object = preset("7x20");
    let cell = baxter();
    let start = [270.0, 180.0, 180.0, 90.0, 0.0, 139.3, 229.3].map(Deg::nearest);
    let goals = [270, 180, 180, 90, 0, 90, 180].map(Some);
    let p = Problem::from_degrees(90, &[0; 7], &goals)
        .unwrap()
        .with_start(&start)
        .unwrap();
    let base = [0.7, 0.3];
    let limits = SearchLimits::default();
    let space = GeoSpace::new(&p, Mode::Both, &object, &cell);
    assert!(
        matches!(
            motion::plan(&space, base, limits),
            Err(SearchError::LimitReached { .. })
        ),
        "the full search alone no longer runs out of budget here: the test must find another instance"
    );
    let proven = motion::unreachable_anywhere(&p, Mode::Both, &object, &cell, base, limits);
    assert!(proven.is_some(), "the relaxation did not prove it");
    let geometry = Geometry {
        object: &object,
        cell: &cell,
        base,
    };
    match planner::plan(&Request::geometric(&p, Mode::Both, geometry)) {
        Err(PlanError::NoPlan(why)) => assert!(why.contains("never limit"), "{why}"),
        other => panic!("expected a proven no-plan, got {other:?}"),
    }
}
