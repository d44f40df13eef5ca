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
//! Each line is
//! answered by one line: `{"ok": true, "tau": [12], …diagnostics}` or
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
use pushrec_gait::{LiftPlan, Lifter};
use pushrec_generated::Generated;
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
    let values = value
        .as_array()
        .filter(|v| v.len() == 4)
        .ok_or_else(|| err("\"contact\" must be an array of 4 booleans (leg order LF, LH, RH, RF)".into()))?;
    let mut contact = [false; 4];
    for (leg, v) in values.iter().enumerate() {
        contact[leg] = v.as_bool().ok_or_else(|| err(format!("\"contact\"[{leg}] is not a boolean")))?;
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

/// [`serve`] with a scripted foot lift: the lift decides the stance set, the
/// swing target and the base target of each line from its `"t"` (s) and
/// `"contact"`, unless the line gives its own `"stance"`. It starts from the
/// first line the controller accepts (its base pose and feet).
pub fn serve_with_lift<K: Kernels>(
    controller: &mut Controller<K>,
    frames: [Matrix3<f64>; 4],
    lift: Option<LiftPlan>,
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
                    (tick.stance, tick.swing_targets) = (command.stance, command.swing_targets);
                    (tick.base_desired, tick.base_rate_desired) =
                        (command.base_desired, command.base_rate_desired);
                }
                let out = controller.tick(&tick);
                // A refused state (NaN, out of bounds, singular leg) is no pose to hold.
                if out.diagnostics.error.is_none() {
                    target.get_or_insert(desired);
                    if let (Some(plan), None) = (lift, &lifter) {
                        lifter = start_lift(plan, &desired, &r.q, &frames);
                    }
                }
                response(&out)
            }
        };
        serde_json::to_writer(&mut output, &reply)?;
        output.write_all(b"\n")?;
        output.flush()?;
        answered += 1;
    }
    Ok(answered)
}

/// The lift of `plan` from the base target `base` and the feet at `q` (None if the plan is refused).
fn start_lift(plan: LiftPlan, base: &[f64; 6], q: &[f64; 18], frames: &[Matrix3<f64>; 4]) -> Option<Lifter> {
    let normals = frames.map(|f| [f[(0, 2)], f[(1, 2)], f[(2, 2)]]);
    let mut feet = [[0.0; 3]; 4];
    Generated.feet(q, &normals, &mut feet);
    Lifter::new(plan, *base, &feet).ok()
}
