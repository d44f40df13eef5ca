//! The foot radius of robot.toml and of the URDF's foot collision sphere:
//! a leg's own value wins over the robot's, which wins over the URDF's; a
//! sphere off the foot frame is not taken; no radius anywhere is a point foot.

use pushrec_codegen::{Robot, RobotError};
use std::path::Path;

const TOML: &str = include_str!("../../robots/starleth18/robot.toml");
const URDF: &str = include_str!("../../robots/starleth18/starleth18.urdf");

fn load(toml: &str, urdf: &str) -> Result<Robot, RobotError> {
    Robot::from_texts(toml, Path::new("robot.toml"), urdf, Path::new("robot.urdf"))
}

/// The URDF with a collision sphere of `radius` at `xyz` on every foot link.
fn with_foot_spheres(radius: f64, xyz: &str) -> String {
    let mut urdf = URDF.to_string();
    for leg in ["LF", "LH", "RH", "RF"] {
        urdf = urdf.replacen(
            &format!(r#"<link name="{leg}_FOOT"/>"#),
            &format!(
                r#"<link name="{leg}_FOOT"><collision><origin xyz="{xyz}"/><geometry><sphere radius="{radius}"/></geometry></collision></link>"#
            ),
            1,
        );
    }
    urdf
}

/// robot.toml with `line` added after the `foot = "<leg>_FOOT"` line of `leg`.
fn toml_with_leg_line(leg: &str, line: &str) -> String {
    TOML.replacen(&format!("foot = \"{leg}_FOOT\"\n"), &format!("foot = \"{leg}_FOOT\"\n{line}\n"), 1)
}

#[test]
fn without_any_radius_the_feet_are_points() {
    assert_eq!(load(TOML, URDF).expect("loads").foot_radius(), [0.0; 4]);
}

#[test]
fn the_urdf_sphere_centred_on_the_foot_frame_gives_the_radius() {
    let robot = load(TOML, &with_foot_spheres(0.02175, "0 0 0")).expect("loads");
    assert_eq!(robot.foot_radius(), [0.02175; 4]);
}

#[test]
fn a_sphere_off_the_foot_frame_is_not_taken() {
    let robot = load(TOML, &with_foot_spheres(0.031, "0 0 0.02325")).expect("loads");
    assert_eq!(robot.foot_radius(), [0.0; 4]);
}

#[test]
fn robot_toml_wins_over_the_urdf_and_a_leg_over_the_robot() {
    let toml = format!("foot_radius = 0.01\n{}", toml_with_leg_line("RH", "foot_radius = 0.03"));
    let robot = load(&toml, &with_foot_spheres(0.02, "0 0 0")).expect("loads");
    assert_eq!(robot.foot_radius(), [0.01, 0.01, 0.03, 0.01]);
}

#[test]
fn a_negative_or_huge_radius_is_refused_naming_the_leg() {
    for bad in ["-0.01", "0.5", "nan"] {
        let toml = toml_with_leg_line("LH", &format!("foot_radius = {bad}"));
        let err = load(&toml, URDF).expect_err("must be refused");
        assert_eq!(err.file, Path::new("robot.toml"), "{err}");
        assert!(err.element.contains("legs[1]"), "{err}");
        assert!(err.problem.contains("foot_radius"), "{err}");
    }
}

#[test]
fn a_non_positive_urdf_sphere_is_refused() {
    let err = load(TOML, &with_foot_spheres(0.0, "0 0 0")).expect_err("must be refused");
    assert_eq!(err.file, Path::new("robot.urdf"), "{err}");
    assert!(err.problem.contains("radius"), "{err}");
}
