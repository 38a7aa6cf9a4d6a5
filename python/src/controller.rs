//! `Controller`: the whole-body QP controller of `stancekit-wbc`.

use geom::Vector3;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{vector, vector_out};
use crate::errors;
use crate::morph::{PyKappaProfile, PyMorph};
use crate::robot::PyRobot;

fn wbc_error(e: wbc::WbcError) -> PyErr {
    match e {
        wbc::WbcError::Infeasible { .. }
        | wbc::WbcError::Solver(_)
        | wbc::WbcError::NotFinite(_) => errors::SolverError::new_err((
            e.to_string(),
            Option::<Vec<f64>>::None,
            Some("infeasible".to_owned()),
        )),
        wbc::WbcError::Dynamics(r) => errors::rbd(r),
        wbc::WbcError::Morph(m) => errors::morph(m),
        _ => errors::input(e),
    }
}

fn vec3(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vector3<f64>> {
    let v = vector(obj, name, 3)?;
    Ok(Vector3::new(v[0], v[1], v[2]))
}

/// A task's handle (from ``Controller.add_*_task``): stays valid whatever else is removed.
#[pyclass(
    module = "stancekit",
    name = "TaskId",
    frozen,
    eq,
    hash,
    from_py_object
)]
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub(crate) struct PyTaskId(pub(crate) wbc::TaskId);

#[pymethods]
#[allow(clippy::trivially_copy_pass_by_ref)] // pyo3 methods take &self
impl PyTaskId {
    /// The slot number (order of addition).
    #[getter]
    fn index(&self) -> usize {
        self.0.index()
    }

    fn __repr__(&self) -> String {
        format!("TaskId({})", self.0.index())
    }
}

/// A constraint's handle (from ``Controller.add_collision``).
#[pyclass(
    module = "stancekit",
    name = "ConstraintId",
    frozen,
    eq,
    hash,
    from_py_object
)]
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub(crate) struct PyConstraintId(pub(crate) wbc::ConstraintId);

#[pymethods]
#[allow(clippy::trivially_copy_pass_by_ref)] // pyo3 methods take &self
impl PyConstraintId {
    /// The slot number (order of addition).
    #[getter]
    fn index(&self) -> usize {
        self.0.index()
    }

    fn __repr__(&self) -> String {
        format!("ConstraintId({})", self.0.index())
    }
}

/// The output of one control period: forces in N (world), torques in N m.
#[pyclass(module = "stancekit", name = "Command", frozen, get_all)]
pub(crate) struct PyCommand {
    /// Joint accelerations, shape (nv,).
    qdd: Py<PyArray1<f64>>,
    /// Generator intensities (N), shape (points × generators,).
    lambda_: Py<PyArray1<f64>>,
    /// Force on each active contact point (N, world), shape (P, 3).
    point_forces: Py<PyArray2<f64>>,
    /// Total force of each contact (N, world), shape (C, 3); zero for inactive contacts.
    contact_forces: Py<PyArray2<f64>>,
    /// Joint torques (nv,); the floating-base entries are ~0.
    tau: Py<PyArray1<f64>>,
    /// Polygon edges with a CoM row.
    com_rows: Vec<usize>,
    /// CoM rows active at the solution.
    com_rows_active: Vec<usize>,
    /// Slack of the CoM rows (m/s).
    slack: f64,
    /// (kappa, kappa_dot, kappa_ddot) used.
    kappa: (f64, f64, f64),
    /// Desired velocity v + dt qdd, shape (nv,).
    v_des: Py<PyArray1<f64>>,
    /// Desired configuration, shape (nq,).
    q_des: Py<PyArray1<f64>>,
    /// CoM (m, world), shape (3,).
    com: Py<PyArray1<f64>>,
    /// Distance of each collision pair (m; inf beyond its d_i).
    collision_distances: Vec<f64>,
    /// Events of the period: ("contact_removed", name) when a removal ended.
    events: Vec<(String, String)>,
    /// Wall-clock seconds of the period's parts: {"dynamics", "assembly", "qp"}.
    timing: std::collections::HashMap<String, f64>,
}

#[pymethods]
impl PyCommand {
    fn __repr__(&self) -> String {
        format!(
            "Command(kappa={:.3}, slack={:.2e} m/s, com_rows={:?})",
            self.kappa.0, self.slack, self.com_rows
        )
    }
}

/// The whole-body QP controller (paper sections IV to VI): keeps the CoM inside a morphing
/// stability polygon as a hard constraint while tracking CoM, posture and frame tasks, with
/// friction-cone contact forces, torque limits and joint dampers. q and v follow Pinocchio.
#[pyclass(module = "stancekit", name = "Controller")]
pub(crate) struct PyController {
    inner: wbc::Controller,
}

#[pymethods]
impl PyController {
    /// A controller for `robot` with `contacts` (all active).
    ///
    /// Parameters
    /// ----------
    /// robot : Robot
    /// contacts : list of dict
    ///     Each with ``name``, ``frame`` (a robot frame), ``points`` ((N, 3), m, in that frame),
    ///     ``normal`` ((3,), in that frame, from the environment into the robot), ``friction``.
    /// dt : float, default 0.005
    ///     Control period (s).
    /// generators : int, default 4
    ///     Friction-cone generators per point.
    /// delta_i, delta_s : float, default 0.06, 0.01
    ///     Interaction and safety distances of the CoM rows (m).
    /// xi : float, default 0.15
    ///     Damper gain of the CoM rows (m/s).
    /// com_stiffness, posture_stiffness, frame_stiffness : float
    ///     Stiffnesses of the default CoM and posture tasks and of frame tasks made by
    ///     ``set_frame_target`` (1/s^2); damping critical, 2 sqrt(k).
    /// weights : dict, optional
    ///     Any of ``com`` (default 10), ``posture`` (1), ``frame`` (100): the default tasks'
    ///     weights; ``qdd`` (1e-4), ``lambda`` (1e-6, on forces in units of m g), ``slack``
    ///     (1e6) and ``force_change`` (0 = off, the change of each contact point's force between
    ///     periods in units of m g; 0 leaves that task out) and ``tangential`` (0 = off, the
    ///     contact points' tangential forces in units of m g): the regularisation. The shipped
    ///     scenarios use ``{"com": 100}``.
    /// contact_weight : float, optional
    ///     Holds the contacts by a task of this weight on their accelerations (m/s^2, rad/s^2)
    ///     instead of equality rows, as TSID's contact tasks: the QP stays feasible when the
    ///     measured state asks more of the contacts than forces allow. Default: rows.
    ///
    /// Notes
    /// -----
    /// q follows Pinocchio: base position (m), base quaternion x y z w, then the joints; v is the
    /// base linear and angular velocity in the base frame, then the joint velocities
    /// (``Robot.q_index`` and ``Robot.v_index`` give a joint's entries; the joints come in
    /// ``Robot.joint_names`` order). Forces are the environment's on the robot, in N in the world
    /// frame (z up, gravity along -z); torques in N m; accelerations in m/s^2 and rad/s^2.
    /// Contacts are addressed by name, tasks by ``TaskId``, constraints by ``ConstraintId``.
    ///
    /// Raises
    /// ------
    /// InputError
    ///     A bad setting or contact (unknown frame, no points, zero normal).
    #[new]
    #[pyo3(signature = (robot, contacts, dt = 0.005, generators = 4, delta_i = 0.06, delta_s = 0.01, xi = 0.15, com_stiffness = 3.0, posture_stiffness = 10.0, frame_stiffness = 50.0, weights = None, contact_weight = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        robot: &PyRobot,
        contacts: Vec<Bound<'_, PyDict>>,
        dt: f64,
        generators: i64,
        delta_i: f64,
        delta_s: f64,
        xi: f64,
        com_stiffness: f64,
        posture_stiffness: f64,
        frame_stiffness: f64,
        weights: Option<std::collections::HashMap<String, f64>>,
        contact_weight: Option<f64>,
    ) -> PyResult<Self> {
        crate::errors::guard(|| {
            let mut specs = Vec::with_capacity(contacts.len());
            for (i, d) in contacts.iter().enumerate() {
                let get = |key: &str| {
                    d.get_item(key)?.ok_or_else(|| {
                        errors::InputError::new_err(format!("contacts[{i}]: missing {key:?}"))
                    })
                };
                let points_obj = get("points")?;
                let a: numpy::PyArrayLikeDyn<'_, f64, numpy::AllowTypeChange> =
                    points_obj.extract().map_err(|e| {
                        PyValueError::new_err(format!(
                            "contacts[{i}].points: expected shape (N, 3) ({e})"
                        ))
                    })?;
                let a = a.as_array();
                if a.ndim() != 2 || a.shape()[1] != 3 || a.iter().any(|x| !x.is_finite()) {
                    return Err(PyValueError::new_err(format!(
                        "contacts[{i}].points: expected finite values of shape (N, 3), got {:?}",
                        a.shape()
                    )));
                }
                specs.push(wbc::ContactSpec {
                    name: get("name")?.extract()?,
                    frame: get("frame")?.extract()?,
                    points: a
                        .rows()
                        .into_iter()
                        .map(|r| Vector3::new(r[0], r[1], r[2]))
                        .collect(),
                    normal: vec3(&get("normal")?, &format!("contacts[{i}].normal"))?,
                    normals: Vec::new(),
                    friction: get("friction")?.extract()?,
                });
            }
            let mut w = wbc::Weights::default();
            for (key, value) in weights.unwrap_or_default() {
                let slot = match key.as_str() {
                    "com" => &mut w.com,
                    "posture" => &mut w.posture,
                    "frame" => &mut w.frame,
                    "qdd" => &mut w.qdd,
                    "lambda" => &mut w.lambda,
                    "slack" => &mut w.slack,
                    "force_change" => &mut w.force_change,
                    "tangential" => &mut w.tangential,
                    other => {
                        return Err(errors::InputError::new_err(format!(
                        "weights: unknown key {other:?} (com, posture, frame, qdd, lambda, slack, \
                         force_change, tangential)"
                    )))
                    }
                };
                *slot = value;
            }
            let settings = wbc::Settings {
                dt,
                generators: crate::convert::count(generators, "generators")?,
                delta_i,
                delta_s,
                xi,
                com_stiffness,
                posture_stiffness,
                frame_stiffness,
                weights: w,
                contact_weight,
                ..wbc::Settings::default()
            };
            Ok(Self {
                inner: wbc::Controller::new(robot.model.clone(), settings, specs)
                    .map_err(wbc_error)?,
            })
        })
    }

    /// Keeps the CoM inside `morph` at kappa(t - start) of `profile` (its start polygon without a
    /// profile); with `removing`, that contact leaves the QP once kappa = 1 and it is unloaded.
    #[pyo3(signature = (morph, profile = None, start = 0.0, removing = None))]
    fn set_polygon(
        &mut self,
        morph: &PyMorph,
        profile: Option<&PyKappaProfile>,
        start: f64,
        removing: Option<&str>,
    ) -> PyResult<()> {
        crate::errors::guard(|| {
            self.inner
                .set_polygon(
                    morph.inner.clone(),
                    profile.map(|p| p.inner),
                    start,
                    removing,
                )
                .map_err(wbc_error)
        })
    }

    /// Keeps the CoM inside a fixed support polygon: `points` (N, 2) (m, world xy, the convex
    /// hull is taken), no morph, no removal.
    fn set_support_polygon(&mut self, points: &Bound<'_, PyAny>) -> PyResult<()> {
        crate::errors::guard(|| {
            let pts = crate::convert::points2(points, "points")?;
            let poly = geom::ConvexPolygon::hull(&pts)
                .map_err(|e| errors::InputError::new_err(format!("points: {e}")))?;
            self.inner.set_support_polygon(&poly).map_err(wbc_error)
        })
    }

    /// Sets (or clears with None) the CoM set-point (m, world), shape (3,).
    #[pyo3(signature = (target = None))]
    fn set_com_target(&mut self, target: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        crate::errors::guard(|| {
            let t = target.map(|t| vec3(t, "target")).transpose()?;
            self.inner.set_com_target(t);
            Ok(())
        })
    }

    /// Sets the posture reference q (nq,).
    fn set_posture(&mut self, q: &Bound<'_, PyAny>) -> PyResult<()> {
        crate::errors::guard(|| {
            let q = vector(q, "q", self.inner.model().nq)?;
            self.inner.set_posture(&q).map_err(wbc_error)
        })
    }

    /// Limits a contact's normal force: a float (N), "kappa" for m g (1 - kappa) (a removal),
    /// "kappa_rising" for m g kappa (an addition), or None.
    #[pyo3(signature = (name, limit = None))]
    fn set_force_limit(&mut self, name: &str, limit: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        crate::errors::guard(|| {
            let limit = match limit {
                None => None,
                Some(l) if l.extract::<String>().is_ok_and(|s| s == "kappa") => {
                    Some(wbc::ForceLimit::Kappa)
                }
                Some(l) if l.extract::<String>().is_ok_and(|s| s == "kappa_rising") => {
                    Some(wbc::ForceLimit::KappaRising)
                }
                Some(l) => Some(wbc::ForceLimit::Fixed(l.extract::<f64>().map_err(
                    |_| {
                        PyValueError::new_err(
                            "limit: a float (N), \"kappa\", \"kappa_rising\" or None",
                        )
                    },
                )?)),
            };
            self.inner.set_force_limit(name, limit).map_err(wbc_error)
        })
    }

    /// Activates or deactivates a contact.
    fn set_contact_active(&mut self, name: &str, active: bool) -> PyResult<()> {
        crate::errors::guard(|| {
            self.inner
                .set_contact_active(name, active)
                .map_err(wbc_error)
        })
    }

    /// (name, active) of each contact.
    #[getter]
    fn contacts(&self) -> Vec<(String, bool)> {
        self.inner
            .contacts()
            .into_iter()
            .map(|(n, a)| (n.to_owned(), a))
            .collect()
    }

    /// Tracks a world placement with a frame (translation (3,) m, rotation (3, 3)); returns the
    /// task's id (the key of its entry in ``measured_forces``), or None when `translation` is
    /// None (the frame's task is removed).
    #[pyo3(signature = (frame, translation = None, rotation = None))]
    fn set_frame_target(
        &mut self,
        frame: &str,
        translation: Option<&Bound<'_, PyAny>>,
        rotation: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Option<PyTaskId>> {
        crate::errors::guard(|| {
            let target = match translation {
                None => None,
                Some(t) => {
                    let t = vec3(t, "translation")?;
                    let r = match rotation {
                        Some(r) => {
                            let v = crate::convert::values(
                                &r.call_method1("reshape", (9,))?,
                                "rotation",
                            )?;
                            nalgebra::Matrix3::from_row_slice(&v)
                        }
                        None => nalgebra::Matrix3::identity(),
                    };
                    Some(rbd::spatial::Se3 {
                        rotation: r,
                        translation: t,
                    })
                }
            };
            Ok(self
                .inner
                .set_frame_target(frame, target)
                .map_err(wbc_error)?
                .map(PyTaskId))
        })
    }

    /// Keeps a robot body away from an obstacle with a distance damper; returns its index in
    /// ``Command.collision_distances``.
    ///
    /// Parameters
    /// ----------
    /// frame : str
    ///     Robot frame the body's shape is fixed in (at its origin).
    /// shape : dict
    ///     ``{"ball": r}``, ``{"box": [hx, hy, hz]}`` or ``{"capsule": [half_height, r]}`` (m;
    ///     capsules along z).
    /// obstacle : dict
    ///     The same shape keys, plus either ``translation`` (3,) and optional ``rotation`` (3, 3)
    ///     of a fixed world placement, or ``frame`` for another robot body.
    /// d_i, d_s : float
    ///     Interaction and safety distances (m).
    /// xi : float
    ///     Damper gain (m/s).
    #[pyo3(signature = (frame, shape, obstacle, d_i = 0.05, d_s = 0.01, xi = 0.2))]
    fn add_collision(
        &mut self,
        frame: &str,
        shape: &Bound<'_, PyDict>,
        obstacle: &Bound<'_, PyDict>,
        d_i: f64,
        d_s: f64,
        xi: f64,
    ) -> PyResult<PyConstraintId> {
        crate::errors::guard(|| {
            let shape_of = |d: &Bound<'_, PyDict>, what: &str| -> PyResult<wbc::Shape> {
                if let Some(r) = d.get_item("ball")? {
                    return Ok(wbc::Shape::Ball {
                        radius: r.extract()?,
                    });
                }
                if let Some(h) = d.get_item("box")? {
                    return Ok(wbc::Shape::Box {
                        half_extents: vec3(&h, &format!("{what}.box"))?,
                    });
                }
                if let Some(c) = d.get_item("capsule")? {
                    let v = crate::convert::vector(&c, &format!("{what}.capsule"), 2)?;
                    return Ok(wbc::Shape::Capsule {
                        half_height: v[0],
                        radius: v[1],
                    });
                }
                Err(errors::InputError::new_err(format!(
                    "{what}: expected a \"ball\", \"box\" or \"capsule\" key"
                )))
            };
            let body = shape_of(shape, "shape")?;
            let other = shape_of(obstacle, "obstacle")?;
            let obstacle = if let Some(f) = obstacle.get_item("frame")? {
                wbc::Obstacle::Body {
                    frame: f.extract()?,
                    shape: other,
                    offset: rbd::spatial::Se3::identity(),
                }
            } else {
                let t = obstacle.get_item("translation")?.ok_or_else(|| {
                    errors::InputError::new_err("obstacle: expected \"translation\" or \"frame\"")
                })?;
                let rotation = match obstacle.get_item("rotation")? {
                    Some(r) => nalgebra::Matrix3::from_row_slice(&crate::convert::values(
                        &r.call_method1("reshape", (9,))?,
                        "obstacle.rotation",
                    )?),
                    None => nalgebra::Matrix3::identity(),
                };
                wbc::Obstacle::Environment {
                    shape: other,
                    pose: rbd::spatial::Se3 {
                        rotation,
                        translation: vec3(&t, "obstacle.translation")?,
                    },
                }
            };
            let c = wbc::Collision {
                frame: frame.to_owned(),
                shape: body,
                offset: rbd::spatial::Se3::identity(),
                obstacle,
                d_i,
                d_s,
                xi,
            };
            self.inner
                .add_collision(c)
                .map(PyConstraintId)
                .map_err(wbc_error)
        })
    }

    /// The current target translation (3,) of frame task `task` (moved by its force task).
    fn frame_target<'py>(
        &self,
        py: Python<'py>,
        task: PyTaskId,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        crate::errors::guard(|| {
            let t = self.inner.frame_target(task.0).ok_or_else(|| {
                PyValueError::new_err(format!("task: no frame task {}", task.0.index()))
            })?;
            Ok(vector_out(py, t.translation.as_slice()))
        })
    }

    /// Puts frame task `task` under impedance force control (eqs. 10-11): the target moves by
    /// kp (f_measured - objective) + kd d/dt(...) per period; with `limit_by_kappa` the objective is
    /// the measured force until it exceeds m g (1 - kappa).
    #[pyo3(signature = (task, objective, kp, kd = 0.0, limit_by_kappa = false))]
    fn set_force_task(
        &mut self,
        task: PyTaskId,
        objective: &Bound<'_, PyAny>,
        kp: f64,
        kd: f64,
        limit_by_kappa: bool,
    ) -> PyResult<()> {
        crate::errors::guard(|| {
            let force = wbc::ForceTask {
                objective: vec3(objective, "objective")?,
                kp,
                kd,
                limit_by_kappa,
                previous_error: Vector3::zeros(),
            };
            self.inner
                .set_force_task(task.0, Some(force))
                .map_err(wbc_error)
        })
    }

    /// The default CoM task's id.
    #[getter]
    fn com_task(&self) -> PyTaskId {
        PyTaskId(self.inner.com_task())
    }

    /// The default posture task's id.
    #[getter]
    fn posture_task(&self) -> PyTaskId {
        PyTaskId(self.inner.posture_task())
    }

    /// (TaskId, name) of every task, in cost order.
    #[getter]
    fn tasks(&self) -> Vec<(PyTaskId, String)> {
        self.inner
            .tasks()
            .into_iter()
            .map(|(id, n)| (PyTaskId(id), n.to_owned()))
            .collect()
    }

    /// (ConstraintId, name) of every constraint, in row order.
    #[getter]
    fn constraints(&self) -> Vec<(PyConstraintId, String)> {
        self.inner
            .constraints()
            .into_iter()
            .map(|(id, n)| (PyConstraintId(id), n.to_owned()))
            .collect()
    }

    /// A task's weight.
    fn task_weight(&self, task: PyTaskId) -> PyResult<f64> {
        crate::errors::guard(|| self.inner.task_weight(task.0).map_err(wbc_error))
    }

    /// Changes a task's weight (>= 0; 0 turns it off), from the next step on.
    fn set_task_weight(&mut self, task: PyTaskId, weight: f64) -> PyResult<()> {
        crate::errors::guard(|| {
            self.inner
                .set_task_weight(task.0, weight)
                .map_err(wbc_error)
        })
    }

    /// Removes a task.
    fn remove_task(&mut self, task: PyTaskId) -> PyResult<()> {
        crate::errors::guard(|| {
            self.inner
                .remove_task(task.0)
                .map(|_| ())
                .map_err(wbc_error)
        })
    }

    /// Removes a constraint (a collision damper, or a default one such as the torque limits).
    fn remove_constraint(&mut self, constraint: PyConstraintId) -> PyResult<()> {
        crate::errors::guard(|| {
            self.inner
                .remove_constraint(constraint.0)
                .map(|_| ())
                .map_err(wbc_error)
        })
    }

    /// Sets a CoM, posture or frame task's gains: stiffness `kp` (1/s^2; a float, or per axis /
    /// per dof) and damping `kd` (1/s; None: critical, 2 sqrt(kp)).
    #[pyo3(signature = (task, kp, kd = None))]
    fn set_task_gains(
        &mut self,
        task: PyTaskId,
        kp: &Bound<'_, PyAny>,
        kd: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        crate::errors::guard(|| {
            let nv = self.inner.model().nv;
            let per = |x: &Bound<'_, PyAny>, n: usize, name: &str| -> PyResult<Vec<f64>> {
                match x.extract::<f64>() {
                    Ok(v) => Ok(vec![v; n]),
                    Err(_) => vector(x, name, n),
                }
            };
            let bad = |v: &[f64], name: &str| -> PyResult<()> {
                if v.iter().all(|x| x.is_finite() && *x >= 0.0) {
                    Ok(())
                } else {
                    Err(errors::InputError::new_err(format!(
                        "{name}: gains must be finite and >= 0"
                    )))
                }
            };
            let id = task.0;
            if let Some(t) = self.inner.task_mut::<wbc::task::ComTask>(id) {
                let p = per(kp, 1, "kp")?;
                bad(&p, "kp")?;
                t.kp = p[0];
                t.kd = kd
                    .map(pyo3::types::PyAnyMethods::extract::<f64>)
                    .transpose()?;
                bad(&[t.kd.unwrap_or(0.0)], "kd")?;
            } else if let Some(t) = self.inner.task_mut::<wbc::task::PostureTask>(id) {
                let p = per(kp, nv, "kp")?;
                bad(&p, "kp")?;
                t.kp = nalgebra::DVector::from_vec(p);
                t.kd = kd
                    .map(|d| per(d, nv, "kd").map(nalgebra::DVector::from_vec))
                    .transpose()?;
            } else if let Some(t) = self.inner.task_mut::<wbc::task::FrameTask>(id) {
                let p = per(kp, 6, "kp")?;
                bad(&p, "kp")?;
                t.kp.copy_from_slice(&p);
                t.kd = kd
                    .map(|d| {
                        per(d, 6, "kd").map(|v| {
                            let mut a = [0.0; 6];
                            a.copy_from_slice(&v);
                            a
                        })
                    })
                    .transpose()?;
            } else {
                return Err(PyValueError::new_err(
                    "task: not a CoM, posture or frame task",
                ));
            }
            Ok(())
        })
    }

    /// Adds a CoM task (weight, stiffness kp 1/s^2, damping kd 1/s or None for critical,
    /// per-axis weights (3,), target (3,) m world); returns its id.
    #[pyo3(signature = (weight, kp, kd = None, axes = None, target = None))]
    fn add_com_task(
        &mut self,
        weight: f64,
        kp: f64,
        kd: Option<f64>,
        axes: Option<&Bound<'_, PyAny>>,
        target: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyTaskId> {
        crate::errors::guard(|| {
            let mut t = wbc::task::ComTask::new(kp).map_err(wbc_error)?;
            t.kd = kd;
            if let Some(a) = axes {
                t.axes.copy_from_slice(&vector(a, "axes", 3)?);
            }
            t.target = target.map(|x| vec3(x, "target")).transpose()?;
            self.inner
                .add_task(Box::new(t), weight)
                .map(PyTaskId)
                .map_err(wbc_error)
        })
    }

    /// Adds a posture task: stiffness kp (float or (nv,)), damping kd (None: critical), per-dof
    /// weights (nv,) (0 masks a joint; base entries ignored), reference q (nq,) (default the
    /// neutral configuration); returns its id.
    #[pyo3(signature = (weight, kp, kd = None, weights = None, reference = None))]
    fn add_posture_task(
        &mut self,
        weight: f64,
        kp: f64,
        kd: Option<&Bound<'_, PyAny>>,
        weights: Option<&Bound<'_, PyAny>>,
        reference: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyTaskId> {
        crate::errors::guard(|| {
            let model = self.inner.model();
            let (nq, nv) = (model.nq, model.nv);
            let mut t = wbc::task::PostureTask::new(model, kp).map_err(wbc_error)?;
            if let Some(d) = kd {
                t.kd = Some(nalgebra::DVector::from_vec(vector(d, "kd", nv)?));
            }
            if let Some(w) = weights {
                t.weights = nalgebra::DVector::from_vec(vector(w, "weights", nv)?);
            }
            if let Some(r) = reference {
                t.reference = nalgebra::DVector::from_vec(vector(r, "reference", nq)?);
            }
            t.check(self.inner.model()).map_err(wbc_error)?;
            self.inner
                .add_task(Box::new(t), weight)
                .map(PyTaskId)
                .map_err(wbc_error)
        })
    }

    /// Adds a 6D frame task on `frame` tracking (translation (3,) m, rotation (3, 3)) with
    /// stiffness kp (1/s^2; float or (6,): x y z rx ry rz), damping kd (None: critical) and
    /// per-axis weights (6,); returns its id.
    #[pyo3(signature = (frame, weight, kp, translation, rotation = None, kd = None, axes = None))]
    #[allow(clippy::too_many_arguments)]
    fn add_frame_task(
        &mut self,
        frame: &str,
        weight: f64,
        kp: f64,
        translation: &Bound<'_, PyAny>,
        rotation: Option<&Bound<'_, PyAny>>,
        kd: Option<&Bound<'_, PyAny>>,
        axes: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyTaskId> {
        crate::errors::guard(|| {
            let r = match rotation {
                Some(r) => nalgebra::Matrix3::from_row_slice(&crate::convert::values(
                    &r.call_method1("reshape", (9,))?,
                    "rotation",
                )?),
                None => nalgebra::Matrix3::identity(),
            };
            let target = rbd::spatial::Se3 {
                rotation: r,
                translation: vec3(translation, "translation")?,
            };
            let mut t = wbc::task::FrameTask::new(self.inner.model(), frame, target, kp)
                .map_err(wbc_error)?;
            if let Some(d) = kd {
                let mut a = [0.0; 6];
                a.copy_from_slice(&vector(d, "kd", 6)?);
                t.kd = Some(a);
            }
            if let Some(a) = axes {
                t.axes.copy_from_slice(&vector(a, "axes", 6)?);
            }
            self.inner
                .add_task(Box::new(t), weight)
                .map(PyTaskId)
                .map_err(wbc_error)
        })
    }

    /// Adds a centroidal angular momentum task: the angular momentum about the CoM (kg m^2/s,
    /// world) is driven towards `target` (3,) (default zero) with gain kp (1/s); returns its id.
    #[pyo3(signature = (weight, kp, target = None))]
    fn add_angular_momentum_task(
        &mut self,
        weight: f64,
        kp: f64,
        target: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyTaskId> {
        crate::errors::guard(|| {
            let mut t = wbc::task::AngularMomentumTask::new(kp).map_err(wbc_error)?;
            if let Some(x) = target {
                t.target = vec3(x, "target")?;
            }
            self.inner
                .add_task(Box::new(t), weight)
                .map(PyTaskId)
                .map_err(wbc_error)
        })
    }

    /// Adds a regularisation of the change of every contact point's force between periods (in
    /// units of m g; the controller adds one itself when ``weights["force_change"]`` > 0);
    /// returns its id.
    fn add_force_change_task(&mut self, weight: f64) -> PyResult<PyTaskId> {
        crate::errors::guard(|| {
            self.inner
                .add_task(Box::new(wbc::task::ForceChangeTask::new()), weight)
                .map(PyTaskId)
                .map_err(wbc_error)
        })
    }

    /// Adds a regularisation of every contact point's tangential force (in units of m g: forces
    /// along the normals preferred, against creep on compliant friction); returns its id.
    fn add_tangential_force_task(&mut self, weight: f64) -> PyResult<PyTaskId> {
        crate::errors::guard(|| {
            self.inner
                .add_task(Box::new(wbc::task::TangentialForceTask::new()), weight)
                .map(PyTaskId)
                .map_err(wbc_error)
        })
    }

    /// Adds a contact-force regularisation task: the total force of contact `name` towards
    /// `reference` (3,) N world (default zero), in units of m g; returns its id.
    #[pyo3(signature = (name, weight, reference = None))]
    fn add_contact_force_task(
        &mut self,
        name: &str,
        weight: f64,
        reference: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyTaskId> {
        crate::errors::guard(|| {
            let id = self
                .inner
                .contact_id(name)
                .ok_or_else(|| errors::InputError::new_err(format!("no contact {name:?}")))?;
            let r = reference
                .map(|x| vec3(x, "reference"))
                .transpose()?
                .unwrap_or_else(Vector3::zeros);
            self.inner
                .add_task(Box::new(wbc::task::ContactForceTask::new(id, r)), weight)
                .map(PyTaskId)
                .map_err(wbc_error)
        })
    }

    /// Adds a centre-of-pressure task on surface contact `name`: its CoP towards `target` (2,)
    /// (m, in the contact frame's xy plane); returns its id.
    fn add_cop_task(
        &mut self,
        name: &str,
        weight: f64,
        target: &Bound<'_, PyAny>,
    ) -> PyResult<PyTaskId> {
        crate::errors::guard(|| {
            let id = self
                .inner
                .contact_id(name)
                .ok_or_else(|| errors::InputError::new_err(format!("no contact {name:?}")))?;
            let points = self
                .inner
                .contact(id)
                .map(|c| c.points.clone())
                .unwrap_or_default();
            let t = vector(target, "target", 2)?;
            let task = wbc::task::CopTask::new(id, &points, geom::Point2::new(t[0], t[1]));
            self.inner
                .add_task(Box::new(task), weight)
                .map(PyTaskId)
                .map_err(wbc_error)
        })
    }

    /// Gains of contact `name`'s non-sliding rows: its acceleration is set to -kd (J v) - kp e,
    /// e its drift from where it was made (kp 1/s^2, default 0; kd 1/s, None: 1/dt). Softer
    /// gains (kd 10-50) suit compliant contacts.
    #[pyo3(signature = (name, kp = 0.0, kd = None))]
    fn set_contact_gains(&mut self, name: &str, kp: f64, kd: Option<f64>) -> PyResult<()> {
        crate::errors::guard(|| {
            self.inner
                .set_contact_gains(name, wbc::ContactGains { kp, kd })
                .map_err(wbc_error)
        })
    }

    /// A known force (N, world frame, z up) the environment applies on the robot at the origin
    /// of frame `frame`, beyond the QP's contacts, or None to clear it. It enters the equation
    /// of motion (M qdd + h - J^T f = S^T tau + sum J_i^T f_i), so the torques push against it:
    /// under torque control, the feed-forward of a frame pressed on a surface with force f.
    #[pyo3(signature = (frame, force = None))]
    fn set_external_force(
        &mut self,
        frame: &str,
        force: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        crate::errors::guard(|| {
            let force = match force {
                Some(f) => {
                    let f = vector(f, "force", 3)?;
                    Some(geom::Vector3::new(f[0], f[1], f[2]))
                }
                None => None,
            };
            self.inner
                .set_external_force(frame, force)
                .map_err(wbc_error)
        })
    }

    /// A minimum normal force (N) for contact `name` (0: none).
    fn set_min_normal_force(&mut self, name: &str, force: f64) -> PyResult<()> {
        crate::errors::guard(|| {
            self.inner
                .set_min_normal_force(name, force)
                .map_err(wbc_error)
        })
    }

    /// The QP of the last step as a dict of arrays: ``h`` (n, n), ``g`` (n,), ``a_eq`` (me, n),
    /// ``b_eq``, ``a_in`` (mi, n) with a_in y >= b_in, ``b_in``, ``lower``, ``upper`` (n,). The
    /// variables y are [qdd (nv), lambda (generators, N), slack].
    fn last_qp<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        crate::errors::guard(|| {
            let c = self.inner.last_qp();
            let n = c.n();
            let d = PyDict::new(py);
            let mat = |v: &[f64], rows: usize| {
                Array2::from_shape_fn((rows, n), |(i, j)| v[i * n + j]).into_pyarray(py)
            };
            d.set_item("h", mat(&c.h, n))?;
            d.set_item("g", vector_out(py, &c.g))?;
            d.set_item("a_eq", mat(&c.a_eq, c.b_eq.len()))?;
            d.set_item("b_eq", vector_out(py, &c.b_eq))?;
            d.set_item("a_in", mat(&c.a_in, c.b_in.len()))?;
            d.set_item("b_in", vector_out(py, &c.b_in))?;
            d.set_item("lower", vector_out(py, &c.lower))?;
            d.set_item("upper", vector_out(py, &c.upper))?;
            Ok(d)
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "Controller(robot={:?}, contacts={:?})",
            self.inner.model().name,
            self.inner.contacts()
        )
    }

    /// One control period at time `t` (s) from (q, v) and the forces measured at frame tasks under
    /// force control. Releases the GIL.
    ///
    /// Parameters
    /// ----------
    /// q : array_like, shape (nq,)
    ///     Pinocchio's layout: base position (m), base quaternion x y z w, joints.
    /// v : array_like, shape (nv,)
    ///     Base linear and angular velocity in the base frame, then the joints.
    /// t : float
    /// measured_forces : dict, optional
    ///     ``{TaskId: (3,)}``: the force the environment applies to the robot at that frame task's
    ///     frame (N, world).
    ///
    /// Returns
    /// -------
    /// Command
    ///
    /// Raises
    /// ------
    /// SolverError
    ///     The QP is infeasible; the message names the constraint.
    #[pyo3(signature = (q, v, t, measured_forces = None))]
    fn step(
        &mut self,
        py: Python<'_>,
        q: &Bound<'_, PyAny>,
        v: &Bound<'_, PyAny>,
        t: f64,
        measured_forces: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyCommand> {
        crate::errors::guard(|| {
            let (nq, nv) = (self.inner.model().nq, self.inner.model().nv);
            let q = vector(q, "q", nq)?;
            let v = vector(v, "v", nv)?;
            let mut forces: Vec<(wbc::TaskId, Vector3<f64>)> = Vec::new();
            if let Some(f) = measured_forces {
                let d = f.cast::<PyDict>().map_err(|_| {
                    PyValueError::new_err("measured_forces: expected a dict {TaskId: (3,) force}")
                })?;
                for (key, value) in d.iter() {
                    let id: PyTaskId = key.extract().map_err(|_| {
                        PyValueError::new_err("measured_forces: keys must be TaskId")
                    })?;
                    forces.push((id.0, vec3(&value, "measured_forces[...]")?));
                }
            }
            let inner = &mut self.inner;
            let cmd = py
                .detach(|| inner.step(&q, &v, t, &forces).cloned())
                .map_err(wbc_error)?;
            let events = cmd
                .events
                .iter()
                .map(|e| match e {
                    wbc::Event::ContactRemoved(id) => (
                        "contact_removed".to_owned(),
                        self.inner
                            .contact(*id)
                            .map_or_else(String::new, |c| c.name.clone()),
                    ),
                })
                .collect();
            let tm = self.inner.last_timing();
            let timing = [
                ("dynamics".to_owned(), tm.dynamics),
                ("assembly".to_owned(), tm.assembly),
                ("qp".to_owned(), tm.qp),
            ]
            .into_iter()
            .collect();
            let m3 = |f: &[Vector3<f64>]| {
                Array2::from_shape_fn((f.len(), 3), |(i, j)| f[i][j])
                    .into_pyarray(py)
                    .unbind()
            };
            Ok(PyCommand {
                qdd: vector_out(py, cmd.qdd.as_slice()).unbind(),
                lambda_: vector_out(py, &cmd.lambda).unbind(),
                point_forces: m3(&cmd.point_forces),
                contact_forces: m3(&cmd.contact_forces),
                tau: vector_out(py, cmd.tau.as_slice()).unbind(),
                com_rows: cmd.com_rows,
                com_rows_active: cmd.com_rows_active,
                slack: cmd.slack,
                kappa: (cmd.kappa[0], cmd.kappa[1], cmd.kappa[2]),
                v_des: vector_out(py, cmd.v_des.as_slice()).unbind(),
                q_des: vector_out(py, cmd.q_des.as_slice()).unbind(),
                com: vector_out(py, cmd.com.as_slice()).unbind(),
                collision_distances: cmd.collision_distances,
                events,
                timing,
            })
        })
    }
}
