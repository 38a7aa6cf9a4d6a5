//! The closed loop on the project's own rapier simulation, one plant behind [`crate::Runner`]:
//! every control period the simulator's state and contact forces go to the runner, its command
//! to the joint servos (targets q_des, v_des and the feed-forward τ), and the simulator steps
//! `control_dt / physics_dt` times.

use std::time::Instant;

use nalgebra::DVector;

use crate::file::{rpy, v3, Scenario};
use crate::{Runner, ScenarioError};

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
    /// Edges of `polygon` (edge e from vertex e to e + 1) that had a CoM row in the controller.
    pub com_rows: Vec<usize>,
    /// Of those, the rows active at the controller's solution.
    pub com_rows_active: Vec<usize>,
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
    /// The phase polygons computed during the run, each inside the control period its phase
    /// started in (wall-clock, not logged: logs stay byte-deterministic).
    pub polygon_times: Vec<crate::PolygonTime>,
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
pub fn run_observed(
    sc: &Scenario,
    observe: &mut dyn FnMut(&wbc::Controller),
) -> Result<Run, ScenarioError> {
    run_until(sc, observe, &|| false)
}

/// [`run_observed`] that also stops when `stop` says so (checked every control period, for a
/// Ctrl-C): the run then ends as a failed one, "interrupted", with every period so far, so its
/// log can still be written.
///
/// # Errors
/// As [`run`].
pub fn run_until(
    sc: &Scenario,
    observe: &mut dyn FnMut(&wbc::Controller),
    stop: &dyn Fn() -> bool,
) -> Result<Run, ScenarioError> {
    run_streaming(sc, observe, stop, &mut |_, _| {})
}

/// [`run_until`] that also calls `period` after each control period with the run so far (its
/// last sample is that period's) and the runner (its events, the polygon the phase ends in):
/// what a live view sends.
///
/// # Errors
/// As [`run`].
pub fn run_streaming(
    sc: &Scenario,
    observe: &mut dyn FnMut(&wbc::Controller),
    stop: &dyn Fn() -> bool,
    period: &mut dyn FnMut(&Run, &Runner),
) -> Result<Run, ScenarioError> {
    let clock = Instant::now();
    let mut runner = Runner::new(sc.clone())?;
    let q0 = runner.initial_configuration().clone();
    let f = &sc.file;
    let path = sc.path.display().to_string();
    let model = &sc.model;
    let gravity = model.gravity.norm();
    let setup = |message: String| ScenarioError::Setup {
        path: path.clone(),
        message,
    };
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
    let torque = f.simulation.control == "torque";
    let (kp, kd) = if torque {
        (0.0, 0.0)
    } else {
        (f.simulation.kp, f.simulation.kd)
    };
    world
        .set_gains(|_| Some(sim::Gains { kp, kd }))
        .map_err(|e| setup(format!("simulation gains: {e}")))?;

    // Both ratios are finite and positive: the scenario file was validated.
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let substeps = (f.simulation.control_dt / f.simulation.physics_dt).round() as usize;
    let dt = f.simulation.control_dt;
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let steps = (runner.duration() / dt).round() as usize;
    let mut run = Run {
        name: f.name.clone(),
        contacts: f.contacts.iter().map(|c| c.name.clone()).collect(),
        mass: model.mass(),
        gravity,
        delta_s: runner.delta_s(),
        control_dt: dt,
        physics_dt: f.simulation.physics_dt,
        phase_starts: runner.phase_starts().to_vec(),
        phase_names: runner.phase_names().to_vec(),
        // Grown as the run goes (a long run's records are not reserved up front).
        samples: Vec::with_capacity((steps + 1).min(1 << 16)),
        removals: Vec::new(),
        events: Vec::new(),
        failure: None,
        timing: Timing::default(),
        polygon_times: Vec::new(),
        skipped_shapes: world.skipped_shapes().to_vec(),
    };
    let mut ff = DVector::zeros(model.nv);
    let mut forces = Vec::new();
    for k in 0..=steps {
        #[allow(clippy::cast_precision_loss)]
        let t = k as f64 * dt;
        if stop() {
            run.failure = Some(format!("t = {t:.3} s: interrupted"));
            break;
        }
        let (q, v) = world.state();
        forces.clear();
        forces.extend(
            world
                .contact_wrenches()
                .iter()
                .filter_map(|w| match w.body {
                    sim::Body::Link(j) => Some((j, w.force)),
                    sim::Body::Free(_) => None,
                }),
        );
        let out = match runner.step(t, &q, &v, &forces) {
            Ok(out) => out,
            Err(ScenarioError::Stopped { message }) => {
                run.failure = Some(message);
                break;
            }
            Err(e) => return Err(e),
        };
        observe(runner.controller());
        let step_timing = runner.controller().last_timing();
        run.timing.dynamics += step_timing.dynamics;
        run.timing.assembly += step_timing.assembly;
        run.timing.qp += step_timing.qp;
        let mut sample = out.sample;
        sample.tau = world.motor_torques().as_slice().to_vec();
        run.samples.push(sample);
        period(&run, &runner);
        if let Some(fell) = out.fell {
            run.failure = Some(fell);
            break;
        }
        if k == steps {
            break;
        }
        if torque || f.simulation.feedforward {
            ff.copy_from(&out.tau);
        }
        if let Err(e) =
            world.set_targets_with_torque(out.q_des.as_slice(), out.v_des.as_slice(), ff.as_slice())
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
    run.events = runner.events().to_vec();
    run.removals = runner.removals().to_vec();
    run.polygon_times = runner.polygon_times().to_vec();
    run.timing.total = clock.elapsed().as_secs_f64();
    Ok(run)
}
