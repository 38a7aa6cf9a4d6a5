//! A dense primal-dual interior-point method for small cone programs
//!
//!   min cᵀx   s.t.   A x = b,   G x + s = h,   s ∈ K,
//!
//! K a product of non-negative orthants and second-order cones Q = {u₀ ≥ ‖u₁‖}: Nesterov–Todd
//! scaling and Mehrotra's predictor-corrector, as in CVXOPT's cone solvers (Vandenberghe, "The
//! CVXOPT linear and quadratic cone program solvers", 2010), from an infeasible start. Built for
//! problems of a few to a few tens of unknowns (the support problem's dual), all buffers held
//! by the solver; G is kept by blocks (a cone's rows over the columns they touch). The KKT system
//! [H Aᵀ; A 0], H = Gᵀ W⁻² G, is solved by eliminating the caller's column groups block by block,
//! a Cholesky factor of the remaining core and the Schur complement of A on it, then refined
//! once on the full system's residual near the end.
//!
//! The answer carries the multipliers z of the cone rows (z ∈ K): for the support problem they
//! are the contact forces, which the caller checks (a certificate) rather than trusting the
//! iteration's own stopping test.

// Dense linear algebra over several arrays at once reads as the textbook's indexed loops.
#![allow(clippy::needless_range_loop)]

use nalgebra::{DMatrix, DVector};

/// One cone of K, by its dimension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Cone {
    /// u ≥ 0, entry-wise.
    Nonneg(usize),
    /// u₀ ≥ ‖u₁..‖.
    Soc(usize),
}

impl Cone {
    pub(crate) fn dim(self) -> usize {
        match self {
            Cone::Nonneg(n) | Cone::Soc(n) => n,
        }
    }
    /// Degree: 1 per orthant entry, 1 per second-order cone.
    pub(crate) fn degree(self) -> usize {
        match self {
            Cone::Nonneg(n) => n,
            Cone::Soc(_) => 1,
        }
    }
}

/// A cone program's data (dense).
#[derive(Debug, Clone)]
pub(crate) struct Problem {
    pub(crate) c: DVector<f64>,
    pub(crate) a: DMatrix<f64>,
    pub(crate) b: DVector<f64>,
    pub(crate) g: DMatrix<f64>,
    pub(crate) h: DVector<f64>,
    pub(crate) cones: Vec<Cone>,
    /// Column ranges (first, count) that may be eliminated block by block: each shares no row
    /// of G with another and appears in no row of A. Checked by [`Ipm::new`], which ignores the
    /// ones that do not qualify.
    pub(crate) groups: Vec<(usize, usize)>,
}

/// Refinement rounds on the full system once μ is below this.
pub(crate) const REFINE_BELOW: f64 = 1e-5;

/// Stopping tolerances and limits.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Options {
    /// Residuals of A x = b, G x + s = h and c + Aᵀy + Gᵀz = 0 (∞-norm).
    pub(crate) feasibility: f64,
    /// sᵀz.
    pub(crate) gap: f64,
    pub(crate) max_iterations: usize,
}

/// A solved program: x, the equality multipliers y, the cone multipliers z and slacks s.
#[derive(Debug, Clone, Default)]
pub(crate) struct Solution {
    pub(crate) x: DVector<f64>,
    pub(crate) y: DVector<f64>,
    pub(crate) z: DVector<f64>,
    pub(crate) s: DVector<f64>,
    pub(crate) iterations: usize,
}

/// Cone-wise operations on vectors of length m, for the cones `cones` laid end to end.
pub(crate) mod ops {
    use super::Cone;

    /// uᵀ J u = u₀² − ‖u₁‖², as (u₀ − ‖u₁‖)(u₀ + ‖u₁‖) to keep its digits near the boundary.
    pub(crate) fn dot_j(u: &[f64]) -> f64 {
        let tail = u[1..].iter().map(|x| x * x).sum::<f64>().sqrt();
        (u[0] - tail) * (u[0] + tail)
    }

    /// The Nesterov–Todd scaling at (s, z): per orthant entry w = √(s/z); per second-order cone
    /// the v of W = β (2 v vᵀ − J) into `w` and β into `beta` (one per cone); λ = W z. False
    /// when a point is not inside its cone.
    pub(crate) fn scale(
        cones: &[Cone],
        s: &[f64],
        z: &[f64],
        w: &mut [f64],
        beta: &mut [f64],
        lambda: &mut [f64],
    ) -> bool {
        let mut o = 0;
        for (k, &cone) in cones.iter().enumerate() {
            let d = cone.dim();
            match cone {
                Cone::Nonneg(_) => {
                    for i in o..o + d {
                        if !(s[i] > 0.0 && z[i] > 0.0) {
                            return false;
                        }
                        w[i] = (s[i] / z[i]).sqrt();
                        lambda[i] = (s[i] * z[i]).sqrt();
                    }
                    beta[k] = 1.0;
                }
                Cone::Soc(_) => {
                    let (s, z) = (&s[o..o + d], &z[o..o + d]);
                    let Some(b) = soc_scaling(s, z, &mut w[o..o + d]) else {
                        return false;
                    };
                    beta[k] = b;
                    let l = &mut lambda[o..o + d];
                    l.copy_from_slice(z);
                    w_soc(&w[o..o + d], b, l);
                }
            }
            o += d;
        }
        true
    }

    /// The Nesterov–Todd scaling of one second-order cone at (s, z): the v of W = β (2 v vᵀ − J)
    /// into `v`, and β; `None` when s or z is not inside the cone.
    pub(crate) fn soc_scaling(s: &[f64], z: &[f64], v: &mut [f64]) -> Option<f64> {
        let (sj, zj) = (dot_j(s), dot_j(z));
        if !(s[0] > 0.0 && z[0] > 0.0 && sj > 0.0 && zj > 0.0) {
            return None;
        }
        let (sn, zn) = (sj.sqrt(), zj.sqrt());
        // s̄ = s/√(sᵀJs), z̄ = z/√(zᵀJz), γ = √((1 + z̄ᵀs̄)/2), w̄ = (s̄ + J z̄)/(2γ),
        // v = (w̄ + e)/√(2 (w̄₀ + 1)).
        let dot: f64 = s.iter().zip(z).map(|(a, c)| a * c).sum::<f64>() / (sn * zn);
        let gamma = f64::midpoint(1.0, dot).sqrt();
        for i in 0..v.len() {
            let jz = if i == 0 { z[0] } else { -z[i] };
            v[i] = (s[i] / sn + jz / zn) / (2.0 * gamma);
        }
        let norm = (2.0 * (v[0] + 1.0)).sqrt();
        v[0] += 1.0;
        for x in v.iter_mut() {
            *x /= norm;
        }
        Some((sn / zn).sqrt())
    }

    /// λ ⋄ v for one second-order cone: the solution q of λ ∘ q = v, into `out`.
    pub(crate) fn soc_divide(l: &[f64], v: &[f64], out: &mut [f64]) {
        let det = dot_j(l);
        let l1v1: f64 = l[1..].iter().zip(&v[1..]).map(|(a, b)| a * b).sum();
        out[0] = (l[0] * v[0] - l1v1) / det;
        for i in 1..l.len() {
            out[i] = -l[i] * v[0] / det + v[i] / l[0] + l[i] * l1v1 / (l[0] * det);
        }
    }

    /// The largest α > 0 keeping u + α du in one second-order cone (u inside), ∞ if any.
    pub(crate) fn soc_step(u: &[f64], du: &[f64]) -> f64 {
        // (u + α du)ᵀ J (u + α du) = a α² + 2 b α + c ≥ 0 with u₀ + α du₀ ≥ 0.
        let a = dot_j(du);
        let b = u[0] * du[0] - u[1..].iter().zip(&du[1..]).map(|(x, y)| x * y).sum::<f64>();
        let c = dot_j(u).max(0.0);
        let mut root = f64::INFINITY;
        if a.abs() <= 1e-300 {
            if b < 0.0 {
                root = -c / (2.0 * b);
            }
        } else {
            let disc = b * b - a * c;
            if disc >= 0.0 {
                let sq = disc.sqrt();
                for r in [(-b - sq) / a, (-b + sq) / a] {
                    if r > 0.0 {
                        root = root.min(r);
                    }
                }
            }
        }
        if du[0] < 0.0 {
            root = root.min(-u[0] / du[0]);
        }
        root
    }

    /// u ← W u for one second-order cone: β (2 v (vᵀu) − J u).
    fn w_soc(v: &[f64], beta: f64, u: &mut [f64]) {
        let vu: f64 = v.iter().zip(u.iter()).map(|(a, b)| a * b).sum();
        for i in 0..v.len() {
            let ju = if i == 0 { u[0] } else { -u[i] };
            u[i] = beta * (2.0 * v[i] * vu - ju);
        }
    }

    /// u ← W⁻¹ u for one second-order cone: (2 J v (vᵀ J u) − J u) / β.
    fn winv_soc(v: &[f64], beta: f64, u: &mut [f64]) {
        let vju = v[0] * u[0] - v[1..].iter().zip(&u[1..]).map(|(a, b)| a * b).sum::<f64>();
        for i in 0..v.len() {
            let (jv, ju) = if i == 0 { (v[0], u[0]) } else { (-v[i], -u[i]) };
            u[i] = (2.0 * jv * vju - ju) / beta;
        }
    }

    /// u ← W u (`inverse`: W⁻¹ u), cone by cone; W is symmetric in every cone.
    pub(crate) fn apply(cones: &[Cone], w: &[f64], beta: &[f64], inverse: bool, u: &mut [f64]) {
        let mut o = 0;
        for (k, &cone) in cones.iter().enumerate() {
            let d = cone.dim();
            match cone {
                Cone::Nonneg(_) => {
                    for i in o..o + d {
                        if inverse {
                            u[i] /= w[i];
                        } else {
                            u[i] *= w[i];
                        }
                    }
                }
                Cone::Soc(_) => {
                    if inverse {
                        winv_soc(&w[o..o + d], beta[k], &mut u[o..o + d]);
                    } else {
                        w_soc(&w[o..o + d], beta[k], &mut u[o..o + d]);
                    }
                }
            }
            o += d;
        }
    }

    /// out = λ ⋄ u, the solution of λ ∘ out = u.
    pub(crate) fn divide(cones: &[Cone], lambda: &[f64], u: &[f64], out: &mut [f64]) {
        let mut o = 0;
        for &cone in cones {
            let d = cone.dim();
            match cone {
                Cone::Nonneg(_) => {
                    for i in o..o + d {
                        out[i] = u[i] / lambda[i];
                    }
                }
                Cone::Soc(_) => {
                    soc_divide(&lambda[o..o + d], &u[o..o + d], &mut out[o..o + d]);
                }
            }
            o += d;
        }
    }

    /// out = u ∘ v.
    pub(crate) fn jordan(cones: &[Cone], u: &[f64], v: &[f64], out: &mut [f64]) {
        let mut o = 0;
        for &cone in cones {
            let d = cone.dim();
            match cone {
                Cone::Nonneg(_) => {
                    for i in o..o + d {
                        out[i] = u[i] * v[i];
                    }
                }
                Cone::Soc(_) => {
                    let dot: f64 = (o..o + d).map(|i| u[i] * v[i]).sum();
                    for i in o + 1..o + d {
                        out[i] = u[o] * v[i] + v[o] * u[i];
                    }
                    out[o] = dot;
                }
            }
            o += d;
        }
    }

    /// u ← u + a e (e the cones' identity).
    pub(crate) fn add_identity(cones: &[Cone], a: f64, u: &mut [f64]) {
        let mut o = 0;
        for &cone in cones {
            let d = cone.dim();
            match cone {
                Cone::Nonneg(_) => u[o..o + d].iter_mut().for_each(|x| *x += a),
                Cone::Soc(_) => u[o] += a,
            }
            o += d;
        }
    }

    /// The largest α ≤ `cap` keeping u + α du in the cones (u inside).
    pub(crate) fn max_step(cones: &[Cone], u: &[f64], du: &[f64], cap: f64) -> f64 {
        let mut alpha = cap;
        let mut o = 0;
        for &cone in cones {
            let d = cone.dim();
            match cone {
                Cone::Nonneg(_) => {
                    for i in o..o + d {
                        if du[i] < 0.0 {
                            alpha = alpha.min(-u[i] / du[i]);
                        }
                    }
                }
                Cone::Soc(_) => {
                    alpha = alpha.min(soc_step(&u[o..o + d], &du[o..o + d]));
                }
            }
            o += d;
        }
        alpha.max(0.0)
    }
}

/// Rows `row .. row + dim` of `problem`'s G (one cone's) over the columns they touch: those
/// columns, ascending, and the rows' entries there (dim × columns, row-major).
pub(crate) fn cone_rows(problem: &Problem, row: usize, dim: usize) -> (Vec<usize>, Vec<f64>) {
    let cols: Vec<usize> = (0..problem.c.len())
        .filter(|&c| (row..row + dim).any(|r| problem.g[(r, c)] != 0.0))
        .collect();
    let mut g = Vec::with_capacity(dim * cols.len());
    for r in row..row + dim {
        g.extend(cols.iter().map(|&c| problem.g[(r, c)]));
    }
    (cols, g)
}

/// The groups of `problem` that [`Factor`] can eliminate: no column in A, no block of G (by the
/// columns each touches, `block_cols`) touching another group, at most 16 columns.
pub(crate) fn eliminable_groups(problem: &Problem, block_cols: &[&[usize]]) -> Vec<(usize, usize)> {
    let (n, p) = (problem.c.len(), problem.b.len());
    let group_of = |c: usize| {
        problem
            .groups
            .iter()
            .position(|&(g0, dg)| (g0..g0 + dg).contains(&c))
    };
    problem
        .groups
        .iter()
        .enumerate()
        .filter(|&(k, &(g0, dg))| {
            dg <= 16
                && g0 + dg <= n
                && (g0..g0 + dg).all(|c| (0..p).all(|r| problem.a[(r, c)] == 0.0))
                && block_cols.iter().all(|cols| {
                    !cols.iter().any(|&c| group_of(c) == Some(k))
                        || cols.iter().all(|&c| group_of(c).is_none_or(|o| o == k))
                })
        })
        .map(|(_, g)| *g)
        .collect()
}

/// The reduced KKT system [H Aᵀ; A 0] by blocks. The columns of `groups` (each a range that
/// shares no row of G with another group and appears in no equality row: in the support dual, a
/// contact's limit multipliers) are eliminated group by group into the Schur complement on the
/// other, "core", columns; that core matrix and then A's Schur complement on it are factored by
/// Cholesky. Each diagonal entry is regularised by a relative 1e-14 of itself (and 1e-20 of the
/// largest), which the caller's refinement undoes: a regularisation relative to the largest entry
/// alone swamps the small ones once the scaling spans 1e±14 near the end.
pub(crate) struct Factor {
    n: usize,
    p: usize,
    /// H, row-major n × n, lower part filled by the caller.
    pub(crate) l: Vec<f64>,
    core: Vec<usize>,
    groups: Vec<(usize, usize)>,
    /// Core Schur complement (then its Cholesky factor), nc × nc.
    sc: Vec<f64>,
    /// Per group: Cholesky factor L of H_gg (dg × dg) and Y = L⁻¹ H_gc (dg × nc), so that the
    /// group's share of the core's Schur complement is YᵀY.
    gchol: Vec<Vec<f64>>,
    gy: Vec<Vec<f64>>,
    /// A on the core columns (p × nc), S⁻¹ A_coreᵀ (nc × p), Cholesky of A_core S⁻¹ A_coreᵀ.
    a_core: Vec<f64>,
    hia: Vec<f64>,
    s: Vec<f64>,
    t: Vec<f64>,
    u: Vec<f64>,
}

/// In-place Cholesky of the row-major n × n `m` (lower part); false if not positive definite.
pub(crate) fn cholesky(m: &mut [f64], n: usize) -> bool {
    for j in 0..n {
        let mut d = m[j * n + j];
        for k in 0..j {
            d -= m[j * n + k] * m[j * n + k];
        }
        if !(d > 0.0) {
            return false;
        }
        let d = d.sqrt();
        m[j * n + j] = d;
        for i in j + 1..n {
            let mut v = m[i * n + j];
            for k in 0..j {
                v -= m[i * n + k] * m[j * n + k];
            }
            m[i * n + j] = v / d;
        }
    }
    true
}

/// Solves L y = b in place (the first half of [`cholesky_solve`]).
fn forward(l: &[f64], n: usize, b: &mut [f64]) {
    for i in 0..n {
        let mut v = b[i];
        for k in 0..i {
            v -= l[i * n + k] * b[k];
        }
        b[i] = v / l[i * n + i];
    }
}

/// Solves Lᵀ x = y in place (the second half of [`cholesky_solve`]).
fn backward(l: &[f64], n: usize, b: &mut [f64]) {
    for i in (0..n).rev() {
        let mut v = b[i];
        for k in i + 1..n {
            v -= l[k * n + i] * b[k];
        }
        b[i] = v / l[i * n + i];
    }
}

/// Solves L Lᵀ x = b in place.
pub(crate) fn cholesky_solve(l: &[f64], n: usize, b: &mut [f64]) {
    for i in 0..n {
        let mut v = b[i];
        for k in 0..i {
            v -= l[i * n + k] * b[k];
        }
        b[i] = v / l[i * n + i];
    }
    for i in (0..n).rev() {
        let mut v = b[i];
        for k in i + 1..n {
            v -= l[k * n + i] * b[k];
        }
        b[i] = v / l[i * n + i];
    }
}

impl Factor {
    pub(crate) fn new(n: usize, p: usize, groups: &[(usize, usize)]) -> Self {
        let core: Vec<usize> = (0..n)
            .filter(|&c| !groups.iter().any(|&(g0, dg)| (g0..g0 + dg).contains(&c)))
            .collect();
        let nc = core.len();
        Self {
            n,
            p,
            l: vec![0.0; n * n],
            core,
            groups: groups.to_vec(),
            sc: vec![0.0; nc * nc],
            gchol: groups.iter().map(|&(_, dg)| vec![0.0; dg * dg]).collect(),
            gy: groups.iter().map(|&(_, dg)| vec![0.0; dg * nc]).collect(),
            a_core: vec![0.0; p * nc],
            hia: vec![0.0; nc * p],
            s: vec![0.0; p * p],
            t: vec![0.0; n.max(1)],
            u: vec![0.0; p],
        }
    }

    /// H[i][j] from the lower part.
    fn h(&self, i: usize, j: usize) -> f64 {
        let (a, b) = if i >= j { (i, j) } else { (j, i) };
        self.l[a * self.n + b]
    }

    /// Factors H (in `l` on entry, lower part, row-major) with A (p × n).
    pub(crate) fn factor(&mut self, a: &DMatrix<f64>) -> bool {
        let (n, p, nc) = (self.n, self.p, self.core.len());
        let scale = (0..n).map(|i| self.l[i * n + i]).fold(0.0, f64::max);
        for i in 0..n {
            let d = self.l[i * n + i];
            self.l[i * n + i] += 1e-14 * d + 1e-20 * scale + f64::MIN_POSITIVE;
        }
        for (r, &ci) in self.core.iter().enumerate() {
            for (c, &cj) in self.core.iter().enumerate() {
                self.sc[r * nc + c] = self.h(ci, cj);
            }
        }
        for k in 0..self.groups.len() {
            let (g0, dg) = self.groups[k];
            let mut chol = std::mem::take(&mut self.gchol[k]);
            let mut y = std::mem::take(&mut self.gy[k]);
            for r in 0..dg {
                for c in 0..dg {
                    chol[r * dg + c] = self.h(g0 + r, g0 + c);
                }
                for (c, &cj) in self.core.iter().enumerate() {
                    y[r * nc + c] = self.h(g0 + r, cj);
                }
            }
            let ok = cholesky(&mut chol, dg);
            if ok {
                // Y = L⁻¹ H_gc row by row (all columns at once), then S_core −= YᵀY (lower part,
                // one row of Y at a time).
                for r in 0..dg {
                    for q in 0..r {
                        let lrq = chol[r * dg + q];
                        if lrq != 0.0 {
                            let (done, rest) = y.split_at_mut(r * nc);
                            for (yr, yq) in rest[..nc].iter_mut().zip(&done[q * nc..(q + 1) * nc]) {
                                *yr -= lrq * yq;
                            }
                        }
                    }
                    let inv = 1.0 / chol[r * dg + r];
                    let yr = &mut y[r * nc..(r + 1) * nc];
                    for v in yr.iter_mut() {
                        *v *= inv;
                    }
                    for a in 0..nc {
                        let ya = yr[a];
                        let row = &mut self.sc[a * nc..=a * nc + a];
                        for (s, yb) in row.iter_mut().zip(&yr[..=a]) {
                            *s -= ya * yb;
                        }
                    }
                }
            }
            self.gchol[k] = chol;
            self.gy[k] = y;
            if !ok {
                return false;
            }
        }
        if !cholesky(&mut self.sc, nc) {
            return false;
        }
        for r in 0..p {
            for (c, &cj) in self.core.iter().enumerate() {
                self.a_core[r * nc + c] = a[(r, cj)];
            }
        }
        for r in 0..p {
            self.t[..nc].copy_from_slice(&self.a_core[r * nc..(r + 1) * nc]);
            cholesky_solve(&self.sc, nc, &mut self.t[..nc]);
            for i in 0..nc {
                self.hia[i * p + r] = self.t[i];
            }
        }
        for r in 0..p {
            for c in 0..p {
                self.s[r * p + c] = (0..nc)
                    .map(|i| self.a_core[r * nc + i] * self.hia[i * p + c])
                    .sum();
            }
        }
        cholesky(&mut self.s, p)
    }

    /// Solves [H Aᵀ; A 0] [x; y] = [r1; r2] in place (x into r1, y into r2).
    pub(crate) fn solve(&mut self, r1: &mut [f64], r2: &mut [f64]) {
        let (p, nc) = (self.p, self.core.len());
        // Groups: u_g = L⁻¹ r_g; the core's right-hand side loses Yᵀ u_g.
        for (i, &ci) in self.core.iter().enumerate() {
            self.t[i] = r1[ci];
        }
        for k in 0..self.groups.len() {
            let (g0, dg) = self.groups[k];
            forward(&self.gchol[k], dg, &mut r1[g0..g0 + dg]);
            for i in 0..dg {
                let u = r1[g0 + i];
                for (t, y) in self.t[..nc]
                    .iter_mut()
                    .zip(&self.gy[k][i * nc..(i + 1) * nc])
                {
                    *t -= y * u;
                }
            }
        }
        // Core: x = S⁻¹ r − S⁻¹A_coreᵀ y with y = (A_core S⁻¹ A_coreᵀ)⁻¹ (A_core S⁻¹ r − r2).
        cholesky_solve(&self.sc, nc, &mut self.t[..nc]);
        for r in 0..p {
            self.u[r] = (0..nc)
                .map(|i| self.a_core[r * nc + i] * self.t[i])
                .sum::<f64>()
                - r2[r];
        }
        cholesky_solve(&self.s, p, &mut self.u);
        for i in 0..nc {
            self.t[i] -= (0..p).map(|r| self.hia[i * p + r] * self.u[r]).sum::<f64>();
        }
        for (i, &ci) in self.core.iter().enumerate() {
            r1[ci] = self.t[i];
        }
        // Groups: x_g = L⁻ᵀ (u_g − Y x_core).
        for k in 0..self.groups.len() {
            let (g0, dg) = self.groups[k];
            for i in 0..dg {
                r1[g0 + i] -= self.gy[k][i * nc..(i + 1) * nc]
                    .iter()
                    .zip(&self.t[..nc])
                    .map(|(y, x)| y * x)
                    .sum::<f64>();
            }
            backward(&self.gchol[k], dg, &mut r1[g0..g0 + dg]);
        }
        r2.copy_from_slice(&self.u);
    }
}

/// One cone's rows of G, dense over the columns they touch.
struct Block {
    row: usize,
    dim: usize,
    cols: Vec<usize>,
    /// dim × cols.len(), row-major.
    g: Vec<f64>,
    /// W⁻¹ G of this block, same layout.
    wg: Vec<f64>,
}

impl Block {
    /// out[rows] = G_b x.
    fn mul(&self, x: &[f64], out: &mut [f64]) {
        let nc = self.cols.len();
        for r in 0..self.dim {
            let row = &self.g[r * nc..(r + 1) * nc];
            out[self.row + r] = row.iter().zip(&self.cols).map(|(g, &c)| g * x[c]).sum();
        }
    }

    /// out += G_bᵀ z[rows].
    fn mul_tr_add(&self, z: &[f64], out: &mut [f64]) {
        let nc = self.cols.len();
        for r in 0..self.dim {
            let zr = z[self.row + r];
            if zr != 0.0 {
                for (k, &c) in self.cols.iter().enumerate() {
                    out[c] += self.g[r * nc + k] * zr;
                }
            }
        }
    }
}

/// The solver's buffers for one problem shape.
pub(crate) struct Ipm {
    degree: f64,
    blocks: Vec<Block>,
    /// Work: a block's columns' share of H.
    local: Vec<f64>,
    w: Vec<f64>,
    beta: Vec<f64>,
    lambda: Vec<f64>,
    factor: Factor,
    rd: Vec<f64>,
    rp: Vec<f64>,
    rc: Vec<f64>,
    bx: Vec<f64>,
    by: Vec<f64>,
    bz: Vec<f64>,
    bs: Vec<f64>,
    cx: DVector<f64>,
    cz: Vec<f64>,
    cs: Vec<f64>,
    gdx: Vec<f64>,
    gtz: Vec<f64>,
    dxy: Vec<f64>,
    dz: Vec<f64>,
    ds: Vec<f64>,
    t1: Vec<f64>,
    t2: Vec<f64>,
    t3: Vec<f64>,
    sol: Solution,
    /// The iterate with the smallest max(residual, gap) so far, and that measure.
    best: Solution,
    best_measure: f64,
}

fn solution(n: usize, p: usize, m: usize) -> Solution {
    Solution {
        x: DVector::zeros(n),
        y: DVector::zeros(p),
        z: DVector::zeros(m),
        s: DVector::zeros(m),
        iterations: 0,
    }
}

impl Ipm {
    pub(crate) fn new(problem: &Problem) -> Self {
        let (n, p, m) = (problem.c.len(), problem.b.len(), problem.h.len());
        #[allow(clippy::cast_precision_loss)]
        let degree = problem.cones.iter().map(|c| c.degree()).sum::<usize>() as f64;
        let mut blocks = Vec::with_capacity(problem.cones.len());
        let mut row = 0;
        for cone in &problem.cones {
            let dim = cone.dim();
            let (cols, g) = cone_rows(problem, row, dim);
            let wg = g.clone();
            blocks.push(Block {
                row,
                dim,
                cols,
                g,
                wg,
            });
            row += dim;
        }
        let cols: Vec<&[usize]> = blocks.iter().map(|b| b.cols.as_slice()).collect();
        let groups = eliminable_groups(problem, &cols);
        let widest = blocks.iter().map(|b| b.cols.len()).max().unwrap_or(0);
        Self {
            degree,
            local: vec![0.0; widest * widest],
            blocks,
            w: vec![0.0; m],
            beta: vec![0.0; problem.cones.len()],
            lambda: vec![0.0; m],
            factor: Factor::new(n, p, &groups),
            rd: vec![0.0; n],
            rp: vec![0.0; p],
            rc: vec![0.0; m],
            bx: vec![0.0; n],
            by: vec![0.0; p],
            bz: vec![0.0; m],
            bs: vec![0.0; m],
            cx: DVector::zeros(n + p),
            cz: vec![0.0; m],
            cs: vec![0.0; m],
            gdx: vec![0.0; m],
            gtz: vec![0.0; n],
            dxy: vec![0.0; n + p],
            dz: vec![0.0; m],
            ds: vec![0.0; m],
            t1: vec![0.0; m],
            t2: vec![0.0; m],
            t3: vec![0.0; m],
            sol: solution(n, p, m),
            best: solution(n, p, m),
            best_measure: f64::INFINITY,
        }
    }

    fn g_mul(&self, x: &[f64], out: &mut [f64]) {
        for b in &self.blocks {
            b.mul(x, out);
        }
    }

    fn g_mul_tr_add(&self, z: &[f64], out: &mut [f64]) {
        for b in &self.blocks {
            b.mul_tr_add(z, out);
        }
    }

    /// Solves `problem` (the shape given to [`Ipm::new`]) from the cones' centres; `None` when
    /// it does not come within 10x the tolerances (its best iterate is returned when a step
    /// fails or the iteration limit is reached).
    pub(crate) fn solve(&mut self, problem: &Problem, opt: &Options) -> Option<&Solution> {
        let (n, p, m) = (problem.c.len(), problem.b.len(), problem.h.len());
        let cones = &problem.cones;
        self.best_measure = f64::INFINITY;
        // From the cones' centres, x = 0, y = 0 (an infeasible start; CVXOPT's least-squares
        // start was tried and certified fewer directions on these problems).
        self.sol.x.fill(0.0);
        self.sol.y.fill(0.0);
        self.sol.s.fill(0.0);
        self.sol.z.fill(0.0);
        ops::add_identity(cones, 1.0, self.sol.s.as_mut_slice());
        ops::add_identity(cones, 1.0, self.sol.z.as_mut_slice());
        for it in 0..opt.max_iterations {
            // Residuals: r_d = c + Aᵀy + Gᵀz, r_p = A x − b, r_c = G x + s − h.
            let mut rd = std::mem::take(&mut self.rd);
            self.dual_residual(problem, &self.sol, &mut rd);
            self.rd = rd;
            for r in 0..p {
                self.rp[r] = (0..n)
                    .map(|i| problem.a[(r, i)] * self.sol.x[i])
                    .sum::<f64>()
                    - problem.b[r];
            }
            let mut rc = std::mem::take(&mut self.rc);
            self.g_mul(self.sol.x.as_slice(), &mut rc);
            for i in 0..m {
                rc[i] += self.sol.s[i] - problem.h[i];
            }
            self.rc = rc;
            let gap = self.sol.s.dot(&self.sol.z);
            let amax = |v: &[f64]| v.iter().fold(0.0f64, |a, x| a.max(x.abs()));
            let feas = amax(&self.rd).max(amax(&self.rp)).max(amax(&self.rc));
            if !(gap.is_finite() && feas.is_finite()) {
                break;
            }
            self.sol.iterations = it;
            if feas <= opt.feasibility && gap <= opt.gap {
                return Some(&self.sol);
            }
            // Near the end rounding can make the iterates drift off again (the dual residual
            // grows with the scaling's condition): the best iterate is kept.
            let measure = (feas / opt.feasibility).max(gap / opt.gap);
            if measure < self.best_measure {
                self.best_measure = measure;
                copy_solution(&self.sol, &mut self.best);
            }
            let mu = gap / self.degree;
            // Refinement matters once the scaling's condition grows, near the end.
            let refine = mu < REFINE_BELOW;
            if !ops::scale(
                cones,
                self.sol.s.as_slice(),
                self.sol.z.as_slice(),
                &mut self.w,
                &mut self.beta,
                &mut self.lambda,
            ) {
                break;
            }
            // H = Σ_blocks (W⁻¹G_b)ᵀ (W⁻¹G_b), and the KKT matrix [H Aᵀ; A 0].
            self.factor.l.fill(0.0);
            self.scale_blocks(cones);
            self.assemble();
            if !self.factor.factor(&problem.a) {
                break;
            }
            // Affine direction: d_s = λ ∘ λ.
            ops::jordan(cones, &self.lambda, &self.lambda, &mut self.t3);
            if !self.direction(problem, refine) {
                break;
            }
            let alpha = ops::max_step(cones, self.sol.s.as_slice(), &self.ds, 1.0)
                .min(ops::max_step(cones, self.sol.z.as_slice(), &self.dz, 1.0));
            let after: f64 = (0..m)
                .map(|i| {
                    (self.sol.s[i] + alpha * self.ds[i]) * (self.sol.z[i] + alpha * self.dz[i])
                })
                .sum();
            let sigma = (after / gap).clamp(0.0, 1.0).powi(3);
            // Combined: d_s = λ∘λ + (W⁻¹Δs_a) ∘ (W Δz_a) − σ μ e.
            self.t1.copy_from_slice(&self.ds);
            ops::apply(cones, &self.w, &self.beta, true, &mut self.t1);
            self.t2.copy_from_slice(&self.dz);
            ops::apply(cones, &self.w, &self.beta, false, &mut self.t2);
            ops::jordan(cones, &self.t1, &self.t2, &mut self.t3);
            ops::jordan(cones, &self.lambda, &self.lambda, &mut self.t1);
            for (c, l) in self.t3.iter_mut().zip(&self.t1) {
                *c += l;
            }
            ops::add_identity(cones, -sigma * mu, &mut self.t3);
            if !self.direction(problem, refine) {
                break;
            }
            let step = ops::max_step(cones, self.sol.s.as_slice(), &self.ds, f64::INFINITY).min(
                ops::max_step(cones, self.sol.z.as_slice(), &self.dz, f64::INFINITY),
            );
            let alpha = (0.995 * step).min(1.0);
            if !(alpha > 0.0) {
                break;
            }
            for i in 0..n {
                self.sol.x[i] += alpha * self.dxy[i];
            }
            for r in 0..p {
                self.sol.y[r] += alpha * self.dxy[n + r];
            }
            for i in 0..m {
                self.sol.s[i] += alpha * self.ds[i];
                self.sol.z[i] += alpha * self.dz[i];
            }
        }
        (self.best_measure <= 10.0).then_some(&self.best)
    }

    /// out = c + Aᵀy + Gᵀz at `sol`.
    fn dual_residual(&self, problem: &Problem, sol: &Solution, out: &mut [f64]) {
        for i in 0..problem.c.len() {
            out[i] = problem.c[i]
                + (0..problem.b.len())
                    .map(|r| problem.a[(r, i)] * sol.y[r])
                    .sum::<f64>();
        }
        self.g_mul_tr_add(sol.z.as_slice(), out);
    }

    /// Each block's W⁻¹ G_b into its `wg`, from the scaling in `w`, `beta`.
    fn scale_blocks(&mut self, cones: &[Cone]) {
        let mut o = 0;
        for (k, (b, &cone)) in self.blocks.iter_mut().zip(cones).enumerate() {
            let nc = b.cols.len();
            let d = b.dim;
            let w = &self.w[o..o + d];
            match cone {
                Cone::Nonneg(_) => {
                    for r in 0..d {
                        for j in 0..nc {
                            b.wg[r * nc + j] = b.g[r * nc + j] / w[r];
                        }
                    }
                }
                Cone::Soc(_) => {
                    // W⁻¹ g = (2 J v (vᵀ J g) − J g) / β, column by column.
                    let inv = 1.0 / self.beta[k];
                    for j in 0..nc {
                        let mut vjg = w[0] * b.g[j];
                        for r in 1..d {
                            vjg -= w[r] * b.g[r * nc + j];
                        }
                        b.wg[j] = (2.0 * w[0] * vjg - b.g[j]) * inv;
                        for r in 1..d {
                            b.wg[r * nc + j] = (b.g[r * nc + j] - 2.0 * w[r] * vjg) * inv;
                        }
                    }
                }
            }
            o += d;
        }
    }

    /// H = Σ_blocks (W⁻¹G_b)ᵀ (W⁻¹G_b) into the factor's lower part (zeroed by the caller), from
    /// each block's `wg`. Blocks over the same columns (a contact's points) are summed in a dense
    /// local matrix first and scattered into H once.
    fn assemble(&mut self) {
        let n = self.factor.n;
        let mut pending: Option<usize> = None;
        for (k, b) in self.blocks.iter().enumerate() {
            let (nc, d) = (b.cols.len(), b.dim);
            if pending.is_none_or(|p| self.blocks[p].cols != b.cols) {
                if let Some(p) = pending {
                    scatter(&mut self.factor.l, n, &self.blocks[p].cols, &self.local);
                }
                pending = Some(k);
                self.local[..nc * nc].fill(0.0);
            }
            for r in 0..d {
                let row = &b.wg[r * nc..(r + 1) * nc];
                for a in 0..nc {
                    let ra = row[a];
                    if ra != 0.0 {
                        for c in a..nc {
                            self.local[a * nc + c] += ra * row[c];
                        }
                    }
                }
            }
        }
        if let Some(p) = pending {
            scatter(&mut self.factor.l, n, &self.blocks[p].cols, &self.local);
        }
    }

    /// The direction for the complementarity target d_s in `t3`, with the residuals of this
    /// iteration: Δx, Δy into `dxy`, Δz, Δs into `dz`, `ds`. It solves
    ///   Aᵀ Δy + Gᵀ Δz = −r_d,  A Δx = −r_p,  G Δx + Δs = −r_c,  W⁻¹ Δs + W Δz = −λ ⋄ d_s,
    /// then refines up to three times on that system's residual, until it is at rounding level (the reduced matrix H = Gᵀ W⁻² G grows
    /// ill-conditioned near the boundary, the full system much less).
    fn direction(&mut self, problem: &Problem, refine: bool) -> bool {
        let (n, p, m) = (problem.c.len(), problem.b.len(), problem.h.len());
        let cones = &problem.cones;
        for i in 0..n {
            self.bx[i] = -self.rd[i];
        }
        for r in 0..p {
            self.by[r] = -self.rp[r];
        }
        for i in 0..m {
            self.bz[i] = -self.rc[i];
        }
        ops::divide(cones, &self.lambda, &self.t3, &mut self.bs);
        self.bs.iter_mut().for_each(|x| *x = -*x);
        self.dxy.fill(0.0);
        self.dz.fill(0.0);
        self.ds.fill(0.0);
        let amax = |v: &[f64]| v.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        let size = 1.0
            + amax(&self.bx)
                .max(amax(&self.by))
                .max(amax(&self.bz))
                .max(amax(&self.bs));
        for round in 0..if refine { 4 } else { 1 } {
            if round > 0 {
                // Residuals of the full system at the current (Δx, Δy, Δz, Δs).
                let mut bx = std::mem::take(&mut self.bx);
                for i in 0..n {
                    bx[i] = -self.rd[i]
                        - (0..p)
                            .map(|r| problem.a[(r, i)] * self.dxy[n + r])
                            .sum::<f64>();
                }
                for v in &mut bx {
                    *v = -*v;
                }
                self.g_mul_tr_add(&self.dz, &mut bx);
                for v in &mut bx {
                    *v = -*v;
                }
                self.bx = bx;
                for r in 0..p {
                    self.by[r] =
                        -self.rp[r] - (0..n).map(|i| problem.a[(r, i)] * self.dxy[i]).sum::<f64>();
                }
                let mut gdx = std::mem::take(&mut self.gdx);
                self.g_mul(&self.dxy[..n], &mut gdx);
                self.gdx = gdx;
                for i in 0..m {
                    self.bz[i] = -self.rc[i] - self.gdx[i] - self.ds[i];
                }
                ops::divide(cones, &self.lambda, &self.t3, &mut self.bs);
                self.t1.copy_from_slice(&self.ds);
                ops::apply(cones, &self.w, &self.beta, true, &mut self.t1);
                self.t2.copy_from_slice(&self.dz);
                ops::apply(cones, &self.w, &self.beta, false, &mut self.t2);
                for i in 0..m {
                    self.bs[i] = -self.bs[i] - self.t1[i] - self.t2[i];
                }
                // Done once the full system's residual is at rounding level of its data.
                let residual = amax(&self.bx)
                    .max(amax(&self.by))
                    .max(amax(&self.bz))
                    .max(amax(&self.bs));
                if residual <= 1e-15 * size {
                    break;
                }
            }
            // Δs = W bs − W² Δz and G Δx + Δs = bz give G Δx − W² Δz = bz − W bs =: r3, so
            // Δz = W⁻² (G Δx − r3) and (Gᵀ W⁻² G) Δx + Aᵀ Δy = bx + Gᵀ W⁻² r3.
            self.t1.copy_from_slice(&self.bs);
            ops::apply(cones, &self.w, &self.beta, false, &mut self.t1);
            for i in 0..m {
                self.t2[i] = self.bz[i] - self.t1[i];
            }
            self.cz.copy_from_slice(&self.t2);
            ops::apply(cones, &self.w, &self.beta, true, &mut self.cz);
            ops::apply(cones, &self.w, &self.beta, true, &mut self.cz);
            let mut top = std::mem::take(&mut self.gtz);
            top.copy_from_slice(&self.bx);
            self.g_mul_tr_add(&self.cz, &mut top);
            for i in 0..n {
                self.cx[i] = top[i];
            }
            self.gtz = top;
            for r in 0..p {
                self.cx[n + r] = self.by[r];
            }
            {
                let (top, bottom) = self.cx.as_mut_slice().split_at_mut(n);
                self.factor.solve(top, bottom);
            }
            let mut gdx = std::mem::take(&mut self.gdx);
            self.g_mul(&self.cx.as_slice()[..n], &mut gdx);
            self.gdx = gdx;
            for i in 0..m {
                self.cz[i] = self.gdx[i] - self.t2[i];
                self.cs[i] = self.bz[i] - self.gdx[i];
            }
            ops::apply(cones, &self.w, &self.beta, true, &mut self.cz);
            ops::apply(cones, &self.w, &self.beta, true, &mut self.cz);
            for i in 0..n + p {
                self.dxy[i] += self.cx[i];
            }
            for i in 0..m {
                self.dz[i] += self.cz[i];
                self.ds[i] += self.cs[i];
            }
        }
        self.dxy.iter().all(|x| x.is_finite()) && self.dz.iter().all(|x| x.is_finite())
    }
}

/// H[cols, cols] += local (upper part of a dense |cols| × |cols| matrix), into H's lower part.
fn scatter(h: &mut [f64], n: usize, cols: &[usize], local: &[f64]) {
    let nc = cols.len();
    for a in 0..nc {
        for c in a..nc {
            let (i, j) = (cols[a].max(cols[c]), cols[a].min(cols[c]));
            h[i * n + j] += local[a * nc + c];
        }
    }
}

pub(crate) fn copy_solution(from: &Solution, to: &mut Solution) {
    to.x.copy_from(&from.x);
    to.y.copy_from(&from.y);
    to.z.copy_from(&from.z);
    to.s.copy_from(&from.s);
    to.iterations = from.iterations;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scaling_identities() {
        let cones = [Cone::Soc(3), Cone::Nonneg(2), Cone::Soc(4)];
        let s = [2.0, 0.5, -0.3, 1.0, 2.0, 3.0, 1.0, 0.2, -2.0];
        let z = [1.5, -0.2, 0.9, 0.5, 4.0, 2.5, -0.5, 1.0, 0.3];
        let (mut w, mut beta, mut lambda) = ([0.0; 9], [0.0; 3], [0.0; 9]);
        assert!(ops::scale(&cones, &s, &z, &mut w, &mut beta, &mut lambda));
        // W z = λ = W⁻¹ s.
        let mut wz = z;
        ops::apply(&cones, &w, &beta, false, &mut wz);
        let mut wis = s;
        ops::apply(&cones, &w, &beta, true, &mut wis);
        for i in 0..9 {
            assert!(
                (wz[i] - lambda[i]).abs() < 1e-12 && (wis[i] - lambda[i]).abs() < 1e-12,
                "{i}: {wz:?} {wis:?} {lambda:?}"
            );
        }
        // λ ∘ (λ ⋄ u) = u.
        let u = [0.3, -1.0, 2.0, 0.7, -0.4, 1.1, 0.2, 0.0, -0.6];
        let mut q = [0.0; 9];
        ops::divide(&cones, &lambda, &u, &mut q);
        let mut back = [0.0; 9];
        ops::jordan(&cones, &lambda, &q, &mut back);
        for i in 0..9 {
            assert!((back[i] - u[i]).abs() < 1e-12, "{back:?}");
        }
    }

    /// min x₀ + x₁ s.t. ‖(x₀, x₁)‖ ≤ 1: x = −(1, 1)/√2.
    #[test]
    fn a_disc_and_an_orthant() {
        let problem = Problem {
            c: DVector::from_vec(vec![1.0, 1.0]),
            a: DMatrix::zeros(0, 2),
            b: DVector::zeros(0),
            // s = h − G x = (1, x₀, x₁) ∈ Q.
            g: DMatrix::from_row_slice(3, 2, &[0.0, 0.0, -1.0, 0.0, 0.0, -1.0]),
            h: DVector::from_vec(vec![1.0, 0.0, 0.0]),
            cones: vec![Cone::Soc(3)],
            groups: vec![],
        };
        let mut ipm = Ipm::new(&problem);
        let opt = Options {
            feasibility: 1e-10,
            gap: 1e-10,
            max_iterations: 50,
        };
        let sol = ipm.solve(&problem, &opt).expect("solved");
        let r = 0.5f64.sqrt();
        assert!(
            (sol.x[0] + r).abs() < 1e-8 && (sol.x[1] + r).abs() < 1e-8,
            "{}",
            sol.x
        );
        // With x₀ ≥ −0.5 too (an orthant row) and x₀ + x₁ = −1 … the equality instead:
        let problem = Problem {
            c: DVector::from_vec(vec![1.0, 2.0]),
            a: DMatrix::from_row_slice(1, 2, &[1.0, 1.0]),
            b: DVector::from_vec(vec![0.0]),
            g: DMatrix::from_row_slice(4, 2, &[0.0, 0.0, -1.0, 0.0, 0.0, -1.0, -1.0, 0.0]),
            h: DVector::from_vec(vec![1.0, 0.0, 0.0, 0.5]),
            cones: vec![Cone::Soc(3), Cone::Nonneg(1)],
            groups: vec![(1, 1)],
        };
        // x₁ = −x₀, objective −x₀ ... min x₀ + 2 x₁ = −x₀: x₀ as large as the disc allows, √½,
        // and x₀ ≥ −0.5 holds.
        let mut ipm = Ipm::new(&problem);
        let sol = ipm.solve(&problem, &opt).expect("solved");
        assert!(
            (sol.x[0] - r).abs() < 1e-8 && (sol.x[1] + r).abs() < 1e-8,
            "{}",
            sol.x
        );
    }
}
