//! Free flight (no contact, τ = 0): RK4 conserves T + U to integration error,
//! and the error falls like h⁴.

use pushrec_generated::built_robot;
use pushrec_sim::Ground;
use pushrec_sim::{mechanical_energy, ContactModel, Simulator};
use pushrec_sim::{SimSettings, Terrain, TerrainKind};

/// Deterministic uniform numbers in [-1, 1) (64-bit LCG).
fn noise(seed: &mut u64) -> f64 {
    *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    ((*seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
}

fn flat() -> Ground {
    Ground::new(&Terrain {
        kind: TerrainKind::Flat,
        incline_deg: 0.0,
        mu: 0.8,
        stiffness: 1e5,
        damping: 50.0,
    })
}

/// Largest |E(t) − E(0)| over `duration` seconds of flight with step `dt`.
fn energy_drift(dt: f64, duration: f64) -> f64 {
    let robot = built_robot().unwrap();
    let mut seed = 7;
    let q0 = robot.stance_q([0.0, 0.0, 1.0, 0.1, -0.05, 0.2]);
    let qd0: [f64; 18] = std::array::from_fn(|i| 2.0 * noise(&mut seed) * if i < 3 { 0.5 } else { 1.0 });
    let settings = SimSettings::default();
    let mut sim =
        Simulator::with_model(&robot, flat(), ContactModel::Free, &settings, None, (q0, qd0)).unwrap();
    let energy = |sim: &Simulator| {
        let (t, u) = mechanical_energy(&robot, sim.q(), sim.qd());
        t + u
    };
    let e0 = energy(&sim);
    let mut worst: f64 = 0.0;
    let steps = (duration / dt).round() as usize;
    for _ in 0..steps {
        sim.step(&[0.0; 12], dt).unwrap();
        worst = worst.max((energy(&sim) - e0).abs());
    }
    worst
}

#[test]
fn free_flight_conserves_energy_to_fourth_order() {
    let coarse = energy_drift(4e-3, 0.8);
    let fine = energy_drift(2e-3, 0.8);
    println!("energy drift: dt = 4 ms: {coarse:.3e} J, dt = 2 ms: {fine:.3e} J, ratio {:.2}", coarse / fine);
    assert!(fine < 1e-4, "energy drift {fine} J at dt = 2 ms");
    let ratio = coarse / fine;
    assert!((10.0..24.0).contains(&ratio), "RK4 should scale ~16x per halving, got {ratio}");
}

#[test]
fn flight_without_velocity_falls_with_gravity() {
    let robot = built_robot().unwrap();
    let q0 = robot.stance_q([0.0, 0.0, 1.0, 0.0, 0.0, 0.0]);
    let settings = SimSettings::default();
    let mut sim =
        Simulator::with_model(&robot, flat(), ContactModel::Free, &settings, None, (q0, [0.0; 18])).unwrap();
    for _ in 0..100 {
        sim.step(&[0.0; 12], 1e-3).unwrap();
    }
    // No external moment and a rest start: the body falls as one piece, z = z0 − g t²/2.
    let drop = 1.0 - sim.q()[2];
    assert!((drop - 0.5 * 9.81 * 0.01).abs() < 1e-9, "dropped {drop} m");
    let moved = (3..18).map(|i| (sim.q()[i] - q0[i]).abs()).fold(0.0, f64::max);
    assert!(moved < 1e-9, "rotated or flexed by {moved}");
}
