//! Writing a KB out and reading it back gives the same KB, in every format,
//! for arbitrary (also inconsistent) KBs; and the parser never panics on
//! arbitrary text.

use std::collections::BTreeSet;

use artic_solver::kb::{KbFormat, KnowledgeBase, TimeBound, TimeRange};
use artic_solver::model::Deg;
use proptest::prelude::*;

fn small() -> impl Strategy<Value = i64> {
    -3i64..400
}

fn kb() -> impl Strategy<Value = KnowledgeBase> {
    (
        prop::option::of(-5i64..400),
        prop::option::of(-2i64..20),
        prop::collection::btree_set(small(), 0..8),
        prop::collection::btree_set(small(), 0..8),
        prop::collection::btree_set((small(), small()), 0..5),
        prop::collection::btree_set((-2i64..5, prop::option::of(-2i64..9)), 0..3),
        prop::collection::btree_set((small(), small(), -1i64..4), 0..6),
        prop::collection::btree_set((small(), small()), 0..5),
        // Off-grid starts: any millidegree, whole degrees included (written `90.0`).
        prop::collection::btree_set(
            (small(), prop_oneof![0u32..360_000, (0u32..360).prop_map(|d| d * 1000)]),
            0..3,
        ),
    )
        .prop_map(
            |(granularity, timemax, joints, angles, links, times, has_angle, goals, off_grid)| KnowledgeBase {
                granularity,
                timemax,
                joints,
                angles,
                links,
                times: times
                    .into_iter()
                    .map(|(from, to)| TimeRange {
                        from,
                        to: to.map_or(TimeBound::Timemax, TimeBound::At),
                    })
                    .collect::<BTreeSet<_>>(),
                has_angle,
                off_grid: off_grid
                    .into_iter()
                    .map(|(j, m)| (j, Deg::from_milli(i64::from(m))))
                    .collect(),
                goals,
            },
        )
}

proptest! {
    #[test]
    fn every_format_round_trips(kb in kb()) {
        for format in [KbFormat::Paper, KbFormat::Cap] {
            let text = kb.write(format);
            let back = KnowledgeBase::from_asp("roundtrip", &text).map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
            prop_assert_eq!(&back, &kb, "{:?}:\n{}", format, text);
        }
        let json: KnowledgeBase = serde_json::from_str(&kb.write(KbFormat::Json)).unwrap();
        prop_assert_eq!(&json, &kb);
        let toml_text = kb.write(KbFormat::Toml);
        let back: KnowledgeBase = toml::from_str(&toml_text).map_err(|e| TestCaseError::fail(format!("{e}\n{toml_text}")))?;
        prop_assert_eq!(&back, &kb);
    }

    /// Arbitrary input: an error or a KB, never a panic.
    #[test]
    fn parser_never_panics(text in "[a-zA-Z0-9_().,:%*#= \n-]{0,200}") {
        let _ = KnowledgeBase::from_asp("fuzz", &text);
    }

    /// Near-miss input built from real tokens.
    #[test]
    fn parser_never_panics_on_token_soup(tokens in prop::collection::vec(prop::sample::select(vec![
        "joint", "angle", "angles", "isLinked", "time", "hasAngle", "goal", "(", ")", ",", ".", "..", ":-", "not",
        "#const", "granularity", "timemax", "=", "1", "-4", "90", "J", "%", "%*", "*%", "\n", " ",
    ]), 0..40)) {
        let _ = KnowledgeBase::from_asp("fuzz", &tokens.concat());
    }
}
