//! Rust errors as the Python exceptions of `stancekit.errors`: one base `StancekitError`, with
//! `InputError` (also a `ValueError`), `NoEquilibriumError`, `UnboundedError` (with the
//! direction) and `SolverError` (with the direction and the solver status).

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

pyo3::import_exception!(stancekit.errors, StancekitError);
pyo3::import_exception!(stancekit.errors, InputError);
pyo3::import_exception!(stancekit.errors, NoEquilibriumError);
pyo3::import_exception!(stancekit.errors, UnboundedError);
pyo3::import_exception!(stancekit.errors, SolverError);

/// Runs an entry point's body, turning a panic into a `StancekitError` (a panic is a bug of
/// stancekit's; pyo3 would raise its `PanicException`, a `BaseException` that `except
/// Exception` does not catch and that leaves the interpreter in doubt).
pub(crate) fn guard<T>(body: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(body)) {
        Ok(result) => result,
        Err(payload) => {
            let message = payload
                .downcast_ref::<&str>()
                .map(|s| (*s).to_owned())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "no message".into());
            Err(StancekitError::new_err(format!(
                "internal error (a bug in stancekit; please report it with the input): {message}"
            )))
        }
    }
}

/// An input error (a file, a field, a setting).
pub(crate) fn input(e: impl std::fmt::Display) -> PyErr {
    InputError::new_err(e.to_string())
}

pub(crate) fn polygon(e: polygon::PolygonError) -> PyErr {
    polygon_as(e.to_string(), &e)
}

/// The exception for polygon error `e`, with message `message`.
fn polygon_as(message: String, e: &polygon::PolygonError) -> PyErr {
    use polygon::PolygonError as E;
    match e {
        E::Unbounded { direction } => UnboundedError::new_err((message, direction.to_vec())),
        E::Solver {
            direction, status, ..
        } => SolverError::new_err((message, direction.to_vec(), format!("{status:?}"))),
        _ => InputError::new_err(message),
    }
}

pub(crate) fn morph(e: morph::MorphError) -> PyErr {
    match e {
        morph::MorphError::BadKappa { .. }
        | morph::MorphError::BadPoint { .. }
        | morph::MorphError::BadProfile { .. } => PyValueError::new_err(e.to_string()),
        morph::MorphError::Assignment => StancekitError::new_err(e.to_string()),
        _ => input(e),
    }
}

pub(crate) fn transition(e: transition::TransitionError) -> PyErr {
    match e {
        transition::TransitionError::Polygon(p) => polygon(p),
        transition::TransitionError::Morph(m) => morph(m),
        transition::TransitionError::NoPolygon { ref why, .. } if why.contains("equilibrium") => {
            NoEquilibriumError::new_err(e.to_string())
        }
        _ => input(e),
    }
}

pub(crate) fn rbd(e: rbd::RbdError) -> PyErr {
    match e {
        rbd::RbdError::BadVector { .. } => PyValueError::new_err(e.to_string()),
        _ => input(e),
    }
}

pub(crate) fn library(e: library::LibraryError) -> PyErr {
    use library::LibraryError as E;
    match e {
        E::NoEquilibrium { .. } => NoEquilibriumError::new_err(e.to_string()),
        E::Polygon { ref source, .. } => polygon_as(e.to_string(), source),
        _ => input(e),
    }
}
