//! `detumble.Scenario`: a validated, immutable scenario (the library's `sim::Scenario`).

use crate::errors::{from_scenario, scenario_error};
use detumble::sim::builtin::{find, BUILTIN};
use detumble::sim::output::parse_scenario;
use detumble::sim::Scenario;
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

/// A detumbling scenario: robot, target, contact, controllers, integrator, duration, with
/// every default resolved. Immutable: ``set`` returns a new scenario.
///
/// Build one with ``Scenario.builtin(name)``, ``Scenario.from_toml(path)`` or
/// ``Scenario.from_str(text)``; fields and units are those of ``docs/scenarios.md`` (SI,
/// radians inside; fields named ``*_deg`` are in degrees). Errors raise ``ScenarioError``
/// with ``field`` and, for TOML syntax errors, ``line``.
#[pyclass(name = "Scenario", module = "detumble", frozen)]
#[derive(Clone)]
pub struct PyScenario {
    pub inner: Scenario,
    /// Where it came from (built-in name or file), for messages.
    pub source: String,
    /// Whether `dt` was written or set; if not, it follows the integrator (a `set` of
    /// `integrator` then gets that integrator's default step, as a scenario file would).
    pub dt_given: bool,
}

impl PyScenario {
    fn parse(py: Python<'_>, text: &str, source: &str, overrides: &[String]) -> PyResult<Self> {
        let inner = parse_scenario(text, source, overrides).map_err(|e| from_scenario(py, &e))?;
        let written = toml::from_str::<toml::Table>(text).is_ok_and(|t| t.contains_key("dt"));
        let dt_given = written || overrides.iter().any(|o| o.split('=').next().map(str::trim) == Some("dt"));
        Ok(PyScenario { inner, source: source.to_string(), dt_given })
    }

    fn table(&self, py: Python<'_>) -> PyResult<toml::Table> {
        toml::Table::try_from(&self.inner).map_err(|e| scenario_error(py, &self.source, e.to_string()))
    }
}

/// A Python value as a TOML value (bool, int, float, str, list/tuple, dict).
fn to_toml(path: &str, v: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        return Ok(toml::Value::Integer(v.extract()?));
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(v.extract()?));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let items: Vec<Bound<'_, PyAny>> = v.try_iter()?.collect::<PyResult<_>>()?;
        return Ok(toml::Value::Array(items.iter().map(|x| to_toml(path, x)).collect::<PyResult<_>>()?));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut t = toml::Table::new();
        for (k, x) in d.iter() {
            t.insert(k.extract::<String>()?, to_toml(path, &x)?);
        }
        return Ok(toml::Value::Table(t));
    }
    // numpy scalars and anything else float-like
    if let Ok(x) = v.extract::<f64>() {
        return Ok(toml::Value::Float(x));
    }
    Err(PyTypeError::new_err(format!(
        "{path}: cannot set a value of type {} (use bool, int, float, str, list or dict)",
        v.get_type().name()?
    )))
}

/// A TOML value as a Python object.
pub fn from_toml<'py>(py: Python<'py>, v: &toml::Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        toml::Value::String(s) => s.into_pyobject(py)?.into_any(),
        toml::Value::Integer(i) => i.into_pyobject(py)?.into_any(),
        toml::Value::Float(x) => x.into_pyobject(py)?.into_any(),
        toml::Value::Boolean(b) => b.into_pyobject(py)?.to_owned().into_any(),
        toml::Value::Datetime(d) => d.to_string().into_pyobject(py)?.into_any(),
        toml::Value::Array(a) => {
            let l = PyList::empty(py);
            for x in a {
                l.append(from_toml(py, x)?)?;
            }
            l.into_any()
        }
        toml::Value::Table(t) => {
            let d = PyDict::new(py);
            for (k, x) in t {
                d.set_item(k, from_toml(py, x)?)?;
            }
            d.into_any()
        }
    })
}

#[pymethods]
impl PyScenario {
    /// The built-in scenario ``name`` (see ``Scenario.builtins()``), e.g. ``"sim2_ppasmc"``.
    #[staticmethod]
    fn builtin(py: Python<'_>, name: &str) -> PyResult<Self> {
        match find(name) {
            // the same source name as `detumble run NAME`, so messages and results agree
            Some(b) => Self::parse(py, b.toml, &format!("built-in scenario '{}'", b.name), &[]),
            None => {
                let names: Vec<&str> = BUILTIN.iter().map(|b| b.name).collect();
                Err(scenario_error(
                    py,
                    "name",
                    format!("'{name}' is not a built-in scenario (one of: {})", names.join(", ")),
                ))
            }
        }
    }

    /// The built-in scenarios as ``{name: description}``.
    #[staticmethod]
    fn builtins() -> Vec<(String, String)> {
        BUILTIN.iter().map(|b| (b.name.to_string(), b.description.to_string())).collect()
    }

    /// A scenario from a TOML file (fields left out take their defaults).
    #[staticmethod]
    fn from_toml(py: Python<'_>, path: std::path::PathBuf) -> PyResult<Self> {
        let source = path.display().to_string();
        let text = std::fs::read_to_string(&path).map_err(|e| scenario_error(py, &source, format!("{source}: {e}")))?;
        Self::parse(py, &text, &source, &[])
    }

    /// A scenario from TOML text; ``source`` names it in error messages.
    #[staticmethod]
    #[pyo3(signature = (text, source = "<string>"))]
    fn from_str(py: Python<'_>, text: &str, source: &str) -> PyResult<Self> {
        Self::parse(py, text, source, &[])
    }

    /// A copy with the field at the dotted ``path`` set to ``value`` (the paths of the CLI's
    /// ``--set``, e.g. ``"contact.friction.mu"``, ``"duration"``, ``"control.law.kind"``; the old ``"control.kind"`` too); the
    /// result is validated. ``value``: bool, int, float, str, list or dict, in the field's unit.
    fn set(&self, py: Python<'_>, path: &str, value: &Bound<'_, PyAny>) -> PyResult<Self> {
        let v = to_toml(path, value)?;
        let mut table = self.table(py)?;
        if !self.dt_given {
            table.remove("dt");
        }
        let text = toml::to_string(&table).map_err(|e| scenario_error(py, &self.source, e.to_string()))?;
        Self::parse(py, &text, &self.source, &[format!("{path}={v}")])
    }

    /// The value at the dotted ``path`` (a table comes back as a dict), e.g.
    /// ``sc.get("control.law.arm")``; the old flat spelling of ``[control]`` reads too
    /// (``"control.kind"``, ``"control.smc_arm"`` of an SMC scenario).
    fn get<'py>(&self, py: Python<'py>, path: &str) -> PyResult<Bound<'py, PyAny>> {
        let new = detumble::control::config::old_spelling(path, self.inner.control.law.kind())
            .map_err(|r| scenario_error(py, path, format!("{path}: {r}")))?;
        let path = new.as_deref().unwrap_or(path);
        let table = toml::Value::Table(self.table(py)?);
        let mut node = &table;
        for p in path.split('.') {
            node = node
                .get(p)
                .ok_or_else(|| scenario_error(py, path, format!("{path}: no field '{p}' in this scenario")))?;
        }
        from_toml(py, node)
    }

    /// The whole scenario as nested dicts.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        from_toml(py, &toml::Value::Table(self.table(py)?))
    }

    /// The fully resolved scenario (every default written out) as TOML text; reads back with
    /// ``Scenario.from_str`` to an equal scenario.
    fn to_toml(&self, py: Python<'_>) -> PyResult<String> {
        toml::to_string(&self.inner).map_err(|e| scenario_error(py, &self.source, e.to_string()))
    }

    /// Name.
    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }

    /// Simulated duration [s].
    #[getter]
    fn duration(&self) -> f64 {
        self.inner.duration
    }

    /// Plant step [s].
    #[getter]
    fn dt(&self) -> f64 {
        self.inner.dt
    }

    /// Integrator (``bdf_steady``, the default; ``bdf3``, ``bdf2``, ``bdf4``, ``rosenbrock2``,
    /// ``linearly_implicit``, ``rk4``, ``semi_implicit_euler``).
    #[getter]
    fn integrator(&self, py: Python<'_>) -> PyResult<String> {
        self.get(py, "integrator")?.extract()
    }

    fn __eq__(&self, other: &Self) -> bool {
        self.inner == other.inner
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario(name={:?}, duration={} s, dt={} s, integrator={:?}, controller={:?})",
            self.inner.name,
            self.inner.duration,
            self.inner.dt,
            self.inner.integrator,
            self.inner.control.law.kind()
        )
    }
}
