#![doc = include_str!("../README.md")]
#![warn(missing_docs)]
// The per-joint kernels are forced inline: measured with `cargo bench -p benches --bench rbd`,
// plain #[inline] left them out of line and their Se3 and 6-vector results went through the
// stack (frame Jacobian 357 ns against 259 ns inlined, CRBA 3.1 µs against 2.5 µs on Talos).
#![allow(clippy::inline_always)]

mod algorithms;
mod data;
mod model;
pub mod read;
pub mod spatial;

pub use algorithms::{
    check_q, com, com_drift, com_jacobian, crba, forward_dynamics, forward_kinematics, frame_drift,
    frame_jacobian, frame_placement, generalized_gravity, integrate, integrate_into,
    nonlinear_effects, rnea, update, update_all,
};
pub use data::Data;
pub use model::{
    CollisionShape, Frame, FrameId, FrameKind, Geometry, Joint, JointId, JointKind, Model,
};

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
    /// An output matrix has the wrong shape.
    #[error("{name}: expected a {}x{} matrix, got {}x{}", expected.0, expected.1, found.0, found.1)]
    BadMatrix {
        /// Which output.
        name: &'static str,
        /// Rows and columns it must have.
        expected: (usize, usize),
        /// Rows and columns it has.
        found: (usize, usize),
    },
    /// A reader of [`read`] was called on a [`Data`] that does not hold what it needs.
    #[error("the data holds no {needs} for the current state: call rbd::{run} first")]
    NotUpdated {
        /// What the reader needs.
        needs: &'static str,
        /// What computes it.
        run: &'static str,
    },
    /// A [`Data`] made for another model.
    #[error("the data was made for a model of {found} joints, this one has {joints}")]
    WrongData {
        /// Joints of the model given.
        joints: usize,
        /// Joints the data was made for.
        found: usize,
    },
}
