//! What a control period returns.

use geom::Vector3;
use nalgebra::DVector;

use crate::ContactId;

/// Something that happened in a control period.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Event {
    /// The contact being removed met the removal policy and left the QP.
    ContactRemoved(ContactId),
}

/// The output of one control period. Forces in N (world frame), torques in N m or N.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Command {
    /// Joint accelerations q̈ (nv; Pinocchio's v layout: base linear and angular acceleration in
    /// the base frame, then the joints).
    pub qdd: DVector<f64>,
    /// Generator intensities λ (N), per active point and generator.
    pub lambda: Vec<f64>,
    /// Force on each active contact point (world, N), in contact order.
    pub point_forces: Vec<Vector3<f64>>,
    /// Total force of each contact slot (world, N); zero for inactive or removed contacts.
    pub contact_forces: Vec<Vector3<f64>>,
    /// Joint torques τ = M q̈ + h − Σ Jᵀ f (nv; the floating-base entries are ~0).
    pub tau: DVector<f64>,
    /// Polygon edges (indices into the hull at κ) that had a CoM row.
    pub com_rows: Vec<usize>,
    /// CoM rows active at the solution (a subset of `com_rows`).
    pub com_rows_active: Vec<usize>,
    /// Slack s of the CoM rows (m/s).
    pub slack: f64,
    /// κ, κ̇, κ̈ used for the polygon.
    pub kappa: [f64; 3],
    /// Desired velocity v + dt q̈ for a position-controlled robot.
    pub v_des: DVector<f64>,
    /// Desired configuration q ⊕ dt v_des.
    pub q_des: DVector<f64>,
    /// CoM (m, world) at this step.
    pub com: Vector3<f64>,
    /// Distance (m) of each collision damper, in the order added; +∞ beyond its d_i.
    pub collision_distances: Vec<f64>,
    /// Its rate ḋ = nᵀ(v_a − v_b) (m/s) at this state; 0 beyond d_i.
    pub collision_rates: Vec<f64>,
    /// What happened in this period.
    pub events: Vec<Event>,
}

/// Wall-clock time (s) of a control step's parts
/// ([`Controller::last_timing`](crate::Controller::last_timing)): kept apart from the
/// [`Command`], so two runs with the same inputs give equal commands.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepTiming {
    /// Kinematics and dynamics of the model (CoM, its Jacobian and drift, M, h).
    pub dynamics: f64,
    /// The rest of the QP's assembly (contact frames, tasks, constraints).
    pub assembly: f64,
    /// The QP solve.
    pub qp: f64,
}
