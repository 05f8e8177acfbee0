//! The arms' collision bodies from the URDF (issue 32 §2): each link's
//! `<collision>` primitives, attached to the arm link they ride on, as parry3d
//! shapes; the distance between the two arms' bodies at a pair of
//! configurations.
//!
//! A URDF link belongs to an arm when the joints between it and one of the
//! links the arm moves (from its first revolute joint on) are all fixed or prismatic (the fingers, at their zero
//! opening): it rides on that link with the composed fixed offset. Shapes:
//! a `<cylinder>` (along its z axis) becomes the capsule of the same axis,
//! length and radius — the cylinder plus two half-balls, so a distance is never
//! larger than the cylinders' (conservative); `<box>` a cuboid; `<sphere>` a
//! ball. Two capsules' distance is the closed form of their axes' distance
//! less the radii ([`segment_distance`]); other pairs go to parry3d. Meshes (Baxter's torso and pedestal) are not modelled here: the arms'
//! distance to each other is what is checked.
//!
//! parry3d (0.31) is f32 and its capsule–capsule distance differed by up to
//! 9.6 mm from an independent search on 14 300 pairs of the arms' capsules,
//! so the capsule pairs — all of the arms' bodies but the fingers' boxes — are
//! computed in closed form.

use std::collections::HashSet;

use nalgebra::{Isometry3, Vector3};
use parry3d::math::{Pose, Vector};
use parry3d::shape::{Ball, Capsule, Cuboid};

use crate::Chain;

/// One collision primitive, in its link's frame.
#[derive(Clone, Debug, PartialEq)]
pub enum Primitive {
    /// A cylinder along z through the origin, as a capsule: half its length, radius.
    Capsule {
        half_length: f64,
        radius: f64,
    },
    /// Half extents.
    Cuboid {
        half: [f64; 3],
    },
    Ball {
        radius: f64,
    },
}

/// A primitive riding on one of the chain's links.
#[derive(Clone, Debug)]
pub struct Body {
    /// The URDF link the primitive belongs to.
    pub link: String,
    /// Index in [`Chain::frames`] of the chain link it rides on.
    pub on: usize,
    /// Its pose in that chain link's frame.
    pub offset: Isometry3<f64>,
    pub shape: Primitive,
}

/// One arm's bodies.
#[derive(Clone, Debug)]
pub struct ArmBodies {
    pub bodies: Vec<Body>,
}

/// The boundary to parry: a pose (its unit quaternion as it is).
fn parry_pose(t: &Isometry3<f64>) -> Pose {
    let p = t.translation.vector;
    let q = t.rotation.quaternion();
    Pose::from_parts(
        Vector::new(p.x as f32, p.y as f32, p.z as f32),
        parry3d::math::Rotation::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32).normalize(),
    )
}

/// The least distance between segments p1–q1 and p2–q2 (closed form with
/// clamped parameters, Ericson, Real-Time Collision Detection §5.1.9).
pub fn segment_distance(p1: Vector3<f64>, q1: Vector3<f64>, p2: Vector3<f64>, q2: Vector3<f64>) -> f64 {
    let (d1, d2, r) = (q1 - p1, q2 - p2, p1 - p2);
    let (a, e, f) = (d1.dot(&d1), d2.dot(&d2), d2.dot(&r));
    let (s, t) = if a <= 1e-18 && e <= 1e-18 {
        (0.0, 0.0)
    } else if a <= 1e-18 {
        (0.0, (f / e).clamp(0.0, 1.0))
    } else {
        let c = d1.dot(&r);
        if e <= 1e-18 {
            ((-c / a).clamp(0.0, 1.0), 0.0)
        } else {
            let b = d1.dot(&d2);
            let denom = a * e - b * b;
            let mut s = if denom > 1e-18 {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let mut t = (b * s + f) / e;
            if t < 0.0 {
                t = 0.0;
                s = (-c / a).clamp(0.0, 1.0);
            } else if t > 1.0 {
                t = 1.0;
                s = ((b - c) / a).clamp(0.0, 1.0);
            }
            (s, t)
        }
    };
    ((p1 + d1 * s) - (p2 + d2 * t)).norm()
}

/// A capsule's axis ends in the base frame.
fn axis(t: &Isometry3<f64>, half_length: f64) -> (Vector3<f64>, Vector3<f64>) {
    let ends = |z: f64| (t * nalgebra::Point3::new(0.0, 0.0, z)).coords;
    (ends(-half_length), ends(half_length))
}

/// The distance between two placed primitives (0 when they touch or overlap):
/// two capsules in closed form (f64; parry3d 0.31's capsule–capsule distance
/// differed from an independent search by up to 9.6 mm on the arms' capsules),
/// any other pair by parry3d.
pub fn distance(a: (&Isometry3<f64>, &Primitive), b: (&Isometry3<f64>, &Primitive)) -> f64 {
    if let (
        Primitive::Capsule {
            half_length: ha,
            radius: ra,
        },
        Primitive::Capsule {
            half_length: hb,
            radius: rb,
        },
    ) = (a.1, b.1)
    {
        let ((p1, q1), (p2, q2)) = (axis(a.0, *ha), axis(b.0, *hb));
        return (segment_distance(p1, q1, p2, q2) - ra - rb).max(0.0);
    }
    parry_distance(a, b)
}

/// [`distance`] by parry3d, whatever the primitives.
pub fn parry_distance(a: (&Isometry3<f64>, &Primitive), b: (&Isometry3<f64>, &Primitive)) -> f64 {
    fn with<R>(p: &Primitive, f: impl FnOnce(&dyn parry3d::shape::Shape) -> R) -> R {
        match *p {
            Primitive::Capsule { half_length, radius } => f(&Capsule::new_z(half_length as f32, radius as f32)),
            Primitive::Cuboid { half } => f(&Cuboid::new(Vector::new(
                half[0] as f32,
                half[1] as f32,
                half[2] as f32,
            ))),
            Primitive::Ball { radius } => f(&Ball::new(radius as f32)),
        }
    }
    let (pa, pb) = (parry_pose(a.0), parry_pose(b.0));
    with(a.1, |sa| {
        with(b.1, |sb| {
            parry3d::query::distance(&pa, sa, &pb, sb).map_or(0.0, |d| f64::from(d.distance.max(0.0)))
        })
    })
}

impl ArmBodies {
    /// The collision primitives of every URDF link riding on `chain`'s links.
    pub fn from_urdf(robot: &urdf_rs::Robot, chain: &Chain) -> Result<Self, String> {
        // The links the arm moves: from the first revolute joint's child on (the
        // torso and the mount before it are the body's, not the arm's).
        let first = chain
            .joints
            .iter()
            .position(|j| j.axis.is_some())
            .unwrap_or(chain.joints.len());
        let on_chain: Vec<Option<&str>> = chain
            .joints
            .iter()
            .enumerate()
            .map(|(i, j)| (i >= first).then_some(j.child.as_str()))
            .collect();
        let mut bodies = Vec::new();
        for link in &robot.links {
            // Up the tree until a chain link, through fixed or prismatic joints only.
            let mut offset = Isometry3::identity();
            let mut at = link.name.clone();
            let on = loop {
                if let Some(i) = on_chain.iter().position(|c| *c == Some(at.as_str())) {
                    break Some(i);
                }
                let Some(j) = robot.joints.iter().find(|j| j.child.link == at) else {
                    break None;
                };
                if !matches!(j.joint_type, urdf_rs::JointType::Fixed | urdf_rs::JointType::Prismatic) {
                    break None;
                }
                offset = crate::origin(&j.origin) * offset;
                at = j.parent.link.clone();
            };
            let Some(on) = on else { continue };
            for c in &link.collision {
                let shape = match &c.geometry {
                    urdf_rs::Geometry::Cylinder { radius, length } => Primitive::Capsule {
                        half_length: length / 2.0,
                        radius: *radius,
                    },
                    urdf_rs::Geometry::Box { size } => Primitive::Cuboid {
                        half: [size.0[0] / 2.0, size.0[1] / 2.0, size.0[2] / 2.0],
                    },
                    urdf_rs::Geometry::Sphere { radius } => Primitive::Ball { radius: *radius },
                    other => return Err(format!("link {:?}: {other:?} is not modelled", link.name)),
                };
                bodies.push(Body {
                    link: link.name.clone(),
                    on,
                    offset: offset * crate::origin(&c.origin),
                    shape,
                });
            }
        }
        Ok(Self { bodies })
    }

    /// Every body's pose in the base frame at `q`.
    pub fn placed<'a>(&'a self, chain: &Chain, q: &[f64]) -> Vec<(Isometry3<f64>, &'a Body)> {
        let frames = chain.frames(q);
        self.bodies.iter().map(|b| (frames[b.on].1 * b.offset, b)).collect()
    }

    /// The lowest point of the bodies at `q` and the link it is on, the links
    /// for which `except` holds left out (`f64::INFINITY`, `None` when none is left).
    pub fn lowest(&self, chain: &Chain, q: &[f64], except: impl Fn(&str) -> bool) -> (f64, Option<String>) {
        let mut best = (f64::INFINITY, None);
        for (t, b) in self.placed(chain, q) {
            if except(&b.link) {
                continue;
            }
            let z = lowest(&t, &b.shape);
            if z < best.0 {
                best = (z, Some(b.link.clone()));
            }
        }
        best
    }
}

/// The lowest point (base frame z) of a primitive placed at `t`: a capsule's
/// lower axis end less its radius, a cuboid's centre less its half extents
/// projected on z, a ball's centre less its radius.
pub fn lowest(t: &Isometry3<f64>, shape: &Primitive) -> f64 {
    match shape {
        Primitive::Capsule { half_length, radius } => {
            let (a, b) = axis(t, *half_length);
            a.z.min(b.z) - radius
        }
        Primitive::Cuboid { half } => {
            let r = t.rotation.to_rotation_matrix();
            let m = r.matrix();
            t.translation.vector.z - (0..3).map(|i| m[(2, i)].abs() * half[i]).sum::<f64>()
        }
        Primitive::Ball { radius } => t.translation.vector.z - radius,
    }
}

/// Is `link` part of a gripper (its base or a finger)? Those touch the object
/// at a grasp; the table check leaves them out there.
pub fn is_gripper(link: &str) -> bool {
    link.contains("gripper") || link.contains("finger")
}

/// The link pairs an SRDF says never need a check (`<disable_collisions>`),
/// each pair in both orders.
pub fn disabled_pairs(srdf: &str) -> HashSet<(String, String)> {
    let mut out = HashSet::new();
    for tag in srdf.split("<disable_collisions").skip(1) {
        let attr = |name: &str| -> Option<String> {
            let rest = &tag[tag.find(&format!("{name}=\""))? + name.len() + 2..];
            Some(rest[..rest.find('"')?].to_owned())
        };
        if let (Some(a), Some(b)) = (attr("link1"), attr("link2")) {
            out.insert((b.clone(), a.clone()));
            out.insert((a, b));
        }
    }
    out
}

/// The least distance between a body of one arm at `qa` and a body of the
/// other at `qb` (pairs in `skip` left out), and the two links it is between.
pub fn arms_apart(
    a: (&Chain, &ArmBodies, &[f64]),
    b: (&Chain, &ArmBodies, &[f64]),
    skip: &HashSet<(String, String)>,
) -> (f64, Option<(String, String)>) {
    let (pa, pb) = (a.1.placed(a.0, a.2), b.1.placed(b.0, b.2));
    let mut best = (f64::INFINITY, None);
    for (ta, ba) in &pa {
        for (tb, bb) in &pb {
            if skip.contains(&(ba.link.clone(), bb.link.clone())) {
                continue;
            }
            let d = distance((ta, &ba.shape), (tb, &bb.shape));
            if d < best.0 {
                best = (d, Some((ba.link.clone(), bb.link.clone())));
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Point3, UnitQuaternion};

    /// A cuboid's lowest point is its lowest corner, at any orientation
    /// (including axis-aligned and edge-down ones).
    #[test]
    fn a_cuboid_lowest_point_is_its_lowest_corner() {
        let half = [0.05, 0.02, 0.1];
        let shape = Primitive::Cuboid { half };
        let turns = [
            (0.0, 0.0, 0.0),
            (std::f64::consts::FRAC_PI_2, 0.0, 0.0),
            (std::f64::consts::FRAC_PI_4, 0.0, 0.0),
            (0.3, -1.1, 2.0),
            (-2.5, 0.7, 0.1),
        ];
        for (r, p, y) in turns {
            let t = Isometry3::from_parts(
                Vector3::new(0.3, -0.2, 0.5).into(),
                UnitQuaternion::from_euler_angles(r, p, y),
            );
            let mut corner = f64::INFINITY;
            for sx in [-1.0, 1.0] {
                for sy in [-1.0, 1.0] {
                    for sz in [-1.0, 1.0] {
                        let c = t * Point3::new(sx * half[0], sy * half[1], sz * half[2]);
                        corner = corner.min(c.z);
                    }
                }
            }
            assert!((lowest(&t, &shape) - corner).abs() < 1e-12, "{r} {p} {y}");
        }
        // A capsule lying flat: its axis height less the radius; standing: its lower end less the radius.
        let cap = Primitive::Capsule {
            half_length: 0.1,
            radius: 0.03,
        };
        let flat = Isometry3::from_parts(
            Vector3::new(0.0, 0.0, 0.2).into(),
            UnitQuaternion::from_euler_angles(std::f64::consts::FRAC_PI_2, 0.0, 0.0),
        );
        assert!((lowest(&flat, &cap) - 0.17).abs() < 1e-12);
        let standing = Isometry3::translation(0.0, 0.0, 0.2);
        assert!((lowest(&standing, &cap) - 0.07).abs() < 1e-12);
        assert!((lowest(&standing, &Primitive::Ball { radius: 0.05 }) - 0.15).abs() < 1e-12);
    }
}
