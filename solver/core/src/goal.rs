//! The Goal Checker (paper §4.4, rule r15).
//!
//! Used by the supervisor on every perceived configuration: are the goals met,
//! and does the rest of the current plan still reach them from what the camera
//! sees now (a human may have moved a link)?

use crate::model::Move;

/// Rule r15: every goal link has its goal angle (in the goals' unit: steps or
/// degrees; exact angles ([`crate::model::Deg`]) equal a goal in whole degrees only).
pub fn goals_met<A: PartialEq<u16>>(goals: &[Option<u16>], cfg: &[A]) -> bool {
    goals.len() == cfg.len() && goals.iter().zip(cfg).all(|(g, a)| g.is_none_or(|g| *a == g))
}

/// The 1-based links whose goal does not hold in `cfg`.
pub fn unmet(goals: &[Option<u16>], cfg: &[u16]) -> Vec<usize> {
    goals
        .iter()
        .zip(cfg)
        .enumerate()
        .filter(|(_, (g, a))| g.is_some_and(|g| g != **a))
        .map(|(i, _)| i + 1)
        .collect()
}

/// Does executing `remaining` from the observed configuration `cfg` reach the goals?
///
/// Moves are replayed as turns (link, side, ±1 step), whatever angles the plan
/// recorded, because the plan was made for a configuration that may no longer
/// be the one on the table. A move that does not exist for this object fails.
pub fn remainder_reaches(goals: &[Option<u16>], k: u16, cfg: &[u16], remaining: &[Move]) -> bool {
    let mut c = cfg.to_vec();
    for &m in remaining {
        if !m.exists(c.len()) {
            return false;
        }
        m.apply(&mut c, k);
    }
    goals_met(goals, &c)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Side;

    #[test]
    fn goal_checker() {
        let goals = [Some(1), None, Some(3)];
        assert!(goals_met(&goals, &[1, 0, 3]));
        assert!(!goals_met(&goals, &[1, 0, 2]));
        assert_eq!(unmet(&goals, &[0, 0, 2]), [1, 3]);
        let rest = [Move::new(3, Side::Forward, 1)];
        assert!(remainder_reaches(&goals, 4, &[1, 0, 2], &rest));
        assert!(!remainder_reaches(&goals, 4, &[2, 0, 2], &rest));
        assert!(!remainder_reaches(
            &goals,
            4,
            &[1, 0, 3],
            &[Move::new(3, Side::Backward, 1)]
        ));
    }
}
