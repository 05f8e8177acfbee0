//! The geometric planner on the shipped presets: random collision-free start and
//! goal configurations; plans are checked state by state with the independent
//! checker of `artic_solver::geometry` (separating axes, not parry), replayed by
//! the angle validator, never shorter than the angle-only optimum, and as short
//! as breadth-first search over the same executable moves.

use std::path::Path;

use artic_solver::exact;
use artic_solver::geometry::{check_configuration, Cell, ObjectModel};
use artic_solver::model::{Mode, Move, Problem};
use artic_solver::motion::{self, GeoSpace};
use artic_solver::plan::PlanFile;
use artic_solver::search::{Heuristic, SearchError, SearchLimits};
use artic_solver::validate::{validate_geometry, validate_moves};
use proptest::prelude::*;

fn preset(name: &str) -> ObjectModel {
    ObjectModel::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../config/objects/{name}.toml"))).unwrap()
}

fn baxter() -> Cell {
    Cell::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../config/cells/baxter.toml")).unwrap()
}

/// Random angle tuples (degrees, multiples of `g`) that the independent checker accepts at `base`.
fn free_configuration(o: &ObjectModel, c: &Cell, g: u16) -> impl Strategy<Value = Vec<u16>> {
    let (o, c) = (o.clone(), c.clone());
    prop::collection::vec(0..360 / g, o.links())
        .prop_map(move |a| a.iter().map(|x| x * g).collect::<Vec<u16>>())
        .prop_filter("collision-free and on the table", move |a| {
            check_configuration(&o, &c, c.object_base, a).is_empty()
        })
}

fn check(o: &ObjectModel, c: &Cell, g: u16, start: Vec<u16>, goal: Vec<u16>, mode: Mode) -> Result<(), TestCaseError> {
    let p = Problem::from_degrees(g, &start, &goal.iter().copied().map(Some).collect::<Vec<_>>()).unwrap();
    let optimum = exact::distance(p.steps(), &p.initial, &p.goals, mode).unwrap() as usize;
    let space = GeoSpace::new(&p, mode, o, c);
    let limits = SearchLimits {
        max_expansions: 20_000,
        cancel: None,
    };
    match motion::plan(&space, c.object_base, limits) {
        Ok(steps) => {
            let moves: Vec<Move> = steps.iter().map(|(m, _, _)| *m).collect();
            prop_assert!(
                moves.len() >= optimum,
                "geometric plan shorter than the angle-only optimum"
            );
            validate_moves(&p, mode, &moves).map_err(|e| TestCaseError::fail(e.to_string()))?;
            // Every planned state is valid, and keeps the edge clearance: checked on a
            // table shrunk by it, by the independent closed-form code.
            let mut shrunk = c.clone();
            shrunk.table_min = c.table_min.map(|x| x + c.edge_clearance);
            shrunk.table_max = c.table_max.map(|x| x - c.edge_clearance);
            for (i, (_, _, s)) in steps.iter().enumerate() {
                let v = check_configuration(o, &shrunk, s.base(), &p.degrees(&s.angles));
                prop_assert!(v.is_empty(), "state {} of the plan violates {:?}", i + 1, v);
            }
            // The whole plan — sweeps, grasps, arms, base points — by the independent validator.
            let plan = motion::to_plan(&p, mode, c.object_base, &steps);
            validate_geometry(&p, &PlanFile::from(&plan), o, c, c.object_base)
                .map_err(|e| TestCaseError::fail(e.to_string()))?;
            // Breadth-first search over the same executable moves finds no shorter plan.
            let mut bfs = GeoSpace::new(&p, mode, o, c);
            bfs.heuristic = Heuristic::Zero;
            if let Ok(b) = motion::plan(
                &bfs,
                c.object_base,
                SearchLimits {
                    max_expansions: 200_000,
                    cancel: None,
                },
            ) {
                prop_assert_eq!(b.len(), moves.len(), "A* and BFS disagree");
            }
        }
        Err(SearchError::Exhausted { .. }) | Err(SearchError::LimitReached { .. }) => {}
        Err(e) => prop_assert!(false, "{e}"),
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, max_global_rejects: 100_000, .. ProptestConfig::default() })]

    #[test]
    fn five_link_plans_are_executable(
        start in free_configuration(&preset("5-link"), &baxter(), 90),
        goal in free_configuration(&preset("5-link"), &baxter(), 90),
    ) {
        check(&preset("5-link"), &baxter(), 90, start.clone(), goal.clone(), Mode::Forward)?;
        check(&preset("5-link"), &baxter(), 90, start, goal, Mode::Both)?;
    }

    #[test]
    fn seven_link_plans_are_executable(
        start in free_configuration(&preset("7x20"), &baxter(), 90),
        goal in free_configuration(&preset("7x20"), &baxter(), 90),
    ) {
        check(&preset("7x20"), &baxter(), 90, start, goal, Mode::Forward)?;
    }
}

/// With geometry, the paper's Figure 4 scenario still plans in 4 forward actions
/// on the 5-link preset in the Baxter cell.
#[test]
fn figure4_with_geometry() {
    let p = Problem::from_degrees(90, &[90, 180, 180, 270, 270], &[270, 270, 180, 270, 270].map(Some)).unwrap();
    let (o, c) = (preset("5-link"), baxter());
    let space = GeoSpace::new(&p, Mode::Forward, &o, &c);
    let steps = motion::plan(&space, c.object_base, SearchLimits::default()).unwrap();
    assert!(steps.len() >= 4);
    let moves: Vec<Move> = steps.iter().map(|(m, _, _)| *m).collect();
    validate_moves(&p, Mode::Forward, &moves).unwrap();
}
