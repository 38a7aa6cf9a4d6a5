//! Stance libraries (MCAP): `read_library` and `precompute`.

use std::collections::BTreeMap;
use std::path::PathBuf;

use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyBytes;

use crate::convert::{count, pairs_out, vector_out, xy_out};
use crate::errors;
use crate::morph::PyMorph;
use crate::stance::PyStance;

/// One polygon of a library: a stance's polygon (`kind` "stance"), the polygon without a contact
/// ("without_contact") or a force-restricted one ("restricted", with `gamma`).
#[pyclass(module = "stancekit", name = "LibraryPolygon", frozen, get_all)]
#[derive(Debug)]
pub(crate) struct PyLibraryPolygon {
    /// Index of the stance.
    stance: usize,
    /// "stance", "without_contact" or "restricted".
    kind: String,
    /// The contact removed or limited ("" for a stance's own polygon).
    contact: String,
    /// Force fraction gamma of a restricted polygon (0 otherwise).
    gamma: f64,
    /// Inner vertices (m, world xy), shape (N, 2), counter-clockwise.
    vertices: Py<PyArray2<f64>>,
    /// Outer vertices (m, world xy), shape (M, 2).
    outer_vertices: Py<PyArray2<f64>>,
    /// Inner area (m^2).
    area: f64,
    /// Outer area (m^2).
    outer_area: f64,
    /// SOCPs solved.
    solves: usize,
    /// Whether the precision was reached.
    converged: bool,
}

#[pymethods]
impl PyLibraryPolygon {
    fn __repr__(&self) -> String {
        format!(
            "LibraryPolygon(stance={}, kind={:?}, contact={:?}, gamma={}, area={:.6})",
            self.stance, self.kind, self.contact, self.gamma, self.area
        )
    }
}

/// One morph of a library: a contact's removal ("removal", from the stance's polygon to the one
/// without the contact) or a transition ("transition", from stance `stance` to the next).
#[pyclass(module = "stancekit", name = "LibraryMorph", frozen)]
#[derive(Debug)]
pub(crate) struct PyLibraryMorph {
    /// "removal" or "transition".
    #[pyo3(get)]
    kind: String,
    /// Index of the (first) stance.
    #[pyo3(get)]
    stance: usize,
    /// The contact removed ("" for a transition).
    #[pyo3(get)]
    contact: String,
    /// Start points (m), shape (K, 2).
    #[pyo3(get)]
    start_points: Py<PyArray2<f64>>,
    /// Target points (m), shape (K, 2).
    #[pyo3(get)]
    target_points: Py<PyArray2<f64>>,
    /// Matched (start point, target vertex), int64 shape (P, 2).
    #[pyo3(get)]
    pairs: Py<PyArray2<i64>>,
    /// Assignment optimum (m).
    #[pyo3(get)]
    cost: f64,
    morph: morph::Morph,
}

#[pymethods]
impl PyLibraryMorph {
    /// The saved morph as a `Morph` (its `at` and `edges` evaluate it without recomputing).
    fn to_morph(&self) -> PyMorph {
        PyMorph {
            inner: self.morph.clone(),
        }
    }

    fn __repr__(&self) -> String {
        format!(
            "LibraryMorph(kind={:?}, stance={}, contact={:?}, correspondences={})",
            self.kind,
            self.stance,
            self.contact,
            self.morph.len()
        )
    }
}

/// The kappa-gamma table of one contact of one stance.
#[pyclass(module = "stancekit", name = "LibraryKappaGamma", frozen, get_all)]
#[derive(Debug)]
pub(crate) struct PyLibraryKappaGamma {
    /// Index of the stance.
    stance: usize,
    /// The contact whose force is limited.
    contact: String,
    /// Force fractions gamma, shape (G,).
    gammas: Py<PyArray1<f64>>,
    /// kappa per gamma; None where the restricted region has no area.
    kappas: Vec<Option<f64>>,
    /// Restricted polygon area (m^2) per gamma; None where it has no area.
    areas: Vec<Option<f64>>,
}

#[pymethods]
impl PyLibraryKappaGamma {
    fn __repr__(&self) -> String {
        format!(
            "LibraryKappaGamma(stance={}, contact={:?}, rows={})",
            self.stance,
            self.contact,
            self.kappas.len()
        )
    }
}

/// A stance library read back: stances, polygons, morphs, kappa-gamma tables, metadata and
/// attachments (the motion file and the robot URDF, byte for byte).
#[pyclass(module = "stancekit", name = "Library", frozen, get_all)]
#[derive(Debug)]
pub(crate) struct PyLibrary {
    /// Name of the motion.
    name: String,
    /// The stances, in order.
    stances: Vec<PyStance>,
    /// Every polygon.
    polygons: Vec<Py<PyLibraryPolygon>>,
    /// Every morph.
    morphs: Vec<Py<PyLibraryMorph>>,
    /// Every kappa-gamma table.
    kappa_gamma: Vec<Py<PyLibraryKappaGamma>>,
    /// The file's metadata.
    metadata: BTreeMap<String, String>,
    /// Attachment name to bytes.
    attachments: BTreeMap<String, Py<PyBytes>>,
}

#[pymethods]
impl PyLibrary {
    fn __repr__(&self) -> String {
        format!(
            "Library(name={:?}, stances={}, polygons={}, morphs={})",
            self.name,
            self.stances.len(),
            self.polygons.len(),
            self.morphs.len()
        )
    }
}

/// Reads a stance library (MCAP) written by ``stancekit precompute`` or ``precompute``.
///
/// Releases the GIL while reading.
///
/// Parameters
/// ----------
/// path : str or PathLike
///
/// Returns
/// -------
/// Library
///     Stances, polygons (m, world xy), morphs, kappa-gamma tables, metadata and attachments.
///
/// Raises
/// ------
/// InputError
///     The file cannot be read or is not a stance library.
#[pyfunction]
pub(crate) fn read_library(py: Python<'_>, path: PathBuf) -> PyResult<PyLibrary> {
    crate::errors::guard(|| {
        let c = py
            .detach(|| library::read(&path))
            .map_err(errors::library)?;
        let where_ = path.display().to_string();
        let mut stances = Vec::with_capacity(c.stances.len());
        for s in &c.stances {
            let inner = s.stance.clone().into_stance().map_err(|e| {
                errors::InputError::new_err(format!("{where_}: stance {}: {e}", s.index))
            })?;
            stances.push(PyStance { inner });
        }
        let polygons = c
            .polygons
            .iter()
            .map(|p| {
                Py::new(
                    py,
                    PyLibraryPolygon {
                        stance: p.stance,
                        kind: p.kind.clone(),
                        contact: p.contact.clone(),
                        gamma: p.gamma,
                        vertices: xy_out(py, &p.polygon.vertices).unbind(),
                        outer_vertices: xy_out(py, &p.polygon.outer_vertices).unbind(),
                        area: p.polygon.area,
                        outer_area: p.polygon.outer_area,
                        solves: p.polygon.solves,
                        converged: p.polygon.converged,
                    },
                )
            })
            .collect::<PyResult<_>>()?;
        let mut morphs = Vec::with_capacity(c.morphs.len());
        for m in &c.morphs {
            let pts = |v: &[[f64; 2]]| {
                v.iter()
                    .map(|p| geom::Point2::new(p[0], p[1]))
                    .collect::<Vec<_>>()
            };
            let pairs: Vec<(usize, usize)> = m.pairs.iter().map(|p| (p[0], p[1])).collect();
            let morph = morph::Morph::from_correspondences(
                pts(&m.start_points),
                pts(&m.target_points),
                &pairs,
                m.cost,
            )
            .map_err(|e| {
                errors::InputError::new_err(format!(
                    "{where_}: {} morph of stance {}: {e}",
                    m.kind, m.stance
                ))
            })?;
            morphs.push(Py::new(
                py,
                PyLibraryMorph {
                    kind: m.kind.clone(),
                    stance: m.stance,
                    contact: m.contact.clone(),
                    start_points: xy_out(py, &m.start_points).unbind(),
                    target_points: xy_out(py, &m.target_points).unbind(),
                    pairs: pairs_out(py, &pairs).unbind(),
                    cost: m.cost,
                    morph,
                },
            )?);
        }
        let kappa_gamma = c
            .kappa_gamma
            .iter()
            .map(|k| {
                Py::new(
                    py,
                    PyLibraryKappaGamma {
                        stance: k.stance,
                        contact: k.contact.clone(),
                        gammas: vector_out(py, &k.gammas).unbind(),
                        kappas: k.kappas.clone(),
                        areas: k.areas.clone(),
                    },
                )
            })
            .collect::<PyResult<_>>()?;
        let attachments = c
            .attachments
            .iter()
            .zip(&c.attachment_data)
            .map(|((name, _), data)| (name.clone(), PyBytes::new(py, data).unbind()))
            .collect();
        let name = c.metadata.get("motion").cloned().unwrap_or_default();
        Ok(PyLibrary {
            name,
            stances,
            polygons,
            morphs,
            kappa_gamma,
            metadata: c.metadata,
            attachments,
        })
    })
}

/// Checks that `output` may be written by a run reading `inputs` (never one of them, a link, a
/// folder or a device) and makes its folder, before any work (`stancekit.distributed`).
#[pyfunction]
pub(crate) fn _check_output(output: PathBuf, inputs: Vec<PathBuf>) -> PyResult<()> {
    crate::errors::guard(|| {
        let refs: Vec<&std::path::Path> = inputs.iter().map(PathBuf::as_path).collect();
        files::prepare_output(&output, &refs, &[]).map_err(errors::input)
    })
}

/// Merges the shards of one motion into the library an unsharded run writes, byte for byte, as
/// ``stancekit merge`` does. Releases the GIL.
///
/// Parameters
/// ----------
/// parts : list of str or PathLike
///     The files written by ``precompute(..., shard=(k, n))`` for every k of one n, in any order.
/// output : str or PathLike
///     The library to write (atomically; never one of the parts).
///
/// Raises
/// ------
/// InputError
///     Parts of different computations (motion, robot, settings), a missing or doubled stance,
///     a damaged part, or an output that may not be written.
#[pyfunction]
pub(crate) fn merge(py: Python<'_>, parts: Vec<PathBuf>, output: PathBuf) -> PyResult<()> {
    crate::errors::guard(|| {
        let refs: Vec<&std::path::Path> = parts.iter().map(PathBuf::as_path).collect();
        py.detach(|| library::merge_files(&refs, &output))
            .map_err(errors::input)
    })
}

/// Precomputes the stance library of a motion file to MCAP, as ``stancekit precompute`` does.
///
/// Every stance's polygon, the polygon without each contact and the morph to it, the
/// force-restricted polygons and kappa-gamma tables for the gammas, and the morphs between
/// consecutive stances. The file is written atomically. Releases the GIL; the work runs on all
/// cores.
///
/// Parameters
/// ----------
/// motion : str or PathLike
///     Motion file (TOML or JSON).
/// output : str or PathLike
///     The MCAP file to write.
/// precision : float, optional
///     Polygon precision (m^2), instead of the file's.
/// gammas : array_like, optional
///     Force fractions, instead of the file's.
/// outputs : list of str, optional
///     Any of "removals", "restricted", "transitions", instead of the file's.
/// shard : (int, int), optional
///     (k, n): compute only the k-th of n slices, for ``stancekit merge``.
///
/// Returns
/// -------
/// dict
///     Counts written: {"stances", "polygons", "transitions"}.
///
/// Raises
/// ------
/// InputError
///     A bad motion file, robot file or setting.
/// NoEquilibriumError
///     A stance has no static equilibrium.
#[pyfunction]
#[pyo3(signature = (motion, output, precision = None, gammas = None, outputs = None, shard = None))]
pub(crate) fn precompute(
    py: Python<'_>,
    motion: PathBuf,
    output: PathBuf,
    precision: Option<f64>,
    gammas: Option<&Bound<'_, PyAny>>,
    outputs: Option<Vec<String>>,
    shard: Option<(i64, i64)>,
) -> PyResult<BTreeMap<&'static str, usize>> {
    crate::errors::guard(|| {
        let input = py
            .detach(|| library::read_motion_input(&motion))
            .map_err(errors::input)?;
        let mut settings = library::Settings::from_motion(&input.motion.settings);
        if let Some(p) = precision {
            settings.polygon.precision = p;
        }
        settings.polygon.validate().map_err(errors::polygon)?;
        if let Some(g) = gammas {
            settings.gammas = crate::convert::values(g, "gammas")?;
            if let Some(g) = settings.gammas.iter().find(|g| **g < 0.0) {
                return Err(pyo3::exceptions::PyValueError::new_err(format!(
                    "gammas: {g} must be >= 0"
                )));
            }
        }
        if let Some(o) = outputs {
            settings.outputs = o
            .iter()
            .map(|name| {
                pythonize::depythonize::<files::Output>(&pyo3::types::PyString::new(py, name)).map_err(|_| {
                    pyo3::exceptions::PyValueError::new_err(format!(
                        "outputs: {name:?} is not one of \"removals\", \"restricted\", \"transitions\""
                    ))
                })
            })
            .collect::<PyResult<_>>()?;
        }
        let mut meta = input.meta;
        meta.shard = shard
            .map(|(k, n)| Ok::<_, PyErr>((count(k, "shard[0]")?, count(n, "shard[1]")?)))
            .transpose()?;
        if let Some(dir) = output.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| {
                errors::InputError::new_err(format!("{}: cannot create folder: {e}", dir.display()))
            })?;
        }
        let m = &input.motion;
        let summary = py
            .detach(|| {
                library::precompute_to_file(
                    &m.name,
                    &m.stances,
                    &settings,
                    meta.shard,
                    &meta,
                    &output,
                    &|_, _| {},
                )
            })
            .map_err(errors::library)?;
        Ok(BTreeMap::from([
            ("stances", summary.stances),
            ("polygons", summary.polygons),
            ("transitions", summary.transitions),
        ]))
    })
}
