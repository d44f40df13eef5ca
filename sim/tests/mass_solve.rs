//! The simulator applies `M⁻¹` with the generated `mass_matrix_inverse` kernel
//! (from the sparse `LᵀDL` factor of `M`); it must agree with the independent
//! dense Cholesky factor of the `mass_matrix` kernel, the solve it replaced:
//! accelerations, contact forces, touch-down impacts and whole pushed runs.

use pushrec_generated::built_robot;
use pushrec_sim::{
    holding_torques, standing_state, Ground, MassMethod, Push, SimSettings, Simulator, Terrain, TerrainKind,
};

fn noise(seed: &mut u64) -> f64 {
    *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    ((*seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
}

fn ground(kind: TerrainKind) -> Ground {
    Ground::new(&Terrain { kind, incline_deg: 0.0, mu: 0.8, stiffness: 1e5, damping: 50.0 })
}

/// `|a − b|∞ / max(1, |b|∞)`.
fn gap(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(1.0_f64, |m, x| m.max(x.abs()));
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max) / scale
}

/// Simulators near standing (q ± 0.05, q̇ ± 1 per coordinate), every contact model, 4 and 3 feet down.
fn perturbed() -> Vec<(Simulator, [f64; 12])> {
    let robot = built_robot().unwrap();
    let mut seed = 11;
    let mut out = Vec::new();
    for kind in [TerrainKind::Flat, TerrainKind::Soft] {
        for lifted in [None, Some(1), Some(3)] {
            for _ in 0..16 {
                let g = ground(kind);
                let q0 = standing_state(&robot, &g);
                let (tau, _) = holding_torques(&q0, &g.normals()).unwrap();
                let q = q0.map(|x| x + 0.05 * noise(&mut seed));
                let qd = [0.0; 18].map(|_: f64| noise(&mut seed));
                let tau = tau.map(|t| t + 5.0 * noise(&mut seed));
                let mut sim = Simulator::new(&robot, g, &SimSettings::default(), None, q, qd).unwrap();
                if let Some(foot) = lifted {
                    sim.lift(foot).unwrap();
                }
                out.push((sim, tau));
            }
        }
    }
    out
}

#[test]
fn accelerations_and_forces_agree_with_the_dense_cholesky_solve() {
    let (mut worst_qdd, mut worst_f) = (0.0_f64, 0.0_f64);
    for (mut sim, tau) in perturbed() {
        let ours = sim.evaluate(&tau).unwrap();
        sim.set_mass_method(MassMethod::Cholesky);
        let reference = sim.evaluate(&tau).unwrap();
        worst_qdd = worst_qdd.max(gap(&ours.qdd, &reference.qdd));
        worst_f = worst_f.max(gap(ours.forces.as_flattened(), reference.forces.as_flattened()));
    }
    println!("worst relative gap: q̈ {worst_qdd:.1e}, forces {worst_f:.1e}");
    assert!(worst_qdd < 1e-12 && worst_f < 1e-12, "q̈ {worst_qdd:.1e}, forces {worst_f:.1e}");
}

#[test]
fn touch_down_impacts_agree_with_the_dense_cholesky_solve() {
    let mut worst = 0.0_f64;
    for (mut sim, _) in
        perturbed().into_iter().filter(|(s, _)| s.phases().iter().any(|p| *p != s.phases()[0]))
    {
        let foot = (0..4).find(|&f| sim.phases()[f] != sim.phases()[0]).unwrap();
        let anchor = sim.feet()[foot];
        let (qd, impulse) = sim.impact_if_down(foot, anchor, 0.0).unwrap();
        sim.set_mass_method(MassMethod::Cholesky);
        let (qd_ref, impulse_ref) = sim.impact_if_down(foot, anchor, 0.0).unwrap();
        worst = worst.max(gap(&qd, &qd_ref)).max(gap(impulse.as_flattened(), impulse_ref.as_flattened()));
    }
    println!("worst relative gap of q̇⁺ and impulses: {worst:.1e}");
    assert!(worst < 1e-12, "{worst:.1e}");
}

#[test]
fn pushed_runs_follow_the_dense_cholesky_solve() {
    let robot = built_robot().unwrap();
    let push = Push { force: 250.0, direction: [1.0, 0.0, 0.0], point: [0.0; 3], start: 0.05, duration: 0.1 };
    for kind in [TerrainKind::Flat, TerrainKind::Soft] {
        let g = ground(kind);
        let q0 = standing_state(&robot, &g);
        let (tau, _) = holding_torques(&q0, &g.normals()).unwrap();
        let new =
            || Simulator::new(&robot, g.clone(), &SimSettings::default(), Some(push.clone()), q0, [0.0; 18]);
        let (mut ours, mut reference) = (new().unwrap(), new().unwrap());
        reference.set_mass_method(MassMethod::Cholesky);
        let mut worst = 0.0_f64;
        for _ in 0..300 {
            ours.step(&tau, 1e-3).unwrap();
            reference.step(&tau, 1e-3).unwrap();
            worst = worst.max(gap(ours.q(), reference.q())).max(gap(ours.qd(), reference.qd()));
        }
        println!("{kind:?}: worst gap of (q, q̇) over 0.3 s: {worst:.1e}");
        assert!(worst < 1e-11, "{kind:?}: {worst:.1e}");
    }
}
