//! The support SOCP of one stance (paper eq. 1), assembled once and re-solved per direction.
//!
//! # Formulation
//! Unknowns `x = [f̂_1, …, f̂_k, c]`: the k point forces in units of the weight (f̂ = f / (m g),
//! 3 numbers each, world axes) and the CoM's horizontal position `c` (m) relative to the origin `o`,
//! the mean of all contact points (shifting the origin keeps the problem well scaled and makes the
//! result exactly translation-covariant).
//!
//! Static equilibrium, with gravity −m g e_z applied at the CoM and r_i = p_i − o:
//! - force balance: Σ f_i − m g e_z = 0, so Σ f̂_i = e_z (3 rows);
//! - moment balance about o: Σ r_i × f_i + (c − o) × (−m g e_z) = 0. With c × (−e_z) = (−c_y, c_x, 0)
//!   this is Σ r_i × f̂_i + (−c_y, c_x, 0) = 0 (3 rows). The CoM height drops out: the region is a
//!   cylinder over a planar set, which is why the static stability region is a polygon.
//!
//! Cones, in Clarabel's form `s = b − A x ∈ K`:
//! - friction: (μ n·f̂, t₁·f̂, t₂·f̂) ∈ SOC(3), t₁, t₂ an orthonormal basis of the tangent plane;
//!   μ = 0 becomes t₁·f̂ = t₂·f̂ = 0 and n·f̂ ≥ 0;
//! - force limit of contact C: (F / (m g), Σ_{i∈C} f̂_i) ∈ SOC(4);
//! - torque limit: ±(Σ_{i∈C} (p_i − p_τ) × f̂_i)_k ≤ τ_k / (m g), 6 linear rows;
//! - CoM circle: (r, c − (center − o)) ∈ SOC(3); CoM box: ±(c_k − (center_k − o_k)) ≤ h_k.
//!
//! The objective max dᵀc is `min qᵀx` with q = [0, …, 0, −d]; only q changes between directions, so the
//! solver is built once (presolve and zero-dropping off, which `update_q` requires).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use geom::{ComBound, Point2, Point3, Stance, Vector2, Vector3};

use crate::dual::DualSupport;
use crate::flat::Flat;
use crate::{SolverFailure, SupportSolver, Tolerances};

/// What one support solve found.
#[derive(Debug, Clone, Copy)]
pub(crate) enum SupportAnswer {
    /// The extreme CoM (m, world xy) in the direction.
    Point(Point2<f64>),
    /// No static equilibrium exists at all.
    Infeasible,
    /// The region is unbounded in this direction.
    Unbounded,
    /// The solver stopped short.
    Failed {
        status: SolverFailure,
        iterations: u32,
    },
}

/// Triplet list of the constraint matrix with its right-hand side and cones.
struct Builder {
    rows: Vec<usize>,
    cols: Vec<usize>,
    vals: Vec<f64>,
    b: Vec<f64>,
    cones: Vec<SupportedConeT<f64>>,
}

impl Builder {
    fn row(&mut self, entries: &[(usize, f64)], rhs: f64) {
        let r = self.b.len();
        for &(c, v) in entries {
            self.rows.push(r);
            self.cols.push(c);
            self.vals.push(v);
        }
        self.b.push(rhs);
    }
}

/// Row `axis` of the skew matrix [r]× (the coefficients of `(r × f)[axis]` on f).
fn skew_row(r: &Vector3<f64>, axis: usize) -> [f64; 3] {
    let m = geom::skew(r);
    [m[(axis, 0)], m[(axis, 1)], m[(axis, 2)]]
}

/// The support problem of one stance: in closed form on one horizontal plane (with
/// [`SupportSolver::Auto`]), else the dual barrier method where it applies and certifies,
/// Clarabel (built on first need) for the rest.
pub(crate) struct SupportSocp {
    flat: Option<Flat>,
    dual: Option<DualSupport>,
    clarabel: Option<ClarabelSocp>,
    stance: Stance,
    tol: Tolerances,
    dual_given: bool,
    /// Directions solved in all and by the dual solver.
    solves: usize,
    dual_solves: usize,
}

impl SupportSocp {
    /// The support problem of a validated stance, keeping up to `keep` certified answers as
    /// the dual solver's Newton starts.
    pub(crate) fn new(
        stance: &Stance,
        tol: &Tolerances,
        solver: SupportSolver,
        keep: usize,
    ) -> Result<Self, SolverFailure> {
        let flat = match solver {
            SupportSolver::Auto => Flat::new(stance),
            SupportSolver::Dual | SupportSolver::Clarabel => None,
        };
        let dual = match solver {
            _ if flat.is_some() => None,
            SupportSolver::Dual => DualSupport::new(stance, keep),
            SupportSolver::Auto => DualSupport::new(stance, keep).filter(|d| {
                d.structured() || DualSupport::unknowns(stance) <= crate::AUTO_DUAL_UNKNOWNS
            }),
            SupportSolver::Clarabel => None,
        };
        let clarabel = if dual.is_none() && flat.is_none() {
            Some(ClarabelSocp::new(stance, tol)?)
        } else {
            None
        };
        Ok(Self {
            dual_given: dual.is_some(),
            flat,
            dual,
            clarabel,
            stance: stance.clone(),
            tol: tol.clone(),
            solves: 0,
            dual_solves: 0,
        })
    }

    /// Directions solved.
    pub(crate) fn solves(&self) -> usize {
        self.solves
    }

    /// Directions Clarabel solved although the dual solver was given the stance (0 when it was
    /// not: [`SupportSolver::Clarabel`], or [`SupportSolver::Auto`] on a large dual).
    pub(crate) fn clarabel_solves(&self) -> usize {
        if self.dual_given {
            self.solves - self.dual_solves
        } else {
            0
        }
    }

    /// Directions answered in closed form (a stance on one horizontal plane, see `flat`).
    pub(crate) fn closed_form_solves(&self) -> usize {
        if self.flat.is_some() {
            self.solves
        } else {
            0
        }
    }

    /// Directions the dual solver answered by Newton's method: from a neighbouring direction's
    /// answer, and from a paused interior-point iterate.
    pub(crate) fn newton_solves(&self) -> (usize, usize) {
        self.dual
            .as_ref()
            .map_or((0, 0), |d| (d.newton_solves, d.handoffs))
    }

    /// Solves max dᵀc for a unit direction `d` (world xy).
    pub(crate) fn support(&mut self, d: &Vector2<f64>) -> SupportAnswer {
        self.solves += 1;
        if let Some(flat) = &self.flat {
            return flat
                .support(d)
                .map_or(SupportAnswer::Infeasible, SupportAnswer::Point);
        }
        if let Some(dual) = &mut self.dual {
            if let Some(c) = dual.support(d) {
                self.dual_solves += 1;
                return SupportAnswer::Point(c);
            }
        }
        if self.clarabel.is_none() {
            match ClarabelSocp::new(&self.stance, &self.tol) {
                Ok(c) => self.clarabel = Some(c),
                Err(status) => {
                    return SupportAnswer::Failed {
                        status,
                        iterations: 0,
                    }
                }
            }
        }
        match &mut self.clarabel {
            Some(c) => c.support(d),
            None => SupportAnswer::Failed {
                status: SolverFailure::Setup,
                iterations: 0,
            },
        }
    }
}

/// The support problems' origin (m, world): the mean of all contact points. Shifting the origin
/// there keeps the problems well scaled and makes the result exactly translation-covariant.
pub(crate) fn origin(stance: &Stance) -> Vector3<f64> {
    let k: usize = stance.contacts.iter().map(|c| c.points.len()).sum();
    #[allow(clippy::cast_precision_loss)]
    let mean = stance
        .contacts
        .iter()
        .flat_map(|c| c.points.iter().map(|p| p.coords))
        .sum::<Vector3<f64>>()
        / k.max(1) as f64;
    mean
}

/// A Clarabel solver holding the support SOCP of one stance.
pub(crate) struct ClarabelSocp {
    solver: DefaultSolver<f64>,
    n: usize,
    origin: Point2<f64>,
    q: Vec<f64>,
}

impl ClarabelSocp {
    /// Assembles the SOCP of a validated stance.
    pub(crate) fn new(stance: &Stance, tol: &Tolerances) -> Result<Self, SolverFailure> {
        let k: usize = stance.contacts.iter().map(|c| c.points.len()).sum();
        let n = 3 * k + 2;
        let (cx, cy) = (3 * k, 3 * k + 1);
        let weight = stance.weight();
        let o3 = crate::socp::origin(stance);
        let origin = Point2::new(o3.x, o3.y);
        let mut bld = Builder {
            rows: vec![],
            cols: vec![],
            vals: vec![],
            b: vec![],
            cones: vec![],
        };

        // Equalities: force balance then moment balance (s = b - A x = 0).
        for axis in 0..3 {
            let entries: Vec<(usize, f64)> = (0..k).map(|i| (3 * i + axis, 1.0)).collect();
            bld.row(&entries, if axis == 2 { 1.0 } else { 0.0 });
        }
        let arms: Vec<Vector3<f64>> = stance
            .contacts
            .iter()
            .flat_map(|c| c.points.iter().map(|p| p.coords - o3))
            .collect();
        for axis in 0..3 {
            let mut entries: Vec<(usize, f64)> = Vec::with_capacity(3 * k + 1);
            for (i, r) in arms.iter().enumerate() {
                let s = skew_row(r, axis);
                for (j, v) in s.iter().enumerate() {
                    // Keep structural zeros: the pattern never changes between solves.
                    entries.push((3 * i + j, *v));
                }
            }
            match axis {
                0 => entries.push((cy, -1.0)),
                1 => entries.push((cx, 1.0)),
                _ => {}
            }
            bld.row(&entries, 0.0);
        }
        bld.cones.push(SupportedConeT::ZeroConeT(6));

        // Friction cones.
        let mut point = 0;
        for c in &stance.contacts {
            for nrm in c.unit_normals() {
                let (t1, t2) = geom::tangent_basis(&nrm);
                let base = 3 * point;
                let coeffs = |v: Vector3<f64>, s: f64| -> Vec<(usize, f64)> {
                    (0..3).map(|j| (base + j, -s * v[j])).collect()
                };
                if c.friction > 0.0 {
                    bld.row(&coeffs(nrm, c.friction), 0.0);
                    bld.row(&coeffs(t1, 1.0), 0.0);
                    bld.row(&coeffs(t2, 1.0), 0.0);
                    bld.cones.push(SupportedConeT::SecondOrderConeT(3));
                } else {
                    bld.row(&coeffs(t1, 1.0), 0.0);
                    bld.row(&coeffs(t2, 1.0), 0.0);
                    bld.cones.push(SupportedConeT::ZeroConeT(2));
                    bld.row(&coeffs(nrm, 1.0), 0.0);
                    bld.cones.push(SupportedConeT::NonnegativeConeT(1));
                }
                point += 1;
            }
        }

        // Force and torque limits per contact.
        let mut first = 0;
        for c in &stance.contacts {
            let idx: Vec<usize> = (first..first + c.points.len()).collect();
            if let Some(fmax) = c.max_force {
                bld.row(&[], fmax / weight);
                for axis in 0..3 {
                    let entries: Vec<(usize, f64)> =
                        idx.iter().map(|i| (3 * i + axis, -1.0)).collect();
                    bld.row(&entries, 0.0);
                }
                bld.cones.push(SupportedConeT::SecondOrderConeT(4));
            }
            if let Some(tmax) = c.max_torque {
                let tp: Point3<f64> = c.effective_torque_point();
                for sign in [1.0, -1.0] {
                    for axis in 0..3 {
                        let mut entries = Vec::with_capacity(3 * idx.len());
                        for (local, i) in idx.iter().enumerate() {
                            let r = c.points[local] - tp;
                            let s = skew_row(&r, axis);
                            for (j, v) in s.iter().enumerate() {
                                entries.push((3 * i + j, sign * v));
                            }
                        }
                        bld.row(&entries, tmax[axis] / weight);
                    }
                }
                bld.cones.push(SupportedConeT::NonnegativeConeT(6));
            }
            first += c.points.len();
        }

        // CoM bounds, in coordinates relative to the origin.
        for bound in &stance.com_bounds {
            match bound.translated(&-origin.coords) {
                ComBound::Circle { center, radius } => {
                    bld.row(&[], radius);
                    bld.row(&[(cx, -1.0)], -center.x);
                    bld.row(&[(cy, -1.0)], -center.y);
                    bld.cones.push(SupportedConeT::SecondOrderConeT(3));
                }
                ComBound::Box {
                    center,
                    half_extents,
                } => {
                    bld.row(&[(cx, 1.0)], half_extents.x + center.x);
                    bld.row(&[(cy, 1.0)], half_extents.y + center.y);
                    bld.row(&[(cx, -1.0)], half_extents.x - center.x);
                    bld.row(&[(cy, -1.0)], half_extents.y - center.y);
                    bld.cones.push(SupportedConeT::NonnegativeConeT(4));
                }
            }
        }

        let m = bld.b.len();
        let a = CscMatrix::new_from_triplets(m, n, bld.rows, bld.cols, bld.vals);
        let p = CscMatrix::zeros((n, n));
        let mut q = vec![0.0; n];
        q[cx] = -1.0;
        let settings = DefaultSettings::<f64> {
            verbose: false,
            presolve_enable: false,
            input_sparse_dropzeros: false,
            iterative_refinement_enable: tol.iterative_refinement,
            tol_gap_abs: tol.gap,
            tol_gap_rel: tol.gap,
            tol_feas: tol.feasibility,
            max_iter: tol.max_solver_iterations,
            ..DefaultSettings::default()
        };
        let solver = DefaultSolver::new(&p, &q, &a, &bld.b, &bld.cones, settings)
            .map_err(|_| SolverFailure::Setup)?;
        Ok(Self {
            solver,
            n,
            origin,
            q,
        })
    }

    /// Solves max dᵀc for a unit direction `d` (world xy).
    pub(crate) fn support(&mut self, d: &Vector2<f64>) -> SupportAnswer {
        self.q[self.n - 2] = -d.x;
        self.q[self.n - 1] = -d.y;
        if self.solver.update_q(&self.q).is_err() {
            return SupportAnswer::Failed {
                status: SolverFailure::Setup,
                iterations: 0,
            };
        }
        self.solver.solve();
        let sol = &self.solver.solution;
        match sol.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => {
                let c = Point2::new(sol.x[self.n - 2], sol.x[self.n - 1]) + self.origin.coords;
                if c.x.is_finite() && c.y.is_finite() {
                    SupportAnswer::Point(c)
                } else {
                    SupportAnswer::Failed {
                        status: SolverFailure::NumericalError,
                        iterations: sol.iterations,
                    }
                }
            }
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                SupportAnswer::Infeasible
            }
            SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => {
                SupportAnswer::Unbounded
            }
            other => SupportAnswer::Failed {
                status: SolverFailure::from_status(other),
                iterations: sol.iterations,
            },
        }
    }
}

impl SolverFailure {
    fn from_status(s: SolverStatus) -> Self {
        match s {
            SolverStatus::MaxIterations => SolverFailure::MaxIterations,
            SolverStatus::MaxTime => SolverFailure::MaxTime,
            SolverStatus::InsufficientProgress => SolverFailure::InsufficientProgress,
            _ => SolverFailure::NumericalError,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The moment rows: a CoM over one of two point feet needs all the weight on that foot.
    #[test]
    fn moment_rows_put_the_com_over_the_loaded_foot() {
        let mut s = Stance::flat_feet(0.4, 0.0, 0.0, 0.5);
        for c in &mut s.contacts {
            c.points.truncate(1);
            c.normals.truncate(1);
        }
        let mut socp = ClarabelSocp::new(&s, &Tolerances::default()).unwrap();
        match socp.support(&Vector2::new(0.0, 1.0)) {
            SupportAnswer::Point(c) => {
                assert!((c.y - 0.2).abs() < 1e-6, "{c}");
                assert!(c.x.abs() < 1e-6);
            }
            other => panic!("{other:?}"),
        }
    }
}
