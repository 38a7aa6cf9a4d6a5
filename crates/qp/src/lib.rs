#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

mod gi;
#[cfg(feature = "clarabel")]
pub mod reference;
mod warm;

pub use gi::Solver;

/// A dense QP: minimise ½ xᵀ H x + gᵀ x subject to `A_eq x = b_eq`, `A_in x ≥ b_in` and
/// `lower ≤ x ≤ upper`. Matrices are row-major: `h` is n × n (symmetric positive definite; only
/// its lower triangle is factored), `a_eq` is `b_eq.len()` × n, `a_in` is `b_in.len()` × n.
/// `lower` and `upper` are empty (no bounds) or of length n, with ±∞ for a free side; bounds cost
/// O(1) to check and O(n) to read, against O(n) and O(n²) for a dense row.
#[derive(Debug, Clone, Copy)]
pub struct Qp<'a> {
    /// Hessian H, n × n, row-major.
    pub h: &'a [f64],
    /// Linear term g, length n.
    pub g: &'a [f64],
    /// Equality rows, row-major.
    pub a_eq: &'a [f64],
    /// Equality right-hand sides.
    pub b_eq: &'a [f64],
    /// Inequality rows (`A_in x ≥ b_in`), row-major.
    pub a_in: &'a [f64],
    /// Inequality lower bounds.
    pub b_in: &'a [f64],
    /// Lower bounds of x (empty: none).
    pub lower: &'a [f64],
    /// Upper bounds of x (empty: none).
    pub upper: &'a [f64],
}

impl Qp<'_> {
    /// Number of variables n.
    #[must_use]
    pub fn n(&self) -> usize {
        self.g.len()
    }
}

/// A constraint of a [`Qp`], by kind and row.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Constraint {
    /// Row of `A_eq`.
    Equality(usize),
    /// Row of `A_in`.
    Inequality(usize),
    /// `x[k] ≥ lower[k]`.
    Lower(usize),
    /// `x[k] ≤ upper[k]`.
    Upper(usize),
}

impl std::fmt::Display for Constraint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Constraint::Equality(i) => write!(f, "equality row {i}"),
            Constraint::Inequality(i) => write!(f, "inequality row {i}"),
            Constraint::Lower(k) => write!(f, "lower bound of x[{k}]"),
            Constraint::Upper(k) => write!(f, "upper bound of x[{k}]"),
        }
    }
}

/// Why a QP has no solution.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum QpError {
    /// A slice has the wrong length.
    #[error("{what}: expected length {expected}, got {found}")]
    Dimensions {
        /// Which slice.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Its length.
        found: usize,
    },
    /// An input holds NaN or an infinity.
    #[error("{what} is not finite")]
    NotFinite {
        /// Which input.
        what: &'static str,
    },
    /// H is not positive definite.
    #[error("the Hessian is not positive definite (pivot {pivot})")]
    NotPositiveDefinite {
        /// Row of the failing Cholesky pivot.
        pivot: usize,
    },
    /// No x satisfies the constraints: `constraint` cannot be met together with those active.
    #[error("infeasible: {constraint} cannot hold together with the active constraints")]
    Infeasible {
        /// The constraint being added when infeasibility was found.
        constraint: Constraint,
    },
    /// The iteration limit was reached.
    #[error("no solution after {0} active-set changes")]
    MaxIterations(usize),
}

/// Settings of a solver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// A constraint counts as violated when its residual, divided by the norm of its row, is below
    /// minus this (units of x). Default 1e-9.
    pub feasibility_tolerance: f64,
    /// Active-set changes at most, as a multiple of n + rows. Default 3.
    pub max_iterations_factor: usize,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            feasibility_tolerance: 1e-9,
            max_iterations_factor: 3,
        }
    }
}

/// The solution of a [`Qp`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Solution {
    /// The minimiser x.
    pub x: Vec<f64>,
    /// Lagrange multipliers of the equalities (H x + g = A_eqᵀ λ_eq + A_inᵀ λ_in).
    pub lambda_eq: Vec<f64>,
    /// Multipliers of the inequalities, ≥ 0, zero where inactive.
    pub lambda_in: Vec<f64>,
    /// Multipliers of the lower bounds (≥ 0; empty without bounds).
    pub lambda_lower: Vec<f64>,
    /// Multipliers of the upper bounds (≥ 0; empty without bounds).
    pub lambda_upper: Vec<f64>,
    /// Active inequalities at the solution, in the order they were added, numbered as hints are:
    /// row p of `A_in` is p, `lower[k]` is mi + k and `upper[k]` is mi + n + k.
    pub active: Vec<usize>,
    /// ½ xᵀ H x + gᵀ x.
    pub objective: f64,
    /// Active-set changes (additions and drops), equalities included.
    pub iterations: usize,
}

/// A [`Qp`] that owns its arrays, in the same layout: for a caller that assembles problems into
/// buffers it reuses (reserve once, then no allocation), or keeps a copy of one.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct OwnedQp {
    /// Hessian H, n × n, row-major.
    pub h: Vec<f64>,
    /// Linear term g, length n.
    pub g: Vec<f64>,
    /// Equality rows, row-major.
    pub a_eq: Vec<f64>,
    /// Equality right-hand sides.
    pub b_eq: Vec<f64>,
    /// Inequality rows (`A_in x ≥ b_in`), row-major.
    pub a_in: Vec<f64>,
    /// Inequality lower bounds.
    pub b_in: Vec<f64>,
    /// Lower bounds of x (empty: none).
    pub lower: Vec<f64>,
    /// Upper bounds of x (empty: none).
    pub upper: Vec<f64>,
}

impl OwnedQp {
    /// The borrowed view the solvers take.
    #[must_use]
    pub fn view(&self) -> Qp<'_> {
        Qp {
            h: &self.h,
            g: &self.g,
            a_eq: &self.a_eq,
            b_eq: &self.b_eq,
            a_in: &self.a_in,
            b_in: &self.b_in,
            lower: &self.lower,
            upper: &self.upper,
        }
    }

    /// A copy of a borrowed QP.
    #[must_use]
    pub fn from_view(qp: &Qp<'_>) -> Self {
        Self {
            h: qp.h.to_vec(),
            g: qp.g.to_vec(),
            a_eq: qp.a_eq.to_vec(),
            b_eq: qp.b_eq.to_vec(),
            a_in: qp.a_in.to_vec(),
            b_in: qp.b_in.to_vec(),
            lower: qp.lower.to_vec(),
            upper: qp.upper.to_vec(),
        }
    }

    /// Number of variables n.
    #[must_use]
    pub fn n(&self) -> usize {
        self.g.len()
    }

    /// Room for n variables, `me` equality and `mi` inequality rows, bounds included.
    pub fn reserve(&mut self, n: usize, me: usize, mi: usize) {
        self.h.reserve(n * n);
        self.g.reserve(n);
        self.a_eq.reserve(me * n);
        self.b_eq.reserve(me);
        self.a_in.reserve(mi * n);
        self.b_in.reserve(mi);
        self.lower.reserve(n);
        self.upper.reserve(n);
    }

    /// Empties every array, keeping their room.
    pub fn clear(&mut self) {
        for v in [
            &mut self.h,
            &mut self.g,
            &mut self.a_eq,
            &mut self.b_eq,
            &mut self.a_in,
            &mut self.b_in,
            &mut self.lower,
            &mut self.upper,
        ] {
            v.clear();
        }
    }
}

/// A dense QP solver behind a small interface, so that a controller can swap implementations.
pub trait DenseQp {
    /// Solves `qp`; `hint` lists inequalities to try first (the previous solution's
    /// [`Solution::active`]). The solution stays in the solver until the next call.
    ///
    /// # Errors
    /// [`QpError`] for bad input, a Hessian that is not positive definite or an infeasible QP.
    fn solve(&mut self, qp: &Qp<'_>, hint: &[usize]) -> Result<&Solution, QpError>;
}
