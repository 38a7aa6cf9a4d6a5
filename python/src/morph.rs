//! `Morph` (paper Algorithm 1 and the edge kinematics of eqs. 5 to 8) and the kappa(t) profiles.

use numpy::ndarray::{Array1, Array2};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayDyn};
use pyo3::prelude::*;

use crate::convert::{pairs_out, points2, points_out, vector};
use crate::errors;

/// A morph between two convex polygons (paper Algorithm 1): start point k moves on a segment from
/// `start_points[k]` (kappa = 0) to `target_points[k]` (kappa = 1). Coordinates in m, world xy.
#[pyclass(module = "stancekit", name = "Morph", frozen)]
#[derive(Debug, Clone)]
pub(crate) struct PyMorph {
    pub(crate) inner: morph::Morph,
}

#[pymethods]
impl PyMorph {
    /// The morph from one convex polygon to another (paper Algorithm 1).
    ///
    /// Parameters
    /// ----------
    /// start_vertices : array_like, shape (N, 2)
    ///     Start polygon (m, world xy), convex, counter-clockwise, at least 3 vertices.
    /// target_vertices : array_like, shape (M, 2)
    ///     Target polygon, likewise.
    ///
    /// Raises
    /// ------
    /// ValueError
    ///     An array of the wrong shape or with non-finite values.
    /// InputError
    ///     A list that is not a convex polygon.
    #[new]
    fn new(
        start_vertices: &Bound<'_, PyAny>,
        target_vertices: &Bound<'_, PyAny>,
    ) -> PyResult<Self> {
        crate::errors::guard(|| {
            let s = points2(start_vertices, "start_vertices")?;
            let t = points2(target_vertices, "target_vertices")?;
            Ok(Self {
                inner: morph::Morph::between_vertices(&s, &t).map_err(errors::morph)?,
            })
        })
    }

    /// A morph from saved correspondences (as `read_library` returns them).
    #[staticmethod]
    #[pyo3(signature = (start_points, target_points, pairs, cost))]
    fn from_correspondences(
        start_points: &Bound<'_, PyAny>,
        target_points: &Bound<'_, PyAny>,
        pairs: &Bound<'_, PyAny>,
        cost: f64,
    ) -> PyResult<Self> {
        crate::errors::guard(|| {
            let s = points2(start_points, "start_points")?;
            let t = points2(target_points, "target_points")?;
            let pairs = crate::convert::index_pairs(pairs, "pairs")?;
            Ok(Self {
                inner: morph::Morph::from_correspondences(s, t, &pairs, cost)
                    .map_err(errors::morph)?,
            })
        })
    }

    /// Matched (start point index, target vertex index), int64 shape (K, 2), in start order.
    #[getter]
    fn pairs<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<i64>> {
        pairs_out(py, &self.inner.pairs())
    }

    /// Sum of the matched distances (m): the assignment optimum.
    #[getter]
    fn cost(&self) -> f64 {
        self.inner.cost()
    }

    /// Start points after subdivision (m), shape (K, 2).
    #[getter]
    fn start_points<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        points_out(py, self.inner.start_points())
    }

    /// Where each start point goes at kappa = 1 (m), shape (K, 2).
    #[getter]
    fn target_points<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        points_out(py, self.inner.target_points())
    }

    /// Vertices of the start polygon (m), counter-clockwise.
    #[getter]
    fn start_vertices<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        points_out(py, self.inner.start().vertices())
    }

    /// Vertices of the target polygon (m), counter-clockwise.
    #[getter]
    fn target_vertices<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        points_out(py, self.inner.target().vertices())
    }

    /// Vertices of the polygon at `kappa` in [0, 1] (m), shape (M, 2), counter-clockwise.
    fn at<'py>(&self, py: Python<'py>, kappa: f64) -> PyResult<Bound<'py, PyArray2<f64>>> {
        crate::errors::guard(|| {
            let p = self.inner.at(kappa).map_err(errors::morph)?;
            Ok(points_out(py, p.vertices()))
        })
    }

    /// Area of the polygon at `kappa` (m^2).
    fn area_at(&self, kappa: f64) -> PyResult<f64> {
        crate::errors::guard(|| self.inner.area_at(kappa).map_err(errors::morph))
    }

    /// Kinematics of every edge of the polygon at kappa (paper eqs. 5 to 8).
    ///
    /// Parameters
    /// ----------
    /// kappa : float
    ///     In [0, 1].
    /// kappa_dot : float, default 0
    ///     d kappa / dt (1/s).
    /// kappa_ddot : float, default 0
    ///     d2 kappa / dt2 (1/s^2).
    /// point : array_like, shape (2,), optional
    ///     Query point c (m, world xy; the CoM), held fixed; default the centroid at kappa.
    ///
    /// Returns
    /// -------
    /// Edges
    ///     One row per hull edge, counter-clockwise, each quantity with its two derivatives.
    #[pyo3(signature = (kappa, kappa_dot = 0.0, kappa_ddot = 0.0, point = None))]
    fn edges(
        &self,
        kappa: f64,
        kappa_dot: f64,
        kappa_ddot: f64,
        point: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyEdges> {
        crate::errors::guard(|| {
            crate::convert::finite(kappa_dot, "kappa_dot")?;
            crate::convert::finite(kappa_ddot, "kappa_ddot")?;
            let c = match point {
                Some(p) => {
                    let v = vector(p, "point", 2)?;
                    geom::Point2::new(v[0], v[1])
                }
                None => self.inner.at(kappa).map_err(errors::morph)?.centroid(),
            };
            let mut frame = morph::Frame::new(&self.inner);
            self.inner
                .evaluate(kappa, kappa_dot, kappa_ddot, &c, &mut frame)
                .map_err(errors::morph)?;
            Ok(PyEdges {
                frame,
                point: [c.x, c.y],
            })
        })
    }

    fn __len__(&self) -> usize {
        self.inner.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "Morph(correspondences={}, cost={:.6} m)",
            self.inner.len(),
            self.inner.cost()
        )
    }
}

/// Kinematics of every edge of a morphing polygon at one kappa (paper eqs. 5 to 8). Each
/// quantity comes with its first and second time derivatives (`_dot`, `_ddot`); one row per hull
/// edge, counter-clockwise. Positions in m, velocities in m/s, accelerations in m/s^2, world xy.
/// `normal` is the unnormalised inward normal N (v_l - v_k), N = [[0, -1], [1, 0]]; `delta` the
/// signed distance of `point` to the edge's line, positive inside; `closest` the closest point of
/// the edge to `point`, at parameter `alpha` from `start`.
#[pyclass(module = "stancekit", name = "Edges", frozen)]
pub(crate) struct PyEdges {
    frame: morph::Frame,
    point: [f64; 2],
}

impl PyEdges {
    fn vec2<'py>(
        &self,
        py: Python<'py>,
        f: impl Fn(&morph::EdgeKinematics) -> nalgebra::Vector2<f64>,
    ) -> Bound<'py, PyArray2<f64>> {
        let e = &self.frame.edges;
        Array2::from_shape_fn((e.len(), 2), |(i, j)| f(&e[i])[j]).into_pyarray(py)
    }

    fn scalar<'py>(
        &self,
        py: Python<'py>,
        f: impl Fn(&morph::EdgeKinematics) -> f64,
    ) -> Bound<'py, PyArray1<f64>> {
        Array1::from_iter(self.frame.edges.iter().map(f)).into_pyarray(py)
    }
}

#[pymethods]
impl PyEdges {
    /// First endpoint v_k of each edge (m), shape (E, 2).
    #[getter]
    fn start<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.vec2(py, |e| e.start[0])
    }

    /// d/dt of `start` (m/s).
    #[getter]
    fn start_dot<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.vec2(py, |e| e.start[1])
    }

    /// d2/dt2 of `start` (m/s^2).
    #[getter]
    fn start_ddot<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.vec2(py, |e| e.start[2])
    }

    /// Second endpoint v_l of each edge (m), shape (E, 2).
    #[getter]
    fn end<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.vec2(py, |e| e.end[0])
    }

    /// d/dt of `end` (m/s).
    #[getter]
    fn end_dot<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.vec2(py, |e| e.end[1])
    }

    /// d2/dt2 of `end` (m/s^2).
    #[getter]
    fn end_ddot<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.vec2(py, |e| e.end[2])
    }

    /// Unnormalised inward normal n (m), shape (E, 2).
    #[getter]
    fn normal<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.vec2(py, |e| e.normal[0])
    }

    /// d/dt of `normal` (m/s).
    #[getter]
    fn normal_dot<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.vec2(py, |e| e.normal[1])
    }

    /// d2/dt2 of `normal` (m/s^2).
    #[getter]
    fn normal_ddot<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.vec2(py, |e| e.normal[2])
    }

    /// Unit inward normal u, shape (E, 2).
    #[getter]
    fn unit_normal<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.vec2(py, |e| e.unit_normal[0])
    }

    /// d/dt of `unit_normal` (1/s).
    #[getter]
    fn unit_normal_dot<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.vec2(py, |e| e.unit_normal[1])
    }

    /// d2/dt2 of `unit_normal` (1/s^2).
    #[getter]
    fn unit_normal_ddot<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.vec2(py, |e| e.unit_normal[2])
    }

    /// Closest point of each edge to `point` (m), shape (E, 2).
    #[getter]
    fn closest<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.vec2(py, |e| e.closest[0])
    }

    /// d/dt of `closest` (m/s).
    #[getter]
    fn closest_dot<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.vec2(py, |e| e.closest[1])
    }

    /// d2/dt2 of `closest` (m/s^2).
    #[getter]
    fn closest_ddot<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.vec2(py, |e| e.closest[2])
    }

    /// The query point (m, world xy), shape (2,).
    #[getter]
    fn point<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        crate::convert::vector_out(py, &self.point)
    }

    /// Correspondence indices (k, l) of each edge's endpoints, int64 shape (E, 2).
    #[getter]
    fn indices<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<i64>> {
        let p: Vec<(usize, usize)> = self
            .frame
            .edges
            .iter()
            .map(|e| (e.start_index, e.end_index))
            .collect();
        pairs_out(py, &p)
    }

    /// The interpolated points v_k at kappa (m), shape (K, 2), one per correspondence.
    #[getter]
    fn points<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        points_out(py, &self.frame.points)
    }

    /// Parameter alpha in [0, 1] of `closest` along each edge, shape (E,).
    #[getter]
    fn alpha<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.scalar(py, |e| e.alpha[0])
    }

    /// d/dt of `alpha` (1/s).
    #[getter]
    fn alpha_dot<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.scalar(py, |e| e.alpha[1])
    }

    /// d2/dt2 of `alpha` (1/s^2).
    #[getter]
    fn alpha_ddot<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.scalar(py, |e| e.alpha[2])
    }

    /// Signed distance of `point` to each edge's line (m, positive inside), shape (E,).
    #[getter]
    fn delta<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.scalar(py, |e| e.delta[0])
    }

    /// d/dt of `delta` with the point fixed (m/s).
    #[getter]
    fn delta_dot<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.scalar(py, |e| e.delta[1])
    }

    /// d2/dt2 of `delta` with the point fixed (m/s^2).
    #[getter]
    fn delta_ddot<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.scalar(py, |e| e.delta[2])
    }

    fn __len__(&self) -> usize {
        self.frame.edges.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "Edges(count={}, point=[{}, {}])",
            self.frame.edges.len(),
            self.point[0],
            self.point[1]
        )
    }
}

/// A kappa(t) profile from 0 at t = 0 to 1 at t = duration (s). Call it with a time (s), a float
/// or an array: returns (kappa, kappa_dot (1/s), kappa_ddot (1/s^2)), each of the shape of t.
#[pyclass(module = "stancekit", name = "KappaProfile", frozen)]
#[derive(Debug, Clone, Copy)]
pub(crate) struct PyKappaProfile {
    pub(crate) inner: morph::KappaProfile,
}

#[pymethods]
impl PyKappaProfile {
    /// kappa = t / duration.
    #[staticmethod]
    fn linear(duration: f64) -> PyResult<Self> {
        crate::errors::guard(|| {
            Ok(Self {
                inner: morph::KappaProfile::linear(duration).map_err(errors::morph)?,
            })
        })
    }

    /// Trapezoidal velocity: constant acceleration for `accel_fraction` of the duration (in
    /// (0, 0.5]), constant speed, constant deceleration; kappa_dot is 0 at both ends.
    #[staticmethod]
    #[pyo3(signature = (duration, accel_fraction = 0.2))]
    fn trapezoidal(duration: f64, accel_fraction: f64) -> PyResult<Self> {
        crate::errors::guard(|| {
            Ok(Self {
                inner: morph::KappaProfile::trapezoidal(duration, accel_fraction)
                    .map_err(errors::morph)?,
            })
        })
    }

    /// Duration (s).
    #[getter]
    fn duration(&self) -> f64 {
        self.inner.duration()
    }

    fn __call__<'py>(&self, py: Python<'py>, t: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        crate::errors::guard(|| {
            if let Ok(x) = t.extract::<f64>() {
                crate::convert::finite(x, "t")?;
                let [k, kd, kdd] = self.inner.sample(x);
                return Ok((k, kd, kdd).into_pyobject(py)?.into_any());
            }
            let a: numpy::PyArrayLikeDyn<'_, f64, numpy::AllowTypeChange> =
                t.extract().map_err(|e| {
                    pyo3::exceptions::PyValueError::new_err(format!(
                        "t: expected a float or a float array ({e})"
                    ))
                })?;
            let a = a.as_array();
            if a.iter().any(|x| !x.is_finite()) {
                return Err(pyo3::exceptions::PyValueError::new_err(
                    "t: an element is not finite",
                ));
            }
            let s = a.mapv(|x| self.inner.sample(x));
            let out: [Bound<'py, PyArrayDyn<f64>>; 3] =
                [0, 1, 2].map(|i| s.mapv(|v| v[i]).into_pyarray(py));
            Ok(pyo3::types::PyTuple::new(py, out)?.into_any())
        })
    }

    fn __repr__(&self) -> String {
        format!("KappaProfile({:?})", self.inner)
    }
}
