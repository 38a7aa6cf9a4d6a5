//! Readers of a [`Data`] brought up to date by [`update`](crate::update) or
//! [`update_all`](crate::update_all): placements, Jacobians, velocities and drifts of frames
//! and of points attached to them, the CoM, its Jacobian and drift, the mass matrix and the
//! nonlinear effects. None of them recomputes the kinematics, so a controller calls `update`
//! once per period and reads as often as it likes.
//!
//! Conventions: world axes, z up; Jacobians and velocities "local world aligned" (Pinocchio's
//! `LOCAL_WORLD_ALIGNED`): [linear velocity of the point, in world axes; angular velocity of the
//! body, in world axes], so J v is that velocity for v in Pinocchio's layout (base velocity in
//! the base frame). A point is given by its `offset` (m) from the frame's origin in the frame's
//! own axes. Drifts are the classical accelerations with a = 0, the J̇ v of ẍ = J a + J̇ v.
//!
//! # Errors
//! Every reader returns [`RbdError::NotUpdated`] when the `data` holds less than it needs (for
//! example a drift after a position-only update), [`RbdError::WrongData`] for a `data` of
//! another model, and the matrix readers [`RbdError::BadMatrix`] for an output of the wrong
//! shape.

use nalgebra::{DMatrix, DVector, Vector3, Vector6};

use crate::algorithms::{classical, frame_placement, write_column};
use crate::data::{Data, Stage};
use crate::model::{FrameId, Model};
use crate::spatial::Se3;
use crate::RbdError;

fn need(model: &Model, data: &Data, stage: Stage, what: &'static str) -> Result<(), RbdError> {
    if !data.fits(model) {
        return Err(RbdError::WrongData {
            joints: model.joints.len(),
            found: data.o_m_i.len(),
        });
    }
    if data.stage < stage {
        return Err(RbdError::NotUpdated {
            needs: what,
            run: if stage == Stage::Dynamics {
                "update_all"
            } else {
                "update or update_all"
            },
        });
    }
    Ok(())
}

fn shape(j: &DMatrix<f64>, name: &'static str, rows: usize, cols: usize) -> Result<(), RbdError> {
    if j.nrows() == rows && j.ncols() == cols {
        Ok(())
    } else {
        Err(RbdError::BadMatrix {
            name,
            expected: (rows, cols),
            found: (j.nrows(), j.ncols()),
        })
    }
}

/// World placement of `frame` (the same as [`crate::frame_placement`], checked).
///
/// # Errors
/// As the module says.
pub fn placement(model: &Model, data: &Data, frame: FrameId) -> Result<Se3, RbdError> {
    need(model, data, Stage::Placements, "placements")?;
    Ok(frame_placement(model, data, frame))
}

/// World position (m) of the point at `offset` (m, frame axes) from `frame`'s origin.
fn point(model: &Model, data: &Data, frame: FrameId, offset: &Vector3<f64>) -> Vector3<f64> {
    frame_placement(model, data, frame).act_point(offset)
}

/// The world-aligned Jacobian (3 × nv or 6 × nv) of the world point `p` on the body of `frame`.
fn jacobian_at(model: &Model, data: &Data, frame: FrameId, p: &Vector3<f64>, j: &mut DMatrix<f64>) {
    j.as_mut_slice().fill(0.0);
    let mut i = model.frames[frame.0].parent.0;
    while i > 0 {
        let joint = &model.joints[i];
        for k in 0..joint.nv {
            let col = joint.idx_v + k;
            write_column(j, col, &data.sw[col], p);
        }
        i = joint.parent.0;
    }
}

/// 6 × nv Jacobian of `frame` at its origin, world-aligned ([linear; angular]), into `j`.
/// Walks the frame's chain only.
///
/// # Errors
/// As the module says.
pub fn frame_jacobian(
    model: &Model,
    data: &Data,
    frame: FrameId,
    j: &mut DMatrix<f64>,
) -> Result<(), RbdError> {
    need(model, data, Stage::Positions, "joint axes")?;
    shape(j, "frame Jacobian", 6, model.nv)?;
    let p = frame_placement(model, data, frame).translation;
    jacobian_at(model, data, frame, &p, j);
    Ok(())
}

/// 3 × nv Jacobian of the linear velocity (world axes) of the point at `offset` (m, frame
/// axes) from `frame`'s origin, moving with the frame's body, into `j`: ṗ = J v.
///
/// # Errors
/// As the module says.
pub fn point_jacobian(
    model: &Model,
    data: &Data,
    frame: FrameId,
    offset: &Vector3<f64>,
    j: &mut DMatrix<f64>,
) -> Result<(), RbdError> {
    need(model, data, Stage::Positions, "joint axes")?;
    shape(j, "point Jacobian", 3, model.nv)?;
    let p = point(model, data, frame, offset);
    jacobian_at(model, data, frame, &p, j);
    Ok(())
}

/// Velocity of `frame` ([linear velocity of its origin; angular velocity], world axes): J v.
///
/// # Errors
/// As the module says.
pub fn frame_velocity(
    model: &Model,
    data: &Data,
    frame: FrameId,
) -> Result<Vector6<f64>, RbdError> {
    need(model, data, Stage::Velocities, "velocities")?;
    let p = frame_placement(model, data, frame).translation;
    let body = &data.v_world[model.frames[frame.0].parent.0];
    let (vo, w) = (body.fixed_rows::<3>(0), body.fixed_rows::<3>(3));
    let lin = vo + w.cross(&p);
    Ok(Vector6::new(lin.x, lin.y, lin.z, w[0], w[1], w[2]))
}

/// Linear velocity (m/s, world axes) of the point at `offset` (m, frame axes) from `frame`.
///
/// # Errors
/// As the module says.
pub fn point_velocity(
    model: &Model,
    data: &Data,
    frame: FrameId,
    offset: &Vector3<f64>,
) -> Result<Vector3<f64>, RbdError> {
    need(model, data, Stage::Velocities, "velocities")?;
    let p = point(model, data, frame, offset);
    let body = &data.v_world[model.frames[frame.0].parent.0];
    Ok(body.fixed_rows::<3>(0) + body.fixed_rows::<3>(3).cross(&p))
}

/// Drift J̇ v of `frame`: the classical acceleration of its origin with a = 0 ([linear;
/// angular], world axes; Pinocchio's `getFrameClassicalAcceleration`, LOCAL_WORLD_ALIGNED).
///
/// # Errors
/// As the module says.
pub fn frame_drift(model: &Model, data: &Data, frame: FrameId) -> Result<Vector6<f64>, RbdError> {
    need(model, data, Stage::Velocities, "velocities")?;
    let p = frame_placement(model, data, frame).translation;
    Ok(classical(data, model.frames[frame.0].parent.0, &p))
}

/// Drift J̇ v (m/s², world axes) of the point at `offset` (m, frame axes) from `frame`: its
/// classical acceleration with a = 0.
///
/// # Errors
/// As the module says.
pub fn point_drift(
    model: &Model,
    data: &Data,
    frame: FrameId,
    offset: &Vector3<f64>,
) -> Result<Vector3<f64>, RbdError> {
    need(model, data, Stage::Velocities, "velocities")?;
    let p = point(model, data, frame, offset);
    Ok(classical(data, model.frames[frame.0].parent.0, &p)
        .fixed_rows::<3>(0)
        .into_owned())
}

/// Centre of mass (m, world) of the moving bodies.
///
/// # Errors
/// As the module says, and [`RbdError::Singular`] for a massless robot.
pub fn com(model: &Model, data: &Data) -> Result<Vector3<f64>, RbdError> {
    need(model, data, Stage::Positions, "the CoM")?;
    if data.subtree_mass[0] <= 0.0 {
        return Err(RbdError::Singular);
    }
    Ok(data.com)
}

/// CoM Jacobian (3 × nv, world) into `j`: ċ = J v.
///
/// # Errors
/// As [`com`], and [`RbdError::BadMatrix`].
pub fn com_jacobian(model: &Model, data: &Data, j: &mut DMatrix<f64>) -> Result<(), RbdError> {
    com(model, data)?;
    shape(j, "CoM Jacobian", 3, model.nv)?;
    let total = data.subtree_mass[0];
    for i in 1..model.joints.len() {
        let joint = &model.joints[i];
        for k in 0..joint.nv {
            let s = &data.sw[joint.idx_v + k];
            let (v, w) = (s.fixed_rows::<3>(0), s.fixed_rows::<3>(3));
            let col = (v * data.subtree_mass[i] + w.cross(&data.subtree_moment[i])) / total;
            for r in 0..3 {
                j[(r, joint.idx_v + k)] = col[r];
            }
        }
    }
    Ok(())
}

/// CoM drift J̇_c v (m/s², world): the CoM acceleration with a = 0.
///
/// # Errors
/// As [`com`].
pub fn com_drift(model: &Model, data: &Data) -> Result<Vector3<f64>, RbdError> {
    com(model, data)?;
    need(model, data, Stage::Velocities, "velocities")?;
    Ok(data.com_drift)
}

/// The joint-space mass matrix M(q) (nv × nv, both triangles) of the last
/// [`update_all`](crate::update_all).
///
/// # Errors
/// As the module says.
pub fn mass_matrix<'a>(model: &Model, data: &'a Data) -> Result<&'a DMatrix<f64>, RbdError> {
    need(model, data, Stage::Dynamics, "the mass matrix")?;
    Ok(&data.mass_matrix)
}

/// The nonlinear effects C(q, v) v + g(q) (len nv) of the last
/// [`update_all`](crate::update_all).
///
/// # Errors
/// As the module says.
pub fn nonlinear_effects<'a>(model: &Model, data: &'a Data) -> Result<&'a DVector<f64>, RbdError> {
    need(model, data, Stage::Dynamics, "the nonlinear effects")?;
    Ok(&data.nle)
}

/// The centroidal momentum matrix A_g (6 × nv; Pinocchio's `ccrba`, `data.Ag`): [m ċ; L_c] = A_g v,
/// the robot's linear momentum and its angular momentum about the CoM, world axes. Each column
/// is the momentum of the joint's composite body moving with a unit velocity of that dof, from
/// the composite inertias of the last [`update_all`](crate::update_all).
///
/// # Errors
/// As the module says, and [`RbdError::BadMatrix`] for a `a` that is not 6 × nv.
pub fn centroidal_momentum_matrix(
    model: &Model,
    data: &Data,
    a: &mut DMatrix<f64>,
) -> Result<(), RbdError> {
    need(model, data, Stage::Dynamics, "the composite inertias")?;
    shape(a, "centroidal momentum matrix", 6, model.nv)?;
    let c = data.com;
    for i in 1..model.joints.len() {
        let joint = &model.joints[i];
        for k in 0..joint.nv {
            let col = joint.idx_v + k;
            let h = data.yw[i].mul_motion(&data.sw[col]);
            let (f, t) = (h.fixed_rows::<3>(0), h.fixed_rows::<3>(3));
            let l = t - c.cross(&f);
            for r in 0..3 {
                a[(r, col)] = f[r];
                a[(r + 3, col)] = l[r];
            }
        }
    }
    Ok(())
}

/// The centroidal momentum's drift Ȧ_g v (6; [linear; angular about the CoM], world axes): its
/// rate of change when q̈ = 0, as Pinocchio's `computeCentroidalMomentumTimeVariation` with a = 0
/// (`data.dhg`). For a floating base: the rate of change of momentum is the root joint's wrench
/// (the first six nonlinear effects, base frame, about the base origin) plus gravity's; about
/// the CoM, ḣ_c = ḣ_O,ang − c × ḣ_O,lin (the ċ × m ċ term is zero).
///
/// # Errors
/// As the module says; [`RbdError::BadVector`] for a model without a free-flyer root.
pub fn centroidal_momentum_drift(model: &Model, data: &Data) -> Result<Vector6<f64>, RbdError> {
    need(model, data, Stage::Dynamics, "the nonlinear effects")?;
    let root = model.joints.get(1);
    if !root.is_some_and(|j| matches!(j.kind, crate::JointKind::FreeFlyer)) {
        return Err(RbdError::BadVector {
            name: "model",
            expected: 6,
            found: 0,
            problem: "the centroidal drift needs a floating base (a free-flyer root joint)",
        });
    }
    let base = &data.o_m_i[1];
    let r = base.rotation;
    let f = r * Vector3::new(data.nle[0], data.nle[1], data.nle[2]);
    let t = r * Vector3::new(data.nle[3], data.nle[4], data.nle[5]) + base.translation.cross(&f);
    let c = data.com;
    let weight = model.gravity * data.subtree_mass[0];
    let (lin, ang) = (f + weight, t + c.cross(&weight));
    let l = ang - c.cross(&lin);
    Ok(Vector6::new(lin.x, lin.y, lin.z, l.x, l.y, l.z))
}
