//! The `stance_map_derivatives` kernel (all four feet held) on random states:
//! its `q̈` against `S β̈ + c` of the `stance_map` kernel, the generated
//! kernel (both builds) against the generic reference, and `∂(S β̈ + c)/∂q`
//! and `∂c/∂q̇` against central finite differences of the generated
//! `stance_map` kernel, which shares no code with the derivative's route
//! (implicit differentiation of `J q̈ + J̇ q̇ = 0`).

use pushrec_codegen::reference::GenericKernels;
use pushrec_codegen::{Kernels, Normals, Robot, StanceMapDerivativeOutputs};
use pushrec_generated::{kernels, Generated};
use std::sync::OnceLock;

type State = [f64; 18];

fn robot() -> &'static Robot {
    static ROBOT: OnceLock<Robot> = OnceLock::new();
    ROBOT.get_or_init(|| pushrec_generated::built_robot().expect("the built robot loads"))
}

/// xorshift64: uniform in (−1, 1).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

/// Condition number of a 3×3 matrix (2-norm), from the eigenvalues of `AᵀA`.
fn condition(a: [[f64; 3]; 3]) -> f64 {
    let m = nalgebra::Matrix3::from_fn(|i, j| a[i][j]);
    let s = m.singular_values();
    s.max() / s.min()
}

struct Sample {
    q: State,
    qd: State,
    betadd: [f64; 6],
    normals: Normals,
}

/// States around the stance (joints ±0.6 rad, base angles ±0.5 rad, rates up
/// to 10 rad/s and 2 m/s, `β̈` up to 20), ground normals within ~27° of z
/// (they matter only for ball feet), every leg's 3×3 contact Jacobian of
/// condition number at most 100, as `verify/check_stance_sets.py` draws them.
fn samples(n: usize) -> Vec<Sample> {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let mut out = Vec::new();
    while out.len() < n {
        let mut q = robot().stance_q([0.0, 0.0, 0.4, 0.0, 0.0, 0.0]);
        for (i, x) in q.iter_mut().enumerate() {
            *x += [0.2, 0.5, 0.6][(i >= 3) as usize + (i >= 6) as usize] * rng.next();
        }
        let qd = std::array::from_fn(|i| if i < 3 { 2.0 } else { 10.0 } * rng.next());
        let betadd = std::array::from_fn(|_| 20.0 * rng.next());
        let normals = std::array::from_fn(|_| {
            let (a, b) = (0.5 * rng.next(), 0.5 * rng.next());
            let r = (a * a + b * b + 1.0).sqrt();
            [a / r, b / r, 1.0 / r]
        });
        let mut jac = [[0.0; 18]; 12];
        Generated.foot_jacobian(&q, &normals, &mut jac);
        let worst = (0..4)
            .map(|l| {
                condition(std::array::from_fn(|r| std::array::from_fn(|k| jac[3 * l + r][6 + 3 * l + k])))
            })
            .fold(0.0f64, f64::max);
        if worst <= 100.0 {
            out.push(Sample { q, qd, betadd, normals });
        }
    }
    out
}

/// `S β̈ + c` from the generated `stance_map` kernel.
fn stance_qdd(q: &State, qd: &State, betadd: &[f64; 6], normals: &Normals) -> State {
    let (mut s, mut c) = ([[0.0; 6]; 18], [0.0; 18]);
    Generated.stance_map(q, qd, normals, &mut s, &mut c);
    std::array::from_fn(|i| c[i] + (0..6).map(|b| s[i][b] * betadd[b]).sum::<f64>())
}

fn derivatives(k: &dyn Kernels, x: &Sample) -> Box<StanceMapDerivativeOutputs> {
    let mut out = Box::<StanceMapDerivativeOutputs>::default();
    k.stance_map_derivatives(&x.q, &x.qd, &x.betadd, &x.normals, &mut out);
    out
}

/// Largest difference relative to the largest entry of `reference`.
fn relative<'a>(
    value: impl IntoIterator<Item = &'a f64>,
    reference: impl IntoIterator<Item = &'a f64>,
) -> f64 {
    let (value, reference): (Vec<f64>, Vec<f64>) =
        (value.into_iter().copied().collect(), reference.into_iter().copied().collect());
    let scale = reference.iter().fold(0.0f64, |m, x| m.max(x.abs())).max(1e-300);
    value.iter().zip(&reference).fold(0.0f64, |m, (a, b)| m.max((a - b).abs())) / scale
}

fn shifted(x: &State, i: usize, h: f64) -> State {
    let mut y = *x;
    y[i] += h;
    y
}

/// The generated kernel equals `S β̈ + c` and the generic reference (both
/// builds) to 1e-12 of the largest entry.
#[test]
fn stance_map_derivatives_equal_generic_and_stance_map() {
    let generic = GenericKernels::new(robot());
    for x in samples(64) {
        let (k, g) = (derivatives(&Generated, &x), derivatives(&generic, &x));
        let mut p = Box::<StanceMapDerivativeOutputs>::default();
        kernels::stance_map_derivatives_portable(&x.q, &x.qd, &x.betadd, &x.normals, &mut p);
        let direct = stance_qdd(&x.q, &x.qd, &x.betadd, &x.normals);
        assert!(relative(&k.qdd, &direct) < 1e-12, "q̈ against S β̈ + c: {}", relative(&k.qdd, &direct));
        assert_eq!(&k.qdd[..6], &x.betadd[..], "the base rows are β̈");
        for o in [&k, &p] {
            for (name, a, b) in [
                ("qdd", o.qdd.iter().collect::<Vec<_>>(), g.qdd.iter().collect::<Vec<_>>()),
                ("dqdd_dq", o.dqdd_dq.iter().flatten().collect(), g.dqdd_dq.iter().flatten().collect()),
                ("dc_dqd", o.dc_dqd.iter().flatten().collect(), g.dc_dqd.iter().flatten().collect()),
            ] {
                let e = relative(a, b);
                assert!(e < 1e-12, "{name}: generated against generic {e}");
            }
        }
    }
}

/// `∂(S β̈ + c)/∂q` (step 1e-6) and `∂c/∂q̇` (step 1e-3: `c` is quadratic in
/// `q̇`, so the central difference is exact but for rounding) against central
/// differences of the generated `stance_map` kernel, within 1e-6 of the
/// largest entry, on 128 states. Prints the worst errors (`--nocapture`).
#[test]
fn stance_map_derivatives_match_finite_differences() {
    let (mut worst_q, mut worst_qd) = (0.0f64, 0.0f64);
    for x in samples(128) {
        let d = derivatives(&Generated, &x);
        let (mut num_q, mut num_qd) = (vec![0.0; 324], vec![0.0; 324]);
        let (hq, hqd) = (1e-6, 1e-3);
        for j in 0..18 {
            let aq = |s: f64| stance_qdd(&shifted(&x.q, j, s), &x.qd, &x.betadd, &x.normals);
            let aqd = |s: f64| stance_qdd(&x.q, &shifted(&x.qd, j, s), &x.betadd, &x.normals);
            let (ap, am, bp, bm) = (aq(hq), aq(-hq), aqd(hqd), aqd(-hqd));
            for i in 0..18 {
                num_q[18 * i + j] = (ap[i] - am[i]) / (2.0 * hq);
                num_qd[18 * i + j] = (bp[i] - bm[i]) / (2.0 * hqd);
            }
        }
        let eq = relative(d.dqdd_dq.iter().flatten(), &num_q);
        let eqd = relative(d.dc_dqd.iter().flatten(), &num_qd);
        assert!(eq < 1e-6, "∂(S β̈ + c)/∂q against finite differences: {eq}");
        assert!(eqd < 1e-6, "∂c/∂q̇ against finite differences: {eqd}");
        (worst_q, worst_qd) = (worst_q.max(eq), worst_qd.max(eqd));
    }
    eprintln!("stance_map_derivatives against central differences, worst of 128 states: ∂q̈/∂q {worst_q:.1e}, ∂c/∂q̇ {worst_qd:.1e}");
}
