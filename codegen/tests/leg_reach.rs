//! The closed-form hip–foot distance `d(θ)` of `reach::LegReach` against the
//! forward kinematics at random full configurations (base pose, hip joints
//! and knee all random), its full extension against a dense scan of the knee,
//! and the bend of the margin against `d`.

use proptest::prelude::*;
use pushrec_codegen::reach::{hip_foot_distance, LegReach};
use pushrec_codegen::Robot;
use std::path::Path;

const TOML: &str = include_str!("../../robots/starleth18/robot.toml");
const URDF: &str = include_str!("../../robots/starleth18/starleth18.urdf");

fn robot() -> Robot {
    Robot::from_texts(TOML, Path::new("robot.toml"), URDF, Path::new("robot.urdf"))
        .expect("the paper's robot loads")
}

proptest! {
    #[test]
    fn the_distance_depends_on_the_knee_alone_and_matches_forward_kinematics(
        q in prop::array::uniform18(-3.0..3.0f64),
        leg in 0..4usize,
    ) {
        let robot = robot();
        let reach = LegReach::of(&robot.model, leg);
        let fk = hip_foot_distance(&robot.model, leg, &q);
        let closed_form = reach.distance(q[8 + 3 * leg]);
        prop_assert!((fk - closed_form).abs() < 1e-12, "FK {} against {}", fk, closed_form);
    }
}

#[test]
fn full_extension_is_the_longest_distance_and_the_paper_robot_is_420_mm_long() {
    let robot = robot();
    for leg in 0..4 {
        let reach = LegReach::of(&robot.model, leg);
        let scan =
            (0..=200_000).map(|k| -std::f64::consts::PI + k as f64 * std::f64::consts::TAU / 200_000.0);
        let longest = scan.map(|t| reach.distance(t)).fold(0.0, f64::max);
        assert!(
            (longest - reach.max_distance()).abs() < 1e-9,
            "leg {leg}: {longest} against {}",
            reach.max_distance()
        );
        assert!((reach.distance(reach.straight_knee()) - reach.max_distance()).abs() < 1e-12);
        // The URDF's thigh and shank are 0.21 m each (l1 + l2 = 420 mm), straight at θ = 0.
        assert!((reach.max_distance() - 0.42).abs() < 1e-9, "leg {leg}: reach {}", reach.max_distance());
        assert!(reach.straight_knee().abs() < 1e-9, "leg {leg}: straight at {}", reach.straight_knee());
    }
}

#[test]
fn the_margin_bend_puts_the_foot_the_margin_short_of_full_extension() {
    let robot = robot();
    for leg in 0..4 {
        let reach = LegReach::of(&robot.model, leg);
        for margin in [0.001, 0.005, 0.01, 0.05] {
            let bend = reach.bend_for_margin(margin);
            for side in [-1.0, 1.0] {
                let d = reach.distance(reach.straight_knee() + side * bend);
                assert!((reach.max_distance() - d - margin).abs() < 1e-12, "leg {leg}, margin {margin}: {d}");
            }
        }
        let stance = robot.stance[3 * leg + 2];
        assert_eq!(
            reach.bend_sign(stance),
            stance.signum(),
            "leg {leg}: the stance bends the knee to its own side"
        );
    }
}

/// The shortest hip–foot distance within a knee range against a fine scan of it.
#[test]
fn the_folded_distance_is_the_least_over_the_knee_range() {
    let robot = robot();
    for leg in 0..4 {
        let reach = LegReach::of(&robot.model, leg);
        for range in [Some([-2.5, -0.2]), Some([0.3, 2.9]), Some([-1.0, 1.0]), Some([-6.0, 6.0]), None] {
            let [lo, hi] = range.unwrap_or([-std::f64::consts::PI, std::f64::consts::PI]);
            let scan = (0..=200_000)
                .map(|k| reach.distance(lo + (hi - lo) * k as f64 / 200_000.0))
                .fold(f64::INFINITY, f64::min);
            let closed = reach.min_distance(range);
            assert!((closed - scan).abs() < 1e-9, "leg {leg} {range:?}: {closed} vs scan {scan}");
        }
    }
}
