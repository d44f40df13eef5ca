//! Criterion benchmarks of the generated kernels against the generic `f64`
//! reference (the same algorithms run over the model, allocating).
//!
//! Every iteration evaluates one state, cycling over a set of pre-drawn
//! states: by default 256 drawn with a fixed-seed xorshift inside the joint
//! ranges; with `PUSHREC_BENCH_STATES=<file>` the states of that file
//! (first line `N`, then `N` lines of 36 numbers `q[18] qd[18]`, the format
//! `verify/bench/compare.py` writes for every implementation it compares).
//!
//!     cargo bench -p pushrec-generated --bench kernels
//!
//! Each criterion sample is timed in chunks of about 50 µs of calls and
//! reports the median per call over its chunks (`iter_custom`), so a preempted
//! chunk on a shared machine does not inflate it; the C/C++ harnesses of
//! `verify/bench/` time the same way.
//!
//! Groups: `<kernel>/generated`, `<kernel>/generic` (GenericKernels through
//! the `Kernels` trait) and, for M, V+G and J, `<kernel>/algo` (the bare
//! algorithms: `crba`, `rnea` with gravity, `point_jacobian` x 4, each with
//! its forward kinematics); then the kernels for optimal control
//! (`mass_matrix_inverse`, `forward_dynamics`, `forward_dynamics_parts`, `rnea_derivatives`,
//! `contact_force_derivatives`, `fd_derivatives`, `stance_map_derivatives`),
//! generated and generic.

use std::hint::black_box;
use std::path::Path;
use std::time::{Duration, Instant};

use criterion::{criterion_group, criterion_main, Criterion};
use pushrec_codegen::algo;
use pushrec_codegen::model::{GRAVITY, NV};
use pushrec_codegen::reference::GenericKernels;
use pushrec_codegen::{
    FdDerivativeOutputs, ForwardDynamicsParts, KernelOutputs, Kernels, RneaDerivativeOutputs, Robot,
    StanceMapDerivativeOutputs, FLAT_GROUND,
};
use pushrec_generated::{kernels, Generated};

type State = [f64; NV];

/// xorshift64*: a tiny deterministic generator (no `rand` dependency).
struct XorShift(u64);

impl XorShift {
    fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    /// Uniform in `[lo, hi)`.
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
    }
}

fn robot() -> Robot {
    Robot::from_texts(
        kernels::ROBOT_TOML,
        Path::new(kernels::ROBOT_TOML_PATH),
        kernels::URDF,
        Path::new(kernels::URDF_PATH),
    )
    .expect("the robot the kernels were generated from loads")
}

/// `n` random states: base near 0.5 m up, angles within ±0.5 rad, joints in range.
fn draw_states(robot: &Robot, n: usize, seed: u64) -> Vec<(State, State)> {
    let mut rng = XorShift(seed);
    (0..n)
        .map(|_| {
            let mut q = [0.0; NV];
            let mut qd = [0.0; NV];
            for k in 0..3 {
                q[k] = rng.uniform(-0.2, 0.2) + if k == 2 { 0.5 } else { 0.0 };
                q[3 + k] = rng.uniform(-0.5, 0.5);
                qd[k] = rng.uniform(-2.0, 2.0);
            }
            for j in 0..12 {
                let [lo, hi] = robot.joint_ranges[j].unwrap_or([-1.0, 1.0]);
                q[6 + j] = rng.uniform(lo.max(-std::f64::consts::PI), hi.min(std::f64::consts::PI));
            }
            for v in &mut qd[3..] {
                *v = rng.uniform(-10.0, 10.0);
            }
            (q, qd)
        })
        .collect()
}

fn read_states(path: &str) -> Vec<(State, State)> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("cannot read {path}: {e}"));
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    let n: usize = lines.next().and_then(|l| l.trim().parse().ok()).expect("first line: state count");
    let states: Vec<(State, State)> = lines
        .take(n)
        .map(|line| {
            let v: Vec<f64> = line.split_whitespace().map(|x| x.parse().expect("number")).collect();
            assert_eq!(v.len(), 2 * NV, "{path}: each state line has 36 numbers");
            let mut q = [0.0; NV];
            let mut qd = [0.0; NV];
            q.copy_from_slice(&v[..NV]);
            qd.copy_from_slice(&v[NV..]);
            (q, qd)
        })
        .collect();
    assert_eq!(states.len(), n, "{path}: {n} states announced");
    states
}

fn states(robot: &Robot) -> Vec<(State, State)> {
    match std::env::var("PUSHREC_BENCH_STATES") {
        Ok(path) if !path.is_empty() => read_states(&path),
        _ => draw_states(robot, 256, 0x9E37_79B9_7F4A_7C15),
    }
}

/// Wall time of one chunk of calls the timing aims at: short enough that most
/// chunks are not preempted on a loaded machine, long enough for the clock.
/// The C/C++ harnesses of `verify/bench/` time the same way.
const CHUNK_NS: f64 = 50_000.0;

/// Times `iters` calls of `f(state index)` (states cycling from `*next`) in
/// chunks of `chunk` calls and returns `iters` × the median time per call over
/// the chunks, so that a preempted chunk does not move the sample.
fn robust_time<F: FnMut(usize)>(iters: u64, n: usize, chunk: usize, next: &mut usize, f: &mut F) -> Duration {
    let mut per_call = Vec::with_capacity((iters as usize).div_ceil(chunk));
    let mut left = iters as usize;
    while left > 0 {
        let len = chunk.min(left);
        let t0 = Instant::now();
        for _ in 0..len {
            f(*next);
            *next = if *next + 1 == n { 0 } else { *next + 1 };
        }
        per_call.push(t0.elapsed().as_secs_f64() / len as f64);
        left -= len;
    }
    per_call.sort_by(f64::total_cmp);
    let m = per_call.len();
    let median = if m % 2 == 1 { per_call[m / 2] } else { 0.5 * (per_call[m / 2 - 1] + per_call[m / 2]) };
    Duration::from_secs_f64(median * iters as f64)
}

/// Benchmarks `body` with `q`, `qd` bound to each state in turn (one state per
/// iteration, `std::hint::black_box` on inputs and result).
macro_rules! bench {
    ($group:expr, $name:expr, $states:expr, |$q:ident, $qd:ident| $body:expr) => {{
        let states: &[(State, State)] = $states;
        let n = states.len();
        let mut f = |i: usize| {
            let (q, qd) = &states[i];
            let $q = black_box(q);
            let $qd = black_box(qd);
            black_box($body);
        };
        // Chunk length from a warm-up pass over every state.
        let t0 = Instant::now();
        for i in 0..n {
            f(i);
        }
        let est = t0.elapsed().as_nanos() as f64 / n as f64;
        let chunk = ((CHUNK_NS / est.max(1.0)).round() as usize).clamp(8, n.max(8));
        let mut next = 0usize;
        $group.bench_function($name, |b| {
            b.iter_custom(|iters| robust_time(iters, n, chunk, &mut next, &mut f))
        });
    }};
}

fn kernels_bench(c: &mut Criterion) {
    let robot = robot();
    let states = states(&robot);
    let generic = GenericKernels::new(&robot);
    let model = &generic.model;
    let gen = Generated;
    eprintln!("robot {} ({}), {} states", kernels::ROBOT_NAME, kernels::ROBOT_TOML_PATH, states.len());
    let states = &states;

    let mut m = [[0.0; NV]; NV];
    let mut v18 = [0.0; NV];
    let mut j12 = [[0.0; NV]; 12];
    let mut b12 = [0.0; 12];
    let mut s = [[0.0; 6]; NV];
    let mut c18 = [0.0; NV];
    let mut gain = [[0.0; 6]; 4];
    let mut off = [0.0; 4];
    let mut all = KernelOutputs::default();

    {
        let mut g = c.benchmark_group("mass_matrix");
        bench!(g, "generated", states, |q, _qd| {
            kernels::mass_matrix(q, &mut m);
            m[0][0]
        });
        bench!(g, "generic", states, |q, _qd| {
            generic.mass_matrix(q, &mut m);
            m[0][0]
        });
        bench!(g, "algo", states, |q, _qd| algo::crba(model, &algo::forward_kinematics(model, q)));
        g.finish();
    }
    {
        let mut g = c.benchmark_group("coriolis");
        bench!(g, "generated", states, |q, qd| {
            kernels::coriolis(q, qd, &mut v18);
            v18[0]
        });
        bench!(g, "generic", states, |q, qd| {
            generic.coriolis(q, qd, &mut v18);
            v18[0]
        });
        // V + G in one RNEA pass (what Pinocchio's nonLinearEffects computes).
        bench!(g, "algo", states, |q, qd| {
            algo::rnea(model, &algo::forward_kinematics(model, q), qd, &[0.0; NV], GRAVITY)
        });
        g.finish();
    }
    {
        let mut g = c.benchmark_group("gravity");
        bench!(g, "generated", states, |q, _qd| {
            kernels::gravity(q, &mut v18);
            v18[0]
        });
        bench!(g, "generic", states, |q, _qd| {
            generic.gravity(q, &mut v18);
            v18[0]
        });
        g.finish();
    }
    {
        let mut g = c.benchmark_group("foot_jacobian");
        bench!(g, "generated", states, |q, _qd| {
            kernels::foot_jacobian(q, &FLAT_GROUND, &mut j12);
            j12[0][0]
        });
        bench!(g, "generic", states, |q, _qd| {
            generic.foot_jacobian(q, &FLAT_GROUND, &mut j12);
            j12[0][0]
        });
        bench!(g, "algo", states, |q, _qd| {
            let kin = algo::forward_kinematics(model, q);
            model.feet.each_ref().map(|f| algo::point_jacobian(model, &kin, f.body, f.point))
        });
        g.finish();
    }
    {
        let mut g = c.benchmark_group("foot_bias");
        bench!(g, "generated", states, |q, qd| {
            kernels::foot_bias(q, qd, &FLAT_GROUND, &mut b12);
            b12[0]
        });
        bench!(g, "generic", states, |q, qd| {
            generic.foot_bias(q, qd, &FLAT_GROUND, &mut b12);
            b12[0]
        });
        g.finish();
    }
    {
        let mut g = c.benchmark_group("stance_map");
        bench!(g, "generated", states, |q, qd| {
            kernels::stance_map(q, qd, &FLAT_GROUND, &mut s, &mut c18);
            s[6][0]
        });
        bench!(g, "generic", states, |q, qd| {
            generic.stance_map(q, qd, &FLAT_GROUND, &mut s, &mut c18);
            s[6][0]
        });
        g.finish();
    }
    {
        let mut g = c.benchmark_group("edge_rows");
        bench!(g, "generated", states, |q, qd| {
            kernels::edge_rows(q, qd, &FLAT_GROUND, &mut gain, &mut off);
            off[0]
        });
        bench!(g, "generic", states, |q, qd| {
            generic.edge_rows(q, qd, &FLAT_GROUND, &mut gain, &mut off);
            off[0]
        });
        g.finish();
    }
    {
        let mut g = c.benchmark_group("all");
        bench!(g, "generated", states, |q, qd| {
            gen.all(q, qd, &FLAT_GROUND, &mut all);
            all.edge_offset[0]
        });
        bench!(g, "generic", states, |q, qd| {
            generic.all(q, qd, &FLAT_GROUND, &mut all);
            all.edge_offset[0]
        });
        g.finish();
    }
    optimal_control(c, states, &generic);
}

/// The kernels for optimal control. `q̇` doubles as `q̈`; its first 12 entries,
/// times 3 and 15, as joint torques (N·m) and contact forces (N).
fn optimal_control(c: &mut Criterion, states: &[(State, State)], generic: &GenericKernels) {
    let gen = Generated;
    let load = |qd: &State, k: f64| -> [f64; 12] { std::array::from_fn(|i| k * qd[i]) };
    let mut m = [[0.0; NV]; NV];
    let mut v18 = [0.0; NV];
    let mut rnea = Box::<RneaDerivativeOutputs>::default();
    let mut fd = Box::<FdDerivativeOutputs>::default();
    let mut stance = Box::<StanceMapDerivativeOutputs>::default();
    let mut factors = Box::<ForwardDynamicsParts>::default();
    let kernels: [(&str, &dyn Kernels); 2] = [("generated", &gen), ("generic", generic)];
    {
        let mut g = c.benchmark_group("mass_matrix_inverse");
        for (name, k) in kernels {
            bench!(g, name, states, |q, _qd| {
                k.mass_matrix_inverse(q, &mut m);
                m[0][0]
            });
        }
        g.finish();
    }
    {
        let mut g = c.benchmark_group("forward_dynamics");
        for (name, k) in kernels {
            bench!(g, name, states, |q, qd| {
                k.forward_dynamics(q, qd, &load(qd, 3.0), &load(qd, 15.0), &FLAT_GROUND, &mut v18);
                v18[0]
            });
        }
        g.finish();
    }
    {
        let mut g = c.benchmark_group("forward_dynamics_parts");
        for (name, k) in kernels {
            bench!(g, name, states, |q, qd| {
                k.forward_dynamics_parts(q, qd, &load(qd, 3.0), &load(qd, 15.0), &FLAT_GROUND, &mut factors);
                factors.qdd[0]
            });
        }
        g.finish();
    }
    {
        let mut g = c.benchmark_group("rnea_derivatives");
        for (name, k) in kernels {
            bench!(g, name, states, |q, qd| {
                k.rnea_derivatives(q, qd, qd, &mut rnea);
                rnea.tau[0]
            });
        }
        g.finish();
    }
    {
        let mut g = c.benchmark_group("contact_force_derivatives");
        for (name, k) in kernels {
            bench!(g, name, states, |q, qd| {
                k.contact_force_derivatives(q, &load(qd, 15.0), &FLAT_GROUND, &mut m);
                m[0][0]
            });
        }
        g.finish();
    }
    {
        let mut g = c.benchmark_group("fd_derivatives");
        for (name, k) in kernels {
            bench!(g, name, states, |q, qd| {
                k.forward_dynamics_derivatives(q, qd, &load(qd, 3.0), &load(qd, 15.0), &FLAT_GROUND, &mut fd);
                fd.qdd[0]
            });
        }
        g.finish();
    }
    {
        let mut g = c.benchmark_group("stance_map_derivatives");
        for (name, k) in kernels {
            bench!(g, name, states, |q, qd| {
                let betadd = std::array::from_fn(|i| 2.0 * qd[i]);
                k.stance_map_derivatives(q, qd, &betadd, &FLAT_GROUND, &mut stance);
                stance.qdd[6]
            });
        }
        g.finish();
    }
}

fn config() -> Criterion {
    // Modest defaults for a shared 2-core machine; command-line flags override them.
    Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3))
        .sample_size(50)
        .without_plots()
}

criterion_group! { name = benches; config = config(); targets = kernels_bench }
criterion_main!(benches);
