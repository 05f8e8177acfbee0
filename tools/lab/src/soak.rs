//! `artic soak`: randomized episodes end to end on the real processes.
//!
//! Each episode draws a collision-free start and goal on the settings' object
//! (granularity 90°, a plan with geometry must exist), maybe a human
//! intervention (the tip link flicked by ±90° during action 1 or 2) and maybe a
//! recoverable arm fault (refuse or ghost on command 1 or 2), then runs camera,
//! arm, workers and articd as `artic demo` does and records the outcome, the
//! replans, the reaction times, every process's peak RSS and the shared memory
//! left after shutdown. Seeded: the same seed gives the same episodes.

use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::{Context, Result};
use artic_runtime::settings::Settings;
use artic_solver::geometry;
use artic_solver::kb::KbFormat;
use artic_solver::model::{Mode, Problem};
use artic_solver::plan::{self, Action};
use artic_solver::planner::{self, Geometry, Request};
use artic_solver::rng::Rng;
use artic_solver::search::SearchLimits;

use crate::demo::{episode, Episode};
use artic_cli::args::exit;

#[derive(clap::Args, Debug)]
pub struct SoakArgs {
    #[arg(long, default_value_t = 20)]
    pub episodes: u64,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Run the episodes from this one on (1-based): the earlier ones are drawn
    /// and skipped, so `--first K --episodes 1` reruns episode K of a seed.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..))]
    pub first: u64,
    /// Base settings (object, cell, tolerances, rates); each episode gets its own KB.
    #[arg(long, default_value_os_t = artic_runtime::settings::default_config())]
    pub config: PathBuf,
    /// Per-episode limit, seconds.
    #[arg(long, default_value_t = 60.0)]
    pub timeout: f64,
    /// Keep every episode's logs here (default: a temporary directory, removed).
    #[arg(long)]
    pub logs: Option<PathBuf>,
    /// Object models to draw from, one per episode in turn (names in config/objects
    /// or paths); default: the settings' object.
    #[arg(long, value_delimiter = ',')]
    pub objects: Vec<String>,
    /// The person's moves: `any` (default) — the tip flicked by ±90°, one link
    /// turned about its joint by an arbitrary angle, or the whole object turned
    /// by one, with a hand hiding the turned links' tags for 0–3 frames; `grid`
    /// — only the tip by ±90° (the generator of the soaks before issue 15).
    #[arg(long, value_enum, default_value_t = Interventions::Any)]
    pub interventions: Interventions,
}

/// Which moves a soak's person makes (see [`SoakArgs::interventions`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Interventions {
    Any,
    Grid,
}

/// The person's part of one episode: the scenario's TOML, a short description,
/// how many moves it scripts, and whether one comes once articd is at the goal.
struct Script {
    toml: String,
    what: String,
    moves: u64,
    at_goal: bool,
}

/// Frames a hand covers the tags for so long that articd faults (more than
/// `supervisor.recovery_timeout_ms` at the camera's rate, plus the blind stop).
fn long_hide(settings: &Settings) -> u64 {
    let s = &settings.supervisor;
    let ms = (s.recovery_timeout_ms + s.blind_stop_ms + 1000) as f64;
    (ms / 1000.0 * settings.camera.rate_hz).ceil() as u64
}

/// The person's moves for one episode of an `n`-link object (see [`SoakArgs::interventions`])
/// whose drawn plan makes `motions` arm motions: a move due during an action is
/// drawn among the plan's first two motions, so that it is due at all.
fn script(rng: &mut Rng, n: usize, motions: usize, kinds: Interventions, settings: &Settings) -> Script {
    let during = (1 + rng.below(2)).min(motions.max(1));
    // ±(5°..175°) to a tenth of a degree: off the grid for any granularity ≥ 1° almost surely.
    let any_angle = |rng: &mut Rng| {
        let a = 5.0 + (rng.below(1701) as f64) / 10.0;
        if rng.below(2) == 0 {
            a
        } else {
            -a
        }
    };
    let turn = |trigger: &str, link: usize, delta: f64, hide: usize| {
        format!("[[intervention]]\n{trigger}\nlink = {link}\ndelta_deg = {delta}\nhide_frames = {hide}\n")
    };
    let one = |toml: String, what: String| Script {
        toml,
        what,
        moves: 1,
        at_goal: false,
    };
    let kind = match kinds {
        Interventions::Grid => 0,
        // Undoing action 1 during action 2 needs a second motion.
        Interventions::Any => match rng.below(9) {
            3 if motions < 2 => 0,
            k => k,
        },
    };
    let action = format!("during_action = {during}");
    match kind {
        0 => {
            let d = if rng.below(2) == 0 { 90.0 } else { -90.0 };
            one(
                turn(&action, n, d, 0),
                format!("tip: link {n} {d:+}° during action {during}"),
            )
        }
        1 | 2 => {
            let (link, delta, hide) = (
                if kind == 1 { 1 + rng.below(n) } else { 1 },
                any_angle(rng),
                rng.below(4),
            );
            let what = if kind == 1 { "link" } else { "whole object" };
            one(
                turn(&action, link, delta, hide),
                format!("{what}: link {link} {delta:+}° during action {during}, tags hidden {hide} frame(s)"),
            )
        }
        3 => {
            let hide = rng.below(4);
            one(
                format!("[[intervention]]\nduring_action = 2\nundo = true\nhide_frames = {hide}\n"),
                format!("undo: action 1 turned back during action 2, tags hidden {hide} frame(s)"),
            )
        }
        4 => {
            let (link, delta, hide) = (1 + rng.below(n), any_angle(rng), rng.below(4));
            Script {
                toml: turn("in_state = \"GoalReached\"", link, delta, hide),
                what: format!("at the goal: link {link} {delta:+}°, tags hidden {hide} frame(s)"),
                moves: 1,
                at_goal: true,
            }
        }
        6..=8 => {
            // Camera faults around the end of a motion (issue 30): a person flicks the tip
            // as the arm starts turning, and when the arm reports that command done the
            // camera goes quiet, sends malformed frames, or (from then on) decoys whose
            // clock runs backwards.
            let d = if rng.below(2) == 0 { 90.0 } else { -90.0 };
            let (fault, what) = match kind {
                6 => {
                    let ms = 200 + rng.below(701);
                    (format!("gap_ms = {ms}"), format!("camera gap {ms} ms"))
                }
                7 => {
                    let k = 4 + rng.below(17);
                    (format!("bad_frames = {k}"), format!("{k} malformed frames"))
                }
                _ => (
                    "backwards_frames = 100000".to_string(),
                    "decoys with backwards clocks".to_string(),
                ),
            };
            one(
                turn(&action, n, d, 0) + &format!("[[intervention]]\nafter_action = {during}\n{fault}\n"),
                format!("tip: link {n} {d:+}° during action {during}, then {what} after it"),
            )
        }
        _ => {
            // Tags covered until articd faults, and a second move while it is Faulted.
            let (link, delta, hide) = (1 + rng.below(n), any_angle(rng), long_hide(settings) as usize);
            let (link2, delta2) = (1 + rng.below(n), any_angle(rng));
            Script {
                toml: turn(&action, link, delta, hide) + &turn("in_state = \"Faulted\"", link2, delta2, 0),
                what: format!(
                    "hidden: link {link} {delta:+}° during action {during}, tags hidden {hide} frames; while Faulted: link {link2} {delta2:+}°"
                ),
                moves: 2,
                at_goal: false,
            }
        }
    }
}

/// Seconds the simulated arm takes for `commands` (grasp, turn at the arm's
/// speed, release: `artic_sim::arm::SimArm::duration`).
fn execution_s(commands: &[Action], arm: &artic_runtime::settings::ArmSection) -> f64 {
    let sim = artic_sim::arm::SimArm::new(arm.speed_deg_s, arm.grasp_s, Vec::new());
    commands
        .iter()
        .map(|a| sim.duration(f64::from(a.turned_milli()) / 1000.0))
        .sum()
}

/// Can the goal still be reached after the person's moves?
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Reach {
    /// No move was made.
    NoMove,
    Reachable,
    /// Proven: no executable plan from there.
    Unreachable,
    /// The search budget ran out.
    Undecided,
}

/// From the simulated world's exact configuration and base point after the
/// person's last move (its verdict's `after_person` — not what articd
/// perceived), the geometric planner with a large budget: is there an
/// executable plan to `goal`? (Moves are reversible, so later arm motions do
/// not change the answer, except that a partial move off the grid cannot be
/// undone.)
fn reachability(
    after: Option<&artic_sim::camera::AfterPerson>,
    object: &geometry::ObjectModel,
    cell: &geometry::Cell,
    goal: &[u16],
    mode: Mode,
) -> Reach {
    let Some(after) = after else {
        return Reach::NoMove;
    };
    let start: Vec<artic_solver::model::Deg> = after
        .mdeg
        .iter()
        .map(|&m| artic_solver::model::Deg::from_milli(i64::from(m)))
        .collect();
    let goals: Vec<Option<u16>> = goal.iter().map(|&a| Some(a)).collect();
    let Ok(p) = Problem::from_degrees(90, &vec![0; goal.len()], &goals).and_then(|p| p.with_start(&start)) else {
        return Reach::Undecided;
    };
    let geometry = Geometry {
        object,
        cell,
        base: after.base,
    };
    let limits = SearchLimits {
        max_expansions: 200_000,
        ..SearchLimits::default()
    };
    match planner::plan(&Request {
        limits,
        ..Request::geometric(&p, mode, geometry)
    }) {
        Ok(_) => Reach::Reachable,
        Err(planner::PlanError::NoPlan(_) | planner::PlanError::Rejected(_)) => Reach::Unreachable,
        Err(_) => Reach::Undecided,
    }
}

/// The `q`-quantile of `xs` (sorted in place), nearest rank by rounding; 0 when empty.
pub(crate) fn quantile(xs: &mut [u64], q: f64) -> f64 {
    if xs.is_empty() {
        return 0.0;
    }
    xs.sort_unstable();
    xs[((xs.len() - 1) as f64 * q).round() as usize] as f64
}

pub fn run(args: &SoakArgs) -> Result<u8> {
    artic_runtime::shutdown::install();
    crate::procs::ensure_siblings(&["articd", "artic-solver", "artic-sim"])?;
    let base = Settings::load(&args.config)?;
    let config_dir = args.config.parent().unwrap_or(Path::new(".")).to_path_buf();
    let models: Vec<(PathBuf, artic_solver::geometry::ObjectModel)> = args
        .objects
        .iter()
        .map(|o| {
            let p = if o.contains('/') || o.ends_with(".toml") {
                PathBuf::from(o)
            } else {
                config_dir.join("objects").join(format!("{o}.toml"))
            };
            let p = p
                .canonicalize()
                .with_context(|| format!("object {o}: {}", p.display()))?;
            let m = artic_solver::geometry::ObjectModel::load(&p)?;
            Ok((p, m))
        })
        .collect::<Result<_>>()?;
    let cell = &base.cell;
    let root = args
        .logs
        .clone()
        .unwrap_or_else(|| std::env::temp_dir().join(format!("artic-soak-{}", std::process::id())));
    std::fs::create_dir_all(&root)?;
    // Absolute: each episode's settings name its KB by this path, resolved from their own directory.
    let root = root
        .canonicalize()
        .with_context(|| format!("--logs {}", root.display()))?;
    let mut rng = Rng::new(args.seed);
    let (mut goals, mut replans, mut faulted, mut timeouts, mut leaked) = (0u64, 0u64, 0u64, 0u64, 0usize);
    let mut reactions: Vec<u64> = Vec::new();
    let mut reactions_by_object: std::collections::BTreeMap<String, Vec<u64>> = Default::default();
    let (mut exec_single, mut exec_merged) = (0.0f64, 0.0f64);
    let (mut unreachable, mut undecided): (Vec<u64>, Vec<u64>) = (Vec::new(), Vec::new());
    let mut safety = crate::demo::Safety::default();
    let (mut made, mut scripted) = (0u64, 0u64);
    let mut peak: std::collections::BTreeMap<String, u64> = Default::default();
    let mut fault_kinds: std::collections::BTreeMap<&str, u64> = Default::default();
    use artic_protocol::supervisor::FaultKind;
    let names: Vec<String> = models.iter().map(|(_, m)| m.name.clone()).collect();
    println!(
        "artic soak: {} episodes{}, seed {}, interventions {:?}, objects: {}",
        args.episodes,
        if args.first > 1 {
            format!(" from episode {}", args.first)
        } else {
            String::new()
        },
        args.seed,
        args.interventions,
        if names.is_empty() {
            base.object.name.clone()
        } else {
            names.join(", ")
        }
    );
    // Starts lie at least this far inside the table edge: the planner keeps its edge
    // clearance, and a start perceived within noise of the edge would only measure the
    // noise (a start judged off the table is a fault waiting for a person).
    let margin = cell.edge_clearance.max(5.0 * base.settings.camera.position_noise_m);
    let inner = geometry::Cell {
        table_min: [cell.table_min[0] + margin, cell.table_min[1] + margin],
        table_max: [cell.table_max[0] - margin, cell.table_max[1] - margin],
        ..cell.clone()
    };
    for ep in 1..args.first + args.episodes {
        if artic_runtime::shutdown::requested() {
            break;
        }
        let (model, object) = match models.get((ep as usize - 1) % models.len().max(1)) {
            Some((p, m)) => (Some(p.as_path()), m),
            None => (None, &base.object),
        };
        let n = object.links();
        // A start and goal that are allowed and connected by an executable plan.
        let draw = |rng: &mut Rng| -> Vec<u16> { (0..n).map(|_| (rng.below(4) * 90) as u16).collect() };
        let (start, goal, first_plan) = loop {
            let (s, g) = (draw(&mut rng), draw(&mut rng));
            let ok = |c: &geometry::Cell, a: &[u16]| {
                geometry::check_configuration(object, c, cell.object_base, a).is_empty()
            };
            if s == g || !ok(&inner, &s) || !ok(cell, &g) {
                continue;
            }
            let p = Problem::from_degrees(90, &s, &g.iter().map(|&a| Some(a)).collect::<Vec<_>>())?;
            let limits = SearchLimits {
                max_expansions: 50_000,
                ..SearchLimits::default()
            };
            let geometry = Geometry {
                object,
                cell,
                base: cell.object_base,
            };
            if let Ok(plan) = planner::plan(&Request {
                limits,
                ..Request::geometric(&p, Mode::Both, geometry)
            }) {
                break (s, g, plan);
            }
        };
        let dir = root.join(format!("episode-{ep:04}"));
        std::fs::create_dir_all(&dir)?;
        let problem = Problem::from_degrees(90, &start, &goal.iter().map(|&a| Some(a)).collect::<Vec<_>>())?;
        let kb = dir.join("kb.lp");
        std::fs::write(&kb, problem.to_kb().write(KbFormat::Paper))?;
        let cfg = dir.join("artic.toml");
        let path = |p: &Path| toml::Value::String(p.display().to_string());
        let mut overrides = vec![("object", "kb", path(&kb))];
        if let Some(m) = model {
            overrides.push(("object", "model", path(m)));
        }
        std::fs::write(&cfg, artic_runtime::settings::rewrite(&args.config, &overrides)?)?;
        let intervene = rng.below(2) == 1;
        let scenario = dir.join("scenario.toml");
        let person = if intervene {
            script(
                &mut rng,
                n,
                plan::merge(&first_plan.actions).len(),
                args.interventions,
                &base.settings,
            )
        } else {
            Script {
                toml: String::new(),
                what: String::new(),
                moves: 0,
                at_goal: false,
            }
        };
        std::fs::write(&scenario, &person.toml)?;
        let arm_args: Vec<String> = match rng.below(6) {
            0 => vec!["--fault".into(), format!("refuse@{}", 1 + rng.below(2))],
            1 => vec!["--fault".into(), format!("ghost@{}", 1 + rng.below(2))],
            _ => vec![],
        };
        if ep < args.first {
            // Drawn (the same random stream), not run.
            std::fs::remove_dir_all(&dir)?;
            continue;
        }
        let loaded = Settings::load(&cfg)?;
        let prefix = format!("artic_soak{}_{ep}_", std::process::id());
        let spec = Episode {
            config: &cfg,
            scenario: &scenario,
            arm_args: &arm_args,
            timeout: Duration::from_secs_f64(args.timeout),
            logs: &dir,
            prefix: &prefix,
            interventions: person.moves,
            wait_at_goal: person.at_goal,
            live: false,
            camera_node: None,
        };
        let r = episode(&spec, &loaded)?;
        let what = &person.what;
        // The drawn start's plan, executed one command per action or per merged motion.
        let arm = &base.settings.arm;
        exec_single += execution_s(&first_plan.actions, arm);
        exec_merged += execution_s(&plan::merge(&first_plan.actions), arm);
        // After the person's last move: can the goal still be reached from where
        // the simulated world says the object lies?
        let reach = reachability(
            r.after_person.as_ref(),
            object,
            cell,
            &goal,
            base.settings.planning.mode,
        );
        let s = &r.summary;
        replans += s.replans;
        reactions.extend(&s.reactions_us);
        reactions_by_object
            .entry(object.name.clone())
            .or_default()
            .extend(&s.reactions_us);
        leaked += r.leaked.len();
        safety.add(&r.safety);
        made += r.interventions_made;
        scripted += person.moves;
        for (name, kb) in &r.peak_rss_kb {
            let e = peak
                .entry(name.trim_end_matches(char::is_numeric).to_string())
                .or_default();
            *e = (*e).max(*kb);
        }
        let last = r.last.clone().unwrap_or_default();
        if reach == Reach::Unreachable && r.outcome != "goal" {
            unreachable.push(ep);
        }
        if reach == Reach::Undecided {
            undecided.push(ep);
        }
        match r.outcome {
            "goal" => goals += 1,
            "faulted" => {
                faulted += 1;
                let kind = s.status.and_then(|st| FaultKind::from_code(st.fault));
                *fault_kinds
                    .entry(kind.map_or("not faulted by its last status", FaultKind::describe))
                    .or_default() += 1;
            }
            _ => timeouts += 1,
        }
        println!(
            "  episode {ep:>4}: {:<7} {start:?} → {goal:?}{}{}  replans {}  {:.1} s{}",
            r.outcome,
            match (intervene, r.interventions_made) {
                (false, _) => String::new(),
                (true, 0) => format!(", intervention not made (invalid): {what}"),
                (true, _) => format!(", intervention: {what}"),
            },
            if arm_args.is_empty() {
                String::new()
            } else {
                format!(", arm {}", arm_args[1])
            },
            s.replans,
            r.wall.as_secs_f64(),
            if r.outcome == "goal" {
                String::new()
            } else {
                format!("  (last: {} — {})", last.0, last.1)
            }
        );
        match reach {
            Reach::Unreachable => {
                println!("                 the goal is unreachable from where the person left the object")
            }
            Reach::Undecided => println!(
                "                 reachability of the goal after the person's move undecided within the budget"
            ),
            _ => {}
        }
        if r.safety != crate::demo::Safety::default() {
            println!("                 safety: {}", r.safety);
        }
        if r.outcome == "interrupted" {
            break;
        }
    }
    let episodes = goals + faulted + timeouts;
    println!("\nsoak summary (seed {}):", args.seed);
    println!("  episodes reaching the goal: {goals} of {episodes}");
    let reachable = episodes - unreachable.len() as u64;
    println!(
        "  goal unreachable after the person's move (no plan, proven from the simulated world's configuration): {} {:?}; \
         of the other {reachable}, {goals} reach the goal ({:.1} %)",
        unreachable.len(),
        unreachable,
        if reachable == 0 { 0.0 } else { 100.0 * goals as f64 / reachable as f64 }
    );
    if !undecided.is_empty() {
        println!("  reachability undecided within the budget: {undecided:?}");
    }
    let kinds: Vec<String> = fault_kinds.iter().map(|(k, n)| format!("{n} {k}")).collect();
    println!("  faulted, waiting for a human: {faulted} ({})", kinds.join(", "));
    println!("  other outcomes (timeouts, articd exits): {timeouts}");
    println!(
        "  human interventions: {made} made of {scripted} scripted (the others would have made the object invalid)"
    );
    println!("  replans: {replans}");
    let mean = if reactions.is_empty() {
        0.0
    } else {
        reactions.iter().sum::<u64>() as f64 / reactions.len() as f64
    };
    println!(
        "  reaction (stable configuration → plan ready): mean {:.2} ms, p99 {:.2} ms, n {}",
        mean / 1e3,
        quantile(&mut reactions, 0.99) / 1e3,
        reactions.len()
    );
    for (name, xs) in &mut reactions_by_object {
        println!(
            "    {name}: mean {:.2} ms, p99 {:.2} ms, n {}",
            xs.iter().sum::<u64>() as f64 / xs.len().max(1) as f64 / 1e3,
            quantile(xs, 0.99) / 1e3,
            xs.len()
        );
    }
    println!(
        "  execution time of the drawn plans (arm model: {} s grasp and release each, {}°/s): \
         one command per action {exec_single:.1} s, one per merged motion {exec_merged:.1} s ({:.1} % less)",
        base.settings.arm.grasp_s,
        base.settings.arm.speed_deg_s,
        if exec_single > 0.0 {
            100.0 * (1.0 - exec_merged / exec_single)
        } else {
            0.0
        }
    );
    let rss: Vec<String> = peak
        .iter()
        .map(|(n, kb)| format!("{n} {:.1} MiB", *kb as f64 / 1024.0))
        .collect();
    println!("  peak RSS: {}", rss.join(", "));
    println!("  shared-memory segments left after shutdown: {leaked}");
    println!(
        "  unsafe commands sent (refused by the arm's own reach check): {}",
        safety.unsafe_commands
    );
    println!(
        "  unsafe motions seen by the simulated world: {}",
        safety.unsafe_motions
    );
    println!(
        "  commands from a stale start (the world's check of each command's start): {}; raced a person's move: {}",
        safety.stale_commands, safety.raced_commands
    );
    println!(
        "  caught by articd: {} plans rejected by re-validation, {} commands blocked (object moved), \
         {} running commands stopped (a person's change made finishing them unsafe)",
        safety.plans_rejected, safety.commands_blocked, safety.commands_stopped
    );
    if args.logs.is_none() {
        let _ = std::fs::remove_dir_all(&root);
    }
    // Faulted episodes are correct behaviour (a random intervention, or perception noise at
    // the table edge, can leave no executable plan: the supervisor waits for a human);
    // anything else — a timeout, leaked shared memory, an unsafe command or motion — fails.
    Ok(if timeouts == 0 && leaked == 0 && goals > 0 && safety.clean() {
        exit::OK
    } else {
        exit::REJECTED
    })
}
