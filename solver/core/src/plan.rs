//! Plans and their three written forms.
//!
//! - JSON: `{"mode","granularity","length","optimal","actions":[{"step","link","hold","from","to"}],"states"}`
//!   with angles in degrees and `states` the `length + 1` configurations.
//! - ASP: `changeAngle(J1,J2,A,Ai,T).` as in the paper's Figure 6 — link `J1`
//!   turns from `Ai` to `A` holding `J2`, at step `T` (from 1).
//! - PDDL: one action a line in the names of the CAP domain `joint_bar`
//!   (`increase_angle` / `decrease_angle`), for external validators such as VAL.
//!   That domain has forward moves only, so plans with backward moves have no
//!   PDDL form.
//!
//! Reading accepts all three (for `artic validate`); nothing here checks that a
//! plan is valid — that is [`crate::validate`].

use std::fmt::Write as _;

use serde::{Deserialize, Serialize};

use crate::model::ArmSide;
use crate::model::{Deg, Mode, Move, Problem, Side};

/// One action as written in a plan (angles in degrees; points in metres, robot frame).
/// The execution fields are present when the plan was made with geometry.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Action {
    pub step: usize,
    pub link: u16,
    pub hold: u16,
    /// The turned link's angle before and after: whole grid degrees, except for
    /// a partial move from an off-grid start (less than one step, onto the grid).
    pub from: Deg,
    pub to: Deg,
    /// The arm holding the held link (absent when link 1 turns about the fixed reference).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub arm_hold: Option<ArmSide>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub arm_turn: Option<ArmSide>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grasp_hold: Option<[f64; 2]>,
    /// Where the turning arm grasps the turned link at the start of the action.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grasp_turn: Option<[f64; 2]>,
    /// The joint point the turned links rotate about.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pivot: Option<[f64; 2]>,
    /// Set when this is one arm motion for several consecutive plan actions
    /// ([`merge`]): one grasp, one longer arc. Plans never contain it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub merged: Option<Merged>,
}

/// An arm motion made of `steps` (≥ 2) consecutive plan actions, from the
/// first's `step` on: the turned links rotate by `turn_milli` millidegrees in
/// all (signed; it may exceed 180°, so it is not the short way from `from` to `to`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Merged {
    pub steps: u16,
    pub turn_milli: i32,
}

impl Action {
    /// Step `step`: the grid move `mv` made from the turned link's angle
    /// `from` (whole degrees) at granularity `g` (no arms, grasps or pivot).
    pub fn of_move(step: usize, mv: Move, from: u16, g: u16) -> Self {
        let amount = i32::from(mv.delta) * crate::offgrid::grid_milli(g) as i32;
        Self::of_turn(step, mv, Deg::whole(from), amount)
    }

    /// Step `step`: the move `mv` turning link `mv.link` from `from` by
    /// `amount` millidegrees — a grid step or a partial move (no arms, grasps or pivot).
    pub fn of_turn(step: usize, mv: Move, from: Deg, amount: i32) -> Self {
        Self {
            step,
            link: mv.link,
            hold: mv.hold(),
            from,
            to: Deg::from_milli(i64::from(from.milli()) + i64::from(amount)),
            ..Self::default()
        }
    }

    /// How far the turned link turns, millidegrees: the short way, in
    /// (−180°, 180°], or a merged motion's whole turn.
    pub fn turned_milli(&self) -> i32 {
        match self.merged {
            Some(m) => m.turn_milli,
            None => crate::angle::short_way(i64::from(self.to.milli()) - i64::from(self.from.milli())) as i32,
        }
    }

    /// The plan actions this arm motion makes: 1, or a merged motion's steps.
    pub fn steps(&self) -> usize {
        self.merged.map_or(1, |m| usize::from(m.steps))
    }

    /// Is this a partial move (less than one step of `granularity` degrees)?
    pub fn is_partial(&self, granularity: u16) -> bool {
        self.merged.is_none() && self.turned_milli().unsigned_abs() != crate::offgrid::grid_milli(granularity)
    }

    /// The plan actions of a merged motion (itself when not merged): a partial
    /// first move if its turn is not whole steps, then whole steps; execution
    /// fields from the first (the turning arm's grasp at each start is not
    /// recomputed: use [`Action::merged`] only for what the arm executes).
    pub fn split(&self, granularity: u16) -> Vec<Action> {
        let Some(m) = self.merged else { return vec![*self] };
        let grid = crate::offgrid::grid_milli(granularity) as i32;
        let sign = self.turned_milli().signum();
        let full = (i32::from(m.steps) - 1) * grid;
        let first = m.turn_milli - sign * full;
        let mut out = Vec::with_capacity(usize::from(m.steps));
        let mut from = self.from;
        for (k, amount) in std::iter::once(first)
            .chain(std::iter::repeat_n(sign * grid, usize::from(m.steps) - 1))
            .enumerate()
        {
            let a = Action {
                step: self.step + k,
                to: Deg::from_milli(i64::from(from.milli()) + i64::from(amount)),
                from,
                merged: None,
                ..*self
            };
            from = a.to;
            out.push(a);
        }
        out
    }

    /// Forward when the held link is the one before the turned link.
    pub fn side(&self) -> Side {
        if self.hold + 1 == self.link {
            Side::Forward
        } else {
            Side::Backward
        }
    }

    /// +1 when the turned link's angle grows (by the step, or by a partial
    /// move's amount), −1 when it shrinks.
    pub fn direction(&self, _granularity: u16) -> i8 {
        if self.turned_milli() > 0 {
            1
        } else {
            -1
        }
    }

    /// The move (link, side, direction) this action makes at `granularity` degrees per step.
    pub fn to_move(&self, granularity: u16) -> Move {
        Move::new(self.link, self.side(), self.direction(granularity))
    }
}

/// A plan with the configurations it passes through.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Plan {
    pub mode: Mode,
    pub granularity: u16,
    pub length: usize,
    pub optimal: bool,
    pub actions: Vec<Action>,
    /// `length + 1` rows of absolute angles (degrees) of links 1..n.
    pub states: Vec<Vec<Deg>>,
    /// With geometry: the base point p(0) of each state (metres).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bases: Option<Vec<[f64; 2]>>,
    /// Arm motions after merging consecutive turns of one link in one direction with the same holds.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub motions: Option<usize>,
}

/// A plan read from a file: what each format can carry.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanFile {
    pub bases: Option<Vec<[f64; 2]>>,
    pub mode: Option<Mode>,
    pub granularity: Option<u16>,
    pub length: Option<usize>,
    pub actions: Vec<Action>,
    pub states: Option<Vec<Vec<Deg>>>,
}

impl From<&Plan> for PlanFile {
    /// Everything a written plan carries, for the validator.
    fn from(plan: &Plan) -> Self {
        PlanFile {
            mode: Some(plan.mode),
            granularity: Some(plan.granularity),
            length: Some(plan.length),
            actions: plan.actions.clone(),
            states: Some(plan.states.clone()),
            bases: plan.bases.clone(),
        }
    }
}

/// The written form of a plan.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlanFormat {
    Json,
    Asp,
    Pddl,
}

impl PlanFormat {
    pub fn parse_name(s: &str) -> Option<Self> {
        match s {
            "json" => Some(Self::Json),
            "asp" => Some(Self::Asp),
            "pddl" => Some(Self::Pddl),
            _ => None,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum PlanError {
    #[error("step {step} is a backward move (link {link} holding {hold}); the PDDL domain joint_bar has forward moves only: use --format json or asp")]
    NoPddlBackward { step: usize, link: u16, hold: u16 },
    #[error("step {step} is a partial move from an off-grid start; the PDDL domain joint_bar has whole steps only: use --format json or asp")]
    NoPddlPartial { step: usize },
    #[error("line {line}: {message}")]
    Syntax { line: usize, message: String },
    #[error("{0}")]
    Json(String),
}

impl Plan {
    /// The plan of `moves` from the problem's start (on the grid or not, under
    /// the model of [`crate::offgrid`]).
    ///
    /// # Panics
    /// When the model does not allow a move: planners only make allowed ones.
    pub fn from_moves(problem: &Problem, mode: Mode, moves: &[Move], optimal: bool) -> Self {
        let g = problem.granularity;
        let start = crate::offgrid::start_of(problem);
        let steps = crate::offgrid::replay(&start, moves, g).expect("planned moves are allowed by the model");
        let mut states = vec![start.degrees(g)];
        let mut actions = Vec::with_capacity(moves.len());
        for (i, (&mv, (amount, next))) in moves.iter().zip(steps).enumerate() {
            let from = states[i][usize::from(mv.link) - 1];
            actions.push(Action::of_turn(i + 1, mv, from, amount));
            states.push(next.degrees(g));
        }
        Plan {
            mode,
            granularity: problem.granularity,
            length: moves.len(),
            optimal,
            actions,
            states,
            bases: None,
            motions: None,
        }
    }

    pub fn write(&self, format: PlanFormat) -> Result<String, PlanError> {
        match format {
            PlanFormat::Json => Ok(self.to_json()),
            PlanFormat::Asp => Ok(self.to_asp()),
            PlanFormat::Pddl => self.to_pddl(),
        }
    }

    /// JSON with one action and one state per line (still plain JSON).
    pub fn to_json(&self) -> String {
        let rows = |items: Vec<String>| {
            if items.is_empty() {
                "[]".to_string()
            } else {
                format!("[\n    {}\n  ]", items.join(",\n    "))
            }
        };
        let actions = rows(
            self.actions
                .iter()
                .map(|a| serde_json::to_string(a).expect("action serializes"))
                .collect(),
        );
        let states = rows(
            self.states
                .iter()
                .map(|s| serde_json::to_string(s).expect("state serializes"))
                .collect(),
        );
        let mut extra = String::new();
        if let Some(m) = self.motions {
            extra.push_str(&format!(",\n  \"motions\": {m}"));
        }
        if let Some(b) = &self.bases {
            let rows = rows(
                b.iter()
                    .map(|p| serde_json::to_string(p).expect("point serializes"))
                    .collect(),
            );
            extra.push_str(&format!(",\n  \"bases\": {rows}"));
        }
        format!(
            "{{\n  \"mode\": \"{}\",\n  \"granularity\": {},\n  \"length\": {},\n  \"optimal\": {},\n  \"actions\": {actions},\n  \"states\": {states}{extra}\n}}\n",
            self.mode, self.granularity, self.length, self.optimal
        )
    }

    pub fn to_asp(&self) -> String {
        let mut out = String::new();
        for a in &self.actions {
            let _ = writeln!(
                out,
                "changeAngle({},{},{},{},{}).",
                a.link, a.hold, a.to, a.from, a.step
            );
        }
        out
    }

    pub fn to_pddl(&self) -> Result<String, PlanError> {
        let mut out = String::new();
        for a in &self.actions {
            if a.hold != a.link.wrapping_sub(1) {
                return Err(PlanError::NoPddlBackward {
                    step: a.step,
                    link: a.link,
                    hold: a.hold,
                });
            }
            if a.is_partial(self.granularity) {
                return Err(PlanError::NoPddlPartial { step: a.step });
            }
            let name = if a.direction(self.granularity) > 0 {
                "increase_angle"
            } else {
                "decrease_angle"
            };
            let _ = writeln!(out, "({name} link{} angle{} angle{})", a.link, a.from, a.to);
        }
        Ok(out)
    }

    /// Arm motions after execution-level merging ([`merge`]).
    pub fn arm_motions(&self) -> usize {
        merge(&self.actions).len()
    }

    /// The plan's moves (link, side, direction), as the supervisor replays them.
    pub fn moves(&self) -> Vec<Move> {
        moves_of(&self.actions, self.granularity)
    }
}

/// Can `b` follow `a` in one arm motion? The same link turning in the same
/// direction about the same joint, held by the same link (and, with geometry,
/// the same arms, the same pivot and the same grasp on the held link): one
/// grasp and one longer arc. The turned link's grasp (its middle) turns with it.
fn continues(a: &Action, b: &Action) -> bool {
    let same = |p: Option<[f64; 2]>, q: Option<[f64; 2]>| match (p, q) {
        (Some(p), Some(q)) => (p[0] - q[0]).abs() <= 1e-9 && (p[1] - q[1]).abs() <= 1e-9,
        (p, q) => p.is_none() && q.is_none(),
    };
    a.merged.is_none()
        && b.merged.is_none()
        && (a.link, a.hold, a.arm_hold, a.arm_turn) == (b.link, b.hold, b.arm_hold, b.arm_turn)
        && a.turned_milli().signum() == b.turned_milli().signum()
        && a.to == b.from
        && same(a.pivot, b.pivot)
        && same(a.grasp_hold, b.grasp_hold)
}

/// The arm motions of `actions` (a plan, or its rest): runs of actions that
/// [`continue`](continues) one another become one merged action (from the
/// first's start to the last's end, the first's execution fields); a run of
/// one is the action itself. Regrasping dominates robot time: the plan's
/// `motions` count these, and articd sends one arm command per motion.
pub fn merge(actions: &[Action]) -> Vec<Action> {
    let mut out: Vec<Action> = Vec::new();
    let mut rest = actions;
    while let Some(m) = first_motion(rest) {
        rest = &rest[m.steps()..];
        out.push(m);
    }
    out
}

/// The first arm motion of `actions` (the first of [`merge`]), without
/// merging the rest; `None` when there are no actions.
pub fn first_motion(actions: &[Action]) -> Option<Action> {
    let first = *actions.first()?;
    let n = 1 + actions.windows(2).take_while(|w| continues(&w[0], &w[1])).count();
    if n == 1 {
        return Some(first);
    }
    let turn: i32 = actions[..n].iter().map(Action::turned_milli).sum();
    Some(Action {
        to: actions[n - 1].to,
        merged: Some(Merged {
            steps: n as u16,
            turn_milli: turn,
        }),
        ..first
    })
}

/// The moves (link, side, direction) of `actions` at `granularity` degrees per step.
pub fn moves_of(actions: &[Action], granularity: u16) -> Vec<Move> {
    actions.iter().map(|a| a.to_move(granularity)).collect()
}

/// Reads a plan in any of the three forms, told apart by content.
pub fn read_plan(text: &str) -> Result<PlanFile, PlanError> {
    let trimmed = text.trim_start();
    if trimmed.starts_with('{') {
        let plan: Plan =
            serde_json::from_str(text).map_err(|e| PlanError::Json(format!("not a plan in JSON form: {e}")))?;
        return Ok(PlanFile::from(&plan));
    }
    if text.contains("changeAngle") {
        return read_asp(text);
    }
    read_pddl(text)
}

fn read_asp(text: &str) -> Result<PlanFile, PlanError> {
    let mut actions: Vec<Action> = Vec::new();
    for (lineno, line) in text.lines().enumerate() {
        let line = line.split('%').next().unwrap_or("");
        let mut rest = line;
        while let Some(at) = rest.find("changeAngle(") {
            let args_start = at + "changeAngle(".len();
            let Some(close) = rest[args_start..].find(')') else {
                return Err(PlanError::Syntax {
                    line: lineno + 1,
                    message: "unclosed `changeAngle(`".into(),
                });
            };
            let words: Vec<&str> = rest[args_start..args_start + close].split(',').map(str::trim).collect();
            let bad = || PlanError::Syntax {
                line: lineno + 1,
                message: "expected `changeAngle(J1,J2,A,Ai,T)`: links and step non-negative integers, \
                          angles in degrees (decimals only for a partial move)"
                    .into(),
            };
            if words.len() != 5 {
                return Err(bad());
            }
            let int = |w: &str| w.parse::<u16>().map_err(|_| bad());
            let angle = |w: &str| Deg::parse(w).map_err(|_| bad());
            actions.push(Action {
                step: usize::from(int(words[4])?),
                link: int(words[0])?,
                hold: int(words[1])?,
                to: angle(words[2])?,
                from: angle(words[3])?,
                ..Action::default()
            });
            rest = &rest[args_start + close..];
        }
    }
    actions.sort_by_key(|a| a.step);
    for (i, a) in actions.iter().enumerate() {
        if a.step != i + 1 {
            return Err(PlanError::Syntax {
                line: 0,
                message: format!(
                    "changeAngle time steps must be 1..{} once each; step {} is missing or repeated",
                    actions.len(),
                    i + 1
                ),
            });
        }
    }
    Ok(PlanFile {
        mode: None,
        granularity: None,
        length: None,
        actions,
        states: None,
        bases: None,
    })
}

fn read_pddl(text: &str) -> Result<PlanFile, PlanError> {
    let mut actions = Vec::new();
    for (lineno, raw) in text.lines().enumerate() {
        let line = raw.split(';').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let err = |message: String| PlanError::Syntax {
            line: lineno + 1,
            message,
        };
        let open = line
            .find('(')
            .ok_or_else(|| err(format!("expected `(action link angle angle)`, found `{line}`")))?;
        let close = line.rfind(')').ok_or_else(|| err("missing `)`".into()))?;
        let words: Vec<String> = line[open + 1..close]
            .split_whitespace()
            .map(str::to_lowercase)
            .collect();
        let num = |w: &str, prefix: &str| -> Result<u16, PlanError> {
            w.strip_prefix(prefix)
                .and_then(|v| v.parse().ok())
                .ok_or_else(|| err(format!("expected `{prefix}<number>`, found `{w}`")))
        };
        if words.len() != 4 {
            return Err(err(format!(
                "expected `(increase_angle|decrease_angle linkN angleA angleB)`, found `{line}`"
            )));
        }
        if words[0] != "increase_angle" && words[0] != "decrease_angle" {
            return Err(err(format!(
                "unknown action `{}`: the joint_bar domain has increase_angle and decrease_angle",
                words[0]
            )));
        }
        let link = num(&words[1], "link")?;
        let (from, to) = (Deg::from(num(&words[2], "angle")?), Deg::from(num(&words[3], "angle")?));
        actions.push(Action {
            step: actions.len() + 1,
            link,
            hold: link.wrapping_sub(1),
            from,
            to,
            ..Action::default()
        });
    }
    Ok(PlanFile {
        mode: Some(Mode::Forward),
        granularity: None,
        length: None,
        actions,
        states: None,
        bases: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Plan {
        let p = Problem::from_degrees(90, &[90, 180, 180], &[Some(180), None, Some(90)]).unwrap();
        Plan::from_moves(
            &p,
            Mode::Forward,
            &[Move::new(1, Side::Forward, 1), Move::new(3, Side::Forward, -1)],
            true,
        )
    }

    #[test]
    fn formats_read_back_to_the_same_actions() {
        let plan = sample();
        assert_eq!(
            plan.states,
            vec![vec![90, 180, 180], vec![180, 270, 270], vec![180, 270, 180]]
        );
        let json: Plan = serde_json::from_str(&plan.to_json()).unwrap();
        assert_eq!(json, plan);
        for f in [PlanFormat::Json, PlanFormat::Asp, PlanFormat::Pddl] {
            let text = plan.write(f).unwrap();
            let back = read_plan(&text).unwrap();
            assert_eq!(back.actions, plan.actions, "{f:?}: {text}");
        }
        assert_eq!(
            plan.to_asp(),
            "changeAngle(1,0,180,90,1).\nchangeAngle(3,2,180,270,2).\n"
        );
        assert_eq!(
            plan.to_pddl().unwrap(),
            "(increase_angle link1 angle90 angle180)\n(decrease_angle link3 angle270 angle180)\n"
        );
        assert_eq!(
            plan.moves(),
            [Move::new(1, Side::Forward, 1), Move::new(3, Side::Forward, -1)]
        );
    }

    #[test]
    fn backward_plans_have_no_pddl_form() {
        let p = Problem::from_degrees(90, &[0, 0], &[Some(90), None]).unwrap();
        let plan = Plan::from_moves(&p, Mode::Both, &[Move::new(1, Side::Backward, 1)], true);
        assert!(matches!(plan.to_pddl(), Err(PlanError::NoPddlBackward { step: 1, .. })));
    }

    #[test]
    fn reading_rejects_broken_plans() {
        assert!(read_plan("changeAngle(1,0,90,0,2).").is_err());
        assert!(read_plan("changeAngle(1,0,90,0,1). changeAngle(2,1,90,0,1).").is_err());
        assert!(read_plan("changeAngle(1,0,x,0,1).").is_err());
        assert!(read_plan("(rotate link1 angle0 angle90)").is_err());
        assert!(read_plan("(increase_angle link1 angle0)").is_err());
        assert!(read_plan("{\"mode\":\"sideways\"}").is_err());
        let ok = read_plan("; VAL style\n0: (INCREASE_ANGLE LINK2 ANGLE0 ANGLE90) [1]\n").unwrap();
        assert_eq!(
            ok.actions,
            [Action {
                step: 1,
                link: 2,
                hold: 1,
                from: Deg::whole(0),
                to: Deg::whole(90),
                ..Action::default()
            }]
        );
    }
}
