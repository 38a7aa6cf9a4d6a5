//! Rigid-body simulation of an `rbd::Model` on rapier: one rigid body per joint's link (the
//! inertias rbd merged from the URDF, the URDF's collision shapes), rapier multibody joints for
//! the revolute and prismatic joints with the URDF's limits and force-based PD motors clamped to
//! the URDF's effort limits, a free root for a floating base; fixed boxes, cylinders and spheres
//! for the environment. Self-contacts are off, nothing sleeps, steps are deterministic (one
//! thread, no randomness).
//!
//! Frames: world z up, gravity along −z; a body's frame is its joint's frame (Pinocchio's
//! convention), so rbd's placements at q give the bodies' poses. The state reads back in
//! Pinocchio's conventions ([`Simulation::state`]); contact wrenches per link come from the
//! contact solver's impulses ([`Simulation::contact_wrenches`]).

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
    /// A vector has the wrong length or a non-finite entry.
    #[error("{what}: {message}")]
    BadInput {
        /// Which argument.
        what: &'static str,
        /// What is wrong.
        message: String,
    },
}

/// A fixed solid of the environment, in the frame of its pose (a cylinder's axis is z).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Solid {
    /// A box of half extents (m).
    Box {
        /// Half extents along x, y, z (m).
        half_extents: Vector3<f64>,
    },
    /// A cylinder along z.
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Half length (m).
        half_length: f64,
    },
    /// A sphere.
    Sphere {
        /// Radius (m).
        radius: f64,
    },
}

/// The net contact wrench the environment exerts on one robot body this step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkWrench {
    /// The body (a joint index of the model).
    pub joint: usize,
    /// Force (N, world axes).
    pub force: Vector3<f64>,
    /// Torque about the body frame's origin (N m, world axes).
    pub torque: Vector3<f64>,
    /// Contact points that carried an impulse.
    pub points: usize,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Servo {
    gains: Gains,
    target: f64,
    target_velocity: f64,
    feedforward: f64,
}

/// PD gains of a joint motor (force based: N m/rad and N m s/rad for revolute joints, N/m and
/// N s/m for prismatic ones).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gains {
    /// Stiffness.
    pub kp: f64,
    /// Damping.
    pub kd: f64,
}

/// Settings of a [`Simulation`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// Physics step (s). Default 0.002.
    pub dt: f64,
    /// Gravity along −z (m/s²); 0 for none. Default 9.81.
    pub gravity: f64,
    /// rapier's solver iterations (substeps) per step. Default 4.
    pub solver_iterations: usize,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            dt: 0.002,
            gravity: 9.81,
            solver_iterations: 4,
        }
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
    /// Body handle → joint index of the model.
    link_of: std::collections::HashMap<RigidBodyHandle, usize>,
    /// Colliders of each robot body (by joint index).
    link_colliders: Vec<Vec<ColliderHandle>>,
    /// URDF collision elements that were not built (meshes): (link, file).
    skipped: Vec<(String, String)>,
    /// Per joint of the model: its multibody joint, free axis and effort limit (actuated joints).
    motors: Vec<Option<(MultibodyJointHandle, JointAxis, f64)>>,
    /// Per joint of the model: the servo's gains and targets.
    servos: Vec<Option<Servo>>,
    time: f64,
}

/// Collision groups: the robot's bodies never touch each other.
const ROBOT: Group = Group::GROUP_1;
const WORLD: Group = Group::GROUP_2;

fn robot_groups() -> InteractionGroups {
    InteractionGroups::new(ROBOT, WORLD, InteractionTestMode::And)
}

fn world_groups() -> InteractionGroups {
    InteractionGroups::new(WORLD, ROBOT.union(WORLD), InteractionTestMode::And)
}

/// The rapier shape of a URDF collision element and its pose in the shape's frame, or `None`
/// for meshes.
fn urdf_shape(g: &rbd::Geometry) -> Option<(SharedShape, Pose)> {
    // rapier's cylinders and capsules are along y; URDF's along z.
    let y_to_z = Pose::from_parts(
        Vector::ZERO,
        Rotation::from_rotation_arc(Vector::Y, Vector::Z),
    );
    match g {
        rbd::Geometry::Box { size } => Some((
            SharedShape::cuboid(size.x / 2.0, size.y / 2.0, size.z / 2.0),
            Pose::IDENTITY,
        )),
        rbd::Geometry::Cylinder { radius, length } => {
            Some((SharedShape::cylinder(length / 2.0, *radius), y_to_z))
        }
        rbd::Geometry::Capsule { radius, length } => Some((
            SharedShape::capsule_z(length / 2.0, *radius),
            Pose::IDENTITY,
        )),
        rbd::Geometry::Sphere { radius } => Some((SharedShape::ball(*radius), Pose::IDENTITY)),
        rbd::Geometry::Mesh { .. } => None,
    }
}

impl std::fmt::Debug for Simulation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Simulation")
            .field("bodies", &self.bodies.len())
            .field("time", &self.time)
            .finish_non_exhaustive()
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
        // Motors: one per revolute or prismatic joint, off (zero gains) until set.
        let mut motors = vec![None; model.joints.len()];
        for (i, joint) in model.joints.iter().enumerate() {
            let placement = pose(&data.o_m_i[i]);
            let builder = if i == 0 {
                RigidBodyBuilder::fixed()
            } else {
                RigidBodyBuilder::dynamic().can_sleep(false)
            };
            let inertia = &model.inertias[i];
            let mut body = builder.pose(placement).build();
            if i > 0 {
                let props = MassProperties::with_inertia_matrix(
                    vec(&inertia.com),
                    inertia.mass.max(1e-9),
                    mat(&inertia.rotational),
                );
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
                rbd::JointKind::Revolute { axis } => Some(framed(
                    RevoluteJointBuilder::new(Vector::X).build().into(),
                    &axis,
                )),
                rbd::JointKind::Prismatic { axis } => Some(framed(
                    PrismaticJointBuilder::new(Vector::X).build().into(),
                    &axis,
                )),
                rbd::JointKind::FreeFlyer | rbd::JointKind::Universe => None,
            };
            if let Some(jd) = joint_data {
                let parent = links[joint.parent.index()];
                let h = multibody_joints
                    .insert(parent, handle, jd, true)
                    .ok_or_else(|| SimError::Joint(joint.name.clone()))?;
                let axis = if matches!(joint.kind, rbd::JointKind::Revolute { .. }) {
                    JointAxis::AngX
                } else {
                    JointAxis::LinX
                };
                motors[i] = Some((h, axis, joint.effort_limit));
            }
        }
        // The URDF's collision shapes, massless (the bodies carry rbd's inertias), robot friction
        // 1 combined by minimum so the environment's coefficient rules.
        let mut colliders = ColliderSet::new();
        let mut link_colliders = vec![Vec::new(); model.joints.len()];
        let mut skipped = Vec::new();
        for c in &model.collisions {
            let Some((shape, local)) = urdf_shape(&c.geometry) else {
                if let rbd::Geometry::Mesh { filename, .. } = &c.geometry {
                    skipped.push((c.link.clone(), filename.clone()));
                }
                continue;
            };
            let collider = ColliderBuilder::new(shape)
                .position(pose(&c.placement) * local)
                .density(0.0)
                .friction(1.0)
                .friction_combine_rule(CoefficientCombineRule::Min)
                .restitution(0.0)
                .collision_groups(robot_groups())
                .build();
            let h = colliders.insert_with_parent(collider, links[c.joint.index()], &mut bodies);
            link_colliders[c.joint.index()].push(h);
        }
        let link_of = links.iter().enumerate().map(|(i, h)| (*h, i)).collect();
        let mut params = IntegrationParameters {
            dt: settings.dt,
            ..IntegrationParameters::default()
        };
        params.friction_model = FrictionModel::Coulomb;
        params.num_solver_iterations = settings.solver_iterations.max(1);
        let mut sim = Self {
            bodies,
            colliders,
            impulse_joints: ImpulseJointSet::new(),
            multibody_joints,
            pipeline: PhysicsPipeline::new(),
            islands: IslandManager::new(),
            broad_phase: DefaultBroadPhase::new(),
            narrow_phase: NarrowPhase::new(),
            ccd: CCDSolver::new(),
            soft: SoftBodySet::new(),
            params,
            gravity: Vector::new(0.0, 0.0, -settings.gravity),
            links,
            link_of,
            link_colliders,
            skipped,
            servos: vec![None; motors.len()],
            motors,
            time: 0.0,
        };
        sim.set_joint_positions(model, q0);
        sim.set_limits(model);
        Ok(sim)
    }

    /// Sets the multibody joint coordinates to those of q (the root pose comes from the bodies).
    fn set_joint_positions(&mut self, model: &rbd::Model, q: &[f64]) {
        let roots: Vec<_> = self
            .multibody_joints
            .multibodies()
            .map(|m| m.root().rigid_body_handle())
            .collect();
        for root in roots {
            let Some(root_link) = self.multibody_joints.rigid_body_link(root).copied() else {
                continue;
            };
            let mut disp = Vec::new();
            if let Some(mb) = self.multibody_joints.get_multibody(root_link.multibody) {
                disp.resize(mb.ndofs(), 0.0);
                for (i, joint) in model.joints.iter().enumerate() {
                    if !matches!(
                        joint.kind,
                        rbd::JointKind::Revolute { .. } | rbd::JointKind::Prismatic { .. }
                    ) {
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

    /// The URDF's position limits on the multibody joints.
    fn set_limits(&mut self, model: &rbd::Model) {
        for (i, joint) in model.joints.iter().enumerate() {
            let Some((h, axis, _)) = self.motors[i] else {
                continue;
            };
            let (lo, hi) = joint.position_limits;
            if lo.is_finite() && hi.is_finite() {
                if let Some((mb, id)) = self.multibody_joints.get_mut(h) {
                    if let Some(link) = mb.link_mut(id) {
                        link.joint.data.set_limits(axis, [lo, hi]);
                    }
                }
            }
        }
    }

    /// URDF collision elements that were not built (meshes are not loaded): (link, file name).
    #[must_use]
    pub fn skipped_shapes(&self) -> &[(String, String)] {
        &self.skipped
    }

    /// Turns the collision shapes of the body of joint `joint` on or off (e.g. a gripper's
    /// fingers that hang below the palm making a palm contact).
    pub fn set_body_collisions(&mut self, joint: usize, enabled: bool) {
        let groups = if enabled {
            robot_groups()
        } else {
            InteractionGroups::none()
        };
        for h in self.link_colliders.get(joint).into_iter().flatten() {
            if let Some(c) = self.colliders.get_mut(*h) {
                c.set_collision_groups(groups);
            }
        }
    }

    /// Sets force-based PD servos on every actuated joint: `gains(joint index)` gives the gains
    /// (`None`: the joint stays passive); torques are clamped to the URDF's effort limits. The
    /// targets start at the joints' current positions and zero velocity.
    pub fn set_gains(&mut self, gains: impl Fn(usize) -> Option<Gains>) {
        for i in 0..self.motors.len() {
            if self.motors[i].is_none() {
                continue;
            }
            let (q, _) = self.joint_state(i).unwrap_or((0.0, 0.0));
            self.servos[i] = gains(i).map(|g| Servo {
                gains: g,
                target: q,
                target_velocity: 0.0,
                feedforward: 0.0,
            });
        }
    }

    /// Sets the PD targets of every actuated joint from a configuration `q` and velocity `v` in
    /// Pinocchio's layout (the free flyer's entries are ignored), without feed-forward torque.
    ///
    /// # Errors
    /// [`SimError::BadInput`] for a wrong length or a non-finite entry.
    pub fn set_targets(
        &mut self,
        model: &rbd::Model,
        q: &[f64],
        v: &[f64],
    ) -> Result<(), SimError> {
        let zero = vec![0.0; model.nv];
        self.set_targets_with_torque(model, q, v, &zero)
    }

    /// Sets the PD targets and a feed-forward torque `tau` (N m, Pinocchio's v layout) added to
    /// each servo's PD torque before its effort limit clamps the sum.
    ///
    /// # Errors
    /// [`SimError::BadInput`] for a wrong length or a non-finite entry.
    pub fn set_targets_with_torque(
        &mut self,
        model: &rbd::Model,
        q: &[f64],
        v: &[f64],
        tau: &[f64],
    ) -> Result<(), SimError> {
        for (what, x, n) in [
            ("q", q, model.nq),
            ("v", v, model.nv),
            ("tau", tau, model.nv),
        ] {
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
        }
        for (i, joint) in model.joints.iter().enumerate() {
            if let Some(s) = self.servos.get_mut(i).and_then(Option::as_mut) {
                s.target = q[joint.idx_q];
                s.target_velocity = v[joint.idx_v];
                s.feedforward = tau[joint.idx_v];
            }
        }
        Ok(())
    }

    /// Position and velocity of joint `i`'s free axis.
    fn joint_state(&self, i: usize) -> Option<(f64, f64)> {
        let (h, axis, _) = self.motors.get(i).copied().flatten()?;
        let (mb, id) = self.multibody_joints.get(h)?;
        let link = mb.link(id)?;
        Some((
            link.joint().coords()[axis as usize],
            mb.generalized_velocity()[link.assembly_id()],
        ))
    }

    /// The servo torque of joint `i` at its current state: kp (q* − q) + kd (v* − v), clamped.
    fn servo_torque(&self, i: usize) -> Option<(f64, bool)> {
        let s = self.servos.get(i).copied().flatten()?;
        let (_, _, effort) = self.motors[i]?;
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
    fn load_servos(&mut self) {
        for &h in &self.links {
            if let Some(b) = self.bodies.get_mut(h) {
                b.reset_forces(false);
                b.reset_torques(false);
            }
        }
        for i in 0..self.motors.len() {
            let Some((h, axis, _)) = self.motors[i] else {
                continue;
            };
            let servo = self.servos[i];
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
        let Some((h, axis, _)) = self.motors[i] else {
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
    /// clamped to the effort limit): what a PD servo reports. Zero for passive joints; Pinocchio's
    /// v layout.
    #[must_use]
    pub fn motor_torques(&self, model: &rbd::Model) -> nalgebra::DVector<f64> {
        let mut tau = nalgebra::DVector::zeros(model.nv);
        for (i, joint) in model.joints.iter().enumerate() {
            if let Some((u, _)) = self.servo_torque(i) {
                tau[joint.idx_v] = u;
            }
        }
        tau
    }

    /// The contact wrench on every robot body touching something this step (bodies without
    /// contact are left out), from the solver's normal and friction impulses divided by dt.
    #[must_use]
    pub fn contact_wrenches(&self) -> Vec<LinkWrench> {
        let mut out: Vec<LinkWrench> = Vec::new();
        for pair in self.narrow_phase.contact_pairs() {
            for (mine, other) in [
                (pair.collider1, pair.collider2),
                (pair.collider2, pair.collider1),
            ] {
                let Some(joint) = self
                    .colliders
                    .get(mine)
                    .and_then(rapier3d_f64::geometry::Collider::parent)
                    .and_then(|b| self.link_of.get(&b))
                    .copied()
                else {
                    continue;
                };
                if joint == 0
                    || self
                        .colliders
                        .get(other)
                        .and_then(rapier3d_f64::geometry::Collider::parent)
                        .is_some_and(|b| self.link_of.contains_key(&b))
                {
                    continue;
                }
                let first = mine == pair.collider1;
                let Some(c1) = self.colliders.get(pair.collider1) else {
                    continue;
                };
                let origin = nvec(self.bodies[self.links[joint]].position().translation);
                let mut w = LinkWrench {
                    joint,
                    force: Vector3::zeros(),
                    torque: Vector3::zeros(),
                    points: 0,
                };
                for m in pair.solver_manifolds() {
                    let n = nvec(m.data.normal);
                    for p in &m.points {
                        if p.data.impulse == 0.0 && p.data.tangent_impulse.norm() == 0.0 {
                            continue;
                        }
                        // Impulse on collider 1: the normal points from 1 to 2, so the push
                        // on 1 is along −n; friction in the solver's tangent basis.
                        let on1 = -n * p.data.impulse + friction_world(&n, &p.data);
                        let f = if first { on1 } else { -on1 } / self.params.dt;
                        let at = nvec(c1.position() * p.local_p1);
                        w.force += f;
                        w.torque += (at - origin).cross(&f);
                        w.points += 1;
                    }
                }
                if w.points > 0 {
                    match out.iter_mut().find(|o| o.joint == joint) {
                        Some(o) => {
                            o.force += w.force;
                            o.torque += w.torque;
                            o.points += w.points;
                        }
                        None => out.push(w),
                    }
                }
            }
        }
        out.sort_by_key(|w| w.joint);
        out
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
                    q.as_mut_slice()[joint.idx_q..joint.idx_q + 7]
                        .copy_from_slice(&[t.x, t.y, t.z, uq.i, uq.j, uq.k, uq.w]);
                    let w = nvec(b.angvel());
                    let origin_vel = nvec(b.linvel()) + w.cross(&(t - nvec(b.center_of_mass())));
                    let (lin, ang) = (r.transpose() * origin_vel, r.transpose() * w);
                    v.as_mut_slice()[joint.idx_v..joint.idx_v + 6]
                        .copy_from_slice(&[lin.x, lin.y, lin.z, ang.x, ang.y, ang.z]);
                }
                rbd::JointKind::Revolute { .. } | rbd::JointKind::Prismatic { .. } => {
                    let Some(link) = self.multibody_joints.rigid_body_link(self.links[i]) else {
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

    /// Adds a fixed box (half extents in m) at `center` (world) with friction μ.
    pub fn add_box(&mut self, center: Vector3<f64>, half_extents: Vector3<f64>, friction: f64) {
        self.add_solid(
            Solid::Box { half_extents },
            center,
            &Matrix3::identity(),
            friction,
        );
    }

    /// Adds a fixed solid whose frame is at `translation` with `rotation` (world), friction μ.
    pub fn add_solid(
        &mut self,
        solid: Solid,
        translation: Vector3<f64>,
        rotation: &Matrix3<f64>,
        friction: f64,
    ) {
        let (shape, local) = match solid {
            Solid::Box { half_extents: h } => (SharedShape::cuboid(h.x, h.y, h.z), Pose::IDENTITY),
            Solid::Cylinder {
                radius,
                half_length,
            } => (
                SharedShape::cylinder(half_length, radius),
                Pose::from_parts(
                    Vector::ZERO,
                    Rotation::from_rotation_arc(Vector::Y, Vector::Z),
                ),
            ),
            Solid::Sphere { radius } => (SharedShape::ball(radius), Pose::IDENTITY),
        };
        let body = self.bodies.insert(
            RigidBodyBuilder::fixed().pose(Pose::from_parts(vec(&translation), rot(rotation))),
        );
        let collider = ColliderBuilder::new(shape)
            .position(local)
            .friction(friction)
            .friction_combine_rule(CoefficientCombineRule::Min)
            .restitution(0.0)
            .collision_groups(world_groups());
        self.colliders
            .insert_with_parent(collider, body, &mut self.bodies);
    }

    /// Adds a free box of `mass` (kg) at `center` (for sanity checks of contacts).
    pub fn add_free_box(
        &mut self,
        center: Vector3<f64>,
        half_extents: Vector3<f64>,
        mass: f64,
        friction: f64,
    ) -> usize {
        let body = self.bodies.insert(
            RigidBodyBuilder::dynamic()
                .translation(vec(&center))
                .can_sleep(false),
        );
        self.colliders.insert_with_parent(
            ColliderBuilder::cuboid(half_extents.x, half_extents.y, half_extents.z)
                .density(0.0)
                .mass(mass)
                .friction(friction)
                .friction_combine_rule(CoefficientCombineRule::Min)
                .collision_groups(world_groups()),
            body,
            &mut self.bodies,
        );
        self.links.push(body);
        self.link_of.insert(body, self.links.len() - 1);
        self.link_colliders.push(Vec::new());
        self.links.len() - 1
    }

    /// One physics step.
    pub fn step(&mut self) {
        self.load_servos();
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
        (
            nvec(b.linvel()) + w.cross(&(origin - nvec(b.center_of_mass()))),
            w,
        )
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
    }

    /// Total normal force (N) of every contact this step, from the solver's impulses.
    #[must_use]
    pub fn total_contact_force(&self) -> f64 {
        let impulse: f64 = self
            .narrow_phase
            .contact_pairs()
            .flat_map(rapier3d_f64::geometry::ContactPair::manifolds)
            .flat_map(|m| m.points.iter())
            .map(|p| p.data.impulse)
            .sum();
        impulse / self.params.dt
    }
}

/// The friction impulse (world) of a contact point. rapier stores it in the solver's tangent
/// basis (t1, t2 = n × t1), which it does not keep; the world vector of the warm-start impulse,
/// kept with its basis components, gives t1 back: the warm-start vector is at angle φ = atan2 of
/// its components from t1 about n.
fn friction_world(n: &Vector3<f64>, d: &ContactData) -> Vector3<f64> {
    let (wx, wy) = (d.warmstart_tangent_impulse.x, d.warmstart_tangent_impulse.y);
    let world = nvec(d.warmstart_tangent_world);
    let norm = world.norm();
    if norm == 0.0 || (wx == 0.0 && wy == 0.0) {
        return world;
    }
    let u = world / norm;
    let phi = wy.atan2(wx);
    let t1 = u * phi.cos() - n.cross(&u) * phi.sin();
    let t2 = n.cross(&t1);
    t1 * d.tangent_impulse.x + t2 * d.tangent_impulse.y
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
        (
            p.translation,
            UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q.w, q.x, q.y, q.z)),
        )
    };
    let _ = tr;
    let pr = mp.principal_inertia();
    let f = mp.principal_inertia_local_frame;
    let fr = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(f.w, f.x, f.y, f.z));
    let rot = (r * fr).to_rotation_matrix().into_inner();
    rot * Matrix3::from_diagonal(&Vector3::new(pr.x, pr.y, pr.z)) * rot.transpose()
}
