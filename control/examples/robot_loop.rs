//! The controller in a robot's own loop, without the simulator: what to copy
//! into your control code. Run with `cargo run --release -p pushrec-control --example robot_loop`.
//!
//! Your state estimator supplies `q`, `q̇` (conventions: base x, y, z, roll,
//! pitch, yaw as ZYX Euler angles and their rates, then 12 joints LF, LH, RH, RF);
//! here a stand-in swings the base 2 cm along x.

use nalgebra::Matrix3;
use pushrec_control::limits::{JOINT_LIMIT_MARGIN, LIMIT_RATE, REACH_MARGIN};
use pushrec_control::{
    torque_limits, Backend, Controller, ControllerSettings, LimitRows, StabilityModel, StateBounds,
    TickInput, TorqueLaw, LEG_CONDITION_MAX,
};
use pushrec_generated::{built_robot, Generated, Kernels, FLAT_GROUND};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let robot = built_robot()?;
    let settings = ControllerSettings {
        kp: [100.0, 100.0, 400.0, 400.0, 400.0, 100.0], // 1/s², x y z roll pitch yaw
        kv: [20.0, 20.0, 40.0, 40.0, 40.0, 20.0],       // 1/s
        weights: [1.0; 6],
        torque_law: TorqueLaw::Optimal,
        stability: StabilityModel::Full,
        friction_rows: true,
        backend: Backend::Dense,
        min_edge_moment: 5.0,                 // N·m
        min_normal_force: 10.0,               // N
        max_normal_force_step: f64::INFINITY, // N per tick: no limit
        force_regularization: 1e-6,
        foot_damping: 0.0, // 1/s: held feet
        mu: 0.6,
        torque_limits: torque_limits(&robot)?, // from the URDF's <limit effort>
        total_mass: robot.model.total_mass(),
        state_bounds: StateBounds::for_robot(&robot), // joint ranges from the URDF
        // knees kept 10 mm short of full extension, joints 0.05 rad inside their URDF ranges
        limits: LimitRows::for_robot(&robot, REACH_MARGIN, JOINT_LIMIT_MARGIN, LIMIT_RATE),
        max_leg_condition: LEG_CONDITION_MAX,
        swing: pushrec_control::SwingGains::default(),
    };
    let mut controller = Controller::new(settings, Generated, [0.0; 12]);

    // Nominal stance with the feet on flat ground (z = 0).
    let mut q = robot.stance_q([0.0; 6]);
    let mut feet = [[0.0; 3]; 4];
    Generated.feet(&q, &FLAT_GROUND, &mut feet);
    q[2] = -feet.iter().map(|f| f[2]).fold(f64::INFINITY, f64::min);
    let target: [f64; 6] = std::array::from_fn(|i| q[i]);
    let ground = [Matrix3::identity(); 4]; // contact frames: columns t1, t2, normal (world)

    let (dt, mut peak) = (1e-3, 0.0_f64);
    for k in 0..1000 {
        let t = k as f64 * dt;
        let (mut q_now, mut qd_now) = (q, [0.0; 18]); // ← read these from your robot
        q_now[0] += 0.02 * (2.0 * t).sin();
        qd_now[0] = 0.04 * (2.0 * t).cos();
        let input = TickInput {
            q: q_now,
            qd: qd_now,
            base_desired: target,
            base_rate_desired: [0.0; 6],
            contact_frames: ground,
            ..TickInput::default()
        };
        let out = controller.tick(&input); // no heap allocation with the dense backend
        peak = out.tau.iter().fold(peak, |m, t| m.max(t.abs())); // → send out.tau to the drives
        if k % 250 == 0 {
            let d = &out.diagnostics;
            println!(
                "t = {t:.3} s  β̈_x = {:+.3} m/s²  min edge moment {:.1} N·m  {:?}",
                d.acc_admissible[0],
                d.edge_moments.iter().fold(f64::INFINITY, |a, &b| a.min(b)),
                d.qp.status
            );
        }
    }
    println!("{}: 1000 ticks, peak |τ| = {peak:.2} N·m", robot.name);
    Ok(())
}
