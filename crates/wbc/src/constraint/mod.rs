//! Constraints: the QP's rows. A constraint declares the most rows it can add ([`Budget`]), so
//! the QP is sized before any step, adds them through [`Rows`] each period with a tag of its
//! own, and puts a failing row into words. Add a constraint type by implementing [`Constraint`]
//! and passing it to [`Controller::add_constraint`](crate::Controller::add_constraint).

mod collision;
mod com_polygon;
mod dynamics;
mod force_limits;
mod joint_limits;
mod non_sliding;
mod torque_limits;

pub use collision::CollisionDamper;
pub use com_polygon::ComPolygon;
pub use dynamics::FloatingBaseDynamics;
pub use force_limits::{ForceLimit, ForceLimits};
pub use joint_limits::JointLimits;
pub use non_sliding::{ContactGains, NonSliding};
pub use torque_limits::TorqueLimits;

use std::any::Any;

use crate::{Budget, Context, Cost, Rows, WbcError};

/// What a constraint may look at when it declares its budget or names a row.
#[derive(Debug)]
pub struct Setup<'a> {
    /// The robot.
    pub model: &'a rbd::Model,
    /// Contact names by slot (empty: removed).
    pub contact_names: &'a [String],
    /// Number of points of each contact slot (0: removed).
    pub contact_points: &'a [usize],
}

/// A set of rows of the controller's QP.
pub trait Constraint: Any + std::fmt::Debug + Send + Sync {
    /// A short name for errors (`"torque limits"`).
    fn name(&self) -> &str;

    /// The most rows it can add in one period, every contact active.
    fn budget(&self, setup: &Setup<'_>) -> Budget;

    /// Adds this period's rows.
    ///
    /// # Errors
    /// A [`WbcError`] when an input is unusable, or [`WbcError::RowBudget`] from [`Rows`].
    fn add_rows(&mut self, ctx: &Context<'_>, rows: &mut Rows<'_>) -> Result<(), WbcError>;

    /// Adds terms to the QP's cost, before any row: for a constraint that can be held softly
    /// instead (the non-sliding contacts as a weighted task, as TSID's contact tasks). Default:
    /// none.
    ///
    /// # Errors
    /// A [`WbcError`] when an input is unusable.
    fn add_cost(&mut self, _ctx: &Context<'_>, _cost: &mut Cost<'_>) -> Result<(), WbcError> {
        Ok(())
    }

    /// Words for the row it tagged `tag` ("upper torque limit of joint \"l_knee\"").
    fn describe(&self, setup: &Setup<'_>, tag: usize) -> String;
}
