//! Tasks: the terms of the QP's cost. A task adds ½ w ‖A y − b‖² terms through [`Cost`], w being
//! the weight the controller holds for it ([`Controller::set_task_weight`](crate::Controller)).
//! Add a task type by implementing [`Task`] and passing it to
//! [`Controller::add_task`](crate::Controller::add_task).

mod com;
mod contact_force;
mod cop;
mod force_change;
pub(crate) mod frame;
mod momentum;
mod posture;
mod tangential;

pub use com::ComTask;
pub use contact_force::ContactForceTask;
pub use cop::CopTask;
pub use force_change::ForceChangeTask;
pub use frame::{ForceTask, FrameTask};
pub use momentum::AngularMomentumTask;
pub use posture::PostureTask;
pub use tangential::TangentialForceTask;

use std::any::Any;

use crate::{Context, Cost, Layout, TaskId, WbcError};

/// A term of the controller's cost.
pub trait Task: Any + std::fmt::Debug + Send + Sync {
    /// A short name for outputs and errors (`"com"`, `"frame l_sole"`).
    fn name(&self) -> &str;

    /// Adds the task's terms for this period. `me` is the task's own id (for inputs addressed to
    /// it, such as [`Context::measured_force`]).
    ///
    /// # Errors
    /// A [`WbcError`] when an input is unusable (the step fails with it).
    fn add_cost(
        &mut self,
        ctx: &Context<'_>,
        me: TaskId,
        cost: &mut Cost<'_>,
    ) -> Result<(), WbcError>;

    /// Called when the task is added and whenever the contacts change, with the largest layout
    /// of the QP: the place to size work buffers so that [`Task::add_cost`] allocates nothing.
    fn reserve(&mut self, _layout: &Layout) {}
}

/// Critical damping 2 √kp for a stiffness kp (1/s²).
pub(crate) fn critical(kp: f64) -> f64 {
    2.0 * kp.sqrt()
}

pub(crate) fn check_gain(field: &'static str, x: f64) -> Result<(), WbcError> {
    if x.is_finite() && x >= 0.0 {
        Ok(())
    } else {
        Err(WbcError::BadSetting {
            field,
            value: x,
            expected: "finite and >= 0",
        })
    }
}
