//! Between protocol payloads and the solver core's types. Call only on messages
//! that passed [`crate::check`].

use artic_solver::model::ArmSide;
use artic_solver::model::{Deg, Mode, Problem, Side, Strategy};
use artic_solver::plan::{Action, Plan};

use crate::protocol::*;
use artic_solver::planner::Backend;

pub fn mode_code(m: Mode) -> u8 {
    match m {
        Mode::Forward => mode::FORWARD,
        Mode::Backward => mode::BACKWARD,
        Mode::Both => mode::BOTH,
    }
}

pub fn mode_of(code: u8) -> Option<Mode> {
    match code {
        mode::FORWARD => Some(Mode::Forward),
        mode::BACKWARD => Some(Mode::Backward),
        mode::BOTH => Some(Mode::Both),
        _ => None,
    }
}

fn arm_code(a: Option<ArmSide>) -> u8 {
    match a {
        None => arm::NONE,
        Some(ArmSide::Left) => arm::LEFT,
        Some(ArmSide::Right) => arm::RIGHT,
    }
}

fn arm_of(code: u8) -> Option<ArmSide> {
    match code {
        arm::LEFT => Some(ArmSide::Left),
        arm::RIGHT => Some(ArmSide::Right),
        _ => None,
    }
}

/// The side code of an action: forward when the held link is the one before.
pub fn side_code(a: &Action) -> u8 {
    side_code_of(a.side())
}

/// The wire code of a side (0 forward, 1 backward).
pub fn side_code_of(side: Side) -> u8 {
    match side {
        Side::Forward => 0,
        Side::Backward => 1,
    }
}

pub fn side_of(code: u8) -> Side {
    if code == 0 {
        Side::Forward
    } else {
        Side::Backward
    }
}

/// One plan action as a protocol record (angles exact, in millidegrees).
pub fn record(a: &Action) -> ActionRecord {
    ActionRecord {
        step: a.step as u16,
        link: a.link,
        hold: a.hold,
        from_mdeg: a.from.milli(),
        to_mdeg: a.to.milli(),
        side: side_code(a),
        has_execution: u8::from(a.arm_turn.is_some()),
        arm_hold: arm_code(a.arm_hold),
        arm_turn: arm_code(a.arm_turn),
        steps: a.merged.map_or(0, |m| m.steps),
        turn_mdeg: a.merged.map_or(0, |m| m.turn_milli),
        grasp_hold: a.grasp_hold.unwrap_or_default(),
        grasp_turn: a.grasp_turn.unwrap_or_default(),
        pivot: a.pivot.unwrap_or_default(),
    }
}

/// A protocol record as a plan action.
pub fn action(r: &ActionRecord) -> Action {
    let exec = r.has_execution == 1;
    Action {
        step: usize::from(r.step),
        link: r.link,
        hold: r.hold,
        from: Deg::from_milli(i64::from(r.from_mdeg)),
        to: Deg::from_milli(i64::from(r.to_mdeg)),
        arm_hold: if exec { arm_of(r.arm_hold) } else { None },
        arm_turn: if exec { arm_of(r.arm_turn) } else { None },
        grasp_hold: (exec && r.arm_hold != arm::NONE).then_some(r.grasp_hold),
        grasp_turn: exec.then_some(r.grasp_turn),
        pivot: exec.then_some(r.pivot),
        merged: (r.steps >= 2).then_some(artic_solver::plan::Merged {
            steps: r.steps,
            turn_milli: r.turn_mdeg,
        }),
    }
}

/// What a `PlanReply::status` code says (docs/ipc.md).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReplyStatus {
    /// `actions[..length]` is a plan.
    Plan,
    /// Proven: no plan exists.
    NoPlan,
    /// The deadline passed first.
    Timeout,
    /// The request was malformed.
    Invalid,
    /// The worker failed.
    Error,
    /// The search budget ran out; a plan may exist.
    Budget,
}

impl ReplyStatus {
    /// The status of a code (`None` for codes this version does not know; a
    /// checked reply has none).
    pub fn of(code: u8) -> Option<Self> {
        Some(match code {
            status::PLAN => ReplyStatus::Plan,
            status::NO_PLAN => ReplyStatus::NoPlan,
            status::TIMEOUT => ReplyStatus::Timeout,
            status::INVALID => ReplyStatus::Invalid,
            status::ERROR => ReplyStatus::Error,
            status::BUDGET => ReplyStatus::Budget,
            _ => return None,
        })
    }

    /// Its name in docs/ipc.md.
    pub fn name(self) -> &'static str {
        match self {
            ReplyStatus::Plan => "PLAN",
            ReplyStatus::NoPlan => "NO_PLAN",
            ReplyStatus::Timeout => "TIMEOUT",
            ReplyStatus::Invalid => "INVALID",
            ReplyStatus::Error => "ERROR",
            ReplyStatus::Budget => "BUDGET",
        }
    }
}

/// Fills a request for `problem` in `mode` (ids, deadline and backend are the caller's).
pub fn fill_request(r: &mut PlanRequest, problem: &Problem, mode: Mode) {
    let n = problem.links();
    assert!(n <= MAX_LINKS, "{n} links exceed the protocol's {MAX_LINKS}");
    r.version = PROTOCOL_VERSION;
    r.mode = mode_code(mode);
    r.granularity = problem.granularity;
    r.links = n as u16;
    let g = problem.granularity;
    let start = problem.start_deg();
    for i in 0..MAX_LINKS {
        r.start_mdeg[i] = start.get(i).map_or(0, |d| d.milli());
        r.goal_deg[i] = problem.goals.get(i).copied().flatten().map_or(NO_GOAL, |s| s * g);
    }
}

/// A plan request in the solver's terms (codes converted here, once).
#[derive(Clone, Debug, PartialEq)]
pub struct PlanQuery {
    pub problem: Problem,
    pub mode: Mode,
    pub backend: Backend,
    /// Plan with the object and cell models (native backend only).
    pub geometry: bool,
    /// For clingo.
    pub strategy: Strategy,
    /// The object's base point p(0), metres.
    pub base: [f64; 2],
}

/// A checked request as a [`PlanQuery`]; an unknown code is an error, never a default.
pub fn plan_query(r: &PlanRequest) -> Result<PlanQuery, String> {
    let n = usize::from(r.links);
    let goals: Vec<Option<u16>> = r.goal_deg[..n].iter().map(|&g| (g != NO_GOAL).then_some(g)).collect();
    let start: Vec<Deg> = r.start_mdeg[..n]
        .iter()
        .map(|&m| Deg::from_milli(i64::from(m)))
        .collect();
    let problem = Problem::from_degrees(r.granularity, &vec![0; n], &goals)
        .and_then(|p| p.with_start(&start))
        .map_err(|e| e.to_string())?;
    let mode = mode_of(r.mode).ok_or_else(|| format!("unknown mode code {}", r.mode))?;
    let backend = match r.backend {
        backend::NATIVE => Backend::Native,
        backend::CLINGO => Backend::Clingo,
        c => return Err(format!("unknown backend code {c}")),
    };
    let geometry = match r.geometry {
        0 => false,
        1 => true,
        c => return Err(format!("geometry flag {c} (0 or 1)")),
    };
    let strategy = match r.strategy {
        strategy::INCREMENTAL => Strategy::Incremental,
        strategy::RESTART => Strategy::Restart,
        strategy::OPTSAT => Strategy::Optsat,
        strategy::CHOICE => Strategy::Choice,
        c => return Err(format!("unknown strategy code {c}")),
    };
    Ok(PlanQuery {
        problem,
        mode,
        backend,
        geometry,
        strategy,
        base: r.base,
    })
}

/// The wire code of a backend.
pub fn backend_code(b: Backend) -> u8 {
    match b {
        Backend::Native => backend::NATIVE,
        Backend::Clingo => backend::CLINGO,
    }
}

/// Writes a plan into a reply (status PLAN). Errors when it does not fit.
pub fn fill_reply(reply: &mut PlanReply, plan: &Plan) -> Result<(), String> {
    if plan.actions.len() > MAX_ACTIONS {
        return Err(format!(
            "a plan of {} actions exceeds the protocol's {MAX_ACTIONS}",
            plan.actions.len()
        ));
    }
    reply.status = status::PLAN;
    reply.mode = mode_code(plan.mode);
    reply.optimal = u8::from(plan.optimal);
    reply.length = plan.actions.len() as u32;
    reply.motions = plan.arm_motions() as u32;
    for (slot, a) in reply.actions.iter_mut().zip(&plan.actions) {
        *slot = record(a);
    }
    Ok(())
}

/// The actions of a checked reply.
pub fn reply_actions(reply: &PlanReply) -> Vec<Action> {
    reply.actions[..reply.length as usize].iter().map(action).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use artic_solver::exact;

    #[test]
    fn requests_and_plans_round_trip() {
        let problem = Problem::from_degrees(
            90,
            &[90, 180, 180, 270, 270],
            &[Some(270), Some(270), Some(180), Some(270), Some(270)],
        )
        .unwrap();
        for mode in Mode::ALL {
            let mut r = PlanRequest {
                request_id: 1,
                deadline_ns: 1,
                ..Default::default()
            };
            fill_request(&mut r, &problem, mode);
            assert_eq!(crate::check::plan_request(&r), Ok(()));
            let q = plan_query(&r).unwrap();
            assert_eq!(
                (&q.problem, q.mode, q.backend, q.geometry),
                (&problem, mode, Backend::Native, false)
            );
            for bad in [
                |r: &mut PlanRequest| r.backend = 2,
                |r: &mut PlanRequest| r.geometry = 2,
                |r: &mut PlanRequest| r.strategy = 4,
            ] {
                let mut b = r;
                bad(&mut b);
                assert!(plan_query(&b).is_err());
            }
            let moves = exact::plan(problem.steps(), &problem.initial, &problem.goals, mode).unwrap();
            let plan = Plan::from_moves(&problem, mode, &moves, true);
            let mut reply = PlanReply::default();
            fill_reply(&mut reply, &plan).unwrap();
            assert_eq!(crate::check::plan_reply(&reply, 5), Ok(()));
            let back = reply_actions(&reply);
            assert_eq!(back, plan.actions);
            let replayed = Plan {
                actions: back,
                ..plan.clone()
            };
            assert_eq!(replayed.moves(), moves);
        }
    }

    #[test]
    fn execution_fields_survive() {
        let a = Action {
            step: 1,
            link: 3,
            hold: 2,
            from: 0.into(),
            to: 90.into(),
            arm_hold: Some(ArmSide::Left),
            arm_turn: Some(ArmSide::Right),
            grasp_hold: Some([0.1, 0.2]),
            grasp_turn: Some([0.3, 0.4]),
            pivot: Some([0.5, 0.6]),
            merged: None,
        };
        assert_eq!(action(&record(&a)), a);
        // A merged motion of three steps turning 270°: beyond the short way.
        let long = Action {
            to: 270.into(),
            merged: Some(artic_solver::plan::Merged {
                steps: 3,
                turn_milli: 270_000,
            }),
            ..a
        };
        let r = record(&long);
        assert_eq!((r.steps, r.turn_mdeg), (3, 270_000));
        assert_eq!(
            crate::check::arm_command(
                &ArmCommand {
                    action: r,
                    command_id: 1,
                    kind: 1,
                    timeout_ms: 1,
                    ..Default::default()
                },
                5
            ),
            Ok(())
        );
        assert_eq!(action(&r), long);
        assert_eq!(action(&r).turned_milli(), 270_000);
        // The turn must end at `to`, and a plan reply never carries merged motions.
        let bad = ActionRecord {
            turn_mdeg: 180_000,
            ..r
        };
        assert!(crate::check::arm_command(
            &ArmCommand {
                action: bad,
                command_id: 1,
                kind: 1,
                timeout_ms: 1,
                ..Default::default()
            },
            5
        )
        .is_err());
        let mut reply = PlanReply {
            length: 1,
            ..Default::default()
        };
        reply.actions[0] = r;
        assert!(crate::check::plan_reply(&reply, 5).is_err());
        let link1 = Action {
            hold: 0,
            link: 1,
            arm_hold: None,
            grasp_hold: None,
            ..a
        };
        assert_eq!(action(&record(&link1)), link1);
    }
}
