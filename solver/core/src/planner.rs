//! The one planning API: [`plan`]`(request) -> Result<Plan, PlanError>`.
//!
//! The operator CLI maps a [`PlanError`] to its exit code, the solver worker to
//! a protocol status, the lab to its tables — each in one `match`. Which
//! planner runs is the request's [`Method`]: the closed form, A* over
//! angles, the paper's encodings on clingo (feature `clingo`), or the
//! geometric planner (object, cell and base point; docs/geometry.md).
//!
//! The solver reads no clock: time limits reach the searches through the
//! cancel flag in [`SearchLimits`] (the caller's watchdog sets it) and, for
//! clingo, through [`ClingoOptions::timeout`].

use std::path::PathBuf;
use std::time::Duration;

use serde::Deserialize;

use crate::consistency::Report;
use crate::exact;
use crate::geometry::{self, Cell, ObjectModel};
use crate::kb::KnowledgeBase;
use crate::model::{Deg, Mode, Problem, Strategy};
use crate::motion::{self, GeoSpace};
use crate::plan::Plan;
use crate::search::{self, Heuristic, SearchError, SearchLimits, Unconstrained};

/// Which planner answers angle-only requests (settings `planning.backend`, the
/// wire's `backend` code, `artic plan --backend`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Backend {
    /// The solver core (closed form, A*, geometric search).
    Native,
    /// The paper's encodings on clingo (needs the `clingo` feature).
    Clingo,
}

/// How a request is planned.
#[derive(Clone, Debug)]
pub enum Method<'a> {
    /// Angles only, the closed-form optimum ([`exact`]).
    Exact,
    /// Angles only, A* with the closed form as heuristic ([`search`]).
    Astar,
    /// Angles only, the paper's encodings on clingo.
    Clingo(ClingoOptions),
    /// Shortest executable plan: every state and swept motion collision-free,
    /// on the table and reachable ([`motion`]).
    Geometric(Geometry<'a>),
}

/// The physical object, the cell and where the object lies.
#[derive(Clone, Copy, Debug)]
pub struct Geometry<'a> {
    pub object: &'a ObjectModel,
    pub cell: &'a Cell,
    /// The base point p(0) of the start configuration, metres.
    pub base: [f64; 2],
}

/// The clingo backend's knobs (docs/encodings.md).
#[derive(Clone, Debug)]
pub struct ClingoOptions {
    pub strategy: Strategy,
    /// The mode encoding to use instead of `config/encodings/<mode>.lp`.
    pub encoding: Option<PathBuf>,
    /// Largest horizon tried (default: goal links × ⌊K/2⌋).
    pub max_horizon: Option<u32>,
    /// Give up after this long ([`PlanError::Stopped`]).
    pub timeout: Option<Duration>,
}

impl Default for ClingoOptions {
    fn default() -> Self {
        Self {
            strategy: Strategy::Incremental,
            encoding: None,
            max_horizon: None,
            timeout: None,
        }
    }
}

/// One plan request.
#[derive(Clone, Debug)]
pub struct Request<'a> {
    pub problem: &'a Problem,
    pub mode: Mode,
    pub method: Method<'a>,
    /// The native searches' budget and cancel flag (clingo stops on the same flag).
    pub limits: SearchLimits,
}

impl<'a> Request<'a> {
    /// The closed-form optimum of `problem` in `mode`.
    pub fn exact(problem: &'a Problem, mode: Mode) -> Self {
        Self {
            problem,
            mode,
            method: Method::Exact,
            limits: SearchLimits::default(),
        }
    }

    /// The shortest executable plan of `problem` in `mode` for this object and cell.
    pub fn geometric(problem: &'a Problem, mode: Mode, geometry: Geometry<'a>) -> Self {
        Self {
            problem,
            mode,
            method: Method::Geometric(geometry),
            limits: SearchLimits::default(),
        }
    }
}

/// Progress of a long solve (clingo: one report per horizon tried).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Progress {
    pub horizon: u32,
    pub elapsed: Duration,
}

/// Why a request has no plan. The message says why, for the person reading it.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum PlanError {
    /// The request does not fit what it names (an object model with another
    /// number of links, clingo asked for a geometric plan).
    #[error("{0}")]
    Invalid(String),
    /// The start configuration (and, with a full goal, the goal) cannot be
    /// manipulated: every violated rule is listed.
    #[error("{0}")]
    Rejected(String),
    /// Proven: no plan exists (the goal can never be executable, or the search
    /// exhausted every reachable state, or the closed form's argument).
    #[error("{0}")]
    NoPlan(String),
    /// The search stopped at its budget; a plan may still exist.
    #[error("{0}")]
    Budget(String),
    /// The cancel flag or the time limit stopped it; a plan may still exist.
    #[error("{0}")]
    Stopped(String),
    /// The backend could not run (not built in, or it failed).
    #[error("{0}")]
    Backend(String),
}

/// Why `--backend clingo` cannot run in a build without the clingo feature.
pub const NO_CLINGO: &str =
    "this artic was built without clingo, the ASP backend: rebuild with `--features clingo` (needs CMake)";

/// Plans a request; see [`plan_with_progress`].
pub fn plan(request: &Request) -> Result<Plan, PlanError> {
    plan_with_progress(request, &mut |_| {})
}

/// Plans a request, reporting progress of long solves to `progress`.
pub fn plan_with_progress(request: &Request, progress: &mut dyn FnMut(Progress)) -> Result<Plan, PlanError> {
    let (problem, mode) = (request.problem, request.mode);
    let k = problem.steps();
    match &request.method {
        Method::Exact | Method::Astar if problem.off_grid.is_some() => off_grid(problem, mode, request.limits),
        Method::Clingo(_) if problem.off_grid.is_some() => Err(PlanError::Invalid(
            "the start is off the grid, and the paper's encodings have no partial moves: plan it with \
             the native backend (docs/geometry.md, \"Off-grid starts\")"
                .into(),
        )),
        Method::Exact => exact::plan(k, &problem.initial, &problem.goals, mode)
            .map(|moves| Plan::from_moves(problem, mode, &moves, true))
            .map_err(|e| PlanError::NoPlan(e.to_string())),
        Method::Astar => {
            search::plan(problem, mode, Heuristic::Exact, &Unconstrained, request.limits)
                .map(|found| Plan::from_moves(problem, mode, &found.moves, true))
                .map_err(|e| match exact::distance(k, &problem.initial, &problem.goals, mode) {
                    // The closed form states the reason where there is one.
                    Err(reason) => PlanError::NoPlan(reason.to_string()),
                    Ok(_) => match e {
                        SearchError::Cancelled { .. } => PlanError::Stopped(e.to_string()),
                        _ => PlanError::Budget(e.to_string()),
                    },
                })
        }
        Method::Clingo(options) => clingo(request, options, progress),
        Method::Geometric(g) => geometric(problem, mode, g, request.limits),
    }
}

/// A shortest plan of the angle-only model from an off-grid start (A* over
/// [`crate::offgrid::AngleSpace`]); `NoPlan` only when every reachable
/// configuration of the model was searched.
fn off_grid(problem: &Problem, mode: Mode, limits: SearchLimits) -> Result<Plan, PlanError> {
    crate::offgrid::plan(problem, mode, limits)
        .map(|moves| Plan::from_moves(problem, mode, &moves, true))
        .map_err(|e| match e {
            SearchError::Exhausted { expanded } => PlanError::NoPlan(format!(
                "no plan in {mode} mode from this off-grid start: all {expanded} reachable configurations \
                 of the model were searched (a joint left off the grid never turns again, so links beyond \
                 it keep their offsets; docs/geometry.md, \"Off-grid starts\")"
            )),
            SearchError::Cancelled { .. } => PlanError::Stopped(e.to_string()),
            SearchError::StartRejected => PlanError::Rejected(e.to_string()),
            SearchError::LimitReached { .. } => PlanError::Budget(e.to_string()),
        })
}

/// A shortest executable plan (A* over angles and base point), with how each
/// action is executed. `Rejected` when the start (and, with a full goal, the
/// goal) violates g1–g4 — every violated rule of both is listed; `NoPlan` only
/// when proven (the goal itself can never be executable, or the search
/// exhausted every reachable executable state); `Budget`/`Stopped` when the
/// search stopped at its budget or cancel flag.
fn geometric(problem: &Problem, mode: Mode, g: &Geometry, limits: SearchLimits) -> Result<Plan, PlanError> {
    let Geometry { object, cell, base } = *g;
    object.fits(problem.links()).map_err(PlanError::Invalid)?;
    let full_goal = problem.goals.iter().copied().collect::<Option<Vec<u16>>>();
    let violations = |which: &str, angles_deg: &[Deg]| -> Vec<String> {
        geometry::check_configuration(object, cell, base, angles_deg)
            .into_iter()
            .map(|v| format!("{which}: {} {}", v.rule, v.message))
            .collect()
    };
    let start = violations("start", &problem.start_deg());
    if !start.is_empty() {
        let goal_deg = |g: &[u16]| -> Vec<Deg> { problem.degrees(g).into_iter().map(Deg::whole).collect() };
        let goal = full_goal
            .as_deref()
            .map_or_else(Vec::new, |g| violations("goal", &goal_deg(g)));
        return Err(PlanError::Rejected(format!(
            "the initial configuration cannot be manipulated: {}",
            start.into_iter().chain(goal).collect::<Vec<_>>().join(" ")
        )));
    }
    // A cheap argument: a goal configuration that is never executable.
    if let Some(goal) = &full_goal {
        let blocking: Vec<String> = geometry::goal_never_executable(object, cell, base, &problem.degrees(goal), mode)
            .into_iter()
            .map(|v| format!("{} {}", v.rule, v.message))
            .collect();
        if !blocking.is_empty() {
            return Err(PlanError::NoPlan(format!(
                "no executable plan: the goal configuration itself is not allowed: {}",
                blocking.join(" ")
            )));
        }
    }
    let space = GeoSpace::new(problem, mode, object, cell);
    let steps = motion::plan(&space, base, limits).map_err(|e| match e {
        SearchError::StartRejected => PlanError::Rejected("the initial configuration cannot be manipulated".into()),
        SearchError::Exhausted { expanded: 0 } => PlanError::NoPlan(format!(
            "no executable plan in {mode} mode: the fold limit and the gripper spacing alone rule it out \
             (a joint that must turn is folded too far for its grippers to stay {} m apart, or cannot \
             reach the goal's fold; docs/geometry.md, \"The search\")",
            cell.min_gripper_spacing
        )),
        SearchError::Exhausted { expanded } => PlanError::NoPlan(format!(
            "no executable plan in {mode} mode: all {expanded} reachable executable configurations were searched"
        )),
        SearchError::LimitReached { expanded, generated } => {
            match motion::unreachable_anywhere(problem, mode, object, cell, base, limits) {
                Some(relaxed) => PlanError::NoPlan(format!(
                    "no executable plan in {mode} mode: the search budget ran out ({expanded} states \
                     expanded), but none exists even on a table and with arms' reach that never limit a \
                     move: all {relaxed} configurations reachable there were searched (docs/geometry.md, \
                     \"When the budget runs out\")"
                )),
                None => PlanError::Budget(format!(
                    "no executable plan found in {mode} mode within the search budget ({expanded} states \
                     expanded, {generated} edges generated); one may still exist"
                )),
            }
        }
        SearchError::Cancelled { expanded } => PlanError::Stopped(format!(
            "no executable plan found in {mode} mode before the deadline ({expanded} states expanded); one may still exist"
        )),
    })?;
    Ok(motion::to_plan(problem, mode, base, &steps))
}

#[cfg(not(feature = "clingo"))]
fn clingo(_: &Request, _: &ClingoOptions, _: &mut dyn FnMut(Progress)) -> Result<Plan, PlanError> {
    Err(PlanError::Backend(NO_CLINGO.into()))
}

#[cfg(feature = "clingo")]
fn clingo(request: &Request, options: &ClingoOptions, progress: &mut dyn FnMut(Progress)) -> Result<Plan, PlanError> {
    use crate::asp::{self, AspOptions, AspOutcome};
    let (problem, mode) = (request.problem, request.mode);
    let opts = AspOptions {
        encoding: options.encoding.clone(),
        timeout: options.timeout,
        max_horizon: options.max_horizon,
        ..AspOptions::default()
    };
    let mut report = |p: asp::Progress| {
        progress(Progress {
            horizon: p.horizon,
            elapsed: p.elapsed,
        })
    };
    let out = asp::plan(
        problem,
        mode,
        options.strategy,
        &opts,
        request.limits.cancel,
        &mut report,
    )
    .map_err(|e| PlanError::Backend(e.to_string()))?;
    match out {
        AspOutcome::Plan { moves, optimal, .. } => Ok(Plan::from_moves(problem, mode, &moves, optimal)),
        AspOutcome::NoPlanUpTo { horizon } => Err(PlanError::NoPlan(format!(
            "clingo found no plan up to horizon {horizon} (use --horizon to search further)"
        ))),
        AspOutcome::TimedOut { horizon, elapsed } => Err(PlanError::Stopped(format!(
            "no plan within {:.1} s (clingo was at horizon {horizon})",
            elapsed.as_secs_f64()
        ))),
        AspOutcome::Cancelled { horizon } => Err(PlanError::Stopped(format!("cancelled at horizon {horizon}"))),
    }
}

/// The paper's consistency rules run as ASP (`encoding` instead of
/// `config/encodings/consistency.lp`); the k-rules are always checked natively.
#[cfg(feature = "clingo")]
pub fn clingo_check(kb: &KnowledgeBase, encoding: Option<PathBuf>) -> Result<Report, PlanError> {
    let opts = crate::asp::AspOptions {
        encoding,
        ..Default::default()
    };
    crate::asp::check(kb, &opts).map_err(|e| PlanError::Backend(e.to_string()))
}

/// Without the clingo feature: [`PlanError::Backend`] with [`NO_CLINGO`].
#[cfg(not(feature = "clingo"))]
pub fn clingo_check(_: &KnowledgeBase, _: Option<PathBuf>) -> Result<Report, PlanError> {
    Err(PlanError::Backend(NO_CLINGO.into()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn problem(initial: &[u16], goals: &[Option<u16>], granularity: u16) -> Problem {
        Problem::from_degrees(granularity, initial, goals).expect("a valid problem")
    }

    #[test]
    fn exact_and_astar_agree_and_say_why_there_is_no_plan() {
        let p = problem(&[0, 0, 0], &[Some(90), Some(180), Some(0)], 90);
        for mode in [Mode::Forward, Mode::Backward, Mode::Both] {
            let a = plan(&Request::exact(&p, mode)).expect("a plan");
            let b = plan(&Request {
                method: Method::Astar,
                ..Request::exact(&p, mode)
            })
            .expect("a plan");
            assert_eq!(a.length, b.length, "{mode}");
            assert!(a.optimal && b.optimal);
        }
    }

    #[test]
    fn a_budget_is_not_a_proof() {
        let p = problem(&[0; 6], &[Some(180); 6], 10);
        let r = Request {
            method: Method::Astar,
            limits: SearchLimits {
                max_expansions: 1,
                ..SearchLimits::default()
            },
            ..Request::exact(&p, Mode::Forward)
        };
        assert!(matches!(plan(&r), Err(PlanError::Budget(_))), "{:?}", plan(&r));
    }

    #[cfg(not(feature = "clingo"))]
    #[test]
    fn clingo_without_the_feature_is_a_backend_error() {
        let p = problem(&[0, 0], &[Some(90), Some(90)], 90);
        let r = Request {
            method: Method::Clingo(ClingoOptions::default()),
            ..Request::exact(&p, Mode::Forward)
        };
        assert_eq!(plan(&r), Err(PlanError::Backend(NO_CLINGO.into())));
    }
}
