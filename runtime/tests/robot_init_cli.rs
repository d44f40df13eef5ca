//! `pushrec robot init`: writes a robot.toml that loads with the shipped legs,
//! keeps an existing one unless told, copies the URDF when asked, and refuses
//! a URDF it cannot use with exit code 1 and the joint named.

use pushrec_codegen::Robot;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const URDF: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../robots/starleth18/starleth18.urdf");
const SHIPPED: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../robots/starleth18/robot.toml");

fn init(urdf: &Path, out: &Path, extra: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_pushrec"))
        .args(["robot", "init"])
        .arg(urdf)
        .arg("--out")
        .arg(out)
        .args(extra)
        .output()
        .expect("pushrec runs")
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pushrec-init-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

#[test]
fn writes_a_robot_toml_with_the_shipped_legs_that_loads() {
    let dir = temp_dir("write");
    let out = init(Path::new(URDF), &dir, &[]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let printed = String::from_utf8_lossy(&out.stdout);
    assert!(printed.contains("knees: inward") && printed.contains("height: 0.2973 m"), "{printed}");
    let robot = Robot::load(&dir.join("robot.toml")).expect("the written robot.toml loads");
    let shipped = Robot::load(Path::new(SHIPPED)).expect("shipped loads");
    for (a, b) in robot.model.legs.iter().zip(&shipped.model.legs) {
        assert_eq!((&a.name, &a.joints), (&b.name, &b.joints));
    }
    let feet = |r: &Robot| r.model.feet.iter().map(|f| f.name.clone()).collect::<Vec<_>>();
    assert_eq!(feet(&robot), feet(&shipped));

    let again = init(Path::new(URDF), &dir, &[]);
    assert_eq!(again.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&again.stderr).contains("--force"));
    assert!(init(Path::new(URDF), &dir, &["--force", "--height", "0.35"]).status.success());
    // Feet under the hips at 0.35 m: the thigh leans by the angle at the hip of the
    // triangle of thigh (0.2 m), shank (0.22 m) and hip–foot distance (0.35 m).
    let (thigh, shank, h) = (0.2f64, 0.22f64, 0.35f64);
    let hfe = ((thigh * thigh + h * h - shank * shank) / (2.0 * thigh * h)).acos();
    let stance = Robot::load(&dir.join("robot.toml")).expect("loads").stance;
    assert!((stance[1] - hfe).abs() < 1e-5, "LF_HFE {} against {hfe}", stance[1]);
}

#[test]
fn copies_the_urdf_beside_robot_toml_when_asked() {
    let dir = temp_dir("copy");
    let out = init(Path::new(URDF), &dir, &["--copy-urdf"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = std::fs::read_to_string(dir.join("robot.toml")).expect("written");
    assert!(text.contains("urdf = \"starleth18.urdf\""), "{text}");
    assert_eq!(std::fs::read(dir.join("starleth18.urdf")).ok(), std::fs::read(URDF).ok());
}

#[test]
fn refuses_a_leg_of_two_joints_naming_it() {
    let dir = temp_dir("refuse");
    let urdf = std::fs::read_to_string(URDF).expect("urdf").replacen(
        r#"<joint name="RH_KFE" type="revolute">"#,
        r#"<joint name="RH_KFE" type="fixed">"#,
        1,
    );
    let path = dir.join("two_joint_leg.urdf");
    std::fs::write(&path, urdf).expect("write");
    let out = init(&path, &dir, &[]);
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("joint 'RH_HAA'") && stderr.contains("2 moving joints"), "{stderr}");
    assert!(!dir.join("robot.toml").exists());
}
