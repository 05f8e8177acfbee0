//! The `artic` command line: the operator commands (check, plan, validate,
//! convert, status, logs, poses). The lab's commands (bench, geobench,
//! scaling, ipcbench, loopbench, soak, demo) are listed here too and run by
//! `artic-lab`, installed next to `artic`: `artic demo …` is `artic-lab demo …`.
//!
//! Exit codes, the same for every subcommand:
//! - 0: success (consistent, plan found, plan valid);
//! - 1: the KB is inconsistent, or the plan is invalid;
//! - 2: a file cannot be read or parsed, or the command line is wrong;
//! - 3: no plan exists (proven; the reason is printed);
//! - 4: no plan found within the search budget or time limit (one may exist).
//!
//! The operator commands wire the solver library to files and the terminal
//! (planning through `artic_solver::planner`, see [`crate::backend`]).

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result};
use artic_solver::consistency::{self, Report, Violation};
use artic_solver::geometry::{self, Cell, ObjectModel};
use artic_solver::kb::{KbFormat, KnowledgeBase};
use artic_solver::model::{Deg, Mode, Problem};
use artic_solver::plan::{read_plan, PlanFormat};
use artic_solver::validate;
use clap::{Parser, Subcommand};

use crate::args::*;

#[derive(Parser, Debug)]
#[command(
    name = "artic",
    version,
    about = "Plan, check and validate the manipulation of articulated objects"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Check a knowledge base for consistency (paper §4.2); exit 0 consistent, 1 not, 2 unreadable.
    Check {
        /// KB file: ASP facts (paper or CAP form), or .json / .toml.
        kb: PathBuf,
        /// Report form: text, or JSON `{"consistent","violations":[{"rule","atoms","message"}]}`.
        #[arg(long, value_enum, default_value_t = ReportFormat::Text)]
        format: ReportFormat,
        /// `clingo`: the paper's rules run as ASP (config/encodings/consistency.lp);
        /// the k-rules are always checked natively.
        #[arg(long, value_enum, default_value_t = BackendArg::Native)]
        backend: BackendArg,
        /// Consistency encoding to use instead of config/encodings/consistency.lp.
        #[arg(long)]
        encoding: Option<PathBuf>,
        #[command(flatten)]
        geometry: GeometryArgs,
    },
    /// Plan a shortest sequence of actions from the KB's initial state to its goals.
    Plan {
        /// KB file: ASP facts (paper or CAP form), or .json / .toml.
        kb: PathBuf,
        /// Manipulation mode: forward (turn link J holding J-1), backward (holding J+1), or both.
        #[arg(long, value_enum, default_value_t = ModeArg::Forward)]
        mode: ModeArg,
        /// Plan form: JSON (with states), ASP changeAngle atoms (Figure 6), or PDDL actions of the CAP domain.
        #[arg(long, value_enum, default_value_t = PlanFormatArg::Json)]
        format: PlanFormatArg,
        #[command(flatten)]
        solve: SolveArgs,
        #[command(flatten)]
        geometry: GeometryArgs,
        /// Ignore --object: the paper's angle-only model.
        #[arg(long)]
        no_geometry: bool,
        /// Also draw the plan's storyboard (one panel per state) as SVG here.
        #[arg(long)]
        svg: Option<PathBuf>,
        /// Write the plan here instead of standard output.
        #[arg(short = 'o', long = "output")]
        output: Option<PathBuf>,
        /// Also write how planning went here, as JSON: `exit` (the exit code) and
        /// `planning_ms`, the planner's own time — from the checked problem to the
        /// plan or the answer that there is none, without reading the KB, the
        /// independent re-check or writing (null when it did not plan).
        #[arg(long)]
        stats: Option<PathBuf>,
    },
    /// Replay a plan (JSON, ASP or PDDL) on the KB and check every action and the goals.
    Validate {
        /// KB file the plan is for.
        kb: PathBuf,
        /// Plan file: JSON, ASP (changeAngle atoms) or PDDL, told apart by content.
        plan: PathBuf,
        /// Mode the actions must belong to (default: the plan's own, else forward).
        #[arg(long, value_enum)]
        mode: Option<ModeArg>,
        /// With --object: also re-check collisions, table, folds, sweeps and grasps,
        /// independently of the planner's geometry code.
        #[command(flatten)]
        geometry: GeometryArgs,
    },
    /// Write a KB out in another form (round trip of the parser).
    Convert {
        /// KB file to read.
        kb: PathBuf,
        #[arg(long, value_enum)]
        to: KbFormatArg,
    },
    /// Show the live supervisor state (state, configuration, plan progress, replans, counters).
    Status(crate::status::StatusArgs),
    /// Pretty-print articd's JSON log (file or stdin), with --follow, --level and --episode.
    Logs(crate::status::LogsArgs),
    /// Watch the tag-pose stream (iceoryx2) and validate every frame as the supervisor does.
    Poses(crate::poses::PosesArgs),
    /// Lab: plan, validate and time every instance under DIR; a table per size class.
    Bench(LabArgs),
    /// Lab: time the geometric planner on generated collision-free start/goal pairs.
    Geobench(LabArgs),
    /// Lab: the main job, the paper's §5 scenario on the real processes (camera, arm, workers, articd).
    Demo(LabArgs),
    /// Lab: randomized episodes end to end on the real processes; reliability figures.
    Soak(LabArgs),
    /// Lab: measure latencies between real processes over iceoryx2 (tag poses, plan round trips).
    Ipcbench(LabArgs),
    /// Lab: supervisor loop latency on the real processes: tag-pose capture → plan ready, per camera rate.
    Loopbench(LabArgs),
    /// Lab: planning time from 3 to 64 links and 90° to 1°, angle-only and with geometry (tables and an SVG).
    Scaling(LabArgs),
}

/// A lab command's arguments, passed to `artic-lab` unread (`artic demo --help`
/// is `artic-lab demo --help`).
#[derive(clap::Args, Debug)]
#[command(disable_help_flag = true)]
pub struct LabArgs {
    #[arg(trailing_var_arg = true, allow_hyphen_values = true, num_args = 0..)]
    pub args: Vec<std::ffi::OsString>,
}

/// Runs the CLI on parsed arguments.
pub fn run(cli: Cli) -> ExitCode {
    let result = match cli.command {
        Command::Check {
            kb,
            format,
            backend,
            encoding,
            geometry,
        } => check(&kb, format, backend, encoding, &geometry),
        Command::Plan {
            kb,
            mode,
            format,
            solve,
            geometry,
            no_geometry,
            svg,
            output,
            stats,
        } => {
            let geometry = if no_geometry {
                None
            } else {
                geometry.object.is_some().then_some(&geometry)
            };
            (|| {
                let (code, planning) = plan(
                    &kb,
                    mode.into(),
                    format.into(),
                    &solve,
                    geometry,
                    output.as_deref(),
                    svg.as_deref(),
                )?;
                if let Some(file) = stats {
                    let written = serde_json::json!({
                        "exit": code,
                        "planning_ms": planning.map(|d: std::time::Duration| d.as_secs_f64() * 1e3),
                    });
                    std::fs::write(&file, format!("{written}\n"))
                        .with_context(|| format!("cannot write {}", file.display()))?;
                }
                Ok(code)
            })()
        }
        Command::Validate {
            kb,
            plan,
            mode,
            geometry,
        } => validate_cmd(&kb, &plan, mode.map(Mode::from), &geometry),
        Command::Convert { kb, to } => convert(&kb, to.into()),
        Command::Status(args) => crate::status::status(&args),
        Command::Logs(args) => crate::status::logs(&args),
        Command::Poses(args) => crate::poses::run(&args),
        Command::Bench(a) => lab("bench", a),
        Command::Geobench(a) => lab("geobench", a),
        Command::Demo(a) => lab("demo", a),
        Command::Soak(a) => lab("soak", a),
        Command::Ipcbench(a) => lab("ipcbench", a),
        Command::Loopbench(a) => lab("loopbench", a),
        Command::Scaling(a) => lab("scaling", a),
    };
    match result {
        Ok(code) => ExitCode::from(code),
        Err(e) => {
            eprintln!("artic: {e:#}");
            ExitCode::from(exit::UNREADABLE)
        }
    }
}

/// Runs a lab command: replaces this process with `artic-lab <command> <args>`
/// (built first when this `artic` runs from the checkout's `target/`).
fn lab(command: &str, args: LabArgs) -> Result<u8> {
    use std::os::unix::process::CommandExt;
    artic_runtime::siblings::ensure_fresh(&["artic-lab"]).map_err(anyhow::Error::msg)?;
    let bin = artic_runtime::siblings::sibling("artic-lab").map_err(anyhow::Error::msg)?;
    let err = std::process::Command::new(&bin).arg(command).args(args.args).exec();
    Err(anyhow::anyhow!("cannot run {}: {err}", bin.display()))
}

/// Loads a KB; any read or parse failure is the caller's exit code 2.
fn load(path: &Path) -> Result<KnowledgeBase> {
    Ok(KnowledgeBase::load(path)?)
}

fn print_report(report: &Report, format: ReportFormat, to_stderr: bool) {
    let text = match format {
        ReportFormat::Text => report.to_string(),
        ReportFormat::Json => serde_json::to_string(report).expect("report serializes") + "\n",
    };
    if to_stderr {
        eprint!("{text}");
    } else {
        print!("{text}");
    }
}

fn check(
    path: &Path,
    format: ReportFormat,
    backend: BackendArg,
    encoding: Option<PathBuf>,
    geometry: &GeometryArgs,
) -> Result<u8> {
    let kb = load(path)?;
    let mut report = match backend {
        BackendArg::Native => consistency::check(&kb),
        BackendArg::Clingo => artic_solver::planner::clingo_check(&kb, encoding).map_err(anyhow::Error::msg)?,
    };
    if geometry.object.is_some() && report.consistent {
        let problem = Problem::from_kb(&kb).map_err(|r| anyhow::anyhow!("inconsistent KB:\n{r}"))?;
        report = Report::from_violations(geometric_violations(&problem, geometry)?);
    }
    print_report(&report, format, false);
    Ok(if report.consistent { exit::OK } else { exit::REJECTED })
}

/// The object, the cell and the base point named by the geometry options.
fn load_geometry(args: &GeometryArgs) -> Result<(ObjectModel, Cell, [f64; 2])> {
    let object = ObjectModel::load(args.object.as_deref().context("--object is required for geometry")?)?;
    let cell_path = args
        .cell
        .clone()
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/cells/baxter.toml"));
    let cell = Cell::load(&cell_path)?;
    let base = match &args.base {
        Some(b) if b.len() == 2 && b.iter().all(|x| x.is_finite()) => [b[0], b[1]],
        Some(b) => anyhow::bail!("--base needs two finite numbers X,Y, got {b:?}"),
        None => cell.object_base,
    };
    Ok((object, cell, base))
}

/// Rules g1–g4 on the KB's initial configuration and, when every link has a
/// goal, on the goal configuration (with the same base point, as forward moves
/// keep it).
fn geometric_violations(problem: &Problem, args: &GeometryArgs) -> Result<Vec<Violation>> {
    let (object, cell, base) = load_geometry(args)?;
    object.fits(problem.links()).map_err(anyhow::Error::msg)?;
    let mut configurations = vec![("initial", problem.start_deg())];
    if let Some(goal) = problem.goals.iter().copied().collect::<Option<Vec<u16>>>() {
        configurations.push(("goal", problem.degrees(&goal).into_iter().map(Deg::whole).collect()));
    }
    let mut out = Vec::new();
    for (which, angles) in configurations {
        for v in geometry::check_configuration(&object, &cell, base, &angles) {
            out.push(Violation {
                rule: v.rule,
                atoms: v.links.iter().map(|l| format!("{which}:link({l})")).collect(),
                message: format!(
                    "{} configuration: {}",
                    if which == "initial" { "Initial" } else { "Goal" },
                    v.message
                ),
            });
        }
    }
    Ok(out)
}

/// A consistent KB's problem, or the report printed on stderr and exit code 1.
fn problem_of(kb: &KnowledgeBase) -> std::result::Result<Problem, u8> {
    Problem::from_kb(kb).map_err(|report| {
        eprintln!("artic: the knowledge base is inconsistent; not planning.");
        print_report(&report, ReportFormat::Text, true);
        exit::REJECTED
    })
}

fn plan(
    path: &Path,
    mode: Mode,
    format: PlanFormat,
    solve: &SolveArgs,
    geometry: Option<&GeometryArgs>,
    output: Option<&Path>,
    svg: Option<&Path>,
) -> Result<(u8, Option<std::time::Duration>)> {
    let kb = load(path)?;
    let problem = match problem_of(&kb) {
        Ok(p) => p,
        Err(code) => return Ok((code, None)),
    };
    let cell_model = geometry.map(load_geometry).transpose()?;
    let started = std::time::Instant::now();
    let planned = match &cell_model {
        None => crate::backend::plan_angles(&problem, mode, solve)?,
        Some((object, cell, base)) => {
            if solve.backend != BackendArg::Native {
                anyhow::bail!("geometric planning runs on the native planner; add --no-geometry to plan with clingo");
            }
            crate::backend::plan_geometric(&problem, mode, object, cell, *base, solve)?
        }
    };
    let planning = Some(started.elapsed());
    let plan = match planned {
        Ok(plan) => plan,
        Err(e) => {
            match (&e, &cell_model) {
                (artic_solver::planner::PlanError::Backend(_), _) | (_, Some(_)) => eprintln!("artic: {e}"),
                (_, None) => eprintln!("artic: no plan in {mode} mode: {e}"),
            }
            return Ok((crate::backend::exit_code(&e), planning));
        }
    };
    // Plans from any backend go through the independent validator before they leave.
    let file = read_plan(&plan.to_json()).map_err(anyhow::Error::msg)?;
    let checked = validate::validate(&problem, mode, &file).and_then(|_| match &cell_model {
        Some((object, cell, base)) => validate::validate_geometry(&problem, &file, object, cell, *base),
        None => Ok(()),
    });
    if let Err(e) = checked {
        eprintln!(
            "artic: the {:?} backend produced an invalid plan, not printed: {e}",
            solve.backend
        );
        return Ok((exit::REJECTED, planning));
    }
    if let Some(file) = svg {
        let drawing = artic_solver::storyboard::render(
            &plan,
            cell_model.as_ref().map(|m| &m.0),
            cell_model.as_ref().map(|m| &m.1),
        );
        std::fs::write(file, drawing).with_context(|| format!("cannot write {}", file.display()))?;
    }
    let text = match plan.write(format) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("artic: {e}");
            return Ok((exit::UNREADABLE, planning));
        }
    };
    match output {
        Some(file) => std::fs::write(file, text).with_context(|| format!("cannot write {}", file.display()))?,
        None => {
            std::io::stdout()
                .write_all(text.as_bytes())
                .context("cannot write the plan to standard output")?;
        }
    }
    let quality = if plan.optimal {
        "shortest"
    } else {
        "not proven shortest"
    };
    match plan.motions {
        Some(m) => eprintln!(
            "artic: {mode} plan of {} action(s) in {m} arm motion(s), {quality}",
            plan.length
        ),
        None => eprintln!("artic: {mode} plan of {} action(s), {quality}", plan.length),
    }
    Ok((exit::OK, planning))
}

fn validate_cmd(kb_path: &Path, plan_path: &Path, mode: Option<Mode>, geometry: &GeometryArgs) -> Result<u8> {
    let kb = load(kb_path)?;
    let text = std::fs::read_to_string(plan_path).with_context(|| format!("{}: cannot read", plan_path.display()))?;
    let plan = read_plan(&text).with_context(|| format!("{}: not a plan", plan_path.display()))?;
    let problem = match problem_of(&kb) {
        Ok(p) => p,
        Err(code) => return Ok(code),
    };
    let mode = mode.or(plan.mode).unwrap_or(Mode::Forward);
    let cell_model = geometry.object.is_some().then(|| load_geometry(geometry)).transpose()?;
    let checked = validate::validate(&problem, mode, &plan).and_then(|_| match &cell_model {
        Some((object, cell, base)) => validate::validate_geometry(&problem, &plan, object, cell, *base),
        None => Ok(()),
    });
    match checked {
        Ok(_) => {
            println!("valid: {} action(s) in {mode} mode reach the goals", plan.actions.len());
            Ok(exit::OK)
        }
        Err(e) => {
            println!("invalid: {e}");
            Ok(exit::REJECTED)
        }
    }
}

fn convert(path: &Path, to: KbFormat) -> Result<u8> {
    let kb = load(path)?;
    print!("{}", kb.write(to));
    Ok(exit::OK)
}
