//! What the controller is told once: gains, weights, the torque law, the
//! stability model, the QP backend, margins and the robot's limits.

use pushrec_codegen::Robot;

/// How joint torques are derived from the admissible base accelerations.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize), serde(rename_all = "lowercase"))]
pub enum TorqueLaw {
    /// `τ = (S_aᵀ)^# (M_β β̈ + V_β + G_β)`, the paper's Eq. 21 minimum-norm torques.
    Paper,
    /// The torques that realise exactly the minimum-norm contact forces of Eq. 23.
    Consistent,
    /// The QP also chooses the contact forces (18 variables, 6 equalities).
    Optimal,
}

/// Which tumbling condition the QP enforces.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize), serde(rename_all = "lowercase"))]
pub enum StabilityModel {
    /// The paper's edge moments with leg masses (L¹, L²).
    Full,
    /// Point-mass ZMP: all mass at the base origin moving with the base.
    Zmp,
    /// No stability rows.
    None,
}

/// QP backend.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize), serde(rename_all = "lowercase"))]
pub enum Backend {
    /// Fixed-size Goldfarb–Idnani dual active set, allocation-free, warm-started.
    Dense,
    /// Clarabel interior point, set up once and updated in place (feature `clarabel`).
    #[cfg(feature = "clarabel")]
    Clarabel,
}

/// Controller settings (gains in the order x, y, z, roll, pitch, yaw).
#[derive(Clone, Debug, PartialEq)]
pub struct ControllerSettings {
    /// `K_p`, 1/s².
    pub kp: [f64; 6],
    /// `K_v`, 1/s.
    pub kv: [f64; 6],
    /// Diagonal of `W`.
    pub weights: [f64; 6],
    /// Torque law.
    pub torque_law: TorqueLaw,
    /// Stability model.
    pub stability: StabilityModel,
    /// Whether the friction rows take part.
    pub friction_rows: bool,
    /// QP backend.
    pub backend: Backend,
    /// `m_min`, N·m.
    pub min_edge_moment: f64,
    /// `f_min`, N.
    pub min_normal_force: f64,
    /// Regularisation of the internal forces (`optimal` law), per N².
    pub force_regularization: f64,
    /// Friction coefficient μ (the pyramid uses μ/√2).
    pub mu: f64,
    /// Symmetric joint torque limits, N·m.
    pub torque_limits: [f64; 12],
    /// Total mass for the point-mass (ZMP) model, kg.
    pub total_mass: f64,
}

/// A robot description the controller cannot run on.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("joint {joint}: the URDF gives no effort limit (<limit effort>), which the torque rows need")]
pub struct MissingTorqueLimit {
    /// Joint name.
    pub joint: String,
}

/// The robot's symmetric joint torque limits, N·m (leg order), from the URDF's
/// `<limit effort>`; every joint must have one.
pub fn torque_limits(robot: &Robot) -> Result<[f64; 12], MissingTorqueLimit> {
    let mut limits = [0.0; 12];
    for (i, limit) in robot.torque_limits.iter().enumerate() {
        let joint = || robot.model.legs[i / 3].joints[i % 3].clone();
        limits[i] = limit.ok_or_else(|| MissingTorqueLimit { joint: joint() })?;
    }
    Ok(limits)
}
