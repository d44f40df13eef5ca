//! Checked NumPy input read in place, and NumPy output (fresh, or the caller's array).

use numpy::ndarray::IxDyn;
use numpy::npyffi::{_PyArray_GET_ITEM_DATA, NPY_ARRAY_WRITEABLE};
use numpy::{
    PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyReadwriteArrayDyn, PyUntypedArray,
    PyUntypedArrayMethods,
};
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

/// Checks `array` has shape `want` (`None`: any length) and is C-contiguous and aligned.
fn check_layout(array: &Bound<'_, PyArrayDyn<f64>>, key: &str, want: &[Option<usize>]) -> PyResult<()> {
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
    Ok(())
}

/// [`check_layout`] for an exact `shape` (at most 4 axes), without a heap allocation.
fn check_exact_layout(array: &Bound<'_, PyArrayDyn<f64>>, key: &str, shape: &[usize]) -> PyResult<()> {
    let mut want = [None; 4];
    for (w, &n) in want.iter_mut().zip(shape) {
        *w = Some(n);
    }
    check_layout(array, key, &want[..shape.len().min(4)])
}

/// The first non-finite value of the row-major `data` (`cols` per row) as the `ValueError` naming it.
fn check_finite(data: &[f64], key: &str, cols: Option<usize>) -> PyResult<()> {
    match (data.iter().position(|v| !v.is_finite()), cols) {
        (None, _) => Ok(()),
        (Some(k), None) => Err(PyValueError::new_err(format!("\"{key}\"[{k}] is not finite"))),
        (Some(k), Some(c)) => {
            Err(PyValueError::new_err(format!("\"{key}\"[{}, {}] is not finite", k / c, k % c)))
        }
    }
}

/// Reads a `(N,)` float64 array of finite numbers, in place.
///
/// No NumPy borrow is taken (it costs more than the copy of N numbers): the
/// values are copied out at once, with the GIL held, and nothing in this
/// extension keeps a mutable view of a caller's array.
pub fn vector<const N: usize>(obj: &Bound<'_, PyAny>, key: &str) -> PyResult<[f64; N]> {
    let array = float_array(obj, key)?;
    check_layout(array, key, &[Some(N)])?;
    // SAFETY: see above; `as_slice` itself checks alignment and contiguity.
    let slice = unsafe { array.as_slice() }.map_err(|e| PyValueError::new_err(format!("\"{key}\": {e}")))?;
    check_finite(slice, key, None)?;
    let mut out = [0.0; N];
    out.copy_from_slice(slice);
    Ok(out)
}

/// Reads a float64 array of exactly `shape` (at most 4 axes, `N` numbers in
/// all) of finite numbers, in place, as [`vector`] does.
pub fn block<const N: usize>(obj: &Bound<'_, PyAny>, key: &str, shape: &[usize]) -> PyResult<[f64; N]> {
    let array = float_array(obj, key)?;
    check_exact_layout(array, key, shape)?;
    // SAFETY: as in `vector`.
    let slice = unsafe { array.as_slice() }.map_err(|e| PyValueError::new_err(format!("\"{key}\": {e}")))?;
    check_finite(slice, key, (shape.len() > 1).then(|| shape[shape.len() - 1]))?;
    let mut out = [0.0; N];
    out.copy_from_slice(slice);
    Ok(out)
}

/// The caller's float64 array `obj` of exactly `shape`, checked to be
/// writeable, for [`fill`]. No NumPy borrow is taken: [`fill`] writes it at
/// once with the GIL held, after every input has been copied out.
pub fn writable_unborrowed<'a, 'py>(
    obj: &'a Bound<'py, PyAny>,
    key: &str,
    shape: &[usize],
) -> PyResult<&'a Bound<'py, PyArrayDyn<f64>>> {
    let array = float_array(obj, key)?;
    check_exact_layout(array, key, shape)?;
    // SAFETY: reads the flags of a live array object.
    if unsafe { (*_PyArray_GET_ITEM_DATA(array.as_array_ptr())).flags } & NPY_ARRAY_WRITEABLE == 0 {
        return Err(PyValueError::new_err(format!("\"{key}\" is read-only")));
    }
    Ok(array)
}

/// Copies `data` into an array checked by [`writable_unborrowed`].
pub fn fill(array: &Bound<'_, PyArrayDyn<f64>>, key: &str, data: &[f64]) -> PyResult<()> {
    // SAFETY: the GIL is held for the whole copy and nothing in this
    // extension keeps a view of a caller's array; `as_slice_mut` checks the layout.
    let slice =
        unsafe { array.as_slice_mut() }.map_err(|e| PyValueError::new_err(format!("\"{key}\": {e}")))?;
    slice.copy_from_slice(data);
    Ok(())
}

/// Reads an `(N, cols)` float64 array of finite numbers, copied out, flat, row-major.
pub fn rows(obj: &Bound<'_, PyAny>, key: &str, cols: usize) -> PyResult<Vec<f64>> {
    Ok(rows_in_place(obj, key, cols)?.as_slice().map(<[f64]>::to_vec).unwrap_or_default())
}

/// An `(N, cols)` float64 array of finite numbers, borrowed in place (read it with `as_slice`).
///
/// The NumPy borrow keeps other Rust code from writing the array while it is
/// held (it may be held with the GIL released), and refuses an output array
/// of the same call that overlaps it.
pub fn rows_in_place<'py>(
    obj: &Bound<'py, PyAny>,
    key: &str,
    cols: usize,
) -> PyResult<PyReadonlyArrayDyn<'py, f64>> {
    let array = float_array(obj, key)?;
    check_layout(array, key, &[None, Some(cols)])?;
    let view = array.try_readonly().map_err(|e| PyValueError::new_err(format!("\"{key}\": {e}")))?;
    let slice = view.as_slice().map_err(|e| PyValueError::new_err(format!("\"{key}\": {e}")))?;
    check_finite(slice, key, Some(cols))?;
    Ok(view)
}

/// The caller's float64 array `obj` of exactly `shape`, borrowed for writing.
///
/// Refused: the wrong dtype (`TypeError`), shape, layout, a read-only array,
/// or one that overlaps another array of the call (`ValueError`).
pub fn writable<'py>(
    obj: &Bound<'py, PyAny>,
    key: &str,
    shape: &[usize],
) -> PyResult<PyReadwriteArrayDyn<'py, f64>> {
    let array = float_array(obj, key)?;
    check_exact_layout(array, key, shape)?;
    array.try_readwrite().map_err(|e| {
        PyValueError::new_err(match e {
            numpy::BorrowError::NotWriteable => format!("\"{key}\" is read-only"),
            numpy::BorrowError::AlreadyBorrowed => format!("\"{key}\" overlaps another array of the call"),
            other => format!("\"{key}\": {other}"),
        })
    })
}

/// Reads an `(N, *tail)` float64 array of finite numbers (`N` ≥ 0 free), copied
/// out flat in row-major order; returns `N` and the numbers.
pub fn stacked(obj: &Bound<'_, PyAny>, key: &str, tail: &[usize]) -> PyResult<(usize, Vec<f64>)> {
    let array = float_array(obj, key)?;
    let want: Vec<Option<usize>> = std::iter::once(None).chain(tail.iter().map(|&n| Some(n))).collect();
    check_layout(array, key, &want)?;
    // SAFETY: read at once with the GIL held; `as_slice` checks alignment and contiguity.
    let slice = unsafe { array.as_slice() }.map_err(|e| PyValueError::new_err(format!("\"{key}\": {e}")))?;
    if let Some(k) = slice.iter().position(|v| !v.is_finite()) {
        let mut index = Vec::with_capacity(want.len());
        let mut rest = k;
        for &n in array.shape().iter().rev() {
            index.push((rest % n).to_string());
            rest /= n;
        }
        index.reverse();
        return Err(PyValueError::new_err(format!("\"{key}\"[{}] is not finite", index.join(", "))));
    }
    Ok((array.shape()[0], slice.to_vec()))
}
