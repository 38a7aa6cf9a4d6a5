//! [`Data`]: every buffer the algorithms write, sized once for one [`Model`], and how far it has
//! been brought up to date for the last state.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3, Vector6};

use crate::model::Model;
use crate::spatial::Se3;

/// How much of a [`Data`] describes the last state given to it (each stage includes the ones
/// before it).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) enum Stage {
    /// Nothing is current (a fresh `Data`, or a single-frame Jacobian touched only one chain).
    Stale,
    /// Joint placements (`o_m_i`, `li_m_i`).
    Placements,
    /// Also the joint axes in world axes and the subtree masses and first moments (CoM).
    Positions,
    /// Also the bodies' world velocities and drift accelerations (a = 0), the CoM drift.
    Velocities,
    /// Also the mass matrix and the nonlinear effects.
    Dynamics,
}

/// Every buffer the algorithms need, sized for one model, so a control step allocates nothing.
///
/// Fill it for a state with [`update`](crate::update) (kinematics and velocities) or
/// [`update_all`](crate::update_all) (also the mass matrix and nonlinear effects), then read it
/// with the functions of [`read`](crate::read), which never recompute. The one-call functions
/// ([`crate::frame_jacobian`], [`crate::crba`], ...) also write into it.
#[derive(Debug, Clone)]
pub struct Data {
    /// Joint placements in the world (after [`forward_kinematics`](crate::forward_kinematics)
    /// or [`update`](crate::update)).
    pub o_m_i: Vec<Se3>,
    /// Joint placements in their parent joint's frame.
    pub li_m_i: Vec<Se3>,
    pub(crate) v: Vec<Vector6<f64>>,
    pub(crate) a: Vec<Vector6<f64>>,
    pub(crate) f: Vec<Vector6<f64>>,
    pub(crate) yw: Vec<WorldInertia>,
    /// Every joint's motion subspace columns in world axes at the world origin (len nv).
    pub(crate) sw: Vec<Vector6<f64>>,
    /// World spatial velocity (at the world origin) of each body.
    pub(crate) v_world: Vec<Vector6<f64>>,
    /// World spatial acceleration (at the world origin) of each body with a = 0 (drift).
    pub(crate) a_world: Vec<Vector6<f64>>,
    pub(crate) subtree_mass: Vec<f64>,
    pub(crate) subtree_moment: Vec<Vector3<f64>>,
    pub(crate) com: Vector3<f64>,
    pub(crate) com_drift: Vector3<f64>,
    pub(crate) nle: DVector<f64>,
    pub(crate) chain: Vec<usize>,
    pub(crate) stage: Stage,
    /// Joint torques of the last [`rnea`](crate::rnea) (len nv).
    pub tau: DVector<f64>,
    /// Mass matrix of the last [`crba`](crate::crba) or [`update_all`](crate::update_all)
    /// (nv × nv, both triangles).
    pub mass_matrix: DMatrix<f64>,
    /// Frame Jacobian of the last [`frame_jacobian`](crate::frame_jacobian) (6 × nv).
    pub jacobian: DMatrix<f64>,
    /// CoM Jacobian of the last [`com_jacobian`](crate::com_jacobian) (3 × nv).
    pub com_jacobian: DMatrix<f64>,
    /// Joint accelerations of the last [`forward_dynamics`](crate::forward_dynamics) (len nv).
    pub ddq: DVector<f64>,
    pub(crate) chol: DMatrix<f64>,
    pub(crate) zero_v: DVector<f64>,
}

impl Data {
    /// Buffers for `model`.
    #[must_use]
    pub fn new(model: &Model) -> Self {
        let nj = model.joints.len();
        let nv = model.nv;
        Self {
            o_m_i: vec![Se3::identity(); nj],
            li_m_i: vec![Se3::identity(); nj],
            v: vec![Vector6::zeros(); nj],
            a: vec![Vector6::zeros(); nj],
            f: vec![Vector6::zeros(); nj],
            yw: vec![WorldInertia::zero(); nj],
            sw: vec![Vector6::zeros(); nv],
            v_world: vec![Vector6::zeros(); nj],
            a_world: vec![Vector6::zeros(); nj],
            subtree_mass: vec![0.0; nj],
            subtree_moment: vec![Vector3::zeros(); nj],
            com: Vector3::zeros(),
            com_drift: Vector3::zeros(),
            nle: DVector::zeros(nv),
            chain: Vec::with_capacity(nj),
            stage: Stage::Stale,
            tau: DVector::zeros(nv),
            mass_matrix: DMatrix::zeros(nv, nv),
            jacobian: DMatrix::zeros(6, nv),
            com_jacobian: DMatrix::zeros(3, nv),
            ddq: DVector::zeros(nv),
            chol: DMatrix::zeros(nv, nv),
            zero_v: DVector::zeros(nv),
        }
    }

    /// Whether this was made for a model of `model`'s shape.
    pub(crate) fn fits(&self, model: &Model) -> bool {
        self.o_m_i.len() == model.joints.len() && self.sw.len() == model.nv
    }
}

/// A body's inertia in world axes about the world origin: mass, first moment h = m c (world)
/// and rotational inertia about the origin. Composite bodies add entry by entry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct WorldInertia {
    pub(crate) mass: f64,
    pub(crate) h: Vector3<f64>,
    pub(crate) rot: Matrix3<f64>,
}

impl WorldInertia {
    pub(crate) fn zero() -> Self {
        Self {
            mass: 0.0,
            h: Vector3::zeros(),
            rot: Matrix3::zeros(),
        }
    }

    #[inline(always)]
    pub(crate) fn of(body: &crate::spatial::Inertia, o_m_i: &Se3) -> Self {
        let c = o_m_i.act_point(&body.com);
        let r = o_m_i.rotation;
        // I_O = R I_c Rᵀ + m ([c]×)ᵀ[c]× (parallel axes).
        let cx = crate::spatial::skew(&c);
        Self {
            mass: body.mass,
            h: c * body.mass,
            rot: r * body.rotational * r.transpose() - cx * cx * body.mass,
        }
    }

    #[inline(always)]
    pub(crate) fn accumulate(&mut self, other: &WorldInertia) {
        self.mass += other.mass;
        self.h += other.h;
        self.rot += other.rot;
    }

    /// Momentum of a motion [v; ω] at the origin: f = m v − h × ω, τ = h × v + I_O ω.
    #[inline(always)]
    pub(crate) fn mul_motion(&self, m: &Vector6<f64>) -> Vector6<f64> {
        let (v, w) = (
            m.fixed_rows::<3>(0).into_owned(),
            m.fixed_rows::<3>(3).into_owned(),
        );
        let f = v * self.mass - self.h.cross(&w);
        let t = self.h.cross(&v) + self.rot * w;
        Vector6::new(f.x, f.y, f.z, t.x, t.y, t.z)
    }
}
