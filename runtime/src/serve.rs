//! `pushrec serve --stdio`: the controller as a line-protocol server, so any
//! simulator (MuJoCo from Python, say) can close the loop on it.
//!
//! Each input line is `{"t": s, "q": [18], "qd": [18]}` with optional
//! `"base_desired": [6]` and `"base_rate_desired": [6]`; without them the
//! base pose of the first line the controller accepts (not refused) is held
//! as the target. Optional `"stance": [4 booleans]` (leg order, `true` = on
//! the ground; all four by default) and, for the swing feet, `"swing_target"`,
//! `"swing_velocity"`, `"swing_acceleration"` (12 each: four feet × x, y, z,
//! world, m, m/s, m/s²; a stance foot's entries are ignored). With a scenario
//! that has a `[lift]`, the lift decides the stance set, the swing target and
//! the base target from `"t"` and `"contact"` (4 booleans: which feet the
//! caller's simulator has on the ground), unless the line gives `"stance"`.
//!
//! With a scenario that has `[stepping]`, the step supervisor
//! (`pushrec_gait::StepSupervisor`) decides the stance set, the swing target
//! and the base target, unless the line gives `"stance"`. It starts from the
//! first line the controller accepts (that line is a standing tick and its
//! base pose the base target, as for the lift); from the next line on it is
//! ticked with the line's `"t"` (absent: the line's count since that first
//! line times the scenario's control period), its measured base
//! (`"q"[0..6]`, `"qd"[0..6]`), the feet's contact points computed from
//! `"q"`, the optional `"contact"` (4 booleans, leg order: the caller's
//! contact sensors) and the normal forces the previous answer predicted.
//! Without `"contact"` the supervisor's own stance set is the contact state:
//! the feet of its last command, a swinging foot counting as down once its
//! swing's duration is over (so state-only lines `{"t", "q", "qd"}` are
//! enough). Its answers add `"phase": ["stance"|"swing", ×4]` (this tick's
//! command, leg order), `"foothold": [[x, y, z] or null, ×4]` (the planned
//! foothold of a swinging leg, world, m), `"capture_point": [x, y]` (the
//! instantaneous capture point of the tick, world, m), `"steps"` (steps
//! completed), `"step_mode"` (`"standing"`, `"shifting"` or `"swinging"`),
//! `"step_trigger"` (why the last step started: `"unloaded LH"` names the
//! unloaded foot, which need not be the one that swings; `"capture point"`,
//! `"restore RF"`, or null), `"base_desired"` (the supervisor's base target
//! of the tick, null on the first, standing line) and `"swing_target"` (each
//! swing foot's target contact point of the tick, world, m; null for a stance
//! foot). If the supervisor cannot start on the robot's first accepted pose,
//! `"step_error"` says why and the next accepted line tries again.
//!
//! Each line is answered by one line: `{"ok": true, "tau": [12], …diagnostics}` or
//! `{"ok": false, "error": "line N: …", "tau": [safe torques]}`. A bad line
//! never stops the server.

use crate::protocol::{
    finite_array, numbered_lines, only_keys, optional_number, optional_stance, parse_object, LineError,
};
use crate::scenario::Scenario;
use nalgebra::Matrix3;
use pushrec_codegen::Kernels;
use pushrec_codegen::Robot;
use pushrec_control::{Controller, MissingTorqueLimit, StanceSet, SwingTarget, TickInput, TickOutput};
use pushrec_gait::{
    FootCommand, LiftPlan, Lifter, StepInput, StepMode, StepSettings, StepSupervisor, Trigger,
};
use pushrec_generated::Generated;
use pushrec_sim::Ground;
use serde_json::{json, Map, Value};
use std::io::{BufRead, Write};

const KEYS: [&str; 10] = [
    "t",
    "q",
    "qd",
    "base_desired",
    "base_rate_desired",
    "stance",
    "swing_target",
    "swing_velocity",
    "swing_acceleration",
    "contact",
];

/// One parsed request.
struct Request {
    t: Option<f64>,
    q: [f64; 18],
    qd: [f64; 18],
    base_desired: Option<[f64; 6]>,
    base_rate_desired: [f64; 6],
    stance: Option<StanceSet>,
    swing_targets: [SwingTarget; 4],
    contact: Option<[bool; 4]>,
}

/// Reads an optional array of 12 finite numbers (zeros when absent) as four 3-vectors.
fn feet_vectors(object: &Map<String, Value>, key: &str, line: usize) -> Result<[[f64; 3]; 4], LineError> {
    let flat: [f64; 12] = match object.contains_key(key) {
        true => finite_array(object, key, line)?,
        false => [0.0; 12],
    };
    Ok(std::array::from_fn(|l| [flat[3 * l], flat[3 * l + 1], flat[3 * l + 2]]))
}

/// Reads the optional `"contact"`: 4 booleans.
fn optional_contact(object: &Map<String, Value>, line: usize) -> Result<Option<[bool; 4]>, LineError> {
    let err = |problem: String| LineError { line, problem };
    let Some(value) = object.get("contact") else { return Ok(None) };
    let found = match value {
        Value::Array(v) => format!("{} entries", v.len()),
        Value::Null => "null".into(),
        Value::Bool(_) => "a boolean".into(),
        Value::Number(_) => "a number".into(),
        Value::String(_) => "a string".into(),
        Value::Object(_) => "an object".into(),
    };
    let values = value.as_array().filter(|v| v.len() == 4).ok_or_else(|| {
        err(format!("\"contact\" must be an array of 4 booleans (leg order LF, LH, RH, RF), found {found}"))
    })?;
    let mut contact = [false; 4];
    for (leg, v) in values.iter().enumerate() {
        contact[leg] = v.as_bool().ok_or_else(|| {
            err(format!("\"contact\"[{leg}] is not a boolean but {v} (true = on the ground)"))
        })?;
    }
    Ok(Some(contact))
}

fn parse_request(text: &str, line: usize) -> Result<Request, LineError> {
    let object = parse_object(text, line)?;
    only_keys(&object, &KEYS, line)?;
    let t = optional_number(&object, "t", line)?;
    let (position, velocity, acceleration) = (
        feet_vectors(&object, "swing_target", line)?,
        feet_vectors(&object, "swing_velocity", line)?,
        feet_vectors(&object, "swing_acceleration", line)?,
    );
    let swing_targets = std::array::from_fn(|l| SwingTarget {
        position: position[l],
        velocity: velocity[l],
        acceleration: acceleration[l],
    });
    let base_desired = match object.contains_key("base_desired") {
        true => Some(finite_array(&object, "base_desired", line)?),
        false => None,
    };
    let base_rate_desired = match object.contains_key("base_rate_desired") {
        true => finite_array(&object, "base_rate_desired", line)?,
        false => [0.0; 6],
    };
    Ok(Request {
        t,
        q: finite_array(&object, "q", line)?,
        qd: finite_array(&object, "qd", line)?,
        base_desired,
        base_rate_desired,
        stance: optional_stance(&object, line)?,
        swing_targets,
        contact: optional_contact(&object, line)?,
    })
}

/// The answer line to a good request: `ok`, `tau` and the diagnostics.
pub fn response(out: &TickOutput) -> Value {
    let d = &out.diagnostics;
    let forces: Vec<f64> = d.forces_predicted.iter().flatten().copied().collect();
    let (pairs, edges) = d.stance.edges();
    let support_edges: Vec<String> =
        pairs[..edges].iter().map(|(i, j)| format!("{}{}", i + 1, j + 1)).collect();
    json!({
        "ok": d.error.is_none(),
        "tau": out.tau,
        "error": d.error.map(|e| e.to_string()),
        "qp_status": format!("{:?}", d.qp.status),
        "qp_iterations": d.qp.iterations,
        "fallback": format!("{:?}", d.fallback),
        "stability_slack": d.stability_slack,
        "friction_slack": d.friction_slack,
        "limit_slack": d.limit_slack,
        "leg_sigma_min": d.leg_sigma_min,
        "acc_desired": d.acc_desired,
        "acc_admissible": d.acc_admissible,
        "forces_predicted": forces,
        "edge_moments": d.edge_moments,
        "min_edge_moment": d.edge_moments[..edges].iter().copied().fold(f64::INFINITY, f64::min),
        "stance": d.stance.to_string(),
        "support_edges": support_edges,
    })
}

/// The controller `serve` runs for `scenario`, with the holding torques of the
/// standing pose as its safe torques, and the contact frames of its pyramid.
pub fn scenario_controller(
    scenario: &Scenario,
    robot: &Robot,
) -> Result<(Controller<Generated>, [Matrix3<f64>; 4]), MissingTorqueLimit> {
    let settings = scenario.controller_settings(robot)?;
    let ground = pushrec_sim::Ground::new(&scenario.terrain);
    let standing = pushrec_sim::standing_state(robot, &ground);
    let safe =
        pushrec_sim::holding_torques(&standing, &ground.normals()).map(|(tau, _)| tau).unwrap_or([0.0; 12]);
    Ok((Controller::new(settings, Generated, safe), scenario.pyramid_frames(&ground)))
}

/// Serves ticks from `input` to `output` until end of input. Returns the number of lines answered.
pub fn serve<K: Kernels>(
    controller: &mut Controller<K>,
    frames: [Matrix3<f64>; 4],
    input: impl BufRead,
    output: impl Write,
) -> std::io::Result<usize> {
    serve_with_lift(controller, frames, None, input, output)
}

/// What decides the feet in `serve` besides the lines themselves.
#[derive(Clone, Debug)]
pub enum ServeGait {
    /// Four feet down unless a line says otherwise.
    Stand,
    /// The scenario's scripted lift (`[lift]`).
    Lift(LiftPlan),
    /// The step supervisor (`[stepping]`).
    Step(Box<ServeStepping>),
}

impl ServeGait {
    /// The gait `scenario` asks for: its `[lift]`, its `[stepping]` or neither.
    pub fn of(scenario: &Scenario, robot: &Robot) -> Result<ServeGait, String> {
        if let Some(lift) = &scenario.lift {
            return Ok(ServeGait::Lift(lift.plan()?));
        }
        match &scenario.stepping {
            Some(settings) => {
                let ground = Ground::new(&scenario.terrain);
                Ok(ServeGait::Step(Box::new(ServeStepping::new(
                    *settings,
                    robot,
                    ground,
                    scenario.control_dt(),
                )?)))
            }
            None => Ok(ServeGait::Stand),
        }
    }
}

/// [`serve`] with a scripted foot lift: the lift decides the stance set, the
/// swing target and the base target of each line from its `"t"` (s) and
/// `"contact"`, unless the line gives its own `"stance"`. It starts from the
/// first line the controller accepts (its base pose and feet).
pub fn serve_with_lift<K: Kernels>(
    controller: &mut Controller<K>,
    frames: [Matrix3<f64>; 4],
    lift: Option<LiftPlan>,
    input: impl BufRead,
    output: impl Write,
) -> std::io::Result<usize> {
    serve_with(controller, frames, lift.map_or(ServeGait::Stand, ServeGait::Lift), input, output)
}

/// [`serve`] with `gait` deciding the feet (see the module docs).
pub fn serve_with<K: Kernels>(
    controller: &mut Controller<K>,
    frames: [Matrix3<f64>; 4],
    mut gait: ServeGait,
    input: impl BufRead,
    mut output: impl Write,
) -> std::io::Result<usize> {
    let mut target: Option<[f64; 6]> = None;
    let mut lifter: Option<Lifter> = None;
    let mut answered = 0;
    for item in numbered_lines(input) {
        let (number, line) = item?;
        if line.as_ref().is_ok_and(|l| l.trim().is_empty()) {
            continue;
        }
        let reply = match line.and_then(|l| parse_request(&l, number)) {
            Err(e) => json!({"ok": false, "error": e.to_string()}),
            Ok(r) => {
                let desired =
                    *r.base_desired.as_ref().or(target.as_ref()).unwrap_or(&std::array::from_fn(|k| r.q[k]));
                let mut tick = TickInput {
                    q: r.q,
                    qd: r.qd,
                    base_desired: desired,
                    base_rate_desired: r.base_rate_desired,
                    contact_frames: frames,
                    stance: r.stance.unwrap_or_default(),
                    swing_targets: r.swing_targets,
                };
                if let (Some(l), None) = (lifter.as_mut(), r.stance) {
                    let command = l.tick(r.t.unwrap_or(0.0), &r.contact.unwrap_or(tick.stance.feet()));
                    apply(&mut tick, &command);
                }
                if let (ServeGait::Step(stepping), None) = (&mut gait, r.stance) {
                    if let Some(command) = stepping.command(r.t, &r.q, &r.qd, r.contact) {
                        apply(&mut tick, &command);
                    }
                }
                let out = controller.tick(&tick);
                // A refused state (NaN, out of bounds, singular leg) is no pose to hold.
                if out.diagnostics.error.is_none() {
                    target.get_or_insert(desired);
                    if let (ServeGait::Lift(plan), None) = (&gait, &lifter) {
                        lifter = start_lift(*plan, &desired, &r.q, &frames);
                    }
                }
                let mut reply = response(&out);
                if let ServeGait::Step(stepping) = &mut gait {
                    stepping.observe(r.t, &r.q, &desired, &out);
                    if let (Value::Object(reply), Value::Object(fields)) =
                        (&mut reply, stepping.report(&tick))
                    {
                        reply.extend(fields);
                    }
                }
                reply
            }
        };
        serde_json::to_writer(&mut output, &reply)?;
        output.write_all(b"\n")?;
        output.flush()?;
        answered += 1;
    }
    Ok(answered)
}

/// Puts a gait's command into the controller's input.
fn apply(tick: &mut TickInput, command: &FootCommand) {
    (tick.stance, tick.swing_targets) = (command.stance, command.swing_targets);
    (tick.base_desired, tick.base_rate_desired) = (command.base_desired, command.base_rate_desired);
}

/// The step supervisor as `serve` (and the Python package's `Controller`)
/// runs it: started from the first state the controller accepts, then ticked
/// on each state with the normal forces of the controller's previous answer.
#[derive(Clone, Debug)]
pub struct ServeStepping {
    settings: StepSettings,
    robot: Robot,
    ground: Ground,
    dt: f64,
    supervisor: Option<StepSupervisor>,
    /// The ticks since the supervisor started (for a state without `"t"`).
    ticks: u64,
    /// The time of the supervisor's start, s.
    start: f64,
    /// The normal forces the controller last predicted (accepted ticks only), N.
    normals: [f64; 4],
    /// The stance set of the last command.
    stance: StanceSet,
    /// The base target of the last command.
    base_desired: Option<[f64; 6]>,
    /// The last command's swing end (s) of a swinging leg, for the contact state without sensors.
    swing_end: Option<(usize, f64)>,
    /// Why the supervisor could not start, if it could not.
    problem: Option<String>,
}

impl ServeStepping {
    /// A supervisor of `settings` for `robot` on `ground`, ticked every `dt`
    /// seconds when a state gives no time. Refuses settings out of range.
    pub fn new(
        settings: StepSettings,
        robot: &Robot,
        ground: Ground,
        dt: f64,
    ) -> Result<ServeStepping, String> {
        settings.validate().map_err(|e| format!("stepping: {e}"))?;
        Ok(ServeStepping {
            settings,
            robot: robot.clone(),
            ground,
            dt,
            supervisor: None,
            ticks: 0,
            start: 0.0,
            normals: [0.0; 4],
            stance: StanceSet::ALL,
            base_desired: None,
            swing_end: None,
            problem: None,
        })
    }

    /// The supervisor, once started.
    pub fn supervisor(&self) -> Option<&StepSupervisor> {
        self.supervisor.as_ref()
    }

    /// This state's command (None before the supervisor has started: the
    /// caller stands). `t` absent: the start's time plus the ticks since it
    /// times the control period. `contact` absent: the supervisor's own
    /// stance set (see the module docs).
    pub fn command(
        &mut self,
        t: Option<f64>,
        q: &[f64; 18],
        qd: &[f64; 18],
        contact: Option<[bool; 4]>,
    ) -> Option<FootCommand> {
        let supervisor = self.supervisor.as_mut()?;
        self.ticks += 1;
        let t = t.unwrap_or(self.start + self.ticks as f64 * self.dt);
        let feet = contact_points(q, &self.ground);
        let in_contact = contact.unwrap_or_else(|| {
            let mut down = self.stance.feet();
            if let Some((leg, end)) = self.swing_end {
                down[leg] |= t >= end;
            }
            down
        });
        let input = StepInput {
            t,
            base: std::array::from_fn(|k| q[k]),
            base_rate: std::array::from_fn(|k| qd[k]),
            feet,
            in_contact,
            normal_forces: self.normals,
        };
        let command = supervisor.tick(&input);
        (self.stance, self.base_desired) = (command.stance, Some(command.base_desired));
        self.swing_end = match supervisor.mode() {
            StepMode::Swinging(swing) => Some((swing.leg, swing.start + self.settings.swing_duration)),
            _ => None,
        };
        Some(command)
    }

    /// Takes in the controller's answer to the state `q` at `t` with the base
    /// target `target`: starts the supervisor on the first accepted state and
    /// keeps the predicted normal forces of every accepted one.
    pub fn observe(&mut self, t: Option<f64>, q: &[f64; 18], target: &[f64; 6], out: &TickOutput) {
        if out.diagnostics.error.is_some() {
            return;
        }
        let n = self.ground.normal();
        self.normals = out.diagnostics.forces_predicted.map(|f| n[0] * f[0] + n[1] * f[1] + n[2] * f[2]);
        if self.supervisor.is_some() {
            return;
        }
        let feet = contact_points(q, &self.ground);
        let geometry = crate::footwork::step_geometry(&self.robot, &self.ground, q, &feet);
        match StepSupervisor::new(self.settings, geometry, *target) {
            Ok(supervisor) => {
                self.supervisor = Some(supervisor);
                (self.start, self.ticks, self.problem) = (t.unwrap_or(0.0), 0, None);
            }
            Err(e) => self.problem = Some(e.0),
        }
    }

    /// What the supervisor did this tick, as the answer's fields (see the
    /// module docs); `phase` and `swing_target` from `tick`, the controller's
    /// input of the tick (the supervisor's command, or the line's own `"stance"`).
    pub fn report(&self, tick: &TickInput) -> Value {
        let feet = tick.stance.feet();
        let phase: Vec<&str> = feet.iter().map(|&down| if down { "stance" } else { "swing" }).collect();
        let swing_target: Vec<Value> = (0..4)
            .map(|l| if feet[l] { Value::Null } else { json!(tick.swing_targets[l].position) })
            .collect();
        let mut foothold = [Value::Null, Value::Null, Value::Null, Value::Null];
        let Some(s) = &self.supervisor else {
            return json!({
                "phase": phase,
                "swing_target": swing_target,
                "foothold": foothold,
                "capture_point": Value::Null,
                "steps": 0,
                "step_mode": "standing",
                "step_trigger": Value::Null,
                "base_desired": Value::Null,
                "step_error": self.problem,
            });
        };
        if let Some((leg, at)) = s.planned_foothold() {
            foothold[leg] = json!(at);
        }
        let mode = match s.mode() {
            StepMode::Standing => "standing",
            StepMode::Shifting(_) => "shifting",
            StepMode::Swinging(_) => "swinging",
        };
        const LEGS: [&str; 4] = ["LF", "LH", "RH", "RF"];
        let trigger = s.last_trigger().map(|t| match t {
            Trigger::Unloaded(leg) => format!("unloaded {}", LEGS[leg]),
            Trigger::CapturePoint => "capture point".to_string(),
            Trigger::Restore(leg) => format!("restore {}", LEGS[leg]),
        });
        json!({
            "phase": phase,
            "swing_target": swing_target,
            "foothold": foothold,
            "capture_point": s.capture_point(),
            "steps": s.steps(),
            "step_mode": mode,
            "step_trigger": trigger,
            "base_desired": self.base_desired,
        })
    }
}

/// The feet's contact points at `q` on `ground` (world, m), from the generated kernels.
fn contact_points(q: &[f64; 18], ground: &Ground) -> [[f64; 3]; 4] {
    let mut feet = [[0.0; 3]; 4];
    Generated.feet(q, &ground.normals(), &mut feet);
    feet
}

/// The lift of `plan` from the base target `base` and the feet at `q` (None if the plan is refused).
fn start_lift(plan: LiftPlan, base: &[f64; 6], q: &[f64; 18], frames: &[Matrix3<f64>; 4]) -> Option<Lifter> {
    let normals = frames.map(|f| [f[(0, 2)], f[(1, 2)], f[(2, 2)]]);
    let mut feet = [[0.0; 3]; 4];
    Generated.feet(q, &normals, &mut feet);
    Lifter::new(plan, *base, &feet).ok()
}
