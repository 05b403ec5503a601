//! numpy in and out: C-ordered float64 copies out, any array-like in (a fast path for
//! contiguous float64 arrays, which the dynamics calls read in place).

use crate::errors::raise;
use numpy::{PyArray1, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;

/// A new C-ordered float64 array of `shape` holding `data` (row-major).
pub fn to_array<'py>(py: Python<'py>, shape: &[usize], data: &[f64]) -> PyResult<Bound<'py, PyAny>> {
    debug_assert_eq!(shape.iter().product::<usize>(), data.len());
    // SAFETY: every element is written below before the array is handed to Python
    let a = unsafe { PyArrayDyn::<f64>::new(py, shape, false) };
    // SAFETY: the array is new, C-contiguous, and not shared yet
    unsafe { a.as_slice_mut() }?.copy_from_slice(data);
    Ok(a.into_any())
}

/// Any array-like (numpy array, list, tuple, scalar) as float64: `(shape, row-major data)`.
pub fn array_arg(py: Python<'_>, obj: &Bound<'_, PyAny>, name: &str) -> PyResult<(Vec<usize>, Vec<f64>)> {
    let converted;
    let arr = match obj.cast::<PyArrayDyn<f64>>() {
        Ok(a) => a,
        Err(_) => {
            let np = py.import("numpy")?;
            let kw = pyo3::types::PyDict::new(py);
            kw.set_item("dtype", "float64")?;
            converted = np.call_method("asarray", (obj,), Some(&kw)).map_err(|e| {
                raise(
                    py,
                    "InputError",
                    format!("{name}: not convertible to a float64 array ({e})"),
                    &[("quantity", name.into_pyobject(py).unwrap().into_any().unbind())],
                )
            })?;
            converted.cast::<PyArrayDyn<f64>>().map_err(PyErr::from)?
        }
    };
    let ro = arr.readonly();
    let shape = ro.shape().to_vec();
    let data = match ro.as_slice() {
        Ok(s) => s.to_vec(),
        Err(_) => ro.as_array().iter().copied().collect(),
    };
    Ok((shape, data))
}

/// A 1-D argument of `expected` entries, read in place when it is a contiguous float64 array
/// (no copy), converted otherwise; a wrong shape raises `ShapeError`. `f` must not run Python
/// code (it calls the library only), so that nothing can write the array while it reads it.
pub fn with_vector<R>(
    py: Python<'_>,
    obj: &Bound<'_, PyAny>,
    name: &str,
    expected: usize,
    f: impl FnOnce(&[f64]) -> PyResult<R>,
) -> PyResult<R> {
    if let Ok(a) = obj.cast::<PyArray1<f64>>() {
        // SAFETY: the GIL is held for the whole call and `f` runs no Python code, so no other
        // code can write or free the array while the slice lives (rust-numpy's `readonly()`
        // borrow tracking guards against the same and costs ~0.5 us per argument)
        if let Ok(s) = unsafe { a.as_slice() } {
            if s.len() != expected {
                return Err(shape_error(py, name, &[expected], &[s.len()]));
            }
            return f(s);
        }
    }
    let (shape, data) = array_arg(py, obj, name)?;
    if shape != [expected] {
        return Err(shape_error(py, name, &[expected], &shape));
    }
    f(&data)
}

/// `ShapeError` for argument `name`.
pub fn shape_error(py: Python<'_>, name: &str, expected: &[usize], found: &[usize]) -> PyErr {
    let fmt = |s: &[usize]| match s.len() {
        1 => format!("({},)", s[0]),
        _ => format!("({})", s.iter().map(|x| x.to_string()).collect::<Vec<_>>().join(", ")),
    };
    raise(
        py,
        "ShapeError",
        format!("{name}: expected shape {}, got {}", fmt(expected), fmt(found)),
        &[
            ("quantity", name.into_pyobject(py).unwrap().into_any().unbind()),
            ("expected", expected.to_vec().into_pyobject(py).unwrap().into_any().unbind()),
            ("found", found.to_vec().into_pyobject(py).unwrap().into_any().unbind()),
        ],
    )
}
