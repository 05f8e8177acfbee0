//! The state machine without processes or clocks: scenarios of the paper's loop,
//! each failure path, and random event sequences checked against the safety
//! rules and the documented diagram.

use std::collections::BTreeSet;

use artic_solver::exact;
use artic_solver::model::{Deg, Mode, Problem};
use artic_solver::plan::{Action, Plan};
use artic_solver::planner;
use proptest::prelude::*;

use super::*;
use artic_protocol::supervisor::STATE_NAMES;

const START: [u16; 5] = [90, 180, 180, 270, 270];
const GOAL: [u16; 5] = [270, 270, 180, 270, 270];

fn params() -> Params {
    Params {
        granularity: 90,
        tolerance: Deg::nearest(3.0),
        same: Deg::nearest(1.5),
        goals: GOAL.iter().map(|&g| Some(g)).collect(),
        mode: Mode::Both,
        command_timeout_ms: 5000,
        verify_timeout_ms: 1000,
        camera_timeout_ms: 500,
        recovery_timeout_ms: 3000,
        max_plan_failures: 3,
        fault_retry_ms: 2000,
        blind_stop_ms: 400,
    }
}

/// Exact angles of whole degrees (or exact already).
fn c<A: Copy + Into<Deg>>(a: &[A]) -> Config {
    a.iter().map(|&x| x.into()).collect()
}

/// A shortest plan from `from` (independent of the machine: the closed form on
/// the grid, the off-grid planner from anywhere else).
fn plan_from<A: Copy + Into<Deg>>(from: &[A]) -> Vec<Action> {
    // The property tests ask for the plans of a handful of configurations tens of
    // thousands of times: each is planned once per thread.
    thread_local! {
        static PLANS: std::cell::RefCell<std::collections::HashMap<Config, Vec<Action>>> = Default::default();
    }
    let from = c(from);
    if let Some(p) = PLANS.with(|m| m.borrow().get(&from).cloned()) {
        return p;
    }
    let plan = plan_uncached(&from);
    PLANS.with(|m| m.borrow_mut().insert(from, plan.clone()));
    plan
}

fn plan_uncached(from: &[Deg]) -> Vec<Action> {
    let goals: Vec<Option<u16>> = GOAL.iter().map(|&g| Some(g)).collect();
    let p = Problem::from_degrees(90, &vec![0; from.len()], &goals)
        .unwrap()
        .with_start(from)
        .unwrap();
    if p.off_grid.is_some() {
        return planner::plan(&planner::Request::exact(&p, Mode::Both)).unwrap().actions;
    }
    let moves = exact::plan(p.steps(), &p.initial, &p.goals, Mode::Both).unwrap();
    Plan::from_moves(&p, Mode::Both, &moves, true).actions
}

/// Figure 4 after a person turned link 3 by +37.5° (config/kb/off-grid.lp), and
/// the same read with 1.4° of noise on links 3–5 (within the tolerance).
fn off_grid(noise: f64) -> Config {
    [90.0, 180.0, 217.5 + noise, 307.5 + noise, 307.5 + noise]
        .iter()
        .map(|&d| Deg::nearest(d))
        .collect()
}

fn perceived<A: Copy + Into<Deg>>(cfg: &[A], at_ms: u64) -> Event {
    Event::Perceived {
        config: c(cfg),
        base: [0.7, 0.3],
        at_ms,
    }
}

/// A running supervisor with the arm connected and fresh frames at t = 0.
fn running() -> Supervisor {
    let mut s = Supervisor::new(params());
    s.handle(Event::ArmPresence(true));
    s.handle(Event::Started);
    s.handle(Event::Tick {
        now_ms: 0,
        last_frame_ms: Some(0),
    });
    assert_eq!(s.state, State::AwaitingPerception);
    s
}

fn only_request(cmds: &[Command]) -> (u64, Config) {
    let r: Vec<_> = cmds
        .iter()
        .filter_map(|c| match c {
            Command::RequestPlan { request, from, .. } => Some((*request, from.clone())),
            _ => None,
        })
        .collect();
    assert_eq!(r.len(), 1, "{cmds:?}");
    r[0].clone()
}

fn only_execute(cmds: &[Command]) -> (u64, Action) {
    let r: Vec<_> = cmds
        .iter()
        .filter_map(|c| match c {
            Command::Execute { command, action, .. } => Some((*command, *action)),
            _ => None,
        })
        .collect();
    assert_eq!(r.len(), 1, "{cmds:?}");
    r[0]
}

/// Runs the current plan to the end as a perfect arm and camera would.
fn run_plan(s: &mut Supervisor, mut cmds: Vec<Command>, t: &mut u64) {
    loop {
        if s.state == State::GoalReached {
            return;
        }
        let (command, _) = only_execute(&cmds);
        let State::Executing { last, .. } = s.state else {
            panic!("{:?}", s.state)
        };
        let after = s.plan.as_ref().unwrap().states[last + 1].clone();
        assert!(s
            .handle(Event::Arm {
                command,
                event: ArmEvent::Accepted
            })
            .0
            .is_empty());
        *t += 10;
        s.handle(Event::NotDiscrete {
            reason: "moving".into(),
            at_ms: *t,
        });
        let (c, _) = s.handle(Event::Arm {
            command,
            event: ArmEvent::Succeeded,
        });
        // The motion ended: perceive again, from frames captured from now on.
        assert_eq!(c, vec![Command::Reperceive]);
        assert!(matches!(s.state, State::Verifying { .. }));
        *t += 10;
        cmds = s.handle(perceived(&after, *t)).0;
    }
}

#[test]
fn figure4_reaches_its_goal_action_by_action() {
    let mut s = running();
    let (c, tr) = s.handle(perceived(&START, 1));
    let (request, from) = only_request(&c);
    assert_eq!(from, START);
    assert_eq!(tr.unwrap().to, "Planning");
    let actions = plan_from(&START);
    let (c, tr) = s.handle(Event::PlanReply {
        request,
        outcome: PlanOutcome::Plan(actions.clone()),
    });
    assert_eq!(tr.unwrap().to, "Executing");
    let (_, first) = only_execute(&c);
    assert_eq!(first, actions[0]);
    let mut t = 1;
    run_plan(&mut s, c, &mut t);
    assert_eq!(s.state, State::GoalReached);
    assert_eq!(
        (s.counters.plans, s.counters.replans, s.counters.actions_done),
        (1, 0, actions.len() as u64)
    );
    // A perceived goal configuration changes nothing.
    assert!(s.handle(perceived(&GOAL, t + 1)).0.is_empty());
}

/// A supervisor executing the first action of Figure 4's plan, and that command's id.
fn executing() -> (Supervisor, u64) {
    let mut s = running();
    let (c, _) = s.handle(perceived(&START, 1));
    let (request, _) = only_request(&c);
    let (c, _) = s.handle(Event::PlanReply {
        request,
        outcome: PlanOutcome::Plan(plan_from(&START)),
    });
    let (command, _) = only_execute(&c);
    (s, command)
}

#[test]
fn the_guards_verdicts_go_through_the_machine() {
    let (mut s, command) = executing();
    // A stale verdict (another command) changes nothing.
    let (c, t) = s.handle(Event::MotionUnsafe {
        command: command + 100,
        reason: "x".into(),
    });
    assert!(c.is_empty() && t.is_none());
    // The running command must stop: the machine stops the arm and waits for its report.
    let (c, t) = s.handle(Event::MotionUnsafe {
        command,
        reason: "link 3 moved".into(),
    });
    assert_eq!(c, vec![Command::StopArm]);
    assert!(t.is_none() && matches!(s.state, State::Executing { .. }));
    assert_eq!(s.counters.commands_stopped, 1);
    // A blocked command never reached the arm: replanned from what is perceived.
    let (mut s, command) = executing();
    let (c, t) = s.handle(Event::CommandBlocked {
        command,
        reason: "link 2 is at 90°".into(),
    });
    assert_eq!(c, vec![Command::Reperceive], "planned from a fresh perception");
    assert!(t
        .unwrap()
        .cause
        .contains("blocked by the supervisor's safety check: link 2 is at 90°"));
    assert_eq!((s.counters.commands_blocked, s.counters.arm_failures), (1, 0));
}

/// Issue 15 §3 (soak seed 2026, episodes 63, 73 and 125 of cc9e50b): a hand hides
/// the tags while a person moves links during a motion; the arm must not move on
/// unwatched. It holds at the first frame that misses a tag, resumes when a
/// complete frame is consistent, and is stopped when blind for `blind_stop_ms`.
#[test]
fn a_motion_holds_while_the_object_cannot_be_seen() {
    let (mut s, command) = executing();
    // Another command's verdict changes nothing.
    assert!(s.handle(Event::Blind { command: command + 1 }).0.is_empty());
    assert_eq!(s.handle(Event::Blind { command }).0, vec![Command::HoldArm]);
    assert!(s.handle(Event::Blind { command }).0.is_empty(), "held once");
    assert_eq!(s.counters.holds, 1);
    // 300 ms held: the machine's own command deadline moves by as much.
    s.handle(Event::Tick {
        now_ms: 300,
        last_frame_ms: Some(300),
    });
    assert_eq!(s.handle(Event::Seen { command }).0, vec![Command::ResumeArm]);
    assert!(
        matches!(s.state, State::Executing { since_ms: 300, .. }),
        "{:?}",
        s.state
    );
    assert!(s.handle(Event::Seen { command }).0.is_empty(), "resumed once");
    // Blind for longer than blind_stop_ms: stopped, and planned from what is perceived.
    assert_eq!(s.handle(Event::Blind { command }).0, vec![Command::HoldArm]);
    let quiet = s.handle(Event::Tick {
        now_ms: 300 + params().blind_stop_ms,
        last_frame_ms: Some(300),
    });
    assert!(quiet.0.is_empty(), "{quiet:?}");
    let (c, _) = s.handle(Event::Tick {
        now_ms: 301 + params().blind_stop_ms,
        last_frame_ms: Some(300),
    });
    assert_eq!(c, vec![Command::StopArm]);
    assert_eq!(s.counters.commands_stopped, 1);
    assert!(
        s.handle(Event::Seen { command }).0.is_empty(),
        "nothing to resume after the stop"
    );
    let (c, t) = s.handle(Event::Arm {
        command,
        event: ArmEvent::Failed {
            reason: "stopped".into(),
        },
    });
    assert_eq!(c, vec![Command::Reperceive]);
    assert_eq!(t.unwrap().to, "AwaitingPerception");
    // A hold ends with its motion: the next command starts unheld.
    let (mut s, command) = executing();
    s.handle(Event::Blind { command });
    let after = s.plan.as_ref().unwrap().states[1].clone();
    s.handle(perceived(&after, 10));
    let (c, _) = s.handle(Event::Arm {
        command,
        event: ArmEvent::Succeeded,
    });
    assert_eq!(c, vec![Command::Reperceive]);
    let (c, _) = s.handle(perceived(&after, 20));
    let (next, _) = only_execute(&c);
    assert_eq!(s.held_since_ms, None);
    assert_eq!(s.handle(Event::Blind { command: next }).0, vec![Command::HoldArm]);
}

#[test]
fn only_faulted_publishes_a_fault_code() {
    assert_eq!(State::GoalReached.fault_code(), artic_protocol::protocol::fault::NONE);
    let faulted = State::Faulted {
        kind: FaultKind::NoPlan,
        cause: "no plan".into(),
    };
    assert_eq!(faulted.fault_code(), FaultKind::NoPlan.code());
}

#[test]
fn leaving_faulted_on_a_new_configuration_starts_a_new_episode_not_a_replan() {
    let mut s = running();
    let (c, _) = s.handle(perceived(&START, 1));
    let (r, _) = only_request(&c);
    s.handle(Event::PlanReply {
        request: r,
        outcome: PlanOutcome::NoPlan("self-collision".into()),
    });
    assert_eq!(s.state.fault_code(), FaultKind::NoPlan.code());
    let other = [90, 270, 270, 0, 0];
    assert_eq!(only_request(&s.handle(perceived(&other, 2)).0).1, other);
    assert_eq!((s.episode, s.counters.replans), (2, 0));
}

#[test]
fn a_human_undoing_the_goal_starts_a_new_episode() {
    let mut s = running();
    let (c, _) = s.handle(perceived(&GOAL, 1));
    assert!(c.is_empty());
    assert_eq!(s.state, State::GoalReached);
    let (c, tr) = s.handle(perceived(&START, 2));
    assert_eq!(only_request(&c).1, START);
    assert!(tr.unwrap().cause.contains("no longer hold"));
    // A new episode, not a replan: no plan was in hand.
    assert_eq!((s.episode, s.counters.replans), (2, 0));
}

#[test]
fn an_intervention_during_an_action_stops_the_arm_replans_and_discards_the_old_plan() {
    let mut s = running();
    let (c, _) = s.handle(perceived(&START, 1));
    let (r1, _) = only_request(&c);
    let (c, _) = s.handle(Event::PlanReply {
        request: r1,
        outcome: PlanOutcome::Plan(plan_from(&START)),
    });
    let (command, _) = only_execute(&c);
    // A human turns link 2 forward by 90°: links 2..5 turn.
    let moved: Vec<u16> = START
        .iter()
        .enumerate()
        .map(|(i, &a)| if i >= 1 { (a + 90) % 360 } else { a })
        .collect();
    let (c, tr) = s.handle(perceived(&moved, 5));
    assert!(c.contains(&Command::StopArm), "{c:?}");
    let (r2, from) = only_request(&c);
    assert_eq!(from, moved);
    assert_eq!(s.state.name(), "Replanning");
    assert!(tr.unwrap().cause.contains("was moved"));
    // The new plan arrives while the arm is still stopping: kept, not executed,
    // and shown as ready (the status's plan_ready) while plan_id is the old plan's.
    assert!(!s.plan_ready());
    let (c, _) = s.handle(Event::PlanReply {
        request: r2,
        outcome: PlanOutcome::Plan(plan_from(&moved)),
    });
    assert!(c.is_empty());
    assert!(s.plan_ready());
    // A late reply to the first request is discarded.
    s.handle(Event::PlanReply {
        request: r1,
        outcome: PlanOutcome::Plan(plan_from(&START)),
    });
    assert_eq!(s.counters.late_plans, 1);
    // The arm reports the stop: nothing leaves before perception shows where the
    // object lies now (issue 15: a plan made while it moved is dropped).
    let (c, tr) = s.handle(Event::Arm {
        command,
        event: ArmEvent::Failed {
            reason: "stopped".into(),
        },
    });
    assert_eq!(c, vec![Command::Reperceive]);
    assert_eq!(s.state, State::AwaitingPerception);
    assert!(tr.unwrap().cause.contains("once the object is still"));
    assert!(!s.plan_ready(), "the plan made while the arm stopped is dropped");
    // Perceived after the stop: planned from there, and only then executed.
    let (c, _) = s.handle(perceived(&moved, 8));
    let (r3, from) = only_request(&c);
    assert_eq!(from, moved);
    let (c, _) = s.handle(Event::PlanReply {
        request: r3,
        outcome: PlanOutcome::Plan(plan_from(&moved)),
    });
    let (_, a) = only_execute(&c);
    assert_eq!(a, plan_from(&moved)[0]);
    assert_eq!(s.counters.replans, 2, "the intervention and the stop");
    let mut t = 10;
    run_plan(&mut s, c, &mut t);
    assert_eq!(s.state, State::GoalReached);
}

/// Issue 15 §3 (a, b): a stop after a change the arm may have finished is not
/// followed by a command for the predicted configuration, nor for the last one
/// seen before the stop.
#[test]
fn after_a_stop_no_command_leaves_before_the_object_is_perceived_still() {
    let (mut s, command) = executing();
    // A change away from the grasp: the arm would finish; the plan is for the prediction.
    let far: Vec<u16> = START
        .iter()
        .enumerate()
        .map(|(i, &a)| if i == 4 { (a + 90) % 360 } else { a })
        .collect();
    let (c, _) = s.handle(perceived(&far, 5));
    let (r, predicted) = only_request(&c);
    assert_ne!(predicted, far);
    // Then the guard finds finishing unsafe: the arm is stopped.
    assert_eq!(
        s.handle(Event::MotionUnsafe {
            command,
            reason: "finishing is not safe".into()
        })
        .0,
        vec![Command::StopArm]
    );
    let (c, _) = s.handle(Event::PlanReply {
        request: r,
        outcome: PlanOutcome::Plan(plan_from(&predicted)),
    });
    assert!(c.is_empty(), "kept while the arm stops: {c:?}");
    let (c, _) = s.handle(Event::Arm {
        command,
        event: ArmEvent::Failed {
            reason: "stopped by a STOP command".into(),
        },
    });
    assert_eq!(c, vec![Command::Reperceive], "no command for {predicted:?}");
    // A late reply and an old configuration change nothing until a new stable one.
    assert!(s
        .handle(Event::PlanReply {
            request: r,
            outcome: PlanOutcome::Plan(plan_from(&predicted)),
        })
        .0
        .is_empty());
    let (c, _) = s.handle(perceived(&far, 9));
    assert_eq!(only_request(&c).1, far);
}

/// Issue 15 §3: no state names a configuration perception does not show.
#[test]
fn goal_reached_is_left_as_soon_as_the_object_is_not_a_discrete_state() {
    let mut s = running();
    let (c, _) = s.handle(perceived(&GOAL, 1));
    assert!(c.is_empty());
    assert_eq!(s.state, State::GoalReached);
    let (c, tr) = s.handle(Event::NotDiscrete {
        reason: "link 3: yaw 47.0° is between discrete angles".into(),
        at_ms: 5,
    });
    assert!(c.is_empty());
    assert_eq!(s.state, State::AwaitingPerception);
    assert!(tr.unwrap().cause.contains("left its goal configuration"));
    assert_eq!(
        (s.episode, s.counters.replans),
        (2, 0),
        "leaving the goal is a new episode"
    );
    let (c, _) = s.handle(perceived(&START, 9));
    assert_eq!(only_request(&c).1, START);
}

/// Issue 15 §2: Faulted is re-evaluated periodically on the still configuration,
/// and left by itself once a plan exists.
#[test]
fn faulted_is_reevaluated_periodically_and_left_once_a_plan_exists() {
    let mut s = running();
    let (c, _) = s.handle(perceived(&START, 1));
    let (r, _) = only_request(&c);
    s.handle(Event::Tick {
        now_ms: 100,
        last_frame_ms: Some(100),
    });
    s.handle(Event::PlanReply {
        request: r,
        outcome: PlanOutcome::NoPlan("the worker's budget model said so".into()),
    });
    assert_eq!(s.state.fault_code(), FaultKind::NoPlan.code());
    let episode = s.episode;
    // Before the retry period: nothing; the same configuration again: nothing.
    assert!(s
        .handle(Event::Tick {
            now_ms: 100 + params().fault_retry_ms - 1,
            last_frame_ms: Some(2000),
        })
        .0
        .is_empty());
    assert!(s.handle(perceived(&START, 2050)).0.is_empty());
    let (c, tr) = s.handle(Event::Tick {
        now_ms: 100 + params().fault_retry_ms,
        last_frame_ms: Some(2100),
    });
    assert_eq!(only_request(&c).1, START);
    assert!(tr.unwrap().cause.contains("re-evaluating"));
    assert_eq!(s.episode, episode, "a re-evaluation is not a new episode");
    let (r, _) = only_request(&c);
    let (c, _) = s.handle(Event::PlanReply {
        request: r,
        outcome: PlanOutcome::Plan(plan_from(&START)),
    });
    assert_eq!(only_execute(&c).1, plan_from(&START)[0]);
    // The arm process gone is not re-evaluated: only its return ends it.
    let mut s = running();
    s.handle(perceived(&GOAL, 1));
    s.handle(Event::ArmPresence(false));
    let (c, _) = s.handle(Event::Tick {
        now_ms: 10 * params().fault_retry_ms,
        last_frame_ms: Some(10 * params().fault_retry_ms),
    });
    assert!(c.is_empty() && s.state.fault_code() == FaultKind::ArmLost.code());
}

#[test]
fn an_intervention_away_from_the_grasp_lets_the_arm_finish_and_plans_for_the_result() {
    let mut s = running();
    let (c, _) = s.handle(perceived(&START, 1));
    let (r1, _) = only_request(&c);
    let actions = plan_from(&START);
    let (c, _) = s.handle(Event::PlanReply {
        request: r1,
        outcome: PlanOutcome::Plan(actions.clone()),
    });
    let (command, a) = only_execute(&c);
    let plan = s.plan.clone().unwrap();
    let (before, after) = (plan.states[0].clone(), plan.states[1].clone());
    // A human flicks a joint at least two away from the action's joint.
    let forward = a.side() == Side::Forward;
    let acting = if forward {
        usize::from(a.link) - 1
    } else {
        usize::from(a.link)
    };
    let far = (0usize..5)
        .find(|j| j.abs_diff(acting) >= 2 && (forward || *j != 0))
        .expect("a far joint");
    let mut seen = before.clone();
    for x in &mut seen[far..] {
        *x = Deg::from_milli(i64::from(x.milli()) + 90_000);
    }
    let (c, tr) = s.handle(perceived(&seen, 5));
    assert!(!c.contains(&Command::StopArm), "{c:?}");
    // The shell is asked to check that finishing the action from what is seen is safe.
    assert!(
        c.contains(&Command::CheckMotion {
            command,
            action: a,
            from: seen.clone()
        }),
        "{c:?}"
    );
    let (r2, from) = only_request(&c);
    // The plan is for the configuration after the action, with the human's change.
    let mut want = after.clone();
    for x in &mut want[far..] {
        *x = Deg::from_milli(i64::from(x.milli()) + 90_000);
    }
    assert_eq!(from, want, "{}", tr.unwrap());
    s.handle(Event::PlanReply {
        request: r2,
        outcome: PlanOutcome::Plan(plan_from(&want)),
    });
    s.handle(Event::NotDiscrete {
        reason: "moving".into(),
        at_ms: 6,
    });
    assert_eq!(
        s.handle(Event::Arm {
            command,
            event: ArmEvent::Succeeded
        })
        .0,
        vec![Command::Reperceive]
    );
    let (c, _) = s.handle(perceived(&want, 7));
    assert_eq!(only_execute(&c).1, plan_from(&want)[0]);
    assert_eq!(s.counters.replans, 1);
}

#[test]
fn joint_classification() {
    // Forward action on link 3 (joint 2) of five links from all-zero.
    let a = Action {
        step: 1,
        link: 3,
        hold: 2,
        from: 0.into(),
        to: 90.into(),
        ..Action::default()
    };
    let before = c(&[0u16, 0, 0, 0, 0]);
    let after = c(&[0u16, 0, 90, 90, 90]);
    let tol = Deg::nearest(3.0);
    // Joint 4 (link 5 flicked) is away: predicted = after with the flick.
    assert_eq!(
        intervention(&a, &before, &after, &c(&[0u16, 0, 0, 0, 90]), 90, tol),
        Intervention::Elsewhere(c(&[0u16, 0, 90, 90, 180]))
    );
    // Joint 3 (link 4 relative to 3) is next to the turned link 3.
    assert_eq!(
        intervention(&a, &before, &after, &c(&[0u16, 0, 0, 90, 90]), 90, tol),
        Intervention::Manipulated(vec![3])
    );
    // Off the grid, perception noise within the tolerance changes no joint: the reading
    // counts as the turned joint on its way, like any reading between before and after;
    // a person's turn of link 5 by 37.5° is a change away from the action.
    let noisy = c(&[
        Deg::nearest(0.0),
        Deg::nearest(2.9),
        Deg::nearest(2.9),
        Deg::nearest(2.9),
        Deg::nearest(2.9),
    ]);
    assert_eq!(
        intervention(&a, &before, &after, &noisy, 90, tol),
        Intervention::Manipulated(vec![2])
    );
    let moved = c(&[
        Deg::nearest(0.0),
        Deg::nearest(0.0),
        Deg::nearest(0.0),
        Deg::nearest(0.0),
        Deg::nearest(37.5),
    ]);
    assert_eq!(
        intervention(&a, &before, &after, &moved, 90, tol),
        Intervention::Elsewhere(c(&[
            Deg::nearest(0.0),
            Deg::nearest(0.0),
            Deg::nearest(90.0),
            Deg::nearest(90.0),
            Deg::nearest(127.5)
        ]))
    );
    // A slow arm seen still half-way: on the arc, not a person's move; off it, it is.
    let d = |a: &[f64]| -> Config { a.iter().map(|&x| Deg::nearest(x)).collect() };
    assert!(on_arc(&a, &before, &d(&[0.0, 0.0, 45.0, 45.0, 45.0]), 90, tol));
    assert!(on_arc(&a, &before, &d(&[1.0, 0.0, 92.5, 92.5, 92.5]), 90, tol));
    assert!(!on_arc(&a, &before, &d(&[0.0, 0.0, 45.0, 45.0, 90.0]), 90, tol));
    assert!(!on_arc(&a, &before, &d(&[0.0, 0.0, 350.0, 350.0, 350.0]), 90, tol));
    assert!(!on_arc(&a, &before, &d(&[0.0, 0.0, 100.0, 100.0, 100.0]), 90, tol));
    // Backward (link 3 holding link 4): links 1..3 turn, joint 0 with them.
    let back = Action { hold: 4, ..a };
    let after_back = d(&[90.0, 90.0, 90.0, 0.0, 0.0]);
    assert!(on_arc(&back, &before, &d(&[45.0, 45.0, 45.0, 0.0, 0.0]), 90, tol));
    assert!(on_arc(&back, &before, &after_back, 90, tol));
    // The whole object turned as well: joint 0 moved more than the move turns it.
    assert!(!on_arc(&back, &before, &d(&[85.0, 85.0, 85.0, 40.0, 40.0]), 90, tol));
    // Joint 1 bounds the held link 2.
    assert_eq!(
        intervention(&a, &before, &after, &c(&[0u16, 90, 90, 90, 90]), 90, tol),
        Intervention::Manipulated(vec![1])
    );
}

#[test]
fn a_refused_action_is_replanned_from_the_perceived_state() {
    let mut s = running();
    let (c, _) = s.handle(perceived(&START, 1));
    let (r, _) = only_request(&c);
    let (c, _) = s.handle(Event::PlanReply {
        request: r,
        outcome: PlanOutcome::Plan(plan_from(&START)),
    });
    let (command, _) = only_execute(&c);
    let (c, tr) = s.handle(Event::Arm {
        command,
        event: ArmEvent::Failed {
            reason: "refused".into(),
        },
    });
    assert_eq!(c, vec![Command::Reperceive]);
    assert!(tr.unwrap().cause.contains("action 1 failed: refused"));
    assert_eq!((s.counters.arm_failures, s.counters.replans), (1, 1));
    let (c, _) = s.handle(perceived(&START, 20));
    assert_eq!(only_request(&c).1, START);
}

#[test]
fn success_without_motion_is_caught_by_perception() {
    let (mut s, command) = executing();
    s.handle(Event::Arm {
        command,
        event: ArmEvent::Succeeded,
    });
    assert!(matches!(s.state, State::Verifying { .. }));
    // Perception, from frames captured after the arm's report, still shows the start.
    let (c, tr) = s.handle(perceived(&START, 20));
    assert_eq!(only_request(&c).1, START);
    assert_eq!(tr.unwrap().to, "Planning");
    assert_eq!(s.counters.replans, 1);
}

/// Issue 30, seen 1: the camera sends nothing for a while after the arm's report.
/// The configuration perceived before the report is not the one after it: the
/// machine waits for a new perception; a verify time-out without one re-perceives.
#[test]
fn after_the_arm_reports_done_no_command_leaves_before_perception_shows_the_result() {
    let (mut s, command) = executing();
    let after = s.plan.as_ref().unwrap().states[1].clone();
    // The result was perceived while the arm released the link, before its report.
    s.handle(perceived(&after, 10));
    let (c, tr) = s.handle(Event::Arm {
        command,
        event: ArmEvent::Succeeded,
    });
    assert_eq!(c, vec![Command::Reperceive]);
    assert_eq!(tr.unwrap().to, "Verifying");
    assert_eq!(s.latest, None);
    // A camera gap: ticks only, no command.
    for t in [100, 200, 300, 400] {
        let (c, _) = s.handle(Event::Tick {
            now_ms: t,
            last_frame_ms: Some(10),
        });
        assert!(c.iter().all(|c| !matches!(c, Command::Execute { .. })), "{c:?}");
    }
    // Frames back: the configuration after the action, perceived now, starts the next one.
    let (c, _) = s.handle(perceived(&after, 450));
    let (_, next) = only_execute(&c);
    assert_eq!(next.from, after[usize::from(next.link) - 1]);
}

/// Issue 30, seen 1 exactly: a person's flick away from the grasp while the arm
/// turns; the arm finishes; then a camera gap. No plan made for the configuration
/// seen before the motion's end is executed, and no plan is requested for it.
#[test]
fn a_camera_gap_after_an_interrupted_motion_never_commands_from_before_its_end() {
    let (mut s, command) = executing();
    let plan = s.plan.as_ref().unwrap().clone();
    let (before, after) = (plan.states[0].clone(), plan.states[1].clone());
    let a = plan.actions[0];
    // Link 5 flicked by +90° before the arm turned (away from the grasp).
    let far = 4;
    assert!(usize::from(a.link) + 1 < far + 1, "{a:?}");
    let mut seen = before.clone();
    seen[far] = Deg::from_milli(i64::from(seen[far].milli()) + 90_000);
    let (c, _) = s.handle(perceived(&seen, 5));
    let (r, predicted) = only_request(&c);
    assert!(matches!(s.state, State::Planning { arm_busy: true, .. }));
    // The arm finishes; no frame since the flick.
    let (c, tr) = s.handle(Event::Arm {
        command,
        event: ArmEvent::Succeeded,
    });
    assert_eq!(c, vec![Command::Reperceive], "{tr:?}");
    // The plan for the predicted configuration arrives during the gap: not executed.
    let (c, _) = s.handle(Event::PlanReply {
        request: r,
        outcome: PlanOutcome::Plan(plan_from(&predicted)),
    });
    assert!(
        c.iter()
            .all(|c| !matches!(c, Command::Execute { .. } | Command::RequestPlan { .. })),
        "{c:?}"
    );
    // Frames again: what is perceived now (the predicted result) is planned and run.
    let (c, _) = s.handle(perceived(&predicted, 600));
    let (r, from) = only_request(&c);
    assert_eq!(from, predicted);
    let (c, _) = s.handle(Event::PlanReply {
        request: r,
        outcome: PlanOutcome::Plan(plan_from(&predicted)),
    });
    let (_, first) = only_execute(&c);
    assert_eq!(first.from, predicted[usize::from(first.link) - 1]);
    let _ = after;
}

/// Issue 30, seen 7: a move the arm and the camera cannot resolve — the arm
/// reports it done, perception shows the same configuration — is confirmed
/// when the reading is within `same` of its end; and a plan adopted again and
/// again from one configuration with nothing confirmed faults (no loop).
#[test]
fn the_same_plan_from_the_same_configuration_again_and_again_faults() {
    let mut s = running();
    let start = off_grid(0.0);
    let mut t = 1;
    let (c, _) = s.handle(perceived(&start, t));
    let (mut r, _) = only_request(&c);
    let actions = plan_from(&start);
    for round in 1..=MAX_SAME_PLAN {
        let (c, tr) = s.handle(Event::PlanReply {
            request: r,
            outcome: PlanOutcome::Plan(actions.clone()),
        });
        let (command, _) = only_execute(&c);
        assert_eq!(s.same_plan.as_ref().map(|p| p.2), Some(round), "{tr:?}");
        s.handle(Event::Arm {
            command,
            event: ArmEvent::Succeeded,
        });
        // Perception shows the start again (the arm slipped, or did nothing).
        t += 100;
        let (c, _) = s.handle(perceived(&start, t));
        r = only_request(&c).0;
    }
    let (c, tr) = s.handle(Event::PlanReply {
        request: r,
        outcome: PlanOutcome::Plan(actions.clone()),
    });
    assert!(c.is_empty(), "{c:?}");
    assert!(
        matches!(
            s.state,
            State::Faulted {
                kind: FaultKind::NoProgress,
                ..
            }
        ),
        "{tr:?}"
    );
    assert_eq!(s.state.fault_code(), artic_protocol::protocol::fault::NO_PROGRESS);
}

#[test]
fn a_reading_within_same_of_an_actions_end_confirms_it_even_when_as_close_to_its_start() {
    // A partial move of 0.5° (below `same`, 1.5°): link 3 from 180.5° to 180°.
    let mut s = running();
    let start = c(&[
        Deg::from(90u16),
        Deg::from(180u16),
        Deg::nearest(180.5),
        Deg::from(270u16),
        Deg::from(270u16),
    ]);
    let (c, _) = s.handle(perceived(&start, 1));
    let (r, _) = only_request(&c);
    let actions = plan_from(&start);
    assert_eq!(actions[0].from, Deg::nearest(180.5), "{actions:?}");
    assert_eq!(actions[0].to, Deg::from(180u16), "{actions:?}");
    let (c, _) = s.handle(Event::PlanReply {
        request: r,
        outcome: PlanOutcome::Plan(actions.clone()),
    });
    let (command, _) = only_execute(&c);
    s.handle(Event::Arm {
        command,
        event: ArmEvent::Succeeded,
    });
    // The reading is the start to the millidegree: within `same` of the end, so the end.
    let (c, tr) = s.handle(perceived(&start, 50));
    assert!(c.iter().any(|c| matches!(c, Command::Execute { .. })), "{c:?} {tr:?}");
    assert_eq!(s.counters.actions_done, 1);
}

#[test]
fn a_slip_that_leaves_the_object_between_states_ends_in_faulted_until_a_human_fixes_it() {
    let mut s = running();
    let (c, _) = s.handle(perceived(&START, 1));
    let (r, _) = only_request(&c);
    let (c, _) = s.handle(Event::PlanReply {
        request: r,
        outcome: PlanOutcome::Plan(plan_from(&START)),
    });
    let (command, _) = only_execute(&c);
    s.handle(Event::NotDiscrete {
        reason: "link 1 between angles".into(),
        at_ms: 100,
    });
    let (c, _) = s.handle(Event::Arm {
        command,
        event: ArmEvent::Failed { reason: "slip".into() },
    });
    assert_eq!(c, vec![Command::Reperceive]);
    assert_eq!(s.state, State::AwaitingPerception);
    for t in (200..3000).step_by(100) {
        s.handle(Event::Tick {
            now_ms: t,
            last_frame_ms: Some(t),
        });
        assert_eq!(s.state, State::AwaitingPerception);
    }
    let (_, t) = s.handle(Event::Tick {
        now_ms: 3200,
        last_frame_ms: Some(3200),
    });
    assert!(t.is_some());
    assert!(matches!(
        s.state,
        State::Faulted {
            kind: FaultKind::NotValid,
            ..
        }
    ));
    let (c, _) = s.handle(perceived(&START, 4000));
    assert_eq!(only_request(&c).1, START);
}

#[test]
fn camera_loss_pauses_and_stops_the_arm() {
    let mut s = running();
    let (c, _) = s.handle(perceived(&START, 1));
    let (r, _) = only_request(&c);
    s.handle(Event::PlanReply {
        request: r,
        outcome: PlanOutcome::Plan(plan_from(&START)),
    });
    let (c, tr) = s.handle(Event::Tick {
        now_ms: 1000,
        last_frame_ms: Some(100),
    });
    assert_eq!(c, vec![Command::StopArm]);
    assert!(matches!(s.state, State::Paused { .. }));
    assert!(tr.unwrap().cause.contains("900 ms"));
    let (c, _) = s.handle(Event::Tick {
        now_ms: 1100,
        last_frame_ms: Some(1090),
    });
    assert_eq!(c, vec![Command::Reperceive]);
    let (c, _) = s.handle(perceived(&START, 1200));
    assert_eq!(only_request(&c).1, START);
}

#[test]
fn arm_loss_faults_and_nothing_is_sent_until_it_is_back() {
    let mut s = running();
    let (c, _) = s.handle(perceived(&START, 1));
    let (r, _) = only_request(&c);
    let (_, t) = s.handle(Event::ArmPresence(false));
    assert!(t.is_some());
    assert!(matches!(
        s.state,
        State::Faulted {
            kind: FaultKind::ArmLost,
            ..
        }
    ));
    let (c, _) = s.handle(Event::PlanReply {
        request: r,
        outcome: PlanOutcome::Plan(plan_from(&START)),
    });
    assert!(c.is_empty());
    assert!(s.handle(perceived(&START, 2)).0.is_empty());
    let (c, _) = s.handle(Event::ArmPresence(true));
    assert_eq!(c, vec![Command::Reperceive]);
    assert_eq!(s.state, State::AwaitingPerception);
}

#[test]
fn no_plan_faults_until_the_configuration_changes() {
    let mut s = running();
    let (c, _) = s.handle(perceived(&START, 1));
    let (r, _) = only_request(&c);
    let (_, t) = s.handle(Event::PlanReply {
        request: r,
        outcome: PlanOutcome::NoPlan("self-collision".into()),
    });
    assert!(t.is_some());
    assert!(matches!(
        s.state,
        State::Faulted {
            kind: FaultKind::NoPlan,
            ..
        }
    ));
    // The same configuration perceived again (after a missing tag): no new request.
    let (c, t) = s.handle(perceived(&START, 2));
    assert!(c.is_empty(), "{c:?} {t:?} {:?}", s.state);
    assert!(matches!(s.state, State::Faulted { .. }));
    // A human moves it: planning again.
    let other = [90, 270, 270, 0, 0];
    assert_eq!(only_request(&s.handle(perceived(&other, 3)).0).1, other);
}

#[test]
fn failing_workers_are_retried_then_fault() {
    let mut s = running();
    let (c, _) = s.handle(perceived(&START, 1));
    let (mut r, _) = only_request(&c);
    for _ in 0..2 {
        let (c, _) = s.handle(Event::PlanReply {
            request: r,
            outcome: PlanOutcome::Failed("no reply".into()),
        });
        r = only_request(&c).0;
    }
    let (c, t) = s.handle(Event::PlanReply {
        request: r,
        outcome: PlanOutcome::Failed("no reply".into()),
    });
    assert!(c.is_empty());
    assert!(t.is_some());
    assert!(matches!(
        s.state,
        State::Faulted { kind: FaultKind::PlanRequestsFailed, ref cause } if cause.contains("3 plan requests failed")
    ));
}

#[test]
fn a_plan_for_another_configuration_is_never_executed() {
    let mut s = running();
    let (c, _) = s.handle(perceived(&START, 1));
    let (r, _) = only_request(&c);
    let (c, tr) = s.handle(Event::PlanReply {
        request: r,
        outcome: PlanOutcome::Plan(plan_from(&[0, 0, 0, 0, 0])),
    });
    assert!(!c.iter().any(|c| matches!(c, Command::Execute { .. })), "{c:?}");
    assert_eq!(only_request(&c).1, START);
    assert!(tr
        .unwrap()
        .cause
        .contains("does not start from the perceived configuration"));
}

#[test]
fn shutdown_stops_the_arm_and_then_nothing_is_sent() {
    let mut s = running();
    let (c, _) = s.handle(perceived(&START, 1));
    let (r, _) = only_request(&c);
    s.handle(Event::PlanReply {
        request: r,
        outcome: PlanOutcome::Plan(plan_from(&START)),
    });
    let (c, _) = s.handle(Event::Shutdown);
    assert_eq!(c, vec![Command::StopArm, Command::Exit]);
    assert_eq!(s.state, State::ShuttingDown);
    assert!(s.handle(perceived(&GOAL, 9)).0.is_empty());
}

/// The edges of docs/supervisor.md's diagram.
pub(super) fn documented_edges() -> BTreeSet<(String, String)> {
    let doc = include_str!("../../../../docs/supervisor.md");
    let start = doc.find("```mermaid").expect("a mermaid block");
    doc[start..]
        .lines()
        .skip(1)
        .take_while(|l| !l.starts_with("```"))
        .filter_map(|l| {
            let (a, rest) = l.trim().split_once(" --> ")?;
            let b = rest.split(':').next()?.trim();
            Some((a.trim().to_string(), b.to_string()))
        })
        .collect()
}

/// Marks a generated reply that [`resolve`] turns into a plan one action short.
fn short_marker() -> Action {
    Action {
        step: usize::MAX,
        ..Action::default()
    }
}

fn arb_event() -> impl Strategy<Value = Event> {
    let cfgs = prop::sample::select(vec![
        c(&START),
        c(&GOAL),
        c(&[90u16, 270, 270, 0, 0]),
        c(&[0u16, 0, 0, 0, 0]),
        off_grid(0.0),
    ]);
    let any_cfg = prop::sample::select(vec![
        c(&START),
        c(&GOAL),
        c(&[90u16, 270, 270, 0, 0]),
        off_grid(0.0),
        off_grid(1.4),
        vec![],
        vec![],
        vec![],
    ]);
    prop_oneof![
        1 => Just(Event::Started),
        4 => (any_cfg, 0u64..10_000).prop_map(|(c, t)| Event::Perceived { config: c, base: [0.7, 0.3], at_ms: t }),
        1 => (0u64..10_000).prop_map(|t| Event::NotDiscrete { reason: "moving".into(), at_ms: t }),
        1 => (0u64..10_000).prop_map(|t| Event::Unsettled { at_ms: t }),
        3 => (prop::sample::select(vec![0u64, 0, 0, 1, 5, 9]), cfgs.clone(), prop::sample::select(vec![0u8, 0, 0, 0, 1, 2, 3])).prop_map(|(r, c, k)| Event::PlanReply {
            request: r,
            outcome: match k {
                0 => PlanOutcome::Plan(plan_from(&c)),
                1 => PlanOutcome::NoPlan("none".into()),
                2 => PlanOutcome::Failed("timeout".into()),
                _ => PlanOutcome::Plan(vec![short_marker()]),
            }
        }),
        4 => (prop::sample::select(vec![0u64, 0, 0, 2, 7]), prop::sample::select(vec![0u8, 1, 1, 1, 2])).prop_map(|(c, k)| Event::Arm {
            command: c,
            event: match k {
                0 => ArmEvent::Accepted,
                1 => ArmEvent::Succeeded,
                _ => ArmEvent::Failed { reason: "x".into() },
            }
        }),
        // The guard's verdicts (one branch: the edge sweep below is sensitive to the weights).
        1 => (prop::sample::select(vec![0u64, 0, 3]), 0u8..4).prop_map(|(c, k)| match k {
            0 => Event::CommandBlocked { command: c, reason: "moved".into() },
            1 => Event::MotionUnsafe { command: c, reason: "moved".into() },
            2 => Event::Blind { command: c },
            _ => Event::Seen { command: c },
        }),
        2 => prop::sample::select(vec![true, true, true, false]).prop_map(Event::ArmPresence),
        2 => (0u64..12_000, prop::option::of(0u64..12_000)).prop_map(|(n, l)| Event::Tick { now_ms: n, last_frame_ms: l }),
        1 => (0u64..12_000).prop_map(|n| Event::Tick { now_ms: n, last_frame_ms: Some(n) }),
        1 => Just(Event::Shutdown),
    ]
}

/// Id 0 and the empty configuration stand for "the current one": the pending request,
/// the running command, the configuration the running or verified action leads to.
fn resolve(s: &Supervisor, e: Event) -> Event {
    match e {
        Event::PlanReply { request: 0, outcome } => match &s.state {
            State::Planning { request, from, .. } => {
                let outcome = match outcome {
                    // A plan that stops one action short of the goals (a worker's bug
                    // the machine must survive).
                    PlanOutcome::Plan(a) if a == [short_marker()] => {
                        let mut p = plan_from(from);
                        p.pop();
                        PlanOutcome::Plan(p)
                    }
                    PlanOutcome::Plan(_) => PlanOutcome::Plan(plan_from(from)),
                    o => o,
                };
                Event::PlanReply {
                    request: *request,
                    outcome,
                }
            }
            _ => Event::PlanReply { request: 0, outcome },
        },
        Event::CommandBlocked { command: 0, reason } => match &s.state {
            State::Executing { command, .. } => Event::CommandBlocked {
                command: *command,
                reason,
            },
            _ => Event::CommandBlocked { command: 0, reason },
        },
        Event::MotionUnsafe { command: 0, reason } => match &s.state {
            State::Executing { command, .. } => Event::MotionUnsafe {
                command: *command,
                reason,
            },
            _ => Event::MotionUnsafe { command: 0, reason },
        },
        Event::Blind { command: 0 } => match &s.state {
            State::Executing { command, .. } => Event::Blind { command: *command },
            _ => Event::Blind { command: 0 },
        },
        Event::Seen { command: 0 } => match &s.state {
            State::Executing { command, .. } => Event::Seen { command: *command },
            _ => Event::Seen { command: 0 },
        },
        // The motion the arm may still run, whatever the state (it ends in Paused too).
        Event::Arm { command: 0, event } => Event::Arm {
            command: s.motion.unwrap_or(0),
            event,
        },
        Event::Perceived { config, base, at_ms } if config.is_empty() => {
            let next = match (&s.state, &s.plan) {
                (State::Executing { last, .. } | State::Verifying { last, .. }, Some(p)) => p.states[last + 1].clone(),
                _ => c(&START),
            };
            Event::Perceived {
                config: next,
                base,
                at_ms,
            }
        }
        e => e,
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(3000))]
    /// Any event sequence: no panic; arm commands only in Executing with the arm present,
    /// starting from the perceived configuration; nothing after ShuttingDown; every
    /// transition is an edge of the documented diagram.
    #[test]
    fn random_event_sequences_keep_the_safety_rules(events in prop::collection::vec(arb_event(), 1..60)) {
        let edges = documented_edges();
        let mut s = Supervisor::new(params());
        let mut perceived_since_stop = true;
        let mut held = false;
        // The oracle of "a command's start is current" (issue 30), kept from the
        // events alone: the command whose motion runs (sent, its end not yet
        // reported), and the configuration perceived since the last motion's end
        // that no newer frame contradicted.
        let mut motion: Option<u64> = None;
        let mut fresh: Option<Config> = None;
        for e in events {
            let e = resolve(&s, e);
            match &e {
                Event::Arm { command, event: ArmEvent::Succeeded | ArmEvent::Failed { .. } } if motion == Some(*command) => {
                    motion = None;
                    fresh = None;
                }
                // Held back by the guard: it never reached the arm.
                Event::CommandBlocked { command, .. } if motion == Some(*command) => motion = None,
                // The arm process lost: whatever it ran ended with it.
                Event::ArmPresence(false) if s.arm_present => {
                    motion = None;
                    fresh = None;
                }
                Event::Perceived { config, .. } if !config.is_empty() => fresh = Some(config.clone()),
                Event::NotDiscrete { .. } | Event::Unsettled { .. } => fresh = None,
                _ => {}
            }
            let blind_running = matches!((&e, &s.state), (Event::Blind { command }, State::Executing { command: c, .. }) if command == c);
            match (&e, &s.state) {
                (Event::Arm { command, event: ArmEvent::Failed { .. } }, State::Executing { command: c, .. }) if command == c => perceived_since_stop = false,
                (Event::Arm { event: ArmEvent::Failed { .. }, .. }, State::Planning { arm_busy: true, .. }) => perceived_since_stop = false,
                (Event::Perceived { .. }, _) => perceived_since_stop = true,
                _ => {}
            }
            let was_shutdown = s.state == State::ShuttingDown;
            let (cmds, t) = s.handle(e);
            if was_shutdown {
                prop_assert!(cmds.is_empty());
            }
            if let Some(t) = &t {
                prop_assert!(edges.contains(&(t.from.to_string(), t.to.to_string())), "undocumented transition {t}");
            }
            // A motion holds at the first blind frame and resumes only if held.
            for c in &cmds {
                match c {
                    Command::HoldArm => held = true,
                    Command::ResumeArm => {
                        prop_assert!(held, "resume without a hold");
                        held = false;
                    }
                    Command::StopArm | Command::Execute { .. } => held = false,
                    _ => {}
                }
            }
            if !matches!(s.state, State::Executing { .. } | State::Planning { arm_busy: true, .. }) {
                held = false;
            }
            if blind_running && matches!(s.state, State::Executing { .. }) {
                prop_assert!(held, "a blind frame during the motion did not hold it");
            }
            // A plan waits (the status's plan_ready) only while planning.
            prop_assert!(!s.plan_ready() || matches!(s.state, State::Planning { .. }), "plan ready in {:?}", s.state);
            for c in &cmds {
                if let Command::Execute { command, action, .. } = c {
                    prop_assert!(s.arm_present);
                    let State::Executing { step, last, command: running, .. } = s.state else { panic!("Execute outside Executing: {:?}", s.state) };
                    prop_assert_eq!(*command, running);
                    let plan = s.plan.as_ref().unwrap();
                    // One command per arm motion: the plan's actions step..=last, merged.
                    prop_assert_eq!(plan::merge(&plan.actions[step..])[0], *action);
                    prop_assert_eq!(action.split(s.params.granularity), plan.actions[step..=last].to_vec());
                    // The action starts where the object is (as far as perception last knew).
                    let before = &plan.states[step];
                    prop_assert_eq!(action.from, before[usize::from(action.link) - 1]);
                    // Issue 15 §3: it starts from the configuration perceived now,
                    // perceived after the last stop of the arm.
                    prop_assert_eq!(s.latest.as_ref(), Some(before));
                    prop_assert!(perceived_since_stop, "a command before the object was perceived after a stop");
                    // Issue 30: never two motions at once, and the start was perceived
                    // after the last motion ended, uncontradicted since.
                    prop_assert_eq!(motion, None, "a command while command {:?} still runs", motion);
                    prop_assert!(
                        fresh.as_ref().is_some_and(|f| within(f, before, s.params.same)),
                        "command {} from {:?}, but perceived since the last motion's end: {:?}", command, before, fresh
                    );
                    motion = Some(*command);
                }
            }
            // No state names a configuration perception does not show.
            // (None: a newer frame read otherwise and is not stable yet — `Unsettled`.)
            if s.state == State::GoalReached {
                prop_assert!(s.latest.as_ref().is_none_or(|c| goal::goals_met(&s.params.goals, c)), "GoalReached while perceiving {:?}", s.latest);
            }
        }
    }
}

/// One step of [`commands_start_from_what_was_perceived_after_the_last_motion`]'s world.
#[derive(Clone, Copy, Debug)]
enum Step {
    /// The camera shows the world (a newly stable configuration).
    Camera,
    /// The arm reports the end of its motion: done (the world turned) or stopped.
    ArmDone,
    ArmStopped,
    /// The worker answers the request in flight.
    Reply,
    /// A person turns link `0` by +90°: the camera shows it only at a later `Camera`.
    Person(usize),
    /// A frame that is no configuration, or reads as another than the stable one.
    NotDiscrete,
    Unsettled,
    /// Time passes without frames (a camera gap shorter than the time-out).
    Gap,
}

fn arb_step() -> impl Strategy<Value = Step> {
    prop_oneof![
        4 => Just(Step::Camera),
        3 => Just(Step::ArmDone),
        1 => Just(Step::ArmStopped),
        3 => Just(Step::Reply),
        2 => (0usize..5).prop_map(Step::Person),
        1 => Just(Step::NotDiscrete),
        1 => Just(Step::Unsettled),
        2 => Just(Step::Gap),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]
    /// Issue 30, model-based: a world the arm turns and people move, a camera
    /// that shows it when it likes (gaps, late, contradicted). Every arm command
    /// starts from the world as it is, and from a configuration the camera showed
    /// after the last motion ended; never two motions at once.
    #[test]
    fn commands_start_from_what_was_perceived_after_the_last_motion(steps in prop::collection::vec(arb_step(), 1..80)) {
        let mut s = running();
        let mut world = c(&START);
        let mut t = 1u64;
        // The command the arm runs (its action), and what the camera showed since its end.
        let mut motion: Option<(u64, Action)> = None;
        let mut fresh: Option<Config> = Some(world.clone());
        let mut moved_since_seen = false;
        let mut out = s.handle(perceived(&world, t)).0;
        for step in steps {
            for cmd in &std::mem::take(&mut out) {
                if let Command::Execute { command, action, .. } = cmd {
                    prop_assert!(motion.is_none(), "command {} while {:?} runs", command, motion);
                    let State::Executing { step, .. } = s.state else { panic!("{:?}", s.state) };
                    let start = &s.plan.as_ref().unwrap().states[step];
                    prop_assert_eq!(fresh.as_ref(), Some(start), "command {} not from what was perceived since the last motion", command);
                    if !moved_since_seen {
                        prop_assert_eq!(start, &world, "command {} from a configuration that is gone", command);
                    }
                    motion = Some((*command, *action));
                }
            }
            t += 40;
            let event = match step {
                Step::Camera => {
                    fresh = Some(world.clone());
                    moved_since_seen = false;
                    perceived(&world, t)
                }
                Step::ArmDone | Step::ArmStopped => {
                    let Some((command, action)) = motion.take() else { continue };
                    fresh = None;
                    if matches!(step, Step::ArmDone) {
                        let mut a = Angles::start(&world, 90);
                        let m = action.to_move(90);
                        if let Some((_, next)) = a.turn(m, 90) {
                            a = next;
                            world = a.degrees(90);
                        }
                        Event::Arm { command, event: ArmEvent::Succeeded }
                    } else {
                        Event::Arm { command, event: ArmEvent::Failed { reason: "stopped".into() } }
                    }
                }
                Step::Reply => match &s.state {
                    State::Planning { request, from, .. } => Event::PlanReply { request: *request, outcome: PlanOutcome::Plan(plan_from(from)) },
                    _ => continue,
                },
                Step::Person(link) => {
                    for a in &mut world[link..] {
                        *a = Deg::from_milli(i64::from(a.milli()) + 90_000);
                    }
                    moved_since_seen = true;
                    continue;
                }
                Step::NotDiscrete => {
                    fresh = None;
                    Event::NotDiscrete { reason: "a tag missing".into(), at_ms: t }
                }
                Step::Unsettled => {
                    fresh = None;
                    Event::Unsettled { at_ms: t }
                }
                Step::Gap => Event::Tick { now_ms: t, last_frame_ms: Some(t.saturating_sub(200)) },
            };
            out = s.handle(event).0;
        }
    }
}

/// The diagram is exactly the machine: every documented edge is taken by some event
/// sequence and every edge taken is documented (a deterministic sweep of random sequences).
#[test]
fn every_documented_edge_is_taken() {
    use proptest::strategy::ValueTree;
    use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
    let edges = documented_edges();
    let mut seen = BTreeSet::new();
    let mut runner = TestRunner::new_with_rng(Config::default(), TestRng::from_seed(RngAlgorithm::ChaCha, &[7; 32]));
    let strategy = prop::collection::vec(arb_event(), 1..80);
    // (30 000: with the off-grid configurations among the events, 20 000 left the
    // rarest edge, a short plan ending without the goals, untaken.)
    for _ in 0..30_000 {
        let events = strategy.new_tree(&mut runner).unwrap().current();
        let mut s = Supervisor::new(params());
        for e in events {
            let e = resolve(&s, e);
            if let (_, Some(t)) = s.handle(e) {
                seen.insert((t.from.to_string(), t.to.to_string()));
            }
        }
    }
    let missing: Vec<_> = edges
        .iter()
        .filter(|(a, b)| a != "[*]" && b != "[*]" && !seen.contains(&(a.clone(), b.clone())))
        .collect();
    assert!(missing.is_empty(), "documented but never taken: {missing:?}");
    let undocumented: Vec<_> = seen.difference(&edges).collect();
    assert!(undocumented.is_empty(), "taken but not documented: {undocumented:?}");
}

#[test]
fn every_documented_state_exists_and_codes_are_stable() {
    let edges = documented_edges();
    let names: BTreeSet<&str> = edges
        .iter()
        .flat_map(|(a, b)| [a.as_str(), b.as_str()])
        .filter(|n| *n != "[*]")
        .collect();
    for n in &names {
        assert!(STATE_NAMES.contains(n), "{n} is documented but not a state");
    }
    for n in STATE_NAMES {
        assert!(names.contains(n), "{n} is not in the diagram");
    }
    assert_eq!(State::Starting.code(), 1);
    assert_eq!(State::ShuttingDown.code(), 10);
}
