//! PD servos on the actuated joints: gains, targets and feed-forward torques, the torque each
//! servo applies (clamped to the URDF's effort limit), and loading them into rapier each step.

use rapier3d_f64::prelude::*;

use crate::{Gains, SimError, Simulation};

#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Servo {
    pub(crate) gains: Gains,
    pub(crate) target: f64,
    pub(crate) target_velocity: f64,
    pub(crate) feedforward: f64,
}

/// Checks a vector's length and entries.
pub(crate) fn check(what: &'static str, x: &[f64], n: usize) -> Result<(), SimError> {
    if x.len() != n {
        return Err(SimError::BadInput {
            what,
            message: format!("length {} instead of {n}", x.len()),
        });
    }
    if let Some(k) = x.iter().position(|e| !e.is_finite()) {
        return Err(SimError::BadInput {
            what,
            message: format!("entry {k} is {}", x[k]),
        });
    }
    Ok(())
}

impl Simulation {
    /// Sets force-based PD servos on every actuated joint: `gains(joint)` gives the gains
    /// (`None`: the joint stays passive); torques are clamped to the URDF's effort limits. The
    /// targets start at the joints' current positions and zero velocity.
    ///
    /// # Errors
    /// [`SimError::BadSetting`] for a gain that is negative or not finite (no servo changes).
    pub fn set_gains(
        &mut self,
        gains: impl Fn(rbd::JointId) -> Option<Gains>,
    ) -> Result<(), SimError> {
        let motors = &self.robot.motors;
        let chosen: Vec<(rbd::JointId, Option<Gains>)> = self
            .robot
            .model
            .joint_ids()
            .filter(|id| motors[id.index()].is_some())
            .map(|id| (id, gains(id)))
            .collect();
        for (_, g) in &chosen {
            if let Some(g) = g {
                for (field, value) in [("kp", g.kp), ("kd", g.kd)] {
                    if !(value.is_finite() && value >= 0.0) {
                        return Err(SimError::BadSetting { field, value });
                    }
                }
            }
        }
        for (id, g) in chosen {
            let i = id.index();
            let (q, _) = self.joint_state(i).unwrap_or((0.0, 0.0));
            self.robot.servos[i] = g.map(|g| Servo {
                gains: g,
                target: q,
                target_velocity: 0.0,
                feedforward: 0.0,
            });
        }
        Ok(())
    }

    /// Sets the PD targets of every actuated joint from a configuration `q` (len nq) and velocity
    /// `v` (len nv) in Pinocchio's layout (the free flyer's entries are ignored), without
    /// feed-forward torque.
    ///
    /// # Errors
    /// [`SimError::BadInput`] for a wrong length or a non-finite entry.
    pub fn set_targets(&mut self, q: &[f64], v: &[f64]) -> Result<(), SimError> {
        let zero = vec![0.0; self.robot.model.nv];
        self.set_targets_with_torque(q, v, &zero)
    }

    /// Sets the PD targets and a feed-forward torque `tau` (len nv, N m or N, Pinocchio's v
    /// layout) added to each servo's PD torque before its effort limit clamps the sum.
    ///
    /// # Errors
    /// [`SimError::BadInput`] for a wrong length or a non-finite entry.
    pub fn set_targets_with_torque(
        &mut self,
        q: &[f64],
        v: &[f64],
        tau: &[f64],
    ) -> Result<(), SimError> {
        let model = &self.robot.model;
        check("q", q, model.nq)?;
        check("v", v, model.nv)?;
        check("tau", tau, model.nv)?;
        for (i, joint) in model.joints.iter().enumerate() {
            if let Some(s) = self.robot.servos.get_mut(i).and_then(Option::as_mut) {
                s.target = q[joint.idx_q];
                s.target_velocity = v[joint.idx_v];
                s.feedforward = tau[joint.idx_v];
            }
        }
        Ok(())
    }

    /// Position and velocity of joint `i`'s free axis.
    pub(crate) fn joint_state(&self, i: usize) -> Option<(f64, f64)> {
        let (h, axis, _) = self.robot.motors.get(i).copied().flatten()?;
        let (mb, id) = self.multibody_joints.get(h)?;
        let link = mb.link(id)?;
        Some((
            link.joint().coords()[axis as usize],
            mb.generalized_velocity()[link.assembly_id()],
        ))
    }

    /// The servo torque of joint `i` at its current state: kp (q* − q) + kd (v* − v), clamped.
    fn servo_torque(&self, i: usize) -> Option<(f64, bool)> {
        let s = self.robot.servos.get(i).copied().flatten()?;
        let (_, _, effort) = self.robot.motors[i]?;
        let (q, v) = self.joint_state(i)?;
        let u = s.feedforward + s.gains.kp * (s.target - q) + s.gains.kd * (s.target_velocity - v);
        Some(if u.abs() <= effort {
            (u, false)
        } else {
            (effort.copysign(u), true)
        })
    }

    /// Loads the servos into the multibody before a step. Within its effort limit a servo is a
    /// spring and damper integrated implicitly by rapier's generalized dynamics (backward Euler,
    /// stable for any gain on light links) plus the constant kd v* as a joint torque; saturated,
    /// it applies ± its effort limit as a joint torque (equal and opposite on the two bodies).
    /// The feed-forward torque is part of the constant joint torque.
    pub(crate) fn load_servos(&mut self) {
        for &h in &self.robot.links {
            if let Some(b) = self.bodies.get_mut(h) {
                b.reset_forces(false);
                b.reset_torques(false);
            }
        }
        for i in 0..self.robot.motors.len() {
            let Some((h, axis, _)) = self.robot.motors[i] else {
                continue;
            };
            let servo = self.robot.servos[i];
            let torque = self.servo_torque(i);
            let Some((mb, id)) = self.multibody_joints.get_mut(h) else {
                continue;
            };
            let Some(link) = mb.link_mut(id) else {
                continue;
            };
            let a = axis as usize;
            let dof = link.assembly_id();
            let (applied, spring) = match (servo, torque) {
                (Some(s), Some((_, false))) => {
                    link.joint.set_spring(a, s.gains.kp, s.target);
                    (s.feedforward + s.gains.kd * s.target_velocity, s.gains.kd)
                }
                (Some(_), Some((u, true))) => {
                    link.joint.set_spring(a, 0.0, 0.0);
                    (u, 0.0)
                }
                _ => {
                    link.joint.set_spring(a, 0.0, 0.0);
                    (0.0, 0.0)
                }
            };
            mb.damping_mut()[dof] = spring;
            if applied != 0.0 {
                self.apply_joint_torque(i, applied);
            }
        }
    }

    /// A generalized force on joint `i`: a torque (force) along its world axis on its body and
    /// the opposite on its parent's.
    fn apply_joint_torque(&mut self, i: usize, u: f64) {
        let Some((h, axis, _)) = self.robot.motors[i] else {
            return;
        };
        let Some((mb, id)) = self.multibody_joints.get(h) else {
            return;
        };
        let Some(link) = mb.link(id) else { return };
        let child = link.rigid_body_handle();
        let Some(parent) = link
            .parent_id()
            .and_then(|p| mb.link(p))
            .map(rapier3d_f64::dynamics::MultibodyLink::rigid_body_handle)
        else {
            return;
        };
        let frame2 = link.joint().data.local_frame2;
        let Some(body) = self.bodies.get(child) else {
            return;
        };
        let world = *body.position() * frame2;
        let dir = world.rotation * Vector::X;
        let at = world.translation;
        for (b, sign) in [(child, 1.0), (parent, -1.0)] {
            if let Some(rb) = self.bodies.get_mut(b) {
                if axis == JointAxis::AngX {
                    rb.add_torque(dir * (sign * u), false);
                } else {
                    rb.add_force_at_point(dir * (sign * u), at, false);
                }
            }
        }
    }

    /// The torque (N m or N) each servo applies at the current state (from its gains and targets,
    /// clamped to the effort limit): what a PD servo reports. Zero for passive joints; len nv,
    /// Pinocchio's v layout.
    #[must_use]
    pub fn motor_torques(&self) -> nalgebra::DVector<f64> {
        let model = &self.robot.model;
        let mut tau = nalgebra::DVector::zeros(model.nv);
        for (i, joint) in model.joints.iter().enumerate() {
            if let Some((u, _)) = self.servo_torque(i) {
                tau[joint.idx_v] = u;
            }
        }
        tau
    }
}
