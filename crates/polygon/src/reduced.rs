//! A limited contact's multipliers eliminated on its basis of at most 6 columns instead of its 10
//! slots (the layout of [`crate::ipm6`]'s groups), for the interior-point method's and Newton's
//! method's factorisations alike.
//!
//! A group's slots are u (the force limit's cone in slots 0..4, the torque box's orthant in
//! 4..10), S the fixed map from slots to the basis (v = S u, each slot ± one basis column or none),
//! D the group's own cones' weight (W⁻² in the interior-point method, the Newton weight in
//! Newton's), and H_b, H_by the points' share on the basis. The group's block of the reduced
//! matrix is H_gg = D + Sᵀ H_b S, H_gy = Sᵀ H_by. With N = S D⁻¹ Sᵀ and q = H_b v + H_by x, the
//! slots' rows D u + Sᵀ q = r_g give v = S D⁻¹ r_g − N q, that is
//!
//!   (N⁻¹ + H_b) v + H_by x = ρ,   ρ = N⁻¹ S D⁻¹ r_g,
//!
//! and the core's rows see the group only through H_byᵀ v. So the block elimination is that of
//! the basis system: the core loses Yᵀ Y with Y = L⁻¹ H_by, K = N⁻¹ + H_b = L Lᵀ, its right-hand
//! side Yᵀ L⁻¹ ρ, and afterwards v = L⁻ᵀ (L⁻¹ ρ − Y x) and q = ρ − N⁻¹ v give the slots.
//!
//! The usual layout needs no inverse: the force cone's scalar slot touches no point and its
//! other 3 slots are 3 distinct basis columns, and each torque slot is ± a basis column no
//! force slot uses (the box's upper and lower halves share one). Then N⁻¹ on the force columns
//! is the Schur complement of D_f's scalar entry, D_f[1:,1:] − D_f[1:,0] D_f[0,1:] / D_f[0,0]
//! (the block inverse), and S D⁻¹ r_g there is r[1:] − D_f[1:,0] r₀ / D_f[0,0] after N⁻¹; on a
//! torque column, N⁻¹ is 1 / Σ_s D_ss⁻¹ over its slots, a weighted mean. The slots come back
//! as u_j = ±v_b on the force columns (one slot each) and u₀ from D_f's first row; on a torque
//! column each slot from its own row, D_ss u_s = r_s − σ_s q_b, except the softest one (smallest
//! D_ss), which takes the rest of v_b = Σ σ_s u_s: dividing by its small D_ss would amplify the
//! rounding of q_b (without that, 6 of the 106 directions of `limited_four_contacts` at 1e-3 m²
//! went to Clarabel, and the unit test below fails).
//!
//! The basis system is 6 × 6 where the slots' is 10 × 10. Measured with `polygon_stats`
//! (interleaved, 4 pairs, best of 40 runs each, 1e-3 m²), with the same iterations, Newton steps
//! and answers: in the interior-point factorisation alone it took 4.8% off
//! `limited_four_contacts` and 5.5% off `ramp_limited`; in Newton's steps as well, 10.6%
//! (4.42 to 3.95 ms) and 10.2% (1.60 to 1.43 ms), and 6% off the ladder and the ramp with a
//! bilateral hand.

#![allow(clippy::needless_range_loop)] // small dense blocks read as indexed loops

use nalgebra::{Matrix4, Matrix6, Vector4, Vector6};

use crate::ipm6::{backward, cholesky, forward, forward_columns, regularise, SLOTS, V10};

/// One group's layout on its basis and the work of one factorisation.
#[derive(Clone)]
pub(crate) struct Reduced {
    /// The basis column and sign of force slots 1, 2, 3 (if the group has a force limit).
    force: Option<[(usize, f64); 3]>,
    /// The basis column and sign of torque slots 4..10 (if it has a torque limit).
    torque: Option<[(usize, f64); 6]>,
    /// Basis columns used.
    used: [bool; 6],
    /// N⁻¹, the factor L of N⁻¹ + H_b and Y = L⁻¹ H_by; D_f's first row and the torque slots'
    /// D entries.
    ninv: Matrix6<f64>,
    lk: Matrix6<f64>,
    yk: Matrix6<f64>,
    d0: Vector4<f64>,
    dt: [f64; 6],
    /// ρ and L⁻¹ ρ of the last right-hand side.
    rho: Vector6<f64>,
    tk: Vector6<f64>,
}

impl Reduced {
    /// The reduced layout of a group with these slots (`slot[s]`: basis column and sign, sign 0
    /// for none), if it is the usual one (module docs).
    pub(crate) fn of(force: bool, torque: bool, slot: &[(usize, f64); SLOTS]) -> Option<Self> {
        let mut used = [false; 6];
        let mut force_cols = [false; 6];
        let force = if force {
            if slot[0].1 != 0.0 {
                return None;
            }
            let mut f = [(0, 0.0); 3];
            for j in 0..3 {
                let (b, sign) = slot[1 + j];
                if sign.abs() != 1.0 || force_cols[b] {
                    return None;
                }
                force_cols[b] = true;
                f[j] = (b, sign);
            }
            Some(f)
        } else {
            None
        };
        let torque = if torque {
            let mut t = [(0, 0.0); 6];
            for j in 0..6 {
                let (b, sign) = slot[4 + j];
                if sign.abs() != 1.0 || force_cols[b] {
                    return None;
                }
                t[j] = (b, sign);
                used[b] = true;
            }
            Some(t)
        } else {
            None
        };
        for (u, f) in used.iter_mut().zip(force_cols) {
            *u |= f;
        }
        Some(Self {
            force,
            torque,
            used,
            ninv: Matrix6::zeros(),
            lk: Matrix6::zeros(),
            yk: Matrix6::zeros(),
            d0: Vector4::zeros(),
            dt: [0.0; 6],
            rho: Vector6::zeros(),
            tk: Vector6::zeros(),
        })
    }

    /// Factors the basis system for the group's own weight, read from `d` (its slots' block as
    /// the 10-slot elimination has it: the force cone's 4 × 4 block in slots 0..4, the torque
    /// slots' diagonal in 4..10), and the points' share `hb`, `hby`. Returns Yᵀ Y, which the core
    /// loses, or `None` if K is not positive definite.
    pub(crate) fn factor(
        &mut self,
        d: &nalgebra::SMatrix<f64, SLOTS, SLOTS>,
        hb: &Matrix6<f64>,
        hby: &Matrix6<f64>,
    ) -> Option<Matrix6<f64>> {
        self.ninv = Matrix6::zeros();
        if let Some(force) = &self.force {
            let df: Matrix4<f64> = d.fixed_view::<4, 4>(0, 0).into_owned();
            self.d0 = df.row(0).transpose();
            for a in 0..3 {
                let (ba, sa) = force[a];
                for c in 0..3 {
                    let (bc, sc) = force[c];
                    self.ninv[(ba, bc)] = sa
                        * sc
                        * (df[(1 + a, 1 + c)] - self.d0[1 + a] * self.d0[1 + c] / self.d0[0]);
                }
            }
        }
        if let Some(torque) = &self.torque {
            let mut sum = [0.0; 6];
            for j in 0..6 {
                self.dt[j] = d[(4 + j, 4 + j)];
                sum[torque[j].0] += 1.0 / self.dt[j];
            }
            for (b, &v) in sum.iter().enumerate() {
                if v > 0.0 {
                    self.ninv[(b, b)] = 1.0 / v;
                }
            }
        }
        let mut k = self.ninv + hb;
        for b in 0..6 {
            if !self.used[b] {
                k[(b, b)] = 1.0;
            }
        }
        regularise(&mut k);
        if !cholesky(&mut k) {
            return None;
        }
        self.lk = k;
        self.yk = *hby;
        forward_columns(&self.lk, &mut self.yk);
        Some(self.yk.tr_mul(&self.yk))
    }

    /// Takes the slots' right-hand side `rg`; returns Yᵀ L⁻¹ ρ, which the core's loses.
    pub(crate) fn forward(&mut self, rg: &V10) -> Vector6<f64> {
        self.rho = Vector6::zeros();
        if let Some(force) = &self.force {
            let r0 = rg[0] / self.d0[0];
            for j in 0..3 {
                let (b, sign) = force[j];
                self.rho[b] += sign * (rg[1 + j] - self.d0[1 + j] * r0);
            }
        }
        if let Some(torque) = &self.torque {
            let mut sum = Vector6::<f64>::zeros();
            for j in 0..6 {
                let (b, sign) = torque[j];
                sum[b] += sign * rg[4 + j] / self.dt[j];
            }
            for j in 0..6 {
                let b = torque[j].0;
                self.rho[b] = sum[b] * self.ninv[(b, b)];
            }
        }
        self.tk = forward(&self.lk, &self.rho);
        self.yk.tr_mul(&self.tk)
    }

    /// The slots' solution for the core's `x`, after [`Reduced::forward`] of the same `rg`
    /// (missing slots zero).
    pub(crate) fn recover(&self, rg: &V10, x: &Vector6<f64>) -> V10 {
        let v = backward(&self.lk, &(self.tk - self.yk * x));
        let mut u = V10::zeros();
        if let Some(force) = &self.force {
            let mut u0 = rg[0];
            for j in 0..3 {
                let (b, sign) = force[j];
                u[1 + j] = sign * v[b];
                u0 -= self.d0[1 + j] * u[1 + j];
            }
            u[0] = u0 / self.d0[0];
        }
        if let Some(torque) = &self.torque {
            let q = self.rho - self.ninv * v;
            let mut soft = [usize::MAX; 6];
            for j in 0..6 {
                let b = torque[j].0;
                if soft[b] == usize::MAX || self.dt[j] < self.dt[soft[b]] {
                    soft[b] = j;
                }
            }
            let mut rest = v;
            for j in 0..6 {
                let (b, sign) = torque[j];
                if soft[b] != j {
                    u[4 + j] = (rg[4 + j] - sign * q[b]) / self.dt[j];
                    rest[b] -= sign * u[4 + j];
                }
            }
            for j in 0..6 {
                let (b, sign) = torque[j];
                if soft[b] == j {
                    u[4 + j] = sign * rest[b];
                }
            }
        }
        u
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, DVector, SMatrix};

    /// The dual's layout: force slots 1..3 on basis columns 0..2 (one sign flipped), torque
    /// slots 4..7 on 3..5 and 7..10 on 3..5 negated (the box's two halves).
    fn layout() -> [(usize, f64); SLOTS] {
        let mut slot = [(0, 0.0); SLOTS];
        slot[1] = (0, 1.0);
        slot[2] = (1, -1.0);
        slot[3] = (2, 1.0);
        for j in 0..3 {
            slot[4 + j] = (3 + j, 1.0);
            slot[7 + j] = (3 + j, -1.0);
        }
        slot
    }

    /// A reproducible pseudo-random number in [-1, 1).
    fn next(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        #[allow(clippy::cast_precision_loss)]
        let v = (*state >> 11) as f64 / (1u64 << 53) as f64;
        2.0 * v - 1.0
    }

    /// The residual of x on the dense system relative to the size of its terms.
    fn relative_residual(full: &DMatrix<f64>, sol: &DVector<f64>, rhs: &DVector<f64>) -> f64 {
        let scale = (full.abs() * sol.abs()).amax().max(rhs.amax());
        (full * sol - rhs).amax() / scale
    }

    /// A random group (torque weights spread over 1/range .. range) and core, solved by the
    /// basis elimination and by the 10-slot one (the elimination it replaces, with the same
    /// regularisation): their residuals on the whole system.
    fn residuals(seed: u64, torque_range: f64) -> (f64, f64) {
        let mut st = seed;
        let slot = layout();
        let m4 = SMatrix::<f64, 4, 4>::from_fn(|_, _| next(&mut st));
        let mut d = SMatrix::<f64, SLOTS, SLOTS>::identity();
        d.fixed_view_mut::<4, 4>(0, 0)
            .copy_from(&(m4 * m4.transpose() + SMatrix::<f64, 4, 4>::identity() * 0.1));
        for j in 4..SLOTS {
            d[(j, j)] = torque_range.powf(next(&mut st));
        }
        let ub = SMatrix::<f64, 9, 6>::from_fn(|_, _| next(&mut st));
        let hb = ub.transpose() * ub;
        let hby = Matrix6::from_fn(|_, _| next(&mut st));
        let m6 = Matrix6::from_fn(|_, _| next(&mut st));
        let hyy = m6 * m6.transpose() + hby.transpose() * hby * 10.0 + Matrix6::identity();
        let rg = V10::from_fn(|_, _| next(&mut st));
        let ry = Vector6::from_fn(|_, _| next(&mut st));
        // The whole system [D + Sᵀ H_b S, Sᵀ H_by; H_byᵀ S, H_yy].
        let mut s = SMatrix::<f64, 6, SLOTS>::zeros();
        for (j, &(b, sign)) in slot.iter().enumerate() {
            s[(b, j)] = sign;
        }
        let hgg = d + s.transpose() * hb * s;
        let hgy = s.transpose() * hby;
        let mut full = DMatrix::zeros(SLOTS + 6, SLOTS + 6);
        full.view_mut((0, 0), (SLOTS, SLOTS)).copy_from(&hgg);
        full.view_mut((0, SLOTS), (SLOTS, 6)).copy_from(&hgy);
        full.view_mut((SLOTS, 0), (6, SLOTS))
            .copy_from(&hgy.transpose());
        full.view_mut((SLOTS, SLOTS), (6, 6)).copy_from(&hyy);
        let mut rhs = DVector::zeros(SLOTS + 6);
        rhs.rows_mut(0, SLOTS).copy_from(&rg);
        rhs.rows_mut(SLOTS, 6).copy_from(&ry);
        let stack = |u: &V10, x: &Vector6<f64>| {
            let mut sol = DVector::zeros(SLOTS + 6);
            sol.rows_mut(0, SLOTS).copy_from(u);
            sol.rows_mut(SLOTS, 6).copy_from(x);
            sol
        };
        // On the basis.
        let mut red = Reduced::of(true, true, &slot).expect("the dual's layout");
        let yy = red.factor(&d, &hb, &hby).expect("positive definite");
        let x = (hyy - yy)
            .cholesky()
            .expect("positive definite")
            .solve(&(ry - red.forward(&rg)));
        let reduced = relative_residual(&full, &stack(&red.recover(&rg, &x), &x), &rhs);
        // On the slots.
        let mut l = hgg;
        regularise(&mut l);
        assert!(cholesky(&mut l));
        let mut y = hgy;
        forward_columns(&l, &mut y);
        let t = forward(&l, &rg);
        let x = (hyy - y.tr_mul(&y))
            .cholesky()
            .expect("positive definite")
            .solve(&(ry - y.tr_mul(&t)));
        let u = backward(&l, &(t - y * x));
        (reduced, relative_residual(&full, &stack(&u, &x), &rhs))
    }

    #[test]
    fn basis_elimination_solves_the_slots_system() {
        // Moderate weights, and weights from 1e-10 to 1e10 (an interior-point run's end: a
        // limit active on one side, slack on the other).
        for (range, seeds) in [(10.0, 0..200), (1e10, 1000..1200)] {
            for seed in seeds {
                let (reduced, slots) = residuals(seed, range);
                assert!(
                    reduced <= 10.0 * slots + 1e-15,
                    "seed {seed}: residual {reduced:e} on the basis, {slots:e} on the slots"
                );
            }
        }
    }

    #[test]
    fn only_the_usual_layout_is_reduced() {
        let mut slot = layout();
        assert!(Reduced::of(true, true, &slot).is_some());
        assert!(Reduced::of(false, true, &slot).is_some());
        // The force cone's scalar slot touching a point.
        slot[0] = (0, 1.0);
        assert!(Reduced::of(true, true, &slot).is_none());
        assert!(Reduced::of(false, true, &slot).is_some());
        // A torque slot on a force column.
        let mut slot = layout();
        slot[5] = (1, 1.0);
        assert!(Reduced::of(true, true, &slot).is_none());
    }
}
