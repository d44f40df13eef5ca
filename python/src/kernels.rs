//! `kernels` and `kernels_batch`: the generated kernels on NumPy states.

use crate::arrays::{fill, new_array, rows_in_place, vector, writable, writable_unborrowed};
use numpy::ndarray::IxDyn;
use numpy::{PyArrayDyn, PyArrayMethods, PyReadwriteArrayDyn};
use pushrec_codegen::{KernelOutputs, Kernels, Normals, FLAT_GROUND};
use pushrec_generated::Generated;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyString};
use rayon::prelude::*;

/// The output keys (those of `pushrec kernels`) and each one's shape per state.
pub const KEYS: [(&str, &[usize]); 9] = [
    ("M", &[18, 18]),
    ("V", &[18]),
    ("G", &[18]),
    ("J", &[12, 18]),
    ("Jdot_qd", &[12]),
    ("feet", &[12]),
    ("S", &[18, 6]),
    ("L1", &[4, 6]),
    ("L2", &[4]),
];

/// The keys of [`KEYS`] as Python strings, made once (not per call).
fn key_strings(py: Python<'_>) -> &[Py<PyString>; 9] {
    static STRINGS: PyOnceLock<[Py<PyString>; 9]> = PyOnceLock::new();
    STRINGS.get_or_init(py, || KEYS.map(|(key, _)| PyString::intern(py, key).unbind()))
}

/// The outputs in the order of [`KEYS`], flat and row-major.
pub fn fields(o: &KernelOutputs) -> [&[f64]; 9] {
    [
        o.mass_matrix.as_flattened(),
        &o.coriolis,
        &o.gravity,
        o.foot_jacobian.as_flattened(),
        &o.foot_bias,
        o.feet.as_flattened(),
        o.stance_map.as_flattened(),
        o.edge_gain.as_flattened(),
        &o.edge_offset,
    ]
}

/// kernels(q, qd, normals=None, out=None) -> dict[str, numpy.ndarray]
///
/// The generated kernels at one state. ``q`` and ``qd`` are C-contiguous
/// float64 arrays of shape (18,), finite, read in place. ``normals``
/// (optional, shape (12,): the unit ground normal under each foot, world, leg
/// order) places ball feet's contact points; world z for every foot when
/// omitted. Returns the keys of ``pushrec kernels``: ``M`` (18×18), ``V``
/// (18), ``G`` (18), ``J`` (12×18, world linear velocities of the contact
/// points), ``Jdot_qd`` (12), ``feet`` (12, contact points, world, m), ``S``
/// (18×6 stance map), ``L1`` (4×6) and ``L2`` (4) edge rows, N·m. ``out``: a
/// dict holding every key with a writeable C-contiguous float64 array of that
/// shape, written into and returned (no array is created).
///
/// Raises TypeError (not a float64 array, ``out`` not a dict) or ValueError
/// (shape, non-contiguous, NaN or ±∞, a read-only or missing ``out`` array).
#[pyfunction]
#[pyo3(signature = (q, qd, normals=None, out=None))]
pub fn kernels<'py>(
    py: Python<'py>,
    q: &Bound<'py, PyAny>,
    qd: &Bound<'py, PyAny>,
    normals: Option<&Bound<'py, PyAny>>,
    out: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let (q, qd) = (vector::<18>(q, "q")?, vector::<18>(qd, "qd")?);
    let normals: Normals = match normals {
        None => FLAT_GROUND,
        Some(n) => {
            let flat = vector::<12>(n, "normals")?;
            std::array::from_fn(|l| [flat[3 * l], flat[3 * l + 1], flat[3 * l + 2]])
        }
    };
    SCRATCH.with(|cell| match cell.try_borrow_mut() {
        Ok(mut result) => kernels_into(py, &q, &qd, &normals, out, &mut result),
        // Re-entered on this thread (Python code run by a finalizer while the arrays were made).
        Err(_) => kernels_into(py, &q, &qd, &normals, out, &mut Box::default()),
    })
}

thread_local! {
    /// The outputs of one `kernels` call, allocated once per thread (not per call).
    static SCRATCH: std::cell::RefCell<Box<KernelOutputs>> = std::cell::RefCell::new(Box::default());
}

/// `kernels` at a checked state, `result` its scratch outputs.
fn kernels_into<'py>(
    py: Python<'py>,
    q: &[f64; 18],
    qd: &[f64; 18],
    normals: &Normals,
    out: Option<&Bound<'py, PyAny>>,
    result: &mut KernelOutputs,
) -> PyResult<Bound<'py, PyDict>> {
    match out {
        None => {
            Generated.all(q, qd, normals, result);
            let dict = PyDict::new(py);
            for ((key, (_, shape)), data) in key_strings(py).iter().zip(&KEYS).zip(fields(result)) {
                dict.set_item(key.bind(py), new_array(py, shape, data))?;
            }
            Ok(dict)
        }
        Some(out) => {
            let dict = out_dict(out)?;
            let mut arrays: Vec<Bound<'py, PyArrayDyn<f64>>> = Vec::with_capacity(9);
            for ((key, (name, shape)), out_name) in key_strings(py).iter().zip(&KEYS).zip(out_names()) {
                let item = out_item(dict, key.bind(py), name)?;
                arrays.push(writable_unborrowed(&item, out_name, shape)?.clone());
            }
            refuse_overlaps(&arrays)?;
            Generated.all(q, qd, normals, result);
            for ((array, out_name), data) in arrays.iter().zip(out_names()).zip(fields(result)) {
                fill(array, out_name, data)?;
            }
            Ok(dict.clone())
        }
    }
}

/// Refuses two of the (checked, C-contiguous) `out` arrays sharing memory, naming the later one.
fn refuse_overlaps(arrays: &[Bound<'_, PyArrayDyn<f64>>]) -> PyResult<()> {
    let range = |a: &Bound<'_, PyArrayDyn<f64>>| {
        let start = a.data() as usize;
        (start, start + 8 * numpy::PyUntypedArrayMethods::len(a))
    };
    for (k, later) in arrays.iter().enumerate() {
        let (start, end) = range(later);
        if arrays[..k].iter().map(range).any(|(s, e)| start < e && s < end) {
            return Err(PyValueError::new_err(format!(
                "\"out['{}']\" overlaps another array of the call",
                KEYS[k].0
            )));
        }
    }
    Ok(())
}

/// The names of the `out` arrays in messages (`out['M']`, ...), made once.
fn out_names() -> &'static [String; 9] {
    static NAMES: std::sync::OnceLock<[String; 9]> = std::sync::OnceLock::new();
    NAMES.get_or_init(|| KEYS.map(|(key, _)| format!("out['{key}']")))
}

/// `out` as a dict, or the `TypeError` saying what it must be.
fn out_dict<'a, 'py>(out: &'a Bound<'py, PyAny>) -> PyResult<&'a Bound<'py, PyDict>> {
    out.cast::<PyDict>().map_err(|_| {
        PyTypeError::new_err(format!(
            "\"out\" must be a dict of float64 arrays, found {}",
            out.get_type().name().map(|s| s.to_string()).unwrap_or_default()
        ))
    })
}

/// `out[key]`, or the `ValueError` naming the missing key.
fn out_item<'py>(
    dict: &Bound<'py, PyDict>,
    key: &Bound<'py, PyString>,
    name: &str,
) -> PyResult<Bound<'py, PyAny>> {
    dict.get_item(key)?.ok_or_else(|| PyValueError::new_err(format!("\"out\" has no \"{name}\"")))
}

/// Raw output pointers shared by the worker threads; each state writes only its own rows.
struct Outputs([*mut f64; 9]);
// SAFETY: the pointers address arrays kept alive by the caller for the whole
// parallel loop, and state i writes only the disjoint range of row i.
unsafe impl Sync for Outputs {}

/// kernels_batch(q, qd, out=None) -> dict[str, numpy.ndarray]
///
/// The kernels at N states at once, in parallel on all cores with the GIL
/// released. ``q`` and ``qd`` are C-contiguous float64 arrays of shape
/// (N, 18), finite, read in place. Returns the keys of :func:`kernels`, each
/// with a leading axis N (``M`` is N×18×18, ...), on level ground (normals
/// world z). ``out``: a dict holding every key with a writeable C-contiguous
/// float64 array of that shape, to write into instead (it is returned; no
/// array is created). Raises like :func:`kernels`, and ValueError for an
/// ``out`` array of the wrong shape, read-only, or overlapping another array
/// of the call.
#[pyfunction]
#[pyo3(signature = (q, qd, out=None))]
pub fn kernels_batch<'py>(
    py: Python<'py>,
    q: &Bound<'py, PyAny>,
    qd: &Bound<'py, PyAny>,
    out: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let (q, qd) = (rows_in_place(q, "q", 18)?, rows_in_place(qd, "qd", 18)?);
    let (q_rows, qd_rows) = (q.as_array().shape()[0], qd.as_array().shape()[0]);
    if q_rows != qd_rows {
        return Err(PyValueError::new_err(format!("\"q\" has {q_rows} rows but \"qd\" has {qd_rows}")));
    }
    let (q, qd) = (q.as_slice()?, qd.as_slice()?);
    let shape_of =
        |k: usize| -> Vec<usize> { std::iter::once(q_rows).chain(KEYS[k].1.iter().copied()).collect() };
    match out {
        None => {
            let arrays: [Bound<'py, PyArrayDyn<f64>>; 9] =
                std::array::from_fn(|k| unsafe { PyArrayDyn::<f64>::new(py, IxDyn(&shape_of(k)), false) });
            // The arrays are new and C-contiguous; nothing else refers to them yet.
            let outputs = Outputs(std::array::from_fn(|k| arrays[k].data()));
            py.detach(|| fill_batch(q, qd, &outputs));
            let dict = PyDict::new(py);
            for (key, array) in key_strings(py).iter().zip(arrays) {
                dict.set_item(key.bind(py), array)?;
            }
            Ok(dict)
        }
        Some(out) => {
            let dict = out_dict(out)?;
            let mut views: Vec<PyReadwriteArrayDyn<'py, f64>> = Vec::with_capacity(9);
            for (k, (key, (name, _))) in key_strings(py).iter().zip(&KEYS).enumerate() {
                let item = out_item(dict, key.bind(py), name)?;
                views.push(writable(&item, &out_names()[k], &shape_of(k))?);
            }
            // Each view is borrowed for writing (the borrows refuse overlaps) and C-contiguous.
            let outputs = Outputs(std::array::from_fn(|k| views[k].as_array_mut().as_mut_ptr()));
            py.detach(|| fill_batch(q, qd, &outputs));
            drop(views);
            Ok(dict.clone())
        }
    }
}

/// Evaluates every state of the flat `q`, `qd` (18 per state) into `outputs`, on all cores.
fn fill_batch(q: &[f64], qd: &[f64], outputs: &Outputs) {
    let sizes = KEYS.map(|(_, shape)| shape.iter().product::<usize>());
    q.par_chunks_exact(18).zip(qd.par_chunks_exact(18)).enumerate().with_min_len(64).for_each_init(
        Box::<KernelOutputs>::default,
        |out, (i, (q, qd))| {
            let (q, qd): (&[f64; 18], &[f64; 18]) = (q.try_into().unwrap(), qd.try_into().unwrap());
            Generated.all(q, qd, &FLAT_GROUND, out);
            for (k, data) in fields(out).into_iter().enumerate() {
                // SAFETY: row i of output k is `sizes[k]` values at offset i·sizes[k], inside the array.
                unsafe {
                    std::ptr::copy_nonoverlapping(data.as_ptr(), outputs.0[k].add(i * sizes[k]), sizes[k])
                };
            }
        },
    );
}

/// Evaluates the batch without Python, for the overhead benchmark.
pub fn batch_in_rust(q: &[f64], qd: &[f64], buffers: &mut [Vec<f64>; 9]) {
    let outputs = Outputs(std::array::from_fn(|k| buffers[k].as_mut_ptr()));
    fill_batch(q, qd, &outputs);
}
