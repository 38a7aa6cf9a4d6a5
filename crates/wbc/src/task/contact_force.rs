//! Contact-force regularisation: a contact's total force tracks a reference.

use geom::Vector3;

use super::Task;
use crate::{ContactId, Context, Cost, Layout, TaskId, WbcError};

/// ½ w Σ_axes ρ_a (f_a − f*_a)², f the total force of a contact (N, world): its points' forces
/// Σ λ g summed. With a reference of m g / (contacts) along z, it spreads the weight; with zero,
/// it keeps the forces small. Scaled by 1/(m g)² so that a weight means the same for any robot.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactForceTask {
    contact: ContactId,
    name: String,
    /// Reference force (N, world).
    pub reference: Vector3<f64>,
    /// Weights of the x, y and z residuals.
    pub axes: [f64; 3],
    row: Vec<(usize, f64)>,
}

impl ContactForceTask {
    /// Regularises the force of `contact` towards `reference` (N, world).
    #[must_use]
    pub fn new(contact: ContactId, reference: Vector3<f64>) -> Self {
        Self {
            contact,
            name: format!("contact force {}", contact.index()),
            reference,
            axes: [1.0; 3],
            row: Vec::new(),
        }
    }
}

impl Task for ContactForceTask {
    fn name(&self) -> &str {
        &self.name
    }

    fn reserve(&mut self, layout: &Layout) {
        self.row.reserve(layout.points * layout.k);
    }

    fn add_cost(
        &mut self,
        ctx: &Context<'_>,
        _me: TaskId,
        cost: &mut Cost<'_>,
    ) -> Result<(), WbcError> {
        let Some(c) = ctx.contact(self.contact) else {
            return Ok(());
        };
        if !c.active {
            return Ok(());
        }
        // Residuals in units of m g: a coefficient per newton times force_scale / (m g).
        let (scale, per) = (1.0 / ctx.weight, ctx.layout.force_scale / ctx.weight);
        for axis in 0..3 {
            self.row.clear();
            for p in c.first_point..c.first_point + c.count {
                for j in 0..ctx.layout.k {
                    let gen = ctx.generators[p * ctx.layout.k + j];
                    self.row.push((ctx.layout.lambda(p, j), gen[axis] * per));
                }
            }
            cost.add_sparse_row(&self.row, self.reference[axis] * scale, self.axes[axis]);
        }
        Ok(())
    }
}
