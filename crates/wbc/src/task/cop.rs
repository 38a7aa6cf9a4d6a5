//! The centre-of-pressure task of a surface contact.

use geom::{Point2, Vector3};

use super::Task;
use crate::{ContactId, Context, Cost, Layout, TaskId, WbcError};

/// Moves the centre of pressure of a surface contact towards `target` (m, in the contact frame's
/// xy plane): with fᵢ the normal force of point pᵢ, ½ w Σ_a ρ_a (Σᵢ (pᵢ,a − c*_a) fᵢ)² / (m g)²,
/// zero when the CoP Σ pᵢ fᵢ / Σ fᵢ is at c* (and linear in the forces, so exact in a QP).
#[derive(Debug, Clone, PartialEq)]
pub struct CopTask {
    contact: ContactId,
    name: String,
    /// Target CoP (m, contact frame xy).
    pub target: Point2<f64>,
    /// Weights of the x and y residuals.
    pub axes: [f64; 2],
    /// The contact's points (m, contact frame), copied when the task is made.
    points: Vec<Vector3<f64>>,
    row: Vec<(usize, f64)>,
}

impl CopTask {
    /// A CoP task on `contact`, whose points are `points` (m, its frame: the contact's
    /// [`ContactSpec::points`](crate::ContactSpec)).
    #[must_use]
    pub fn new(contact: ContactId, points: &[Vector3<f64>], target: Point2<f64>) -> Self {
        Self {
            contact,
            name: format!("cop {}", contact.index()),
            target,
            axes: [1.0; 2],
            points: points.to_vec(),
            row: Vec::new(),
        }
    }
}

impl Task for CopTask {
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
        if !c.active || c.count != self.points.len() {
            return Ok(());
        }
        // Residuals in units of m g: a coefficient per newton times force_scale / (m g).
        let per = ctx.layout.force_scale / ctx.weight;
        for axis in 0..2 {
            self.row.clear();
            for (i, p) in (c.first_point..c.first_point + c.count).enumerate() {
                let arm = self.points[i][axis] - self.target[axis];
                let n = ctx.points[p].normal;
                for j in 0..ctx.layout.k {
                    let gen = ctx.generators[p * ctx.layout.k + j];
                    self.row
                        .push((ctx.layout.lambda(p, j), arm * n.dot(&gen) * per));
                }
            }
            cost.add_sparse_row(&self.row, 0.0, self.axes[axis]);
        }
        Ok(())
    }
}
