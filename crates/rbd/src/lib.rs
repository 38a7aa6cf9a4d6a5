#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

mod algorithms;
mod model;
pub mod spatial;

pub use algorithms::{
    check_q, com, com_drift, com_jacobian, crba, forward_dynamics, forward_kinematics, frame_drift,
    frame_jacobian, frame_placement, generalized_gravity, integrate, integrate_into,
    nonlinear_effects, rnea, Data,
};
pub use model::{CollisionShape, Frame, FrameId, FrameKind, Geometry, Joint, JointKind, Model};

/// Errors of this crate.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RbdError {
    /// The URDF could not be read or parsed (malformed XML, unknown joint type, missing field).
    #[error("{file}: {message}")]
    Urdf {
        /// The file.
        file: String,
        /// What the parser said.
        message: String,
    },
    /// An element of the URDF is wrong.
    #[error("{file}: {element}: {message}")]
    Element {
        /// The file.
        file: String,
        /// The element, for example `link "torso" inertial`.
        element: String,
        /// What is wrong.
        message: String,
    },
    /// A configuration, velocity, acceleration or torque vector is not usable.
    #[error("{name}: {problem} (expected length {expected}, got {found})")]
    BadVector {
        /// Which argument.
        name: &'static str,
        /// Expected length.
        expected: usize,
        /// Its length.
        found: usize,
        /// What is wrong.
        problem: &'static str,
    },
    /// A mass matrix is singular or a robot has no mass.
    #[error("the mass matrix is singular or the robot has no mass")]
    Singular,
}
