//! Mechanical energy, for checks and reports.

use pushrec_codegen::algo::{forward_kinematics, point_position};
use pushrec_codegen::model::GRAVITY;
use pushrec_codegen::Robot;
use pushrec_generated::{Generated, Kernels};

/// Kinetic and potential energy `(T, U)` of `robot` at `(q, q̇)`, J:
/// `T = ½ q̇ᵀ M q̇` (generated mass matrix), `U = −Σ m_k g·p_k` over the
/// segments' centres of mass (generic kinematics; zero at world z = 0).
pub fn mechanical_energy(robot: &Robot, q: &[f64; 18], qd: &[f64; 18]) -> (f64, f64) {
    let mut m = [[0.0; 18]; 18];
    Generated.mass_matrix(q, &mut m);
    let kinetic = 0.5 * (0..18).map(|i| qd[i] * (0..18).map(|j| m[i][j] * qd[j]).sum::<f64>()).sum::<f64>();
    let kin = forward_kinematics(&robot.model, q);
    let potential = robot
        .model
        .segments
        .iter()
        .map(|&k| {
            let body = &robot.model.bodies[k];
            let p = point_position(&kin, k, body.mass.com).0;
            -body.mass.mass * (0..3).map(|r| GRAVITY[r] * p[r]).sum::<f64>()
        })
        .sum();
    (kinetic, potential)
}
