//! Reading the simulated state back: the robot's q and v in Pinocchio's conventions, body poses
//! and velocities, momentum; and setting the multibody's velocities (for tests).

use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use rapier3d_f64::prelude::*;

use crate::convert::{matrix, nvec};
use crate::{Body, SimError, Simulation};

impl Simulation {
    /// The robot's state in Pinocchio's conventions for the model it was built from:
    /// q (len nq) = [base position (m, world), base quaternion x y z w, joint positions],
    /// v (len nv) = [linear velocity of the base frame's origin and angular velocity, both in the
    /// base frame, joint velocities].
    #[must_use]
    pub fn state(&self) -> (nalgebra::DVector<f64>, nalgebra::DVector<f64>) {
        let model = &self.robot.model;
        let mut q = model.neutral();
        let mut v = nalgebra::DVector::zeros(model.nv);
        for (i, joint) in model.joints.iter().enumerate() {
            match joint.kind {
                rbd::JointKind::FreeFlyer => {
                    let b = &self.bodies[self.robot.links[i]];
                    let (t, r) = pose_of(b);
                    let uq = UnitQuaternion::from_matrix(&r);
                    q.as_mut_slice()[joint.idx_q..joint.idx_q + 7]
                        .copy_from_slice(&[t.x, t.y, t.z, uq.i, uq.j, uq.k, uq.w]);
                    let w = nvec(b.angvel());
                    let origin_vel = nvec(b.linvel()) + w.cross(&(t - nvec(b.center_of_mass())));
                    let (lin, ang) = (r.transpose() * origin_vel, r.transpose() * w);
                    v.as_mut_slice()[joint.idx_v..joint.idx_v + 6]
                        .copy_from_slice(&[lin.x, lin.y, lin.z, ang.x, ang.y, ang.z]);
                }
                rbd::JointKind::Revolute { .. } | rbd::JointKind::Prismatic { .. } => {
                    let Some(link) = self.multibody_joints.rigid_body_link(self.robot.links[i])
                    else {
                        continue;
                    };
                    let Some(mb) = self.multibody_joints.get_multibody(link.multibody) else {
                        continue;
                    };
                    let Some(l) = mb.link(link.id) else { continue };
                    let coords = l.joint().coords();
                    q[joint.idx_q] = if matches!(joint.kind, rbd::JointKind::Revolute { .. }) {
                        coords[3]
                    } else {
                        coords[0]
                    };
                    v[joint.idx_v] = mb.generalized_velocity()[l.assembly_id()];
                }
                rbd::JointKind::Universe => {}
            }
        }
        (q, v)
    }

    /// Pose of `body` (a link, by its joint, or a free body): (translation (m), rotation) of its
    /// frame in the world.
    ///
    /// # Errors
    /// [`SimError::UnknownBody`] for a body this simulation does not have.
    pub fn body_pose(&self, body: Body) -> Result<(Vector3<f64>, Matrix3<f64>), SimError> {
        let h = self.checked_handle(body)?;
        Ok(pose_of(&self.bodies[h]))
    }

    /// Velocity of `body`'s frame origin and its angular velocity (world axes, m/s, rad/s).
    ///
    /// # Errors
    /// [`SimError::UnknownBody`] for a body this simulation does not have.
    pub fn body_velocity(&self, body: Body) -> Result<(Vector3<f64>, Vector3<f64>), SimError> {
        let b = &self.bodies[self.checked_handle(body)?];
        let w = nvec(b.angvel());
        let origin = nvec(b.position().translation);
        Ok((
            nvec(b.linvel()) + w.cross(&(origin - nvec(b.center_of_mass()))),
            w,
        ))
    }

    /// Linear momentum (kg m/s) and angular momentum about the world origin (kg m²/s) of the
    /// dynamic bodies.
    #[must_use]
    pub fn momentum(&self) -> (Vector3<f64>, Vector3<f64>) {
        let (mut p, mut l) = (Vector3::zeros(), Vector3::zeros());
        for (_, b) in self.bodies.iter() {
            if !b.is_dynamic() {
                continue;
            }
            let m = b.mass();
            let c = nvec(b.center_of_mass());
            let v = nvec(b.linvel());
            let w = nvec(b.angvel());
            let iw = world_inertia(b) * w;
            p += v * m;
            l += c.cross(&(v * m)) + iw;
        }
        (p, l)
    }

    /// Sets the generalized velocity of every multibody (rapier's order: root 6 dofs, then the
    /// joints in the model's order) to `v` (len nv): used by tests to start a motion.
    ///
    /// # Errors
    /// [`SimError::BadInput`] for a wrong length or a non-finite entry.
    pub fn set_velocities(&mut self, v: &[f64]) -> Result<(), SimError> {
        crate::servo::check("v", v, self.robot.model.nv)?;
        let handles: Vec<_> = self
            .multibody_joints
            .multibodies()
            .map(|m| m.root().rigid_body_handle())
            .collect();
        for h in handles {
            if let Some(link) = self.multibody_joints.rigid_body_link(h).copied() {
                if let Some(mb) = self.multibody_joints.get_multibody_mut(link.multibody) {
                    let mut gv = mb.generalized_velocity_mut();
                    for (i, x) in gv.iter_mut().enumerate() {
                        *x = v.get(i).copied().unwrap_or(0.0);
                    }
                    mb.update_rigid_bodies(&mut self.bodies, false);
                }
            }
        }
        Ok(())
    }
}

/// A body's frame in the world: (translation, rotation).
fn pose_of(b: &RigidBody) -> (Vector3<f64>, Matrix3<f64>) {
    let p = b.position();
    (nvec(p.translation), matrix(p.rotation))
}

/// World inertia about the body's centre of mass (kg m²).
fn world_inertia(b: &RigidBody) -> Matrix3<f64> {
    let mp = b.mass_properties().local_mprops;
    let r = matrix(b.position().rotation);
    let pr = mp.principal_inertia();
    let f = matrix(mp.principal_inertia_local_frame);
    let rot = r * f;
    rot * Matrix3::from_diagonal(&Vector3::new(pr.x, pr.y, pr.z)) * rot.transpose()
}
