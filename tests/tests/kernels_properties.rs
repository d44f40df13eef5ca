//! Properties of the generated kernels on random states (proptest): agreement
//! with the generic reference, physics identities, and finite differences.

use proptest::prelude::*;
use pushrec_codegen::algo::{forward_kinematics, point_jacobian, point_position};
use pushrec_codegen::model::{EDGES, GRAVITY};
use pushrec_codegen::reference::GenericKernels;
use pushrec_codegen::{KernelOutputs, Kernels, Robot, FLAT_GROUND};
use pushrec_generated::{kernels, Generated};
use std::sync::OnceLock;

fn robot() -> &'static Robot {
    static ROBOT: OnceLock<Robot> = OnceLock::new();
    ROBOT.get_or_init(|| pushrec_generated::built_robot().expect("the built robot loads"))
}

/// A random state near the stance: joints ±0.6 rad about it, base angles ±0.5 rad,
/// joint rates up to 10 rad/s, base rates up to 2 m/s.
fn state() -> impl Strategy<Value = ([f64; 18], [f64; 18])> {
    (prop::array::uniform18(-1.0..1.0f64), prop::array::uniform18(-1.0..1.0f64)).prop_map(|(a, b)| {
        let mut q = robot().stance_q([0.0, 0.0, 0.4, 0.0, 0.0, 0.0]);
        let mut qd = [0.0; 18];
        for i in 0..18 {
            q[i] += if i < 3 {
                0.2
            } else if i < 6 {
                0.5
            } else {
                0.6
            } * a[i];
            qd[i] = if i < 3 { 2.0 } else { 10.0 } * b[i];
        }
        (q, qd)
    })
}

fn eval(k: &dyn Kernels, q: &[f64; 18], qd: &[f64; 18]) -> Box<KernelOutputs> {
    let mut out = Box::<KernelOutputs>::default();
    k.all(q, qd, &FLAT_GROUND, &mut out);
    out
}

fn flat(o: &KernelOutputs) -> Vec<(&'static str, Vec<f64>)> {
    vec![
        ("M", o.mass_matrix.iter().flatten().copied().collect()),
        ("V", o.coriolis.to_vec()),
        ("G", o.gravity.to_vec()),
        ("feet", o.feet.iter().flatten().copied().collect()),
        ("J", o.foot_jacobian.iter().flatten().copied().collect()),
        ("Jdot_qd", o.foot_bias.to_vec()),
        ("S", o.stance_map.iter().flatten().copied().collect()),
        ("c", o.stance_offset.to_vec()),
        ("L1", o.edge_gain.iter().flatten().copied().collect()),
        ("L2", o.edge_offset.to_vec()),
        ("W", o.wrench_gain.iter().flatten().copied().collect()),
        ("W0", o.wrench_offset.to_vec()),
    ]
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// Leg Jacobians well away from singular, so S and L are well scaled.
fn well_conditioned(o: &KernelOutputs) -> bool {
    (0..4).all(|l| {
        let j = nalgebra::Matrix3::from_fn(|r, c| o.foot_jacobian[3 * l + r][6 + 3 * l + c]);
        let s = j.singular_values();
        s.min() > 1e-3 * s.max()
    })
}

/// `q + h·qd` for finite differences along the motion.
fn advance(q: &[f64; 18], qd: &[f64; 18], h: f64) -> [f64; 18] {
    std::array::from_fn(|i| q[i] + h * qd[i])
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn generated_equals_generic((q, qd) in state()) {
        let generic = GenericKernels::new(robot());
        let (a, b) = (eval(&Generated, &q, &qd), eval(&generic, &q, &qd));
        for ((name, x), (_, y)) in flat(&a).iter().zip(flat(&b).iter()) {
            let scale = max_abs(y).max(1e-300);
            let err = x.iter().zip(y).fold(0.0f64, |m, (u, v)| m.max((u - v).abs()));
            prop_assert!(err <= 1e-12 * scale, "{}: {} vs scale {}", name, err, scale);
        }
    }

    /// The portable build (no FMA), which CPUs without AVX + FMA run, against the generic reference.
    #[test]
    fn portable_build_equals_generic((q, qd) in state()) {
        let generic = GenericKernels::new(robot());
        let mut a = Box::<KernelOutputs>::default();
        kernels::all_portable(&q, &qd, &FLAT_GROUND, &mut a);
        let b = eval(&generic, &q, &qd);
        for ((name, x), (_, y)) in flat(&a).iter().zip(flat(&b).iter()) {
            let scale = max_abs(y).max(1e-300);
            let err = x.iter().zip(y).fold(0.0f64, |m, (u, v)| m.max((u - v).abs()));
            prop_assert!(err <= 1e-12 * scale, "{}: {} vs scale {}", name, err, scale);
        }
    }

    #[test]
    fn mass_matrix_is_symmetric_positive_definite((q, _qd) in state()) {
        let mut m = [[0.0; 18]; 18];
        Generated.mass_matrix(&q, &mut m);
        let mat = nalgebra::SMatrix::<f64, 18, 18>::from_fn(|i, j| m[i][j]);
        prop_assert!((mat - mat.transpose()).abs().max() <= 1e-12 * mat.abs().max());
        prop_assert!(mat.cholesky().is_some());
        let eig = mat.symmetric_eigenvalues();
        prop_assert!(eig.min() > 0.0);
    }

    /// The energy identity `q̇ᵀ(½ Ṁ q̇ − V) = 0`, with `Ṁ` by central differences.
    #[test]
    fn coriolis_satisfies_the_energy_identity((q, qd) in state()) {
        let h = 1e-6;
        let (mut mp, mut mm) = ([[0.0; 18]; 18], [[0.0; 18]; 18]);
        Generated.mass_matrix(&advance(&q, &qd, h), &mut mp);
        Generated.mass_matrix(&advance(&q, &qd, -h), &mut mm);
        let mut v = [0.0; 18];
        Generated.coriolis(&q, &qd, &mut v);
        let mut half_mdot = 0.0;
        let mut scale = 0.0;
        for i in 0..18 {
            for j in 0..18 {
                let term = 0.5 * qd[i] * (mp[i][j] - mm[i][j]) / (2.0 * h) * qd[j];
                half_mdot += term;
                scale += term.abs();
            }
        }
        let qv: f64 = (0..18).map(|i| qd[i] * v[i]).sum();
        prop_assert!((half_mdot - qv).abs() <= 1e-6 * scale.max(1.0), "{} vs {}", half_mdot, qv);
    }

    #[test]
    fn foot_jacobian_matches_finite_differences((q, qd) in state()) {
        let h = 1e-6;
        let (mut fp, mut fm) = ([[0.0; 3]; 4], [[0.0; 3]; 4]);
        Generated.feet(&advance(&q, &qd, h), &FLAT_GROUND, &mut fp);
        Generated.feet(&advance(&q, &qd, -h), &FLAT_GROUND, &mut fm);
        let mut j = [[0.0; 18]; 12];
        Generated.foot_jacobian(&q, &FLAT_GROUND, &mut j);
        for r in 0..12 {
            let fd = (fp[r / 3][r % 3] - fm[r / 3][r % 3]) / (2.0 * h);
            let jq: f64 = (0..18).map(|c| j[r][c] * qd[c]).sum();
            prop_assert!((fd - jq).abs() <= 1e-6 * (1.0 + jq.abs()), "row {}: {} vs {}", r, fd, jq);
        }
    }

    #[test]
    fn foot_bias_matches_finite_differences((q, qd) in state()) {
        let h = 1e-6;
        let (mut jp, mut jm) = ([[0.0; 18]; 12], [[0.0; 18]; 12]);
        Generated.foot_jacobian(&advance(&q, &qd, h), &FLAT_GROUND, &mut jp);
        Generated.foot_jacobian(&advance(&q, &qd, -h), &FLAT_GROUND, &mut jm);
        let mut bias = [0.0; 12];
        Generated.foot_bias(&q, &qd, &FLAT_GROUND, &mut bias);
        for r in 0..12 {
            let fd: f64 = (0..18).map(|c| (jp[r][c] - jm[r][c]) / (2.0 * h) * qd[c]).sum();
            prop_assert!((fd - bias[r]).abs() <= 1e-5 * (1.0 + bias[r].abs()), "row {}: {} vs {}", r, fd, bias[r]);
        }
    }

    /// `S` keeps the feet still: `J S = 0` and `J c + J̇ q̇ = 0`.
    #[test]
    fn stance_map_holds_the_feet((q, qd) in state()) {
        let o = eval(&Generated, &q, &qd);
        prop_assume!(well_conditioned(&o));
        for r in 0..12 {
            let row = &o.foot_jacobian[r];
            let scale = 1.0 + max_abs(&o.stance_map.iter().flatten().copied().collect::<Vec<_>>());
            for b in 0..6 {
                let js: f64 = (0..18).map(|c| row[c] * o.stance_map[c][b]).sum();
                prop_assert!(js.abs() <= 1e-11 * scale);
            }
            let jc: f64 = (0..18).map(|c| row[c] * o.stance_offset[c]).sum::<f64>() + o.foot_bias[r];
            prop_assert!(jc.abs() <= 1e-10 * (1.0 + max_abs(&o.stance_offset)) * (1.0 + o.foot_bias[r].abs()));
        }
    }

    /// `L¹β̈ + L²` against the moment sum evaluated directly: segment CoM
    /// accelerations from the generic point Jacobians and a finite difference
    /// of `J_k q̇` along the motion, with `q̈ = Sβ̈ + c`.
    #[test]
    fn edge_rows_equal_the_direct_moment_sum((q, qd) in state(), acc in prop::array::uniform6(-5.0..5.0f64)) {
        let model = &robot().model;
        let o = eval(&Generated, &q, &qd);
        prop_assume!(well_conditioned(&o));
        let qdd: Vec<f64> = (0..18).map(|i| (0..6).map(|b| o.stance_map[i][b] * acc[b]).sum::<f64>() + o.stance_offset[i]).collect();
        let h = 1e-6;
        let (kin, kin_p, kin_m) = (forward_kinematics(model, &q), forward_kinematics(model, &advance(&q, &qd, h)), forward_kinematics(model, &advance(&q, &qd, -h)));
        let g = GRAVITY;
        for (e, &(i, j)) in EDGES.iter().enumerate() {
            let (pi, pj) = (o.feet[i], o.feet[j]);
            let d: Vec<f64> = (0..3).map(|k| pi[k] - pj[k]).collect();
            let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            let dir = [d[0] / n, d[1] / n, d[2] / n];
            let mut moment = 0.0;
            for &k in &model.segments {
                let body = &model.bodies[k];
                let p = point_position(&kin, k, body.mass.com).0;
                let jk = point_jacobian(model, &kin, k, body.mass.com);
                let (jp, jm) = (point_jacobian(model, &kin_p, k, body.mass.com), point_jacobian(model, &kin_m, k, body.mass.com));
                let a: Vec<f64> = (0..3).map(|r| (0..18).map(|c| jk[r][c] * qdd[c] + (jp[r][c] - jm[r][c]) / (2.0 * h) * qd[c]).sum()).collect();
                let f: Vec<f64> = (0..3).map(|r| body.mass.mass * (g[r] - a[r])).collect();
                let r = [p[0] - pj[0], p[1] - pj[1], p[2] - pj[2]];
                let cross = [r[1] * f[2] - r[2] * f[1], r[2] * f[0] - r[0] * f[2], r[0] * f[1] - r[1] * f[0]];
                moment += dir[0] * cross[0] + dir[1] * cross[1] + dir[2] * cross[2];
            }
            let affine: f64 = (0..6).map(|b| o.edge_gain[e][b] * acc[b]).sum::<f64>() + o.edge_offset[e];
            prop_assert!((affine - moment).abs() <= 1e-5 * (1.0 + moment.abs()), "edge {}: {} vs {}", e, affine, moment);
        }
    }

    /// Each kernel called on its own (as the simulator calls them) equals its
    /// part of the fused `all`, which `verify/` checks against Pinocchio and
    /// CasADi; for the generated and the generic kernels.
    #[test]
    fn standalone_kernels_equal_the_fused_all((q, qd) in state()) {
        let generic = GenericKernels::new(robot());
        for (name, k) in [("generated", &Generated as &dyn Kernels), ("generic", &generic)] {
            let fused = eval(k, &q, &qd);
            let mut one = Box::<KernelOutputs>::default();
            k.mass_matrix(&q, &mut one.mass_matrix);
            k.coriolis(&q, &qd, &mut one.coriolis);
            k.gravity(&q, &mut one.gravity);
            k.feet(&q, &FLAT_GROUND, &mut one.feet);
            k.foot_jacobian(&q, &FLAT_GROUND, &mut one.foot_jacobian);
            k.foot_bias(&q, &qd, &FLAT_GROUND, &mut one.foot_bias);
            k.stance_map(&q, &qd, &FLAT_GROUND, &mut one.stance_map, &mut one.stance_offset);
            k.edge_rows(&q, &qd, &FLAT_GROUND, &mut one.edge_gain, &mut one.edge_offset);
            // The wrench map has no kernel of its own: it exists for the stance sets' edge rows.
            (one.wrench_gain, one.wrench_offset) = (fused.wrench_gain, fused.wrench_offset);
            for ((kernel, x), (_, y)) in flat(&one).iter().zip(flat(&fused).iter()) {
                let scale = max_abs(y).max(1e-300);
                let err = x.iter().zip(y).fold(0.0f64, |m, (u, v)| m.max((u - v).abs()));
                prop_assert!(err <= 1e-12 * scale, "{} {}: standalone differs from all by {} (scale {})", name, kernel, err, scale);
            }
        }
    }

    /// `S` and `c` against a direct solve of the held-feet constraint: the base
    /// block of `S` is the identity and that of `c` zero, and the leg blocks
    /// are `−J_legs⁻¹ J_base` and `−J_legs⁻¹ J̇q̇`.
    #[test]
    fn stance_map_is_the_direct_solve_of_the_held_feet((q, qd) in state()) {
        let o = eval(&Generated, &q, &qd);
        prop_assume!(well_conditioned(&o));
        let j_legs = nalgebra::SMatrix::<f64, 12, 12>::from_fn(|r, c| o.foot_jacobian[r][6 + c]);
        let j_base = nalgebra::SMatrix::<f64, 12, 6>::from_fn(|r, c| o.foot_jacobian[r][c]);
        let lu = j_legs.lu();
        let s_legs = -lu.solve(&j_base).expect("legs not singular");
        let c_legs = -lu.solve(&nalgebra::SVector::<f64, 12>::from(o.foot_bias)).expect("legs not singular");
        for r in 0..6 {
            for b in 0..6 {
                prop_assert_eq!(o.stance_map[r][b], if r == b { 1.0 } else { 0.0 }, "S[{}][{}]", r, b);
            }
            prop_assert_eq!(o.stance_offset[r], 0.0, "c[{}]", r);
        }
        let scale_s = 1.0 + s_legs.amax();
        let scale_c = 1.0 + c_legs.amax();
        for r in 0..12 {
            for b in 0..6 {
                prop_assert!((o.stance_map[6 + r][b] - s_legs[(r, b)]).abs() <= 1e-10 * scale_s, "S[{}][{}]", 6 + r, b);
            }
            prop_assert!((o.stance_offset[6 + r] - c_legs[r]).abs() <= 1e-10 * scale_c, "c[{}]", 6 + r);
        }
    }

    /// `V` against Lagrange's equations with `M` alone:
    /// `V_i = Σ_j Ṁ_ij q̇_j − ½ q̇ᵀ (∂M/∂q_i) q̇`, derivatives by central
    /// differences. Unlike the energy identity this sees every component of V.
    #[test]
    fn coriolis_follows_from_the_mass_matrix((q, qd) in state()) {
        let h = 1e-6;
        let m_at = |q: &[f64; 18]| {
            let mut m = [[0.0; 18]; 18];
            Generated.mass_matrix(q, &mut m);
            m
        };
        let (mp, mm) = (m_at(&advance(&q, &qd, h)), m_at(&advance(&q, &qd, -h)));
        let mut v = [0.0; 18];
        Generated.coriolis(&q, &qd, &mut v);
        let scale = 1.0 + max_abs(&v);
        for i in 0..18 {
            let mdot_qd: f64 = (0..18).map(|j| (mp[i][j] - mm[i][j]) / (2.0 * h) * qd[j]).sum();
            let (mut qp, mut qm) = (q, q);
            qp[i] += h;
            qm[i] -= h;
            let (dp, dm) = (m_at(&qp), m_at(&qm));
            let quadratic: f64 = (0..18)
                .flat_map(|j| (0..18).map(move |k| (j, k)))
                .map(|(j, k)| qd[j] * (dp[j][k] - dm[j][k]) / (2.0 * h) * qd[k])
                .sum();
            let reference = mdot_qd - 0.5 * quadratic;
            prop_assert!((v[i] - reference).abs() <= 1e-6 * scale, "V[{}] = {} vs Lagrange {}", i, v[i], reference);
        }
    }
}
