//! Goldfarb and Idnani's dual active-set method ("A numerically stable dual method for solving
//! strictly convex quadratic programs", Math. Programming 27, 1983).
//!
//! With H = L Lᵀ and the active normals N (n × q), the method keeps an orthogonal factorisation
//! L⁻¹ N = Q [R; 0] through J = L⁻ᵀ Q, so that Jᵀ N = [R; 0] with R upper triangular. For a
//! constraint nᵀx ≥ b to add, with d = Jᵀ n split at q into (d₁, d₂):
//! - the primal step direction is z = J₂ d₂ (it keeps the active constraints' values, since
//!   Nᵀ J₂ = 0, and nᵀ z = ‖d₂‖²);
//! - the change of the active multipliers per unit of the new one is −r, r = R⁻¹ d₁.
//!
//! A full step t₂ = −(nᵀx − b)/(nᵀz) satisfies the constraint; a partial step t₁ = min uₖ/rₖ over
//! active inequalities with rₖ > 0 drives a multiplier to zero, and that constraint is dropped
//! first. Adding rotates d₂ onto its first entry with Givens rotations of J's columns (then R gains
//! the column d[..=q]); dropping removes a column of R and restores its triangle with Givens
//! rotations of rows, applied to J's columns too. x starts at −H⁻¹g, J at L⁻ᵀ.

use crate::{Constraint, DenseQp, Qp, QpError, Settings, Solution};

/// A Goldfarb-Idnani solver with its work buffers (reused between calls of the same size: no
/// allocation then).
#[derive(Debug, Clone, Default)]
pub struct Solver {
    settings: Settings,
    n: usize,
    /// Cholesky factor L (lower), row-major n × n.
    l: Vec<f64>,
    /// J, column-major n × n.
    j: Vec<f64>,
    /// R, column-major n × n (upper q × q used).
    r: Vec<f64>,
    d: Vec<f64>,
    z: Vec<f64>,
    dual: Vec<f64>,
    /// Multipliers of the active constraints, by slot.
    u: Vec<f64>,
    /// The constraint in each slot, and the sign its normal was taken with (equalities only).
    slots: Vec<(Constraint, f64)>,
    /// By unified inequality index (rows, then lower bounds, then upper bounds).
    is_active: Vec<bool>,
    row_norm: Vec<f64>,
    /// Per row of H: first column of its lower envelope, and of L⁻¹'s.
    first: Vec<usize>,
    first_inv: Vec<usize>,
    nonzero: Vec<usize>,
    /// Per column of J: the range of rows that can be nonzero (J starts upper triangular within
    /// the envelope; a rotation of two columns joins their ranges).
    col_lo: Vec<usize>,
    col_hi: Vec<usize>,
    pub(crate) solution: Solution,
    pub(crate) reduced: crate::warm::Reduced,
}

/// Givens rotation (c, s) with c a + s b = hypot(a, b), −s a + c b = 0.
fn givens(a: f64, b: f64) -> (f64, f64, f64) {
    // Entries of unit-scale factors: no overflow to guard against, so no (slower) hypot.
    let h = (a * a + b * b).sqrt();
    if h == 0.0 {
        (1.0, 0.0, 0.0)
    } else {
        (a / h, b / h, h)
    }
}

impl Solver {
    /// A solver with `settings`.
    #[must_use]
    pub fn new(settings: Settings) -> Self {
        Self {
            settings,
            ..Self::default()
        }
    }

    /// Sizes the work buffers for up to `n` variables, `me` equalities and `mi` inequalities, so
    /// that later calls within these sizes allocate nothing.
    pub fn reserve(&mut self, n: usize, me: usize, mi: usize) {
        self.resize(n, me, mi);
        self.reduced.reserve(n, me, mi);
    }

    fn resize(&mut self, n: usize, me: usize, mi: usize) {
        self.n = n;
        for v in [&mut self.l, &mut self.j, &mut self.r] {
            v.clear();
            v.resize(n * n, 0.0);
        }
        for v in [&mut self.d, &mut self.z, &mut self.dual, &mut self.u] {
            v.clear();
            v.resize(n + 1, 0.0);
        }
        self.slots.clear();
        self.slots.reserve(n + 1);
        self.is_active.clear();
        self.is_active.resize(mi + 2 * n, false);
        self.row_norm.clear();
        self.row_norm.resize(mi, 0.0);
        self.first.clear();
        self.first.resize(n, 0);
        self.first_inv.clear();
        self.first_inv.resize(n, 0);
        self.nonzero.clear();
        self.nonzero.reserve(n);
        self.col_lo.clear();
        self.col_lo.resize(n, 0);
        self.col_hi.clear();
        self.col_hi.resize(n, n);
        let s = &mut self.solution;
        s.x.clear();
        s.x.resize(n, 0.0);
        s.lambda_eq.clear();
        s.lambda_eq.resize(me, 0.0);
        s.lambda_in.clear();
        s.lambda_in.resize(mi, 0.0);
        s.lambda_lower.clear();
        s.lambda_upper.clear();
        s.active.clear();
        s.active.reserve(mi + 2 * n);
    }

    fn rotate_j(&mut self, a: usize, b: usize, c: f64, s: f64) {
        let n = self.n;
        let (lo, hi) = (
            self.col_lo[a].min(self.col_lo[b]),
            self.col_hi[a].max(self.col_hi[b]),
        );
        (
            self.col_lo[a],
            self.col_lo[b],
            self.col_hi[a],
            self.col_hi[b],
        ) = (lo, lo, hi, hi);
        let (ja, jb) = if a < b {
            let (first, second) = self.j.split_at_mut(b * n);
            (&mut first[a * n..(a + 1) * n], &mut second[..n])
        } else {
            let (first, second) = self.j.split_at_mut(a * n);
            (&mut second[..n], &mut first[b * n..(b + 1) * n])
        };
        for (x, y) in ja[lo..hi].iter_mut().zip(&mut jb[lo..hi]) {
            let (xa, yb) = (*x, *y);
            *x = c * xa + s * yb;
            *y = -s * xa + c * yb;
        }
    }

    /// d = Jᵀ normal for a row, over its nonzero entries only (controller rows are sparse).
    fn d_of_row(&mut self, normal: &[f64]) {
        let n = self.n;
        self.nonzero.clear();
        self.nonzero.extend((0..n).filter(|&i| normal[i] != 0.0));
        if 2 * self.nonzero.len() > n {
            for k in 0..n {
                let (lo, hi) = (self.col_lo[k], self.col_hi[k]);
                self.d[k] = self.j[k * n + lo..k * n + hi]
                    .iter()
                    .zip(&normal[lo..hi])
                    .map(|(a, b)| a * b)
                    .sum();
            }
            return;
        }
        for k in 0..n {
            let col = &self.j[k * n..(k + 1) * n];
            let (lo, hi) = (self.col_lo[k], self.col_hi[k]);
            self.d[k] = self
                .nonzero
                .iter()
                .filter(|&&i| i >= lo && i < hi)
                .map(|&i| col[i] * normal[i])
                .sum();
        }
    }

    /// d = Jᵀ (sign e_k) for a bound on x[k]: row k of J.
    fn d_of_bound(&mut self, k: usize, sign: f64) {
        let n = self.n;
        for c in 0..n {
            self.d[c] = sign * self.j[c * n + k];
        }
    }

    /// From d: z = J₂ d₂, dual = R⁻¹ d₁ for `q` active constraints; returns nᵀz = ‖d₂‖².
    fn directions(&mut self, q: usize) -> f64 {
        let n = self.n;
        self.z[..n].iter_mut().for_each(|v| *v = 0.0);
        for k in q..n {
            let dk = self.d[k];
            if dk != 0.0 {
                let (lo, hi) = (self.col_lo[k], self.col_hi[k]);
                for (zi, ji) in self.z[lo..hi]
                    .iter_mut()
                    .zip(&self.j[k * n + lo..k * n + hi])
                {
                    *zi += ji * dk;
                }
            }
        }
        for i in (0..q).rev() {
            let mut v = self.d[i];
            for k in i + 1..q {
                v -= self.r[k * n + i] * self.dual[k];
            }
            self.dual[i] = v / self.r[i * n + i];
        }
        self.d[q..n].iter().map(|v| v * v).sum()
    }

    /// Adds the constraint whose d was computed last as slot `q`.
    fn add(&mut self, q: usize, c: Constraint, sign: f64, u: f64, unified: Option<usize>) {
        let n = self.n;
        for i in (q + 1..n).rev() {
            if self.d[i] != 0.0 {
                let (c, s, h) = givens(self.d[i - 1], self.d[i]);
                self.d[i - 1] = h;
                self.d[i] = 0.0;
                self.rotate_j(i - 1, i, c, s);
            }
        }
        for i in 0..=q {
            self.r[q * n + i] = self.d[i];
        }
        self.u[q] = u;
        self.slots.push((c, sign));
        if let Some(p) = unified {
            self.is_active[p] = true;
        }
    }

    /// Drops slot `l` of `q`.
    fn drop_slot(&mut self, l: usize, q: usize) {
        let n = self.n;
        if let Some(p) = self.unified(self.slots[l].0) {
            self.is_active[p] = false;
        }
        self.slots.remove(l);
        for k in l..q - 1 {
            self.u[k] = self.u[k + 1];
            for i in 0..=k + 1 {
                self.r[k * n + i] = self.r[(k + 1) * n + i];
            }
        }
        // Columns l..q-2 now have one entry below the diagonal.
        for i in l..q - 1 {
            let (c, s, h) = givens(self.r[i * n + i], self.r[i * n + i + 1]);
            self.r[i * n + i] = h;
            self.r[i * n + i + 1] = 0.0;
            for k in i + 1..q - 1 {
                let (x, y) = (self.r[k * n + i], self.r[k * n + i + 1]);
                self.r[k * n + i] = c * x + s * y;
                self.r[k * n + i + 1] = -s * x + c * y;
            }
            self.rotate_j(i, i + 1, c, s);
        }
        for i in 0..n {
            self.r[(q - 1) * n + i] = 0.0;
        }
    }

    /// The unified inequality index of a constraint (`None` for an equality).
    fn unified(&self, c: Constraint) -> Option<usize> {
        let mi = self.row_norm.len();
        match c {
            Constraint::Equality(_) => None,
            Constraint::Inequality(p) => Some(p),
            Constraint::Lower(k) => Some(mi + k),
            Constraint::Upper(k) => Some(mi + self.n + k),
        }
    }

    /// The constraint of a unified inequality index.
    fn constraint(&self, p: usize) -> Constraint {
        let mi = self.row_norm.len();
        if p < mi {
            Constraint::Inequality(p)
        } else if p < mi + self.n {
            Constraint::Lower(p - mi)
        } else {
            Constraint::Upper(p - mi - self.n)
        }
    }

    /// Residual (≥ 0 when satisfied) of a unified inequality, divided by its normal's norm.
    fn residual(&self, qp: &Qp<'_>, p: usize) -> f64 {
        let n = self.n;
        let x = &self.solution.x;
        match self.constraint(p) {
            Constraint::Inequality(r) => {
                (dot(&qp.a_in[r * n..(r + 1) * n], x) - qp.b_in[r]) / self.row_norm[r]
            }
            Constraint::Lower(k) => x[k] - qp.lower[k],
            Constraint::Upper(k) => qp.upper[k] - x[k],
            Constraint::Equality(_) => 0.0,
        }
    }

    /// Solves `qp` trying the inequalities of `hint` first (numbered as [`Solution::active`]).
    ///
    /// # Errors
    /// [`QpError`].
    #[allow(clippy::too_many_lines)]
    pub fn solve_qp(&mut self, qp: &Qp<'_>, hint: &[usize]) -> Result<&Solution, QpError> {
        let n = qp.n();
        let (me, mi) = (qp.b_eq.len(), qp.b_in.len());
        let dims = [
            ("h", qp.h.len(), n * n),
            ("a_eq", qp.a_eq.len(), me * n),
            ("a_in", qp.a_in.len(), mi * n),
        ];
        for (what, found, expected) in dims {
            if found != expected {
                return Err(QpError::Dimensions {
                    what,
                    expected,
                    found,
                });
            }
        }
        for (what, v) in [("lower", qp.lower), ("upper", qp.upper)] {
            if !v.is_empty() && v.len() != n {
                return Err(QpError::Dimensions {
                    what,
                    expected: n,
                    found: v.len(),
                });
            }
            if v.iter().any(|x| x.is_nan()) {
                return Err(QpError::NotFinite { what });
            }
        }
        let all = [
            ("h", qp.h),
            ("g", qp.g),
            ("a_eq", qp.a_eq),
            ("b_eq", qp.b_eq),
            ("a_in", qp.a_in),
            ("b_in", qp.b_in),
        ];
        for (what, v) in all {
            if v.iter().any(|x| !x.is_finite()) {
                return Err(QpError::NotFinite { what });
            }
        }
        if let Some(k) =
            (0..qp.lower.len().min(qp.upper.len())).find(|&k| qp.lower[k] > qp.upper[k])
        {
            return Err(QpError::Infeasible {
                constraint: Constraint::Lower(k),
            });
        }
        self.resize(n, me, mi);
        self.factor(qp.h)?;
        // x = −H⁻¹ g = −J Jᵀ g (J = L⁻ᵀ).
        self.d_of_row(qp.g);
        for i in 0..n {
            self.solution.x[i] = -(0..n).map(|k| self.j[k * n + i] * self.d[k]).sum::<f64>();
        }
        for (p, norm) in self.row_norm.iter_mut().enumerate() {
            *norm = qp.a_in[p * n..(p + 1) * n]
                .iter()
                .map(|v| v * v)
                .sum::<f64>()
                .sqrt()
                .max(f64::MIN_POSITIVE);
        }
        let mut iterations = 0;
        let mut q = 0;
        // Equalities: full steps, the normal's sign chosen so that the step is forward.
        for i in 0..me {
            let row = &qp.a_eq[i * n..(i + 1) * n];
            let resid = dot(row, &self.solution.x) - qp.b_eq[i];
            let sign = if resid > 0.0 { -1.0 } else { 1.0 };
            self.d_of_row(row);
            let zn = self.directions(q);
            let scale = row.iter().map(|v| v * v).sum::<f64>();
            if zn <= 1e-14 * scale {
                // Dependent on the earlier equalities: fine if already satisfied.
                if resid.abs() <= self.settings.feasibility_tolerance * scale.sqrt().max(1.0) {
                    continue;
                }
                return Err(QpError::Infeasible {
                    constraint: Constraint::Equality(i),
                });
            }
            // With normal sign·row: t = −sign·resid / zn ≥ 0; d, z and dual scale by sign.
            let t = -resid / zn;
            for k in 0..n {
                self.solution.x[k] += t * self.z[k];
            }
            for k in 0..q {
                self.u[k] -= t * self.dual[k];
            }
            for k in 0..n {
                self.d[k] *= sign;
            }
            self.add(q, Constraint::Equality(i), sign, sign * t, None);
            q += 1;
            iterations += 1;
        }
        let max_iterations = self.settings.max_iterations_factor * (n + me + mi + 1) + 2 * n;
        while let Some(p) = self.most_violated(qp, hint) {
            let c = self.constraint(p);
            let mut u_p = 0.0;
            loop {
                iterations += 1;
                if iterations > max_iterations {
                    return Err(QpError::MaxIterations(max_iterations));
                }
                let norm2 = match c {
                    Constraint::Inequality(r) => {
                        self.d_of_row(&qp.a_in[r * n..(r + 1) * n]);
                        self.row_norm[r] * self.row_norm[r]
                    }
                    Constraint::Lower(k) => {
                        self.d_of_bound(k, 1.0);
                        1.0
                    }
                    Constraint::Upper(k) => {
                        self.d_of_bound(k, -1.0);
                        1.0
                    }
                    Constraint::Equality(_) => unreachable!("equalities are added above"),
                };
                let zn = self.directions(q);
                // Partial step: the first active inequality whose multiplier reaches zero.
                let mut t1 = f64::INFINITY;
                let mut drop = None;
                for k in 0..q {
                    if !matches!(self.slots[k].0, Constraint::Equality(_)) && self.dual[k] > 1e-12 {
                        let t = self.u[k] / self.dual[k];
                        if t < t1 {
                            t1 = t;
                            drop = Some(k);
                        }
                    }
                }
                // Unnormalised residual.
                let resid = self.residual(qp, p) * norm2.sqrt();
                let t2 = if zn > 1e-14 * norm2 {
                    (-resid / zn).max(0.0)
                } else {
                    f64::INFINITY
                };
                let t = t1.min(t2);
                if t.is_infinite() {
                    return Err(QpError::Infeasible { constraint: c });
                }
                if t2.is_finite() {
                    for k in 0..n {
                        self.solution.x[k] += t * self.z[k];
                    }
                }
                for k in 0..q {
                    self.u[k] -= t * self.dual[k];
                }
                u_p += t;
                if t2 <= t1 {
                    self.add(q, c, 1.0, u_p, Some(p));
                    q += 1;
                    break;
                }
                if let Some(l) = drop {
                    self.drop_slot(l, q);
                    q -= 1;
                }
            }
        }
        let s = &mut self.solution;
        s.lambda_eq.iter_mut().for_each(|v| *v = 0.0);
        s.lambda_in.iter_mut().for_each(|v| *v = 0.0);
        s.lambda_lower.clear();
        s.lambda_lower.resize(qp.lower.len(), 0.0);
        s.lambda_upper.clear();
        s.lambda_upper.resize(qp.upper.len(), 0.0);
        s.active.clear();
        for (k, &(c, sign)) in self.slots.iter().enumerate() {
            match c {
                Constraint::Equality(i) => s.lambda_eq[i] = sign * self.u[k],
                Constraint::Inequality(p) => {
                    s.lambda_in[p] = self.u[k];
                    s.active.push(p);
                }
                Constraint::Lower(b) => {
                    s.lambda_lower[b] = self.u[k];
                    s.active.push(mi + b);
                }
                Constraint::Upper(b) => {
                    s.lambda_upper[b] = self.u[k];
                    s.active.push(mi + n + b);
                }
            }
        }
        let x = &s.x;
        let hx: f64 = (0..n)
            .map(|i| x[i] * (0..n).map(|k| qp.h[i * n + k] * x[k]).sum::<f64>())
            .sum();
        s.objective = 0.5 * hx + dot(qp.g, x);
        s.iterations = iterations;
        Ok(&self.solution)
    }

    /// The inactive inequality (row or bound) violated most beyond the tolerance (residuals
    /// normalised by the row norms), among `hint` first, then among all.
    fn most_violated(&self, qp: &Qp<'_>, hint: &[usize]) -> Option<usize> {
        let n = self.n;
        let mi = qp.b_in.len();
        let tol = self.settings.feasibility_tolerance;
        let total = mi + 2 * n;
        let usable = |p: usize| {
            p < total
                && !self.is_active[p]
                && (p < mi
                    || (p < mi + n && !qp.lower.is_empty() && qp.lower[p - mi].is_finite())
                    || (p >= mi + n && !qp.upper.is_empty() && qp.upper[p - mi - n].is_finite()))
        };
        let mut best = None;
        let mut worst = -tol;
        for &p in hint {
            if usable(p) {
                let r = self.residual(qp, p);
                if r < worst {
                    worst = r;
                    best = Some(p);
                }
            }
        }
        if best.is_some() {
            return best;
        }
        for p in 0..mi {
            if !self.is_active[p] {
                let r = self.residual(qp, p);
                if r < worst {
                    worst = r;
                    best = Some(p);
                }
            }
        }
        let x = &self.solution.x;
        for (k, (xk, lo)) in x.iter().zip(qp.lower).enumerate() {
            let r = xk - lo;
            if r < worst && !self.is_active[mi + k] {
                worst = r;
                best = Some(mi + k);
            }
        }
        for (k, (xk, hi)) in x.iter().zip(qp.upper).enumerate() {
            let r = hi - xk;
            if r < worst && !self.is_active[mi + n + k] {
                worst = r;
                best = Some(mi + n + k);
            }
        }
        best
    }

    /// Cholesky H = L Lᵀ and J = L⁻ᵀ, within the lower envelope of H (row i of L starts where
    /// row i of H does), so block-diagonal Hessians cost only their blocks.
    fn factor(&mut self, h: &[f64]) -> Result<(), QpError> {
        let n = self.n;
        for i in 0..n {
            self.first[i] = (0..i).find(|&k| h[i * n + k] != 0.0).unwrap_or(i);
        }
        let l = &mut self.l;
        l.fill(0.0);
        for i in 0..n {
            let fi = self.first[i];
            // Row i against the rows above it, as slices (no index checks in the inner loops).
            let (above, rest) = l.split_at_mut(i * n);
            let row_i = &mut rest[..n];
            for k in fi..i {
                let row_k = &above[k * n..(k + 1) * n];
                let from = fi.max(self.first[k]);
                let mut v = h[i * n + k];
                for (a, b) in row_i[from..k].iter().zip(&row_k[from..k]) {
                    v -= a * b;
                }
                row_i[k] = v / row_k[k];
            }
            let mut v = h[i * n + i];
            for a in &row_i[fi..i] {
                v -= a * a;
            }
            if !(v > 0.0) {
                return Err(QpError::NotPositiveDefinite { pivot: i });
            }
            row_i[i] = v.sqrt();
        }
        // Envelope of L⁻¹: row i reaches as far left as the rows it depends on.
        for i in 0..n {
            let mut f = self.first[i];
            for m in self.first[i]..i {
                f = f.min(self.first_inv[m]);
            }
            self.first_inv[i] = f;
        }
        // J = L⁻ᵀ: column k of J is row k of L⁻¹, so j[k n + c] = L⁻¹[k, c] (column-major).
        // Row by row: L⁻¹[i, ·] = (eᵢ − Σ_{m<i} L[i, m] L⁻¹[m, ·]) / L[i, i], each row of L⁻¹
        // nonzero only from its envelope to its diagonal (entry by entry, the same operations in
        // the same order as the column-wise forward substitution).
        self.j.iter_mut().for_each(|v| *v = 0.0);
        for i in 0..n {
            let (above, rest) = self.j.split_at_mut(i * n);
            let row_i = &mut rest[..n];
            row_i[i] = 1.0;
            let l_i = &l[i * n..(i + 1) * n];
            for m in self.first[i]..i {
                let a = l_i[m];
                let lo = self.first_inv[m];
                for (x, y) in row_i[lo..=m].iter_mut().zip(&above[m * n + lo..=m * n + m]) {
                    *x -= a * y;
                }
            }
            let d = l_i[i];
            for x in &mut row_i[self.first_inv[i]..=i] {
                *x /= d;
            }
        }
        for k in 0..n {
            self.col_lo[k] = self.first_inv[k];
            self.col_hi[k] = k + 1;
        }
        Ok(())
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

impl DenseQp for Solver {
    fn solve(&mut self, qp: &Qp<'_>, hint: &[usize]) -> Result<&Solution, QpError> {
        self.solve_warm(qp, hint)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_constrained_2d() {
        // min (x - 2)^2 + (y - 1)^2 subject to x <= 1, y >= 0, x + y <= 1.5.
        let h = [2.0, 0.0, 0.0, 2.0];
        let g = [-4.0, -2.0];
        let a_in = [-1.0, 0.0, 0.0, 1.0, -1.0, -1.0];
        let b_in = [-1.0, 0.0, -1.5];
        let qp = Qp {
            h: &h,
            g: &g,
            a_eq: &[],
            b_eq: &[],
            a_in: &a_in,
            b_in: &b_in,
            lower: &[],
            upper: &[],
        };
        let mut s = Solver::new(Settings::default());
        let sol = s.solve_qp(&qp, &[]).unwrap().clone();
        // x = 1 active, x + y = 1.5 active -> y = 0.5.
        assert!(
            (sol.x[0] - 1.0).abs() < 1e-12 && (sol.x[1] - 0.5).abs() < 1e-12,
            "{:?}",
            sol.x
        );
        // KKT: H x + g = A_inᵀ λ.
        let grad = [2.0 * sol.x[0] - 4.0, 2.0 * sol.x[1] - 2.0];
        for k in 0..2 {
            let at: f64 = (0..3).map(|p| a_in[p * 2 + k] * sol.lambda_in[p]).sum();
            assert!((grad[k] - at).abs() < 1e-12);
        }
        assert!(sol.lambda_in.iter().all(|l| *l >= 0.0));
        // The same with the active set as a hint.
        let hint = sol.active.clone();
        let again = s.solve_qp(&qp, &hint).unwrap();
        assert!((again.x[0] - 1.0).abs() < 1e-12 && again.iterations <= sol.iterations);
    }

    #[test]
    fn equalities_and_infeasibility() {
        let h = [1.0, 0.0, 0.0, 1.0];
        let g = [0.0, 0.0];
        let qp = Qp {
            h: &h,
            g: &g,
            a_eq: &[1.0, 1.0],
            b_eq: &[2.0],
            a_in: &[1.0, -1.0],
            b_in: &[1.0],
            lower: &[],
            upper: &[],
        };
        let mut s = Solver::new(Settings::default());
        let sol = s.solve_qp(&qp, &[]).unwrap();
        // x + y = 2, x - y >= 1 -> (1.5, 0.5).
        assert!(
            (sol.x[0] - 1.5).abs() < 1e-12 && (sol.x[1] - 0.5).abs() < 1e-12,
            "{:?}",
            sol.x
        );
        let bad = Qp {
            a_in: &[1.0, 0.0, -1.0, 0.0],
            b_in: &[1.0, 0.0],
            ..qp
        };
        assert!(matches!(
            s.solve_qp(&bad, &[]),
            Err(QpError::Infeasible {
                constraint: Constraint::Inequality(_)
            })
        ));
        let dependent = Qp {
            a_eq: &[1.0, 1.0, 2.0, 2.0],
            b_eq: &[2.0, 5.0],
            ..qp
        };
        assert!(matches!(
            s.solve_qp(&dependent, &[]),
            Err(QpError::Infeasible {
                constraint: Constraint::Equality(1)
            })
        ));
        let redundant = Qp {
            a_eq: &[1.0, 1.0, 2.0, 2.0],
            b_eq: &[2.0, 4.0],
            ..qp
        };
        assert!(s.solve_qp(&redundant, &[]).is_ok());
        let not_pd = Qp {
            h: &[1.0, 0.0, 0.0, -1.0],
            ..qp
        };
        assert_eq!(
            s.solve_qp(&not_pd, &[]).unwrap_err(),
            QpError::NotPositiveDefinite { pivot: 1 }
        );
        let nan = Qp {
            g: &[f64::NAN, 0.0],
            ..qp
        };
        assert_eq!(
            s.solve_qp(&nan, &[]).unwrap_err(),
            QpError::NotFinite { what: "g" }
        );
        let short = Qp { g: &[0.0], ..qp };
        assert!(matches!(
            s.solve_qp(&short, &[]),
            Err(QpError::Dimensions { .. })
        ));
    }
}
