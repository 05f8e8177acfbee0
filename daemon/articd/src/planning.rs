//! Plan requests as the supervisor makes them: what to ask, and what a reply means.
//!
//! Pure (no I/O, no clock): the wiring has the shell hand the [`Send`] it returns
//! to the worker pool, and the pool's outcomes come back to [`Planning::reply`], which decides:
//! - a plan is re-validated first (its moves, and with geometry collisions,
//!   table and reach, by the independent validator): one that fails is never
//!   executed, and the next worker is asked within the same deadline
//!   ([`Decision::Reject`]);
//! - a clingo request that gives no plan is sent again to the native backend
//!   under the same id ([`Decision::Retry`]);
//! - anything else becomes the machine's `Event::PlanReply` ([`Decision::Reply`]),
//!   with the perception timing of the configuration it answers, when timed.
//!
//! Retries of failed requests and "no plan" faults are the machine's decisions.

use std::time::Duration;

use artic_protocol::convert;
use artic_protocol::protocol as proto;
use artic_runtime::pool::PoolOutcome;
use artic_runtime::settings::{Backend, Loaded};
use artic_solver::geometry::{Cell, ObjectModel};
use artic_solver::model::{Mode, Problem};
use artic_solver::plan::{Plan, PlanFile};

use super::machine::{Config, Event, PlanOutcome};
use super::perceiver::Timing;

/// What [`Planning`] needs of the settings.
#[derive(Clone, Debug)]
pub struct PlanningParams {
    pub object: ObjectModel,
    pub cell: Cell,
    pub granularity: u16,
    pub goals: Vec<Option<u16>>,
    pub mode: Mode,
    pub backend: Backend,
    /// Plan with the geometry (native backend only).
    pub geometry: bool,
    /// Per worker attempt.
    pub attempt: Duration,
    pub workers: u32,
}

impl PlanningParams {
    pub fn from_settings(l: &Loaded) -> Self {
        let p = &l.settings.planning;
        Self {
            object: l.object.clone(),
            cell: l.cell.clone(),
            granularity: l.problem.granularity,
            goals: l.problem.goal_degrees(),
            mode: p.mode,
            backend: p.backend,
            geometry: p.geometry,
            attempt: Duration::from_millis(p.timeout_ms),
            workers: p.workers,
        }
    }
}

/// A request for the worker pool.
#[derive(Clone, Debug, PartialEq)]
pub struct Send {
    pub id: u64,
    pub problem: Problem,
    pub mode: Mode,
    pub backend: Backend,
    pub geometry: bool,
    pub base: [f64; 2],
    /// Per worker.
    pub attempt: Duration,
    /// For the whole request, from now: every worker once, plus a little grace.
    pub within: Duration,
}

impl Send {
    /// Writes the request into a wire record.
    pub fn fill(&self, r: &mut proto::PlanRequest) {
        convert::fill_request(r, &self.problem, self.mode);
        r.backend = convert::backend_code(self.backend);
        r.geometry = u8::from(self.geometry);
        r.base = self.base;
    }
}

/// What to do with a pool outcome.
#[derive(Clone, Debug, PartialEq)]
pub enum Decision {
    /// The worker's plan failed re-validation (never executed): ask the next worker.
    Reject { worker: u32, why: String },
    /// clingo gave no plan: ask the native backend instead, same request id.
    Retry(Send),
    /// For the machine; `timing` when the request answers a configuration just perceived.
    Reply { event: Event, timing: Option<Timing> },
}

/// The request in flight.
#[derive(Clone, Debug)]
struct Pending {
    /// The problem the request was made for (start = `from`), for re-validation.
    problem: Problem,
    base: [f64; 2],
    send: Send,
    timing: Option<Timing>,
}

#[derive(Clone, Debug)]
pub struct Planning {
    params: PlanningParams,
    pending: Option<Pending>,
    /// Plans rejected by re-validation.
    pub rejected: u64,
}

impl Planning {
    pub fn new(params: PlanningParams) -> Self {
        Self {
            params,
            pending: None,
            rejected: 0,
        }
    }

    /// The machine's `RequestPlan` for `from` at `base`; `timing` of the
    /// configuration it answers, when timed. Replaces any request in flight.
    pub fn request(&mut self, id: u64, from: &Config, base: [f64; 2], timing: Option<Timing>) -> Result<Send, String> {
        let p = &self.params;
        let problem = Problem::from_degrees(p.granularity, &vec![0; from.len()], &p.goals)
            .and_then(|problem| problem.with_start(from))
            .map_err(|e| e.to_string())?;
        let send = self.send(id, &problem, base, p.backend);
        self.pending = Some(Pending {
            problem,
            base,
            send: send.clone(),
            timing,
        });
        Ok(send)
    }

    fn send(&self, id: u64, problem: &Problem, base: [f64; 2], backend: Backend) -> Send {
        let p = &self.params;
        Send {
            id,
            problem: problem.clone(),
            mode: p.mode,
            backend,
            geometry: p.geometry && backend == Backend::Native,
            base,
            attempt: p.attempt,
            within: p.attempt * p.workers + Duration::from_millis(100),
        }
    }

    /// The id of the request in flight.
    pub fn pending(&self) -> Option<u64> {
        self.pending.as_ref().map(|r| r.send.id)
    }

    /// The pool's outcome for the request in flight (`None` when there is none).
    pub fn reply(&mut self, outcome: PoolOutcome) -> Option<Decision> {
        let r = self.pending.as_ref()?;
        let outcome = match plan_outcome(&self.params, r, outcome) {
            Ok(o) => o,
            Err((worker, why)) => {
                self.rejected += 1;
                return Some(Decision::Reject { worker, why });
            }
        };
        let r = self.pending.take().expect("checked above");
        let id = r.send.id;
        if r.send.backend == Backend::Clingo && matches!(outcome, PlanOutcome::Failed(_)) {
            let send = self.send(id, &r.problem, r.base, Backend::Native);
            self.pending = Some(Pending {
                send: send.clone(),
                ..r
            });
            return Some(Decision::Retry(send));
        }
        let timing = r.timing.filter(|_| matches!(outcome, PlanOutcome::Plan(_)));
        Some(Decision::Reply {
            event: Event::PlanReply { request: id, outcome },
            timing,
        })
    }
}

/// A pool outcome as the machine sees it; a plan is re-validated first (moves,
/// and with geometry collisions, table and reach) so nothing unchecked is
/// executed: `Err((worker, why))` when the worker's plan fails it.
fn plan_outcome(p: &PlanningParams, r: &Pending, out: PoolOutcome) -> Result<PlanOutcome, (u32, String)> {
    let (reply, worker) = match out {
        PoolOutcome::NoAnswer { tried } => {
            let t: Vec<String> = tried.iter().map(|(w, why)| format!("worker {w}: {why}")).collect();
            return Ok(PlanOutcome::Failed(format!("no valid reply ({})", t.join("; "))));
        }
        PoolOutcome::Reply { reply, worker, .. } => (reply, worker),
    };
    let reason = proto::read_reason(&reply.reason, reply.reason_len);
    match convert::ReplyStatus::of(reply.status) {
        Some(convert::ReplyStatus::Plan) => {}
        Some(convert::ReplyStatus::NoPlan) => return Ok(PlanOutcome::NoPlan(reason)),
        Some(other) => {
            return Ok(PlanOutcome::Failed(format!(
                "worker {}: {}: {reason}",
                reply.worker_id,
                other.name()
            )))
        }
        None => {
            return Ok(PlanOutcome::Failed(format!(
                "worker {}: unknown status code {}",
                reply.worker_id, reply.status
            )))
        }
    }
    let actions = convert::reply_actions(&reply);
    let (g, mode, problem) = (p.granularity, p.mode, &r.problem);
    let plan = Plan {
        mode,
        granularity: g,
        length: actions.len(),
        optimal: reply.optimal == 1,
        actions: actions.clone(),
        states: Vec::new(),
        bases: None,
        motions: None,
    };
    if let Err(e) = artic_solver::validate::validate_moves(problem, mode, &plan.moves()) {
        return Err((worker, format!("the plan failed re-validation: {e}")));
    }
    if reply.actions[..reply.length as usize]
        .iter()
        .any(|a| a.has_execution == 1)
    {
        if let Err(e) =
            artic_solver::validate::validate_geometry(problem, &PlanFile::from(&plan), &p.object, &p.cell, r.base)
        {
            return Err((worker, format!("the plan failed geometric re-validation: {e}")));
        }
    }
    Ok(PlanOutcome::Plan(actions))
}

#[cfg(test)]
mod tests {
    use super::*;
    use artic_runtime::settings::Settings;

    fn planning(backend: Backend) -> (Planning, Loaded) {
        let l = Settings::load(&artic_runtime::settings::default_path()).unwrap();
        let mut p = PlanningParams::from_settings(&l);
        p.backend = backend;
        p.geometry = false;
        (Planning::new(p), l)
    }

    /// The exact plan of `problem`, as a worker `worker` would reply it.
    fn reply(problem: &Problem, mode: Mode, worker: u32, id: u64) -> PoolOutcome {
        let moves = artic_solver::exact::plan(problem.steps(), &problem.initial, &problem.goals, mode).unwrap();
        let plan = Plan::from_moves(problem, mode, &moves, true);
        let mut r = proto::PlanReply {
            request_id: id,
            worker_id: worker,
            ..Default::default()
        };
        convert::fill_reply(&mut r, &plan).unwrap();
        PoolOutcome::Reply {
            reply: Box::new(r),
            worker,
            attempts: 1,
        }
    }

    const TIMING: Timing = Timing {
        first_ns: 1,
        stable_ns: 2,
        capture_ns: 0,
    };

    #[test]
    fn a_valid_plan_is_replied_with_its_timing_and_one_for_another_start_is_rejected() {
        let (mut p, l) = planning(Backend::Native);
        let start = l.problem.start_deg();
        let send = p.request(4, &start, l.cell.object_base, Some(TIMING)).unwrap();
        assert_eq!(
            (send.id, send.backend, send.problem.initial.clone()),
            (4, Backend::Native, l.problem.initial.clone())
        );
        // A worker answering for another configuration: never used, the next worker is asked.
        let mut other = l.problem.clone();
        other.initial[0] = (other.initial[0] + 1) % other.steps();
        let Some(Decision::Reject { worker, why }) = p.reply(reply(&other, send.mode, 3, 4)) else {
            panic!("not rejected")
        };
        assert_eq!(worker, 3);
        assert!(why.contains("re-validation"), "{why}");
        assert_eq!((p.rejected, p.pending()), (1, Some(4)));
        let Some(Decision::Reply { event, timing }) = p.reply(reply(&l.problem, send.mode, 1, 4)) else {
            panic!("no reply")
        };
        assert_eq!(timing, Some(TIMING));
        let Event::PlanReply {
            request: 4,
            outcome: PlanOutcome::Plan(actions),
        } = event
        else {
            panic!("{event:?}")
        };
        assert!(!actions.is_empty());
        assert_eq!(p.pending(), None);
        assert_eq!(p.reply(reply(&l.problem, send.mode, 1, 4)), None, "nothing in flight");
    }

    #[test]
    fn clingo_without_a_plan_falls_back_to_native_and_no_answer_is_a_failed_request() {
        let (mut p, l) = planning(Backend::Clingo);
        let start = l.problem.start_deg();
        let send = p.request(9, &start, l.cell.object_base, Some(TIMING)).unwrap();
        assert_eq!(send.backend, Backend::Clingo);
        let none = || PoolOutcome::NoAnswer {
            tried: vec![(0, "no reply within 500 ms".into())],
        };
        let Some(Decision::Retry(native)) = p.reply(none()) else {
            panic!("no fallback")
        };
        assert_eq!((native.id, native.backend), (9, Backend::Native));
        // The native request failing too is the machine's failed request, untimed.
        let Some(Decision::Reply { event, timing }) = p.reply(none()) else {
            panic!("no reply")
        };
        assert_eq!(timing, None);
        assert!(
            matches!(event, Event::PlanReply { request: 9, outcome: PlanOutcome::Failed(ref why) } if why.contains("no reply within 500 ms")),
            "{event:?}"
        );
    }
}
