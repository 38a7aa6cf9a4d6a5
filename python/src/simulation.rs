//! `Simulation`: the rapier simulator of `stancekit-sim` (a URDF robot with PD servos, fixed
//! solids), steppable from Python with the controller or the user's own commands; `simulate`
//! runs a scenario file in closed loop (`stancekit simulate`).

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{finite, vector, vector_out};
use crate::errors;
use crate::robot::PyRobot;

fn sim_error(e: sim::SimError) -> PyErr {
    match e {
        sim::SimError::Dynamics(r) => errors::rbd(r),
        other => errors::input(other),
    }
}

/// A simulated world: the robot (from a `Robot`) at configuration `q0`, nothing around it until
/// solids are added. Units SI, world z up, gravity along -z; q and v as Pinocchio.
#[pyclass(module = "stancekit", name = "Simulation", unsendable)]
pub(crate) struct PySimulation {
    model: rbd::Model,
    inner: sim::Simulation,
}

fn rotation(rpy: Option<Vec<f64>>) -> nalgebra::Matrix3<f64> {
    let r = rpy.unwrap_or_else(|| vec![0.0; 3]);
    nalgebra::Rotation3::from_euler_angles(r[0], r[1], r[2]).into_inner()
}

#[pymethods]
impl PySimulation {
    /// Parameters
    /// ----------
    /// robot : Robot
    ///     The robot (a floating base for a free-standing robot).
    /// q0 : array_like, shape (nq,)
    ///     Initial configuration.
    /// dt : float, default 0.002
    ///     Physics step (s).
    /// gravity : float, default 9.81
    ///     Gravity along -z (m/s^2).
    /// solver_iterations : int, default 4
    ///     rapier's substeps per step.
    #[new]
    #[pyo3(signature = (robot, q0, dt = 0.002, gravity = 9.81, solver_iterations = 4))]
    fn new(
        robot: &PyRobot,
        q0: &Bound<'_, PyAny>,
        dt: f64,
        gravity: f64,
        solver_iterations: i64,
    ) -> PyResult<Self> {
        crate::errors::guard(|| {
            let q0 = vector(q0, "q0", robot.model.nq)?;
            let settings = sim::Settings {
                dt: finite(dt, "dt")?,
                gravity: finite(gravity, "gravity")?,
                solver_iterations: crate::convert::count(solver_iterations, "solver_iterations")?,
            };
            let inner = sim::Simulation::new(&robot.model, &q0, settings).map_err(sim_error)?;
            Ok(Self {
                model: robot.model.clone(),
                inner,
            })
        })
    }

    /// Adds a fixed box of edge lengths `size` (m) centred at `position` (m, world), turned by
    /// roll pitch yaw `rpy` (rad), with Coulomb friction `friction`.
    #[pyo3(signature = (position, size, rpy = None, friction = 0.8))]
    fn add_box(
        &mut self,
        position: &Bound<'_, PyAny>,
        size: &Bound<'_, PyAny>,
        rpy: Option<&Bound<'_, PyAny>>,
        friction: f64,
    ) -> PyResult<()> {
        crate::errors::guard(|| {
            let p = vector(position, "position", 3)?;
            let s = vector(size, "size", 3)?;
            let r = rpy.map(|r| vector(r, "rpy", 3)).transpose()?;
            let half = nalgebra::Vector3::new(s[0], s[1], s[2]) / 2.0;
            self.inner
                .add_solid(
                    sim::Solid::Box { half_extents: half },
                    nalgebra::Vector3::new(p[0], p[1], p[2]),
                    &rotation(r),
                    friction,
                )
                .map_err(sim_error)
        })
    }

    /// Adds a fixed cylinder (axis z of its frame) of `radius` and `length` (m).
    #[pyo3(signature = (position, radius, length, rpy = None, friction = 0.8))]
    fn add_cylinder(
        &mut self,
        position: &Bound<'_, PyAny>,
        radius: f64,
        length: f64,
        rpy: Option<&Bound<'_, PyAny>>,
        friction: f64,
    ) -> PyResult<()> {
        crate::errors::guard(|| {
            let p = vector(position, "position", 3)?;
            let r = rpy.map(|r| vector(r, "rpy", 3)).transpose()?;
            self.inner
                .add_solid(
                    sim::Solid::Cylinder {
                        radius,
                        half_length: length / 2.0,
                    },
                    nalgebra::Vector3::new(p[0], p[1], p[2]),
                    &rotation(r),
                    friction,
                )
                .map_err(sim_error)
        })
    }

    /// PD servos on every actuated joint: stiffness `kp` (N m/rad) and damping `kd` (N m s/rad),
    /// clamped to the URDF's effort limits; `joints` limits them to the named joints (the others
    /// become passive).
    #[pyo3(signature = (kp, kd, joints = None))]
    fn set_gains(&mut self, kp: f64, kd: f64, joints: Option<Vec<String>>) -> PyResult<()> {
        crate::errors::guard(|| {
            let (kp, kd) = (finite(kp, "kp")?, finite(kd, "kd")?);
            let chosen: Option<Vec<rbd::JointId>> = match joints {
                Some(names) => Some(
                    names
                        .iter()
                        .map(|n| {
                            self.model.joint_id(n).ok_or_else(|| {
                                errors::InputError::new_err(format!(
                                    "joint {n:?}: the robot has no joint of that name"
                                ))
                            })
                        })
                        .collect::<PyResult<_>>()?,
                ),
                None => None,
            };
            self.inner
                .set_gains(|j| {
                    chosen
                        .as_ref()
                        .is_none_or(|c| c.contains(&j))
                        .then_some(sim::Gains { kp, kd })
                })
                .map_err(sim_error)
        })
    }

    /// The servos' targets: configuration `q` (nq), velocity `v` (nv) and an optional
    /// feed-forward torque `tau` (nv, N m) added to the PD torque (a Controller's `Command`
    /// gives all three: `q_des`, `v_des`, `tau`).
    #[pyo3(signature = (q, v = None, tau = None))]
    fn set_targets(
        &mut self,
        q: &Bound<'_, PyAny>,
        v: Option<&Bound<'_, PyAny>>,
        tau: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        crate::errors::guard(|| {
            let q = vector(q, "q", self.model.nq)?;
            let v = v
                .map(|v| vector(v, "v", self.model.nv))
                .transpose()?
                .unwrap_or_else(|| vec![0.0; self.model.nv]);
            let tau = tau
                .map(|t| vector(t, "tau", self.model.nv))
                .transpose()?
                .unwrap_or_else(|| vec![0.0; self.model.nv]);
            self.inner
                .set_targets_with_torque(&q, &v, &tau)
                .map_err(sim_error)
        })
    }

    /// Turns a link's collision shapes on or off.
    fn set_link_collisions(&mut self, link: &str, enabled: bool) -> PyResult<()> {
        crate::errors::guard(|| {
            let frame = self.model.link(link).ok_or_else(|| {
                errors::InputError::new_err(format!(
                    "link {link:?}: the robot has no link of that name"
                ))
            })?;
            self.inner
                .set_body_collisions(self.model.frames[frame].parent, enabled)
                .map_err(sim_error)
        })
    }

    /// Advances `steps` physics steps. Releases nothing: the world is not shared. Ctrl-C
    /// (any Python signal handler that raises) stops it between steps.
    #[pyo3(signature = (steps = 1))]
    fn step(&mut self, py: Python<'_>, steps: i64) -> PyResult<()> {
        crate::errors::guard(|| {
            let steps = crate::convert::count(steps, "steps")?;
            for k in 0..steps {
                if k % 256 == 255 {
                    py.check_signals()?;
                }
                self.inner.step();
            }
            Ok(())
        })
    }

    /// Simulated time (s).
    #[getter]
    fn time(&self) -> f64 {
        self.inner.time()
    }

    /// The robot's state (q, v) in Pinocchio's conventions: q (nq,) = [base position (m,
    /// world), base quaternion x y z w, joint positions]; v (nv,) = [base linear and angular
    /// velocity in the base frame, joint velocities].
    fn state<'py>(
        &self,
        py: Python<'py>,
    ) -> (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>) {
        let (q, v) = self.inner.state();
        (vector_out(py, q.as_slice()), vector_out(py, v.as_slice()))
    }

    /// The servos' torques at the current state (N m), shape (nv,).
    fn motor_torques<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector_out(py, self.inner.motor_torques().as_slice())
    }

    /// Contact wrenches the environment applies to each touching link this step: a dict from the
    /// joint name moving the link to (force (3,) N, torque (3,) N m about that joint's frame
    /// origin), world axes.
    fn contact_wrenches<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        crate::errors::guard(|| {
            let d = PyDict::new(py);
            for w in self.inner.contact_wrenches() {
                let name = match w.body {
                    sim::Body::Link(j) => self.model.joints[j].name.clone(),
                    sim::Body::Free(b) => format!("{b:?}"),
                };
                d.set_item(
                    name,
                    (
                        vector_out(py, w.force.as_slice()),
                        vector_out(py, w.torque.as_slice()),
                    ),
                )?;
            }
            Ok(d)
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "Simulation(robot={:?}, t={:.3} s)",
            self.model.name,
            self.inner.time()
        )
    }
}

/// The record of a closed-loop run (`simulate`): arrays over the control periods.
#[pyclass(module = "stancekit", name = "SimulationRun", frozen, get_all)]
pub(crate) struct PySimulationRun {
    /// Scenario name.
    name: String,
    /// Contact names.
    contacts: Vec<String>,
    /// Times (s), shape (T,).
    t: Py<PyArray1<f64>>,
    /// kappa, shape (T,).
    kappa: Py<PyArray1<f64>>,
    /// Phase index per period (0: settling), shape (T,).
    phase: Vec<usize>,
    /// Phase names.
    phase_names: Vec<String>,
    /// Simulated CoM (m, world), shape (T, 3).
    com: Py<PyArray2<f64>>,
    /// Simulated configurations, shape (T, nq).
    q: Py<PyArray2<f64>>,
    /// Measured normal force per contact (N), shape (T, C).
    measured: Py<PyArray2<f64>>,
    /// The controller's normal force per contact (N), shape (T, C).
    commanded: Py<PyArray2<f64>>,
    /// Signed distance of the simulated CoM to the polygon at kappa (m), shape (T,).
    depth: Py<PyArray1<f64>>,
    /// Slack of the CoM rows (m/s), shape (T,).
    slack: Py<PyArray1<f64>>,
    /// Removals: list of dicts (contact, t, measured, commanded, dropped_by_controller).
    removals: Vec<(String, f64, f64, f64, bool)>,
    /// Why the run stopped early, or None.
    failure: Option<String>,
    /// Wall-clock seconds: physics, dynamics, assembly, qp, total.
    timing: (f64, f64, f64, f64, f64),
    /// Simulated seconds per wall-clock second.
    real_time_factor: f64,
}

fn rows(py: Python<'_>, data: Vec<Vec<f64>>, width: usize) -> Py<PyArray2<f64>> {
    let n = data.len();
    let flat: Vec<f64> = data.into_iter().flatten().collect();
    Array2::from_shape_vec((n, width), flat)
        .unwrap_or_else(|_| Array2::zeros((0, width)))
        .into_pyarray(py)
        .unbind()
}

/// Runs a scenario file in closed loop (the controller driving the simulated robot through its
/// phases), writes the MCAP log to `output` (and the Fig. 10 / Fig. 6 SVG to `plot`) when given,
/// and returns the record. Releases the GIL while it runs.
///
/// The log (``log_encoding="protobuf"``, the default) holds Foxglove's messages with Foxglove's
/// schemas (``/tf`` link frames, ``/view/*`` scenes: robot, environment, forces, CoM, polygon) and
/// the project's own ``stancekit.*`` messages with their protobuf schema, every number that
/// changes between periods rounded to a multiple of 2**-16 of its SI unit (15 µm, 15 µrad,
/// 15 µN; joint velocities to 2**-12, joint efforts to 2**-10) so that it compresses; ``"protobuf-exact"`` keeps every digit; ``"json"`` writes the
/// JSON log of format version 1 instead (every digit). SI units, world frame z up; q and v in Pinocchio's
/// conventions (q = [position, quaternion x y z w, joints], v = [base linear and angular velocity
/// in the base frame, joint velocities]).
///
/// ``progress``, when given, is called with the simulated time (s) every 20 control periods (an
/// exception it raises stops the run like Ctrl-C). Ctrl-C stops the run at the next such point,
/// still writes the log and the plot of what ran ("interrupted"), then raises KeyboardInterrupt.
///
/// Raises
/// ------
/// InputError
///     For a bad scenario file (naming the file, line and field), a set-up that cannot start, or
///     an unknown ``log_encoding``.
/// KeyboardInterrupt
///     On Ctrl-C, after the log of the run so far is written.
#[pyfunction]
#[pyo3(signature = (scenario, output = None, plot = None, log_encoding = "protobuf", progress = None))]
pub(crate) fn simulate(
    py: Python<'_>,
    scenario: std::path::PathBuf,
    output: Option<std::path::PathBuf>,
    plot: Option<std::path::PathBuf>,
    log_encoding: &str,
    progress: Option<Py<PyAny>>,
) -> PyResult<PySimulationRun> {
    crate::errors::guard(|| {
        let interrupted: std::sync::OnceLock<PyErr> = std::sync::OnceLock::new();
        let progress = progress.as_ref();
        let encoding = match log_encoding {
            "protobuf" => scenario::LogEncoding::Protobuf,
            "protobuf-exact" => scenario::LogEncoding::ProtobufExact,
            "json" => scenario::LogEncoding::Json,
            other => {
                return Err(crate::errors::InputError::new_err(format!(
                "log_encoding: {other:?} is not one of \"protobuf\", \"protobuf-exact\", \"json\""
            )))
            }
        };
        let (sc, run) = py
            .detach(|| -> Result<_, String> {
                let sc = scenario::Scenario::read(&scenario).map_err(|e| e.to_string())?;
                // Outputs that are inputs, links or devices are refused before the run.
                let inputs = [scenario.as_path(), sc.robot.0.as_path()];
                if let Some(out) = &output {
                    files::prepare_output(out, &inputs, &[]).map_err(|e| e.to_string())?;
                }
                if let Some(svg) = &plot {
                    let others: Vec<&std::path::Path> =
                        output.iter().map(std::path::PathBuf::as_path).collect();
                    files::prepare_output(svg, &inputs, &others).map_err(|e| e.to_string())?;
                }
                // Every 20 control periods: Python's signals (Ctrl-C stops the run at the next
                // period; the log is still written, as the command line does, then
                // KeyboardInterrupt is raised) and the progress callback.
                let periods = std::cell::Cell::new(0usize);
                let dt = sc.file.simulation.control_dt;
                let run =
                    scenario::run_until(&sc, &mut |_| periods.set(periods.get() + 1), &|| {
                        let k = periods.get();
                        if k % 20 != 0 || interrupted.get().is_some() {
                            return interrupted.get().is_some();
                        }
                        Python::attach(|py| {
                            if let Err(e) = py.check_signals() {
                                let _ = interrupted.set(e);
                                return;
                            }
                            if let Some(f) = progress {
                                #[allow(clippy::cast_precision_loss)]
                                if let Err(e) = f.call1(py, (k as f64 * dt,)) {
                                    let _ = interrupted.set(e);
                                }
                            }
                        });
                        interrupted.get().is_some()
                    })
                    .map_err(|e| e.to_string())?;
                if let Some(out) = &output {
                    scenario::write_mcap_as(&run, &sc, out, encoding).map_err(|e| e.to_string())?;
                }
                if let Some(svg) = &plot {
                    let text = plot::run_svg(&run, &scenario::snapshots(&run, &sc))
                        .map_err(|e| format!("{}: {e}", svg.display()))?;
                    files::write_atomic(svg, text.as_bytes()).map_err(|e| e.to_string())?;
                }
                Ok((sc, run))
            })
            .map_err(errors::InputError::new_err)?;
        if let Some(e) = interrupted.into_inner() {
            // The log of the run so far is written; the interrupt (or the callback's error) now.
            return Err(e);
        }
        let nc = run.contacts.len();
        let s = &run.samples;
        Ok(PySimulationRun {
            name: run.name.clone(),
            contacts: run.contacts.clone(),
            t: s.iter()
                .map(|x| x.t)
                .collect::<Vec<_>>()
                .into_pyarray(py)
                .unbind(),
            kappa: s
                .iter()
                .map(|x| x.kappa)
                .collect::<Vec<_>>()
                .into_pyarray(py)
                .unbind(),
            phase: s.iter().map(|x| x.phase).collect(),
            phase_names: run.phase_names.clone(),
            com: rows(py, s.iter().map(|x| x.com.to_vec()).collect(), 3),
            q: rows(py, s.iter().map(|x| x.q.clone()).collect(), sc.model.nq),
            measured: rows(py, s.iter().map(|x| x.measured.clone()).collect(), nc),
            commanded: rows(py, s.iter().map(|x| x.commanded.clone()).collect(), nc),
            depth: s
                .iter()
                .map(|x| x.depth)
                .collect::<Vec<_>>()
                .into_pyarray(py)
                .unbind(),
            slack: s
                .iter()
                .map(|x| x.slack)
                .collect::<Vec<_>>()
                .into_pyarray(py)
                .unbind(),
            removals: run
                .removals
                .iter()
                .map(|r| {
                    (
                        r.contact.clone(),
                        r.t,
                        r.measured,
                        r.commanded,
                        r.dropped_by_controller,
                    )
                })
                .collect(),
            failure: run.failure.clone(),
            timing: (
                run.timing.physics,
                run.timing.dynamics,
                run.timing.assembly,
                run.timing.qp,
                run.timing.total,
            ),
            real_time_factor: run.real_time_factor(),
        })
    })
}
