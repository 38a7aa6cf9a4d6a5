//! Friction-cone generators.
//!
//! Convention: for a unit normal n, (t₁, t₂) = [`geom::tangent_basis`]`(n)`. Generator j of k is
//! gⱼ = normalise(n + μ (cos θⱼ t₁ + sin θⱼ t₂)), θⱼ = 2π j / k: its edges lie on the exact
//! cone, so the pyramid is inscribed (every generated force satisfies ‖f_t‖ ≤ μ f_n).

use geom::Vector3;

/// The `k` unit generators of the cone of friction `mu` about the unit normal `n`, written into
/// `out` (cleared first).
pub fn cone_generators(n: &Vector3<f64>, mu: f64, k: usize, out: &mut Vec<Vector3<f64>>) {
    out.clear();
    let (t1, t2) = geom::tangent_basis(n);
    for j in 0..k {
        #[allow(clippy::cast_precision_loss)]
        let theta = std::f64::consts::TAU * j as f64 / k as f64;
        out.push((n + (t1 * theta.cos() + t2 * theta.sin()) * mu).normalize());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn generators_lie_on_the_cone() {
        let mut g = Vec::new();
        for n in [
            Vector3::z(),
            Vector3::x(),
            Vector3::new(0.3, -0.2, 0.9).normalize(),
        ] {
            for mu in [0.0, 0.5, 1.2] {
                cone_generators(&n, mu, 6, &mut g);
                assert_eq!(g.len(), 6);
                for v in &g {
                    let fn_ = v.dot(&n);
                    let ft = (v - n * fn_).norm();
                    assert!((ft - mu * fn_).abs() < 1e-12 && (v.norm() - 1.0).abs() < 1e-12);
                }
                // They surround the normal: their sum is along it.
                let s: Vector3<f64> = g.iter().sum();
                assert!((s - n * s.dot(&n)).norm() < 1e-12);
            }
        }
    }
}
