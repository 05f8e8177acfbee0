//! The boundary to parry3d (0.31, glam types): the only conversion points
//! ([`pose`], [`cuboid`]) and the broad phase's slack. parry never changes an
//! answer: a pair is handed to the exact test unless parry proves it at least
//! [`BROAD_SLACK`] apart (f32 rounding is far below that).

use parry3d::math::{Pose, Vector};
use parry3d::shape::Cuboid;

use crate::geometry::P2;

/// parry's broad phase hands a pair to the exact test unless it is this far apart, metres.
pub const BROAD_SLACK: f64 = 1e-5;

/// The boundary to parry: a pose on the table plane.
pub fn pose(center: P2, angle_rad: f64) -> Pose {
    Pose::new(
        Vector::new(center[0] as f32, center[1] as f32, 0.0),
        Vector::new(0.0, 0.0, angle_rad as f32),
    )
}

/// The boundary to parry: a link of `length` × `width` (plus `margin` all round) as a thin cuboid.
pub fn cuboid(length: f64, width: f64, margin: f64) -> Cuboid {
    Cuboid::new(Vector::new(
        (length / 2.0 + margin) as f32,
        (width / 2.0 + margin) as f32,
        0.005,
    ))
}
