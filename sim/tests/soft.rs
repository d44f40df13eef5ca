//! Soft ground: unilateral normal spring-dampers, tangential directions held.

use nalgebra::Vector3;
use pushrec_generated::built_robot;
use pushrec_generated::{Generated, Kernels, FLAT_GROUND};
use pushrec_sim::Ground;
use pushrec_sim::{holding_torques, standing_state, static_share, ContactModel, Simulator};
use pushrec_sim::{SimSettings, Terrain, TerrainKind};

fn soft() -> Ground {
    Ground::new(&Terrain {
        kind: TerrainKind::Soft,
        incline_deg: 0.0,
        mu: 0.8,
        stiffness: 1e5,
        damping: 50.0,
    })
}

fn settings() -> SimSettings {
    SimSettings { substeps: 10, ..SimSettings::default() }
}

#[test]
fn soft_standing_is_precompressed_by_the_static_share() {
    let robot = built_robot().unwrap();
    let ground = soft();
    let q0 = standing_state(&robot, &ground);
    let rigid = standing_state(&robot, &Ground { kind: TerrainKind::Flat, ..soft() });
    let share = static_share(&robot);
    assert!((rigid[2] - q0[2] - share / 1e5).abs() < 1e-12, "sink {}", rigid[2] - q0[2]);
    let mut sim = Simulator::new(&robot, ground, &settings(), None, q0, [0.0; 18]).unwrap();
    assert_eq!(sim.contact_model(), ContactModel::Soft);
    let (tau, split) = holding_torques(&q0, &FLAT_GROUND).unwrap();
    for _ in 0..1000 {
        let report = sim.step(&tau, 1e-3).unwrap();
        assert!(!report.lift_off.iter().chain(&report.slip).any(|&v| v));
    }
    let forces = sim.contact_forces();
    let moved = (0..18).map(|i| (sim.q()[i] - q0[i]).abs()).fold(0.0, f64::max);
    println!(
        "soft, 1 s: |Δq| = {moved:.2e}, normal forces {:?}, share {share}, split {split:?}",
        forces.map(|f| f[2])
    );
    for (f, s) in forces.iter().zip(&split) {
        assert!((f[2] - share).abs() < 1e-6 * share, "spring force {} vs share {share}", f[2]);
        assert!((f[2] - s[2]).abs() < 1e-6 * share);
    }
    let total: f64 = forces.iter().map(|f| f[2]).sum();
    assert!((total - robot.model.total_mass() * 9.81).abs() < 1e-6);
    assert!(moved < 1e-8, "the robot moved {moved}");
}

#[test]
fn spring_force_is_stiffness_times_depth_minus_damping() {
    let robot = built_robot().unwrap();
    let ground = soft();
    let q0 = standing_state(&robot, &ground);
    // Start 0.5 mm higher (springs less compressed) and moving down at 1 cm/s.
    let (mut q, mut qd) = (q0, [0.0; 18]);
    q[2] += 0.0005;
    qd[2] = -0.01;
    let sim = Simulator::new(&robot, ground.clone(), &settings(), None, q, qd).unwrap();
    let (tau, _) = holding_torques(&q0, &FLAT_GROUND).unwrap();
    let e = sim.evaluate(&tau).unwrap();
    let (mut feet, mut jac) = ([[0.0; 3]; 4], [[0.0; 18]; 12]);
    Generated.feet(&q, &FLAT_GROUND, &mut feet);
    Generated.foot_jacobian(&q, &FLAT_GROUND, &mut jac);
    for l in 0..4 {
        let depth = -ground.height(&Vector3::from(feet[l]));
        let speed: f64 = (0..18).map(|i| jac[3 * l + 2][i] * qd[i]).sum();
        let expected = 1e5 * depth - 50.0 * speed;
        assert!(expected > 0.0 && depth < 1.3e-3);
        assert!((e.forces[l][2] - expected).abs() < 1e-9, "foot {l}: {} vs {expected}", e.forces[l][2]);
    }
    // 2 mm up: every spring is slack and pulls nothing.
    q[2] += 0.0015;
    let sim = Simulator::new(&robot, ground, &settings(), None, q, qd).unwrap();
    assert!(sim.evaluate(&tau).unwrap().forces.iter().all(|f| f[2] == 0.0));
}

#[test]
fn soft_vertical_bounce_has_the_spring_frequency() {
    // Feet held tangentially, joints locked by stiff PD: the robot is a mass
    // on four springs of K each, f = sqrt(4K/m)/2π (damping off).
    let robot = built_robot().unwrap();
    let ground = Ground { damping: 0.0, ..soft() };
    let q0 = standing_state(&robot, &ground);
    let mut start = q0;
    start[2] += 0.001;
    let one = SimSettings { substeps: 1, ..settings() };
    let mut sim = Simulator::new(&robot, ground, &one, None, start, [0.0; 18]).unwrap();
    let (hold, _) = holding_torques(&q0, &FLAT_GROUND).unwrap();
    let (mut crossings, mut last_z, dt) = (Vec::new(), start[2] - q0[2], 1e-4);
    for k in 0..4000 {
        let (q, qd) = (*sim.q(), *sim.qd());
        let tau: [f64; 12] =
            std::array::from_fn(|i| hold[i] - 5e3 * (q[6 + i] - q0[6 + i]) - 50.0 * qd[6 + i]);
        sim.step(&tau, dt).unwrap();
        let z = sim.q()[2] - q0[2];
        if last_z > 0.0 && z <= 0.0 {
            crossings.push(k as f64 * dt);
        }
        last_z = z;
    }
    let period = (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64;
    let expected = 2.0 * std::f64::consts::PI / (4.0 * 1e5 / robot.model.total_mass()).sqrt();
    println!("bounce period {period:.5} s, mass-on-springs {expected:.5} s");
    assert!((period / expected - 1.0).abs() < 0.1, "period {period} vs {expected}");
}

#[test]
fn soft_feet_can_leave_the_ground() {
    let robot = built_robot().unwrap();
    let ground = soft();
    let q0 = standing_state(&robot, &ground);
    let mut sim = Simulator::new(&robot, ground, &settings(), None, q0, [0.0; 18]).unwrap();
    let (hold, _) = holding_torques(&q0, &FLAT_GROUND).unwrap();
    // Reversed holding torques pull the feet up off the springs.
    let mut lifted = [false; 4];
    for _ in 0..30 {
        let report = sim.step(&hold.map(|t| -t), 1e-3).unwrap();
        (0..4).for_each(|l| lifted[l] |= report.lift_off[l]);
    }
    assert_eq!(lifted, [true; 4]);
    assert!(sim.contact_forces().iter().all(|f| f[2] == 0.0), "{:?}", sim.contact_forces());
    assert!(sim.feet().iter().all(|f| f[2] > 0.0), "feet {:?}", sim.feet());
    // The tangential directions stay held.
    for (f, a) in sim.feet().iter().zip(sim.anchors()) {
        assert!((f[0] - a[0]).abs() < 1e-6 && (f[1] - a[1]).abs() < 1e-6);
    }
}
