//! Stability polygons (`stancekit-polygon`) and the kappa-gamma relation (`stancekit-transition`).

use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;

use crate::convert::{points_out, values, vector_out};
use crate::errors;
use crate::morph::PyMorph;
use crate::stance::{contact_index, PyStance};

/// A static stability polygon: the region of CoM positions (m, world xy) that the contact forces
/// can hold in static equilibrium lies between `vertices` (inner approximation, counter-clockwise)
/// and `outer_vertices` (outer approximation).
#[pyclass(module = "stancekit", name = "Polygon", frozen)]
#[derive(Debug, Clone)]
pub(crate) struct PyPolygon {
    pub(crate) inner: polygon::StabilityPolygon,
}

#[pymethods]
impl PyPolygon {
    /// Inner vertices (m, world xy), shape (N, 2), counter-clockwise, first not repeated.
    #[getter]
    fn vertices<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        points_out(py, &self.inner.vertices)
    }

    /// Outer vertices (m, world xy), shape (M, 2), counter-clockwise.
    #[getter]
    fn outer_vertices<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        points_out(py, &self.inner.outer_vertices)
    }

    /// Area of the inner polygon (m^2); 0 for a point or a segment.
    #[getter]
    fn area(&self) -> f64 {
        self.inner.area
    }

    /// Area of the outer polygon (m^2).
    #[getter]
    fn outer_area(&self) -> f64 {
        self.inner.outer_area
    }

    /// Refinement iterations after the four initial directions.
    #[getter]
    fn iterations(&self) -> usize {
        self.inner.iterations
    }

    /// Support problems solved (one per direction).
    #[getter]
    fn solves(&self) -> usize {
        self.inner.solves
    }

    /// Of those, the ones Clarabel solved although the dual solver had the stance.
    #[getter]
    fn fallbacks(&self) -> usize {
        self.inner.fallbacks
    }

    /// Of the solves, the ones the dual solver answered by Newton's method from a neighbouring
    /// direction's answer.
    #[getter]
    fn newton_solves(&self) -> usize {
        self.inner.newton_solves
    }

    /// Of the solves, the ones the dual solver answered by Newton's method from its
    /// interior-point iterate part way (the rest of its answers are the interior-point method's).
    #[getter]
    fn handoff_solves(&self) -> usize {
        self.inner.handoff_solves
    }

    /// Of the solves, the ones answered in closed form, without a solver (solver "auto" on a
    /// stance whose points lie on one horizontal plane, with no force or torque limits and box
    /// CoM bounds only: the region is then the hull of the points, m, world xy, clipped by the
    /// boxes). Either all the solves or none.
    #[getter]
    fn closed_form_solves(&self) -> usize {
        self.inner.closed_form_solves
    }

    /// Whether the precision was reached before `max_iterations`.
    #[getter]
    fn converged(&self) -> bool {
        self.inner.converged
    }

    /// Largest distance (m) from an outer corner to the inner polygon (a Hausdorff bound).
    #[getter]
    fn max_gap_distance(&self) -> f64 {
        self.inner.max_gap_distance
    }

    /// Unit search directions solved (world xy), shape (S, 2), by angle.
    #[getter]
    fn support_directions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let d: Vec<geom::Point2<f64>> = self
            .inner
            .supports
            .iter()
            .map(|s| geom::Point2::from(s.direction))
            .collect();
        points_out(py, &d)
    }

    /// The extreme stable CoM for each support direction (m, world xy), shape (S, 2).
    #[getter]
    fn support_points<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let p: Vec<geom::Point2<f64>> = self.inner.supports.iter().map(|s| s.point).collect();
        points_out(py, &p)
    }

    /// Whether the CoM ground projection `point` (m, world xy) is inside the inner polygon
    /// (boundary included, within 1e-12 m).
    fn contains(&self, point: &Bound<'_, PyAny>) -> PyResult<bool> {
        crate::errors::guard(|| {
            let p = crate::convert::vector(point, "point", 2)?;
            Ok(match self.inner.inner() {
                Ok(poly) => poly.contains(&geom::Point2::new(p[0], p[1])),
                Err(_) => false,
            })
        })
    }

    fn __len__(&self) -> usize {
        self.inner.vertices.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "Polygon(vertices={}, area={:.6} m^2, outer_area={:.6} m^2, solves={})",
            self.inner.vertices.len(),
            self.inner.area,
            self.inner.outer_area,
            self.inner.solves
        )
    }
}

fn settings(
    precision: f64,
    max_iterations: i64,
    distance_tolerance: Option<f64>,
    solver: &str,
) -> PyResult<polygon::Settings> {
    let solver = match solver {
        "auto" => polygon::SupportSolver::Auto,
        "dual" => polygon::SupportSolver::Dual,
        "clarabel" => polygon::SupportSolver::Clarabel,
        other => {
            return Err(errors::InputError::new_err(format!(
                "solver: {other:?} is not \"auto\", \"dual\" or \"clarabel\""
            )))
        }
    };
    let s = polygon::Settings {
        precision,
        max_iterations: crate::convert::count(max_iterations, "max_iterations")?,
        distance_tolerance,
        solver,
        ..polygon::Settings::default()
    };
    s.validate().map_err(errors::polygon)?;
    Ok(s)
}

/// The static stability polygon of a stance.
///
/// Bretl and Lall's iterative projection with one support problem per search direction (exact
/// friction cones, force and torque limits, CoM bounds). Releases the GIL while it runs.
///
/// Parameters
/// ----------
/// stance : Stance
///     The contacts, mass and CoM bounds.
/// precision : float, default 1e-3
///     Stop when the outer area minus the inner area is below this (m^2).
/// max_iterations : int, default 200
///     Refinement steps at most after the four initial directions.
/// distance_tolerance : float, optional
///     Also refine until every outer corner is within this distance (m) of the inner polygon
///     (default 0.05 sqrt(precision)).
/// solver : {"auto", "dual", "clarabel"}, default "auto"
///     The support problems' solver: the dual interior-point method (each answer certified by
///     its contact forces, Clarabel for what it cannot certify), Clarabel for every direction,
///     or "auto": the closed form on one horizontal plane (points at one height, no force or
///     torque limits, box CoM bounds only: the hull of the points clipped by the boxes), else the
///     dual where every contact has friction or its problem has at most 16 unknowns, else
///     Clarabel.
///
/// Returns
/// -------
/// Polygon
///     Inner and outer approximations (m, world xy); the true region lies between them.
///
/// Raises
/// ------
/// NoEquilibriumError
///     No CoM position can be held in static equilibrium.
/// UnboundedError
///     The region has no end in some direction (add a ``com_bounds`` entry).
/// SolverError
///     A support SOCP stopped short.
/// InputError
///     A setting is out of range.
#[pyfunction]
#[pyo3(signature = (stance, precision = 1e-3, max_iterations = 200, distance_tolerance = None, solver = "auto"))]
pub(crate) fn stability_polygon(
    py: Python<'_>,
    stance: &PyStance,
    precision: f64,
    max_iterations: i64,
    distance_tolerance: Option<f64>,
    solver: &str,
) -> PyResult<PyPolygon> {
    crate::errors::guard(|| {
        let s = settings(precision, max_iterations, distance_tolerance, solver)?;
        let stance = &stance.inner;
        match py
            .detach(|| polygon::compute(stance, &s))
            .map_err(errors::polygon)?
        {
            Some(inner) => Ok(PyPolygon { inner }),
            None => Err(errors::NoEquilibriumError::new_err(format!(
                "stance {:?}: no CoM position has a static equilibrium",
                stance.name
            ))),
        }
    })
}

/// Force-restricted polygons (paper eq. 9).
///
/// The polygon of ``stance`` with the force norm of one contact limited to gamma m g (N), for
/// each gamma; gamma = 0 is the stance without the contact. Releases the GIL.
///
/// Parameters
/// ----------
/// stance : Stance
/// contact : str
///     Name of the contact whose force is limited.
/// gammas : array_like, shape (G,)
///     Force fractions, each >= 0.
/// precision : float, default 1e-3
///     Polygon precision (m^2).
/// max_iterations : int, default 200
///
/// Returns
/// -------
/// list of Polygon or None
///     In the order of ``gammas``; None where no equilibrium exists at that limit.
#[pyfunction]
#[pyo3(signature = (stance, contact, gammas, precision = 1e-3, max_iterations = 200))]
pub(crate) fn force_limited_polygons(
    py: Python<'_>,
    stance: &PyStance,
    contact: &str,
    gammas: &Bound<'_, PyAny>,
    precision: f64,
    max_iterations: i64,
) -> PyResult<Vec<Option<PyPolygon>>> {
    crate::errors::guard(|| {
        let s = settings(precision, max_iterations, None, "auto")?;
        let gammas = values(gammas, "gammas")?;
        let index = contact_index(&stance.inner, contact)?;
        let stance = &stance.inner;
        let r = py
            .detach(|| polygon::force_limited(stance, index, &gammas, &s))
            .map_err(errors::polygon)?;
        Ok(r.into_iter()
            .map(|p| p.map(|inner| PyPolygon { inner }))
            .collect())
    })
}

/// The kappa-gamma relation of one contact (paper section V.A, Fig. 4).
#[pyclass(module = "stancekit", name = "KappaGamma", frozen)]
#[derive(Debug, Clone)]
pub(crate) struct PyKappaGamma {
    inner: transition::KappaGamma,
    contact: String,
}

#[pymethods]
impl PyKappaGamma {
    /// Name of the contact whose force is limited.
    #[getter]
    fn contact(&self) -> &str {
        &self.contact
    }

    /// P_s: the polygon with every contact.
    #[getter]
    fn p_s(&self) -> PyPolygon {
        PyPolygon {
            inner: self.inner.p_s.clone(),
        }
    }

    /// P_d: the polygon without the contact.
    #[getter]
    fn p_d(&self) -> PyPolygon {
        PyPolygon {
            inner: self.inner.p_d.clone(),
        }
    }

    /// The morph from P_s to P_d.
    #[getter]
    fn morph(&self) -> PyMorph {
        PyMorph {
            inner: self.inner.morph.clone(),
        }
    }

    /// Force fractions gamma, shape (G,).
    #[getter]
    fn gammas<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector_out(
            py,
            &self.inner.rows.iter().map(|r| r.gamma).collect::<Vec<_>>(),
        )
    }

    /// kappa whose morph area matches each restricted polygon's area, shape (G,).
    #[getter]
    fn kappas<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector_out(
            py,
            &self.inner.rows.iter().map(|r| r.kappa).collect::<Vec<_>>(),
        )
    }

    /// Areas of the restricted polygons (m^2), shape (G,).
    #[getter]
    fn restricted_areas<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector_out(
            py,
            &self
                .inner
                .rows
                .iter()
                .map(|r| r.restricted_area)
                .collect::<Vec<_>>(),
        )
    }

    /// Areas of the morph at each kappa (m^2), shape (G,).
    #[getter]
    fn morph_areas<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector_out(
            py,
            &self
                .inner
                .rows
                .iter()
                .map(|r| r.morph_area)
                .collect::<Vec<_>>(),
        )
    }

    /// Vertices of each restricted polygon (m, world xy), a list of (N, 2) arrays.
    #[getter]
    fn restricted<'py>(&self, py: Python<'py>) -> Vec<Bound<'py, PyArray2<f64>>> {
        self.inner
            .rows
            .iter()
            .map(|r| points_out(py, r.restricted.vertices()))
            .collect()
    }

    fn __repr__(&self) -> String {
        format!(
            "KappaGamma(contact={:?}, rows={})",
            self.contact,
            self.inner.rows.len()
        )
    }
}

/// The kappa-gamma relation of one contact (paper section V.A, Fig. 4).
///
/// P_s (every contact), P_d (without the contact), the morph between them, the force-restricted
/// polygon for each gamma and the kappa whose morph has the same area. Releases the GIL.
///
/// Parameters
/// ----------
/// stance : Stance
/// contact : str
///     Name of the contact whose force is limited.
/// gammas : array_like, shape (G,)
///     Force fractions, each >= 0 (gamma = 0: the stance without the contact).
/// precision : float, default 1e-3
///     Polygon precision (m^2).
/// max_iterations : int, default 200
///
/// Returns
/// -------
/// KappaGamma
///
/// Raises
/// ------
/// NoEquilibriumError
///     P_s, P_d or a restricted polygon has no equilibrium.
/// InputError
///     No contact of that name, or a region with no area.
#[pyfunction]
#[pyo3(signature = (stance, contact, gammas, precision = 1e-3, max_iterations = 200))]
pub(crate) fn kappa_gamma(
    py: Python<'_>,
    stance: &PyStance,
    contact: &str,
    gammas: &Bound<'_, PyAny>,
    precision: f64,
    max_iterations: i64,
) -> PyResult<PyKappaGamma> {
    crate::errors::guard(|| {
        let s = settings(precision, max_iterations, None, "auto")?;
        let gammas = values(gammas, "gammas")?;
        contact_index(&stance.inner, contact)?;
        let stance = &stance.inner;
        let inner = py
            .detach(|| transition::kappa_gamma(stance, contact, &gammas, &s))
            .map_err(errors::transition)?;
        Ok(PyKappaGamma {
            inner,
            contact: contact.to_owned(),
        })
    })
}
