//! `Stance` and `Motion`: the stance and motion files of `stancekit-files`.

use std::path::PathBuf;

use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors;

/// A multi-contact stance: the robot's mass, gravity, contacts and CoM bounds (SI units, world
/// frame z up, gravity along -z). Immutable; build one with `Stance.from_file` or `Stance.from_dict`.
#[pyclass(module = "stancekit", name = "Stance", frozen, eq)]
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct PyStance {
    pub(crate) inner: geom::Stance,
}

#[pymethods]
impl PyStance {
    /// Reads a stance file (TOML or JSON, by extension). Releases the GIL.
    ///
    /// Parameters
    /// ----------
    /// path : str or PathLike
    ///     A ``.toml`` or ``.json`` stance file (SI units, world frame z up).
    ///
    /// Returns
    /// -------
    /// Stance
    ///
    /// Raises
    /// ------
    /// InputError
    ///     The file cannot be read, or a field is wrong; the message names the file, the line
    ///     (TOML), the field path (``contacts[1].friction``) and what was wrong.
    #[staticmethod]
    fn from_file(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        crate::errors::guard(|| {
            let inner = py
                .detach(|| files::read_stance(&path))
                .map_err(errors::input)?;
            Ok(Self { inner })
        })
    }

    /// A stance from a dict with the structure of a stance file.
    ///
    /// Parameters
    /// ----------
    /// d : dict
    ///     ``name``, ``mass`` (kg), optional ``gravity`` (m/s^2), ``contacts`` (each with ``name``,
    ///     ``friction``, ``points`` (m, world) and ``normal`` or ``normals``, optional
    ///     ``max_force`` (N), ``max_torque`` (N m), ``torque_point`` (m)) and optional
    ///     ``com_bounds``. Lists or numpy arrays.
    ///
    /// Returns
    /// -------
    /// Stance
    ///
    /// Raises
    /// ------
    /// InputError
    ///     A missing, unknown or wrong field, named by its path (``contacts[1].friction``).
    #[staticmethod]
    fn from_dict(d: &Bound<'_, PyAny>) -> PyResult<Self> {
        crate::errors::guard(|| {
            let plain = plain(d)?;
            let mut de = pythonize::Depythonizer::from_object(&plain);
            let file: files::StanceFile =
                serde_path_to_error::deserialize(&mut de).map_err(|e| {
                    let field = e.path().to_string();
                    let field = if field == "." {
                        String::new()
                    } else {
                        format!("{field}: ")
                    };
                    errors::InputError::new_err(format!("<dict>: {field}{}", e.inner()))
                })?;
            let inner = file
                .into_stance()
                .map_err(|e| errors::InputError::new_err(format!("<dict>: {e}")))?;
            Ok(Self { inner })
        })
    }

    /// The stance as a dict with the structure of a stance file (plain lists and floats).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::errors::guard(|| {
            pythonize::pythonize(py, &files::StanceFile::from(&self.inner)).map_err(errors::input)
        })
    }

    /// Writes the stance to a file (TOML or JSON, by extension), atomically.
    fn to_file(&self, path: PathBuf) -> PyResult<()> {
        crate::errors::guard(|| {
            let format = files::Format::from_path(&path).map_err(errors::input)?;
            let text = files::to_string(&self.inner, format).map_err(errors::input)?;
            files::write_atomic(&path, text.as_bytes()).map_err(errors::input)
        })
    }

    /// Name of the stance.
    #[getter]
    fn name(&self) -> &str {
        &self.inner.name
    }

    /// Robot mass (kg).
    #[getter]
    fn mass(&self) -> f64 {
        self.inner.mass
    }

    /// Gravity (m/s^2, along -z).
    #[getter]
    fn gravity(&self) -> f64 {
        self.inner.gravity
    }

    /// Weight m g (N).
    #[getter]
    fn weight(&self) -> f64 {
        self.inner.weight()
    }

    /// Names of the contacts, in order.
    #[getter]
    fn contact_names(&self) -> Vec<String> {
        self.inner.contacts.iter().map(|c| c.name.clone()).collect()
    }

    /// The stance without the named contact.
    fn without_contact(&self, name: &str) -> PyResult<Self> {
        crate::errors::guard(|| {
            let i = contact_index(&self.inner, name)?;
            Ok(Self {
                inner: self.inner.without_contact(i),
            })
        })
    }

    /// The stance with the named contact's force norm limited to `gamma` m g (N), paper eq. 9.
    fn with_force_limit(&self, name: &str, gamma: f64) -> PyResult<Self> {
        crate::errors::guard(|| {
            let i = contact_index(&self.inner, name)?;
            if !(gamma.is_finite() && gamma >= 0.0) {
                return Err(pyo3::exceptions::PyValueError::new_err(format!(
                    "gamma: {gamma} must be finite and >= 0"
                )));
            }
            Ok(Self {
                inner: self.inner.with_force_fraction(i, gamma),
            })
        })
    }

    /// The stance moved by `offset` (m, world xyz): contacts, torque points and CoM bounds.
    fn translated(&self, offset: &Bound<'_, PyAny>) -> PyResult<Self> {
        crate::errors::guard(|| {
            let o = crate::convert::vector(offset, "offset", 3)?;
            Ok(Self {
                inner: self
                    .inner
                    .translated(&nalgebra::Vector3::new(o[0], o[1], o[2])),
            })
        })
    }

    fn __len__(&self) -> usize {
        self.inner.contacts.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "Stance(name={:?}, mass={} kg, contacts={:?})",
            self.inner.name,
            self.inner.mass,
            self.contact_names()
        )
    }
}

/// `obj` with numpy arrays and scalars turned into lists and floats (`tolist()`), inside dicts,
/// lists and tuples, so that the deserializer sees plain Python values.
/// Deepest nesting of dicts and lists accepted from Python (a stance needs five levels); deeper,
/// or a list that contains itself, is an input error rather than a stack overflow.
const MAX_DEPTH: usize = 64;

fn plain<'py>(obj: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    plain_at(obj, 0, "")
}

/// A copy of `obj` in plain dicts, lists and numbers, refusing booleans (Python's `True` is
/// also the integer 1, which a number field would take; a stance holds no booleans), at most
/// `MAX_DEPTH` levels deep. `path` is the field path so far, for messages.
fn plain_at<'py>(obj: &Bound<'py, PyAny>, depth: usize, path: &str) -> PyResult<Bound<'py, PyAny>> {
    use pyo3::types::{PyBool, PyList, PyTuple};
    let py = obj.py();
    let nested = obj.cast::<PyDict>().is_ok()
        || obj.is_instance_of::<PyList>()
        || obj.is_instance_of::<PyTuple>();
    if nested && depth >= MAX_DEPTH {
        return Err(errors::InputError::new_err(format!(
            "<dict>: nested deeper than {MAX_DEPTH} levels (or a list or dict that contains itself)"
        )));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let out = PyDict::new(py);
        for (k, v) in d.iter() {
            let key = k.str().map(|s| s.to_string()).unwrap_or_default();
            let child = if path.is_empty() {
                key
            } else {
                format!("{path}.{key}")
            };
            out.set_item(k, plain_at(&v, depth + 1, &child)?)?;
        }
        return Ok(out.into_any());
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let items = obj
            .try_iter()?
            .enumerate()
            .map(|(i, x)| plain_at(&x?, depth + 1, &format!("{path}[{i}]")))
            .collect::<PyResult<Vec<_>>>()?;
        return Ok(PyList::new(py, items)?.into_any());
    }
    let numpy_type = obj
        .get_type()
        .module()
        .is_ok_and(|m| m.to_string().starts_with("numpy"));
    let boolean = obj.is_instance_of::<PyBool>()
        || (numpy_type
            && obj
                .getattr("dtype")
                .and_then(|d| d.getattr("kind"))
                .and_then(|k| k.extract::<String>())
                .is_ok_and(|k| k == "b"));
    if boolean {
        return Err(errors::InputError::new_err(format!(
            "<dict>: {path}: {} is a boolean; a stance holds numbers and names only",
            obj.repr()?
        )));
    }
    if numpy_type && obj.hasattr("tolist")? {
        return plain_at(&obj.call_method0("tolist")?, depth, path);
    }
    Ok(obj.clone())
}

pub(crate) fn contact_index(stance: &geom::Stance, name: &str) -> PyResult<usize> {
    stance.contact_index(name).ok_or_else(|| {
        let names: Vec<&str> = stance.contacts.iter().map(|c| c.name.as_str()).collect();
        errors::InputError::new_err(format!(
            "contact {name:?}: the stance has no contact of that name (it has {names:?})"
        ))
    })
}

/// A motion: stances in order, consecutive ones differing by one contact, and the precompute
/// settings of its file.
#[pyclass(module = "stancekit", name = "Motion", frozen)]
#[derive(Debug, Clone)]
pub(crate) struct PyMotion {
    pub(crate) inner: files::Motion,
}

#[pymethods]
impl PyMotion {
    /// Reads a motion file (TOML or JSON, by extension). Releases the GIL.
    ///
    /// Parameters
    /// ----------
    /// path : str or PathLike
    ///     Contacts defined once, then the stances naming their active contacts.
    ///
    /// Returns
    /// -------
    /// Motion
    ///
    /// Raises
    /// ------
    /// InputError
    ///     Naming the file, line and field (an unknown contact, two consecutive stances that
    ///     differ by more than one contact, a bad value).
    #[staticmethod]
    fn from_file(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        crate::errors::guard(|| {
            let inner = py
                .detach(|| files::read_motion(&path))
                .map_err(errors::input)?;
            Ok(Self { inner })
        })
    }

    /// Name of the motion.
    #[getter]
    fn name(&self) -> &str {
        &self.inner.name
    }

    /// The stances, in order.
    #[getter]
    fn stances(&self) -> Vec<PyStance> {
        self.inner
            .stances
            .iter()
            .map(|s| PyStance { inner: s.clone() })
            .collect()
    }

    /// Robot URDF path as written in the file (relative to it), or None.
    #[getter]
    fn robot(&self) -> Option<&str> {
        self.inner.robot.as_deref()
    }

    /// The file's precompute settings: precision (m^2), gammas, gamma_contacts, outputs.
    #[getter]
    fn settings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        crate::errors::guard(|| {
            let s = &self.inner.settings;
            let d = PyDict::new(py);
            d.set_item("precision", s.precision)?;
            d.set_item("gammas", s.gammas.clone())?;
            d.set_item("gamma_contacts", s.gamma_contacts.clone())?;
            let outputs = pythonize::pythonize(py, &s.outputs).map_err(errors::input)?;
            d.set_item("outputs", outputs)?;
            Ok(d)
        })
    }

    fn __len__(&self) -> usize {
        self.inner.stances.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "Motion(name={:?}, stances={})",
            self.inner.name,
            self.inner.stances.len()
        )
    }
}
