//! The command line's side of the planning API (`artic_solver::planner`):
//! options → a [`Request`], a [`PlanError`] → an exit code, and the
//! `--timeout` / `--max-states` watchdog with progress on standard error.

use anyhow::Result;
use artic_solver::geometry::{Cell, ObjectModel};
use artic_solver::model::{Mode, Problem, Strategy};
use artic_solver::plan::Plan;
use artic_solver::planner::{self, ClingoOptions, Geometry, Method, PlanError, Progress, Request};
use artic_solver::search::SearchLimits;

use crate::args::{exit, BackendArg, PlannerArg, SolveArgs, StrategyArg};

/// The exit code of a planning error (see [`exit`]).
pub fn exit_code(e: &PlanError) -> u8 {
    match e {
        PlanError::Rejected(_) => exit::REJECTED,
        PlanError::Invalid(_) | PlanError::Backend(_) => exit::UNREADABLE,
        PlanError::NoPlan(_) => exit::NO_PLAN,
        PlanError::Budget(_) | PlanError::Stopped(_) => exit::BUDGET,
    }
}

impl From<StrategyArg> for Strategy {
    fn from(s: StrategyArg) -> Self {
        match s {
            StrategyArg::Incremental => Strategy::Incremental,
            StrategyArg::Restart => Strategy::Restart,
            StrategyArg::Optsat => Strategy::Optsat,
            StrategyArg::Choice => Strategy::Choice,
        }
    }
}

/// `--timeout` in seconds, checked.
fn timeout(args: &SolveArgs) -> Result<Option<std::time::Duration>> {
    match args.timeout {
        Some(s) if !(s.is_finite() && s > 0.0) => {
            anyhow::bail!("--timeout must be a positive number of seconds, got {s}")
        }
        Some(s) => Ok(Some(std::time::Duration::from_secs_f64(s))),
        None => Ok(None),
    }
}

/// Plans angles only (the paper's model) with the backend and planner the options name.
pub fn plan_angles(problem: &Problem, mode: Mode, args: &SolveArgs) -> Result<std::result::Result<Plan, PlanError>> {
    let method = match (args.backend, args.planner) {
        (BackendArg::Native, PlannerArg::Exact) => Method::Exact,
        (BackendArg::Native, PlannerArg::Astar) => Method::Astar,
        (BackendArg::Clingo, _) => Method::Clingo(ClingoOptions {
            strategy: args.strategy.into(),
            encoding: args.encoding.clone(),
            max_horizon: args.horizon,
            timeout: timeout(args)?,
        }),
    };
    let request = Request {
        problem,
        mode,
        method,
        limits: SearchLimits::default(),
    };
    let strategy = Strategy::from(args.strategy).name();
    let tty = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let mut reported = false;
    let out = planner::plan_with_progress(&request, &mut |p: Progress| {
        let line = format!(
            "clingo ({strategy}): horizon {}, {:.2} s",
            p.horizon,
            p.elapsed.as_secs_f64()
        );
        reported = true;
        if tty {
            eprint!("\r{line}   ");
        } else {
            eprintln!("{line}");
        }
    });
    if tty && reported {
        eprintln!();
    }
    Ok(out)
}

/// Plans with the object and cell (the geometric planner), within `--max-states` and `--timeout`.
pub fn plan_geometric(
    problem: &Problem,
    mode: Mode,
    object: &ObjectModel,
    cell: &Cell,
    base: [f64; 2],
    args: &SolveArgs,
) -> Result<std::result::Result<Plan, PlanError>> {
    with_budget(args, |limits| {
        planner::plan(&Request {
            limits,
            ..Request::geometric(problem, mode, Geometry { object, cell, base })
        })
    })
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
    let timeout = timeout(args)?;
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
