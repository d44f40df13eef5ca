//! `kernels` and `kernels_batch`: the generated kernels on NumPy states.

use crate::arrays::{new_array, rows, vector};
use numpy::ndarray::IxDyn;
use numpy::{PyArrayDyn, PyArrayMethods};
use pushrec_codegen::{KernelOutputs, Kernels, FLAT_GROUND};
use pushrec_generated::Generated;
use pyo3::prelude::*;
use pyo3::types::PyDict;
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

/// kernels(q, qd, normals=None) -> dict[str, numpy.ndarray]
///
/// The generated kernels at one state. ``q`` and ``qd`` are C-contiguous
/// float64 arrays of shape (18,), finite. ``normals`` (optional, shape (12,):
/// the unit ground normal under each foot, world, leg order) places ball feet's
/// contact points; world z for every foot when omitted. Returns the keys of ``pushrec
/// kernels``: ``M`` (18×18), ``V`` (18), ``G`` (18), ``J`` (12×18, world
/// linear foot velocities), ``Jdot_qd`` (12), ``feet`` (12, world, m), ``S``
/// (18×6 stance map), ``L1`` (4×6) and ``L2`` (4) edge rows, N·m.
///
/// Raises TypeError (not a float64 array) or ValueError (shape,
/// non-contiguous, NaN or ±∞).
#[pyfunction]
#[pyo3(signature = (q, qd, normals = None))]
pub fn kernels<'py>(
    py: Python<'py>,
    q: &Bound<'py, PyAny>,
    qd: &Bound<'py, PyAny>,
    normals: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let (q, qd) = (vector::<18>(q, "q")?, vector::<18>(qd, "qd")?);
    let normals = match normals {
        None => FLAT_GROUND,
        Some(n) => {
            let flat = vector::<12>(n, "normals")?;
            std::array::from_fn(|l| [flat[3 * l], flat[3 * l + 1], flat[3 * l + 2]])
        }
    };
    let mut out = Box::<KernelOutputs>::default();
    Generated.all(&q, &qd, &normals, &mut out);
    let dict = PyDict::new(py);
    for ((key, shape), data) in KEYS.iter().zip(fields(&out)) {
        dict.set_item(*key, new_array(py, shape, data))?;
    }
    Ok(dict)
}

/// Raw output pointers shared by the worker threads; each state writes only its own rows.
struct Outputs([*mut f64; 9]);
// SAFETY: the pointers address arrays kept alive by the caller for the whole
// parallel loop, and state i writes only the disjoint range of row i.
unsafe impl Sync for Outputs {}

/// kernels_batch(q, qd) -> dict[str, numpy.ndarray]
///
/// The kernels at N states at once, in parallel on all cores with the GIL
/// released. ``q`` and ``qd`` are C-contiguous float64 arrays of shape
/// (N, 18), finite. Returns the keys of :func:`kernels`, each with a leading
/// axis N (``M`` is N×18×18, ...), on level ground (normals world z). Raises
/// like :func:`kernels`.
#[pyfunction]
pub fn kernels_batch<'py>(
    py: Python<'py>,
    q: &Bound<'py, PyAny>,
    qd: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyDict>> {
    let (q, qd) = (rows(q, "q", 18)?, rows(qd, "qd", 18)?);
    if q.len() != qd.len() {
        return Err(pyo3::exceptions::PyValueError::new_err(format!(
            "\"q\" has {} rows but \"qd\" has {}",
            q.len() / 18,
            qd.len() / 18
        )));
    }
    let n = q.len() / 18;
    let arrays: Vec<Bound<'py, PyArrayDyn<f64>>> = KEYS
        .iter()
        .map(|(_, shape)| {
            let full: Vec<usize> = std::iter::once(n).chain(shape.iter().copied()).collect();
            unsafe { PyArrayDyn::<f64>::new(py, IxDyn(&full), false) }
        })
        .collect();
    // The arrays are new and C-contiguous; nothing else refers to them yet.
    let outputs = Outputs(std::array::from_fn(|k| arrays[k].data()));
    py.detach(|| fill_batch(&q, &qd, &outputs));
    let dict = PyDict::new(py);
    for ((key, _), array) in KEYS.iter().zip(arrays) {
        dict.set_item(*key, array)?;
    }
    Ok(dict)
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
