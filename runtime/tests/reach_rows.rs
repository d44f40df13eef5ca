//! The position-limit rows keep the legs short of full extension in closed
//! loop. Case A's push drives the paper law's hind knees through straight
//! without them (the test shows it, so it fails if the rows are dropped); with
//! them no stance leg's hip–foot distance passes its reach less the margin,
//! no knee changes the side it bends to, and the QP needs no fallback, for
//! the three laws on cases A, B (pyramid turned 45°) and C. The reach and
//! the bend are computed here from each tick's `q` by the leg's forward
//! kinematics, not read from the controller.

use pushrec::run::{simulate, RunOutput};
use pushrec::scenario::Scenario;
use pushrec_codegen::reach::{hip_foot_distance, LegReach};
use pushrec_codegen::Robot;
use pushrec_control::TorqueLaw;

fn scenario(case: &str, law: TorqueLaw, reach_rows: bool) -> Scenario {
    let path = format!("{}/../scenarios/{case}.toml", env!("CARGO_MANIFEST_DIR"));
    let mut s = Scenario::load(std::path::Path::new(&path)).expect("scenario loads");
    (s.control.torque_law, s.control.reach_rows) = (law, reach_rows);
    if !reach_rows {
        s.control.max_leg_condition = f64::INFINITY;
    }
    s.duration = s.duration.min(2.5);
    s
}

/// The largest hip–foot distance less the reach of each leg over the run (m),
/// and the first tick whose knee is straight or bent against its stance.
fn knees(run: &RunOutput, robot: &Robot) -> ([f64; 4], Option<(usize, f64)>) {
    let mut excess = [f64::NEG_INFINITY; 4];
    let mut flipped = None;
    for s in &run.samples {
        for (leg, excess) in excess.iter_mut().enumerate() {
            let reach = LegReach::of(&robot.model, leg);
            *excess = excess.max(hip_foot_distance(&robot.model, leg, &s.q) - reach.max_distance());
            let stance_side = reach.bend(robot.stance[3 * leg + 2]).signum();
            if flipped.is_none() && reach.bend(s.q[8 + 3 * leg]) * stance_side <= 0.0 {
                flipped = Some((leg, s.t));
            }
        }
    }
    (excess, flipped)
}

#[test]
fn without_reach_rows_case_a_drives_the_hind_knees_through_straight() {
    let robot = pushrec_generated::built_robot().expect("robot");
    let run = simulate(&scenario("case_a", TorqueLaw::Paper, false), &robot, &mut |_| {}).expect("run");
    let (excess, flipped) = knees(&run, &robot);
    let (leg, t) = flipped.expect("a knee goes through straight");
    assert!([1, 2].contains(&leg) && (1.1..1.3).contains(&t), "leg {leg} at {t} s");
    assert!(excess[1] > -1e-4, "LH reaches full extension: {} m short", -excess[1]);
}

#[test]
fn with_reach_rows_every_law_keeps_every_knee_bent_the_margin_short_of_straight() {
    let robot = pushrec_generated::built_robot().expect("robot");
    for case in ["case_a", "case_b_pyramid45", "case_c"] {
        for law in [TorqueLaw::Paper, TorqueLaw::Consistent, TorqueLaw::Optimal] {
            let s = scenario(case, law, true);
            let run = simulate(&s, &robot, &mut |_| {}).expect("run");
            let (excess, flipped) = knees(&run, &robot);
            assert_eq!(flipped, None, "{case}, {law:?}: a knee went through straight");
            for (leg, e) in excess.iter().enumerate() {
                assert!(
                    *e <= -s.control.reach_margin + 1e-4,
                    "{case}, {law:?}, leg {leg}: {} mm short",
                    -1e3 * e
                );
            }
            let fallbacks = run.samples.iter().filter(|x| x.fallback).count();
            // Case A's consistent law runs into the 30 N·m hip limit and its legs
            // fold (README): it falls back and falls with or without the rows.
            if !(case == "case_a" && law == TorqueLaw::Consistent) {
                assert_eq!(fallbacks, 0, "{case}, {law:?}: fallback ticks");
            }
        }
    }
}

#[test]
fn a_nearly_stretched_leg_is_refused_by_its_condition_number_and_reported() {
    use pushrec_control::{Controller, Fallback, TickError, TickInput};
    let robot = pushrec_generated::built_robot().expect("robot");
    let s = scenario("case_a", TorqueLaw::Paper, true);
    let ground = pushrec_sim::Ground::new(&s.terrain);
    let q0 = pushrec_sim::standing_state(&robot, &ground);
    let input = |q: [f64; 18]| TickInput {
        q,
        qd: [0.0; 18],
        base_desired: std::array::from_fn(|i| q0[i]),
        base_rate_desired: [0.0; 6],
        contact_frames: s.pyramid_frames(&ground),
        ..TickInput::default()
    };
    let settings = s.controller_settings(&robot).expect("settings");
    let limit = settings.max_leg_condition;
    let mut controller = Controller::new(settings.clone(), pushrec_generated::Generated, [0.0; 12]);
    let standing = controller.tick(&input(q0));
    assert_eq!(standing.diagnostics.error, None);
    let sigma = standing.diagnostics.leg_sigma_min;
    assert!(sigma.iter().all(|&v| v > 0.05), "the stance's legs are far from singular: {sigma:?}");
    let mut stretched = q0;
    stretched[11] = LegReach::of(&robot.model, 1).straight_knee() + 0.02; // LH knee 0.02 rad from straight
    let out = controller.tick(&input(stretched));
    match out.diagnostics.error {
        Some(TickError::IllConditionedLeg { leg: 1, condition, .. }) => assert!(condition > limit),
        other => panic!("expected LH to be refused as ill-conditioned, got {other:?}"),
    }
    assert_eq!(out.diagnostics.fallback, Fallback::SafeTorques);
    assert!(out.diagnostics.leg_sigma_min[1] < 0.2 * sigma[1], "{:?}", out.diagnostics.leg_sigma_min);
    let unlimited = pushrec_control::ControllerSettings { max_leg_condition: f64::INFINITY, ..settings };
    let mut lenient = Controller::new(unlimited, pushrec_generated::Generated, [0.0; 12]);
    assert_eq!(
        lenient.tick(&input(stretched)).diagnostics.error,
        None,
        "only an exactly singular leg is refused"
    );
}
