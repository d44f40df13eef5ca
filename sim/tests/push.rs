//! The push's generalized force: `Q = J_pointᵀ f` against finite differences
//! of the point position, and the momentum it delivers in flight.

use nalgebra::Vector3;
use pushrec_generated::built_robot;
use pushrec_generated::{Generated, Kernels};
use pushrec_sim::Ground;
use pushrec_sim::{base_point, point_force, ContactModel, Simulator};
use pushrec_sim::{Push, SimSettings, Terrain, TerrainKind};

fn noise(seed: &mut u64) -> f64 {
    *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    ((*seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
}

#[test]
fn push_force_matches_finite_differences_of_the_point() {
    let mut seed = 3;
    for _ in 0..50 {
        let q: [f64; 18] = std::array::from_fn(|_| 1.5 * noise(&mut seed));
        let r = [0.3 * noise(&mut seed), 0.2 * noise(&mut seed), 0.1 * noise(&mut seed)];
        let f = Vector3::new(noise(&mut seed), noise(&mut seed), noise(&mut seed)) * 200.0;
        let q_gen = point_force(&q, &r, &f);
        for i in 0..18 {
            let (mut plus, mut minus) = (q, q);
            let eps = 1e-6;
            plus[i] += eps;
            minus[i] -= eps;
            let column = (base_point(&plus, &r) - base_point(&minus, &r)) / (2.0 * eps);
            let expected = column.dot(&f);
            assert!((q_gen[i] - expected).abs() < 1e-6, "coordinate {i}: {} vs {expected}", q_gen[i]);
        }
    }
}

#[test]
fn push_delivers_its_impulse_in_flight() {
    let robot = built_robot().unwrap();
    let ground = Ground::new(&Terrain {
        kind: TerrainKind::Flat,
        incline_deg: 0.0,
        mu: 0.8,
        stiffness: 1e5,
        damping: 50.0,
    });
    let push = Push {
        force: 250.0,
        direction: [1.0, 0.5, 0.0],
        point: [-0.2, 0.05, 0.1],
        start: 0.05,
        duration: 0.1,
    };
    let q0 = robot.stance_q([0.0, 0.0, 1.0, 0.0, 0.0, 0.0]);
    let settings = SimSettings { substeps: 4, ..SimSettings::default() };
    let mut sim =
        Simulator::with_model(&robot, ground, ContactModel::Free, &settings, Some(push), (q0, [0.0; 18]))
            .unwrap();
    let mut max_push: f64 = 0.0;
    for _ in 0..200 {
        sim.step(&[0.0; 12], 1e-3).unwrap();
        max_push = max_push.max(Vector3::from(sim.push_force()).norm());
    }
    // Linear momentum = first three rows of M q̇ (x, y, z are world translations).
    let mut m = [[0.0; 18]; 18];
    Generated.mass_matrix(sim.q(), &mut m);
    let momentum: [f64; 3] = std::array::from_fn(|r| (0..18).map(|j| m[r][j] * sim.qd()[j]).sum());
    let unit = Vector3::new(1.0, 0.5, 0.0).normalize();
    let mass = robot.model.total_mass();
    let expected = unit * 250.0 * 0.1 + Vector3::new(0.0, 0.0, -9.81 * mass * 0.2);
    for r in 0..3 {
        assert!(
            (momentum[r] - expected[r]).abs() < 1e-6,
            "momentum[{r}] = {} vs {}",
            momentum[r],
            expected[r]
        );
    }
    assert!((max_push - 250.0).abs() < 1e-9, "largest push seen {max_push} N");
}
