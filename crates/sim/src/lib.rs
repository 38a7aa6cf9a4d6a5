//! Rigid-body simulation of an `rbd::Model` on rapier: one rigid body per joint's link (the
//! inertias rbd merged from the URDF), rapier multibody joints for the revolute and prismatic
//! joints, a free root for a floating base; fixed boxes for the environment. Foundation of the
//! closed-loop experiments (the controller, PD motors and the scenarios come on top).
//!
//! Frames: world z up, gravity along −z; a body's frame is its joint's frame (Pinocchio's
//! convention), so rbd's placements at q give the bodies' poses.

use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use rapier3d_f64::prelude::*;

/// Errors of this crate.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// The configuration is not usable.
    #[error(transparent)]
    Dynamics(#[from] rbd::RbdError),
    /// A setting is out of range.
    #[error("setting {field} = {value}: must be finite and > 0")]
    BadSetting {
        /// The setting.
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// rapier refused a joint.
    #[error("joint {0:?} could not be added to the multibody")]
    Joint(String),
}

/// Settings of a [`Simulation`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// Physics step (s). Default 0.002.
    pub dt: f64,
    /// Gravity along −z (m/s²); 0 for none. Default 9.81.
    pub gravity: f64,
}

impl Default for Settings {
    fn default() -> Self {
        Self { dt: 0.002, gravity: 9.81 }
    }
}

fn vec(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

fn nvec(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

fn rot(m: &Matrix3<f64>) -> Rotation {
    let q = UnitQuaternion::from_matrix(m);
    Rotation::from_xyzw(q.i, q.j, q.k, q.w)
}

fn pose(m: &rbd::spatial::Se3) -> Pose {
    Pose::from_parts(vec(&m.translation), rot(&m.rotation))
}

/// The simulated world.
pub struct Simulation {
    bodies: RigidBodySet,
    colliders: ColliderSet,
    impulse_joints: ImpulseJointSet,
    multibody_joints: MultibodyJointSet,
    pipeline: PhysicsPipeline,
    islands: IslandManager,
    broad_phase: DefaultBroadPhase,
    narrow_phase: NarrowPhase,
    ccd: CCDSolver,
    soft: SoftBodySet,
    params: IntegrationParameters,
    gravity: Vector,
    /// One body per joint of the model (index 0, the universe, is a fixed body).
    links: Vec<RigidBodyHandle>,
    time: f64,
}

impl std::fmt::Debug for Simulation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Simulation").field("bodies", &self.bodies.len()).field("time", &self.time).finish_non_exhaustive()
    }
}

impl Simulation {
    /// The robot `model` at configuration `q0` (Pinocchio's q), with nothing around it.
    ///
    /// # Errors
    /// [`SimError`] for a bad q or setting.
    pub fn new(model: &rbd::Model, q0: &[f64], settings: Settings) -> Result<Self, SimError> {
        for (field, value) in [("dt", settings.dt), ("gravity", settings.gravity + 1.0)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(SimError::BadSetting { field, value });
            }
        }
        let mut data = rbd::Data::new(model);
        rbd::forward_kinematics(model, &mut data, q0)?;
        let mut bodies = RigidBodySet::new();
        let mut multibody_joints = MultibodyJointSet::new();
        let mut links = Vec::with_capacity(model.joints.len());
        for (i, joint) in model.joints.iter().enumerate() {
            let placement = pose(&data.o_m_i[i]);
            let builder = if i == 0 { RigidBodyBuilder::fixed() } else { RigidBodyBuilder::dynamic().can_sleep(false) };
            let inertia = &model.inertias[i];
            let mut body = builder.pose(placement).build();
            if i > 0 {
                let props = MassProperties::with_inertia_matrix(vec(&inertia.com), inertia.mass.max(1e-9), mat(&inertia.rotational));
                body.set_additional_mass_properties(props, true);
            }
            let handle = bodies.insert(body);
            links.push(handle);
            // rapier's revolute (prismatic) joint frees the x rotation (translation) of its joint
            // frames: frame 2 is the child's frame turned to put x on the axis, frame 1 the
            // joint's placement in the parent composed with the same turn.
            let framed = |mut j: GenericJoint, axis: &Vector3<f64>| {
                let turn = Rotation::from_rotation_arc(Vector::X, vec(&axis.normalize()));
                j.set_local_frame1(pose(&joint.placement) * Pose::from_parts(Vector::ZERO, turn));
                j.set_local_frame2(Pose::from_parts(Vector::ZERO, turn));
                j
            };
            let joint_data: Option<GenericJoint> = match joint.kind {
                rbd::JointKind::Revolute { axis } => Some(framed(RevoluteJointBuilder::new(Vector::X).build().into(), &axis)),
                rbd::JointKind::Prismatic { axis } => Some(framed(PrismaticJointBuilder::new(Vector::X).build().into(), &axis)),
                rbd::JointKind::FreeFlyer | rbd::JointKind::Universe => None,
            };
            if let Some(jd) = joint_data {
                let parent = links[joint.parent];
                multibody_joints.insert(parent, handle, jd, true).ok_or_else(|| SimError::Joint(joint.name.clone()))?;
            }
        }
        let mut sim = Self {
            bodies,
            colliders: ColliderSet::new(),
            impulse_joints: ImpulseJointSet::new(),
            multibody_joints,
            pipeline: PhysicsPipeline::new(),
            islands: IslandManager::new(),
            broad_phase: DefaultBroadPhase::new(),
            narrow_phase: NarrowPhase::new(),
            ccd: CCDSolver::new(),
            soft: SoftBodySet::new(),
            params: IntegrationParameters { dt: settings.dt, ..IntegrationParameters::default() },
            gravity: Vector::new(0.0, 0.0, -settings.gravity),
            links,
            time: 0.0,
        };
        sim.set_joint_positions(model, q0);
        Ok(sim)
    }

    /// Sets the multibody joint coordinates to those of q (the root pose comes from the bodies).
    fn set_joint_positions(&mut self, model: &rbd::Model, q: &[f64]) {
        let roots: Vec<_> = self.multibody_joints.multibodies().map(|m| m.root().rigid_body_handle()).collect();
        for root in roots {
            let Some(root_link) = self.multibody_joints.rigid_body_link(root).copied() else { continue };
            let mut disp = Vec::new();
            if let Some(mb) = self.multibody_joints.get_multibody(root_link.multibody) {
                disp.resize(mb.ndofs(), 0.0);
                for (i, joint) in model.joints.iter().enumerate() {
                    if !matches!(joint.kind, rbd::JointKind::Revolute { .. } | rbd::JointKind::Prismatic { .. }) {
                        continue;
                    }
                    if let Some(link) = self.multibody_joints.rigid_body_link(self.links[i]) {
                        if link.multibody == root_link.multibody {
                            if let Some(l) = mb.link(link.id) {
                                disp[l.assembly_id()] = q[joint.idx_q];
                            }
                        }
                    }
                }
            }
            if let Some(mb) = self.multibody_joints.get_multibody_mut(root_link.multibody) {
                // rapier damps angular dofs by 0.1 by default; the URDF's dynamics has none.
                mb.damping_mut().fill(0.0);
                mb.apply_displacements(&disp);
                mb.forward_kinematics(&self.bodies, true);
                mb.update_rigid_bodies(&mut self.bodies, true);
            }
        }
    }

    /// The robot's state in Pinocchio's conventions for `model` (the model it was built from):
    /// q = [base position, base quaternion x y z w, joint positions], v = [base linear velocity
    /// of the base frame's origin and angular velocity, both in the base frame, joint velocities].
    #[must_use]
    pub fn state(&self, model: &rbd::Model) -> (nalgebra::DVector<f64>, nalgebra::DVector<f64>) {
        let mut q = model.neutral();
        let mut v = nalgebra::DVector::zeros(model.nv);
        for (i, joint) in model.joints.iter().enumerate() {
            match joint.kind {
                rbd::JointKind::FreeFlyer => {
                    let b = &self.bodies[self.links[i]];
                    let (t, r) = self.body_pose(i);
                    let uq = UnitQuaternion::from_matrix(&r);
                    q.as_mut_slice()[joint.idx_q..joint.idx_q + 7].copy_from_slice(&[t.x, t.y, t.z, uq.i, uq.j, uq.k, uq.w]);
                    let w = nvec(b.angvel());
                    let origin_vel = nvec(b.linvel()) + w.cross(&(t - nvec(b.center_of_mass())));
                    let (lin, ang) = (r.transpose() * origin_vel, r.transpose() * w);
                    v.as_mut_slice()[joint.idx_v..joint.idx_v + 6].copy_from_slice(&[lin.x, lin.y, lin.z, ang.x, ang.y, ang.z]);
                }
                rbd::JointKind::Revolute { .. } | rbd::JointKind::Prismatic { .. } => {
                    let Some(link) = self.multibody_joints.rigid_body_link(self.links[i]) else { continue };
                    let Some(mb) = self.multibody_joints.get_multibody(link.multibody) else { continue };
                    let Some(l) = mb.link(link.id) else { continue };
                    let coords = l.joint().coords();
                    q[joint.idx_q] = if matches!(joint.kind, rbd::JointKind::Revolute { .. }) { coords[3] } else { coords[0] };
                    v[joint.idx_v] = mb.generalized_velocity()[l.assembly_id()];
                }
                rbd::JointKind::Universe => {}
            }
        }
        (q, v)
    }

    /// Adds a fixed box (half extents in m) at `center` (world) with friction μ.
    pub fn add_box(&mut self, center: Vector3<f64>, half_extents: Vector3<f64>, friction: f64) {
        let body = self.bodies.insert(RigidBodyBuilder::fixed().translation(vec(&center)));
        self.colliders.insert_with_parent(ColliderBuilder::cuboid(half_extents.x, half_extents.y, half_extents.z).friction(friction), body, &mut self.bodies);
    }

    /// Adds a free box of `mass` (kg) at `center` (for sanity checks of contacts).
    pub fn add_free_box(&mut self, center: Vector3<f64>, half_extents: Vector3<f64>, mass: f64, friction: f64) -> usize {
        let body = self.bodies.insert(RigidBodyBuilder::dynamic().translation(vec(&center)).can_sleep(false));
        self.colliders.insert_with_parent(
            ColliderBuilder::cuboid(half_extents.x, half_extents.y, half_extents.z).density(0.0).mass(mass).friction(friction),
            body,
            &mut self.bodies,
        );
        self.links.push(body);
        self.links.len() - 1
    }

    /// One physics step.
    pub fn step(&mut self) {
        self.pipeline.step(
            self.gravity,
            &self.params,
            &mut self.islands,
            &mut self.broad_phase,
            &mut self.narrow_phase,
            &mut self.bodies,
            &mut self.colliders,
            &mut self.impulse_joints,
            &mut self.multibody_joints,
            &mut self.soft,
            &mut self.ccd,
            &(),
            &(),
        );
        self.time += self.params.dt;
    }

    /// Simulated time (s).
    #[must_use]
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Pose of body `index` (a joint index of the model, or an added free box): (translation,
    /// rotation) of its frame in the world.
    #[must_use]
    pub fn body_pose(&self, index: usize) -> (Vector3<f64>, Matrix3<f64>) {
        let b = &self.bodies[self.links[index]];
        let p = b.position();
        let q = p.rotation;
        let uq = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q.w, q.x, q.y, q.z));
        (nvec(p.translation), uq.to_rotation_matrix().into_inner())
    }

    /// Velocity of body `index`'s frame origin and its angular velocity (world axes, m/s, rad/s).
    #[must_use]
    pub fn body_velocity(&self, index: usize) -> (Vector3<f64>, Vector3<f64>) {
        let b = &self.bodies[self.links[index]];
        let w = nvec(b.angvel());
        let origin = nvec(b.position().translation);
        (nvec(b.linvel()) + w.cross(&(origin - nvec(b.center_of_mass()))), w)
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
    /// joints in the model's order) to `v`-like values: used by tests to start a motion.
    pub fn set_velocities(&mut self, v: &[f64]) {
        let handles: Vec<_> = self.multibody_joints.multibodies().map(|m| m.root().rigid_body_handle()).collect();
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
    }

    /// Total normal force (N) of every contact this step, from the solver's impulses.
    #[must_use]
    pub fn total_contact_force(&self) -> f64 {
        let impulse: f64 = self.narrow_phase.contact_pairs().flat_map(|p| p.manifolds()).flat_map(|m| m.points.iter()).map(|p| p.data.impulse).sum();
        impulse / self.params.dt
    }
}

fn mat(m: &Matrix3<f64>) -> rapier3d_f64::math::Matrix {
    rapier3d_f64::math::Matrix::from_cols(
        Vector::new(m[(0, 0)], m[(1, 0)], m[(2, 0)]),
        Vector::new(m[(0, 1)], m[(1, 1)], m[(2, 1)]),
        Vector::new(m[(0, 2)], m[(1, 2)], m[(2, 2)]),
    )
}

/// World inertia about the body's centre of mass (kg m²).
fn world_inertia(b: &RigidBody) -> Matrix3<f64> {
    let mp = b.mass_properties().local_mprops;
    let (tr, r) = {
        let p = b.position();
        let q = p.rotation;
        (p.translation, UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q.w, q.x, q.y, q.z)))
    };
    let _ = tr;
    let pr = mp.principal_inertia();
    let f = mp.principal_inertia_local_frame;
    let fr = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(f.w, f.x, f.y, f.z));
    let rot = (r * fr).to_rotation_matrix().into_inner();
    rot * Matrix3::from_diagonal(&Vector3::new(pr.x, pr.y, pr.z)) * rot.transpose()
}
