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
//! With a scenario that has `[walking]`, the crawl gait decides the same way
//! (started on the first accepted line, ticked with `"t"`, the base state,
//! the feet, `"contact"` and the previous answer's normal forces), walking the
//! scenario's `[[command]]` schedule; a line's `"command": [v_x, v_y, ω_z]`
//! (heading frame, m/s and rad/s) is walked from that line on. A command
//! beyond the gait's speed limit is answered with `"command_error"` (naming
//! the limit) and the last good command goes on; `"command"` without
//! `[walking]` is a `"command_error"` too. The answers have the fields of
//! stepping (`"step_mode"`: the crawl's phase; `"foothold"`: the planned
//! foothold of the leg shifting or swinging) and `"command"`, the command walked.
//!
//! Each line is answered by one line: `{"ok": true, "tau": [12], …diagnostics}` or
//! `{"ok": false, "error": "line N: …", "tau": [safe torques]}`. A bad line
//! never stops the server.

use crate::footwork::Walker;
use crate::protocol::{
    finite_array, numbered_lines, only_keys, optional_number, optional_stance, parse_object, LineError,
};
use crate::scenario::Scenario;
use crate::scenario::WalkCommand;
use nalgebra::Matrix3;
use pushrec_codegen::Kernels;
use pushrec_codegen::Robot;
use pushrec_control::{Controller, MissingTorqueLimit, StanceSet, SwingTarget, TickInput, TickOutput};
use pushrec_gait::{
    CrawlPhase, FootCommand, LiftPlan, Lifter, StepInput, StepMode, StepSettings, StepSupervisor, Trigger,
    WalkSettings,
};
use pushrec_generated::Generated;
use pushrec_sim::Ground;
use serde_json::{json, Map, Value};
use std::io::{BufRead, Write};

const KEYS: [&str; 11] = [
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
    "command",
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
    command: Option<[f64; 3]>,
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
        command: match object.contains_key("command") {
            true => Some(finite_array(&object, "command", line)?),
            false => None,
        },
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
    /// The step supervisor (`[stepping]`) or the crawl gait (`[walking]`).
    Step(Box<ServeStepping>),
}

impl ServeGait {
    /// The gait `scenario` asks for: its `[lift]`, its `[stepping]` or neither.
    pub fn of(scenario: &Scenario, robot: &Robot) -> Result<ServeGait, String> {
        if let Some(lift) = &scenario.lift {
            return Ok(ServeGait::Lift(lift.plan()?));
        }
        let ground = Ground::new(&scenario.terrain);
        let plan = match (&scenario.stepping, &scenario.walking) {
            (Some(settings), _) => GaitPlan::Step(*settings),
            (None, Some(settings)) => GaitPlan::Walk(*settings, scenario.commands.clone()),
            (None, None) => return Ok(ServeGait::Stand),
        };
        Ok(ServeGait::Step(Box::new(ServeStepping::new(plan, robot, ground, scenario.control_dt())?)))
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
                let mut command_error = None;
                if let (ServeGait::Step(stepping), Some(v)) = (&mut gait, r.command) {
                    command_error = stepping.set_command(v).err();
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
                        if let Some(e) = command_error {
                            reply.insert("command_error".into(), json!(e));
                        }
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

/// What [`ServeStepping`] runs: the step supervisor or the crawl gait, with their settings.
#[derive(Clone, Debug)]
pub enum GaitPlan {
    /// `[stepping]`.
    Step(StepSettings),
    /// `[walking]` and its `[[command]]` schedule.
    Walk(WalkSettings, Vec<WalkCommand>),
}

impl GaitPlan {
    fn swing_duration(&self) -> f64 {
        match self {
            GaitPlan::Step(s) => s.swing_duration,
            GaitPlan::Walk(s, _) => s.swing_duration,
        }
    }
}

/// The running planner of a [`GaitPlan`].
// One per session, held by value: the supervisor's pair-step swing paths make it the larger.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug)]
enum Planner {
    Step(StepSupervisor),
    Walk(Walker),
}

/// The step supervisor or the crawl gait as `serve` (and the Python
/// package's `Controller`) runs it: started from the first state the
/// controller accepts, then ticked on each state with the normal forces of
/// the controller's previous answer.
#[derive(Clone, Debug)]
pub struct ServeStepping {
    plan: GaitPlan,
    robot: Robot,
    ground: Ground,
    dt: f64,
    planner: Option<Planner>,
    /// The ticks since the planner started (for a state without `"t"`).
    ticks: u64,
    /// The time of the planner's start, s.
    start: f64,
    /// The normal forces the controller last predicted (accepted ticks only), N.
    normals: [f64; 4],
    /// The stance set of the last command.
    stance: StanceSet,
    /// The base target of the last command.
    base_desired: Option<[f64; 6]>,
    /// The swinging leg and its swing's end (s), for the contact state without sensors.
    swing_end: Option<(usize, f64)>,
    /// A command given before the planner started.
    pending_command: Option<[f64; 3]>,
    /// Why the planner could not start, if it could not.
    problem: Option<String>,
}

impl ServeStepping {
    /// A planner of `plan` for `robot` on `ground`, ticked every `dt`
    /// seconds when a state gives no time. Refuses settings out of range.
    pub fn new(plan: GaitPlan, robot: &Robot, ground: Ground, dt: f64) -> Result<ServeStepping, String> {
        match &plan {
            GaitPlan::Step(s) => s.validate().map_err(|e| format!("stepping: {e}"))?,
            GaitPlan::Walk(settings, commands) => {
                // The schedule against the gait's speed limit, on the robot's standing pose.
                let q = pushrec_sim::standing_state(robot, &ground);
                let geometry =
                    crate::footwork::step_geometry(robot, &ground, &q, &contact_points(&q, &ground));
                let target = std::array::from_fn(|k| q[k]);
                Walker::new(*settings, geometry, &target, commands).map_err(|e| e.to_string())?;
            }
        }
        Ok(ServeStepping {
            plan,
            robot: robot.clone(),
            ground,
            dt,
            planner: None,
            ticks: 0,
            start: 0.0,
            normals: [0.0; 4],
            stance: StanceSet::ALL,
            base_desired: None,
            swing_end: None,
            pending_command: None,
            problem: None,
        })
    }

    /// The step supervisor, once started (None for the crawl gait).
    pub fn supervisor(&self) -> Option<&StepSupervisor> {
        match &self.planner {
            Some(Planner::Step(s)) => Some(s),
            _ => None,
        }
    }

    /// The crawl gait and its command schedule, once started (None for the step supervisor).
    pub fn walker(&self) -> Option<&Walker> {
        match &self.planner {
            Some(Planner::Walk(w)) => Some(w),
            _ => None,
        }
    }

    /// Walks `v` (`(v_x, v_y, ω_z)`, heading frame, m/s and rad/s) from now
    /// on; an error for the step supervisor or a command beyond the gait.
    pub fn set_command(&mut self, v: [f64; 3]) -> Result<(), String> {
        match (&mut self.planner, &self.plan) {
            (Some(Planner::Walk(w)), _) => w.set_command(v),
            (None, GaitPlan::Walk(..)) => {
                self.pending_command = Some(v);
                Ok(())
            }
            _ => Err("\"command\" needs a scenario with [walking]".into()),
        }
    }

    /// This state's command (None before the planner has started: the
    /// caller stands). `t` absent: the start's time plus the ticks since it
    /// times the control period. `contact` absent: the planner's own
    /// stance set (see the module docs).
    pub fn command(
        &mut self,
        t: Option<f64>,
        q: &[f64; 18],
        qd: &[f64; 18],
        contact: Option<[bool; 4]>,
    ) -> Option<FootCommand> {
        let planner = self.planner.as_mut()?;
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
        let (base, base_rate) = (std::array::from_fn(|k| q[k]), std::array::from_fn(|k| qd[k]));
        let command = match planner {
            Planner::Step(supervisor) => {
                let normal_forces = self.normals;
                supervisor.tick(&StepInput { t, base, base_rate, feet, in_contact, normal_forces })
            }
            Planner::Walk(walker) => walker.tick(t, (&base, &base_rate), &feet, (&in_contact, &self.normals)),
        };
        let swinging = (0..4).find(|&l| !command.stance.in_stance(l));
        self.swing_end = match (swinging, self.stance.is_all()) {
            (Some(leg), true) => Some((leg, t + self.plan.swing_duration())),
            (Some(_), false) => self.swing_end,
            (None, _) => None,
        };
        (self.stance, self.base_desired) = (command.stance, Some(command.base_desired));
        Some(command)
    }

    /// Takes in the controller's answer to the state `q` at `t` with the base
    /// target `target`: starts the planner on the first accepted state and
    /// keeps the predicted normal forces of every accepted one.
    pub fn observe(&mut self, t: Option<f64>, q: &[f64; 18], target: &[f64; 6], out: &TickOutput) {
        if out.diagnostics.error.is_some() {
            return;
        }
        let n = self.ground.normal();
        self.normals = out.diagnostics.forces_predicted.map(|f| n[0] * f[0] + n[1] * f[1] + n[2] * f[2]);
        if self.planner.is_some() {
            return;
        }
        let feet = contact_points(q, &self.ground);
        let geometry = crate::footwork::step_geometry(&self.robot, &self.ground, q, &feet);
        let planner = match &self.plan {
            GaitPlan::Step(settings) => {
                StepSupervisor::new(*settings, geometry, *target).map(Planner::Step).map_err(|e| e.0)
            }
            GaitPlan::Walk(settings, commands) => Walker::new(*settings, geometry, target, commands)
                .map(Planner::Walk)
                .map_err(|e| e.to_string()),
        };
        match planner {
            Ok(planner) => {
                self.planner = Some(planner);
                (self.start, self.ticks, self.problem) = (t.unwrap_or(0.0), 0, None);
                if let Some(v) = self.pending_command.take() {
                    self.problem = self.set_command(v).err();
                }
            }
            Err(e) => self.problem = Some(e),
        }
    }

    /// What the planner did this tick, as the answer's fields (see the
    /// module docs); `phase` and `swing_target` from `tick`, the controller's
    /// input of the tick (the planner's command, or the line's own `"stance"`).
    pub fn report(&self, tick: &TickInput) -> Value {
        let feet = tick.stance.feet();
        let phase: Vec<&str> = feet.iter().map(|&down| if down { "stance" } else { "swing" }).collect();
        let swing_target: Vec<Value> = (0..4)
            .map(|l| if feet[l] { Value::Null } else { json!(tick.swing_targets[l].position) })
            .collect();
        let mut foothold = [Value::Null, Value::Null, Value::Null, Value::Null];
        let mut fields = json!({
            "phase": phase,
            "capture_point": Value::Null,
            "steps": 0,
            "step_mode": "standing",
            "step_trigger": Value::Null,
            "base_desired": self.base_desired,
        });
        let (planned, more) = match &self.planner {
            None => ([None; 4], json!({"step_error": self.problem})),
            Some(Planner::Step(s)) => (s.planned_footholds(), step_fields(s)),
            Some(Planner::Walk(w)) => (w.crawler().planned_footholds(), walk_fields(w)),
        };
        for (slot, at) in foothold.iter_mut().zip(planned) {
            if let Some(at) = at {
                *slot = json!(at);
            }
        }
        if let (Value::Object(fields), Value::Object(more)) = (&mut fields, more) {
            fields.extend(more);
            fields.insert("foothold".into(), json!(foothold));
            fields.insert("swing_target".into(), json!(swing_target));
        }
        fields
    }
}

const LEGS: [&str; 4] = ["LF", "LH", "RH", "RF"];

/// The step supervisor's own answer fields.
fn step_fields(s: &StepSupervisor) -> Value {
    let mode = match s.mode() {
        StepMode::Standing => "standing",
        StepMode::Shifting(_) => "shifting",
        StepMode::Swinging(_) => "swinging",
    };
    let trigger = s.last_trigger().map(|t| match t {
        Trigger::Unloaded(leg) => format!("unloaded {}", LEGS[leg]),
        Trigger::CapturePoint => "capture point".to_string(),
        Trigger::Restore(leg) => format!("restore {}", LEGS[leg]),
    });
    json!({"capture_point": s.capture_point(), "steps": s.steps(), "step_mode": mode, "step_trigger": trigger})
}

/// The crawl gait's own answer fields: its mode, steps and the command it walks.
fn walk_fields(w: &Walker) -> Value {
    let crawler = w.crawler();
    let mode = match crawler.phase() {
        CrawlPhase::Standing => "standing",
        CrawlPhase::Shifting { .. } => "shifting",
        CrawlPhase::Swinging { .. } => "swinging",
    };
    json!({"capture_point": w.capture_point(), "steps": crawler.steps(), "step_mode": mode, "command": crawler.command()})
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
