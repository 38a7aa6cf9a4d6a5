//! The interior-point method of [`crate::ipm`] specialised to the support dual's structure:
//! six unknowns (y_f, y_m) shared by every row, one three-dimensional cone per contact point, and
//! the multiplier blocks of the limits and bounds, each touching few rows.
//!
//! - A contact's force and torque limit multipliers (a *group*: a second-order cone of 4 and/or an
//!   orthant of 6) appear only in that contact's point rows and their own cone rows, so the
//!   reduced matrix's group block is eliminated contact by contact onto the 6 × 6 core (on the
//!   group's basis of at most 6 columns, [`crate::reduced`], where its slots allow).
//! - A CoM bound's multipliers (a *bound*: an orthant of 4 for a box, a cone of 3 for a circle)
//!   appear only in their own rows and in c's stationarity, so they join the 2 × 2 Schur
//!   complement of the equality rows directly.
//!
//! Same iteration as the general solver (Nesterov–Todd scaling, Mehrotra's predictor-corrector
//! from the cones' centres, refinement rounds on the full system once μ < [`REFINE_BELOW`],
//! the best iterate kept), so it reaches the same answers; what changes is the cost of a pass: the
//! point rows in fixed-size 3 × 6 arithmetic, each group a dense block of at most 10, no index
//! lists and no dispatch per point. The caller certifies the answer as it does the general
//! solver's.

#![allow(clippy::many_single_char_names)] // the textbook's s, z, w, v, λ
#![allow(clippy::needless_range_loop)] // small dense blocks read as indexed loops

use std::ops::Range;

use nalgebra::{
    Matrix2, Matrix2x6, Matrix3x6, Matrix4, Matrix6, SMatrix, SVector, Vector2, Vector3, Vector4,
    Vector6,
};

use crate::ipm::{copy_solution, ops, Cone, Options, Problem, Solution, REFINE_BELOW};
use crate::reduced::Reduced;
use crate::ssn::project_soc;
fn jv(u: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(u.x, -u.y, -u.z)
}

/// The Nesterov–Todd scaling of one cone, W = β (2 v vᵀ − J), with λ = W z and what dividing
/// by λ needs (the reciprocals are taken once per iteration, not once per use).
#[derive(Clone, Copy, Default)]
struct Scaling {
    v: Vector3<f64>,
    /// J v.
    jvv: Vector3<f64>,
    beta: f64,
    inv_beta: f64,
    lambda: Vector3<f64>,
    /// 1 / (λᵀ J λ) and 1 / λ₀.
    inv_det: f64,
    inv_l0: f64,
}

impl Scaling {
    /// From (s, z) strictly inside the cone; `None` otherwise.
    fn new(s: &Vector3<f64>, z: &Vector3<f64>) -> Option<Self> {
        let mut v = Vector3::zeros();
        let beta = ops::soc_scaling(s.as_slice(), z.as_slice(), v.as_mut_slice())?;
        let mut w = Self {
            v,
            jvv: jv(&v),
            beta,
            inv_beta: 1.0 / beta,
            ..Self::default()
        };
        let l = w.w(z);
        w.lambda = l;
        w.inv_det = 1.0 / ops::dot_j(l.as_slice());
        w.inv_l0 = 1.0 / l.x;
        Some(w)
    }

    fn w(&self, u: &Vector3<f64>) -> Vector3<f64> {
        (self.v * (2.0 * self.v.dot(u)) - jv(u)) * self.beta
    }

    fn winv(&self, u: &Vector3<f64>) -> Vector3<f64> {
        (self.jvv * (2.0 * self.jvv.dot(u)) - jv(u)) * self.inv_beta
    }

    /// λ ⋄ u: the solution q of λ ∘ q = u.
    fn divide(&self, u: &Vector3<f64>) -> Vector3<f64> {
        let l = &self.lambda;
        let l1u1 = l.y * u.y + l.z * u.z;
        let c = (l1u1 * self.inv_l0 - u.x) * self.inv_det;
        Vector3::new(
            (l.x * u.x - l1u1) * self.inv_det,
            l.y * c + u.y * self.inv_l0,
            l.z * c + u.z * self.inv_l0,
        )
    }

    /// W⁻¹ G for a 3 × C block, column by column at once.
    fn winv_block<const C: usize>(&self, g: &SMatrix<f64, 3, C>) -> SMatrix<f64, 3, C> {
        let jvv = self.jvv;
        let vjg = jvv.transpose() * g; // 1 × C
        let mut out = jvv * vjg * 2.0;
        // − J G: the first row subtracted, the others added.
        for c in 0..C {
            out[(0, c)] -= g[(0, c)];
            out[(1, c)] += g[(1, c)];
            out[(2, c)] += g[(2, c)];
        }
        out * self.inv_beta
    }
}

/// u ∘ v.
fn jordan(u: &Vector3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(u.dot(v), u.x * v.y + v.x * u.y, u.x * v.z + v.x * u.z)
}

/// The largest α ≤ `cap` keeping u + α du in the cone (u inside).
fn max_step(u: &Vector3<f64>, du: &Vector3<f64>, cap: f64) -> f64 {
    // u is inside the cone, so by convexity the whole step to u + cap du is if its end is: most
    // cones do not limit the step, and this test costs no square root or division.
    let end = u + du * cap;
    if end.x >= 0.0 && end.x * end.x >= end.y * end.y + end.z * end.z {
        return cap;
    }
    cap.min(ops::soc_step(u.as_slice(), du.as_slice())).max(0.0)
}

/// Solves per direction once refinement is on: the first and up to this many minus one
/// refinements.
const ROUNDS: usize = 12;
/// Refinement starts at this μ instead of [`REFINE_BELOW`] while a run is to pause for a
/// hand-off to Newton's method (which needs the active cones, not the iterate's last digits).
/// Measured with `polygon_stats` on the shipped and limited stances: the same iterations,
/// Newton steps, answers and fallbacks, and on the four limited contacts 44 refinement rounds
/// per polygon at 1e-3 m² instead of 300 (each about a KKT solve). The cost: in the 10,000-pair
/// property test, 3 of 7,120 support points went to Clarabel instead of none (1 with 1e-6).
const PAUSED_REFINE_BELOW: f64 = 1e-8;
/// Refinement stops once the full system's residual is below this fraction of its right-hand
/// side's size (Clarabel's own relative refinement tolerance; 1e-15, rounding level, took 6-8%
/// longer on the limited stances for the same answers and fallbacks).
const REFINED: f64 = 1e-13;

/// A group's blocks laid out in ten slots: the force limit's cone in 0..4, the torque limit's
/// orthant in 4..10; the slots of a missing block are left decoupled (identity in H_gg).
pub(crate) const SLOTS: usize = 10;
pub(crate) type M10 = SMatrix<f64, SLOTS, SLOTS>;
pub(crate) type M10x6 = SMatrix<f64, SLOTS, 6>;
pub(crate) type V10 = SVector<f64, SLOTS>;

/// A contact's limit multipliers: columns (and extra rows) `off .. off + dim` of the extras,
/// a second-order cone of 4 (force) and/or an orthant of 6 (torque), and the factor work of
/// its block.
pub(crate) struct Group {
    pub(crate) off: usize,
    pub(crate) dim: usize,
    /// Its force cone's index among the extras' cones, if it has one.
    pub(crate) force: Option<usize>,
    /// Whether it has a torque orthant, and the slot of its first column.
    pub(crate) torque: bool,
    pub(crate) first_slot: usize,
    /// Its contact's points (consecutive) and their G_u blocks on the group's basis: a point's
    /// 3 × 10 block by slots is `ub` times the fixed map `slot` (a slot's column is a basis
    /// column times ±1, or zero). The dual's structure gives 6 basis columns at most: the
    /// force cone's scalar slot is zero (its rows carry the point's force, 3 columns) and the
    /// torque orthant's lower half is the upper half negated (3 columns).
    pub(crate) points: Range<usize>,
    pub(crate) ub: Vec<Matrix3x6<f64>>,
    pub(crate) slot: [(usize, f64); SLOTS],
    /// Σ over the points of (W⁻¹ U)ᵀ (W⁻¹ U) and (W⁻¹ U)ᵀ (W⁻¹ G_y), on the basis.
    hb: Matrix6<f64>,
    hby: Matrix6<f64>,
    /// H_gg, then its Cholesky factor.
    hgg: M10,
    /// H_gy, and Y = L⁻¹ H_gy for H_gg = L Lᵀ.
    hgy: M10x6,
    yg: M10x6,
    /// Work.
    t: V10,
    /// The elimination on the basis, where the slots have the usual layout
    /// ([`crate::reduced`]); else on the slots.
    pub(crate) reduced: Option<Reduced>,
}

impl Group {
    /// A slot vector on the basis: Σ over the slots mapped to each basis column of ±its entry.
    pub(crate) fn to_basis(&self, v: &V10) -> Vector6<f64> {
        let mut u = Vector6::zeros();
        for (s, &(b, sign)) in self.slot.iter().enumerate() {
            u[b] += sign * v[s];
        }
        u
    }

    /// The slots of `u`'s entries, padded with zeros.
    pub(crate) fn gather(&self, u: &[f64]) -> V10 {
        let mut v = V10::zeros();
        for j in 0..self.dim {
            v[self.first_slot + j] = u[self.off + j];
        }
        v
    }
}

/// A CoM bound's multipliers: extras `off .. off + dim`, its cones, and its columns of A.
pub(crate) struct Bound {
    pub(crate) off: usize,
    pub(crate) dim: usize,
    cones: Range<usize>,
    /// Aᵀ restricted to the bound (row-major dim × 2), and W² Aᵀ.
    pub(crate) at: Vec<f64>,
    wat: Vec<f64>,
}

/// Vectors over the extras' rows (the limit and bound cones laid end to end).
#[derive(Clone)]
struct Extras {
    s: Vec<f64>,
    z: Vec<f64>,
    w: Vec<f64>,
    beta: Vec<f64>,
    lambda: Vec<f64>,
    rc: Vec<f64>,
    t3: Vec<f64>,
    dz: Vec<f64>,
    ds: Vec<f64>,
    bz: Vec<f64>,
    bs: Vec<f64>,
    t2: Vec<f64>,
    u1: Vec<f64>,
    u2: Vec<f64>,
}

impl Extras {
    fn new(m: usize, cones: usize) -> Self {
        let v = vec![0.0; m];
        Self {
            s: v.clone(),
            z: v.clone(),
            w: v.clone(),
            beta: vec![0.0; cones],
            lambda: v.clone(),
            rc: v.clone(),
            t3: v.clone(),
            dz: v.clone(),
            ds: v.clone(),
            bz: v.clone(),
            bs: v.clone(),
            t2: v.clone(),
            u1: v.clone(),
            u2: v,
        }
    }
}

fn amax(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The specialised solver's data and buffers for one stance.
pub(crate) struct Ipm6 {
    /// Each point's rows G_y (3 × 6, on the core) and h.
    pub(crate) g: Vec<Matrix3x6<f64>>,
    pub(crate) h: Vec<Vector3<f64>>,
    pub(crate) groups: Vec<Group>,
    pub(crate) bounds: Vec<Bound>,
    /// The extras' cones, their count of unknowns and the degree of all cones.
    pub(crate) cones: Vec<Cone>,
    pub(crate) me: usize,
    degree: f64,
    /// A's first six columns; c's first six entries and the extras'.
    pub(crate) a: Matrix2x6<f64>,
    pub(crate) c: Vector6<f64>,
    pub(crate) ce: Vec<f64>,
    x: Vector6<f64>,
    xe: Vec<f64>,
    y: Vector2<f64>,
    s: Vec<Vector3<f64>>,
    z: Vec<Vector3<f64>>,
    scaling: Vec<Scaling>,
    rc: Vec<Vector3<f64>>,
    t3: Vec<Vector3<f64>>,
    dz: Vec<Vector3<f64>>,
    ds: Vec<Vector3<f64>>,
    bz: Vec<Vector3<f64>>,
    bs: Vec<Vector3<f64>>,
    t2: Vec<Vector3<f64>>,
    /// Work: G x by points, and Gᵀ z on the extras; each point's W⁻¹ G_y.
    gx: Vec<Vector3<f64>>,
    wg: Vec<Matrix3x6<f64>>,
    te: Vec<f64>,
    e: Extras,
    /// Work over the extras' unknowns: the dual residual, a right-hand side, a direction.
    rde: Vec<f64>,
    bxe: Vec<f64>,
    dxe: Vec<f64>,
    cxe: Vec<f64>,
    /// Cholesky factors: L of the core H̃ (lower), and of S = A H̃⁻¹ Aᵀ + Σ A_b W_b² A_bᵀ.
    l: Matrix6<f64>,
    ls: Matrix2<f64>,
    /// H̃⁻¹ A_yᵀ.
    hia: nalgebra::Matrix6x2<f64>,
    best: Solution,
    out: Solution,
    /// The run's state between [`Ipm6::begin`] and [`Ipm6::resume`]: iterations so far, the
    /// best iterate's measure, and whether it paused.
    it: usize,
    best_measure: f64,
    paused: bool,
    /// The iteration last handed over at a pause.
    handed: Option<usize>,
    /// Whether the last run returned an iterate (in `out`).
    answered: bool,
}

/// In-place Cholesky of a small symmetric matrix's lower part, L Lᵀ = M, keeping L's strictly
/// lower part and the reciprocals of its diagonal (the solves below multiply by them, which
/// saves a division per row); false if not positive definite.
/// (nalgebra's `Cholesky` on these fixed sizes made a whole two-feet polygon 147 → 175 µs in
/// `cargo bench`, so this one is kept.)
pub(crate) fn cholesky<const N: usize>(m: &mut nalgebra::SMatrix<f64, N, N>) -> bool {
    for j in 0..N {
        let mut d = m[(j, j)];
        for k in 0..j {
            d -= m[(j, k)] * m[(j, k)];
        }
        if !(d > 0.0) {
            return false;
        }
        let inv = 1.0 / d.sqrt();
        m[(j, j)] = inv;
        for i in j + 1..N {
            let mut v = m[(i, j)];
            for k in 0..j {
                v -= m[(i, k)] * m[(j, k)];
            }
            m[(i, j)] = v * inv;
        }
    }
    true
}

/// Adds to each diagonal entry of `m` what the general solver's factorisation adds before its
/// Cholesky: a relative 1e-14, and 1e-20 of the largest entry.
pub(crate) fn regularise<const N: usize>(m: &mut nalgebra::SMatrix<f64, N, N>) {
    let scale = (0..N).map(|i| m[(i, i)]).fold(0.0, f64::max);
    for i in 0..N {
        let v = m[(i, i)];
        m[(i, i)] += 1e-14 * v + 1e-20 * scale + f64::MIN_POSITIVE;
    }
}

/// Solves L u = b (L from [`cholesky`], with its diagonal's reciprocals).
pub(crate) fn forward<const N: usize>(
    l: &nalgebra::SMatrix<f64, N, N>,
    b: &nalgebra::SVector<f64, N>,
) -> nalgebra::SVector<f64, N> {
    let mut x = *b;
    for i in 0..N {
        let mut v = x[i];
        for k in 0..i {
            v -= l[(i, k)] * x[k];
        }
        x[i] = v * l[(i, i)];
    }
    x
}

/// Solves L U = B in place for every column of B at once.
pub(crate) fn forward_columns<const N: usize, const K: usize>(
    l: &nalgebra::SMatrix<f64, N, N>,
    b: &mut nalgebra::SMatrix<f64, N, K>,
) {
    // Column by column, each row finished (scaled) before it is taken from the rows below: each
    // entry gets the same subtractions in the same order as row by row, on contiguous columns
    // (zero entries of L are subtracted too: no branch in the inner loop; 2% fewer
    // instructions on `limited_four_contacts` than row by row skipping them).
    for c in 0..K {
        let col = &mut b.as_mut_slice()[c * N..(c + 1) * N];
        for k in 0..N {
            let v = col[k] * l[(k, k)];
            col[k] = v;
            for i in k + 1..N {
                col[i] -= l[(i, k)] * v;
            }
        }
    }
}

/// Solves Lᵀ u = b.
pub(crate) fn backward<const N: usize>(
    l: &nalgebra::SMatrix<f64, N, N>,
    b: &nalgebra::SVector<f64, N>,
) -> nalgebra::SVector<f64, N> {
    let mut x = *b;
    for i in (0..N).rev() {
        let mut v = x[i];
        for k in i + 1..N {
            v -= l[(k, i)] * x[k];
        }
        x[i] = v * l[(i, i)];
    }
    x
}

/// Solves L Lᵀ u = b.
pub(crate) fn cholesky_solve<const N: usize>(
    l: &nalgebra::SMatrix<f64, N, N>,
    b: &nalgebra::SVector<f64, N>,
) -> nalgebra::SVector<f64, N> {
    backward(l, &forward(l, b))
}

impl Ipm6 {
    /// The specialised solver for `problem` if it has the support dual's shape, else `None`:
    /// 6 core unknowns and 2 equality rows; first `points` three-dimensional second-order cones
    /// (the points, rows 0 .. 3 `points`); then cones whose rows are −I on the extra columns in
    /// order (rows and columns one to one, h = 0). Columns in one of `problem.groups` may appear
    /// in the point rows but not in A; every other extra column is a bound's, in A but in no
    /// point row. A point row may touch one group only.
    pub(crate) fn new(problem: &Problem, points: usize) -> Option<Self> {
        let (n, p, m) = (problem.c.len(), problem.b.len(), problem.h.len());
        if n < 6 || p != 2 || points == 0 || problem.cones.len() < points {
            return None;
        }
        if problem.cones[..points].iter().any(|c| *c != Cone::Soc(3)) {
            return None;
        }
        let me = n - 6;
        if m != 3 * points + me {
            return None;
        }
        let cones: Vec<Cone> = problem.cones[points..].to_vec();
        // The dual's extra cones have 3, 4 or 6 rows; the warm start's work takes up to 8.
        if cones.iter().any(|c| c.dim() > 8) {
            return None;
        }
        if cones.iter().map(|c| c.dim()).sum::<usize>() != me {
            return None;
        }
        // The extra rows: −I on their columns, nothing else, h = 0.
        for r in 0..me {
            let row = 3 * points + r;
            if problem.h[row] != 0.0 {
                return None;
            }
            for col in 0..n {
                let want = if col == 6 + r { -1.0 } else { 0.0 };
                if problem.g[(row, col)] != want {
                    return None;
                }
            }
        }
        let in_a = |col: usize| (0..2).any(|r| problem.a[(r, col)] != 0.0);
        // Blocks of whole cones: a group per range of `problem.groups`, a bound per other cone.
        let mut groups = Vec::new();
        let mut bounds = Vec::new();
        let mut group_of_col = vec![None; me];
        let (mut off, mut k) = (0, 0);
        while k < cones.len() {
            let col = 6 + off;
            if let Some(&(_, dg)) = problem.groups.iter().find(|&&(g0, _)| g0 == col) {
                let mut dim = 0;
                let first = k;
                while dim < dg && k < cones.len() {
                    dim += cones[k].dim();
                    k += 1;
                }
                if dim != dg || (off..off + dim).any(|c| in_a(6 + c)) {
                    return None;
                }
                for c in off..off + dim {
                    group_of_col[c] = Some(groups.len());
                }
                let force = (cones[first] == Cone::Soc(4)).then_some(first);
                let rest = &cones[first + usize::from(force.is_some())..k];
                let torque = match rest {
                    [] => false,
                    [Cone::Nonneg(6)] => true,
                    _ => return None,
                };
                groups.push(Group {
                    off,
                    dim,
                    force,
                    torque,
                    first_slot: if force.is_some() { 0 } else { 4 },
                    points: 0..0,
                    ub: Vec::new(),
                    slot: [(0, 0.0); SLOTS],
                    hb: Matrix6::zeros(),
                    hby: Matrix6::zeros(),
                    hgg: M10::zeros(),
                    hgy: M10x6::zeros(),
                    yg: M10x6::zeros(),
                    t: V10::zeros(),
                    reduced: None,
                });
                off += dim;
            } else {
                let dim = cones[k].dim();
                let mut at = vec![0.0; dim * 2];
                for i in 0..dim {
                    for r in 0..2 {
                        at[2 * i + r] = problem.a[(r, col + i)];
                    }
                }
                bounds.push(Bound {
                    off,
                    dim,
                    cones: k..k + 1,
                    at,
                    wat: vec![0.0; dim * 2],
                });
                off += dim;
                k += 1;
            }
        }
        let g = (0..points)
            .map(|i| Matrix3x6::from_fn(|r, c| problem.g[(3 * i + r, c)]))
            .collect();
        let h = (0..points)
            .map(|i| Vector3::new(problem.h[3 * i], problem.h[3 * i + 1], problem.h[3 * i + 2]))
            .collect();
        // Each point's group (the one its rows touch, if any); a group's points are consecutive.
        for i in 0..points {
            let mut group = None;
            for c in 0..me {
                if (0..3).any(|r| problem.g[(3 * i + r, 6 + c)] != 0.0) {
                    let gi = group_of_col[c]?;
                    if group.is_some_and(|o| o != gi) {
                        return None;
                    }
                    group = Some(gi);
                }
            }
            let Some(gi) = group else { continue };
            let grp: &mut Group = &mut groups[gi];
            if grp.points.is_empty() {
                grp.points = i..i;
            }
            if grp.points.end != i {
                return None;
            }
            grp.points.end = i + 1;
        }
        // Each group's basis: a slot whose column is zero at every point maps to nothing, one
        // that is ± an earlier basis column at every point maps to it, any other is a new basis
        // column (more than 6: not the dual's structure, left to the general solver).
        for grp in &mut groups {
            let column = |i: usize, j: usize| -> Vector3<f64> {
                Vector3::from_fn(|r, _| problem.g[(3 * i + r, 6 + grp.off + j)])
            };
            let mut basis: Vec<usize> = Vec::new();
            for j in 0..grp.dim {
                let all = |f: &dyn Fn(usize) -> bool| grp.points.clone().all(f);
                let slot = grp.first_slot + j;
                if all(&|i| column(i, j) == Vector3::zeros()) {
                    grp.slot[slot] = (0, 0.0);
                } else if let Some((b, sign)) = basis.iter().enumerate().find_map(|(b, &jb)| {
                    [1.0, -1.0]
                        .into_iter()
                        .find(|&sg| all(&|i| column(i, j) == column(i, jb) * sg))
                        .map(|sg| (b, sg))
                }) {
                    grp.slot[slot] = (b, sign);
                } else {
                    if basis.len() == 6 {
                        return None;
                    }
                    grp.slot[slot] = (basis.len(), 1.0);
                    basis.push(j);
                }
            }
            grp.reduced = Reduced::of(grp.force.is_some(), grp.torque, &grp.slot);
            grp.ub = grp
                .points
                .clone()
                .map(|i| {
                    let mut u = Matrix3x6::zeros();
                    for (b, &j) in basis.iter().enumerate() {
                        u.set_column(b, &column(i, j));
                    }
                    u
                })
                .collect();
        }
        #[allow(clippy::cast_precision_loss)]
        let degree = (points + cones.iter().map(|c| c.degree()).sum::<usize>()) as f64;
        let zero3 = vec![Vector3::zeros(); points];
        let solution = || Solution {
            x: nalgebra::DVector::zeros(n),
            y: nalgebra::DVector::zeros(2),
            z: nalgebra::DVector::zeros(m),
            s: nalgebra::DVector::zeros(m),
            iterations: 0,
        };
        let ve = vec![0.0; me];
        Some(Self {
            g,
            h,
            gx: zero3.clone(),
            wg: vec![Matrix3x6::zeros(); points],
            te: ve.clone(),
            groups,
            bounds,
            e: Extras::new(me, cones.len()),
            cones,
            me,
            degree,
            a: Matrix2x6::from_fn(|r, c| problem.a[(r, c)]),
            c: Vector6::from_fn(|i, _| problem.c[i]),
            ce: (6..n).map(|i| problem.c[i]).collect(),
            x: Vector6::zeros(),
            xe: ve.clone(),
            y: Vector2::zeros(),
            s: zero3.clone(),
            z: zero3.clone(),
            scaling: vec![Scaling::default(); points],
            rc: zero3.clone(),
            t3: zero3.clone(),
            dz: zero3.clone(),
            ds: zero3.clone(),
            bz: zero3.clone(),
            bs: zero3.clone(),
            t2: zero3,
            rde: ve.clone(),
            bxe: ve.clone(),
            dxe: ve.clone(),
            cxe: ve,
            l: Matrix6::zeros(),
            ls: Matrix2::zeros(),
            hia: nalgebra::Matrix6x2::zeros(),
            best: solution(),
            out: solution(),
            it: 0,
            best_measure: f64::INFINITY,
            paused: false,
            handed: None,
            answered: false,
        })
    }

    fn store(&self, to: &mut Solution, iterations: usize) {
        to.x.fixed_rows_mut::<6>(0).copy_from(&self.x);
        to.x.rows_mut(6, self.me).copy_from_slice(&self.xe);
        to.y.copy_from_slice(self.y.as_slice());
        let k = self.g.len();
        for (i, (s, z)) in self.s.iter().zip(&self.z).enumerate() {
            to.s.fixed_rows_mut::<3>(3 * i).copy_from(s);
            to.z.fixed_rows_mut::<3>(3 * i).copy_from(z);
        }
        to.s.rows_mut(3 * k, self.me).copy_from_slice(&self.e.s);
        to.z.rows_mut(3 * k, self.me).copy_from_slice(&self.e.z);
        to.iterations = iterations;
    }

    /// G x by points (the extra rows' −x aside) into `out`.
    pub(crate) fn g_mul(
        g: &[Matrix3x6<f64>],
        groups: &[Group],
        x: &Vector6<f64>,
        xe: &[f64],
        out: &mut [Vector3<f64>],
    ) {
        for (o, gi) in out.iter_mut().zip(g) {
            *o = gi * x;
        }
        for grp in groups {
            let u = grp.to_basis(&grp.gather(xe));
            for (o, ub) in out[grp.points.clone()].iter_mut().zip(&grp.ub) {
                *o += ub * u;
            }
        }
    }

    /// Adds the point rows' Gᵀ z to the core `out` and the extras `oute`.
    pub(crate) fn g_tr_add(
        g: &[Matrix3x6<f64>],
        groups: &[Group],
        z: &[Vector3<f64>],
        out: &mut Vector6<f64>,
        oute: &mut [f64],
    ) {
        for (gi, zi) in g.iter().zip(z) {
            *out += gi.transpose() * zi;
        }
        for grp in groups {
            let mut u = Vector6::zeros();
            for (ub, zi) in grp.ub.iter().zip(&z[grp.points.clone()]) {
                u += ub.transpose() * zi;
            }
            for j in 0..grp.dim {
                let (b, sign) = grp.slot[grp.first_slot + j];
                oute[grp.off + j] += sign * u[b];
            }
        }
    }

    /// A x with the extras.
    pub(crate) fn a_mul(&self, x: &Vector6<f64>, xe: &[f64]) -> Vector2<f64> {
        let mut v = self.a * x;
        for b in &self.bounds {
            for i in 0..b.dim {
                v[0] += b.at[2 * i] * xe[b.off + i];
                v[1] += b.at[2 * i + 1] * xe[b.off + i];
            }
        }
        v
    }

    /// Adds Aᵀ y to the extras `oute` (the bounds' columns).
    pub(crate) fn a_tr_add_extras(&self, y: &Vector2<f64>, oute: &mut [f64]) {
        for b in &self.bounds {
            for i in 0..b.dim {
                oute[b.off + i] += b.at[2 * i] * y[0] + b.at[2 * i + 1] * y[1];
            }
        }
    }

    /// u ← W u (`inverse`: W⁻¹ u) on the extras' rows.
    fn extras_apply(&self, inverse: bool, u: &mut [f64]) {
        ops::apply(&self.cones, &self.e.w, &self.e.beta, inverse, u);
    }

    /// Forgets the last run: no iterations, no best iterate, nothing handed over.
    fn restart(&mut self) {
        self.best_measure = f64::INFINITY;
        self.it = 0;
        self.handed = None;
    }

    /// Solves the problem given to [`Ipm6::new`] with equality right-hand side `b` (the only
    /// data that changes between directions), as [`crate::ipm::Ipm::solve`] does, but pausing at
    /// the first iterate with μ below `pause` (if `pause` is positive): that iterate is returned,
    /// [`Ipm6::paused`] is true, and [`Ipm6::resume`] goes on from it.
    pub(crate) fn begin(
        &mut self,
        b: &Vector2<f64>,
        opt: &Options,
        pause: f64,
    ) -> Option<&Solution> {
        let k = self.g.len();
        self.restart();
        self.x = Vector6::zeros();
        self.xe.fill(0.0);
        self.y = Vector2::zeros();
        for i in 0..k {
            self.s[i] = Vector3::x();
            self.z[i] = Vector3::x();
        }
        self.e.s.fill(0.0);
        ops::add_identity(&self.cones, 1.0, &mut self.e.s);
        self.e.z.copy_from_slice(&self.e.s);
        self.resume(b, opt, pause)
    }

    /// As [`Ipm6::begin`], but from a Newton start (w, x, ν, laid out as
    /// [`crate::ssn::Ssn::start_from`] writes it, typically a neighbouring direction's answer):
    /// s = Π(w) and z = Π(−w), each moved `shift` along its cone's axis so that it is strictly
    /// inside, and x, y as given.
    pub(crate) fn begin_warm(
        &mut self,
        b: &Vector2<f64>,
        opt: &Options,
        pause: f64,
        start: &[f64],
        shift: f64,
    ) -> Option<&Solution> {
        let (k, me) = (self.g.len(), self.me);
        let m = 3 * k + me;
        self.restart();
        let mut ubar = [0.0; 8];
        for i in 0..k {
            let w = &start[3 * i..3 * i + 3];
            let (s, z) = (self.s[i].as_mut_slice(), self.z[i].as_mut_slice());
            project_soc(w, s, z, &mut ubar[..3]);
        }
        let w = &start[3 * k..m];
        let mut off = 0;
        for cone in &self.cones {
            let r = off..off + cone.dim();
            match cone {
                Cone::Nonneg(_) => {
                    for j in r.clone() {
                        self.e.s[j] = w[j].max(0.0);
                        self.e.z[j] = (-w[j]).max(0.0);
                    }
                }
                Cone::Soc(d) => {
                    let (s, z) = (&mut self.e.s[r.clone()], &mut self.e.z[r.clone()]);
                    project_soc(&w[r.clone()], s, z, &mut ubar[..*d]);
                }
            }
            off = r.end;
        }
        self.shift_and_resume(b, opt, pause, &start[m..], shift)
    }

    /// As [`Ipm6::begin_warm`], but from slacks `s` and multipliers `z` given apart (each of
    /// the 3 k + extras cone rows) and x, ν laid out after them as in a Newton start; each
    /// moved `shift` along its cone's axis.
    pub(crate) fn begin_point(
        &mut self,
        b: &Vector2<f64>,
        opt: &Options,
        pause: f64,
        (s, z): (&[f64], &[f64]),
        xy: &[f64],
        shift: f64,
    ) -> Option<&Solution> {
        let (k, me) = (self.g.len(), self.me);
        let m = 3 * k + me;
        self.restart();
        for i in 0..k {
            self.s[i] = Vector3::from_column_slice(&s[3 * i..3 * i + 3]);
            self.z[i] = Vector3::from_column_slice(&z[3 * i..3 * i + 3]);
        }
        self.e.s.copy_from_slice(&s[3 * k..m]);
        self.e.z.copy_from_slice(&z[3 * k..m]);
        self.shift_and_resume(b, opt, pause, xy, shift)
    }

    /// The warm starts' common end: x, ν from `xy` (laid out as after a Newton start's w), every
    /// s and z moved `shift` along its cone's axis, then [`Ipm6::resume`].
    fn shift_and_resume(
        &mut self,
        b: &Vector2<f64>,
        opt: &Options,
        pause: f64,
        xy: &[f64],
        shift: f64,
    ) -> Option<&Solution> {
        let me = self.me;
        self.x = Vector6::from_column_slice(&xy[..6]);
        self.xe.copy_from_slice(&xy[6..6 + me]);
        self.y = Vector2::from_column_slice(&xy[6 + me..]);
        for (s, z) in self.s.iter_mut().zip(&mut self.z) {
            s.x += shift;
            z.x += shift;
        }
        ops::add_identity(&self.cones, shift, &mut self.e.s);
        ops::add_identity(&self.cones, shift, &mut self.e.z);
        self.resume(b, opt, pause)
    }

    /// Whether the last [`Ipm6::begin`] or [`Ipm6::resume`] returned a paused iterate.
    pub(crate) fn paused(&self) -> bool {
        self.paused
    }

    /// What the last [`Ipm6::begin`] or [`Ipm6::resume`] returned, if anything.
    pub(crate) fn last(&self) -> Option<&Solution> {
        self.answered.then_some(&self.out)
    }

    /// Goes on from a paused iterate (or, from [`Ipm6::begin`], from the cones' centres),
    /// pausing again below `pause` (as [`Ipm6::begin`]).
    pub(crate) fn resume(
        &mut self,
        b: &Vector2<f64>,
        opt: &Options,
        pause: f64,
    ) -> Option<&Solution> {
        let k = self.g.len();
        self.paused = false;
        let mut best_measure = self.best_measure;
        while self.it < opt.max_iterations {
            let it = self.it;
            self.it += 1;
            // Residuals: c + Aᵀy + Gᵀz, A x − b, G x + s − h.
            let mut rd = self.c + self.a.transpose() * self.y;
            let mut rde = std::mem::take(&mut self.rde);
            for i in 0..self.me {
                rde[i] = self.ce[i] - self.e.z[i];
            }
            self.a_tr_add_extras(&self.y, &mut rde);
            Self::g_tr_add(&self.g, &self.groups, &self.z, &mut rd, &mut rde);
            let rp = self.a_mul(&self.x, &self.xe) - b;
            let mut feas = rd.amax().max(amax(&rde)).max(rp.amax());
            self.rde = rde;
            let mut gap = 0.0;
            Self::g_mul(&self.g, &self.groups, &self.x, &self.xe, &mut self.gx);
            for i in 0..k {
                self.rc[i] = self.gx[i] + self.s[i] - self.h[i];
                feas = feas.max(self.rc[i].amax());
                gap += self.s[i].dot(&self.z[i]);
            }
            for i in 0..self.me {
                self.e.rc[i] = self.e.s[i] - self.xe[i];
            }
            feas = feas.max(amax(&self.e.rc));
            gap += dot(&self.e.s, &self.e.z);
            if !(gap.is_finite() && feas.is_finite()) {
                break;
            }
            if feas <= opt.feasibility && gap <= opt.gap {
                self.answered = true;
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
            let mu = gap / self.degree;
            // Each iterate is handed over once, and not the start (a warm start is an answer
            // Newton's method has been given already).
            if mu < pause && it > 0 && self.handed != Some(it) {
                self.handed = Some(it);
                self.best_measure = best_measure;
                self.it -= 1;
                self.paused = true;
                self.answered = true;
                let mut out = std::mem::take(&mut self.out);
                self.store(&mut out, it);
                self.out = out;
                return Some(&self.out);
            }
            let refine = mu
                < if pause > 0.0 {
                    PAUSED_REFINE_BELOW
                } else {
                    REFINE_BELOW
                };
            // Scaling, the reduced matrix and its factors.
            let mut inside = true;
            for i in 0..k {
                let Some(w) = Scaling::new(&self.s[i], &self.z[i]) else {
                    inside = false;
                    break;
                };
                self.scaling[i] = w;
            }
            inside = inside
                && ops::scale(
                    &self.cones,
                    &self.e.s,
                    &self.e.z,
                    &mut self.e.w,
                    &mut self.e.beta,
                    &mut self.e.lambda,
                );
            if !inside || !self.factor() {
                break;
            }
            // Predictor: d_s = λ ∘ λ.
            for i in 0..k {
                let l = &self.scaling[i].lambda;
                self.t3[i] = jordan(l, l);
            }
            ops::jordan(&self.cones, &self.e.lambda, &self.e.lambda, &mut self.e.t3);
            // The affine direction is used only through its Δs, Δz (the step and σ below).
            if self.direction(&rd, &rp, refine).is_none() {
                break;
            }
            let mut alpha = 1.0f64;
            for i in 0..k {
                alpha = max_step(&self.s[i], &self.ds[i], alpha);
                alpha = max_step(&self.z[i], &self.dz[i], alpha);
            }
            alpha = ops::max_step(&self.cones, &self.e.s, &self.e.ds, alpha);
            alpha = ops::max_step(&self.cones, &self.e.z, &self.e.dz, alpha);
            let mut after: f64 = (0..k)
                .map(|i| (self.s[i] + self.ds[i] * alpha).dot(&(self.z[i] + self.dz[i] * alpha)))
                .sum();
            for i in 0..self.me {
                after +=
                    (self.e.s[i] + alpha * self.e.ds[i]) * (self.e.z[i] + alpha * self.e.dz[i]);
            }
            let sigma = (after / gap).clamp(0.0, 1.0).powi(3);
            // Corrector: d_s = λ∘λ + (W⁻¹Δs_a) ∘ (W Δz_a) − σ μ e.
            for i in 0..k {
                let w = &self.scaling[i];
                let mut t =
                    jordan(&w.winv(&self.ds[i]), &w.w(&self.dz[i])) + jordan(&w.lambda, &w.lambda);
                t.x -= sigma * mu;
                self.t3[i] = t;
            }
            {
                let mut e = std::mem::take(&mut self.e.u1);
                let mut f = std::mem::take(&mut self.e.u2);
                e.copy_from_slice(&self.e.ds);
                self.extras_apply(true, &mut e);
                f.copy_from_slice(&self.e.dz);
                self.extras_apply(false, &mut f);
                ops::jordan(&self.cones, &e, &f, &mut self.e.t3);
                ops::jordan(&self.cones, &self.e.lambda, &self.e.lambda, &mut e);
                for i in 0..self.me {
                    self.e.t3[i] += e[i];
                }
                ops::add_identity(&self.cones, -sigma * mu, &mut self.e.t3);
                self.e.u1 = e;
                self.e.u2 = f;
            }
            let Some((dx, dy)) = self.direction(&rd, &rp, refine) else {
                break;
            };
            // Any step past 1 / 0.995 is taken as 1 below, so the search stops there.
            let mut step = 1.0 / 0.995;
            for i in 0..k {
                step = max_step(&self.s[i], &self.ds[i], step);
                step = max_step(&self.z[i], &self.dz[i], step);
            }
            step = ops::max_step(&self.cones, &self.e.s, &self.e.ds, step);
            step = ops::max_step(&self.cones, &self.e.z, &self.e.dz, step);
            let alpha = (0.995 * step).min(1.0);
            if !(alpha > 0.0) {
                break;
            }
            self.x += dx * alpha;
            self.y += dy * alpha;
            for i in 0..self.me {
                self.xe[i] += alpha * self.dxe[i];
                self.e.s[i] += alpha * self.e.ds[i];
                self.e.z[i] += alpha * self.e.dz[i];
            }
            for i in 0..k {
                self.s[i] += self.ds[i] * alpha;
                self.z[i] += self.dz[i] * alpha;
            }
        }
        self.best_measure = best_measure;
        self.answered = best_measure <= 10.0;
        if self.answered {
            let (out, best) = (&mut self.out, &self.best);
            copy_solution(best, out);
        }
        self.answered.then_some(&self.out)
    }

    /// Forms and factors the reduced matrix: each group's block (regularised per diagonal entry
    /// as the general solver does) and its elimination onto the core H̃, the core, and the
    /// Schur complement S of the equality rows with the bounds' part.
    fn factor(&mut self) -> bool {
        let mut hm = Matrix6::zeros();
        // Each group's H_gg starts from its own cones' W⁻² (identity on missing slots), its
        // H_gy from zero.
        for g in &mut self.groups {
            // The basis elimination reads only the force block and the torque diagonal, both
            // set below.
            if g.reduced.is_none() {
                g.hgg = M10::identity();
                g.hgy = M10x6::zeros();
            }
            if let Some(k) = g.force {
                let o = g.off;
                let v = Vector4::new(
                    self.e.w[o],
                    self.e.w[o + 1],
                    self.e.w[o + 2],
                    self.e.w[o + 3],
                );
                let jvv = Vector4::new(v.x, -v.y, -v.z, -v.w);
                let j = Matrix4::from_diagonal(&Vector4::new(1.0, -1.0, -1.0, -1.0));
                let winv = (jvv * jvv.transpose() * 2.0 - j) / self.e.beta[k];
                g.hgg.fixed_view_mut::<4, 4>(0, 0).copy_from(&(winv * winv));
            }
            if g.torque {
                let o = g.off + g.dim - 6;
                for i in 0..6 {
                    let w = self.e.w[o + i];
                    g.hgg[(4 + i, 4 + i)] = 1.0 / (w * w);
                }
            }
        }
        for ((g, w), wg) in self.g.iter().zip(&self.scaling).zip(&mut self.wg) {
            *wg = w.winv_block(g);
            hm += wg.transpose() * *wg;
        }
        for grp in &mut self.groups {
            grp.hb = Matrix6::zeros();
            grp.hby = Matrix6::zeros();
            for (i, ub) in grp.points.clone().zip(&grp.ub) {
                let wg = &self.wg[i];
                let wub = self.scaling[i].winv_block(ub);
                grp.hby += wub.tr_mul(wg);
                grp.hb += wub.tr_mul(&wub);
            }
            if grp.reduced.is_some() {
                continue;
            }
            // Back to slots: H[s, t] += σ_s σ_t H_b[b_s, b_t], H_gy[s, :] += σ_s H_by[b_s, :].
            for s in 0..SLOTS {
                let (bs, ss) = grp.slot[s];
                if ss == 0.0 {
                    continue;
                }
                for c in 0..6 {
                    grp.hgy[(s, c)] += ss * grp.hby[(bs, c)];
                }
                for t in 0..SLOTS {
                    let (bt, st) = grp.slot[t];
                    grp.hgg[(s, t)] += ss * st * grp.hb[(bs, bt)];
                }
            }
        }
        // Eliminate the groups: H̃ = H_yy − Σ H_gyᵀ H_gg⁻¹ H_gy.
        for g in &mut self.groups {
            if let Some(r) = &mut g.reduced {
                let Some(yy) = r.factor(&g.hgg, &g.hb, &g.hby) else {
                    return false;
                };
                hm -= yy;
                continue;
            }
            regularise(&mut g.hgg);
            if !cholesky(&mut g.hgg) {
                return false;
            }
            // With H_gg = L Lᵀ and Y = L⁻¹ H_gy: H_gyᵀ H_gg⁻¹ H_gy = Yᵀ Y.
            g.yg = g.hgy;
            forward_columns(&g.hgg, &mut g.yg);
            hm -= g.yg.tr_mul(&g.yg);
        }
        regularise(&mut hm);
        if !cholesky(&mut hm) {
            return false;
        }
        self.l = hm;
        for r in 0..2 {
            let col = cholesky_solve(&self.l, &self.a.row(r).transpose());
            self.hia.set_column(r, &col);
        }
        let mut s = self.a * self.hia;
        for bi in 0..self.bounds.len() {
            let (off, dim, cones) = {
                let b = &self.bounds[bi];
                (b.off, b.dim, b.cones.clone())
            };
            let mut col = [0.0; 4];
            for r in 0..2 {
                let col = &mut col[..dim];
                for i in 0..dim {
                    col[i] = self.bounds[bi].at[2 * i + r];
                }
                let w = &self.e.w[off..off + dim];
                let beta = &self.e.beta[cones.clone()];
                let cs = &self.cones[cones.clone()];
                ops::apply(cs, w, beta, false, col);
                ops::apply(cs, w, beta, false, col);
                for i in 0..dim {
                    self.bounds[bi].wat[2 * i + r] = col[i];
                }
            }
            let b = &self.bounds[bi];
            for r in 0..2 {
                for c in 0..2 {
                    s[(r, c)] += (0..dim)
                        .map(|i| b.at[2 * i + r] * b.wat[2 * i + c])
                        .sum::<f64>();
                }
            }
        }
        if !cholesky(&mut s) {
            return false;
        }
        self.ls = s;
        true
    }

    /// Solves [H Aᵀ; A 0] [x; y] = [r1; r2] with the extras' part of x in `r1e` (replaced by
    /// their solution).
    fn kkt(
        &mut self,
        r1: &Vector6<f64>,
        r1e: &mut [f64],
        r2: &Vector2<f64>,
    ) -> (Vector6<f64>, Vector2<f64>) {
        // Groups: r̃ = r_y − Σ H_gyᵀ H_gg⁻¹ r_g.
        let mut r = *r1;
        for g in &mut self.groups {
            g.t = g.gather(r1e);
            if let Some(red) = &mut g.reduced {
                r -= red.forward(&g.t);
                continue;
            }
            // a = L⁻¹ r_g; H_gyᵀ H_gg⁻¹ r_g = Yᵀ a.
            g.t = forward(&g.hgg, &g.t);
            r -= g.yg.tr_mul(&g.t);
        }
        let t = cholesky_solve(&self.l, &r);
        let mut rhs = self.a * t - r2;
        for b in &self.bounds {
            for i in 0..b.dim {
                // A_b W_b² r_b (W² symmetric, so rows of W²Aᵀ).
                rhs[0] += b.wat[2 * i] * r1e[b.off + i];
                rhs[1] += b.wat[2 * i + 1] * r1e[b.off + i];
            }
        }
        let y = cholesky_solve(&self.ls, &rhs);
        let x = t - self.hia * y;
        for g in &self.groups {
            // u = H_gg⁻¹ (r_g − H_gy x) = L⁻ᵀ (a − Y x).
            let u = match &g.reduced {
                Some(red) => red.recover(&g.t, &x),
                None => backward(&g.hgg, &(g.t - g.yg * x)),
            };
            for j in 0..g.dim {
                r1e[g.off + j] = u[g.first_slot + j];
            }
        }
        for b in &self.bounds {
            // x_b = W_b² (r_b − A_bᵀ y).
            let mut u = [0.0; 4];
            for i in 0..b.dim {
                u[i] = r1e[b.off + i] - b.at[2 * i] * y[0] - b.at[2 * i + 1] * y[1];
            }
            let (w, beta, cs) = (
                &self.e.w[b.off..b.off + b.dim],
                &self.e.beta[b.cones.clone()],
                &self.cones[b.cones.clone()],
            );
            ops::apply(cs, w, beta, false, &mut u[..b.dim]);
            ops::apply(cs, w, beta, false, &mut u[..b.dim]);
            r1e[b.off..b.off + b.dim].copy_from_slice(&u[..b.dim]);
        }
        (x, y)
    }

    /// The direction for the complementarity target in `t3` (as the general solver's
    /// `direction`): Δx, Δy returned, the extras' Δx into `dxe`, Δz, Δs into `dz`, `ds`.
    fn direction(
        &mut self,
        rd: &Vector6<f64>,
        rp: &Vector2<f64>,
        refine: bool,
    ) -> Option<(Vector6<f64>, Vector2<f64>)> {
        let k = self.g.len();
        let me = self.me;
        let mut bx = -rd;
        let mut bxe = std::mem::take(&mut self.bxe);
        let mut cxe = std::mem::take(&mut self.cxe);
        let mut u1 = std::mem::take(&mut self.e.u1);
        for i in 0..me {
            bxe[i] = -self.rde[i];
        }
        let mut by = -rp;
        let mut size = bx.amax().max(amax(&bxe)).max(by.amax());
        for i in 0..k {
            self.bz[i] = -self.rc[i];
            self.bs[i] = -self.scaling[i].divide(&self.t3[i]);
            size = size.max(self.bz[i].amax()).max(self.bs[i].amax());
        }
        ops::divide(&self.cones, &self.e.lambda, &self.e.t3, &mut self.e.bs);
        for i in 0..me {
            self.e.bs[i] = -self.e.bs[i];
            self.e.bz[i] = -self.e.rc[i];
        }
        size = size.max(amax(&self.e.bs)).max(amax(&self.e.bz));
        let size = 1.0 + size;
        let (mut dx, mut dy) = (Vector6::zeros(), Vector2::zeros());
        for i in 0..k {
            self.dz[i] = Vector3::zeros();
            self.ds[i] = Vector3::zeros();
        }
        self.dxe.fill(0.0);
        self.e.dz.fill(0.0);
        self.e.ds.fill(0.0);
        for round in 0..if refine { ROUNDS } else { 1 } {
            if round > 0 {
                // Residuals of the full system at the current direction.
                bx = -rd - self.a.transpose() * dy;
                for i in 0..me {
                    bxe[i] = -self.rde[i] + self.e.dz[i];
                }
                let neg_dy = -dy;
                self.a_tr_add_extras(&neg_dy, &mut bxe);
                let mut gtz = Vector6::zeros();
                self.te.fill(0.0);
                Self::g_tr_add(&self.g, &self.groups, &self.dz, &mut gtz, &mut self.te);
                bx -= gtz;
                for i in 0..me {
                    bxe[i] -= self.te[i];
                }
                by = -rp - self.a_mul(&dx, &self.dxe);
                Self::g_mul(&self.g, &self.groups, &dx, &self.dxe, &mut self.gx);
                let mut residual = bx.amax().max(amax(&bxe)).max(by.amax());
                for i in 0..k {
                    let w = &self.scaling[i];
                    self.bz[i] = -self.rc[i] - self.gx[i] - self.ds[i];
                    self.bs[i] = -w.divide(&self.t3[i]) - w.winv(&self.ds[i]) - w.w(&self.dz[i]);
                    residual = residual.max(self.bz[i].amax()).max(self.bs[i].amax());
                }
                ops::divide(&self.cones, &self.e.lambda, &self.e.t3, &mut self.e.bs);
                u1.copy_from_slice(&self.e.ds);
                self.extras_apply(true, &mut u1);
                for i in 0..me {
                    self.e.bz[i] = -self.e.rc[i] + self.dxe[i] - self.e.ds[i];
                    self.e.bs[i] = -self.e.bs[i] - u1[i];
                }
                u1.copy_from_slice(&self.e.dz);
                self.extras_apply(false, &mut u1);
                for i in 0..me {
                    self.e.bs[i] -= u1[i];
                }
                residual = residual.max(amax(&self.e.bz)).max(amax(&self.e.bs));
                if residual <= REFINED * size {
                    break;
                }
            }
            // G Δx − W² Δz = bz − W bs =: r3; (Gᵀ W⁻² G) Δx + Aᵀ Δy = bx + Gᵀ W⁻² r3.
            let mut top = bx;
            cxe.copy_from_slice(&bxe);
            for i in 0..k {
                let w = &self.scaling[i];
                self.t2[i] = self.bz[i] - w.w(&self.bs[i]);
                self.gx[i] = w.winv(&w.winv(&self.t2[i]));
            }
            Self::g_tr_add(&self.g, &self.groups, &self.gx, &mut top, &mut cxe);
            self.e.t2.copy_from_slice(&self.e.bs);
            let mut t2 = std::mem::take(&mut self.e.t2);
            self.extras_apply(false, &mut t2);
            for i in 0..me {
                t2[i] = self.e.bz[i] - t2[i];
            }
            u1.copy_from_slice(&t2);
            self.extras_apply(true, &mut u1);
            self.extras_apply(true, &mut u1);
            for i in 0..me {
                cxe[i] -= u1[i]; // G_e = −I
            }
            let (cx, cy) = self.kkt(&top, &mut cxe, &by);
            Self::g_mul(&self.g, &self.groups, &cx, &cxe, &mut self.gx);
            for i in 0..k {
                let w = &self.scaling[i];
                let gdx = self.gx[i];
                self.dz[i] += w.winv(&w.winv(&(gdx - self.t2[i])));
                self.ds[i] += self.bz[i] - gdx;
            }
            for i in 0..me {
                u1[i] = -cxe[i] - t2[i];
            }
            self.extras_apply(true, &mut u1);
            self.extras_apply(true, &mut u1);
            for i in 0..me {
                self.e.dz[i] += u1[i];
                self.e.ds[i] += self.e.bz[i] + cxe[i];
                self.dxe[i] += cxe[i];
            }
            self.e.t2 = t2;
            dx += cx;
            dy += cy;
        }
        self.bxe = bxe;
        self.cxe = cxe;
        self.e.u1 = u1;
        let finite = dx.iter().chain(dy.iter()).all(|x| x.is_finite())
            && self.dz.iter().all(|v| v.iter().all(|x| x.is_finite()))
            && self.dxe.iter().chain(&self.e.dz).all(|x| x.is_finite());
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
        assert!((jordan(&l, &w.divide(&u)) - u).amax() < 1e-12);
    }
}
