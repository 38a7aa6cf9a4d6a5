//! Newton's method of [`crate::ssn`] on the layout of [`crate::ipm6`]: the same iteration, the
//! same weights and the same answers, at the support dual's fixed sizes.
//!
//! The generic method assembles H = Gᵀ D G + ρ AᵀA one rank-one term per weighted direction of
//! a cone, over each block's columns (a gripper point touches 15: y, its force limit's and its
//! torque limit's multipliers). Here every point's rows are G_y (3 × 6, on y) and, for a point of
//! a contact with limits, U (3 × 6, on the group's basis of at most six columns, as `ipm6` keeps
//! them). So a point's weight D (3 × 3) enters through fixed-size products:
//! - the core: H_yy += G_yᵀ D G_y;
//! - its group, on the basis: H_bb += Uᵀ D U and H_by += Uᵀ D G_y, mapped to the group's ten
//!   slots once per step.
//!
//! Each group's slots are eliminated onto the core (their own cones' weight is D on G = −I), and
//! the core's equality rows by their 2 × 2 Schur complement. The core is y and the CoM bounds'
//! multipliers: a bound's columns sit only in A and in their own rows, and ρ AᵀA couples them to
//! y: 6 + 4 per box + 3 per circle columns, factored at the fixed size C (6, 10 or 16 in
//! `dual.rs`), the columns past them decoupled.

#![allow(clippy::many_single_char_names)] // the textbook's s, z, w
#![allow(clippy::needless_range_loop)] // small dense blocks read as indexed loops

use nalgebra::{DVector, Matrix2, Matrix6, SMatrix, SVector, Vector2, Vector3, Vector6};

use crate::ipm::{Cone, Solution};
use crate::ipm6::{
    backward, cholesky, cholesky_solve, forward, forward_columns, regularise, Ipm6, M10x6, M10,
    SLOTS, V10,
};
use crate::reduced::Reduced;
use crate::ssn::{newton, project_soc, soc_pinv, soc_weight, Piece, System, AUGMENT};

/// The largest extra cone taken (the dual's are 3, 4 and 6).
const MAX_CONE: usize = 8;

/// One group's share of the step.
#[derive(Clone)]
struct GroupWork {
    /// On the basis: Σ Uᵀ D U, Σ Uᵀ D G_y and Σ Uᵀ D r₁ over the group's points.
    hb: Matrix6<f64>,
    hby: Matrix6<f64>,
    rb: Vector6<f64>,
    /// On the slots: H_gg (then its Cholesky factor L), H_gy, then Y = L⁻¹ H_gy, and the
    /// right-hand side (then L⁻¹ of it).
    hgg: M10,
    hgy: M10x6,
    y: M10x6,
    rg: V10,
    /// The elimination on the group's basis instead, where its slots allow
    /// ([`crate::reduced`]).
    reduced: Option<Reduced>,
}

/// A point's G_yᵀ G_y and, for a point with a group, Uᵀ U and Uᵀ G_y (its polar piece's weight
/// is a multiple of the identity).
struct Gram {
    gg: Matrix6<f64>,
    uu: Matrix6<f64>,
    ug: Matrix6<f64>,
}

/// What an extra cone belongs to: a contact's limit group, or a CoM bound.
#[derive(Clone, Copy)]
enum Owner {
    Group(usize),
    Bound(usize),
}

/// The solver's buffers for one stance.
pub(crate) struct Ssn6<const C: usize> {
    /// The equality rows' right-hand side (the direction's −d).
    b: Vector2<f64>,
    /// Per extra cone: its first row (of the extras) and its owner.
    cone_off: Vec<usize>,
    owner: Vec<Owner>,
    /// The core: its columns in use (6 and the bounds', the rest of the C decoupled), each
    /// bound's first core column, A on it, H (then its factor) and the right-hand side.
    nc: usize,
    bound_col: Vec<usize>,
    ac: SMatrix<f64, 2, C>,
    hc: SMatrix<f64, C, C>,
    rc: SVector<f64, C>,
    x: Vector6<f64>,
    xe: Vec<f64>,
    nu: Vector2<f64>,
    /// w, Π(w), Π(−w), the piece and ū per point; the same over the extras' rows.
    w: Vec<Vector3<f64>>,
    pw: Vec<Vector3<f64>>,
    zw: Vec<Vector3<f64>>,
    piece: Vec<Piece>,
    ubar: Vec<Vector3<f64>>,
    we: Vec<f64>,
    pwe: Vec<f64>,
    zwe: Vec<f64>,
    piece_e: Vec<Piece>,
    ubar_e: Vec<f64>,
    /// Residuals r₁ (points, extras), r₂ (core, extras), r₃.
    r1: Vec<Vector3<f64>>,
    r1e: Vec<f64>,
    r2: Vector6<f64>,
    r2e: Vec<f64>,
    r3: Vector2<f64>,
    /// G x by points, and G dx.
    gx: Vec<Vector3<f64>>,
    gdx: Vec<Vector3<f64>>,
    /// Each point's Gram matrices, and its group and index among the group's points.
    gram: Vec<Gram>,
    point_group: Vec<Option<(usize, usize)>>,
    /// The step: dx, dν, and dw (points, extras).
    dx: Vector6<f64>,
    dxe: Vec<f64>,
    dnu: Vector2<f64>,
    u: Vec<Vector3<f64>>,
    ue: Vec<f64>,
    groups: Vec<GroupWork>,
    sol: Solution,
}

impl<const C: usize> Ssn6<C> {
    /// The solver for `layout`'s stance; `None` if an extra cone is neither a group's nor a
    /// bound's, or if the core (6 and the bounds' columns) has more than C columns.
    pub(crate) fn new(layout: &Ipm6) -> Option<Self> {
        let (k, me) = (layout.g.len(), layout.me);
        let mut cone_off = Vec::with_capacity(layout.cones.len());
        let mut owner = Vec::with_capacity(layout.cones.len());
        let within = |off: usize, dim: usize, o: usize, d: usize| o <= off && off + dim <= o + d;
        let mut off = 0;
        for cone in &layout.cones {
            let dim = cone.dim();
            if dim > MAX_CONE {
                return None;
            }
            let who = if let Some(gi) =
                (layout.groups.iter()).position(|g| within(off, dim, g.off, g.dim))
            {
                Owner::Group(gi)
            } else {
                let bi = (layout.bounds.iter()).position(|b| within(off, dim, b.off, b.dim))?;
                Owner::Bound(bi)
            };
            cone_off.push(off);
            owner.push(who);
            off += dim;
        }
        let mut bound_col = Vec::with_capacity(layout.bounds.len());
        let mut nc = 6;
        for b in &layout.bounds {
            bound_col.push(nc);
            nc += b.dim;
        }
        if nc > C {
            return None;
        }
        let mut ac = SMatrix::<f64, 2, C>::zeros();
        for r in 0..2 {
            for c in 0..6 {
                ac[(r, c)] = layout.a[(r, c)];
            }
            for (b, &col) in layout.bounds.iter().zip(&bound_col) {
                for i in 0..b.dim {
                    ac[(r, col + i)] = b.at[2 * i + r];
                }
            }
        }
        let mut point_group = vec![None; k];
        for (gi, grp) in layout.groups.iter().enumerate() {
            for (j, i) in grp.points.clone().enumerate() {
                point_group[i] = Some((gi, j));
            }
        }
        let gram = (0..k)
            .map(|i| {
                let g = &layout.g[i];
                match point_group[i] {
                    Some((gi, j)) => {
                        let ub = &layout.groups[gi].ub[j];
                        Gram {
                            gg: g.tr_mul(g),
                            uu: ub.tr_mul(ub),
                            ug: ub.tr_mul(g),
                        }
                    }
                    None => Gram {
                        gg: g.tr_mul(g),
                        uu: Matrix6::zeros(),
                        ug: Matrix6::zeros(),
                    },
                }
            })
            .collect();
        let z3 = vec![Vector3::zeros(); k];
        let ze = vec![0.0; me];
        let work = GroupWork {
            hb: Matrix6::zeros(),
            hby: Matrix6::zeros(),
            rb: Vector6::zeros(),
            hgg: M10::zeros(),
            hgy: M10x6::zeros(),
            y: M10x6::zeros(),
            rg: V10::zeros(),
            reduced: None,
        };
        Some(Self {
            b: Vector2::zeros(),
            cone_off,
            owner,
            nc,
            bound_col,
            ac,
            hc: SMatrix::zeros(),
            rc: SVector::zeros(),
            x: Vector6::zeros(),
            xe: ze.clone(),
            nu: Vector2::zeros(),
            w: z3.clone(),
            pw: z3.clone(),
            zw: z3.clone(),
            piece: vec![Piece::Inside; k],
            ubar: z3.clone(),
            we: ze.clone(),
            pwe: ze.clone(),
            zwe: ze.clone(),
            piece_e: vec![Piece::Inside; layout.cones.len()],
            ubar_e: ze.clone(),
            r1: z3.clone(),
            r1e: ze.clone(),
            r2: Vector6::zeros(),
            r2e: ze.clone(),
            r3: Vector2::zeros(),
            gx: z3.clone(),
            gdx: z3.clone(),
            gram,
            point_group,
            dx: Vector6::zeros(),
            dxe: ze.clone(),
            dnu: Vector2::zeros(),
            u: z3,
            ue: ze,
            groups: layout
                .groups
                .iter()
                .map(|g| GroupWork {
                    reduced: g.reduced.clone(),
                    ..work.clone()
                })
                .collect(),
            sol: Solution {
                x: DVector::zeros(6 + me),
                y: DVector::zeros(2),
                z: DVector::zeros(3 * k + me),
                s: DVector::zeros(3 * k + me),
                iterations: 0,
            },
        })
    }

    /// As [`crate::ssn::Ssn::solve`], for `layout`'s stance with equality right-hand side `b`;
    /// `start` is laid out as [`crate::ssn::Ssn::start_from`] writes it.
    pub(crate) fn solve(
        &mut self,
        layout: &Ipm6,
        b: &Vector2<f64>,
        start: &[f64],
        tolerance: f64,
        penalty: f64,
    ) -> Option<&Solution> {
        self.b = *b;
        newton(self, layout, start, tolerance, penalty)
    }

    /// Π(w), Π(−w) and the pieces at the current w.
    fn project(&mut self, cones: &[Cone]) {
        for i in 0..self.w.len() {
            self.piece[i] = project_soc(
                self.w[i].as_slice(),
                self.pw[i].as_mut_slice(),
                self.zw[i].as_mut_slice(),
                self.ubar[i].as_mut_slice(),
            );
        }
        for (c, cone) in cones.iter().enumerate() {
            let (o, d) = (self.cone_off[c], cone.dim());
            match cone {
                Cone::Nonneg(_) => {
                    for j in o..o + d {
                        self.pwe[j] = self.we[j].max(0.0);
                        self.zwe[j] = (-self.we[j]).max(0.0);
                    }
                }
                Cone::Soc(_) => {
                    self.piece_e[c] = project_soc(
                        &self.we[o..o + d],
                        &mut self.pwe[o..o + d],
                        &mut self.zwe[o..o + d],
                        &mut self.ubar_e[o..o + d],
                    );
                }
            }
        }
    }
}

impl<const C: usize> System for Ssn6<C> {
    type Data = Ipm6;

    fn load(&mut self, l: &Ipm6, start: &[f64]) {
        let (k, me) = (self.w.len(), self.we.len());
        for i in 0..k {
            self.w[i] = Vector3::from_column_slice(&start[3 * i..3 * i + 3]);
        }
        let m = 3 * k + me;
        self.we.copy_from_slice(&start[3 * k..m]);
        self.x = Vector6::from_column_slice(&start[m..m + 6]);
        self.xe.copy_from_slice(&start[m + 6..m + 6 + me]);
        self.nu = Vector2::from_column_slice(&start[m + 6 + me..]);
        self.project(&l.cones);
    }

    fn residuals(&mut self, l: &Ipm6, fresh: bool) -> f64 {
        if fresh {
            Ipm6::g_mul(&l.g, &l.groups, &self.x, &self.xe, &mut self.gx);
        }
        let mut res = 0.0f64;
        for i in 0..self.w.len() {
            self.r1[i] = l.h[i] - self.gx[i] - self.pw[i];
            res = res.max(self.r1[i].amax());
        }
        for j in 0..self.we.len() {
            self.r1e[j] = self.xe[j] - self.pwe[j];
            self.r2e[j] = l.ce[j] - self.zwe[j];
        }
        self.r2 = l.c + l.a.transpose() * self.nu;
        l.a_tr_add_extras(&self.nu, &mut self.r2e);
        Ipm6::g_tr_add(&l.g, &l.groups, &self.zw, &mut self.r2, &mut self.r2e);
        self.r3 = l.a_mul(&self.x, &self.xe) - self.b;
        let amax = |v: &[f64]| v.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        res.max(amax(&self.r1e))
            .max(amax(&self.r2e))
            .max(self.r2.amax())
            .max(self.r3.amax())
    }

    fn step(&mut self, l: &Ipm6, proximal: f64, penalty: f64) -> bool {
        let big = 1.0 / penalty;
        // The core's H and right-hand side −r₂ + Gᵀ D r₁ − ρ Aᵀ r₃ (module docs of `ssn`).
        let mut hm = Matrix6::zeros();
        let mut rc = -self.r2;
        for work in &mut self.groups {
            work.hb = Matrix6::zeros();
            work.hby = Matrix6::zeros();
            work.rb = Vector6::zeros();
        }
        // Each point's D: 1/p I on the polar piece (with the precomputed Gram matrices),
        // e₁e₁ᵀ/p + ((1 − τ)/τ) t tᵀ on the boundary (two rank-one terms, t = (0, ū⊥)).
        let s2 = std::f64::consts::FRAC_1_SQRT_2;
        for i in 0..self.w.len() {
            let (g, r1, group) = (&l.g[i], &self.r1[i], self.point_group[i]);
            match self.piece[i] {
                Piece::Inside => {}
                Piece::Polar => {
                    hm += self.gram[i].gg * big;
                    rc += g.tr_mul(r1) * big;
                    if let Some((gi, j)) = group {
                        let (work, ub) = (&mut self.groups[gi], &l.groups[gi].ub[j]);
                        work.hb += self.gram[i].uu * big;
                        work.hby += self.gram[i].ug * big;
                        work.rb += ub.tr_mul(r1) * big;
                    }
                }
                Piece::Boundary(tau) => {
                    let u = &self.ubar[i];
                    let e1 = Vector3::new(s2, -s2 * u.y, -s2 * u.z);
                    let t = Vector3::new(0.0, -u.z, u.y);
                    for (q, weight) in [(e1, big), (t, (1.0 - tau) / tau)] {
                        let v = g.tr_mul(&q);
                        let qr = weight * q.dot(r1);
                        hm.ger(weight, &v, &v, 1.0);
                        rc += v * qr;
                        if let Some((gi, j)) = group {
                            let (work, ub) = (&mut self.groups[gi], &l.groups[gi].ub[j]);
                            let vu = ub.tr_mul(&q);
                            work.hb.ger(weight, &vu, &vu, 1.0);
                            work.hby.ger(weight, &vu, &v, 1.0);
                            work.rb += vu * qr;
                        }
                    }
                }
            }
        }
        for (gi, grp) in l.groups.iter().enumerate() {
            let work = &mut self.groups[gi];
            // The slots: missing ones decoupled (identity, nothing on the right), present ones
            // −r₂ and their own cones' D on G = −I (so −D r₁ on the right), the points' share
            // through the basis, and the proximal term.
            work.hgg = M10::zeros();
            if work.reduced.is_none() {
                work.hgy = M10x6::zeros();
            }
            work.rg = V10::zeros();
            let present = grp.first_slot..grp.first_slot + grp.dim;
            for s in 0..SLOTS {
                if present.contains(&s) {
                    work.rg[s] = -self.r2e[grp.off + s - grp.first_slot];
                    work.hgg[(s, s)] = proximal;
                } else {
                    work.hgg[(s, s)] = 1.0;
                }
            }
        }
        // The bounds' part of the core starts from −r₂ and the proximal term.
        self.hc = SMatrix::zeros();
        self.rc = SVector::zeros();
        for j in self.nc..C {
            self.hc[(j, j)] = 1.0;
        }
        for (bd, &col) in l.bounds.iter().zip(&self.bound_col) {
            for i in 0..bd.dim {
                self.rc[col + i] = -self.r2e[bd.off + i];
                self.hc[(col + i, col + i)] = proximal;
            }
        }
        // Each extra cone's D on G = −I (so −D r₁ on the right), into its group's slots or its
        // bound's core columns.
        for (c, cone) in l.cones.iter().enumerate() {
            let (o, d) = (self.cone_off[c], cone.dim());
            // Where the cone's rows go: its group's slots or its bound's core columns.
            let (hd, rd, at) = match self.owner[c] {
                Owner::Group(gi) => {
                    let s0 = l.groups[gi].first_slot + o - l.groups[gi].off;
                    let work = &mut self.groups[gi];
                    (work.hgg.as_mut_slice(), work.rg.as_mut_slice(), s0)
                }
                Owner::Bound(bi) => {
                    let c0 = self.bound_col[bi] + o - l.bounds[bi].off;
                    (self.hc.as_mut_slice(), self.rc.as_mut_slice(), c0)
                }
            };
            // Both are square and column-major: entry (i, j) at i + n j.
            let n = rd.len();
            let r1e = &self.r1e[o..o + d];
            match cone {
                Cone::Nonneg(_) => {
                    // A diagonal D: big on the rows held at zero.
                    for j in 0..d {
                        if self.we[o + j] <= 0.0 {
                            rd[at + j] -= big * r1e[j];
                            hd[(at + j) * (n + 1)] += big;
                        }
                    }
                }
                Cone::Soc(_) => {
                    let mut dl = [[0.0; MAX_CONE]; MAX_CONE];
                    soc_weight(
                        self.piece_e[c],
                        &self.ubar_e[o..o + d],
                        d,
                        big,
                        |a, b, v| {
                            dl[a][b] += v;
                        },
                    );
                    for a in 0..d {
                        let dr: f64 = (0..d).map(|b| dl[a][b] * r1e[b]).sum();
                        rd[at + a] -= dr;
                        for b in 0..d {
                            hd[(at + a) + n * (at + b)] += dl[a][b];
                        }
                    }
                }
            }
        }
        for (grp, work) in l.groups.iter().zip(&mut self.groups) {
            for s in 0..SLOTS {
                let (bs, ss) = grp.slot[s];
                if ss == 0.0 {
                    continue;
                }
                work.rg[s] += ss * work.rb[bs];
                if work.reduced.is_some() {
                    continue;
                }
                for c in 0..6 {
                    work.hgy[(s, c)] += ss * work.hby[(bs, c)];
                }
                for t in 0..SLOTS {
                    let (bt, st) = grp.slot[t];
                    work.hgg[(s, t)] += ss * st * work.hb[(bs, bt)];
                }
            }
            // Eliminate: with H_gg = L Lᵀ and Y = L⁻¹ H_gy, the core loses Yᵀ Y and its
            // right-hand side Yᵀ L⁻¹ r_g.
            if let Some(red) = &mut work.reduced {
                let Some(yy) = red.factor(&work.hgg, &work.hb, &work.hby) else {
                    return false;
                };
                hm -= yy;
                rc -= red.forward(&work.rg);
                continue;
            }
            regularise(&mut work.hgg);
            if !cholesky(&mut work.hgg) {
                return false;
            }
            work.y = work.hgy;
            forward_columns(&work.hgg, &mut work.y);
            work.rg = forward(&work.hgg, &work.rg);
            hm -= work.y.tr_mul(&work.y);
            rc -= work.y.tr_mul(&work.rg);
        }
        for i in 0..6 {
            hm[(i, i)] += proximal;
        }
        self.hc.fixed_view_mut::<6, 6>(0, 0).copy_from(&hm);
        self.rc.fixed_rows_mut::<6>(0).copy_from(&rc);
        // ρ AᵀA and −ρ Aᵀ r₃ over the core.
        self.hc += self.ac.tr_mul(&self.ac) * AUGMENT;
        self.rc -= self.ac.tr_mul(&self.r3) * AUGMENT;
        regularise(&mut self.hc);
        if !cholesky(&mut self.hc) {
            return false;
        }
        // [H Aᵀ; A 0] [dx; dν] = [r_c; −r₃]: (A H⁻¹ Aᵀ) dν = A H⁻¹ r_c + r₃.
        let mut hia = SMatrix::<f64, C, 2>::zeros();
        for r in 0..2 {
            hia.set_column(r, &cholesky_solve(&self.hc, &self.ac.row(r).transpose()));
        }
        let mut s: Matrix2<f64> = self.ac * hia;
        if !cholesky(&mut s) {
            return false;
        }
        let hr = cholesky_solve(&self.hc, &self.rc);
        self.dnu = cholesky_solve(&s, &(self.ac * hr + self.r3));
        let tc = hr - hia * self.dnu;
        self.dx = tc.fixed_rows::<6>(0).into_owned();
        for (bd, &col) in l.bounds.iter().zip(&self.bound_col) {
            for i in 0..bd.dim {
                self.dxe[bd.off + i] = tc[col + i];
            }
        }
        for (grp, work) in l.groups.iter().zip(&self.groups) {
            let dg = match &work.reduced {
                Some(red) => red.recover(&work.rg, &self.dx),
                None => backward(&work.hgg, &(work.rg - work.y * self.dx)),
            };
            for j in 0..grp.dim {
                self.dxe[grp.off + j] = dg[grp.first_slot + j];
            }
        }
        // dw = P⁺ (r₁ − G dx); G x kept up to date.
        Ipm6::g_mul(&l.g, &l.groups, &self.dx, &self.dxe, &mut self.gdx);
        for i in 0..self.w.len() {
            self.gx[i] += self.gdx[i];
            self.u[i] = self.r1[i] - self.gdx[i];
            soc_pinv(
                self.piece[i],
                self.ubar[i].as_slice(),
                self.u[i].as_mut_slice(),
                big,
            );
        }
        for (c, cone) in l.cones.iter().enumerate() {
            let (o, d) = (self.cone_off[c], cone.dim());
            for j in o..o + d {
                self.ue[j] = self.r1e[j] + self.dxe[j];
            }
            match cone {
                Cone::Nonneg(_) => {
                    for j in o..o + d {
                        if self.we[j] <= 0.0 {
                            self.ue[j] *= big;
                        }
                    }
                }
                Cone::Soc(_) => {
                    soc_pinv(
                        self.piece_e[c],
                        &self.ubar_e[o..o + d],
                        &mut self.ue[o..o + d],
                        big,
                    );
                }
            }
        }
        true
    }

    fn advance(&mut self, l: &Ipm6) {
        self.x += self.dx;
        self.nu += self.dnu;
        for (x, d) in self.xe.iter_mut().zip(&self.dxe) {
            *x += d;
        }
        for (w, d) in self.w.iter_mut().zip(&self.u) {
            *w += d;
        }
        for (w, d) in self.we.iter_mut().zip(&self.ue) {
            *w += d;
        }
        self.project(&l.cones);
    }

    fn answer(&mut self, iterations: usize) -> &Solution {
        let (k, me) = (self.w.len(), self.we.len());
        self.sol.x.fixed_rows_mut::<6>(0).copy_from(&self.x);
        self.sol.x.rows_mut(6, me).copy_from_slice(&self.xe);
        self.sol.y.copy_from_slice(self.nu.as_slice());
        for i in 0..k {
            self.sol.s.fixed_rows_mut::<3>(3 * i).copy_from(&self.pw[i]);
            self.sol.z.fixed_rows_mut::<3>(3 * i).copy_from(&self.zw[i]);
        }
        self.sol.s.rows_mut(3 * k, me).copy_from_slice(&self.pwe);
        self.sol.z.rows_mut(3 * k, me).copy_from_slice(&self.zwe);
        self.sol.iterations = iterations;
        &self.sol
    }
}
