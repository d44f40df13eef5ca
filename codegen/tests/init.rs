//! `init` on the StarlETH-like URDF: the shipped legs and feet, a stance the
//! paper's leg geometry confirms, and clear refusals of URDFs it cannot use
//! (each case edits the URDF and checks the element the error names).

use pushrec_codegen::init::{init_robot, InitOptions, Knees, RobotInit};
use pushrec_codegen::load::RobotToml;
use pushrec_codegen::{Robot, RobotError};
use std::path::Path;

const TOML: &str = include_str!("../../robots/starleth18/robot.toml");
const URDF: &str = include_str!("../../robots/starleth18/starleth18.urdf");
/// Table I: thigh and shank lengths, m.
const THIGH: f64 = 0.2;
const SHANK: f64 = 0.22;

fn init(urdf: &str, height: Option<f64>, knees: Option<Knees>) -> Result<RobotInit, RobotError> {
    init_robot(urdf, Path::new("robot.urdf"), &InitOptions { height, knees })
}

fn refused(urdf: &str, height: Option<f64>, knees: Option<Knees>, element: &str, problem: &str) {
    let err = init(urdf, height, knees).expect_err("must be refused");
    assert_eq!(err.file, Path::new("robot.urdf"), "{err}");
    assert!(err.element.contains(element), "element of: {err}");
    assert!(err.problem.contains(problem), "problem of: {err}");
}

#[test]
fn finds_the_shipped_legs_joints_and_feet_in_cycle_order() {
    let shipped: RobotToml = toml::from_str(TOML).expect("shipped robot.toml parses");
    let found = init(URDF, None, None).expect("init");
    for (leg, ship) in found.legs.iter().zip(&shipped.legs) {
        assert_eq!(leg.name, ship.name);
        assert_eq!(leg.joints.to_vec(), ship.joints);
        assert_eq!(leg.foot, ship.foot);
    }
    assert!((found.mass - 50.0).abs() < 1e-12);
}

#[test]
fn default_stance_bends_the_knees_90_degrees_with_the_feet_under_the_hips() {
    let found = init(URDF, None, None).expect("init");
    let h = THIGH.hypot(SHANK);
    assert!((found.height - h).abs() < 1e-4, "height {} against {h}", found.height);
    assert_eq!(found.knees, Knees::Inward);
    for leg in &found.legs {
        let [haa, hfe, kfe] = leg.stance.angles;
        assert_eq!(haa, 0.0);
        // Rotations about +y: the foot lies l1·sin(HFE) + l2·sin(HFE+KFE) behind the hip
        // and l1·cos(HFE) + l2·cos(HFE+KFE) below it.
        let behind = THIGH * hfe.sin() + SHANK * (hfe + kfe).sin();
        let below = THIGH * hfe.cos() + SHANK * (hfe + kfe).cos();
        assert!(behind.abs() < 1e-9, "{}: foot {behind} m off the hip", leg.name);
        assert!((below - found.height).abs() < 1e-9, "{}: foot {below} m below the hip", leg.name);
        assert!((kfe.abs() - std::f64::consts::FRAC_PI_2).abs() < 1e-3, "{}: knee {kfe}", leg.name);
        let front = leg.name.ends_with('F');
        assert_eq!(hfe > 0.0, front, "{}: inward puts front knees behind the hips", leg.name);
    }
}

#[test]
fn at_the_shipped_height_it_finds_the_shipped_stance() {
    let shipped: RobotToml = toml::from_str(TOML).expect("shipped robot.toml parses");
    let found = init(URDF, Some(0.3735), None).expect("init");
    for (leg, ship) in found.legs.iter().zip(&shipped.legs) {
        let want = ship.stance.expect("shipped stance");
        for (got, want) in leg.stance.angles.iter().zip(want) {
            assert!((got - want).abs() < 5e-4, "{}: {:?} against {want:?}", leg.name, leg.stance.angles);
        }
    }
}

#[test]
fn the_written_robot_toml_loads_with_its_stance() {
    let found = init(URDF, None, Some(Knees::Outward)).expect("init");
    let text = found.robot_toml("starleth18.urdf");
    let robot =
        Robot::from_texts(&text, Path::new("robot.toml"), URDF, Path::new("starleth18.urdf")).expect("loads");
    for (l, leg) in found.legs.iter().enumerate() {
        for j in 0..3 {
            assert!((robot.stance[3 * l + j] - leg.stance.angles[j]).abs() < 1e-6);
        }
    }
    assert!(found.legs[0].stance.angles[1] < 0.0, "outward: the front knee in front of the hip");
}

#[test]
fn one_sided_knee_limits_choose_the_knee_direction() {
    let urdf = URDF.replace(r#"lower="-2.6" upper="2.6""#, r#"lower="-2.6" upper="-0.2""#);
    let found = init(&urdf, None, None).expect("init");
    assert_eq!(found.knees, Knees::Backward, "{}", found.knees_reason);
    assert!(found.knees_reason.contains("only"), "{}", found.knees_reason);
    refused(&urdf, None, Some(Knees::Inward), "joint 'LH_KFE'", "outside its limits");
}

#[test]
fn a_leg_of_two_joints_is_refused() {
    let urdf =
        URDF.replacen(r#"<joint name="LH_KFE" type="revolute">"#, r#"<joint name="LH_KFE" type="fixed">"#, 1);
    refused(&urdf, None, None, "joint 'LH_HAA'", "2 moving joints (LH_HAA, LH_HFE)");
}

#[test]
fn a_fifth_chain_is_refused() {
    let tail = r#"<joint name="TAIL" type="revolute"><parent link="base"/><child link="TAIL_LINK"/>
        <origin xyz="-0.3 0 0"/><axis xyz="0 1 0"/></joint><link name="TAIL_LINK"/></robot>"#;
    let urdf = URDF.replacen("</robot>", tail, 1);
    refused(&urdf, None, None, "link 'base'", "5 chains of moving joints start from it");
}

#[test]
fn a_prismatic_joint_is_refused() {
    let urdf = URDF.replacen(
        r#"<joint name="RF_KFE" type="revolute">"#,
        r#"<joint name="RF_KFE" type="prismatic">"#,
        1,
    );
    refused(&urdf, None, None, "joint 'RF_KFE'", "prismatic");
}

#[test]
fn a_height_the_legs_cannot_reach_is_refused() {
    refused(URDF, Some(0.45), None, "joint 'LF_KFE'", "reach base heights 0.0755 to 0.4136 m");
    refused(URDF, Some(-0.3), None, "--height", "positive");
}

#[test]
fn two_legs_at_one_corner_are_refused() {
    let urdf = URDF.replacen(r#"<origin xyz="0.25 -0.185 0""#, r#"<origin xyz="0.25 0.3 0""#, 1);
    refused(&urdf, None, None, "joint 'RF_HFE'", "both on the LF");
}

#[test]
fn a_hip_roll_about_z_is_refused() {
    let urdf = URDF.replacen(
        r#"<origin xyz="0.25 0.185 0" rpy="0 0 0"/><axis xyz="1 0 0"/>"#,
        r#"<origin xyz="0.25 0.185 0" rpy="0 0 0"/><axis xyz="0 0 1"/>"#,
        1,
    );
    refused(&urdf, None, None, "joint 'LF_HAA'", "hip roll (HAA) about x");
}

#[test]
fn a_leg_without_a_foot_link_is_refused() {
    let urdf = URDF
        .replacen(
            r#"<joint name="LF_FOOT_JOINT" type="fixed">"#,
            r#"<joint name="LF_FOOT_JOINT" type="fixed" >"#,
            1,
        )
        .replacen(
            r#"<parent link="LF_SHANK"/><child link="LF_FOOT"/>"#,
            r#"<parent link="base"/><child link="LF_FOOT"/>"#,
            1,
        );
    refused(&urdf, None, None, "link 'LF_SHANK'", "no link fixed to it");
}

#[test]
fn a_bent_zero_pose_chooses_the_knee_direction() {
    // Feet 0.1 m ahead of the front knees and behind the hind ones, as ANYmal B's zero pose:
    // the knees sit behind (front) and ahead of (hind) the hip–foot lines, so inward;
    // the other way round, outward.
    let bent = |front: &str, hind: &str| {
        let mut urdf = URDF.to_string();
        for (leg, x) in [("LF", front), ("LH", hind), ("RH", hind), ("RF", front)] {
            let joint = format!(r#"<joint name="{leg}_FOOT_JOINT" type="fixed">"#);
            let at = urdf.find(&joint).expect("foot joint");
            let straight = r#"<origin xyz="0 0 -0.22""#;
            let origin = at + urdf[at..].find(straight).expect("origin");
            urdf.replace_range(origin..origin + straight.len(), &format!(r#"<origin xyz="{x} 0 -0.22""#));
        }
        urdf
    };
    for (front, hind, knees) in [("0.1", "-0.1", Knees::Inward), ("-0.1", "0.1", Knees::Outward)] {
        let found = init(&bent(front, hind), None, None).expect("init");
        assert_eq!(found.knees, knees, "{}", found.knees_reason);
        assert!(found.knees_reason.contains("zero pose"), "{}", found.knees_reason);
    }
}

#[test]
fn angles_printed_short_of_a_quarter_turn_get_a_commented_exact_quarter_turns_line() {
    assert_eq!(init(URDF, None, None).expect("init").inexact_quarter_turns, 0);
    let exact = r#"<origin xyz="0 0 -0.08" rpy="0 0 0"/>"#;
    assert_eq!(URDF.matches(exact).count(), 4, "the four shanks' inertials");
    let printed = URDF.replace(exact, r#"<origin xyz="0 0 -0.08" rpy="1.57079632679 0 0"/>"#);
    let found = init(&printed, None, None).expect("init");
    assert_eq!(found.inexact_quarter_turns, 4);
    let text = found.robot_toml("robot.urdf");
    assert!(text.contains("\n# exact_quarter_turns = true\n"), "{text}");
    let on = text.replace("# exact_quarter_turns = true", "exact_quarter_turns = true");
    let config: RobotToml = toml::from_str(&on).expect("uncommented, it parses");
    assert!(config.exact_quarter_turns);
    assert!(found.summary().contains("angles printed short of a quarter turn: 4"));
}
