//! The one cone test every verdict uses (simulator, report, sweeps).

use pushrec_sim::{judge, CONE_SLACK};

#[test]
fn a_force_on_a_pyramid_corner_is_on_the_cone_not_past_it() {
    let (mu, normal) = (0.25, 120.0);
    let corner = mu / std::f64::consts::SQRT_2 * normal;
    // The corner of the inscribed pyramid lies on the circular cone, up to rounding.
    let on_corner = [corner * (1.0 + 1e-12), corner, normal];
    assert!(!judge(&on_corner, mu).violated());
    let past = [corner + 1e-3, corner + 1e-3, normal];
    assert!(judge(&past, mu).slip);
}

#[test]
fn pulling_and_unloaded_feet_are_lift_offs() {
    assert!(judge(&[0.0, 0.0, -10.0 * CONE_SLACK], 0.25).lift_off);
    assert!(judge(&[0.0, 0.0, 0.0], 0.25).lift_off, "a slack soft-ground spring gives exactly zero");
    assert!(!judge(&[0.0, 0.0, 1e-3], 0.25).lift_off);
}

/// The thresholds of `judge_with_slack` on exactly representable numbers
/// (μ = 0.5, f_n = 2 N, slack = 0.25 N: slip above |f_t| = 1.25 N, lift-off
/// below f_n = −0.25 N or at exactly 0): each side of each threshold.
#[test]
fn the_cone_and_lift_off_thresholds_are_where_the_definition_puts_them() {
    use pushrec_sim::judge_with_slack;
    let (mu, slack) = (0.5, 0.25);
    let slips = |t1: f64, t2: f64, n: f64| judge_with_slack(&[t1, t2, n], mu, slack).slip;
    assert!(!slips(1.25, 0.0, 2.0), "on the cone plus slack is not a slip");
    assert!(!slips(0.75, 1.0, 2.0), "|(0.75, 1)| = 1.25 is on it too (both tangents count)");
    assert!(slips(1.25 + 1e-9, 0.0, 2.0) && slips(0.0, -1.26, 2.0) && slips(0.76, 1.0, 2.0));
    assert!(!slips(1.1, 0.0, 2.0) && !slips(0.0, 0.2, 0.0), "inside μ f_n + slack");
    let lifts = |n: f64| judge_with_slack(&[0.0, 0.0, n], mu, slack).lift_off;
    assert!(!lifts(-0.25), "f_n = −slack is not yet a lift-off");
    assert!(lifts(-0.25 - 1e-9) && lifts(-3.0) && lifts(0.0));
    assert!(!lifts(1e-300) && !lifts(0.1) && !lifts(2.0));
    let v = |t1: f64, n: f64| judge_with_slack(&[t1, 0.0, n], mu, slack);
    assert!(v(5.0, 2.0).violated() && !v(5.0, 2.0).lift_off, "a slip alone is a violation");
    assert!(v(0.0, -0.3).violated() && !v(0.0, -0.3).slip, "a lift-off alone is a violation");
    assert!(!v(0.5, 2.0).violated());
}
