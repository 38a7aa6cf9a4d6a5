//! Non-sliding contacts: the contact frame's (or point's) acceleration is set by its velocity and
//! its drift from where the contact was made.

use geom::Vector3;

use super::{Constraint, Setup};
use crate::{Budget, ContactId, Context, Cost, Rows, WbcError};

/// Gains of a contact's non-sliding rows: the contact's acceleration a = J q̈ + J̇ v is set to
/// −kd (J v) − kp e, e the drift (m, rad; world-aligned) of the contact frame from its placement
/// when the contact became active. The default, kd = 20 1/s and kp = 0, damps the contact's
/// velocity over about 50 ms: on a rigid contact it is zero anyway, and on a compliant one
/// (MuJoCo's soft contacts, a real sole) the sole settles into the surface instead of being
/// stopped within one period by forces the surface cannot give (kd = `None` is that 1/dt).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactGains {
    /// Position gain kp (1/s²).
    pub kp: f64,
    /// Velocity gain kd (1/s); `None`: 1/dt.
    pub kd: Option<f64>,
}

impl Default for ContactGains {
    fn default() -> Self {
        Self {
            kp: 0.0,
            kd: Some(20.0),
        }
    }
}

/// The non-sliding rows of every active contact: 6 rows of its frame for a contact of several
/// points (a rigid patch or grasp; per-point rows would repeat them, 12 rows of rank 6 for four
/// corners), 3 translation rows for a single point. Equalities by default; built with
/// [`NonSliding::soft`] the same residuals are a weighted cost instead (TSID's contact task), so
/// the QP stays feasible when the measured state asks more of the contacts than forces allow.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct NonSliding {
    gains: Vec<ContactGains>,
    /// Per contact slot: its frame placement (or point position) when it became active.
    reference: Vec<Option<rbd::spatial::Se3>>,
    /// Weight of the residuals when held softly (None: equality rows).
    soft: Option<f64>,
}

impl NonSliding {
    /// The contacts held by a cost ½ w ‖a − a*‖² (a the contact's acceleration, a* the gains'
    /// reference, m/s² and rad/s²) instead of equality rows.
    #[must_use]
    pub fn soft(weight: f64) -> Self {
        Self {
            soft: Some(weight),
            ..Self::default()
        }
    }

    /// The weight of the soft contacts, None when they are equality rows.
    #[must_use]
    pub fn softness(&self) -> Option<f64> {
        self.soft
    }

    /// Each active contact's reference acceleration a* = −J̇ v − kd J v − kp e (its frame's six
    /// components, or a single point's three), passed to `emit` with the contact's slot, the
    /// Jacobian whose rows it applies to and how many rows.
    fn references(
        &mut self,
        ctx: &Context<'_>,
        mut emit: impl FnMut(usize, &nalgebra::DMatrix<f64>, &[f64]) -> Result<(), WbcError>,
    ) -> Result<(), WbcError> {
        if self.reference.len() < ctx.contacts.len() {
            self.reference.resize(ctx.contacts.len(), None);
        }
        let mut b = [0.0; 6];
        for (ci, c) in ctx.contacts.iter().enumerate() {
            if !c.active {
                self.reference[ci] = None;
                continue;
            }
            let gains = self.gains.get(ci).copied().unwrap_or_default();
            let reference = *self.reference[ci].get_or_insert(c.placement);
            let damp = |vel: f64| gains.kd.map_or(vel / ctx.dt, |kd| kd * vel);
            if c.count == 1 {
                let p = &ctx.points[c.first_point];
                let anchor = reference.act_point(&offset_of(&c.placement, &p.position));
                for axis in 0..3 {
                    b[axis] = -p.drift[axis] - damp(p.velocity[axis]);
                    if gains.kp != 0.0 {
                        b[axis] -= gains.kp * (p.position[axis] - anchor[axis]);
                    }
                }
                emit(ci, &p.jacobian, &b[..3])?;
            } else {
                let ep = c.placement.translation - reference.translation;
                let eo =
                    rbd::spatial::log3(&(c.placement.rotation * reference.rotation.transpose()));
                for axis in 0..6 {
                    b[axis] = -c.drift[axis] - damp(c.velocity[axis]);
                    if gains.kp != 0.0 {
                        let e = if axis < 3 { ep[axis] } else { eo[axis - 3] };
                        b[axis] -= gains.kp * e;
                    }
                }
                emit(ci, &c.jacobian, &b)?;
            }
        }
        Ok(())
    }

    /// Sets the gains of one contact.
    ///
    /// # Errors
    /// [`WbcError::BadSetting`] for a negative or non-finite gain.
    pub fn set_gains(&mut self, contact: ContactId, gains: ContactGains) -> Result<(), WbcError> {
        for (field, x) in [
            ("contact kp", gains.kp),
            ("contact kd", gains.kd.unwrap_or(0.0)),
        ] {
            if !(x.is_finite() && x >= 0.0) {
                return Err(WbcError::BadSetting {
                    field,
                    value: x,
                    expected: "finite and >= 0",
                });
            }
        }
        let i = contact.index();
        if self.gains.len() <= i {
            self.gains.resize(i + 1, ContactGains::default());
        }
        self.gains[i] = gains;
        Ok(())
    }

    /// The gains of one contact.
    #[must_use]
    pub fn gains(&self, contact: ContactId) -> ContactGains {
        self.gains.get(contact.index()).copied().unwrap_or_default()
    }
}

impl Constraint for NonSliding {
    fn name(&self) -> &'static str {
        "non-sliding contacts"
    }

    fn budget(&self, setup: &Setup<'_>) -> Budget {
        if self.soft.is_some() {
            return Budget::default();
        }
        Budget {
            equalities: setup
                .contact_points
                .iter()
                .map(|&p| match p {
                    0 => 0,
                    1 => 3,
                    _ => 6,
                })
                .sum(),
            inequalities: 0,
        }
    }

    fn add_rows(&mut self, ctx: &Context<'_>, rows: &mut Rows<'_>) -> Result<(), WbcError> {
        if self.soft.is_some() {
            return Ok(()); // held by the cost (add_cost ran first)
        }
        let nv = ctx.layout.nv;
        self.references(ctx, |ci, jacobian, b| {
            for (axis, &bi) in b.iter().enumerate() {
                let (a, rhs) = rows.equality(ci * 6 + axis)?;
                for (i, ai) in a[..nv].iter_mut().enumerate() {
                    *ai = jacobian[(axis, i)];
                }
                *rhs = bi;
            }
            Ok(())
        })
    }

    fn add_cost(&mut self, ctx: &Context<'_>, cost: &mut Cost<'_>) -> Result<(), WbcError> {
        let Some(w) = self.soft else {
            return Ok(());
        };
        let weights = [w; 6];
        self.references(ctx, |_, jacobian, b| {
            cost.add_rows(jacobian, b, &weights[..b.len()]);
            Ok(())
        })
    }

    fn describe(&self, setup: &Setup<'_>, tag: usize) -> String {
        let name = setup.contact_names.get(tag / 6).map_or("?", String::as_str);
        format!("non-sliding contact {name:?} axis {}", tag % 6)
    }
}

/// The point's position in the frame placed at `placement`.
fn offset_of(placement: &rbd::spatial::Se3, p: &Vector3<f64>) -> Vector3<f64> {
    placement.rotation.transpose() * (p - placement.translation)
}
