//! The `serve` request parser through `pushrec::serve::serve` on in-memory
//! input: every non-blank line gets exactly one JSON answer; a bad line gets
//! `ok: false`, an error naming its line number, and never stops the server.

use proptest::prelude::*;
use pushrec::scenario::Scenario;
use pushrec_control::Controller;
use pushrec_generated::Generated;
use pushrec_sim::Ground;
use serde_json::Value;

const CASE_A: &str = include_str!("../../scenarios/case_a.toml");

fn serve(input: &[u8]) -> std::io::Result<Vec<Value>> {
    let scenario = Scenario::parse(CASE_A).expect("case A");
    let robot = pushrec_generated::built_robot().expect("robot");
    let settings = scenario.controller_settings(&robot).expect("settings");
    let ground = Ground::new(&scenario.terrain);
    let mut controller = Controller::new(settings, Generated, [0.5; 12]);
    let mut out = Vec::new();
    let answered = pushrec::serve::serve(&mut controller, scenario.pyramid_frames(&ground), input, &mut out)?;
    let text = String::from_utf8(out).expect("serve writes UTF-8");
    let answers: Vec<Value> =
        text.lines().map(|l| serde_json::from_str(l).expect("every answer is JSON")).collect();
    assert_eq!(answered, answers.len(), "serve returns the number of lines it answered");
    Ok(answers)
}

fn standing_line() -> String {
    let robot = pushrec_generated::built_robot().expect("robot");
    let q = robot.stance_q([0.0, 0.0, 0.3735, 0.0, 0.0, 0.0]);
    format!("{{\"t\": 0.0, \"q\": {:?}, \"qd\": {:?}}}", q.to_vec(), vec![0.0; 18])
}

/// The answers to the lines of `text` that are not blank, with their 1-based numbers.
fn numbered(text: &str) -> Vec<usize> {
    text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty()).map(|(i, _)| i + 1).collect()
}

fn check_answers(text: &str, answers: &[Value]) -> Result<(), TestCaseError> {
    let lines = numbered(text);
    prop_assert_eq!(answers.len(), lines.len());
    for (a, n) in answers.iter().zip(lines) {
        let tau = a["tau"].as_array().map(|t| t.iter().all(|x| x.as_f64().is_some_and(f64::is_finite)));
        if a["ok"] == false && a.get("qp_status").is_none() {
            let error = a["error"].as_str().unwrap_or("");
            let prefix = format!("line {n}: ");
            prop_assert!(error.starts_with(&prefix), "{}", error);
        } else {
            prop_assert_eq!(tau, Some(true), "finite torques in {}", a);
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_text_lines_are_each_answered(lines in proptest::collection::vec(any::<String>(), 0..6)) {
        let text = lines.join("\n").replace('\r', "");
        let answers = serve(text.as_bytes()).expect("valid UTF-8 never stops the server");
        check_answers(&text, &answers)?;
    }

    #[test]
    fn bad_lines_between_good_ones_are_answered(
        junk in proptest::collection::vec(prop_oneof![
            "[ -~]{0,40}",
            Just("{\"q\": [1]}".to_string()),
            Just("{\"t\": \"now\", \"q\": [], \"qd\": []}".to_string()),
            Just("{\"extra\": 1}".to_string()),
            Just("[1, 2, 3]".to_string()),
        ], 1..4),
    ) {
        let good = standing_line();
        let text = std::iter::once(good.clone()).chain(junk).chain(std::iter::once(good)).collect::<Vec<_>>().join("\n");
        let answers = serve(text.as_bytes()).expect("serve");
        check_answers(&text, &answers)?;
        prop_assert_eq!(&answers.last().expect("answers")["ok"], &Value::Bool(true), "the server went on");
    }

    #[test]
    fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..256)) {
        // Invalid UTF-8 is a bad line like any other: the server never stops on input.
        let answers = serve(&bytes).expect("serve reads every byte sequence to its end");
        check_answers(&String::from_utf8_lossy(&bytes), &answers)?;
    }
}

#[test]
fn an_invalid_utf8_line_between_good_ones_is_answered_and_the_server_goes_on() {
    let good = standing_line();
    let mut input = format!("{good}\n").into_bytes();
    input.extend_from_slice(b"{\"q\": [\xff\xfe]}\n\xc3\x28\n");
    input.extend_from_slice(format!("{good}\n").as_bytes());
    let answers = serve(&input).expect("serve");
    assert_eq!(answers.len(), 4, "{answers:?}");
    for (k, a) in answers[1..3].iter().enumerate() {
        assert_eq!(a["ok"], false, "{a}");
        let expected = format!("line {}: the line is not valid UTF-8", k + 2);
        assert_eq!(a["error"].as_str(), Some(expected.as_str()), "{a}");
    }
    assert_eq!(answers[0]["ok"], true);
    assert_eq!(answers[3]["ok"], true, "the server went on: {}", answers[3]);
    assert_eq!(answers[0]["tau"], answers[3]["tau"], "the same state gets the same torques");
}

#[test]
fn non_finite_and_singular_states_are_answered_with_safe_torques() {
    let good = standing_line();
    // 1e999 as a joint angle (not as "t"): JSON has no infinity, so the
    // parser refuses the line before it reaches the controller.
    let nan = good.replacen("\"q\": [0.0,", "\"q\": [1e999,", 1);
    assert_ne!(nan, good);
    let robot = pushrec_generated::built_robot().expect("robot");
    let mut q = robot.stance_q([0.0, 0.0, 0.3735, 0.0, 0.0, 0.0]);
    (q[7], q[8]) = (0.0, 0.0);
    let straight = format!("{{\"q\": {:?}, \"qd\": {:?}}}", q.to_vec(), vec![0.0; 18]);
    let answers = serve(format!("{good}\n{nan}\n{straight}\n").as_bytes()).expect("serve");
    assert_eq!(answers.len(), 3);
    let error = answers[1]["error"].as_str().unwrap_or("");
    assert!(error.starts_with("line 2: malformed JSON: number out of range"), "{}", answers[1]);
    assert_eq!(answers[1]["ok"], false);
    assert_eq!(answers[2]["ok"], false);
    assert!(answers[2]["error"].as_str().unwrap_or("").contains("singular"), "{}", answers[2]);
    assert_eq!(answers[2]["tau"], serde_json::json!(vec![0.5; 12]));
}

#[test]
fn a_refused_first_state_does_not_become_the_held_target() {
    let robot = pushrec_generated::built_robot().expect("robot");
    let pose = |x: f64| {
        let q = robot.stance_q([x, 0.0, 0.3735, 0.0, 0.0, 0.0]);
        format!("{{\"q\": {:?}, \"qd\": {:?}}}", q.to_vec(), vec![0.0; 18])
    };
    // A base 1e20 m away is refused; the first accepted pose (x = 0) must be
    // the target, so the x = 0.02 line that follows is pulled back towards it.
    let (far, home, off) = (pose(1e20), pose(0.0), pose(0.02));
    let with_refusal = serve(format!("{far}\n{home}\n{off}\n").as_bytes()).expect("serve");
    let without = serve(format!("{home}\n{off}\n").as_bytes()).expect("serve");
    assert_eq!(with_refusal[0]["ok"], false, "{}", with_refusal[0]);
    assert!(with_refusal[0]["error"].as_str().unwrap_or("").contains("outside"), "{}", with_refusal[0]);
    assert_eq!(with_refusal[1..], without[..], "the refused line changed what followed");
    let acc_x = without[1]["acc_desired"][0].as_f64().expect("acc_desired");
    assert!(acc_x < 0.0, "x = 0.02 is pulled back to the held x = 0: β̈_d,x = {acc_x}");
}

#[test]
fn a_state_outside_the_envelope_is_answered_with_its_error_and_the_safe_torques() {
    let good = standing_line();
    let robot = pushrec_generated::built_robot().expect("robot");
    let mut q = robot.stance_q([0.0, 0.0, 0.3735, 0.0, 0.0, 0.0]);
    q[0] = 1e20;
    let far = format!("{{\"q\": {:?}, \"qd\": {:?}}}", q.to_vec(), vec![0.0; 18]);
    let answers = serve(format!("{good}\n{far}\n{good}\n").as_bytes()).expect("serve");
    assert_eq!(answers.len(), 3);
    assert_eq!(answers[1]["ok"], false, "{}", answers[1]);
    assert_eq!(answers[1]["error"], "state refused: x = 1e20 m is outside [-1e4, 1e4]", "{}", answers[1]);
    assert_eq!(answers[1]["fallback"], "SafeTorques");
    assert_eq!(answers[1]["tau"], serde_json::json!(vec![0.5; 12]));
    assert_eq!(answers[2]["ok"], true, "the server went on: {}", answers[2]);
}
