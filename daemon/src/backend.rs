//! One plan request, dispatched to a backend: the native solver core (closed form
//! or A*) or the paper's encodings on clingo (with the `clingo` feature).
//!
//! `Ok(Ok((moves, optimal)))` is a plan; `Ok(Err(reason))` means there is no plan
//! (or none within the time limit) and says why; `Err` is a usage or
//! environment error (exit code 2), such as asking for clingo in a build
//! without it.

use anyhow::Result;
use artic_solver::consistency::Report;
use artic_solver::exact;
use artic_solver::kb::KnowledgeBase;
use artic_solver::model::{Mode, Move, Problem};
use artic_solver::search::{self, Heuristic, SearchLimits, Unconstrained};

use artic_solver::geometry::{self, Cell, ObjectModel};
use artic_solver::plan::Plan;

use crate::cli::{exit, BackendArg, PlannerArg, SolveArgs};

/// A plan and whether it is proven shortest, or the exit code ([`exit::NO_PLAN`]
/// when proven, [`exit::BUDGET`] when a time or search limit stopped it) and why there is none.
pub type Outcome = std::result::Result<(Vec<Move>, bool), (u8, String)>;

pub fn solve(problem: &Problem, mode: Mode, args: &SolveArgs) -> Result<Outcome> {
    match args.backend {
        BackendArg::Native => Ok(native(problem, mode, args.planner)),
        BackendArg::Clingo => clingo(problem, mode, args),
    }
}

pub fn native(problem: &Problem, mode: Mode, planner: PlannerArg) -> Outcome {
    let k = problem.steps();
    match planner {
        PlannerArg::Exact => exact::plan(k, &problem.initial, &problem.goals, mode)
            .map(|m| (m, true))
            .map_err(|e| (exit::NO_PLAN, e.to_string())),
        PlannerArg::Astar => search::plan(problem, mode, Heuristic::Exact, &Unconstrained, SearchLimits::default())
            .map(|f| (f.moves, true))
            .map_err(|e| {
                // The closed form states the reason where there is one.
                match exact::distance(k, &problem.initial, &problem.goals, mode) {
                    Err(x) => (exit::NO_PLAN, x.to_string()),
                    Ok(_) => (exit::BUDGET, e.to_string()),
                }
            }),
    }
}

/// A shortest executable plan (A* over angles and base point), with how each
/// action is executed; or the exit code ([`crate::cli::exit`]) and reason:
/// `REJECTED` when the start (and, with a full goal, the goal) violates g1–g4 —
/// every violated rule of both is listed; `NO_PLAN` only when proven (the goal
/// itself can never be executable, or the search exhausted every reachable
/// executable state); `BUDGET` when the search stopped at its budget or deadline.
pub fn geometric_plan(
    problem: &Problem,
    mode: Mode,
    object: &ObjectModel,
    cell: &Cell,
    base: [f64; 2],
    limits: SearchLimits,
) -> std::result::Result<Plan, (u8, String)> {
    use artic_solver::motion::{self, GeoSpace};
    use artic_solver::search::SearchError;
    object.fits(problem.links()).map_err(|why| (exit::UNREADABLE, why))?;
    let full_goal = problem.goals.iter().copied().collect::<Option<Vec<u16>>>();
    let violations = |which: &str, angles: &[u16]| -> Vec<String> {
        geometry::check_configuration(object, cell, base, &problem.degrees(angles))
            .into_iter()
            .map(|v| format!("{which}: {} {}", v.rule, v.message))
            .collect()
    };
    let start = violations("start", &problem.initial);
    if !start.is_empty() {
        let goal = full_goal.as_deref().map_or_else(Vec::new, |g| violations("goal", g));
        return Err((
            exit::REJECTED,
            format!(
                "the initial configuration cannot be manipulated: {}",
                start.into_iter().chain(goal).collect::<Vec<_>>().join(" ")
            ),
        ));
    }
    // A cheap argument: a goal configuration that is never executable.
    if let Some(goal) = &full_goal {
        let blocking: Vec<String> = geometry::goal_never_executable(object, cell, base, &problem.degrees(goal), mode)
            .into_iter()
            .map(|v| format!("{} {}", v.rule, v.message))
            .collect();
        if !blocking.is_empty() {
            return Err((
                exit::NO_PLAN,
                format!(
                    "no executable plan: the goal configuration itself is not allowed: {}",
                    blocking.join(" ")
                ),
            ));
        }
    }
    let space = GeoSpace::new(problem, mode, object, cell);
    let steps = motion::plan(&space, base, limits).map_err(|e| match e {
        SearchError::StartRejected => (exit::REJECTED, "the initial configuration cannot be manipulated".into()),
        SearchError::Exhausted { expanded: 0 } => (
            exit::NO_PLAN,
            format!(
                "no executable plan in {mode} mode: the fold limit and the gripper spacing alone rule it out \
                 (a joint that must turn is folded too far for its grippers to stay {} m apart, or cannot \
                 reach the goal's fold; docs/geometry.md, \"The search\")",
                cell.min_gripper_spacing
            ),
        ),
        SearchError::Exhausted { expanded } => (
            exit::NO_PLAN,
            format!("no executable plan in {mode} mode: all {expanded} reachable executable configurations were searched"),
        ),
        SearchError::LimitReached { expanded, generated } => (
            exit::BUDGET,
            format!(
                "no executable plan found in {mode} mode within the search budget ({expanded} states expanded, \
                 {generated} edges generated); one may still exist"
            ),
        ),
        SearchError::Cancelled { expanded } => (
            exit::BUDGET,
            format!("no executable plan found in {mode} mode before the deadline ({expanded} states expanded); one may still exist"),
        ),
    })?;
    Ok(motion::to_plan(problem, mode, base, &steps))
}

/// Runs a search with the command line's budget: `--max-states`, and `--timeout`
/// by a watchdog thread that sets the cancel flag; prints progress on standard
/// error every second once a search runs longer than that.
pub fn with_budget<T>(args: &SolveArgs, search: impl FnOnce(SearchLimits) -> T + Send) -> Result<T>
where
    T: Send,
{
    use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
    use std::time::{Duration, Instant};
    static CANCEL: AtomicBool = AtomicBool::new(false);
    static PROGRESS: AtomicUsize = AtomicUsize::new(0);
    let timeout = match args.timeout {
        Some(s) if !(s.is_finite() && s > 0.0) => {
            anyhow::bail!("--timeout must be a positive number of seconds, got {s}")
        }
        Some(s) => Some(Duration::from_secs_f64(s)),
        None => None,
    };
    if args.max_states == 0 {
        anyhow::bail!("--max-states must be at least 1");
    }
    CANCEL.store(false, Ordering::Relaxed);
    PROGRESS.store(0, Ordering::Relaxed);
    let limits = SearchLimits {
        max_expansions: args.max_states,
        max_generated: args.max_states.saturating_mul(10),
        cancel: Some(&CANCEL),
        progress: Some(&PROGRESS),
    };
    let (done, finished) = std::sync::mpsc::channel::<()>();
    let out = std::thread::scope(|scope| {
        scope.spawn(move || {
            let t0 = Instant::now();
            loop {
                let tick = Duration::from_secs(1);
                let wait = timeout.map_or(tick, |t| t.saturating_sub(t0.elapsed()).min(tick));
                match finished.recv_timeout(wait) {
                    Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {}
                    _ => return,
                }
                if timeout.is_some_and(|t| t0.elapsed() >= t) {
                    CANCEL.store(true, Ordering::Relaxed);
                    return;
                }
                eprintln!(
                    "artic: searching, {} states expanded, {:.0} s",
                    PROGRESS.load(Ordering::Relaxed),
                    t0.elapsed().as_secs_f64()
                );
            }
        });
        let out = search(limits);
        drop(done);
        out
    });
    Ok(out)
}

/// Why `--backend clingo` cannot run in a build without the clingo feature.
pub const NO_CLINGO: &str =
    "this artic was built without the clingo backend: rebuild with `--features clingo` (needs CMake)";

#[cfg(not(feature = "clingo"))]
fn clingo(_: &Problem, _: Mode, _: &SolveArgs) -> Result<Outcome> {
    anyhow::bail!(NO_CLINGO)
}

#[cfg(not(feature = "clingo"))]
pub fn clingo_check(_: &KnowledgeBase, _: Option<std::path::PathBuf>) -> Result<Report> {
    anyhow::bail!(NO_CLINGO)
}

#[cfg(feature = "clingo")]
fn strategy(s: crate::cli::StrategyArg) -> artic_solver::asp::Strategy {
    use crate::cli::StrategyArg;
    use artic_solver::asp::Strategy;
    match s {
        StrategyArg::Incremental => Strategy::Incremental,
        StrategyArg::Restart => Strategy::Restart,
        StrategyArg::Optsat => Strategy::Optsat,
        StrategyArg::Choice => Strategy::Choice,
    }
}

#[cfg(feature = "clingo")]
fn clingo(problem: &Problem, mode: Mode, args: &SolveArgs) -> Result<Outcome> {
    use std::io::IsTerminal;

    use artic_solver::asp::{self, AspOptions, AspOutcome};

    let timeout = match args.timeout {
        Some(s) if !(s.is_finite() && s > 0.0) => {
            anyhow::bail!("--timeout must be a positive number of seconds, got {s}")
        }
        Some(s) => Some(std::time::Duration::from_secs_f64(s)),
        None => None,
    };
    let opts = AspOptions {
        encoding: args.encoding.clone(),
        timeout,
        max_horizon: args.horizon,
        ..AspOptions::default()
    };
    let tty = std::io::stderr().is_terminal();
    let mut progress = |p: asp::Progress| {
        let line = format!(
            "clingo ({}): horizon {}, {:.2} s",
            strategy(args.strategy).name(),
            p.horizon,
            p.elapsed.as_secs_f64()
        );
        if tty {
            eprint!("\r{line}   ");
        } else {
            eprintln!("{line}");
        }
    };
    let out = asp::plan(problem, mode, strategy(args.strategy), &opts, None, &mut progress)?;
    if tty {
        eprintln!();
    }
    Ok(match out {
        AspOutcome::Plan { moves, optimal, .. } => Ok((moves, optimal)),
        AspOutcome::NoPlanUpTo { horizon } => Err((
            exit::NO_PLAN,
            format!("clingo found no plan up to horizon {horizon} (use --horizon to search further)"),
        )),
        AspOutcome::TimedOut { horizon, elapsed } => Err((
            exit::BUDGET,
            format!(
                "no plan within {:.1} s (clingo was at horizon {horizon})",
                elapsed.as_secs_f64()
            ),
        )),
        AspOutcome::Cancelled { horizon } => Err((exit::BUDGET, format!("cancelled at horizon {horizon}"))),
    })
}

#[cfg(feature = "clingo")]
pub fn clingo_check(kb: &KnowledgeBase, encoding: Option<std::path::PathBuf>) -> Result<Report> {
    let opts = artic_solver::asp::AspOptions {
        encoding,
        ..Default::default()
    };
    Ok(artic_solver::asp::check(kb, &opts)?)
}
