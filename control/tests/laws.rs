//! The controller's torque laws against the full dynamics equation, at rest
//! and in random stance states.

use nalgebra::{Matrix3, SMatrix, SVector};
use pushrec_codegen::{KernelOutputs, Kernels, Robot, FLAT_GROUND};
use pushrec_control::{Backend, StabilityModel, TorqueLaw};
use pushrec_control::{Controller, ControllerSettings, Fallback, TickInput};
use pushrec_generated::Generated;

fn robot() -> Robot {
    pushrec_generated::built_robot().expect("the built robot loads")
}

/// The nominal stance with the base at rest, feet on z = 0.
fn standing(robot: &Robot) -> [f64; 18] {
    let mut q = robot.stance_q([0.0; 6]);
    let mut feet = [[0.0; 3]; 4];
    Generated.feet(&q, &FLAT_GROUND, &mut feet);
    q[2] = -feet.iter().map(|f| f[2]).sum::<f64>() / 4.0;
    q
}

fn settings(robot: &Robot, law: TorqueLaw) -> ControllerSettings {
    ControllerSettings {
        kp: [10.0, 1.0, 10.0, 1.0, 10.0, 1.0],
        kv: [1.0, 0.1, 1.0, 0.1, 1.0, 0.1],
        weights: [1.0; 6],
        torque_law: law,
        stability: StabilityModel::Full,
        friction_rows: true,
        backend: Backend::Dense,
        min_edge_moment: 0.0,
        min_normal_force: 0.0,
        max_normal_force_step: f64::INFINITY,
        foot_damping: 0.0,
        force_regularization: 1e-4,
        mu: 0.25,
        torque_limits: robot.torque_limits.map(|l| l.unwrap_or(30.0)),
        total_mass: robot.model.total_mass(),
        state_bounds: pushrec_control::StateBounds::for_robot(robot),
        limits: pushrec_control::LimitRows::off(),
        max_leg_condition: f64::INFINITY,
        swing: pushrec_control::SwingGains::default(),
    }
}

fn input(q: [f64; 18], qd: [f64; 18], desired: [f64; 6]) -> TickInput {
    TickInput {
        q,
        qd,
        base_desired: desired,
        base_rate_desired: [0.0; 6],
        contact_frames: [Matrix3::identity(); 4],
        ..TickInput::default()
    }
}

/// Residual of `M q̈ + V + G = [0; τ] + Jᵀ F` with `q̈ = S β̈ + c`.
fn dynamics_residual(k: &KernelOutputs, acc: &[f64; 6], tau: &[f64; 12], forces: &[[f64; 3]; 4]) -> f64 {
    let m = SMatrix::<f64, 18, 18>::from_fn(|i, j| k.mass_matrix[i][j]);
    let s = SMatrix::<f64, 18, 6>::from_fn(|i, j| k.stance_map[i][j]);
    let j = SMatrix::<f64, 12, 18>::from_fn(|i, c| k.foot_jacobian[i][c]);
    let qdd = s * SVector::<f64, 6>::from(*acc) + SVector::<f64, 18>::from(k.stance_offset);
    let f = SVector::<f64, 12>::from_fn(|i, _| forces[i / 3][i % 3]);
    let mut rhs = j.transpose() * f;
    for i in 0..12 {
        rhs[6 + i] += tau[i];
    }
    let lhs = m * qdd + SVector::<f64, 18>::from(k.coriolis) + SVector::<f64, 18>::from(k.gravity);
    (lhs - rhs).abs().max()
}

#[test]
fn at_rest_every_law_holds_the_weight_with_zero_acceleration() {
    let robot = robot();
    let q = standing(&robot);
    let weight = robot.model.total_mass() * 9.81;
    for law in [TorqueLaw::Paper, TorqueLaw::Consistent, TorqueLaw::Optimal] {
        let mut controller = Controller::new(settings(&robot, law), Generated, [0.0; 12]);
        let out = controller.tick(&input(q, [0.0; 18], [q[0], q[1], q[2], q[3], q[4], q[5]]));
        let d = &out.diagnostics;
        assert_eq!(d.fallback, Fallback::None, "{law:?}");
        assert!(d.acc_admissible.iter().all(|a| a.abs() < 1e-9), "{law:?}: {:?}", d.acc_admissible);
        let fz: f64 = d.forces_predicted.iter().map(|f| f[2]).sum();
        assert!((fz - weight).abs() < 1e-6 * weight, "{law:?}: vertical force {fz} vs weight {weight}");
        assert!(d.edge_moments.iter().all(|&m| m > 0.0), "{law:?}: {:?}", d.edge_moments);
    }
}

#[test]
fn consistent_and_optimal_torques_realise_their_forces_exactly() {
    let robot = robot();
    let q0 = standing(&robot);
    let mut rng = 0x2545_f491_4f6c_dd1d_u64;
    let mut uniform = move || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        (rng >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    for law in [TorqueLaw::Consistent, TorqueLaw::Optimal] {
        let mut controller = Controller::new(settings(&robot, law), Generated, [0.0; 12]);
        for _ in 0..50 {
            let mut q = q0;
            let mut qd = [0.0; 18];
            for i in 0..18 {
                q[i] += 0.03 * uniform();
                qd[i] = 0.3 * uniform();
            }
            let desired = [q0[0] + 0.05 * uniform(), 0.0, q0[2], 0.0, 0.0, 0.0];
            let out = controller.tick(&input(q, qd, desired));
            let residual = dynamics_residual(
                controller.kernel_outputs(),
                &out.diagnostics.acc_admissible,
                &out.tau,
                &out.diagnostics.forces_predicted,
            );
            assert!(residual < 1e-8, "{law:?}: dynamics residual {residual}");
        }
    }
}

#[test]
fn paper_torques_give_the_commanded_base_acceleration_but_not_the_predicted_forces() {
    let robot = robot();
    let q = standing(&robot);
    let mut controller = Controller::new(settings(&robot, TorqueLaw::Paper), Generated, [0.0; 12]);
    let out = controller.tick(&input(q, [0.0; 18], [q[0] + 0.02, q[1], q[2], q[3], q[4], q[5]]));
    let k = controller.kernel_outputs().clone();
    // The reduced dynamics (Eq. 21) holds: Sᵀ(M q̈ + h) = S_aᵀ τ.
    let m = SMatrix::<f64, 18, 18>::from_fn(|i, j| k.mass_matrix[i][j]);
    let s = SMatrix::<f64, 18, 6>::from_fn(|i, j| k.stance_map[i][j]);
    let acc = SVector::<f64, 6>::from(out.diagnostics.acc_admissible);
    let h = m * SVector::<f64, 18>::from(k.stance_offset)
        + SVector::<f64, 18>::from(k.coriolis)
        + SVector::<f64, 18>::from(k.gravity);
    let lhs = s.transpose() * (m * s * acc + h);
    let rhs = s.fixed_rows::<12>(6).transpose() * SVector::<f64, 12>::from(out.tau);
    assert!((lhs - rhs).abs().max() < 1e-8);
    // …but its torques do not in general realise the minimum-norm forces.
    let residual =
        dynamics_residual(&k, &out.diagnostics.acc_admissible, &out.tau, &out.diagnostics.forces_predicted);
    assert!(residual > 1e-3, "paper law unexpectedly consistent: residual {residual}");
}

#[test]
fn non_finite_state_gives_the_safe_torques() {
    let robot = robot();
    let mut q = standing(&robot);
    q[7] = f64::NAN;
    let safe = [1.5; 12];
    let mut controller = Controller::new(settings(&robot, TorqueLaw::Paper), Generated, safe);
    let out = controller.tick(&input(q, [0.0; 18], [0.0; 6]));
    assert_eq!(out.tau, safe);
    assert_eq!(out.diagnostics.fallback, Fallback::SafeTorques);
    assert!(out.diagnostics.error.is_some());
}
