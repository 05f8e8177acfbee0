//! An instance (config/kb/self-collision.lp, on the 5-link preset in the Baxter
//! cell) whose angle-only optimal plan folds the object through itself; the
//! geometric planner avoids that with a longer plan.

use std::path::Path;

use artic_solver::exact;
use artic_solver::geometry::{check_configuration, Cell, ObjectModel};
use artic_solver::kb::KnowledgeBase;
use artic_solver::model::{Mode, Move, Problem};
use artic_solver::motion::{self, GeoSpace};
use artic_solver::search::SearchLimits;
use artic_solver::validate::validate_moves;

#[test]
fn angle_optimum_self_collides_and_the_geometric_plan_does_not() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let kb = KnowledgeBase::load(&root.join("config/kb/self-collision.lp")).unwrap();
    let p = Problem::from_kb(&kb).unwrap();
    let o = ObjectModel::load(&root.join("config/objects/5-link.toml")).unwrap();
    let c = Cell::load(&root.join("config/cells/baxter.toml")).unwrap();
    let base = c.object_base;
    assert!(
        check_configuration(&o, &c, base, &p.degrees(&p.initial)).is_empty(),
        "start is free"
    );

    // The angle-only optimum: some state on the way has two links overlapping (g1),
    // by the independent checker.
    let optimal = exact::plan(p.steps(), &p.initial, &p.goals, Mode::Forward).unwrap();
    let mut cfg = p.initial.clone();
    let mut collisions = 0;
    for m in &optimal {
        m.apply(&mut cfg, p.steps());
        collisions += check_configuration(&o, &c, base, &p.degrees(&cfg))
            .iter()
            .filter(|v| v.rule == "g1")
            .count();
    }
    assert!(collisions > 0, "the angle-only plan was expected to self-collide");

    // The geometric plan is longer, and every state of it is free.
    let space = GeoSpace::new(&p, Mode::Forward, &o, &c);
    let steps = motion::plan(&space, base, SearchLimits::default()).unwrap();
    assert!(steps.len() > optimal.len(), "{} vs {}", steps.len(), optimal.len());
    for (_, _, s) in &steps {
        assert!(check_configuration(&o, &c, s.base(), &p.degrees(&s.angles.steps)).is_empty());
    }
    let moves: Vec<Move> = steps.iter().map(|(m, _, _)| *m).collect();
    validate_moves(&p, Mode::Forward, &moves).unwrap();
}
