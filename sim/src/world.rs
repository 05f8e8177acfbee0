//! The simulated object on the table: continuous link angles and a base point.
//!
//! Rotations follow the planning model (`artic_solver::model`): a forward
//! rotation of link J turns links J..=n about joint J−1 (the base stays); a
//! backward rotation turns links 1..=J about joint J (the base moves). Angles are
//! real numbers here, so a slipped grasp leaves the object between discrete states.

use artic_solver::geometry::{check_placed, Cell, GeometryViolation, ObjectModel, P2};
use artic_solver::model::Side;
use artic_solver::perception::Tag;

#[derive(Clone, Debug, PartialEq)]
pub struct World {
    pub object: ObjectModel,
    /// Joint 0 on the table, metres.
    pub base: P2,
    /// Absolute link angles, degrees (any real value).
    pub angles: Vec<f64>,
}

impl World {
    /// Angles in degrees: grid degrees (`u16`), exact ones (`Deg`) or any real.
    pub fn new<A: Copy + Into<f64>>(object: ObjectModel, base: P2, angles_deg: &[A]) -> Self {
        Self {
            object,
            base,
            angles: angles_deg.iter().map(|&a| a.into()).collect(),
        }
    }

    /// The joint points p(0..=n).
    pub fn joints(&self) -> Vec<P2> {
        artic_solver::geometry::joint_points(&self.object, self.base, &self.angles)
    }

    /// Rotates as the arm turning `link` on `side` by `delta_deg` would.
    pub fn rotate(&mut self, link: u16, side: Side, delta_deg: f64) {
        let j = usize::from(link);
        match side {
            Side::Forward => {
                for a in &mut self.angles[j - 1..] {
                    *a += delta_deg;
                }
            }
            Side::Backward => {
                let pivot = self.joints()[j];
                self.base = artic_solver::geometry::rotate_point(self.base, pivot, delta_deg.to_radians());
                for a in &mut self.angles[..j] {
                    *a += delta_deg;
                }
            }
        }
    }

    /// The ideal tags, as perception reads them (link numbers from 1): each at
    /// its link's centre, at axis height, lying flat along the link.
    pub fn perception_tags(&self) -> Vec<Tag> {
        let j = self.joints();
        let z = self.object.thickness / 2.0;
        self.angles
            .iter()
            .enumerate()
            .map(|(i, &a)| {
                let centre = [(j[i][0] + j[i + 1][0]) / 2.0, (j[i][1] + j[i + 1][1]) / 2.0, z];
                Tag::flat(i as u16 + 1, centre, a)
            })
            .collect()
    }

    /// What is physically wrong with the object as it lies now (self-collision,
    /// off the table, out of reach, over-folded), by the closed-form checker.
    pub fn violations(&self, cell: &Cell) -> Vec<GeometryViolation> {
        check_placed(&self.object, cell, &self.joints(), &self.angles)
    }

    /// Angles in [0, 360) rounded to whole degrees (for logs and storyboards).
    pub fn degrees(&self) -> Vec<u16> {
        self.angles
            .iter()
            .map(|a| (a.rem_euclid(360.0).round() as u16) % 360)
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use artic_solver::model::Move;
    use artic_solver::perception::{perceive, Tolerances};
    use proptest::prelude::*;

    fn object(n: usize) -> ObjectModel {
        ObjectModel::uniform("t", n, 0.2, 0.03)
    }

    fn read(w: &World, g: u16) -> Vec<u16> {
        perceive(&w.perception_tags(), &w.object, g, &Tolerances::default())
            .unwrap()
            .angles
            .iter()
            .map(|a| a.as_whole().expect("whole steps stay on the grid"))
            .collect()
    }

    proptest! {
        /// Rotating the world by whole steps matches the planning model's move, as perception reads it.
        #[test]
        fn rotations_match_the_model(n in 2usize..7, moves in prop::collection::vec((1u16..7, any::<bool>(), any::<bool>()), 0..12)) {
            let g = 90u16;
            let mut w = World::new(object(n), [0.5, 0.1], &vec![0; n]);
            let mut cfg = vec![0u16; n];
            for (l, fwd, up) in moves {
                let link = (l - 1) % n as u16 + 1;
                let side = if fwd || usize::from(link) == n { Side::Forward } else { Side::Backward };
                let mv = Move::new(link, side, if up { 1 } else { -1 });
                mv.apply(&mut cfg, 4);
                w.rotate(link, side, f64::from(mv.delta) * f64::from(g));
            }
            let want: Vec<u16> = cfg.iter().map(|s| s * g).collect();
            prop_assert_eq!(read(&w, g), want);
        }
    }

    #[test]
    fn violations_are_seen_between_discrete_states_too() {
        let cell: Cell =
            Cell::load(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../config/cells/baxter.toml")).unwrap();
        let mut w = World::new(object(4), [0.2, 0.0], &[0, 0, 0, 0]);
        assert!(w.violations(&cell).is_empty(), "{:?}", w.violations(&cell));
        // Links 3 and 4 folded back over links 1 and 2, part-way (not a multiple of 90°).
        w.rotate(3, Side::Forward, 177.5);
        let rules: Vec<String> = w.violations(&cell).into_iter().map(|v| v.rule).collect();
        assert!(
            rules.contains(&"g1".to_string()) && rules.contains(&"g4".to_string()),
            "{rules:?}"
        );
        // Slid off the table's far edge (x max 1.10 m).
        let mut w = World::new(object(4), [0.2, 0.0], &[0, 0, 0, 0]);
        w.base = [0.29, 0.0];
        assert!(w.violations(&cell).is_empty());
        w.base = [0.31, 0.0];
        assert_eq!(w.violations(&cell)[0].rule, "g2");
    }

    #[test]
    fn a_backward_rotation_keeps_the_pivot_and_moves_the_base() {
        let mut w = World::new(object(3), [0.5, 0.0], &[0, 0, 0]);
        let pivot = w.joints()[2];
        w.rotate(2, Side::Backward, 90.0);
        let after = w.joints();
        assert!((after[2][0] - pivot[0]).abs() < 1e-12 && (after[2][1] - pivot[1]).abs() < 1e-12);
        assert!(
            (w.base[0] - 0.9).abs() < 1e-12 && (w.base[1] + 0.4).abs() < 1e-12,
            "{:?}",
            w.base
        );
        assert_eq!(w.degrees(), [90, 90, 0]);
    }
}
