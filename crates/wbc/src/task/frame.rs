//! The 6D frame task, with the impedance force control of the paper's eqs. 10 and 11.

use geom::Vector3;
use nalgebra::DMatrix;

use super::{check_gain, critical, Task};
use crate::{Context, Cost, Layout, TaskId, WbcError};

/// Impedance force control of a frame task (paper eqs. 10 and 11): with Δf = f_measured −
/// f_objective, the target position moves by K_p Δf + K_d d(Δf)/dt each period, so the frame
/// yields where the environment pushes harder than wanted and presses where it pushes less.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceTask {
    /// Objective force on the robot (N, world), used as is unless `limit_by_kappa`.
    pub objective: Vector3<f64>,
    /// Admittance gain K_p (m/N per period).
    pub kp: f64,
    /// Damping gain K_d (m s/N per period).
    pub kd: f64,
    /// The paper's section VI law: the objective is the measured force itself (no action)
    /// until the measured force exceeds f̄ = m g (1 − κ), then f̄ along it.
    pub limit_by_kappa: bool,
    /// Δf of the previous period (N), for the derivative; start at zero.
    pub previous_error: Vector3<f64>,
}

/// Tracks a world placement of a robot frame: the frame's acceleration [a; α] (world-aligned,
/// at the frame origin) tracks kp e − kd [v; ω] with e = [p* − p; log(R* Rᵀ)], per-axis gains and
/// weights ([x, y, z, rx, ry, rz]); damping critical unless set. With a [`ForceTask`] its target
/// moves under the force measured at the frame ([`Context::measured_force`]).
#[derive(Debug, Clone, PartialEq)]
pub struct FrameTask {
    name: String,
    frame: rbd::FrameId,
    /// Target placement (world).
    pub target: rbd::spatial::Se3,
    /// Stiffness per axis (1/s²).
    pub kp: [f64; 6],
    /// Damping per axis (1/s); `None`: critical, 2 √kp.
    pub kd: Option<[f64; 6]>,
    /// Weight per axis (0 leaves an axis free).
    pub axes: [f64; 6],
    /// Impedance force control moving the target, if any.
    pub force: Option<ForceTask>,
    jacobian: DMatrix<f64>,
}

impl FrameTask {
    /// A task on `frame` (a URDF link or joint name) tracking `target`, stiffness `kp` (1/s²) on
    /// every axis, critically damped, every axis weighted 1.
    ///
    /// # Errors
    /// [`WbcError::BadContact`] for an unknown frame or a non-finite target,
    /// [`WbcError::BadSetting`] for a bad kp.
    pub fn new(
        model: &rbd::Model,
        frame: &str,
        target: rbd::spatial::Se3,
        kp: f64,
    ) -> Result<Self, WbcError> {
        check_gain("frame kp", kp)?;
        let id = crate::frame_id(model, frame)?;
        check_target(frame, &target)?;
        Ok(Self {
            name: format!("frame {frame}"),
            frame: id,
            target,
            kp: [kp; 6],
            kd: None,
            axes: [1.0; 6],
            force: None,
            jacobian: DMatrix::zeros(6, model.nv),
        })
    }

    /// The robot frame.
    #[must_use]
    pub fn frame(&self) -> rbd::FrameId {
        self.frame
    }
}

pub(crate) fn check_target(frame: &str, t: &rbd::spatial::Se3) -> Result<(), WbcError> {
    if t.translation
        .iter()
        .chain(t.rotation.iter())
        .all(|x| x.is_finite())
    {
        Ok(())
    } else {
        Err(WbcError::BadContact {
            name: frame.to_owned(),
            problem: "the target is not finite".into(),
        })
    }
}

impl Task for FrameTask {
    fn name(&self) -> &str {
        &self.name
    }

    fn reserve(&mut self, layout: &Layout) {
        if self.jacobian.ncols() != layout.nv {
            self.jacobian = DMatrix::zeros(6, layout.nv);
        }
    }

    fn add_cost(
        &mut self,
        ctx: &Context<'_>,
        me: TaskId,
        cost: &mut Cost<'_>,
    ) -> Result<(), WbcError> {
        if let Some(f) = &mut self.force {
            let measured = ctx.measured_force(me);
            if !measured.iter().all(|x| x.is_finite()) {
                return Err(WbcError::NotFinite("measured force"));
            }
            let objective = if f.limit_by_kappa {
                let limit = ctx.weight * (1.0 - ctx.kappa[0]).max(0.0);
                let norm = measured.norm();
                if norm > limit {
                    measured * (limit / norm)
                } else {
                    measured
                }
            } else {
                f.objective
            };
            let error = measured - objective;
            self.target.translation += error * f.kp + (error - f.previous_error) * (f.kd / ctx.dt);
            f.previous_error = error;
        }
        if cost.weight() == 0.0 {
            return Ok(());
        }
        let (model, data, v) = (ctx.model, ctx.data, ctx.v);
        let drift = rbd::read::frame_drift(model, data, self.frame)?;
        let now = rbd::read::placement(model, data, self.frame)?;
        rbd::read::frame_jacobian(model, data, self.frame, &mut self.jacobian)?;
        let ep = self.target.translation - now.translation;
        let eo = rbd::spatial::log3(&(self.target.rotation * now.rotation.transpose()));
        let mut b = [0.0; 6];
        for (r, br) in b.iter_mut().enumerate() {
            let vel: f64 = (0..v.len()).map(|i| self.jacobian[(r, i)] * v[i]).sum();
            let e = if r < 3 { ep[r] } else { eo[r - 3] };
            let kd = self.kd.map_or_else(|| critical(self.kp[r]), |kd| kd[r]);
            *br = self.kp[r] * e - kd * vel - drift[r];
        }
        cost.add_rows(&self.jacobian, &b, &self.axes);
        Ok(())
    }
}
