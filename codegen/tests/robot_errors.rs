//! Unsupported robot descriptions are refused with an error that names the
//! file and the element; good ones load. Each case edits the StarlETH-like URDF.

use pushrec_codegen::{Robot, RobotError};
use std::path::Path;

const TOML: &str = include_str!("../../robots/starleth18/robot.toml");
const URDF: &str = include_str!("../../robots/starleth18/starleth18.urdf");

fn load(toml: &str, urdf: &str) -> Result<Robot, RobotError> {
    Robot::from_texts(toml, Path::new("robot.toml"), urdf, Path::new("robot.urdf"))
}

fn refused(toml: &str, urdf: &str, file: &str, element: &str, problem: &str) {
    let err = load(toml, urdf).expect_err("must be refused");
    assert_eq!(err.file, Path::new(file), "{err}");
    assert!(err.element.contains(element), "element of: {err}");
    assert!(err.problem.contains(problem), "problem of: {err}");
}

#[test]
fn the_robot_loads_with_the_papers_masses() {
    let robot = load(TOML, URDF).expect("loads");
    assert!((robot.model.total_mass() - 50.0).abs() < 1e-12);
    assert_eq!(robot.model.segments.len(), 9, "main body and eight leg links");
    assert_eq!(robot.torque_limits, [Some(30.0); 12]);
}

#[test]
fn prismatic_leg_joint_is_refused() {
    let urdf = URDF.replacen(
        r#"<joint name="LF_KFE" type="revolute">"#,
        r#"<joint name="LF_KFE" type="prismatic">"#,
        1,
    );
    refused(TOML, &urdf, "robot.urdf", "LF_KFE", "prismatic");
}

#[test]
fn floating_leg_joint_is_refused() {
    let urdf = URDF.replacen(
        r#"<joint name="RH_HFE" type="revolute">"#,
        r#"<joint name="RH_HFE" type="floating">"#,
        1,
    );
    refused(TOML, &urdf, "robot.urdf", "RH_HFE", "floating");
}

#[test]
fn missing_link_is_refused() {
    let urdf = URDF.replacen(r#"<child link="LH_SHANK"/>"#, r#"<child link="LH_SHIN"/>"#, 1);
    refused(TOML, &urdf, "robot.urdf", "LH_KFE", "LH_SHIN");
}

#[test]
fn loop_is_refused() {
    let urdf = URDF.replacen(
        r#"<parent link="base"/><child link="LF_HIP"/>"#,
        r#"<parent link="LF_FOOT"/><child link="LF_HIP"/>"#,
        1,
    );
    let err = load(TOML, &urdf).expect_err("loop");
    assert!(err.problem.contains("loop"), "{err}");
}

#[test]
fn leg_without_three_joints_is_refused() {
    let toml =
        TOML.replacen(r#"joints = ["LF_HAA", "LF_HFE", "LF_KFE"]"#, r#"joints = ["LF_HAA", "LF_HFE"]"#, 1);
    refused(&toml, URDF, "robot.toml", "legs[0]", "3 joints");
}

#[test]
fn wrong_number_of_legs_is_refused() {
    let cut = TOML.rfind("[[legs]]").expect("legs");
    refused(&TOML[..cut], URDF, "robot.toml", "legs", "4 [[legs]]");
}

#[test]
fn negative_mass_is_refused() {
    let urdf = URDF.replacen(r#"<mass value="0.5"/>"#, r#"<mass value="-0.5"/>"#, 1);
    refused(TOML, &urdf, "robot.urdf", "LF_SHANK", "negative mass");
}

#[test]
fn non_positive_definite_inertia_is_refused() {
    let urdf = URDF.replacen(r#"ixx="0.489666667""#, r#"ixx="-0.489666667""#, 1);
    refused(TOML, &urdf, "robot.urdf", "base", "positive semi-definite");
}

#[test]
fn triangle_inequality_is_checked() {
    let urdf = URDF.replacen(r#"izz="1.28966667""#, r#"izz="3.0""#, 1);
    refused(TOML, &urdf, "robot.urdf", "base", "triangle inequality");
}

#[test]
fn unknown_key_in_robot_toml_is_refused() {
    let toml = format!("mass_scale = 2.0\n{TOML}");
    refused(&toml, URDF, "robot.toml", "toml", "unknown field");
}

#[test]
fn foot_not_on_its_leg_is_refused() {
    let toml = TOML.replacen(r#"foot = "LF_FOOT""#, r#"foot = "RF_FOOT""#, 1);
    refused(&toml, URDF, "robot.toml", "legs[0]", "RF_FOOT");
}

#[test]
fn malformed_numbers_are_refused() {
    let urdf = URDF.replacen(r#"<mass value="2"/>"#, r#"<mass value="two"/>"#, 1);
    refused(TOML, &urdf, "robot.urdf", "LF_THIGH", "not a finite number");
}

#[test]
fn massless_dummy_with_singular_inertia_is_fine_once_folded() {
    // ANYmal-style: a dummy root link with a tiny singular inertia, the body hung below by a fixed joint.
    let urdf = URDF.replacen(
        r#"<robot name="starleth18">"#,
        r#"<robot name="starleth18">
  <link name="dummy"><inertial><mass value="1e-6"/><inertia ixx="1e-6" ixy="1e-6" ixz="1e-6" iyy="1e-6" iyz="1e-6" izz="1e-6"/></inertial></link>
  <joint name="dummy_to_base" type="fixed"><parent link="dummy"/><child link="base"/></joint>"#,
        1,
    );
    load(TOML, &urdf).expect("folded dummy is fine");
}

#[test]
fn a_zero_axis_is_refused_on_a_moving_joint_but_not_on_a_fixed_one() {
    let zero = |joint: &str| {
        let at = URDF.find(&format!(r#"<joint name="{joint}""#)).expect("joint");
        let end = at + URDF[at..].find("</joint>").expect("end");
        let edited = URDF[at..end].replace(r#"<axis xyz="0 1 0"/>"#, "") + r#"<axis xyz="0 0 0"/>"#;
        format!("{}{edited}{}", &URDF[..at], &URDF[end..])
    };
    refused(TOML, &zero("LF_KFE"), "robot.urdf", "LF_KFE", "zero length");
    assert!(load(TOML, &zero("LF_FOOT_JOINT")).is_ok(), "Go2 writes <axis xyz=\"0 0 0\"/> on fixed joints");
}
