//! The posture task: each joint's q̈ tracks kp (q* − q) − kd v, per joint gains and weights.

use nalgebra::DVector;

use super::{check_gain, critical, Task};
use crate::{Context, Cost, TaskId, WbcError};

/// Joint-space posture: for every degree of freedom i with a weight ρᵢ > 0, ½ w ρᵢ (q̈ᵢ − q̈ᵢ*)²
/// with q̈ᵢ* = kpᵢ (q*ᵢ − qᵢ) − kdᵢ vᵢ. Vectors are indexed like v (Pinocchio's layout); the
/// reference is a whole q. Only one-dof joints (revolute, prismatic) are tracked: the base's
/// entries are ignored.
#[derive(Debug, Clone, PartialEq)]
pub struct PostureTask {
    /// Reference configuration (nq; Pinocchio's layout, base quaternion x y z w).
    pub reference: DVector<f64>,
    /// Stiffness per dof (1/s², length nv).
    pub kp: DVector<f64>,
    /// Damping per dof (1/s, length nv); `None`: critical, 2 √kp.
    pub kd: Option<DVector<f64>>,
    /// Weight per dof (length nv; 0 masks a joint out).
    pub weights: DVector<f64>,
    /// v index and q index of each tracked joint.
    joints: Vec<(usize, usize)>,
}

impl PostureTask {
    /// The posture task of `model` at its neutral configuration, stiffness `kp` (1/s²) on every
    /// joint, critically damped, every joint weighted 1.
    ///
    /// # Errors
    /// [`WbcError::BadSetting`] for a negative or non-finite kp.
    pub fn new(model: &rbd::Model, kp: f64) -> Result<Self, WbcError> {
        check_gain("posture kp", kp)?;
        let joints = model
            .joints
            .iter()
            .filter(|j| j.kind.is_one_dof())
            .map(|j| (j.idx_v, j.idx_q))
            .collect();
        Ok(Self {
            reference: model.neutral(),
            kp: DVector::from_element(model.nv, kp),
            kd: None,
            weights: DVector::from_element(model.nv, 1.0),
            joints,
        })
    }

    /// Checks the vectors' lengths and values against the model.
    ///
    /// # Errors
    /// [`WbcError::BadSetting`] naming the vector, or [`WbcError::Dynamics`] for the reference.
    pub fn check(&self, model: &rbd::Model) -> Result<(), WbcError> {
        let bad = |field, value: f64, expected| {
            Err(WbcError::BadSetting {
                field,
                value,
                expected,
            })
        };
        rbd::check_q(model, self.reference.as_slice())?;
        #[allow(clippy::cast_precision_loss)]
        for (field, v) in [
            ("posture kp", Some(&self.kp)),
            ("posture kd", self.kd.as_ref()),
            ("posture weights", Some(&self.weights)),
        ] {
            let Some(v) = v else { continue };
            if v.len() != model.nv {
                return bad(field, v.len() as f64, "one entry per dof (nv)");
            }
            if let Some(x) = v.iter().find(|x| !(x.is_finite() && **x >= 0.0)) {
                return bad(field, *x, "finite and >= 0");
            }
        }
        Ok(())
    }
}

impl Task for PostureTask {
    fn name(&self) -> &'static str {
        "posture"
    }

    fn add_cost(
        &mut self,
        ctx: &Context<'_>,
        _me: TaskId,
        cost: &mut Cost<'_>,
    ) -> Result<(), WbcError> {
        self.check(ctx.model)?;
        for &(iv, iq) in &self.joints {
            let rho = self.weights[iv];
            if rho == 0.0 {
                continue;
            }
            let kp = self.kp[iv];
            let kd = self.kd.as_ref().map_or_else(|| critical(kp), |kd| kd[iv]);
            let des = kp * (self.reference[iq] - ctx.q[iq]) - kd * ctx.v[iv];
            cost.add_entry(iv, rho, des);
        }
        Ok(())
    }
}
