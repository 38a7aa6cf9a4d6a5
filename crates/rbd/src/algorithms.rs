//! Kinematics and dynamics on a [`Model`], writing into a [`Data`] that owns every buffer, so a
//! control step allocates nothing. Conventions as Pinocchio: q (len `model.nq`) =
//! [base position, base quaternion x y z w, joints]; v, a (len `model.nv`) = [base linear and
//! angular velocity in the base frame, joint velocities]; spatial vectors [linear; angular];
//! Jacobians "local world aligned": the frame origin's velocity in world axes.
//! Algorithms after Featherstone, *Rigid Body Dynamics Algorithms* (2008): RNEA (ch. 5.3),
//! CRBA (ch. 6.2).

use nalgebra::{DMatrix, DVector, Quaternion, UnitQuaternion, Vector3, Vector6};

use crate::model::{FrameId, JointKind, Model};
use crate::spatial::{cross_force, cross_motion, Inertia, Se3};
use crate::RbdError;

/// Every buffer the algorithms need, sized for one model.
#[derive(Debug, Clone)]
pub struct Data {
    /// Joint placements in the world (after [`forward_kinematics`]).
    pub o_m_i: Vec<Se3>,
    /// Joint placements in their parent joint's frame.
    pub li_m_i: Vec<Se3>,
    v: Vec<Vector6<f64>>,
    a: Vec<Vector6<f64>>,
    f: Vec<Vector6<f64>>,
    yw: Vec<WorldInertia>,
    sw: Vec<Vector6<f64>>,
    /// World spatial velocity (at the world origin) of each body, for drifts.
    v_world: Vec<Vector6<f64>>,
    a_world: Vec<Vector6<f64>>,
    subtree_mass: Vec<f64>,
    subtree_moment: Vec<Vector3<f64>>,
    /// Joint torques of the last [`rnea`] (len nv).
    pub tau: DVector<f64>,
    /// Mass matrix of the last [`crba`] (nv × nv, both triangles).
    pub mass_matrix: DMatrix<f64>,
    /// Frame Jacobian of the last [`frame_jacobian`] (6 × nv).
    pub jacobian: DMatrix<f64>,
    /// CoM Jacobian of the last [`com_jacobian`] (3 × nv).
    pub com_jacobian: DMatrix<f64>,
    /// Joint accelerations of the last [`forward_dynamics`] (len nv).
    pub ddq: DVector<f64>,
    chol: DMatrix<f64>,
    zero_v: DVector<f64>,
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
            tau: DVector::zeros(nv),
            mass_matrix: DMatrix::zeros(nv, nv),
            jacobian: DMatrix::zeros(6, nv),
            com_jacobian: DMatrix::zeros(3, nv),
            ddq: DVector::zeros(nv),
            chol: DMatrix::zeros(nv, nv),
            zero_v: DVector::zeros(nv),
        }
    }
}

/// Checks q's length, finiteness and quaternion norms.
///
/// # Errors
/// [`RbdError::BadVector`].
pub fn check_q(model: &Model, q: &[f64]) -> Result<(), RbdError> {
    if q.len() != model.nq {
        return Err(RbdError::BadVector {
            name: "q",
            expected: model.nq,
            found: q.len(),
            problem: "wrong length",
        });
    }
    if q.iter().any(|x| !x.is_finite()) {
        return Err(RbdError::BadVector {
            name: "q",
            expected: model.nq,
            found: q.len(),
            problem: "non-finite entry",
        });
    }
    for j in &model.joints {
        if j.kind == JointKind::FreeFlyer {
            let n: f64 = q[j.idx_q + 3..j.idx_q + 7]
                .iter()
                .map(|x| x * x)
                .sum::<f64>()
                .sqrt();
            if n < 1e-9 {
                return Err(RbdError::BadVector {
                    name: "q",
                    expected: model.nq,
                    found: q.len(),
                    problem: "zero quaternion",
                });
            }
        }
    }
    Ok(())
}

fn check_v(model: &Model, name: &'static str, v: &[f64]) -> Result<(), RbdError> {
    if v.len() != model.nv {
        return Err(RbdError::BadVector {
            name,
            expected: model.nv,
            found: v.len(),
            problem: "wrong length",
        });
    }
    if v.iter().any(|x| !x.is_finite()) {
        return Err(RbdError::BadVector {
            name,
            expected: model.nv,
            found: v.len(),
            problem: "non-finite entry",
        });
    }
    Ok(())
}

/// Placement of joint `i`'s frame relative to its parent joint's frame at configuration q.
fn joint_transform(model: &Model, i: usize, q: &[f64]) -> Se3 {
    let j = &model.joints[i];
    let motion = match j.kind {
        JointKind::Universe => Se3::identity(),
        JointKind::FreeFlyer => {
            let qq = &q[j.idx_q..j.idx_q + 7];
            let quat = UnitQuaternion::from_quaternion(Quaternion::new(qq[6], qq[3], qq[4], qq[5]));
            Se3::from_quaternion(&quat, Vector3::new(qq[0], qq[1], qq[2]))
        }
        JointKind::Revolute { axis } => {
            let r = nalgebra::Rotation3::from_axis_angle(
                &nalgebra::Unit::new_unchecked(axis),
                q[j.idx_q],
            );
            Se3 {
                rotation: *r.matrix(),
                translation: Vector3::zeros(),
            }
        }
        JointKind::Prismatic { axis } => Se3 {
            rotation: nalgebra::Matrix3::identity(),
            translation: axis * q[j.idx_q],
        },
    };
    j.placement.compose(&motion)
}

/// Column `k` of joint `i`'s motion subspace S in its own frame.
fn subspace(model: &Model, i: usize, k: usize) -> Vector6<f64> {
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

/// S · x for joint i with its slice x of a velocity-like vector.
fn subspace_mul(model: &Model, i: usize, x: &[f64]) -> Vector6<f64> {
    let j = &model.joints[i];
    match j.kind {
        JointKind::FreeFlyer => Vector6::from_column_slice(&x[j.idx_v..j.idx_v + 6]),
        _ => subspace(model, i, 0) * x[j.idx_v],
    }
}

/// Joint placements (`data.o_m_i`, `data.li_m_i`) at q.
///
/// # Errors
/// [`RbdError::BadVector`] for a q of the wrong length, non-finite, or with a zero quaternion.
pub fn forward_kinematics(model: &Model, data: &mut Data, q: &[f64]) -> Result<(), RbdError> {
    check_q(model, q)?;
    for i in 1..model.joints.len() {
        data.li_m_i[i] = joint_transform(model, i, q);
        data.o_m_i[i] = data.o_m_i[model.joints[i].parent].compose(&data.li_m_i[i]);
    }
    Ok(())
}

/// World placement of frame `frame` (after [`forward_kinematics`]).
#[must_use]
pub fn frame_placement(model: &Model, data: &Data, frame: FrameId) -> Se3 {
    let f = &model.frames[frame.0];
    data.o_m_i[f.parent].compose(&f.placement)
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
    let g = model.gravity;
    data.v[0] = Vector6::zeros();
    data.a[0] = Vector6::new(-g.x, -g.y, -g.z, 0.0, 0.0, 0.0);
    for i in 1..model.joints.len() {
        let p = model.joints[i].parent;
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
        let p = j.parent;
        if p > 0 {
            let fp = data.li_m_i[i].act_force(&data.f[i]);
            data.f[p] += fp;
        }
    }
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
    let nj = model.joints.len();
    // In world axes about the world origin (as Pinocchio's CRBA): every body's inertia as
    // (m, h = m c, I_O), which composite sums add entry by entry, and every joint column
    // S^w = ⁰X_i S_i; then M[j, i] = S^wⱼ · (Y_i S^wᵢ) for j on the path from i to the root.
    for i in 1..nj {
        data.yw[i] = WorldInertia::of(&model.inertias[i], &data.o_m_i[i]);
        let j = &model.joints[i];
        for k in 0..j.nv {
            data.sw[j.idx_v + k] = data.o_m_i[i].act_motion(&subspace(model, i, k));
        }
    }
    for i in (1..nj).rev() {
        let p = model.joints[i].parent;
        if p > 0 {
            let y = data.yw[i];
            data.yw[p].accumulate(&y);
        }
    }
    for i in (1..nj).rev() {
        let ji = &model.joints[i];
        for k in 0..ji.nv {
            let col = ji.idx_v + k;
            let f = data.yw[i].mul_motion(&data.sw[col]);
            let mut j = i;
            while j > 0 {
                let jj = &model.joints[j];
                for k2 in 0..jj.nv {
                    let row = jj.idx_v + k2;
                    let val = data.sw[row].dot(&f);
                    data.mass_matrix[(row, col)] = val;
                    data.mass_matrix[(col, row)] = val;
                }
                j = jj.parent;
            }
        }
    }
    Ok(&data.mass_matrix)
}

/// A body's inertia in world axes about the world origin: mass, first moment h = m c (world)
/// and rotational inertia about the origin. Composite bodies add entry by entry.
#[derive(Debug, Clone, Copy, PartialEq)]
struct WorldInertia {
    mass: f64,
    h: Vector3<f64>,
    rot: nalgebra::Matrix3<f64>,
}

impl WorldInertia {
    fn zero() -> Self {
        Self {
            mass: 0.0,
            h: Vector3::zeros(),
            rot: nalgebra::Matrix3::zeros(),
        }
    }

    fn of(body: &Inertia, o_m_i: &Se3) -> Self {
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

    fn accumulate(&mut self, other: &WorldInertia) {
        self.mass += other.mass;
        self.h += other.h;
        self.rot += other.rot;
    }

    /// Momentum of a motion [v; ω] at the origin: f = m v − h × ω, τ = h × v + I_O ω.
    fn mul_motion(&self, m: &Vector6<f64>) -> Vector6<f64> {
        let (v, w) = (
            m.fixed_rows::<3>(0).into_owned(),
            m.fixed_rows::<3>(3).into_owned(),
        );
        let f = v * self.mass - self.h.cross(&w);
        let t = self.h.cross(&v) + self.rot * w;
        Vector6::new(f.x, f.y, f.z, t.x, t.y, t.z)
    }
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

/// Is joint `j` on the path from joint `i` to the root (or `i` itself)?
fn supports(model: &Model, mut i: usize, j: usize) -> bool {
    while i > 0 {
        if i == j {
            return true;
        }
        i = model.joints[i].parent;
    }
    false
}

/// 6 × nv Jacobian of frame `frame`, world-aligned at the frame's origin ([linear; angular]):
/// the frame origin's linear velocity and the body's angular velocity in world axes are J v.
/// Into `data.jacobian`.
///
/// # Errors
/// As [`forward_kinematics`].
pub fn frame_jacobian<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &[f64],
    frame: FrameId,
) -> Result<&'a DMatrix<f64>, RbdError> {
    forward_kinematics(model, data, q)?;
    let p = frame_placement(model, data, frame).translation;
    let owner = model.frames[frame.0].parent;
    data.jacobian.fill(0.0);
    for j in 1..model.joints.len() {
        if !supports(model, owner, j) {
            continue;
        }
        let jj = &model.joints[j];
        for k in 0..jj.nv {
            let s = data.o_m_i[j].act_motion(&subspace(model, j, k));
            let (v, w) = (
                s.fixed_rows::<3>(0).into_owned(),
                s.fixed_rows::<3>(3).into_owned(),
            );
            let lin = v + w.cross(&p);
            let col = jj.idx_v + k;
            for r in 0..3 {
                data.jacobian[(r, col)] = lin[r];
                data.jacobian[(r + 3, col)] = w[r];
            }
        }
    }
    Ok(&data.jacobian)
}

/// World velocities and accelerations at the world origin with the given a (qdd), for drifts.
fn world_motion(model: &Model, data: &mut Data, v: &[f64], a: Option<&[f64]>) {
    data.v_world[0] = Vector6::zeros();
    data.a_world[0] = Vector6::zeros();
    for i in 1..model.joints.len() {
        let p = model.joints[i].parent;
        let sv = data.o_m_i[i].act_motion(&subspace_mul(model, i, v));
        data.v_world[i] = data.v_world[p] + sv;
        let mut acc = data.a_world[p] + cross_motion(&data.v_world[i], &sv);
        if let Some(a) = a {
            acc += data.o_m_i[i].act_motion(&subspace_mul(model, i, a));
        }
        data.a_world[i] = acc;
    }
}

/// Classical acceleration of the world point `p` moving with body `i`: [ä; α].
fn classical(data: &Data, i: usize, p: &Vector3<f64>) -> Vector6<f64> {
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

/// Frame drift J̇ v: the classical acceleration of the frame's origin (world axes, [linear;
/// angular]) when a = 0, as Pinocchio's `getFrameClassicalAcceleration` in LOCAL_WORLD_ALIGNED.
///
/// # Errors
/// As [`rnea`].
pub fn frame_drift(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: &[f64],
    frame: FrameId,
) -> Result<Vector6<f64>, RbdError> {
    check_v(model, "v", v)?;
    forward_kinematics(model, data, q)?;
    world_motion(model, data, v, None);
    let p = frame_placement(model, data, frame).translation;
    Ok(classical(data, model.frames[frame.0].parent, &p))
}

/// Centre of mass (m, world) of the moving bodies.
///
/// # Errors
/// As [`forward_kinematics`], and [`RbdError::Singular`] for a massless robot.
pub fn com(model: &Model, data: &mut Data, q: &[f64]) -> Result<Vector3<f64>, RbdError> {
    forward_kinematics(model, data, q)?;
    let total = model.mass();
    if total <= 0.0 {
        return Err(RbdError::Singular);
    }
    let mut h = Vector3::zeros();
    for i in 1..model.joints.len() {
        let inertia = &model.inertias[i];
        h += data.o_m_i[i].act_point(&inertia.com) * inertia.mass;
    }
    Ok(h / total)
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
    forward_kinematics(model, data, q)?;
    let total = model.mass();
    if total <= 0.0 {
        return Err(RbdError::Singular);
    }
    let nj = model.joints.len();
    for i in 0..nj {
        let inertia = &model.inertias[i];
        data.subtree_mass[i] = if i == 0 { 0.0 } else { inertia.mass };
        data.subtree_moment[i] = if i == 0 {
            Vector3::zeros()
        } else {
            data.o_m_i[i].act_point(&inertia.com) * inertia.mass
        };
    }
    for i in (1..nj).rev() {
        let p = model.joints[i].parent;
        if p > 0 {
            data.subtree_mass[p] += data.subtree_mass[i];
            let h = data.subtree_moment[i];
            data.subtree_moment[p] += h;
        }
    }
    for j in 1..nj {
        let jj = &model.joints[j];
        for k in 0..jj.nv {
            let s = data.o_m_i[j].act_motion(&subspace(model, j, k));
            let (v, w) = (
                s.fixed_rows::<3>(0).into_owned(),
                s.fixed_rows::<3>(3).into_owned(),
            );
            let col = (v * data.subtree_mass[j] + w.cross(&data.subtree_moment[j])) / total;
            for r in 0..3 {
                data.com_jacobian[(r, jj.idx_v + k)] = col[r];
            }
        }
    }
    Ok(&data.com_jacobian)
}

/// CoM drift J̇_c v: the CoM acceleration (m/s², world) when a = 0.
///
/// # Errors
/// As [`com`] and [`rnea`].
pub fn com_drift(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: &[f64],
) -> Result<Vector3<f64>, RbdError> {
    check_v(model, "v", v)?;
    forward_kinematics(model, data, q)?;
    let total = model.mass();
    if total <= 0.0 {
        return Err(RbdError::Singular);
    }
    world_motion(model, data, v, None);
    let mut acc = Vector3::zeros();
    for i in 1..model.joints.len() {
        let inertia = &model.inertias[i];
        let c = data.o_m_i[i].act_point(&inertia.com);
        acc += classical(data, i, &c).fixed_rows::<3>(0) * inertia.mass;
    }
    Ok(acc / total)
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
                let step = crate::spatial::exp6(&nu);
                let next = m.compose(&step);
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
    Ok(())
}
