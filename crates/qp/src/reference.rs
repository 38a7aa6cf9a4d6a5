//! The same [`Qp`] solved by Clarabel (an interior-point conic solver), as the independent
//! reference the tests and tools compare this crate's solver and its callers' problems with.
//! Behind the `clarabel` feature: nothing in a controller's loop needs it.

use crate::Qp;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

/// Clarabel's verdict on a [`Qp`].
#[derive(Debug, Clone, PartialEq)]
pub enum Reference {
    /// Solved (or almost, at Clarabel's reduced tolerances): the minimiser and ½ xᵀ H x + gᵀ x.
    Solved {
        /// The minimiser.
        x: Vec<f64>,
        /// The objective at `x`.
        objective: f64,
    },
    /// Primal infeasible (or almost).
    Infeasible,
    /// Anything else (iteration limit, numerical trouble), by Clarabel's status name.
    Failed(String),
}

/// Solves `qp` with Clarabel at gap and feasibility tolerance `tol` (1e-10 is about as far as
/// it goes on a controller's QPs; at 1e-12 it stops with insufficient progress).
///
/// # Panics
/// If the problem's arrays do not have the sizes [`Qp`] documents.
#[must_use]
pub fn solve(qp: &Qp<'_>, tol: f64) -> Reference {
    let n = qp.n();
    let (me, mi) = (qp.b_eq.len(), qp.b_in.len());
    let (mut r, mut c, mut v) = (vec![], vec![], vec![]);
    for i in 0..n {
        for k in i..n {
            if qp.h[i * n + k] != 0.0 {
                r.push(i);
                c.push(k);
                v.push(qp.h[i * n + k]);
            }
        }
    }
    let h = CscMatrix::new_from_triplets(n, n, r, c, v);
    // Clarabel's rows are A x + s = b with s in a cone: equalities in the zero cone, then
    // −A_in x + s = −b_in and the bounds (−x_k + s = −l_k, x_k + s = u_k) in the nonnegative one.
    let (mut r, mut c, mut v) = (vec![], vec![], vec![]);
    for i in 0..me + mi {
        for k in 0..n {
            let a = if i < me {
                qp.a_eq[i * n + k]
            } else {
                -qp.a_in[(i - me) * n + k]
            };
            if a != 0.0 {
                r.push(i);
                c.push(k);
                v.push(a);
            }
        }
    }
    let mut b = qp.b_eq.to_vec();
    b.extend(qp.b_in.iter().map(|x| -x));
    let mut m = me + mi;
    for (k, (&l, &u)) in qp.lower.iter().zip(qp.upper).enumerate() {
        for (bound, sign) in [(l, -1.0), (u, 1.0)] {
            if bound.is_finite() {
                r.push(m);
                c.push(k);
                v.push(sign);
                b.push(sign * bound);
                m += 1;
            }
        }
    }
    let a = CscMatrix::new_from_triplets(m, n, r, c, v);
    let mut cones = vec![];
    if me > 0 {
        cones.push(SupportedConeT::ZeroConeT(me));
    }
    if m > me {
        cones.push(SupportedConeT::NonnegativeConeT(m - me));
    }
    let settings = DefaultSettings::<f64> {
        verbose: false,
        tol_gap_abs: tol,
        tol_gap_rel: tol,
        tol_feas: tol,
        max_iter: 500,
        ..DefaultSettings::default()
    };
    let Ok(mut s) = DefaultSolver::new(&h, qp.g, &a, &b, &cones, settings) else {
        return Reference::Failed("rejected the problem".into());
    };
    s.solve();
    match s.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => Reference::Solved {
            x: s.solution.x.clone(),
            objective: s.solution.obj_val,
        },
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            Reference::Infeasible
        }
        other => Reference::Failed(format!("{other:?}")),
    }
}
