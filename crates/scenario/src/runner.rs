//! The scenario's controller side, apart from any simulator: each control period it takes the
//! measured state (q, v, t and the contact forces on the robot's links) and returns the command
//! (joint torques τ, the reference q_des and v_des for position servos) with what happened. The
//! initial posture, every phase's logic (polygon morphs, the CoM glide, frame motions, pressing,
//! holding a freed foot) live here; a plant (the rapier simulation of [`crate::run`], MuJoCo from
//! Python, a robot) only applies the command and measures.
//!
//! Conventions: SI units, world frame z up, gravity along −z; q = [base position, base quaternion
//! x y z w, joints] and v = [base linear and angular velocity in the base frame, joint velocities]
//! (Pinocchio's), joints in the model's order ([`rbd::Model::joints`]).

use geom::{ConvexPolygon, Point2, Point3};
use nalgebra::{DVector, Matrix3, Vector3};

use crate::file::{rpy, v3, Scenario};
use crate::run::{Event, Removal, Sample};
use crate::ScenarioError;

/// Minimum-jerk blend 10 s³ − 15 s⁴ + 6 s⁵ of the phase fraction `s` (clamped to [0, 1]).
fn min_jerk(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)
}

fn centroid(p: &ConvexPolygon) -> Point2<f64> {
    let v = p.vertices();
    #[allow(clippy::cast_precision_loss)]
    let n = v.len() as f64;
    Point2::from(v.iter().map(|x| x.coords).sum::<nalgebra::Vector2<f64>>() / n)
}

/// Normal force (fraction of m g) at which a lowered contact counts as touching.
const TOUCHDOWN: f64 = 0.02;
/// Speed (m/s) and largest depth below the surface (m) of a swung contact's target while it is
/// lowered towards touchdown.
const TOUCHDOWN_SPEED: f64 = 0.02;
const TOUCHDOWN_DEPTH: f64 = 0.03;
/// Under torque control a press's objective force is ramped into the dynamics over this time
/// (s) once the surface pushes back with `PRESS_TOUCH` of the objective, then corrected by the
/// integral of the force error with gain `PRESS_GAIN` (1/s), within twice the objective.
const PRESS_RAMP: f64 = 0.25;
const PRESS_TOUCH: f64 = 0.05;
const PRESS_GAIN: f64 = 10.0;

/// The κ(t) of a morph over `duration`: trapezoidal speed (a quarter of it to speed up, a quarter
/// to slow down) unless the file asks for a linear one. With a linear profile the polygon's
/// edges reach their end places at full speed, faster near κ = 1 than the CoM rows' damper lets
/// a CoM that sits still approach them (section VII lived on its slack there); slowing κ down
/// at the end lets the edges arrive at rest.
fn kappa_profile(
    c: &crate::file::ControllerFile,
    duration: f64,
) -> Result<morph::KappaProfile, morph::MorphError> {
    if c.kappa_profile.as_deref() == Some("linear") {
        morph::KappaProfile::linear(duration)
    } else {
        morph::KappaProfile::trapezoidal(duration, 0.25)
    }
}

/// Where the controller's state comes from each period.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StateSource {
    /// Its own integrated reference (q_des, v_des of the period before), a fraction of the gap
    /// to the measured state closed each period: the loop of a position-controlled robot (HRP-2).
    Reference,
    /// The measured state: torque control.
    Measured,
}

/// One period's command.
#[derive(Debug, Clone, PartialEq)]
pub struct Output {
    /// The period's record (its `tau` is left empty: the plant knows what it applied).
    pub sample: Sample,
    /// The controller's joint torques τ (N m or N, Pinocchio's v layout, the base's six zero).
    pub tau: DVector<f64>,
    /// The reference configuration for the next period (position servos' targets).
    pub q_des: DVector<f64>,
    /// The reference velocity for the next period.
    pub v_des: DVector<f64>,
    /// How many events this period added at the end of [`Runner::events`].
    pub events: usize,
    /// Set when the robot fell (base height 0.25 m off its start): the run should stop.
    pub fell: Option<String>,
}

/// A frame task moving along a minimum-jerk path (with an arc of `apex` m for a swing), then,
/// for an impedance approach, pressing on a surface point with an objective force.
#[derive(Debug, Clone)]
struct FrameMotion {
    frame: String,
    from: rbd::spatial::Se3,
    to: rbd::spatial::Se3,
    apex: f64,
    start: f64,
    duration: f64,
    /// (objective force on the robot, N world; surface point, m world).
    press: Option<(Vector3<f64>, Vector3<f64>)>,
    pressing: bool,
    /// Under torque control, the fraction (0 to 1) of the objective pushed as a feed-forward,
    /// and the integral correction (N, world) added to it.
    feedforward: f64,
    correction: Vector3<f64>,
    task: Option<wbc::TaskId>,
}

#[derive(Debug, Clone)]
struct Place {
    translation: Vector3<f64>,
    rotation: Matrix3<f64>,
}

/// The stance of the active contacts at their placements.
fn stance(
    sc: &Scenario,
    places: &[Place],
    active: &[bool],
    limits: &[Option<f64>],
    mass: f64,
) -> geom::Stance {
    let contacts = sc
        .file
        .contacts
        .iter()
        .zip(places)
        .zip(active)
        .zip(limits)
        .filter(|((_, a), _)| **a)
        .map(|(((c, p), _), limit)| {
            // The same corners the controller holds the contact by.
            let sole = wbc::ContactSpec::rectangle(&c.frame, c.size[0], c.size[1], c.friction);
            let points: Vec<Point3<f64>> = sole
                .points
                .iter()
                .map(|x| Point3::from(p.rotation * x + p.translation))
                .collect();
            let n = p.rotation * Vector3::z();
            geom::Contact {
                name: c.name.clone(),
                friction: c.friction,
                normals: vec![n; 4],
                points,
                max_force: *limit,
                max_torque: None,
                torque_point: None,
            }
        })
        .collect();
    geom::Stance {
        name: sc.file.name.clone(),
        mass,
        gravity: 9.81,
        contacts,
        com_bounds: vec![],
    }
}

/// Moves the reference (q, v) a fraction `a` of the way to the measured one: positions and
/// joints linearly, the base orientation by slerp, velocities linearly.
fn blend_towards(
    model: &rbd::Model,
    q: &mut DVector<f64>,
    v: &mut DVector<f64>,
    qm: &DVector<f64>,
    vm: &DVector<f64>,
    a: f64,
) {
    for j in &model.joints {
        match j.kind {
            rbd::JointKind::FreeFlyer => {
                let i = j.idx_q;
                for k in 0..3 {
                    q[i + k] += a * (qm[i + k] - q[i + k]);
                }
                let r0 = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                    q[i + 6],
                    q[i + 3],
                    q[i + 4],
                    q[i + 5],
                ));
                let r1 = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                    qm[i + 6],
                    qm[i + 3],
                    qm[i + 4],
                    qm[i + 5],
                ));
                let r = r0.slerp(&r1, a);
                // Keep the reference's hemisphere.
                let sign =
                    if r.w * q[i + 6] + r.i * q[i + 3] + r.j * q[i + 4] + r.k * q[i + 5] < 0.0 {
                        -1.0
                    } else {
                        1.0
                    };
                q[i + 3] = sign * r.i;
                q[i + 4] = sign * r.j;
                q[i + 5] = sign * r.k;
                q[i + 6] = sign * r.w;
            }
            rbd::JointKind::Revolute { .. } | rbd::JointKind::Prismatic { .. } => {
                q[j.idx_q] += a * (qm[j.idx_q] - q[j.idx_q]);
            }
            rbd::JointKind::Universe => {}
        }
    }
    for k in 0..v.len() {
        v[k] += a * (vm[k] - v[k]);
    }
}

/// The scenario's controller side (see the module's documentation).
#[derive(Debug)]
pub struct Runner {
    sc: std::sync::Arc<Scenario>,
    places: Vec<Place>,
    poly_settings: polygon::Settings,
    active: Vec<bool>,
    limits: Vec<Option<f64>>,
    current: ConvexPolygon,
    q0: DVector<f64>,
    com0: Vector3<f64>,
    ctl: wbc::Controller,
    data: rbd::Data,
    morph: morph::Morph,
    profile: Option<morph::KappaProfile>,
    morph_start: f64,
    phase_starts: Vec<f64>,
    phase_names: Vec<String>,
    t_end: f64,
    frame_of: Vec<rbd::FrameId>,
    base_z0: f64,
    q_ref: DVector<f64>,
    v_ref: DVector<f64>,
    state: StateSource,
    phase: usize,
    /// (contact, κ = 1 recorded).
    removing: Option<(usize, bool)>,
    motion: Option<FrameMotion>,
    /// The contact of the addition in progress (its force limit ramps with κ).
    adding: Option<usize>,
    /// A press's feed-forward handed over to the contact being added at its frame: (frame,
    /// force on the robot, N world), faded out as (1 − κ) while the contact's limit rises.
    handover: Option<(String, Vector3<f64>)>,
    /// A swung contact being lowered until it touches: (contact, end of its add phase, s).
    touchdown: Option<(usize, f64)>,
    /// Each contact's measured normal force in the last period (N).
    last_measured: Vec<f64>,
    com_motion: Option<(Vector3<f64>, Vector3<f64>, f64, f64)>,
    last_com: Vector3<f64>,
    measured_forces: Vec<(wbc::TaskId, Vector3<f64>)>,
    events: Vec<Event>,
    removals: Vec<Removal>,
    /// The last measured configuration (Pinocchio's q), for polygons from measured placements.
    q_measured: DVector<f64>,
    /// Every phase polygon computed during the run.
    polygon_times: Vec<PolygonTime>,
}

/// A stability polygon computed when a phase started, inside that control period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PolygonTime {
    /// The phase it was computed for.
    pub phase: usize,
    /// Wall-clock time of the computation (s).
    pub seconds: f64,
    /// Its support problems.
    pub solves: usize,
    /// How many of them Clarabel solved (the dual solver could not certify them).
    pub fallbacks: usize,
    /// Whether the active contacts' placements were the measured ones (`[controller]
    /// polygon_placements = "measured"`) rather than the file's.
    pub measured: bool,
}

/// The polygon of the active contacts (with their normal-force limits, N), with its support
/// problems and Clarabel's share of them.
fn polygon_of(
    sc: &Scenario,
    places: &[Place],
    settings: &polygon::Settings,
    active: &[bool],
    limits: &[Option<f64>],
    phase: usize,
) -> Result<(ConvexPolygon, usize, usize), ScenarioError> {
    let path = sc.path.display().to_string();
    let st = stance(sc, places, active, limits, sc.model.mass());
    let p = polygon::compute(&st, settings)
        .map_err(|e| ScenarioError::Polygon {
            path: path.clone(),
            phase,
            message: e.to_string(),
        })?
        .ok_or_else(|| ScenarioError::Polygon {
            path: path.clone(),
            phase,
            message: "the contacts cannot hold the robot (no static equilibrium)".into(),
        })?;
    let inner = p.inner().map_err(|e| ScenarioError::Polygon {
        path,
        phase,
        message: format!("the polygon is degenerate: {e}"),
    })?;
    Ok((inner, p.solves, p.fallbacks))
}

impl Runner {
    /// Sets the scenario up: the initial stance's polygon, the initial posture (contacts placed,
    /// the CoM over the polygon's centroid unless the file says where) and the controller. The
    /// controller's state is the measured one under torque control (`simulation.control =
    /// "torque"`) or with `simulation.state = "measured"`, its own reference otherwise.
    ///
    /// # Errors
    /// [`ScenarioError`] when the run cannot start: no initial posture, a stance without a
    /// stability polygon, a set-up the controller refuses.
    pub fn new(sc: Scenario) -> Result<Self, ScenarioError> {
        let state =
            if sc.file.simulation.state == "measured" || sc.file.simulation.control == "torque" {
                StateSource::Measured
            } else {
                StateSource::Reference
            };
        Self::with_state(sc, state)
    }

    /// [`Runner::new`] with the controller's state from `state` whatever the file says.
    ///
    /// # Errors
    /// As [`Runner::new`].
    pub fn with_state(sc: Scenario, state: StateSource) -> Result<Self, ScenarioError> {
        let sc_owned = sc;
        let sc = &sc_owned;
        let f = &sc.file;
        let path = sc.path.display().to_string();
        let model = &sc.model;
        let setup = |message: String| ScenarioError::Setup {
            path: path.clone(),
            message,
        };
        let places: Vec<Place> = f
            .contacts
            .iter()
            .map(|c| Place {
                translation: v3(&c.position),
                rotation: rpy(&c.rpy),
            })
            .collect();
        let active: Vec<bool> = f.contacts.iter().map(|c| c.initially_active).collect();

        // Polygons.
        let precision = f.controller.polygon_precision.unwrap_or(1e-3);
        let poly_settings = polygon::Settings {
            precision,
            ..Default::default()
        };
        // Normal-force limits (N) set by partial removals: the later polygons respect them.
        let limits: Vec<Option<f64>> = vec![None; f.contacts.len()];
        let (current, _, _) = polygon_of(sc, &places, &poly_settings, &active, &limits, 0)?;

        // Initial posture: the contacts placed, the CoM over the initial polygon's centroid unless
        // the file says where.
        let mut guess = model.neutral();
        let mean = places
            .iter()
            .zip(&active)
            .filter(|(_, a)| **a)
            .map(|(p, _)| p.translation)
            .sum::<Vector3<f64>>()
            / active.iter().filter(|a| **a).count().max(1) as f64;
        let base = f
            .initial
            .base
            .map_or(mean + Vector3::new(0.0, 0.0, 0.75), |b| v3(&b));
        guess.as_mut_slice()[..3].copy_from_slice(base.as_slice());
        for (name, value) in &f.initial.posture {
            if let Some(j) = model.joint_id(name) {
                guess[model.joints[j].idx_q] = *value;
            }
        }
        let targets: Vec<(rbd::FrameId, Vector3<f64>, Matrix3<f64>)> = f
            .contacts
            .iter()
            .zip(&places)
            .zip(&active)
            .filter(|(_, a)| **a)
            .filter_map(|((c, p), _)| {
                model
                    .frame_id(&c.frame)
                    .map(|id| (id, p.translation, p.rotation))
            })
            .collect();
        let com_xy = f.initial.com.unwrap_or_else(|| {
            let c = centroid(&current);
            [c.x, c.y]
        });
        let q0 = crate::initial_configuration(model, &guess, &targets, Some(com_xy)).map_err(
            |source| ScenarioError::Initial {
                path: path.clone(),
                source,
            },
        )?;

        // Controller.
        let mut settings = wbc::Settings {
            dt: f.simulation.control_dt,
            ..wbc::Settings::default()
        };
        if let Some(x) = f.controller.delta_i {
            settings.delta_i = x;
        }
        if let Some(x) = f.controller.delta_s {
            settings.delta_s = x;
        }
        if let Some(x) = f.controller.xi {
            settings.xi = x;
        }
        if let Some(x) = f.controller.com_stiffness {
            settings.com_stiffness = x;
        }
        if let Some(x) = f.controller.com_weight {
            settings.weights.com = x;
        }
        if let Some(x) = f.controller.lambda_weight {
            settings.weights.lambda = x;
        }
        settings.contact_weight = f.controller.contact_weight;
        let specs: Vec<wbc::ContactSpec> = f
            .contacts
            .iter()
            .map(|c| wbc::ContactSpec {
                name: c.name.clone(),
                ..wbc::ContactSpec::rectangle(&c.frame, c.size[0], c.size[1], c.friction)
            })
            .collect();
        let mut ctl = wbc::Controller::new(model.clone(), settings, specs)
            .map_err(|e| setup(e.to_string()))?;
        for (c, a) in f.contacts.iter().zip(&active) {
            ctl.set_contact_active(&c.name, *a)
                .map_err(|e| setup(e.to_string()))?;
        }
        ctl.set_posture(q0.as_slice())
            .map_err(|e| setup(e.to_string()))?;
        for c in &f.contacts {
            let kp = c.kp.or(f.controller.contact_kp);
            let kd = c.kd.or(f.controller.contact_kd);
            if kp.is_some() || kd.is_some() {
                let default = wbc::ContactGains::default();
                let gains = wbc::ContactGains {
                    kp: kp.unwrap_or(default.kp),
                    kd: kd.or(default.kd),
                };
                ctl.set_contact_gains(&c.name, gains)
                    .map_err(|e| setup(e.to_string()))?;
            }
        }
        if let Some(w) = f.controller.force_change_weight.filter(|w| *w > 0.0) {
            ctl.add_task(Box::new(wbc::task::ForceChangeTask::new()), w)
                .map_err(|e| setup(e.to_string()))?;
        }
        if let Some(w) = f.controller.tangential_weight.filter(|w| *w > 0.0) {
            ctl.add_task(Box::new(wbc::task::TangentialForceTask::new()), w)
                .map_err(|e| setup(e.to_string()))?;
        }
        let mut data = rbd::Data::new(model);
        let com0 = rbd::com(model, &mut data, q0.as_slice())?;
        ctl.set_com_target(Some(com0));
        let morph = morph::Morph::between(&current, &current).map_err(|e| setup(e.to_string()))?;
        let profile: Option<morph::KappaProfile> = None;
        let morph_start = 0.0;
        ctl.set_polygon(morph.clone(), None, 0.0, None)
            .map_err(|e| setup(e.to_string()))?;

        // Phases: the settling first.
        let mut phase_starts = vec![0.0];
        let mut phase_names = vec!["settle".to_owned()];
        let mut t_end = f.simulation.settle;
        for ph in &f.phases {
            phase_starts.push(t_end);
            phase_names.push(match &ph.contact {
                Some(c) => format!("{} {c}", ph.action),
                None => ph.action.clone(),
            });
            t_end += ph.duration;
        }
        let frame_of: Vec<rbd::FrameId> = f
            .contacts
            .iter()
            .filter_map(|c| model.frame_id(&c.frame))
            .collect();
        let base_z0 = q0[2];

        let (q_ref, v_ref) = (q0.clone(), DVector::zeros(model.nv));
        let phase = 0usize;
        let removing: Option<(usize, bool)> = None; // (contact, kappa-1 recorded)
        let motion: Option<FrameMotion> = None;
        let com_motion: Option<(Vector3<f64>, Vector3<f64>, f64, f64)> = None;
        let last_com = com0;
        let measured_forces: Vec<(wbc::TaskId, Vector3<f64>)> = Vec::with_capacity(1);
        Ok(Self {
            places,
            poly_settings,
            active,
            limits,
            current,
            q0,
            com0,
            ctl,
            data,
            morph,
            profile,
            morph_start,
            phase_starts,
            phase_names,
            t_end,
            frame_of,
            base_z0,
            q_ref,
            v_ref,
            state,
            phase,
            removing,
            motion,
            adding: None,
            handover: None,
            touchdown: None,
            last_measured: Vec::new(),
            com_motion,
            last_com,
            measured_forces,
            events: Vec::new(),
            removals: Vec::new(),
            q_measured: DVector::zeros(0),
            polygon_times: Vec::new(),
            sc: std::sync::Arc::new(sc_owned),
        })
    }

    /// The initial configuration (Pinocchio's q): contacts placed, CoM over the first polygon.
    #[must_use]
    pub fn initial_configuration(&self) -> &DVector<f64> {
        &self.q0
    }

    /// The scenario.
    #[must_use]
    pub fn scenario(&self) -> &Scenario {
        &self.sc
    }

    /// The controller (its tasks, last QP, timing).
    #[must_use]
    pub fn controller(&self) -> &wbc::Controller {
        &self.ctl
    }

    /// Control period (s).
    #[must_use]
    pub fn control_dt(&self) -> f64 {
        self.sc.file.simulation.control_dt
    }

    /// The run's length (s): the settling then every phase.
    #[must_use]
    pub fn duration(&self) -> f64 {
        self.t_end
    }

    /// Start time (s) of each phase, the settling first.
    #[must_use]
    pub fn phase_starts(&self) -> &[f64] {
        &self.phase_starts
    }

    /// Phase labels ("settle", "remove right_foot", ...).
    #[must_use]
    pub fn phase_names(&self) -> &[String] {
        &self.phase_names
    }

    /// Safety distance δ_s of the CoM rows (m).
    #[must_use]
    pub fn delta_s(&self) -> f64 {
        self.ctl.settings().delta_s
    }

    /// Where the controller's state comes from.
    #[must_use]
    pub fn state_source(&self) -> StateSource {
        self.state
    }

    /// Everything that happened so far.
    #[must_use]
    pub fn events(&self) -> &[Event] {
        &self.events
    }

    /// The removals so far and their forces at κ = 1.
    #[must_use]
    pub fn removals(&self) -> &[Removal] {
        &self.removals
    }

    /// The polygon of the contacts `active` for the phase starting now, timed. With
    /// `[controller] polygon_placements = "measured"` every one of them that the surface pushes
    /// back on (2% of m g in the last period) takes its measured placement first.
    fn phase_polygon(&mut self, active: &[bool]) -> Result<ConvexPolygon, ScenarioError> {
        let clock = std::time::Instant::now();
        let measured = self.sc.file.controller.polygon_placements.as_deref() == Some("measured");
        if measured && self.q_measured.len() == self.sc.model.nq {
            let model = &self.sc.model;
            let weight = model.mass() * model.gravity.norm();
            rbd::forward_kinematics(model, &mut self.data, self.q_measured.as_slice())?;
            for (i, fid) in self.frame_of.iter().enumerate() {
                let touching =
                    self.last_measured.get(i).copied().unwrap_or(0.0) >= TOUCHDOWN * weight;
                if active[i] && touching {
                    let pl = rbd::frame_placement(model, &self.data, *fid);
                    self.places[i] = Place {
                        translation: pl.translation,
                        rotation: pl.rotation,
                    };
                }
            }
        }
        let (p, solves, fallbacks) = polygon_of(
            &self.sc,
            &self.places,
            &self.poly_settings,
            active,
            &self.limits,
            self.phase,
        )?;
        self.polygon_times.push(PolygonTime {
            phase: self.phase,
            seconds: clock.elapsed().as_secs_f64(),
            solves,
            fallbacks,
            measured,
        });
        Ok(p)
    }

    /// The phase polygons computed so far, with their times.
    #[must_use]
    pub fn polygon_times(&self) -> &[PolygonTime] {
        &self.polygon_times
    }

    /// The polygon the current phase ends in (m, world xy): the morph's target during a removal
    /// or an addition, the phase's polygon otherwise.
    #[must_use]
    pub fn phase_target(&self) -> &ConvexPolygon {
        &self.current
    }

    /// Takes a press's feed-forward force out of the controller's dynamics, or with `handover`
    /// leaves it to fade out while the contact at its frame is added.
    fn end_press(&mut self, handover: bool) -> Result<(), ScenarioError> {
        let Some(m) = &mut self.motion else {
            return Ok(());
        };
        if m.feedforward > 0.0 {
            if handover {
                let (objective, _) = m.press.unwrap_or_default();
                self.handover = Some((m.frame.clone(), objective * m.feedforward + m.correction));
            } else {
                self.ctl
                    .set_external_force(&m.frame, None)
                    .map_err(|e| ScenarioError::Setup {
                        path: self.sc.path.display().to_string(),
                        message: e.to_string(),
                    })?;
            }
            m.feedforward = 0.0;
        }
        Ok(())
    }

    /// Makes contact `ci` active at time `start`: the polygon morphs to the one with it until
    /// `end`, its force limit rising with κ (m g κ), the frame's task gives way to it.
    fn begin_addition(&mut self, ci: usize, start: f64, end: f64) -> Result<(), ScenarioError> {
        let sc = std::sync::Arc::clone(&self.sc);
        let f = &sc.file;
        let path = sc.path.display().to_string();
        let setup = |message: String| ScenarioError::Setup {
            path: path.clone(),
            message,
        };
        let mut with = self.active.clone();
        with[ci] = true;
        self.limits[ci] = None;
        let target = self.phase_polygon(&with)?;
        let name = f.contacts[ci].name.clone();
        self.ctl
            .set_contact_active(&name, true)
            .map_err(|e| setup(e.to_string()))?;
        // The contact takes its load as the polygon grows (m g κ), not at once.
        self.ctl
            .set_force_limit(&name, Some(wbc::ForceLimit::KappaRising))
            .map_err(|e| setup(e.to_string()))?;
        self.adding = Some(ci);
        self.morph =
            morph::Morph::between(&self.current, &target).map_err(|e| setup(e.to_string()))?;
        let duration = (end - start).max(self.control_dt());
        self.profile =
            Some(kappa_profile(&f.controller, duration).map_err(|e| setup(e.to_string()))?);
        self.morph_start = start;
        self.ctl
            .set_polygon(self.morph.clone(), self.profile, start, None)
            .map_err(|e| setup(e.to_string()))?;
        if self
            .motion
            .as_ref()
            .is_some_and(|m| m.frame == f.contacts[ci].frame)
        {
            self.end_press(true)?;
            self.motion = None;
        }
        // The frame's task (a lift, a swing or an impedance approach) gives way to the contact.
        self.ctl
            .set_frame_target(&f.contacts[ci].frame, None)
            .map_err(|e| setup(e.to_string()))?;
        self.current = target;
        self.active[ci] = true;
        Ok(())
    }

    /// One control period at time `t` (s from the start of the run): the phases that start by
    /// then begin, the controller runs on the measured state (or its own reference, see
    /// [`StateSource`]) and the command comes back. `q` (nq) and `v` (nv) follow Pinocchio's
    /// conventions (module documentation); `forces` holds the contact forces on the robot's
    /// links, (the link's parent joint, force in N in the world frame), several entries of one
    /// link summed.
    ///
    /// # Errors
    /// [`ScenarioError::Stopped`] when the run cannot go on (a state of the wrong size or not
    /// finite, the controller failing); [`ScenarioError::Setup`] or [`ScenarioError::Polygon`]
    /// when a phase cannot start.
    #[allow(clippy::too_many_lines)]
    pub fn step(
        &mut self,
        t: f64,
        q: &DVector<f64>,
        v: &DVector<f64>,
        forces: &[(rbd::JointId, Vector3<f64>)],
    ) -> Result<Output, ScenarioError> {
        let stopped = |message: String| ScenarioError::Stopped { message };
        let sc = std::sync::Arc::clone(&self.sc);
        let model = &sc.model;
        if q.len() != model.nq || v.len() != model.nv {
            return Err(stopped(format!(
                "t = {t} s: the measured state has {} positions and {} velocities, the robot {} and {}",
                q.len(),
                v.len(),
                model.nq,
                model.nv
            )));
        }
        if !t.is_finite()
            || q.iter().chain(v.iter()).any(|x| !x.is_finite())
            || forces.iter().any(|(_, f)| !f.iter().all(|x| x.is_finite()))
        {
            return Err(stopped(format!(
                "t = {t} s: the measured time, state or contact forces are not finite"
            )));
        }
        if self.q_measured.len() == q.len() {
            self.q_measured.copy_from(q);
        } else {
            self.q_measured = q.clone();
        }
        let events_before = self.events.len();
        let f = &sc.file;
        let path = sc.path.display().to_string();
        let weight = model.mass() * model.gravity.norm();
        let setup = |message: String| ScenarioError::Setup {
            path: path.clone(),
            message,
        };
        let measured_state = self.state == StateSource::Measured;
        // Phase changes: a phase starts with the first period after its start time, so the
        // period at the boundary still belongs to the phase that ends there (κ = 1 of a removal).
        while self.phase + 1 < self.phase_starts.len()
            && t > self.phase_starts[self.phase + 1] + 1e-9
        {
            self.phase += 1;
            if let Some((frame, _)) = self.handover.take() {
                self.ctl
                    .set_external_force(&frame, None)
                    .map_err(|e| setup(e.to_string()))?;
            }
            if let Some(ci) = self.adding.take() {
                // The addition is over: its contact's ramp ends (a later morph's κ is not its).
                self.ctl
                    .set_force_limit(&f.contacts[ci].name, None)
                    .map_err(|e| setup(e.to_string()))?;
            }
            let ph = &f.phases[self.phase - 1];
            let start = self.phase_starts[self.phase];
            let ci = ph
                .contact
                .as_ref()
                .and_then(|n| f.contacts.iter().position(|c| &c.name == n));
            match (ph.action.as_str(), ci) {
                ("remove", Some(ci)) => {
                    let mut without = self.active.clone();
                    without[ci] = false;
                    let target = self.phase_polygon(&without)?;
                    let full = morph::Morph::between(&self.current, &target)
                        .map_err(|e| setup(e.to_string()))?;
                    let fraction = ph.fraction.unwrap_or(1.0);
                    self.morph = if fraction < 1.0 {
                        let partial = full.at(fraction).map_err(|e| setup(e.to_string()))?;
                        morph::Morph::between(&self.current, &partial)
                            .map_err(|e| setup(e.to_string()))?
                    } else {
                        full
                    };
                    self.profile = Some(
                        kappa_profile(&f.controller, ph.duration)
                            .map_err(|e| setup(e.to_string()))?,
                    );
                    self.morph_start = start;
                    let name = &f.contacts[ci].name;
                    let drop = (fraction >= 1.0).then_some(name.as_str());
                    self.ctl
                        .set_polygon(self.morph.clone(), self.profile, start, drop)
                        .map_err(|e| setup(e.to_string()))?;
                    let limit = match (ph.force_law, fraction < 1.0) {
                        (true, false) => Some(wbc::ForceLimit::Kappa),
                        (true, true) => Some(wbc::ForceLimit::Fixed(weight * (1.0 - fraction))),
                        (false, _) => None,
                    };
                    self.ctl
                        .set_force_limit(name, limit)
                        .map_err(|e| setup(e.to_string()))?;
                    // The CoM target glides (minimum jerk, over 60% of the self.phase) to the target polygon's
                    // centroid: a step target would jolt the contact forces.
                    let c = centroid(self.morph.target());
                    self.com_motion = Some((
                        self.last_com,
                        Vector3::new(c.x, c.y, self.com0.z),
                        start,
                        0.6 * ph.duration,
                    ));
                    self.removing = (fraction >= 1.0).then_some((ci, false));
                    self.current = self.morph.target().clone();
                    if fraction >= 1.0 {
                        self.active[ci] = false;
                        self.limits[ci] = None;
                    } else if ph.force_law {
                        self.limits[ci] = Some(weight * (1.0 - fraction));
                    }
                }
                ("add", Some(ci)) => {
                    let end = start + ph.duration;
                    let swung = self
                        .motion
                        .as_ref()
                        .is_some_and(|m| m.frame == f.contacts[ci].frame && m.press.is_none());
                    let loaded =
                        self.last_measured.get(ci).copied().unwrap_or(0.0) >= TOUCHDOWN * weight;
                    if swung && !loaded {
                        // A swung foot is lowered until the surface pushes back (on a
                        // compliant surface or under torque control it may end its swing just
                        // above it): only then does the contact enter the QP.
                        self.touchdown = Some((ci, end));
                        self.events.push(Event {
                            t: start,
                            text: format!("{}: lowering until it touches", f.contacts[ci].name),
                        });
                    } else {
                        self.begin_addition(ci, start, end)?;
                    }
                }
                ("lift", Some(ci)) => {
                    let p = &self.places[ci];
                    let from = rbd::spatial::Se3 {
                        rotation: p.rotation,
                        translation: p.translation,
                    };
                    let to = rbd::spatial::Se3 {
                        rotation: p.rotation,
                        translation: p.translation
                            + Vector3::new(0.0, 0.0, ph.height.unwrap_or(0.0)),
                    };
                    self.end_press(false)?;
                    self.motion = Some(FrameMotion {
                        frame: f.contacts[ci].frame.clone(),
                        from,
                        to,
                        apex: 0.0,
                        start,
                        duration: ph.duration,
                        press: None,
                        pressing: false,
                        feedforward: 0.0,
                        correction: Vector3::zeros(),
                        task: None,
                    });
                }
                ("move" | "establish", Some(ci)) => {
                    let frame = f.contacts[ci].frame.clone();
                    let fid = model
                        .frame_id(&frame)
                        .ok_or_else(|| setup(format!("no frame {frame:?}")))?;
                    rbd::forward_kinematics(model, &mut self.data, self.q_ref.as_slice())?;
                    let from = rbd::frame_placement(model, &self.data, fid);
                    let p = &self.places[ci];
                    let normal = p.rotation * Vector3::z();
                    let (to, apex, press) = if ph.action == "move" {
                        (
                            rbd::spatial::Se3 {
                                rotation: p.rotation,
                                translation: p.translation,
                            },
                            ph.height.unwrap_or(0.0),
                            None,
                        )
                    } else {
                        // Approach to `height` above the surface along its normal, then press
                        // with the impedance force task until the measured force is `force`.
                        let above = p.translation + normal * ph.height.unwrap_or(0.0);
                        (
                            rbd::spatial::Se3 {
                                rotation: p.rotation,
                                translation: above,
                            },
                            0.0,
                            Some((normal * ph.force.unwrap_or(0.0), p.translation)),
                        )
                    };
                    self.end_press(false)?;
                    self.motion = Some(FrameMotion {
                        frame,
                        from,
                        to,
                        apex,
                        start,
                        duration: ph.duration,
                        press,
                        pressing: false,
                        feedforward: 0.0,
                        correction: Vector3::zeros(),
                        task: None,
                    });
                }
                _ => {}
            }
            self.events.push(Event {
                t: start,
                text: format!("phase {}: {}", self.phase, self.phase_names[self.phase]),
            });
        }
        if let Some((from, to, start, duration)) = self.com_motion {
            let blend = min_jerk((t - start) / duration);
            self.ctl.set_com_target(Some(from.lerp(&to, blend)));
        }
        // A moving frame follows its minimum-jerk path; an impedance approach then presses.
        let dt = self.control_dt();
        if let (Some((ci, _)), Some(m)) = (self.touchdown, &mut self.motion) {
            // Lowering towards touchdown: the target sinks along the surface's normal, at most
            // TOUCHDOWN_DEPTH below it.
            let normal = self.places[ci].rotation * Vector3::z();
            let below = (self.places[ci].translation - m.to.translation).dot(&normal);
            if below < TOUCHDOWN_DEPTH {
                m.to.translation -= normal * (TOUCHDOWN_SPEED * dt);
            }
        }
        if let Some(m) = &mut self.motion {
            let fraction = if m.press.is_some() { 0.6 } else { 1.0 };
            let s = ((t - m.start) / (m.duration * fraction)).clamp(0.0, 1.0);
            let blend = min_jerk(s);
            let r0 = nalgebra::UnitQuaternion::from_matrix(&m.from.rotation);
            let r1 = nalgebra::UnitQuaternion::from_matrix(&m.to.rotation);
            let rotation = r0.slerp(&r1, blend).to_rotation_matrix().into_inner();
            let translation = m.from.translation.lerp(&m.to.translation, blend)
                + Vector3::new(0.0, 0.0, m.apex * 4.0 * blend * (1.0 - blend));
            let pressing = m.press.is_some() && s >= 1.0;
            let target = rbd::spatial::Se3 {
                rotation,
                translation,
            };
            if pressing && !m.pressing {
                // Once above the surface: the target goes onto it, under force control.
                let (objective, surface) = m.press.unwrap_or_default();
                let task = self
                    .ctl
                    .set_frame_target(
                        &m.frame,
                        Some(rbd::spatial::Se3 {
                            rotation: m.to.rotation,
                            translation: surface,
                        }),
                    )
                    .map_err(|e| setup(e.to_string()))?;
                if let Some(task) = task {
                    self.ctl
                        .set_force_task(
                            task,
                            Some(wbc::ForceTask {
                                objective,
                                kp: 2e-5,
                                kd: 0.0,
                                limit_by_kappa: false,
                                previous_error: Vector3::zeros(),
                            }),
                        )
                        .map_err(|e| setup(e.to_string()))?;
                    m.task = Some(task);
                }
                m.pressing = true;
                self.events.push(Event {
                    t,
                    text: format!("{}: pressing for {:.1} N", m.frame, objective.norm()),
                });
            } else if !m.pressing {
                m.task = self
                    .ctl
                    .set_frame_target(&m.frame, Some(target))
                    .map_err(|e| setup(e.to_string()))?;
            }
        }

        // Measure.
        let com = match rbd::com(model, &mut self.data, q.as_slice()) {
            Ok(c) => c,
            Err(e) => {
                return Err(stopped(format!(
                    "t = {t:.3} s: the measured state is not usable: {e}"
                )));
            }
        };
        let _ = rbd::forward_kinematics(model, &mut self.data, q.as_slice());
        // A link's contact force goes to the contact of that frame placed nearest to the frame
        // (two footholds of one sole never share it).
        let measured: Vec<f64> = self
            .frame_of
            .iter()
            .enumerate()
            .map(|(ci, fid)| {
                let body = model.frames[*fid].parent;
                let pl = rbd::frame_placement(model, &self.data, *fid);
                let gap = |i: usize| (self.places[i].translation - pl.translation).norm();
                let nearest = (0..self.frame_of.len())
                    .filter(|&i| self.frame_of[i] == *fid)
                    .all(|i| gap(ci) <= gap(i));
                if !nearest {
                    return 0.0;
                }
                let n = pl.rotation * Vector3::z();
                forces
                    .iter()
                    .filter(|w| w.0 == body)
                    .map(|w| w.1.dot(&n))
                    .sum()
            })
            .collect();

        if let Some((ci, end)) = self.touchdown {
            if measured[ci] >= TOUCHDOWN * weight || t + 1e-9 >= end - self.control_dt() {
                self.touchdown = None;
                self.events.push(Event {
                    t,
                    text: format!(
                        "{} touched down ({:.1} N): added",
                        f.contacts[ci].name, measured[ci]
                    ),
                });
                self.begin_addition(ci, t, end)?;
            }
        }
        self.last_measured.clone_from(&measured);

        // Forces at the frame tasks' frames (the force task reads its own).
        self.measured_forces.clear();
        if let Some(m) = &self.motion {
            if let (Some(task), Some(fid)) = (m.task, model.frame_id(&m.frame)) {
                let body = model.frames[fid].parent;
                let force = forces.iter().filter(|w| w.0 == body).map(|w| w.1).sum();
                self.measured_forces.push((task, force));
            }
        }
        // Under torque control a press also pushes: the paper's impedance law (eqs. 10-11) moves
        // a servo's target, but a torque-controlled frame task presses only as hard as its
        // stiffness times the target's depth. Once the surface pushes back, the objective is
        // ramped in as a known force on the frame (the torques push with it) and the admittance
        // trims what is left.
        if measured_state {
            if let (Some(m), Some((_, measured))) = (&mut self.motion, self.measured_forces.first())
            {
                let (objective, _) = m.press.unwrap_or_default();
                let norm = objective.norm();
                let touching = norm > 0.0 && measured.dot(&objective) >= PRESS_TOUCH * norm * norm;
                if m.pressing && (m.feedforward > 0.0 || touching) {
                    if m.feedforward >= 1.0 {
                        m.correction += (objective - measured) * (PRESS_GAIN * dt);
                        let push = objective + m.correction;
                        if push.norm() > 2.0 * norm {
                            m.correction = push * (2.0 * norm / push.norm()) - objective;
                        }
                    }
                    m.feedforward = (m.feedforward + dt / PRESS_RAMP).min(1.0);
                    self.ctl
                        .set_external_force(
                            &m.frame,
                            Some(objective * m.feedforward + m.correction),
                        )
                        .map_err(|e| setup(e.to_string()))?;
                }
            }
        }
        if let Some((frame, force)) = &self.handover {
            let kappa = self
                .profile
                .as_ref()
                .map_or(1.0, |p| p.sample(t - self.morph_start)[0]);
            self.ctl
                .set_external_force(frame, Some(force * (1.0 - kappa).clamp(0.0, 1.0)))
                .map_err(|e| setup(e.to_string()))?;
        }

        // Control.
        let blend = f.simulation.reference_feedback;
        if !measured_state && blend > 0.0 {
            blend_towards(model, &mut self.q_ref, &mut self.v_ref, q, v, blend);
        }
        let (qc, vc) = if measured_state {
            (q, v)
        } else {
            (&self.q_ref, &self.v_ref)
        };
        let cmd = match self
            .ctl
            .step(qc.as_slice(), vc.as_slice(), t, &self.measured_forces)
        {
            Ok(c) => c.clone(),
            Err(e) => {
                return Err(stopped(format!(
                    "t = {t:.3} s (phase {}: {}): the controller failed: {e}",
                    self.phase, self.phase_names[self.phase]
                )));
            }
        };
        let kappa = match &self.profile {
            Some(p) => p.sample(t - self.morph_start)[0],
            None => 0.0,
        };
        let poly = self
            .morph
            .at(kappa)
            .unwrap_or_else(|_| self.current.clone());
        let contact_active: Vec<bool> = self.ctl.contacts().iter().map(|(_, a)| *a).collect();
        // The controller's forces along the normals of its own contact frames (at the state it
        // ran on: its reference, or the measured state under torque control).
        let controller_q = if measured_state { q } else { &self.q_ref };
        let _ = rbd::forward_kinematics(model, &mut self.data, controller_q.as_slice());
        let commanded: Vec<f64> = self
            .frame_of
            .iter()
            .enumerate()
            .map(|(i, fid)| {
                let n = rbd::frame_placement(model, &self.data, *fid).rotation * Vector3::z();
                cmd.contact_forces.get(i).map_or(0.0, |fc| fc.dot(&n))
            })
            .collect();
        // κ = 1 of a removal: the forces then.
        if let Some((ci, false)) = self.removing {
            if kappa >= 1.0 - 1e-12 {
                self.removals.push(Removal {
                    contact: f.contacts[ci].name.clone(),
                    t,
                    measured: measured[ci],
                    commanded: commanded[ci],
                    dropped_by_controller: !contact_active[ci],
                });
                self.removing = Some((ci, true));
            }
        }
        if let Some((ci, true)) = self.removing {
            if contact_active[ci]
                && t + 1e-9
                    >= self
                        .phase_starts
                        .get(self.phase + 1)
                        .copied()
                        .unwrap_or(self.t_end)
            {
                // The phase ends with the contact still loaded: drop it (recorded).
                self.ctl
                    .set_contact_active(&f.contacts[ci].name, false)
                    .map_err(|e| setup(e.to_string()))?;
                self.events.push(Event {
                    t,
                    text: format!(
                        "{} kept {:.1} N at the end of its removal: dropped",
                        f.contacts[ci].name, commanded[ci]
                    ),
                });
                self.removing = None;
            } else if !contact_active[ci] {
                self.events.push(Event {
                    t,
                    text: format!("the controller dropped {}", f.contacts[ci].name),
                });
                self.removing = None;
            }
        }
        let com_ref = cmd.com;
        self.last_com = com_ref;
        let sample = Sample {
            t,
            phase: self.phase,
            kappa,
            q: q.as_slice().to_vec(),
            v: v.as_slice().to_vec(),
            q_ref: self.q_ref.as_slice().to_vec(),
            com: [com.x, com.y, com.z],
            com_ref: [com_ref.x, com_ref.y, com_ref.z],
            measured,
            commanded,
            active: contact_active,
            polygon: poly.vertices().iter().map(|p| [p.x, p.y]).collect(),
            depth: poly.depth(&Point2::new(com.x, com.y)),
            depth_ref: poly.depth(&Point2::new(com_ref.x, com_ref.y)),
            slack: cmd.slack,
            com_rows: cmd.com_rows.clone(),
            com_rows_active: cmd.com_rows_active.clone(),
            tau: Vec::new(),
        };
        let fell = ((q[2] - self.base_z0).abs() > 0.25).then(|| {
            format!(
                "t = {t:.3} s: the robot fell (base height {:.3} m, started at {:.3} m)",
                q[2], self.base_z0
            )
        });
        self.q_ref.copy_from(&cmd.q_des);
        self.v_ref.copy_from(&cmd.v_des);
        Ok(Output {
            sample,
            tau: cmd.tau.clone(),
            q_des: self.q_ref.clone(),
            v_des: self.v_ref.clone(),
            events: self.events.len() - events_before,
            fell,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn centroid_of_a_square_is_its_centre() {
        let square = ConvexPolygon::new(vec![
            Point2::new(0.0, 0.0),
            Point2::new(1.0, 0.0),
            Point2::new(1.0, 1.0),
            Point2::new(0.0, 1.0),
        ])
        .unwrap();
        assert!((centroid(&square) - Point2::new(0.5, 0.5)).norm() < 1e-15);
    }

    #[test]
    fn blending_moves_a_fraction_of_the_way_and_keeps_a_unit_quaternion() {
        let p = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../assets/robots/stancekit_humanoid.urdf"
        );
        let model = rbd::Model::from_urdf_file(std::path::Path::new(p), true).unwrap();
        let mut q = model.neutral();
        let mut qm = model.neutral();
        qm[0] = 0.2;
        let r = nalgebra::UnitQuaternion::from_euler_angles(0.0, 0.0, 0.4);
        qm.as_mut_slice()[3..7].copy_from_slice(&[r.i, r.j, r.k, r.w]);
        qm[7] = 1.0;
        let mut v = DVector::zeros(model.nv);
        let vm = DVector::from_element(model.nv, 1.0);
        blend_towards(&model, &mut q, &mut v, &qm, &vm, 0.25);
        assert!(
            (q[0] - 0.05).abs() < 1e-15
                && (q[7] - 0.25).abs() < 1e-15
                && (v[3] - 0.25).abs() < 1e-15
        );
        let got = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            q[6], q[3], q[4], q[5],
        ));
        assert!((nalgebra::Vector4::new(q[3], q[4], q[5], q[6]).norm() - 1.0).abs() < 1e-12);
        assert!(
            (got.angle() - 0.1).abs() < 1e-12,
            "a quarter of the 0.4 rad yaw: {}",
            got.angle()
        );
    }
}
