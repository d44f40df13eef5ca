//! `exact_quarter_turns` in robot.toml: URDF angles printed short of π/2 and
//! π are read as exact quarter turns, and only with the key.

use pushrec_codegen::Robot;
use std::path::Path;

const TOML: &str = include_str!("../../robots/starleth18/robot.toml");
const URDF: &str = include_str!("../../robots/starleth18/starleth18.urdf");

/// The paper robot with its left knees' frames turned by π about x, written
/// as exporters print it, and its shanks' inertia frames by π/2 about x.
fn turned_urdf() -> String {
    let knee = r#"<origin xyz="0 0 -0.2" rpy="0 0 0"/><axis xyz="0 1 0"/>"#;
    let turned = r#"<origin xyz="0 0 -0.2" rpy="3.14159265359 0 0"/><axis xyz="0 -1 0"/>"#;
    assert_eq!(URDF.matches(knee).count(), 4, "the four knees' origins");
    URDF.replacen(knee, turned, 2).replace(
        r#"<origin xyz="0 0 -0.08" rpy="0 0 0"/>"#,
        r#"<origin xyz="0 0 -0.08" rpy="1.57079632679 0 0"/>"#,
    )
}

fn knee_rotation(robot: &Robot, leg: &str) -> [[f64; 3]; 3] {
    let name = format!("{leg}_KFE");
    robot.model.bodies.iter().find(|b| b.joint_name == name).expect("a knee").placement.rotation
}

fn shank_inertia(robot: &Robot, leg: &str) -> [[f64; 3]; 3] {
    let name = format!("{leg}_KFE");
    robot.model.bodies.iter().find(|b| b.joint_name == name).expect("a knee").mass.inertia
}

fn load(toml: &str) -> Robot {
    Robot::from_texts(toml, Path::new("robot.toml"), &turned_urdf(), Path::new("robot.urdf")).expect("loads")
}

#[test]
#[allow(clippy::approx_constant)] // π as the URDF prints it
fn the_urdf_as_written_by_default() {
    let robot = load(TOML);
    let r = knee_rotation(&robot, "LF");
    assert_eq!(r[1][1], 3.14159265359f64.cos());
    assert!(r[1][2] != 0.0 && r[1][2].abs() < 1e-11, "sin of the printed π: {}", r[1][2]);
    let i_yz = shank_inertia(&robot, "RH")[1][2];
    assert!(i_yz != 0.0 && i_yz.abs() < 1e-13, "the inertia turned by the printed π/2: {i_yz}");
}

#[test]
fn with_the_key_quarter_turns_are_exact_and_the_model_moves_below_the_printed_digits() {
    let exact = load(&format!("exact_quarter_turns = true\n{TOML}"));
    let as_written = load(TOML);
    assert_eq!(knee_rotation(&exact, "LF"), [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]]);
    assert_eq!(knee_rotation(&exact, "RF"), knee_rotation(&as_written, "RF"), "unturned knees alike");
    for (a, b) in exact.model.bodies.iter().zip(&as_written.model.bodies) {
        let (ra, rb) = (a.placement.rotation, b.placement.rotation);
        let moved = (0..9).map(|k| (ra[k / 3][k % 3] - rb[k / 3][k % 3]).abs()).fold(0.0, f64::max);
        assert!(moved < 1e-11, "{}: rotation moved by {moved}", a.joint_name);
        let (ia, ib) = (a.mass.inertia, b.mass.inertia);
        let moved = (0..9).map(|k| (ia[k / 3][k % 3] - ib[k / 3][k % 3]).abs()).fold(0.0, f64::max);
        assert!(moved < 1e-13, "{}: inertia moved by {moved}", a.joint_name);
    }
    assert_eq!(shank_inertia(&exact, "RH")[1][2], 0.0, "an exactly turned diagonal inertia");
}
