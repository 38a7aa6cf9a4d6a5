//! The controller: assembly of the QP of one control period, and its solution as a command.
//!
//! The CoM rows (paper eq. 4). With u the unit inward normal of a polygon edge from v_k, the
//! signed distance of the CoM's ground projection c to the edge's line is δ = uᵀ(c − v_k). The
//! morph crate gives δ, δ̇_c and δ̈_c for c held fixed; a moving CoM adds uᵀċ to δ̇ and
//! 2 u̇ᵀċ + uᵀc̈ to δ̈, with c̈ = J q̈ + J̇ v (J: the xy rows of the CoM Jacobian). The velocity
//! damper δ̇(t + dt) ≈ δ̇ + dt δ̈ ≥ −ξ (δ − δ_s)/(δ_i − δ_s), relaxed by the slack s ≥ 0, reads
//!
//!   dt uᵀ J q̈ + s ≥ −ξ (δ − δ_s)/(δ_i − δ_s) − δ̇_c − uᵀċ − dt (δ̈_c + 2 u̇ᵀċ + uᵀ J̇ v).
//!
//! This is the paper's eq. 4 in terms of the edge's line: there −dt nᵀ J q̈ ≤ ξ (...) + δ̇ +
//! dt [ṅᵀ u + nᵀ e] with u = J q̇ − ṗ and e = J̇ q̇ − p̈ for the closest point p; where the closest
//! point is inside the edge both are the same. The edge-motion terms (v̈_k in δ̈_c, the analogue
//! of the paper's p̈) are kept: mc_rtc's Tasks drops p̈, which lets a fast-moving edge approach
//! the CoM unseen for one period.

use geom::{Point2, Vector2, Vector3};
use morph::{KappaProfile, Morph};
use nalgebra::{DMatrix, DVector};
use qp::DenseQp;

use crate::{cone_generators, ContactSpec, Settings, WbcError};

/// A contact with its frame and state.
#[derive(Debug, Clone)]
struct Contact {
    spec: ContactSpec,
    frame: rbd::FrameId,
    active: bool,
    limit: Option<ForceLimit>,
}

/// An upper limit on a contact's normal force (the sum over its points of the force components
/// along the contact normal, N).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ForceLimit {
    /// A fixed limit (N).
    Fixed(f64),
    /// The paper's section VI law f̄ = m g (1 − κ), with κ of the polygon's morph: the contact
    /// unloads as the polygon morphs to the one without it.
    Kappa,
}

/// Where the polygon of the CoM rows comes from: a morph evaluated at κ(t − start) (κ = 0 without
/// a profile: the morph's start polygon).
#[derive(Debug, Clone)]
struct PolygonSource {
    morph: Morph,
    profile: Option<KappaProfile>,
    start: f64,
    /// The contact dropped when κ reaches 1 and its force is small.
    removing: Option<usize>,
}

/// A 6D task on a robot frame: track a world placement, optionally with the impedance force
/// control of eqs. 10 and 11 moving that target.
#[derive(Debug, Clone)]
struct FrameTask {
    frame: rbd::FrameId,
    target: rbd::spatial::Se3,
    force: Option<ForceTask>,
}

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

/// A collision pair with its frames and parry shapes.
#[derive(Debug, Clone)]
struct CollisionState {
    spec: crate::Collision,
    frame: rbd::FrameId,
    other: Option<rbd::FrameId>,
    shape: crate::collision::ParryHandle,
    other_shape: crate::collision::ParryHandle,
}

/// What a QP row stands for (named in infeasibility errors).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Row {
    Dynamics(usize),
    /// Contact index and axis (0 to 2 linear, 3 to 5 angular).
    NonSliding(usize, usize),
    Generator(usize),
    Slack,
    TorqueMax(usize),
    TorqueMin(usize),
    JointLower(usize),
    JointUpper(usize),
    VelocityMax(usize),
    VelocityMin(usize),
    Com(usize),
    ForceLimit(usize),
    Collision(usize),
}

/// The output of one control period. Forces in N (world frame), torques in N m or N.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Command {
    /// Joint accelerations q̈ (nv).
    pub qdd: DVector<f64>,
    /// Generator intensities λ (N), per active point and generator.
    pub lambda: Vec<f64>,
    /// Force on each active contact point (world, N), in contact order.
    pub point_forces: Vec<Vector3<f64>>,
    /// Total force of each contact (world, N); zero for inactive contacts.
    pub contact_forces: Vec<Vector3<f64>>,
    /// Joint torques τ = M q̈ + h − Σ Jᵀ f (nv; the floating-base entries are ~0).
    pub tau: DVector<f64>,
    /// Polygon edges (indices into the hull at κ) that had a CoM row.
    pub com_rows: Vec<usize>,
    /// CoM rows active at the solution (a subset of `com_rows`).
    pub com_rows_active: Vec<usize>,
    /// Slack s of the CoM rows (m/s).
    pub slack: f64,
    /// κ, κ̇, κ̈ used for the polygon.
    pub kappa: [f64; 3],
    /// Desired velocity v + dt q̈ for a position-controlled robot.
    pub v_des: DVector<f64>,
    /// Desired configuration q ⊕ dt v_des.
    pub q_des: DVector<f64>,
    /// CoM (m, world) at this step.
    pub com: Vector3<f64>,
    /// Distance (m) of each collision pair, in the order added; +∞ beyond its d_i.
    pub collision_distances: Vec<f64>,
    /// Its rate ḋ = nᵀ(v_a − v_b) (m/s) at this state; 0 beyond d_i.
    pub collision_rates: Vec<f64>,
}

/// Wall-clock time (s) of a control step's parts ([`Controller::last_timing`]): kept apart from
/// the [`Command`], so two runs with the same inputs give equal commands.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepTiming {
    /// Kinematics and dynamics of the model (CoM, its Jacobian and drift, M, h).
    pub dynamics: f64,
    /// The rest of the QP's assembly (contact frames, tasks, constraints).
    pub assembly: f64,
    /// The QP solve.
    pub qp: f64,
}

/// The whole-body controller.
#[derive(Debug, Clone)]
pub struct Controller {
    model: rbd::Model,
    data: rbd::Data,
    settings: Settings,
    contacts: Vec<Contact>,
    com_target: Option<Vector3<f64>>,
    posture: DVector<f64>,
    frame_tasks: Vec<FrameTask>,
    task_j: DMatrix<f64>,
    point_j: DMatrix<f64>,
    collisions: Vec<CollisionState>,
    polygon: Option<PolygonSource>,
    frame: Option<morph::Frame>,
    solver: qp::Solver,
    hint: Vec<usize>,
    // Work buffers, sized at construction for every contact active.
    jcom: DMatrix<f64>,
    mass: DMatrix<f64>,
    nle: DVector<f64>,
    /// Per active point: Jacobian (3 × nv), drift J̇ v, velocity J v, and generators.
    jp: Vec<DMatrix<f64>>,
    drift: Vec<Vector3<f64>>,
    vel: Vec<Vector3<f64>>,
    gens: Vec<Vector3<f64>>,
    point_contact: Vec<usize>,
    /// Per contact: frame Jacobian (6 × nv, world-aligned), drift J̇ v and velocity J v.
    jf: Vec<DMatrix<f64>>,
    normal_w: Vec<Vector3<f64>>,
    drift_f: Vec<[f64; 6]>,
    vel_f: Vec<[f64; 6]>,
    scratch: Vec<Vector3<f64>>,
    /// The QP's arrays at their largest sizes; `sizes` says how much of each is in use.
    buf: qp::OwnedQp,
    lower_rows: Vec<Row>,
    upper_rows: Vec<Row>,
    eq_rows: Vec<Row>,
    in_rows: Vec<Row>,
    command: Command,
    sizes: (usize, usize, usize),
    timing: StepTiming,
}

impl Controller {
    /// Wall-clock time (s) of the parts of the last [`Controller::step`].
    #[must_use]
    pub fn last_timing(&self) -> StepTiming {
        self.timing
    }

    /// A copy of the QP solved by the last [`Controller::step`] (allocates).
    #[must_use]
    pub fn last_qp(&self) -> qp::OwnedQp {
        qp::OwnedQp::from_view(&used(&self.buf, self.sizes))
    }

    /// A controller for `model` with `contacts` (all active) and `settings`. The posture target
    /// is the model's neutral configuration until [`Controller::set_posture`].
    ///
    /// # Errors
    /// [`WbcError::BadSetting`] or [`WbcError::BadContact`].
    pub fn new(
        model: rbd::Model,
        settings: Settings,
        contacts: Vec<ContactSpec>,
    ) -> Result<Self, WbcError> {
        let bad = |field, value, expected| {
            Err(WbcError::BadSetting {
                field,
                value,
                expected,
            })
        };
        if !(settings.dt.is_finite() && settings.dt > 0.0) {
            return bad("dt", settings.dt, "finite and > 0");
        }
        if !(3..=16).contains(&settings.generators) {
            #[allow(clippy::cast_precision_loss)]
            return bad("generators", settings.generators as f64, "between 3 and 16");
        }
        if !(settings.delta_i > settings.delta_s
            && settings.delta_s >= 0.0
            && settings.delta_i.is_finite())
        {
            return bad("delta_i", settings.delta_i, "finite and > delta_s >= 0");
        }
        if !(settings.xi.is_finite() && settings.xi > 0.0) {
            return bad("xi", settings.xi, "finite and > 0");
        }
        let w = settings.weights;
        for (field, v) in [
            ("weights.com", w.com),
            ("weights.posture", w.posture),
            ("weights.frame", w.frame),
            ("weights.qdd", w.qdd),
            ("weights.lambda", w.lambda),
            ("weights.slack", w.slack),
            ("com_stiffness", settings.com_stiffness),
            ("posture_stiffness", settings.posture_stiffness),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(field, v, "finite and >= 0");
            }
        }
        if !(w.qdd > 0.0 && w.lambda > 0.0 && w.slack > 0.0) {
            return bad(
                "weights.qdd",
                w.qdd,
                "qdd, lambda and slack weights > 0 (the QP must be strictly convex)",
            );
        }
        let mut cs = Vec::with_capacity(contacts.len());
        for spec in contacts {
            let err = |problem: String| {
                Err(WbcError::BadContact {
                    name: spec.name.clone(),
                    problem,
                })
            };
            let Some(frame) = model.frame_id(&spec.frame) else {
                return err(format!("the robot has no frame {:?}", spec.frame));
            };
            if spec.points.is_empty() {
                return err("no points".into());
            }
            if spec
                .points
                .iter()
                .any(|p| !(p.x.is_finite() && p.y.is_finite() && p.z.is_finite()))
            {
                return err("a point is not finite".into());
            }
            if !(spec.normal.norm() > 1e-12 && spec.normal.iter().all(|v| v.is_finite())) {
                return err("the normal is zero or not finite".into());
            }
            if !(spec.friction.is_finite() && spec.friction >= 0.0) {
                return err(format!(
                    "friction {} must be finite and >= 0",
                    spec.friction
                ));
            }
            cs.push(Contact {
                spec,
                frame,
                active: true,
                limit: None,
            });
        }
        let nv = model.nv;
        let nc = cs.len();
        let points: usize = cs.iter().map(|c| c.spec.points.len()).sum();
        let k = settings.generators;
        let n = nv + points * k + 1;
        let me = 6 + 6 * nc + 3 * points;
        let mi = 2 * nv + 64 + nc;
        let data = rbd::Data::new(&model);
        let posture = model.neutral();
        let mut command = Command {
            qdd: DVector::zeros(nv),
            tau: DVector::zeros(nv),
            v_des: DVector::zeros(nv),
            q_des: DVector::zeros(model.nq),
            ..Command::default()
        };
        command.lambda.reserve(points * k);
        command.point_forces.reserve(points);
        command.contact_forces.resize(cs.len(), Vector3::zeros());
        command.com_rows.reserve(64);
        command.com_rows_active.reserve(64);
        let mut solver = qp::Solver::new(qp::Settings::default());
        solver.reserve(n, me, mi);
        Ok(Self {
            data,
            settings,
            contacts: cs,
            com_target: None,
            posture,
            frame_tasks: Vec::with_capacity(8),
            task_j: DMatrix::zeros(6, nv),
            point_j: DMatrix::zeros(3, nv),
            collisions: Vec::new(),
            polygon: None,
            frame: None,
            solver,
            hint: Vec::with_capacity(mi),
            timing: StepTiming::default(),
            jcom: DMatrix::zeros(3, nv),
            mass: DMatrix::zeros(nv, nv),
            nle: DVector::zeros(nv),
            jp: vec![DMatrix::zeros(3, nv); points],
            drift: vec![Vector3::zeros(); points],
            vel: vec![Vector3::zeros(); points],
            gens: vec![Vector3::zeros(); points * k],
            point_contact: vec![0; points],
            jf: vec![DMatrix::zeros(6, nv); nc],
            normal_w: vec![Vector3::z(); nc],
            drift_f: vec![[0.0; 6]; nc],
            vel_f: vec![[0.0; 6]; nc],
            scratch: Vec::with_capacity(k),
            buf: qp::OwnedQp {
                h: vec![0.0; n * n],
                g: vec![0.0; n],
                a_eq: vec![0.0; me * n],
                b_eq: vec![0.0; me],
                a_in: vec![0.0; mi * n],
                b_in: vec![0.0; mi],
                lower: vec![0.0; n],
                upper: vec![0.0; n],
            },
            lower_rows: vec![Row::Slack; n],
            upper_rows: vec![Row::Slack; n],
            eq_rows: Vec::with_capacity(me),
            in_rows: Vec::with_capacity(mi),
            command,
            sizes: (0, 0, 0),
            model,
        })
    }

    /// The robot model.
    #[must_use]
    pub fn model(&self) -> &rbd::Model {
        &self.model
    }

    /// Sets (or clears) the CoM set-point (m, world). Only x and y are tracked when the polygon
    /// constraint is on; z too.
    pub fn set_com_target(&mut self, target: Option<Vector3<f64>>) {
        self.com_target = target;
    }

    /// Sets the posture reference (nq, Pinocchio's q; only the actuated joints are used).
    ///
    /// # Errors
    /// [`WbcError::Dynamics`] for a q of the wrong length or not finite.
    pub fn set_posture(&mut self, q: &[f64]) -> Result<(), WbcError> {
        rbd::check_q(&self.model, q)?;
        self.posture.copy_from_slice(q);
        Ok(())
    }

    /// Keeps the CoM inside `morph` evaluated at κ(t − start) from `profile` (κ = 0, the morph's
    /// start polygon, without a profile). With `removing`, that contact is dropped from the QP once
    /// κ reaches 1 and its normal force is below 5% of the weight.
    ///
    /// # Errors
    /// [`WbcError::BadContact`] for an unknown contact name.
    pub fn set_polygon(
        &mut self,
        morph: Morph,
        profile: Option<KappaProfile>,
        start: f64,
        removing: Option<&str>,
    ) -> Result<(), WbcError> {
        let removing = match removing {
            Some(name) => Some(
                self.contacts
                    .iter()
                    .position(|c| c.spec.name == name)
                    .ok_or_else(|| WbcError::BadContact {
                        name: name.to_owned(),
                        problem: "no contact of that name".into(),
                    })?,
            ),
            None => None,
        };
        self.frame = Some(morph::Frame::new(&morph));
        self.polygon = Some(PolygonSource {
            morph,
            profile,
            start,
            removing,
        });
        Ok(())
    }

    /// Tracks the world placement `target` with frame `frame` (a 6D task, weight
    /// `weights.frame`, stiffness `frame_stiffness`), replacing an earlier target of that frame;
    /// `None` removes the task. Returns the task's index (its entry in the measured forces of
    /// [`Controller::step`]).
    ///
    /// # Errors
    /// [`WbcError::BadContact`] for an unknown frame or a non-finite target.
    pub fn set_frame_target(
        &mut self,
        frame: &str,
        target: Option<rbd::spatial::Se3>,
    ) -> Result<Option<usize>, WbcError> {
        let id = self
            .model
            .frame_id(frame)
            .ok_or_else(|| WbcError::BadContact {
                name: frame.to_owned(),
                problem: "the robot has no frame of that name".into(),
            })?;
        let existing = self.frame_tasks.iter().position(|t| t.frame == id);
        match (target, existing) {
            (None, Some(i)) => {
                self.frame_tasks.remove(i);
                Ok(None)
            }
            (None, None) => Ok(None),
            (Some(t), _)
                if t.translation
                    .iter()
                    .chain(t.rotation.iter())
                    .any(|x| !x.is_finite()) =>
            {
                Err(WbcError::BadContact {
                    name: frame.to_owned(),
                    problem: "the target is not finite".into(),
                })
            }
            (Some(t), Some(i)) => {
                self.frame_tasks[i].target = t;
                Ok(Some(i))
            }
            (Some(t), None) => {
                self.frame_tasks.push(FrameTask {
                    frame: id,
                    target: t,
                    force: None,
                });
                Ok(Some(self.frame_tasks.len() - 1))
            }
        }
    }

    /// The current target of frame task `index` (moved by its force task, if any).
    #[must_use]
    pub fn frame_target(&self, index: usize) -> Option<rbd::spatial::Se3> {
        self.frame_tasks.get(index).map(|t| t.target)
    }

    /// Puts frame task `index` under impedance force control (or takes it off with `None`).
    ///
    /// # Errors
    /// [`WbcError::BadSetting`] for an index out of range or non-finite gains.
    pub fn set_force_task(
        &mut self,
        index: usize,
        force: Option<ForceTask>,
    ) -> Result<(), WbcError> {
        if let Some(f) = &force {
            if !(f.kp.is_finite() && f.kd.is_finite() && f.objective.iter().all(|x| x.is_finite()))
            {
                return Err(WbcError::BadSetting {
                    field: "force task",
                    value: f.kp,
                    expected: "finite gains and objective",
                });
            }
        }
        #[allow(clippy::cast_precision_loss)]
        let task = self
            .frame_tasks
            .get_mut(index)
            .ok_or(WbcError::BadSetting {
                field: "frame task index",
                value: index as f64,
                expected: "an index from set_frame_target",
            })?;
        task.force = force;
        Ok(())
    }

    /// Keeps a robot body away from an obstacle with a distance damper; returns its index (its
    /// entry in [`Command::collision_distances`]).
    ///
    /// # Errors
    /// [`WbcError::BadContact`] for an unknown frame or a bad shape, [`WbcError::BadSetting`] for
    /// distances or gain out of range.
    pub fn add_collision(&mut self, c: crate::Collision) -> Result<usize, WbcError> {
        let bad_frame = |f: &str| WbcError::BadContact {
            name: f.to_owned(),
            problem: "the robot has no frame of that name".into(),
        };
        let frame = self
            .model
            .frame_id(&c.frame)
            .ok_or_else(|| bad_frame(&c.frame))?;
        let (other, other_shape) = match &c.obstacle {
            crate::Obstacle::Environment { shape, .. } => (None, *shape),
            crate::Obstacle::Body { frame, shape, .. } => (
                Some(self.model.frame_id(frame).ok_or_else(|| bad_frame(frame))?),
                *shape,
            ),
        };
        if !(c.shape.valid() && other_shape.valid()) {
            return Err(WbcError::BadContact {
                name: c.frame.clone(),
                problem: "a collision shape has a non-positive or non-finite size".into(),
            });
        }
        if !(c.d_i.is_finite() && c.d_s >= 0.0 && c.d_i > c.d_s) {
            return Err(WbcError::BadSetting {
                field: "collision d_i",
                value: c.d_i,
                expected: "finite and > d_s >= 0",
            });
        }
        if !(c.xi.is_finite() && c.xi > 0.0) {
            return Err(WbcError::BadSetting {
                field: "collision xi",
                value: c.xi,
                expected: "finite and > 0",
            });
        }
        let (shape, other_shape) = (c.shape.to_parry(), other_shape.to_parry());
        self.collisions.push(CollisionState {
            spec: c,
            frame,
            other,
            shape,
            other_shape,
        });
        // Room for the new row, allocated here rather than in `step`.
        let n = self.buf.g.len();
        let mi = self.buf.b_in.len() + 1;
        self.buf.a_in.resize(mi * n, 0.0);
        self.buf.b_in.resize(mi, 0.0);
        self.in_rows.reserve(mi);
        self.command
            .collision_distances
            .reserve(self.collisions.len());
        self.command.collision_rates.reserve(self.collisions.len());
        self.solver.reserve(n, self.buf.b_eq.len(), mi);
        self.hint.reserve(mi + 2 * n);
        Ok(self.collisions.len() - 1)
    }

    /// Limits (or frees, with `None`) the normal force of a contact.
    ///
    /// # Errors
    /// [`WbcError::BadContact`] for an unknown name, [`WbcError::BadSetting`] for a negative or
    /// non-finite fixed limit.
    pub fn set_force_limit(
        &mut self,
        name: &str,
        limit: Option<ForceLimit>,
    ) -> Result<(), WbcError> {
        if let Some(ForceLimit::Fixed(f)) = limit {
            if !(f.is_finite() && f >= 0.0) {
                return Err(WbcError::BadSetting {
                    field: "force limit",
                    value: f,
                    expected: "finite and >= 0",
                });
            }
        }
        let c = self
            .contacts
            .iter_mut()
            .find(|c| c.spec.name == name)
            .ok_or_else(|| WbcError::BadContact {
                name: name.to_owned(),
                problem: "no contact of that name".into(),
            })?;
        c.limit = limit;
        Ok(())
    }

    /// Names and states (active or not) of the contacts.
    #[must_use]
    pub fn contacts(&self) -> Vec<(&str, bool)> {
        self.contacts
            .iter()
            .map(|c| (c.spec.name.as_str(), c.active))
            .collect()
    }

    /// Activates or deactivates a contact (its points leave or join the QP).
    ///
    /// # Errors
    /// [`WbcError::BadContact`] for an unknown name.
    pub fn set_contact_active(&mut self, name: &str, active: bool) -> Result<(), WbcError> {
        let c = self
            .contacts
            .iter_mut()
            .find(|c| c.spec.name == name)
            .ok_or_else(|| WbcError::BadContact {
                name: name.to_owned(),
                problem: "no contact of that name".into(),
            })?;
        c.active = active;
        Ok(())
    }

    /// One control period at time `t` (s) from the measured state (q, v) and the forces measured at
    /// the frame tasks' frames (`measured_forces[i]` for frame task i: the force the environment
    /// applies to the robot, N, world; only tasks under force control read it, missing entries
    /// count as zero): moves the force-controlled targets, assembles and solves the QP and
    /// returns the command. Allocates nothing once the first call has sized the buffers.
    ///
    /// # Errors
    /// [`WbcError::Dynamics`] for a bad state, [`WbcError::Infeasible`] naming the constraint,
    /// [`WbcError::Solver`], [`WbcError::NotFinite`].
    #[allow(clippy::too_many_lines)]
    pub fn step(
        &mut self,
        q: &[f64],
        v: &[f64],
        t: f64,
        measured_forces: &[Vector3<f64>],
    ) -> Result<&Command, WbcError> {
        rbd::check_q(&self.model, q)?;
        if v.len() != self.model.nv || v.iter().any(|x| !x.is_finite()) {
            return Err(rbd::RbdError::BadVector {
                name: "v",
                expected: self.model.nv,
                found: v.len(),
                problem: "wrong length or non-finite entry",
            }
            .into());
        }
        if !t.is_finite() {
            return Err(WbcError::BadSetting {
                field: "t",
                value: t,
                expected: "finite",
            });
        }
        let s = self.settings.clone();
        let (nv, k, dt) = (self.model.nv, s.generators, s.dt);
        let weight = self.model.mass() * self.model.gravity.norm();

        // Kinematics and dynamics: computed once for the state, then read.
        let clock = std::time::Instant::now();
        rbd::update_all(&self.model, &mut self.data, q, v)?;
        let (model, data) = (&self.model, &self.data);
        let com = rbd::read::com(model, data)?;
        let com_drift = rbd::read::com_drift(model, data)?;
        rbd::read::com_jacobian(model, data, &mut self.jcom)?;
        self.mass.copy_from(rbd::read::mass_matrix(model, data)?);
        self.nle
            .copy_from(rbd::read::nonlinear_effects(model, data)?);
        let dynamics_time = clock.elapsed().as_secs_f64();
        let mut np = 0;
        for (ci, c) in self.contacts.iter().enumerate() {
            if !c.active {
                continue;
            }
            let placement = rbd::read::placement(model, data, c.frame)?;
            rbd::read::frame_jacobian(model, data, c.frame, &mut self.jf[ci])?;
            let vel6 = rbd::read::frame_velocity(model, data, c.frame)?;
            let drift6 = rbd::read::frame_drift(model, data, c.frame)?;
            self.vel_f[ci].copy_from_slice(vel6.as_slice());
            self.drift_f[ci].copy_from_slice(drift6.as_slice());
            let normal = (placement.rotation * c.spec.normal).normalize();
            self.normal_w[ci] = normal;
            cone_generators(&normal, c.spec.friction, k, &mut self.scratch);
            for p in &c.spec.points {
                rbd::read::point_jacobian(model, data, c.frame, p, &mut self.jp[np])?;
                self.drift[np] = rbd::read::point_drift(model, data, c.frame, p)?;
                self.vel[np] = rbd::read::point_velocity(model, data, c.frame, p)?;
                self.gens[np * k..(np + 1) * k].copy_from_slice(&self.scratch);
                self.point_contact[np] = ci;
                np += 1;
            }
        }
        let kappa = match &self.polygon {
            Some(src) => src.profile.map_or([0.0; 3], |p| p.sample(t - src.start)),
            None => [0.0; 3],
        };
        let nl = np * k;
        let n = nv + nl + 1;
        let is = n - 1;

        // Cost.
        let h = &mut self.buf.h[..n * n];
        h.fill(0.0);
        let g = &mut self.buf.g[..n];
        g.fill(0.0);
        for i in 0..nv {
            h[i * n + i] += s.weights.qdd;
        }
        for i in nv..nv + nl {
            h[i * n + i] += s.weights.lambda / (weight * weight);
        }
        h[is * n + is] += s.weights.slack;
        let com_vel = Vector3::new(
            (0..nv).map(|i| self.jcom[(0, i)] * v[i]).sum(),
            (0..nv).map(|i| self.jcom[(1, i)] * v[i]).sum(),
            (0..nv).map(|i| self.jcom[(2, i)] * v[i]).sum(),
        );
        if let Some(target) = self.com_target {
            if s.weights.com > 0.0 {
                let kp = s.com_stiffness;
                let kd = 2.0 * kp.sqrt();
                let acc = (target - com) * kp - com_vel * kd - com_drift;
                add_least_squares(h, g, n, s.weights.com, &self.jcom, acc.as_slice());
            }
        }
        if s.weights.posture > 0.0 {
            let kp = s.posture_stiffness;
            let kd = 2.0 * kp.sqrt();
            for j in &self.model.joints {
                if matches!(
                    j.kind,
                    rbd::JointKind::Revolute { .. } | rbd::JointKind::Prismatic { .. }
                ) {
                    let (iq, iv) = (j.idx_q, j.idx_v);
                    let des = kp * (self.posture[iq] - q[iq]) - kd * v[iv];
                    h[iv * n + iv] += s.weights.posture;
                    g[iv] -= s.weights.posture * des;
                }
            }
        }

        // Frame tasks, their targets first moved by their force tasks (eqs. 10 and 11).
        for (i, task) in self.frame_tasks.iter_mut().enumerate() {
            if let Some(f) = &mut task.force {
                let measured = measured_forces
                    .get(i)
                    .copied()
                    .unwrap_or_else(Vector3::zeros);
                if !measured.iter().all(|x| x.is_finite()) {
                    return Err(WbcError::NotFinite("measured force"));
                }
                let objective = if f.limit_by_kappa {
                    let limit = weight * (1.0 - kappa[0]).max(0.0);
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
                task.target.translation += error * f.kp + (error - f.previous_error) * (f.kd / dt);
                f.previous_error = error;
            }
        }
        if s.weights.frame > 0.0 {
            let kp = s.frame_stiffness;
            let kd = 2.0 * kp.sqrt();
            for task in &self.frame_tasks {
                let drift = rbd::read::frame_drift(&self.model, &self.data, task.frame)?;
                let now = rbd::read::placement(&self.model, &self.data, task.frame)?;
                rbd::read::frame_jacobian(&self.model, &self.data, task.frame, &mut self.task_j)?;
                let ep = task.target.translation - now.translation;
                let eo = rbd::spatial::log3(&(task.target.rotation * now.rotation.transpose()));
                let mut b = [0.0; 6];
                for r in 0..6 {
                    let vel: f64 = (0..nv).map(|i| self.task_j[(r, i)] * v[i]).sum();
                    let e = if r < 3 { ep[r] } else { eo[r - 3] };
                    b[r] = kp * e - kd * vel - drift[r];
                }
                add_least_squares(h, g, n, s.weights.frame, &self.task_j, &b);
            }
        }

        // Equalities.
        self.eq_rows.clear();
        let a_eq = &mut self.buf.a_eq;
        let floating = self
            .model
            .joints
            .iter()
            .any(|j| matches!(j.kind, rbd::JointKind::FreeFlyer));
        let mut me = 0;
        let row = |a: &mut [f64], b: &mut [f64], rows: &mut Vec<Row>, r: Row, m: &mut usize| {
            let off = *m * n;
            a[off..off + n].iter_mut().for_each(|x| *x = 0.0);
            b[*m] = 0.0;
            rows.push(r);
            *m += 1;
            off
        };
        // Non-sliding contacts: a contact of several points is a rigid patch, held by the 6 rows of
        // its frame (J q̈ + J̇ v = −J v / dt); per-point rows would repeat them (12 rows of rank 6
        // for four corners). A single point holds its 3 translations.
        let mut first_point = 0;
        for (ci, c) in self.contacts.iter().enumerate() {
            if !c.active {
                continue;
            }
            let count = c.spec.points.len();
            if count == 1 {
                for axis in 0..3 {
                    let off = row(
                        a_eq,
                        &mut self.buf.b_eq,
                        &mut self.eq_rows,
                        Row::NonSliding(ci, axis),
                        &mut me,
                    );
                    for i in 0..nv {
                        a_eq[off + i] = self.jp[first_point][(axis, i)];
                    }
                    self.buf.b_eq[me - 1] =
                        -self.drift[first_point][axis] - self.vel[first_point][axis] / dt;
                }
            } else {
                for axis in 0..6 {
                    let off = row(
                        a_eq,
                        &mut self.buf.b_eq,
                        &mut self.eq_rows,
                        Row::NonSliding(ci, axis),
                        &mut me,
                    );
                    for i in 0..nv {
                        a_eq[off + i] = self.jf[ci][(axis, i)];
                    }
                    self.buf.b_eq[me - 1] = -self.drift_f[ci][axis] - self.vel_f[ci][axis] / dt;
                }
            }
            first_point += count;
        }

        // The floating-base rows last: they couple q̈ with λ, and the solver's rotations for the
        // rows before them then stay within the q̈ block.
        if floating {
            for d in 0..6 {
                let off = row(
                    a_eq,
                    &mut self.buf.b_eq,
                    &mut self.eq_rows,
                    Row::Dynamics(d),
                    &mut me,
                );
                for i in 0..nv {
                    a_eq[off + i] = self.mass[(d, i)];
                }
                for p in 0..np {
                    for j in 0..k {
                        let gen = &self.gens[p * k + j];
                        a_eq[off + nv + p * k + j] = -(gen.x * self.jp[p][(0, d)]
                            + gen.y * self.jp[p][(1, d)]
                            + gen.z * self.jp[p][(2, d)]);
                    }
                }
                self.buf.b_eq[me - 1] = -self.nle[d];
            }
        }
        // Inequalities (a x ≥ b).
        self.in_rows.clear();
        let a_in = &mut self.buf.a_in;
        let b_in = &mut self.buf.b_in;
        let mut mi = 0;
        // Bounds: λ ≥ 0 and s ≥ 0; q̈ bounded by the joint dampers below.
        for i in 0..n {
            self.buf.lower[i] = if i < nv { f64::NEG_INFINITY } else { 0.0 };
            self.buf.upper[i] = f64::INFINITY;
            self.lower_rows[i] = if i < nv || i == is {
                Row::Slack
            } else {
                Row::Generator(i - nv)
            };
            self.upper_rows[i] = Row::Slack;
        }
        let first_actuated = if floating { 6 } else { 0 };
        let (di, ds, xi_j) = s.joint_damper;
        for j in &self.model.joints {
            if !matches!(
                j.kind,
                rbd::JointKind::Revolute { .. } | rbd::JointKind::Prismatic { .. }
            ) {
                continue;
            }
            let (iq, iv) = (j.idx_q, j.idx_v);
            if iv < first_actuated {
                continue;
            }
            let tmax = j.effort_limit;
            if tmax.is_finite() && tmax > 0.0 {
                // τ = M[iv] q̈ + h − Σ (J_p[:, iv])ᵀ G λ.
                for (r, sign) in [(Row::TorqueMax(iv), -1.0), (Row::TorqueMin(iv), 1.0)] {
                    let off = row(a_in, b_in, &mut self.in_rows, r, &mut mi);
                    for i in 0..nv {
                        a_in[off + i] = sign * self.mass[(iv, i)];
                    }
                    for p in 0..np {
                        for jj in 0..k {
                            let gen = &self.gens[p * k + jj];
                            let c = gen.x * self.jp[p][(0, iv)]
                                + gen.y * self.jp[p][(1, iv)]
                                + gen.z * self.jp[p][(2, iv)];
                            a_in[off + nv + p * k + jj] = -sign * c;
                        }
                    }
                    // sign = −1: −τ ≥ −τmax → −(M q̈ − Σ) ≥ h − τmax; sign = +1: τ ≥ −τmax.
                    b_in[mi - 1] = if sign < 0.0 {
                        self.nle[iv] - tmax
                    } else {
                        -tmax - self.nle[iv]
                    };
                }
            }
            // Joint dampers and velocity limits bound q̈ alone: v + dt q̈ within
            // [−ξ (d_lo − d_s)/(d_i − d_s), ξ (d_hi − d_s)/(d_i − d_s)] near a position limit, and
            // within ±v_max.
            let mut tighten = |lo: f64, lo_row: Row, hi: f64, hi_row: Row| {
                if lo > self.buf.lower[iv] {
                    self.buf.lower[iv] = lo;
                    self.lower_rows[iv] = lo_row;
                }
                if hi < self.buf.upper[iv] {
                    self.buf.upper[iv] = hi;
                    self.upper_rows[iv] = hi_row;
                }
            };
            let (lo, hi) = j.position_limits;
            if lo.is_finite() && hi.is_finite() && hi > lo {
                let d_lo = q[iq] - lo;
                if d_lo < di {
                    tighten(
                        (-xi_j * (d_lo - ds) / (di - ds) - v[iv]) / dt,
                        Row::JointLower(iv),
                        f64::INFINITY,
                        Row::Slack,
                    );
                }
                let d_hi = hi - q[iq];
                if d_hi < di {
                    tighten(
                        f64::NEG_INFINITY,
                        Row::Slack,
                        (xi_j * (d_hi - ds) / (di - ds) - v[iv]) / dt,
                        Row::JointUpper(iv),
                    );
                }
            }
            let vmax = j.velocity_limit;
            if vmax.is_finite() && vmax > 0.0 {
                tighten(
                    (-vmax - v[iv]) / dt,
                    Row::VelocityMin(iv),
                    (vmax - v[iv]) / dt,
                    Row::VelocityMax(iv),
                );
            }
            if self.buf.lower[iv] > self.buf.upper[iv] {
                // Both sides cannot hold: the position damper wins over the velocity limit.
                self.buf.upper[iv] = self.buf.lower[iv];
            }
        }
        // Normal force limits: Σ over the contact's points and generators of (n·g) λ ≤ f̄.
        let mut first_point = 0;
        for (ci, c) in self.contacts.iter().enumerate() {
            if !c.active {
                continue;
            }
            let count = c.spec.points.len();
            if let Some(limit) = c.limit {
                let bound = match limit {
                    ForceLimit::Fixed(f) => f,
                    ForceLimit::Kappa => weight * (1.0 - kappa[0]).max(0.0),
                };
                let off = row(a_in, b_in, &mut self.in_rows, Row::ForceLimit(ci), &mut mi);
                for p in first_point..first_point + count {
                    for j in 0..k {
                        a_in[off + nv + p * k + j] = -self.normal_w[ci].dot(&self.gens[p * k + j]);
                    }
                }
                b_in[mi - 1] = -bound;
            }
            first_point += count;
        }
        self.command.com_rows.clear();
        if let (Some(src), Some(frame)) = (&self.polygon, &mut self.frame) {
            let c = Point2::new(com.x, com.y);
            src.morph
                .evaluate(kappa[0], kappa[1], kappa[2], &c, frame)?;
            let cdot = Vector2::new(com_vel.x, com_vel.y);
            let cdrift = Vector2::new(com_drift.x, com_drift.y);
            for (e, ek) in frame.edges.iter().enumerate() {
                let delta = ek.delta[0];
                if delta >= s.delta_i || mi >= b_in.len() {
                    continue;
                }
                let (u, udot) = (ek.unit_normal[0], ek.unit_normal[1]);
                let off = row(a_in, b_in, &mut self.in_rows, Row::Com(e), &mut mi);
                for i in 0..nv {
                    a_in[off + i] = dt * (u.x * self.jcom[(0, i)] + u.y * self.jcom[(1, i)]);
                }
                a_in[off + is] = 1.0;
                b_in[mi - 1] = -s.xi * (delta - s.delta_s) / (s.delta_i - s.delta_s)
                    - ek.delta[1]
                    - u.dot(&cdot)
                    - dt * (ek.delta[2] + 2.0 * udot.dot(&cdot) + u.dot(&cdrift));
                self.command.com_rows.push(e);
            }
        }

        // Collision dampers.
        self.command.collision_distances.clear();
        self.command.collision_rates.clear();
        for (ic, col) in self.collisions.iter().enumerate() {
            let spec = &col.spec;
            let place_a = rbd::read::placement(&self.model, &self.data, col.frame)?;
            let (pose_b, place_b) = match (&spec.obstacle, col.other) {
                (crate::Obstacle::Body { offset, .. }, Some(fb)) => {
                    let place = rbd::read::placement(&self.model, &self.data, fb)?;
                    (place.compose(offset), Some((fb, place)))
                }
                (crate::Obstacle::Environment { pose, .. }, _)
                | (crate::Obstacle::Body { offset: pose, .. }, None) => (*pose, None),
            };
            let pose_a = place_a.compose(&spec.offset);
            let (ppa, ppb) = (
                crate::collision::pose(&pose_a),
                crate::collision::pose(&pose_b),
            );
            let (sa, sb) = (col.shape.shape(), col.other_shape.shape());
            let v3 = |p: parry3d_f64::math::Vector| Vector3::new(p.x, p.y, p.z);
            // Closest points while apart; when the shapes touch or overlap, the contact's normal
            // and depth (or, where parry has no contact query for the pair, the line between the
            // shapes' centres at distance 0).
            let (d, pa, pb, nrm) =
                match parry3d_f64::query::closest_points(&ppa, sa, &ppb, sb, spec.d_i) {
                    Ok(parry3d_f64::query::ClosestPoints::WithinMargin(a, b)) => {
                        let (a, b) = (v3(a), v3(b));
                        let d = (a - b).norm();
                        if d <= 1e-12 {
                            (
                                0.0,
                                a,
                                b,
                                (pose_a.translation - pose_b.translation).normalize(),
                            )
                        } else {
                            (d, a, b, (a - b) / d)
                        }
                    }
                    Ok(parry3d_f64::query::ClosestPoints::Intersecting) => {
                        match parry3d_f64::query::contact(&ppa, sa, &ppb, sb, 0.0) {
                            Ok(Some(c)) => (c.dist, v3(c.point1), v3(c.point2), -v3(c.normal1)),
                            _ => (
                                0.0,
                                pose_a.translation,
                                pose_b.translation,
                                (pose_a.translation - pose_b.translation).normalize(),
                            ),
                        }
                    }
                    _ => {
                        self.command.collision_distances.push(f64::INFINITY);
                        self.command.collision_rates.push(0.0);
                        continue;
                    }
                };
            self.command.collision_distances.push(d);
            if d >= spec.d_i || mi >= b_in.len() || !nrm.iter().all(|x| x.is_finite()) {
                self.command.collision_rates.push(0.0);
                continue;
            }
            // The row nᵀ J_p of each witness point p on its body, with nᵀ ṗ and dt nᵀ J̇_p v.
            let (model, data) = (&self.model, &self.data);
            let off = row(a_in, b_in, &mut self.in_rows, Row::Collision(ic), &mut mi);
            let mut rate = 0.0;
            let mut ahead = 0.0;
            let sides = [
                Some((col.frame, place_a, pa, 1.0)),
                place_b.map(|(fb, place)| (fb, place, pb, -1.0)),
            ];
            for (frame, place, point, sign) in sides.into_iter().flatten() {
                let offset = place.rotation.transpose() * (point - place.translation);
                rbd::read::point_jacobian(model, data, frame, &offset, &mut self.point_j)?;
                for i in 0..nv {
                    let c = nrm.x * self.point_j[(0, i)]
                        + nrm.y * self.point_j[(1, i)]
                        + nrm.z * self.point_j[(2, i)];
                    a_in[off + i] += sign * dt * c;
                }
                rate += sign * nrm.dot(&rbd::read::point_velocity(model, data, frame, &offset)?);
                ahead += sign * dt * nrm.dot(&rbd::read::point_drift(model, data, frame, &offset)?);
            }
            self.command.collision_rates.push(rate);
            b_in[mi - 1] = -spec.xi * (d - spec.d_s) / (spec.d_i - spec.d_s) - rate - ahead;
        }

        // Solve.
        self.sizes = (n, me, mi);
        let problem = used(&self.buf, self.sizes);
        let assembled = clock.elapsed().as_secs_f64();
        let sol = match self.solver.solve(&problem, &self.hint) {
            Ok(sol) => sol,
            Err(qp::QpError::Infeasible { constraint }) => {
                let r = match constraint {
                    qp::Constraint::Equality(i) => self.eq_rows[i],
                    qp::Constraint::Inequality(i) => self.in_rows[i],
                    qp::Constraint::Lower(i) => self.lower_rows[i],
                    qp::Constraint::Upper(i) => self.upper_rows[i],
                };
                return Err(WbcError::Infeasible {
                    constraint: self.describe(r),
                });
            }
            Err(e) => return Err(WbcError::Solver(e)),
        };
        if sol.x.iter().any(|x| !x.is_finite()) {
            return Err(WbcError::NotFinite("solution"));
        }
        let solved = clock.elapsed().as_secs_f64();
        self.timing = StepTiming {
            dynamics: dynamics_time,
            assembly: assembled - dynamics_time,
            qp: solved - assembled,
        };
        self.hint.clear();
        self.hint.extend_from_slice(&sol.active);

        // Command.
        let cmd = &mut self.command;
        cmd.kappa = kappa;
        cmd.com = com;
        cmd.qdd.copy_from_slice(&sol.x[..nv]);
        cmd.lambda.clear();
        cmd.lambda.extend_from_slice(&sol.x[nv..nv + nl]);
        cmd.slack = sol.x[is];
        cmd.point_forces.clear();
        cmd.contact_forces
            .iter_mut()
            .for_each(|f| *f = Vector3::zeros());
        for p in 0..np {
            let f: Vector3<f64> = (0..k)
                .map(|j| self.gens[p * k + j] * sol.x[nv + p * k + j])
                .sum();
            cmd.point_forces.push(f);
            cmd.contact_forces[self.point_contact[p]] += f;
        }
        cmd.tau.copy_from(&self.nle);
        cmd.tau.gemv(1.0, &self.mass, &cmd.qdd, 1.0);
        for p in 0..np {
            let f = cmd.point_forces[p];
            for i in 0..nv {
                cmd.tau[i] -=
                    f.x * self.jp[p][(0, i)] + f.y * self.jp[p][(1, i)] + f.z * self.jp[p][(2, i)];
            }
        }
        cmd.com_rows_active.clear();
        for &a in &sol.active {
            if a < mi {
                if let Row::Com(e) = self.in_rows[a] {
                    cmd.com_rows_active.push(e);
                }
            }
        }
        for (i, vi) in v.iter().enumerate() {
            cmd.v_des[i] = vi + dt * cmd.qdd[i];
        }
        rbd::integrate_into(&self.model, q, cmd.v_des.as_slice(), dt, &mut cmd.q_des)?;
        if cmd
            .tau
            .iter()
            .chain(cmd.q_des.iter())
            .any(|x| !x.is_finite())
        {
            return Err(WbcError::NotFinite("command"));
        }

        // A removal ends when κ reaches 1 and the contact carries (almost) nothing.
        if let Some(src) = &self.polygon {
            if let Some(ci) = src.removing {
                let normal_force = cmd.contact_forces[ci].norm();
                if kappa[0] >= 1.0 && normal_force < 0.05 * weight {
                    self.contacts[ci].active = false;
                }
            }
        }
        Ok(&self.command)
    }

    fn describe(&self, r: Row) -> String {
        let joint = |iv: usize| {
            self.model
                .joints
                .iter()
                .find(|j| j.idx_v == iv && j.nv == 1)
                .map_or_else(|| format!("dof {iv}"), |j| format!("joint {:?}", j.name))
        };
        match r {
            Row::Dynamics(d) => format!("floating-base dynamics row {d}"),
            Row::NonSliding(ci, axis) => format!(
                "non-sliding contact {:?} axis {axis}",
                self.contacts[ci].spec.name
            ),
            Row::Generator(l) => format!("generator {l} >= 0"),
            Row::Slack => "slack >= 0".into(),
            Row::TorqueMax(iv) => format!("upper torque limit of {}", joint(iv)),
            Row::TorqueMin(iv) => format!("lower torque limit of {}", joint(iv)),
            Row::JointLower(iv) => format!("lower position limit of {}", joint(iv)),
            Row::JointUpper(iv) => format!("upper position limit of {}", joint(iv)),
            Row::VelocityMax(iv) => format!("upper velocity limit of {}", joint(iv)),
            Row::VelocityMin(iv) => format!("lower velocity limit of {}", joint(iv)),
            Row::Com(e) => format!("CoM inside polygon edge {e}"),
            Row::Collision(i) => format!(
                "collision damper {i} (frame {:?})",
                self.collisions[i].spec.frame
            ),
            Row::ForceLimit(ci) => format!(
                "normal force limit of contact {:?}",
                self.contacts[ci].spec.name
            ),
        }
    }
}

/// H += w Aᵀ A and g −= w Aᵀ b for rows A (r × nv) acting on the first nv variables.
fn add_least_squares(h: &mut [f64], g: &mut [f64], n: usize, w: f64, a: &DMatrix<f64>, b: &[f64]) {
    let nv = a.ncols();
    for i in 0..nv {
        for j in 0..nv {
            let v: f64 = (0..a.nrows()).map(|r| a[(r, i)] * a[(r, j)]).sum();
            h[i * n + j] += w * v;
        }
        let v: f64 = (0..a.nrows()).map(|r| a[(r, i)] * b[r]).sum();
        g[i] -= w * v;
    }
}

/// The used part of each of the QP's buffers, for sizes (n, me, mi).
fn used(b: &qp::OwnedQp, (n, me, mi): (usize, usize, usize)) -> qp::Qp<'_> {
    qp::Qp {
        h: &b.h[..n * n],
        g: &b.g[..n],
        a_eq: &b.a_eq[..me * n],
        b_eq: &b.b_eq[..me],
        a_in: &b.a_in[..mi * n],
        b_in: &b.b_in[..mi],
        lower: &b.lower[..n],
        upper: &b.upper[..n],
    }
}
