//! `Controller`: the controller `serve` runs, one tick per call.

use crate::arrays::{block, fill, new_array, vector, writable_unborrowed};
use crate::convert::json_to_py;
use crate::kernels::stance_arg;
use crate::simulate::load_scenario;
use nalgebra::Matrix3;
use numpy::PyArrayDyn;
use pushrec::scenario::Scenario;
use pushrec::serve::{GaitPlan, ServeStepping};
use pushrec_codegen::stance::StanceSet;
use pushrec_control::{Controller, SwingTarget, TickInput, TickOutput};
use pushrec_generated::Generated;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict};
use serde_json::Value;
use std::sync::Mutex;

/// Controller(scenario, law=None, backend=None, stepping=None)
///
/// The push-recovery controller of a scenario, set up as ``pushrec serve``
/// sets it up: the scenario's gains, law, backend, stability model and
/// friction pyramid (contact frames and μ from its terrain), and the holding
/// torques of the standing pose as the safe torques.
///
/// ``scenario`` is a path (str or os.PathLike) to a scenario TOML file, or a
/// dict with the same content. ``law`` ("paper", "consistent", "optimal")
/// and ``backend`` ("dense", "clarabel") override the scenario's.
/// ``stepping``: None (default) runs the step supervisor if the scenario has
/// a ``[stepping]`` table; True runs it with the scenario's ``[stepping]`` or
/// the defaults; False never runs it; a dict gives the ``[stepping]``
/// settings (its keys, the others default). With the supervisor, ``tick``
/// decides the stance set, the swing targets and the base target as
/// ``serve`` does (see ``tick``). Raises ValueError with the command line's
/// message for a bad scenario, law, backend or stepping setting, TypeError
/// for a value that is not TOML data.
#[pyclass(name = "Controller", module = "pushrec")]
pub struct PyController {
    /// Behind a lock so the object may be shared between Python threads (one tick at a time).
    controller: Mutex<Controller<Generated>>,
    frames: [Matrix3<f64>; 4],
    target: Option<[f64; 6]>,
    /// The step supervisor, with `stepping`.
    stepping: Option<ServeStepping>,
}

#[pymethods]
impl PyController {
    #[new]
    #[pyo3(signature = (scenario, law=None, backend=None, stepping=None))]
    fn new(
        scenario: &Bound<'_, PyAny>,
        law: Option<&str>,
        backend: Option<&str>,
        stepping: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let mut scenario = load_scenario(scenario, law, backend)?;
        stepping_arg(&mut scenario, stepping)?;
        let robot = crate::built_robot()?;
        let (controller, frames) = pushrec::serve::scenario_controller(&scenario, robot)
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        let plan = match (scenario.stepping, scenario.walking) {
            (Some(settings), _) => Some(GaitPlan::Step(settings)),
            (None, Some(settings)) => Some(GaitPlan::Walk(settings, scenario.commands.clone())),
            (None, None) => None,
        };
        let ground = pushrec_sim::Ground::new(&scenario.terrain);
        let stepping = plan
            .map(|plan| ServeStepping::new(plan, robot, ground, scenario.control_dt()))
            .transpose()
            .map_err(PyValueError::new_err)?;
        Ok(PyController { controller: Mutex::new(controller), frames, target: None, stepping })
    }

    /// tick(q, qd, base_desired=None, base_rate_desired=None, out=None, stance=None,
    ///      swing_targets=None, swing_velocities=None, swing_accelerations=None,
    ///      t=None, contact=None) -> (tau, Diagnostics)
    ///
    /// One control tick. ``q``, ``qd``: float64 arrays (18,), finite, read in
    /// place. ``base_desired``: the target base pose (x, y, z, roll, pitch,
    /// yaw), m and rad; without it the base pose of the first tick is held, as
    /// in ``serve``. ``base_rate_desired``: target base rates (6), default 0.
    /// ``out``: a writeable float64 array (12,) to write the torques into (it
    /// is returned as ``tau``; no array is created). ``stance``: the feet on
    /// the ground, 4 bools in leg order (LF, LH, RH, RF) or the written set
    /// (``"123"``), all four by default; on two feet only the ``optimal``
    /// law balances (the others return safe torques, ``Diagnostics.error`` says why).
    /// ``swing_targets``: float64 (4, 3), each swing foot's target contact
    /// point (world, m; a stance foot's row is ignored), needed when one foot
    /// is in the air; ``swing_velocities`` (m/s) and ``swing_accelerations``
    /// (m/s², feed-forward), (4, 3), default 0. Returns the joint torques (12,
    /// N·m, leg order) and the diagnostics, whose fields are converted when
    /// read. Raises TypeError or ValueError for bad arrays or a bad
    /// ``stance`` (see the module doc), before the controller is touched.
    ///
    /// With the step supervisor (``stepping``), a tick without ``stance``
    /// is decided by it, as ``serve`` does with ``[stepping]``: it starts on
    /// the first tick the controller accepts (a standing tick; its base pose
    /// is the target), then each tick gives it ``t`` (s; default: the ticks
    /// since its start times the scenario's control period), the base state
    /// of ``q``, ``qd``, the feet's contact points, ``contact`` (4 bools, leg
    /// order: the caller's contact sensors; default: the supervisor's own
    /// stance set, a swinging foot down once its swing's duration is over)
    /// and the normal forces of the previous tick. Its stance set, swing
    /// targets and base target replace ``base_desired`` and the swing
    /// arguments. ``Diagnostics.phase``, ``foothold``, ``capture_point``,
    /// ``steps``, ``step_mode`` and ``step_trigger`` say what it did.
    ///
    /// With a scenario that has ``[walking]``, the crawl gait decides the
    /// same way, walking the scenario's ``[[command]]`` schedule (times in
    /// ``t``); ``command``: (v_x, v_y, ω_z), heading frame, m/s and rad/s,
    /// walked from this tick on (a command beyond the gait raises ValueError
    /// naming its limit, before the controller is touched).
    /// ``Diagnostics.command`` is the command it walks.
    #[pyo3(signature = (
        q, qd, base_desired=None, base_rate_desired=None, out=None, stance=None,
        swing_targets=None, swing_velocities=None, swing_accelerations=None, t=None, contact=None,
        command=None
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
        t: Option<f64>,
        contact: Option<&Bound<'py, PyAny>>,
        command: Option<&Bound<'py, PyAny>>,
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
        let given = stance.map(stance_arg).transpose()?;
        let stance = given.unwrap_or_default();
        let swing = swing_arg(stance, swing_targets, swing_velocities, swing_accelerations)?;
        let out_array = out.map(|o| writable_unborrowed(o, "out", &[12])).transpose()?;
        let contact = contact.map(contact_arg).transpose()?;
        if let Some(t) = t.filter(|t| !t.is_finite()) {
            return Err(PyValueError::new_err(format!("\"t\" must be finite, found {t}")));
        }
        let command = command.map(command_arg).transpose()?;
        if let Some(v) = command {
            let stepping = self
                .stepping
                .as_mut()
                .ok_or_else(|| PyValueError::new_err("\"command\" needs a scenario with [walking]"))?;
            stepping.set_command(v).map_err(PyValueError::new_err)?;
        }
        self.target.get_or_insert(desired);
        let mut input = TickInput {
            q,
            qd,
            base_desired: desired,
            base_rate_desired: rate,
            contact_frames: self.frames,
            stance,
            swing_targets: swing,
        };
        if let (Some(stepping), None) = (self.stepping.as_mut(), given) {
            if let Some(c) = stepping.command(t, &q, &qd, contact) {
                (input.stance, input.swing_targets) = (c.stance, c.swing_targets);
                (input.base_desired, input.base_rate_desired) = (c.base_desired, c.base_rate_desired);
            }
        }
        let result = self
            .controller
            .get_mut()
            .map_err(|_| PyValueError::new_err("the controller is poisoned"))?
            .tick(&input);
        let step = self.stepping.as_mut().map(|s| {
            s.observe(t, &q, &desired, &result);
            s.report(&input)
        });
        let tau = match out_array {
            Some(array) => {
                fill(array, "out", &result.tau)?;
                array.clone().into_any()
            }
            None => new_array(py, &[12], &result.tau).into_any(),
        };
        Ok((tau, PyDiagnostics { out: result, step }))
    }

    /// Whether the step supervisor runs (``stepping``).
    #[getter]
    fn stepping(&self) -> bool {
        self.stepping.is_some()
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

/// `command=`: three finite numbers (v_x, v_y, ω_z), any sequence.
fn command_arg(command: &Bound<'_, PyAny>) -> PyResult<[f64; 3]> {
    let values: Vec<f64> = command
        .extract()
        .map_err(|_| PyTypeError::new_err("\"command\" must be a sequence of 3 numbers (v_x, v_y, ω_z)"))?;
    match <[f64; 3]>::try_from(values.as_slice()) {
        Ok(v) if v.iter().all(|x| x.is_finite()) => Ok(v),
        _ => Err(PyValueError::new_err(format!(
            "\"command\" must be 3 finite numbers (v_x m/s, v_y m/s, ω_z rad/s), found {values:?}"
        ))),
    }
}

/// Applies `Controller(stepping=)` to `scenario`: None keeps its
/// `[stepping]`, False removes it, True adds the defaults where it has none,
/// a dict replaces it.
fn stepping_arg(scenario: &mut Scenario, stepping: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
    let Some(arg) = stepping.filter(|a| !a.is_none()) else { return Ok(()) };
    if arg.is_instance_of::<PyBool>() {
        match arg.extract::<bool>()? {
            false => scenario.stepping = None,
            true => scenario.stepping = Some(scenario.stepping.unwrap_or_default()),
        }
    } else if arg.is_instance_of::<PyDict>() {
        let value = crate::convert::py_to_toml(arg, "stepping")?;
        let settings = value.try_into().map_err(|e| PyValueError::new_err(format!("stepping: {e}")))?;
        scenario.stepping = Some(settings);
    } else {
        let kind = arg.get_type().name().map(|s| s.to_string()).unwrap_or_default();
        return Err(PyTypeError::new_err(format!(
            "stepping must be None, a bool or a dict of [stepping] settings, found {kind}"
        )));
    }
    if scenario.stepping.is_some() && scenario.lift.is_some() {
        return Err(PyValueError::new_err("a scenario has either [lift] or [stepping], not both"));
    }
    Ok(())
}

/// The `contact` of `tick`: 4 bools in leg order (true = on the ground).
fn contact_arg(obj: &Bound<'_, PyAny>) -> PyResult<[bool; 4]> {
    let kind = |o: &Bound<'_, PyAny>| o.get_type().name().map(|s| s.to_string()).unwrap_or_default();
    let len = obj.len().map_err(|_| {
        PyValueError::new_err(format!(
            "\"contact\" must be 4 booleans (leg order LF, LH, RH, RF), found {}",
            kind(obj)
        ))
    })?;
    if len != 4 {
        return Err(PyValueError::new_err(format!(
            "\"contact\" must have 4 booleans (leg order LF, LH, RH, RF), found {len}"
        )));
    }
    let mut contact = [false; 4];
    for (leg, foot) in contact.iter_mut().enumerate() {
        let item = obj.get_item(leg)?;
        *foot = item.extract::<bool>().map_err(|_| {
            PyValueError::new_err(format!("\"contact\"[{leg}] must be a bool, found {}", kind(&item)))
        })?;
    }
    Ok(contact)
}

/// The swing targets of `tick`: positions needed when a foot is in the air, velocities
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
    if positions.is_none() && !stance.is_all() {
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
    /// The step supervisor's fields of the tick (`ServeStepping::report`), with `stepping`.
    step: Option<Value>,
}

impl PyDiagnostics {
    /// A field of the step supervisor's report (None without stepping).
    fn step_field<'py>(&self, py: Python<'py>, key: &str) -> PyResult<Bound<'py, PyAny>> {
        match self.step.as_ref().and_then(|s| s.get(key)) {
            Some(v) => json_to_py(py, v),
            None => Ok(py.None().into_bound(py)),
        }
    }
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

    /// Each foot's phase this tick, "stance" or "swing" (4, leg order), with stepping; else None.
    #[getter]
    fn phase<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.step_field(py, "phase")
    }

    /// The planned foothold of a swinging leg ([x, y, z], world, m) or None, per leg, with stepping; else None.
    #[getter]
    fn foothold<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.step_field(py, "foothold")
    }

    /// The instantaneous capture point [x, y] (world, m) of the tick, with stepping; else None.
    #[getter]
    fn capture_point<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.step_field(py, "capture_point")
    }

    /// Steps completed so far, with stepping; else None.
    #[getter]
    fn steps<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.step_field(py, "steps")
    }

    /// "standing", "shifting" or "swinging", with stepping; else None.
    #[getter]
    fn step_mode<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.step_field(py, "step_mode")
    }

    /// Why the last step started ("unloaded LH", "capture point", "restore RF") or None.
    #[getter]
    fn step_trigger<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.step_field(py, "step_trigger")
    }

    /// The walking command (v_x, v_y, ω_z) the crawl gait walks, or None without ``[walking]``.
    #[getter]
    fn command<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.step_field(py, "command")
    }

    /// to_dict() -> dict: the tick as ``serve`` answers it (``ok``, ``tau``, every
    /// diagnostic, ``stance`` and ``support_edges``, and with stepping the
    /// supervisor's ``phase``, ``foothold``, ``capture_point``, ``steps``,
    /// ``step_mode`` and ``step_trigger``).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let mut reply = pushrec::serve::response(&self.out);
        if let (Value::Object(reply), Some(Value::Object(fields))) = (&mut reply, &self.step) {
            reply.extend(fields.clone());
        }
        json_to_py(py, &reply)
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
