//! Three feet on the ground: `scenarios/lift_leg.toml` in the simulator with
//! every torque law (the issue's acceptance: the robot lifts RF, is pushed,
//! puts RF down and settles; no cone violation on a stance foot; the swing
//! foot within 1 cm of its target while held up), the three-foot tick's
//! allocations, and the errors of stance sets the controller cannot use.

use nalgebra::Matrix3;
use pushrec::run::{simulate, RunError, RunOutput};
use pushrec::scenario::Scenario;
use pushrec_codegen::{Kernels, FLAT_GROUND};
use pushrec_control::{Controller, Fallback, StanceSet, SwingTarget, TickError, TickInput, TorqueLaw};
use pushrec_generated::Generated;

const LIFT_LEG: &str = include_str!("../../scenarios/lift_leg.toml");

fn scenario(law: TorqueLaw) -> Scenario {
    let mut s = Scenario::parse(LIFT_LEG).expect("lift_leg parses");
    s.control.torque_law = law;
    s
}

fn run(s: &Scenario) -> RunOutput {
    let robot = pushrec_generated::built_robot().expect("robot");
    simulate(s, &robot, &mut |_| {}).expect("run")
}

#[test]
fn lift_leg_lifts_holds_is_pushed_puts_down_and_settles_with_every_law() {
    for law in [TorqueLaw::Paper, TorqueLaw::Consistent, TorqueLaw::Optimal] {
        let s = scenario(law);
        let out = run(&s);
        assert!(out.ended_early.is_none(), "{law:?}: {:?}", out.ended_early);
        let lift = s.lift.as_ref().unwrap().plan().unwrap();
        let samples = &out.samples;
        // RF was in the air from the lift to a touch-down after the lowering began, and only then.
        let swing: Vec<&_> = samples.iter().filter(|x| !x.stance[3]).collect();
        let (first, last) = (swing.first().unwrap().t, swing.last().unwrap().t);
        assert!((first - lift.lift_start).abs() < 1e-9, "{law:?}: lifted at {first}");
        assert_eq!(out.impacts.len(), 1, "{law:?}: one touch-down: {:?}", out.impacts);
        let impact = &out.impacts[0];
        assert!(
            impact.foot == 3 && impact.time > lift.lower_start && impact.time < last + 0.002,
            "{impact:?}"
        );
        assert!(samples.iter().all(|x| x.stance[..3] == [true; 3]), "{law:?}: the other feet stayed down");
        // Held up: within 1 cm of the target height (and it was really up there).
        for x in
            samples.iter().filter(|x| x.t > lift.lift_start + lift.lift_duration && x.t < lift.lower_start)
        {
            let (z, target) = (x.feet[3][2], x.swing_target[3][2]);
            assert!((z - target).abs() < 0.01, "{law:?} t {}: RF at {z} m, target {target} m", x.t);
            assert!(z > 0.07, "{law:?} t {}: RF only {z} m up", x.t);
        }
        // No true-force cone violation on a stance foot, ever (the lift and the push included).
        assert!(out.violations.is_empty(), "{law:?}: {:?}", out.violations);
        // The stance feet did not move: held where they stood.
        let (first_feet, moved) = (samples[0].feet, samples.iter().map(|x| x.feet));
        for feet in moved {
            for leg in 0..3 {
                let d = (0..3).map(|k| (feet[leg][k] - first_feet[leg][k]).powi(2)).sum::<f64>().sqrt();
                assert!(d < 1e-3, "{law:?}: stance foot {leg} moved {d} m");
            }
        }
        // Every tick balanced: positive edge moments about the support edges, knees bent.
        for x in samples {
            assert!(x.min_edge_moment() > 0.0, "{law:?} t {}: edge moment {}", x.t, x.min_edge_moment());
            assert!(x.knee_bend.iter().all(|&b| b > 0.1), "{law:?} t {}: knees {:?}", x.t, x.knee_bend);
        }
        // Settled: within 1 cm and 0.01 rad of the target from 2 s after the push to the end.
        let push_end = s.push.as_ref().map(|p| p.start + p.duration).unwrap();
        for x in samples.iter().filter(|x| x.t >= push_end + 2.0) {
            // 1 cm on x, y, z and 0.01 rad on roll, pitch, yaw.
            for i in 0..6 {
                let e = x.q[i] - x.base_desired[i];
                assert!(e.abs() <= 0.01, "{law:?} t {}: base coordinate {i} off by {e}", x.t);
            }
        }
        assert!(samples.last().unwrap().stance == [true; 4], "{law:?}: four feet down at the end");
    }
}

/// A state standing on the paper robot's feet, for the refusals below.
fn standing_input() -> TickInput {
    let robot = pushrec_generated::built_robot().expect("robot");
    let mut q = robot.stance_q([0.0; 6]);
    let mut feet = [[0.0; 3]; 4];
    Generated.feet(&q, &FLAT_GROUND, &mut feet);
    q[2] = -feet.iter().map(|f| f[2]).sum::<f64>() / 4.0;
    TickInput {
        q,
        qd: [0.0; 18],
        base_desired: std::array::from_fn(|i| q[i]),
        contact_frames: [Matrix3::identity(); 4],
        ..TickInput::default()
    }
}

fn controller(law: TorqueLaw) -> Controller<Generated> {
    let robot = pushrec_generated::built_robot().expect("robot");
    let settings = scenario(law).controller_settings(&robot).expect("settings");
    Controller::new(settings, Generated, [0.5; 12])
}

/// On two feet (the `optimal` law), the torques and the predicted forces put
/// through the generated forward dynamics (checked against Pinocchio's `aba`
/// elsewhere) give the base the accelerations the QP chose and keep both stance
/// feet still: the line support's equality row is the dynamics' own.
#[test]
fn two_feet_with_the_optimal_law_predict_what_the_forward_dynamics_does() {
    let limits = pushrec_control::torque_limits(&pushrec_generated::built_robot().unwrap()).unwrap();
    for (stance, push) in [("13", [0.0, 0.0]), ("24", [0.3, -0.2]), ("12", [0.0, 0.1])] {
        let mut c = controller(TorqueLaw::Optimal);
        let mut input = standing_input();
        input.stance = stance.parse().unwrap();
        input.qd[0] = push[0];
        input.qd[1] = push[1];
        let out = c.tick(&input);
        let d = &out.diagnostics;
        assert!(
            d.error.is_none() && d.fallback == Fallback::None,
            "{stance}: {:?} {:?}",
            d.error,
            d.fallback
        );
        assert!(out.tau.iter().zip(&limits).all(|(t, l)| t.abs() <= *l), "{stance}: {:?}", out.tau);
        let forces: [f64; 12] = std::array::from_fn(|i| d.forces_predicted[i / 3][i % 3]);
        let mut qdd = [0.0; 18];
        Generated.forward_dynamics(&input.q, &input.qd, &out.tau, &forces, &FLAT_GROUND, &mut qdd);
        for (i, (&simulated, &planned)) in qdd.iter().zip(&d.acc_admissible).enumerate() {
            assert!(
                (simulated - planned).abs() < 1e-6 * (1.0 + planned.abs()),
                "{stance} β̈[{i}]: {simulated} against {planned}"
            );
        }
        let mut k = pushrec_codegen::KernelOutputs::default();
        Generated.all(&input.q, &input.qd, &FLAT_GROUND, &mut k);
        let set: StanceSet = stance.parse().unwrap();
        for leg in (0..4).filter(|&l| set.in_stance(l)) {
            for axis in 0..3 {
                let row = 3 * leg + axis;
                let a = k.foot_bias[row] + (0..18).map(|v| k.foot_jacobian[row][v] * qdd[v]).sum::<f64>();
                assert!(a.abs() < 1e-6, "{stance}: stance foot {leg} accelerates at {a} m/s² along {axis}");
            }
        }
        let weight: f64 = (0..4).map(|f| d.forces_predicted[f][2]).sum();
        assert!(
            weight > 0.0
                && d.forces_predicted.iter().enumerate().all(|(f, v)| set.in_stance(f) || v == &[0.0; 3])
        );
    }
}

#[test]
fn two_feet_with_other_laws_and_bad_swing_targets_are_refused_with_finite_torques() {
    let limits = pushrec_control::torque_limits(&pushrec_generated::built_robot().unwrap()).unwrap();
    for law in [TorqueLaw::Paper, TorqueLaw::Optimal] {
        let mut c = controller(law);
        if law == TorqueLaw::Paper {
            let mut diagonal = standing_input();
            diagonal.stance = "13".parse().unwrap();
            let out = c.tick(&diagonal);
            assert_eq!(
                out.diagnostics.error,
                Some(TickError::TwoFootStance { feet: [true, false, true, false] })
            );
            assert_eq!(out.diagnostics.fallback, Fallback::SafeTorques);
            let message = out.diagnostics.error.unwrap().to_string();
            assert!(message.contains("stance set 13") && message.contains("`optimal`"), "{message}");
        }
        let mut nan = standing_input();
        nan.stance = "123".parse().unwrap();
        nan.swing_targets[3] = SwingTarget { position: [0.3, -0.2, f64::NAN], ..SwingTarget::default() };
        let out = c.tick(&nan);
        assert_eq!(out.diagnostics.error, Some(TickError::NonFiniteSwingTarget { leg: 3 }));
        // A target far out of reach is not refused tick by tick: the reach rows keep the knee bent.
        let mut far = standing_input();
        far.stance = "123".parse().unwrap();
        far.swing_targets[3] = SwingTarget { position: [5.0, -5.0, -3.0], ..SwingTarget::default() };
        let out = c.tick(&far);
        assert!(out.diagnostics.error.is_none(), "{:?}", out.diagnostics.error);
        for (t, l) in out.tau.iter().zip(&limits) {
            assert!(t.is_finite() && t.abs() <= *l);
        }
    }
    assert!(StanceSet::new([true, false, false, false]).is_err(), "fewer than two feet is not a stance set");
}

#[test]
fn scenario_lifts_that_cannot_be_done_are_refused_by_name() {
    let robot = pushrec_generated::built_robot().expect("robot");
    let too_high = LIFT_LEG.replace("height = 0.08", "height = 0.45");
    let s = Scenario::parse(&too_high).expect("parses: the reach is the robot's");
    match simulate(&s, &robot, &mut |_| {}) {
        Err(RunError::Lift(m)) => assert!(m.contains("RF") && m.contains("closer than the leg folds"), "{m}"),
        other => panic!("expected a reach error, got {:?}", other.map(|o| o.ended_early)),
    }
    let bad_leg = LIFT_LEG.replace("leg = \"RF\"", "leg = \"XF\"");
    let e = Scenario::parse(&bad_leg).unwrap_err();
    assert!(e.message.contains("lift.leg") && e.message.contains("XF"), "{}", e.message);
    let out_of_order = LIFT_LEG.replace("lower_start = 3.0", "lower_start = 1.4");
    let e = Scenario::parse(&out_of_order).unwrap_err();
    assert!(e.message.contains("lower_start"), "{}", e.message);
}

/// `serve` with stance sets: a line's own stance set and swing target, a two-foot line
/// refused by name, and a `[lift]` scenario whose lift decides from `t` and `contact`.
#[test]
fn serve_takes_stance_sets_and_runs_a_scenarios_lift() {
    use serde_json::Value;
    let robot = pushrec_generated::built_robot().expect("robot");
    let s = scenario(TorqueLaw::Paper);
    let (mut controller, frames) = pushrec::serve::scenario_controller(&s, &robot).expect("controller");
    let start = standing_input();
    let state = |extra: &str, t: f64| {
        format!(r#"{{"t": {t}, "q": {:?}, "qd": {:?}{extra}}}"#, start.q.to_vec(), start.qd.to_vec())
    };
    let mut feet = [[0.0; 3]; 4];
    Generated.feet(&start.q, &FLAT_GROUND, &mut feet);
    let mut target = [0.0; 12];
    target[9..].copy_from_slice(&[feet[3][0], feet[3][1], feet[3][2] + 0.05]);
    let lines = [
        state(
            &format!(r#", "stance": [true, true, true, false], "swing_target": {:?}"#, target.to_vec()),
            0.0,
        ),
        state(r#", "stance": [true, false, true, false]"#, 0.0),
    ]
    .join("\n");
    let mut out = Vec::new();
    pushrec::serve::serve(&mut controller, frames, lines.as_bytes(), &mut out).expect("serve");
    let answers: Vec<Value> = out
        .split(|&b| b == b'\n')
        .filter(|l| !l.is_empty())
        .map(|l| serde_json::from_slice(l).unwrap())
        .collect();
    assert_eq!(answers[0]["ok"], true, "{}", answers[0]);
    assert_eq!(answers[0]["stance"], "123");
    assert_eq!(answers[0]["support_edges"], serde_json::json!(["31", "23", "12"]));
    assert_eq!(answers[1]["ok"], false);
    assert!(answers[1]["error"].as_str().unwrap().contains("stance set 13"), "{}", answers[1]);
    // The scenario's lift: four feet before the lift, RF up after it, four again once RF is in contact.
    let plan = s.lift.as_ref().unwrap().plan().unwrap();
    let (mut controller, frames) = pushrec::serve::scenario_controller(&s, &robot).expect("controller");
    let down = r#", "contact": [true, true, true, true]"#;
    let up = r#", "contact": [true, true, true, false]"#;
    let lines = [
        state(down, 0.0),
        state(down, plan.lift_start + 0.1),
        state(up, 2.0),
        state(down, plan.lower_start + 0.3),
    ]
    .join("\n");
    let mut out = Vec::new();
    pushrec::serve::serve_with_lift(&mut controller, frames, Some(plan), lines.as_bytes(), &mut out)
        .expect("serve");
    let stances: Vec<String> = out
        .split(|&b| b == b'\n')
        .filter(|l| !l.is_empty())
        .map(|l| serde_json::from_slice::<Value>(l).unwrap()["stance"].as_str().unwrap().to_string())
        .collect();
    assert_eq!(stances, ["1234", "123", "123", "1234"]);
}
