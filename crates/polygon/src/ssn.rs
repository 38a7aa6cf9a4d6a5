//! A semismooth Newton method on the optimality conditions of a small cone program
//!
//!   min cᵀx   s.t.   A x = b,   G x + s = h,   s ∈ K   (K self-dual: orthants and Q = {u₀ ≥ ‖u₁‖}),
//!
//! started from the answer of a neighbouring program (the support problem of a nearby direction:
//! only b changes). It is the interior-point method's fast path, not a replacement: an answer it
//! does not reach within a few steps goes to [`crate::ipm`], and every answer is certified by the
//! caller as the interior-point method's are.
//!
//! # Formulation
//! One unknown w per cone row stands for both the slack and the multiplier: s = Π(w) and
//! z = Π(−w), Π the projection onto K. By Moreau's decomposition (w = Π(w) − Π(−w) with the two
//! parts orthogonal) s ∈ K, z ∈ K and sᵀz = 0 hold exactly for every w, so complementarity needs no
//! equation and the optimality conditions are the linear-looking system
//!
//!   r₁ = h − G x − Π(w) = 0,   r₂ = c + Aᵀν + Gᵀ(Π(w) − w) = 0,   r₃ = A x − b = 0,
//!
//! piecewise smooth in w. Newton's step with P ∈ ∂Π(w) (a generalised Jacobian: the orthant's
//! 0/1 diagonal; for a cone, w = λ₁ e₁ + λ₂ e₂ with λ₁ = w₀ − ‖w̄‖, λ₂ = w₀ + ‖w̄‖, e₁,₂ = (1, ∓ū)/2,
//! P = I for λ₁ ≥ 0, 0 for λ₂ ≤ 0, and otherwise 1 along (1, ū), 0 along (1, −ū) and
//! τ = λ₂ / (λ₂ − λ₁) across) reads, with P = Q diag(p) Qᵀ,
//!
//!   P dw = r₁ − G dx,   Aᵀ dν + Gᵀ (P − I) dw = −r₂,   A dx = −r₃.
//!
//! Eliminating dw = P⁺ (r₁ − G dx) leaves (H + ρ AᵀA) dx + Aᵀ dν = −r₂ + Gᵀ D r₁ − ρ Aᵀ r₃,
//! A dx = −r₃, with D = Q diag((1 − p) / p) Qᵀ and H = Gᵀ D G: a weighted least-squares system
//! whose weight is (1 − τ)/τ across an active cone (its curvature) and 1/[`PENALTY`] along the
//! directions with p = 0 (a cone row that must stay on its boundary, or at zero). ρ AᵀA (an exact
//! augmentation, since A dx = −r₃) and a tiny proximal term keep H positive definite where A
//! alone pins x. The step is taken whole: near a solution with the same active cones as the
//! start the convergence is quadratic, and a start that is not near one fails fast.

#![allow(clippy::many_single_char_names)] // the textbook's s, z, w
#![allow(clippy::needless_range_loop)] // small dense blocks read as indexed loops

use nalgebra::DVector;

use crate::ipm::{cholesky, cholesky_solve, eliminable_groups, Cone, Factor, Problem, Solution};

/// The weight 1/`PENALTY` stands for an exact constraint (p = 0). The multipliers it recovers
/// carry a relative error of about 1e-16 / `PENALTY`, which only slows the convergence by that
/// factor per step.
const PENALTY: f64 = 1e-10;
pub(crate) struct Dbg { pub pen: f64, pub ssn: bool, pub r: bool, pub dbg: bool, pub step: bool, pub newton: bool, pub nostart: bool, pub nolerp: bool, pub polish: bool, pub grace: f64, pub two: bool, pub angle: f64, pub slack: usize, pub sig: f64, pub tau: f64, pub grow: f64, pub itol: f64 }
pub(crate) fn dbgc() -> &'static Dbg {
    static C: std::sync::OnceLock<Dbg> = std::sync::OnceLock::new();
    C.get_or_init(|| {
        let f = |k: &str, d: f64| std::env::var(k).ok().and_then(|v| v.parse().ok()).unwrap_or(d);
        let b = |k: &str| std::env::var_os(k).is_some();
        Dbg { pen: f("PEN", PENALTY), ssn: b("SSN"), r: b("DBG_R"), dbg: b("DBG_SSN"), step: b("DBG_STEP"), newton: b("DBG_NEWTON"), nostart: b("NOSTART"), nolerp: b("NOLERP"), polish: b("POLISH"), grace: f("GRACE", 0.0), two: b("TWO"), angle: f("ANGLE", 0.6), slack: f("SLACK", 0.0) as usize, sig: f("SIG", 1e2), tau: f("TAU", 1e4), grow: f("GROW", 10.0), itol: f("ITOL", 0.1) }
    })
}
fn penalty() -> f64 { dbgc().pen }
/// Proximal term added to H, and the augmentation weight ρ of AᵀA.
const PROXIMAL: f64 = 1e-12;
const AUGMENT: f64 = 1.0;
/// Regularisation proportional to the residual (keeps the quadratic convergence).
const REGULARISE: f64 = 1e-3;

/// Steps before giving up.
pub(crate) const MAX_STEPS: usize = 8;

/// One cone's rows of G over the columns they touch.
struct Block {
    row: usize,
    dim: usize,
    soc: bool,
    cols: Vec<usize>,
    /// dim × cols.len(), row-major.
    g: Vec<f64>,
    /// Offset of its dim × dim D and P⁺ in the work arrays.
    sq: usize,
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
    /// Π(w), and Π(w) − w = Π(−w).
    pw: Vec<f64>,
    zw: Vec<f64>,
    /// Per block: D and P⁺ (dim × dim, row-major).
    dmat: Vec<f64>,
    pinv: Vec<f64>,
    r1: Vec<f64>,
    r2: Vec<f64>,
    r3: Vec<f64>,
    h: Vec<f64>,
    rhs: Vec<f64>,
    hia: Vec<f64>,
    schur: Vec<f64>,
    dr1: Vec<f64>,
    local: Vec<f64>,
    /// The step, the iterate it starts from, and the regularisation of the current step.
    dx: Vec<f64>,
    dnu: Vec<f64>,
    dw: Vec<f64>,
    x0: Vec<f64>,
    nu0: Vec<f64>,
    w0: Vec<f64>,
    reg: f64,
    xs: Vec<f64>,
    factor: Factor,
    sol: Solution,
}

impl Ssn {
    pub(crate) fn new(problem: &Problem) -> Self {
        let (n, p, m) = (problem.c.len(), problem.b.len(), problem.h.len());
        let mut blocks = Vec::with_capacity(problem.cones.len());
        let (mut row, mut sq) = (0, 0);
        for cone in &problem.cones {
            let dim = cone.dim();
            let cols: Vec<usize> = (0..n)
                .filter(|&c| (row..row + dim).any(|r| problem.g[(r, c)] != 0.0))
                .collect();
            let mut g = Vec::with_capacity(dim * cols.len());
            for r in row..row + dim {
                g.extend(cols.iter().map(|&c| problem.g[(r, c)]));
            }
            blocks.push(Block {
                row,
                dim,
                soc: matches!(cone, Cone::Soc(_)),
                cols,
                g,
                sq,
            });
            row += dim;
            sq += dim * dim;
        }
        let widest = blocks.iter().map(|b| b.cols.len().max(b.dim)).max().unwrap_or(0);
        let cols: Vec<&[usize]> = blocks.iter().map(|b| b.cols.as_slice()).collect();
        let groups = eliminable_groups(problem, &cols);
        Self {
            n,
            p,
            m,
            blocks,
            x: vec![0.0; n],
            nu: vec![0.0; p],
            w: vec![0.0; m],
            pw: vec![0.0; m],
            zw: vec![0.0; m],
            dmat: vec![0.0; sq],
            pinv: vec![0.0; sq],
            r1: vec![0.0; m],
            r2: vec![0.0; n],
            r3: vec![0.0; p],
            h: vec![0.0; n * n],
            rhs: vec![0.0; n],
            hia: vec![0.0; n * p],
            schur: vec![0.0; p * p],
            dr1: vec![0.0; m],
            dx: vec![0.0; n],
            dnu: vec![0.0; p],
            dw: vec![0.0; m],
            x0: vec![0.0; n],
            nu0: vec![0.0; p],
            w0: vec![0.0; m],
            reg: 0.0,
            xs: vec![0.0; n],
            factor: Factor::new(n, p, &groups),
            local: vec![0.0; widest * widest],
            sol: Solution {
                x: DVector::zeros(n),
                y: DVector::zeros(p),
                z: DVector::zeros(m),
                s: DVector::zeros(m),
                iterations: 0,
            },
        }
    }

    /// Length of a start: w (m), then x (n), then ν (p).
    pub(crate) fn start_len(&self) -> usize {
        self.m + self.n + self.p
    }

    /// Writes the start that `sol` gives (w = s − z, x, ν) into `out` (length
    /// [`Ssn::start_len`] of its program).
    pub(crate) fn start_from(sol: &Solution, out: &mut [f64]) {
        let (m, n) = (sol.s.len(), sol.x.len());
        for i in 0..m {
            out[i] = if dbgc().ssn { sol.s[i] - sol.z[i] } else { sol.z[i] };
        }
        out[m..m + n].copy_from_slice(sol.x.as_slice());
        out[m + n..].copy_from_slice(sol.y.as_slice());
    }

    /// Π(w), Π(−w), and (with `linearise`) each block's D and P⁺ at w.
    fn project(&mut self, linearise: bool) {
        for b in &self.blocks {
            let (r, d) = (b.row, b.dim);
            let w = &self.w[r..r + d];
            let dm = &mut self.dmat[b.sq..b.sq + d * d];
            let pi = &mut self.pinv[b.sq..b.sq + d * d];
            if linearise {
                dm.fill(0.0);
                pi.fill(0.0);
            }
            if !b.soc {
                for j in 0..d {
                    let v = w[j];
                    self.pw[r + j] = v.max(0.0);
                    self.zw[r + j] = (-v).max(0.0);
                    if linearise {
                        if v > 0.0 {
                            pi[j * d + j] = 1.0;
                        } else {
                            dm[j * d + j] = 1.0 / penalty();
                            pi[j * d + j] = 1.0 / penalty();
                        }
                    }
                }
                continue;
            }
            let tail = w[1..].iter().map(|v| v * v).sum::<f64>().sqrt();
            let (l1, l2) = (w[0] - tail, w[0] + tail);
            if l1 >= 0.0 {
                self.pw[r..r + d].copy_from_slice(w);
                self.zw[r..r + d].fill(0.0);
                if linearise {
                    for j in 0..d {
                        pi[j * d + j] = 1.0;
                    }
                }
            } else if l2 <= 0.0 {
                self.pw[r..r + d].fill(0.0);
                for j in 0..d {
                    self.zw[r + j] = -w[j];
                }
                if linearise {
                    for j in 0..d {
                        dm[j * d + j] = 1.0 / penalty();
                        pi[j * d + j] = 1.0 / penalty();
                    }
                }
            } else {
                // tail > |w₀| ≥ 0 here.
                let mut u = [0.0; 7];
                for j in 1..d {
                    u[j - 1] = w[j] / tail;
                }
                self.pw[r] = 0.5 * l2;
                self.zw[r] = -0.5 * l1;
                for j in 1..d {
                    self.pw[r + j] = 0.5 * l2 * u[j - 1];
                    self.zw[r + j] = 0.5 * l1 * u[j - 1];
                }
                if linearise {
                    let tau = (l2 / (l2 - l1)).max(penalty());
                    let across = (1.0 - tau) / tau;
                    // e₁ = (1, −ū)/√2 (p = 0), e₂ = (1, ū)/√2 (p = 1), I⊥ = 0 ⊕ (I − ūūᵀ) (p = τ).
                    for i in 0..d {
                        let ei = if i == 0 { 1.0 } else { -u[i - 1] };
                        for j in 0..d {
                            let ej = if j == 0 { 1.0 } else { -u[j - 1] };
                            let e1 = 0.5 * ei * ej;
                            // e₂e₂ᵀ flips the sign of the mixed entries.
                            let e2 = if (i == 0) == (j == 0) { e1 } else { -e1 };
                            let perp = if i == 0 || j == 0 {
                                0.0
                            } else {
                                f64::from(u8::from(i == j)) - u[i - 1] * u[j - 1]
                            };
                            dm[i * d + j] = e1 / penalty() + across * perp;
                            pi[i * d + j] = e2 + e1 / penalty() + perp / tau;
                        }
                    }
                }
            }
        }
    }

    /// The residuals at the current (x, ν, w) with Π(w) current; their largest entry.
    fn residuals(&mut self, problem: &Problem) -> f64 {
        let (n, p) = (self.n, self.p);
        // r₁ = h − G x − Π(w); r₂ = c + Aᵀν + Gᵀ Π(−w).
        for i in 0..self.m {
            self.r1[i] = problem.h[i] - self.pw[i];
        }
        self.r2.copy_from_slice(problem.c.as_slice());
        for b in &self.blocks {
            let k = b.cols.len();
            for i in 0..b.dim {
                let gi = &b.g[i * k..(i + 1) * k];
                let mut v = 0.0;
                for (a, &c) in b.cols.iter().enumerate() {
                    v += gi[a] * self.x[c];
                }
                self.r1[b.row + i] -= v;
                let z = self.zw[b.row + i];
                if z != 0.0 {
                    for (a, &c) in b.cols.iter().enumerate() {
                        self.r2[c] += gi[a] * z;
                    }
                }
            }
        }
        for r in 0..p {
            let mut v = -problem.b[r];
            for c in 0..n {
                let a = problem.a[(r, c)];
                v += a * self.x[c];
                self.r2[c] += a * self.nu[r];
            }
            self.r3[r] = v;
        }
        let amax = |v: &[f64]| v.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        if dbgc().r { eprint!(" [{:.1e} {:.1e} {:.1e}]", amax(&self.r1), amax(&self.r2), amax(&self.r3)); }
        amax(&self.r1).max(amax(&self.r2)).max(amax(&self.r3))
    }

    /// Solves `problem` from `start` (w, x, ν as [`Ssn::start_from`] writes them) to residuals
    /// within `tolerance`, or `None` after [`MAX_STEPS`] steps or a failed step. The answer's
    /// s = Π(w) and z = Π(−w) lie in K with sᵀz = 0 exactly; x is dual feasible to `tolerance`.
    pub(crate) fn solve(
        &mut self,
        problem: &Problem,
        start: &[f64],
        tolerance: f64,
    ) -> Option<&Solution> {
        let (n, m) = (self.n, self.m);
        self.w.copy_from_slice(&start[..m]);
        self.x.copy_from_slice(&start[m..m + n]);
        self.nu.copy_from_slice(&start[m + n..]);
        self.project(true);
        let mut res = self.residuals(problem);
        let res0 = res;
        let mut slack = dbgc().slack;
        let dbg = dbgc().dbg;
        for step in 0..=MAX_STEPS {
            if dbg { eprint!(" {res:.1e}"); }
            if !res.is_finite() {
                return None;
            }
            if res <= tolerance {
                self.sol.x.as_mut_slice().copy_from_slice(&self.x);
                self.sol.y.as_mut_slice().copy_from_slice(&self.nu);
                self.sol.s.as_mut_slice().copy_from_slice(&self.pw);
                self.sol.z.as_mut_slice().copy_from_slice(&self.zw);
                self.sol.iterations = step;
                if dbg { eprintln!(" ok"); }
                return Some(&self.sol);
            }
            self.reg = PROXIMAL.max(REGULARISE * res);
            if step == MAX_STEPS || !self.step(problem) {
                if dbg { eprintln!(" FAIL"); }
                return None;
            }
            // Backtracking on the largest residual.
            self.x0.copy_from_slice(&self.x);
            self.nu0.copy_from_slice(&self.nu);
            self.w0.copy_from_slice(&self.w);
            let mut alpha = 1.0;
            loop {
                for i in 0..n {
                    self.x[i] = self.x0[i] + alpha * self.dx[i];
                }
                for i in 0..self.p {
                    self.nu[i] = self.nu0[i] + alpha * self.dnu[i];
                }
                for i in 0..m {
                    self.w[i] = self.w0[i] + alpha * self.dw[i];
                }
                self.project(false);
                let next = self.residuals(problem);
                if next < res || (slack > 0 && next < dbgc().grace * res0) {
                    if next >= res { slack -= 1; }
                    res = next;
                    break;
                }
                alpha *= 0.5;
                if alpha < 0.9 {
                    if dbg { eprintln!(" LS FAIL"); }
                    return None;
                }
            }
            self.project(true);
        }
        None
    }

    /// One Newton step (module docs); false if the system cannot be factored.
    fn step(&mut self, problem: &Problem) -> bool {
        let (n, p) = (self.n, self.p);
        self.h.fill(0.0);
        for (c, r) in self.rhs.iter_mut().zip(&self.r2) {
            *c = -r;
        }
        for b in &self.blocks {
            let (d, k) = (b.dim, b.cols.len());
            let dm = &self.dmat[b.sq..b.sq + d * d];
            if dm.iter().all(|&v| v == 0.0) {
                continue;
            }
            // DG (d × k) into local, then H += Gᵀ (DG) and rhs += (DG)ᵀ r₁.
            let dg = &mut self.local[..d * k];
            for i in 0..d {
                for a in 0..k {
                    let mut v = 0.0;
                    for j in 0..d {
                        v += dm[i * d + j] * b.g[j * k + a];
                    }
                    dg[i * k + a] = v;
                }
            }
            for a in 0..k {
                let ca = b.cols[a];
                let mut v = 0.0;
                for i in 0..d {
                    v += dg[i * k + a] * self.r1[b.row + i];
                }
                self.rhs[ca] += v;
                for e in 0..=a {
                    let mut v = 0.0;
                    for i in 0..d {
                        v += b.g[i * k + a] * dg[i * k + e];
                    }
                    let ce = b.cols[e];
                    self.h[ca.max(ce) * n + ca.min(ce)] += v;
                }
            }
        }
        // + ρ AᵀA, − ρ Aᵀ r₃, + proximal.
        for r in 0..p {
            for i in 0..n {
                let ai = problem.a[(r, i)];
                if ai == 0.0 {
                    continue;
                }
                self.rhs[i] -= AUGMENT * ai * self.r3[r];
                for j in 0..=i {
                    self.h[i * n + j] += AUGMENT * ai * problem.a[(r, j)];
                }
            }
        }
        for i in 0..n {
            self.h[i * n + i] += self.reg;
        }
        self.factor.l.copy_from_slice(&self.h);
        if !self.factor.factor(&problem.a) {
            return false;
        }
        for r in 0..p {
            self.dnu[r] = -self.r3[r];
        }
        self.factor.solve(&mut self.rhs, &mut self.dnu);

        // dw = P⁺ (r₁ − G dx), block by block.
        for b in &self.blocks {
            let (d, k) = (b.dim, b.cols.len());
            for i in 0..d {
                let mut v = self.r1[b.row + i];
                for a in 0..k {
                    v -= b.g[i * k + a] * self.rhs[b.cols[a]];
                }
                self.dr1[b.row + i] = v;
            }
            let pi = &self.pinv[b.sq..b.sq + d * d];
            for i in 0..d {
                let mut v = 0.0;
                for j in 0..d {
                    v += pi[i * d + j] * self.dr1[b.row + j];
                }
                self.dw[b.row + i] = v;
            }
        }
        self.dx.copy_from_slice(&self.rhs);
        if dbgc().step {
            let amax = |v: &[f64]| v.iter().fold(0.0f64, |a, x| a.max(x.abs()));
            let mut cls = String::new();
            for b in &self.blocks {
                let w = &self.w[b.row..b.row + b.dim];
                if b.soc {
                    let t = w[1..].iter().map(|v| v * v).sum::<f64>().sqrt();
                    cls.push(if w[0] - t >= 0.0 { 'I' } else if w[0] + t <= 0.0 { '0' } else { 'B' });
                } else {
                    for v in w { cls.push(if *v > 0.0 { '+' } else { '-' }); }
                }
                cls.push(' ');
            }
            eprintln!("\n   cls {cls}\n   |dx| {:.1e} |dw| {:.1e} |dnu| {:.1e}", amax(&self.dx), amax(&self.dw), amax(&self.dnu));
            let wi = self.dw.iter().enumerate().fold((0,0.0f64),|a,(i,v)| if v.abs()>a.1 {(i,v.abs())} else {a});
            eprintln!("   worst dw row {} w {:?}", wi.0, &self.w[wi.0.saturating_sub(2)..(wi.0+3).min(self.m)]);
        }
        true
    }
}

/// Π onto one block's cone of `u` into `out`, and with `jac` its generalised Jacobian (dim × dim).
fn project_block(soc: bool, u: &[f64], out: &mut [f64], jac: Option<&mut [f64]>) {
    let d = u.len();
    if !soc {
        for j in 0..d {
            out[j] = u[j].max(0.0);
        }
        if let Some(p) = jac {
            p.fill(0.0);
            for j in 0..d {
                p[j * d + j] = if u[j] > 0.0 { 1.0 } else { 0.0 };
            }
        }
        return;
    }
    let tail = u[1..].iter().map(|v| v * v).sum::<f64>().sqrt();
    let (l1, l2) = (u[0] - tail, u[0] + tail);
    if l1 >= 0.0 {
        out.copy_from_slice(u);
        if let Some(p) = jac {
            p.fill(0.0);
            for j in 0..d {
                p[j * d + j] = 1.0;
            }
        }
    } else if l2 <= 0.0 {
        out.fill(0.0);
        if let Some(p) = jac {
            p.fill(0.0);
        }
    } else {
        out[0] = 0.5 * l2;
        for j in 1..d {
            out[j] = 0.5 * l2 * u[j] / tail;
        }
        if let Some(p) = jac {
            let tau = l2 / (l2 - l1);
            for i in 0..d {
                let ui = if i == 0 { 1.0 } else { u[i] / tail };
                for j in 0..d {
                    let uj = if j == 0 { 1.0 } else { u[j] / tail };
                    // e₂e₂ᵀ = ½ (1, ū)(1, ū)ᵀ, plus τ (0 ⊕ (I − ūūᵀ)).
                    let e2 = 0.5 * ui * uj;
                    let perp = if i == 0 || j == 0 {
                        0.0
                    } else {
                        f64::from(u8::from(i == j)) - ui * uj
                    };
                    p[i * d + j] = e2 + tau * perp;
                }
            }
        }
    }
}

impl Ssn {
    /// g = h − G x into r1, v = z − σ g into w, Π(v) into pw (and P into dmat), Ax − b into r3;
    /// returns φ without its proximal term.
    fn alm_eval(&mut self, problem: &Problem, sigma: f64, jac: bool) -> f64 {
        let (n, p) = (self.n, self.p);
        for b in &self.blocks {
            let k = b.cols.len();
            for i in 0..b.dim {
                let gi = &b.g[i * k..(i + 1) * k];
                let mut v = problem.h[b.row + i];
                for (a, &c) in b.cols.iter().enumerate() {
                    v -= gi[a] * self.x[c];
                }
                self.r1[b.row + i] = v;
                self.w[b.row + i] = self.zw[b.row + i] - sigma * v;
            }
            let (r, d) = (b.row, b.dim);
            let jm = if jac { Some(&mut self.dmat[b.sq..b.sq + d * d]) } else { None };
            project_block(b.soc, &self.w[r..r + d], &mut self.pw[r..r + d], jm);
        }
        let mut phi = 0.0;
        for i in 0..n {
            phi += problem.c[i] * self.x[i];
        }
        for r in 0..p {
            let mut v = -problem.b[r];
            for c in 0..n {
                v += problem.a[(r, c)] * self.x[c];
            }
            self.r3[r] = v;
            phi += self.nu[r] * v + 0.5 * sigma * v * v;
        }
        phi + 0.5 / sigma * self.pw.iter().map(|v| v * v).sum::<f64>()
    }

    /// A proximal augmented Lagrangian method from `start` (z, x, ν), each subproblem by
    /// Newton's method with backtracking.
    pub(crate) fn solve_alm(
        &mut self,
        problem: &Problem,
        start: &[f64],
        tolerance: f64,
    ) -> Option<&Solution> {
        let (n, p, m) = (self.n, self.p, self.m);
        self.zw.copy_from_slice(&start[..m]);
        self.x.copy_from_slice(&start[m..m + n]);
        self.nu.copy_from_slice(&start[m + n..]);
        let dbg = dbgc().dbg;
        let mut sigma = dbgc().sig;
        let tau = dbgc().tau;
        let grow = dbgc().grow;
        let itol = dbgc().itol;
        let mut newton = 0;
        for outer in 0..20 {
            self.x0.copy_from_slice(&self.x);
            let mut phi = self.alm_eval(problem, sigma, true);
            for _inner in 0..20 {
                // ∇φ = c + Aᵀ(ν + σ(Ax − b)) + Gᵀ Π(v) + (x − x_k)/τ.
                for i in 0..n {
                    self.r2[i] = problem.c[i] + (self.x[i] - self.x0[i]) / tau;
                }
                for r in 0..p {
                    let yr = self.nu[r] + sigma * self.r3[r];
                    for c in 0..n {
                        self.r2[c] += problem.a[(r, c)] * yr;
                    }
                }
                for b in &self.blocks {
                    let k = b.cols.len();
                    for i in 0..b.dim {
                        let z = self.pw[b.row + i];
                        if z != 0.0 {
                            for (a, &c) in b.cols.iter().enumerate() {
                                self.r2[c] += b.g[i * k + a] * z;
                            }
                        }
                    }
                }
                let gnorm = self.r2.iter().fold(0.0f64, |a, v| a.max(v.abs()));
                if gnorm <= itol * tolerance {
                    break;
                }
                // H = σ AᵀA + σ Gᵀ P G + I/τ.
                self.h.fill(0.0);
                for b in &self.blocks {
                    let (d, k) = (b.dim, b.cols.len());
                    let pm = &self.dmat[b.sq..b.sq + d * d];
                    if pm.iter().all(|&v| v == 0.0) {
                        continue;
                    }
                    let pg = &mut self.local[..d * k];
                    for i in 0..d {
                        for a in 0..k {
                            let mut v = 0.0;
                            for j in 0..d {
                                v += pm[i * d + j] * b.g[j * k + a];
                            }
                            pg[i * k + a] = v;
                        }
                    }
                    for a in 0..k {
                        let ca = b.cols[a];
                        for e in 0..=a {
                            let mut v = 0.0;
                            for i in 0..d {
                                v += b.g[i * k + a] * pg[i * k + e];
                            }
                            let ce = b.cols[e];
                            self.h[ca.max(ce) * n + ca.min(ce)] += sigma * v;
                        }
                    }
                }
                for r in 0..p {
                    for i in 0..n {
                        let ai = problem.a[(r, i)];
                        if ai != 0.0 {
                            for j in 0..=i {
                                self.h[i * n + j] += sigma * ai * problem.a[(r, j)];
                            }
                        }
                    }
                }
                for i in 0..n {
                    self.h[i * n + i] += 1.0 / tau;
                }
                if !cholesky(&mut self.h, n) {
                    return None;
                }
                for i in 0..n {
                    self.dx[i] = -self.r2[i];
                }
                cholesky_solve(&self.h, n, &mut self.dx);
                newton += 1;
                let slope: f64 = (0..n).map(|i| self.r2[i] * self.dx[i]).sum();
                let prox = |x: &[f64], x0: &[f64]| -> f64 {
                    0.5 / tau * x.iter().zip(x0).map(|(a, b)| (a - b) * (a - b)).sum::<f64>()
                };
                let phi0 = phi + prox(&self.x, &self.x0);
                self.dnu.iter_mut().for_each(|v| *v = 0.0);
                self.xs.copy_from_slice(&self.x);
                let mut alpha = 1.0;
                loop {
                    for i in 0..n {
                        self.x[i] = self.xs[i] + alpha * self.dx[i];
                    }
                    let f = self.alm_eval(problem, sigma, false);
                    let ft = f + prox(&self.x, &self.x0);
                    if ft <= phi0 + 1e-4 * alpha * slope || alpha < 1e-3 {
                        phi = f;
                        break;
                    }
                    alpha *= 0.5;
                }
                phi = self.alm_eval(problem, sigma, true).min(phi + f64::INFINITY);
            }
            // Multipliers.
            for r in 0..p {
                self.nu[r] += sigma * self.r3[r];
            }
            self.zw.copy_from_slice(&self.pw);
            // Residuals: stationarity with the new multipliers, dual feasibility, complementarity.
            let mut rp = vec![0.0; n];
            for i in 0..n {
                rp[i] = problem.c[i];
            }
            for r in 0..p {
                for c in 0..n {
                    rp[c] += problem.a[(r, c)] * self.nu[r];
                }
            }
            let mut dist: f64 = 0.0;
            let mut comp: f64 = 0.0;
            for b in &self.blocks {
                let k = b.cols.len();
                for i in 0..b.dim {
                    let z = self.zw[b.row + i];
                    for (a, &c) in b.cols.iter().enumerate() {
                        rp[c] += b.g[i * k + a] * z;
                    }
                    comp += z * self.r1[b.row + i];
                }
                let (r, d) = (b.row, b.dim);
                let mut pg = [0.0; 8];
                project_block(b.soc, &self.r1[r..r + d], &mut pg[..d], None);
                for i in 0..d {
                    dist = dist.max((self.r1[r + i] - pg[i]).abs());
                }
            }
            let rpn = rp.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            let rdn = self.r3.iter().fold(0.0f64, |a, v| a.max(v.abs())).max(dist);
            if dbg {
                eprint!(" [{outer} σ{sigma:.0e} n{newton} rp{rpn:.1e} rd{rdn:.1e} c{comp:.1e}]");
            }
            if rpn <= tolerance && rdn <= tolerance && comp.abs() <= tolerance {
                self.sol.x.as_mut_slice().copy_from_slice(&self.x);
                self.sol.y.as_mut_slice().copy_from_slice(&self.nu);
                self.sol.z.as_mut_slice().copy_from_slice(&self.zw);
                for b in &self.blocks {
                    let (r, d) = (b.row, b.dim);
                    let mut pg = [0.0; 8];
                    project_block(b.soc, &self.r1[r..r + d], &mut pg[..d], None);
                    self.sol.s.as_mut_slice()[r..r + d].copy_from_slice(&pg[..d]);
                }
                self.sol.iterations = newton;
                if dbg {
                    eprintln!(" ok");
                }
                return Some(&self.sol);
            }
            sigma = (sigma * grow).min(1e8);
        }
        if dbg {
            eprintln!(" FAIL");
        }
        None
    }
}
