//! `stancekit._stancekit`: the Python extension module of stancekit. A thin layer: every algorithm
//! is in the crates; this converts numpy arrays and Python values in and out, maps errors to the
//! exceptions of `stancekit.errors` and releases the GIL around long computations.

// pyo3 extracts every argument as an owned value (Vec, PathBuf, String): taking them by value is
// how a #[pyfunction] is written, not a needless copy.
#![allow(clippy::needless_pass_by_value)]

mod controller;
mod convert;
mod errors;
mod library;
mod morph;
mod polygon;
mod robot;
mod runner;
mod simulation;
mod stance;

use pyo3::prelude::*;

/// Panics with `message` inside the guard every entry point runs in: what a bug in the crates
/// would do. For the tests of that guard only (it raises `StancekitError`).
#[pyfunction]
fn _panic_for_tests(message: &str) -> PyResult<()> {
    errors::guard(|| panic!("{message}"))
}

#[pymodule]
fn _stancekit(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<stance::PyStance>()?;
    m.add_class::<stance::PyMotion>()?;
    m.add_class::<polygon::PyPolygon>()?;
    m.add_class::<polygon::PyKappaGamma>()?;
    m.add_class::<morph::PyMorph>()?;
    m.add_class::<morph::PyEdges>()?;
    m.add_class::<morph::PyKappaProfile>()?;
    m.add_class::<robot::PyRobot>()?;
    m.add_class::<controller::PyController>()?;
    m.add_class::<controller::PyCommand>()?;
    m.add_class::<controller::PyTaskId>()?;
    m.add_class::<controller::PyConstraintId>()?;
    m.add_class::<library::PyLibrary>()?;
    m.add_class::<library::PyLibraryPolygon>()?;
    m.add_class::<library::PyLibraryMorph>()?;
    m.add_class::<library::PyLibraryKappaGamma>()?;
    m.add_function(wrap_pyfunction!(polygon::stability_polygon, m)?)?;
    m.add_function(wrap_pyfunction!(polygon::force_limited_polygons, m)?)?;
    m.add_function(wrap_pyfunction!(polygon::kappa_gamma, m)?)?;
    m.add_function(wrap_pyfunction!(library::read_library, m)?)?;
    m.add_function(wrap_pyfunction!(library::precompute, m)?)?;
    m.add_function(wrap_pyfunction!(library::merge, m)?)?;
    m.add_function(wrap_pyfunction!(library::_check_output, m)?)?;
    m.add_class::<simulation::PySimulation>()?;
    m.add_class::<simulation::PySimulationRun>()?;
    m.add_function(wrap_pyfunction!(simulation::simulate, m)?)?;
    m.add_class::<runner::PyScenarioRunner>()?;
    m.add_class::<runner::PyScenarioCommand>()?;
    m.add_function(wrap_pyfunction!(_panic_for_tests, m)?)?;
    Ok(())
}
