//! Actuated joints' torque limits.

use super::{Constraint, Setup};
use crate::{Budget, Context, Rows, WbcError};

/// |τᵢ| ≤ s τ̄ᵢ for every actuated one-dof joint with a finite effort limit τ̄ᵢ (N m or N, from
/// the URDF), s the `scale` (default 1): τ = M q̈ + h − Σ J_pᵀ G λ, two rows a joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TorqueLimits {
    /// Fraction of the URDF's effort limits allowed (> 0).
    pub scale: f64,
}

impl Default for TorqueLimits {
    fn default() -> Self {
        Self { scale: 1.0 }
    }
}

/// The actuated one-dof joints (v index, limit): the base's six dofs are not actuated.
fn limited(model: &rbd::Model) -> impl Iterator<Item = (usize, f64)> + '_ {
    let floating = model
        .joints
        .iter()
        .any(|j| matches!(j.kind, rbd::JointKind::FreeFlyer));
    let first = if floating { 6 } else { 0 };
    model
        .joints
        .iter()
        .filter(|j| j.kind.is_one_dof())
        .filter(move |j| j.idx_v >= first && j.effort_limit.is_finite() && j.effort_limit > 0.0)
        .map(|j| (j.idx_v, j.effort_limit))
}

impl Constraint for TorqueLimits {
    fn name(&self) -> &'static str {
        "torque limits"
    }

    fn budget(&self, setup: &Setup<'_>) -> Budget {
        Budget {
            equalities: 0,
            inequalities: 2 * limited(setup.model).count(),
        }
    }

    fn add_rows(&mut self, ctx: &Context<'_>, rows: &mut Rows<'_>) -> Result<(), WbcError> {
        if !(self.scale.is_finite() && self.scale > 0.0) {
            return Err(WbcError::BadSetting {
                field: "torque limit scale",
                value: self.scale,
                expected: "finite and > 0",
            });
        }
        let (nv, k, fs) = (ctx.layout.nv, ctx.layout.k, ctx.layout.force_scale);
        for (iv, effort) in limited(ctx.model) {
            let tmax = if self.scale == 1.0 {
                effort
            } else {
                self.scale * effort
            };
            // Upper side first: −τ ≥ −τmax → −(M q̈ − Σ) ≥ h − τmax; the lower side τ ≥ −τmax
            // is its exact negation, copied rather than computed again.
            let (up, b_up, low, b_low) = rows.inequality_pair([2 * iv, 2 * iv + 1])?;
            for (i, ai) in up[..nv].iter_mut().enumerate() {
                *ai = -ctx.mass[(iv, i)];
            }
            for (p, point) in ctx.points.iter().enumerate() {
                let jp = &point.jacobian;
                if jp[(0, iv)] == 0.0 && jp[(1, iv)] == 0.0 && jp[(2, iv)] == 0.0 {
                    continue; // a joint off the point's chain: the zeroed row is right
                }
                for j in 0..k {
                    let gen = &ctx.generators[p * k + j];
                    let c = gen.x * jp[(0, iv)] + gen.y * jp[(1, iv)] + gen.z * jp[(2, iv)];
                    up[nv + p * k + j] = c * fs;
                }
            }
            for (l, u) in low.iter_mut().zip(up.iter()) {
                *l = -*u;
            }
            *b_up = ctx.nle[iv] - tmax;
            *b_low = -tmax - ctx.nle[iv];
        }
        Ok(())
    }

    fn describe(&self, setup: &Setup<'_>, tag: usize) -> String {
        let side = if tag % 2 == 0 { "upper" } else { "lower" };
        format!(
            "{side} torque limit of {}",
            crate::context::dof_name(setup.model, tag / 2)
        )
    }
}
