//! Sweeps from Python: the plan (checked specification, case count, table header) and one case
//! at a time, so that any executor (a process pool, a Dask cluster) can run the cases; the
//! Python side (`python/detumble/_sweep.py`) assembles the table.

use crate::errors::from_scenario;
use detumble::sweep::{run_case, Sweep};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::Path;

/// Checks a sweep specification (and every case's scenario) and returns its plan: ``name``,
/// ``cases`` (count), ``columns`` (value columns), ``header`` (of ``results.csv``) and
/// ``cases_csv``. Raises ``ScenarioError`` naming the field at fault.
#[pyfunction]
pub fn sweep_plan<'py>(py: Python<'py>, text: &str, source: &str, base_dir: &str) -> PyResult<Bound<'py, PyDict>> {
    let sweep = py.detach(|| Sweep::parse(text, source, Path::new(base_dir))).map_err(|e| from_scenario(py, &e))?;
    let d = PyDict::new(py);
    d.set_item("name", &sweep.spec.name)?;
    d.set_item("cases", sweep.case_count())?;
    d.set_item("columns", sweep.value_columns().to_vec())?;
    d.set_item("header", sweep.results_header())?;
    d.set_item("cases_csv", sweep.cases_csv())?;
    Ok(d)
}

/// Runs case ``case`` of a sweep (GIL released) and returns ``id``, ``status``, ``message``,
/// ``wall_time`` [s] and ``row`` (its line of ``results.csv``, the same bytes as the CLI's).
#[pyfunction]
pub fn sweep_case<'py>(
    py: Python<'py>,
    text: &str,
    source: &str,
    base_dir: &str,
    case: u64,
) -> PyResult<Bound<'py, PyDict>> {
    let sweep =
        py.detach(|| Sweep::parse_with(text, source, Path::new(base_dir), false)).map_err(|e| from_scenario(py, &e))?;
    if case >= sweep.case_count() {
        return Err(pyo3::exceptions::PyIndexError::new_err(format!(
            "case {case}: the sweep has {} cases",
            sweep.case_count()
        )));
    }
    let o = py.detach(|| run_case(&sweep, case, None));
    let d = PyDict::new(py);
    d.set_item("id", o.id)?;
    d.set_item("status", o.status)?;
    d.set_item("message", o.message)?;
    d.set_item("wall_time", o.wall_time)?;
    d.set_item("row", o.row)?;
    Ok(d)
}
