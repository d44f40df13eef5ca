//! # pushrec (Python)
//!
//! The `pushrec` Python extension: the generated kernels, the push-recovery
//! controller and the closed-loop simulator of the robot the crate was built
//! for (`PUSHREC_ROBOT`), with NumPy arrays in and out.
//!
//! Bad input raises `TypeError` (not a float64 NumPy array, or a value of the
//! wrong kind) or `ValueError` (wrong shape, non-contiguous, NaN or ±∞, a bad
//! scenario, an unknown law or backend), with the messages of the command line.
//! Nothing a caller passes makes it panic.

mod arrays;
mod bench;
mod controller;
mod convert;
mod kernels;
mod optimal;
mod replay;
mod simulate;

use pushrec_codegen::Robot;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::OnceLock;

/// The robot the kernels were generated from, parsed once.
fn built_robot() -> PyResult<&'static Robot> {
    static ROBOT: OnceLock<Result<Robot, String>> = OnceLock::new();
    ROBOT
        .get_or_init(|| pushrec_generated::built_robot().map_err(|e| e.to_string()))
        .as_ref()
        .map_err(|e| PyValueError::new_err(e.clone()))
}

/// robot() -> dict
///
/// The robot the extension was built for: ``name``; ``coordinates`` (the 18
/// names of q in order: x, y, z, roll, pitch, yaw, then the joints); ``legs``
/// (list of dicts with ``name``, ``joints``, ``foot``); ``masses`` (body name →
/// kg, bodies with mass); ``total_mass`` (kg); ``torque_limits`` (12, N·m, NaN
/// where the URDF gives none); ``joint_ranges`` (12×2, rad, NaN where none);
/// ``stance`` (12 nominal joint angles, rad); ``robot_toml`` and ``urdf`` (paths).
#[pyfunction]
fn robot(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let robot = built_robot()?;
    let model = &robot.model;
    let d = PyDict::new(py);
    d.set_item("name", &robot.name)?;
    d.set_item("coordinates", model.coordinate_names().to_vec())?;
    let legs = leg_dicts(py, robot)?;
    d.set_item("legs", legs)?;
    let masses = PyDict::new(py);
    for &b in &model.segments {
        masses.set_item(&model.bodies[b].name, model.bodies[b].mass.mass)?;
    }
    d.set_item("masses", masses)?;
    d.set_item("total_mass", model.total_mass())?;
    let limits = robot.torque_limits.map(|l| l.unwrap_or(f64::NAN));
    d.set_item("torque_limits", arrays::new_array(py, &[12], &limits))?;
    let ranges: Vec<f64> = robot.joint_ranges.iter().flat_map(|r| r.unwrap_or([f64::NAN; 2])).collect();
    d.set_item("joint_ranges", arrays::new_array(py, &[12, 2], &ranges))?;
    d.set_item("stance", arrays::new_array(py, &[12], &robot.stance))?;
    d.set_item("robot_toml", robot.toml_path.display().to_string())?;
    d.set_item("urdf", robot.urdf_path.display().to_string())?;
    Ok(d)
}

fn leg_dicts<'py>(py: Python<'py>, robot: &Robot) -> PyResult<Vec<Bound<'py, PyDict>>> {
    let model = &robot.model;
    model
        .legs
        .iter()
        .zip(&model.feet)
        .map(|(leg, foot)| {
            let d = PyDict::new(py);
            d.set_item("name", &leg.name)?;
            d.set_item("joints", leg.joints.to_vec())?;
            d.set_item("foot", &foot.name)?;
            Ok(d)
        })
        .collect()
}

/// The `pushrec` module.
#[pymodule]
fn pushrec(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(robot, m)?)?;
    m.add_function(wrap_pyfunction!(kernels::kernels, m)?)?;
    m.add_function(wrap_pyfunction!(kernels::kernels_batch, m)?)?;
    m.add_function(wrap_pyfunction!(optimal::mass_matrix_inverse, m)?)?;
    m.add_function(wrap_pyfunction!(optimal::forward_dynamics, m)?)?;
    m.add_function(wrap_pyfunction!(optimal::rnea_derivatives, m)?)?;
    m.add_function(wrap_pyfunction!(optimal::forward_dynamics_derivatives, m)?)?;
    m.add_function(wrap_pyfunction!(optimal::stance_map_derivatives, m)?)?;
    m.add_function(wrap_pyfunction!(optimal::forward_dynamics_batch, m)?)?;
    m.add_function(wrap_pyfunction!(optimal::forward_dynamics_derivatives_batch, m)?)?;
    m.add_function(wrap_pyfunction!(optimal::stance_map_derivatives_batch, m)?)?;
    m.add_function(wrap_pyfunction!(simulate::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(replay::write_replay, m)?)?;
    m.add_function(wrap_pyfunction!(bench::_rust_ns_per_call, m)?)?;
    m.add_function(wrap_pyfunction!(bench::_rust_ns_each, m)?)?;
    m.add_class::<controller::PyController>()?;
    m.add_class::<controller::PyDiagnostics>()?;
    m.add("KERNEL_KEYS", kernels::KEYS.map(|(k, _)| k).to_vec())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
