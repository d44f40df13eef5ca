//! `Controller`: the controller `serve` runs, one tick per call.

use crate::arrays::{block, fill, new_array, vector, writable_unborrowed};
use crate::convert::json_to_py;
use crate::kernels::stance_arg;
use crate::simulate::load_scenario;
use nalgebra::Matrix3;
use numpy::PyArrayDyn;
use pushrec_codegen::stance::StanceSet;
use pushrec_control::{Controller, SwingTarget, TickInput, TickOutput};
use pushrec_generated::Generated;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::sync::Mutex;

/// Controller(scenario, law=None, backend=None)
///
/// The push-recovery controller of a scenario, set up as ``pushrec serve``
/// sets it up: the scenario's gains, law, backend, stability model and
/// friction pyramid (contact frames and μ from its terrain), and the holding
/// torques of the standing pose as the safe torques.
///
/// ``scenario`` is a path (str or os.PathLike) to a scenario TOML file, or a
/// dict with the same content. ``law`` ("paper", "consistent", "optimal")
/// and ``backend`` ("dense", "clarabel") override the scenario's. Raises
/// ValueError with the command line's message for a bad scenario, law or
/// backend, TypeError for a value that is not TOML data.
#[pyclass(name = "Controller", module = "pushrec")]
pub struct PyController {
    /// Behind a lock so the object may be shared between Python threads (one tick at a time).
    controller: Mutex<Controller<Generated>>,
    frames: [Matrix3<f64>; 4],
    target: Option<[f64; 6]>,
}

#[pymethods]
impl PyController {
    #[new]
    #[pyo3(signature = (scenario, law=None, backend=None))]
    fn new(scenario: &Bound<'_, PyAny>, law: Option<&str>, backend: Option<&str>) -> PyResult<Self> {
        let scenario = load_scenario(scenario, law, backend)?;
        let robot = crate::built_robot()?;
        let (controller, frames) = pushrec::serve::scenario_controller(&scenario, robot)
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(PyController { controller: Mutex::new(controller), frames, target: None })
    }

    /// tick(q, qd, base_desired=None, base_rate_desired=None, out=None, stance=None,
    ///      swing_targets=None, swing_velocities=None, swing_accelerations=None) -> (tau, Diagnostics)
    ///
    /// One control tick. ``q``, ``qd``: float64 arrays (18,), finite, read in
    /// place. ``base_desired``: the target base pose (x, y, z, roll, pitch,
    /// yaw), m and rad; without it the base pose of the first tick is held, as
    /// in ``serve``. ``base_rate_desired``: target base rates (6), default 0.
    /// ``out``: a writeable float64 array (12,) to write the torques into (it
    /// is returned as ``tau``; no array is created). ``stance``: the feet on
    /// the ground, 4 bools in leg order (LF, LH, RH, RF) or the written set
    /// (``"123"``), all four by default; a two-foot set is refused by the
    /// controller (safe torques, ``Diagnostics.error`` says why).
    /// ``swing_targets``: float64 (4, 3), each swing foot's target contact
    /// point (world, m; a stance foot's row is ignored), needed when one foot
    /// is in the air; ``swing_velocities`` (m/s) and ``swing_accelerations``
    /// (m/s², feed-forward), (4, 3), default 0. Returns the joint torques (12,
    /// N·m, leg order) and the diagnostics, whose fields are converted when
    /// read. Raises TypeError or ValueError for bad arrays or a bad
    /// ``stance`` (see the module doc), before the controller is touched.
    #[pyo3(signature = (
        q, qd, base_desired=None, base_rate_desired=None, out=None, stance=None,
        swing_targets=None, swing_velocities=None, swing_accelerations=None
    ))]
    #[allow(clippy::too_many_arguments)]
    fn tick<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        base_desired: Option<&Bound<'py, PyAny>>,
        base_rate_desired: Option<&Bound<'py, PyAny>>,
        out: Option<&Bound<'py, PyAny>>,
        stance: Option<&Bound<'py, PyAny>>,
        swing_targets: Option<&Bound<'py, PyAny>>,
        swing_velocities: Option<&Bound<'py, PyAny>>,
        swing_accelerations: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<(Bound<'py, PyAny>, PyDiagnostics)> {
        let (q, qd) = (vector::<18>(q, "q")?, vector::<18>(qd, "qd")?);
        let desired = match base_desired {
            Some(b) => vector::<6>(b, "base_desired")?,
            None => self.target.unwrap_or(std::array::from_fn(|k| q[k])),
        };
        let rate = match base_rate_desired {
            Some(b) => vector::<6>(b, "base_rate_desired")?,
            None => [0.0; 6],
        };
        let stance = stance.map(stance_arg).transpose()?.unwrap_or_default();
        let swing = swing_arg(stance, swing_targets, swing_velocities, swing_accelerations)?;
        let out_array = out.map(|o| writable_unborrowed(o, "out", &[12])).transpose()?;
        self.target.get_or_insert(desired);
        let input = TickInput {
            q,
            qd,
            base_desired: desired,
            base_rate_desired: rate,
            contact_frames: self.frames,
            stance,
            swing_targets: swing,
        };
        let result = self
            .controller
            .get_mut()
            .map_err(|_| PyValueError::new_err("the controller is poisoned"))?
            .tick(&input);
        let tau = match out_array {
            Some(array) => {
                fill(array, "out", &result.tau)?;
                array.clone().into_any()
            }
            None => new_array(py, &[12], &result.tau).into_any(),
        };
        Ok((tau, PyDiagnostics { out: result }))
    }

    /// The base pose held as the target when ``tick`` gets no ``base_desired`` (None before the first tick).
    #[getter]
    fn held_target(&self) -> Option<[f64; 6]> {
        self.target
    }

    /// The torque law ("paper", "consistent" or "optimal").
    #[getter]
    fn law(&self) -> String {
        format!("{:?}", self.settings().torque_law).to_lowercase()
    }

    /// The QP backend ("dense" or "clarabel").
    #[getter]
    fn backend(&self) -> String {
        format!("{:?}", self.settings().backend).to_lowercase()
    }
}

impl PyController {
    fn settings(&self) -> pushrec_control::ControllerSettings {
        match self.controller.lock() {
            Ok(c) => c.settings().clone(),
            Err(poisoned) => poisoned.into_inner().settings().clone(),
        }
    }
}

/// The swing targets of `tick`: positions needed when one foot is in the air
/// (a two-foot set is left to the controller, which refuses it), velocities
/// and accelerations 0 by default; each (4, 3), leg order.
fn swing_arg(
    stance: StanceSet,
    positions: Option<&Bound<'_, PyAny>>,
    velocities: Option<&Bound<'_, PyAny>>,
    accelerations: Option<&Bound<'_, PyAny>>,
) -> PyResult<[SwingTarget; 4]> {
    let read = |obj: Option<&Bound<'_, PyAny>>, key: &str| -> PyResult<[f64; 12]> {
        obj.map_or(Ok([0.0; 12]), |o| block::<12>(o, key, &[4, 3]))
    };
    if positions.is_none() && stance.count() == 3 {
        return Err(PyValueError::new_err(format!(
            "\"swing_targets\" (4, 3) is needed when a foot is in the air (stance {stance})"
        )));
    }
    let (p, v, a) = (
        read(positions, "swing_targets")?,
        read(velocities, "swing_velocities")?,
        read(accelerations, "swing_accelerations")?,
    );
    let row = |flat: &[f64; 12], leg: usize| [flat[3 * leg], flat[3 * leg + 1], flat[3 * leg + 2]];
    Ok(std::array::from_fn(|leg| SwingTarget {
        position: row(&p, leg),
        velocity: row(&v, leg),
        acceleration: row(&a, leg),
    }))
}

/// The support edges of the tick's stance set as written (`"31"`: from foot 1 to foot 3).
fn support_edges(set: StanceSet) -> Vec<String> {
    let (edges, count) = set.edges();
    edges[..count].iter().map(|(i, j)| format!("{}{}", i + 1, j + 1)).collect()
}

/// The smallest moment about a support edge of the tick, N·m (as `serve` answers it).
fn min_support_moment(out: &TickOutput) -> f64 {
    let d = &out.diagnostics;
    d.edge_moments[..d.stance.edges().1].iter().copied().fold(f64::INFINITY, f64::min)
}

/// What one tick did. Attributes are read from the tick's output;
/// ``to_dict()`` gives every field as ``serve`` answers it.
#[pyclass(name = "Diagnostics", module = "pushrec", frozen)]
pub struct PyDiagnostics {
    out: TickOutput,
}

#[pymethods]
impl PyDiagnostics {
    /// β̈_d of the PD law (6: x, y, z, roll, pitch, yaw; m/s², rad/s²).
    #[getter]
    fn acc_desired<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        new_array(py, &[6], &self.out.diagnostics.acc_desired)
    }

    /// The admissible β̈ the QP chose (6).
    #[getter]
    fn acc_admissible<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        new_array(py, &[6], &self.out.diagnostics.acc_admissible)
    }

    /// The contact forces the torques are meant to produce (4×3, world, N, leg order).
    #[getter]
    fn forces_predicted<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        new_array(py, &[4, 3], self.out.diagnostics.forces_predicted.as_flattened())
    }

    /// Edge moments L¹β̈ + L² (4, N·m): the stance set's support edges in the
    /// order of ``support_edges`` (41, 34, 23, 12 with four feet), unused entries 0.
    #[getter]
    fn edge_moments<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        new_array(py, &[4], &self.out.diagnostics.edge_moments)
    }

    /// The smallest moment about a support edge, N·m.
    #[getter]
    fn min_edge_moment(&self) -> f64 {
        min_support_moment(&self.out)
    }

    /// The tick's stance set, the legs on the ground in cycle order ("1234", "123", ...).
    #[getter]
    fn stance(&self) -> String {
        self.out.diagnostics.stance.to_string()
    }

    /// The stance set's support edges, the order of ``edge_moments`` ("31": from foot 1 to foot 3).
    #[getter]
    fn support_edges(&self) -> Vec<String> {
        support_edges(self.out.diagnostics.stance)
    }

    /// Least singular value of each leg's 3×3 foot Jacobian (4, m/rad, leg
    /// order): how far each leg is from a singular (stretched) configuration.
    #[getter]
    fn leg_sigma_min<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        new_array(py, &[4], &self.out.diagnostics.leg_sigma_min)
    }

    /// The QP's status, as ``serve`` names it ("Solved", ...).
    #[getter]
    fn qp_status(&self) -> String {
        format!("{:?}", self.out.diagnostics.qp.status)
    }

    /// QP iterations.
    #[getter]
    fn qp_iterations(&self) -> u32 {
        self.out.diagnostics.qp.iterations
    }

    /// The fallback taken ("None", "WithoutStabilityRows", "TorqueRowsOnly", "Hold", "SafeTorques").
    #[getter]
    fn fallback(&self) -> String {
        format!("{:?}", self.out.diagnostics.fallback)
    }

    /// Why the state was refused (the safe torques were returned), or None.
    #[getter]
    fn error(&self) -> Option<String> {
        self.out.diagnostics.error.map(|e| e.to_string())
    }

    /// Wall time of the QP solve(s), ns.
    #[getter]
    fn qp_time_ns(&self) -> u64 {
        self.out.diagnostics.qp_time_ns
    }

    /// to_dict() -> dict: the tick as ``serve`` answers it (``ok``, ``tau``, every
    /// diagnostic, ``stance`` and ``support_edges``).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(py, &pushrec::serve::response(&self.out))
    }

    fn __repr__(&self) -> String {
        let d = &self.out.diagnostics;
        format!(
            "Diagnostics(stance={:?}, qp_status={:?}, qp_iterations={}, fallback={:?}, min_edge_moment={:.3})",
            d.stance.to_string(),
            format!("{:?}", d.qp.status),
            d.qp.iterations,
            format!("{:?}", d.fallback),
            self.min_edge_moment()
        )
    }
}
