//! Regularisation of the contact forces' tangential components.

use super::Task;
use crate::{Context, Cost, Layout, TaskId, WbcError};

/// ½ w Σ_points ‖(I − n nᵀ) f_p‖² / (m g)², f_p a contact point's force (N, world: Σ λ g) and n
/// its normal. It prefers forces along the normals among the many that balance the robot (no
/// internal squeeze between contacts, no load near the cone's edge): on a real or simulated
/// contact with compliant friction (MuJoCo's soft friction cones) a steady tangential load makes
/// the contact creep.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TangentialForceTask {
    row: Vec<(usize, f64)>,
}

impl TangentialForceTask {
    /// The regularisation over every contact point.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }
}

impl Task for TangentialForceTask {
    fn name(&self) -> &'static str {
        "tangential force"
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
        let per = ctx.layout.force_scale / ctx.weight;
        let k = ctx.layout.k;
        for (p, point) in ctx.points.iter().enumerate() {
            let (t1, t2) = geom::tangent_basis(&point.normal);
            for t in [t1, t2] {
                self.row.clear();
                for j in 0..k {
                    let gen = ctx.generators[p * k + j];
                    self.row.push((ctx.layout.lambda(p, j), gen.dot(&t) * per));
                }
                cost.add_sparse_row(&self.row, 0.0, 1.0);
            }
        }
        Ok(())
    }
}
