//! The closed loop: every control period the controller (on its own integrated reference, as
//! for a position-controlled robot like HRP-2) computes q̈, its integrated q goes to the joint
//! servos, and the simulator steps `control_dt / physics_dt` times.

use std::time::Instant;

use geom::{ConvexPolygon, Point2, Point3};
use nalgebra::{DVector, Matrix3, Vector3};

use crate::file::{rpy, v3, Scenario};
use crate::ScenarioError;

/// One control period's record.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// Time (s) from the start of the run.
    pub t: f64,
    /// Index of the phase (0: settling; phase k of the file is k + 1).
    pub phase: usize,
    /// κ of the current morph.
    pub kappa: f64,
    /// Simulated configuration (Pinocchio's q).
    pub q: Vec<f64>,
    /// Simulated velocity (Pinocchio's v).
    pub v: Vec<f64>,
    /// The controller's reference configuration (the servos' targets).
    pub q_ref: Vec<f64>,
    /// Simulated CoM (m, world).
    pub com: [f64; 3],
    /// The controller's CoM (m, world).
    pub com_ref: [f64; 3],
    /// Normal force on each contact measured by the simulator (N), in the file's order.
    pub measured: Vec<f64>,
    /// Normal force of each contact in the controller's solution (N).
    pub commanded: Vec<f64>,
    /// Whether each contact is in the controller's QP.
    pub active: Vec<bool>,
    /// The stability polygon at κ (world xy, counter-clockwise).
    pub polygon: Vec<[f64; 2]>,
    /// Signed distance (m, positive inside) of the simulated CoM to the polygon's edges.
    pub depth: f64,
    /// Signed distance of the controller's CoM.
    pub depth_ref: f64,
    /// Slack of the CoM rows (m/s).
    pub slack: f64,
    /// Joint torques the servos apply (N m), Pinocchio's v layout.
    pub tau: Vec<f64>,
}

/// Something that happened in the run.
#[derive(Debug, Clone, PartialEq)]
pub struct Event {
    /// Time (s).
    pub t: f64,
    /// What.
    pub text: String,
}

/// A contact removal's outcome.
#[derive(Debug, Clone, PartialEq)]
pub struct Removal {
    /// The contact.
    pub contact: String,
    /// Time κ reached 1 (s).
    pub t: f64,
    /// Its normal force measured at κ = 1 (N).
    pub measured: f64,
    /// Its normal force in the controller's solution at κ = 1 (N).
    pub commanded: f64,
    /// Whether the controller dropped the contact by itself (force below 5% of m g at κ = 1).
    pub dropped_by_controller: bool,
}

/// Wall-clock totals (s).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Timing {
    /// The simulator's steps.
    pub physics: f64,
    /// The controller's model kinematics and dynamics.
    pub dynamics: f64,
    /// The rest of the QP's assembly.
    pub assembly: f64,
    /// The QP solves.
    pub qp: f64,
    /// Everything, recording included.
    pub total: f64,
}

/// A finished (or failed) run.
#[derive(Debug, Clone)]
pub struct Run {
    /// Scenario name.
    pub name: String,
    /// Contact names, in the file's order.
    pub contacts: Vec<String>,
    /// Robot mass (kg).
    pub mass: f64,
    /// Gravity (m/s²).
    pub gravity: f64,
    /// Safety distance δ_s of the CoM rows (m).
    pub delta_s: f64,
    /// Control period (s) and physics step (s).
    pub control_dt: f64,
    /// Physics step (s).
    pub physics_dt: f64,
    /// Start time (s) of each phase, the settling first.
    pub phase_starts: Vec<f64>,
    /// Phase labels ("settle", "remove right_foot", ...).
    pub phase_names: Vec<String>,
    /// Records, one per control period.
    pub samples: Vec<Sample>,
    /// Removals and their forces at κ = 1.
    pub removals: Vec<Removal>,
    /// Events.
    pub events: Vec<Event>,
    /// Why the run stopped early, if it did.
    pub failure: Option<String>,
    /// Wall-clock totals.
    pub timing: Timing,
    /// URDF collision shapes the simulator skipped (meshes): (link, file).
    pub skipped_shapes: Vec<(String, String)>,
}

impl Run {
    /// Simulated seconds per wall-clock second.
    #[must_use]
    pub fn real_time_factor(&self) -> f64 {
        self.samples.last().map_or(0.0, |s| s.t) / self.timing.total.max(1e-12)
    }
}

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
    task: Option<wbc::TaskId>,
}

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

/// Runs a scenario to its end, or until the controller fails or the robot falls (recorded in
/// [`Run::failure`]; the samples up to then are kept).
///
/// # Errors
/// [`ScenarioError`] when the run cannot start: no initial posture, a stance without a
/// stability polygon, a set-up the simulator or the controller refuses.
pub fn run(sc: &Scenario) -> Result<Run, ScenarioError> {
    run_observed(sc, &mut |_| {})
}

/// [`run`], calling `observe` with the controller after each of its steps (to read its last QP,
/// its tasks or its timing).
///
/// # Errors
/// As [`run`].
#[allow(clippy::too_many_lines)]
pub fn run_observed(
    sc: &Scenario,
    observe: &mut dyn FnMut(&wbc::Controller),
) -> Result<Run, ScenarioError> {
    let clock = Instant::now();
    let f = &sc.file;
    let path = sc.path.display().to_string();
    let model = &sc.model;
    let mass = model.mass();
    let gravity = model.gravity.norm();
    let weight = mass * gravity;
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
    let mut active: Vec<bool> = f.contacts.iter().map(|c| c.initially_active).collect();

    // Polygons.
    let precision = f.controller.polygon_precision.unwrap_or(1e-3);
    let poly_settings = polygon::Settings {
        precision,
        ..Default::default()
    };
    // Normal-force limits (N) set by partial removals: the later polygons respect them.
    let mut limits: Vec<Option<f64>> = vec![None; f.contacts.len()];
    let polygon_of = |active: &[bool],
                      limits: &[Option<f64>],
                      phase: usize|
     -> Result<ConvexPolygon, ScenarioError> {
        let st = stance(sc, &places, active, limits, mass);
        let p = polygon::compute(&st, &poly_settings)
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
        p.inner().map_err(|e| ScenarioError::Polygon {
            path: path.clone(),
            phase,
            message: format!("the polygon is degenerate: {e}"),
        })
    };
    let mut current = polygon_of(&active, &limits, 0)?;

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
    let q0 =
        crate::initial_configuration(model, &guess, &targets, Some(com_xy)).map_err(|source| {
            ScenarioError::Initial {
                path: path.clone(),
                source,
            }
        })?;

    // Simulator.
    let sim_settings = sim::Settings {
        dt: f.simulation.physics_dt,
        gravity,
        solver_iterations: f.simulation.solver_iterations,
    };
    let mut world = sim::Simulation::new(model, q0.as_slice(), sim_settings)
        .map_err(|e| setup(e.to_string()))?;
    for e in &f.environment {
        let solid = match e.shape.as_str() {
            "box" => sim::Solid::Box {
                half_extents: v3(&e.size.unwrap_or([1.0; 3])) / 2.0,
            },
            "cylinder" => sim::Solid::Cylinder {
                radius: e.radius.unwrap_or(0.0),
                half_length: e.length.unwrap_or(0.0) / 2.0,
            },
            _ => sim::Solid::Sphere {
                radius: e.radius.unwrap_or(0.0),
            },
        };
        world
            .add_solid(solid, v3(&e.position), &rpy(&e.rpy), e.friction)
            .map_err(|err| setup(format!("environment solid {:?}: {err}", e.shape)))?;
    }
    for link in &f.simulation.no_collision {
        if let Some(fr) = model.link(link) {
            world
                .set_body_collisions(model.frames[fr].parent, false)
                .map_err(|e| setup(e.to_string()))?;
        }
    }
    let (kp, kd) = (f.simulation.kp, f.simulation.kd);
    world
        .set_gains(|_| Some(sim::Gains { kp, kd }))
        .map_err(|e| setup(format!("simulation gains: {e}")))?;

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
    let delta_s = settings.delta_s;
    let specs: Vec<wbc::ContactSpec> = f
        .contacts
        .iter()
        .map(|c| wbc::ContactSpec {
            name: c.name.clone(),
            ..wbc::ContactSpec::rectangle(&c.frame, c.size[0], c.size[1], c.friction)
        })
        .collect();
    let mut ctl =
        wbc::Controller::new(model.clone(), settings, specs).map_err(|e| setup(e.to_string()))?;
    for (c, a) in f.contacts.iter().zip(&active) {
        ctl.set_contact_active(&c.name, *a)
            .map_err(|e| setup(e.to_string()))?;
    }
    ctl.set_posture(q0.as_slice())
        .map_err(|e| setup(e.to_string()))?;
    let mut data = rbd::Data::new(model);
    let com0 = rbd::com(model, &mut data, q0.as_slice())?;
    ctl.set_com_target(Some(com0));
    let mut morph = morph::Morph::between(&current, &current).map_err(|e| setup(e.to_string()))?;
    let mut profile: Option<morph::KappaProfile> = None;
    let mut morph_start = 0.0;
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
    // Both ratios are finite and positive: the scenario file was validated.
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let substeps = (f.simulation.control_dt / f.simulation.physics_dt).round() as usize;
    let dt = f.simulation.control_dt;
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let steps = (t_end / dt).round() as usize;
    let frame_of: Vec<rbd::FrameId> = f
        .contacts
        .iter()
        .filter_map(|c| model.frame_id(&c.frame))
        .collect();
    let base_z0 = q0[2];

    let mut run = Run {
        name: f.name.clone(),
        contacts: f.contacts.iter().map(|c| c.name.clone()).collect(),
        mass,
        gravity,
        delta_s,
        control_dt: dt,
        physics_dt: f.simulation.physics_dt,
        phase_starts: phase_starts.clone(),
        phase_names,
        samples: Vec::with_capacity(steps + 1),
        removals: Vec::new(),
        events: Vec::new(),
        failure: None,
        timing: Timing::default(),
        skipped_shapes: world.skipped_shapes().to_vec(),
    };
    let (mut q_ref, mut v_ref) = (q0.clone(), DVector::zeros(model.nv));
    let mut ff = DVector::zeros(model.nv);
    let measured_state = f.simulation.state == "measured";
    let mut phase = 0usize;
    let mut removing: Option<(usize, bool)> = None; // (contact, kappa-1 recorded)
    let mut motion: Option<FrameMotion> = None;
    let mut com_motion: Option<(Vector3<f64>, Vector3<f64>, f64, f64)> = None;
    let mut last_com = com0;
    let mut measured_forces: Vec<(wbc::TaskId, Vector3<f64>)> = Vec::with_capacity(1);
    for k in 0..=steps {
        #[allow(clippy::cast_precision_loss)]
        let t = k as f64 * dt;
        // Phase changes: a phase starts with the first period after its start time, so the
        // period at the boundary still belongs to the phase that ends there (κ = 1 of a removal).
        while phase + 1 < phase_starts.len() && t > phase_starts[phase + 1] + 1e-9 {
            phase += 1;
            let ph = &f.phases[phase - 1];
            let start = phase_starts[phase];
            let ci = ph
                .contact
                .as_ref()
                .and_then(|n| f.contacts.iter().position(|c| &c.name == n));
            match (ph.action.as_str(), ci) {
                ("remove", Some(ci)) => {
                    let mut without = active.clone();
                    without[ci] = false;
                    let target = polygon_of(&without, &limits, phase)?;
                    let full = morph::Morph::between(&current, &target)
                        .map_err(|e| setup(e.to_string()))?;
                    let fraction = ph.fraction.unwrap_or(1.0);
                    morph = if fraction < 1.0 {
                        let partial = full.at(fraction).map_err(|e| setup(e.to_string()))?;
                        morph::Morph::between(&current, &partial)
                            .map_err(|e| setup(e.to_string()))?
                    } else {
                        full
                    };
                    profile = Some(
                        morph::KappaProfile::linear(ph.duration)
                            .map_err(|e| setup(e.to_string()))?,
                    );
                    morph_start = start;
                    let name = &f.contacts[ci].name;
                    let drop = (fraction >= 1.0).then_some(name.as_str());
                    ctl.set_polygon(morph.clone(), profile, start, drop)
                        .map_err(|e| setup(e.to_string()))?;
                    let limit = match (ph.force_law, fraction < 1.0) {
                        (true, false) => Some(wbc::ForceLimit::Kappa),
                        (true, true) => Some(wbc::ForceLimit::Fixed(weight * (1.0 - fraction))),
                        (false, _) => None,
                    };
                    ctl.set_force_limit(name, limit)
                        .map_err(|e| setup(e.to_string()))?;
                    // The CoM target glides (minimum jerk, over 60% of the phase) to the target polygon's
                    // centroid: a step target would jolt the contact forces.
                    let c = centroid(morph.target());
                    com_motion = Some((
                        last_com,
                        Vector3::new(c.x, c.y, com0.z),
                        start,
                        0.6 * ph.duration,
                    ));
                    removing = (fraction >= 1.0).then_some((ci, false));
                    current = morph.target().clone();
                    if fraction >= 1.0 {
                        active[ci] = false;
                        limits[ci] = None;
                    } else if ph.force_law {
                        limits[ci] = Some(weight * (1.0 - fraction));
                    }
                }
                ("add", Some(ci)) => {
                    let mut with = active.clone();
                    with[ci] = true;
                    limits[ci] = None;
                    let target = polygon_of(&with, &limits, phase)?;
                    let name = f.contacts[ci].name.clone();
                    ctl.set_contact_active(&name, true)
                        .map_err(|e| setup(e.to_string()))?;
                    ctl.set_force_limit(&name, None)
                        .map_err(|e| setup(e.to_string()))?;
                    morph = morph::Morph::between(&current, &target)
                        .map_err(|e| setup(e.to_string()))?;
                    profile = Some(
                        morph::KappaProfile::linear(ph.duration)
                            .map_err(|e| setup(e.to_string()))?,
                    );
                    morph_start = start;
                    ctl.set_polygon(morph.clone(), profile, start, None)
                        .map_err(|e| setup(e.to_string()))?;
                    if motion
                        .as_ref()
                        .is_some_and(|m| m.frame == f.contacts[ci].frame)
                    {
                        motion = None;
                    }
                    // The frame's task (a lift, a swing or an impedance approach) gives way to the contact.
                    ctl.set_frame_target(&f.contacts[ci].frame, None)
                        .map_err(|e| setup(e.to_string()))?;
                    current = target;
                    active[ci] = true;
                }
                ("lift", Some(ci)) => {
                    let p = &places[ci];
                    let from = rbd::spatial::Se3 {
                        rotation: p.rotation,
                        translation: p.translation,
                    };
                    let to = rbd::spatial::Se3 {
                        rotation: p.rotation,
                        translation: p.translation
                            + Vector3::new(0.0, 0.0, ph.height.unwrap_or(0.0)),
                    };
                    motion = Some(FrameMotion {
                        frame: f.contacts[ci].frame.clone(),
                        from,
                        to,
                        apex: 0.0,
                        start,
                        duration: ph.duration,
                        press: None,
                        pressing: false,
                        task: None,
                    });
                }
                ("move" | "establish", Some(ci)) => {
                    let frame = f.contacts[ci].frame.clone();
                    let fid = model
                        .frame_id(&frame)
                        .ok_or_else(|| setup(format!("no frame {frame:?}")))?;
                    rbd::forward_kinematics(model, &mut data, q_ref.as_slice())?;
                    let from = rbd::frame_placement(model, &data, fid);
                    let p = &places[ci];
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
                    motion = Some(FrameMotion {
                        frame,
                        from,
                        to,
                        apex,
                        start,
                        duration: ph.duration,
                        press,
                        pressing: false,
                        task: None,
                    });
                }
                _ => {}
            }
            run.events.push(Event {
                t: start,
                text: format!("phase {}: {}", phase, run.phase_names[phase]),
            });
        }
        if let Some((from, to, start, duration)) = com_motion {
            let blend = min_jerk((t - start) / duration);
            ctl.set_com_target(Some(from.lerp(&to, blend)));
        }
        // A moving frame follows its minimum-jerk path; an impedance approach then presses.
        if let Some(m) = &mut motion {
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
                let task = ctl
                    .set_frame_target(
                        &m.frame,
                        Some(rbd::spatial::Se3 {
                            rotation: m.to.rotation,
                            translation: surface,
                        }),
                    )
                    .map_err(|e| setup(e.to_string()))?;
                if let Some(task) = task {
                    ctl.set_force_task(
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
                run.events.push(Event {
                    t,
                    text: format!("{}: pressing for {:.1} N", m.frame, objective.norm()),
                });
            } else if !m.pressing {
                m.task = ctl
                    .set_frame_target(&m.frame, Some(target))
                    .map_err(|e| setup(e.to_string()))?;
            }
        }

        // Measure.
        let (q, v) = world.state();
        let com = match rbd::com(model, &mut data, q.as_slice()) {
            Ok(c) => c,
            Err(e) => {
                run.failure = Some(format!(
                    "t = {t:.3} s: the simulated state is not usable: {e}"
                ));
                break;
            }
        };
        let _ = rbd::forward_kinematics(model, &mut data, q.as_slice());
        let wrenches = world.contact_wrenches();
        // A link's contact force goes to the contact of that frame placed nearest to the frame
        // (two footholds of one sole never share it).
        let measured: Vec<f64> = frame_of
            .iter()
            .enumerate()
            .map(|(ci, fid)| {
                let body = sim::Body::Link(model.frames[*fid].parent);
                let pl = rbd::frame_placement(model, &data, *fid);
                let gap = |i: usize| (places[i].translation - pl.translation).norm();
                let nearest = (0..frame_of.len())
                    .filter(|&i| frame_of[i] == *fid)
                    .all(|i| gap(ci) <= gap(i));
                if !nearest {
                    return 0.0;
                }
                let n = pl.rotation * Vector3::z();
                wrenches
                    .iter()
                    .filter(|w| w.body == body)
                    .map(|w| w.force.dot(&n))
                    .sum()
            })
            .collect();

        // Forces at the frame tasks' frames (the force task reads its own).
        measured_forces.clear();
        if let Some(m) = &motion {
            if let (Some(task), Some(fid)) = (m.task, model.frame_id(&m.frame)) {
                let body = sim::Body::Link(model.frames[fid].parent);
                let force = wrenches
                    .iter()
                    .filter(|w| w.body == body)
                    .map(|w| w.force)
                    .sum();
                measured_forces.push((task, force));
            }
        }

        // Control.
        let blend = f.simulation.reference_feedback;
        if !measured_state && blend > 0.0 {
            blend_towards(model, &mut q_ref, &mut v_ref, &q, &v, blend);
        }
        let (qc, vc) = if measured_state {
            (&q, &v)
        } else {
            (&q_ref, &v_ref)
        };
        let cmd = match ctl.step(qc.as_slice(), vc.as_slice(), t, &measured_forces) {
            Ok(c) => c.clone(),
            Err(e) => {
                run.failure = Some(format!(
                    "t = {t:.3} s (phase {}: {}): the controller failed: {e}",
                    phase, run.phase_names[phase]
                ));
                break;
            }
        };
        observe(&ctl);
        let step_timing = ctl.last_timing();
        run.timing.dynamics += step_timing.dynamics;
        run.timing.assembly += step_timing.assembly;
        run.timing.qp += step_timing.qp;
        let kappa = match &profile {
            Some(p) => p.sample(t - morph_start)[0],
            None => 0.0,
        };
        let poly = morph.at(kappa).unwrap_or_else(|_| current.clone());
        let contact_active: Vec<bool> = ctl.contacts().iter().map(|(_, a)| *a).collect();
        // The controller's forces along the normals of its own (reference) contact frames.
        let _ = rbd::forward_kinematics(model, &mut data, q_ref.as_slice());
        let commanded: Vec<f64> = frame_of
            .iter()
            .enumerate()
            .map(|(i, fid)| {
                let n = rbd::frame_placement(model, &data, *fid).rotation * Vector3::z();
                cmd.contact_forces.get(i).map_or(0.0, |fc| fc.dot(&n))
            })
            .collect();
        // κ = 1 of a removal: the forces then.
        if let Some((ci, false)) = removing {
            if kappa >= 1.0 - 1e-12 {
                run.removals.push(Removal {
                    contact: f.contacts[ci].name.clone(),
                    t,
                    measured: measured[ci],
                    commanded: commanded[ci],
                    dropped_by_controller: !contact_active[ci],
                });
                removing = Some((ci, true));
            }
        }
        if let Some((ci, true)) = removing {
            if contact_active[ci]
                && t + 1e-9 >= phase_starts.get(phase + 1).copied().unwrap_or(t_end)
            {
                // The phase ends with the contact still loaded: drop it (recorded).
                ctl.set_contact_active(&f.contacts[ci].name, false)
                    .map_err(|e| setup(e.to_string()))?;
                run.events.push(Event {
                    t,
                    text: format!(
                        "{} kept {:.1} N at the end of its removal: dropped",
                        f.contacts[ci].name, commanded[ci]
                    ),
                });
                removing = None;
            } else if !contact_active[ci] {
                run.events.push(Event {
                    t,
                    text: format!("the controller dropped {}", f.contacts[ci].name),
                });
                removing = None;
            }
        }
        let com_ref = cmd.com;
        last_com = com_ref;
        let tau = world.motor_torques();
        run.samples.push(Sample {
            t,
            phase,
            kappa,
            q: q.as_slice().to_vec(),
            v: v.as_slice().to_vec(),
            q_ref: q_ref.as_slice().to_vec(),
            com: [com.x, com.y, com.z],
            com_ref: [com_ref.x, com_ref.y, com_ref.z],
            measured,
            commanded,
            active: contact_active,
            polygon: poly.vertices().iter().map(|p| [p.x, p.y]).collect(),
            depth: poly.depth(&Point2::new(com.x, com.y)),
            depth_ref: poly.depth(&Point2::new(com_ref.x, com_ref.y)),
            slack: cmd.slack,
            tau: tau.as_slice().to_vec(),
        });
        if (q[2] - base_z0).abs() > 0.25 {
            run.failure = Some(format!(
                "t = {t:.3} s: the robot fell (base height {:.3} m, started at {base_z0:.3} m)",
                q[2]
            ));
            break;
        }
        if k == steps {
            break;
        }
        q_ref.copy_from(&cmd.q_des);
        v_ref.copy_from(&cmd.v_des);
        if f.simulation.feedforward {
            ff.copy_from(&cmd.tau);
        }
        if let Err(e) =
            world.set_targets_with_torque(q_ref.as_slice(), v_ref.as_slice(), ff.as_slice())
        {
            run.failure = Some(format!("t = {t:.3} s: {e}"));
            break;
        }
        let physics = Instant::now();
        for _ in 0..substeps {
            world.step();
        }
        run.timing.physics += physics.elapsed().as_secs_f64();
    }
    run.timing.total = clock.elapsed().as_secs_f64();
    Ok(run)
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
