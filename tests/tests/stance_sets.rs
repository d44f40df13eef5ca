//! The stance-set rows (`pushrec_codegen::stance`) on random states, for every
//! set of two or more feet: the stance feet stay still under `q̈ = S_P β̈ + c_P`,
//! a swing leg's joints are its entries of `β̈`, and `L¹_P β̈ + L²_P` equals the
//! edge moments summed directly over the segments (generic point Jacobians and a
//! finite difference of `J_k q̇`), swing legs included. `verify/` checks the
//! same rows against Pinocchio and CasADi.

use proptest::prelude::*;
use pushrec_codegen::algo::{forward_kinematics, point_jacobian, point_position};
use pushrec_codegen::model::GRAVITY;
use pushrec_codegen::stance::{StanceRows, StanceSet};
use pushrec_codegen::{KernelOutputs, Kernels, Robot, FLAT_GROUND};
use pushrec_generated::Generated;
use std::sync::OnceLock;

fn robot() -> &'static Robot {
    static ROBOT: OnceLock<Robot> = OnceLock::new();
    ROBOT.get_or_init(|| pushrec_generated::built_robot().expect("the built robot loads"))
}

/// Every stance set of two or more feet.
fn sets() -> Vec<StanceSet> {
    (0u8..16).filter_map(|bits| StanceSet::new(std::array::from_fn(|l| bits & (1 << l) != 0)).ok()).collect()
}

fn state() -> impl Strategy<Value = ([f64; 18], [f64; 18])> {
    (prop::array::uniform18(-1.0..1.0f64), prop::array::uniform18(-1.0..1.0f64)).prop_map(|(a, b)| {
        let mut q = robot().stance_q([0.0, 0.0, 0.4, 0.0, 0.0, 0.0]);
        let mut qd = [0.0; 18];
        for i in 0..18 {
            q[i] += [0.2, 0.5, 0.5][(i >= 3) as usize + (i >= 6) as usize] * a[i];
            qd[i] = if i < 3 { 2.0 } else { 8.0 } * b[i];
        }
        (q, qd)
    })
}

fn outputs(q: &[f64; 18], qd: &[f64; 18]) -> Box<KernelOutputs> {
    let mut out = Box::<KernelOutputs>::default();
    Generated.all(q, qd, &FLAT_GROUND, &mut out);
    out
}

fn well_conditioned(o: &KernelOutputs) -> bool {
    (0..4).all(|l| {
        let j = nalgebra::Matrix3::from_fn(|r, c| o.foot_jacobian[3 * l + r][6 + 3 * l + c]);
        let s = j.singular_values();
        s.min() > 1e-2 * s.max()
    })
}

/// Foot row `r`'s acceleration `J_r q̈ + J̇_r q̇` (world, m/s²) at `qdd`.
fn foot_acceleration(o: &KernelOutputs, r: usize, qdd: &[f64; 18]) -> f64 {
    (0..18).map(|c| o.foot_jacobian[r][c] * qdd[c]).sum::<f64>() + o.foot_bias[r]
}

fn qdd_of(rows: &StanceRows, acc: &[f64]) -> [f64; 18] {
    std::array::from_fn(|v| {
        (0..rows.dim).map(|b| rows.stance_map[v][b] * acc[b]).sum::<f64>() + rows.stance_offset[v]
    })
}

/// `Σ_k e · (p_k − P_j) × m_k (g − a_k)` for every support edge, evaluated directly.
fn direct_edge_moments(
    q: &[f64; 18],
    qd: &[f64; 18],
    qdd: &[f64; 18],
    rows: &StanceRows,
    feet: &[[f64; 3]; 4],
) -> Vec<f64> {
    let model = &robot().model;
    let h = 1e-6;
    let advance = |s: f64| -> [f64; 18] { std::array::from_fn(|i| q[i] + s * qd[i]) };
    let (kin, kin_p, kin_m) = (
        forward_kinematics(model, q),
        forward_kinematics(model, &advance(h)),
        forward_kinematics(model, &advance(-h)),
    );
    (0..rows.edge_count)
        .map(|e| {
            let (i, j) = rows.edges[e];
            let (pi, pj) = (feet[i], feet[j]);
            let d = [pi[0] - pj[0], pi[1] - pj[1], pi[2] - pj[2]];
            let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            let dir = d.map(|x| x / n);
            model
                .segments
                .iter()
                .map(|&k| {
                    let body = &model.bodies[k];
                    let p = point_position(&kin, k, body.mass.com).0;
                    let jk = point_jacobian(model, &kin, k, body.mass.com);
                    let (jp, jm) = (
                        point_jacobian(model, &kin_p, k, body.mass.com),
                        point_jacobian(model, &kin_m, k, body.mass.com),
                    );
                    let a: Vec<f64> = (0..3)
                        .map(|r| {
                            (0..18)
                                .map(|c| jk[r][c] * qdd[c] + (jp[r][c] - jm[r][c]) / (2.0 * h) * qd[c])
                                .sum()
                        })
                        .collect();
                    let f: Vec<f64> = (0..3).map(|r| body.mass.mass * (GRAVITY[r] - a[r])).collect();
                    let r = [p[0] - pj[0], p[1] - pj[1], p[2] - pj[2]];
                    let cross =
                        [r[1] * f[2] - r[2] * f[1], r[2] * f[0] - r[0] * f[2], r[0] * f[1] - r[1] * f[0]];
                    dir[0] * cross[0] + dir[1] * cross[1] + dir[2] * cross[2]
                })
                .sum()
        })
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn stance_feet_stay_and_swing_joints_follow_beta(
        (q, qd) in state(),
        acc in prop::array::uniform12(-5.0..5.0f64),
    ) {
        let o = outputs(&q, &qd);
        prop_assume!(well_conditioned(&o));
        for set in sets() {
            let rows = StanceRows::new(&o, set);
            prop_assert_eq!(rows.dim, set.dim());
            let qdd = qdd_of(&rows, &acc);
            prop_assert_eq!(&qdd[..6], &acc[..6]);
            for leg in 0..4 {
                match set.beta_column(leg) {
                    Some(first) => prop_assert_eq!(&qdd[6 + 3 * leg..9 + 3 * leg], &acc[first..first + 3]),
                    None => for r in 3 * leg..3 * leg + 3 {
                        let foot_acc = foot_acceleration(&o, r, &qdd);
                        let scale = 1.0 + qdd.iter().fold(0.0f64, |m, x| m.max(x.abs()));
                        prop_assert!(foot_acc.abs() <= 1e-10 * scale, "set {} foot {}: {}", set, leg + 1, foot_acc);
                    },
                }
            }
        }
    }

    #[test]
    fn edge_rows_equal_the_direct_moment_sum(
        (q, qd) in state(),
        acc in prop::array::uniform12(-5.0..5.0f64),
    ) {
        let o = outputs(&q, &qd);
        prop_assume!(well_conditioned(&o));
        for set in sets() {
            let rows = StanceRows::new(&o, set);
            let direct = direct_edge_moments(&q, &qd, &qdd_of(&rows, &acc), &rows, &o.feet);
            for (e, moment) in direct.iter().enumerate() {
                let affine = rows.edge_moment(e, &acc);
                prop_assert!((affine - moment).abs() <= 1e-5 * (1.0 + moment.abs()),
                    "set {} edge {}: {} vs {}", set, e, affine, moment);
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    /// `damp_feet`: each stance foot's acceleration `J q̈ + J̇ q̇` with
    /// `q̈ = S β̈ + c` is `−D · J q̇`, the swing joints still follow β, and
    /// the edge rows still equal the moment sum of that q̈.
    #[test]
    fn damped_stance_feet_decelerate_at_the_damping_rate(
        (q, qd) in state(),
        acc in prop::array::uniform12(-5.0..5.0f64),
        damping in 1.0..400.0f64,
    ) {
        let o = outputs(&q, &qd);
        prop_assume!(well_conditioned(&o));
        for set in sets() {
            let mut rows = StanceRows::new(&o, set);
            rows.damp_feet(&o, &qd, damping);
            let qdd = qdd_of(&rows, &acc);
            let scale = 1.0 + qdd.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            for leg in (0..4).filter(|&l| set.in_stance(l)) {
                for r in 3 * leg..3 * leg + 3 {
                    let foot_acc = foot_acceleration(&o, r, &qdd);
                    let velocity: f64 = (0..18).map(|c| o.foot_jacobian[r][c] * qd[c]).sum();
                    prop_assert!((foot_acc + damping * velocity).abs() <= 1e-9 * scale * (1.0 + damping),
                        "set {} foot {}: {} vs {}", set, leg + 1, foot_acc, -damping * velocity);
                }
            }
            for leg in (0..4).filter(|&l| !set.in_stance(l)) {
                let first = set.beta_column(leg).expect("a swing leg's β columns");
                prop_assert_eq!(&qdd[6 + 3 * leg..9 + 3 * leg], &acc[first..first + 3]);
            }
            let direct = direct_edge_moments(&q, &qd, &qdd, &rows, &o.feet);
            for (e, moment) in direct.iter().enumerate() {
                let affine = rows.edge_moment(e, &acc);
                prop_assert!((affine - moment).abs() <= 1e-5 * (1.0 + moment.abs()),
                    "set {} edge {}: {} vs {}", set, e, affine, moment);
            }
        }
    }
}

/// With all four feet down the rows are the four-foot kernel's, bit for bit,
/// and the wrench-map route gives the same edge rows to rounding.
#[test]
fn all_four_feet_are_the_four_foot_kernel() {
    let q = robot().stance_q([0.05, -0.02, 0.4, 0.1, -0.05, 0.2]);
    let qd: [f64; 18] = std::array::from_fn(|i| 0.3 * ((i as f64) * 0.7).sin());
    let o = outputs(&q, &qd);
    let rows = StanceRows::new(&o, StanceSet::ALL);
    for v in 0..18 {
        assert_eq!(rows.stance_map[v][..6], o.stance_map[v]);
        assert!(rows.stance_map[v][6..].iter().all(|&x| x == 0.0));
    }
    assert_eq!(rows.stance_offset, o.stance_offset);
    for e in 0..4 {
        assert_eq!(rows.edge_gain[e][..6], o.edge_gain[e]);
    }
    assert_eq!(rows.edge_offset, o.edge_offset);
    // The wrench-map route (the triangle 123) against the four-foot kernel's edge rows.
    let acc = [0.3, -0.2, 0.5, 1.0, -0.7, 0.4];
    let triangle = StanceRows::new(&o, "123".parse().unwrap());
    let mut acc12 = [0.0; 12];
    acc12[..6].copy_from_slice(&acc);
    let qdd_triangle = qdd_of(&triangle, &acc12);
    // RF's joints at the four-foot map's accelerations: the triangle's edges 23 and 12 then equal the four-foot ones.
    let four = qdd_of(&rows, &acc12);
    acc12[6..9].copy_from_slice(&four[15..18]);
    let qdd_pinned = qdd_of(&triangle, &acc12);
    assert_eq!(&qdd_pinned[..15], &qdd_triangle[..15]);
    for (e4, e3) in [(2, 1), (3, 2)] {
        let (m4, m3) = (rows.edge_moment(e4, &acc), triangle.edge_moment(e3, &acc12));
        assert!((m4 - m3).abs() <= 1e-9 * (1.0 + m4.abs()), "edge {e4}: {m4} vs {m3}");
    }
}
