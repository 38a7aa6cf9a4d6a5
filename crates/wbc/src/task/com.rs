//! The CoM task: c̈ = J_c q̈ + J̇_c v tracks c̈* = kp (c* − c) − kd ċ (world, m/s²).

use geom::Vector3;

use super::{check_gain, critical, Task};
use crate::{Context, Cost, TaskId, WbcError};

/// Tracks a CoM position (m, world) with stiffness `kp` (1/s²) and damping `kd` (1/s; critical,
/// 2 √kp, unless set), per-axis weights (x, y, z). Off while it has no target.
#[derive(Debug, Clone, PartialEq)]
pub struct ComTask {
    /// Target (m, world); `None`: the task adds nothing.
    pub target: Option<Vector3<f64>>,
    /// Stiffness kp (1/s²).
    pub kp: f64,
    /// Damping kd (1/s); `None`: critical.
    pub kd: Option<f64>,
    /// Weights of the x, y and z residuals.
    pub axes: [f64; 3],
}

impl ComTask {
    /// A CoM task of stiffness `kp` (1/s²), critically damped, all axes weighted 1, no target.
    ///
    /// # Errors
    /// [`WbcError::BadSetting`] for a negative or non-finite kp.
    pub fn new(kp: f64) -> Result<Self, WbcError> {
        check_gain("com kp", kp)?;
        Ok(Self {
            target: None,
            kp,
            kd: None,
            axes: [1.0; 3],
        })
    }
}

impl Task for ComTask {
    fn name(&self) -> &'static str {
        "com"
    }

    fn add_cost(
        &mut self,
        ctx: &Context<'_>,
        _me: TaskId,
        cost: &mut Cost<'_>,
    ) -> Result<(), WbcError> {
        let Some(target) = self.target else {
            return Ok(());
        };
        let kd = self.kd.unwrap_or_else(|| critical(self.kp));
        let [com, vel, drift] = ctx.com;
        let acc = (target - com) * self.kp - vel * kd - drift;
        cost.add_rows(ctx.com_jacobian, acc.as_slice(), &self.axes);
        Ok(())
    }
}
