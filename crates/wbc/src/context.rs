//! What every task and constraint reads in a control period: the state, the robot's kinematics
//! and dynamics computed once for it, the contacts' Jacobians, and the QP's variable layout.

use geom::Vector3;
use nalgebra::{DMatrix, DVector};

use crate::{ContactId, TaskId};

/// The QP's variables y = [q̈ (nv), λ (k per active contact point), s]: joint accelerations
/// (Pinocchio's v layout: base linear then angular acceleration in the base frame, then the
/// joints), generator intensities and the slack s ≥ 0 of the CoM rows.
///
/// Scaled so that the QP is well conditioned for any solver: a generator variable is its
/// intensity in units of `force_scale` (m g: the force in N is `force_scale` y, each point's
/// force Σⱼ λⱼ gⱼ in the world frame), and the slack variable is s / `slack_scale` (s in m/s).
/// Rows and tasks on forces multiply their coefficients per newton by `force_scale`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Layout {
    /// Velocity dimension of the model.
    pub nv: usize,
    /// Generators per contact point.
    pub k: usize,
    /// Active contact points.
    pub points: usize,
    /// Newtons per unit of a generator variable (m g).
    pub force_scale: f64,
    /// m/s of slack per unit of the slack variable.
    pub slack_scale: f64,
}

impl Layout {
    /// Number of variables.
    #[must_use]
    pub fn n(&self) -> usize {
        self.nv + self.points * self.k + 1
    }

    /// Index of generator `j` of active point `point`.
    #[must_use]
    pub fn lambda(&self, point: usize, j: usize) -> usize {
        self.nv + point * self.k + j
    }

    /// Index of the slack.
    #[must_use]
    pub fn slack(&self) -> usize {
        self.n() - 1
    }
}

/// One active contact point: its Jacobian, drift and velocity (world, m/s², m/s), its normal and
/// the contact it belongs to.
#[derive(Debug, Clone)]
pub struct PointData {
    /// Linear Jacobian (3 × nv, world axes): ṗ = J v.
    pub jacobian: DMatrix<f64>,
    /// Drift J̇ v (m/s², world).
    pub drift: Vector3<f64>,
    /// Velocity J v (m/s, world).
    pub velocity: Vector3<f64>,
    /// Position (m, world).
    pub position: Vector3<f64>,
    /// Unit contact normal (world, from the environment into the robot).
    pub normal: Vector3<f64>,
    /// Slot of its contact.
    pub contact: usize,
}

/// One contact in a period.
#[derive(Debug, Clone)]
pub struct ContactData {
    /// Whether its points are in the QP.
    pub active: bool,
    /// First of its points in [`Context::points`] (when active).
    pub first_point: usize,
    /// Its number of points.
    pub count: usize,
    /// Frame placement (world).
    pub placement: rbd::spatial::Se3,
    /// Frame Jacobian (6 × nv, world-aligned, [linear; angular]).
    pub jacobian: DMatrix<f64>,
    /// Frame velocity J v ([linear; angular], world-aligned).
    pub velocity: [f64; 6],
    /// Frame drift J̇ v ([linear; angular], world-aligned).
    pub drift: [f64; 6],
    /// Force on each of its points in the previous period's solution (N, world); empty when the
    /// contact was not in that QP.
    pub previous_forces: Vec<Vector3<f64>>,
}

/// The quantities of one control period (SI units, world frame z up).
#[derive(Debug)]
pub struct Context<'a> {
    /// The robot.
    pub model: &'a rbd::Model,
    /// Its kinematics and dynamics at (q, v) ([`rbd::update_all`] has run: read with `rbd::read`).
    pub data: &'a rbd::Data,
    /// Configuration (Pinocchio's layout: base position, base quaternion x y z w, joints).
    pub q: &'a [f64],
    /// Velocity (base linear and angular velocity in the base frame, then the joints).
    pub v: &'a [f64],
    /// Time (s).
    pub t: f64,
    /// Control period (s).
    pub dt: f64,
    /// The robot's weight m g (N).
    pub weight: f64,
    /// CoM (m), its velocity (m/s) and drift J̇_c v (m/s²).
    pub com: [Vector3<f64>; 3],
    /// CoM Jacobian (3 × nv).
    pub com_jacobian: &'a DMatrix<f64>,
    /// Mass matrix M (nv × nv).
    pub mass: &'a DMatrix<f64>,
    /// Nonlinear effects h = C v + g, minus the known external forces' Σ Jᵀ f
    /// ([`crate::Controller::set_external_force`]) (nv).
    pub nle: &'a DVector<f64>,
    /// κ, κ̇, κ̈ of the support polygon's morph (zeros without one).
    pub kappa: [f64; 3],
    /// The variables.
    pub layout: Layout,
    /// Per contact slot (removed slots are inactive with no points).
    pub contacts: &'a [ContactData],
    /// The active contact points, contact after contact.
    pub points: &'a [PointData],
    /// Unit friction-cone generators, `layout.k` per active point (world).
    pub generators: &'a [Vector3<f64>],
    /// Names of the contacts by slot (empty for removed slots).
    pub contact_names: &'a [String],
    /// Forces measured this period, addressed to tasks (N, world: the force the environment
    /// applies to the robot at the task's frame).
    pub measured: &'a [(TaskId, Vector3<f64>)],
}

impl Context<'_> {
    /// Whether the robot has a floating base (a free-flyer root joint).
    #[must_use]
    pub fn floating(&self) -> bool {
        self.model
            .joints
            .iter()
            .any(|j| matches!(j.kind, rbd::JointKind::FreeFlyer))
    }

    /// Data of contact `id`, if it exists.
    #[must_use]
    pub fn contact(&self, id: ContactId) -> Option<&ContactData> {
        self.contacts.get(id.0)
    }

    /// The force measured for task `id` this period (zero when none was given).
    #[must_use]
    pub fn measured_force(&self, id: TaskId) -> Vector3<f64> {
        self.measured
            .iter()
            .find(|(t, _)| *t == id)
            .map_or_else(Vector3::zeros, |(_, f)| *f)
    }

    /// Words for degree of freedom `iv` ("joint \"l_knee\"" or "dof 3").
    #[must_use]
    pub fn dof_name(&self, iv: usize) -> String {
        dof_name(self.model, iv)
    }
}

pub(crate) fn dof_name(model: &rbd::Model, iv: usize) -> String {
    model
        .joints
        .iter()
        .find(|j| j.idx_v == iv && j.nv == 1)
        .map_or_else(|| format!("dof {iv}"), |j| format!("joint {:?}", j.name))
}
