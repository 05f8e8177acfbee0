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

use crate::cli::{BackendArg, PlannerArg, SolveArgs};

/// A plan and whether it is proven shortest, or why there is none.
pub type Outcome = std::result::Result<(Vec<Move>, bool), String>;

pub fn solve(problem: &Problem, mode: Mode, args: &SolveArgs) -> Result<Outcome> {
    match args.backend {
        BackendArg::Native => Ok(native(problem, mode, args.planner)),
        BackendArg::Clingo => clingo(problem, mode, args),
    }
}

fn native(problem: &Problem, mode: Mode, planner: PlannerArg) -> Outcome {
    let k = problem.steps();
    match planner {
        PlannerArg::Exact => exact::plan(k, &problem.initial, &problem.goals, mode)
            .map(|m| (m, true))
            .map_err(|e| e.to_string()),
        PlannerArg::Astar => search::plan(problem, mode, Heuristic::Exact, &Unconstrained, SearchLimits::default())
            .map(|f| (f.moves, true))
            .map_err(|e| {
                // The closed form states the reason where there is one.
                exact::distance(k, &problem.initial, &problem.goals, mode)
                    .err()
                    .map_or_else(|| e.to_string(), |x| x.to_string())
            }),
    }
}

#[cfg(not(feature = "clingo"))]
fn clingo(_: &Problem, _: Mode, _: &SolveArgs) -> Result<Outcome> {
    anyhow::bail!("this artic was built without the clingo backend: rebuild with `--features clingo` (needs CMake)")
}

#[cfg(not(feature = "clingo"))]
pub fn clingo_check(_: &KnowledgeBase, _: Option<std::path::PathBuf>) -> Result<Report> {
    anyhow::bail!("this artic was built without the clingo backend: rebuild with `--features clingo` (needs CMake)")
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
        AspOutcome::NoPlanUpTo { horizon } => Err(format!(
            "clingo found no plan up to horizon {horizon} (use --horizon to search further)"
        )),
        AspOutcome::TimedOut { horizon, elapsed } => Err(format!(
            "no plan within {:.1} s (clingo was at horizon {horizon})",
            elapsed.as_secs_f64()
        )),
        AspOutcome::Cancelled { horizon } => Err(format!("cancelled at horizon {horizon}")),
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
