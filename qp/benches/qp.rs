//! Time per solve of the 6-variable, 48-row QP for each backend, cycling
//! through the same pre-drawn problems: independent random problems, and a
//! slowly drifting sequence like consecutive control ticks.

#[path = "../tests/common/mod.rs"]
mod common;

use common::{drifting, feasible, Rng};
use criterion::{criterion_group, criterion_main, Criterion};
use pushrec_qp::{ClarabelQp, DenseQp, DenseQpSettings, QpProblem, QpSolver, QpStatus};
use std::hint::black_box;
use std::time::Duration;

const N: usize = 6;
const M: usize = 48;

/// quadprog's inputs, flattened once (it takes `a x <= b`).
struct QuadprogData {
    q: Vec<f64>,
    f: Vec<f64>,
    a: Vec<f64>,
    b: Vec<f64>,
}

fn quadprog_data(p: &QpProblem<N, M>) -> QuadprogData {
    QuadprogData {
        q: p.hessian.iter().flatten().copied().collect(),
        f: p.linear.to_vec(),
        a: p.rows.iter().flatten().map(|v| -v).collect(),
        b: p.bounds.iter().map(|v| -v).collect(),
    }
}

/// Benchmarks `solver` cycling through `ps`.
fn cycle(c: &mut Criterion, name: &str, solver: &mut impl QpSolver<N, M>, ps: &[QpProblem<N, M>]) {
    let mut k = 0;
    let mut x = [0.0; N];
    c.bench_function(name, |b| {
        b.iter(|| {
            let info = solver.solve(black_box(&ps[k]), &mut x);
            debug_assert_eq!(info.status, QpStatus::Solved);
            k = (k + 1) % ps.len();
            black_box(x)
        })
    });
}

fn group(c: &mut Criterion, label: &str, ps: &[QpProblem<N, M>]) {
    let cold = DenseQpSettings { warm_start: false, ..DenseQpSettings::default() };
    cycle(c, &format!("{label}/dense_cold"), &mut DenseQp::new(cold), ps);
    cycle(c, &format!("{label}/dense_warm"), &mut DenseQp::default(), ps);
    cycle(c, &format!("{label}/clarabel"), &mut ClarabelQp::default(), ps);
    let data: Vec<QuadprogData> = ps.iter().map(quadprog_data).collect();
    let mut k = 0;
    let mut q = vec![0.0; N * N];
    c.bench_function(&format!("{label}/quadprog"), |b| {
        b.iter(|| {
            let d = &data[k];
            q.copy_from_slice(&d.q);
            let sol = quadprog::solve_qp(&mut q, &d.f, &d.a, &d.b, 0, false);
            k = (k + 1) % data.len();
            black_box(sol.map(|s| s.sol[0]).unwrap_or(0.0))
        })
    });
}

fn benches(c: &mut Criterion) {
    let mut rng = Rng::new(2024);
    let random: Vec<QpProblem<N, M>> = (0..256).map(|_| feasible(&mut rng, 0)).collect();
    group(c, "6x48_random", &random);
    let drift = drifting::<N, M>(&mut rng, 0, 1000);
    group(c, "6x48_drifting", &drift);
}

criterion_group! {
    name = qp;
    config = Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));
    targets = benches
}
criterion_main!(qp);
