//! The floating-base rows of the equation of motion.

use super::{Constraint, Setup};
use crate::{Budget, Context, Rows, WbcError};

/// The six unactuated rows of M q̈ + h = Sᵀτ + Σᵢ Jᵢᵀ fᵢ: M_b q̈ − Σ J_{p,b}ᵀ G λ = −h_b (none for
/// a fixed base). They couple q̈ with λ; put after the contact rows, the solver's rotations for
/// the rows before them stay within the q̈ block.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FloatingBaseDynamics;

impl Constraint for FloatingBaseDynamics {
    fn name(&self) -> &'static str {
        "floating-base dynamics"
    }

    fn budget(&self, setup: &Setup<'_>) -> Budget {
        let floating = setup
            .model
            .joints
            .iter()
            .any(|j| matches!(j.kind, rbd::JointKind::FreeFlyer));
        Budget {
            equalities: if floating { 6 } else { 0 },
            inequalities: 0,
        }
    }

    fn add_rows(&mut self, ctx: &Context<'_>, rows: &mut Rows<'_>) -> Result<(), WbcError> {
        if !ctx.floating() {
            return Ok(());
        }
        let (nv, k, fs) = (ctx.layout.nv, ctx.layout.k, ctx.layout.force_scale);
        for d in 0..6 {
            let (a, b) = rows.equality(d)?;
            for (i, ai) in a[..nv].iter_mut().enumerate() {
                *ai = ctx.mass[(d, i)];
            }
            for (p, point) in ctx.points.iter().enumerate() {
                let jp = &point.jacobian;
                for j in 0..k {
                    let gen = &ctx.generators[p * k + j];
                    a[nv + p * k + j] =
                        -(gen.x * jp[(0, d)] + gen.y * jp[(1, d)] + gen.z * jp[(2, d)]) * fs;
                }
            }
            *b = -ctx.nle[d];
        }
        Ok(())
    }

    fn describe(&self, _setup: &Setup<'_>, tag: usize) -> String {
        format!("floating-base dynamics row {tag}")
    }
}
