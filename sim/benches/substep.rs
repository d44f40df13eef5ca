//! The simulator's per-substep cost: one evaluation of the constrained
//! dynamics (`Simulator::evaluate`, one RK4 stage) and one control period of
//! one RK4 step (`Simulator::step`, four evaluations), for the paper robot
//! standing on held ground (4 and 3 feet down) and on soft ground, with `M⁻¹`
//! applied by the generated `mass_matrix_inverse` kernel (the simulator's
//! solve) and, beside it, by a dense Cholesky factor of `M` (the solve before).
//!
//! `cargo bench -p pushrec-sim --bench substep`

use criterion::{black_box, criterion_group, criterion_main, BatchSize, Criterion};
use pushrec_generated::built_robot;
use pushrec_sim::{
    holding_torques, standing_state, Ground, MassMethod, SimSettings, Simulator, Terrain, TerrainKind,
};

/// Uniform in `[-1, 1)` from a 64-bit LCG (fixed seed: the same states every run).
fn noise(seed: &mut u64) -> f64 {
    *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    ((*seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
}

/// `n` simulators near standing on `kind` (q ± 0.01, q̇ ± 0.2 per coordinate),
/// the first foot lifted if `lift`, with their holding torques.
fn simulators(kind: TerrainKind, lift: bool, n: usize) -> Vec<(Simulator, [f64; 12])> {
    let robot = built_robot().expect("robot");
    let terrain = Terrain { kind, incline_deg: 0.0, mu: 0.8, stiffness: 1e5, damping: 50.0 };
    let mut seed = 7;
    (0..n)
        .map(|_| {
            let ground = Ground::new(&terrain);
            let q0 = standing_state(&robot, &ground);
            let (tau, _) = holding_torques(&q0, &ground.normals()).expect("holding torques");
            let q = q0.map(|x| x + 0.01 * noise(&mut seed));
            let qd = [0.0; 18].map(|_: f64| 0.2 * noise(&mut seed));
            // Anchors at the perturbed feet, so the Baumgarte terms see the state's own drift only.
            let mut sim = Simulator::new(&robot, ground, &SimSettings::default(), None, q, qd).expect("sim");
            if lift {
                sim.lift(0).expect("lift");
            }
            (sim, tau)
        })
        .collect()
}

fn substep(c: &mut Criterion) {
    let cases = [
        ("held 4 feet", TerrainKind::Flat, false),
        ("held 3 feet", TerrainKind::Flat, true),
        ("soft 4 feet", TerrainKind::Soft, false),
    ];
    let methods = [("M⁻¹ kernel", MassMethod::Inverse), ("Cholesky of M", MassMethod::Cholesky)];
    for (name, kind, lift) in cases {
        for (method_name, method) in methods {
            let mut sims = simulators(kind, lift, 64);
            for (sim, _) in &mut sims {
                sim.set_mass_method(method);
            }
            let mut next = 0;
            c.bench_function(&format!("evaluate/{name}/{method_name}"), |b| {
                b.iter(|| {
                    let (sim, tau) = &sims[next % sims.len()];
                    next += 1;
                    black_box(sim.evaluate(black_box(tau)).expect("evaluate"))
                })
            });
            // Each step from one of the same states (a copy made outside the timing).
            c.bench_function(&format!("step (1 RK4 substep)/{name}/{method_name}"), |b| {
                b.iter_batched_ref(
                    || {
                        next += 1;
                        sims[next % sims.len()].clone()
                    },
                    |(sim, tau)| black_box(sim.step(black_box(tau), 1e-3).expect("step")),
                    BatchSize::SmallInput,
                )
            });
        }
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(50).warm_up_time(std::time::Duration::from_secs(1)).measurement_time(std::time::Duration::from_secs(3));
    targets = substep
}
criterion_main!(benches);
