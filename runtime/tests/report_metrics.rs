//! Table II metrics on synthetic runs whose answers are worked out here.

use pushrec::record::Sample;
use pushrec::report::{compute_metrics, MetricsError, Tolerance};

const DT: f64 = 1e-3;
const Z_D: f64 = 0.45;

/// `n` quiet ticks at 1 kHz: base at rest on its desired pose, μ = 0.25,
/// 100 N normal force and 20 N tangential force on every foot, torques 10 N·m
/// of 30 N·m, edge moments 10..40 N·m.
fn quiet_run(n: usize) -> Vec<Sample> {
    (0..n)
        .map(|k| {
            let mut s = Sample { t: k as f64 * DT, mu: 0.25, ..Sample::default() };
            s.q[2] = Z_D;
            s.base_desired[2] = Z_D;
            s.force_true_local = [[20.0, 0.0, 100.0]; 4];
            s.force_predicted_local = [[20.0, 0.0, 100.0]; 4];
            s.tau = [10.0; 12];
            s.tau_limit = [30.0; 12];
            s.edge_moments = [10.0, 20.0, 30.0, 40.0];
            s
        })
        .collect()
}

/// Pushes along +x on ticks 500..=600 (t = 0.5..0.6 s).
fn push(samples: &mut [Sample]) {
    for s in &mut samples[500..=600] {
        s.push = [200.0, 0.0, 0.0];
    }
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

#[test]
fn sine_error_has_rms_a_over_sqrt2_and_max_a() {
    let amplitude = 0.1;
    let mut run = quiet_run(1000); // 5 whole periods of 5 Hz
    for s in &mut run {
        s.q[0] = amplitude * (2.0 * std::f64::consts::PI * 5.0 * s.t).sin();
        s.q[2] = Z_D + 0.004; // constant z error
        s.q[4] = 0.3 * s.t; // ramp in pitch
    }
    let m = compute_metrics(&run, &Tolerance::default()).unwrap();
    assert!(close(m.x.rms, amplitude / 2f64.sqrt(), 1e-12), "x rms {}", m.x.rms);
    assert!(close(m.x.max, amplitude, 1e-12), "x max {}", m.x.max);
    let periods_from_first_peak = (m.x.t_max - 0.05) / 0.2;
    assert!(close(periods_from_first_peak, periods_from_first_peak.round(), 1e-9), "at a crest");
    assert!(close(m.z.rms, 0.004, 1e-12) && close(m.z.max, 0.004, 1e-12));
    // mean of (0.3 k dt)² over k = 0..N-1 is 0.09 dt² (N-1)(2N-1)/6.
    let n = 1000.0;
    let pitch_rms = (0.09 * DT * DT * (n - 1.0) * (2.0 * n - 1.0) / 6.0).sqrt();
    assert!(close(m.pitch.rms, pitch_rms, 1e-12), "pitch rms {} vs {pitch_rms}", m.pitch.rms);
    assert!(close(m.pitch.max, 0.3 * 0.999, 1e-12));
}

#[test]
fn recovery_is_first_time_the_error_stays_inside_the_band() {
    let mut run = quiet_run(2001);
    push(&mut run);
    for s in run.iter_mut().filter(|s| s.t >= 0.6) {
        s.q[0] = 0.05 * (-(s.t - 0.6) / 0.2).exp();
    }
    let m = compute_metrics(&run, &Tolerance::default()).unwrap();
    let exact = 0.6 + 0.2 * 5f64.ln(); // 0.05 e^{-(t-0.6)/0.2} = 0.01
    let rec = m.recovery_time.expect("recovers");
    assert!(rec >= exact && rec - exact < DT + 1e-12, "recovery {rec} vs {exact}");
    assert!(close(m.recovery_after_push.unwrap(), rec - 0.6, 1e-12));
    let p = m.push.unwrap();
    assert!(close(p.start, 0.5, 1e-12) && close(p.end, 0.6, 1e-12));

    // A later pitch excursion beyond 0.01 rad on 1.0..=1.1 s moves it to 1.101 s.
    for s in &mut run[1000..=1100] {
        s.q[4] = 0.02;
    }
    let m = compute_metrics(&run, &Tolerance::default()).unwrap();
    assert!(close(m.recovery_time.unwrap(), 1.101, 1e-12), "{:?}", m.recovery_time);

    // Still off by 2 cm at the end: never recovered.
    run.last_mut().unwrap().q[1] = 0.02;
    assert_eq!(compute_metrics(&run, &Tolerance::default()).unwrap().recovery_time, None);
}

#[test]
fn cone_violations_are_counted_with_their_intervals() {
    let mut run = quiet_run(2000);
    for s in &mut run[700..=750] {
        s.force_true_local[1] = [30.0, 0.0, 100.0]; // |f_t| = 30 > 0.25 · 100
    }
    for s in &mut run[1200..=1204] {
        s.force_true_local[2] = [0.0, 0.0, -5.0]; // pulling on the ground
    }
    run[300].force_predicted_local[3] = [20.0, 20.0, 100.0]; // |f_t| = 28.28 > 25
    let m = compute_metrics(&run, &Tolerance::default()).unwrap();

    let lh = &m.cone_true[1];
    assert_eq!((lh.leg.as_str(), lh.violations, lh.intervals.len()), ("LH", 51, 1));
    assert!(close(lh.intervals[0].start, 0.7, 1e-12) && close(lh.intervals[0].end, 0.75, 1e-12));
    assert!(close(lh.peak_ratio.unwrap(), 0.3, 1e-12));

    let rh = &m.cone_true[2];
    assert_eq!(rh.violations, 5);
    assert!(close(rh.intervals[0].start, 1.2, 1e-12) && close(rh.intervals[0].end, 1.204, 1e-12));
    assert_eq!(rh.min_normal, -5.0);

    for leg in [0, 3] {
        assert_eq!(m.cone_true[leg].violations, 0);
        assert!(close(m.cone_true[leg].peak_ratio.unwrap(), 0.2, 1e-12));
    }
    let rf = &m.cone_predicted[3];
    assert_eq!(rf.violations, 1);
    assert!(close(rf.peak_ratio.unwrap(), 800f64.sqrt() / 100.0, 1e-12));
    assert_eq!(m.cone_predicted.iter().map(|c| c.violations).sum::<usize>(), 1);
}

#[test]
fn lift_off_is_counted_apart_from_slip_and_no_ratio_is_taken_over_it() {
    let mut run = quiet_run(1000);
    for s in &mut run[100..=199] {
        s.force_true_local[1] = [14.0, 0.0, 6e-4]; // unloaded foot: |f_t|/f_n would be 23 333
    }
    for s in &mut run[300..=309] {
        s.force_true_local[1] = [30.0, 0.0, 100.0]; // loaded and outside the cone: a slip
    }
    for s in &mut run[500..=549] {
        s.force_true_local[2] = [0.0, 0.0, 0.5]; // unloaded but inside the cone
    }
    let tol = Tolerance { lift_off_force: 1.0, ..Tolerance::default() };
    let m = compute_metrics(&run, &tol).unwrap();

    let lh = &m.cone_true[1];
    assert_eq!((lh.lift_off, lh.slip, lh.violations), (100, 10, 110));
    assert!(
        close(lh.lift_off_intervals[0].start, 0.1, 1e-12)
            && close(lh.lift_off_intervals[0].end, 0.199, 1e-12)
    );
    assert!(close(lh.slip_intervals[0].start, 0.3, 1e-12) && close(lh.slip_intervals[0].end, 0.309, 1e-12));
    assert!(close(lh.peak_ratio.unwrap(), 0.3, 1e-12), "ratio over loaded ticks only: {:?}", lh.peak_ratio);

    let rh = &m.cone_true[2];
    assert_eq!((rh.lift_off, rh.slip, rh.violations), (50, 0, 0));
    assert_eq!((m.cone_true[0].lift_off, m.cone_true[3].lift_off), (0, 0));

    let strict = compute_metrics(&run, &Tolerance { lift_off_force: 0.0, ..tol }).unwrap();
    assert_eq!((strict.cone_true[1].lift_off, strict.cone_true[1].slip), (0, 110));
    assert!(strict.cone_true[1].peak_ratio.unwrap() > 2e4);
}

#[test]
fn margin_torque_and_qp_statistics() {
    let mut run = quiet_run(1000);
    run[800].edge_moments[2] = -3.0;
    run[900].tau[4] = -27.0;
    for (k, s) in run.iter_mut().enumerate() {
        s.qp_iterations = (k % 5) as u32;
        s.qp_time_us = (999 - k) as f64;
        s.fallback = k % 400 == 7;
    }
    let m = compute_metrics(&run, &Tolerance::default()).unwrap();
    assert_eq!((m.stability.min, m.stability.edge.as_str()), (-3.0, "23"));
    assert!(close(m.stability.t, 0.8, 1e-12));
    assert!(close(m.torque.ratio, 0.9, 1e-12));
    assert_eq!(m.torque.joint, "LH_HFE");
    assert!(close(m.torque.t, 0.9, 1e-12));
    assert_eq!(m.qp.iterations_max, 4);
    assert!(close(m.qp.iterations_mean, 2.0, 1e-12));
    assert_eq!(m.qp.fallback_ticks, 3); // k = 7, 407, 807
    assert_eq!((m.qp.time_median_us, m.qp.time_p99_us, m.qp.time_max_us), (499.5, 989.0, 999.0));
    assert_eq!(m.non_finite_ticks, 0);
}

#[test]
fn empty_run_and_bad_tolerance_are_errors() {
    assert_eq!(compute_metrics(&[], &Tolerance::default()), Err(MetricsError::Empty));
    let bad = Tolerance { position: -1.0, ..Tolerance::default() };
    assert!(matches!(compute_metrics(&quiet_run(3), &bad), Err(MetricsError::BadTolerance(_))));
}

#[test]
fn non_finite_values_are_counted_not_fatal() {
    let mut run = quiet_run(100);
    run[10].q[0] = f64::NAN;
    run[20].force_true_local[0][2] = f64::INFINITY;
    let m = compute_metrics(&run, &Tolerance::default()).unwrap();
    assert_eq!(m.non_finite_ticks, 2);
    assert_eq!(m.x.rms, 0.0);
    assert_eq!(m.recovery_time, Some(0.011), "the NaN tick is outside the band");
}
