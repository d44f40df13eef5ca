//! The reduced dynamics, formed leg by leg, against the dense products of the
//! paper's definitions (`Sᵀ M S`, `Sᵀ (M c + V + G)`, the minimum-norm
//! solutions from their KKT systems) on random states, and the internal-force basis
//! against its definition (orthonormal, no net wrench on the base).

use nalgebra::{SMatrix, SVector};
use pushrec_codegen::{KernelOutputs, Kernels, FLAT_GROUND};
use pushrec_control::reduced::Reduced;
use pushrec_control::TorqueLaw;
use pushrec_generated::Generated;

/// Stance states of the built robot: joints and base moved by up to ±0.2, rates up to ±1.
fn states() -> Vec<([f64; 18], [f64; 18])> {
    let robot = pushrec_generated::built_robot().expect("the built robot loads");
    let mut seed = 0x2545_f491_4f6c_dd1d_u64;
    let mut uniform = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    (0..50)
        .map(|_| {
            let mut q = robot.stance_q([0.0; 6]);
            q.iter_mut().for_each(|v| *v += 0.2 * uniform());
            (q, std::array::from_fn(|_| uniform()))
        })
        .collect()
}

fn relative(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(1.0_f64, |m, v| m.max(v.abs()));
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max) / scale
}

/// `(Aᵀ)⁺`, the minimum-norm solution map of `Aᵀ y = r`, from the KKT system
/// `[I A; Aᵀ 0] [y; λ] = [0; r]` solved by LU (no normal equations).
fn pinv(a: &SMatrix<f64, 12, 6>) -> SMatrix<f64, 12, 6> {
    let mut kkt = SMatrix::<f64, 18, 18>::zeros();
    kkt.fixed_view_mut::<12, 12>(0, 0).fill_with_identity();
    kkt.fixed_view_mut::<12, 6>(0, 12).copy_from(a);
    kkt.fixed_view_mut::<6, 12>(12, 0).copy_from(&a.transpose());
    let inverse = kkt.try_inverse().expect("full column rank");
    inverse.fixed_view::<12, 6>(0, 12).into_owned()
}

/// The kernels at the nominal stance with RH's base columns of the foot
/// Jacobian replaced by LF's: two stance feet on one point.
fn rh_on_lf() -> Box<KernelOutputs> {
    let robot = pushrec_generated::built_robot().expect("the built robot loads");
    let mut k = Box::<KernelOutputs>::default();
    Generated.all(&robot.stance_q([0.0; 6]), &[0.0; 18], &FLAT_GROUND, &mut k);
    for row in 0..3 {
        let lf = k.foot_jacobian[row];
        k.foot_jacobian[6 + row][..6].copy_from_slice(&lf[..6]);
    }
    k
}

#[test]
fn structured_assembly_equals_the_dense_products() {
    let mut k = Box::<KernelOutputs>::default();
    let mut worst = 0.0_f64;
    for (q, qd) in states() {
        Generated.all(&q, &qd, &FLAT_GROUND, &mut k);
        let r = Reduced::new(&k);
        let m = SMatrix::<f64, 18, 18>::from_fn(|i, j| k.mass_matrix[i][j]);
        let s = SMatrix::<f64, 18, 6>::from_fn(|i, j| k.stance_map[i][j]);
        let c = SVector::<f64, 18>::from_fn(|i, _| k.stance_offset[i]);
        let h = m * c + SVector::<f64, 18>::from_fn(|i, _| k.coriolis[i] + k.gravity[i]);
        let checks = [
            relative((m * s).as_slice(), r.ms.as_slice()),
            relative(h.as_slice(), r.h.as_slice()),
            relative((s.transpose() * m * s).as_slice(), r.mass.as_slice()),
            relative((s.transpose() * h).as_slice(), r.bias.as_slice()),
        ];
        // Eq. 23 and the paper law with pseudo-inverses from the SVD.
        let j_base = SMatrix::<f64, 12, 6>::from_fn(|i, j| k.foot_jacobian[i][j]);
        let forces = r.min_norm_forces().expect("the stance spans the base wrench");
        let ms_base = (m * s).fixed_rows::<6>(0).into_owned();
        let f_gain = pinv(&j_base) * ms_base;
        let f_offset = pinv(&j_base) * h.fixed_rows::<6>(0);
        let s_legs = s.fixed_rows::<12>(6).into_owned();
        let paper = r.torques(TorqueLaw::Paper, &forces).expect("paper torques");
        let t_gain = pinv(&s_legs) * (s.transpose() * m * s);
        let t_offset = pinv(&s_legs) * (s.transpose() * h);
        // τ = M_a q̈ + h_a − J_aᵀ F with the full 12 × 12 leg block.
        let j_legs = SMatrix::<f64, 12, 12>::from_fn(|i, j| k.foot_jacobian[i][6 + j]);
        let realised = r.torques_realising(&forces);
        let legs_gain = (m * s).fixed_rows::<12>(6) - j_legs.transpose() * forces.gain;
        let legs_offset = h.fixed_rows::<12>(6) - j_legs.transpose() * forces.offset;
        let more = [
            relative(f_gain.as_slice(), forces.gain.as_slice()),
            relative(f_offset.as_slice(), forces.offset.as_slice()),
            relative(t_gain.as_slice(), paper.gain.as_slice()),
            relative(t_offset.as_slice(), paper.offset.as_slice()),
            relative(legs_gain.as_slice(), realised.gain.as_slice()),
            relative(legs_offset.as_slice(), realised.offset.as_slice()),
        ];
        worst = checks.iter().chain(&more).fold(worst, |w, &e| w.max(e));
    }
    assert!(worst < 1e-12, "worst relative difference {worst:e}");
}

#[test]
fn internal_force_basis_is_orthonormal_and_wrench_free() {
    let mut k = Box::<KernelOutputs>::default();
    for (q, qd) in states() {
        Generated.all(&q, &qd, &FLAT_GROUND, &mut k);
        let r = Reduced::new(&k);
        let n = r.internal_force_basis::<6>().expect("full-rank support");
        let gram = n.transpose() * n - SMatrix::<f64, 6, 6>::identity();
        let wrench = r.j_base.transpose() * n;
        assert!(gram.amax() < 1e-13, "NᵀN − I = {:e}", gram.amax());
        assert!(wrench.amax() < 1e-12 * r.j_base.amax(), "J_uaᵀ N = {:e}", wrench.amax());
    }
}

#[test]
fn a_rank_deficient_support_has_no_basis_and_no_forces() {
    let robot = pushrec_generated::built_robot().expect("the built robot loads");
    let mut k = Box::<KernelOutputs>::default();
    Generated.all(&robot.stance_q([0.0; 6]), &[0.0; 18], &FLAT_GROUND, &mut k);
    // Every foot at the same point: the feet cannot resist a moment about it.
    for row in 0..12 {
        let foot0 = k.foot_jacobian[row % 3];
        k.foot_jacobian[row][..6].copy_from_slice(&foot0[..6]);
    }
    let r = Reduced::new(&k);
    assert!(r.min_norm_forces().is_none());
    assert!(r.internal_force_basis::<6>().is_none());
}

/// Three feet down (RF in the air): the basis has 3P − 6 = 3 orthonormal
/// columns with no net wrench on the base and nothing on RF, the minimum-norm
/// forces put nothing on RF and balance the base rows; with RH moved onto LF
/// the two remaining points cannot resist a moment about their line.
#[test]
fn a_triangle_has_three_internal_forces_and_a_degenerate_one_none() {
    use pushrec_codegen::stance::{StanceRows, StanceSet};
    let set: StanceSet = "123".parse().unwrap();
    let mut k = Box::<KernelOutputs>::default();
    for (q, qd) in states().into_iter().take(10) {
        Generated.all(&q, &qd, &FLAT_GROUND, &mut k);
        let rows = StanceRows::new(&k, set);
        let mut r = Reduced::<9>::zeros();
        r.update(&k, &rows);
        let n = r.internal_force_basis::<3>().expect("a triangle spans the base wrench");
        assert!(
            relative((n.transpose() * n).as_slice(), SMatrix::<f64, 3, 3>::identity().as_slice()) < 1e-12
        );
        assert!(relative((r.j_base.transpose() * n).as_slice(), &[0.0; 18]) < 1e-12);
        assert!(n.fixed_rows::<3>(9).iter().all(|&x| x == 0.0), "nothing on RF");
        let forces = r.min_norm_forces().expect("forces");
        assert!(forces
            .gain
            .fixed_rows::<3>(9)
            .iter()
            .chain(forces.offset.fixed_rows::<3>(9).iter())
            .all(|&x| x == 0.0));
        // Base rows of the dynamics: M_u S β̈ + h_u = J_uᵀ F for any β̈.
        let acc = SVector::<f64, 9>::from_fn(|i, _| 0.3 * (i as f64 - 4.0));
        let lhs = r.ms.fixed_rows::<6>(0) * acc + r.h.fixed_rows::<6>(0);
        let rhs = r.j_base.transpose() * forces.at(&acc);
        assert!(relative(rhs.as_slice(), lhs.as_slice()) < 1e-10, "{lhs} vs {rhs}");
    }
    let k = rh_on_lf();
    let mut r = Reduced::<9>::zeros();
    r.update(&k, &StanceRows::new(&k, set));
    assert!(r.min_norm_forces().is_none());
    assert!(r.internal_force_basis::<3>().is_none());
}

/// Two feet down: the line support's twist is one the planted feet allow
/// (`J_ua u = 0`), its internal force exerts no net wrench, and for any β̈ on
/// the equality row the line forces realise the base rows of the dynamics
/// (`J_uaᵀ F = M_u S β̈ + h_u`), nothing on the swing feet; off the equality
/// no force can (the residual is the equality's own). Two feet on one point
/// (LF's Jacobian copied onto RH) have no line support.
#[test]
fn a_line_support_allows_its_twist_and_realises_the_base_rows_on_its_equality() {
    use pushrec_codegen::stance::{StanceRows, StanceSet};
    let mut k = Box::<KernelOutputs>::default();
    for written in ["13", "24", "12"] {
        let set: StanceSet = written.parse().unwrap();
        for (q, qd) in states().into_iter().take(10) {
            Generated.all(&q, &qd, &FLAT_GROUND, &mut k);
            let mut r = Reduced::<12>::zeros();
            r.update(&k, &StanceRows::new(&k, set));
            let line = r.line_support().expect("two distinct feet");
            assert!(
                (line.twist.norm() - 1.0).abs() < 1e-12 && (line.internal_force.norm() - 1.0).abs() < 1e-12
            );
            assert!((r.j_base * line.twist).norm() < 1e-9, "{written}: the twist moves a planted foot");
            assert!((r.j_base.transpose() * line.internal_force).norm() < 1e-9, "{written}: a net wrench");
            let forces = r.line_forces(&line).expect("forces");
            let gain = SVector::<f64, 12>::from_fn(|i, _| line.equality_gain[i]);
            let mut acc = SVector::<f64, 12>::from_fn(|i, _| 0.3 * (i as f64 - 5.0));
            let off = gain.dot(&acc) - line.equality_bound;
            let on = acc - gain * (off / gain.norm_squared());
            let base_rows = |a: &SVector<f64, 12>| r.ms.fixed_rows::<6>(0) * a + r.h.fixed_rows::<6>(0);
            let realised = r.j_base.transpose() * forces.at(&on);
            assert!(relative(realised.as_slice(), base_rows(&on).as_slice()) < 1e-10, "{written}");
            for leg in (0..4).filter(|&l| !set.in_stance(l)) {
                assert!(
                    forces.at(&on).fixed_rows::<3>(3 * leg).iter().all(|&x| x == 0.0),
                    "{written}: swing foot"
                );
            }
            acc = on + gain * (1.0 / gain.norm());
            let missed = (r.j_base.transpose() * forces.at(&acc) - base_rows(&acc)).norm();
            assert!(missed > 1e-3, "{written}: off the equality the base rows still hold ({missed})");
        }
    }
    let k = rh_on_lf();
    let mut r = Reduced::<12>::zeros();
    r.update(&k, &StanceRows::new(&k, "13".parse().unwrap()));
    assert!(r.line_support().is_none(), "one point is no line");
}
