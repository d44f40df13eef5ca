//! DenseQp against quadprog and Clarabel on random feasible QPs, with a direct
//! KKT check, plus infeasibility and bad-data handling.

use crate::common;

use common::{feasible, feasible_with, infeasible, kkt_error, quadprog_solve, rel_diff, Rng};
use pushrec_qp::{ClarabelQp, ClarabelQpSettings, DenseQp, DenseQpSettings, QpProblem, QpSolver, QpStatus};

const TOL: f64 = 1e-7;

fn tight_clarabel<const N: usize, const M: usize>() -> ClarabelQp<N, M> {
    ClarabelQp::new(ClarabelQpSettings { tolerance: 1e-13, ..ClarabelQpSettings::default() })
}

fn cold<const N: usize, const M: usize>() -> DenseQp<N, M> {
    DenseQp::new(DenseQpSettings { warm_start: false, ..DenseQpSettings::default() })
}

/// Worst-case numbers over a batch of random problems.
#[derive(Default)]
struct Stats {
    quadprog_diff: f64,
    quadprog_failures: usize,
    clarabel_diff: f64,
    clarabel_checked: usize,
    kkt_dense: f64,
    kkt_clarabel: f64,
    iterations: u64,
    max_iterations: u32,
    active: usize,
}

/// Runs `count` problems from `gen` through DenseQp (checked by KKT and
/// against quadprog) and the first `clarabel_count` through Clarabel too.
fn agreement<const N: usize, const M: usize>(
    gen: impl Fn(&mut Rng) -> QpProblem<N, M>,
    seed: u64,
    count: usize,
    clarabel_count: usize,
) -> Stats {
    let mut rng = Rng::new(seed);
    let mut dense = cold::<N, M>();
    let mut clarabel = tight_clarabel::<N, M>();
    let mut st = Stats::default();
    for case in 0..count {
        let p = gen(&mut rng);
        let mut x = [0.0; N];
        let info = dense.solve(&p, &mut x);
        assert_eq!(info.status, QpStatus::Solved, "case {case}");
        st.iterations += u64::from(info.iterations);
        st.max_iterations = st.max_iterations.max(info.iterations);
        st.active += info.active_set_size;
        let kkt = kkt_error(&p, &x, dense.multipliers());
        assert!(kkt < 1e-9, "case {case}: KKT error {kkt}");
        st.kkt_dense = st.kkt_dense.max(kkt);
        let quadprog_failures_before = st.quadprog_failures;
        match quadprog_solve(&p) {
            Some(reference) => {
                let d = rel_diff(&x, &reference);
                assert!(d < TOL, "case {case}: dense vs quadprog {d}");
                st.quadprog_diff = st.quadprog_diff.max(d);
            }
            None => st.quadprog_failures += 1,
        }
        // Every case is checked against an independent solver: Clarabel runs
        // on the first `clarabel_count` and wherever quadprog failed.
        if case < clarabel_count || st.quadprog_failures > quadprog_failures_before {
            st.clarabel_checked += 1;
            let mut xc = [0.0; N];
            let ci = clarabel.solve(&p, &mut xc);
            assert_eq!(ci.status, QpStatus::Solved, "case {case}");
            let d = rel_diff(&xc, &x);
            assert!(
                d < TOL,
                "case {case}: dense vs clarabel {d} ({:?}, {} iterations)",
                clarabel.clarabel_status(),
                ci.iterations
            );
            st.clarabel_diff = st.clarabel_diff.max(d);
            st.kkt_clarabel = st.kkt_clarabel.max(kkt_error(&p, &xc, clarabel.multipliers()));
        }
    }
    println!(
        "N={N} M={M}: {count} problems (clarabel {}); max rel diff \
         dense-quadprog {:.2e} (quadprog failed {}), dense-clarabel {:.2e}; max KKT error \
         dense {:.2e}, clarabel {:.2e}; iterations mean {:.2} max {}; mean active set {:.2}",
        st.clarabel_checked,
        st.quadprog_diff,
        st.quadprog_failures,
        st.clarabel_diff,
        st.kkt_dense,
        st.kkt_clarabel,
        st.iterations as f64 / count as f64,
        st.max_iterations,
        st.active as f64 / count as f64
    );
    st
}

#[test]
fn random_6x48_agree() {
    let st = agreement::<6, 48>(|r| feasible(r, 0), 1, 10_000, 2_000);
    assert!(st.quadprog_failures < 50);
}

#[test]
fn random_18x54_with_6_equalities_agree() {
    let st = agreement::<18, 54>(|r| feasible(r, 6), 2, 10_000, 2_000);
    assert!(st.quadprog_failures < 50);
}

/// Optima at a vertex with more than `N` active rows: quadprog (which has
/// no anti-degeneracy safeguard) often wrongly reports these infeasible, so
/// DenseQp is checked against Clarabel and the KKT conditions here.
#[test]
fn degenerate_problems_agree() {
    let st = agreement::<6, 48>(|r| feasible_with(r, 0, 0.3), 11, 2_000, 2_000);
    println!("6x48 degenerate: quadprog failed {} of 2000", st.quadprog_failures);
    let st = agreement::<18, 54>(|r| feasible_with(r, 6, 0.3), 12, 1_000, 1_000);
    println!("18x54 degenerate: quadprog failed {} of 1000", st.quadprog_failures);
}

fn infeasible_cases<const N: usize, const M: usize>(seed: u64, n_eq: usize, count: usize) {
    let mut rng = Rng::new(seed);
    let mut dense = cold::<N, M>();
    let mut clarabel = ClarabelQp::<N, M>::default();
    for case in 0..count {
        let p = infeasible::<N, M>(&mut rng, n_eq);
        let mut x = [7.0; N];
        assert_eq!(dense.solve(&p, &mut x).status, QpStatus::Infeasible, "case {case}");
        assert_eq!(x, [7.0; N], "x must be untouched");
        assert_eq!(clarabel.solve(&p, &mut x).status, QpStatus::Infeasible, "case {case}");
        assert!(quadprog_solve(&p).is_none(), "case {case}: quadprog solved it");
    }
}

#[test]
fn infeasible_problems_are_reported() {
    infeasible_cases::<6, 48>(3, 0, 500);
    infeasible_cases::<18, 54>(4, 6, 500);
}

#[test]
fn inconsistent_equalities_are_infeasible() {
    let mut rng = Rng::new(5);
    let mut p = feasible::<6, 48>(&mut rng, 2);
    p.rows[1] = p.rows[0];
    p.bounds[1] = p.bounds[0] + 1.0;
    let mut x = [0.0; 6];
    assert_eq!(cold::<6, 48>().solve(&p, &mut x).status, QpStatus::Infeasible);
    assert_eq!(tight_clarabel::<6, 48>().solve(&p, &mut x).status, QpStatus::Infeasible);
    // A consistent duplicate is redundant, not infeasible.
    p.bounds[1] = p.bounds[0];
    assert_eq!(cold::<6, 48>().solve(&p, &mut x).status, QpStatus::Solved);
    // quadprog cannot take linearly dependent equalities (it fails here), so Clarabel is the reference.
    assert!(quadprog_solve(&p).is_none(), "quadprog now takes dependent equalities: compare with it again");
    let mut reference = [0.0; 6];
    assert_eq!(tight_clarabel::<6, 48>().solve(&p, &mut reference).status, QpStatus::Solved);
    assert!(rel_diff(&x, &reference) < TOL);
}

#[test]
fn bad_data_is_a_numerical_error() {
    let mut rng = Rng::new(6);
    let good = feasible::<6, 48>(&mut rng, 0);
    let mut x = [0.0; 6];
    let mutations: [fn(&mut QpProblem<6, 48>); 5] = [
        |p| p.hessian[1][2] = f64::NAN,
        |p| p.linear[0] = f64::INFINITY,
        |p| p.rows[3][3] = f64::NAN,
        |p| p.bounds[4] = f64::NAN,
        |p| p.hessian[2][2] = -5.0,
    ];
    for (k, mutate) in mutations.iter().enumerate() {
        let mut p = good.clone();
        mutate(&mut p);
        let status = cold::<6, 48>().solve(&p, &mut x).status;
        assert_eq!(status, QpStatus::NumericalError, "mutation {k}");
        if k < 4 {
            let status = ClarabelQp::<6, 48>::default().solve(&p, &mut x).status;
            assert_eq!(status, QpStatus::NumericalError, "clarabel mutation {k}");
        }
    }
    let mut p = good.clone();
    p.n_eq = 49;
    assert_eq!(cold::<6, 48>().solve(&p, &mut x).status, QpStatus::NumericalError);
}

#[test]
fn disabled_rows_are_ignored() {
    let mut rng = Rng::new(7);
    let mut p = feasible::<6, 48>(&mut rng, 0);
    let mut reference = p.clone();
    for i in (0..48).step_by(3) {
        p.bounds[i] = f64::NEG_INFINITY;
        reference.bounds[i] = -1e30;
    }
    let (mut x, mut xr, mut xc) = ([0.0; 6], [0.0; 6], [0.0; 6]);
    assert_eq!(cold::<6, 48>().solve(&p, &mut x).status, QpStatus::Solved);
    assert_eq!(cold::<6, 48>().solve(&reference, &mut xr).status, QpStatus::Solved);
    assert_eq!(tight_clarabel::<6, 48>().solve(&p, &mut xc).status, QpStatus::Solved);
    assert!(rel_diff(&x, &xr) < 1e-12);
    assert!(rel_diff(&xc, &x) < TOL);
}

#[test]
fn iteration_cap_is_reported() {
    let mut rng = Rng::new(8);
    let mut solver = DenseQp::<6, 48>::new(DenseQpSettings {
        max_iterations: 1,
        warm_start: false,
        ..DenseQpSettings::default()
    });
    let mut hit = 0;
    for _ in 0..50 {
        let p = feasible::<6, 48>(&mut rng, 0);
        let mut x = [0.0; 6];
        let info = solver.solve(&p, &mut x);
        assert!(matches!(info.status, QpStatus::Solved | QpStatus::MaxIterations));
        hit += usize::from(info.status == QpStatus::MaxIterations);
    }
    assert!(hit > 0);
}

#[test]
fn edge_cases() {
    let mut rng = Rng::new(9);
    let mut p = feasible::<6, 48>(&mut rng, 0);
    let mut x = [0.0; 6];
    // All rows disabled: the unconstrained minimiser, H x = −f.
    let mut free = p.clone();
    free.bounds = [f64::NEG_INFINITY; 48];
    let info = cold::<6, 48>().solve(&free, &mut x);
    assert_eq!((info.status, info.active_set_size), (QpStatus::Solved, 0));
    assert!(kkt_error(&free, &x, &[0.0; 48]) < 1e-12);
    // A zero row is harmless when its bound is <= 0 and infeasible otherwise.
    p.rows[5] = [0.0; 6];
    p.bounds[5] = 0.0;
    assert_eq!(cold::<6, 48>().solve(&p, &mut x).status, QpStatus::Solved);
    p.bounds[5] = 1e-3;
    assert_eq!(cold::<6, 48>().solve(&p, &mut x).status, QpStatus::Infeasible);
    assert_eq!(tight_clarabel::<6, 48>().solve(&p, &mut x).status, QpStatus::Infeasible);
}

#[test]
fn clarabel_rebuilds_when_equality_count_changes() {
    let mut rng = Rng::new(10);
    let mut clarabel = tight_clarabel::<18, 54>();
    for n_eq in [0, 6, 6, 3, 0] {
        let p = feasible::<18, 54>(&mut rng, n_eq);
        let (mut x, mut xc) = ([0.0; 18], [0.0; 18]);
        assert_eq!(cold::<18, 54>().solve(&p, &mut x).status, QpStatus::Solved);
        assert_eq!(clarabel.solve(&p, &mut xc).status, QpStatus::Solved);
        assert!(rel_diff(&xc, &x) < TOL, "n_eq {n_eq}");
    }
}

#[test]
fn more_equalities_than_variables_if_consistent() {
    // 8 equalities through x0 in 6 variables: 2 are redundant.
    let mut rng = Rng::new(13);
    let mut p = feasible::<6, 48>(&mut rng, 6);
    p.n_eq = 8;
    for i in 6..8 {
        let (a, b) = (p.rows[i - 6], p.rows[i - 5]);
        p.rows[i] = std::array::from_fn(|k| 0.5 * a[k] - 2.0 * b[k]);
        p.bounds[i] = 0.5 * p.bounds[i - 6] - 2.0 * p.bounds[i - 5];
    }
    let mut x = [0.0; 6];
    let mut solver = cold::<6, 48>();
    assert_eq!(solver.solve(&p, &mut x).status, QpStatus::Solved);
    assert!(kkt_error(&p, &x, solver.multipliers()) < 1e-9);
}
