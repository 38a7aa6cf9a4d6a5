//! The centroidal angular momentum task.

use geom::Vector3;
use nalgebra::DMatrix;

use super::{check_gain, Task};
use crate::{Context, Cost, Layout, TaskId, WbcError};

/// The angular momentum about the CoM, L = A_L v (world axes, kg m²/s; A_L the angular rows of the
/// centroidal momentum matrix), driven towards `target`: its rate L̇ = A_L q̈ + Ȧ_L v tracks
/// kp (L* − L), per-axis weights. With L* = 0 it damps the whole body's rotation about its CoM
/// (a floating base only).
#[derive(Debug, Clone, PartialEq)]
pub struct AngularMomentumTask {
    /// Target angular momentum (kg m²/s, world, about the CoM).
    pub target: Vector3<f64>,
    /// Gain kp (1/s).
    pub kp: f64,
    /// Weights of the x, y and z residuals.
    pub axes: [f64; 3],
    ag: DMatrix<f64>,
    rows: DMatrix<f64>,
}

impl AngularMomentumTask {
    /// Drives the angular momentum to zero with gain `kp` (1/s), all axes weighted 1.
    ///
    /// # Errors
    /// [`WbcError::BadSetting`] for a negative or non-finite kp.
    pub fn new(kp: f64) -> Result<Self, WbcError> {
        check_gain("angular momentum kp", kp)?;
        Ok(Self {
            target: Vector3::zeros(),
            kp,
            axes: [1.0; 3],
            ag: DMatrix::zeros(6, 0),
            rows: DMatrix::zeros(3, 0),
        })
    }
}

impl Task for AngularMomentumTask {
    fn name(&self) -> &'static str {
        "angular momentum"
    }

    fn reserve(&mut self, layout: &Layout) {
        if self.ag.ncols() != layout.nv {
            self.ag = DMatrix::zeros(6, layout.nv);
            self.rows = DMatrix::zeros(3, layout.nv);
        }
    }

    fn add_cost(
        &mut self,
        ctx: &Context<'_>,
        _me: TaskId,
        cost: &mut Cost<'_>,
    ) -> Result<(), WbcError> {
        if cost.weight() == 0.0 {
            return Ok(());
        }
        let (model, data, v) = (ctx.model, ctx.data, ctx.v);
        rbd::read::centroidal_momentum_matrix(model, data, &mut self.ag)?;
        let drift = rbd::read::centroidal_momentum_drift(model, data)?;
        let mut b = [0.0; 3];
        for (r, br) in b.iter_mut().enumerate() {
            let l: f64 = (0..v.len()).map(|i| self.ag[(r + 3, i)] * v[i]).sum();
            *br = self.kp * (self.target[r] - l) - drift[r + 3];
            for i in 0..v.len() {
                self.rows[(r, i)] = self.ag[(r + 3, i)];
            }
        }
        cost.add_rows(&self.rows, &b, &self.axes);
        Ok(())
    }
}
