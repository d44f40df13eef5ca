//! The nominal standing state and the torques that hold it.

use super::SimError;
use crate::ground::Ground;
use crate::settings::TerrainKind;
use nalgebra::{SMatrix, SVector, Vector3};
use pushrec_codegen::algo::{contact_point, forward_kinematics};
use pushrec_codegen::linalg::Vec3;
use pushrec_codegen::model::GRAVITY;
use pushrec_codegen::Robot;
use pushrec_generated::{Generated, Kernels, Normals};

/// The nominal standing configuration `q` (18) on `ground`.
///
/// Joint angles are `robot.stance`; the base is aligned with the ground
/// (`pitch = ground.base_pitch()`, roll = yaw = 0) with `x = y = 0`, and its
/// height `z` (m) puts the feet on the ground plane (through the world origin):
/// the mean height of the four feet along the normal is made zero (the feet of
/// a posture symmetric in the base frame lie exactly on the plane). On soft
/// ground the base is lowered further so that each spring is pre-compressed by
/// its static share `m g / 4 / K` along the normal (m: total mass, K: stiffness).
/// Feet are computed from `robot`'s own model (generic algorithms).
pub fn standing_state(robot: &Robot, ground: &Ground) -> [f64; 18] {
    let mut q = robot.stance_q([0.0, 0.0, 0.0, 0.0, ground.base_pitch(), 0.0]);
    let n = ground.normal();
    let mean_height = feet_of(robot, &q, &ground.normals()).iter().map(|p| n.dot(p)).sum::<f64>() / 4.0;
    let sink = match ground.kind {
        TerrainKind::Soft => static_share(robot) / ground.stiffness,
        _ => 0.0,
    };
    // Moving the base by Δz along world z moves every foot by n_z·Δz along the normal.
    q[2] = -(mean_height + sink) / n.z;
    q
}

/// Each foot's share of the weight, `m g / 4` (N).
pub fn static_share(robot: &Robot) -> f64 {
    robot.model.total_mass() * GRAVITY[2].abs() / 4.0
}

/// Foot contact points (world, m) of `robot` at `q` on ground of normals
/// `normals`, from the generic algorithms.
pub fn feet_of(robot: &Robot, q: &[f64; 18], normals: &Normals) -> [Vector3<f64>; 4] {
    let kin = forward_kinematics(&robot.model, q);
    std::array::from_fn(|l| Vector3::from(contact_point(&kin, &robot.model.feet[l], &Vec3(normals[l])).0))
}

/// Joint torques (12, N·m) that hold the robot still at `q` with `q̇ = 0` and
/// all four feet in contact on ground of normals `normals`: the base rows `G_b = J_bᵀ F` are solved for the
/// minimum-norm contact forces `F` (12, world, N), then `τ = G_j − J_jᵀ F`.
/// Returns `(τ, F)`; fails if the feet span no support (singular `J_bᵀ J_b`).
pub fn holding_torques(q: &[f64; 18], normals: &Normals) -> Result<([f64; 12], [[f64; 3]; 4]), SimError> {
    let k = Generated;
    let (mut g, mut j) = ([0.0; 18], [[0.0; 18]; 12]);
    k.gravity(q, &mut g);
    k.foot_jacobian(q, normals, &mut j);
    let jac = SMatrix::<f64, 12, 18>::from_fn(|r, c| j[r][c]);
    let jb = jac.fixed_columns::<6>(0).into_owned();
    let gb = SVector::<f64, 6>::from_fn(|i, _| g[i]);
    let normal = (jb.transpose() * jb)
        .cholesky()
        .ok_or(SimError::Singular { what: "support (J_bᵀ J_b)", time: 0.0 })?;
    let f = jb * normal.solve(&gb);
    let tau_v = SVector::<f64, 12>::from_fn(|i, _| g[6 + i]) - jac.fixed_columns::<12>(6).transpose() * f;
    let forces = std::array::from_fn(|l| [f[3 * l], f[3 * l + 1], f[3 * l + 2]]);
    Ok((std::array::from_fn(|i| tau_v[i]), forces))
}
