//! Controller faults: non-finite states, finite extremes, states outside the
//! envelope, a stretched (singular) leg, an infeasible QP, and sensor noise in
//! the simulator and the sweep.

use nalgebra::Matrix3;
use proptest::prelude::*;
use pushrec::scenario::Scenario;
use pushrec::sweep::bisect::{Job, Plan};
use pushrec::sweep::spec::SweepSpec;
use pushrec_codegen::{Kernels, Robot, FLAT_GROUND};
use pushrec_control::{Backend, TorqueLaw};
use pushrec_control::{Controller, ControllerSettings, Fallback, TickError, TickInput, TickOutput};
use pushrec_generated::Generated;
use std::path::Path;

const CASE_A: &str = include_str!("../../scenarios/case_a.toml");
const SAFE: [f64; 12] = [1.25; 12];

fn robot() -> Robot {
    pushrec_generated::built_robot().expect("the built robot loads")
}

fn controller(law: TorqueLaw, edit: impl FnOnce(&mut ControllerSettings)) -> Controller<Generated> {
    controller_on(law, Backend::Dense, edit)
}

fn controller_on(
    law: TorqueLaw,
    backend: Backend,
    edit: impl FnOnce(&mut ControllerSettings),
) -> Controller<Generated> {
    let mut scenario = Scenario::parse(CASE_A).expect("case A");
    (scenario.control.torque_law, scenario.control.backend) = (law, backend);
    let mut settings = scenario.controller_settings(&robot()).expect("settings");
    edit(&mut settings);
    Controller::new(settings, Generated, SAFE)
}

/// The stance with the feet on z = 0.
fn standing() -> [f64; 18] {
    let mut q = robot().stance_q([0.0; 6]);
    let mut feet = [[0.0; 3]; 4];
    Generated.feet(&q, &FLAT_GROUND, &mut feet);
    q[2] = -feet.iter().map(|f| f[2]).sum::<f64>() / 4.0;
    q
}

fn input(q: [f64; 18], qd: [f64; 18]) -> TickInput {
    let base_desired = std::array::from_fn(|i| standing()[i]);
    TickInput {
        q,
        qd,
        base_desired,
        base_rate_desired: [0.0; 6],
        contact_frames: [Matrix3::identity(); 4],
        ..TickInput::default()
    }
}

fn law() -> impl Strategy<Value = TorqueLaw> {
    prop_oneof![Just(TorqueLaw::Paper), Just(TorqueLaw::Consistent), Just(TorqueLaw::Optimal)]
}

const LAWS: [TorqueLaw; 3] = [TorqueLaw::Paper, TorqueLaw::Consistent, TorqueLaw::Optimal];
const BACKENDS: [Backend; 2] = [Backend::Dense, Backend::Clarabel];

/// Checks the promise of `Controller::tick`: finite torques within the limits (the
/// limits read from the URDF here, not from the controller).
fn assert_torques_within_limits(out: &TickOutput, what: &str) {
    let limits = pushrec_control::torque_limits(&robot()).expect("limits");
    for (j, (t, limit)) in out.tau.iter().zip(limits).enumerate() {
        assert!(
            t.is_finite() && t.abs() <= limit,
            "{what}: tau[{j}] = {t} (limit {limit}), {:?}",
            out.diagnostics
        );
    }
}

/// A finite extreme: sign × 10^exponent.
fn extreme() -> impl Strategy<Value = f64> {
    (any::<bool>(), -3.0..300.0f64)
        .prop_map(|(negative, e)| if negative { -(10f64.powf(e)) } else { 10f64.powf(e) })
}

/// One coordinate at a time (q then q̇), every law and backend, magnitudes
/// 1e-3 … 1e300 of both signs, set on the standing robot: the torques are finite
/// and within the limits on every tick, and a value outside the envelope is
/// refused naming that coordinate.
#[test]
fn finite_extremes_one_coordinate_at_a_time_stay_within_the_limits() {
    let bounds = pushrec_control::StateBounds::for_robot(&robot());
    let magnitudes = [1e-3, 1.0, 30.0, 1e3, 1e8, 1e12, 1e20, 1e100, 1e155, 1e200, 1e300];
    for law in LAWS {
        for backend in BACKENDS {
            let mut c = controller_on(law, backend, |_| {});
            for at in 0..36 {
                for value in magnitudes.iter().flat_map(|m| [*m, -m]) {
                    let (mut q, mut qd) = (standing(), [0.0; 18]);
                    let (lower, upper) = match at < 18 {
                        true => (bounds.q_lower[at], bounds.q_upper[at]),
                        false => (-bounds.qd_max[at - 18], bounds.qd_max[at - 18]),
                    };
                    let what = format!("{law:?} {backend:?} coordinate {at} = {value:e}");
                    if at < 18 {
                        q[at] = value
                    } else {
                        qd[at - 18] = value
                    }
                    let out = c.tick(&input(q, qd));
                    assert_torques_within_limits(&out, &what);
                    if !(lower..=upper).contains(&value) {
                        let expected = TickError::StateOutOfBounds { coordinate: at, value, lower, upper };
                        assert_eq!(out.diagnostics.error, Some(expected), "{what}");
                        assert_eq!(out.diagnostics.fallback, Fallback::SafeTorques, "{what}");
                    }
                }
            }
        }
    }
}

/// The examples: every rate 1e8, 1e12, 1e100, 1e155, and a base x of 1e20 m.
#[test]
fn the_reported_extremes_are_refused_by_name() {
    for law in LAWS {
        let mut c = controller(law, |_| {});
        for rate in [1e8, 1e12, 1e100, 1e155] {
            let out = c.tick(&input(standing(), [rate; 18]));
            let message = out.diagnostics.error.expect("refused").to_string();
            assert_eq!(message, format!("state refused: rate of x = {rate:e} m/s is outside [-2e1, 2e1]"));
            assert_torques_within_limits(&out, &message);
        }
        let mut q = standing();
        q[0] = 1e20;
        let message = c.tick(&input(q, [0.0; 18])).diagnostics.error.expect("refused").to_string();
        assert_eq!(message, "state refused: x = 1e20 m is outside [-1e4, 1e4]");
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn non_finite_states_give_the_safe_torques(
        law in law(),
        at in 0usize..36,
        bad in prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY)],
    ) {
        let (mut q, mut qd) = (standing(), [0.0; 18]);
        if at < 18 { q[at] = bad } else { qd[at - 18] = bad }
        let out = controller(law, |_| {}).tick(&input(q, qd));
        prop_assert_eq!(out.diagnostics.error, Some(TickError::NonFiniteState));
        prop_assert_eq!(out.diagnostics.fallback, Fallback::SafeTorques);
        prop_assert_eq!(out.tau, SAFE);
    }

    #[test]
    fn a_stretched_leg_is_reported_singular(law in law(), leg in 0usize..4, haa in -0.3..0.3f64) {
        let mut q = standing();
        (q[6 + 3 * leg], q[7 + 3 * leg], q[8 + 3 * leg]) = (haa, 0.0, 0.0);
        let out = controller(law, |_| {}).tick(&input(q, [0.0; 18]));
        prop_assert_eq!(out.diagnostics.error, Some(TickError::SingularLeg(leg)));
        prop_assert_eq!(out.tau, SAFE);
    }

    /// Any stance set of two to four feet, near-standing states and swing
    /// targets anywhere from 0 to kilometres away (and with huge rates): finite
    /// torques within the limits, every law and backend; two feet refused.
    #[test]
    fn any_stance_set_and_any_swing_target_stay_within_the_limits(
        law in law(),
        clarabel in any::<bool>(),
        feet in proptest::array::uniform4(any::<bool>()),
        offsets in proptest::array::uniform18(-0.2..0.2f64),
        rates in proptest::array::uniform18(-2.0..2.0f64),
        target in proptest::array::uniform3(-1.0..1.0f64),
        scale in prop_oneof![Just(0.1), Just(1.0), Just(1e3), Just(1e9)],
    ) {
        let Ok(stance) = pushrec_control::StanceSet::new(feet) else { return Ok(()) };
        let backend = if clarabel { Backend::Clarabel } else { Backend::Dense };
        let q: [f64; 18] = std::array::from_fn(|i| standing()[i] + offsets[i]);
        let mut tick = input(q, rates);
        tick.stance = stance;
        let swing = pushrec_control::SwingTarget { position: target.map(|x| scale * x), velocity: target.map(|x| scale * x), acceleration: target.map(|x| scale * x) };
        tick.swing_targets = [swing; 4];
        let out = controller_on(law, backend, |_| {}).tick(&tick);
        assert_torques_within_limits(&out, &format!("stance {stance}"));
        if stance.count() == 2 {
            let refused = matches!(out.diagnostics.error, Some(TickError::TwoFootStance { .. }));
            prop_assert_eq!(refused, law != TorqueLaw::Optimal, "two feet: {:?}", out.diagnostics.error);
        }
    }

    #[test]
    fn far_out_states_never_give_non_finite_torques(law in law(), q in proptest::array::uniform18(-1e3..1e3f64), qd in proptest::array::uniform18(-1e4..1e4f64)) {
        let out = controller(law, |_| {}).tick(&input(q, qd));
        assert_torques_within_limits(&out, "far out");
    }

    /// Every coordinate at once, mixed signs, magnitudes 1e-3 … 1e300 (and the
    /// standing state with small mixed offsets, so that some ticks get past the
    /// envelope check), every law and backend.
    #[test]
    fn mixed_extremes_stay_within_the_limits(
        law in law(),
        clarabel in any::<bool>(),
        q_far in proptest::array::uniform18(extreme()),
        qd_far in proptest::array::uniform18(extreme()),
        scale in prop_oneof![Just(0.0), Just(1e-3), Just(1e-1), Just(1.0)],
    ) {
        let backend = if clarabel { Backend::Clarabel } else { Backend::Dense };
        let mut c = controller_on(law, backend, |_| {});
        let stand = standing();
        let near: [f64; 18] = std::array::from_fn(|i| stand[i] + scale * q_far[i].signum() * q_far[i].abs().min(1.0));
        let rates: [f64; 18] = std::array::from_fn(|i| scale * qd_far[i].signum() * qd_far[i].abs().min(10.0));
        for (q, qd) in [(q_far, qd_far), (near, rates), (near, qd_far), (q_far, rates)] {
            let out = c.tick(&input(q, qd));
            assert_torques_within_limits(&out, &format!("{law:?} {backend:?} {q:?} {qd:?}"));
        }
    }
}

/// A settings edit that makes a row group infeasible, and which slack must take it up.
type Infeasible = (&'static str, fn(&mut ControllerSettings), Group);

#[derive(Clone, Copy, Debug, PartialEq)]
enum Group {
    Stability,
    Friction,
}

/// An infeasible row group is relaxed by the elastic QP, never dropped: the
/// slack reported covers the violation of every row of that group, recomputed
/// here from the predicted forces and edge moments.
#[test]
fn an_infeasible_qp_is_solved_elastically() {
    let q = standing();
    let cases: [Infeasible; 2] = [
        ("edge margin", |s| s.min_edge_moment = 1e4, Group::Stability),
        ("normal force", |s| s.min_normal_force = 1e4, Group::Friction),
    ];
    for law in LAWS {
        for backend in BACKENDS {
            for (what, edit, group) in cases {
                let mut c = controller_on(law, backend, edit);
                let s = c.settings().clone();
                let out = c.tick(&input(q, [0.0; 18]));
                let d = &out.diagnostics;
                let what = format!("{law:?} {backend:?}, infeasible {what}");
                assert_eq!(d.fallback, Fallback::Elastic, "{what}");
                assert_eq!(d.error, None, "{what}");
                assert_torques_within_limits(&out, &what);
                let slack = if group == Group::Stability { d.stability_slack } else { d.friction_slack };
                assert!(slack > 1.0, "{what}: slack {slack}");
                let tol = 1e-6 * (1.0 + s.min_edge_moment.max(s.min_normal_force));
                for m in d.edge_moments {
                    assert!(m + d.stability_slack >= s.min_edge_moment - tol, "{what}: edge {m}, {d:?}");
                }
                let mu = s.mu / std::f64::consts::SQRT_2;
                for [ft1, ft2, fn_] in d.forces_predicted {
                    let rows = [
                        mu * fn_ - ft1,
                        mu * fn_ + ft1,
                        mu * fn_ - ft2,
                        mu * fn_ + ft2,
                        fn_ - s.min_normal_force,
                    ];
                    assert!(
                        rows.iter().all(|r| r + d.friction_slack >= -tol),
                        "{what}: rows {rows:?}, {d:?}"
                    );
                }
            }
        }
    }
}

/// Tiny torque limits stay feasible (a free fall needs no torque), so only
/// impossible limits reach the last fallback, `Hold`.
#[test]
fn impossible_torque_limits_hold_without_panicking() {
    let mut c = controller(TorqueLaw::Paper, |s| s.torque_limits = [-1.0; 12]);
    let out = c.tick(&input(standing(), [0.0; 18]));
    assert_eq!(out.diagnostics.fallback, Fallback::Hold);
    assert!(out.tau.iter().all(|t| t.is_finite()));
}

fn short_run(noise_q: f64, seed: u64) -> Vec<[f64; 12]> {
    let mut s = Scenario::parse(CASE_A).expect("case A");
    (s.duration, s.push, s.sim.noise_q, s.sim.noise_qd, s.sim.seed) =
        (0.05, None, noise_q, 10.0 * noise_q, seed);
    let run = pushrec::run::simulate(&s, &robot(), &mut |_| {}).expect("run");
    run.samples.iter().map(|x| x.tau).collect()
}

#[test]
fn sensor_noise_changes_the_torques_deterministically() {
    let clean = short_run(0.0, 0);
    let noisy = short_run(1e-3, 7);
    assert_ne!(clean, noisy, "noise must reach the controller");
    assert_eq!(noisy, short_run(1e-3, 7), "the same seed gives the same run");
    assert_ne!(noisy, short_run(1e-3, 8), "another seed gives another run");
    assert!(noisy.iter().flatten().all(|t| t.is_finite()));
}

#[test]
fn the_sweep_sets_the_noise_of_every_run() {
    let base = Scenario::parse(CASE_A).expect("case A");
    let text =
        format!("{}\n[noise]\nq = 1e-4\nqd = 2e-3\nseed = 42\n", include_str!("../../sweeps/quick.toml"));
    let spec = SweepSpec::parse(&text, "quick+noise").expect("spec");
    let file = Path::new("sweeps/quick.toml");
    let terrains = spec.resolve_terrains(&base, file).expect("terrains");
    let variants = spec.resolve_variants(&base);
    let plan = Plan { spec: &spec, base: &base, terrains: &terrains, variants: &variants };
    let job = Job { index: 0, direction_deg: 90.0, duration: 0.1, terrain: 0, variant: 2 };
    let s = plan.scenario(&job, 123.0);
    assert_eq!((s.sim.noise_q, s.sim.noise_qd, s.sim.seed), (1e-4, 2e-3, 42));
    let push = s.push.expect("push");
    assert_eq!(push.point, [0.0; 3], "through the base origin");
    assert!((push.direction[1] - 1.0).abs() < 1e-12 && push.direction[2] == 0.0);
    assert_eq!((push.force, s.control.torque_law), (123.0, TorqueLaw::Optimal));
    assert!((s.duration - (push.start + 0.1 + spec.bisection.horizon)).abs() < 1e-12);
}

/// Case A with the `paper` law and the paper's QP as published (no reach
/// rows: its hind knees reach full extension) has infeasible ticks near
/// 1.2 s. The elastic QP must bridge them without a one-tick force spike: on
/// the elastic ticks and the tick after each, no foot's true tangential force
/// changes more from one tick to the next than it does anywhere on the plain QP's ticks.
#[test]
fn elastic_ticks_bend_without_a_force_spike() {
    let mut s = Scenario::parse(CASE_A).expect("case A");
    (s.duration, s.control.torque_law) = (1.4, TorqueLaw::Paper);
    (s.control.reach_rows, s.control.max_leg_condition) = (false, f64::INFINITY);
    let run = pushrec::run::simulate(&s, &robot(), &mut |_| {}).expect("run");
    let tangential = |k: usize, foot: usize| {
        let [t1, t2, _] = run.samples[k].force_true_local[foot];
        t1.hypot(t2)
    };
    let elastic: Vec<usize> = (0..run.samples.len()).filter(|&k| run.samples[k].fallback).collect();
    assert!(!elastic.is_empty(), "case A's paper law is expected to reach an infeasible tick");
    let bridged = |k: usize| elastic.contains(&k) || (k > 0 && elastic.contains(&(k - 1)));
    let (mut on_plain, mut on_elastic) = (0.0_f64, 0.0_f64);
    for k in 1..run.samples.len() {
        let change = (0..4).map(|f| (tangential(k, f) - tangential(k - 1, f)).abs()).fold(0.0, f64::max);
        match bridged(k) {
            true => on_elastic = on_elastic.max(change),
            false => on_plain = on_plain.max(change),
        }
    }
    assert!(
        on_elastic <= on_plain,
        "elastic ticks {elastic:?}: the tangential force changes by {on_elastic:.1} N in a tick, \
         against at most {on_plain:.1} N on the plain QP's ticks"
    );
}

/// A leg a hair from stretched (knee 1e-9 to 1e-7 rad) is refused too: its
/// Jacobian is still invertible in floating point and the stance map finite,
/// so the determinant test alone has to catch it.
#[test]
fn a_nearly_stretched_leg_is_reported_singular() {
    for leg in 0..4 {
        for knee in [1e-9, 1e-8, 1e-7] {
            let mut q = standing();
            (q[7 + 3 * leg], q[8 + 3 * leg]) = (0.0, knee);
            let mut c = controller(TorqueLaw::Paper, |_| {});
            let out = c.tick(&input(q, [0.0; 18]));
            assert_eq!(out.diagnostics.error, Some(TickError::SingularLeg(leg)), "leg {leg}, knee {knee}");
            let stance = &c.kernel_outputs().stance_map;
            assert!(
                stance.iter().flatten().all(|v| v.is_finite()),
                "leg {leg}, knee {knee}: stance map finite"
            );
        }
    }
}

/// The singular-leg test is on the determinant relative to |J_leg|³ (< 1e-6),
/// not on its absolute value: a knee bent just enough that the relative
/// determinant is 2e-6 to 1e-5 (its absolute value is far below 1e-6) is not
/// refused as singular.
#[test]
fn a_leg_just_above_the_relative_threshold_is_not_singular() {
    let relative_det = |q: &[f64; 18], leg: usize| {
        let mut j = [[0.0; 18]; 12];
        Generated.foot_jacobian(q, &FLAT_GROUND, &mut j);
        let jl = Matrix3::from_fn(|r, c| j[3 * leg + r][6 + 3 * leg + c]);
        (jl.determinant() / jl.norm().powi(3), jl.determinant())
    };
    for leg in 0..4 {
        let mut q = standing();
        q[7 + 3 * leg] = 0.0;
        // The smallest knee angle on a geometric grid whose relative determinant exceeds 2e-6.
        let mut knee = 1e-7;
        loop {
            q[8 + 3 * leg] = knee;
            if relative_det(&q, leg).0.abs() >= 2e-6 {
                break;
            }
            knee *= 1.1;
        }
        let (relative, absolute) = relative_det(&q, leg);
        assert!(relative.abs() < 1e-5 && absolute.abs() < 1e-6, "leg {leg}: {relative:e}, {absolute:e}");
        let out = controller(TorqueLaw::Paper, |_| {}).tick(&input(q, [0.0; 18]));
        assert_ne!(out.diagnostics.error, Some(TickError::SingularLeg(leg)), "leg {leg}, knee {knee:e}");
    }
}
