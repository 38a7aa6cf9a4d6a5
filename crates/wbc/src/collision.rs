//! Collision avoidance as distance dampers (the velocity damper of the CoM rows applied to the
//! distance d between a robot body and the environment or another body).
//!
//! With p_a and p_b the closest points (parry3d, on convex shapes) and n the unit vector from
//! p_b to p_a, ḋ = nᵀ(v_a − v_b) and d̈ ≈ nᵀ(a_a − a_b) (the rotation of n is neglected, as
//! mc_rtc's Tasks does), so the row ḋ + dt d̈ ≥ −ξ (d − d_s)/(d_i − d_s) reads
//!
//!   dt nᵀ(J_a − J_b) q̈ ≥ −ξ (d − d_s)/(d_i − d_s) − nᵀ(J_a − J_b) v − dt nᵀ(J̇_a − J̇_b) v,
//!
//! with J_a the Jacobian of the robot point coinciding with p_a. It is added only while d < d_i.

use geom::Vector3;
use parry3d_f64::math::{Pose, Rotation, Vector};
use parry3d_f64::shape::{Ball, Capsule, Cuboid, Shape as ParryShape};

/// A convex shape in its own frame (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// A ball of `radius` centred on the origin.
    Ball {
        /// Radius (m).
        radius: f64,
    },
    /// A box of `half_extents` centred on the origin.
    Box {
        /// Half extents along x, y, z (m).
        half_extents: Vector3<f64>,
    },
    /// A capsule along z: segment from −half_height to half_height, swept by `radius`.
    Capsule {
        /// Half length of the segment (m).
        half_height: f64,
        /// Radius (m).
        radius: f64,
    },
}

impl Shape {
    pub(crate) fn valid(&self) -> bool {
        let pos = |x: f64| x.is_finite() && x > 0.0;
        match *self {
            Shape::Ball { radius } => pos(radius),
            Shape::Box { half_extents } => half_extents.iter().all(|&x| pos(x)),
            Shape::Capsule {
                half_height,
                radius,
            } => pos(radius) && half_height.is_finite() && half_height >= 0.0,
        }
    }

    pub(crate) fn to_parry(self) -> ParryHandle {
        match self {
            Shape::Ball { radius } => ParryHandle::Ball(Ball::new(radius)),
            Shape::Box { half_extents } => ParryHandle::Cuboid(Cuboid::new(Vector::new(
                half_extents.x,
                half_extents.y,
                half_extents.z,
            ))),
            Shape::Capsule {
                half_height,
                radius,
            } => ParryHandle::Capsule(Capsule::new_z(half_height, radius)),
        }
    }
}

/// A parry shape held by value (no allocation per step).
#[derive(Debug, Clone, Copy)]
pub(crate) enum ParryHandle {
    Ball(Ball),
    Cuboid(Cuboid),
    Capsule(Capsule),
}

impl ParryHandle {
    pub(crate) fn shape(&self) -> &dyn ParryShape {
        match self {
            ParryHandle::Ball(b) => b,
            ParryHandle::Cuboid(c) => c,
            ParryHandle::Capsule(c) => c,
        }
    }
}

/// What a robot body must keep away from.
#[derive(Debug, Clone, PartialEq)]
pub enum Obstacle {
    /// A fixed shape at a world placement.
    Environment {
        /// The shape.
        shape: Shape,
        /// Its placement in the world.
        pose: rbd::spatial::Se3,
    },
    /// Another robot body.
    Body {
        /// The robot frame it is fixed in.
        frame: String,
        /// The shape.
        shape: Shape,
        /// Its placement in that frame.
        offset: rbd::spatial::Se3,
    },
}

/// A pair kept apart by a distance damper.
#[derive(Debug, Clone, PartialEq)]
pub struct Collision {
    /// The robot frame the body's shape is fixed in.
    pub frame: String,
    /// The body's shape.
    pub shape: Shape,
    /// Its placement in that frame.
    pub offset: rbd::spatial::Se3,
    /// What it keeps away from.
    pub obstacle: Obstacle,
    /// Interaction distance d_i (m): the row is on while d < d_i.
    pub d_i: f64,
    /// Safety distance d_s (m).
    pub d_s: f64,
    /// Damper gain ξ (m/s).
    pub xi: f64,
}

/// A parry pose from a placement.
pub(crate) fn pose(m: &rbd::spatial::Se3) -> Pose {
    let q = nalgebra::UnitQuaternion::from_matrix(&m.rotation);
    Pose::from_parts(
        Vector::new(m.translation.x, m.translation.y, m.translation.z),
        Rotation::from_xyzw(q.i, q.j, q.k, q.w),
    )
}
