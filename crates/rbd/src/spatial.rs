//! Spatial algebra with Pinocchio's conventions: motions m = [v; ω] and forces f = [f; τ]
//! (linear part first), rigid transforms aMb mapping frame-b coordinates to frame a.
//! Units: m, rad, kg, N, N m; vectors are 6-long `Vector6` (linear then angular).

use nalgebra::{Matrix3, Matrix6, Rotation3, UnitQuaternion, Vector3, Vector6};

pub use geom::skew;

/// SO(3) logarithm: the rotation vector ω (axis × angle, rad, |ω| ≤ π) with exp(\[ω\]×) = `r`.
///
/// The axis comes from the antisymmetric part of `r` and the angle from
/// atan2(‖antisym‖, (tr r − 1) / 2), which stays accurate near the identity; at π, where the
/// antisymmetric part vanishes, the axis is read from the largest diagonal entry of (r + I) / 2.
/// `r` must be a rotation matrix (not checked).
#[must_use]
pub fn log3(r: &Matrix3<f64>) -> Vector3<f64> {
    let w = Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    ) * 0.5;
    let s = w.norm();
    let c = ((r.trace() - 1.0) * 0.5).clamp(-1.0, 1.0);
    let angle = s.atan2(c);
    if s < 1e-12 {
        if c > 0.0 {
            return w;
        }
        let b = (r + Matrix3::identity()) * 0.5;
        let k = (0..3)
            .max_by(|&i, &j| b[(i, i)].total_cmp(&b[(j, j)]))
            .unwrap_or(0);
        let axis = Vector3::new(b[(0, k)], b[(1, k)], b[(2, k)]) / b[(k, k)].max(1e-300).sqrt();
        return axis.normalize() * angle;
    }
    w * (angle / s)
}

/// SE(3) exponential of a twist ν = [v; ω] (m, rad; body frame): the displacement reached by
/// moving at the constant body velocity ν for one second (Murray, Li and Sastry, *A Mathematical
/// Introduction to Robotic Manipulation*, 1994, eq. 2.36), with Taylor series below 1e-8 rad.
#[must_use]
pub fn exp6(nu: &Vector6<f64>) -> Se3 {
    let v = nu.fixed_rows::<3>(0).into_owned();
    let w = nu.fixed_rows::<3>(3).into_owned();
    let th = w.norm();
    let wx = skew(&w);
    let (a, b, c) = if th < 1e-8 {
        (
            1.0 - th * th / 6.0,
            0.5 - th * th / 24.0,
            1.0 / 6.0 - th * th / 120.0,
        )
    } else {
        (
            th.sin() / th,
            (1.0 - th.cos()) / (th * th),
            (th - th.sin()) / (th * th * th),
        )
    };
    let i = Matrix3::identity();
    Se3 {
        rotation: i + wx * a + wx * wx * b,
        translation: (i + wx * b + wx * wx * c) * v,
    }
}

/// A rigid transform aMb: x_a = rotation · x_b + translation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Se3 {
    /// Rotation aRb.
    pub rotation: Matrix3<f64>,
    /// Position of b's origin in a (m).
    pub translation: Vector3<f64>,
}

impl Default for Se3 {
    fn default() -> Self {
        Self::identity()
    }
}

impl Se3 {
    /// The identity.
    #[must_use]
    pub fn identity() -> Self {
        Self {
            rotation: Matrix3::identity(),
            translation: Vector3::zeros(),
        }
    }

    /// From URDF's xyz (m) and rpy (rad; fixed axes x, then y, then z).
    #[must_use]
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Self {
        let r = Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]);
        Self {
            rotation: *r.matrix(),
            translation: Vector3::from(xyz),
        }
    }

    /// From a unit quaternion and a translation.
    #[must_use]
    pub fn from_quaternion(q: &UnitQuaternion<f64>, translation: Vector3<f64>) -> Self {
        Self {
            rotation: *q.to_rotation_matrix().matrix(),
            translation,
        }
    }

    /// Composition self · other (aMb · bMc = aMc).
    #[must_use]
    #[inline]
    pub fn compose(&self, other: &Se3) -> Se3 {
        Se3 {
            rotation: self.rotation * other.rotation,
            translation: self.rotation * other.translation + self.translation,
        }
    }

    /// The inverse bMa.
    #[must_use]
    pub fn inverse(&self) -> Se3 {
        let rt = self.rotation.transpose();
        Se3 {
            rotation: rt,
            translation: -(rt * self.translation),
        }
    }

    /// A point of b in a.
    #[must_use]
    #[inline]
    pub fn act_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rotation * p + self.translation
    }

    /// A motion of b in a: v_a = R v + p × (R ω), ω_a = R ω.
    #[must_use]
    #[inline]
    pub fn act_motion(&self, m: &Vector6<f64>) -> Vector6<f64> {
        let w = self.rotation * m.fixed_rows::<3>(3);
        let v = self.rotation * m.fixed_rows::<3>(0) + self.translation.cross(&w);
        Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z)
    }

    /// A motion of a in b (the inverse action).
    #[must_use]
    #[inline]
    pub fn act_inv_motion(&self, m: &Vector6<f64>) -> Vector6<f64> {
        let (v, w) = (
            m.fixed_rows::<3>(0).into_owned(),
            m.fixed_rows::<3>(3).into_owned(),
        );
        let rt = self.rotation.transpose();
        let vb = rt * (v - self.translation.cross(&w));
        let wb = rt * w;
        Vector6::new(vb.x, vb.y, vb.z, wb.x, wb.y, wb.z)
    }

    /// A force of b in a: f_a = R f, τ_a = R τ + p × (R f).
    #[must_use]
    #[inline]
    pub fn act_force(&self, f: &Vector6<f64>) -> Vector6<f64> {
        let fa = self.rotation * f.fixed_rows::<3>(0);
        let ta = self.rotation * f.fixed_rows::<3>(3) + self.translation.cross(&fa);
        Vector6::new(fa.x, fa.y, fa.z, ta.x, ta.y, ta.z)
    }

    /// The 6×6 matrix of [`Se3::act_motion`].
    #[must_use]
    pub fn motion_matrix(&self) -> Matrix6<f64> {
        let mut x = Matrix6::zeros();
        x.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.rotation);
        x.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&(skew(&self.translation) * self.rotation));
        x.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.rotation);
        x
    }

    /// The 6×6 matrix of [`Se3::act_force`] (the inverse transpose of the motion matrix).
    #[must_use]
    pub fn force_matrix(&self) -> Matrix6<f64> {
        let mut x = Matrix6::zeros();
        x.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.rotation);
        x.fixed_view_mut::<3, 3>(3, 0)
            .copy_from(&(skew(&self.translation) * self.rotation));
        x.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.rotation);
        x
    }
}

/// Motion cross product m1 × m2 = [ω1 × v2 + v1 × ω2; ω1 × ω2].
#[must_use]
pub fn cross_motion(m1: &Vector6<f64>, m2: &Vector6<f64>) -> Vector6<f64> {
    let (v1, w1) = (m1.fixed_rows::<3>(0), m1.fixed_rows::<3>(3));
    let (v2, w2) = (m2.fixed_rows::<3>(0), m2.fixed_rows::<3>(3));
    let v = w1.cross(&v2) + v1.cross(&w2);
    let w = w1.cross(&w2);
    Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z)
}

/// Dual cross product m ×* f = [ω × f; ω × τ + v × f].
#[must_use]
pub fn cross_force(m: &Vector6<f64>, f: &Vector6<f64>) -> Vector6<f64> {
    let (v, w) = (m.fixed_rows::<3>(0), m.fixed_rows::<3>(3));
    let (fl, ft) = (f.fixed_rows::<3>(0), f.fixed_rows::<3>(3));
    let a = w.cross(&fl);
    let b = w.cross(&ft) + v.cross(&fl);
    Vector6::new(a.x, a.y, a.z, b.x, b.y, b.z)
}

/// Spatial inertia of a body: mass (kg), centre of mass (m) and rotational inertia about the
/// centre of mass (kg m²), all in the body's frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertia {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass (m).
    pub com: Vector3<f64>,
    /// Rotational inertia about the centre of mass (kg m²).
    pub rotational: Matrix3<f64>,
}

impl Inertia {
    /// A massless body.
    #[must_use]
    pub fn zero() -> Self {
        Self {
            mass: 0.0,
            com: Vector3::zeros(),
            rotational: Matrix3::zeros(),
        }
    }

    /// Momentum of a motion: f = m (v − c × ω), τ = I_c ω + c × f.
    #[must_use]
    pub fn mul_motion(&self, m: &Vector6<f64>) -> Vector6<f64> {
        let (v, w) = (m.fixed_rows::<3>(0), m.fixed_rows::<3>(3));
        let f = (v - self.com.cross(&w)) * self.mass;
        let t = self.rotational * w + self.com.cross(&f);
        Vector6::new(f.x, f.y, f.z, t.x, t.y, t.z)
    }

    /// The 6×6 matrix of [`Inertia::mul_motion`].
    #[must_use]
    pub fn matrix(&self) -> Matrix6<f64> {
        let c = skew(&self.com);
        let mut i = Matrix6::zeros();
        i.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(Matrix3::identity() * self.mass));
        i.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-c * self.mass));
        i.fixed_view_mut::<3, 3>(3, 0).copy_from(&(c * self.mass));
        i.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(self.rotational - c * c * self.mass));
        i
    }

    /// This body seen from frame a, given aMb (b = this body's frame).
    #[must_use]
    pub fn transformed(&self, a_m_b: &Se3) -> Self {
        Self {
            mass: self.mass,
            com: a_m_b.act_point(&self.com),
            rotational: a_m_b.rotation * self.rotational * a_m_b.rotation.transpose(),
        }
    }

    /// The sum of two bodies rigidly attached (both in the same frame).
    #[must_use]
    pub fn add(&self, other: &Inertia) -> Self {
        let m = self.mass + other.mass;
        if m <= 0.0 {
            return Inertia::zero();
        }
        let com = (self.com * self.mass + other.com * other.mass) / m;
        let shift = |i: &Inertia| {
            let d = skew(&(i.com - com));
            i.rotational - d * d * i.mass
        };
        Self {
            mass: m,
            com,
            rotational: shift(self) + shift(other),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn sample() -> (Se3, Vector6<f64>, Vector6<f64>) {
        let m = Se3::from_xyz_rpy([0.3, -0.2, 0.5], [0.4, -0.7, 1.1]);
        (
            m,
            Vector6::new(0.1, -0.5, 0.3, 0.7, 0.2, -0.4),
            Vector6::new(1.5, 0.2, -0.8, 0.3, -0.6, 0.9),
        )
    }

    #[test]
    fn log3_inverts_the_exponential_near_zero_in_general_and_at_pi() {
        for w in [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(1e-9, -2e-9, 3e-10),
            Vector3::new(0.3, -0.5, 0.8),
            Vector3::new(-2.0, 1.0, 0.5).normalize() * 3.0,
            Vector3::new(0.0, 0.0, std::f64::consts::PI),
            Vector3::new(1.0, 1.0, 0.0).normalize() * std::f64::consts::PI,
        ] {
            let r = exp6(&Vector6::new(0.0, 0.0, 0.0, w.x, w.y, w.z)).rotation;
            let back = log3(&r);
            if (w.norm() - std::f64::consts::PI).abs() < 1e-12 {
                // ω and −ω are the same rotation at π.
                assert!(
                    (back - w).norm() < 1e-7 || (back + w).norm() < 1e-7,
                    "{back} vs {w}"
                );
            } else {
                assert_relative_eq!(back, w, epsilon = 1e-12);
            }
            let rr = Rotation3::from_scaled_axis(w);
            assert_relative_eq!(r, *rr.matrix(), epsilon = 1e-12);
        }
    }

    #[test]
    fn exp6_matches_integrating_the_body_velocity() {
        // x' = x · exp(ν h), repeated: the limit of small steps of the constant body twist ν.
        let nu = Vector6::new(0.4, -0.1, 0.3, 0.7, -0.2, 0.5);
        let n = 20_000;
        let h = 1.0 / f64::from(n);
        let mut x = Se3::identity();
        for _ in 0..n {
            let wx = skew(&nu.fixed_rows::<3>(3).into_owned());
            let step = Se3 {
                rotation: *Rotation3::from_scaled_axis(nu.fixed_rows::<3>(3) * h).matrix(),
                translation: (Matrix3::identity() + wx * (h / 2.0)) * nu.fixed_rows::<3>(0) * h,
            };
            x = x.compose(&step);
        }
        let e = exp6(&nu);
        assert_relative_eq!(x.rotation, e.rotation, epsilon = 1e-9);
        assert_relative_eq!(x.translation, e.translation, epsilon = 1e-8);
    }

    #[test]
    fn actions_match_their_matrices_and_invert() {
        let (m, v, f) = sample();
        assert_relative_eq!(m.act_motion(&v), m.motion_matrix() * v, epsilon = 1e-12);
        assert_relative_eq!(m.act_force(&f), m.force_matrix() * f, epsilon = 1e-12);
        assert_relative_eq!(m.act_inv_motion(&m.act_motion(&v)), v, epsilon = 1e-12);
        assert_relative_eq!(
            m.compose(&m.inverse()).translation,
            Vector3::zeros(),
            epsilon = 1e-12
        );
        // Power is frame independent: (X f)ᵀ (X v) = fᵀ v.
        assert_relative_eq!(
            m.act_force(&f).dot(&m.act_motion(&v)),
            f.dot(&v),
            epsilon = 1e-12
        );
    }

    #[test]
    fn inertia_matrix_and_transform_agree() {
        let (m, v, _) = sample();
        let i = Inertia {
            mass: 2.5,
            com: Vector3::new(0.1, 0.05, -0.2),
            rotational: Matrix3::new(0.3, 0.01, 0.02, 0.01, 0.4, -0.03, 0.02, -0.03, 0.2),
        };
        assert_relative_eq!(i.mul_motion(&v), i.matrix() * v, epsilon = 1e-12);
        // I_a = X_f I_b X_f^T.
        let ia = i.transformed(&m).matrix();
        let xf = m.force_matrix();
        assert_relative_eq!(ia, xf * i.matrix() * xf.transpose(), epsilon = 1e-12);
        // Adding two halves gives the whole.
        let half = Inertia { mass: 1.25, ..i };
        let moved = Inertia {
            com: i.com + Vector3::new(0.2, 0.0, 0.0),
            ..half
        };
        let sum = half.add(&moved);
        assert_relative_eq!(
            sum.matrix(),
            half.matrix() + moved.matrix(),
            epsilon = 1e-12
        );
    }
}
