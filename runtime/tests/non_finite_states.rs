//! Every law × state slot × non-finite value (3 × 36 × 3 = 324 cases): the
//! controller refuses the state with `NonFiniteState` and the safe torques,
//! and the next good state is answered as if the bad one had never come.

use nalgebra::Matrix3;
use pushrec::scenario::Scenario;
use pushrec_codegen::{Kernels, FLAT_GROUND};
use pushrec_control::{Controller, Fallback, TickError, TickInput, TorqueLaw};
use pushrec_generated::Generated;

const CASE_A: &str = include_str!("../../scenarios/case_a.toml");
const SAFE: [f64; 12] = [1.25; 12];

/// The stance with the feet on z = 0, targeting itself.
fn standing() -> TickInput {
    let robot = pushrec_generated::built_robot().expect("robot");
    let mut q = robot.stance_q([0.0; 6]);
    let mut feet = [[0.0; 3]; 4];
    Generated.feet(&q, &FLAT_GROUND, &mut feet);
    q[2] = -feet.iter().map(|f| f[2]).sum::<f64>() / 4.0;
    let base_desired = std::array::from_fn(|i| q[i]);
    TickInput {
        q,
        qd: [0.0; 18],
        base_desired,
        base_rate_desired: [0.0; 6],
        contact_frames: [Matrix3::identity(); 4],
        ..TickInput::default()
    }
}

#[test]
fn every_non_finite_slot_gives_the_safe_torques_for_every_law() {
    let robot = pushrec_generated::built_robot().expect("robot");
    let good = standing();
    let mut cases = 0;
    for law in [TorqueLaw::Paper, TorqueLaw::Consistent, TorqueLaw::Optimal] {
        let mut scenario = Scenario::parse(CASE_A).expect("case A");
        scenario.control.torque_law = law;
        let settings = scenario.controller_settings(&robot).expect("settings");
        let mut controller = Controller::new(settings.clone(), Generated, SAFE);
        let expected = Controller::new(settings, Generated, SAFE).tick(&good);
        assert!(expected.tau.iter().all(|t| t.is_finite()) && expected.diagnostics.error.is_none());
        for slot in 0..36 {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let mut input = good.clone();
                if slot < 18 {
                    input.q[slot] = bad;
                } else {
                    input.qd[slot - 18] = bad;
                }
                let out = controller.tick(&input);
                let what = format!("{law:?}, slot {slot}, {bad}");
                assert_eq!(out.diagnostics.error, Some(TickError::NonFiniteState), "{what}");
                assert_eq!(out.diagnostics.fallback, Fallback::SafeTorques, "{what}");
                assert_eq!(out.tau, SAFE, "{what}");
                let after = controller.tick(&good);
                let differs = after.tau.iter().zip(&expected.tau).any(|(a, b)| (a - b).abs() > 1e-9);
                assert!(!differs, "{what}: the next good tick differs: {:?}", after.tau);
                cases += 1;
            }
        }
    }
    assert_eq!(cases, 324);
}
