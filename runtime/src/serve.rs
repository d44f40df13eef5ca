//! `pushrec serve --stdio`: the controller as a line-protocol server, so any
//! simulator (MuJoCo from Python, say) can close the loop on it.
//!
//! Each input line is `{"t": s, "q": [18], "qd": [18]}` with optional
//! `"base_desired": [6]` and `"base_rate_desired": [6]`; without them the
//! base pose of the first line the controller accepts (not refused) is held
//! as the target. Each line is
//! answered by one line: `{"ok": true, "tau": [12], …diagnostics}` or
//! `{"ok": false, "error": "line N: …", "tau": [safe torques]}`. A bad line
//! never stops the server.

use crate::protocol::{finite_array, numbered_lines, only_keys, optional_number, parse_object, LineError};
use crate::scenario::Scenario;
use nalgebra::Matrix3;
use pushrec_codegen::Kernels;
use pushrec_codegen::Robot;
use pushrec_control::{Controller, MissingTorqueLimit, TickInput, TickOutput};
use pushrec_generated::Generated;
use serde_json::{json, Value};
use std::io::{BufRead, Write};

const KEYS: [&str; 5] = ["t", "q", "qd", "base_desired", "base_rate_desired"];

/// One parsed request.
struct Request {
    q: [f64; 18],
    qd: [f64; 18],
    base_desired: Option<[f64; 6]>,
    base_rate_desired: [f64; 6],
}

fn parse_request(text: &str, line: usize) -> Result<Request, LineError> {
    let object = parse_object(text, line)?;
    only_keys(&object, &KEYS, line)?;
    optional_number(&object, "t", line)?;
    let base_desired = match object.contains_key("base_desired") {
        true => Some(finite_array(&object, "base_desired", line)?),
        false => None,
    };
    let base_rate_desired = match object.contains_key("base_rate_desired") {
        true => finite_array(&object, "base_rate_desired", line)?,
        false => [0.0; 6],
    };
    Ok(Request {
        q: finite_array(&object, "q", line)?,
        qd: finite_array(&object, "qd", line)?,
        base_desired,
        base_rate_desired,
    })
}

/// The answer line to a good request: `ok`, `tau` and the diagnostics.
pub fn response(out: &TickOutput) -> Value {
    let d = &out.diagnostics;
    let forces: Vec<f64> = d.forces_predicted.iter().flatten().copied().collect();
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
        "min_edge_moment": d.edge_moments.iter().copied().fold(f64::INFINITY, f64::min),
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
    mut output: impl Write,
) -> std::io::Result<usize> {
    let mut target: Option<[f64; 6]> = None;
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
                let tick = TickInput {
                    q: r.q,
                    qd: r.qd,
                    base_desired: desired,
                    base_rate_desired: r.base_rate_desired,
                    contact_frames: frames,
                    ..TickInput::default()
                };
                let out = controller.tick(&tick);
                // A refused state (NaN, out of bounds, singular leg) is no pose to hold.
                if out.diagnostics.error.is_none() {
                    target.get_or_insert(desired);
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
