//! Consistency checking of a knowledge base (paper §4.2).
//!
//! Rule ids follow the paper: c1a, c1b, c2, c3a, c3b, c3c, c4a, c4b, c6 (the
//! constraint of the c5/c6 pair), c8 (of c7/c8), c9, c10, c13 and c14 (the
//! constraints of c11–c14; c11/c12 define the possible angles). Each one is the
//! native twin of the paper's ASP rule, so that an ASP checker running the
//! paper's encoding reports the same violations on the same KB.
//!
//! The setting implies a few more checks that the paper's encoding leaves out;
//! they have ids of their own, `k1`…`k6`:
//!
//! | id | check |
//! |----|-------|
//! | k1 | the links (the paper's `joint/1`) are numbered 1..n without gaps, n ≥ 1 |
//! | k2 | `isLinked` joins only consecutive links: the object is one open chain |
//! | k3 | every pair of consecutive links is linked (no gap in the chain) |
//! | k4 | `granularity` is defined, positive and divides 360 |
//! | k5 | every angle of `hasAngle`/`goal` is a multiple of the granularity in 0..359 (for `angle/1` itself this is c14) |
//! | k6 | the KB holds the initial state only: `hasAngle(J,A,T)` has T = 0 |
//!
//! This module only reports; it never repairs a KB (paper §4.2: a KB built from
//! the camera cannot be repaired by reasoning).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::kb::KnowledgeBase;

/// One violated rule: its id, the atoms involved and one plain sentence.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Violation {
    pub rule: String,
    pub atoms: Vec<String>,
    pub message: String,
}

/// The result of a check, as printed by `artic check --format json`.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Report {
    pub consistent: bool,
    pub violations: Vec<Violation>,
}

impl Report {
    pub fn from_violations(violations: Vec<Violation>) -> Self {
        Self {
            consistent: violations.is_empty(),
            violations,
        }
    }
}

impl std::fmt::Display for Report {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.consistent {
            return writeln!(f, "consistent");
        }
        writeln!(f, "inconsistent: {} violation(s)", self.violations.len())?;
        for v in &self.violations {
            writeln!(f, "  {:<4} {}  [{}]", v.rule, v.message, v.atoms.join(", "))?;
        }
        Ok(())
    }
}

/// Every rule id this checker can report, in report order.
pub const RULES: &[&str] = &[
    "c1a", "c1b", "c2", "c3a", "c3b", "c3c", "c4a", "c4b", "c6", "c8", "c9", "c10", "c13", "c14", "k1", "k2", "k3",
    "k4", "k5", "k6",
];

/// The angles the paper's rules c11/c12 derive: 0, g, 2g, … below 360.
/// Without a usable granularity only 0 (as clingo grounds c12 then).
pub fn possible_angles(granularity: Option<i64>) -> Vec<i64> {
    match granularity {
        Some(g) if g > 0 => (0..360).step_by(g as usize).collect(),
        _ => vec![0],
    }
}

/// Checks every rule and returns all violations.
pub fn check(kb: &KnowledgeBase) -> Report {
    let mut v: Vec<Violation> = Vec::new();
    let mut add = |rule: &str, atoms: Vec<String>, message: String| {
        v.push(Violation {
            rule: rule.to_string(),
            atoms,
            message,
        })
    };
    let linked = |a: i64, b: i64| format!("isLinked({a},{b})");
    let has = |j: i64, a: i64, t: i64| format!("hasAngle({j},{a},{t})");
    let goal = |j: i64, a: i64| format!("goal({j},{a})");

    for &(a, b) in &kb.links {
        if !kb.joints.contains(&a) {
            add(
                "c1a",
                vec![linked(a, b)],
                format!("isLinked({a},{b}) names {a}, which is not a joint."),
            );
        }
    }
    for &(a, b) in &kb.links {
        if !kb.joints.contains(&b) {
            add(
                "c1b",
                vec![linked(a, b)],
                format!("isLinked({a},{b}) names {b}, which is not a joint."),
            );
        }
    }
    for &(a, b) in &kb.links {
        if a == b {
            add("c2", vec![linked(a, b)], format!("Joint {a} is linked to itself."));
        }
    }
    for &(j, a, t) in &kb.has_angle {
        if !kb.joints.contains(&j) {
            add(
                "c3a",
                vec![has(j, a, t)],
                format!("hasAngle gives an angle to {j}, which is not a joint."),
            );
        }
    }
    for &(j, a, t) in &kb.has_angle {
        if !kb.angles.contains(&a) {
            add(
                "c3b",
                vec![has(j, a, t)],
                format!("Joint {j} has angle {a}, which is not an angle/1 fact."),
            );
        }
    }
    for &(j, a) in &kb.off_grid {
        if !kb.joints.contains(&j) {
            add(
                "c3a",
                vec![format!("hasAngle({j},{a},0)")],
                format!("hasAngle gives an angle to {j}, which is not a joint."),
            );
        }
    }
    for &(j, a, t) in &kb.has_angle {
        if !kb.has_time(t) {
            add(
                "c3c",
                vec![has(j, a, t)],
                format!("hasAngle({j},{a},{t}) is at time {t}, which is not a time step."),
            );
        }
    }
    for &(j, a) in &kb.goals {
        if !kb.joints.contains(&j) {
            add(
                "c4a",
                vec![goal(j, a)],
                format!("A goal is set for {j}, which is not a joint."),
            );
        }
    }
    for &(j, a) in &kb.goals {
        if !kb.angles.contains(&a) {
            add(
                "c4b",
                vec![goal(j, a)],
                format!("The goal of joint {j} is angle {a}, which is not an angle/1 fact."),
            );
        }
    }
    let mut goals_by_joint: BTreeMap<i64, Vec<i64>> = BTreeMap::new();
    for &(j, a) in &kb.goals {
        goals_by_joint.entry(j).or_default().push(a);
    }
    for (&j, angles) in &goals_by_joint {
        if kb.joints.contains(&j) && angles.len() > 1 {
            add(
                "c6",
                angles.iter().map(|&a| goal(j, a)).collect(),
                format!("Joint {j} has {} goals; at most one is allowed.", angles.len()),
            );
        }
    }
    for &j in &kb.joints {
        let starts: Vec<String> = kb
            .has_angle
            .iter()
            .filter(|&&(jj, _, t)| jj == j && t == 0)
            .map(|&(jj, a, t)| has(jj, a, t))
            .chain(
                kb.off_grid
                    .iter()
                    .filter(|&&(jj, _)| jj == j)
                    .map(|(jj, a)| format!("hasAngle({jj},{a},0)")),
            )
            .collect();
        if starts.len() != 1 {
            let message = if starts.is_empty() {
                format!("Joint {j} has no angle at time 0.")
            } else {
                format!(
                    "Joint {j} has {} angles at time 0; exactly one is required.",
                    starts.len()
                )
            };
            let atoms = if starts.is_empty() {
                vec![format!("joint({j})")]
            } else {
                starts
            };
            add("c8", atoms, message);
        }
    }
    if !kb.has_time(0) {
        add(
            "c9",
            vec!["time(0)".into()],
            "There is no time step 0 (time(0) is missing).".into(),
        );
    }
    if !kb.angles.contains(&0) {
        add("c10", vec!["angle(0)".into()], "angle(0) is missing.".into());
    }
    let possible = possible_angles(kb.granularity);
    for &x in &possible {
        if !kb.angles.contains(&x) {
            add(
                "c13",
                vec![format!("angle({x})")],
                format!("Angle {x} is reachable with the granularity but angle({x}) is missing."),
            );
        }
    }
    for &x in &kb.angles {
        if !possible.contains(&x) {
            add(
                "c14",
                vec![format!("angle({x})")],
                format!("angle({x}) is not reachable from 0 in steps of the granularity below 360."),
            );
        }
    }

    // k1: links numbered 1..n.
    match (kb.joints.first(), kb.joints.last()) {
        (None, _) | (_, None) => add(
            "k1",
            vec![],
            "There are no joint/1 facts: the object has no links.".into(),
        ),
        (Some(&lo), Some(&hi)) => {
            for &j in kb.joints.range(..1) {
                add(
                    "k1",
                    vec![format!("joint({j})")],
                    format!("Joint {j} is not allowed: links are numbered from 1 (0 is the fixed reference)."),
                );
            }
            if lo <= hi && hi.saturating_sub(lo) < 1_000_000 {
                for j in 1.max(lo)..hi {
                    if !kb.joints.contains(&j) {
                        add(
                            "k1",
                            vec![format!("joint({j})")],
                            format!("Joint {j} is missing: links must be numbered 1..{hi} without gaps."),
                        );
                    }
                }
            }
            if lo > 1 {
                add(
                    "k1",
                    vec![format!("joint({lo})")],
                    format!("Links start at {lo}: they must be numbered from 1."),
                );
            }
        }
    }
    for &(a, b) in &kb.links {
        if a != b && a.abs_diff(b) != 1 {
            add("k2", vec![linked(a, b)], format!("isLinked({a},{b}) joins links that are not consecutive: the object must be one open chain 1-2-...-n."));
        }
    }
    for &j in &kb.joints {
        let next = j + 1;
        if kb.joints.contains(&next) && !kb.links.contains(&(j, next)) && !kb.links.contains(&(next, j)) {
            add(
                "k3",
                vec![format!("joint({j})"), format!("joint({next})")],
                format!("Links {j} and {next} are not linked: the chain has a gap."),
            );
        }
    }
    let usable_g = match kb.granularity {
        None => {
            add(
                "k4",
                vec!["granularity".into()],
                "The constant granularity is not defined (#const granularity = G.).".into(),
            );
            None
        }
        Some(g) if g <= 0 || 360 % g != 0 => {
            add(
                "k4",
                vec![format!("granularity = {g}")],
                format!("Granularity {g} does not divide 360 into whole steps."),
            );
            None
        }
        Some(g) => Some(g),
    };
    if let Some(g) = usable_g {
        let bad = |a: i64| !(0..360).contains(&a) || a % g != 0;
        for &(j, a, t) in &kb.has_angle {
            if bad(a) {
                add(
                    "k5",
                    vec![has(j, a, t)],
                    format!("Angle {a} of joint {j} is not a multiple of the granularity {g} in 0..359."),
                );
            }
        }
        for &(j, a) in &kb.goals {
            if bad(a) {
                add(
                    "k5",
                    vec![goal(j, a)],
                    format!("Goal angle {a} of joint {j} is not a multiple of the granularity {g} in 0..359."),
                );
            }
        }
    }
    for &(j, a, t) in &kb.has_angle {
        if t != 0 {
            add(
                "k6",
                vec![has(j, a, t)],
                format!("hasAngle({j},{a},{t}) is not at time 0: a knowledge base holds the initial state only."),
            );
        }
    }
    Report::from_violations(v)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kb::KnowledgeBase;

    pub(crate) const FIGURE4: &str = "joint(1..5). angle(0). angle(90). angle(180). angle(270).
isLinked(1,2). isLinked(2,3). isLinked(3,4). isLinked(4,5).
hasAngle(1,90,0). hasAngle(2,180,0). hasAngle(3,180,0).
hasAngle(4,270,0). hasAngle(5,270,0). time(0..timemax).
goal(1,270). goal(2,270). goal(3,180). goal(4,270).
goal(5,270). #const granularity = 90.";

    fn rules_of(text: &str) -> Vec<String> {
        let kb = KnowledgeBase::from_asp("t", text).unwrap();
        let mut r: Vec<String> = check(&kb).violations.into_iter().map(|v| v.rule).collect();
        r.dedup();
        r
    }

    #[test]
    fn figure4_is_consistent() {
        let kb = KnowledgeBase::from_asp("fig4", FIGURE4).unwrap();
        let report = check(&kb);
        assert!(report.consistent, "{report}");
    }

    /// Each rule fires on a KB made to violate it, and only the rules expected.
    #[test]
    fn each_rule_fires_on_its_own_violation() {
        let base = "angle(0). angle(180). #const granularity = 180. time(0..timemax). joint(1..2). isLinked(1,2). hasAngle(1,0,0). hasAngle(2,180,0).";
        let cases: &[(&str, &[&str])] = &[
            ("isLinked(0,1).", &["c1a"]),
            ("isLinked(2,3).", &["c1b"]),
            ("isLinked(2,2).", &["c2"]),
            ("hasAngle(7,0,0).", &["c3a"]),
            ("hasAngle(1,90,0).", &["c3b", "c8", "k5"]),
            ("#const timemax = 2. hasAngle(1,180,5).", &["c3c", "k6"]),
            ("hasAngle(1,180,1).", &["k6"]),
            ("goal(9,0).", &["c4a"]),
            ("goal(1,90).", &["c4b", "k5"]),
            ("goal(1,0). goal(1,180).", &["c6"]),
            ("hasAngle(1,180,0).", &["c8"]),
            ("joint(3). isLinked(2,3).", &["c8"]),
            ("angle(90).", &["c14"]),
        ];
        assert!(
            rules_of(base).is_empty(),
            "base must be consistent: {:?}",
            rules_of(base)
        );
        for (extra, want) in cases {
            let got = rules_of(&format!("{base} {extra}"));
            assert_eq!(got, *want, "adding `{extra}`");
        }
        // Rules that need something removed from the base.
        let without = |pat: &str| base.replace(pat, "");
        assert_eq!(rules_of(&without("time(0..timemax).")), ["c3c", "c9"]);
        assert_eq!(rules_of(&without("angle(0).")), ["c3b", "c10", "c13"]);
        assert_eq!(rules_of(&without("angle(180).")), ["c3b", "c13"]);
        assert_eq!(rules_of(&without("isLinked(1,2).")), ["k3"]);
        assert_eq!(rules_of(&without("#const granularity = 180.")), ["c14", "k4"]);
        assert_eq!(
            rules_of(&base.replace("granularity = 180", "granularity = 7")),
            ["c13", "c14", "k4"]
        );
        assert_eq!(
            rules_of(
                &base
                    .replace("joint(1..2).", "joint(2..3).")
                    .replace("isLinked(1,2).", "isLinked(2,3).")
            ),
            ["c3a", "c8", "k1"]
        );
        assert_eq!(rules_of("angle(0). #const granularity = 360. time(0)."), ["k1"]);
        assert_eq!(rules_of(&format!("{base} joint(4). hasAngle(4,0,0).")), ["k1"]);
    }

    #[test]
    fn rule_ids_are_all_listed() {
        for r in ["c1a", "c6", "c8", "c13", "c14", "k6"] {
            assert!(RULES.contains(&r));
        }
    }
}
