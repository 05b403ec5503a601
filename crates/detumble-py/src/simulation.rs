//! `detumble.Simulation` and `detumble.run`: the library's `sim::Simulation` stepped from
//! Python, with the GIL released while it runs, and optionally a Python controller in the loop.

use crate::arrays::{array_arg, to_array};
use crate::errors::{from_input, from_scenario, from_sim, raise};
use crate::scenario::PyScenario;
use detumble::contact::ContactMemory;
use detumble::math::Vec3;
use detumble::sim::metrics::summarize_grasp;
use detumble::sim::record::Recorder;
use detumble::sim::{ArmState, ExternalController, Observation, SimState, Simulation};
use numpy::PyArray1;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::{Arc, Mutex, TryLockError};

/// The metric window of the paper's Table 5 rows 5 and 6 [s], as `detumble run` uses it.
pub const METRIC_WINDOW: [f64; 2] = [400.0, 500.0];

/// A Python callable `f(t, obs) -> commands` as the simulation's external controller; its
/// exception waits in `pending` until the step returns.
struct PyController {
    f: Py<PyAny>,
    pending: Arc<Mutex<Option<PyErr>>>,
}

impl PyController {
    fn call(&self, py: Python<'_>, obs: &Observation, out: &mut [[f64; 8]; 2]) -> PyResult<()> {
        let d = observation_dict(py, obs)?;
        let r = self.f.bind(py).call1((obs.t, d))?;
        let (shape, data) = array_arg(py, &r, "controller commands")?;
        if !(shape == [2, 8] || shape == [16]) {
            return Err(raise(
                py,
                "ShapeError",
                format!(
                    "controller commands: expected shape (2, 8) (arm, coordinate: 7 joint torques [N m], drive \
                     force [N]) or (16,), got {shape:?}"
                ),
                &[("quantity", "controller commands".into_pyobject(py)?.into_any().unbind())],
            ));
        }
        for (k, x) in data.iter().enumerate() {
            out[k / 8][k % 8] = *x;
        }
        Ok(())
    }
}

impl ExternalController for PyController {
    fn command(&mut self, obs: &Observation, out: &mut [[f64; 8]; 2]) -> Result<(), String> {
        Python::attach(|py| match self.call(py, obs, out) {
            Ok(()) => Ok(()),
            Err(e) => {
                let msg = e.to_string();
                *self.pending.lock().unwrap_or_else(|p| p.into_inner()) = Some(e);
                Err(msg)
            }
        })
    }
}

/// The observation as a dict of numpy arrays (copies).
fn observation_dict<'py>(py: Python<'py>, o: &Observation) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("t", o.t)?;
    d.set_item("q", to_array(py, &[2, 8], o.q.as_flattened())?)?;
    d.set_item("v", to_array(py, &[2, 8], o.v.as_flattened())?)?;
    d.set_item("reference", to_array(py, &[2, 8, 3], o.reference.as_flattened().as_flattened())?)?;
    d.set_item("error", to_array(py, &[2, 8], o.error.as_flattened())?)?;
    d.set_item("error_rate", to_array(py, &[2, 8], o.error_rate.as_flattened())?)?;
    d.set_item("beta", to_array(py, &[2, 8], o.beta.as_flattened())?)?;
    d.set_item("force_filtered", PyArray1::from_slice(py, &o.force_filtered))?;
    d.set_item("tip_force", to_array(py, &[o.tip_force.len(), 3], o.tip_force.as_flattened())?)?;
    d.set_item("tip_normal_force", PyArray1::from_slice(py, &o.tip_normal_force))?;
    d.set_item("tip_in_contact", PyArray1::from_slice(py, &o.tip_in_contact))?;
    d.set_item("target_q", PyArray1::from_slice(py, &o.target_q))?;
    d.set_item("target_v", PyArray1::from_slice(py, &o.target_v))?;
    d.set_item("base_q", PyArray1::from_slice(py, &o.base_q))?;
    d.set_item("base_v", PyArray1::from_slice(py, &o.base_v))?;
    Ok(d)
}

struct Inner {
    sim: Simulation,
    pending: Arc<Mutex<Option<PyErr>>>,
    controller: Option<Py<PyAny>>,
}

/// A running detumbling simulation: the robot, the target, contact and control, stepped at
/// the scenario's plant step ``dt`` [s].
///
/// ``Simulation(scenario, controller=None)``: with ``controller``, a callable
/// ``controller(t, obs) -> commands`` replaces the built-in SMC/PPASMC. It is called at the
/// control rate (every ``control.dt`` [s], zero-order hold; needs a sampled integrator,
/// ``integrator = "rk4"`` or ``"semi_implicit_euler"``) with ``t`` [s] and ``obs``, a dict of
/// numpy arrays of what a real controller measures, per arm ``a`` (0: +y, 1: -y) and
/// coordinate ``k`` (0-6 arm joints [rad], 7 the effector drive x_c [m]):
///
/// * ``q``, ``v`` (2, 8): joint positions [rad; m] and rates [rad/s; m/s];
/// * ``reference`` (2, 8, 3): the guidance layer's references ``x_r, x_r_dot, x_r_ddot``
///   (impedance-adjusted drive, wrist following); ``error``, ``error_rate`` (2, 8):
///   ``x_r - x``, ``x_r_dot - x_dot``;
/// * ``beta`` (2, 8): the built-in model estimates of each coordinate's inertia [kg m^2; kg];
/// * ``force_filtered`` (2,): filtered total normal force per effector [N];
/// * ``tip_force`` (6, 3) world [N], ``tip_normal_force`` (6,) [N], ``tip_in_contact`` (6,) bool;
/// * ``target_q`` (7,) ``[x y z qw qx qy qz]``, ``target_v`` (6,) ``[omega_body, v_body]``
///   [m, -, rad/s, m/s]; ``base_q``, ``base_v`` likewise for the servicer's base.
///
/// It returns the commands, shape (2, 8) or (16,): joint torques [N m] and drive forces [N].
/// An exception in it stops the step and propagates unchanged.
///
/// The GIL is released while the simulation runs.
#[pyclass(name = "Simulation", module = "detumble", frozen)]
pub struct PySimulation {
    inner: Mutex<Inner>,
}

impl PySimulation {
    fn lock(&self) -> PyResult<std::sync::MutexGuard<'_, Inner>> {
        match self.inner.try_lock() {
            Ok(g) => Ok(g),
            Err(TryLockError::WouldBlock) => Err(PyRuntimeError::new_err(
                "this Simulation is busy (called from its own controller or from another thread while it runs)",
            )),
            Err(TryLockError::Poisoned(_)) => Err(PyRuntimeError::new_err(
                "this Simulation was left inconsistent by an internal panic; build a new one",
            )),
        }
    }
}

/// Steps `sim` `n` times with the GIL released; a controller's exception comes back as raised.
fn step_n(py: Python<'_>, inner: &mut Inner, n: u64) -> PyResult<()> {
    let sim = &mut inner.sim;
    let r = py.detach(|| {
        for _ in 0..n {
            sim.step()?;
        }
        Ok(())
    });
    r.map_err(|e| from_sim(py, e, inner.pending.lock().unwrap_or_else(|p| p.into_inner()).take()))
}

fn arm_field<const N: usize>(arms: &[ArmState], f: impl Fn(&ArmState) -> [f64; N]) -> Vec<f64> {
    arms.iter().flat_map(f).collect()
}

/// Runs `sim` to the scenario's end with a recorder; returns a `detumble.RunResult`, or raises
/// `DivergenceError` (with the partial result as its `result`).
fn run_sim(py: Python<'_>, inner: &mut Inner, progress: Option<&Bound<'_, PyAny>>) -> PyResult<Py<PyAny>> {
    let sim = &mut inner.sim;
    let mut rec = Recorder::new(sim);
    let (name, duration) = (sim.scenario().name.clone(), sim.scenario().duration);
    let (supervisor, stop_omega) = (sim.scenario().supervisor, sim.scenario().stop_omega_deg);
    // progress: True prints a line per 10 % on stderr; a callable gets (t, duration) with the GIL
    let printing = progress.is_some_and(|p| p.is_truthy().unwrap_or(false) && !p.is_callable());
    let callback: Option<Py<PyAny>> = progress.filter(|p| p.is_callable()).map(|p| p.clone().unbind());
    let callback_err: Mutex<Option<PyErr>> = Mutex::new(None);
    let t0 = std::time::Instant::now();
    let mut next_decile = 1;
    let mut records = 0u64;
    let result = py.detach(|| {
        let progress = |t: f64| {
            if printing {
                let frac = (t / duration).clamp(0.0, 1.0);
                if frac * 10.0 >= next_decile as f64 - 1e-9 {
                    next_decile = (frac * 10.0).floor() as i32 + 1;
                    let el = t0.elapsed().as_secs_f64();
                    eprintln!(
                        "{name:<18} {:3.0}%  t = {t:6.1} s of {duration:.0} s  ({el:5.1} s elapsed)",
                        100.0 * frac
                    );
                }
            }
            records += 1;
            // Ctrl-C and the callback: every record with a callback, every 100 records otherwise
            if callback.is_none() && !records.is_multiple_of(100) {
                return true;
            }
            Python::attach(|py| {
                let r = py.check_signals().and_then(|_| match &callback {
                    Some(f) => f.bind(py).call1((t, duration)).map(|_| ()),
                    None => Ok(()),
                });
                match r {
                    Ok(()) => true,
                    Err(e) => {
                        *callback_err.lock().unwrap_or_else(|p| p.into_inner()) = Some(e);
                        false
                    }
                }
            })
        };
        // the record points on a second thread where the machine has one (the same records)
        sim.run_while_pipelined(&mut rec, progress)
    });
    let wall = t0.elapsed().as_secs_f64();
    if printing && result.is_ok() {
        eprintln!("{name:<18} 100%  t = {:6.1} s of {duration:.0} s  ({wall:5.1} s elapsed)", sim.t());
    }
    if let Some(e) = callback_err.into_inner().unwrap_or_else(|p| p.into_inner()) {
        return Err(e);
    }
    let (status, error) = match &result {
        Ok(Some(stop)) => (stop.status(), stop.message(&supervisor)),
        Ok(None) => ("duration", None),
        Err(e) => ("diverged", Some(e.to_string())),
    };
    // (no record at all when the very first step failed: no metrics either)
    let summary_json = if rec.is_empty() {
        "{}".to_string()
    } else {
        // a released run's metrics cover the grasp, up to the trigger
        let grasp_end = result.as_ref().ok().and_then(|s| s.as_ref()?.release_time());
        let summary = summarize_grasp(&rec, METRIC_WINDOW, stop_omega, grasp_end)
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        serde_json::to_string(&summary).map_err(|e| PyRuntimeError::new_err(e.to_string()))?
    };
    let ts = PyDict::new(py);
    let units = PyDict::new(py);
    for (c, col) in rec.channels.iter().zip(std::mem::take(&mut rec.columns)) {
        ts.set_item(c.name.as_str(), PyArray1::from_vec(py, col.into_f64()))?;
        units.set_item(c.name.as_str(), c.unit)?;
    }
    let kw = PyDict::new(py);
    kw.set_item("name", &sim.scenario().name)?;
    kw.set_item("timeseries", ts)?;
    kw.set_item("units", units)?;
    kw.set_item("summary_json", summary_json)?;
    kw.set_item("status", status)?;
    kw.set_item("error", error)?;
    kw.set_item("wall_time", wall)?;
    kw.set_item("simulated_time", sim.t())?;
    let res = py.import("detumble._result")?.getattr("RunResult")?.call((), Some(&kw))?;
    match result {
        Ok(_) => Ok(res.unbind()),
        Err(e) => {
            let err = from_sim(py, e, inner.pending.lock().unwrap_or_else(|p| p.into_inner()).take());
            let _ = err.value(py).setattr("result", res);
            Err(err)
        }
    }
}

/// Builds the inner simulation (and installs the controller).
fn build(py: Python<'_>, scenario: &PyScenario, controller: Option<&Bound<'_, PyAny>>) -> PyResult<Inner> {
    let sc = scenario.inner.clone();
    let mut sim = py.detach(|| Simulation::new(sc)).map_err(|e| from_scenario(py, &e))?;
    let pending = Arc::new(Mutex::new(None));
    let controller = match controller {
        Some(f) if !f.is_none() => {
            if !f.is_callable() {
                return Err(PyValueError::new_err("controller must be a callable f(t, obs) -> commands"));
            }
            let c = PyController { f: f.clone().unbind(), pending: pending.clone() };
            sim.set_external_controller(Some(Box::new(c))).map_err(|e| from_scenario(py, &e))?;
            Some(f.clone().unbind())
        }
        _ => None,
    };
    Ok(Inner { sim, pending, controller })
}

#[pymethods]
impl PySimulation {
    #[new]
    #[pyo3(signature = (scenario, controller = None))]
    fn new(py: Python<'_>, scenario: &PyScenario, controller: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        Ok(PySimulation { inner: Mutex::new(build(py, scenario, controller)?) })
    }

    /// Simulated time [s].
    #[getter]
    fn t(&self) -> PyResult<f64> {
        Ok(self.lock()?.sim.t())
    }

    /// Plant steps taken.
    #[getter]
    fn steps(&self) -> PyResult<u64> {
        Ok(self.lock()?.sim.steps())
    }

    /// Plant step [s].
    #[getter]
    fn dt(&self) -> PyResult<f64> {
        Ok(self.lock()?.sim.scenario().dt)
    }

    /// The scenario it runs.
    #[getter]
    fn scenario(&self) -> PyResult<PyScenario> {
        let g = self.lock()?;
        Ok(PyScenario { inner: g.sim.scenario().clone(), source: g.sim.scenario().name.clone(), dt_given: true })
    }

    /// The Python controller in the loop, or None (the built-in one).
    #[getter]
    fn controller(&self, py: Python<'_>) -> PyResult<Option<Py<PyAny>>> {
        Ok(self.lock()?.controller.as_ref().map(|c| c.clone_ref(py)))
    }

    /// Takes ``n`` plant steps (``n * dt`` seconds; ``bdf_steady`` steps as ``bdf3`` here, its
    /// coarse steps are ``run``'s). Raises ``DivergenceError`` when a state becomes non-finite or
    /// the mass matrix singular.
    #[pyo3(signature = (n = 1))]
    fn step(&self, py: Python<'_>, n: u64) -> PyResult<()> {
        let mut g = self.lock()?;
        step_n(py, &mut g, n)
    }

    /// Steps until the simulated time reaches ``t`` [s] (to the nearest plant step); ``t``
    /// before the current time raises ``ValueError``.
    fn advance_to(&self, py: Python<'_>, t: f64) -> PyResult<()> {
        let mut g = self.lock()?;
        let dt = g.sim.scenario().dt;
        let target = (t / dt).round();
        if !t.is_finite() || target < g.sim.steps() as f64 {
            return Err(PyValueError::new_err(format!(
                "advance_to({t}): the simulation is at t = {} s and cannot go back (use set_state)",
                g.sim.t()
            )));
        }
        let n = target as u64 - g.sim.steps();
        step_n(py, &mut g, n)
    }

    /// Runs from the current state to the scenario's end (or its stop rule), recording;
    /// returns a ``RunResult``. ``progress``: True prints progress on stderr, a callable gets
    /// ``(t, duration)`` [s] at every record.
    #[pyo3(signature = (progress = None))]
    fn run(&self, py: Python<'_>, progress: Option<&Bound<'_, PyAny>>) -> PyResult<Py<PyAny>> {
        let mut g = self.lock()?;
        run_sim(py, &mut g, progress)
    }

    /// The whole state as a dict of numpy copies: ``t`` [s], ``steps``, ``robot_q``
    /// (base ``[x y z qw qx qy qz]`` then joints), ``robot_v`` (base ``[omega_body, v_body]``
    /// then joints), ``target_q`` (7,), ``target_v`` (6,), per arm (first axis 2):
    /// ``impedance`` ``(dx [m], dx_dot [m/s], dx_ddot [m/s^2])``, ``force_filter``
    /// ``(F [N], dF/dt [N/s])``, ``controller`` (internal states: PPASMC ``[beta_hat; f_hat]``,
    /// SMC none), ``clamp_events``, ``command`` [N m; N], ``reference`` (2, 8, 3),
    /// ``error`` (2, 8), ``full_ref`` (2, 7) [rad]; per tip: ``contact_impact_speed`` [m/s],
    /// ``contact_deflection``, ``contact_deflection_rate`` (6, 3) [m, m/s],
    /// ``contact_slipping``; ``contact_mask``.
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = self.lock()?.sim.state();
        let d = PyDict::new(py);
        let na = s.arms.len();
        let nc = s.arms.first().map_or(0, |a| a.controller.len());
        d.set_item("t", s.t)?;
        d.set_item("steps", s.steps)?;
        d.set_item("robot_q", PyArray1::from_slice(py, &s.q))?;
        d.set_item("robot_v", PyArray1::from_slice(py, &s.v))?;
        d.set_item("target_q", PyArray1::from_slice(py, &s.qt))?;
        d.set_item("target_v", PyArray1::from_slice(py, &s.vt))?;
        d.set_item("impedance", to_array(py, &[na, 3], &arm_field(&s.arms, |a| a.impedance))?)?;
        d.set_item("force_filter", to_array(py, &[na, 2], &arm_field(&s.arms, |a| [a.force_filtered, a.force_rate]))?)?;
        let ctl: Vec<f64> = s.arms.iter().flat_map(|a| a.controller.iter().copied()).collect();
        d.set_item("controller", to_array(py, &[na, nc], &ctl)?)?;
        let clamps: Vec<u64> = s.arms.iter().map(|a| a.clamp_events).collect();
        d.set_item("clamp_events", PyArray1::from_vec(py, clamps))?;
        d.set_item("command", to_array(py, &[na, 8], &arm_field(&s.arms, |a| a.command))?)?;
        let refs: Vec<f64> = s.arms.iter().flat_map(|a| a.reference.as_flattened().to_vec()).collect();
        d.set_item("reference", to_array(py, &[na, 8, 3], &refs)?)?;
        d.set_item("error", to_array(py, &[na, 8], &arm_field(&s.arms, |a| a.error))?)?;
        d.set_item("full_ref", to_array(py, &[na, 7], &arm_field(&s.arms, |a| a.full_ref))?)?;
        let m = &s.memory;
        let n = m.impact_speed.len();
        let flat = |v: &[Vec3]| v.iter().flat_map(|x| [x.x, x.y, x.z]).collect::<Vec<f64>>();
        d.set_item("contact_impact_speed", PyArray1::from_slice(py, &m.impact_speed))?;
        d.set_item("contact_deflection", to_array(py, &[n, 3], &flat(&m.deflection))?)?;
        d.set_item("contact_deflection_rate", to_array(py, &[n, 3], &flat(&m.deflection_rate))?)?;
        d.set_item("contact_slipping", PyArray1::from_slice(py, &m.slipping))?;
        d.set_item("contact_mask", s.contact_mask)?;
        Ok(d)
    }

    /// Sets the state from a dict as ``state()`` returns it (every key needed; arrays of the
    /// same shapes). The round trip is exact; the multistep (``bdf_steady``, ``bdf3``, ``bdf2``)
    /// history restarts. Wrong shapes raise ``ShapeError``, non-finite values ``InputError``.
    fn set_state(&self, py: Python<'_>, state: &Bound<'_, PyDict>) -> PyResult<()> {
        let mut g = self.lock()?;
        let cur = g.sim.state();
        let get = |key: &str| -> PyResult<Bound<'_, PyAny>> {
            state.get_item(key)?.ok_or_else(|| {
                raise(
                    py,
                    "InputError",
                    format!("state: missing key '{key}'"),
                    &[("quantity", key.into_pyobject(py).unwrap().into_any().unbind())],
                )
            })
        };
        let shape_err = |key: &str, want: &[usize], got: &[usize]| {
            raise(
                py,
                "ShapeError",
                format!("state['{key}']: expected shape {want:?}, got {got:?}"),
                &[("quantity", key.into_pyobject(py).unwrap().into_any().unbind())],
            )
        };
        let arr = |key: &str, want: &[usize]| -> PyResult<Vec<f64>> {
            let (shape, data) = array_arg(py, &get(key)?, key)?;
            if shape != want {
                return Err(shape_err(key, want, &shape));
            }
            Ok(data)
        };
        let na = cur.arms.len();
        let nc = cur.arms.first().map_or(0, |a| a.controller.len());
        let nt = cur.memory.impact_speed.len();
        let steps: u64 = get("steps")?.extract()?;
        let t: f64 = get("t")?.extract()?;
        let q = arr("robot_q", &[cur.q.len()])?;
        let v = arr("robot_v", &[cur.v.len()])?;
        let qt = arr("target_q", &[7])?;
        let vt = arr("target_v", &[6])?;
        let imp = arr("impedance", &[na, 3])?;
        let ff = arr("force_filter", &[na, 2])?;
        let ctl = arr("controller", &[na, nc])?;
        let clamps = arr("clamp_events", &[na])?;
        let cmd = arr("command", &[na, 8])?;
        let refs = arr("reference", &[na, 8, 3])?;
        let err = arr("error", &[na, 8])?;
        let full = arr("full_ref", &[na, 7])?;
        let impact = arr("contact_impact_speed", &[nt])?;
        let defl = arr("contact_deflection", &[nt, 3])?;
        let defl_rate = arr("contact_deflection_rate", &[nt, 3])?;
        let slipping: Vec<bool> = {
            let x = get("contact_slipping")?;
            let a = x.call_method1("__len__", ())?.extract::<usize>()?;
            if a != nt {
                return Err(shape_err("contact_slipping", &[nt], &[a]));
            }
            let items: Vec<Bound<'_, PyAny>> = x.try_iter()?.collect::<PyResult<_>>()?;
            items.iter().map(|b| b.is_truthy()).collect::<PyResult<_>>()?
        };
        let contact_mask: u64 = get("contact_mask")?.extract()?;
        let arr3 = |v: &[f64], k: usize| -> [f64; 3] { [v[3 * k], v[3 * k + 1], v[3 * k + 2]] };
        let new = SimState {
            t,
            steps,
            q,
            v,
            qt: std::array::from_fn(|k| qt[k]),
            vt: std::array::from_fn(|k| vt[k]),
            arms: (0..na)
                .map(|a| ArmState {
                    impedance: arr3(&imp, a),
                    force_filtered: ff[2 * a],
                    force_rate: ff[2 * a + 1],
                    controller: ctl[a * nc..(a + 1) * nc].to_vec(),
                    clamp_events: clamps[a] as u64,
                    command: std::array::from_fn(|k| cmd[8 * a + k]),
                    reference: std::array::from_fn(|k| arr3(&refs, 8 * a + k)),
                    error: std::array::from_fn(|k| err[8 * a + k]),
                    full_ref: std::array::from_fn(|k| full[7 * a + k]),
                })
                .collect(),
            memory: ContactMemory {
                impact_speed: impact,
                deflection: (0..nt).map(|k| Vec3::from(arr3(&defl, k))).collect(),
                deflection_rate: (0..nt).map(|k| Vec3::from(arr3(&defl_rate, k))).collect(),
                slipping,
            },
            contact_mask,
        };
        g.sim.set_state(&new).map_err(|e| from_input(py, &e))
    }

    /// What a controller would see now (the dict passed to a Python controller; see the class
    /// docstring), from the current state and the last evaluation's contact and references.
    fn observation<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let mut g = self.lock()?;
        let o = g.sim.observe_now();
        observation_dict(py, o)
    }

    fn __repr__(&self) -> String {
        match self.inner.try_lock() {
            Ok(g) => format!(
                "Simulation(scenario={:?}, t={} s, steps={}, controller={})",
                g.sim.scenario().name,
                g.sim.t(),
                g.sim.steps(),
                if g.controller.is_some() { "python" } else { "built-in" }
            ),
            Err(_) => "Simulation(<running>)".into(),
        }
    }
}

/// Runs ``scenario`` to its end (or stop rule) with the GIL released and returns a
/// ``RunResult`` (time series with units, the Table 5 metrics); the same run and metrics as
/// ``detumble run``. ``controller``: as for ``Simulation``. ``progress``: True prints
/// progress on stderr; a callable gets ``(t, duration)`` [s] at every record.
#[pyfunction]
#[pyo3(signature = (scenario, controller = None, progress = None))]
pub fn run(
    py: Python<'_>,
    scenario: &PyScenario,
    controller: Option<&Bound<'_, PyAny>>,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<Py<PyAny>> {
    let mut inner = build(py, scenario, controller)?;
    run_sim(py, &mut inner, progress)
}
