//! `serve` with a `[stepping]` scenario: the step supervisor runs inside the
//! server on state lines. A pushed state (a large base velocity) makes it
//! swing a leg towards the push and answer the foothold; a stepping scenario
//! with no push never steps; bad `"contact"` values are refused by name and
//! the server goes on; and the binary wires `[stepping]` in.

use pushrec::scenario::Scenario;
use pushrec::serve::{scenario_controller, serve_with, ServeGait};
use pushrec_sim::{standing_state, Ground};
use serde_json::Value;
use std::io::Write;
use std::process::{Command, Stdio};

const FLAT: &str = include_str!("../../scenarios/robots/starleth18/flat.toml");

/// The paper's robot's flat scenario with the supervisor's default `[stepping]`.
fn stepping_scenario() -> String {
    format!("{FLAT}\n[stepping]\n")
}

fn standing() -> [f64; 18] {
    let robot = pushrec_generated::built_robot().expect("robot");
    let scenario = Scenario::parse(&stepping_scenario()).expect("scenario");
    standing_state(&robot, &Ground::new(&scenario.terrain))
}

/// A state line: `t`, `q`, `qd` and the extra JSON fields `extra` (", \"contact\": …").
fn line(t: f64, q: &[f64; 18], qd: &[f64; 18], extra: &str) -> String {
    format!(r#"{{"t": {t}, "q": {:?}, "qd": {:?}{extra}}}"#, q.to_vec(), qd.to_vec())
}

/// The answers of `serve` with the stepping scenario to `lines`.
fn serve(lines: &[String]) -> Vec<Value> {
    let robot = pushrec_generated::built_robot().expect("robot");
    let scenario = Scenario::parse(&stepping_scenario()).expect("scenario");
    let (mut controller, frames) = scenario_controller(&scenario, &robot).expect("controller");
    let gait = ServeGait::of(&scenario, &robot).expect("gait");
    assert!(matches!(gait, ServeGait::Step(_)));
    let mut out = Vec::new();
    let answered =
        serve_with(&mut controller, frames, gait, lines.join("\n").as_bytes(), &mut out).expect("serve");
    let answers: Vec<Value> = String::from_utf8(out)
        .expect("UTF-8")
        .lines()
        .map(|l| serde_json::from_str(l).expect("JSON"))
        .collect();
    assert_eq!(answers.len(), answered);
    answers
}

fn phases(answer: &Value) -> Vec<String> {
    answer["phase"].as_array().expect("phase").iter().map(|p| p.as_str().unwrap().to_string()).collect()
}

#[test]
fn a_stepping_scenario_with_no_push_never_steps() {
    let q = standing();
    let lines: Vec<String> = (0..1500).map(|k| line(0.001 * k as f64, &q, &[0.0; 18], "")).collect();
    let answers = serve(&lines);
    for (k, a) in answers.iter().enumerate() {
        assert_eq!(a["ok"], true, "line {}: {a}", k + 1);
        assert_eq!(phases(a), ["stance"; 4], "line {}", k + 1);
        assert_eq!(a["foothold"], serde_json::json!([null, null, null, null]));
        assert_eq!((a["steps"].as_u64(), a["step_mode"].as_str()), (Some(0), Some("standing")));
        assert_eq!(a["stance"], "1234");
    }
    let last = answers.last().unwrap();
    assert_eq!(last["step_trigger"], Value::Null);
    let xi = last["capture_point"].as_array().unwrap();
    assert!(xi[0].as_f64().unwrap().abs() < 1e-9 && xi[1].as_f64().unwrap().abs() < 1e-9, "{last}");
}

#[test]
fn a_pushed_state_swings_a_leg_towards_the_push_and_lands_it() {
    let q = standing();
    let mut qd = [0.0; 18];
    (qd[0], qd[1]) = (1.2, 1.2); // 1.7 m/s diagonally: the capture point is far outside the feet
    let mut lines = vec![line(0.0, &q, &[0.0; 18], "")];
    lines.extend((1..=400).map(|k| line(0.001 * k as f64, &q, &qd, "")));
    let answers = serve(&lines);
    assert!(answers.iter().all(|a| a["ok"] == true));
    let first = answers.iter().position(|a| phases(a).contains(&"swing".to_string())).expect("a swing");
    assert!(first <= 3, "the step starts at once: line {}", first + 1);
    let a = &answers[first];
    let leg = phases(a).iter().position(|p| p == "swing").unwrap();
    assert_eq!(a["step_mode"], "swinging");
    assert_eq!(a["stance"].as_str().unwrap().len(), 3, "{a}");
    let xi: Vec<f64> = a["capture_point"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    assert!(xi[0] > 0.2 && xi[1] > 0.2, "the capture point ahead and left: {xi:?}");
    for (l, f) in a["foothold"].as_array().unwrap().iter().enumerate() {
        assert_eq!(f.is_null(), l != leg, "only the swinging leg has a foothold: {a}");
    }
    let foothold: Vec<f64> =
        a["foothold"][leg].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    let mut feet = [[0.0; 3]; 4];
    pushrec_codegen::Kernels::feet(
        &pushrec_generated::Generated,
        &q,
        &pushrec_codegen::FLAT_GROUND,
        &mut feet,
    );
    let (dx, dy) = (foothold[0] - feet[leg][0], foothold[1] - feet[leg][1]);
    assert!(dx > 0.02 && dy > 0.02, "the foothold moves towards the push: ({dx:.3}, {dy:.3}) m");
    assert!(foothold[2].abs() < 1e-9, "on the ground: {foothold:?}");
    // No "contact": the supervisor's own stance set, the foot down once its 0.25 s swing is over.
    let landed = answers.iter().position(|a| a["steps"].as_u64() == Some(1)).expect("the step completes");
    let t_landed = 0.001 * landed as f64;
    assert!((t_landed - (0.001 * first as f64 + 0.25)).abs() < 0.0015, "landed at {t_landed} s");
    assert_eq!(phases(&answers[landed])[leg], "stance");
}

#[test]
fn the_callers_contact_ends_the_swing() {
    let q = standing();
    let mut qd = [0.0; 18];
    (qd[0], qd[1]) = (1.2, 1.2);
    let mut lines = vec![line(0.0, &q, &[0.0; 18], "")];
    let down = r#", "contact": [true, true, true, true]"#;
    lines.extend((1..=3).map(|k| line(0.001 * k as f64, &q, &qd, down)));
    let answers = serve(&lines);
    let leg = phases(&answers[3]).iter().position(|p| p == "swing").expect("a swing");
    let mut up = [true; 4];
    up[leg] = false;
    let up = format!(r#", "contact": {up:?}"#);
    lines.extend((4..=50).map(|k| line(0.001 * k as f64, &q, &qd, &up)));
    lines.push(line(0.051, &q, &qd, down));
    let answers = serve(&lines);
    assert_eq!(answers[50]["steps"], 0, "still up at 50 ms: {}", answers[50]);
    assert_eq!(answers[51]["steps"], 1, "down when the caller says so, long before 0.25 s");
}

#[test]
fn bad_contact_values_are_refused_by_name_and_the_server_goes_on() {
    let q = standing();
    let z = [0.0; 18];
    let lines = [
        line(0.0, &q, &z, ""),
        line(0.001, &q, &z, r#", "contact": [true, 1, true, true]"#),
        line(0.002, &q, &z, r#", "contact": [true, true]"#),
        line(0.003, &q, &z, r#", "contact": "all""#),
        line(0.004, &q, &z, r#", "contact": [true, true, true, true]"#),
    ];
    let answers = serve(&lines);
    let error = |k: usize| answers[k]["error"].as_str().unwrap_or("").to_string();
    assert_eq!(answers[1]["ok"], false);
    assert!(error(1).starts_with("line 2: \"contact\"[1] is not a boolean but 1"), "{}", error(1));
    assert!(
        error(2).contains("\"contact\" must be an array of 4 booleans")
            && error(2).contains("found 2 entries")
    );
    assert!(error(3).contains("found a string"), "{}", error(3));
    assert_eq!(answers[4]["ok"], true, "the server goes on: {}", answers[4]);
    assert_eq!(phases(&answers[4]), ["stance"; 4]);
}

#[test]
fn the_binary_runs_a_scenarios_stepping() {
    let dir = std::env::temp_dir().join(format!("pushrec_serve_stepping_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("stepping.toml");
    std::fs::write(&path, stepping_scenario()).unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_pushrec"))
        .args(["serve", "--stdio", "--scenario"])
        .arg(&path)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .expect("pushrec serve");
    let q = standing();
    let mut qd = [0.0; 18];
    (qd[0], qd[1]) = (1.2, 1.2);
    let text = [line(0.0, &q, &[0.0; 18], ""), line(0.001, &q, &qd, ""), line(0.002, &q, &qd, "")].join("\n");
    child.stdin.take().unwrap().write_all(text.as_bytes()).unwrap();
    let out = child.wait_with_output().expect("output");
    std::fs::remove_dir_all(&dir).ok();
    let answers: Vec<Value> =
        String::from_utf8(out.stdout).unwrap().lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(answers.len(), 3);
    assert_eq!(answers[0]["step_mode"], "standing");
    assert!(answers[1..].iter().any(|a| a["step_mode"] == "swinging"), "{}", answers[2]);
}

#[test]
fn extreme_states_never_stop_a_stepping_server() {
    let q = standing();
    let mut qd = [0.0; 18];
    (qd[0], qd[1]) = (1.2, 1.2);
    let mut lines = vec![line(0.0, &q, &[0.0; 18], "")];
    for (k, value) in [1e300, -1e300, 1e-300, 1e6, -5.0].iter().enumerate() {
        for i in 0..18 {
            let (mut qx, mut qdx) = (q, qd);
            qx[i] = *value;
            qdx[(i + k) % 18] = *value;
            let t = [0.001 * (k * 18 + i) as f64, 1e300, -1e300][i % 3];
            lines.push(line(t, &qx, &qd, ""));
            lines.push(line(t, &q, &qdx, r#", "contact": [false, false, false, false]"#));
        }
    }
    lines.push(line(1.0, &q, &[0.0; 18], ""));
    let answers = serve(&lines);
    assert_eq!(answers.len(), lines.len(), "every line answered");
    for a in &answers {
        let tau = a["tau"].as_array().expect("torques on every line");
        assert!(tau.iter().all(|x| x.as_f64().is_some_and(f64::is_finite)), "{a}");
        assert_eq!(a["phase"].as_array().map(Vec::len), Some(4), "{a}");
    }
}

#[test]
fn a_lines_own_stance_overrides_the_supervisor_for_that_line() {
    let q = standing();
    let mut feet = [[0.0; 3]; 4];
    pushrec_codegen::Kernels::feet(
        &pushrec_generated::Generated,
        &q,
        &pushrec_codegen::FLAT_GROUND,
        &mut feet,
    );
    let mut target = [0.0; 12];
    target[9..].copy_from_slice(&[feet[3][0], feet[3][1], feet[3][2] + 0.03]);
    let own = format!(r#", "stance": [true, true, true, false], "swing_target": {:?}"#, target.to_vec());
    let answers = serve(&[line(0.0, &q, &[0.0; 18], ""), line(0.001, &q, &[0.0; 18], &own)]);
    assert_eq!(answers[1]["ok"], true, "{}", answers[1]);
    assert_eq!(answers[1]["stance"], "123");
    assert_eq!(phases(&answers[1]), ["stance", "stance", "stance", "swing"]);
    assert_eq!(answers[1]["step_mode"], "standing", "the supervisor was not asked");
}

/// The answers of `serve` with `scenario` (TOML text) to `lines`.
fn serve_scenario(scenario: &str, lines: &[String]) -> Vec<Value> {
    let robot = pushrec_generated::built_robot().expect("robot");
    let scenario = Scenario::parse(scenario).expect("scenario");
    let (mut controller, frames) = scenario_controller(&scenario, &robot).expect("controller");
    let gait = ServeGait::of(&scenario, &robot).expect("gait");
    let mut out = Vec::new();
    serve_with(&mut controller, frames, gait, lines.join("\n").as_bytes(), &mut out).expect("serve");
    String::from_utf8(out).expect("UTF-8").lines().map(|l| serde_json::from_str(l).expect("JSON")).collect()
}

/// `serve` with a `[walking]` scenario: a `"command"` line starts the crawl
/// gait, whose first beat shifts the base target over LH's triangle (towards
/// RF: +x, −y), and the answer says the command walked; a command beyond the
/// gait is refused with its limit and the gait goes on with the last good
/// one; a stepping scenario refuses `"command"`. (State lines that do not
/// follow the target never lift a leg: the gait waits for the base to be
/// inside the triangle. The walk itself is closed in runtime/tests/walking.rs
/// and in verify/mujoco.)
#[test]
fn a_command_line_starts_the_crawl_gait_and_a_too_fast_one_is_refused() {
    let walking = format!("{FLAT}\n[walking]\n");
    let q = standing();
    let mut lines: Vec<String> = (0..3).map(|k| line(0.001 * k as f64, &q, &[0.0; 18], "")).collect();
    lines.push(line(0.003, &q, &[0.0; 18], r#", "command": [0.08, 0.0, 0.0]"#));
    lines.extend((4..400).map(|k| line(0.001 * k as f64, &q, &[0.0; 18], "")));
    lines.push(line(0.4, &q, &[0.0; 18], r#", "command": [3.0, 0.0, 0.0]"#));
    let answers = serve_scenario(&walking, &lines);
    assert_eq!(answers.len(), lines.len());
    assert_eq!(answers[2]["step_mode"], "standing", "no command yet: {}", answers[2]);
    assert_eq!(answers[3]["command"], serde_json::json!([0.08, 0.0, 0.0]));
    assert_eq!(answers[3]["step_mode"], "shifting", "{}", answers[3]);
    assert!(answers[3]["foothold"][1].is_array(), "LH's foothold planned first: {}", answers[3]["foothold"]);
    let shifted = answers[350]["base_desired"].as_array().expect("base target");
    let (dx, dy) = (shifted[0].as_f64().unwrap() - q[0], shifted[1].as_f64().unwrap() - q[1]);
    assert!(dx > 0.01 && dy < 0.0, "the base target moves over LF, RH, RF: ({dx:.3}, {dy:.3})");
    let last = answers.last().unwrap();
    let error = last["command_error"].as_str().expect("refused");
    assert!(error.contains("at most ("), "{error}");
    assert_eq!(last["command"], serde_json::json!([0.08, 0.0, 0.0]), "the last good command goes on");
    assert_eq!(last["ok"], true);
    let stepping = serve(&[line(0.0, &q, &[0.0; 18], r#", "command": [0.1, 0.0, 0.0]"#)]);
    assert!(stepping[0]["command_error"].as_str().unwrap().contains("[walking]"), "{}", stepping[0]);
}
