//! The kernels for optimal control (`mass_matrix_inverse`, `forward_dynamics`,
//! `forward_dynamics_parts`, `rnea_derivatives`, `contact_force_derivatives`
//! and the composed `forward_dynamics_derivatives`) on random states: against
//! the generic reference (both builds), against identities of the other
//! kernels (`M M⁻¹ = I`, `Lᵀ D L = M`, forward dynamics inverts inverse
//! dynamics with contact forces) and against central finite differences of
//! the generated kernels.

use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;
use pushrec_codegen::kernels::ancestor;
use pushrec_codegen::reference::GenericKernels;
use pushrec_codegen::{
    FdDerivativeOutputs, ForwardDynamicsParts, KernelOutputs, Kernels, RneaDerivativeOutputs, Robot,
    FLAT_GROUND,
};
use pushrec_generated::{kernels, Generated};
use std::sync::OnceLock;

type State = [f64; 18];

fn robot() -> &'static Robot {
    static ROBOT: OnceLock<Robot> = OnceLock::new();
    ROBOT.get_or_init(|| pushrec_generated::built_robot().expect("the built robot loads"))
}

fn generic() -> &'static GenericKernels {
    static GENERIC: OnceLock<GenericKernels> = OnceLock::new();
    GENERIC.get_or_init(|| GenericKernels::new(robot()))
}

/// A state near the stance (joints ±0.6 rad, base angles ±0.5 rad, rates up to
/// 10 rad/s and 2 m/s), accelerations up to 20, torques up to 30 N·m and
/// contact forces up to 150 N.
#[allow(clippy::type_complexity)]
fn state() -> impl Strategy<Value = (State, State, State, [f64; 12], [f64; 12])> {
    (
        prop::array::uniform18(-1.0..1.0f64),
        prop::array::uniform18(-1.0..1.0f64),
        prop::array::uniform18(-1.0..1.0f64),
        prop::array::uniform12(-1.0..1.0f64),
        prop::array::uniform12(-1.0..1.0f64),
    )
        .prop_map(|(a, b, c, t, f)| {
            let mut q = robot().stance_q([0.0, 0.0, 0.4, 0.0, 0.0, 0.0]);
            for i in 0..18 {
                q[i] += [0.2, 0.5, 0.6][(i >= 3) as usize + (i >= 6) as usize] * a[i];
            }
            let qd = std::array::from_fn(|i| if i < 3 { 2.0 } else { 10.0 } * b[i]);
            let qdd = std::array::from_fn(|i| 20.0 * c[i]);
            (q, qd, qdd, t.map(|x| 30.0 * x), f.map(|x| 150.0 * x))
        })
}

fn max_abs<'a>(v: impl IntoIterator<Item = &'a f64>) -> f64 {
    v.into_iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// Largest difference relative to the largest entry of `reference`.
fn relative<'a>(
    value: impl IntoIterator<Item = &'a f64>,
    reference: impl IntoIterator<Item = &'a f64>,
) -> f64 {
    let (value, reference): (Vec<f64>, Vec<f64>) =
        (value.into_iter().copied().collect(), reference.into_iter().copied().collect());
    let scale = max_abs(&reference).max(1e-300);
    value.iter().zip(&reference).fold(0.0f64, |m, (a, b)| m.max((a - b).abs())) / scale
}

fn all(q: &State, qd: &State) -> Box<KernelOutputs> {
    let mut out = Box::<KernelOutputs>::default();
    Generated.all(q, qd, &FLAT_GROUND, &mut out);
    out
}

fn rnea(k: &dyn Kernels, q: &State, qd: &State, qdd: &State) -> Box<RneaDerivativeOutputs> {
    let mut out = Box::<RneaDerivativeOutputs>::default();
    k.rnea_derivatives(q, qd, qdd, &mut out);
    out
}

fn factors(
    k: &dyn Kernels,
    q: &State,
    qd: &State,
    tau: &[f64; 12],
    f: &[f64; 12],
) -> Box<ForwardDynamicsParts> {
    let mut out = Box::<ForwardDynamicsParts>::default();
    k.forward_dynamics_parts(q, qd, tau, f, &FLAT_GROUND, &mut out);
    out
}

fn fd_derivatives(
    k: &dyn Kernels,
    q: &State,
    qd: &State,
    tau: &[f64; 12],
    f: &[f64; 12],
) -> Box<FdDerivativeOutputs> {
    let mut out = Box::<FdDerivativeOutputs>::default();
    k.forward_dynamics_derivatives(q, qd, tau, f, &FLAT_GROUND, &mut out);
    out
}

fn forward(q: &State, qd: &State, tau: &[f64; 12], f: &[f64; 12]) -> State {
    let mut qdd = [0.0; 18];
    Generated.forward_dynamics(q, qd, tau, f, &FLAT_GROUND, &mut qdd);
    qdd
}

fn shifted(x: &State, i: usize, h: f64) -> State {
    let mut y = *x;
    y[i] += h;
    y
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Every new kernel, in both builds, equals the generic `f64` algorithms to
    /// 1e-12 of its largest entry (1e-10 for the derivatives, whose generic
    /// forward-dynamics derivatives take a different route: one `LᵀDL` solve
    /// per column, against the composition's solves of all columns at once).
    #[test]
    fn generated_equals_generic((q, qd, qdd, tau, f) in state()) {
        let g = generic();
        let (mut a, mut b, mut c) = ([[0.0; 18]; 18], [[0.0; 18]; 18], [[0.0; 18]; 18]);
        g.mass_matrix_inverse(&q, &mut a);
        Generated.mass_matrix_inverse(&q, &mut b);
        kernels::mass_matrix_inverse_portable(&q, &mut c);
        prop_assert!(relative(b.iter().flatten(), a.iter().flatten()) < 1e-12);
        prop_assert!(relative(c.iter().flatten(), a.iter().flatten()) < 1e-12);

        let (mut x, mut y, mut z) = ([0.0; 18], [0.0; 18], [0.0; 18]);
        g.forward_dynamics(&q, &qd, &tau, &f, &FLAT_GROUND, &mut x);
        Generated.forward_dynamics(&q, &qd, &tau, &f, &FLAT_GROUND, &mut y);
        kernels::forward_dynamics_portable(&q, &qd, &tau, &f, &FLAT_GROUND, &mut z);
        prop_assert!(relative(&y, &x) < 1e-12, "{}", relative(&y, &x));
        prop_assert!(relative(&z, &x) < 1e-12);

        let (fg, fk) = (factors(g, &q, &qd, &tau, &f), factors(&Generated, &q, &qd, &tau, &f));
        let mut fp = Box::<ForwardDynamicsParts>::default();
        kernels::forward_dynamics_parts_portable(&q, &qd, &tau, &f, &FLAT_GROUND, &mut fp);
        for x in [&fk, &fp] {
            prop_assert!(relative(&x.qdd, &fg.qdd) < 1e-12);
            prop_assert!(relative(x.lower.iter().flatten(), fg.lower.iter().flatten()) < 1e-12);
            prop_assert!(relative(&x.inv_diagonal, &fg.inv_diagonal) < 1e-12);
            prop_assert!(relative(x.foot_jacobian.iter().flatten(), fg.foot_jacobian.iter().flatten()) < 1e-12);
            let (u, w) = (&x.contact_force_derivatives, &fg.contact_force_derivatives);
            prop_assert!(relative(u.iter().flatten(), w.iter().flatten()) < 1e-12);
        }
        prop_assert!(relative(&fk.qdd, &y) < 1e-14);

        let (rg, rk) = (rnea(g, &q, &qd, &qdd), rnea(&Generated, &q, &qd, &qdd));
        let mut rp = Box::<RneaDerivativeOutputs>::default();
        kernels::rnea_derivatives_portable(&q, &qd, &qdd, &mut rp);
        for r in [&rk, &rp] {
            prop_assert!(relative(&r.tau, &rg.tau) < 1e-12);
            prop_assert!(relative(r.dtau_dq.iter().flatten(), rg.dtau_dq.iter().flatten()) < 1e-12);
            prop_assert!(relative(r.dtau_dqd.iter().flatten(), rg.dtau_dqd.iter().flatten()) < 1e-12);
        }

        g.contact_force_derivatives(&q, &f, &FLAT_GROUND, &mut a);
        Generated.contact_force_derivatives(&q, &f, &FLAT_GROUND, &mut b);
        kernels::contact_force_derivatives_portable(&q, &f, &FLAT_GROUND, &mut c);
        prop_assert!(relative(b.iter().flatten(), a.iter().flatten()) < 1e-12);
        prop_assert!(relative(c.iter().flatten(), a.iter().flatten()) < 1e-12);

        let (dg, dk) = (fd_derivatives(g, &q, &qd, &tau, &f), fd_derivatives(&Generated, &q, &qd, &tau, &f));
        prop_assert!(relative(&dk.qdd, &dg.qdd) < 1e-12);
        for (name, u, v) in [
            ("dq", dk.dqdd_dq.iter().flatten().collect::<Vec<_>>(), dg.dqdd_dq.iter().flatten().collect::<Vec<_>>()),
            ("dqd", dk.dqdd_dqd.iter().flatten().collect(), dg.dqdd_dqd.iter().flatten().collect()),
            ("dtau", dk.dqdd_dtau.iter().flatten().collect(), dg.dqdd_dtau.iter().flatten().collect()),
            ("dF", dk.dqdd_dforces.iter().flatten().collect(), dg.dqdd_dforces.iter().flatten().collect()),
        ] {
            let e = relative(u, v);
            prop_assert!(e < 1e-10, "{name}: {e}");
        }
    }

    /// The zeros the forward-dynamics derivatives' products skip are zero, in
    /// the generic reference and the kernels: `∂τ/∂q` and `∂(JᵀF)/∂q` in the
    /// base position's columns, and `∂τ/∂q`, `∂τ/∂q̇`, `∂(JᵀF)/∂q` and `J`
    /// in a leg's rows (a foot's for `J`) and another leg's columns: exactly
    /// in the kernels, to 1e-13 of the largest entry in the reference.
    #[test]
    fn the_skipped_entries_are_zero((q, qd, qdd, _tau, f) in state()) {
        let g = generic();
        let other_leg = |row_leg: usize, col: usize| col >= 6 && (col - 6) / 3 != row_leg;
        for (k, tolerance) in [(g as &dyn Kernels, 1e-13), (&Generated, 0.0)] {
            let r = rnea(k, &q, &qd, &qdd);
            let (mut contact, mut jac) = ([[0.0; 18]; 18], [[0.0; 18]; 12]);
            k.contact_force_derivatives(&q, &f, &FLAT_GROUND, &mut contact);
            k.foot_jacobian(&q, &FLAT_GROUND, &mut jac);
            for (name, m) in [("dtau_dq", &r.dtau_dq), ("dtau_dqd", &r.dtau_dqd), ("contact", &contact)] {
                let scale = tolerance * max_abs(m.iter().flatten());
                for (i, row) in m.iter().enumerate() {
                    for (j, x) in row.iter().enumerate() {
                        let skipped = (i >= 6 && other_leg((i - 6) / 3, j)) || (j < 3 && name != "dtau_dqd");
                        prop_assert!(!skipped || x.abs() <= scale, "{name}[{i}][{j}] = {x}");
                    }
                }
            }
            for (r, row) in jac.iter().enumerate() {
                for (j, x) in row.iter().enumerate() {
                    prop_assert!(!other_leg(r / 3, j) || x.abs() <= tolerance * max_abs(jac.iter().flatten()), "J[{r}][{j}] = {x}");
                }
            }
        }
    }

    /// The factors of `forward_dynamics_parts` give the `mass_matrix`
    /// kernel's M (`Lᵀ D L`, to 1e-13 of its largest entry), its contact
    /// Jacobians and `∂(JᵀF)/∂q` the `foot_jacobian` and
    /// `contact_force_derivatives` kernels' (1e-14).
    #[test]
    fn factors_give_mass_matrix((q, qd, _qdd, tau, f) in state()) {
        let x = factors(&Generated, &q, &qd, &tau, &f);
        let mut l = DMatrix::<f64>::identity(18, 18);
        for i in 0..18 {
            for (d, &entry) in x.lower[i].iter().enumerate() {
                match ancestor(i, d) {
                    Some(a) => l[(i, a)] = entry,
                    None => prop_assert_eq!(entry, 0.0),
                }
            }
        }
        let d = DMatrix::from_diagonal(&DVector::from_fn(18, |i, _| 1.0 / x.inv_diagonal[i]));
        let out = all(&q, &qd);
        let m = DMatrix::from_fn(18, 18, |i, k| out.mass_matrix[i][k]);
        let e = (l.transpose() * d * l - &m).abs().max() / m.abs().max();
        prop_assert!(e < 1e-13, "|LᵀDL − M| = {e}");
        prop_assert!(relative(x.foot_jacobian.iter().flatten(), out.foot_jacobian.iter().flatten()) < 1e-14);
        let mut contact = [[0.0; 18]; 18];
        Generated.contact_force_derivatives(&q, &f, &FLAT_GROUND, &mut contact);
        let c = &x.contact_force_derivatives;
        prop_assert!(relative(c.iter().flatten(), contact.iter().flatten()) < 1e-14);
    }

    /// `M · M⁻¹ = I` with the `mass_matrix` kernel's M.
    #[test]
    fn inverse_times_mass_matrix_is_identity((q, ..) in state()) {
        let mut m = [[0.0; 18]; 18];
        let mut inv = [[0.0; 18]; 18];
        Generated.mass_matrix(&q, &mut m);
        Generated.mass_matrix_inverse(&q, &mut inv);
        let (m, inv) = (DMatrix::from_fn(18, 18, |i, j| m[i][j]), DMatrix::from_fn(18, 18, |i, j| inv[i][j]));
        let err = (&m * &inv - DMatrix::identity(18, 18)).abs().max();
        // M's entries span 0.01–45, so the product's rounding is a few ulps of cond(M).
        let cond = m.norm() * inv.norm();
        prop_assert!(err < 1e-14 * cond, "|M M⁻¹ − I| = {err}, cond {cond}");
    }

    /// Forward dynamics inverts inverse dynamics with contact forces: for a
    /// random `q̈` and random forces `F'`, the forces `F = F' + δ` whose base
    /// rows balance `τ = RNEA(q̈)` (`J_bᵀ F = τ_base`, least-norm `δ`) and the
    /// joint torques `τ_j − (Jᵀ F)_j` make `forward_dynamics` return `q̈`
    /// (to rounding: `M (q̈_back − q̈)` within 1e-13 of the largest `τ`).
    #[test]
    fn forward_dynamics_inverts_rnea((q, qd, qdd, _tau, f) in state()) {
        let out = all(&q, &qd);
        let r = rnea(&Generated, &q, &qd, &qdd);
        let j = DMatrix::from_fn(12, 18, |i, k| out.foot_jacobian[i][k]);
        let jb_t = j.columns(0, 6).transpose();
        let f0 = DVector::from_column_slice(&f);
        // Least-norm δ = J_b (J_bᵀ J_b)⁻¹ r, with one step of refinement.
        let gram = (&jb_t * jb_t.transpose()).lu();
        let mut forces = f0.clone();
        for _ in 0..2 {
            let residual = DVector::from_fn(6, |i, _| r.tau[i]) - &jb_t * &forces;
            forces += jb_t.transpose() * gram.solve(&residual).expect("J_b has full rank");
        }
        let jtf = j.transpose() * &forces;
        let tau: [f64; 12] = std::array::from_fn(|k| r.tau[6 + k] - jtf[6 + k]);
        let forces: [f64; 12] = std::array::from_fn(|k| forces[k]);
        let back = forward(&q, &qd, &tau, &forces);
        // Backward error: M (q̈_back − q̈) against the generalized forces; the
        // forward error is that times up to cond(M) (about 1e4 here).
        let m = DMatrix::from_fn(18, 18, |i, k| out.mass_matrix[i][k]);
        let gap = DVector::from_fn(18, |i, _| back[i] - qdd[i]);
        let residual: Vec<f64> = (m * gap).iter().copied().collect();
        let e = max_abs(&residual) / max_abs(&r.tau);
        prop_assert!(e < 1e-13, "backward error {e}");
        // And τ itself is M q̈ + V + G.
        let mq: Vec<f64> = (0..18).map(|i| (0..18).map(|k| out.mass_matrix[i][k] * qdd[k]).sum::<f64>() + out.coriolis[i] + out.gravity[i]).collect();
        prop_assert!(relative(&r.tau, &mq) < 1e-12);
    }

    /// `∂τ/∂q` and `∂τ/∂q̇` equal central differences of the generated τ
    /// (step 1e-6, 1e-6 of the largest entry); `∂q̈/∂q`, `∂q̈/∂q̇`, `∂q̈/∂τ`
    /// and `∂q̈/∂F` equal central differences of the generated forward dynamics.
    #[test]
    fn derivatives_match_finite_differences((q, qd, qdd, tau, f) in state()) {
        let h = 1e-6;
        let r = rnea(&Generated, &q, &qd, &qdd);
        let d = fd_derivatives(&Generated, &q, &qd, &tau, &f);
        let (mut num_q, mut num_qd) = (vec![0.0; 324], vec![0.0; 324]);
        let (mut fd_q, mut fd_qd) = (vec![0.0; 324], vec![0.0; 324]);
        let (mut fd_tau, mut fd_f) = (vec![0.0; 216], vec![0.0; 216]);
        for j in 0..18 {
            let tq = |s: f64| rnea(&Generated, &shifted(&q, j, s), &qd, &qdd).tau;
            let tqd = |s: f64| rnea(&Generated, &q, &shifted(&qd, j, s), &qdd).tau;
            let aq = |s: f64| forward(&shifted(&q, j, s), &qd, &tau, &f);
            let aqd = |s: f64| forward(&q, &shifted(&qd, j, s), &tau, &f);
            let (tp, tm, sp, sm) = (tq(h), tq(-h), tqd(h), tqd(-h));
            let (ap, am, bp, bm) = (aq(h), aq(-h), aqd(h), aqd(-h));
            for i in 0..18 {
                num_q[18 * i + j] = (tp[i] - tm[i]) / (2.0 * h);
                num_qd[18 * i + j] = (sp[i] - sm[i]) / (2.0 * h);
                fd_q[18 * i + j] = (ap[i] - am[i]) / (2.0 * h);
                fd_qd[18 * i + j] = (bp[i] - bm[i]) / (2.0 * h);
            }
        }
        for k in 0..12 {
            let shift12 = |x: &[f64; 12], s: f64| { let mut y = *x; y[k] += s; y };
            let (tp, tm) = (forward(&q, &qd, &shift12(&tau, h), &f), forward(&q, &qd, &shift12(&tau, -h), &f));
            let (fp, fm) = (forward(&q, &qd, &tau, &shift12(&f, h)), forward(&q, &qd, &tau, &shift12(&f, -h)));
            for i in 0..18 {
                fd_tau[12 * i + k] = (tp[i] - tm[i]) / (2.0 * h);
                fd_f[12 * i + k] = (fp[i] - fm[i]) / (2.0 * h);
            }
        }
        for (name, analytic, numeric) in [
            ("dtau/dq", r.dtau_dq.iter().flatten().copied().collect::<Vec<_>>(), num_q),
            ("dtau/dqd", r.dtau_dqd.iter().flatten().copied().collect(), num_qd),
            ("dqdd/dq", d.dqdd_dq.iter().flatten().copied().collect(), fd_q),
            ("dqdd/dqd", d.dqdd_dqd.iter().flatten().copied().collect(), fd_qd),
            ("dqdd/dtau", d.dqdd_dtau.iter().flatten().copied().collect(), fd_tau),
            ("dqdd/dF", d.dqdd_dforces.iter().flatten().copied().collect(), fd_f),
        ] {
            let e = relative(&analytic, &numeric);
            prop_assert!(e < 1e-6, "{name}: {e}");
        }
    }
}
