//! Conversions between nalgebra (the project's types) and rapier's math types (glam).

use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use rapier3d_f64::prelude::*;

pub(crate) fn vec(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

pub(crate) fn nvec(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

pub(crate) fn rot(m: &Matrix3<f64>) -> Rotation {
    let q = UnitQuaternion::from_matrix(m);
    Rotation::from_xyzw(q.i, q.j, q.k, q.w)
}

pub(crate) fn pose(m: &rbd::spatial::Se3) -> Pose {
    Pose::from_parts(vec(&m.translation), rot(&m.rotation))
}

pub(crate) fn mat(m: &Matrix3<f64>) -> rapier3d_f64::math::Matrix {
    rapier3d_f64::math::Matrix::from_cols(
        Vector::new(m[(0, 0)], m[(1, 0)], m[(2, 0)]),
        Vector::new(m[(0, 1)], m[(1, 1)], m[(2, 1)]),
        Vector::new(m[(0, 2)], m[(1, 2)], m[(2, 2)]),
    )
}

/// The rotation matrix of a rapier rotation.
pub(crate) fn matrix(q: Rotation) -> Matrix3<f64> {
    UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q.w, q.x, q.y, q.z))
        .to_rotation_matrix()
        .into_inner()
}
