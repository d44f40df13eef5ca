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
