//! Closed-loop properties of controller + simulator on the paper's case A.

use pushrec::scenario::Scenario;
use pushrec_control::TorqueLaw;

fn case_a() -> Scenario {
    Scenario::load(std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/case_a.toml")))
        .expect("case A")
}

fn robot() -> pushrec_codegen::Robot {
    pushrec_generated::built_robot().expect("robot")
}

#[test]
fn without_a_push_the_true_forces_are_the_predicted_ones_for_consistent_and_optimal() {
    for law in [TorqueLaw::Consistent, TorqueLaw::Optimal] {
        let mut s = case_a();
        s.push = None;
        s.duration = 1.0;
        s.control.torque_law = law;
        let run = pushrec::run::simulate(&s, &robot(), &mut |_| {}).expect("run");
        let worst = run
            .samples
            .iter()
            .flat_map(|x| {
                (0..4).flat_map(move |f| {
                    (0..3).map(move |k| (x.force_true[f][k] - x.force_predicted[f][k]).abs())
                })
            })
            .fold(0.0, f64::max);
        assert!(worst < 1e-6, "{law:?}: true and predicted forces differ by {worst} N");
    }
}

#[test]
fn the_paper_law_applies_internal_forces_it_did_not_predict() {
    let mut s = case_a();
    s.push = None;
    s.duration = 0.1;
    let run = pushrec::run::simulate(&s, &robot(), &mut |_| {}).expect("run");
    let x = &run.samples[50];
    let difference =
        (0..4).map(|f| (x.force_true_local[f][0] - x.force_predicted_local[f][0]).abs()).fold(0.0, f64::max);
    assert!(difference > 1.0, "expected internal tangential forces, found {difference} N");
    let net: f64 = (0..4).map(|f| x.force_true[f][0] - x.force_predicted[f][0]).sum();
    assert!(net.abs() < 1e-6, "internal forces have no net force: {net}");
}

#[test]
fn an_over_large_push_takes_the_fallback_without_panicking() {
    let mut s = case_a();
    s.duration = 1.5;
    if let Some(p) = &mut s.push {
        p.force = 3000.0;
    }
    let run = pushrec::run::simulate(&s, &robot(), &mut |_| {}).expect("run");
    assert!(run.samples.iter().any(|x| x.fallback), "no fallback was taken");
    assert!(run.samples.iter().all(|x| x.tau.iter().all(|t| t.is_finite())));
}

#[test]
fn the_same_scenario_gives_byte_identical_logs() {
    let dir = std::env::temp_dir().join(format!("pushrec-determinism-{}", std::process::id()));
    let mut s = case_a();
    s.duration = 1.0;
    let robot = robot();
    let mut logs = Vec::new();
    for k in 0..2 {
        let path = dir.join(format!("run{k}.csv"));
        std::fs::create_dir_all(&dir).expect("dir");
        let run = pushrec::run::simulate(&s, &robot, &mut |_| {}).expect("run");
        pushrec::report::write_csv(&run.samples, &path).expect("csv");
        logs.push(std::fs::read(&path).expect("read"));
    }
    assert!(!logs[0].is_empty());
    assert_eq!(logs[0], logs[1]);
}
