//! Kinematics and dynamics on a [`Model`], writing into a [`Data`] that owns every buffer, so a
//! control step allocates nothing. Conventions as Pinocchio: q (len `model.nq`) =
//! [base position, base quaternion x y z w, joints]; v, a (len `model.nv`) = [base linear and
//! angular velocity in the base frame, joint velocities]; spatial vectors [linear; angular];
//! Jacobians "local world aligned": the frame origin's velocity in world axes.
//! Algorithms after Featherstone, *Rigid Body Dynamics Algorithms* (2008): RNEA (ch. 5.3),
//! CRBA (ch. 6.2).
//!
//! Two ways in. [`update`] (or [`update_all`]) computes everything for one state, and the
//! readers of [`crate::read`] then return frames, Jacobians, drifts and the CoM without
//! recomputing anything: the way a controller uses them, once per period. The one-call
//! functions here ([`frame_jacobian`], [`com`], [`crba`], ...) each take the state again and
//! compute only what they return.

use nalgebra::{DMatrix, DVector, Quaternion, UnitQuaternion, Vector3, Vector6};

use crate::data::{Data, Stage, WorldInertia};
use crate::model::{FrameId, JointKind, Model};
use crate::spatial::{cross_force, cross_motion, Se3};
use crate::RbdError;

/// Checks q's length, finiteness and quaternion norms.
///
/// # Errors
/// [`RbdError::BadVector`].
pub fn check_q(model: &Model, q: &[f64]) -> Result<(), RbdError> {
    let bad = |problem| RbdError::BadVector {
        name: "q",
        expected: model.nq,
        found: q.len(),
        problem,
    };
    if q.len() != model.nq {
        return Err(bad("wrong length"));
    }
    if q.iter().any(|x| !x.is_finite()) {
        return Err(bad("non-finite entry"));
    }
    for j in &model.joints {
        if j.kind == JointKind::FreeFlyer {
            let n: f64 = q[j.idx_q + 3..j.idx_q + 7]
                .iter()
                .map(|x| x * x)
                .sum::<f64>()
                .sqrt();
            if n < 1e-9 {
                return Err(bad("zero quaternion"));
            }
        }
    }
    Ok(())
}

pub(crate) fn check_v(model: &Model, name: &'static str, v: &[f64]) -> Result<(), RbdError> {
    let bad = |problem| RbdError::BadVector {
        name,
        expected: model.nv,
        found: v.len(),
        problem,
    };
    if v.len() != model.nv {
        return Err(bad("wrong length"));
    }
    if v.iter().any(|x| !x.is_finite()) {
        return Err(bad("non-finite entry"));
    }
    Ok(())
}

fn check_data(model: &Model, data: &Data) -> Result<(), RbdError> {
    if data.fits(model) {
        Ok(())
    } else {
        Err(RbdError::WrongData {
            joints: model.joints.len(),
            found: data.o_m_i.len(),
        })
    }
}

/// Placement of joint `i`'s frame relative to its parent joint's frame at configuration q.
#[inline(always)]
fn joint_transform(model: &Model, i: usize, q: &[f64]) -> Se3 {
    let j = &model.joints[i];
    let motion = match j.kind {
        JointKind::Universe => Se3::identity(),
        JointKind::FreeFlyer => {
            let qq = &q[j.idx_q..j.idx_q + 7];
            let quat = UnitQuaternion::from_quaternion(Quaternion::new(qq[6], qq[3], qq[4], qq[5]));
            let motion = Se3::from_quaternion(&quat, Vector3::new(qq[0], qq[1], qq[2]));
            // A root joint sits at the universe's origin in every URDF: skip the product then.
            if j.placement.rotation == nalgebra::Matrix3::identity()
                && j.placement.translation == Vector3::zeros()
            {
                return motion;
            }
            motion
        }
        JointKind::Revolute { axis } => {
            return Se3 {
                rotation: rotate_about(&j.placement.rotation, &axis, q[j.idx_q]),
                translation: j.placement.translation,
            };
        }
        JointKind::Prismatic { axis } => Se3 {
            rotation: nalgebra::Matrix3::identity(),
            translation: axis * q[j.idx_q],
        },
    };
    j.placement.compose(&motion)
}

/// `r · R(axis, θ)` for a unit `axis`: R by Rodrigues' formula, and for an axis along a
/// coordinate axis (most URDF joints) as two columns of `r` turned by θ (12 multiplications
/// instead of a 3 × 3 product, as Pinocchio's RX, RY, RZ joints).
#[inline(always)]
fn rotate_about(
    r: &nalgebra::Matrix3<f64>,
    axis: &Vector3<f64>,
    theta: f64,
) -> nalgebra::Matrix3<f64> {
    let (s, c) = theta.sin_cos();
    let turn = |a: usize, b: usize, s: f64| {
        // Columns a, b of r · R, R the rotation by θ in the (a, b) plane (a to b positive).
        let mut out = *r;
        let (ca, cb) = (r.column(a).into_owned(), r.column(b).into_owned());
        out.set_column(a, &(ca * c + cb * s));
        out.set_column(b, &(cb * c - ca * s));
        out
    };
    let axis_sign = |k: usize| {
        let others = (0..3).filter(|&i| i != k).all(|i| axis[i] == 0.0);
        (others && axis[k].abs() == 1.0).then_some(axis[k])
    };
    if let Some(sign) = axis_sign(0) {
        turn(1, 2, sign * s)
    } else if let Some(sign) = axis_sign(1) {
        turn(2, 0, sign * s)
    } else if let Some(sign) = axis_sign(2) {
        turn(0, 1, sign * s)
    } else {
        let k = crate::spatial::skew(axis);
        r * (nalgebra::Matrix3::identity() + k * s + k * k * (1.0 - c))
    }
}

/// Column `k` of joint `i`'s motion subspace S in its own frame.
pub(crate) fn subspace(model: &Model, i: usize, k: usize) -> Vector6<f64> {
    match model.joints[i].kind {
        JointKind::FreeFlyer => {
            let mut s = Vector6::zeros();
            s[k] = 1.0;
            s
        }
        JointKind::Revolute { axis } => Vector6::new(0.0, 0.0, 0.0, axis.x, axis.y, axis.z),
        JointKind::Prismatic { axis } => Vector6::new(axis.x, axis.y, axis.z, 0.0, 0.0, 0.0),
        JointKind::Universe => Vector6::zeros(),
    }
}

/// Column `k` of joint `i`'s motion subspace in world axes at the world origin, `⁰X_i S_k`, for
/// the joint placed at `o_m_i`: the same as `o_m_i.act_motion(&subspace(..))` without the
/// products by zeros.
#[inline(always)]
fn world_axis(model: &Model, o_m_i: &Se3, i: usize, k: usize) -> Vector6<f64> {
    let (r, t) = (&o_m_i.rotation, &o_m_i.translation);
    let (lin, ang) = match model.joints[i].kind {
        JointKind::Revolute { axis } => {
            let w = r * axis;
            (t.cross(&w), w)
        }
        JointKind::Prismatic { axis } => (r * axis, Vector3::zeros()),
        JointKind::FreeFlyer if k < 3 => (r.column(k).into_owned(), Vector3::zeros()),
        JointKind::FreeFlyer => {
            let w = r.column(k - 3).into_owned();
            (t.cross(&w), w)
        }
        JointKind::Universe => (Vector3::zeros(), Vector3::zeros()),
    };
    Vector6::new(lin.x, lin.y, lin.z, ang.x, ang.y, ang.z)
}

/// S · x for joint i with its slice x of a velocity-like vector.
fn subspace_mul(model: &Model, i: usize, x: &[f64]) -> Vector6<f64> {
    let j = &model.joints[i];
    match j.kind {
        JointKind::FreeFlyer => Vector6::from_column_slice(&x[j.idx_v..j.idx_v + 6]),
        _ => subspace(model, i, 0) * x[j.idx_v],
    }
}

/// Placements of every joint at a checked q.
fn placements(model: &Model, data: &mut Data, q: &[f64]) {
    for i in 1..model.joints.len() {
        data.li_m_i[i] = joint_transform(model, i, q);
        data.o_m_i[i] = data.o_m_i[model.joints[i].parent.0].compose(&data.li_m_i[i]);
    }
}

/// World joint axes and the subtree masses, first moments and CoM, from current placements.
fn positions(model: &Model, data: &mut Data) {
    let nj = model.joints.len();
    for i in 1..nj {
        let j = &model.joints[i];
        for k in 0..j.nv {
            data.sw[j.idx_v + k] = world_axis(model, &data.o_m_i[i], i, k);
        }
        let inertia = &model.inertias[i];
        data.subtree_mass[i] = inertia.mass;
        data.subtree_moment[i] = data.o_m_i[i].act_point(&inertia.com) * inertia.mass;
    }
    data.subtree_mass[0] = 0.0;
    data.subtree_moment[0] = Vector3::zeros();
    for i in (1..nj).rev() {
        let p = model.joints[i].parent.0;
        data.subtree_mass[p] += data.subtree_mass[i];
        let h = data.subtree_moment[i];
        data.subtree_moment[p] += h;
    }
    let total = data.subtree_mass[0];
    data.com = if total > 0.0 {
        data.subtree_moment[0] / total
    } else {
        Vector3::zeros()
    };
}

/// World velocities and drift accelerations (a = 0) at the world origin, and the CoM drift.
fn velocities(model: &Model, data: &mut Data, v: &[f64]) {
    data.v_world[0] = Vector6::zeros();
    data.a_world[0] = Vector6::zeros();
    let mut acc = Vector3::zeros();
    for i in 1..model.joints.len() {
        let j = &model.joints[i];
        let mut sv = Vector6::zeros();
        for k in 0..j.nv {
            sv += data.sw[j.idx_v + k] * v[j.idx_v + k];
        }
        let p = j.parent.0;
        data.v_world[i] = data.v_world[p] + sv;
        data.a_world[i] = data.a_world[p] + cross_motion(&data.v_world[i], &sv);
        let inertia = &model.inertias[i];
        let c = data.o_m_i[i].act_point(&inertia.com);
        acc += classical(data, i, &c).fixed_rows::<3>(0) * inertia.mass;
    }
    let total = data.subtree_mass[0];
    data.com_drift = if total > 0.0 {
        acc / total
    } else {
        Vector3::zeros()
    };
}

/// Classical acceleration of the world point `p` moving with body `i` when a = 0: [p̈; α],
/// from the body's world velocity and drift acceleration at the world origin.
pub(crate) fn classical(data: &Data, i: usize, p: &Vector3<f64>) -> Vector6<f64> {
    let (vo, w) = (
        data.v_world[i].fixed_rows::<3>(0).into_owned(),
        data.v_world[i].fixed_rows::<3>(3).into_owned(),
    );
    let (ao, al) = (
        data.a_world[i].fixed_rows::<3>(0).into_owned(),
        data.a_world[i].fixed_rows::<3>(3).into_owned(),
    );
    let vp = vo + w.cross(p);
    let lin = ao + al.cross(p) + w.cross(&vp);
    Vector6::new(lin.x, lin.y, lin.z, al.x, al.y, al.z)
}

/// Computes everything the readers of [`crate::read`] need for the state (q, v): joint
/// placements, world joint axes, body velocities and drift accelerations (the J̇ v terms), the
/// CoM with its Jacobian's ingredients and drift. Pinocchio's `forwardKinematics` (to first
/// order), `computeJointJacobians` and `centerOfMass` in one pass.
///
/// q (len `model.nq`): [base position (m, world), base quaternion x y z w, joints];
/// v (len `model.nv`): [base linear and angular velocity in the base frame, joint velocities].
///
/// # Errors
/// [`RbdError::BadVector`] for a q or v of the wrong length, non-finite, or with a zero
/// quaternion; [`RbdError::WrongData`] for a `data` made for another model.
pub fn update(model: &Model, data: &mut Data, q: &[f64], v: &[f64]) -> Result<(), RbdError> {
    check_data(model, data)?;
    check_q(model, q)?;
    check_v(model, "v", v)?;
    data.stage = Stage::Stale;
    placements(model, data, q);
    positions(model, data);
    velocities(model, data, v);
    data.stage = Stage::Velocities;
    Ok(())
}

/// [`update`], then the joint-space mass matrix M(q) and the nonlinear effects C(q, v) v + g(q)
/// (read with [`crate::read::mass_matrix`] and [`crate::read::nonlinear_effects`]): all a
/// whole-body controller needs for one period (Pinocchio's `computeAllTerms`).
///
/// # Errors
/// As [`update`].
pub fn update_all(model: &Model, data: &mut Data, q: &[f64], v: &[f64]) -> Result<(), RbdError> {
    update(model, data, q, v)?;
    mass_matrix(model, data);
    let zero = std::mem::take(&mut data.zero_v);
    rnea_from_placements(model, data, v, zero.as_slice());
    data.zero_v = zero;
    std::mem::swap(&mut data.nle, &mut data.tau);
    data.stage = Stage::Dynamics;
    Ok(())
}

/// Joint placements (`data.o_m_i`, `data.li_m_i`) at q.
///
/// # Errors
/// [`RbdError::BadVector`] for a q of the wrong length, non-finite, or with a zero quaternion.
pub fn forward_kinematics(model: &Model, data: &mut Data, q: &[f64]) -> Result<(), RbdError> {
    check_data(model, data)?;
    check_q(model, q)?;
    placements(model, data, q);
    data.stage = Stage::Placements;
    Ok(())
}

/// World placement of frame `frame`, from the placements of the last [`update`] or
/// [`forward_kinematics`] (a reader: nothing is recomputed).
#[must_use]
pub fn frame_placement(model: &Model, data: &Data, frame: FrameId) -> Se3 {
    let f = &model.frames[frame.0];
    data.o_m_i[f.parent.0].compose(&f.placement)
}

/// The RNEA passes on current placements, into `data.tau`.
fn rnea_from_placements(model: &Model, data: &mut Data, v: &[f64], a: &[f64]) {
    let g = model.gravity;
    data.v[0] = Vector6::zeros();
    data.a[0] = Vector6::new(-g.x, -g.y, -g.z, 0.0, 0.0, 0.0);
    for i in 1..model.joints.len() {
        let p = model.joints[i].parent.0;
        let vj = subspace_mul(model, i, v);
        data.v[i] = data.li_m_i[i].act_inv_motion(&data.v[p]) + vj;
        data.a[i] = data.li_m_i[i].act_inv_motion(&data.a[p])
            + subspace_mul(model, i, a)
            + cross_motion(&data.v[i], &vj);
        let inertia = &model.inertias[i];
        data.f[i] = inertia.mul_motion(&data.a[i])
            + cross_force(&data.v[i], &inertia.mul_motion(&data.v[i]));
    }
    for i in (1..model.joints.len()).rev() {
        let j = &model.joints[i];
        for k in 0..j.nv {
            data.tau[j.idx_v + k] = subspace(model, i, k).dot(&data.f[i]);
        }
        let p = j.parent.0;
        if p > 0 {
            let fp = data.li_m_i[i].act_force(&data.f[i]);
            data.f[p] += fp;
        }
    }
}

/// Recursive Newton-Euler: the joint torques (and base wrench) τ = M(q) a + C(q, v) v + g(q),
/// into `data.tau` (len nv). Gravity is `model.gravity`.
///
/// # Errors
/// [`RbdError::BadVector`] for vectors of the wrong length or non-finite entries.
pub fn rnea<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &[f64],
    v: &[f64],
    a: &[f64],
) -> Result<&'a DVector<f64>, RbdError> {
    check_v(model, "v", v)?;
    check_v(model, "a", a)?;
    forward_kinematics(model, data, q)?;
    rnea_from_placements(model, data, v, a);
    Ok(&data.tau)
}

/// Nonlinear effects C(q, v) v + g(q) = RNEA(q, v, 0), into `data.tau`.
///
/// # Errors
/// As [`rnea`].
pub fn nonlinear_effects<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &[f64],
    v: &[f64],
) -> Result<&'a DVector<f64>, RbdError> {
    let zero = std::mem::take(&mut data.zero_v);
    let r = rnea(model, data, q, v, zero.as_slice()).map(|_| ());
    data.zero_v = zero;
    r.map(|()| &data.tau)
}

/// Generalized gravity g(q) = RNEA(q, 0, 0), into `data.tau`.
///
/// # Errors
/// As [`rnea`].
pub fn generalized_gravity<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &[f64],
) -> Result<&'a DVector<f64>, RbdError> {
    let zero = std::mem::take(&mut data.zero_v);
    let r = rnea(model, data, q, zero.as_slice(), zero.as_slice()).map(|_| ());
    data.zero_v = zero;
    r.map(|()| &data.tau)
}

/// The CRBA on current placements and world axes, into `data.mass_matrix`.
fn mass_matrix(model: &Model, data: &mut Data) {
    let nj = model.joints.len();
    // In world axes about the world origin (as Pinocchio's CRBA): every body's inertia as
    // (m, h = m c, I_O), which composite sums add entry by entry, and every joint column
    // S^w = ⁰X_i S_i; then M[j, i] = S^wⱼ · (Y_i S^wᵢ) for j on the path from i to the root.
    for i in 1..nj {
        data.yw[i] = WorldInertia::of(&model.inertias[i], &data.o_m_i[i]);
    }
    for i in (1..nj).rev() {
        let p = model.joints[i].parent.0;
        if p > 0 {
            let y = data.yw[i];
            data.yw[p].accumulate(&y);
        }
    }
    let nv = model.nv;
    let (sw, yw) = (&data.sw, &data.yw);
    let m = data.mass_matrix.as_mut_slice(); // column-major: entry (row, col) at col * nv + row
    for i in (1..nj).rev() {
        let ji = &model.joints[i];
        for k in 0..ji.nv {
            let col = ji.idx_v + k;
            let f = yw[i].mul_motion(&sw[col]);
            let mut j = i;
            while j > 0 {
                let jj = &model.joints[j];
                for row in jj.idx_v..jj.idx_v + jj.nv {
                    let val = sw[row].dot(&f);
                    m[col * nv + row] = val;
                    m[row * nv + col] = val;
                }
                j = jj.parent.0;
            }
        }
    }
}

/// Composite Rigid Body Algorithm: the joint-space mass matrix M(q) (nv × nv, symmetric, both
/// triangles filled) into `data.mass_matrix`.
///
/// # Errors
/// As [`forward_kinematics`].
pub fn crba<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &[f64],
) -> Result<&'a DMatrix<f64>, RbdError> {
    forward_kinematics(model, data, q)?;
    for i in 1..model.joints.len() {
        let j = &model.joints[i];
        for k in 0..j.nv {
            data.sw[j.idx_v + k] = world_axis(model, &data.o_m_i[i], i, k);
        }
    }
    mass_matrix(model, data);
    Ok(&data.mass_matrix)
}

/// Forward dynamics a = M⁻¹ (τ − C v − g) by a Cholesky factorisation of M, into `data.ddq`.
///
/// # Errors
/// As [`rnea`], and [`RbdError::Singular`] if M is not positive definite (a massless chain).
pub fn forward_dynamics<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
) -> Result<&'a DVector<f64>, RbdError> {
    check_v(model, "tau", tau)?;
    nonlinear_effects(model, data, q, v)?;
    for (i, t) in tau.iter().enumerate() {
        data.ddq[i] = t - data.tau[i];
    }
    crba(model, data, q)?;
    data.chol.copy_from(&data.mass_matrix);
    let n = model.nv;
    for j in 0..n {
        let mut d = data.chol[(j, j)];
        for k in 0..j {
            d -= data.chol[(j, k)] * data.chol[(j, k)];
        }
        if !(d > 0.0) {
            return Err(RbdError::Singular);
        }
        let d = d.sqrt();
        data.chol[(j, j)] = d;
        for i in j + 1..n {
            let mut x = data.chol[(i, j)];
            for k in 0..j {
                x -= data.chol[(i, k)] * data.chol[(j, k)];
            }
            data.chol[(i, j)] = x / d;
        }
    }
    for i in 0..n {
        let mut x = data.ddq[i];
        for k in 0..i {
            x -= data.chol[(i, k)] * data.ddq[k];
        }
        data.ddq[i] = x / data.chol[(i, i)];
    }
    for i in (0..n).rev() {
        let mut x = data.ddq[i];
        for k in i + 1..n {
            x -= data.chol[(k, i)] * data.ddq[k];
        }
        data.ddq[i] = x / data.chol[(i, i)];
    }
    Ok(&data.ddq)
}

/// 6 × nv Jacobian of frame `frame`, world-aligned at the frame's origin ([linear; angular]):
/// the frame origin's linear velocity and the body's angular velocity in world axes are J v.
/// Into `data.jacobian`. Computes the placements of the frame's chain only (as Pinocchio's
/// `computeFrameJacobian`); after a full [`update`], [`crate::read::frame_jacobian`] is cheaper.
///
/// # Errors
/// As [`forward_kinematics`].
pub fn frame_jacobian<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &[f64],
    frame: FrameId,
) -> Result<&'a DMatrix<f64>, RbdError> {
    check_data(model, data)?;
    check_q(model, q)?;
    // The other joints' placements are left as they were: nothing else is current now.
    data.stage = Stage::Stale;
    let owner = model.frames[frame.0].parent.0;
    data.chain.clear();
    let mut j = owner;
    while j > 0 {
        data.chain.push(j);
        j = model.joints[j].parent.0;
    }
    for c in (0..data.chain.len()).rev() {
        let i = data.chain[c];
        data.li_m_i[i] = joint_transform(model, i, q);
        data.o_m_i[i] = data.o_m_i[model.joints[i].parent.0].compose(&data.li_m_i[i]);
    }
    let p = frame_placement(model, data, frame).translation;
    data.jacobian.as_mut_slice().fill(0.0); // a memset: DMatrix::fill walks the entries one by one
    for c in 0..data.chain.len() {
        let j = data.chain[c];
        let jj = &model.joints[j];
        for k in 0..jj.nv {
            let s = world_axis(model, &data.o_m_i[j], j, k);
            let col = jj.idx_v + k;
            write_column(&mut data.jacobian, col, &s, &p);
        }
    }
    Ok(&data.jacobian)
}

/// Writes the world-aligned Jacobian column at the world point `p` of the world axis `s`
/// (at the world origin): [v + ω × p; ω], rows 0..6 (or only the linear rows of a 3-row `j`).
#[inline]
pub(crate) fn write_column(j: &mut DMatrix<f64>, col: usize, s: &Vector6<f64>, p: &Vector3<f64>) {
    let rows = j.nrows();
    let (v, w) = (s.fixed_rows::<3>(0), s.fixed_rows::<3>(3));
    let out = &mut j.as_mut_slice()[col * rows..(col + 1) * rows];
    // v + ω × p, then ω (a column of a column-major matrix is contiguous).
    out[0] = v[0] + w[1] * p[2] - w[2] * p[1];
    out[1] = v[1] + w[2] * p[0] - w[0] * p[2];
    out[2] = v[2] + w[0] * p[1] - w[1] * p[0];
    if rows == 6 {
        out[3] = w[0];
        out[4] = w[1];
        out[5] = w[2];
    }
}

/// Frame drift J̇ v: the classical acceleration of the frame's origin (world axes, [linear;
/// angular]) when a = 0, as Pinocchio's `getFrameClassicalAcceleration` in LOCAL_WORLD_ALIGNED.
///
/// # Errors
/// As [`update`].
pub fn frame_drift(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: &[f64],
    frame: FrameId,
) -> Result<Vector6<f64>, RbdError> {
    update(model, data, q, v)?;
    crate::read::frame_drift(model, data, frame)
}

/// Centre of mass (m, world) of the moving bodies.
///
/// # Errors
/// As [`forward_kinematics`], and [`RbdError::Singular`] for a massless robot.
pub fn com(model: &Model, data: &mut Data, q: &[f64]) -> Result<Vector3<f64>, RbdError> {
    forward_kinematics(model, data, q)?;
    positions(model, data);
    data.stage = Stage::Positions;
    crate::read::com(model, data)
}

/// CoM Jacobian (3 × nv, world) into `data.com_jacobian`: ċ = J v.
///
/// # Errors
/// As [`com`].
pub fn com_jacobian<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &[f64],
) -> Result<&'a DMatrix<f64>, RbdError> {
    com(model, data, q)?;
    let mut j = std::mem::take(&mut data.com_jacobian);
    let r = crate::read::com_jacobian(model, data, &mut j);
    data.com_jacobian = j;
    r.map(|()| &data.com_jacobian)
}

/// CoM drift J̇_c v: the CoM acceleration (m/s², world) when a = 0.
///
/// # Errors
/// As [`com`] and [`update`].
pub fn com_drift(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: &[f64],
) -> Result<Vector3<f64>, RbdError> {
    update(model, data, q, v)?;
    crate::read::com_drift(model, data)
}

/// q ⊕ v dt on the configuration manifold (Pinocchio's `integrate`): the free flyer moves by
/// the SE(3) exponential of its body-frame velocity, the other joints add.
///
/// # Errors
/// As [`check_q`], and for a v of the wrong length.
pub fn integrate(model: &Model, q: &[f64], v: &[f64], dt: f64) -> Result<DVector<f64>, RbdError> {
    let mut out = DVector::zeros(model.nq);
    integrate_into(model, q, v, dt, &mut out)?;
    Ok(out)
}

/// [`integrate`] into `out` (length nq), without allocating.
///
/// # Errors
/// As [`integrate`], and for an `out` of the wrong length.
pub fn integrate_into(
    model: &Model,
    q: &[f64],
    v: &[f64],
    dt: f64,
    out: &mut DVector<f64>,
) -> Result<(), RbdError> {
    check_q(model, q)?;
    check_v(model, "v", v)?;
    if out.len() != model.nq {
        return Err(RbdError::BadVector {
            name: "out",
            expected: model.nq,
            found: out.len(),
            problem: "wrong length",
        });
    }
    out.copy_from_slice(q);
    for j in &model.joints {
        match j.kind {
            JointKind::Universe => {}
            JointKind::FreeFlyer => {
                let qq = &q[j.idx_q..j.idx_q + 7];
                let quat =
                    UnitQuaternion::from_quaternion(Quaternion::new(qq[6], qq[3], qq[4], qq[5]));
                let m = Se3::from_quaternion(&quat, Vector3::new(qq[0], qq[1], qq[2]));
                let nu = Vector6::from_column_slice(&v[j.idx_v..j.idx_v + 6]) * dt;
                let next = m.compose(&crate::spatial::exp6(&nu));
                // A twist too large for floating point (|ω dt| of 1e200 rad) gives no rotation;
                // refuse it here (a non-finite matrix would never converge to a quaternion).
                if !(next.rotation.iter().all(|x| x.is_finite())
                    && next.translation.iter().all(|x| x.is_finite()))
                {
                    return Err(RbdError::BadVector {
                        name: "v",
                        expected: model.nv,
                        found: v.len(),
                        problem: "times dt moves the base beyond floating point",
                    });
                }
                // As Pinocchio: the quaternion of the result on the input's hemisphere
                // (q and -q are the same rotation; the sign keeps q continuous in time).
                let mut rq = UnitQuaternion::from_matrix(&next.rotation).into_inner();
                if rq.coords.dot(&quat.coords) < 0.0 {
                    rq = -rq;
                }
                out[j.idx_q] = next.translation.x;
                out[j.idx_q + 1] = next.translation.y;
                out[j.idx_q + 2] = next.translation.z;
                out[j.idx_q + 3] = rq.i;
                out[j.idx_q + 4] = rq.j;
                out[j.idx_q + 5] = rq.k;
                out[j.idx_q + 6] = rq.w;
            }
            _ => out[j.idx_q] += v[j.idx_v] * dt,
        }
    }
    if !out.iter().all(|x| x.is_finite()) {
        return Err(RbdError::BadVector {
            name: "v",
            expected: model.nv,
            found: v.len(),
            problem: "times dt gives a non-finite configuration",
        });
    }
    Ok(())
}
