//! `kernels` and `kernels_batch`: the generated kernels on NumPy states.

use crate::arrays::{fill, new_array, rows_in_place, vector, writable, writable_unborrowed};
use numpy::ndarray::IxDyn;
use numpy::{PyArrayDyn, PyArrayMethods, PyReadwriteArrayDyn};
use pushrec_codegen::stance::{StanceRows, StanceSet, MAX_BETA, MAX_EDGES};
use pushrec_codegen::{KernelOutputs, Kernels, Normals, FLAT_GROUND};
use pushrec_generated::Generated;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyString};
use rayon::prelude::*;

/// Number of output arrays.
pub const OUTPUTS: usize = 10;

/// The output keys (the arrays of `pushrec kernels`) and each one's shape per
/// state with all four feet down; a stance set changes those of `S`, `L1`, `L2` ([`Shape::of`]).
pub const KEYS: [(&str, &[usize]); OUTPUTS] = [
    ("M", &[18, 18]),
    ("V", &[18]),
    ("G", &[18]),
    ("J", &[12, 18]),
    ("Jdot_qd", &[12]),
    ("feet", &[12]),
    ("S", &[18, 6]),
    ("c", &[18]),
    ("L1", &[4, 6]),
    ("L2", &[4]),
];

/// Index of `c` in [`KEYS`]: added with the stance sets, so an `out` dict may leave it out.
const OFFSET: usize = 7;

/// The keys of [`KEYS`] as Python strings, made once (not per call).
fn key_strings(py: Python<'_>) -> &[Py<PyString>; OUTPUTS] {
    static STRINGS: PyOnceLock<[Py<PyString>; OUTPUTS]> = PyOnceLock::new();
    STRINGS.get_or_init(py, || KEYS.map(|(key, _)| PyString::intern(py, key).unbind()))
}

/// The shape of an output (at most three axes: a batch's leading N, then the per-state shape).
#[derive(Clone, Copy, Debug)]
struct Shape {
    axes: [usize; 3],
    len: usize,
}

impl Shape {
    /// Output `k`'s shape per state for `stance` (`None`: all four feet, the shapes of [`KEYS`]).
    fn of(k: usize, stance: Option<StanceSet>) -> Shape {
        let (dim, edges) = stance.map_or((6, 4), |set| (set.dim(), set.count()));
        let axes: &[usize] = match KEYS[k].0 {
            "S" => &[18, dim],
            "L1" => &[edges, dim],
            "L2" => &[edges],
            _ => KEYS[k].1,
        };
        let mut shape = Shape { axes: [0; 3], len: axes.len() };
        shape.axes[..axes.len()].copy_from_slice(axes);
        shape
    }

    /// This shape with a leading axis of `rows`.
    fn batched(self, rows: usize) -> Shape {
        let mut axes = [rows, 0, 0];
        axes[1..=self.len].copy_from_slice(self.dims());
        Shape { axes, len: self.len + 1 }
    }

    fn dims(&self) -> &[usize] {
        &self.axes[..self.len]
    }

    fn size(&self) -> usize {
        self.dims().iter().product()
    }
}

/// One state's outputs: the `all` kernel's, and a stance set's rows packed row-major.
pub struct Scratch {
    outputs: KernelOutputs,
    rows: StanceRows,
    /// `S_P`, 18 × dim β, row-major.
    stance_map: [f64; 18 * MAX_BETA],
    /// `L¹_P`, m × dim β, row-major.
    edge_gain: [f64; MAX_EDGES * MAX_BETA],
}

impl Scratch {
    pub fn boxed() -> Box<Scratch> {
        Box::new(Scratch {
            outputs: KernelOutputs::default(),
            rows: StanceRows::default(),
            stance_map: [0.0; 18 * MAX_BETA],
            edge_gain: [0.0; MAX_EDGES * MAX_BETA],
        })
    }

    /// The kernels at `q`, `qd`, and with a stance set, that set's rows (allocation-free).
    fn evaluate(&mut self, q: &[f64; 18], qd: &[f64; 18], normals: &Normals, stance: Option<StanceSet>) {
        Generated.all(q, qd, normals, &mut self.outputs);
        if let Some(set) = stance {
            self.rows.update(&self.outputs, set);
            let (dim, edges) = (self.rows.dim, self.rows.edge_count);
            for (row, packed) in self.rows.stance_map.iter().zip(self.stance_map.chunks_exact_mut(dim)) {
                packed.copy_from_slice(&row[..dim]);
            }
            for (row, packed) in self.rows.edge_gain[..edges].iter().zip(self.edge_gain.chunks_exact_mut(dim))
            {
                packed.copy_from_slice(&row[..dim]);
            }
        }
    }

    /// The outputs in the order of [`KEYS`], flat and row-major, for the `stance` last evaluated.
    fn fields(&self, stance: Option<StanceSet>) -> [&[f64]; OUTPUTS] {
        let o = &self.outputs;
        let mut fields: [&[f64]; OUTPUTS] = [
            o.mass_matrix.as_flattened(),
            &o.coriolis,
            &o.gravity,
            o.foot_jacobian.as_flattened(),
            &o.foot_bias,
            o.feet.as_flattened(),
            o.stance_map.as_flattened(),
            &o.stance_offset,
            o.edge_gain.as_flattened(),
            &o.edge_offset,
        ];
        if stance.is_some() {
            let (dim, edges) = (self.rows.dim, self.rows.edge_count);
            fields[6] = &self.stance_map[..18 * dim];
            fields[7] = &self.rows.stance_offset;
            fields[8] = &self.edge_gain[..edges * dim];
            fields[9] = &self.rows.edge_offset[..edges];
        }
        fields
    }
}

/// The `stance` argument: four booleans in leg order (LF, LH, RH, RF; a
/// sequence or a bool array), or the written set (`"123"`); at least two feet.
/// A `ValueError` names what is wrong. Allocation-free for a list, tuple or array.
pub fn stance_arg(obj: &Bound<'_, PyAny>) -> PyResult<StanceSet> {
    let refused = |e: pushrec_codegen::stance::StanceError| PyValueError::new_err(format!("\"stance\": {e}"));
    if let Ok(text) = obj.cast::<PyString>() {
        return text.to_cow()?.parse().map_err(refused);
    }
    let not_a_set = |_| {
        let found = obj.get_type().name().map(|s| s.to_string()).unwrap_or_default();
        PyValueError::new_err(format!(
            "\"stance\" must be 4 booleans (leg order LF, LH, RH, RF) or a set like \"123\", found {found}"
        ))
    };
    let len = obj.len().map_err(not_a_set)?;
    if len != 4 {
        return Err(PyValueError::new_err(format!(
            "\"stance\" must have 4 booleans (leg order LF, LH, RH, RF), found {len}"
        )));
    }
    let mut feet = [false; 4];
    for (leg, foot) in feet.iter_mut().enumerate() {
        let item = obj.get_item(leg).map_err(not_a_set)?;
        *foot = item.extract::<bool>().map_err(|_| {
            let kind = item.get_type().name().map(|s| s.to_string()).unwrap_or_default();
            PyValueError::new_err(format!("\"stance\"[{leg}] must be a bool, found {kind}"))
        })?;
    }
    StanceSet::new(feet).map_err(refused)
}

/// kernels(q, qd, normals=None, out=None, stance=None) -> dict[str, numpy.ndarray]
///
/// The generated kernels at one state. ``q`` and ``qd`` are C-contiguous
/// float64 arrays of shape (18,), finite, read in place. ``normals``
/// (optional, shape (12,): the unit ground normal under each foot, world, leg
/// order) places ball feet's contact points; world z for every foot when
/// omitted. Returns the arrays of ``pushrec kernels``: ``M`` (18×18), ``V``
/// (18), ``G`` (18), ``J`` (12×18, world linear velocities of the contact
/// points), ``Jdot_qd`` (12), ``feet`` (12, contact points, world, m), ``S``
/// (18×6 stance map) and ``c`` (18, its offset: q̈ = S β̈ + c), ``L1`` (4×6)
/// and ``L2`` (4) edge rows, N·m. ``stance``: the feet on the ground, 4 bools
/// in leg order (LF, LH, RH, RF) or the written set (``"123"``), at least
/// two; ``S``, ``c``, ``L1``, ``L2`` are then that set's: (18, dim β), (18,),
/// (m, dim β), (m,) with dim β = 6 + 3 · swing legs and m support edges
/// (conventions, *Stance sets*). ``out``: a dict holding every key with a
/// writeable C-contiguous float64 array of that shape (the stance set's
/// shapes when ``stance`` is given; ``c`` may be left out), written into and
/// returned (no array is created).
///
/// Raises TypeError (not a float64 array, ``out`` not a dict) or ValueError
/// (shape, non-contiguous, NaN or ±∞, a read-only or missing ``out`` array, a
/// bad ``stance``).
#[pyfunction]
#[pyo3(signature = (q, qd, normals=None, out=None, stance=None))]
pub fn kernels<'py>(
    py: Python<'py>,
    q: &Bound<'py, PyAny>,
    qd: &Bound<'py, PyAny>,
    normals: Option<&Bound<'py, PyAny>>,
    out: Option<&Bound<'py, PyAny>>,
    stance: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let (q, qd) = (vector::<18>(q, "q")?, vector::<18>(qd, "qd")?);
    let normals: Normals = match normals {
        None => FLAT_GROUND,
        Some(n) => {
            let flat = vector::<12>(n, "normals")?;
            std::array::from_fn(|l| [flat[3 * l], flat[3 * l + 1], flat[3 * l + 2]])
        }
    };
    let stance = stance.map(stance_arg).transpose()?;
    let call = Call { q: &q, qd: &qd, normals: &normals, stance };
    SCRATCH.with(|cell| match cell.try_borrow_mut() {
        Ok(mut scratch) => kernels_into(py, &call, out, &mut scratch),
        // Re-entered on this thread (Python code run by a finalizer while the arrays were made).
        Err(_) => kernels_into(py, &call, out, &mut Scratch::boxed()),
    })
}

thread_local! {
    /// The outputs of one `kernels` call, allocated once per thread (not per call).
    static SCRATCH: std::cell::RefCell<Box<Scratch>> = std::cell::RefCell::new(Scratch::boxed());
}

/// The checked arguments of one `kernels` call.
struct Call<'a> {
    q: &'a [f64; 18],
    qd: &'a [f64; 18],
    normals: &'a Normals,
    stance: Option<StanceSet>,
}

/// `kernels` at a checked state, `scratch` its outputs.
fn kernels_into<'py>(
    py: Python<'py>,
    call: &Call<'_>,
    out: Option<&Bound<'py, PyAny>>,
    scratch: &mut Scratch,
) -> PyResult<Bound<'py, PyDict>> {
    match out {
        None => {
            scratch.evaluate(call.q, call.qd, call.normals, call.stance);
            let dict = PyDict::new(py);
            for (k, (key, data)) in key_strings(py).iter().zip(scratch.fields(call.stance)).enumerate() {
                dict.set_item(key.bind(py), new_array(py, Shape::of(k, call.stance).dims(), data))?;
            }
            Ok(dict)
        }
        Some(out) => {
            let dict = out_dict(out)?;
            let mut arrays: Vec<(usize, Bound<'py, PyArrayDyn<f64>>)> = Vec::with_capacity(OUTPUTS);
            for (k, (key, (name, _))) in key_strings(py).iter().zip(&KEYS).enumerate() {
                let item = match dict.get_item(key.bind(py))? {
                    Some(item) => item,
                    None if k == OFFSET => continue,
                    None => return Err(missing(name)),
                };
                let shape = Shape::of(k, call.stance);
                arrays.push((k, writable_unborrowed(&item, &out_names()[k], shape.dims())?.clone()));
            }
            refuse_overlaps(&arrays)?;
            scratch.evaluate(call.q, call.qd, call.normals, call.stance);
            let fields = scratch.fields(call.stance);
            for (k, array) in &arrays {
                fill(array, &out_names()[*k], fields[*k])?;
            }
            Ok(dict.clone())
        }
    }
}

/// Refuses two of the (checked, C-contiguous) `out` arrays sharing memory, naming the later one.
fn refuse_overlaps(arrays: &[(usize, Bound<'_, PyArrayDyn<f64>>)]) -> PyResult<()> {
    let range = |a: &Bound<'_, PyArrayDyn<f64>>| {
        let start = a.data() as usize;
        (start, start + 8 * numpy::PyUntypedArrayMethods::len(a))
    };
    for (n, (k, later)) in arrays.iter().enumerate() {
        let (start, end) = range(later);
        if arrays[..n].iter().map(|(_, a)| range(a)).any(|(s, e)| start < e && s < end) {
            return Err(PyValueError::new_err(format!(
                "\"out['{}']\" overlaps another array of the call",
                KEYS[*k].0
            )));
        }
    }
    Ok(())
}

/// The names of the `out` arrays in messages (`out['M']`, ...), made once.
fn out_names() -> &'static [String; OUTPUTS] {
    static NAMES: std::sync::OnceLock<[String; OUTPUTS]> = std::sync::OnceLock::new();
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

/// The `ValueError` naming a key missing from `out`.
fn missing(name: &str) -> PyErr {
    PyValueError::new_err(format!("\"out\" has no \"{name}\""))
}

/// Raw output pointers shared by the worker threads; each state writes only its
/// own rows. Null: an output the caller's `out` left out (only `c`).
struct Outputs([*mut f64; OUTPUTS]);
// SAFETY: the pointers address arrays kept alive by the caller for the whole
// parallel loop, and state i writes only the disjoint range of row i.
unsafe impl Sync for Outputs {}

/// kernels_batch(q, qd, out=None, stance=None) -> dict[str, numpy.ndarray]
///
/// The kernels at N states at once, in parallel on all cores with the GIL
/// released. ``q`` and ``qd`` are C-contiguous float64 arrays of shape
/// (N, 18), finite, read in place. Returns the keys of :func:`kernels`, each
/// with a leading axis N (``M`` is N×18×18, ...), on level ground (normals
/// world z). ``stance``: one stance set for every state, as in
/// :func:`kernels` (``S`` is then N×18×dim β, ...). ``out``: a dict holding
/// every key with a writeable C-contiguous float64 array of that shape (``c``
/// may be left out), to write into instead (it is returned; no array is
/// created). Raises like :func:`kernels`, and ValueError for an ``out`` array
/// of the wrong shape, read-only, or overlapping another array of the call.
#[pyfunction]
#[pyo3(signature = (q, qd, out=None, stance=None))]
pub fn kernels_batch<'py>(
    py: Python<'py>,
    q: &Bound<'py, PyAny>,
    qd: &Bound<'py, PyAny>,
    out: Option<&Bound<'py, PyAny>>,
    stance: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let stance = stance.map(stance_arg).transpose()?;
    let (q, qd) = (rows_in_place(q, "q", 18)?, rows_in_place(qd, "qd", 18)?);
    let (q_rows, qd_rows) = (q.as_array().shape()[0], qd.as_array().shape()[0]);
    if q_rows != qd_rows {
        return Err(PyValueError::new_err(format!("\"q\" has {q_rows} rows but \"qd\" has {qd_rows}")));
    }
    let (q, qd) = (q.as_slice()?, qd.as_slice()?);
    let shape_of = |k: usize| Shape::of(k, stance).batched(q_rows);
    match out {
        None => {
            let arrays: [Bound<'py, PyArrayDyn<f64>>; OUTPUTS] = std::array::from_fn(|k| unsafe {
                PyArrayDyn::<f64>::new(py, IxDyn(shape_of(k).dims()), false)
            });
            // The arrays are new and C-contiguous; nothing else refers to them yet.
            let outputs = Outputs(std::array::from_fn(|k| arrays[k].data()));
            py.detach(|| fill_batch(q, qd, stance, &outputs));
            let dict = PyDict::new(py);
            for (key, array) in key_strings(py).iter().zip(arrays) {
                dict.set_item(key.bind(py), array)?;
            }
            Ok(dict)
        }
        Some(out) => {
            let dict = out_dict(out)?;
            let mut views: [Option<PyReadwriteArrayDyn<'py, f64>>; OUTPUTS] = Default::default();
            for (k, (key, (name, _))) in key_strings(py).iter().zip(&KEYS).enumerate() {
                let item = match dict.get_item(key.bind(py))? {
                    Some(item) => item,
                    None if k == OFFSET => continue,
                    None => return Err(missing(name)),
                };
                views[k] = Some(writable(&item, &out_names()[k], shape_of(k).dims())?);
            }
            // Each view is borrowed for writing (the borrows refuse overlaps) and C-contiguous.
            let outputs = Outputs(std::array::from_fn(|k| {
                views[k].as_mut().map_or(std::ptr::null_mut(), |v| v.as_array_mut().as_mut_ptr())
            }));
            py.detach(|| fill_batch(q, qd, stance, &outputs));
            drop(views);
            Ok(dict.clone())
        }
    }
}

/// Evaluates every state of the flat `q`, `qd` (18 per state) into `outputs`, on all cores.
fn fill_batch(q: &[f64], qd: &[f64], stance: Option<StanceSet>, outputs: &Outputs) {
    let sizes: [usize; OUTPUTS] = std::array::from_fn(|k| Shape::of(k, stance).size());
    q.par_chunks_exact(18).zip(qd.par_chunks_exact(18)).enumerate().with_min_len(64).for_each_init(
        Scratch::boxed,
        |scratch, (i, (q, qd))| {
            let (q, qd): (&[f64; 18], &[f64; 18]) = (q.try_into().unwrap(), qd.try_into().unwrap());
            scratch.evaluate(q, qd, &FLAT_GROUND, stance);
            for (k, data) in scratch.fields(stance).into_iter().enumerate() {
                if outputs.0[k].is_null() {
                    continue;
                }
                // SAFETY: row i of output k is `sizes[k]` values at offset i·sizes[k], inside the array.
                unsafe {
                    std::ptr::copy_nonoverlapping(data.as_ptr(), outputs.0[k].add(i * sizes[k]), sizes[k])
                };
            }
        },
    );
}

/// Evaluates the batch without Python, for the overhead benchmark.
pub fn batch_in_rust(q: &[f64], qd: &[f64], buffers: &mut [Vec<f64>; OUTPUTS]) {
    let outputs = Outputs(std::array::from_fn(|k| buffers[k].as_mut_ptr()));
    fill_batch(q, qd, None, &outputs);
}
