//! Warm start by elimination: the bounds of the hint (the previous solution's active bounds) are
//! taken as holding with equality, their variables fixed and removed, and the smaller QP solved.
//! The result is the optimum of the full QP when the fixed bounds' multipliers
//! μ_k = ±(H x + g − A_eqᵀ λ_eq − A_inᵀ λ_in)_k are ≥ 0 (the KKT conditions then hold for every
//! variable); otherwise, or when the smaller QP fails, the full QP is solved as usual. In a
//! controller most generator intensities stay at zero from one period to the next, so the QP that
//! is factored and updated is much smaller.

use crate::{OwnedQp, Qp, QpError, Solution, Solver};

/// Work buffers of the reduced problem.
#[derive(Debug, Clone, Default)]
pub(crate) struct Reduced {
    fixed: Vec<Option<f64>>,
    free: Vec<usize>,
    qp: OwnedQp,
    hint: Vec<usize>,
    /// The fixed variables whose value is not zero (most sit at a zero bound and move nothing).
    moved: Vec<(usize, f64)>,
    sol: Solution,
}

impl Reduced {
    /// Room for problems up to these sizes, so that solving them allocates nothing.
    pub(crate) fn reserve(&mut self, n: usize, me: usize, mi: usize) {
        self.fixed.reserve(n);
        self.free.reserve(n);
        self.qp.reserve(n, me, mi);
        self.hint.reserve(mi + 2 * n);
        self.moved.reserve(n);
        let s = &mut self.sol;
        s.x.reserve(n);
        s.lambda_eq.reserve(me);
        s.lambda_in.reserve(mi);
        s.lambda_lower.reserve(n);
        s.lambda_upper.reserve(n);
        s.active.reserve(mi + 2 * n);
    }
}

impl Solver {
    /// [`Solver::solve_qp`] with the hint's bounds eliminated first (see the module's text).
    ///
    /// # Errors
    /// As [`Solver::solve_qp`].
    pub fn solve_warm(&mut self, qp: &Qp<'_>, hint: &[usize]) -> Result<&Solution, QpError> {
        let n = qp.n();
        let mi = qp.b_in.len();
        let mut r = std::mem::take(&mut self.reduced);
        let done = self.try_reduced(qp, hint, &mut r, n, mi);
        self.reduced = r;
        if done {
            Ok(&self.solution)
        } else {
            self.solve_qp(qp, hint)
        }
    }

    fn try_reduced(
        &mut self,
        qp: &Qp<'_>,
        hint: &[usize],
        r: &mut Reduced,
        n: usize,
        mi: usize,
    ) -> bool {
        r.fixed.clear();
        r.fixed.resize(n, None);
        let mut count = 0;
        for &p in hint {
            if p >= mi && p < mi + n && !qp.lower.is_empty() && qp.lower[p - mi].is_finite() {
                r.fixed[p - mi] = Some(qp.lower[p - mi]);
                count += 1;
            } else if p >= mi + n
                && p < mi + 2 * n
                && !qp.upper.is_empty()
                && qp.upper[p - mi - n].is_finite()
            {
                r.fixed[p - mi - n] = Some(qp.upper[p - mi - n]);
                count += 1;
            }
        }
        if count == 0 || count >= n {
            return false;
        }
        r.free.clear();
        r.free.extend((0..n).filter(|&k| r.fixed[k].is_none()));
        let m = r.free.len();
        r.moved.clear();
        r.moved.extend(
            r.fixed
                .iter()
                .enumerate()
                .filter_map(|(k, f)| f.filter(|&v| v != 0.0).map(|v| (k, v))),
        );
        let (me, free, moved) = (qp.b_eq.len(), &r.free, &r.moved);
        // Σ_k fixed_k a_k over the fixed variables: zeros add nothing, so only the moved ones.
        let fixed_dot = |row: &[f64]| -> f64 { moved.iter().map(|&(k, v)| v * row[k]).sum() };
        r.qp.h.clear();
        r.qp.g.clear();
        for &i in free {
            r.qp.h.extend(free.iter().map(|&k| qp.h[i * n + k]));
            r.qp.g.push(qp.g[i] + fixed_dot(&qp.h[i * n..(i + 1) * n]));
        }
        r.qp.a_eq.clear();
        r.qp.b_eq.clear();
        for i in 0..me {
            let row = &qp.a_eq[i * n..(i + 1) * n];
            r.qp.a_eq.extend(free.iter().map(|&k| row[k]));
            r.qp.b_eq.push(qp.b_eq[i] - fixed_dot(row));
        }
        r.qp.a_in.clear();
        r.qp.b_in.clear();
        for i in 0..mi {
            let row = &qp.a_in[i * n..(i + 1) * n];
            r.qp.a_in.extend(free.iter().map(|&k| row[k]));
            r.qp.b_in.push(qp.b_in[i] - fixed_dot(row));
        }
        r.qp.lower.clear();
        r.qp.upper.clear();
        if !qp.lower.is_empty() {
            r.qp.lower.extend(free.iter().map(|&k| qp.lower[k]));
        }
        if !qp.upper.is_empty() {
            r.qp.upper.extend(free.iter().map(|&k| qp.upper[k]));
        }
        // The hint's rows keep their numbers; its bounds on free variables are renumbered.
        r.hint.clear();
        for &p in hint {
            if p < mi {
                r.hint.push(p);
            } else if p < mi + 2 * n {
                let (k, upper) = if p < mi + n {
                    (p - mi, false)
                } else {
                    (p - mi - n, true)
                };
                if let Ok(j) = free.binary_search(&k) {
                    r.hint.push(if upper { mi + m + j } else { mi + j });
                }
            }
        }
        let reduced = r.qp.view();
        let Ok(sol) = self.solve_qp(&reduced, &r.hint) else {
            return false;
        };
        // Field by field: a derived `clone_from` would allocate a new solution.
        let d = &mut r.sol;
        d.x.clone_from(&sol.x);
        d.lambda_eq.clone_from(&sol.lambda_eq);
        d.lambda_in.clone_from(&sol.lambda_in);
        d.lambda_lower.clone_from(&sol.lambda_lower);
        d.lambda_upper.clone_from(&sol.lambda_upper);
        d.active.clone_from(&sol.active);
        d.iterations = sol.iterations;
        // Back to the full problem, and the multipliers of the fixed bounds.
        let s = &mut self.solution;
        s.x.clear();
        s.x.resize(n, 0.0);
        for k in 0..n {
            if let Some(v) = r.fixed[k] {
                s.x[k] = v;
            }
        }
        for (j, &k) in r.free.iter().enumerate() {
            s.x[k] = r.sol.x[j];
        }
        s.lambda_eq.clone_from(&r.sol.lambda_eq);
        s.lambda_in.clone_from(&r.sol.lambda_in);
        s.lambda_lower.clear();
        s.lambda_lower.resize(qp.lower.len(), 0.0);
        s.lambda_upper.clear();
        s.lambda_upper.resize(qp.upper.len(), 0.0);
        s.active.clear();
        for &p in &r.sol.active {
            if p < mi {
                s.active.push(p);
            } else if p < mi + m {
                let k = r.free[p - mi];
                s.lambda_lower[k] = r.sol.lambda_lower[p - mi];
                s.active.push(mi + k);
            } else {
                let k = r.free[p - mi - m];
                s.lambda_upper[k] = r.sol.lambda_upper[p - mi - m];
                s.active.push(mi + n + k);
            }
        }
        let tol = 1e-9;
        for k in 0..n {
            let Some(v) = r.fixed[k] else { continue };
            let mut grad = qp.g[k] + (0..n).map(|c| qp.h[k * n + c] * s.x[c]).sum::<f64>();
            for i in 0..me {
                grad -= qp.a_eq[i * n + k] * s.lambda_eq[i];
            }
            for i in 0..mi {
                grad -= qp.a_in[i * n + k] * s.lambda_in[i];
            }
            let is_lower = !qp.lower.is_empty() && qp.lower[k] == v;
            let mu = if is_lower { grad } else { -grad };
            if mu < -tol * (1.0 + grad.abs()) {
                return false;
            }
            if is_lower {
                s.lambda_lower[k] = mu.max(0.0);
                s.active.push(mi + k);
            } else {
                s.lambda_upper[k] = mu.max(0.0);
                s.active.push(mi + n + k);
            }
        }
        let x = &s.x;
        let hx: f64 = (0..n)
            .map(|i| x[i] * (0..n).map(|k| qp.h[i * n + k] * x[k]).sum::<f64>())
            .sum();
        s.objective = 0.5 * hx + x.iter().zip(qp.g).map(|(a, b)| a * b).sum::<f64>();
        s.iterations = r.sol.iterations;
        true
    }
}
