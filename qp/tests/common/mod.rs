//! Shared helpers for the integration tests and the benchmark: a small
//! deterministic RNG, random feasible/infeasible QPs, the `quadprog`
//! reference, and a direct KKT check.
#![allow(dead_code)]

use pushrec_qp::QpProblem;

/// SplitMix64: tiny, deterministic, good enough for test data.
pub struct Rng(u64);

impl Rng {
    /// A generator from a seed.
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    /// Next raw 64-bit value.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)`.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Standard normal (Box–Muller).
    pub fn normal(&mut self) -> f64 {
        let u1 = self.uniform().max(1e-300);
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

/// Random SPD Hessian `BᵀB + I`.
fn hessian<const N: usize>(rng: &mut Rng) -> [[f64; N]; N] {
    let mut b = [[0.0; N]; N];
    b.iter_mut().flatten().for_each(|v| *v = rng.normal());
    let mut h = [[0.0; N]; N];
    for i in 0..N {
        for j in 0..N {
            h[i][j] = (0..N).map(|k| b[k][i] * b[k][j]).sum::<f64>() / N as f64;
        }
        h[i][i] += 1.0;
    }
    h
}

/// A random QP feasible at a random `x0`: equality rows pass through `x0`,
/// inequality rows hold at `x0` with zero slack (about `N/2` of them) or a
/// random slack, and the cost pulls the unconstrained minimiser away by a
/// random amount, so anywhere from none to `N` rows end up active.
pub fn feasible<const N: usize, const M: usize>(rng: &mut Rng, n_eq: usize) -> QpProblem<N, M> {
    let zero_slack = 0.5 * N as f64 / (M - n_eq) as f64;
    feasible_with::<N, M>(rng, n_eq, zero_slack)
}

/// Like [`feasible`], with probability `zero_slack` that an inequality passes
/// through `x0` (large values give degenerate optima with more than `N`
/// active rows).
pub fn feasible_with<const N: usize, const M: usize>(
    rng: &mut Rng,
    n_eq: usize,
    zero_slack: f64,
) -> QpProblem<N, M> {
    let mut p = QpProblem::<N, M>::zeroed();
    p.n_eq = n_eq;
    p.hessian = hessian(rng);
    let x0: [f64; N] = std::array::from_fn(|_| rng.normal());
    // Unconstrained minimiser at a random distance from x0.
    let pull = 10f64.powf(2.0 * rng.uniform() - 1.5);
    let x_free: [f64; N] = std::array::from_fn(|k| x0[k] + pull * rng.normal());
    p.linear = std::array::from_fn(|k| -(0..N).map(|j| p.hessian[k][j] * x_free[j]).sum::<f64>());
    for i in 0..M {
        p.rows[i] = std::array::from_fn(|_| rng.normal());
        let ax: f64 = p.rows[i].iter().zip(&x0).map(|(a, x)| a * x).sum();
        let slack = if i < n_eq || rng.uniform() < zero_slack { 0.0 } else { rng.uniform() };
        p.bounds[i] = ax - slack;
    }
    p
}

/// `base` drifted smoothly (like a control-loop problem from tick to tick):
/// `f` and the inequality bounds move along the directions `dirs` with
/// sinusoids of period 1 in `t`; bounds only ever decrease.
pub fn drift<const N: usize, const M: usize>(
    base: &QpProblem<N, M>,
    dirs: &([f64; N], [f64; M]),
    t: f64,
) -> QpProblem<N, M> {
    let mut p = base.clone();
    let phase = std::f64::consts::TAU * t;
    for (i, f) in p.linear.iter_mut().enumerate() {
        *f += 0.3 * dirs.0[i] * (phase + i as f64).sin();
    }
    for i in p.n_eq..M {
        // Only ever relaxed, so the problem stays feasible.
        p.bounds[i] -= 0.05 * dirs.1[i].abs() * (1.0 + (phase + 0.5 * i as f64).cos());
    }
    p
}

/// A drifting sequence of `len` problems around a random base, periodic so
/// that it can be cycled through.
pub fn drifting<const N: usize, const M: usize>(
    rng: &mut Rng,
    n_eq: usize,
    len: usize,
) -> Vec<QpProblem<N, M>> {
    let base = feasible::<N, M>(rng, n_eq);
    let dirs = (std::array::from_fn(|_| rng.normal()), std::array::from_fn(|_| rng.normal()));
    (0..len).map(|k| drift(&base, &dirs, k as f64 / len as f64)).collect()
}

/// A random QP made infeasible: the last inequality row is minus a positive
/// combination of `k` others with a bound that contradicts them.
pub fn infeasible<const N: usize, const M: usize>(rng: &mut Rng, n_eq: usize) -> QpProblem<N, M> {
    let mut p = feasible::<N, M>(rng, n_eq);
    let k = 1 + (rng.next_u64() % 4) as usize;
    let last = M - 1;
    let mut row = [0.0; N];
    let mut bound = 0.0;
    for t in 0..k {
        let i = n_eq + t;
        let c = 0.2 + rng.uniform();
        for (r, a) in row.iter_mut().zip(&p.rows[i]) {
            *r -= c * a;
        }
        bound -= c * p.bounds[i];
    }
    p.rows[last] = row;
    p.bounds[last] = bound + 0.1 + rng.uniform();
    p
}

/// Reference solution from `quadprog` (allocating Goldfarb–Idnani).
/// Returns `None` when it reports an error (e.g. infeasible).
pub fn quadprog_solve<const N: usize, const M: usize>(p: &QpProblem<N, M>) -> Option<Vec<f64>> {
    let mut q: Vec<f64> = (0..N)
        .flat_map(|i| (0..N).map(move |j| (i, j)))
        .map(|(i, j)| p.hessian[i.min(j)][i.max(j)])
        .collect();
    let mut a = Vec::with_capacity(N * M);
    let mut b = Vec::with_capacity(M);
    for i in (0..M).filter(|&i| p.is_row_enabled(i)) {
        // quadprog's inequalities are `a x <= b`; ours are `a x >= b`.
        a.extend(p.rows[i].iter().map(|v| -v));
        b.push(-p.bounds[i]);
    }
    match quadprog::solve_qp(&mut q, &p.linear, &a, &b, p.n_eq, false) {
        Ok(s) => Some(s.sol),
        Err(e) => {
            if std::env::var("QP_DEBUG").is_ok() {
                eprintln!("quadprog: {e:?}");
            }
            None
        }
    }
}

/// Largest KKT violation (stationarity, primal and dual feasibility,
/// complementarity), each scaled by `1 + ` the size of the terms involved.
pub fn kkt_error<const N: usize, const M: usize>(
    p: &QpProblem<N, M>,
    x: &[f64; N],
    lambda: &[f64; M],
) -> f64 {
    let mut err: f64 = 0.0;
    for k in 0..N {
        let hx: f64 = (0..N).map(|j| p.hessian[k.min(j)][k.max(j)] * x[j]).sum();
        let atl: f64 = (0..M).map(|i| p.rows[i][k] * lambda[i]).sum();
        let scale = 1.0 + hx.abs() + p.linear[k].abs() + atl.abs();
        err = err.max((hx + p.linear[k] - atl).abs() / scale);
    }
    for (i, &l) in lambda.iter().enumerate() {
        if !p.is_row_enabled(i) {
            err = err.max(l.abs());
            continue;
        }
        let r = p.residual(i, x);
        let scale = 1.0 + p.bounds[i].abs();
        if i < p.n_eq {
            err = err.max(r.abs() / scale);
        } else {
            err = err.max((-r).max(0.0) / scale);
            err = err.max((-l).max(0.0));
            err = err.max((l * r).abs() / (scale * (1.0 + l.abs())));
        }
    }
    err
}

/// `max |a − b| / (1 + max |b|)`.
pub fn rel_diff(a: &[f64], b: &[f64]) -> f64 {
    let scale = 1.0 + b.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    a.iter().zip(b).fold(0.0_f64, |m, (x, y)| m.max((x - y).abs())) / scale
}
