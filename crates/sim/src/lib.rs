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

mod convert;
mod environment;
mod multibody;
mod servo;
mod state;
mod wrench;

use nalgebra::Vector3;
use rapier3d_f64::prelude::*;

/// Errors of this crate.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// The configuration is not usable.
    #[error(transparent)]
    Dynamics(#[from] rbd::RbdError),
    /// A setting or size is out of range.
    #[error("{field} = {value}: must be finite and > 0 (gains: >= 0)")]
    BadSetting {
        /// The setting.
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// rapier refused a joint.
    #[error("joint {0:?} could not be added to the multibody")]
    Joint(String),
    /// A body this simulation does not have (a joint of another model, a free body of another
    /// simulation).
    #[error("{0:?}: this simulation has no such body")]
    UnknownBody(Body),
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

/// The net contact wrench the environment exerts on one body this step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkWrench {
    /// The body: a robot link (by the joint that moves it) or a free body.
    pub body: Body,
    /// Force (N, world axes).
    pub force: Vector3<f64>,
    /// Torque about the body frame's origin (N m, world axes).
    pub torque: Vector3<f64>,
    /// Contact points that carried an impulse.
    pub points: usize,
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

/// Handle of a free body added with [`Simulation::add_free_box`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct FreeBodyId(pub(crate) usize);

/// A body of the simulation: one of the robot's links (named by the joint that moves it, as
/// rbd's frames are) or a free body.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Body {
    /// The link moved by this joint of the model the simulation was built from.
    Link(rbd::JointId),
    /// A free body.
    Free(FreeBodyId),
}

/// Collision groups: the robot's bodies never touch each other.
mod groups {
    use rapier3d_f64::prelude::*;

    const ROBOT: Group = Group::GROUP_1;
    const WORLD: Group = Group::GROUP_2;

    pub(crate) fn robot() -> InteractionGroups {
        InteractionGroups::new(ROBOT, WORLD, InteractionTestMode::And)
    }

    pub(crate) fn world() -> InteractionGroups {
        InteractionGroups::new(WORLD, ROBOT.union(WORLD), InteractionTestMode::And)
    }
}

/// The robot as the simulation holds it: the model it was built from and, per joint of that
/// model, its body, colliders, motor and servo.
pub(crate) struct Robot {
    pub(crate) model: rbd::Model,
    /// One body per joint of the model (index 0, the universe, is a fixed body).
    pub(crate) links: Vec<RigidBodyHandle>,
    /// Body handle → the joint of the model that moves it.
    pub(crate) link_of: std::collections::HashMap<RigidBodyHandle, rbd::JointId>,
    /// Colliders of each robot body (by joint index).
    pub(crate) link_colliders: Vec<Vec<ColliderHandle>>,
    /// URDF collision elements that were not built (meshes): (link, file).
    pub(crate) skipped: Vec<(String, String)>,
    /// Per joint: its multibody joint, free axis and effort limit (actuated joints).
    pub(crate) motors: Vec<Option<(MultibodyJointHandle, JointAxis, f64)>>,
    /// Per joint: the servo's gains and targets.
    pub(crate) servos: Vec<Option<servo::Servo>>,
}

/// The simulated world: one robot, fixed solids and free bodies.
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
    robot: Robot,
    /// Free bodies, by [`FreeBodyId`].
    free: Vec<RigidBodyHandle>,
    time: f64,
}

impl std::fmt::Debug for Simulation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Simulation")
            .field("robot", &self.robot.model.name)
            .field("bodies", &self.bodies.len())
            .field("time", &self.time)
            .finish_non_exhaustive()
    }
}

impl Simulation {
    /// The robot `model` at configuration `q0` (Pinocchio's q, len nq: base position, base
    /// quaternion x y z w, joints), with nothing around it. The simulation keeps its own copy of
    /// the model: no later call takes it again.
    ///
    /// # Errors
    /// [`SimError`] for a bad q or setting.
    pub fn new(model: &rbd::Model, q0: &[f64], settings: Settings) -> Result<Self, SimError> {
        if !(settings.dt.is_finite() && settings.dt > 0.0) {
            return Err(SimError::BadSetting {
                field: "dt",
                value: settings.dt,
            });
        }
        // Gravity is a magnitude along -z: zero (free floating) is a choice, a negative one a
        // mistake.
        if !(settings.gravity.is_finite() && settings.gravity >= 0.0) {
            return Err(SimError::BadSetting {
                field: "gravity (>= 0)",
                value: settings.gravity,
            });
        }
        if !(1..=1000).contains(&settings.solver_iterations) {
            #[allow(clippy::cast_precision_loss)]
            return Err(SimError::BadSetting {
                field: "solver_iterations (1 to 1000)",
                value: settings.solver_iterations as f64,
            });
        }
        let mut bodies = RigidBodySet::new();
        let mut multibody_joints = MultibodyJointSet::new();
        let mut colliders = ColliderSet::new();
        let robot = multibody::build(
            model,
            q0,
            &mut bodies,
            &mut multibody_joints,
            &mut colliders,
        )?;
        multibody::set_joint_positions(&robot, q0, &mut bodies, &mut multibody_joints);
        multibody::set_limits(&robot, &mut multibody_joints);
        let mut params = IntegrationParameters {
            dt: settings.dt,
            ..IntegrationParameters::default()
        };
        params.friction_model = FrictionModel::Coulomb;
        params.num_solver_iterations = settings.solver_iterations.max(1);
        Ok(Self {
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
            robot,
            free: Vec::new(),
            time: 0.0,
        })
    }

    /// The model the simulation was built from.
    #[must_use]
    pub fn model(&self) -> &rbd::Model {
        &self.robot.model
    }

    /// URDF collision elements that were not built (meshes are not loaded): (link, file name).
    #[must_use]
    pub fn skipped_shapes(&self) -> &[(String, String)] {
        &self.robot.skipped
    }

    /// The rapier handle of a body known to exist.
    fn handle(&self, body: Body) -> RigidBodyHandle {
        match body {
            Body::Link(j) => self.robot.links[j.index()],
            Body::Free(f) => self.free[f.0],
        }
    }

    /// The rapier handle of a body, or an error naming it.
    fn checked_handle(&self, body: Body) -> Result<RigidBodyHandle, SimError> {
        let known = match body {
            Body::Link(j) => j.index() < self.robot.links.len(),
            Body::Free(f) => f.0 < self.free.len(),
        };
        if known {
            Ok(self.handle(body))
        } else {
            Err(SimError::UnknownBody(body))
        }
    }

    /// The body of a rapier handle: a link or a free body.
    fn body_of(&self, handle: RigidBodyHandle) -> Option<Body> {
        if let Some(&id) = self.robot.link_of.get(&handle) {
            return Some(Body::Link(id));
        }
        self.free
            .iter()
            .position(|h| *h == handle)
            .map(|i| Body::Free(FreeBodyId(i)))
    }

    /// Turns the collision shapes of the link moved by `joint` on or off (e.g. a gripper's
    /// fingers that hang below the palm making a palm contact).
    ///
    /// # Errors
    /// [`SimError::UnknownBody`] for a joint the model does not have.
    pub fn set_body_collisions(
        &mut self,
        joint: rbd::JointId,
        enabled: bool,
    ) -> Result<(), SimError> {
        self.checked_handle(Body::Link(joint))?;
        let groups = if enabled {
            groups::robot()
        } else {
            InteractionGroups::none()
        };
        for h in &self.robot.link_colliders[joint.index()] {
            if let Some(c) = self.colliders.get_mut(*h) {
                c.set_collision_groups(groups);
            }
        }
        Ok(())
    }

    /// One physics step of `settings.dt`.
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
}
