//! The kernels for optimal control on NumPy states: `mass_matrix_inverse`,
//! `forward_dynamics`, `rnea_derivatives`, `forward_dynamics_derivatives`,
//! `stance_map_derivatives`, and
//! the batched forward dynamics, its derivatives and the stance-map
//! derivatives (all cores, GIL released).

use crate::arrays::{new_array, rows_in_place, vector};
use numpy::ndarray::IxDyn;
use numpy::{PyArrayDyn, PyArrayMethods};
use pushrec_codegen::{
    FdDerivativeOutputs, Kernels, LegVector, Normals, RneaDerivativeOutputs, StanceMapDerivativeOutputs,
    FLAT_GROUND,
};
use pushrec_generated::Generated;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rayon::prelude::*;

fn normals_arg(normals: Option<&Bound<'_, PyAny>>) -> PyResult<Normals> {
    Ok(match normals {
        None => FLAT_GROUND,
        Some(n) => {
            let flat = vector::<12>(n, "normals")?;
            std::array::from_fn(|l| [flat[3 * l], flat[3 * l + 1], flat[3 * l + 2]])
        }
    })
}

/// The keys and per-state shapes of `forward_dynamics_derivatives`' dict.
const FD_KEYS: [(&str, &[usize]); 5] = [
    ("qdd", &[18]),
    ("dqdd_dq", &[18, 18]),
    ("dqdd_dqd", &[18, 18]),
    ("dqdd_dtau", &[18, 12]),
    ("dqdd_dforces", &[18, 12]),
];

fn fd_fields(o: &FdDerivativeOutputs) -> [&[f64]; 5] {
    [
        &o.qdd,
        o.dqdd_dq.as_flattened(),
        o.dqdd_dqd.as_flattened(),
        o.dqdd_dtau.as_flattened(),
        o.dqdd_dforces.as_flattened(),
    ]
}

/// The keys and per-state shapes of `stance_map_derivatives`' dict.
const STANCE_KEYS: [(&str, &[usize]); 3] = [("qdd", &[18]), ("dqdd_dq", &[18, 18]), ("dc_dqd", &[18, 18])];

fn stance_fields(o: &StanceMapDerivativeOutputs) -> [&[f64]; 3] {
    [&o.qdd, o.dqdd_dq.as_flattened(), o.dc_dqd.as_flattened()]
}

/// mass_matrix_inverse(q) -> numpy.ndarray
///
/// ``M(q)⁻¹`` (18×18) by the generated sparse ``LᵀDL`` of M. ``q``: (18,) float64.
#[pyfunction]
pub fn mass_matrix_inverse<'py>(
    py: Python<'py>,
    q: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let q = vector::<18>(q, "q")?;
    let mut out = Box::new([[0.0; 18]; 18]);
    Generated.mass_matrix_inverse(&q, &mut out);
    Ok(new_array(py, &[18, 18], out.as_flattened()))
}

/// forward_dynamics(q, qd, tau, forces, normals=None) -> numpy.ndarray
///
/// ``q̈`` (18) from ``M q̈ + V + G = [0₆; τ] + Jᵀ F``: ``tau`` (12, joint
/// torques, N·m, coordinate order), ``forces`` (12, the contact force on each
/// foot, world, N, leg order), ``normals`` (12, as for :func:`kernels`).
#[pyfunction]
#[pyo3(signature = (q, qd, tau, forces, normals=None))]
pub fn forward_dynamics<'py>(
    py: Python<'py>,
    q: &Bound<'py, PyAny>,
    qd: &Bound<'py, PyAny>,
    tau: &Bound<'py, PyAny>,
    forces: &Bound<'py, PyAny>,
    normals: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let (q, qd) = (vector::<18>(q, "q")?, vector::<18>(qd, "qd")?);
    let (tau, forces) = (vector::<12>(tau, "tau")?, vector::<12>(forces, "forces")?);
    let normals = normals_arg(normals)?;
    let mut qdd = [0.0; 18];
    Generated.forward_dynamics(&q, &qd, &tau, &forces, &normals, &mut qdd);
    Ok(new_array(py, &[18], &qdd))
}

/// rnea_derivatives(q, qd, qdd) -> dict[str, numpy.ndarray]
///
/// Inverse dynamics with its derivatives: ``tau`` (18, base rows included),
/// ``dtau_dq`` and ``dtau_dqd`` (18×18; ``∂τ/∂q̈`` is ``kernels(q, qd)["M"]``).
#[pyfunction]
pub fn rnea_derivatives<'py>(
    py: Python<'py>,
    q: &Bound<'py, PyAny>,
    qd: &Bound<'py, PyAny>,
    qdd: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyDict>> {
    let (q, qd, qdd) = (vector::<18>(q, "q")?, vector::<18>(qd, "qd")?, vector::<18>(qdd, "qdd")?);
    let mut o = Box::<RneaDerivativeOutputs>::default();
    Generated.rnea_derivatives(&q, &qd, &qdd, &mut o);
    let dict = PyDict::new(py);
    dict.set_item("tau", new_array(py, &[18], &o.tau))?;
    dict.set_item("dtau_dq", new_array(py, &[18, 18], o.dtau_dq.as_flattened()))?;
    dict.set_item("dtau_dqd", new_array(py, &[18, 18], o.dtau_dqd.as_flattened()))?;
    Ok(dict)
}

/// forward_dynamics_derivatives(q, qd, tau, forces, normals=None) -> dict[str, numpy.ndarray]
///
/// ``qdd`` (18) and ``dqdd_dq``, ``dqdd_dqd`` (18×18), ``dqdd_dtau`` (18×12,
/// the joint columns of M⁻¹), ``dqdd_dforces`` (18×12, M⁻¹ Jᵀ), with ``tau``
/// and the world-frame ``forces`` held; arguments as :func:`forward_dynamics`.
#[pyfunction]
#[pyo3(signature = (q, qd, tau, forces, normals=None))]
pub fn forward_dynamics_derivatives<'py>(
    py: Python<'py>,
    q: &Bound<'py, PyAny>,
    qd: &Bound<'py, PyAny>,
    tau: &Bound<'py, PyAny>,
    forces: &Bound<'py, PyAny>,
    normals: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let (q, qd) = (vector::<18>(q, "q")?, vector::<18>(qd, "qd")?);
    let (tau, forces) = (vector::<12>(tau, "tau")?, vector::<12>(forces, "forces")?);
    let normals = normals_arg(normals)?;
    let mut o = Box::<FdDerivativeOutputs>::default();
    Generated.forward_dynamics_derivatives(&q, &qd, &tau, &forces, &normals, &mut o);
    let dict = PyDict::new(py);
    for ((key, shape), data) in FD_KEYS.iter().zip(fd_fields(&o)) {
        dict.set_item(*key, new_array(py, shape, data))?;
    }
    Ok(dict)
}

/// stance_map_derivatives(q, qd, betadd, normals=None) -> dict[str, numpy.ndarray]
///
/// All four feet held: ``qdd`` (18) ``= S β̈ + c`` for the base accelerations
/// ``betadd`` (6), ``dqdd_dq`` (18×18, ``∂(S β̈ + c)/∂q`` with ``β̈`` held) and
/// ``dc_dqd`` (18×18, ``∂c/∂q̇``); ``normals`` (12) as for :func:`kernels`,
/// held fixed.
#[pyfunction]
#[pyo3(signature = (q, qd, betadd, normals=None))]
pub fn stance_map_derivatives<'py>(
    py: Python<'py>,
    q: &Bound<'py, PyAny>,
    qd: &Bound<'py, PyAny>,
    betadd: &Bound<'py, PyAny>,
    normals: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let (q, qd, betadd) = (vector::<18>(q, "q")?, vector::<18>(qd, "qd")?, vector::<6>(betadd, "betadd")?);
    let normals = normals_arg(normals)?;
    let mut o = Box::<StanceMapDerivativeOutputs>::default();
    Generated.stance_map_derivatives(&q, &qd, &betadd, &normals, &mut o);
    let dict = PyDict::new(py);
    for ((key, shape), data) in STANCE_KEYS.iter().zip(stance_fields(&o)) {
        dict.set_item(*key, new_array(py, shape, data))?;
    }
    Ok(dict)
}

/// Each output array's data pointer and per-state size, handed to the worker
/// threads (the arrays are new and referenced only by this call).
struct Rows<const K: usize> {
    ptrs: [*mut f64; K],
    sizes: [usize; K],
}
// SAFETY: each state writes only its own rows; the arrays outlive the parallel loop.
unsafe impl<const K: usize> Sync for Rows<K> {}

impl<const K: usize> Rows<K> {
    /// Writes state `i`'s outputs, `fields[k]` into row `i` of output `k`.
    fn write(&self, i: usize, fields: [&[f64]; K]) {
        for (k, data) in fields.into_iter().enumerate() {
            debug_assert_eq!(data.len(), self.sizes[k], "output {k} of a state");
            // SAFETY: row i of output k, sizes[k] values at offset i·sizes[k] of an (N, …) array.
            unsafe {
                std::ptr::copy_nonoverlapping(data.as_ptr(), self.ptrs[k].add(i * self.sizes[k]), data.len())
            };
        }
    }
}

/// The output arrays of a batched call whose single form returns a dict:
/// one new (N, shape…) array per key.
struct BatchOutputs<'py, const K: usize> {
    keys: &'static [(&'static str, &'static [usize]); K],
    arrays: [Bound<'py, PyArrayDyn<f64>>; K],
}

impl<'py, const K: usize> BatchOutputs<'py, K> {
    fn new(py: Python<'py>, n: usize, keys: &'static [(&'static str, &'static [usize]); K]) -> Self {
        let arrays = std::array::from_fn(|k| {
            let mut shape = vec![n];
            shape.extend_from_slice(keys[k].1);
            unsafe { PyArrayDyn::<f64>::new(py, IxDyn(&shape), false) }
        });
        BatchOutputs { keys, arrays }
    }

    /// Where the worker threads write.
    fn rows(&self) -> Rows<K> {
        Rows {
            ptrs: std::array::from_fn(|k| self.arrays[k].data()),
            sizes: std::array::from_fn(|k| self.keys[k].1.iter().product()),
        }
    }

    fn into_dict(self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let dict = PyDict::new(py);
        for ((key, _), array) in self.keys.iter().zip(self.arrays) {
            dict.set_item(*key, array)?;
        }
        Ok(dict)
    }
}

/// The number of rows of `arrays`, which must all have as many as the first (named `keys`).
fn same_rows(arrays: &[numpy::PyReadonlyArrayDyn<'_, f64>], keys: &[&str]) -> PyResult<usize> {
    let n = arrays[0].as_array().shape()[0];
    for (array, key) in arrays.iter().zip(keys) {
        let rows = array.as_array().shape()[0];
        if rows != n {
            return Err(PyValueError::new_err(format!(
                "\"{}\" has {n} rows but \"{key}\" has {rows}",
                keys[0]
            )));
        }
    }
    Ok(n)
}

/// A batched call's inputs, each `(value, name, cols)` an (N, cols) array:
/// checked, borrowed in place, and all with the same N.
struct BatchInputs<'py, const K: usize> {
    arrays: [numpy::PyReadonlyArrayDyn<'py, f64>; K],
    cols: [usize; K],
    n: usize,
}

impl<'py, const K: usize> BatchInputs<'py, K> {
    fn new(inputs: [(&Bound<'py, PyAny>, &str, usize); K]) -> PyResult<Self> {
        let mut arrays = Vec::with_capacity(K);
        for (value, name, cols) in inputs {
            arrays.push(rows_in_place(value, name, cols)?);
        }
        let n = same_rows(&arrays, &inputs.map(|(_, name, _)| name))?;
        let arrays = arrays.try_into().unwrap_or_else(|_| unreachable!("one array per input"));
        Ok(BatchInputs { arrays, cols: inputs.map(|(_, _, cols)| cols), n })
    }

    /// Runs `f(i, rows)` for every row `i`, with row `i` of each input, on all cores with the GIL released.
    fn for_rows(&self, py: Python<'_>, f: impl Fn(usize, [&[f64]; K]) + Sync + Send) {
        // rows_in_place has checked that each array is contiguous.
        let data: [&[f64]; K] = std::array::from_fn(|k| self.arrays[k].as_slice().expect("contiguous"));
        let (cols, n) = (self.cols, self.n);
        py.detach(|| {
            (0..n)
                .into_par_iter()
                .with_min_len(64)
                .for_each(|i| f(i, std::array::from_fn(|k| &data[k][i * cols[k]..(i + 1) * cols[k]])))
        });
    }
}

type Row<'a> = (&'a [f64; 18], &'a [f64; 18], &'a LegVector, &'a LegVector);

/// The inputs of the batched forward dynamics and its derivatives.
fn dynamics_inputs<'py>(
    q: &Bound<'py, PyAny>,
    qd: &Bound<'py, PyAny>,
    tau: &Bound<'py, PyAny>,
    forces: &Bound<'py, PyAny>,
) -> PyResult<BatchInputs<'py, 4>> {
    BatchInputs::new([(q, "q", 18), (qd, "qd", 18), (tau, "tau", 12), (forces, "forces", 12)])
}

/// A row of [`dynamics_inputs`] as the kernels take it.
fn dynamics_row<'a>([q, qd, tau, forces]: [&'a [f64]; 4]) -> Row<'a> {
    (q.try_into().unwrap(), qd.try_into().unwrap(), tau.try_into().unwrap(), forces.try_into().unwrap())
}

/// forward_dynamics_batch(q, qd, tau, forces) -> numpy.ndarray
///
/// :func:`forward_dynamics` at N states at once (``q``, ``qd``: (N, 18);
/// ``tau``, ``forces``: (N, 12)), on level ground, in parallel on all cores with
/// the GIL released. Returns ``qdd`` (N, 18).
#[pyfunction]
pub fn forward_dynamics_batch<'py>(
    py: Python<'py>,
    q: &Bound<'py, PyAny>,
    qd: &Bound<'py, PyAny>,
    tau: &Bound<'py, PyAny>,
    forces: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let inputs = dynamics_inputs(q, qd, tau, forces)?;
    let array = unsafe { PyArrayDyn::<f64>::new(py, IxDyn(&[inputs.n, 18]), false) };
    let out = Rows { ptrs: [array.data()], sizes: [18] };
    inputs.for_rows(py, |i, row| {
        let (q, qd, tau, forces) = dynamics_row(row);
        let mut qdd = [0.0; 18];
        Generated.forward_dynamics(q, qd, tau, forces, &FLAT_GROUND, &mut qdd);
        out.write(i, [&qdd]);
    });
    Ok(array)
}

/// forward_dynamics_derivatives_batch(q, qd, tau, forces) -> dict[str, numpy.ndarray]
///
/// :func:`forward_dynamics_derivatives` at N states (inputs as
/// :func:`forward_dynamics_batch`), each key with a leading axis N, on level
/// ground, in parallel on all cores with the GIL released.
#[pyfunction]
pub fn forward_dynamics_derivatives_batch<'py>(
    py: Python<'py>,
    q: &Bound<'py, PyAny>,
    qd: &Bound<'py, PyAny>,
    tau: &Bound<'py, PyAny>,
    forces: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyDict>> {
    let inputs = dynamics_inputs(q, qd, tau, forces)?;
    let outputs = BatchOutputs::new(py, inputs.n, &FD_KEYS);
    let out = outputs.rows();
    inputs.for_rows(py, |i, row| {
        let (q, qd, tau, forces) = dynamics_row(row);
        let mut o = Box::<FdDerivativeOutputs>::default();
        Generated.forward_dynamics_derivatives(q, qd, tau, forces, &FLAT_GROUND, &mut o);
        out.write(i, fd_fields(&o));
    });
    outputs.into_dict(py)
}

/// stance_map_derivatives_batch(q, qd, betadd) -> dict[str, numpy.ndarray]
///
/// :func:`stance_map_derivatives` at N states (``q``, ``qd``: (N, 18);
/// ``betadd``: (N, 6)), each key with a leading axis N, on level ground, in
/// parallel on all cores with the GIL released.
#[pyfunction]
pub fn stance_map_derivatives_batch<'py>(
    py: Python<'py>,
    q: &Bound<'py, PyAny>,
    qd: &Bound<'py, PyAny>,
    betadd: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyDict>> {
    let inputs = BatchInputs::new([(q, "q", 18), (qd, "qd", 18), (betadd, "betadd", 6)])?;
    let outputs = BatchOutputs::new(py, inputs.n, &STANCE_KEYS);
    let out = outputs.rows();
    inputs.for_rows(py, |i, [q, qd, betadd]| {
        let (q, qd, betadd) = (q.try_into().unwrap(), qd.try_into().unwrap(), betadd.try_into().unwrap());
        let mut o = Box::<StanceMapDerivativeOutputs>::default();
        Generated.stance_map_derivatives(q, qd, betadd, &FLAT_GROUND, &mut o);
        out.write(i, stance_fields(&o));
    });
    outputs.into_dict(py)
}
