//! Warm start on slowly changing problems: the same answer; never more
//! iterations while the active set stays the same, fewer in total.

use crate::common;

use common::{drift, feasible, rel_diff, Rng};
use pushrec_qp::{DenseQp, DenseQpSettings, QpSolver, QpStatus};

fn sequence<const N: usize, const M: usize>(seed: u64, n_eq: usize, steps: usize) -> (usize, usize) {
    let mut rng = Rng::new(seed);
    let base = feasible::<N, M>(&mut rng, n_eq);
    let dirs = (std::array::from_fn(|_| rng.normal()), std::array::from_fn(|_| rng.normal()));
    let period = 600.0;
    let settings = DenseQpSettings::default();
    let mut cold = DenseQp::<N, M>::new(DenseQpSettings { warm_start: false, ..settings });
    let mut warm = DenseQp::<N, M>::new(settings);
    let (mut it_cold, mut it_warm, mut accepted, mut changes) = (0u64, 0u64, 0usize, 0usize);
    let (mut worse, mut max_excess) = (0usize, 0u32);
    let mut previous = Vec::new();
    for k in 0..steps {
        let p = drift(&base, &dirs, k as f64 / period);
        let (mut xc, mut xw) = ([0.0; N], [0.0; N]);
        let ic = cold.solve(&p, &mut xc);
        let iw = warm.solve(&p, &mut xw);
        assert_eq!(ic.status, QpStatus::Solved, "step {k}");
        assert_eq!(iw.status, QpStatus::Solved);
        let d = rel_diff(&xw, &xc);
        assert!(d < 1e-10, "step {k}: warm and cold differ by {d}");
        it_cold += u64::from(ic.iterations);
        it_warm += u64::from(iw.iterations);
        accepted += usize::from(iw.warm_started);
        let mut set = warm.active_inequalities().to_vec();
        set.sort_unstable();
        let changed = set != previous;
        changes += usize::from(changed);
        previous = set;
        // With an unchanged active set the warm start is never worse; when the
        // set changes it may re-add a row that then leaves (a few extra steps).
        if iw.iterations > ic.iterations {
            assert!(changed, "step {k}: warm {} > cold {}", iw.iterations, ic.iterations);
            worse += 1;
            max_excess = max_excess.max(iw.iterations - ic.iterations);
        }
    }
    println!(
        "seed {seed} N={N} M={M}: {steps} steps, {changes} active-set changes; mean \
         iterations cold {:.2}, warm {:.2}; warm worse on {worse} steps (by at most \
         {max_excess}); warm start used {accepted}",
        it_cold as f64 / steps as f64,
        it_warm as f64 / steps as f64
    );
    assert!(it_warm < it_cold);
    (worse, changes)
}

#[test]
fn warm_start_6x48() {
    for seed in 21..31 {
        sequence::<6, 48>(seed, 0, 3_000);
    }
}

#[test]
fn warm_start_18x54_with_equalities() {
    for seed in 41..51 {
        sequence::<18, 54>(seed, 6, 3_000);
    }
}

#[test]
fn warm_start_survives_a_jump() {
    // Unrelated consecutive problems: the warm start is often rejected, and
    // the answer must still match a cold solve.
    let mut rng = Rng::new(23);
    let mut warm = DenseQp::<6, 48>::default();
    let mut cold = DenseQp::<6, 48>::new(DenseQpSettings { warm_start: false, ..DenseQpSettings::default() });
    for _ in 0..500 {
        let p = feasible::<6, 48>(&mut rng, 0);
        let (mut xc, mut xw) = ([0.0; 6], [0.0; 6]);
        assert_eq!(cold.solve(&p, &mut xc).status, QpStatus::Solved);
        assert_eq!(warm.solve(&p, &mut xw).status, QpStatus::Solved);
        assert!(rel_diff(&xw, &xc) < 1e-10);
    }
}
