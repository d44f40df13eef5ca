//! Checked NumPy input and fresh NumPy output.

use numpy::ndarray::IxDyn;
use numpy::{PyArrayDyn, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;

/// A fresh float64 array of `shape` holding `data` (row-major).
pub fn new_array<'py>(py: Python<'py>, shape: &[usize], data: &[f64]) -> Bound<'py, PyArrayDyn<f64>> {
    let array = unsafe { PyArrayDyn::<f64>::new(py, IxDyn(shape), false) };
    // SAFETY: the array is new, C-contiguous and referenced only here.
    if let Ok(slice) = unsafe { array.as_slice_mut() } {
        slice.copy_from_slice(data);
    }
    array
}

/// `obj` as a float64 NumPy array, or the `TypeError` that names `key`.
pub fn float_array<'a, 'py>(
    obj: &'a Bound<'py, PyAny>,
    key: &str,
) -> PyResult<&'a Bound<'py, PyArrayDyn<f64>>> {
    if let Ok(array) = obj.cast::<PyArrayDyn<f64>>() {
        return Ok(array);
    }
    Err(match obj.cast::<PyUntypedArray>() {
        Ok(array) => PyTypeError::new_err(format!(
            "\"{key}\" must be a float64 array, found dtype {}",
            array.dtype().str().map(|s| s.to_string()).unwrap_or_default()
        )),
        Err(_) => PyTypeError::new_err(format!(
            "\"{key}\" must be a float64 NumPy array, found {}",
            obj.get_type().name().map(|s| s.to_string()).unwrap_or_default()
        )),
    })
}

fn shape_text(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!("({})", shape.iter().map(|n| n.to_string()).collect::<Vec<_>>().join(", ")),
    }
}

/// Checks `array` is C-contiguous with shape `want` and copies it out through `f`.
fn with_checked<R>(
    array: &Bound<'_, PyArrayDyn<f64>>,
    key: &str,
    want: &[Option<usize>],
    f: impl FnOnce(&[f64], &[usize]) -> PyResult<R>,
) -> PyResult<R> {
    let shape = array.shape();
    let fits = shape.len() == want.len() && shape.iter().zip(want).all(|(&n, w)| w.is_none_or(|w| w == n));
    if !fits {
        let wanted: Vec<String> = want.iter().map(|w| w.map_or("N".into(), |n| n.to_string())).collect();
        return Err(PyValueError::new_err(match (want, shape) {
            ([Some(n)], [m]) => format!("\"{key}\" must have {n} numbers, found {m}"),
            _ => format!(
                "\"{key}\" must have shape ({}), found {}",
                if wanted.len() == 1 { format!("{},", wanted[0]) } else { wanted.join(", ") },
                shape_text(shape)
            ),
        }));
    }
    if !array.is_c_contiguous() {
        return Err(PyValueError::new_err(format!(
            "\"{key}\" must be C-contiguous (use numpy.ascontiguousarray)"
        )));
    }
    let view = array.try_readonly().map_err(|e| PyValueError::new_err(format!("\"{key}\": {e}")))?;
    let slice = view.as_slice().map_err(|e| PyValueError::new_err(format!("\"{key}\": {e}")))?;
    f(slice, shape)
}

/// Reads a `(N,)` float64 array of finite numbers.
pub fn vector<const N: usize>(obj: &Bound<'_, PyAny>, key: &str) -> PyResult<[f64; N]> {
    with_checked(float_array(obj, key)?, key, &[Some(N)], |s, _| {
        let mut out = [0.0; N];
        for (i, (o, &v)) in out.iter_mut().zip(s).enumerate() {
            if !v.is_finite() {
                return Err(PyValueError::new_err(format!("\"{key}\"[{i}] is not finite")));
            }
            *o = v;
        }
        Ok(out)
    })
}

/// Reads an `(N, cols)` float64 array of finite numbers, flat, row-major.
pub fn rows(obj: &Bound<'_, PyAny>, key: &str, cols: usize) -> PyResult<Vec<f64>> {
    with_checked(float_array(obj, key)?, key, &[None, Some(cols)], |s, _| {
        if let Some(k) = s.iter().position(|v| !v.is_finite()) {
            return Err(PyValueError::new_err(format!(
                "\"{key}\"[{}, {}] is not finite",
                k / cols,
                k % cols
            )));
        }
        Ok(s.to_vec())
    })
}
