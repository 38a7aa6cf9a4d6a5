//! Joint position dampers and velocity limits, as bounds on q̈.

use super::{Constraint, Setup};
use crate::{Budget, Context, Rows, WbcError};

/// For each one-dof joint (not the base): near a position limit (distance d < d_i) the velocity
/// after one period, v + dt q̈, is kept within ξ (d − d_s)/(d_i − d_s) of moving towards it, and
/// always within ±v_max (the URDF's velocity limit times `velocity_scale`). Where both cannot
/// hold the position damper wins. A joint whose measured state is already past a limit (faster
/// than v_max, or beyond the position limit itself) is asked to return over `return_time` rather than within one
/// period, and with at most half the acceleration its effort limit gives its own inertia
/// (τ̄ / 2 M_ii): a return, never the impossible. Bounds only: no row.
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
    /// Time (s) over which a joint already past a limit is brought back (at least one control
    /// period). Default 0.05.
    pub return_time: f64,
}

impl Default for JointLimits {
    fn default() -> Self {
        Self {
            d_i: 0.1,
            d_s: 0.02,
            xi: 0.5,
            velocity_scale: 1.0,
            return_time: 0.05,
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
        if !(self.return_time.is_finite() && self.return_time >= 0.0) {
            return Err(WbcError::BadSetting {
                field: "joint limits return_time",
                value: self.return_time,
                expected: "finite and >= 0",
            });
        }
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
            // The period over which a velocity change is asked: one control period, or the
            // return time when the state is already past the limit the bound enforces.
            let back = self.return_time.max(dt);
            let (lo, hi) = j.position_limits;
            if lo.is_finite() && hi.is_finite() && hi > lo {
                let d_lo = q - lo;
                if d_lo < di {
                    let over = if d_lo < 0.0 { back } else { dt };
                    rows.tighten_lower(
                        iv,
                        (-xi * (d_lo - ds) / (di - ds) - v) / over,
                        4 * iv + LOWER,
                    );
                }
                let d_hi = hi - q;
                if d_hi < di {
                    let over = if d_hi < 0.0 { back } else { dt };
                    rows.tighten_upper(
                        iv,
                        (xi * (d_hi - ds) / (di - ds) - v) / over,
                        4 * iv + UPPER,
                    );
                }
            }
            let vmax = if self.velocity_scale == 1.0 {
                j.velocity_limit
            } else {
                self.velocity_scale * j.velocity_limit
            };
            if vmax.is_finite() && vmax > 0.0 {
                let over = if v < -vmax { back } else { dt };
                rows.tighten_lower(iv, (-vmax - v) / over, 4 * iv + VMIN);
                let over = if v > vmax { back } else { dt };
                rows.tighten_upper(iv, (vmax - v) / over, 4 * iv + VMAX);
            }
            if j.effort_limit.is_finite() && j.effort_limit > 0.0 && ctx.mass[(iv, iv)] > 0.0 {
                let cap = 0.5 * j.effort_limit / ctx.mass[(iv, iv)];
                let (l, u) = rows.bounds(iv);
                if l > cap {
                    rows.set_lower(iv, cap);
                }
                if u < -cap {
                    rows.set_upper(iv, -cap);
                }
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
