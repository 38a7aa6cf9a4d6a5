//! Joint position dampers and velocity limits, as bounds on q̈.

use super::{Constraint, Setup};
use crate::{Budget, Context, Rows, WbcError};

/// For each one-dof joint (not the base): near a position limit (distance d < d_i) the velocity
/// after one period, v + dt q̈, is kept within ξ (d − d_s)/(d_i − d_s) of moving towards it, and
/// always within ±v_max (the URDF's velocity limit times `velocity_scale`). Where both cannot
/// hold the position damper wins. Bounds only: no row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimits {
    /// Interaction distance d_i (rad or m).
    pub d_i: f64,
    /// Safety distance d_s (rad or m).
    pub d_s: f64,
    /// Damper gain ξ (rad/s or m/s).
    pub xi: f64,
    /// Fraction of the URDF's velocity limits allowed (> 0).
    pub velocity_scale: f64,
}

impl Default for JointLimits {
    fn default() -> Self {
        Self {
            d_i: 0.1,
            d_s: 0.02,
            xi: 0.5,
            velocity_scale: 1.0,
        }
    }
}

const LOWER: usize = 0;
const UPPER: usize = 1;
const VMIN: usize = 2;
const VMAX: usize = 3;

impl Constraint for JointLimits {
    fn name(&self) -> &'static str {
        "joint limits"
    }

    fn budget(&self, _setup: &Setup<'_>) -> Budget {
        Budget::default()
    }

    fn add_rows(&mut self, ctx: &Context<'_>, rows: &mut Rows<'_>) -> Result<(), WbcError> {
        if !(self.d_i > self.d_s && self.d_s >= 0.0 && self.d_i.is_finite() && self.xi > 0.0) {
            return Err(WbcError::BadSetting {
                field: "joint limits d_i",
                value: self.d_i,
                expected: "finite, > d_s >= 0, with xi > 0",
            });
        }
        let (di, ds, xi, dt) = (self.d_i, self.d_s, self.xi, ctx.dt);
        let first = if ctx.floating() { 6 } else { 0 };
        for j in &ctx.model.joints {
            if !j.kind.is_one_dof() {
                continue;
            }
            let (iq, iv) = (j.idx_q, j.idx_v);
            if iv < first {
                continue;
            }
            let (q, v) = (ctx.q[iq], ctx.v[iv]);
            let (lo, hi) = j.position_limits;
            if lo.is_finite() && hi.is_finite() && hi > lo {
                let d_lo = q - lo;
                if d_lo < di {
                    rows.tighten_lower(
                        iv,
                        (-xi * (d_lo - ds) / (di - ds) - v) / dt,
                        4 * iv + LOWER,
                    );
                }
                let d_hi = hi - q;
                if d_hi < di {
                    rows.tighten_upper(iv, (xi * (d_hi - ds) / (di - ds) - v) / dt, 4 * iv + UPPER);
                }
            }
            let vmax = if self.velocity_scale == 1.0 {
                j.velocity_limit
            } else {
                self.velocity_scale * j.velocity_limit
            };
            if vmax.is_finite() && vmax > 0.0 {
                rows.tighten_lower(iv, (-vmax - v) / dt, 4 * iv + VMIN);
                rows.tighten_upper(iv, (vmax - v) / dt, 4 * iv + VMAX);
            }
            let (l, u) = rows.bounds(iv);
            if l > u {
                // Both sides cannot hold: the position damper wins over the velocity limit.
                rows.set_upper(iv, l);
            }
        }
        Ok(())
    }

    fn describe(&self, setup: &Setup<'_>, tag: usize) -> String {
        let what = match tag % 4 {
            LOWER => "lower position limit",
            UPPER => "upper position limit",
            VMIN => "lower velocity limit",
            _ => "upper velocity limit",
        };
        format!(
            "{what} of {}",
            crate::context::dof_name(setup.model, tag / 4)
        )
    }
}
