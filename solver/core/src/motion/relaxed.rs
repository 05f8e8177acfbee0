//! A proof that no plan exists where the full search runs out of budget: the
//! same search with every check that depends on where the object lies switched
//! off ([`unreachable_anywhere`]).
//!
//! Off the grid (docs/geometry.md, "Off-grid starts") and in both mode, the
//! base point p(0) takes values on the sums of two lattices — the grid's link
//! directions and those of the joints still off the grid — so the states of a
//! goal that cannot be reached can number millions (a 7 × 20 cm object with one
//! joint 49.3° off the grid: more than 5 million states), far beyond the
//! search's budget, and the full search can only answer "not within the budget".
//!
//! The relaxation: the same object, fold limit and gripper spacing, on a table
//! and with arms' reach so large that the table margin (rules g2 and 3), the
//! reach (g3 and 4) and the arms' reach in the assignment (rule 5) hold for every
//! state the search can reach. What is left — the fold path (rule 1), the swept
//! self-collision of the link cores (rule 2), the gripper spacing and the
//! grippers not crossing (rule 5) — depends only on the object's shape and on
//! the grasps relative to each other: it is the same wherever the object lies.
//! So in the relaxed cell two states with the same angles have the same moves,
//! and its search tells states apart by their angles alone: a few thousand
//! states instead of millions.
//!
//! Every move the real cell allows, the relaxed cell allows (a larger table and
//! reach only remove refusals; the arm assignment tries the same two
//! assignments, and one that reaches and keeps the grippers apart in the real
//! cell keeps them apart in the relaxed one), so every configuration reachable
//! in the real cell is reachable in the relaxed one. When the relaxed search
//! exhausts its states without meeting the goal, no executable plan exists.
//! When it finds a plan, nothing is proven (the plan may need a table or reach
//! the cell does not have).

use super::*;

/// `cell` with the table and both arms' reach so large that, within a search
/// of at most `max_expansions` states, no check that depends on where the
/// object lies can fail: each move turns the object about one of its own
/// joints, so it moves any point of it by at most twice the object's length,
/// and a search of n states reaches no state more than n moves from the start.
pub fn relaxed_cell(cell: &Cell, object: &ObjectModel, base: P2, max_expansions: usize) -> Cell {
    let length: f64 = object.lengths.iter().sum::<f64>() + object.thickness;
    let far = base[0].abs().max(base[1].abs()) + 2.0 * length * (max_expansions as f64 + 2.0) + 1.0;
    let reach = 4.0 * far;
    Cell {
        table_min: [-far; 2],
        table_max: [far; 2],
        left: crate::geometry::Arm { reach, ..cell.left },
        right: crate::geometry::Arm { reach, ..cell.right },
        ..cell.clone()
    }
}

/// Proven that no executable plan exists from `base` with the problem's start
/// (the relaxation of the module docs exhausted): the number of relaxed states
/// searched. `None` when the relaxation finds a plan, runs out of `limits`, or
/// the start is rejected (the caller's own search answers those).
pub fn unreachable_anywhere(
    problem: &Problem,
    mode: Mode,
    object: &ObjectModel,
    cell: &Cell,
    base: P2,
    limits: SearchLimits,
) -> Option<usize> {
    let relaxed = relaxed_cell(cell, object, base, limits.max_expansions);
    let mut space = GeoSpace::new(problem, mode, object, &relaxed);
    space.base_free = true;
    let start = GeoState::at(crate::offgrid::start_of(problem), base);
    if !space.valid(&start) {
        return None;
    }
    match search::astar_lazy(&space, start, limits) {
        Err(SearchError::Exhausted { expanded }) => Some(expanded),
        _ => None,
    }
}
