//! The operator CLI's shared vocabulary: exit codes and the option types
//! (`artic-lab` uses them too, so its commands read like `artic`'s).

use std::path::PathBuf;

use artic_solver::kb::KbFormat;
use artic_solver::model::Mode;
use artic_solver::plan::PlanFormat;
use clap::ValueEnum;

/// Exit codes of the `artic` CLI.
pub mod exit {
    pub const OK: u8 = 0;
    pub const REJECTED: u8 = 1;
    pub const UNREADABLE: u8 = 2;
    pub const NO_PLAN: u8 = 3;
    pub const BUDGET: u8 = 4;
}

#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
pub enum ReportFormat {
    Text,
    Json,
}

#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
pub enum ModeArg {
    Forward,
    Backward,
    Both,
}

impl From<ModeArg> for Mode {
    fn from(m: ModeArg) -> Self {
        match m {
            ModeArg::Forward => Mode::Forward,
            ModeArg::Backward => Mode::Backward,
            ModeArg::Both => Mode::Both,
        }
    }
}

#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
pub enum PlanFormatArg {
    Json,
    Asp,
    Pddl,
}

impl From<PlanFormatArg> for PlanFormat {
    fn from(f: PlanFormatArg) -> Self {
        match f {
            PlanFormatArg::Json => PlanFormat::Json,
            PlanFormatArg::Asp => PlanFormat::Asp,
            PlanFormatArg::Pddl => PlanFormat::Pddl,
        }
    }
}

#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
pub enum PlannerArg {
    /// The closed-form optimum (`artic_solver::exact`).
    Exact,
    /// A* over configurations with the closed form as heuristic.
    Astar,
}

/// The physical object and cell, for the geometric checks (rules g1–g4).
#[derive(clap::Args, Debug, Clone)]
pub struct GeometryArgs {
    /// Object model (e.g. config/objects/5-link.toml): also check the initial and
    /// the goal configuration for self-collision (g1), table (g2), reach (g3), fold (g4).
    #[arg(long)]
    pub object: Option<PathBuf>,
    /// Robot cell (table, arms); default config/cells/baxter.toml.
    #[arg(long, requires = "object")]
    pub cell: Option<PathBuf>,
    /// Base point p(0) of the object, `X,Y` in metres (default: the cell's object_base).
    #[arg(long, requires = "object", value_delimiter = ',', allow_hyphen_values = true)]
    pub base: Option<Vec<f64>>,
}

/// How to solve: which backend, and its knobs.
#[derive(clap::Args, Debug, Clone)]
pub struct SolveArgs {
    #[arg(long, value_enum, default_value_t = BackendArg::Native)]
    pub backend: BackendArg,
    /// Native backend: the closed form, or A* with the closed form as heuristic.
    #[arg(long, value_enum, default_value_t = PlannerArg::Exact)]
    pub planner: PlannerArg,
    /// Clingo backend: how to search (see docs/encodings.md).
    #[arg(long, value_enum, default_value_t = StrategyArg::Incremental)]
    pub strategy: StrategyArg,
    /// Clingo backend: the mode encoding to use instead of config/encodings/<mode>.lp.
    #[arg(long)]
    pub encoding: Option<PathBuf>,
    /// Give up after this many seconds (exit 4, "no plan found within"): clingo, and
    /// geometric planning (default: no time limit, the search budget bounds it).
    #[arg(long)]
    pub timeout: Option<f64>,
    /// Geometric planning: the search budget, states expanded (exit 4 when reached;
    /// about 200 bytes each, plus 16 bytes per generated edge, at most 10 per state).
    #[arg(long, default_value_t = artic_solver::search::SearchLimits::DEFAULT_EXPANSIONS)]
    pub max_states: usize,
    /// Clingo backend: largest horizon tried (default: goal links × ⌊K/2⌋, a bound
    /// on every shortest plan).
    #[arg(long)]
    pub horizon: Option<u32>,
}

#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
pub enum BackendArg {
    /// The solver core (closed form or A*).
    Native,
    /// The paper's encodings on clingo (needs a build with `--features clingo`).
    Clingo,
}

#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
pub enum StrategyArg {
    /// Iterative deepening, multi-shot: shortest plans.
    Incremental,
    /// Iterative deepening, re-grounded from scratch per horizon (the paper's loop): shortest plans.
    Restart,
    /// Fixed horizon, heuristic + optimisation: shortest when proven in time.
    Optsat,
    /// Fixed horizon, a choice rule selects the goal step: any plan.
    Choice,
}

#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
pub enum KbFormatArg {
    Paper,
    Cap,
    Json,
    Toml,
}

impl From<KbFormatArg> for KbFormat {
    fn from(f: KbFormatArg) -> Self {
        match f {
            KbFormatArg::Paper => KbFormat::Paper,
            KbFormatArg::Cap => KbFormat::Cap,
            KbFormatArg::Json => KbFormat::Json,
            KbFormatArg::Toml => KbFormat::Toml,
        }
    }
}
