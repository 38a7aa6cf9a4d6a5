//! Limits on contacts' normal forces: an upper limit (fixed, or the paper's κ law) and a minimum.

use super::{Constraint, Setup};
use crate::{Budget, ContactId, Context, Rows, WbcError};

/// An upper limit on a contact's normal force (the sum over its points of the force components
/// along their normals, N).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ForceLimit {
    /// A fixed limit (N).
    Fixed(f64),
    /// The paper's section VI law f̄ = m g (1 − κ), with κ of the polygon's morph: the contact
    /// unloads as the polygon morphs to the one without it.
    Kappa,
    /// Its mirror for a contact being added, f̄ = m g κ: the contact takes its load as the
    /// polygon morphs to the one with it, instead of all at once (on a compliant surface a
    /// contact that has only touched cannot carry what the QP would put on it).
    KappaRising,
}

/// Per contact: Σ (n·g) λ ≤ f̄ when it has an upper limit, Σ (n·g) λ ≥ f_min when it has a
/// minimum normal force (> 0; TSID's `minNormalForce`), one row each.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ForceLimits {
    upper: Vec<Option<ForceLimit>>,
    lower: Vec<f64>,
}

impl ForceLimits {
    /// Sets (or clears) a contact's upper limit.
    ///
    /// # Errors
    /// [`WbcError::BadSetting`] for a negative or non-finite fixed limit.
    pub fn set_upper(
        &mut self,
        contact: ContactId,
        limit: Option<ForceLimit>,
    ) -> Result<(), WbcError> {
        if let Some(ForceLimit::Fixed(f)) = limit {
            if !(f.is_finite() && f >= 0.0) {
                return Err(WbcError::BadSetting {
                    field: "force limit",
                    value: f,
                    expected: "finite and >= 0",
                });
            }
        }
        let i = contact.index();
        if self.upper.len() <= i {
            self.upper.resize(i + 1, None);
        }
        self.upper[i] = limit;
        Ok(())
    }

    /// Sets a contact's minimum normal force (N; 0: none).
    ///
    /// # Errors
    /// [`WbcError::BadSetting`] for a negative or non-finite force.
    pub fn set_minimum(&mut self, contact: ContactId, force: f64) -> Result<(), WbcError> {
        if !(force.is_finite() && force >= 0.0) {
            return Err(WbcError::BadSetting {
                field: "minimum normal force",
                value: force,
                expected: "finite and >= 0",
            });
        }
        let i = contact.index();
        if self.lower.len() <= i {
            self.lower.resize(i + 1, 0.0);
        }
        self.lower[i] = force;
        Ok(())
    }

    /// A contact's upper limit.
    #[must_use]
    pub fn upper(&self, contact: ContactId) -> Option<ForceLimit> {
        self.upper.get(contact.index()).copied().flatten()
    }

    /// A contact's minimum normal force (N).
    #[must_use]
    pub fn minimum(&self, contact: ContactId) -> f64 {
        self.lower.get(contact.index()).copied().unwrap_or(0.0)
    }
}

impl Constraint for ForceLimits {
    fn name(&self) -> &'static str {
        "contact force limits"
    }

    fn budget(&self, setup: &Setup<'_>) -> Budget {
        Budget {
            equalities: 0,
            inequalities: 2 * setup.contact_points.len(),
        }
    }

    fn add_rows(&mut self, ctx: &Context<'_>, rows: &mut Rows<'_>) -> Result<(), WbcError> {
        let (k, fs) = (ctx.layout.k, ctx.layout.force_scale);
        for (ci, c) in ctx.contacts.iter().enumerate() {
            if !c.active {
                continue;
            }
            let upper = self.upper.get(ci).copied().flatten();
            let lower = self.lower.get(ci).copied().unwrap_or(0.0);
            for (tag, sign, bound) in [
                (
                    2 * ci,
                    -1.0,
                    upper.map(|l| match l {
                        ForceLimit::Fixed(f) => f,
                        ForceLimit::Kappa => ctx.weight * (1.0 - ctx.kappa[0]).max(0.0),
                        ForceLimit::KappaRising => ctx.weight * ctx.kappa[0].clamp(0.0, 1.0),
                    }),
                ),
                (2 * ci + 1, 1.0, (lower > 0.0).then_some(lower)),
            ] {
                let Some(bound) = bound else { continue };
                if sign < 0.0 && bound <= 0.0 {
                    // No force at all (κ = 0 of an addition, a zero limit): the generators are
                    // fixed at zero by their bounds, not by one row that makes every λ ≥ 0
                    // degenerate at once.
                    for p in c.first_point..c.first_point + c.count {
                        for j in 0..k {
                            rows.tighten_upper(ctx.layout.lambda(p, j), 0.0, tag);
                        }
                    }
                    continue;
                }
                let (a, b) = rows.inequality(tag)?;
                for p in c.first_point..c.first_point + c.count {
                    let n = ctx.points[p].normal;
                    for j in 0..k {
                        a[ctx.layout.lambda(p, j)] = sign * n.dot(&ctx.generators[p * k + j]) * fs;
                    }
                }
                *b = sign * bound;
            }
        }
        Ok(())
    }

    fn describe(&self, setup: &Setup<'_>, tag: usize) -> String {
        let name = setup.contact_names.get(tag / 2).map_or("?", String::as_str);
        if tag % 2 == 0 {
            format!("normal force limit of contact {name:?}")
        } else {
            format!("minimum normal force of contact {name:?}")
        }
    }
}
