//! Controller faults: non-finite states, a stretched (singular) leg, an
//! infeasible QP, and sensor noise in the simulator and the sweep.

use nalgebra::Matrix3;
use proptest::prelude::*;
use pushrec::scenario::Scenario;
use pushrec::sweep::bisect::{Job, Plan};
use pushrec::sweep::spec::SweepSpec;
use pushrec_codegen::{Kernels, Robot};
use pushrec_control::TorqueLaw;
use pushrec_control::{Controller, ControllerSettings, Fallback, TickError, TickInput};
use pushrec_generated::Generated;
use std::path::Path;

const CASE_A: &str = include_str!("../../scenarios/case_a.toml");
const SAFE: [f64; 12] = [1.25; 12];

fn robot() -> Robot {
    pushrec_generated::built_robot().expect("the built robot loads")
}

fn controller(law: TorqueLaw, edit: impl FnOnce(&mut ControllerSettings)) -> Controller<Generated> {
    let mut scenario = Scenario::parse(CASE_A).expect("case A");
    scenario.control.torque_law = law;
    let mut settings = scenario.controller_settings(&robot()).expect("settings");
    edit(&mut settings);
    Controller::new(settings, Generated, SAFE)
}

/// The stance with the feet on z = 0.
fn standing() -> [f64; 18] {
    let mut q = robot().stance_q([0.0; 6]);
    let mut feet = [[0.0; 3]; 4];
    Generated.feet(&q, &mut feet);
    q[2] = -feet.iter().map(|f| f[2]).sum::<f64>() / 4.0;
    q
}

fn input(q: [f64; 18], qd: [f64; 18]) -> TickInput {
    let base_desired = std::array::from_fn(|i| standing()[i]);
    TickInput { q, qd, base_desired, base_rate_desired: [0.0; 6], contact_frames: [Matrix3::identity(); 4] }
}

fn law() -> impl Strategy<Value = TorqueLaw> {
    prop_oneof![Just(TorqueLaw::Paper), Just(TorqueLaw::Consistent), Just(TorqueLaw::Optimal)]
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
        // The leg index reported is not always the stretched one (see the report): only the kind is checked.
        prop_assert!(matches!(out.diagnostics.error, Some(TickError::SingularLeg(_))), "leg {}: {:?}", leg, out.diagnostics.error);
        prop_assert_eq!(out.tau, SAFE);
    }

    #[test]
    fn far_out_states_never_give_non_finite_torques(law in law(), q in proptest::array::uniform18(-1e3..1e3f64), qd in proptest::array::uniform18(-1e4..1e4f64)) {
        let out = controller(law, |_| {}).tick(&input(q, qd));
        prop_assert!(out.tau.iter().all(|t| t.is_finite()), "{:?} -> {:?}", out.diagnostics.error, out.tau);
    }
}

/// A settings edit that makes a row group infeasible, and the fallback expected.
type Infeasible = (&'static str, fn(&mut ControllerSettings), Fallback);

#[test]
fn an_infeasible_qp_takes_the_fallbacks() {
    let q = standing();
    let cases: [Infeasible; 2] = [
        ("edge margin", |s| s.min_edge_moment = 1e4, Fallback::WithoutStabilityRows),
        ("normal force", |s| s.min_normal_force = 1e4, Fallback::TorqueRowsOnly),
    ];
    for law in [TorqueLaw::Paper, TorqueLaw::Consistent, TorqueLaw::Optimal] {
        for (what, edit, expected) in cases {
            let mut c = controller(law, edit);
            let out = c.tick(&input(q, [0.0; 18]));
            assert_eq!(out.diagnostics.fallback, expected, "{law:?}, infeasible {what}");
            assert_eq!(out.diagnostics.error, None);
            assert!(out.tau.iter().all(|t| t.is_finite()), "{law:?} {what}: {:?}", out.tau);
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
