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
    ///     Task stiffnesses (1/s^2), damping 2 sqrt(k).
    ///
    /// Raises
    /// ------
    /// InputError
    ///     A bad setting or contact (unknown frame, no points, zero normal).
    #[new]
    #[pyo3(signature = (robot, contacts, dt = 0.005, generators = 4, delta_i = 0.06, delta_s = 0.01, xi = 0.15, com_stiffness = 3.0, posture_stiffness = 10.0, frame_stiffness = 50.0))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        robot: &PyRobot,
        contacts: Vec<Bound<'_, PyDict>>,
        dt: f64,
        generators: usize,
        delta_i: f64,
        delta_s: f64,
        xi: f64,
        com_stiffness: f64,
        posture_stiffness: f64,
        frame_stiffness: f64,
    ) -> PyResult<Self> {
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
                friction: get("friction")?.extract()?,
            });
        }
        let settings = wbc::Settings {
            dt,
            generators,
            delta_i,
            delta_s,
            xi,
            com_stiffness,
            posture_stiffness,
            frame_stiffness,
            ..wbc::Settings::default()
        };
        Ok(Self {
            inner: wbc::Controller::new(robot.model.clone(), settings, specs).map_err(wbc_error)?,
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
        self.inner
            .set_polygon(
                morph.inner.clone(),
                profile.map(|p| p.inner),
                start,
                removing,
            )
            .map_err(wbc_error)
    }

    /// Sets (or clears with None) the CoM set-point (m, world), shape (3,).
    #[pyo3(signature = (target = None))]
    fn set_com_target(&mut self, target: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let t = target.map(|t| vec3(t, "target")).transpose()?;
        self.inner.set_com_target(t);
        Ok(())
    }

    /// Sets the posture reference q (nq,).
    fn set_posture(&mut self, q: &Bound<'_, PyAny>) -> PyResult<()> {
        let q = vector(q, "q", self.inner.model().nq)?;
        self.inner.set_posture(&q).map_err(wbc_error)
    }

    /// Limits a contact's normal force: a float (N), "kappa" for m g (1 - kappa), or None.
    #[pyo3(signature = (name, limit = None))]
    fn set_force_limit(&mut self, name: &str, limit: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let limit = match limit {
            None => None,
            Some(l) if l.extract::<String>().is_ok_and(|s| s == "kappa") => {
                Some(wbc::ForceLimit::Kappa)
            }
            Some(l) => Some(wbc::ForceLimit::Fixed(l.extract::<f64>().map_err(
                |_| PyValueError::new_err("limit: a float (N), \"kappa\" or None"),
            )?)),
        };
        self.inner.set_force_limit(name, limit).map_err(wbc_error)
    }

    /// Activates or deactivates a contact.
    fn set_contact_active(&mut self, name: &str, active: bool) -> PyResult<()> {
        self.inner
            .set_contact_active(name, active)
            .map_err(wbc_error)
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
    /// task index (its entry in ``measured_forces``), or None when `translation` is None (removed).
    #[pyo3(signature = (frame, translation = None, rotation = None))]
    fn set_frame_target(
        &mut self,
        frame: &str,
        translation: Option<&Bound<'_, PyAny>>,
        rotation: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Option<usize>> {
        let target = match translation {
            None => None,
            Some(t) => {
                let t = vec3(t, "translation")?;
                let r = match rotation {
                    Some(r) => {
                        let v =
                            crate::convert::values(&r.call_method1("reshape", (9,))?, "rotation")?;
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
        self.inner
            .set_frame_target(frame, target)
            .map_err(wbc_error)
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
    ) -> PyResult<usize> {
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
        self.inner.add_collision(c).map_err(wbc_error)
    }

    /// The current target translation (3,) of frame task `index` (moved by its force task).
    fn frame_target<'py>(
        &self,
        py: Python<'py>,
        index: usize,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let t = self
            .inner
            .frame_target(index)
            .ok_or_else(|| PyValueError::new_err(format!("index: no frame task {index}")))?;
        Ok(vector_out(py, t.translation.as_slice()))
    }

    /// Puts frame task `index` under impedance force control (eqs. 10-11): the target moves by
    /// kp (f_measured - objective) + kd d/dt(...) per period; with `limit_by_kappa` the objective is
    /// the measured force until it exceeds m g (1 - kappa).
    #[pyo3(signature = (index, objective, kp, kd = 0.0, limit_by_kappa = false))]
    fn set_force_task(
        &mut self,
        index: usize,
        objective: &Bound<'_, PyAny>,
        kp: f64,
        kd: f64,
        limit_by_kappa: bool,
    ) -> PyResult<()> {
        let task = wbc::ForceTask {
            objective: vec3(objective, "objective")?,
            kp,
            kd,
            limit_by_kappa,
            previous_error: Vector3::zeros(),
        };
        self.inner
            .set_force_task(index, Some(task))
            .map_err(wbc_error)
    }

    fn __repr__(&self) -> String {
        format!(
            "Controller(robot={:?}, contacts={:?})",
            self.inner.model().name,
            self.inner.contacts()
        )
    }

    /// One control period at time `t` (s) from (q, v) and the forces measured at the frame tasks
    /// ((K, 3), N, world). Releases the GIL.
    ///
    /// Parameters
    /// ----------
    /// q : array_like, shape (nq,)
    /// v : array_like, shape (nv,)
    /// t : float
    /// measured_forces : array_like, shape (K, 3), optional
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
        let (nq, nv) = (self.inner.model().nq, self.inner.model().nv);
        let q = vector(q, "q", nq)?;
        let v = vector(v, "v", nv)?;
        let forces: Vec<Vector3<f64>> = match measured_forces {
            None => Vec::new(),
            Some(f) => {
                let a: numpy::PyArrayLikeDyn<'_, f64, numpy::AllowTypeChange> =
                    f.extract().map_err(|e| {
                        PyValueError::new_err(format!(
                            "measured_forces: expected shape (K, 3) ({e})"
                        ))
                    })?;
                let a = a.as_array();
                if a.ndim() != 2 || a.shape()[1] != 3 || a.iter().any(|x| !x.is_finite()) {
                    return Err(PyValueError::new_err(format!(
                        "measured_forces: expected finite values of shape (K, 3), got {:?}",
                        a.shape()
                    )));
                }
                a.rows()
                    .into_iter()
                    .map(|r| Vector3::new(r[0], r[1], r[2]))
                    .collect()
            }
        };
        let inner = &mut self.inner;
        let cmd = py
            .detach(|| inner.step(&q, &v, t, &forces).cloned())
            .map_err(wbc_error)?;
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
        })
    }
}
