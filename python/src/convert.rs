//! numpy and Python values in and out. Inputs take anything numpy can turn into a float64 array
//! (lists, ints, any memory order); shapes and finiteness are checked here and reported as
//! `ValueError` naming the argument and the expected shape.

use geom::Point2;
use nalgebra::DMatrix;
use numpy::ndarray::{Array1, Array2, ArrayD};
use numpy::{AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArrayLikeDyn};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// Any array-like as an owned float64 array.
fn array(obj: &Bound<'_, PyAny>, name: &str, expected: &str) -> PyResult<ArrayD<f64>> {
    // numpy would cast complex values (dropping the imaginary part, with only a warning),
    // booleans, strings and dates to float: only real numbers are taken.
    if let Ok(kind) = obj
        .getattr("dtype")
        .and_then(|d| d.getattr("kind"))
        .and_then(|k| k.extract::<String>())
    {
        if !matches!(kind.as_str(), "f" | "i" | "u") {
            let dtype = obj.getattr("dtype")?.str()?.to_string();
            return Err(PyValueError::new_err(format!(
                "{name}: expected a float array of shape {expected}, got dtype {dtype} (only real numbers)"
            )));
        }
    }
    let a: PyArrayLikeDyn<'_, f64, AllowTypeChange> = obj.extract().map_err(|e| {
        PyValueError::new_err(format!(
            "{name}: expected a float array of shape {expected} ({e})"
        ))
    })?;
    let a = a.as_array().to_owned();
    if let Some(i) = a.iter().position(|x| !x.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "{name}: element {i} (in C order) is not finite"
        )));
    }
    Ok(a)
}

/// A shape as Python writes it: `(3,)`, `(4, 2)`.
fn shape(s: &[usize]) -> String {
    match s {
        [n] => format!("({n},)"),
        _ => format!(
            "({})",
            s.iter()
                .map(ToString::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// An (N, 2) array of points (m).
pub(crate) fn points2(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<Point2<f64>>> {
    let a = array(obj, name, "(N, 2)")?;
    if a.ndim() != 2 || a.shape()[1] != 2 {
        return Err(PyValueError::new_err(format!(
            "{name}: expected an array of shape (N, 2), got shape {}",
            shape(a.shape())
        )));
    }
    Ok(a.rows()
        .into_iter()
        .map(|r| Point2::new(r[0], r[1]))
        .collect())
}

/// A vector of length `len`.
pub(crate) fn vector(obj: &Bound<'_, PyAny>, name: &str, len: usize) -> PyResult<Vec<f64>> {
    let a = array(obj, name, &format!("({len},)"))?;
    if a.ndim() != 1 || a.len() != len {
        return Err(PyValueError::new_err(format!(
            "{name}: expected an array of shape ({len},), got shape {}",
            shape(a.shape())
        )));
    }
    Ok(a.iter().copied().collect())
}

/// A vector of any length (for lists of gammas and such).
pub(crate) fn values(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<f64>> {
    let a = array(obj, name, "(N,)")?;
    if a.ndim() > 1 {
        return Err(PyValueError::new_err(format!(
            "{name}: expected an array of shape (N,), got shape {}",
            shape(a.shape())
        )));
    }
    Ok(a.iter().copied().collect())
}

/// A finite float argument.
/// A (K, 2) array-like of non-negative integers (index pairs, as `Morph.pairs` returns them).
pub(crate) fn index_pairs(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<(usize, usize)>> {
    let a: numpy::PyArrayLikeDyn<'_, i64, AllowTypeChange> = obj.extract().map_err(|e| {
        PyValueError::new_err(format!(
            "{name}: expected an integer array of shape (K, 2) ({e})"
        ))
    })?;
    let a = a.as_array();
    if !((a.ndim() == 2 && a.shape()[1] == 2) || (a.ndim() == 1 && a.is_empty())) {
        return Err(PyValueError::new_err(format!(
            "{name}: expected an integer array of shape (K, 2), got shape {}",
            shape(a.shape())
        )));
    }
    if a.is_empty() {
        return Ok(Vec::new());
    }
    a.rows()
        .into_iter()
        .enumerate()
        .map(|(k, r)| {
            Ok((
                count(r[0], &format!("{name}[{k}][0]"))?,
                count(r[1], &format!("{name}[{k}][1]"))?,
            ))
        })
        .collect()
}

/// A count or index given as a Python int: a negative one is a `ValueError` naming it (pyo3's
/// own conversion to an unsigned integer raises `OverflowError`).
pub(crate) fn count(x: i64, name: &str) -> PyResult<usize> {
    usize::try_from(x).map_err(|_| PyValueError::new_err(format!("{name}: must be >= 0, got {x}")))
}

pub(crate) fn finite(x: f64, name: &str) -> PyResult<f64> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(PyValueError::new_err(format!("{name}: {x} is not finite")))
    }
}

/// Points as an (N, 2) float64 array.
pub(crate) fn points_out<'py>(py: Python<'py>, pts: &[Point2<f64>]) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((pts.len(), 2), |(i, j)| pts[i][j]).into_pyarray(py)
}

/// Pairs of xy values as an (N, 2) float64 array.
pub(crate) fn xy_out<'py>(py: Python<'py>, xy: &[[f64; 2]]) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((xy.len(), 2), |(i, j)| xy[i][j]).into_pyarray(py)
}

/// A matrix as a C-ordered 2-D float64 array.
pub(crate) fn matrix_out<'py>(py: Python<'py>, m: &DMatrix<f64>) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((m.nrows(), m.ncols()), |(i, j)| m[(i, j)]).into_pyarray(py)
}

/// A slice as a 1-D float64 array.
pub(crate) fn vector_out<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyArray1<f64>> {
    Array1::from_vec(v.to_vec()).into_pyarray(py)
}

/// Index pairs as an (N, 2) int64 array.
pub(crate) fn pairs_out<'py>(
    py: Python<'py>,
    pairs: &[(usize, usize)],
) -> Bound<'py, PyArray2<i64>> {
    // Indices come from vectors, so they fit in i64.
    #[allow(clippy::cast_possible_wrap)]
    Array2::from_shape_fn((pairs.len(), 2), |(i, j)| {
        if j == 0 {
            pairs[i].0 as i64
        } else {
            pairs[i].1 as i64
        }
    })
    .into_pyarray(py)
}
