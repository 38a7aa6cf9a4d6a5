#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

mod collision;
mod controller;
mod generators;

pub use collision::{Collision, Obstacle, Shape};
pub use controller::{Command, Controller, ForceLimit, ForceTask, StepTiming};
pub use generators::cone_generators;

use geom::Vector3;

/// A contact of the robot with the environment: points fixed in a robot frame.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactSpec {
    /// Name (for errors and outputs).
    pub name: String,
    /// The robot frame (link or joint name of the URDF) the points are fixed in.
    pub frame: String,
    /// Contact points in that frame (m).
    pub points: Vec<Vector3<f64>>,
    /// Contact normal in that frame, from the environment into the robot (any length > 0).
    pub normal: Vector3<f64>,
    /// Coulomb friction μ (≥ 0): each point's force is a nonnegative combination of generators
    /// on the cone of half-angle atan μ, an inner approximation.
    pub friction: f64,
}

impl ContactSpec {
    /// A flat rectangular contact named after its `frame`: the four corners (m, frame axes,
    /// counter-clockwise) of a `length` × `width` rectangle centred on the frame's origin in its
    /// xy plane, the normal along the frame's z, Coulomb friction μ = `friction`.
    #[must_use]
    pub fn rectangle(frame: &str, length: f64, width: f64, friction: f64) -> Self {
        let (hx, hy) = (length / 2.0, width / 2.0);
        Self {
            name: frame.to_owned(),
            frame: frame.to_owned(),
            points: [(hx, hy), (-hx, hy), (-hx, -hy), (hx, -hy)]
                .iter()
                .map(|&(x, y)| Vector3::new(x, y, 0.0))
                .collect(),
            normal: Vector3::z(),
            friction,
        }
    }
}

/// Task weights β and regularisation (dimensionless multipliers of squared residuals in their
/// units: m/s² for the CoM and frames, rad/s² for the posture, N for λ).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Weights {
    /// CoM acceleration task (0: off).
    pub com: f64,
    /// Posture task on the actuated joints.
    pub posture: f64,
    /// Frame (6D) tasks.
    pub frame: f64,
    /// Regularisation of q̈.
    pub qdd: f64,
    /// Regularisation of λ (per generator, in units of (m g)²).
    pub lambda: f64,
    /// Weight of the slack s of the CoM rows (heavy: violations are paid dearly).
    pub slack: f64,
}

impl Default for Weights {
    fn default() -> Self {
        Self {
            com: 10.0,
            posture: 1.0,
            frame: 100.0,
            qdd: 1e-4,
            lambda: 1e-6,
            slack: 1e6,
        }
    }
}

/// Settings of a [`Controller`].
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// Control period (s). Default 0.005 (the paper's 200 Hz).
    pub dt: f64,
    /// Friction-cone generators per contact point. Default 4.
    pub generators: usize,
    /// Task weights.
    pub weights: Weights,
    /// CoM task stiffness (1/s²); damping is 2 √k. Default 3: a low gain, as the CoM can only
    /// accelerate as far as the contact forces allow (about g × 0.1 m / 0.7 m ≈ 1.4 m/s²
    /// horizontally for a humanoid on flat feet).
    pub com_stiffness: f64,
    /// Posture task stiffness (1/s²); damping 2 √k. Default 10.
    pub posture_stiffness: f64,
    /// Frame task stiffness (1/s²); damping 2 √k. Default 50.
    pub frame_stiffness: f64,
    /// Interaction distance δ_i (m): polygon edges nearer than this get a CoM row. Default 0.06.
    pub delta_i: f64,
    /// Safety distance δ_s (m) the CoM keeps from every edge. Default 0.01.
    pub delta_s: f64,
    /// Damper gain ξ (m/s) of the CoM rows: the approach speed allowed at δ_i. Default 0.15, low
    /// enough that the CoM can stop in the distance δ_i − δ_s with the decelerations contact
    /// forces allow (0.15² / (2 × 1.4) ≈ 8 mm).
    pub xi: f64,
    /// Joint-limit dampers: interaction and safety distances (rad or m) and gain (rad/s or m/s).
    pub joint_damper: (f64, f64, f64),
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            dt: 0.005,
            generators: 4,
            weights: Weights::default(),
            com_stiffness: 3.0,
            posture_stiffness: 10.0,
            frame_stiffness: 50.0,
            delta_i: 0.06,
            delta_s: 0.01,
            xi: 0.15,
            joint_damper: (0.1, 0.02, 0.5),
        }
    }
}

/// Errors of this crate. None is a panic; a command never holds NaN.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum WbcError {
    /// A setting is out of range.
    #[error("setting {field} = {value}: {expected}")]
    BadSetting {
        /// Field path.
        field: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        expected: &'static str,
    },
    /// A contact is wrong (unknown frame, no points, zero normal, bad friction).
    #[error("contact {name:?}: {problem}")]
    BadContact {
        /// The contact.
        name: String,
        /// What is wrong.
        problem: String,
    },
    /// A state vector or a target is not usable.
    #[error(transparent)]
    Dynamics(#[from] rbd::RbdError),
    /// A morph or κ is not usable.
    #[error(transparent)]
    Morph(#[from] morph::MorphError),
    /// The QP has no solution: the named constraint cannot hold with the others.
    #[error("QP infeasible at {constraint}")]
    Infeasible {
        /// The violated constraint, in words ("torque limit of joint \"l_knee\"", ...).
        constraint: String,
    },
    /// The QP solver failed otherwise.
    #[error("QP solver: {0}")]
    Solver(qp::QpError),
    /// The solution holds a non-finite value (never returned as a command).
    #[error("non-finite {0} in the solution")]
    NotFinite(&'static str),
}
