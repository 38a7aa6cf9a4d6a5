//! The controller: a formulation that owns the QP's variable layout and assembles the QP of
//! each control period from the tasks, constraints and contacts it holds.
//!
//! Variables y = [q̈ (nv), λ (k generators per active contact point), s] ([`Layout`]). The cost
//! is a fixed regularisation ½ (w_q̈ ‖q̈‖² + w_λ ‖λ‖²/(m g)² + w_s s²) plus every task's terms;
//! the rows are every constraint's, in the order the constraints were added. Objects are held in
//! slots addressed by typed ids that stay valid whatever else is added or removed. The QP is
//! sized from the constraints' declared budgets whenever the set-up changes, so `step`
//! allocates nothing and drops no row.

use std::any::Any;

use geom::Vector3;
use morph::{KappaProfile, Morph};
use nalgebra::{DMatrix, DVector};
use qp::DenseQp;

use crate::constraint::{
    CollisionDamper, ComPolygon, Constraint, ContactGains, FloatingBaseDynamics, ForceLimit,
    ForceLimits, JointLimits, NonSliding, Setup, TorqueLimits,
};
use crate::ids::Slots;
use crate::rows::{Owner, RowTag};
use crate::task::{ComTask, ForceChangeTask, ForceTask, FrameTask, PostureTask, Task};
use crate::{
    cone_generators, Budget, Command, ConstraintId, ContactData, ContactId, ContactSpec, Context,
    Cost, Event, Layout, PointData, Rows, Settings, StepTiming, TaskId, WbcError,
};

/// A contact and whether its points are in the QP.
#[derive(Debug, Clone)]
struct Contact {
    spec: ContactSpec,
    frame: rbd::FrameId,
    active: bool,
}

#[derive(Debug)]
struct TaskEntry {
    task: Box<dyn Task>,
    weight: f64,
}

#[derive(Debug)]
struct ConstraintEntry {
    constraint: Box<dyn Constraint>,
    budget: Budget,
}

/// The whole-body controller.
#[derive(Debug)]
pub struct Controller {
    model: rbd::Model,
    data: rbd::Data,
    settings: Settings,
    contacts: Slots<Contact>,
    tasks: Slots<TaskEntry>,
    constraints: Slots<ConstraintEntry>,
    com_task: TaskId,
    posture_task: TaskId,
    non_sliding: ConstraintId,
    force_limits: ConstraintId,
    polygon: ConstraintId,
    removing: Option<ContactId>,
    /// Known forces on the robot beyond the QP's contacts: (frame, force at its origin, N,
    /// world).
    external: Vec<(rbd::FrameId, Vector3<f64>)>,
    solver: qp::Solver,
    hint: Vec<usize>,
    // Work buffers, sized by `resize` for every contact active and every budget full.
    jcom: DMatrix<f64>,
    mass: DMatrix<f64>,
    nle: DVector<f64>,
    jext: DMatrix<f64>,
    contact_data: Vec<ContactData>,
    points: Vec<PointData>,
    gens: Vec<Vector3<f64>>,
    scratch: Vec<Vector3<f64>>,
    names: Vec<String>,
    counts: Vec<usize>,
    cols: Vec<usize>,
    /// The QP's arrays at their largest sizes; `sizes` says how much of each is in use.
    buf: qp::OwnedQp,
    lower_tags: Vec<RowTag>,
    upper_tags: Vec<RowTag>,
    eq_tags: Vec<RowTag>,
    in_tags: Vec<RowTag>,
    command: Command,
    sizes: (usize, usize, usize),
    timing: StepTiming,
}

fn check_contact(model: &rbd::Model, spec: &ContactSpec) -> Result<rbd::FrameId, WbcError> {
    let err = |problem: String| {
        Err(WbcError::BadContact {
            name: spec.name.clone(),
            problem,
        })
    };
    let Some(frame) = model.frame_id(&spec.frame) else {
        return err(format!("the robot has no frame {:?}", spec.frame));
    };
    let finite = |p: &Vector3<f64>| p.iter().all(|x| x.is_finite());
    if spec.points.is_empty() {
        return err("no points".into());
    }
    if !spec.points.iter().all(finite) {
        return err("a point is not finite".into());
    }
    if !(spec.normal.norm() > 1e-12 && finite(&spec.normal)) {
        return err("the normal is zero or not finite".into());
    }
    if !(spec.normals.is_empty() || spec.normals.len() == spec.points.len()) {
        return err(format!(
            "{} per-point normals for {} points (give none or one per point)",
            spec.normals.len(),
            spec.points.len()
        ));
    }
    if !spec.normals.iter().all(|n| n.norm() > 1e-12 && finite(n)) {
        return err("a per-point normal is zero or not finite".into());
    }
    if !(spec.friction.is_finite() && spec.friction >= 0.0) {
        return err(format!(
            "friction {} must be finite and >= 0",
            spec.friction
        ));
    }
    Ok(frame)
}

fn duplicate_contact(name: &str) -> WbcError {
    WbcError::BadContact {
        name: name.to_owned(),
        problem: "a contact of that name exists already (names are unique)".into(),
    }
}

fn unknown_contact(name: &str) -> WbcError {
    WbcError::BadContact {
        name: name.to_owned(),
        problem: "no contact of that name".into(),
    }
}

impl Controller {
    /// A controller for `model` with `contacts` (all active) and `settings`: the default tasks
    /// (CoM, without a target until [`Controller::set_com_target`], and posture at the model's
    /// neutral configuration) and constraints (non-sliding contacts, floating-base dynamics,
    /// torque limits, joint limits, contact force limits, CoM in polygon, in that row order).
    ///
    /// # Errors
    /// [`WbcError::BadSetting`] or [`WbcError::BadContact`].
    pub fn new(
        model: rbd::Model,
        settings: Settings,
        contacts: Vec<ContactSpec>,
    ) -> Result<Self, WbcError> {
        settings.check()?;
        let mut slots: Slots<Contact> = Slots::default();
        for spec in contacts {
            let frame = check_contact(&model, &spec)?;
            if slots.iter().any(|(_, c)| c.spec.name == spec.name) {
                return Err(duplicate_contact(&spec.name));
            }
            slots.push(Contact {
                spec,
                frame,
                active: true,
            });
        }
        let nv = model.nv;
        let mut command = Command {
            qdd: DVector::zeros(nv),
            tau: DVector::zeros(nv),
            v_des: DVector::zeros(nv),
            q_des: DVector::zeros(model.nq),
            ..Command::default()
        };
        command.events.reserve(4);
        let w = settings.weights;
        let mut com = ComTask::new(settings.com_stiffness)?;
        com.target = None;
        let posture = PostureTask::new(&model, settings.posture_stiffness)?;
        let (di, ds, xi) = settings.joint_damper;
        let joint_limits = JointLimits {
            d_i: di,
            d_s: ds,
            xi,
            ..JointLimits::default()
        };
        let polygon = ComPolygon::new(settings.delta_i, settings.delta_s, settings.xi)?;
        let mut ctl = Self {
            data: rbd::Data::new(&model),
            settings,
            contacts: slots,
            tasks: Slots::default(),
            constraints: Slots::default(),
            com_task: TaskId(0),
            posture_task: TaskId(1),
            non_sliding: ConstraintId(0),
            force_limits: ConstraintId(4),
            polygon: ConstraintId(5),
            removing: None,
            external: Vec::new(),
            solver: qp::Solver::new(qp::Settings::default()),
            hint: Vec::new(),
            jcom: DMatrix::zeros(3, nv),
            mass: DMatrix::zeros(nv, nv),
            nle: DVector::zeros(nv),
            jext: DMatrix::zeros(3, nv),
            contact_data: Vec::new(),
            points: Vec::new(),
            gens: Vec::new(),
            scratch: Vec::new(),
            names: Vec::new(),
            counts: Vec::new(),
            cols: Vec::with_capacity(nv),
            buf: qp::OwnedQp::default(),
            lower_tags: Vec::new(),
            upper_tags: Vec::new(),
            eq_tags: Vec::new(),
            in_tags: Vec::new(),
            command,
            sizes: (0, 0, 0),
            timing: StepTiming::default(),
            model,
        };
        ctl.com_task = ctl.add_task(Box::new(com), w.com)?;
        ctl.posture_task = ctl.add_task(Box::new(posture), w.posture)?;
        if w.force_change > 0.0 {
            ctl.add_task(Box::new(ForceChangeTask::new()), w.force_change)?;
        }
        if w.tangential > 0.0 {
            ctl.add_task(
                Box::new(crate::task::TangentialForceTask::new()),
                w.tangential,
            )?;
        }
        ctl.non_sliding = ctl.add_constraint(Box::new(match ctl.settings.contact_weight {
            Some(w) => NonSliding::soft(w),
            None => NonSliding::default(),
        }));
        ctl.add_constraint(Box::new(FloatingBaseDynamics));
        ctl.add_constraint(Box::<TorqueLimits>::default());
        ctl.add_constraint(Box::new(joint_limits));
        ctl.force_limits = ctl.add_constraint(Box::<ForceLimits>::default());
        ctl.polygon = ctl.add_constraint(Box::new(polygon));
        Ok(ctl)
    }

    /// The robot model.
    #[must_use]
    pub fn model(&self) -> &rbd::Model {
        &self.model
    }

    /// The settings.
    #[must_use]
    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// Wall-clock time (s) of the parts of the last [`Controller::step`].
    #[must_use]
    pub fn last_timing(&self) -> StepTiming {
        self.timing
    }

    /// The command of the last [`Controller::step`].
    #[must_use]
    pub fn last_command(&self) -> &Command {
        &self.command
    }

    /// A copy of the QP solved by the last [`Controller::step`] (allocates).
    #[must_use]
    pub fn last_qp(&self) -> qp::OwnedQp {
        qp::OwnedQp::from_view(&used(&self.buf, self.sizes))
    }

    // ---- set-up: sizes ----

    /// The variables for `points` active contact points: forces in units of m g, the slack
    /// scaled so that its weight is 1 (with the defaults the Hessian's diagonal then spans
    /// 1e-6 to 1 instead of 1e-6/(m g)² to 1e6).
    fn layout(&self, points: usize) -> Layout {
        Layout {
            nv: self.model.nv,
            k: self.settings.generators,
            points,
            force_scale: self.model.mass() * self.model.gravity.norm(),
            slack_scale: 1.0 / self.settings.weights.slack.sqrt(),
        }
    }

    /// Sizes every buffer for all contacts active and every constraint at its budget.
    fn resize(&mut self) {
        let nv = self.model.nv;
        let k = self.settings.generators;
        let slots = self.contacts.slots();
        self.names.clear();
        self.counts.clear();
        for i in 0..slots {
            let c = self.contacts.get(i);
            self.names
                .push(c.map_or_else(String::new, |c| c.spec.name.clone()));
            self.counts.push(c.map_or(0, |c| c.spec.points.len()));
        }
        let points: usize = self.counts.iter().sum();
        let layout = self.layout(points);
        let setup = Setup {
            model: &self.model,
            contact_names: &self.names,
            contact_points: &self.counts,
        };
        let (mut me, mut mi) = (0, 0);
        for (_, e) in self.constraints.iter_mut() {
            e.budget = e.constraint.budget(&setup);
            me += e.budget.equalities;
            mi += e.budget.inequalities;
            let any: &mut dyn Any = &mut *e.constraint;
            if let Some(c) = any.downcast_mut::<CollisionDamper>() {
                c.reserve(&layout);
            }
        }
        for (_, e) in self.tasks.iter_mut() {
            e.task.reserve(&layout);
        }
        let n = layout.n();
        let b = &mut self.buf;
        b.h.resize(n * n, 0.0);
        b.g.resize(n, 0.0);
        b.a_eq.resize(me * n, 0.0);
        b.b_eq.resize(me, 0.0);
        b.a_in.resize(mi * n, 0.0);
        b.b_in.resize(mi, 0.0);
        b.lower.resize(n, 0.0);
        b.upper.resize(n, 0.0);
        let free = RowTag {
            owner: Owner::Free,
            tag: 0,
        };
        self.lower_tags.resize(n, free);
        self.upper_tags.resize(n, free);
        self.eq_tags.reserve(me);
        self.in_tags.reserve(mi);
        self.solver.reserve(n, me, mi);
        self.hint.reserve(mi + 2 * n);
        let blank = ContactData {
            active: false,
            first_point: 0,
            count: 0,
            placement: rbd::spatial::Se3::identity(),
            jacobian: DMatrix::zeros(6, nv),
            velocity: [0.0; 6],
            drift: [0.0; 6],
            previous_forces: Vec::new(),
        };
        self.contact_data.resize(slots, blank);
        for (i, c) in self.contacts.iter() {
            self.contact_data[i]
                .previous_forces
                .reserve(c.spec.points.len());
        }
        self.points.resize(
            points,
            PointData {
                jacobian: DMatrix::zeros(3, nv),
                drift: Vector3::zeros(),
                velocity: Vector3::zeros(),
                position: Vector3::zeros(),
                normal: Vector3::z(),
                contact: 0,
            },
        );
        self.gens.resize(points * k, Vector3::zeros());
        self.scratch.reserve(k);
        let c = &mut self.command;
        c.lambda.reserve(points * k);
        c.point_forces.reserve(points);
        c.contact_forces.resize(slots, Vector3::zeros());
        c.com_rows.reserve(mi);
        c.com_rows_active.reserve(mi);
        let dampers = self
            .constraints
            .iter()
            .filter(|(_, e)| (&*e.constraint as &dyn Any).is::<CollisionDamper>())
            .count();
        c.collision_distances.reserve(dampers);
        c.collision_rates.reserve(dampers);
    }

    // ---- tasks ----

    /// Adds a task with weight `weight` (≥ 0, finite); returns its id.
    ///
    /// # Errors
    /// [`WbcError::BadSetting`] for a bad weight.
    pub fn add_task(&mut self, task: Box<dyn Task>, weight: f64) -> Result<TaskId, WbcError> {
        check_weight(weight)?;
        let id = TaskId(self.tasks.push(TaskEntry { task, weight }));
        self.resize();
        Ok(id)
    }

    /// Removes a task; returns it.
    ///
    /// # Errors
    /// [`WbcError::UnknownId`] for a removed or unknown id.
    pub fn remove_task(&mut self, id: TaskId) -> Result<Box<dyn Task>, WbcError> {
        self.tasks
            .remove(id.0)
            .map(|e| e.task)
            .ok_or(WbcError::UnknownId("task", id.0))
    }

    /// A task's weight.
    ///
    /// # Errors
    /// [`WbcError::UnknownId`].
    pub fn task_weight(&self, id: TaskId) -> Result<f64, WbcError> {
        self.tasks
            .get(id.0)
            .map(|e| e.weight)
            .ok_or(WbcError::UnknownId("task", id.0))
    }

    /// Changes a task's weight (takes effect at the next step).
    ///
    /// # Errors
    /// [`WbcError::UnknownId`], or [`WbcError::BadSetting`] for a bad weight.
    pub fn set_task_weight(&mut self, id: TaskId, weight: f64) -> Result<(), WbcError> {
        check_weight(weight)?;
        self.tasks
            .get_mut(id.0)
            .ok_or(WbcError::UnknownId("task", id.0))?
            .weight = weight;
        Ok(())
    }

    /// The task of id `id` as its concrete type, to read its gains and targets.
    #[must_use]
    pub fn task<T: Task>(&self, id: TaskId) -> Option<&T> {
        let t: &dyn Any = &*self.tasks.get(id.0)?.task;
        t.downcast_ref()
    }

    /// The task of id `id` as its concrete type, to change its gains and targets.
    pub fn task_mut<T: Task>(&mut self, id: TaskId) -> Option<&mut T> {
        let t: &mut dyn Any = &mut *self.tasks.get_mut(id.0)?.task;
        t.downcast_mut()
    }

    /// Ids and names of the tasks, in cost order.
    #[must_use]
    pub fn tasks(&self) -> Vec<(TaskId, &str)> {
        self.tasks
            .iter()
            .map(|(i, e)| (TaskId(i), e.task.name()))
            .collect()
    }

    /// The default CoM task's id.
    #[must_use]
    pub fn com_task(&self) -> TaskId {
        self.com_task
    }

    /// The default posture task's id.
    #[must_use]
    pub fn posture_task(&self) -> TaskId {
        self.posture_task
    }

    // ---- constraints ----

    /// Adds a constraint (its rows come after those of the constraints added before); returns
    /// its id.
    pub fn add_constraint(&mut self, constraint: Box<dyn Constraint>) -> ConstraintId {
        let id = ConstraintId(self.constraints.push(ConstraintEntry {
            constraint,
            budget: Budget::default(),
        }));
        self.resize();
        id
    }

    /// Removes a constraint; returns it.
    ///
    /// # Errors
    /// [`WbcError::UnknownId`].
    pub fn remove_constraint(&mut self, id: ConstraintId) -> Result<Box<dyn Constraint>, WbcError> {
        let c = self
            .constraints
            .remove(id.0)
            .map(|e| e.constraint)
            .ok_or(WbcError::UnknownId("constraint", id.0))?;
        self.resize();
        Ok(c)
    }

    /// The constraint of id `id` as its concrete type.
    #[must_use]
    pub fn constraint<T: Constraint>(&self, id: ConstraintId) -> Option<&T> {
        let c: &dyn Any = &*self.constraints.get(id.0)?.constraint;
        c.downcast_ref()
    }

    /// The constraint of id `id` as its concrete type, to change its settings. Changes that
    /// alter its row budget (a new polygon) must go through [`Controller::update_constraint`].
    pub fn constraint_mut<T: Constraint>(&mut self, id: ConstraintId) -> Option<&mut T> {
        let c: &mut dyn Any = &mut *self.constraints.get_mut(id.0)?.constraint;
        c.downcast_mut()
    }

    /// Changes a constraint with `change`, then re-sizes the QP for its new budget.
    ///
    /// # Errors
    /// [`WbcError::UnknownId`] when there is no constraint `id` of type `T`; `change`'s error.
    pub fn update_constraint<T: Constraint, R>(
        &mut self,
        id: ConstraintId,
        change: impl FnOnce(&mut T) -> Result<R, WbcError>,
    ) -> Result<R, WbcError> {
        let c = self
            .constraint_mut::<T>(id)
            .ok_or(WbcError::UnknownId("constraint", id.0))?;
        let r = change(c)?;
        self.resize();
        Ok(r)
    }

    /// Ids and names of the constraints, in row order.
    #[must_use]
    pub fn constraints(&self) -> Vec<(ConstraintId, &str)> {
        self.constraints
            .iter()
            .map(|(i, e)| (ConstraintId(i), e.constraint.name()))
            .collect()
    }

    /// The default non-sliding constraint's id.
    #[must_use]
    pub fn non_sliding(&self) -> ConstraintId {
        self.non_sliding
    }

    /// The default contact force limits' id.
    #[must_use]
    pub fn force_limits(&self) -> ConstraintId {
        self.force_limits
    }

    /// The default CoM-in-polygon constraint's id.
    #[must_use]
    pub fn com_polygon(&self) -> ConstraintId {
        self.polygon
    }

    // ---- contacts ----

    /// Adds a contact (active); returns its id.
    ///
    /// # Errors
    /// [`WbcError::BadContact`].
    pub fn add_contact(&mut self, spec: ContactSpec) -> Result<ContactId, WbcError> {
        let frame = check_contact(&self.model, &spec)?;
        if self.contact_id(&spec.name).is_some() {
            return Err(duplicate_contact(&spec.name));
        }
        let id = ContactId(self.contacts.push(Contact {
            spec,
            frame,
            active: true,
        }));
        self.resize();
        Ok(id)
    }

    /// Removes a contact; returns its spec.
    ///
    /// # Errors
    /// [`WbcError::UnknownId`].
    pub fn remove_contact(&mut self, id: ContactId) -> Result<ContactSpec, WbcError> {
        let c = self
            .contacts
            .remove(id.0)
            .ok_or(WbcError::UnknownId("contact", id.0))?;
        if self.removing == Some(id) {
            self.removing = None;
        }
        self.resize();
        Ok(c.spec)
    }

    /// The id of the contact named `name`.
    #[must_use]
    pub fn contact_id(&self, name: &str) -> Option<ContactId> {
        self.contacts
            .iter()
            .find(|(_, c)| c.spec.name == name)
            .map(|(i, _)| ContactId(i))
    }

    fn contact_named(&self, name: &str) -> Result<ContactId, WbcError> {
        self.contact_id(name).ok_or_else(|| unknown_contact(name))
    }

    /// Names and states (active or not) of the contacts, in slot order.
    #[must_use]
    pub fn contacts(&self) -> Vec<(&str, bool)> {
        self.contacts
            .iter()
            .map(|(_, c)| (c.spec.name.as_str(), c.active))
            .collect()
    }

    /// A contact's description.
    #[must_use]
    pub fn contact(&self, id: ContactId) -> Option<&ContactSpec> {
        self.contacts.get(id.0).map(|c| &c.spec)
    }

    /// Activates or deactivates a contact (its points leave or join the QP).
    ///
    /// # Errors
    /// [`WbcError::BadContact`] for an unknown name.
    pub fn set_contact_active(&mut self, name: &str, active: bool) -> Result<(), WbcError> {
        let id = self.contact_named(name)?;
        if let Some(c) = self.contacts.get_mut(id.0) {
            c.active = active;
        }
        Ok(())
    }

    /// Sets the gains of a contact's non-sliding rows (see [`ContactGains`]).
    ///
    /// # Errors
    /// [`WbcError::BadContact`], [`WbcError::BadSetting`], or [`WbcError::UnknownId`] when the
    /// default non-sliding constraint was removed.
    pub fn set_contact_gains(&mut self, name: &str, gains: ContactGains) -> Result<(), WbcError> {
        let id = self.contact_named(name)?;
        let ns = self.non_sliding;
        self.constraint_mut::<NonSliding>(ns)
            .ok_or(WbcError::UnknownId("constraint", ns.0))?
            .set_gains(id, gains)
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
        let id = self.contact_named(name)?;
        let fl = self.force_limits;
        self.constraint_mut::<ForceLimits>(fl)
            .ok_or(WbcError::UnknownId("constraint", fl.0))?
            .set_upper(id, limit)
    }

    /// Sets the minimum normal force (N) of a contact.
    ///
    /// # Errors
    /// As [`Controller::set_force_limit`].
    pub fn set_min_normal_force(&mut self, name: &str, force: f64) -> Result<(), WbcError> {
        let id = self.contact_named(name)?;
        let fl = self.force_limits;
        self.constraint_mut::<ForceLimits>(fl)
            .ok_or(WbcError::UnknownId("constraint", fl.0))?
            .set_minimum(id, force)
    }

    // ---- the default tasks' and polygon's conveniences ----

    /// Sets (or clears) the default CoM task's target (m, world).
    pub fn set_com_target(&mut self, target: Option<Vector3<f64>>) {
        let id = self.com_task;
        if let Some(t) = self.task_mut::<ComTask>(id) {
            t.target = target;
        }
    }

    /// Sets the default posture task's reference (nq, Pinocchio's q: base position, base
    /// quaternion x y z w, joints; only the one-dof joints are tracked).
    ///
    /// # Errors
    /// [`WbcError::Dynamics`] for a q of the wrong length or not finite.
    pub fn set_posture(&mut self, q: &[f64]) -> Result<(), WbcError> {
        rbd::check_q(&self.model, q)?;
        let id = self.posture_task;
        if let Some(t) = self.task_mut::<PostureTask>(id) {
            t.reference.copy_from_slice(q);
        }
        Ok(())
    }

    /// Keeps the CoM inside `morph` evaluated at κ(t − start) from `profile` (κ = 0, the morph's
    /// start polygon, without a profile). With `removing`, that contact is dropped from the QP
    /// when the removal policy ([`Settings::removal`]) says so, and an [`Event`] reports it.
    ///
    /// # Errors
    /// [`WbcError::BadContact`] for an unknown contact name, [`WbcError::BadSetting`] for a
    /// start time that is not finite.
    pub fn set_polygon(
        &mut self,
        morph: Morph,
        profile: Option<KappaProfile>,
        start: f64,
        removing: Option<&str>,
    ) -> Result<(), WbcError> {
        if !start.is_finite() {
            return Err(WbcError::BadSetting {
                field: "set_polygon start",
                value: start,
                expected: "a finite time (s)",
            });
        }
        let removing = removing.map(|n| self.contact_named(n)).transpose()?;
        let id = self.polygon;
        self.update_constraint::<ComPolygon, ()>(id, |c| {
            c.set_morph(morph, profile, start);
            Ok(())
        })?;
        self.removing = removing;
        Ok(())
    }

    /// Keeps the CoM inside a fixed support polygon (m, world xy), with no morph and no removal.
    ///
    /// # Errors
    /// [`WbcError::Morph`] for a degenerate polygon.
    pub fn set_support_polygon(&mut self, polygon: &geom::ConvexPolygon) -> Result<(), WbcError> {
        let id = self.polygon;
        self.update_constraint::<ComPolygon, ()>(id, |c| c.set_polygon(polygon))?;
        self.removing = None;
        Ok(())
    }

    /// Tracks the world placement `target` with frame `frame` (a 6D task of weight
    /// `weights.frame` and stiffness `frame_stiffness`), replacing an earlier target of that frame;
    /// `None` removes the task. Returns the task's id.
    ///
    /// # Errors
    /// [`WbcError::BadContact`] for an unknown frame or a non-finite target.
    pub fn set_frame_target(
        &mut self,
        frame: &str,
        target: Option<rbd::spatial::Se3>,
    ) -> Result<Option<TaskId>, WbcError> {
        let fid = crate::frame_id(&self.model, frame)?;
        let existing = self
            .tasks
            .iter()
            .find(|(_, e)| {
                (&*e.task as &dyn Any)
                    .downcast_ref::<FrameTask>()
                    .is_some_and(|t| t.frame() == fid)
            })
            .map(|(i, _)| TaskId(i));
        match (target, existing) {
            (None, Some(id)) => {
                self.remove_task(id)?;
                Ok(None)
            }
            (None, None) => Ok(None),
            (Some(t), Some(id)) => {
                crate::task::frame::check_target(frame, &t)?;
                if let Some(task) = self.task_mut::<FrameTask>(id) {
                    task.target = t;
                }
                Ok(Some(id))
            }
            (Some(t), None) => {
                let task = FrameTask::new(&self.model, frame, t, self.settings.frame_stiffness)?;
                let w = self.settings.weights.frame;
                self.add_task(Box::new(task), w).map(Some)
            }
        }
    }

    /// The current target of frame task `id` (moved by its force task, if any).
    #[must_use]
    pub fn frame_target(&self, id: TaskId) -> Option<rbd::spatial::Se3> {
        self.task::<FrameTask>(id).map(|t| t.target)
    }

    /// Puts frame task `id` under impedance force control (or takes it off with `None`).
    ///
    /// # Errors
    /// [`WbcError::BadSetting`] for non-finite gains, [`WbcError::UnknownId`] when `id` is not
    /// a frame task.
    pub fn set_force_task(&mut self, id: TaskId, force: Option<ForceTask>) -> Result<(), WbcError> {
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
        self.task_mut::<FrameTask>(id)
            .ok_or(WbcError::UnknownId("frame task", id.0))?
            .force = force;
        Ok(())
    }

    /// Sets (or with `None` clears) a known force (N, world axes) that the environment applies on
    /// the robot at the origin of `frame` (a URDF link or joint name), beyond the QP's contacts.
    /// It enters the equation of motion as M q̈ + h − Jᵀ f = Sᵀ τ + Σ Jᵢᵀ fᵢ, so the torques push
    /// against it: under torque control this is the feed-forward of force control (a frame
    /// pressed on a surface with f = the objective). It does not enter the support polygon.
    ///
    /// # Errors
    /// [`WbcError::BadContact`] for an unknown frame, [`WbcError::BadSetting`] for a non-finite
    /// force.
    pub fn set_external_force(
        &mut self,
        frame: &str,
        force: Option<Vector3<f64>>,
    ) -> Result<(), WbcError> {
        let id = crate::frame_id(&self.model, frame)?;
        self.external.retain(|(f, _)| *f != id);
        if let Some(f) = force {
            if !f.iter().all(|x| x.is_finite()) {
                return Err(WbcError::BadSetting {
                    field: "external force",
                    value: f.norm(),
                    expected: "finite",
                });
            }
            self.external.push((id, f));
        }
        Ok(())
    }

    /// The known external forces ([`Controller::set_external_force`]): (frame, N, world).
    #[must_use]
    pub fn external_forces(&self) -> &[(rbd::FrameId, Vector3<f64>)] {
        &self.external
    }

    /// Keeps a robot body away from an obstacle with a distance damper; returns its id (its
    /// entry in [`Command::collision_distances`] follows the order of addition).
    ///
    /// # Errors
    /// As [`CollisionDamper::new`].
    pub fn add_collision(&mut self, c: crate::Collision) -> Result<ConstraintId, WbcError> {
        let d = CollisionDamper::new(&self.model, c)?;
        Ok(self.add_constraint(Box::new(d)))
    }

    // ---- the step ----

    /// One control period at time `t` (s) from the measured state (q, v: Pinocchio's layout, q
    /// with the base quaternion x y z w, v with the base linear and angular velocity in the base
    /// frame) and the forces measured for tasks (`measured`: pairs of a task id and the force the
    /// environment applies to the robot at its frame, N, world; read by frame tasks under force
    /// control, missing ones count as zero): assembles and solves the QP and returns the
    /// command. Allocates nothing.
    ///
    /// # Errors
    /// [`WbcError::Dynamics`] for a bad state, [`WbcError::Infeasible`] naming the constraint,
    /// [`WbcError::Solver`], [`WbcError::NotFinite`], or a task's or constraint's error.
    #[allow(clippy::too_many_lines)]
    pub fn step(
        &mut self,
        q: &[f64],
        v: &[f64],
        t: f64,
        measured: &[(TaskId, Vector3<f64>)],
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
        let (nv, k, dt) = (self.model.nv, self.settings.generators, self.settings.dt);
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
        // Known external forces enter as h − Jᵀ f: every row and the torques account for them.
        for (frame, f) in &self.external {
            rbd::read::point_jacobian(model, data, *frame, &Vector3::zeros(), &mut self.jext)?;
            for i in 0..nv {
                self.nle[i] -=
                    f.x * self.jext[(0, i)] + f.y * self.jext[(1, i)] + f.z * self.jext[(2, i)];
            }
        }
        let dynamics_time = clock.elapsed().as_secs_f64();

        // Contacts: frames, points and generators of the active ones.
        let mut np = 0;
        for (ci, cd) in self.contact_data.iter_mut().enumerate() {
            cd.active = false;
            cd.count = 0;
            let Some(c) = self.contacts.get(ci) else {
                cd.previous_forces.clear();
                continue;
            };
            if !c.active {
                cd.previous_forces.clear();
                continue;
            }
            let placement = rbd::read::placement(model, data, c.frame)?;
            rbd::read::frame_jacobian(model, data, c.frame, &mut cd.jacobian)?;
            let vel6 = rbd::read::frame_velocity(model, data, c.frame)?;
            let drift6 = rbd::read::frame_drift(model, data, c.frame)?;
            cd.velocity.copy_from_slice(vel6.as_slice());
            cd.drift.copy_from_slice(drift6.as_slice());
            cd.placement = placement;
            cd.active = true;
            cd.first_point = np;
            cd.count = c.spec.points.len();
            let normal = (placement.rotation * c.spec.normal).normalize();
            cone_generators(&normal, c.spec.friction, k, &mut self.scratch);
            for (i, p) in c.spec.points.iter().enumerate() {
                let pd = &mut self.points[np];
                rbd::read::point_jacobian(model, data, c.frame, p, &mut pd.jacobian)?;
                pd.drift = rbd::read::point_drift(model, data, c.frame, p)?;
                pd.velocity = rbd::read::point_velocity(model, data, c.frame, p)?;
                pd.position = placement.act_point(p);
                pd.contact = ci;
                if let Some(n) = c.spec.normals.get(i) {
                    pd.normal = (placement.rotation * n).normalize();
                    cone_generators(&pd.normal, c.spec.friction, k, &mut self.scratch);
                    self.gens[np * k..(np + 1) * k].copy_from_slice(&self.scratch);
                } else {
                    pd.normal = normal;
                    self.gens[np * k..(np + 1) * k].copy_from_slice(&self.scratch);
                }
                np += 1;
            }
        }
        let layout = self.layout(np);
        let n = layout.n();
        let kappa = self
            .constraint::<ComPolygon>(self.polygon)
            .map_or([0.0; 3], |c| c.kappa(t));
        let com_vel = Vector3::new(
            (0..nv).map(|i| self.jcom[(0, i)] * v[i]).sum(),
            (0..nv).map(|i| self.jcom[(1, i)] * v[i]).sum(),
            (0..nv).map(|i| self.jcom[(2, i)] * v[i]).sum(),
        );
        let Self {
            model,
            data,
            settings,
            tasks,
            constraints,
            jcom,
            mass,
            nle,
            contact_data,
            points,
            gens,
            names,
            counts,
            cols,
            buf,
            lower_tags,
            upper_tags,
            eq_tags,
            in_tags,
            ..
        } = self;
        let ctx = Context {
            model,
            data,
            q,
            v,
            t,
            dt,
            weight,
            com: [com, com_vel, com_drift],
            com_jacobian: jcom,
            mass,
            nle,
            kappa,
            layout,
            contacts: contact_data,
            points: &points[..np],
            generators: &gens[..np * k],
            contact_names: names,
            measured,
        };

        // Cost: the regularisation, then every task.
        let w = settings.weights;
        let h = &mut buf.h[..n * n];
        h.fill(0.0);
        let g = &mut buf.g[..n];
        g.fill(0.0);
        for i in 0..nv {
            h[i * n + i] += w.qdd;
        }
        let (fs, ss) = (layout.force_scale, layout.slack_scale);
        for i in nv..n - 1 {
            h[i * n + i] += w.lambda * (fs / weight) * (fs / weight);
        }
        h[(n - 1) * n + n - 1] += w.slack * ss * ss;
        for (i, e) in tasks.iter_mut() {
            let mut cost = Cost::new(h, g, n, e.weight, cols);
            e.task.add_cost(&ctx, TaskId(i), &mut cost)?;
        }
        for (_, e) in constraints.iter_mut() {
            let mut cost = Cost::new(h, g, n, 1.0, cols);
            e.constraint.add_cost(&ctx, &mut cost)?;
        }

        // Rows: the formulation's bounds (λ ≥ 0, s ≥ 0), then every constraint.
        for i in 0..n {
            buf.lower[i] = if i < nv { f64::NEG_INFINITY } else { 0.0 };
            buf.upper[i] = f64::INFINITY;
            lower_tags[i] = RowTag {
                owner: if i < nv {
                    Owner::Free
                } else if i == n - 1 {
                    Owner::Slack
                } else {
                    Owner::Generator
                },
                tag: i.saturating_sub(nv),
            };
            upper_tags[i] = RowTag {
                owner: Owner::Free,
                tag: 0,
            };
        }
        eq_tags.clear();
        in_tags.clear();
        let (mut me, mut mi) = (0, 0);
        for (i, e) in constraints.iter_mut() {
            let mut rows = Rows {
                n,
                a_eq: &mut buf.a_eq,
                b_eq: &mut buf.b_eq,
                me,
                eq_tags,
                a_in: &mut buf.a_in,
                b_in: &mut buf.b_in,
                mi,
                in_tags,
                lower: &mut buf.lower[..n],
                upper: &mut buf.upper[..n],
                lower_tags: &mut lower_tags[..n],
                upper_tags: &mut upper_tags[..n],
                owner: i,
                eq_left: e.budget.equalities,
                in_left: e.budget.inequalities,
            };
            if let Err(err) = e.constraint.add_rows(&ctx, &mut rows) {
                return Err(match err {
                    WbcError::RowBudget { kind, .. } => WbcError::RowBudget {
                        constraint: e.constraint.name().to_owned(),
                        kind,
                    },
                    other => other,
                });
            }
            (me, mi) = (rows.me, rows.mi);
        }
        let _ = (model, data, counts);

        // Solve.
        self.sizes = (n, me, mi);
        let problem = used(&self.buf, self.sizes);
        let assembled = clock.elapsed().as_secs_f64();
        let sol = match self.solver.solve(&problem, &self.hint) {
            Ok(sol) => sol,
            Err(qp::QpError::Infeasible { constraint }) => {
                let tag = match constraint {
                    qp::Constraint::Equality(i) => self.eq_tags[i],
                    qp::Constraint::Inequality(i) => self.in_tags[i],
                    qp::Constraint::Lower(i) => self.lower_tags[i],
                    qp::Constraint::Upper(i) => self.upper_tags[i],
                };
                return Err(WbcError::Infeasible {
                    constraint: describe(
                        &self.model,
                        &self.names,
                        &self.counts,
                        &self.constraints,
                        tag,
                    ),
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
        let nl = np * k;
        cmd.kappa = kappa;
        cmd.com = com;
        cmd.qdd.copy_from_slice(&sol.x[..nv]);
        let (fs, ss) = (layout.force_scale, layout.slack_scale);
        cmd.lambda.clear();
        cmd.lambda.extend(sol.x[nv..nv + nl].iter().map(|x| x * fs));
        cmd.slack = sol.x[n - 1] * ss;
        cmd.point_forces.clear();
        cmd.contact_forces
            .iter_mut()
            .for_each(|f| *f = Vector3::zeros());
        for p in 0..np {
            let f: Vector3<f64> = (0..k)
                .map(|j| self.gens[p * k + j] * cmd.lambda[p * k + j])
                .sum();
            cmd.point_forces.push(f);
            cmd.contact_forces[self.points[p].contact] += f;
        }
        for cd in &mut self.contact_data {
            cd.previous_forces.clear();
            if cd.active {
                let forces = &cmd.point_forces[cd.first_point..cd.first_point + cd.count];
                cd.previous_forces.extend_from_slice(forces);
            }
        }
        cmd.tau.copy_from(&self.nle);
        cmd.tau.gemv(1.0, &self.mass, &cmd.qdd, 1.0);
        for p in 0..np {
            let f = cmd.point_forces[p];
            let jp = &self.points[p].jacobian;
            for i in 0..nv {
                cmd.tau[i] -= f.x * jp[(0, i)] + f.y * jp[(1, i)] + f.z * jp[(2, i)];
            }
        }
        cmd.com_rows.clear();
        cmd.com_rows_active.clear();
        cmd.collision_distances.clear();
        cmd.collision_rates.clear();
        for (i, e) in self.constraints.iter() {
            let c: &dyn Any = &*e.constraint;
            if i == self.polygon.0 {
                if let Some(p) = c.downcast_ref::<ComPolygon>() {
                    cmd.com_rows.extend_from_slice(p.edges());
                }
            } else if let Some(d) = c.downcast_ref::<CollisionDamper>() {
                cmd.collision_distances.push(d.distance());
                cmd.collision_rates.push(d.rate());
            }
        }
        for &a in &sol.active {
            if a < mi {
                let tag = self.in_tags[a];
                if tag.owner == Owner::Constraint(self.polygon.0) {
                    cmd.com_rows_active.push(tag.tag);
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

        // The removal policy ends a removal.
        cmd.events.clear();
        if let Some(id) = self.removing {
            let force = cmd.contact_forces[id.0].norm();
            let policy = self.settings.removal;
            if kappa[0] >= policy.kappa && force < policy.force_fraction * weight {
                if let Some(c) = self.contacts.get_mut(id.0) {
                    if c.active {
                        c.active = false;
                        cmd.events.push(Event::ContactRemoved(id));
                    }
                }
            }
        }
        Ok(&self.command)
    }
}

fn check_weight(w: f64) -> Result<(), WbcError> {
    if w.is_finite() && w >= 0.0 {
        Ok(())
    } else {
        Err(WbcError::BadSetting {
            field: "task weight",
            value: w,
            expected: "finite and >= 0",
        })
    }
}

fn describe(
    model: &rbd::Model,
    names: &[String],
    counts: &[usize],
    constraints: &Slots<ConstraintEntry>,
    tag: RowTag,
) -> String {
    match tag.owner {
        Owner::Generator => format!("generator {} >= 0", tag.tag),
        Owner::Slack | Owner::Free => "slack >= 0".into(),
        Owner::Constraint(i) => constraints.get(i).map_or_else(
            || format!("constraint {i}"),
            |e| {
                let setup = Setup {
                    model,
                    contact_names: names,
                    contact_points: counts,
                };
                e.constraint.describe(&setup, tag.tag)
            },
        ),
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
