//! The plan validator (the paper used VAL): replays a plan on the KB's initial
//! configuration and reports the first error by step.
//!
//! It is written against the plan's *written* form — link, held link, from and
//! to angles in degrees — and re-implements the turning rule on its own (it does
//! not call [`crate::model::Move::apply`]), so that a bug in the planners' move
//! code cannot hide itself here.

use crate::model::{Deg, Mode, Move, Problem};
use crate::plan::{Action, Plan, PlanFile};

/// Where and why a plan is invalid; `step` is `None` for whole-plan errors.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{}{message}", step.map(|s| format!("step {s}: ")).unwrap_or_default())]
pub struct ValidationError {
    pub step: Option<usize>,
    pub message: String,
}

fn at(step: usize, message: String) -> ValidationError {
    ValidationError {
        step: Some(step),
        message,
    }
}

fn whole(message: String) -> ValidationError {
    ValidationError { step: None, message }
}

/// Replays `plan` in `mode` from the initial configuration of `problem`.
/// Returns the visited configurations (degrees) when every action is legal and
/// the goals hold at the end.
pub fn validate(problem: &Problem, mode: Mode, plan: &PlanFile) -> Result<Vec<Vec<Deg>>, ValidationError> {
    let g = problem.granularity;
    if let Some(pg) = plan.granularity {
        if pg != problem.granularity {
            return Err(whole(format!("the plan is for granularity {pg}° but the KB has {g}°")));
        }
    }
    if let Some(len) = plan.length {
        if len != plan.actions.len() {
            return Err(whole(format!(
                "the plan says length {len} but has {} actions",
                plan.actions.len()
            )));
        }
    }
    let n = problem.links();
    let mut replay = Replay {
        g: i64::from(g) * i64::from(Deg::MILLI),
        cfg: problem.start_deg().iter().map(|d| i64::from(d.milli())).collect(),
    };
    let mut visited = vec![replay.state()];
    for (i, a) in plan.actions.iter().enumerate() {
        let step = i + 1;
        check_action(step, a, n, mode, &mut replay)?;
        visited.push(replay.state());
    }
    if let Some(states) = &plan.states {
        if states.len() != visited.len() {
            return Err(whole(format!(
                "the plan lists {} states but {} actions pass through {}",
                states.len(),
                plan.actions.len(),
                visited.len()
            )));
        }
        if let Some((i, _)) = states.iter().zip(&visited).enumerate().find(|(_, (s, v))| s != v) {
            return Err(whole(format!(
                "state {i} of the plan is {} but replaying the actions gives {}",
                written(&states[i]),
                written(&visited[i])
            )));
        }
    }
    let unmet: Vec<String> = problem
        .goals
        .iter()
        .enumerate()
        .filter_map(|(i, goal)| {
            goal.and_then(|goal| {
                let want = Deg::whole(goal * problem.granularity);
                let at = visited.last().expect("the start is visited")[i];
                (at != want).then(|| format!("link {} is at {at}° (goal {want}°)", i + 1))
            })
        })
        .collect();
    if !unmet.is_empty() {
        return Err(whole(format!(
            "after the last action the goals do not hold: {}",
            unmet.join(", ")
        )));
    }
    Ok(visited)
}

/// `[90, 37.5, 180]`.
fn written(state: &[Deg]) -> String {
    let items: Vec<String> = state.iter().map(Deg::to_string).collect();
    format!("[{}]", items.join(", "))
}

/// The validator's own replay (millidegrees, exact), written from
/// docs/geometry.md's off-grid model: about a joint off the grid a partial move
/// onto the grid, about a joint on the grid a full step, in any order.
struct Replay {
    /// One step, millidegrees.
    g: i64,
    cfg: Vec<i64>,
}

impl Replay {
    fn state(&self) -> Vec<Deg> {
        self.cfg.iter().map(|&m| Deg::from_milli(m)).collect()
    }

    /// The absolute angle of link `i` (1-based; 0 is the fixed reference at 0°).
    fn angle(&self, i: usize) -> i64 {
        if i == 0 {
            0
        } else {
            self.cfg[i - 1]
        }
    }
}

/// Validates a planner's moves as the plan they are written as (actions and
/// states in degrees), in the plan's own mode.
pub fn validate_moves(problem: &Problem, mode: Mode, moves: &[Move]) -> Result<Vec<Vec<Deg>>, ValidationError> {
    validate(
        problem,
        mode,
        &PlanFile::from(&Plan::from_moves(problem, mode, moves, true)),
    )
}

/// Re-checks a plan physically against the one definition of "executable"
/// (docs/geometry.md), with the code of [`crate::geometry`] (not the planner's):
/// every state free of self-collision, on the table, reachable, within the fold
/// limit; every turn's sweep clear over the whole arc and keeping the edge
/// clearance (or, from a state inside it, the state's own margin); the
/// recorded base points, pivots and grasp points consistent with the replay,
/// and the named arms executing the turn (reach along the arc, spacing, order).
/// An action without arms is executable when one of the two assignments of the
/// definition works. `base` is p(0) at the start. Call after [`validate`]
/// (which checks the angles).
pub fn validate_geometry(
    problem: &Problem,
    plan: &PlanFile,
    object: &crate::geometry::ObjectModel,
    cell: &crate::geometry::Cell,
    base: [f64; 2],
) -> Result<(), ValidationError> {
    use crate::geometry::check_configuration;
    object.fits(problem.links()).map_err(whole)?;
    let mut angles: Vec<Deg> = problem.start_deg();
    let mut base = base;
    if let Some(v) = check_configuration(object, cell, base, &angles).first() {
        return Err(whole(format!(
            "the initial configuration violates {}: {}",
            v.rule, v.message
        )));
    }
    for (i, a) in plan.actions.iter().enumerate() {
        let step = i + 1;
        (base, angles) =
            geometric_step(problem.granularity, object, cell, base, &angles, a).map_err(|m| at(step, m))?;
        if let Some(bases) = &plan.bases {
            match bases.get(step) {
                Some(&b) if close(b, base) => {}
                other => {
                    return Err(at(
                        step,
                        format!("the plan's base point {other:?} is not the replayed {base:?}"),
                    ))
                }
            }
        }
    }
    Ok(())
}

fn close(a: [f64; 2], b: [f64; 2]) -> bool {
    (a[0] - b[0]).abs() < 1e-6 && (a[1] - b[1]).abs() < 1e-6
}

/// One action checked physically from the executable state `angles` (degrees)
/// with base point `base` (rules 1–5 of docs/geometry.md); the state after it.
/// The action's angles must already be valid ([`validate`]).
pub fn geometric_step(
    granularity: u16,
    object: &crate::geometry::ObjectModel,
    cell: &crate::geometry::Cell,
    base: [f64; 2],
    angles: &[Deg],
    a: &Action,
) -> Result<([f64; 2], Vec<Deg>), String> {
    use crate::geometry::{
        check_configuration, joint_points, state_link_distance, state_margin, swept_problem, tol, HOLD_OFFSET,
    };
    use crate::model::ArmSide;
    let pts = joint_points(object, base, angles);
    let n = angles.len();
    let link = usize::from(a.link);
    let mv = a.to_move(granularity);
    let (pivot, turned) = (pts[mv.joint()], mv.turned(n));
    let forward = mv.side == crate::model::Side::Forward;
    // The turn as written (validate checked it: one step, or a partial move onto the grid).
    let turned_deg = f64::from(a.turned_milli()) / f64::from(Deg::MILLI);
    let delta = turned_deg.to_radians();
    if let Some(p) = a.pivot {
        if !close(p, pivot) {
            return Err(format!("the plan's pivot {p:?} is not the joint point {pivot:?}"));
        }
    }
    // Rule 1: the fold at the turned joint must not pass beyond the limit during the turn.
    let (lo, hi) = (mv.joint(), mv.joint() + 1);
    if lo >= 1 && hi <= n {
        let rel = crate::geometry::relative_deg(angles[hi - 1].degrees() - angles[lo - 1].degrees());
        let end = rel + if forward { turned_deg } else { -turned_deg };
        if rel.min(end) < -cell.max_fold_deg - tol::NUM || rel.max(end) > cell.max_fold_deg + tol::NUM {
            return Err(format!(
                "links {lo} and {hi} fold beyond {}° during the turn",
                cell.max_fold_deg
            ));
        }
    }
    // Rules 2 and 3: the sweep keeps min(edge clearance, the state's own margin)
    // and min(link clearance, the state's own least link distance).
    let required = crate::geometry::required_margin(cell, state_margin(object, cell, &pts));
    let link_required = state_link_distance(object, cell, &pts);
    if let Some(problem) = swept_problem(
        object,
        cell,
        &pts,
        turned.clone(),
        pivot,
        delta,
        required,
        link_required,
    ) {
        return Err(problem);
    }
    // Rule 5: the definition's grasps — the turned link's middle, the held link
    // HOLD_OFFSET from the pivot — and the arms executing the turn. A plan's
    // grasps must be those (within 1 µm: a plan may be written rounded); the checks
    // use the exact points, so rounding never decides an equality.
    let held = usize::from(a.hold);
    let has_hold = held >= 1 && held <= n;
    let (turn, hold) = crate::geometry::grasps(object, &pts, mv);
    if let Some(grasp) = a.grasp_turn {
        if !close(grasp, turn) {
            return Err(format!(
                "the turning grasp {grasp:?} is not the middle {turn:?} of link {link}"
            ));
        }
    }
    if let Some(grasp) = a.grasp_hold {
        match hold {
            Some(h) if close(grasp, h) => {}
            _ => {
                return Err(format!(
                    "the holding grasp {grasp:?} is not on link {held}, {HOLD_OFFSET} m from the joint"
                ))
            }
        }
    }
    // (turning arm and grasp, holding arm and grasp) to try.
    type Grip = Option<(ArmSide, [f64; 2])>;
    let assignments: Vec<(Grip, Grip)> = match a.arm_turn {
        Some(side) => vec![(Some((side, turn)), a.arm_hold.zip(hold))],
        // No arms in the plan: both assignments, in the definition's order.
        None => [(ArmSide::Left, ArmSide::Right), (ArmSide::Right, ArmSide::Left)]
            .into_iter()
            .map(|(h, t)| (Some((t, turn)), hold.map(|p| (h, p))))
            .collect(),
    };
    if has_hold && assignments.iter().any(|(_, h)| h.is_none()) {
        return Err(format!("the action names no arm holding link {held}"));
    }
    let problems: Vec<String> = assignments
        .iter()
        .map_while(|&(turn, hold)| crate::geometry::arms_problem(cell, turn, hold, pivot, delta))
        .collect();
    if problems.len() == assignments.len() {
        return Err(problems.join("; and with the other assignment, "));
    }
    // Replay, then rule 4: the state after the action.
    let mut after = angles.to_vec();
    for j in turned {
        after[j] = Deg::from_milli(i64::from(after[j].milli()) + i64::from(a.turned_milli()));
    }
    let base = if forward {
        base
    } else {
        crate::geometry::rotate_point(base, pivot, delta)
    };
    if let Some(v) = check_configuration(object, cell, base, &after).first() {
        return Err(format!(
            "the configuration after the action violates {}: {}",
            v.rule, v.message
        ));
    }
    Ok((base, after))
}

fn check_action(step: usize, a: &Action, n: usize, mode: Mode, r: &mut Replay) -> Result<(), ValidationError> {
    if a.step != step {
        return Err(at(step, format!("the action is numbered {} (expected {step})", a.step)));
    }
    let link = usize::from(a.link);
    if link == 0 || link > n {
        return Err(at(
            step,
            format!("link {link} does not exist (the object has links 1..{n})"),
        ));
    }
    let hold = usize::from(a.hold);
    let forward = hold + 1 == link;
    let backward = hold == link + 1 && hold <= n;
    if !forward && !backward {
        return Err(at(
            step,
            format!(
                "link {link} turns holding {hold}, which is not an adjacent link (expected {} or {})",
                link - 1,
                link + 1
            ),
        ));
    }
    let allowed = match mode {
        Mode::Forward => forward,
        Mode::Backward => backward,
        Mode::Both => true,
    };
    if !allowed {
        let kind = if forward { "forward" } else { "backward" };
        return Err(at(
            step,
            format!("a {kind} move (link {link} holding {hold}) is not allowed in {mode} mode"),
        ));
    }
    let current = Deg::from_milli(r.angle(link));
    if a.from != current {
        return Err(at(
            step,
            format!("link {link} is at {current}°, not at {}° as the action says", a.from),
        ));
    }
    // The turn, in (−180°, 180°].
    let turn = i64::from(Deg::TURN);
    let mut amount = (i64::from(a.to.milli()) - i64::from(a.from.milli())).rem_euclid(turn);
    if 2 * amount > turn {
        amount -= turn;
    }
    // The joint between the turned and the held link, and whether it is on the grid.
    let joint_angle = |r: &Replay| (r.angle(link) - r.angle(hold)).rem_euclid(r.g);
    let on_grid = joint_angle(r) == 0;
    let g = r.g;
    let deg = |m: i64| Deg::from_milli(m);
    if amount.abs() == g {
        if !on_grid {
            return Err(at(
                step,
                format!(
                    "links {} and {} meet off the grid ({}° above it): the first turn there must be a partial move onto the grid",
                    link.min(hold),
                    link.max(hold),
                    deg(joint_angle(r))
                ),
            ));
        }
    } else {
        let whole_step = deg(g);
        if on_grid || amount == 0 || amount.abs() > g {
            let why = if amount == 0 || amount.abs() > g {
                format!("which is not one step of {whole_step}°")
            } else {
                format!(
                    "less than one step of {whole_step}°, but links {} and {} meet on the grid",
                    link.min(hold),
                    link.max(hold)
                )
            };
            return Err(at(
                step,
                format!("link {link} turns from {}° to {}°, {why}", a.from, a.to),
            ));
        }
    }
    let turned = if forward { link..=n } else { 1..=link };
    for i in turned {
        r.cfg[i - 1] = (r.cfg[i - 1] + amount).rem_euclid(turn);
    }
    if amount.abs() != g && joint_angle(r) != 0 {
        return Err(at(
            step,
            format!(
                "link {link} turns from {}° to {}°, a partial move that does not end on the grid",
                a.from, a.to
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::read_plan;

    fn fig4() -> Problem {
        Problem::from_degrees(90, &[90, 180, 180, 270, 270], &[270, 270, 180, 270, 270].map(Some)).unwrap()
    }

    /// Paper Figure 6's plan validates in forward mode.
    #[test]
    fn figure6_plan_is_valid() {
        let plan = read_plan("changeAngle(2,1,90,180,1). changeAngle(1,0,180,90,2). changeAngle(3,2,90,180,3). changeAngle(1,0,270,180,4).").unwrap();
        let states = validate(&fig4(), Mode::Forward, &plan).unwrap();
        assert_eq!(states.last().unwrap(), &vec![270, 270, 180, 270, 270]);
    }

    #[test]
    fn errors_are_located_by_step() {
        let p = fig4();
        let bad = |text: &str, mode: Mode| validate(&p, mode, &read_plan(text).unwrap()).unwrap_err();
        let e = bad("changeAngle(2,1,90,180,1). changeAngle(1,0,180,0,2).", Mode::Forward);
        assert_eq!(e.step, Some(2));
        assert!(e.message.contains("at 90°"), "{e}");
        assert_eq!(bad("changeAngle(2,3,90,180,1).", Mode::Forward).step, Some(1));
        assert!(bad("changeAngle(2,3,90,180,1).", Mode::Forward)
            .message
            .contains("backward"));
        assert!(bad("changeAngle(2,4,90,180,1).", Mode::Both)
            .message
            .contains("not an adjacent"));
        assert!(bad("changeAngle(5,6,180,270,1).", Mode::Both)
            .message
            .contains("not an adjacent"));
        assert!(bad("changeAngle(2,1,0,180,1).", Mode::Forward)
            .message
            .contains("not one step"));
        assert!(bad("changeAngle(9,8,0,90,1).", Mode::Forward)
            .message
            .contains("does not exist"));
        let e = bad("changeAngle(2,1,90,180,1).", Mode::Forward);
        assert_eq!(e.step, None);
        assert!(e.message.contains("link 1 is at 90°"), "{e}");
    }
}
