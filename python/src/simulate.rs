//! `simulate`: a closed-loop run on the built-in simulator, the log as arrays.

use crate::arrays::new_array;
use crate::convert::{json_to_py, py_to_toml};
use pushrec::record::Sample;
use pushrec::report::{self, Summary, Tolerance};
use pushrec::run::RunOutput;
use pushrec::scenario::Scenario;
use pushrec_control::{Backend, TorqueLaw};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyDictMethods};
use serde_json::{json, Value};
use std::path::PathBuf;

/// A scenario from a path or a dict, with the law and backend overridden if given.
pub fn load_scenario(obj: &Bound<'_, PyAny>, law: Option<&str>, backend: Option<&str>) -> PyResult<Scenario> {
    let error = |e: pushrec::scenario::ScenarioError| PyValueError::new_err(e.to_string());
    let mut scenario = if obj.is_instance_of::<PyDict>() {
        let text = toml::to_string(&py_to_toml(obj, "")?)
            .map_err(|e| PyValueError::new_err(format!("<scenario>: {e}")))?;
        Scenario::parse(&text).map_err(error)?
    } else {
        let path: PathBuf = obj.extract().map_err(|_| {
            PyTypeError::new_err("scenario must be a path (str or os.PathLike) or a dict".to_string())
        })?;
        Scenario::load(&path).map_err(error)?
    };
    if let Some(law) = law {
        scenario.control.torque_law = variant::<TorqueLaw>("law", law)?;
    }
    if let Some(backend) = backend {
        scenario.control.backend = variant::<Backend>("backend", backend)?;
    }
    Ok(scenario)
}

/// A settings enum from its scenario-file name.
fn variant<T: serde::de::DeserializeOwned>(what: &str, name: &str) -> PyResult<T> {
    serde_json::from_value(Value::String(name.to_owned()))
        .map_err(|e| PyValueError::new_err(format!("{what}: {e}")))
}

/// simulate(scenario, law=None, backend=None) -> dict
///
/// Runs the scenario (path or dict, as for :class:`Controller`) closed-loop
/// on the built-in simulator, as ``pushrec simulate`` does, with the GIL
/// released. Returns ``{"log": {...}, "summary": {...}}``: ``log`` holds one
/// array per column of the run's samples with a leading axis over the ticks
/// (``t`` (N,), ``q`` (N, 18), ``tau`` (N, 12), ``force_true`` (N, 4, 3),
/// ``fallback`` (N,) bool, ...); ``summary`` is what ``summary.json`` holds
/// (``run``, ``metrics``, ``paper``, ``ended_early``, ``simulator_violations``).
/// Raises ValueError for a bad scenario, law or backend.
#[pyfunction]
#[pyo3(signature = (scenario, law=None, backend=None))]
pub fn simulate<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    law: Option<&str>,
    backend: Option<&str>,
) -> PyResult<Bound<'py, PyDict>> {
    let scenario = load_scenario(scenario, law, backend)?;
    let robot = crate::built_robot()?;
    let run = py
        .detach(|| pushrec::run::simulate(&scenario, robot, &mut |_| {}))
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    let summary = summary(&scenario, robot, &run)?;
    let out = PyDict::new(py);
    out.set_item("log", log_arrays(py, &run.samples)?)?;
    out.set_item("summary", json_to_py(py, &summary)?)?;
    Ok(out)
}

/// What `summary.json` of `pushrec simulate` holds for this run.
fn summary(scenario: &Scenario, robot: &pushrec_codegen::Robot, run: &RunOutput) -> PyResult<Value> {
    let metrics = report::compute_metrics(&run.samples, &Tolerance::default())
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    let info = pushrec::outputs::run_info(scenario, robot);
    let summary = Summary { run: &info, metrics: &metrics, paper: scenario.paper.as_ref() };
    let mut value = serde_json::to_value(summary).map_err(|e| PyValueError::new_err(e.to_string()))?;
    if let Some(map) = value.as_object_mut() {
        map.insert("ended_early".into(), json!(run.ended_early));
        let intervals: Vec<Value> = run
            .violations
            .iter()
            .map(|v| {
                json!({"foot": report::LEGS[v.foot], "start": v.start, "end": v.end, "slip": v.slip,
                "lift_off": v.lift_off, "peak_friction_ratio": v.peak_friction_ratio, "min_normal": v.min_normal})
            })
            .collect();
        map.insert("simulator_violations".into(), Value::Array(intervals));
    }
    Ok(value)
}

/// One array per field of [`Sample`] (read through its `Serialize`, so new
/// fields appear without code here), leading axis over the samples.
fn log_arrays<'py>(py: Python<'py>, samples: &[Sample]) -> PyResult<Bound<'py, PyDict>> {
    let to_json = |s: &Sample| serde_json::to_value(s).map_err(|e| PyValueError::new_err(e.to_string()));
    let template = to_json(&Sample::default())?;
    let rows = samples.iter().map(to_json).collect::<PyResult<Vec<_>>>()?;
    let dict = PyDict::new(py);
    let Value::Object(fields) = template else { return Ok(dict) };
    for (key, first) in &fields {
        let mut shape = vec![samples.len()];
        shape_of(first, &mut shape);
        let mut flat = Vec::with_capacity(shape.iter().product());
        for row in &rows {
            flatten(&row[key.as_str()], &mut flat);
        }
        if flat.len() != shape.iter().product::<usize>() {
            return Err(PyValueError::new_err(format!("log column {key} is ragged")));
        }
        let array = new_array(py, &shape, &flat);
        let typed = match first {
            Value::Bool(_) => array.call_method1("astype", ("bool",))?,
            Value::Number(n) if !n.is_f64() => array.call_method1("astype", ("int64",))?,
            _ => array.into_any(),
        };
        dict.set_item(key, typed)?;
    }
    Ok(dict)
}

fn shape_of(value: &Value, shape: &mut Vec<usize>) {
    if let Value::Array(items) = value {
        shape.push(items.len());
        if let Some(first) = items.first() {
            shape_of(first, shape);
        }
    }
}

/// Appends the numbers of `value` in row-major order (null → NaN, bool → 0/1).
fn flatten(value: &Value, out: &mut Vec<f64>) {
    match value {
        Value::Array(items) => items.iter().for_each(|v| flatten(v, out)),
        Value::Bool(b) => out.push(f64::from(u8::from(*b))),
        Value::Number(n) => out.push(n.as_f64().unwrap_or(f64::NAN)),
        _ => out.push(f64::NAN),
    }
}
