//! The interior-point method of [`crate::ipm`] specialised to the support dual of a stance
//! without limits or CoM bounds: six unknowns (y_f, y_m), the two rows of c's stationarity and
//! one three-dimensional cone per contact point, in fixed-size arithmetic.
//!
//! Same iteration as the general solver (Nesterov–Todd scaling, Mehrotra's predictor-corrector
//! from the cones' centres, up to three refinement rounds on the full system once μ < 1e-5, the
//! best iterate kept), so it reaches the same answers; what changes is the cost of a pass: the
//! reduced matrix is a 6 × 6 sum of rank-3 terms and the equality rows a 2 × 2 Schur complement,
//! with no index lists, no dynamic sizes and no dispatch per cone. The caller certifies the
//! answer as it does the general solver's.

#![allow(clippy::many_single_char_names)] // the textbook's s, z, w, v, λ

use nalgebra::{Matrix2, Matrix2x6, Matrix3x6, Matrix6, Vector2, Vector3, Vector6};

use crate::ipm::{ops, Cone, Options, Problem, Solution};

fn jv(u: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(u.x, -u.y, -u.z)
}

/// The Nesterov–Todd scaling of one cone: W = β (2 v vᵀ − J).
#[derive(Clone, Copy, Default)]
struct Scaling {
    v: Vector3<f64>,
    beta: f64,
}

impl Scaling {
    /// From (s, z) strictly inside the cone; `None` otherwise.
    fn new(s: &Vector3<f64>, z: &Vector3<f64>) -> Option<Self> {
        let mut v = Vector3::zeros();
        let beta = ops::soc_scaling(s.as_slice(), z.as_slice(), v.as_mut_slice())?;
        Some(Self { v, beta })
    }

    fn w(&self, u: &Vector3<f64>) -> Vector3<f64> {
        (self.v * (2.0 * self.v.dot(u)) - jv(u)) * self.beta
    }

    fn winv(&self, u: &Vector3<f64>) -> Vector3<f64> {
        let jvv = jv(&self.v);
        (jvv * (2.0 * jvv.dot(u)) - jv(u)) / self.beta
    }

    /// W⁻¹ G for a 3 × 6 block, column by column at once.
    fn winv_block(&self, g: &Matrix3x6<f64>) -> Matrix3x6<f64> {
        let jvv = jv(&self.v);
        let vjg = jvv.transpose() * g; // 1 × 6
        let mut out = jvv * vjg * 2.0;
        // − J G: the first row subtracted, the others added.
        for c in 0..6 {
            out[(0, c)] -= g[(0, c)];
            out[(1, c)] += g[(1, c)];
            out[(2, c)] += g[(2, c)];
        }
        out / self.beta
    }
}

/// λ ⋄ u: the solution q of λ ∘ q = u.
fn divide(l: &Vector3<f64>, u: &Vector3<f64>) -> Vector3<f64> {
    let mut q = Vector3::zeros();
    ops::soc_divide(l.as_slice(), u.as_slice(), q.as_mut_slice());
    q
}

/// u ∘ v.
fn jordan(u: &Vector3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(u.dot(v), u.x * v.y + v.x * u.y, u.x * v.z + v.x * u.z)
}

/// The largest α ≤ `cap` keeping u + α du in the cone (u inside).
fn max_step(u: &Vector3<f64>, du: &Vector3<f64>, cap: f64) -> f64 {
    cap.min(ops::soc_step(u.as_slice(), du.as_slice())).max(0.0)
}

/// Solves per direction once refinement is on: the first and up to this many minus one
/// refinements.
const ROUNDS: usize = 4;

fn amax6(v: &Vector6<f64>) -> f64 {
    v.amax()
}

/// The specialised solver's data and buffers for one stance.
pub(crate) struct Ipm6 {
    g: Vec<Matrix3x6<f64>>,
    h: Vec<Vector3<f64>>,
    a: Matrix2x6<f64>,
    c: Vector6<f64>,
    x: Vector6<f64>,
    y: Vector2<f64>,
    s: Vec<Vector3<f64>>,
    z: Vec<Vector3<f64>>,
    scaling: Vec<Scaling>,
    lambda: Vec<Vector3<f64>>,
    rc: Vec<Vector3<f64>>,
    t3: Vec<Vector3<f64>>,
    dz: Vec<Vector3<f64>>,
    ds: Vec<Vector3<f64>>,
    bz: Vec<Vector3<f64>>,
    bs: Vec<Vector3<f64>>,
    t2: Vec<Vector3<f64>>,
    /// Cholesky factors: L of H (lower), and of S = A H⁻¹ Aᵀ.
    l: Matrix6<f64>,
    ls: Matrix2<f64>,
    /// H⁻¹ Aᵀ.
    hia: nalgebra::Matrix6x2<f64>,
    best: Solution,
    out: Solution,
}

/// In-place Cholesky of a small symmetric matrix's lower part; false if not positive definite.
/// (nalgebra's `Cholesky` on these fixed sizes made a whole two-feet polygon 147 → 175 µs in
/// `cargo bench`, so this one is kept.)
fn cholesky<const N: usize>(m: &mut nalgebra::SMatrix<f64, N, N>) -> bool {
    for j in 0..N {
        let mut d = m[(j, j)];
        for k in 0..j {
            d -= m[(j, k)] * m[(j, k)];
        }
        if !(d > 0.0) {
            return false;
        }
        let d = d.sqrt();
        m[(j, j)] = d;
        for i in j + 1..N {
            let mut v = m[(i, j)];
            for k in 0..j {
                v -= m[(i, k)] * m[(j, k)];
            }
            m[(i, j)] = v / d;
        }
    }
    true
}

fn cholesky_solve<const N: usize>(
    l: &nalgebra::SMatrix<f64, N, N>,
    b: &nalgebra::SVector<f64, N>,
) -> nalgebra::SVector<f64, N> {
    let mut x = *b;
    for i in 0..N {
        let mut v = x[i];
        for k in 0..i {
            v -= l[(i, k)] * x[k];
        }
        x[i] = v / l[(i, i)];
    }
    for i in (0..N).rev() {
        let mut v = x[i];
        for k in i + 1..N {
            v -= l[(k, i)] * x[k];
        }
        x[i] = v / l[(i, i)];
    }
    x
}

impl Ipm6 {
    /// The specialised solver for `problem` if it has its shape (6 unknowns, 2 equality rows,
    /// only three-dimensional second-order cones), else `None`.
    pub(crate) fn new(problem: &Problem) -> Option<Self> {
        let (n, p, m) = (problem.c.len(), problem.b.len(), problem.h.len());
        if n != 6 || p != 2 || problem.cones.iter().any(|c| *c != Cone::Soc(3)) {
            return None;
        }
        let k = problem.cones.len();
        if m != 3 * k || k == 0 {
            return None;
        }
        let g = (0..k)
            .map(|i| Matrix3x6::from_fn(|r, c| problem.g[(3 * i + r, c)]))
            .collect();
        let h = (0..k)
            .map(|i| Vector3::new(problem.h[3 * i], problem.h[3 * i + 1], problem.h[3 * i + 2]))
            .collect();
        let zero3 = vec![Vector3::zeros(); k];
        let solution = || Solution {
            x: nalgebra::DVector::zeros(6),
            y: nalgebra::DVector::zeros(2),
            z: nalgebra::DVector::zeros(m),
            s: nalgebra::DVector::zeros(m),
            iterations: 0,
        };
        Some(Self {
            g,
            h,
            a: Matrix2x6::from_fn(|r, c| problem.a[(r, c)]),
            c: Vector6::from_fn(|i, _| problem.c[i]),
            x: Vector6::zeros(),
            y: Vector2::zeros(),
            s: zero3.clone(),
            z: zero3.clone(),
            scaling: vec![Scaling::default(); k],
            lambda: zero3.clone(),
            rc: zero3.clone(),
            t3: zero3.clone(),
            dz: zero3.clone(),
            ds: zero3.clone(),
            bz: zero3.clone(),
            bs: zero3.clone(),
            t2: zero3,
            l: Matrix6::zeros(),
            ls: Matrix2::zeros(),
            hia: nalgebra::Matrix6x2::zeros(),
            best: solution(),
            out: solution(),
        })
    }

    fn store(&self, to: &mut Solution, iterations: usize) {
        to.x.copy_from_slice(self.x.as_slice());
        to.y.copy_from_slice(self.y.as_slice());
        for (i, (s, z)) in self.s.iter().zip(&self.z).enumerate() {
            to.s.fixed_rows_mut::<3>(3 * i).copy_from(s);
            to.z.fixed_rows_mut::<3>(3 * i).copy_from(z);
        }
        to.iterations = iterations;
    }

    /// Solves the problem given to [`Ipm6::new`] with equality right-hand side `b` (the only
    /// data that changes between directions); as [`crate::ipm::Ipm::solve`].
    pub(crate) fn solve(&mut self, b: &Vector2<f64>, opt: &Options) -> Option<&Solution> {
        let k = self.g.len();
        #[allow(clippy::cast_precision_loss)]
        let degree = k as f64;
        let mut best_measure = f64::INFINITY;
        self.x = Vector6::zeros();
        self.y = Vector2::zeros();
        for i in 0..k {
            self.s[i] = Vector3::x();
            self.z[i] = Vector3::x();
        }
        for it in 0..opt.max_iterations {
            let mut rd = self.c + self.a.transpose() * self.y;
            for (g, z) in self.g.iter().zip(&self.z) {
                rd += g.transpose() * z;
            }
            let rp = self.a * self.x - b;
            let mut feas = amax6(&rd).max(rp.amax());
            let mut gap = 0.0;
            for i in 0..k {
                self.rc[i] = self.g[i] * self.x + self.s[i] - self.h[i];
                feas = feas.max(self.rc[i].amax());
                gap += self.s[i].dot(&self.z[i]);
            }
            if !(gap.is_finite() && feas.is_finite()) {
                break;
            }
            if feas <= opt.feasibility && gap <= opt.gap {
                let mut out = std::mem::take(&mut self.out);
                self.store(&mut out, it);
                self.out = out;
                return Some(&self.out);
            }
            let measure = (feas / opt.feasibility).max(gap / opt.gap);
            if measure < best_measure {
                best_measure = measure;
                let mut best = std::mem::take(&mut self.best);
                self.store(&mut best, it);
                self.best = best;
            }
            let mu = gap / degree;
            let refine = mu < 1e-5;
            // Scaling, H = Σ (W⁻¹G)ᵀ(W⁻¹G) and the factors.
            let mut hm = Matrix6::zeros();
            let mut inside = true;
            for i in 0..k {
                let Some(w) = Scaling::new(&self.s[i], &self.z[i]) else {
                    inside = false;
                    break;
                };
                self.scaling[i] = w;
                self.lambda[i] = w.w(&self.z[i]);
                let wg = w.winv_block(&self.g[i]);
                hm += wg.transpose() * wg;
            }
            if !inside || !self.factor(hm) {
                break;
            }
            // Predictor: d_s = λ ∘ λ.
            for i in 0..k {
                self.t3[i] = jordan(&self.lambda[i], &self.lambda[i]);
            }
            let Some((dx, dy)) = self.direction(&rd, &rp, refine) else {
                break;
            };
            let mut alpha = 1.0f64;
            for i in 0..k {
                alpha = max_step(&self.s[i], &self.ds[i], alpha);
                alpha = max_step(&self.z[i], &self.dz[i], alpha);
            }
            let after: f64 = (0..k)
                .map(|i| (self.s[i] + self.ds[i] * alpha).dot(&(self.z[i] + self.dz[i] * alpha)))
                .sum();
            let sigma = (after / gap).clamp(0.0, 1.0).powi(3);
            // Corrector: d_s = λ∘λ + (W⁻¹Δs_a) ∘ (W Δz_a) − σ μ e.
            for i in 0..k {
                let w = &self.scaling[i];
                let mut t = jordan(&w.winv(&self.ds[i]), &w.w(&self.dz[i]))
                    + jordan(&self.lambda[i], &self.lambda[i]);
                t.x -= sigma * mu;
                self.t3[i] = t;
            }
            let _ = (dx, dy);
            let Some((dx, dy)) = self.direction(&rd, &rp, refine) else {
                break;
            };
            let mut step = f64::INFINITY;
            for i in 0..k {
                step = max_step(&self.s[i], &self.ds[i], step);
                step = max_step(&self.z[i], &self.dz[i], step);
            }
            let alpha = (0.995 * step).min(1.0);
            if !(alpha > 0.0) {
                break;
            }
            self.x += dx * alpha;
            self.y += dy * alpha;
            for i in 0..k {
                self.s[i] += self.ds[i] * alpha;
                self.z[i] += self.dz[i] * alpha;
            }
        }
        (best_measure <= 10.0).then_some(&self.best)
    }

    /// Factors H (regularised per diagonal entry as the general solver does) and the Schur
    /// complement of the equality rows on it.
    fn factor(&mut self, mut hm: Matrix6<f64>) -> bool {
        let scale = (0..6).map(|i| hm[(i, i)]).fold(0.0, f64::max);
        for i in 0..6 {
            let d = hm[(i, i)];
            hm[(i, i)] += 1e-14 * d + 1e-20 * scale + f64::MIN_POSITIVE;
        }
        if !cholesky(&mut hm) {
            return false;
        }
        self.l = hm;
        for r in 0..2 {
            let col = cholesky_solve(&self.l, &self.a.row(r).transpose());
            self.hia.set_column(r, &col);
        }
        let mut s = self.a * self.hia;
        if !cholesky(&mut s) {
            return false;
        }
        self.ls = s;
        true
    }

    /// Solves [H Aᵀ; A 0] [x; y] = [r1; r2].
    fn kkt(&self, r1: &Vector6<f64>, r2: &Vector2<f64>) -> (Vector6<f64>, Vector2<f64>) {
        let t = cholesky_solve(&self.l, r1);
        let y = cholesky_solve(&self.ls, &(self.a * t - r2));
        (t - self.hia * y, y)
    }

    /// The direction for the complementarity target in `t3` (as the general solver's
    /// `direction`): Δx, Δy returned, Δz, Δs into `dz`, `ds`.
    fn direction(
        &mut self,
        rd: &Vector6<f64>,
        rp: &Vector2<f64>,
        refine: bool,
    ) -> Option<(Vector6<f64>, Vector2<f64>)> {
        let k = self.g.len();
        let mut bx = -rd;
        let mut by = -rp;
        let mut size = amax6(&bx).max(by.amax());
        for i in 0..k {
            self.bz[i] = -self.rc[i];
            self.bs[i] = -divide(&self.lambda[i], &self.t3[i]);
            size = size.max(self.bz[i].amax()).max(self.bs[i].amax());
        }
        let size = 1.0 + size;
        let (mut dx, mut dy) = (Vector6::zeros(), Vector2::zeros());
        for i in 0..k {
            self.dz[i] = Vector3::zeros();
            self.ds[i] = Vector3::zeros();
        }
        for round in 0..if refine { ROUNDS } else { 1 } {
            if round > 0 {
                // Residuals of the full system at the current direction.
                bx = -rd - self.a.transpose() * dy;
                for (g, dz) in self.g.iter().zip(&self.dz) {
                    bx -= g.transpose() * dz;
                }
                by = -rp - self.a * dx;
                let mut residual = amax6(&bx).max(by.amax());
                for i in 0..k {
                    let w = &self.scaling[i];
                    self.bz[i] = -self.rc[i] - self.g[i] * dx - self.ds[i];
                    self.bs[i] = -divide(&self.lambda[i], &self.t3[i])
                        - w.winv(&self.ds[i])
                        - w.w(&self.dz[i]);
                    residual = residual.max(self.bz[i].amax()).max(self.bs[i].amax());
                }
                if residual <= 1e-15 * size {
                    break;
                }
            }
            // G Δx − W² Δz = bz − W bs =: r3; (Gᵀ W⁻² G) Δx + Aᵀ Δy = bx + Gᵀ W⁻² r3.
            let mut top = bx;
            for i in 0..k {
                let w = &self.scaling[i];
                self.t2[i] = self.bz[i] - w.w(&self.bs[i]);
                top += self.g[i].transpose() * w.winv(&w.winv(&self.t2[i]));
            }
            let (cx, cy) = self.kkt(&top, &by);
            for i in 0..k {
                let w = &self.scaling[i];
                let gdx = self.g[i] * cx;
                self.dz[i] += w.winv(&w.winv(&(gdx - self.t2[i])));
                self.ds[i] += self.bz[i] - gdx;
            }
            dx += cx;
            dy += cy;
        }
        let finite = dx.iter().chain(dy.iter()).all(|x| x.is_finite())
            && self.dz.iter().all(|v| v.iter().all(|x| x.is_finite()));
        finite.then_some((dx, dy))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scaling_identities_hold_for_one_cone() {
        let s = Vector3::new(2.0, 0.5, -0.3);
        let z = Vector3::new(1.5, -0.2, 0.9);
        let w = Scaling::new(&s, &z).unwrap();
        // W z = λ = W⁻¹ s, and W⁻¹ G is W⁻¹ applied to each column.
        assert!((w.w(&z) - w.winv(&s)).amax() < 1e-12);
        let g = Matrix3x6::from_fn(|r, c| (r * 6 + c) as f64 * 0.1 - 0.7);
        let wg = w.winv_block(&g);
        for c in 0..6 {
            assert!((wg.column(c) - w.winv(&g.column(c).into_owned())).amax() < 1e-12);
        }
        let l = w.w(&z);
        let u = Vector3::new(0.3, -1.0, 2.0);
        assert!((jordan(&l, &divide(&l, &u)) - u).amax() < 1e-12);
    }
}
