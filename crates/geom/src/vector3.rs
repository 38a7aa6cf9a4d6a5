//! Small 3D helpers shared by every crate: the skew matrix of a cross product and the tangent
//! basis of a contact normal. Written once here, so the polygon's cones and the controller's
//! generators agree on one convention.

use nalgebra::{Matrix3, Vector3};

/// Skew matrix `[p]×`, with `[p]× x = p × x` for every `x`.
#[must_use]
pub fn skew(p: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -p.z, p.y, p.z, 0.0, -p.x, -p.y, p.x, 0.0)
}

/// Orthonormal tangents `(t₁, t₂)` of the unit normal `n`, with `(t₁, t₂, n)` right-handed.
///
/// Convention: `t₁ = normalise(e × n)` with `e` the world x axis, or the world y axis when `n`
/// is nearly along x (`|n · x| > 0.99`); `t₂ = n × t₁`. For `n = z` this gives `t₁ = -y`,
/// `t₂ = x`. `n` must have unit length (not checked; the result is then orthonormal to 1e-15).
#[must_use]
pub fn tangent_basis(n: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let e = if n.x.abs() > 0.99 {
        Vector3::y()
    } else {
        Vector3::x()
    };
    let t1 = e.cross(n).normalize();
    let t2 = n.cross(&t1);
    (t1, t2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn skew_gives_the_cross_product() {
        let p = Vector3::new(0.3, -1.2, 2.5);
        let x = Vector3::new(-0.7, 0.4, 1.1);
        assert!((skew(&p) * x - p.cross(&x)).norm() < 1e-15);
        assert!((skew(&p) + skew(&p).transpose()).norm() == 0.0);
    }

    #[test]
    fn tangent_bases_are_orthonormal_and_right_handed() {
        for n in [
            Vector3::z(),
            Vector3::x(),
            -Vector3::x(),
            Vector3::y(),
            Vector3::new(0.995, 0.0, 0.0998).normalize(),
            Vector3::new(0.3, -0.2, 0.9).normalize(),
        ] {
            let (t1, t2) = tangent_basis(&n);
            assert!((t1.norm() - 1.0).abs() < 1e-15 && (t2.norm() - 1.0).abs() < 1e-15);
            assert!(
                t1.dot(&n).abs() < 1e-15 && t2.dot(&n).abs() < 1e-15 && t1.dot(&t2).abs() < 1e-15
            );
            assert!((t1.cross(&t2) - n).norm() < 1e-15);
        }
        let (t1, t2) = tangent_basis(&Vector3::z());
        assert!((t1 + Vector3::y()).norm() < 1e-15 && (t2 - Vector3::x()).norm() < 1e-15);
    }
}
