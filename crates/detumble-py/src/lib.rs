//! Python bindings of detumble (module `detumble._detumble`, re-exported by the `detumble`
//! package): scenarios, step-by-step simulations with an optional Python controller, whole runs
//! with their time series and metrics, and the multibody dynamics on numpy arrays. A thin layer:
//! every number comes from the `detumble` crate. The API is documented in `docs/python.md`.

mod arrays;
mod errors;
mod model;
mod scenario;
mod simulation;
mod sweep;

use pyo3::prelude::*;

/// The compiled core of the ``detumble`` package (import ``detumble``, not this module).
#[pymodule]
fn _detumble(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<scenario::PyScenario>()?;
    m.add_class::<simulation::PySimulation>()?;
    m.add_class::<model::PyModel>()?;
    m.add_function(wrap_pyfunction!(simulation::run, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_plan, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_case, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("METRIC_WINDOW", simulation::METRIC_WINDOW.to_vec())?;
    Ok(())
}
