//! Regularisation of the change of the contact forces from one period to the next.

use super::Task;
use crate::{Context, Cost, Layout, TaskId, WbcError};

/// ½ w Σ_points ‖f_p − f_p⁻‖² / (m g)², f_p a contact point's force (N, world: Σ λ g) and
/// f_p⁻ its force in the previous period's solution. The λ of a stance are not unique (the
/// weight can shift between contacts and corners at no cost but the tiny λ regularisation), so
/// without it the commanded forces can jump between periods, which a compliant contact or a
/// real robot cannot follow. Points that were not in the previous QP add nothing.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ForceChangeTask {
    row: Vec<(usize, f64)>,
}

impl ForceChangeTask {
    /// The regularisation over every contact.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }
}

impl Task for ForceChangeTask {
    fn name(&self) -> &'static str {
        "force change"
    }

    fn reserve(&mut self, layout: &Layout) {
        self.row.reserve(layout.k);
    }

    fn add_cost(
        &mut self,
        ctx: &Context<'_>,
        _me: TaskId,
        cost: &mut Cost<'_>,
    ) -> Result<(), WbcError> {
        let (scale, per) = (1.0 / ctx.weight, ctx.layout.force_scale / ctx.weight);
        let k = ctx.layout.k;
        for c in ctx.contacts {
            if !c.active || c.previous_forces.len() != c.count {
                continue;
            }
            for (i, previous) in c.previous_forces.iter().enumerate() {
                let p = c.first_point + i;
                for axis in 0..3 {
                    self.row.clear();
                    for j in 0..k {
                        let gen = ctx.generators[p * k + j];
                        self.row.push((ctx.layout.lambda(p, j), gen[axis] * per));
                    }
                    cost.add_sparse_row(&self.row, previous[axis] * scale, 1.0);
                }
            }
        }
        Ok(())
    }
}
