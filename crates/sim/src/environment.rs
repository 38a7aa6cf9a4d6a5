//! The environment: fixed boxes, cylinders and spheres with friction, and free boxes (for
//! sanity checks of contacts). Every input is checked before anything is added.

use nalgebra::{Matrix3, Vector3};
use rapier3d_f64::prelude::*;

use crate::convert::{rot, vec};
use crate::{groups, FreeBodyId, SimError, Simulation, Solid};

/// Largest size (m) and distance from the origin (m) of a solid: beyond it the contact
/// geometry's arithmetic overflows (a 1e308 m box makes parry's EPA panic).
const MAX_LENGTH: f64 = 1000.0;

fn positive(field: &'static str, value: f64) -> Result<(), SimError> {
    if value.is_finite() && value > 0.0 && value <= MAX_LENGTH {
        Ok(())
    } else {
        Err(SimError::BadSetting { field, value })
    }
}

fn friction(value: f64) -> Result<(), SimError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(SimError::BadInput {
            what: "friction",
            message: format!("{value} must be finite and >= 0"),
        })
    }
}

fn finite3(what: &'static str, v: &Vector3<f64>) -> Result<(), SimError> {
    if v.iter()
        .all(|x: &f64| x.is_finite() && x.abs() <= MAX_LENGTH)
    {
        Ok(())
    } else {
        Err(SimError::BadInput {
            what,
            message: format!("{v:?} has an entry that is not finite or beyond {MAX_LENGTH} m"),
        })
    }
}

impl Simulation {
    /// Adds a fixed box (half extents in m) at `center` (world) with friction μ.
    ///
    /// # Errors
    /// As [`Simulation::add_solid`].
    pub fn add_box(
        &mut self,
        center: Vector3<f64>,
        half_extents: Vector3<f64>,
        friction: f64,
    ) -> Result<(), SimError> {
        self.add_solid(
            Solid::Box { half_extents },
            center,
            &Matrix3::identity(),
            friction,
        )
    }

    /// Adds a fixed solid whose frame is at `translation` (m, world) with `rotation` (world from
    /// solid), friction μ.
    ///
    /// # Errors
    /// [`SimError::BadSetting`] for a size that is not finite, > 0 and at most 1000 m,
    /// [`SimError::BadInput`] for a position not finite or beyond 1000 m, a rotation that is not orthonormal with determinant 1 (to
    /// 1e-6), or a friction that is negative or not finite.
    pub fn add_solid(
        &mut self,
        solid: Solid,
        translation: Vector3<f64>,
        rotation: &Matrix3<f64>,
        friction_coefficient: f64,
    ) -> Result<(), SimError> {
        finite3("translation", &translation)?;
        let orthonormal = (rotation.transpose() * rotation - Matrix3::identity()).amax() < 1e-6
            && (rotation.determinant() - 1.0).abs() < 1e-6;
        if !(rotation.iter().all(|x: &f64| x.is_finite()) && orthonormal) {
            return Err(SimError::BadInput {
                what: "rotation",
                message: "must be a rotation matrix (orthonormal, determinant 1)".into(),
            });
        }
        friction(friction_coefficient)?;
        let (shape, local) = match solid {
            Solid::Box { half_extents: h } => {
                for (field, value) in [
                    ("half_extents.x", h.x),
                    ("half_extents.y", h.y),
                    ("half_extents.z", h.z),
                ] {
                    positive(field, value)?;
                }
                (SharedShape::cuboid(h.x, h.y, h.z), Pose::IDENTITY)
            }
            Solid::Cylinder {
                radius,
                half_length,
            } => {
                positive("radius", radius)?;
                positive("half_length", half_length)?;
                (
                    SharedShape::cylinder(half_length, radius),
                    Pose::from_parts(
                        Vector::ZERO,
                        Rotation::from_rotation_arc(Vector::Y, Vector::Z),
                    ),
                )
            }
            Solid::Sphere { radius } => {
                positive("radius", radius)?;
                (SharedShape::ball(radius), Pose::IDENTITY)
            }
        };
        let body = self.bodies.insert(
            RigidBodyBuilder::fixed().pose(Pose::from_parts(vec(&translation), rot(rotation))),
        );
        let collider = ColliderBuilder::new(shape)
            .position(local)
            .friction(friction_coefficient)
            .friction_combine_rule(CoefficientCombineRule::Min)
            .restitution(0.0)
            .collision_groups(groups::world());
        self.colliders
            .insert_with_parent(collider, body, &mut self.bodies);
        Ok(())
    }

    /// Adds a free box of `mass` (kg) and half extents (m) at `center` (world), friction μ (for
    /// sanity checks of contacts).
    ///
    /// # Errors
    /// [`SimError::BadSetting`] for a mass or size that is not finite and > 0,
    /// [`SimError::BadInput`] for a non-finite centre or a bad friction.
    pub fn add_free_box(
        &mut self,
        center: Vector3<f64>,
        half_extents: Vector3<f64>,
        mass: f64,
        friction_coefficient: f64,
    ) -> Result<FreeBodyId, SimError> {
        finite3("center", &center)?;
        if !(mass.is_finite() && mass > 0.0 && mass <= 1e6) {
            return Err(SimError::BadSetting {
                field: "mass",
                value: mass,
            });
        }
        for (field, value) in [
            ("half_extents.x", half_extents.x),
            ("half_extents.y", half_extents.y),
            ("half_extents.z", half_extents.z),
        ] {
            positive(field, value)?;
        }
        friction(friction_coefficient)?;
        let body = self.bodies.insert(
            RigidBodyBuilder::dynamic()
                .translation(vec(&center))
                .can_sleep(false),
        );
        self.colliders.insert_with_parent(
            ColliderBuilder::cuboid(half_extents.x, half_extents.y, half_extents.z)
                .density(0.0)
                .mass(mass)
                .friction(friction_coefficient)
                .friction_combine_rule(CoefficientCombineRule::Min)
                .collision_groups(groups::world()),
            body,
            &mut self.bodies,
        );
        self.free.push(body);
        Ok(FreeBodyId(self.free.len() - 1))
    }
}
