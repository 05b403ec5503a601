//! The library's errors as the Python exceptions of `detumble/_errors.py` (`ScenarioError` with
//! `field`/`line`, `DivergenceError` with `quantity`/`index`/`time`/`value`, `ShapeError`,
//! `InputError`, `ModelError`), built by name so that they can also derive from `ValueError`
//! or `RuntimeError`.

use detumble::sim::SimError;
use detumble::Error;
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use pyo3::IntoPyObjectExt;

/// An instance of `detumble._errors.<class>(message, **kwargs)` as a `PyErr`.
pub fn raise(py: Python<'_>, class: &str, message: String, kwargs: &[(&str, Py<PyAny>)]) -> PyErr {
    let build = || -> PyResult<PyErr> {
        let cls = py.import("detumble._errors")?.getattr(class)?;
        let kw = PyDict::new(py);
        for (k, v) in kwargs {
            kw.set_item(k, v)?;
        }
        Ok(PyErr::from_value(cls.call((message.clone(),), Some(&kw))?))
    };
    build().unwrap_or_else(|e| PyRuntimeError::new_err(format!("{message} (and the exception class failed: {e})")))
}

/// The first `line N` in a message (TOML parse errors, located validation errors).
pub fn line_of(message: &str) -> Option<usize> {
    let mut rest = message;
    while let Some(i) = rest.find("line ") {
        rest = &rest[i + 5..];
        let digits: String = rest.chars().take_while(char::is_ascii_digit).collect();
        if let Ok(n) = digits.parse() {
            return Some(n);
        }
    }
    None
}

/// A scenario error: `field` (dotted path or source name) and `line` (when the message has one).
pub fn scenario_error(py: Python<'_>, field: &str, message: String) -> PyErr {
    let line = line_of(&message);
    scenario_error_at(py, field, line, None, message)
}

/// A scenario error with its location as the library gives it: `field`, `line` (1-based, in
/// `source`) and `source` (a file path, `built-in scenario 'NAME'` or `--set KEY=VALUE`).
pub fn scenario_error_at(
    py: Python<'_>,
    field: &str,
    line: Option<usize>,
    source: Option<&str>,
    message: String,
) -> PyErr {
    raise(
        py,
        "ScenarioError",
        message,
        &[
            ("field", field.into_pyobject(py).unwrap().into_any().unbind()),
            ("line", opt(py, line)),
            ("source", source.map(|s| obj(py, s)).unwrap_or_else(|| py.None())),
        ],
    )
}

fn opt(py: Python<'_>, x: Option<usize>) -> Py<PyAny> {
    x.into_pyobject(py).map(|b| b.into_any().unbind()).unwrap_or_else(|_| py.None())
}

fn obj<'py, T: IntoPyObject<'py>>(py: Python<'py>, x: T) -> Py<PyAny> {
    x.into_py_any(py).unwrap_or_else(|_| py.None())
}

/// A library error met while reading or checking a scenario: always a `ScenarioError`.
pub fn from_scenario(py: Python<'_>, e: &Error) -> PyErr {
    if let Error::Scenario { origin, line, field, .. } = e {
        return scenario_error_at(py, field, *line, Some(origin), e.to_string());
    }
    let field = match e {
        Error::Io { path, .. } => path.clone(),
        Error::InvalidParameter { field, .. } => field.clone(),
        Error::DimensionMismatch { quantity, .. } | Error::NonFinite { quantity, .. } => quantity.clone(),
        _ => String::new(),
    };
    scenario_error(py, &field, e.to_string())
}

/// A library error met on user input (arrays, states, models): `ShapeError` for wrong lengths,
/// `InputError` for non-finite values and non-unit quaternions, `ModelError` for models,
/// `ScenarioError` for parameters.
pub fn from_input(py: Python<'_>, e: &Error) -> PyErr {
    let msg = e.to_string();
    match e {
        Error::DimensionMismatch { quantity, expected, found } => raise(
            py,
            "ShapeError",
            msg,
            &[("quantity", obj(py, quantity.as_str())), ("expected", obj(py, *expected)), ("found", obj(py, *found))],
        ),
        Error::NonFinite { quantity, index, .. } | Error::NotUnitQuaternion { quantity, index, .. } => {
            raise(py, "InputError", msg, &[("quantity", obj(py, quantity.as_str())), ("index", obj(py, *index))])
        }
        Error::InvalidParameter { field, .. } => scenario_error(py, field, msg),
        Error::Scenario { origin, line, field, .. } => scenario_error_at(py, field, *line, Some(origin), msg),
        Error::Io { path, .. } => raise(py, "InputError", msg, &[("quantity", obj(py, path.as_str()))]),
        Error::Urdf { element, .. } => raise(py, "ModelError", msg, &[("element", obj(py, element.as_str()))]),
        Error::InvalidInertia { body: name, .. }
        | Error::InvalidJoint { joint: name, .. }
        | Error::InvalidCoupling { joint: name, .. } => {
            raise(py, "ModelError", msg, &[("element", obj(py, name.as_str()))])
        }
        Error::NotPositiveDefinite { what, index, .. } => {
            raise(py, "InputError", msg, &[("quantity", obj(py, *what)), ("index", obj(py, *index))])
        }
        // the topology, and any variant added later
        _ => raise(py, "ModelError", msg, &[]),
    }
}

/// A run error: `DivergenceError(quantity, index, time, value)`; a failing Python controller's
/// own exception (`pending`) is re-raised as it was.
pub fn from_sim(py: Python<'_>, e: SimError, pending: Option<PyErr>) -> PyErr {
    let msg = e.to_string();
    match e {
        SimError::NonFinite { quantity, index, t, value } => raise(
            py,
            "DivergenceError",
            msg,
            &[
                ("quantity", obj(py, quantity)),
                ("index", obj(py, index)),
                ("time", obj(py, t)),
                ("value", obj(py, value)),
            ],
        ),
        SimError::Dynamics { t, source } => {
            let index = match source {
                Error::NotPositiveDefinite { index, .. } => Some(index),
                _ => None,
            };
            raise(
                py,
                "DivergenceError",
                msg,
                &[("quantity", obj(py, "mass_matrix")), ("index", opt(py, index)), ("time", obj(py, t))],
            )
        }
        SimError::Controller { .. } => pending.unwrap_or_else(|| raise(py, "DetumbleError", msg, &[])),
    }
}
