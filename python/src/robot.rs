//! `Robot`: articulated rigid-body dynamics of `stancekit-rbd`, with Pinocchio's conventions:
//! q = [base position (m), base quaternion x y z w, joint positions], v = [base linear and angular
//! velocity in the base frame, joint velocities]; world frame z up, gravity along -z.

use std::path::PathBuf;
use std::sync::Mutex;

use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;

use crate::convert::{matrix_out, vector, vector_out};
use crate::errors;

/// A frame placement as Python gets it: (translation (3,), rotation (3, 3)).
/// `values` as a numpy array, or an error naming `what` if any is not finite: finite inputs
/// too large for floating point (a velocity of 1e200, a base 1e300 m away) overflow inside the
/// algorithms, and a NaN must not reach the caller as a number.
fn finite_result(what: &str, values: &[f64]) -> PyResult<()> {
    match values.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(i) => Err(errors::InputError::new_err(format!(
            "{what}: the result is not finite (element {i} is {}): the inputs are too large for \
             floating point",
            values[i]
        ))),
    }
}

fn checked_vector<'py>(
    py: Python<'py>,
    what: &str,
    values: &[f64],
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    finite_result(what, values)?;
    Ok(vector_out(py, values))
}

fn checked_matrix<'py>(
    py: Python<'py>,
    what: &str,
    m: &nalgebra::DMatrix<f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    finite_result(what, m.as_slice())?;
    Ok(matrix_out(py, m))
}

type Placement<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray2<f64>>);

/// A robot model from a URDF, with its work buffers. Methods take numpy arrays (or lists) and
/// return new float64 arrays.
#[pyclass(module = "stancekit", name = "Robot", frozen)]
pub(crate) struct PyRobot {
    pub(crate) model: rbd::Model,
    data: Mutex<rbd::Data>,
}

impl PyRobot {
    fn with_data<T>(
        &self,
        f: impl FnOnce(&rbd::Model, &mut rbd::Data) -> Result<T, rbd::RbdError>,
    ) -> PyResult<T> {
        // A poisoned lock only means another call failed midway; the buffers are rewritten by
        // every algorithm, so they are still usable.
        let mut data = self
            .data
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        f(&self.model, &mut data).map_err(errors::rbd)
    }

    fn q(&self, q: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
        vector(q, "q", self.model.nq)
    }

    fn v(&self, v: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<f64>> {
        vector(v, name, self.model.nv)
    }

    fn joint(&self, name: &str) -> PyResult<rbd::JointId> {
        self.model.joint_id(name).ok_or_else(|| {
            errors::InputError::new_err(format!(
                "joint: the robot has no joint {name:?} (see Robot.joint_names)"
            ))
        })
    }

    fn frame(&self, name: &str) -> PyResult<rbd::FrameId> {
        self.model.frame_id(name).ok_or_else(|| {
            errors::InputError::new_err(format!(
                "frame {name:?}: the robot {:?} has no frame of that name",
                self.model.name
            ))
        })
    }

    pub(crate) fn from_model(model: rbd::Model) -> Self {
        let data = Mutex::new(rbd::Data::new(&model));
        Self { model, data }
    }
}

#[pymethods]
impl PyRobot {
    /// Reads a URDF (fixed joints merged, Pinocchio's joint order).
    ///
    /// Parameters
    /// ----------
    /// path : str or PathLike
    ///     The URDF file. Meshes are not read.
    /// floating_base : bool, default True
    ///     A free-flyer root joint (7 q, 6 v) as Pinocchio's ``JointModelFreeFlyer``; otherwise
    ///     the root link is fixed to the world.
    ///
    /// Returns
    /// -------
    /// Robot
    ///
    /// Raises
    /// ------
    /// InputError
    ///     The file cannot be read or parsed, or an element is wrong (named).
    #[staticmethod]
    #[pyo3(signature = (path, floating_base = true))]
    fn from_urdf(path: PathBuf, floating_base: bool) -> PyResult<Self> {
        crate::errors::guard(|| {
            Ok(Self::from_model(
                rbd::Model::from_urdf_file(&path, floating_base).map_err(errors::rbd)?,
            ))
        })
    }

    /// A robot from URDF text (`source` names it in errors).
    #[staticmethod]
    #[pyo3(signature = (text, floating_base = true, source = "<string>"))]
    fn from_urdf_string(text: &str, floating_base: bool, source: &str) -> PyResult<Self> {
        crate::errors::guard(|| {
            Ok(Self::from_model(
                rbd::Model::from_urdf_str(text, floating_base, source).map_err(errors::rbd)?,
            ))
        })
    }

    /// Name of the robot (the URDF's).
    #[getter]
    fn name(&self) -> &str {
        &self.model.name
    }

    /// Length of q.
    #[getter]
    fn nq(&self) -> usize {
        self.model.nq
    }

    /// Length of v.
    #[getter]
    fn nv(&self) -> usize {
        self.model.nv
    }

    /// Total mass (kg).
    #[getter]
    fn mass(&self) -> f64 {
        self.model.mass()
    }

    /// Names of the joints with degrees of freedom, in q order (Pinocchio's order).
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.model
            .joint_names()
            .into_iter()
            .map(str::to_owned)
            .collect()
    }

    /// Index of joint `joint`'s first entry in q (Pinocchio's layout: with a floating base, q
    /// starts with the base position and quaternion x y z w, 7 entries).
    fn q_index(&self, joint: &str) -> PyResult<usize> {
        crate::errors::guard(|| self.joint(joint).map(|j| self.model.joints[j].idx_q))
    }

    /// Index of joint `joint`'s first entry in v (with a floating base, v starts with the base
    /// linear and angular velocity in the base frame, 6 entries).
    fn v_index(&self, joint: &str) -> PyResult<usize> {
        crate::errors::guard(|| self.joint(joint).map(|j| self.model.joints[j].idx_v))
    }

    /// Frame names (links and joints), in model order.
    #[getter]
    fn frame_names(&self) -> Vec<String> {
        self.model.frames.iter().map(|f| f.name.clone()).collect()
    }

    /// The neutral configuration (identity quaternion, zero joints), shape (nq,).
    fn neutral<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector_out(py, self.model.neutral().as_slice())
    }

    /// Centre of mass (m, world), shape (3,).
    fn com<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        crate::errors::guard(|| {
            let q = self.q(q)?;
            let c = self.with_data(|m, d| rbd::com(m, d, &q))?;
            checked_vector(py, "com", c.as_slice())
        })
    }

    /// CoM Jacobian (world), shape (3, nv): the CoM velocity is J v.
    fn com_jacobian<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        crate::errors::guard(|| {
            let q = self.q(q)?;
            self.with_data(|m, d| {
                rbd::com_jacobian(m, d, &q).map(|j| checked_matrix(py, "com_jacobian", j))
            })?
        })
    }

    /// CoM drift J_dot v (m/s^2, world), shape (3,): the CoM acceleration when the joint
    /// accelerations are zero.
    fn com_drift<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        crate::errors::guard(|| {
            let (q, v) = (self.q(q)?, self.v(v, "v")?);
            let c = self.with_data(|m, d| rbd::com_drift(m, d, &q, &v))?;
            checked_vector(py, "com_drift", c.as_slice())
        })
    }

    /// Joint-space mass matrix M(q) (CRBA).
    ///
    /// Parameters
    /// ----------
    /// q : array_like, shape (nq,)
    ///     Configuration: [base position (m), quaternion x y z w, joint positions (rad, m)].
    ///
    /// Returns
    /// -------
    /// numpy.ndarray, shape (nv, nv)
    ///     Symmetric, both triangles filled, as Pinocchio's ``crba`` after symmetrisation.
    fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        crate::errors::guard(|| {
            let q = self.q(q)?;
            self.with_data(|m, d| {
                rbd::crba(m, d, &q).map(|mm| checked_matrix(py, "mass_matrix", mm))
            })?
        })
    }

    /// Nonlinear effects C(q, v) v + g(q) (N, N m), shape (nv,).
    fn nonlinear_effects<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        crate::errors::guard(|| {
            let (q, v) = (self.q(q)?, self.v(v, "v")?);
            self.with_data(|m, d| {
                rbd::nonlinear_effects(m, d, &q, &v)
                    .map(|t| checked_vector(py, "nonlinear_effects", t.as_slice()))
            })?
        })
    }

    /// Generalized gravity g(q) (N, N m), shape (nv,).
    fn gravity<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        crate::errors::guard(|| {
            let q = self.q(q)?;
            self.with_data(|m, d| {
                rbd::generalized_gravity(m, d, &q)
                    .map(|t| checked_vector(py, "gravity", t.as_slice()))
            })?
        })
    }

    /// Inverse dynamics tau = M(q) a + C(q, v) v + g(q) (RNEA), shape (nv,).
    fn rnea<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        a: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        crate::errors::guard(|| {
            let (q, v, a) = (self.q(q)?, self.v(v, "v")?, self.v(a, "a")?);
            self.with_data(|m, d| {
                rbd::rnea(m, d, &q, &v, &a).map(|t| checked_vector(py, "rnea", t.as_slice()))
            })?
        })
    }

    /// Forward dynamics a = M^-1 (tau - C v - g), shape (nv,).
    fn forward_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        crate::errors::guard(|| {
            let (q, v, tau) = (self.q(q)?, self.v(v, "v")?, self.v(tau, "tau")?);
            self.with_data(|m, d| {
                rbd::forward_dynamics(m, d, &q, &v, &tau)
                    .map(|a| checked_vector(py, "forward_dynamics", a.as_slice()))
            })?
        })
    }

    /// q integrated along v for dt seconds on the configuration manifold (Pinocchio's
    /// `integrate(model, q, v * dt)`), shape (nq,).
    fn integrate<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        dt: f64,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        crate::errors::guard(|| {
            let (q, v) = (self.q(q)?, self.v(v, "v")?);
            crate::convert::finite(dt, "dt")?;
            let out = rbd::integrate(&self.model, &q, &v, dt).map_err(errors::rbd)?;
            Ok(vector_out(py, out.as_slice()))
        })
    }

    /// Placement of frame `name` in the world: (translation (3,) in m, rotation (3, 3)) with
    /// world_p = rotation @ frame_p + translation.
    fn frame_placement<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        name: &str,
    ) -> PyResult<Placement<'py>> {
        crate::errors::guard(|| {
            let q = self.q(q)?;
            let f = self.frame(name)?;
            let p = self.with_data(|m, d| {
                rbd::forward_kinematics(m, d, &q)?;
                Ok(rbd::frame_placement(m, d, f))
            })?;
            let r = nalgebra::DMatrix::from_fn(3, 3, |i, j| p.rotation[(i, j)]);
            Ok((
                checked_vector(py, "frame_placement", p.translation.as_slice())?,
                checked_matrix(py, "frame_placement", &r)?,
            ))
        })
    }

    /// Jacobian of frame `name`, world-aligned at the frame origin (Pinocchio's
    /// LOCAL_WORLD_ALIGNED), shape (6, nv), rows [linear; angular].
    fn frame_jacobian<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        name: &str,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        crate::errors::guard(|| {
            let q = self.q(q)?;
            let f = self.frame(name)?;
            self.with_data(|m, d| {
                rbd::frame_jacobian(m, d, &q, f).map(|j| checked_matrix(py, "frame_jacobian", j))
            })?
        })
    }

    /// Classical acceleration of frame `name`'s origin when a = 0 (J_dot v), world-aligned,
    /// shape (6,), [linear (m/s^2); angular (rad/s^2)].
    fn frame_drift<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        name: &str,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        crate::errors::guard(|| {
            let (q, v) = (self.q(q)?, self.v(v, "v")?);
            let f = self.frame(name)?;
            let a = self.with_data(|m, d| rbd::frame_drift(m, d, &q, &v, f))?;
            checked_vector(py, "frame_drift", a.as_slice())
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "Robot(name={:?}, nq={}, nv={}, mass={:.3} kg)",
            self.model.name,
            self.model.nq,
            self.model.nv,
            self.model.mass()
        )
    }
}
