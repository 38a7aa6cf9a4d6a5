//! A semismooth Newton method on the optimality conditions of a small cone program
//!
//!   min cᵀx   s.t.   A x = b,   G x + s = h,   s ∈ K   (K: orthants and Q = {u₀ ≥ ‖u₁‖}),
//!
//! started from the answer of a neighbouring program (the support problem of a nearby direction:
//! only b changes). It is the interior-point method's fast path, not a replacement: a start that
//! does not lead to an answer within a few steps is dropped and the interior-point method of
//! [`crate::ipm6`] or [`crate::ipm`] solves the program, and the caller certifies every answer
//! (forces, limits, gap) whichever method found it.
//!
//! # Formulation
//! One unknown w per cone row stands for both the slack and the multiplier: s = Π(w) and
//! z = Π(−w), Π the projection onto K (self-dual). By Moreau's decomposition, w = Π(w) − Π(−w)
//! with the two parts orthogonal, so s ∈ K, z ∈ K and sᵀz = 0 hold exactly for every w, and the
//! optimality conditions become
//!
//!   r₁ = h − G x − Π(w) = 0,   r₂ = c + Aᵀν + Gᵀ Π(−w) = 0,   r₃ = A x − b = 0,
//!
//! piecewise smooth in w. Newton's step uses P ∈ ∂Π(w), a generalised Jacobian:
//! - an orthant entry: 1 if w > 0, else 0;
//! - a cone, with λ₁ = w₀ − ‖w̄‖, λ₂ = w₀ + ‖w̄‖ and ū = w̄/‖w̄‖: P = I if λ₁ ≥ 0 (the multiplier
//!   is zero), P = 0 if λ₂ ≤ 0 (the slack is zero), and otherwise 1 along e₂ = (1, ū)/√2, 0 along
//!   e₁ = (1, −ū)/√2 and τ = λ₂/(λ₂ − λ₁) across (the space orthogonal to both).
//!
//! The linearised system is P dw = r₁ − G dx, Aᵀ dν + Gᵀ (P − I) dw = −r₂, A dx = −r₃. With
//! P = Σ pₖ qₖ qₖᵀ, eliminating dw = P⁺ (r₁ − G dx) leaves
//!
//!   (H + ρ AᵀA) dx + Aᵀ dν = −r₂ + Gᵀ D r₁ − ρ Aᵀ r₃,   A dx = −r₃,
//!
//! with D = Σ ((1 − pₖ)/pₖ) qₖ qₖᵀ and H = Gᵀ D G. This is a weighted least-squares system:
//! - the weight is (1 − τ)/τ across a cone whose slack and multiplier are both nonzero (its
//!   curvature);
//! - the weight is 1/p along each direction with pₖ = 0 (a row that must stay on the cone's
//!   boundary, or at zero), with p the residual times the caller's factor (see [`newton`]),
//!   kept within [[`PENALTY`], [`MAX_PENALTY`]]: the
//!   step treats P's null directions as pₖ = p. Where the start's active cones are not the
//!   answer's, the rows held at zero may ask more of x than it can give, and dw = P⁺(r₁ − G dx)
//!   along them is that mismatch over p. With p = 1e-10 fixed, one such step sent the residual
//!   from 1e-3 to 1e6 on the limited stances; p shrinking with the residual keeps those steps
//!   bounded far from an answer and the convergence quadratic near one. Measured with
//!   `polygon_stats` against a fixed 1e-10: more directions answered from a neighbour (the ramp
//!   17 of 25 instead of 12, four limited contacts 63 of 105 instead of 49), 4-30% less time;
//! - ρ AᵀA is exact, since A dx = −r₃. It and a proximal term proportional to the residual keep
//!   H positive definite where A alone pins x.
//!
//! Each step is taken whole. Near an answer with the same active cones as the start the
//! convergence is quadratic. A start from another active set usually shows it in the first step
//! or two, where the residual grows; the method then gives up at once (one step may grow the
//! residual, by at most [`GRACE`] times the start's, since a step that changes the active set
//! often does).

#![allow(clippy::many_single_char_names)] // the textbook's s, z, w
#![allow(clippy::needless_range_loop)] // small dense blocks read as indexed loops

use nalgebra::DVector;

use crate::ipm::{cone_rows, eliminable_groups, Cone, Factor, Problem, Solution};

/// The smallest penalty p: 1/p is the weight of a direction with pₖ = 0 near an answer. The
/// multipliers recovered along it (u/p) carry a relative error of about 1e-16/p, which only
/// slows the convergence by that factor per step. Measured on the shipped stances, 1e-4 to 1e-10
/// answer the same directions.
pub(crate) const PENALTY: f64 = 1e-10;
/// The largest penalty p. A step takes p equal to the residual times the caller's factor,
/// within [[`PENALTY`], `MAX_PENALTY`].
pub(crate) const MAX_PENALTY: f64 = 1e-2;
/// The proximal term: this times the residual, and at least [`PROXIMAL_FLOOR`].
pub(crate) const PROXIMAL: f64 = 1e-3;
pub(crate) const PROXIMAL_FLOOR: f64 = 1e-12;
/// ρ, the weight of AᵀA.
pub(crate) const AUGMENT: f64 = 1.0;
/// Steps before giving up.
const MAX_STEPS: usize = 8;
/// The one step allowed to grow the residual may take it to this many times the start's.
const GRACE: f64 = 10.0;

/// One cone's rows of G over the columns they touch.
struct Block {
    row: usize,
    dim: usize,
    soc: bool,
    cols: Vec<usize>,
    /// dim × cols.len(), row-major.
    g: Vec<f64>,
    /// Its set of columns (blocks with the same columns share one).
    set: usize,
}

/// A set of columns that blocks share (a contact's points: y and its limits' multipliers),
/// with the blocks' summed share of H over it (lower part).
struct ColumnSet {
    cols: Vec<usize>,
    local: Vec<f64>,
    used: bool,
}

/// Where a cone's w lies, which fixes its P.
#[derive(Clone, Copy, PartialEq)]
pub(crate) enum Piece {
    /// λ₁ ≥ 0: P = I.
    Inside,
    /// λ₂ ≤ 0: P = 0.
    Polar,
    /// Otherwise, with τ.
    Boundary(f64),
}

/// An orthonormal basis of the directions across a cone's boundary ray at w: the vectors
/// (0, t) with t ⟂ ū in the tail, for `ubar` the cone's rows with ū after the first (Gram–Schmidt
/// on the tail's unit vectors). The basis, and how many of its rows are filled (dim − 2).
fn across_basis(ubar: &[f64]) -> ([[f64; 8]; 8], usize) {
    let d = ubar.len();
    let mut basis = [[0.0; 8]; 8];
    let mut found = 0;
    for e in 1..d {
        if found == d - 2 {
            break;
        }
        let mut t = [0.0; 8];
        t[e] = 1.0;
        for j in 1..d {
            t[j] -= ubar[e] * ubar[j];
        }
        for bv in &basis[..found] {
            let dot: f64 = (1..d).map(|j| bv[j] * t[j]).sum();
            for j in 1..d {
                t[j] -= dot * bv[j];
            }
        }
        let norm = (1..d).map(|j| t[j] * t[j]).sum::<f64>().sqrt();
        if norm > 0.5 {
            for j in 1..d {
                t[j] /= norm;
            }
            basis[found] = t;
            found += 1;
        }
    }
    (basis, found)
}

/// Π(w) into `pw` and Π(−w) into `zw` for one second-order cone's rows `w`, ū into `ubar`
/// after its first entry (where the piece is [`Piece::Boundary`]); the piece.
pub(crate) fn project_soc(w: &[f64], pw: &mut [f64], zw: &mut [f64], ubar: &mut [f64]) -> Piece {
    let d = w.len();
    let tail = w[1..].iter().map(|v| v * v).sum::<f64>().sqrt();
    let (l1, l2) = (w[0] - tail, w[0] + tail);
    if l1 >= 0.0 {
        pw.copy_from_slice(w);
        zw.fill(0.0);
        Piece::Inside
    } else if l2 <= 0.0 {
        pw.fill(0.0);
        for j in 0..d {
            zw[j] = -w[j];
        }
        Piece::Polar
    } else {
        // ‖w̄‖ > |w₀| ≥ 0 here. Π(w) = (λ₂/2)(1, ū), Π(−w) = (−λ₁/2)(1, −ū).
        pw[0] = 0.5 * l2;
        zw[0] = -0.5 * l1;
        for j in 1..d {
            let u = w[j] / tail;
            ubar[j] = u;
            pw[j] = 0.5 * l2 * u;
            zw[j] = 0.5 * l1 * u;
        }
        Piece::Boundary((l2 / (l2 - l1)).max(PENALTY))
    }
}

/// u ← P⁺ u for one second-order cone's rows at `piece`, with ū in `ubar` after its first
/// entry, `big` = 1/p standing for the infinite inverse along P's null directions.
pub(crate) fn soc_pinv(piece: Piece, ubar: &[f64], u: &mut [f64], big: f64) {
    match piece {
        Piece::Inside => {}
        Piece::Polar => u.iter_mut().for_each(|v| *v *= big),
        Piece::Boundary(tau) => {
            // u = a₁ e₁ + a₂ e₂ + u⊥ → big a₁ e₁ + a₂ e₂ + u⊥/τ.
            let d = u.len();
            let ut: f64 = (1..d).map(|j| ubar[j] * u[j]).sum();
            let (a1, a2) = (0.5 * (u[0] - ut), 0.5 * (u[0] + ut));
            let (c1, c2) = (a1 * big, a2);
            for j in 1..d {
                let perp = u[j] - ut * ubar[j];
                u[j] = (c2 - c1) * ubar[j] + perp / tau;
            }
            u[0] = c1 + c2;
        }
    }
}

/// Calls `add(i, j, D_ij)` for the nonzero entries of one second-order cone's weight
/// D = Σ ((1 − pₖ)/pₖ) qₖ qₖᵀ (module docs) at `piece`, ū in `ubar` after its first entry, for
/// a cone of `d` rows. On the boundary, D = big e₁ e₁ᵀ + ((1 − τ)/τ) diag(0, I − ū ūᵀ).
pub(crate) fn soc_weight(
    piece: Piece,
    ubar: &[f64],
    d: usize,
    big: f64,
    mut add: impl FnMut(usize, usize, f64),
) {
    match piece {
        Piece::Inside => {}
        Piece::Polar => (0..d).for_each(|i| add(i, i, big)),
        Piece::Boundary(tau) => {
            let across = (1.0 - tau) / tau;
            add(0, 0, 0.5 * big);
            for i in 1..d {
                let e = -0.5 * big * ubar[i];
                add(0, i, e);
                add(i, 0, e);
                for j in 1..d {
                    let uu = ubar[i] * ubar[j];
                    let delta = if i == j { 1.0 } else { 0.0 };
                    add(i, j, 0.5 * big * uu + across * (delta - uu));
                }
            }
        }
    }
}

/// One program shape's Newton system, as [`newton`] iterates it.
pub(crate) trait System {
    /// What the residuals and the step read (the program).
    type Data: ?Sized;
    /// Sets w, x and ν from `start` (laid out as [`Ssn::start_from`] writes it) and projects w.
    fn load(&mut self, data: &Self::Data, start: &[f64]);
    /// The residuals' largest entry at the current iterate. With `fresh`, G x is formed anew;
    /// otherwise it is the one the last [`System::step`] kept up to date.
    fn residuals(&mut self, data: &Self::Data, fresh: bool) -> f64;
    /// One Newton step (module docs) with the proximal term `proximal`, not yet taken; false if
    /// the system cannot be factored.
    fn step(&mut self, data: &Self::Data, proximal: f64, penalty: f64) -> bool;
    /// Takes the step and projects the new w.
    fn advance(&mut self, data: &Self::Data);
    /// The current iterate as an answer, after `iterations` steps.
    fn answer(&mut self, iterations: usize) -> &Solution;
}

/// Newton's iteration from `start` to residuals within `tolerance`, whole steps, giving up as
/// the module docs say; `None` if it gives up. Each step's penalty is `penalty` times the
/// residual, within [[`PENALTY`], [`MAX_PENALTY`]].
pub(crate) fn newton<'s, S: System>(
    sys: &'s mut S,
    data: &S::Data,
    start: &[f64],
    tolerance: f64,
    penalty: f64,
) -> Option<&'s Solution> {
    sys.load(data, start);
    let mut res = sys.residuals(data, true);
    let first = res;
    let mut grace = true;
    for step in 0..=MAX_STEPS {
        if !res.is_finite() {
            return None;
        }
        if res <= tolerance {
            return Some(sys.answer(step));
        }
        let (proximal, penalty) = (
            PROXIMAL_FLOOR.max(PROXIMAL * res),
            (penalty * res).clamp(PENALTY, MAX_PENALTY),
        );
        if step == MAX_STEPS || !sys.step(data, proximal, penalty) {
            return None;
        }
        sys.advance(data);
        let next = sys.residuals(data, false);
        if !(next < res) {
            if !(grace && next < GRACE * first) {
                return None;
            }
            grace = false;
        }
        res = next;
    }
    None
}

/// The solver's buffers for one program shape.
pub(crate) struct Ssn {
    n: usize,
    p: usize,
    m: usize,
    blocks: Vec<Block>,
    x: Vec<f64>,
    nu: Vec<f64>,
    w: Vec<f64>,
    /// Π(w) and Π(−w).
    pw: Vec<f64>,
    zw: Vec<f64>,
    /// Per cone: its piece and ū (in the cone's rows after the first).
    piece: Vec<Piece>,
    ubar: Vec<f64>,
    r1: Vec<f64>,
    r2: Vec<f64>,
    r3: Vec<f64>,
    /// r₁ − G dx, then dw.
    u: Vec<f64>,
    /// G x.
    gx: Vec<f64>,
    /// The step (dw goes in `u`).
    dx: Vec<f64>,
    dnu: Vec<f64>,
    /// Work: Gᵀ q for one weighted direction q of a block.
    v: Vec<f64>,
    sets: Vec<ColumnSet>,
    factor: Factor,
    sol: Solution,
}

impl Ssn {
    pub(crate) fn new(problem: &Problem) -> Self {
        let (n, p, m) = (problem.c.len(), problem.b.len(), problem.h.len());
        let mut blocks = Vec::with_capacity(problem.cones.len());
        let mut sets = Vec::new();
        let mut row = 0;
        for cone in &problem.cones {
            let dim = cone.dim();
            let (cols, g) = cone_rows(problem, row, dim);
            let set = if let Some(i) = sets.iter().position(|c: &ColumnSet| c.cols == cols) {
                i
            } else {
                sets.push(ColumnSet {
                    local: vec![0.0; cols.len() * cols.len()],
                    cols: cols.clone(),
                    used: false,
                });
                sets.len() - 1
            };
            blocks.push(Block {
                row,
                dim,
                soc: matches!(cone, Cone::Soc(_)),
                cols,
                g,
                set,
            });
            row += dim;
        }
        let widest = blocks.iter().map(|b| b.cols.len()).max().unwrap_or(0);
        let cols: Vec<&[usize]> = blocks.iter().map(|b| b.cols.as_slice()).collect();
        let groups = eliminable_groups(problem, &cols);
        Self {
            n,
            p,
            m,
            piece: vec![Piece::Inside; blocks.len()],
            blocks,
            x: vec![0.0; n],
            nu: vec![0.0; p],
            w: vec![0.0; m],
            pw: vec![0.0; m],
            zw: vec![0.0; m],
            ubar: vec![0.0; m],
            r1: vec![0.0; m],
            r2: vec![0.0; n],
            r3: vec![0.0; p],
            u: vec![0.0; m],
            gx: vec![0.0; m],
            dx: vec![0.0; n],
            dnu: vec![0.0; p],
            v: vec![0.0; widest],
            sets,
            factor: Factor::new(n, p, &groups),
            sol: Solution {
                x: DVector::zeros(n),
                y: DVector::zeros(p),
                z: DVector::zeros(m),
                s: DVector::zeros(m),
                iterations: 0,
            },
        }
    }

    /// Length of a start for `problem`: w (m), then x (n), then ν (p).
    pub(crate) fn start_len(problem: &Problem) -> usize {
        problem.h.len() + problem.c.len() + problem.b.len()
    }

    /// Writes the start that the answer `sol` gives (w = s − z, x, ν) into `out`, of length
    /// [`Ssn::start_len`] for `sol`'s program.
    pub(crate) fn start_from(sol: &Solution, out: &mut [f64]) {
        let (m, n) = (sol.s.len(), sol.x.len());
        for i in 0..m {
            out[i] = sol.s[i] - sol.z[i];
        }
        out[m..m + n].copy_from_slice(sol.x.as_slice());
        out[m + n..].copy_from_slice(sol.y.as_slice());
    }

    /// Π(w), Π(−w) and each cone's piece at the current w.
    fn project(&mut self) {
        for (k, b) in self.blocks.iter().enumerate() {
            let (r, d) = (b.row, b.dim);
            let w = &self.w[r..r + d];
            if !b.soc {
                for j in 0..d {
                    self.pw[r + j] = w[j].max(0.0);
                    self.zw[r + j] = (-w[j]).max(0.0);
                }
                continue;
            }
            let piece = project_soc(
                w,
                &mut self.pw[r..r + d],
                &mut self.zw[r..r + d],
                &mut self.ubar[r..r + d],
            );
            self.piece[k] = piece;
        }
    }

    /// The residuals at the current (x, ν) and Π(−w); their largest entry.
    /// With `fresh`, G x is formed anew; otherwise it is the one [`Ssn::step`] kept up to date.
    fn residuals(&mut self, problem: &Problem, fresh: bool) -> f64 {
        self.r2.copy_from_slice(problem.c.as_slice());
        for b in &self.blocks {
            let k = b.cols.len();
            for i in 0..b.dim {
                let gi = &b.g[i * k..(i + 1) * k];
                if fresh {
                    let mut v = 0.0;
                    for (a, &c) in b.cols.iter().enumerate() {
                        v += gi[a] * self.x[c];
                    }
                    self.gx[b.row + i] = v;
                }
                self.r1[b.row + i] = problem.h[b.row + i] - self.gx[b.row + i] - self.pw[b.row + i];
                let z = self.zw[b.row + i];
                if z != 0.0 {
                    for (a, &c) in b.cols.iter().enumerate() {
                        self.r2[c] += gi[a] * z;
                    }
                }
            }
        }
        for r in 0..self.p {
            let mut v = -problem.b[r];
            for c in 0..self.n {
                let a = problem.a[(r, c)];
                v += a * self.x[c];
                self.r2[c] += a * self.nu[r];
            }
            self.r3[r] = v;
        }
        let amax = |v: &[f64]| v.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        amax(&self.r1).max(amax(&self.r2)).max(amax(&self.r3))
    }

    /// Solves `problem` from `start` (as [`Ssn::start_from`] writes it) to residuals within
    /// `tolerance`, or `None` (module docs). The answer's s = Π(w) and z = Π(−w) are in K with
    /// sᵀz = 0, and G x + s = h, A x = b hold to `tolerance`: x is dual feasible to it.
    pub(crate) fn solve(
        &mut self,
        problem: &Problem,
        start: &[f64],
        tolerance: f64,
        penalty: f64,
    ) -> Option<&Solution> {
        newton(self, problem, start, tolerance, penalty)
    }

    /// Adds weight · (Gᵀq)(Gᵀq)ᵀ to the share of H of block `k`'s column set and
    /// weight · (Gᵀq)(qᵀr₁) to the right-hand side, for the block's direction q (coefficients of
    /// its rows).
    fn add_direction(&mut self, k: usize, q: &[f64], weight: f64) {
        let b = &self.blocks[k];
        let nc = b.cols.len();
        let v = &mut self.v[..nc];
        v.fill(0.0);
        let mut qr = 0.0;
        for (i, &qi) in q.iter().enumerate() {
            if qi != 0.0 {
                let gi = &b.g[i * nc..(i + 1) * nc];
                for (va, ga) in v.iter_mut().zip(gi) {
                    *va += qi * ga;
                }
                qr += qi * self.r1[b.row + i];
            }
        }
        let set = &mut self.sets[b.set];
        set.used = true;
        for a in 0..nc {
            let wa = weight * v[a];
            self.dx[b.cols[a]] += wa * qr;
            let row = &mut set.local[a * nc..=a * nc + a];
            for (h, ve) in row.iter_mut().zip(&v[..=a]) {
                *h += wa * ve;
            }
        }
    }

    /// [`Ssn::add_direction`] for block `k`'s row `j` alone.
    fn add_row(&mut self, k: usize, j: usize, weight: f64) {
        let mut q = [0.0; 8];
        q[j] = 1.0;
        self.add_direction(k, &q[..self.blocks[k].dim], weight);
    }

    /// Adds each used column set's share to H and clears it.
    fn scatter(&mut self) {
        let n = self.n;
        let h = &mut self.factor.l;
        for set in &mut self.sets {
            if !set.used {
                continue;
            }
            let nc = set.cols.len();
            // The columns ascend, so (a, e ≤ a) is in H's lower part.
            for a in 0..nc {
                let base = set.cols[a] * n;
                for e in 0..=a {
                    h[base + set.cols[e]] += set.local[a * nc + e];
                }
            }
            set.local.fill(0.0);
            set.used = false;
        }
    }

    /// One Newton step (module docs) into dx, dν and (in `u`) dw, with the proximal term
    /// `proximal`; false if the system cannot be factored.
    fn step(&mut self, problem: &Problem, proximal: f64, penalty: f64) -> bool {
        let (n, p) = (self.n, self.p);
        self.factor.l.fill(0.0);
        // The right-hand side −r₂ + Gᵀ D r₁ − ρ Aᵀ r₃, gathered in dx.
        for i in 0..n {
            self.dx[i] = -self.r2[i];
        }
        let big = 1.0 / penalty;
        let mut q = [0.0; 8];
        for k in 0..self.blocks.len() {
            let (r, d, soc) = (self.blocks[k].row, self.blocks[k].dim, self.blocks[k].soc);
            if !soc {
                for j in 0..d {
                    if self.w[r + j] <= 0.0 {
                        self.add_row(k, j, big);
                    }
                }
                continue;
            }
            match self.piece[k] {
                Piece::Inside => {}
                Piece::Polar => {
                    for j in 0..d {
                        self.add_row(k, j, big);
                    }
                }
                Piece::Boundary(tau) => {
                    // e₁, then an orthonormal basis of the directions across (Gram–Schmidt on
                    // the unit vectors of the tail against ū).
                    let s = std::f64::consts::FRAC_1_SQRT_2;
                    q[0] = s;
                    for j in 1..d {
                        q[j] = -s * self.ubar[r + j];
                    }
                    self.add_direction(k, &q[..d], big);
                    let across = (1.0 - tau) / tau;
                    if across > 0.0 {
                        let (basis, found) = across_basis(&self.ubar[r..r + d]);
                        for t in &basis[..found] {
                            self.add_direction(k, &t[..d], across);
                        }
                    }
                }
            }
        }
        self.scatter();
        let h = &mut self.factor.l;
        for r in 0..p {
            for i in 0..n {
                let ai = problem.a[(r, i)];
                if ai != 0.0 {
                    self.dx[i] -= AUGMENT * ai * self.r3[r];
                    for j in 0..=i {
                        h[i * n + j] += AUGMENT * ai * problem.a[(r, j)];
                    }
                }
            }
        }
        for i in 0..n {
            h[i * n + i] += proximal;
        }
        if !self.factor.factor(&problem.a) {
            return false;
        }
        for r in 0..p {
            self.dnu[r] = -self.r3[r];
        }
        self.factor.solve(&mut self.dx, &mut self.dnu);
        // dw = P⁺ (r₁ − G dx), cone by cone.
        for (k, b) in self.blocks.iter().enumerate() {
            let (r, d, nc) = (b.row, b.dim, b.cols.len());
            for i in 0..d {
                let gi = &b.g[i * nc..(i + 1) * nc];
                let mut v = 0.0;
                for a in 0..nc {
                    v += gi[a] * self.dx[b.cols[a]];
                }
                self.u[r + i] = self.r1[r + i] - v;
                self.gx[r + i] += v;
            }
            let u = &mut self.u[r..r + d];
            if !b.soc {
                for j in 0..d {
                    if self.w[r + j] <= 0.0 {
                        u[j] *= big;
                    }
                }
                continue;
            }
            soc_pinv(self.piece[k], &self.ubar[r..r + d], u, big);
        }
        true
    }
}

impl System for Ssn {
    type Data = Problem;

    fn load(&mut self, _: &Problem, start: &[f64]) {
        let (n, m) = (self.n, self.m);
        self.w.copy_from_slice(&start[..m]);
        self.x.copy_from_slice(&start[m..m + n]);
        self.nu.copy_from_slice(&start[m + n..]);
        self.project();
    }

    fn residuals(&mut self, problem: &Problem, fresh: bool) -> f64 {
        Ssn::residuals(self, problem, fresh)
    }

    fn step(&mut self, problem: &Problem, proximal: f64, penalty: f64) -> bool {
        Ssn::step(self, problem, proximal, penalty)
    }

    fn advance(&mut self, _: &Problem) {
        for (x, d) in self.x.iter_mut().zip(&self.dx) {
            *x += d;
        }
        for (v, d) in self.nu.iter_mut().zip(&self.dnu) {
            *v += d;
        }
        for (w, d) in self.w.iter_mut().zip(&self.u) {
            *w += d;
        }
        self.project();
    }

    fn answer(&mut self, iterations: usize) -> &Solution {
        self.sol.x.as_mut_slice().copy_from_slice(&self.x);
        self.sol.y.as_mut_slice().copy_from_slice(&self.nu);
        self.sol.s.as_mut_slice().copy_from_slice(&self.pw);
        self.sol.z.as_mut_slice().copy_from_slice(&self.zw);
        self.sol.iterations = iterations;
        &self.sol
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{DMatrix, DVector};

    use super::*;
    use crate::ipm::{Ipm, Options};

    const OPT: Options = Options {
        feasibility: 1e-10,
        gap: 1e-10,
        max_iterations: 50,
    };

    /// min cᵀx over the unit disc, s = (1, x₀, x₁) ∈ Q: x = −c/‖c‖.
    fn disc(angle: f64) -> Problem {
        Problem {
            c: DVector::from_vec(vec![angle.cos(), angle.sin()]),
            a: DMatrix::zeros(0, 2),
            b: DVector::zeros(0),
            g: DMatrix::from_row_slice(3, 2, &[0.0, 0.0, -1.0, 0.0, 0.0, -1.0]),
            h: DVector::from_vec(vec![1.0, 0.0, 0.0]),
            cones: vec![Cone::Soc(3)],
            groups: vec![],
        }
    }

    fn start_of(sol: &Solution) -> Vec<f64> {
        let mut start = vec![0.0; sol.s.len() + sol.x.len() + sol.y.len()];
        Ssn::start_from(sol, &mut start);
        start
    }

    #[test]
    fn newton_follows_the_disc_from_a_neighbouring_answer_quadratically() {
        let first = disc(0.3);
        let mut ipm = Ipm::new(&first);
        let mut start = start_of(ipm.solve(&first, &OPT).expect("solved"));
        let mut newton = Ssn::new(&first);
        for k in 1..=20 {
            let angle = 0.3 + 0.1 * f64::from(k);
            let problem = disc(angle);
            let sol = newton
                .solve(&problem, &start, 1e-13, 1.0)
                .expect("converges");
            let want = [-angle.cos(), -angle.sin()];
            assert!(
                (sol.x[0] - want[0]).abs() < 1e-12 && (sol.x[1] - want[1]).abs() < 1e-12,
                "{angle}: {} vs {want:?}",
                sol.x
            );
            // Quadratic convergence from 0.1 rad away: a handful of steps.
            assert!(sol.iterations <= 5, "{} steps", sol.iterations);
            // s and z in the cone and complementary by construction.
            let (s, z) = (&sol.s, &sol.z);
            assert!(s[0] >= s.rows(1, 2).norm() - 1e-15 && z[0] >= z.rows(1, 2).norm() - 1e-15);
            assert!(s.dot(z).abs() < 1e-15, "sᵀz = {}", s.dot(z));
            start = start_of(sol);
        }
    }

    #[test]
    fn newton_matches_the_interior_point_method_with_an_equality_an_orthant_and_a_group() {
        // min x₀ + 2 x₁ over the disc with x₀ + x₁ = b and x₀ ≥ −0.5 (as `ipm`'s test), for b
        // moving from 0 to 0.5: the orthant row comes into play only where the disc allows.
        let problem = |b: f64, floor: f64| Problem {
            c: DVector::from_vec(vec![1.0, 2.0]),
            a: DMatrix::from_row_slice(1, 2, &[1.0, 1.0]),
            b: DVector::from_vec(vec![b]),
            g: DMatrix::from_row_slice(4, 2, &[0.0, 0.0, -1.0, 0.0, 0.0, -1.0, -1.0, 0.0]),
            h: DVector::from_vec(vec![1.0, 0.0, 0.0, floor]),
            cones: vec![Cone::Soc(3), Cone::Nonneg(1)],
            groups: vec![(1, 1)],
        };
        for floor in [0.5, -0.6] {
            let first = problem(0.0, floor);
            let mut ipm = Ipm::new(&first);
            let mut start = start_of(ipm.solve(&first, &OPT).expect("solved"));
            let mut newton = Ssn::new(&first);
            let mut answered = 0;
            for k in 1..=10 {
                let p = problem(0.05 * f64::from(k), floor);
                let want = ipm.solve(&p, &OPT).expect("solved").clone();
                if let Some(sol) = newton.solve(&p, &start, 1e-12, 1.0) {
                    answered += 1;
                    // The interior-point method's multiplier is good to about its gap's square
                    // root; Newton's is good to its residual.
                    assert!(
                        (&sol.x - &want.x).amax() < 1e-8 && (&sol.y - &want.y).amax() < 1e-5,
                        "floor {floor}, b {}: {} {} vs {} {}",
                        p.b[0],
                        sol.x,
                        sol.y,
                        want.x,
                        want.y
                    );
                    start = start_of(sol);
                } else {
                    start = start_of(&want);
                }
            }
            assert!(answered >= 8, "floor {floor}: {answered} of 10 by Newton");
        }
    }

    #[test]
    fn a_start_from_the_far_side_either_fails_or_finds_the_answer() {
        // From the answer at angle a + 3 (rad away), Newton may find the way or give up; what it
        // returns must be the answer.
        let mut ipm = Ipm::new(&disc(0.0));
        let mut newton = Ssn::new(&disc(0.0));
        let (mut answered, mut gave_up) = (0, 0);
        for k in 0..24 {
            let a = 0.26 * f64::from(k);
            let from = disc(a + 3.0);
            let start = start_of(ipm.solve(&from, &OPT).expect("solved"));
            match newton.solve(&disc(a), &start, 1e-12, 1.0) {
                Some(sol) => {
                    answered += 1;
                    assert!(
                        (sol.x[0] + a.cos()).abs() < 1e-10 && (sol.x[1] + a.sin()).abs() < 1e-10,
                        "{a}: {}",
                        sol.x
                    );
                }
                None => gave_up += 1,
            }
        }
        assert_eq!(answered + gave_up, 24);
    }
}
