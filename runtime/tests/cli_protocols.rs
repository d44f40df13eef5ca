//! The `kernels` and `serve` line protocols end to end through the binary:
//! good lines are answered, bad lines are named by number, nothing panics.

use std::io::Write;
use std::process::{Command, Output, Stdio};

fn run(args: &[&str], input: &str) -> Output {
    run_bytes(args, input.as_bytes())
}

fn run_bytes(args: &[&str], input: &[u8]) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_pushrec"))
        .args(args)
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("pushrec starts");
    child.stdin.take().expect("stdin").write_all(input).expect("write");
    child.wait_with_output().expect("pushrec ends")
}

fn state_line() -> String {
    let q: Vec<String> = (0..18).map(|i| format!("{}", 0.01 * i as f64)).collect();
    format!("{{\"q\": [{}], \"qd\": [{}]}}", q.join(","), q.join(","))
}

#[test]
fn kernels_answers_each_state_with_every_kernel() {
    let out = run(&["kernels"], &format!("{}\n\n{}\n", state_line(), state_line()));
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).expect("utf-8");
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 2);
    let v: serde_json::Value = serde_json::from_str(lines[0]).expect("json");
    for (key, rows, cols) in [("M", 18, 18), ("J", 12, 18), ("S", 18, 6), ("L1", 4, 6)] {
        let m = v[key].as_array().expect(key);
        assert_eq!(m.len(), rows, "{key}");
        assert!(m.iter().all(|r| r.as_array().map(|r| r.len()) == Some(cols)), "{key}");
    }
    for (key, n) in [("V", 18), ("G", 18), ("Jdot_qd", 12), ("feet", 12), ("L2", 4)] {
        assert_eq!(v[key].as_array().map(|a| a.len()), Some(n), "{key}");
    }
}

#[test]
fn kernels_refuses_bad_lines_with_their_number() {
    let cases = [
        ("{\"q\": [1, 2], \"qd\": []}", "\"q\" must have 18 numbers, found 2"),
        ("not json", "malformed JSON"),
        ("[1, 2, 3]", "expected a JSON object"),
        (&state_line().replace("\"qd\"", "\"qdd\""), "unknown key \"qdd\""),
        (&state_line().replacen("0.01", "\"x\"", 1), "is not a number"),
        (&state_line().replacen("0.01", "1e999", 1), "malformed JSON"),
    ];
    for (bad, message) in cases {
        let out = run(&["kernels"], &format!("{}\n{bad}\n{}\n", state_line(), state_line()));
        assert!(!out.status.success(), "accepted: {bad}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("line 2") && err.contains(message), "for {bad}: {err}");
        assert!(!err.contains("panicked"), "{err}");
        assert_eq!(
            String::from_utf8_lossy(&out.stdout).lines().count(),
            1,
            "the good first line is answered"
        );
    }
}

#[test]
fn serve_answers_every_line_and_survives_bad_ones() {
    let input = format!("{}\nnot json\n{{\"q\": [1]}}\n{}\n", state_line(), state_line());
    let out = run(&["serve", "--stdio", "--scenario", "scenarios/case_a.toml"], &input);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).expect("utf-8");
    let replies: Vec<serde_json::Value> =
        text.lines().map(|l| serde_json::from_str(l).expect("json")).collect();
    assert_eq!(replies.len(), 4);
    assert_eq!(replies[1]["ok"], false);
    assert!(replies[1]["error"].as_str().unwrap_or("").starts_with("line 2"));
    assert!(replies[2]["error"].as_str().unwrap_or("").contains("line 3"));
    for r in [&replies[0], &replies[3]] {
        assert_eq!(r["tau"].as_array().map(|a| a.len()), Some(12));
        assert!(r["tau"].as_array().into_iter().flatten().all(|t| t.as_f64().is_some_and(f64::is_finite)));
    }
}

#[test]
fn bad_scenario_is_reported_with_its_field() {
    let dir = std::env::temp_dir().join(format!("pushrec-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join("bad.toml");
    let good = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/case_a.toml"))
        .expect("case A");
    std::fs::write(&path, good.replace("mu = 0.25", "mu = -1.0")).expect("write");
    let out = run(
        &["simulate", path.to_str().expect("path"), "--out", dir.join("out").to_str().expect("path")],
        "",
    );
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("terrain.mu") && err.contains("out of range"), "{err}");
    std::fs::write(&path, good.replace("[push]", "[push]\nforse = 3.0")).expect("write");
    let out = run(&["simulate", path.to_str().expect("path")], "");
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("unknown field"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn kernels_refuses_a_line_that_is_not_utf8_with_its_number() {
    let mut input = format!("{}\n", state_line()).into_bytes();
    input.extend_from_slice(b"{\"q\": [\xff]}\n");
    input.extend_from_slice(format!("{}\n", state_line()).as_bytes());
    let out = run_bytes(&["kernels"], &input);
    assert_eq!(out.status.code(), Some(1), "exit code");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("line 2: the line is not valid UTF-8"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(String::from_utf8_lossy(&out.stdout).lines().count(), 1, "only the first line is answered");
}

#[test]
fn kernels_run_counts_the_states_it_answered() {
    // Blank lines are skipped and not counted; the count equals the lines written.
    let input = format!("{}\n\n{}\n  \n{}\n", state_line(), state_line(), state_line());
    let mut out = Vec::new();
    let n =
        pushrec::kernels_cli::run(&pushrec_generated::Generated, input.as_bytes(), &mut out).expect("runs");
    assert_eq!(n, 3);
    assert_eq!(String::from_utf8(out).expect("utf-8").lines().count(), 3);
    let mut out = Vec::new();
    assert_eq!(
        pushrec::kernels_cli::run(&pushrec_generated::Generated, &b""[..], &mut out).expect("runs"),
        0
    );
}
