//! Rigid ground, all feet held: statics, Baumgarte drift, force consistency,
//! determinism, and the violation bookkeeping.

use nalgebra::Vector3;
use pushrec_codegen::Robot;
use pushrec_generated::built_robot;
use pushrec_generated::{Generated, Kernels};
use pushrec_sim::Ground;
use pushrec_sim::{holding_torques, point_force, standing_state, SimError, Simulator};
use pushrec_sim::{OnViolation, Push, SimSettings, Terrain, TerrainKind};

fn noise(seed: &mut u64) -> f64 {
    *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    ((*seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
}

fn ground(kind: TerrainKind, incline_deg: f64, mu: f64) -> Ground {
    Ground::new(&Terrain { kind, incline_deg, mu, stiffness: 1e5, damping: 50.0 })
}

fn standing(robot: &Robot, ground: Ground, settings: &SimSettings, push: Option<Push>) -> Simulator {
    let q0 = standing_state(robot, &ground);
    Simulator::new(robot, ground, settings, push, q0, [0.0; 18]).unwrap()
}

fn max_drift(sim: &Simulator) -> f64 {
    let feet = sim.feet();
    (0..4).map(|l| (Vector3::from(feet[l]) - Vector3::from(sim.anchors()[l])).norm()).fold(0.0, f64::max)
}

#[test]
fn standing_feet_lie_on_the_ground() {
    let robot = built_robot().unwrap();
    for incline in [0.0, 10.0, -20.0] {
        let g = ground(TerrainKind::Incline, incline, 0.8);
        let q = standing_state(&robot, &g);
        let mut feet = [[0.0; 3]; 4];
        Generated.feet(&q, &g.normals(), &mut feet);
        for foot in feet {
            assert!(
                g.height(&Vector3::from(foot)).abs() < 1e-12,
                "incline {incline}: foot {foot:?} off the plane"
            );
        }
        assert_eq!((q[0], q[1], q[3], q[5]), (0.0, 0.0, 0.0, 0.0));
    }
}

#[test]
fn holding_torques_keep_the_robot_still() {
    let robot = built_robot().unwrap();
    for incline in [0.0, 10.0] {
        let mut sim =
            standing(&robot, ground(TerrainKind::Incline, incline, 0.8), &SimSettings::default(), None);
        let q0 = *sim.q();
        let (tau, _) = holding_torques(&q0, &sim.ground().normals()).unwrap();
        for _ in 0..1000 {
            let report = sim.step(&tau, 1e-3).unwrap();
            assert!(!report.lift_off.iter().chain(&report.slip).any(|&v| v));
        }
        let moved = (0..18).map(|i| (sim.q()[i] - q0[i]).abs()).fold(0.0, f64::max);
        let speed = sim.qd().iter().map(|v| v.abs()).fold(0.0, f64::max);
        println!(
            "incline {incline}°: |Δq| = {moved:.2e}, |q̇| = {speed:.2e}, drift = {:.2e} m",
            max_drift(&sim)
        );
        assert!(moved < 1e-9 && speed < 1e-8 && max_drift(&sim) < 1e-10);
        let forces = sim.contact_forces();
        let weight = robot.model.total_mass() * 9.81;
        let total: Vector3<f64> = forces.iter().map(|f| Vector3::from(*f)).sum();
        println!("  total contact force {total:?} vs weight {weight}");
        assert!((total - Vector3::new(0.0, 0.0, weight)).norm() < 1e-8);
    }
}

#[test]
fn baumgarte_keeps_feet_on_their_anchors_under_random_torques() {
    let robot = built_robot().unwrap();
    let mut sim = standing(&robot, ground(TerrainKind::Flat, 0.0, 0.8), &SimSettings::default(), None);
    let (hold, _) = holding_torques(sim.q(), &sim.ground().normals()).unwrap();
    let mut seed = 11;
    let mut worst: f64 = 0.0;
    for _ in 0..2000 {
        let tau: [f64; 12] =
            std::array::from_fn(|i| hold[i] + 5.0 * noise(&mut seed) - 2.0 * sim.qd()[6 + i]);
        sim.step(&tau, 1e-3).unwrap();
        worst = worst.max(max_drift(&sim));
    }
    let travel = (Vector3::new(sim.q()[0], sim.q()[1], sim.q()[2])
        - Vector3::from(standing_state(&robot, sim.ground())[..3].try_into().map(|a: [f64; 3]| a).unwrap()))
    .norm();
    println!("random torques 2 s: worst foot drift {worst:.3e} m, base travel {travel:.3e} m");
    assert!(worst < 1e-6, "foot drift {worst} m");
    assert!(travel > 1e-4, "the torques should move the base ({travel} m)");
}

#[test]
fn contact_forces_satisfy_the_equations_of_motion() {
    let robot = built_robot().unwrap();
    let push = Push {
        force: 200.0,
        direction: [1.0, 0.0, 0.0],
        point: [-0.25, 0.0, 0.1],
        start: 0.0,
        duration: 1.0,
    };
    let mut sim = standing(
        &robot,
        ground(TerrainKind::Incline, 10.0, 0.8),
        &SimSettings::default(),
        Some(push.clone()),
    );
    let (hold, _) = holding_torques(sim.q(), &sim.ground().normals()).unwrap();
    let mut seed = 5;
    for _ in 0..200 {
        let tau: [f64; 12] =
            std::array::from_fn(|i| hold[i] + 3.0 * noise(&mut seed) - 2.0 * sim.qd()[6 + i]);
        sim.step(&tau, 1e-3).unwrap();
    }
    let tau: [f64; 12] = std::array::from_fn(|i| hold[i] + 3.0 * noise(&mut seed));
    let e = sim.evaluate(&tau).unwrap();
    let (q, qd) = (sim.q(), sim.qd());
    let (mut m, mut v, mut g, mut j) = ([[0.0; 18]; 18], [0.0; 18], [0.0; 18], [[0.0; 18]; 12]);
    Generated.mass_matrix(q, &mut m);
    Generated.coriolis(q, qd, &mut v);
    Generated.gravity(q, &mut g);
    Generated.foot_jacobian(q, &sim.ground().normals(), &mut j);
    let q_push = point_force(q, &push.point, &Vector3::from(e.push));
    let mut worst: f64 = 0.0;
    for i in 0..18 {
        let inertial: f64 = (0..18).map(|k| m[i][k] * e.qdd[k]).sum();
        let contact: f64 = (0..12).map(|r| j[r][i] * e.forces[r / 3][r % 3]).sum();
        let actuated = if i >= 6 { tau[i - 6] } else { 0.0 };
        worst = worst.max((inertial + v[i] + g[i] - actuated - contact - q_push[i]).abs());
    }
    println!("equation-of-motion residual {worst:.3e} (forces ~{:.1} N)", e.forces[0][2]);
    assert!(e.push[0] == 200.0);
    assert!(worst < 1e-9, "residual {worst}");
}

fn run(settings: &SimSettings) -> (Vec<[f64; 18]>, Vec<[[f64; 3]; 4]>) {
    let robot = built_robot().unwrap();
    let push = Push { force: 250.0, direction: [1.0, 0.0, 0.0], point: [0.0; 3], start: 0.05, duration: 0.1 };
    let mut sim = standing(&robot, ground(TerrainKind::Flat, 0.0, 0.8), settings, Some(push));
    let (hold, _) = holding_torques(sim.q(), &sim.ground().normals()).unwrap();
    let mut seed = 99;
    let mut states = Vec::new();
    let mut forces = Vec::new();
    for _ in 0..300 {
        let tau: [f64; 12] = std::array::from_fn(|i| hold[i] + 2.0 * noise(&mut seed));
        sim.step(&tau, 1e-3).unwrap();
        states.push(*sim.q());
        forces.push(sim.contact_forces());
    }
    (states, forces)
}

#[test]
fn identical_runs_are_bit_identical() {
    let settings = SimSettings { substeps: 2, ..SimSettings::default() };
    let (a, fa) = run(&settings);
    let (b, fb) = run(&settings);
    let bits = |v: &[[f64; 18]]| v.iter().flatten().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&a), bits(&b));
    let fbits = |v: &[[[f64; 3]; 4]]| v.iter().flatten().flatten().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(fbits(&fa), fbits(&fb));
}

#[test]
fn slip_is_recorded_and_stop_ends_the_run() {
    let robot = built_robot().unwrap();
    // μ = 0.1 on a 10° slope: the holding forces need |f_t|/f_n ≈ tan 10° = 0.18 > μ.
    let mut sim = standing(&robot, ground(TerrainKind::Incline, 10.0, 0.1), &SimSettings::default(), None);
    let (tau, _) = holding_torques(sim.q(), &sim.ground().normals()).unwrap();
    for _ in 0..10 {
        let report = sim.step(&tau, 1e-3).unwrap();
        assert!(report.slip.iter().all(|&s| s) && !report.failed);
    }
    let intervals = sim.violations();
    assert_eq!(intervals.len(), 4);
    for i in &intervals {
        assert!(i.open && i.slip && !i.lift_off && i.start == 0.0 && (i.duration - 0.01).abs() < 1e-12);
        assert!(i.peak_friction_ratio.unwrap() > 0.1 && i.min_normal > 0.0);
    }
    assert_eq!(sim.events().len(), 4);

    let stop = SimSettings { on_violation: OnViolation::Stop, ..SimSettings::default() };
    let mut sim = standing(&robot, ground(TerrainKind::Incline, 10.0, 0.1), &stop, None);
    assert!(sim.step(&tau, 1e-3).unwrap().failed);
    assert!(sim.failed());
    assert_eq!(sim.step(&tau, 1e-3), Err(SimError::Stopped { time: 0.0 }));
}

#[test]
fn pulling_feet_are_lift_offs_and_intervals_close() {
    let robot = built_robot().unwrap();
    let mut sim = standing(&robot, ground(TerrainKind::Flat, 0.0, 0.8), &SimSettings::default(), None);
    let (hold, _) = holding_torques(sim.q(), &sim.ground().normals()).unwrap();
    // Reversed holding torques from 10 ms to 30 ms: the legs pull the feet up,
    // so the held feet must pull on the ground.
    let mut lifted = [false; 4];
    for k in 0..50 {
        let tau = if (10..30).contains(&k) { hold.map(|t| -t) } else { hold };
        let report = sim.step(&tau, 1e-3).unwrap();
        (0..4).for_each(|l| lifted[l] |= report.lift_off[l]);
    }
    assert_eq!(lifted, [true; 4]);
    let v = sim.violations();
    println!("{v:?}");
    assert_eq!(v.len(), 4, "{v:?}");
    for i in &v {
        assert!(!i.open && i.lift_off && i.min_normal < 0.0);
        assert!((i.start - 0.01).abs() < 1e-9 && (i.duration - 0.02).abs() < 1e-9, "{i:?}");
    }
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let robot = built_robot().unwrap();
    let g = ground(TerrainKind::Flat, 0.0, 0.8);
    let q0 = standing_state(&robot, &g);
    let mut bad = q0;
    bad[7] = f64::NAN;
    assert!(Simulator::new(&robot, g.clone(), &SimSettings::default(), None, bad, [0.0; 18]).is_err());
    let zero_push = Push { force: 1.0, direction: [0.0; 3], point: [0.0; 3], start: 0.0, duration: 1.0 };
    assert!(
        Simulator::new(&robot, g.clone(), &SimSettings::default(), Some(zero_push), q0, [0.0; 18]).is_err()
    );
    let mut sim = Simulator::new(&robot, g, &SimSettings::default(), None, q0, [0.0; 18]).unwrap();
    assert!(sim.step(&[0.0; 12], -1.0).is_err());
    assert!(sim.step(&[f64::INFINITY; 12], 1e-3).is_err());
}
