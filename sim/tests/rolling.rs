//! Held feet are held at their contact points: for the built robot's own foot
//! radius (a ball rolls, a point foot stays put), the shank's material point
//! at the contact point has zero velocity (finite differences of that
//! body-fixed point, independent of the contact Jacobian), on rigid ground and
//! (tangentially) on soft ground, and the contact point stays on the plane.
//!
//! `verify/check_kernels.py` runs this test for every robot with ball feet
//! right after building it (HyQ's 0.02175 m feet come from its URDF).

use nalgebra::Vector3;
use pushrec_codegen::algo::{forward_kinematics, point_position};
use pushrec_codegen::linalg::Vec3;
use pushrec_codegen::Robot;
use pushrec_generated::{built_robot, Generated, Kernels};
use pushrec_sim::{holding_torques, standing_state, ContactModel, Ground, SimSettings, Simulator};
use pushrec_sim::{Terrain, TerrainKind};

fn noise(seed: &mut u64) -> f64 {
    *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    ((*seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
}

/// Velocities (world, m/s) of each foot's ball centre and of the material point
/// of its body that is at its contact point now, by central differences of
/// those body-fixed points along q̇.
fn point_velocities(robot: &Robot, sim: &Simulator) -> [(Vector3<f64>, Vector3<f64>); 4] {
    let (q, qd) = (sim.q(), sim.qd());
    let h = 1e-7;
    let shifted = |s: f64| -> [f64; 18] { std::array::from_fn(|i| q[i] + s * qd[i]) };
    let (kin, kp, km) = (
        forward_kinematics(&robot.model, q),
        forward_kinematics(&robot.model, &shifted(h)),
        forward_kinematics(&robot.model, &shifted(-h)),
    );
    let contact = sim.feet();
    std::array::from_fn(|l| {
        let foot = &robot.model.feet[l];
        let pose = &kin.world[foot.body];
        let local = pose.rotation.tr_mul_vec(&Vec3(contact[l]).sub(&pose.translation)).0;
        let velocity = |point: [f64; 3]| {
            let (p, m) = (point_position(&kp, foot.body, point).0, point_position(&km, foot.body, point).0);
            (Vector3::from(p) - Vector3::from(m)) / (2.0 * h)
        };
        (velocity(foot.point), velocity(local))
    })
}

/// What one run measured, m/s and m.
struct Measured {
    /// Largest speed of a material contact point (tangential only on soft ground).
    material: f64,
    /// Largest `|v_centre − v_material| = r |ω × n|`: how fast the contact point
    /// of a ball held at its centre (not rolling) would slide.
    rolling: f64,
    /// Largest distance of a contact point from the plane (rigid ground).
    height: f64,
    /// Largest distance a contact point moved along the ground.
    travel: f64,
}

/// Runs 1 s of random torques about the holding torques on `kind` ground
/// (10° slope), checking every 50 ms.
fn run(kind: TerrainKind) -> Measured {
    let robot = built_robot().unwrap();
    let ground = Ground::new(&Terrain { kind, incline_deg: 10.0, mu: 0.8, stiffness: 1e5, damping: 50.0 });
    let q0 = standing_state(&robot, &ground);
    let mut sim =
        Simulator::new(&robot, ground.clone(), &SimSettings::default(), None, q0, [0.0; 18]).unwrap();
    let soft = sim.contact_model() == ContactModel::Soft;
    assert_eq!(soft, kind == TerrainKind::Soft);
    let (hold, _) = holding_torques(&q0, &ground.normals()).unwrap();
    let start = sim.feet();
    let n = ground.normal();
    let tangential = |v: Vector3<f64>| v - n * n.dot(&v);
    let mut m = Measured { material: 0.0, rolling: 0.0, height: 0.0, travel: 0.0 };
    let mut seed = 3;
    for step in 1..=1000 {
        let tau: [f64; 12] =
            std::array::from_fn(|i| hold[i] + 8.0 * noise(&mut seed) - 1.0 * sim.qd()[6 + i]);
        sim.step(&tau, 1e-3).unwrap();
        if step % 50 == 0 {
            for (centre, material) in point_velocities(&robot, &sim) {
                m.material = m.material.max(if soft { tangential(material) } else { material }.norm());
                m.rolling = m.rolling.max((centre - material).norm());
            }
            if !soft {
                m.height = sim
                    .feet()
                    .iter()
                    .map(|p| ground.height(&Vector3::from(*p)).abs())
                    .fold(m.height, f64::max);
            }
        }
    }
    let now = sim.feet();
    m.travel = (0..4)
        .map(|l| tangential(Vector3::from(now[l]) - Vector3::from(start[l])).norm())
        .fold(0.0, f64::max);
    m
}

#[test]
fn held_feet_hold_the_material_contact_point_on_rigid_ground() {
    let radius = built_robot().unwrap().foot_radius();
    let m = run(TerrainKind::Incline);
    println!(
        "rigid, foot radius {radius:?} m: material contact point speed ≤ {:.3e} m/s (a ball held at its centre: {:.3e}), contact height ≤ {:.3e} m, contact points rolled {:.3e} m",
        m.material, m.rolling, m.height, m.travel
    );
    // Baumgarte (20 Hz) leaves µm/s-level residuals under these random torques.
    assert!(m.material < 1e-5, "a held foot's material contact point moves at {} m/s", m.material);
    assert!(m.height < 1e-8, "a contact point left the plane by {} m", m.height);
    if radius.iter().any(|&r| r > 0.0) {
        assert!(m.material < 1e-2 * m.rolling, "the balls do not roll: {} vs {} m/s", m.material, m.rolling);
        assert!(m.travel > 1e-5, "the random torques should roll the balls ({} m)", m.travel);
    }
}

#[test]
fn soft_ground_holds_the_material_contact_point_tangentially() {
    let radius = built_robot().unwrap().foot_radius();
    let m = run(TerrainKind::Soft);
    println!(
        "soft: tangential material contact point speed ≤ {:.3e} m/s (a ball held at its centre: {:.3e}), contact points moved {:.3e} m along the ground",
        m.material, m.rolling, m.travel
    );
    assert!(m.material < 1e-4, "a soft-ground foot's material contact point slides at {} m/s", m.material);
    if radius.iter().any(|&r| r > 0.0) {
        assert!(m.material < 1e-2 * m.rolling, "the balls do not roll: {} vs {} m/s", m.material, m.rolling);
    }
}

/// The contact points the simulator reports are the generated kernels' ones
/// for its ground normal: the ball's lowest point.
#[test]
fn the_simulator_reports_contact_points_not_ball_centres() {
    let robot = built_robot().unwrap();
    let ground = Ground::new(&Terrain {
        kind: TerrainKind::Incline,
        incline_deg: 10.0,
        mu: 0.8,
        stiffness: 1e5,
        damping: 50.0,
    });
    let q0 = standing_state(&robot, &ground);
    let sim = Simulator::new(&robot, ground.clone(), &SimSettings::default(), None, q0, [0.0; 18]).unwrap();
    let kin = forward_kinematics(&robot.model, &q0);
    let feet = sim.feet();
    let mut generated = [[0.0; 3]; 4];
    Generated.feet(&q0, &ground.normals(), &mut generated);
    for (l, foot) in robot.model.feet.iter().enumerate() {
        let centre = Vector3::from(point_position(&kin, foot.body, foot.point).0);
        let expected = centre - ground.normal() * foot.radius;
        assert!((Vector3::from(feet[l]) - expected).norm() < 1e-12);
        assert_eq!(feet[l], generated[l]);
    }
}
