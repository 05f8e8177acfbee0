//! The ASP backend: the paper's encodings on the real clingo solver.
//!
//! Built only with the `clingo` cargo feature. The encodings are files under
//! `config/encodings/` (see [`Encodings`]), loaded at run time so that a user can
//! read and edit them; `docs/encodings.md` lists the corrections made to the
//! printed ones.
//!
//! Strategies ([`Strategy`]):
//! - `incremental` — iterative deepening (horizon 0, 1, 2, …) with clingo's
//!   multi-shot solving: one control, `step(t)` and `check(t)` grounded once per
//!   horizon, the goal switched by the external `query(t)`. Shortest plans.
//! - `restart` — the paper's loop: a fresh control, grounded from scratch, per
//!   horizon. Shortest plans; kept to compare.
//! - `optsat` — one fixed horizon, the solver's heuristic preferring to leave
//!   actions out and an optimisation proving the least action count. Shortest
//!   when the optimum is proven in time; otherwise marked not optimal.
//! - `choice` — one fixed horizon, a choice rule picks the goal step; the first
//!   plan found. Not guaranteed shortest.
//!
//! Pitfalls: a clingo `Control` is not `Send`; everything here runs on the
//! calling thread (clingo's own solver thread is joined before returning), so a
//! deadline or a cancel flag ends a solve cleanly. Grounding itself is not
//! interruptible: the deadline is checked between groundings and during solving.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Mutex, MutexGuard};
use std::time::{Duration, Instant};

use clingo::{Control, Part, ShowType, SolveMode, Symbol, TruthValue};

use crate::consistency::{Report, Violation};
use crate::kb::{KbFormat, KnowledgeBase};
use crate::model::{Mode, Move, Problem, Side};

/// One clingo session at a time per process. Independent controls on separate
/// threads crashed the test binary once (SIGSEGV with two test threads, not
/// reproduced single-threaded); the solver workers are one process each anyway,
/// so serialising costs nothing there and removes the doubt.
static CLINGO: Mutex<()> = Mutex::new(());

fn exclusive() -> MutexGuard<'static, ()> {
    CLINGO.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

pub use crate::model::Strategy;

/// Where the encodings are read from.
#[derive(Clone, Debug)]
pub struct Encodings {
    pub dir: PathBuf,
}

impl Default for Encodings {
    /// `$ARTIC_ENCODINGS` if set, else the `config/encodings/` of this source tree.
    fn default() -> Self {
        let dir = std::env::var_os("ARTIC_ENCODINGS")
            .map(PathBuf::from)
            .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/encodings"));
        Self { dir }
    }
}

impl Encodings {
    pub fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    /// The encoding file of a planning mode.
    pub fn mode_file(&self, mode: Mode) -> PathBuf {
        self.path(&format!("{}.lp", mode.name()))
    }

    fn read(path: &Path) -> Result<String, AspError> {
        std::fs::read_to_string(path).map_err(|e| AspError::Encoding {
            path: path.display().to_string(),
            message: e.to_string(),
        })
    }
}

#[derive(Debug, thiserror::Error)]
pub enum AspError {
    #[error("cannot read encoding {path}: {message}")]
    Encoding { path: String, message: String },
    #[error("clingo: {0}")]
    Clingo(String),
    #[error("clingo returned an atom artic cannot read: {0}")]
    BadAtom(String),
}

impl From<clingo::ClingoError> for AspError {
    fn from(e: clingo::ClingoError) -> Self {
        AspError::Clingo(e.to_string())
    }
}

/// Options of a plan request.
#[derive(Clone, Debug, Default)]
pub struct AspOptions {
    pub encodings: Encodings,
    /// Use this file instead of `<mode>.lp`.
    pub encoding: Option<PathBuf>,
    /// Give up after this long ("no plan within T").
    pub timeout: Option<Duration>,
    /// Largest horizon tried (default: `goal links × ⌊K/2⌋`, an upper bound on
    /// the shortest plan in every mode that has a plan at all).
    pub max_horizon: Option<u32>,
}

/// What a plan request ended with.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum AspOutcome {
    Plan {
        moves: Vec<Move>,
        optimal: bool,
        horizon: u32,
    },
    /// Every horizon up to `horizon` is unsatisfiable.
    NoPlanUpTo {
        horizon: u32,
    },
    /// The deadline passed; `horizon` is the last one started.
    TimedOut {
        horizon: u32,
        elapsed: Duration,
    },
    Cancelled {
        horizon: u32,
    },
}

/// Progress reported while clingo iterates (one per horizon).
#[derive(Clone, Copy, Debug)]
pub struct Progress {
    pub horizon: u32,
    pub elapsed: Duration,
}

/// The KB facts in the paper's form for clingo. When `timemax` is not defined
/// (Figure 4 leaves it to the planner), `time(0..timemax)` would be dropped by
/// clingo as undefined; the native reading is "every step ≥ 0", so timemax is set
/// to the largest time used in the KB.
fn facts(kb: &KnowledgeBase) -> String {
    let mut kb = kb.clone();
    if kb.timemax.is_none() {
        kb.timemax = Some(kb.has_angle.iter().map(|&(_, _, t)| t).max().unwrap_or(0).max(0));
    }
    kb.write(KbFormat::Paper)
}

/// The facts of a problem for planning (no `time/1`: the encodings do not use it).
fn problem_facts(problem: &Problem) -> String {
    let mut kb = problem.to_kb();
    kb.times.clear();
    kb.write(KbFormat::Paper)
}

fn new_control(extra: &[&str]) -> Result<Control, AspError> {
    let mut args: Vec<String> = vec!["--warn=none".into()];
    args.extend(extra.iter().map(|s| s.to_string()));
    Ok(clingo::control(args)?)
}

fn part(name: &str, t: u32) -> Result<Part, AspError> {
    Ok(Part::new(name, vec![Symbol::create_number(t as i32)])?)
}

fn query(t: u32) -> Result<Symbol, AspError> {
    Ok(Symbol::create_function(
        "query",
        &[Symbol::create_number(t as i32)],
        true,
    )?)
}

fn set_query(ctl: &mut Control, t: u32, value: TruthValue) -> Result<(), AspError> {
    let sym = query(t)?;
    let atoms = ctl.symbolic_atoms()?;
    let mut lit = None;
    for a in atoms.iter()? {
        if a.symbol()? == sym {
            lit = Some(a.literal()?);
            break;
        }
    }
    if let Some(lit) = lit {
        ctl.assign_external(lit, value)?;
    }
    Ok(())
}

enum Solved {
    /// Best model's shown atoms; `proven` when the search completed.
    Model {
        atoms: Vec<Symbol>,
        proven: bool,
    },
    Unsat,
    Stopped {
        timed_out: bool,
    },
}

/// Solves asynchronously, polling the deadline and the cancel flag; keeps the
/// last (best) model. Returns the control for further multi-shot steps.
fn solve(ctl: Control, deadline: Option<Instant>, cancel: Option<&AtomicBool>) -> Result<(Solved, Control), AspError> {
    let mut handle = ctl.solve(SolveMode::ASYNC | SolveMode::YIELD, &[])?;
    let mut best: Option<Vec<Symbol>> = None;
    let stopped = loop {
        if handle.wait(Duration::from_millis(10)) {
            match handle.model()? {
                Some(model) => {
                    best = Some(model.symbols(ShowType::SHOWN)?);
                    handle.resume()?;
                }
                None => break None,
            }
            continue;
        }
        let timed_out = deadline.is_some_and(|d| Instant::now() >= d);
        let cancelled = cancel.is_some_and(|c| c.load(Ordering::Relaxed));
        if timed_out || cancelled {
            break Some(timed_out);
        }
    };
    if stopped.is_some() {
        handle.cancel()?;
    }
    let result = handle.get()?;
    let ctl = handle.close()?;
    let proven = result.contains(clingo::SolveResult::EXHAUSTED);
    let solved = match (best, stopped) {
        (Some(atoms), stopped) => Solved::Model {
            atoms,
            proven: proven && stopped.is_none(),
        },
        (None, Some(timed_out)) => Solved::Stopped { timed_out },
        (None, None) => Solved::Unsat,
    };
    Ok((solved, ctl))
}

fn number(s: &Symbol) -> Result<i64, AspError> {
    s.number().map(i64::from).map_err(|_| AspError::BadAtom(s.to_string()))
}

/// `changeAngle(J1,J2,A,Ai,T)` atoms, ordered by T, as moves.
fn moves_of(atoms: &[Symbol], granularity: u16) -> Result<Vec<Move>, AspError> {
    let mut steps: Vec<(i64, Move)> = Vec::new();
    for s in atoms {
        if s.name().ok() != Some("changeAngle") {
            continue;
        }
        let args = s.arguments()?;
        if args.len() != 5 {
            return Err(AspError::BadAtom(s.to_string()));
        }
        let [j1, j2, a, ai, t] = [0, 1, 2, 3, 4].map(|i| number(&args[i]));
        let (j1, j2, a, ai, t) = (j1?, j2?, a?, ai?, t?);
        let link = u16::try_from(j1).map_err(|_| AspError::BadAtom(s.to_string()))?;
        let side = if j2 < j1 { Side::Forward } else { Side::Backward };
        let degrees = |x: i64| x.rem_euclid(360) as u16;
        let turn = crate::plan::Action {
            from: degrees(ai).into(),
            to: degrees(a).into(),
            ..Default::default()
        };
        steps.push((t, Move::new(link, side, turn.direction(granularity))));
    }
    steps.sort_by_key(|&(t, _)| t);
    if steps.windows(2).any(|w| w[0].0 == w[1].0) {
        return Err(AspError::BadAtom(
            "two changeAngle atoms at one step: the encoding is not sequential".into(),
        ));
    }
    Ok(steps.into_iter().map(|(_, m)| m).collect())
}

fn default_horizon(problem: &Problem) -> u32 {
    let goals = problem.goals.iter().filter(|g| g.is_some()).count() as u32;
    goals * u32::from(problem.steps() / 2).max(1)
}

/// Plans `problem` in `mode` with clingo.
pub fn plan(
    problem: &Problem,
    mode: Mode,
    strategy: Strategy,
    opts: &AspOptions,
    cancel: Option<&AtomicBool>,
    progress: &mut dyn FnMut(Progress),
) -> Result<AspOutcome, AspError> {
    let _one_at_a_time = exclusive();
    let started = Instant::now();
    let deadline = opts.timeout.map(|t| started + t);
    let encoding_path = opts.encoding.clone().unwrap_or_else(|| opts.encodings.mode_file(mode));
    let encoding = Encodings::read(&encoding_path)?;
    let facts = problem_facts(problem);
    let max_h = opts.max_horizon.unwrap_or_else(|| default_horizon(problem));
    let timed_out = |h: u32| AspOutcome::TimedOut {
        horizon: h,
        elapsed: started.elapsed(),
    };
    // Checked before each (uninterruptible) grounding.
    let stop = |h: u32| {
        if cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
            Some(AspOutcome::Cancelled { horizon: h })
        } else if deadline.is_some_and(|d| Instant::now() >= d) {
            Some(timed_out(h))
        } else {
            None
        }
    };
    let load = |ctl: &mut Control| -> Result<(), AspError> {
        ctl.add("base", &[], &facts)?;
        ctl.add("base", &[], &encoding)?;
        Ok(())
    };
    // Iterative deepening proves optimality by the unsatisfiable shorter horizons;
    // optsat by an exhausted optimisation; choice never.
    let finish = |solved: Solved, h: u32| -> Result<Option<AspOutcome>, AspError> {
        Ok(match solved {
            Solved::Model { atoms, proven } => {
                let moves = moves_of(&atoms, problem.granularity)?;
                let optimal = match strategy {
                    Strategy::Incremental | Strategy::Restart => true,
                    Strategy::Optsat => proven,
                    Strategy::Choice => false,
                };
                Some(AspOutcome::Plan {
                    moves,
                    optimal,
                    horizon: h,
                })
            }
            Solved::Unsat => None,
            Solved::Stopped { timed_out: true } => Some(timed_out(h)),
            Solved::Stopped { timed_out: false } => Some(AspOutcome::Cancelled { horizon: h }),
        })
    };
    // Each horizon: report progress, then stop if cancelled or out of time.
    let mut begin = |h: u32| {
        progress(Progress {
            horizon: h,
            elapsed: started.elapsed(),
        });
        stop(h)
    };
    match strategy {
        Strategy::Incremental => {
            let mut ctl = new_control(&[])?;
            load(&mut ctl)?;
            ctl.ground(&[Part::new("base", vec![])?, part("check", 0)?])?;
            for h in 0..=max_h {
                if let Some(out) = begin(h) {
                    return Ok(out);
                }
                if h > 0 {
                    ctl.ground(&[part("step", h)?, part("check", h)?])?;
                    set_query(&mut ctl, h - 1, TruthValue::False)?;
                }
                set_query(&mut ctl, h, TruthValue::True)?;
                let (solved, back) = solve(ctl, deadline, cancel)?;
                ctl = back;
                if let Some(out) = finish(solved, h)? {
                    return Ok(out);
                }
            }
            Ok(AspOutcome::NoPlanUpTo { horizon: max_h })
        }
        Strategy::Restart => {
            for h in 0..=max_h {
                if let Some(out) = begin(h) {
                    return Ok(out);
                }
                let mut ctl = new_control(&[])?;
                load(&mut ctl)?;
                let mut parts = vec![Part::new("base", vec![])?];
                for t in 1..=h {
                    parts.push(part("step", t)?);
                }
                parts.push(part("check", h)?);
                ctl.ground(&parts)?;
                set_query(&mut ctl, h, TruthValue::True)?;
                let (solved, _) = solve(ctl, deadline, cancel)?;
                if let Some(out) = finish(solved, h)? {
                    return Ok(out);
                }
            }
            Ok(AspOutcome::NoPlanUpTo { horizon: max_h })
        }
        Strategy::Optsat | Strategy::Choice => {
            let h = max_h;
            if let Some(out) = begin(h) {
                return Ok(out);
            }
            let strategies = Encodings::read(&opts.encodings.path("strategies.lp"))?;
            let extra: &[&str] = if strategy == Strategy::Optsat {
                &["--heuristic=Domain", "--opt-mode=opt", "--models=0"]
            } else {
                &[]
            };
            let mut ctl = new_control(extra)?;
            load(&mut ctl)?;
            ctl.add("base", &[], &strategies)?;
            let mut parts = vec![Part::new("base", vec![])?];
            for t in 1..=h {
                parts.push(part("step", t)?);
            }
            parts.push(part(strategy.name(), h)?);
            ctl.ground(&parts)?;
            let (solved, _) = solve(ctl, deadline, cancel)?;
            Ok(finish(solved, h)?.unwrap_or(AspOutcome::NoPlanUpTo { horizon: h }))
        }
    }
}

/// One sentence per paper rule, for violations found by the ASP checker.
fn sentence(rule: &str) -> &'static str {
    match rule {
        "c1a" => "isLinked names a first joint that is not a joint.",
        "c1b" => "isLinked names a second joint that is not a joint.",
        "c2" => "A joint is linked to itself.",
        "c3a" => "hasAngle gives an angle to something that is not a joint.",
        "c3b" => "hasAngle uses an angle that is not an angle/1 fact.",
        "c3c" => "hasAngle is at a time that is not a time step.",
        "c4a" => "A goal is set for something that is not a joint.",
        "c4b" => "A goal uses an angle that is not an angle/1 fact.",
        "c6" => "A joint has more than one goal.",
        "c8" => "A joint does not have exactly one angle at time 0.",
        "c9" => "There is no time step 0.",
        "c10" => "angle(0) is missing.",
        "c13" => "An angle reachable with the granularity is missing.",
        "c14" => "An angle is not reachable from 0 in steps of the granularity.",
        _ => "Violated rule of the consistency encoding.",
    }
}

/// Grounds `facts` and `encoding` in `base` and returns the shown atoms of the
/// (single) answer set; a check encoding without one is an error naming it.
fn shown_atoms(facts: &str, encoding: &str, what: &str) -> Result<Vec<Symbol>, AspError> {
    let _one_at_a_time = exclusive();
    let mut ctl = new_control(&[])?;
    ctl.add("base", &[], facts)?;
    ctl.add("base", &[], encoding)?;
    ctl.ground(&[Part::new("base", vec![])?])?;
    match solve(ctl, None, None)?.0 {
        Solved::Model { atoms, .. } => Ok(atoms),
        _ => Err(AspError::Clingo(format!("the {what} encoding has no answer set"))),
    }
}

/// The `(rule, atom)` pairs of the consistency encoding on `kb`, sorted.
pub fn violations(kb: &KnowledgeBase, opts: &AspOptions) -> Result<Vec<(String, String)>, AspError> {
    let path = opts
        .encoding
        .clone()
        .unwrap_or_else(|| opts.encodings.path("consistency.lp"));
    let mut out = Vec::new();
    for s in shown_atoms(&facts(kb), &Encodings::read(&path)?, "consistency")? {
        if s.name().ok() == Some("violation") {
            let args = s.arguments()?;
            if args.len() != 2 {
                return Err(AspError::BadAtom(s.to_string()));
            }
            out.push((args[0].to_string(), args[1].to_string()));
        }
    }
    out.sort();
    Ok(out)
}

/// The consistency report of the ASP checker (paper rules), one violation per
/// shown atom, with the natively checked k-rules appended.
pub fn check(kb: &KnowledgeBase, opts: &AspOptions) -> Result<Report, AspError> {
    let mut v: Vec<Violation> = violations(kb, opts)?
        .into_iter()
        .map(|(rule, atom)| Violation {
            message: sentence(&rule).to_string(),
            rule,
            atoms: vec![atom],
        })
        .collect();
    v.sort_by_key(|x| {
        crate::consistency::RULES
            .iter()
            .position(|r| *r == x.rule)
            .unwrap_or(usize::MAX)
    });
    v.extend(
        crate::consistency::check(kb)
            .violations
            .into_iter()
            .filter(|x| x.rule.starts_with('k')),
    );
    Ok(Report::from_violations(v))
}

/// The Goal Checker on clingo (`goal.lp`): the unmet goals `(link, angle°)` of
/// an observed configuration (angles in steps).
pub fn unmet_goals(problem: &Problem, observed: &[u16], opts: &AspOptions) -> Result<Vec<(u16, u16)>, AspError> {
    let encoding = Encodings::read(&opts.encodings.path("goal.lp"))?;
    let observed_problem = Problem {
        initial: observed.to_vec(),
        off_grid: None,
        ..problem.clone()
    };
    let mut out = Vec::new();
    for s in shown_atoms(&problem_facts(&observed_problem), &encoding, "goal")? {
        if s.name().ok() == Some("unmet") {
            let args = s.arguments()?;
            out.push((number(&args[0])? as u16, number(&args[1])? as u16));
        }
    }
    out.sort();
    Ok(out)
}
