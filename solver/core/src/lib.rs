//! artic-solver: the "green" modules of the paper's Figure 3 as a pure library.
//!
//! - [`kb`] and [`parse`]: the Knowledge Base (paper §4.1), read and written in the
//!   paper's ASP fact format, the CAP benchmark variant, JSON and TOML;
//! - [`consistency`]: the Consistency Checking module (§4.2), rules c1a…c14 plus k1…k6;
//! - [`angle`]: exact angles (millidegrees), the lowest layer;
//! - [`model`]: configurations, manipulation modes (forward, backward, both) and moves;
//! - [`exact`]: shortest plans in closed form (the Action Planner, §4.3, without search);
//! - [`search`]: A* with admissible heuristics, budgets and pluggable constraints;
//! - [`geometry`] and [`motion`]: object and cell models, the one definition of an
//!   executable state and move (docs/geometry.md), the geometric planner's space;
//! - [`offgrid`]: the action model for a start anywhere (partial moves onto the grid, among the steps);
//! - [`goal`]: the Goal Checker (§4.4);
//! - [`plan`] and [`validate`]: plans in JSON/ASP/PDDL and an independent validator;
//! - [`planner`]: the one planning API, `plan(request) -> Result<Plan, PlanError>`, over every planner above;
//! - [`storyboard`]: a plan drawn as SVG, one panel per state;
//! - [`perception`]: a frame of tag poses → a discrete configuration (assumption A4);
//! - `asp` (feature `clingo`): the paper's encodings on clingo.
//!
//! No async, no IPC, no clocks: everything here is testable with plain unit and
//! property tests.

pub mod angle;
#[cfg(feature = "clingo")]
pub mod asp;
pub mod consistency;
pub mod exact;
pub mod geometry;
pub mod goal;
pub mod kb;
pub mod model;
pub mod motion;
pub mod offgrid;
pub mod parse;
pub mod perception;
pub mod plan;
pub mod planner;
pub mod rng;
pub mod search;
pub mod storyboard;
pub mod validate;

pub use consistency::{Report, Violation};
pub use kb::KnowledgeBase;
pub use model::{Mode, Move, Problem, Side};
pub use plan::{Plan, PlanFormat};
