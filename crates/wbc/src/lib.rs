#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

mod collision;
mod command;
pub mod constraint;
mod context;
mod controller;
mod cost;
mod generators;
mod ids;
mod rows;
pub mod task;

pub use collision::{Collision, Obstacle, Shape};
pub use command::{Command, Event, StepTiming};
pub use constraint::{Constraint, ContactGains, ForceLimit};
pub use context::{ContactData, Context, Layout, PointData};
pub use controller::Controller;
pub use cost::Cost;
pub use generators::cone_generators;
pub use ids::{ConstraintId, ContactId, TaskId};
pub use rows::{Budget, RowPair, Rows};
pub use task::{ComTask, PostureTask};
pub use task::{ForceTask, Task};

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
    /// Per-point normals in that frame (a gripper's fingers, a bilateral grasp: non-aligned
    /// cones); empty: every point uses `normal`.
    pub normals: Vec<Vector3<f64>>,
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
            normals: Vec::new(),
            friction,
        }
    }

    /// A point contact at `point` (m, frame axes) with normal `normal` (frame axes) and friction
    /// μ: three non-sliding rows, one cone.
    #[must_use]
    pub fn point(frame: &str, point: Vector3<f64>, normal: Vector3<f64>, friction: f64) -> Self {
        Self {
            name: frame.to_owned(),
            frame: frame.to_owned(),
            points: vec![point],
            normal,
            normals: Vec::new(),
            friction,
        }
    }

    /// A gripper (bilateral) contact: points (m, frame axes) each with its own normal (frame
    /// axes, pointing into the robot), held rigidly (six non-sliding rows); the cones of
    /// opposing fingers let it pull as well as push.
    #[must_use]
    pub fn gripper(
        frame: &str,
        points: Vec<Vector3<f64>>,
        normals: Vec<Vector3<f64>>,
        friction: f64,
    ) -> Self {
        let normal = normals.first().copied().unwrap_or_else(Vector3::z);
        Self {
            name: frame.to_owned(),
            frame: frame.to_owned(),
            points,
            normal,
            normals,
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
    /// Regularisation of the change of the contact forces between periods
    /// ([`task::ForceChangeTask`], per point, forces in units of m g; 0: off).
    pub force_change: f64,
    /// Regularisation of the contact forces' tangential components
    /// ([`task::TangentialForceTask`], per point, in units of m g; 0: off). About 0.02 helps
    /// on compliant friction, such as MuJoCo's default soft cones, where a tangential load
    /// creeps.
    pub tangential: f64,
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
            force_change: 0.0,
            tangential: 0.0,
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
    /// When a removal ends (see [`RemovalPolicy`]).
    pub removal: RemovalPolicy,
    /// How contacts are held: `None` (default) by equality rows (rigid: the QP fails when the
    /// contacts cannot have the accelerations asked), `Some(w)` by a task of weight w on the same
    /// residuals (m/s², rad/s²), as TSID's contact tasks: the QP stays feasible off the nominal
    /// state, the contacts following as closely as the weight buys.
    pub contact_weight: Option<f64>,
}

/// When the contact being removed leaves the QP: once κ ≥ `kappa` and the contact's force is
/// below `force_fraction` of the robot's weight m g.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RemovalPolicy {
    /// κ at or above which the contact may go. Default 1.
    pub kappa: f64,
    /// Largest force, as a fraction of m g, the contact may still carry. Default 0.05.
    pub force_fraction: f64,
}

impl Default for RemovalPolicy {
    fn default() -> Self {
        Self {
            kappa: 1.0,
            force_fraction: 0.05,
        }
    }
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
            removal: RemovalPolicy::default(),
            contact_weight: None,
        }
    }
}

impl Settings {
    /// Checks every field's range.
    ///
    /// # Errors
    /// [`WbcError::BadSetting`] naming the first field out of range.
    pub fn check(&self) -> Result<(), WbcError> {
        let bad = |field, value, expected| {
            Err(WbcError::BadSetting {
                field,
                value,
                expected,
            })
        };
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return bad("dt", self.dt, "finite and > 0");
        }
        if !(3..=16).contains(&self.generators) {
            #[allow(clippy::cast_precision_loss)]
            return bad("generators", self.generators as f64, "between 3 and 16");
        }
        if !(self.delta_i > self.delta_s && self.delta_s >= 0.0 && self.delta_i.is_finite()) {
            return bad("delta_i", self.delta_i, "finite and > delta_s >= 0");
        }
        if !(self.xi.is_finite() && self.xi > 0.0) {
            return bad("xi", self.xi, "finite and > 0");
        }
        let w = self.weights;
        for (field, v) in [
            ("weights.com", w.com),
            ("weights.posture", w.posture),
            ("weights.frame", w.frame),
            ("weights.qdd", w.qdd),
            ("weights.lambda", w.lambda),
            ("weights.slack", w.slack),
            ("weights.force_change", w.force_change),
            ("weights.tangential", w.tangential),
            ("com_stiffness", self.com_stiffness),
            ("posture_stiffness", self.posture_stiffness),
            ("frame_stiffness", self.frame_stiffness),
            ("removal.kappa", self.removal.kappa),
            ("removal.force_fraction", self.removal.force_fraction),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(field, v, "finite and >= 0");
            }
        }
        if let Some(cw) = self.contact_weight {
            if !(cw.is_finite() && cw > 0.0) {
                return bad("contact_weight", cw, "finite and > 0");
            }
        }
        if !(w.qdd > 0.0 && w.lambda > 0.0 && w.slack > 0.0) {
            return bad(
                "weights.qdd",
                w.qdd,
                "qdd, lambda and slack weights > 0 (the QP must be strictly convex)",
            );
        }
        Ok(())
    }
}

/// The frame `name` (a URDF link or joint) of `model`, or [`WbcError::BadContact`] naming it.
pub(crate) fn frame_id(model: &rbd::Model, name: &str) -> Result<rbd::FrameId, WbcError> {
    model.frame_id(name).ok_or_else(|| WbcError::BadContact {
        name: name.to_owned(),
        problem: "the robot has no frame of that name".into(),
    })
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
    /// A constraint added more rows than the budget it declared.
    #[error("constraint {constraint:?} added more {kind} rows than its budget")]
    RowBudget {
        /// The constraint's name.
        constraint: String,
        /// `"equality"` or `"inequality"`.
        kind: &'static str,
    },
    /// No task, constraint or contact has this id (removed, or from another controller).
    #[error("no {0} with id {1}")]
    UnknownId(&'static str, usize),
}
