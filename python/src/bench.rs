//! The Rust side of the overhead benchmark (`verify/python/bench_overhead.py`):
//! the same calls as the Python API, timed in Rust without Python in between.

use crate::arrays::{new_array, rows};
use crate::kernels::{batch_in_rust, KEYS};
use crate::simulate::load_scenario;
use numpy::PyArrayDyn;
use pushrec_codegen::{KernelOutputs, Kernels, FLAT_GROUND};
use pushrec_control::TickInput;
use pushrec_generated::Generated;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::hint::black_box;
use std::time::Instant;

/// _rust_ns_per_call(kind, q, qd, scenario=None, repeats=1) -> float
///
/// Benchmark helper: ns per state of ``kind`` ("kernels": ``Generated::all``
/// one state after another; "kernels_batch": the batched loop on all cores
/// into buffers already written once;
/// "tick": ``Controller::tick`` of ``scenario``'s controller over the states in
/// order, the first pose held) over the (N, 18) states, ``repeats`` times.
#[pyfunction]
#[pyo3(signature = (kind, q, qd, scenario=None, repeats=1))]
pub fn _rust_ns_per_call(
    py: Python<'_>,
    kind: &str,
    q: &Bound<'_, PyAny>,
    qd: &Bound<'_, PyAny>,
    scenario: Option<&Bound<'_, PyAny>>,
    repeats: usize,
) -> PyResult<f64> {
    let (q, qd) = (rows(q, "q", 18)?, rows(qd, "qd", 18)?);
    let n = (q.len() / 18).min(qd.len() / 18);
    let repeats = repeats.max(1);
    let states = || q.chunks_exact(18).zip(qd.chunks_exact(18)).take(n).map(|(a, b)| as18(a, b));
    let start = Instant::now();
    match kind {
        "kernels" => {
            let mut out = Box::<KernelOutputs>::default();
            for _ in 0..repeats {
                for (q, qd) in states() {
                    Generated.all(black_box(&q), black_box(&qd), &FLAT_GROUND, &mut out);
                    black_box(&out);
                }
            }
        }
        "kernels_batch" => {
            let mut buffers: [Vec<f64>; crate::kernels::OUTPUTS] =
                std::array::from_fn(|k| vec![0.0; n * KEYS[k].1.iter().product::<usize>()]);
            let (q, qd) = (&q[..n * 18], &qd[..n * 18]);
            // One pass untimed, so the buffers' pages are mapped: the loop alone is timed.
            py.detach(|| batch_in_rust(q, qd, &mut buffers));
            let start = Instant::now();
            py.detach(|| (0..repeats).for_each(|_| batch_in_rust(q, qd, &mut buffers)));
            return Ok(start.elapsed().as_nanos() as f64 / (repeats * n.max(1)) as f64);
        }
        "tick" => {
            let (mut controller, frames) = tick_controller(scenario)?;
            let target: [f64; 6] = std::array::from_fn(|k| q[k]);
            let inputs: Vec<TickInput> = states()
                .map(|(q, qd)| TickInput {
                    q,
                    qd,
                    base_desired: target,
                    base_rate_desired: [0.0; 6],
                    contact_frames: frames,
                    ..TickInput::default()
                })
                .collect();
            let start = Instant::now();
            for _ in 0..repeats {
                for input in &inputs {
                    black_box(controller.tick(black_box(input)));
                }
            }
            return Ok(start.elapsed().as_nanos() as f64 / (repeats * n.max(1)) as f64);
        }
        other => return Err(PyValueError::new_err(format!("unknown kind {other:?}"))),
    }
    Ok(start.elapsed().as_nanos() as f64 / (repeats * n.max(1)) as f64)
}

fn as18(a: &[f64], b: &[f64]) -> ([f64; 18], [f64; 18]) {
    (std::array::from_fn(|k| a[k]), std::array::from_fn(|k| b[k]))
}

/// _rust_ns_each(kind, q, qd, scenario=None) -> numpy.ndarray
///
/// Benchmark helper: the wall time (ns) of each call of ``kind`` on the (N,
/// 18) states, timed one by one in Rust with ``std::time::Instant``: "kernels"
/// (``Generated::all`` per state), "tick" (``Controller::tick`` of
/// ``scenario``'s controller over the states in order, the first pose held,
/// as ``Controller.tick`` without ``base_desired``) or "empty" (nothing
/// between the two clock reads: the cost of the timing itself). Returns (N,).
/// Replaying the same states on a fresh controller repeats the same work, so
/// the fastest of several replays per call is the least disturbed time of
/// that call on a shared machine.
#[pyfunction]
#[pyo3(signature = (kind, q, qd, scenario=None))]
pub fn _rust_ns_each<'py>(
    py: Python<'py>,
    kind: &str,
    q: &Bound<'py, PyAny>,
    qd: &Bound<'py, PyAny>,
    scenario: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let (q, qd) = (rows(q, "q", 18)?, rows(qd, "qd", 18)?);
    let n = (q.len() / 18).min(qd.len() / 18);
    let states: Vec<([f64; 18], [f64; 18])> =
        q.chunks_exact(18).zip(qd.chunks_exact(18)).take(n).map(|(a, b)| as18(a, b)).collect();
    let mut ns = vec![0.0; n];
    let mut time = |k: usize, f: &mut dyn FnMut()| {
        let start = Instant::now();
        f();
        ns[k] = start.elapsed().as_nanos() as f64;
    };
    match kind {
        "empty" => (0..n).for_each(|k| time(k, &mut || ())),
        "kernels" => {
            let mut out = Box::<KernelOutputs>::default();
            for (k, (q, qd)) in states.iter().enumerate() {
                time(k, &mut || {
                    Generated.all(black_box(q), black_box(qd), &FLAT_GROUND, &mut out);
                    black_box(&out);
                });
            }
        }
        "tick" => {
            let (mut controller, frames) = tick_controller(scenario)?;
            let target: [f64; 6] = std::array::from_fn(|k| q[k]);
            for (k, &(q, qd)) in states.iter().enumerate() {
                let input = TickInput {
                    q,
                    qd,
                    base_desired: target,
                    base_rate_desired: [0.0; 6],
                    contact_frames: frames,
                    ..TickInput::default()
                };
                time(k, &mut || {
                    black_box(controller.tick(black_box(&input)));
                });
            }
        }
        other => return Err(PyValueError::new_err(format!("unknown kind {other:?}"))),
    }
    Ok(new_array(py, &[n], &ns))
}

/// The controller `tick` is timed on: set up from `scenario` as `serve` sets it up.
fn tick_controller(
    scenario: Option<&Bound<'_, PyAny>>,
) -> PyResult<(pushrec_control::Controller<Generated>, [nalgebra::Matrix3<f64>; 4])> {
    let scenario = scenario.ok_or_else(|| PyValueError::new_err("tick needs a scenario"))?;
    let scenario = load_scenario(scenario, None, None)?;
    pushrec::serve::scenario_controller(&scenario, crate::built_robot()?)
        .map_err(|e| PyValueError::new_err(e.to_string()))
}
