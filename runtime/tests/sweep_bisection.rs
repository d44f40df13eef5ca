//! The sweep's bisection finds the right limit: on a synthetic survival
//! predicate with a known threshold, the bracket holds the threshold and is
//! no wider than the tolerance, with the expected number of attempts.

use proptest::prelude::*;
use pushrec::sweep::bisect::{bisect_limit, Bound, Failure, Limit};

/// Survives every force up to `threshold`; fails above it with `failure`.
fn run(lower: f64, upper: f64, tolerance: f64, threshold: f64) -> (Limit, Vec<f64>) {
    let mut tried = vec![];
    let limit = bisect_limit::<()>(lower, upper, tolerance, |force| {
        tried.push(force);
        Ok((force > threshold).then_some(Failure::Slip))
    })
    .expect("the predicate never errs");
    (limit, tried)
}

/// Halvings until the bracket is no wider than `tolerance`.
fn halvings(width: f64, tolerance: f64) -> u32 {
    let mut n = 0;
    let mut w = width;
    while w > tolerance {
        w *= 0.5;
        n += 1;
    }
    n
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    #[test]
    fn the_bracket_holds_the_threshold(
        lower in 0.0..100.0f64,
        width in 1.0..2000.0f64,
        tolerance in 0.01..50.0f64,
        at in 0.0..1.0f64,
    ) {
        let upper = lower + width;
        let threshold = lower + at * width;
        let (limit, tried) = run(lower, upper, tolerance, threshold);
        prop_assert_eq!(limit.bound, Bound::Bracketed);
        let fail = limit.fail_force.expect("a failed force");
        prop_assert!(limit.max_force <= threshold && threshold < fail, "{:?} around {}", limit, threshold);
        prop_assert!(fail - limit.max_force <= tolerance, "{:?} wider than {}", limit, tolerance);
        prop_assert_eq!(limit.failed_first, Some(Failure::Slip));
        prop_assert!(tried.iter().all(|f| (lower..=upper).contains(f)), "{:?}", tried);
        // One attempt at the lower bound, one per halving, and one at the
        // upper bound if no midpoint failed.
        let upper_tried = u32::from(tried.last() == Some(&upper));
        prop_assert_eq!(limit.runs, 1 + halvings(width, tolerance) + upper_tried);
        prop_assert_eq!(limit.runs as usize, tried.len());
    }
}

#[test]
fn a_failed_lower_bound_reports_zero() {
    let (limit, tried) = run(10.0, 100.0, 1.0, 5.0);
    assert_eq!(limit.bound, Bound::LowerFailed);
    assert_eq!((limit.max_force, limit.fail_force, limit.runs), (0.0, Some(10.0), 1));
    assert_eq!(tried, vec![10.0]);
}

#[test]
fn a_survived_upper_bound_is_reported_as_at_least_upper() {
    let (limit, tried) = run(0.0, 100.0, 1.0, 100.0);
    assert_eq!(limit.bound, Bound::UpperSurvived);
    assert_eq!((limit.max_force, limit.fail_force, limit.failed_first), (100.0, None, None));
    assert_eq!(tried.last(), Some(&100.0));
    assert_eq!(limit.runs, 1 + halvings(100.0, 1.0) + 1);
}

#[test]
fn a_threshold_just_below_upper_is_bracketed_against_upper() {
    let (limit, _) = run(0.0, 100.0, 1.0, 99.99);
    assert_eq!(limit.bound, Bound::Bracketed);
    assert_eq!(limit.fail_force, Some(100.0));
    assert!(limit.max_force <= 99.99 && 100.0 - limit.max_force <= 1.0, "{limit:?}");
}

#[test]
fn an_error_stops_the_bisection() {
    let mut calls = 0;
    let result = bisect_limit(0.0, 100.0, 1.0, |f| {
        calls += 1;
        if f > 40.0 {
            Err(format!("simulator failed at {f}"))
        } else {
            Ok(None)
        }
    });
    assert_eq!(result, Err("simulator failed at 50".to_string()));
    assert_eq!(calls, 2);
}

/// A bracket exactly as wide as the tolerance is done: 64 N halved three times
/// is 8 N, so a tolerance of 8 N takes three midpoints, not four.
#[test]
fn a_bracket_as_wide_as_the_tolerance_stops_the_bisection() {
    let (limit, tried) = run(0.0, 64.0, 8.0, 20.0);
    assert_eq!(tried, vec![0.0, 32.0, 16.0, 24.0]);
    assert_eq!(limit.bound, Bound::Bracketed);
    assert_eq!((limit.max_force, limit.fail_force, limit.runs), (16.0, Some(24.0), 4));
}

/// The survival verdict judges recovery with the spec's own band: on one
/// lightly pushed run (case A, 60 N for 0.1 s, 3 s), loose position and angle
/// bands are met, and a band too tight for either one alone is not.
#[test]
fn the_verdict_uses_the_criterions_position_and_angle_bands() {
    use pushrec::sweep::bisect::verdict;
    use pushrec::sweep::spec::Criterion;
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/case_a.toml");
    let mut s = pushrec::scenario::Scenario::load(std::path::Path::new(path)).expect("case A");
    s.duration = 3.0;
    s.push.as_mut().expect("push").force = 60.0;
    let robot = pushrec_generated::built_robot().expect("robot");
    let run = pushrec::run::simulate(&s, &robot, &mut |_| {}).expect("run");
    let band = |position: f64, angle: f64| Criterion { position, angle, ..Criterion::default() };
    assert_eq!(verdict(&run, &band(0.5, 0.5)), None, "a 0.5 m / 0.5 rad band is met");
    assert_eq!(verdict(&run, &band(1e-9, 0.5)), Some(Failure::NotRecovered), "1e-9 m");
    assert_eq!(verdict(&run, &band(0.5, 1e-9)), Some(Failure::NotRecovered), "1e-9 rad");
}
