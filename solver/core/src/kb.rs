//! The knowledge base (paper §4.1): the facts the camera gives about the object.
//!
//! A [`KnowledgeBase`] holds the atoms exactly as they were written — it may be
//! inconsistent (that is what [`crate::consistency`] is for) — so every value is
//! kept as a plain integer. It is read from the paper's ASP fact format (Figure 4),
//! from the variant of the public CAP benchmark instances, or from its serde form
//! (JSON/TOML), and written back out in any of them.
//!
//! This module never interprets the facts: turning a consistent KB into a
//! planning problem is [`crate::model::Problem::from_kb`]. Reading one from a
//! file or from ASP text (`KnowledgeBase::load`, `KnowledgeBase::from_asp`) is in
//! [`crate::parse`], which builds on the types here.

use std::collections::BTreeSet;
use std::fmt::Write as _;

use serde::{Deserialize, Serialize};

/// Upper bound of a `time/1` range as written: a number, or the symbolic
/// constant `timemax` that the iterative-deepening driver sets (paper §4.3).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TimeBound {
    /// `time(a..b)` with a literal `b`.
    At(i64),
    /// `time(a..timemax)`: up to the planning horizon.
    Timemax,
}

/// One `time/1` fact or range: `time(from..to)`; a single `time(t)` has `to = At(t)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub struct TimeRange {
    pub from: i64,
    pub to: TimeBound,
}

/// A knowledge base: the facts of paper §4.1, as written.
///
/// Field names follow the paper's predicates. `links` are the `isLinked/2`
/// atoms; `has_angle` the `hasAngle/3` atoms (the KB holds only time 0).
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KnowledgeBase {
    /// `#const granularity = G.`
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub granularity: Option<i64>,
    /// `#const timemax = T.` (absent in the paper's Figure 4; set by the planner).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub timemax: Option<i64>,
    /// `joint(J)` atoms — the paper calls the links of the object "joints".
    #[serde(default)]
    pub joints: BTreeSet<i64>,
    /// `angle(A)` atoms (`angles(A)` in the CAP instances).
    #[serde(default)]
    pub angles: BTreeSet<i64>,
    /// `isLinked(J1,J2)` atoms.
    #[serde(default)]
    pub links: BTreeSet<(i64, i64)>,
    /// `time(..)` facts.
    #[serde(default)]
    pub times: BTreeSet<TimeRange>,
    /// `hasAngle(J,A,T)` atoms.
    #[serde(default)]
    pub has_angle: BTreeSet<(i64, i64, i64)>,
    /// `hasAngle(J,A,0)` atoms whose angle is written with decimals (`37.5`):
    /// an off-grid start (docs/geometry.md). Any millidegree; the granularity
    /// still defines the grid.
    #[serde(default, skip_serializing_if = "BTreeSet::is_empty")]
    pub off_grid: BTreeSet<(i64, crate::angle::Deg)>,
    /// `goal(J,A)` atoms (`:- not hasAngle(J,A,timemax).` in the CAP instances).
    #[serde(default)]
    pub goals: BTreeSet<(i64, i64)>,
}

/// The textual formats a KB can be read from and written to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KbFormat {
    /// The paper's Figure 4: `angle/1`, `goal/2`.
    Paper,
    /// The CAP benchmark variant: `angles/1`, goals as integrity constraints.
    Cap,
    /// The serde form as JSON.
    Json,
    /// The serde form as TOML.
    Toml,
}

impl KbFormat {
    pub fn parse_name(name: &str) -> Option<Self> {
        match name {
            "paper" | "asp" => Some(Self::Paper),
            "cap" => Some(Self::Cap),
            "json" => Some(Self::Json),
            "toml" => Some(Self::Toml),
            _ => None,
        }
    }
}

impl KnowledgeBase {
    /// Is `t` a time step according to the `time/1` facts?
    pub fn has_time(&self, t: i64) -> bool {
        self.times.iter().any(|r| {
            let upper = match r.to {
                TimeBound::At(b) => Some(b),
                TimeBound::Timemax => self.timemax,
            };
            t >= r.from && upper.is_none_or(|u| t <= u)
        })
    }

    /// Writes the KB in `format`. The ASP forms parse back to an equal KB.
    pub fn write(&self, format: KbFormat) -> String {
        match format {
            KbFormat::Paper => self.write_asp(false),
            KbFormat::Cap => self.write_asp(true),
            KbFormat::Json => {
                let mut s = serde_json::to_string_pretty(self).expect("KB serializes to JSON");
                s.push('\n');
                s
            }
            KbFormat::Toml => toml::to_string(self).expect("KB serializes to TOML"),
        }
    }

    fn write_asp(&self, cap: bool) -> String {
        let mut out = String::new();
        let angle_pred = if cap { "angles" } else { "angle" };
        for a in &self.angles {
            let _ = writeln!(out, "{angle_pred}({a}).");
        }
        if let Some(g) = self.granularity {
            let _ = writeln!(out, "#const granularity = {g}.");
        }
        if let Some(t) = self.timemax {
            let _ = writeln!(out, "#const timemax = {t}.");
        }
        for r in &self.times {
            match r.to {
                TimeBound::At(b) if b == r.from => {
                    let _ = writeln!(out, "time({}).", r.from);
                }
                TimeBound::At(b) => {
                    let _ = writeln!(out, "time({}..{b}).", r.from);
                }
                TimeBound::Timemax => {
                    let _ = writeln!(out, "time({}..timemax).", r.from);
                }
            }
        }
        for (from, to) in contiguous_runs(&self.joints) {
            if from == to {
                let _ = writeln!(out, "joint({from}).");
            } else {
                let _ = writeln!(out, "joint({from}..{to}).");
            }
        }
        for (j, a, t) in &self.has_angle {
            let _ = writeln!(out, "hasAngle({j},{a},{t}).");
        }
        for (j, a) in &self.off_grid {
            // Always with a decimal point, so that it reads back as off-grid.
            let a = if a.as_whole().is_some() {
                format!("{a}.0")
            } else {
                a.to_string()
            };
            let _ = writeln!(out, "hasAngle({j},{a},0).");
        }
        for (a, b) in &self.links {
            let _ = writeln!(out, "isLinked({a},{b}).");
        }
        for (j, a) in &self.goals {
            if cap {
                let _ = writeln!(out, ":- not hasAngle({j},{a},timemax).");
            } else {
                let _ = writeln!(out, "goal({j},{a}).");
            }
        }
        out
    }
}

/// Maximal runs of consecutive integers in a sorted set, as `(first, last)`.
fn contiguous_runs(set: &BTreeSet<i64>) -> Vec<(i64, i64)> {
    let mut runs: Vec<(i64, i64)> = Vec::new();
    for &v in set {
        match runs.last_mut() {
            Some((_, last)) if last.checked_add(1) == Some(v) => *last = v,
            _ => runs.push((v, v)),
        }
    }
    runs
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runs_compress_ranges_and_keep_gaps() {
        let set: BTreeSet<i64> = [1, 2, 3, 5, 7, 8].into_iter().collect();
        assert_eq!(contiguous_runs(&set), vec![(1, 3), (5, 5), (7, 8)]);
    }

    #[test]
    fn time_range_to_timemax_is_open_until_timemax_is_set() {
        let mut kb = KnowledgeBase::default();
        kb.times.insert(TimeRange {
            from: 0,
            to: TimeBound::Timemax,
        });
        assert!(kb.has_time(0) && kb.has_time(1000));
        assert!(!kb.has_time(-1));
        kb.timemax = Some(3);
        assert!(kb.has_time(3) && !kb.has_time(4));
    }
}
