//! Feet that leave and meet the ground: a lifted foot carries no force and is
//! not judged; a swing foot reaching the ground moving into it stops in a
//! plastic impact (`q̇⁺` the inertia-weighted projection of `q̇⁻` onto the new
//! held set), which takes kinetic energy away and never adds any, and is held
//! where it met the ground from then on.

use pushrec_generated::{built_robot, Generated, Kernels};
use pushrec_sim::{
    mechanical_energy, standing_state, FootPhase, Ground, SimSettings, Simulator, Terrain, TerrainKind,
};

fn ground(kind: TerrainKind) -> Ground {
    Ground::new(&Terrain { kind, incline_deg: 0.0, mu: 0.8, stiffness: 2e4, damping: 300.0 })
}

/// World velocity of foot `foot`'s contact point.
fn foot_velocity(q: &[f64; 18], qd: &[f64; 18], foot: usize) -> [f64; 3] {
    let mut jac = [[0.0; 18]; 12];
    Generated.foot_jacobian(q, &[[0.0, 0.0, 1.0]; 4], &mut jac);
    std::array::from_fn(|r| (0..18).map(|c| jac[3 * foot + r][c] * qd[c]).sum())
}

/// `q̇` with RF's joint rates alone that move its foot at `velocity` (world, m/s).
fn rf_joints_for(q: &[f64; 18], velocity: [f64; 3]) -> [f64; 18] {
    let mut jac = [[0.0; 18]; 12];
    Generated.foot_jacobian(q, &[[0.0, 0.0, 1.0]; 4], &mut jac);
    let leg = nalgebra::Matrix3::from_fn(|r, c| jac[9 + r][15 + c]);
    let rates = leg.lu().solve(&nalgebra::Vector3::from(velocity)).expect("RF is not singular");
    std::array::from_fn(|i| if i >= 15 { rates[i - 15] } else { 0.0 })
}

/// RF's share of `G`: the torques that hold its leg still against gravity when the base is still.
fn rf_gravity(q: &[f64; 18], tau: &mut [f64; 12]) {
    let mut g = [0.0; 18];
    Generated.gravity(q, &mut g);
    tau[9..].copy_from_slice(&g[15..]);
}

/// The standing state with RF's foot at `height` (m) above the ground plane z = 0, by its own joints (Newton on its position).
fn rf_raised(q0: &[f64; 18], height: f64) -> [f64; 18] {
    let mut q = *q0;
    let mut feet = [[0.0; 3]; 4];
    Generated.feet(q0, &[[0.0, 0.0, 1.0]; 4], &mut feet);
    let target = nalgebra::Vector3::new(feet[3][0], feet[3][1], height);
    for _ in 0..20 {
        Generated.feet(&q, &[[0.0, 0.0, 1.0]; 4], &mut feet);
        let error = target - nalgebra::Vector3::from(feet[3]);
        let step = rf_joints_for(&q, error.into());
        q = std::array::from_fn(|i| q[i] + step[i]);
    }
    q
}

/// A simulator standing on three feet, RF `height` (m) above the ground, its
/// joints moving so the foot moves at `velocity` (world, m/s).
fn on_three_feet(kind: TerrainKind, height: f64, velocity: [f64; 3]) -> (pushrec_codegen::Robot, Simulator) {
    let robot = built_robot().unwrap();
    let g = ground(kind);
    let mut standing = standing_state(&robot, &g);
    if kind == TerrainKind::Soft {
        // The stance feet sunk to where their springs carry the robot (three feet), so it does not fall first.
        standing[2] -= robot.model.total_mass() * 9.81 / (3.0 * g.stiffness);
    }
    let q = rf_raised(&standing, height);
    let qd = rf_joints_for(&q, velocity);
    let mut sim = Simulator::new(&robot, g, &SimSettings::default(), None, q, qd).unwrap();
    sim.lift(3).unwrap();
    (robot, sim)
}

/// Holding torques of the stance (four-foot share) with RF's gravity torques on RF.
fn torques(sim: &Simulator) -> [f64; 12] {
    let (mut tau, _) = pushrec_sim::holding_torques(sim.q(), &sim.ground().normals()).unwrap();
    rf_gravity(sim.q(), &mut tau);
    tau
}

#[test]
fn a_lifted_foot_carries_no_force_and_the_others_hold_the_robot() {
    let (_, mut sim) = on_three_feet(TerrainKind::Flat, 0.05, [0.0; 3]);
    let report = sim.step(&torques(&sim), 1e-3).unwrap();
    assert_eq!(sim.phases()[3], FootPhase::Swing);
    assert_eq!(sim.contact_forces()[3], [0.0; 3], "a swing foot carries no force");
    assert!(!report.lift_off[3] && !report.slip[3] && !report.touch_down[3], "a swing foot is not judged");
    let weight: f64 = (0..3).map(|f| sim.contact_forces()[f][2]).sum();
    assert!(weight > 0.0, "the three stance feet carry the robot: {weight} N");
}

#[test]
fn touch_down_is_a_plastic_impact() {
    for kind in [TerrainKind::Flat, TerrainKind::Soft] {
        // RF 1.5 mm above the ground (above the 1 mm clearance a touch-down needs) moving straight down at 1 m/s.
        let (robot, mut sim) = on_three_feet(kind, 1.5e-3, [0.0, 0.0, -1.0]);
        let v_before = foot_velocity(sim.q(), sim.qd(), 3);
        assert!((v_before[2] + 1.0).abs() < 1e-9, "{kind:?}: the foot moves down: {v_before:?}");
        let mut report = sim.step(&torques(&sim), 1e-3).unwrap();
        for _ in 0..200 {
            if report.touch_down[3] {
                break;
            }
            report = sim.step(&torques(&sim), 1e-3).unwrap();
        }
        assert!(report.touch_down[3], "{kind:?}: RF touched down");
        assert_eq!(sim.phases()[3], FootPhase::Stance);
        let impact = &sim.impacts()[0];
        assert_eq!(impact.foot, 3);
        // On soft ground the springs under the stance feet start slack, so the body
        // and RF's velocity change before it lands: it lands moving down all the same.
        let landing = if kind == TerrainKind::Flat { -0.9 } else { 0.0 };
        assert!(impact.velocity_before[2] < landing, "{kind:?}: {:?}", impact.velocity_before);
        let after = foot_velocity(sim.q(), sim.qd(), 3);
        match kind {
            // Held in all three directions: the foot stops, the ground pushes it up.
            TerrainKind::Flat => {
                assert!(impact.impulse[2] > 0.0, "upward impulse: {:?}", impact.impulse);
                let speed = after.iter().map(|v| v * v).sum::<f64>().sqrt();
                assert!(speed < 0.01, "the foot stopped: {after:?}");
            }
            // Soft: only the tangents are held, the spring takes the normal.
            _ => assert!(
                after[0].hypot(after[1]) < 0.01,
                "{after:?} {impact:?} t {} feet {:?}",
                sim.time(),
                sim.feet()
            ),
        }
        // The projection's energy loss is checked at the instant in the test below.
        let _ = (&robot, mechanical_energy);
        // Anchored where it met the ground: at most one integration step's travel below it.
        let step_travel = impact.velocity_before[2].abs() * 1e-3 / f64::from(SimSettings::default().substeps);
        assert!(
            impact.anchor[2] <= 0.0 && impact.anchor[2] >= -step_travel - 1e-12,
            "{kind:?}: anchored within {step_travel:.2e} m below the ground: {:?}",
            impact.anchor
        );
    }
}

#[test]
fn the_impact_projection_zeroes_the_held_velocities_and_loses_energy() {
    // The projection itself, at the instant: the velocity of every held foot is 0 after it,
    // and ½ Δq̇ᵀ M Δq̇ is exactly the energy lost (Carnot's theorem for a plastic impact).
    let (robot, sim) = on_three_feet(TerrainKind::Flat, 0.0, [0.0; 3]);
    let q = *sim.q();
    let qd: [f64; 18] = std::array::from_fn(|i| 0.2 * ((i as f64) * 1.3).sin());
    let mut sim = Simulator::new(&robot, sim.ground().clone(), &SimSettings::default(), None, q, qd).unwrap();
    sim.lift(3).unwrap();
    let anchor = sim.feet()[3];
    let (after, impulses) = sim.impact_if_down(3, anchor, 0.0).unwrap();
    assert_eq!(*sim.qd(), qd, "the state is left as it was");
    assert!(impulses.iter().flatten().all(|p| p.is_finite()));
    for foot in 0..4 {
        let v = foot_velocity(&q, &after, foot);
        assert!(v.iter().all(|x| x.abs() < 1e-10), "foot {foot} still moves: {v:?}");
    }
    let mut m = [[0.0; 18]; 18];
    Generated.mass_matrix(&q, &mut m);
    let dq: Vec<f64> = (0..18).map(|i| after[i] - qd[i]).collect();
    let carnot = 0.5 * (0..18).map(|i| dq[i] * (0..18).map(|j| m[i][j] * dq[j]).sum::<f64>()).sum::<f64>();
    let lost = mechanical_energy(&robot, &q, &qd).0 - mechanical_energy(&robot, &q, &after).0;
    assert!(
        (lost - carnot).abs() <= 1e-9 * (1.0 + carnot),
        "energy lost {lost} J against Carnot's {carnot} J"
    );
}
