//! The three minimal cases of issue 16, where the planner and the validator
//! disagreed at equality and at the table edge: each has a one-action plan that
//! the validator accepts, and the planner must find it (and call it shortest).
//! Plus the figure 4 KB on the 5-link object, which came out at 18 actions
//! where 14 exist.

use std::path::Path;

use artic_solver::geometry::{link_corners, margin, Cell, ObjectModel, P2};
use artic_solver::kb::KnowledgeBase;
use artic_solver::model::{Mode, Move, Problem, Side};
use artic_solver::motion::{self, GeoSpace};
use artic_solver::plan::{Plan, PlanFile};
use artic_solver::search::SearchLimits;
use artic_solver::validate::{validate, validate_geometry};

fn root() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn preset(name: &str) -> ObjectModel {
    ObjectModel::load(&root().join(format!("config/objects/{name}.toml"))).unwrap()
}

fn baxter() -> Cell {
    Cell::load(&root().join("config/cells/baxter.toml")).unwrap()
}

/// Plans with the geometric planner and checks the plan with the validator;
/// returns its length.
fn planned(p: &Problem, mode: Mode, o: &ObjectModel, c: &Cell, base: P2) -> usize {
    let space = GeoSpace::new(p, mode, o, c);
    let steps = motion::plan(&space, base, SearchLimits::default()).expect("a plan");
    let plan = motion::to_plan(p, mode, base, &steps);
    let file = PlanFile::from(&plan);
    validate(p, mode, &file).unwrap();
    validate_geometry(p, &file, o, c, base).unwrap();
    steps.len()
}

/// The validator's verdict on the one-move plan `mv` (without arms: it tries both assignments).
fn one_move_validates(p: &Problem, mode: Mode, o: &ObjectModel, c: &Cell, base: P2, mv: Move) -> Result<(), String> {
    let plan = Plan::from_moves(p, mode, &[mv], false);
    let file = PlanFile::from(&plan);
    validate(p, mode, &file).map_err(|e| e.to_string())?;
    validate_geometry(p, &file, o, c, base).map_err(|e| e.to_string())
}

fn joint_points(o: &ObjectModel, base: P2, deg: &[u16]) -> Vec<P2> {
    artic_solver::geometry::joint_points(o, base, deg)
}

#[test]
fn grippers_ending_at_equal_y_are_allowed() {
    // 5-link, 90°, forward: link 3 −90° holding link 2; the grippers end at the same y.
    let (o, c) = (preset("5-link"), baxter());
    let p = Problem::from_degrees(90, &[270, 180, 270, 0, 0], &[270, 180, 180, 270, 270].map(Some)).unwrap();
    let mv = Move::new(3, Side::Forward, -1);
    one_move_validates(&p, Mode::Forward, &o, &c, c.object_base, mv).unwrap();
    assert_eq!(planned(&p, Mode::Forward, &o, &c, c.object_base), 1);
    // The verdict does not depend on the thickness (it does not move the grasps).
    for t in [0.02, 0.028, 0.03, 0.031, 0.04] {
        let thin = ObjectModel {
            thickness: t,
            ..o.clone()
        };
        assert_eq!(planned(&p, Mode::Forward, &thin, &c, c.object_base), 1, "thickness {t}");
    }
}

#[test]
fn a_start_touching_the_table_edge_may_move_inward() {
    // 3x40, 30°, both: link 3 ends exactly at the table's x limit (x = 1.10 m).
    let (o, c) = (preset("3x40"), baxter());
    let start = [240, 300, 0];
    let p = Problem::from_degrees(30, &start, &[240, 270, 330].map(Some)).unwrap();
    let base = c.object_base;
    let tip = joint_points(&o, base, &start)[3];
    assert!(
        (tip[0] - c.table_max[0]).abs() < 1e-12,
        "the tip is on the edge: {tip:?}"
    );
    let mv = Move::new(2, Side::Forward, -1);
    one_move_validates(&p, Mode::Both, &o, &c, base, mv).unwrap();
    assert_eq!(planned(&p, Mode::Both, &o, &c, base), 1);
}

/// The base point that puts the object's smallest margin `m` from the table's
/// right edge (x max), `y` as given.
fn base_at_margin(o: &ObjectModel, c: &Cell, deg: &[u16], m: f64, y: f64) -> P2 {
    let pts = joint_points(o, [0.0, y], deg);
    let rects: Vec<[P2; 4]> = pts.windows(2).map(|w| link_corners(w[0], w[1], o.thickness)).collect();
    let max_x = rects.iter().flatten().map(|p| p[0]).fold(f64::MIN, f64::max);
    [c.table_max[0] - m - max_x, y]
}

#[test]
fn the_edge_clearance_is_kept_exactly_not_inflated() {
    // 3x40, 10°, forward: 10.03 mm from the edge, so the start keeps the 1 cm
    // clearance; turning the whole object +10° moves it away from that edge.
    let (o, c) = (preset("3x40"), baxter());
    let start = [20, 250, 180];
    let p = Problem::from_degrees(10, &start, &[30, 260, 190].map(Some)).unwrap();
    let mv = Move::new(1, Side::Forward, 1);
    let base = base_at_margin(&o, &c, &start, 0.01003, 0.30);
    let pts = joint_points(&o, base, &start);
    let rects: Vec<[P2; 4]> = pts.windows(2).map(|w| link_corners(w[0], w[1], o.thickness)).collect();
    let m = margin(&c, rects.iter().flatten());
    assert!((m - 0.01003).abs() < 1e-9, "margin {m}");
    one_move_validates(&p, Mode::Forward, &o, &c, base, mv).unwrap();
    assert_eq!(planned(&p, Mode::Forward, &o, &c, base), 1);
    // 0.1 mm closer it is inside the clearance, and the same move keeps its margin: still 1.
    let base = base_at_margin(&o, &c, &start, 0.0099, 0.30);
    assert_eq!(planned(&p, Mode::Forward, &o, &c, base), 1);
}

#[test]
fn figure4_forward_on_the_5_link_object_needs_at_most_14_actions() {
    let kb = KnowledgeBase::load(&root().join("config/kb/figure4.lp")).unwrap();
    let p = Problem::from_kb(&kb).unwrap();
    let (o, c) = (preset("5-link"), baxter());
    // 4 without geometry; the shortest executable plan has 14 (was 18).
    assert_eq!(planned(&p, Mode::Forward, &o, &c, c.object_base), 14);
}
