//! `ScenarioRunner`: a scenario file's controller side (`scenario::Runner`) for the user's own
//! simulator or robot: each control period the measured state in, the command out.

use std::collections::HashMap;

use numpy::PyArray1;
use pyo3::prelude::*;

use crate::convert::{finite, vector, vector_out};
use crate::errors;
use crate::robot::PyRobot;

/// A scenario file (``assets/scenarios/*.toml``) run against any plant: MuJoCo, another
/// simulator, a robot. Each control period, give it the measured time, state and contact forces;
/// it runs the scenario's phases (polygon morphs, CoM glide, frame motions) and the controller,
/// and returns the command. The scenario's simulation settings (servo gains, physics step) are
/// the project's rapier plant's; here only ``control_dt`` matters.
///
/// Conventions: SI units, world frame z up, gravity along -z. ``q`` (nq) = [base position (m),
/// base quaternion x y z w, joint positions], ``v`` (nv) = [base linear velocity (m/s) and
/// angular velocity (rad/s), both in the base frame, joint velocities], joints in the order of
/// ``robot.joint_names`` (Pinocchio's conventions; ``Robot.q_index`` / ``v_index`` give a joint's
/// slot).
///
/// Parameters
/// ----------
/// scenario : str or os.PathLike
///     The scenario file.
/// state : {"reference", "measured"}, optional
///     Where the controller's state comes from: its own integrated reference, corrected towards
///     the measured state by the file's ``reference_feedback`` each period (position-controlled
///     robots: apply ``q_des``/``v_des`` with stiff servos, plus ``tau``), or the measured state
///     (torque control: apply ``tau``). Default: the file's ``simulation.state``.
///
/// Raises
/// ------
/// InputError
///     A bad file (naming the file, line and field) or a set-up that cannot start.
#[pyclass(module = "stancekit", name = "ScenarioRunner", unsendable)]
pub(crate) struct PyScenarioRunner {
    inner: scenario::Runner,
    forces: Vec<(rbd::JointId, nalgebra::Vector3<f64>)>,
}

/// One control period's command.
#[pyclass(module = "stancekit", name = "ScenarioCommand", get_all, unsendable)]
pub(crate) struct PyScenarioCommand {
    /// Joint torques (N m or N), shape (nv,), the base's six entries zero: the controller's
    /// inverse dynamics with its contact forces.
    tau: Py<PyArray1<f64>>,
    /// Reference configuration for the next period, shape (nq,) (position servos' targets).
    q_des: Py<PyArray1<f64>>,
    /// Reference velocity for the next period, shape (nv,).
    v_des: Py<PyArray1<f64>>,
    /// Events of this period, as (t in s, text).
    events: Vec<(f64, String)>,
    /// Why the run should stop (the robot fell), or None.
    fell: Option<String>,
    /// Index of the phase (0: settling).
    phase: usize,
    /// kappa of the current morph.
    kappa: f64,
    /// Slack of the CoM rows (m/s).
    slack: f64,
    /// Signed distance (m, positive inside) of the measured CoM to the polygon's edges.
    depth: f64,
    /// Measured normal force of each contact (N), in the file's contact order.
    measured: Vec<f64>,
    /// Commanded normal force of each contact (N).
    commanded: Vec<f64>,
    /// Whether each contact is in the controller's QP.
    active: Vec<bool>,
}

#[pymethods]
impl PyScenarioRunner {
    #[new]
    #[pyo3(signature = (scenario, state = None))]
    fn new(scenario: std::path::PathBuf, state: Option<&str>) -> PyResult<Self> {
        crate::errors::guard(|| {
            let sc = scenario::Scenario::read(&scenario).map_err(errors::input)?;
            let inner = match state {
                None => scenario::Runner::new(sc),
                Some("reference") => {
                    scenario::Runner::with_state(sc, scenario::StateSource::Reference)
                }
                Some("measured") => {
                    scenario::Runner::with_state(sc, scenario::StateSource::Measured)
                }
                Some(other) => {
                    return Err(errors::input(format!(
                        "state: {other:?} is not \"reference\" or \"measured\""
                    )))
                }
            }
            .map_err(errors::input)?;
            Ok(Self {
                inner,
                forces: Vec::new(),
            })
        })
    }

    /// The initial configuration q (nq,): the contacts at their placements, the CoM over the
    /// first polygon. Put the robot there (velocity zero) before the first step.
    fn initial_configuration<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector_out(py, self.inner.initial_configuration().as_slice())
    }

    /// The scenario's robot (a floating base), as a ``Robot``.
    #[getter]
    fn robot(&self) -> PyRobot {
        PyRobot::from_model(self.inner.scenario().model.clone())
    }

    /// Control period (s): call ``step`` every ``control_dt``.
    #[getter]
    fn control_dt(&self) -> f64 {
        self.inner.control_dt()
    }

    /// Length of the run (s): the settling then every phase.
    #[getter]
    fn duration(&self) -> f64 {
        self.inner.duration()
    }

    /// Contact names, in the file's order.
    #[getter]
    fn contacts(&self) -> Vec<String> {
        self.inner
            .scenario()
            .file
            .contacts
            .iter()
            .map(|c| c.name.clone())
            .collect()
    }

    /// The robot's URDF file (as the scenario names it, resolved).
    #[getter]
    fn urdf(&self) -> std::path::PathBuf {
        self.inner.scenario().robot.0.clone()
    }

    /// Links whose collision shapes the scenario turns off (``simulation.no_collision``: fingers
    /// hanging below a palm contact, for one).
    #[getter]
    fn no_collision(&self) -> Vec<String> {
        self.inner.scenario().file.simulation.no_collision.clone()
    }

    /// Each contact's frame, in the file's order (its placement is the contact's).
    #[getter]
    fn contact_frames(&self) -> Vec<String> {
        self.inner
            .scenario()
            .file
            .contacts
            .iter()
            .map(|c| c.frame.clone())
            .collect()
    }

    /// The link each contact's frame is on, in the file's order (where the plant's contact
    /// forces must be reported).
    #[getter]
    fn contact_links(&self) -> Vec<String> {
        let model = &self.inner.scenario().model;
        self.inner
            .scenario()
            .file
            .contacts
            .iter()
            .map(|c| {
                model.frame_id(&c.frame).map_or_else(String::new, |f| {
                    let joint = model.frames[f].parent;
                    model
                        .frames
                        .iter()
                        .find(|fr| fr.parent == joint && fr.kind == rbd::FrameKind::Body)
                        .map_or_else(String::new, |fr| fr.name.clone())
                })
            })
            .collect()
    }

    /// The scenario's fixed solids (besides the ground plane z = 0), as dicts with ``name``,
    /// ``shape`` ("box", "cylinder" along its z axis, "sphere"), ``size`` (box edge lengths, m),
    /// ``radius`` and ``length`` (m), ``position`` (centre, m, world), ``rpy`` (roll pitch yaw,
    /// rad, R = Rz Ry Rx) and ``friction`` (Coulomb).
    #[getter]
    fn environment<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, pyo3::types::PyDict>>> {
        crate::errors::guard(|| {
            self.inner
                .scenario()
                .file
                .environment
                .iter()
                .map(|e| {
                    let d = pyo3::types::PyDict::new(py);
                    d.set_item("name", &e.name)?;
                    d.set_item("shape", &e.shape)?;
                    d.set_item("size", e.size.map(|s| s.to_vec()))?;
                    d.set_item("radius", e.radius)?;
                    d.set_item("length", e.length)?;
                    d.set_item("position", e.position.to_vec())?;
                    d.set_item("rpy", e.rpy.to_vec())?;
                    d.set_item("friction", e.friction)?;
                    Ok(d)
                })
                .collect()
        })
    }

    /// Effort limit of every dof (N m or N, from the URDF), shape (nv,): ``inf`` for the base's
    /// six and for joints without one. The plant's motors should clamp ``tau`` to it.
    fn effort_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let model = &self.inner.scenario().model;
        let mut e = vec![f64::INFINITY; model.nv];
        for j in &model.joints {
            if j.kind.is_one_dof() && j.effort_limit.is_finite() && j.effort_limit > 0.0 {
                e[j.idx_v] = j.effort_limit;
            }
        }
        vector_out(py, &e)
    }

    /// Start time (s) of each phase, the settling first.
    #[getter]
    fn phase_starts(&self) -> Vec<f64> {
        self.inner.phase_starts().to_vec()
    }

    /// Phase labels ("settle", "remove right_foot", ...).
    #[getter]
    fn phase_names(&self) -> Vec<String> {
        self.inner.phase_names().to_vec()
    }

    /// Every event so far, as (t in s, text).
    #[getter]
    fn events(&self) -> Vec<(f64, String)> {
        self.inner
            .events()
            .iter()
            .map(|e| (e.t, e.text.clone()))
            .collect()
    }

    /// The removals so far: dicts with ``contact``, ``t`` (s, kappa = 1), ``measured`` and
    /// ``commanded`` (normal force at kappa = 1, N) and ``dropped_by_controller``.
    #[getter]
    fn removals<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, pyo3::types::PyDict>>> {
        crate::errors::guard(|| {
            self.inner
                .removals()
                .iter()
                .map(|r| {
                    let d = pyo3::types::PyDict::new(py);
                    d.set_item("contact", &r.contact)?;
                    d.set_item("t", r.t)?;
                    d.set_item("measured", r.measured)?;
                    d.set_item("commanded", r.commanded)?;
                    d.set_item("dropped_by_controller", r.dropped_by_controller)?;
                    Ok(d)
                })
                .collect()
        })
    }

    /// The phase polygons computed so far, each inside the control period its phase started in:
    /// dicts with ``phase``, ``seconds`` (wall clock), ``solves``, ``fallbacks`` (of those, by
    /// Clarabel) and ``measured`` (from the measured contact placements, ``[controller]
    /// polygon_placements = "measured"``).
    #[getter]
    fn polygon_times<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<Vec<Bound<'py, pyo3::types::PyDict>>> {
        crate::errors::guard(|| {
            self.inner
                .polygon_times()
                .iter()
                .map(|p| {
                    let d = pyo3::types::PyDict::new(py);
                    d.set_item("phase", p.phase)?;
                    d.set_item("seconds", p.seconds)?;
                    d.set_item("solves", p.solves)?;
                    d.set_item("fallbacks", p.fallbacks)?;
                    d.set_item("measured", p.measured)?;
                    Ok(d)
                })
                .collect()
        })
    }

    /// One control period.
    ///
    /// Parameters
    /// ----------
    /// t : float
    ///     Time (s) since the start of the run (0 at the first call).
    /// q : array_like, shape (nq,)
    ///     Measured configuration (base quaternion x y z w).
    /// v : array_like, shape (nv,)
    ///     Measured velocity (base linear and angular velocity in the base frame).
    /// forces : dict of str to array_like, optional
    ///     Contact force on each link in contact (N, world frame, the total of its contact
    ///     points), by link name or by the name of the joint moving the link (as
    ///     ``Simulation.contact_wrenches`` gives them). Used for the contacts' measured normal
    ///     forces and the impedance force task.
    ///
    /// Returns
    /// -------
    /// ScenarioCommand
    ///
    /// Raises
    /// ------
    /// ValueError
    ///     A state of the wrong shape, a force not of shape (3,), an unknown link.
    /// StancekitError
    ///     The run cannot go on (the controller failed, a state not finite), with the time.
    #[pyo3(signature = (t, q, v, forces = None))]
    fn step(
        &mut self,
        py: Python<'_>,
        t: f64,
        q: &Bound<'_, PyAny>,
        v: &Bound<'_, PyAny>,
        forces: Option<HashMap<String, Bound<'_, PyAny>>>,
    ) -> PyResult<PyScenarioCommand> {
        crate::errors::guard(|| {
            let model = &self.inner.scenario().model;
            let t = finite(t, "t")?;
            let q = nalgebra::DVector::from_vec(vector(q, "q", model.nq)?);
            let v = nalgebra::DVector::from_vec(vector(v, "v", model.nv)?);
            self.forces.clear();
            for (link, f) in forces.unwrap_or_default() {
                let joint = model
                    .link(&link)
                    .map(|frame| model.frames[frame].parent)
                    .or_else(|| model.joint_id(&link))
                    .ok_or_else(|| {
                        pyo3::exceptions::PyValueError::new_err(format!(
                            "forces: the robot has no link or joint {link:?}"
                        ))
                    })?;
                let f = vector(&f, &format!("forces[{link:?}]"), 3)?;
                self.forces
                    .push((joint, nalgebra::Vector3::new(f[0], f[1], f[2])));
            }
            let out = self
                .inner
                .step(t, &q, &v, &self.forces)
                .map_err(|e| match e {
                    scenario::ScenarioError::Stopped { message } => {
                        errors::StancekitError::new_err(message)
                    }
                    other => errors::input(other),
                })?;
            let new_events = self.inner.events();
            let events = new_events[new_events.len() - out.events..]
                .iter()
                .map(|e| (e.t, e.text.clone()))
                .collect();
            Ok(PyScenarioCommand {
                tau: vector_out(py, out.tau.as_slice()).unbind(),
                q_des: vector_out(py, out.q_des.as_slice()).unbind(),
                v_des: vector_out(py, out.v_des.as_slice()).unbind(),
                events,
                fell: out.fell,
                phase: out.sample.phase,
                kappa: out.sample.kappa,
                slack: out.sample.slack,
                depth: out.sample.depth,
                measured: out.sample.measured,
                commanded: out.sample.commanded,
                active: out.sample.active,
            })
        })
    }
}
