//! What the controller is told once: gains, weights, the torque law, the
//! stability model, the QP backend, margins and the robot's limits.

use crate::limits::LimitRows;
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
    /// The largest change of a stance foot's normal force from one tick to
    /// the next, N (`optimal` law; `∞`: no limit). A foot that has just
    /// touched down starts from 0, so its load ramps in over
    /// `share / max_normal_force_step` ticks, and the other feet's loads move
    /// as gradually: on a compliant ground a load step makes its springs ring.
    pub max_normal_force_step: f64,
    /// Damping of the stance feet's motion, 1/s (0: none, the paper's held
    /// feet): the stance map keeps each stance foot's acceleration at
    /// `−foot_damping · v_foot` instead of 0. A held foot does not move, so
    /// this changes nothing on rigid ground; on a compliant ground it damps
    /// the foot against its spring.
    pub foot_damping: f64,
    /// Regularisation of the internal forces (`optimal` law), per N².
    pub force_regularization: f64,
    /// Friction coefficient μ (the pyramid uses μ/√2).
    pub mu: f64,
    /// Symmetric joint torque limits, N·m.
    pub torque_limits: [f64; 12],
    /// Total mass for the point-mass (ZMP) model, kg.
    pub total_mass: f64,
    /// The plausible state envelope; a state outside it is refused.
    pub state_bounds: StateBounds,
    /// The position-limit rows (knees short of straight, joints inside their ranges).
    pub limits: LimitRows,
    /// Largest condition number `σ_max / σ_min` of a leg's 3×3 foot Jacobian
    /// the controller acts on ([`LEG_CONDITION_MAX`] by default; `∞`: only an
    /// exactly singular leg is refused).
    pub max_leg_condition: f64,
    /// How a swing foot tracks its target (stance sets with a foot in the air).
    pub swing: SwingGains,
}

/// The swing feet's tracking: the QP's cost holds `w |a_foot(β̈) − a_d|²`
/// with `a_d = a_ref + K_p (p_ref − p) + K_v (v_ref − v)` (world frame), beside
/// the base's `W`-weighted term.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SwingGains {
    /// `K_p`, 1/s².
    pub kp: f64,
    /// `K_v`, 1/s.
    pub kv: f64,
    /// `w`, per (m/s²)², relative to the base's `W`.
    pub weight: f64,
}

impl Default for SwingGains {
    /// `K_p` 400 1/s², `K_v` 40 1/s (critically damped at 20 rad/s, as the
    /// position-limit barrier), `w` 1.
    fn default() -> Self {
        SwingGains { kp: SWING_KP, kv: SWING_KV, weight: SWING_WEIGHT }
    }
}

/// Default [`SwingGains::kp`], 1/s².
pub const SWING_KP: f64 = 400.0;
/// Default [`SwingGains::kv`], 1/s.
pub const SWING_KV: f64 = 40.0;
/// Default [`SwingGains::weight`].
pub const SWING_WEIGHT: f64 = 1.0;

/// Default [`ControllerSettings::max_leg_condition`].
pub const LEG_CONDITION_MAX: f64 = 100.0;

/// The envelope of states the controller acts on (`q` ranges and `|q̇|`
/// limits, conventions' order: x, y, z, roll, pitch, yaw, then the 12 joints).
/// A state outside it is refused with [`TickError::StateOutOfBounds`](crate::TickError)
/// and the safe torques are returned.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StateBounds {
    /// Lower bound of each coordinate of `q`, m or rad.
    pub q_lower: [f64; 18],
    /// Upper bound of each coordinate of `q`, m or rad.
    pub q_upper: [f64; 18],
    /// Largest `|q̇|` of each coordinate, m/s or rad/s.
    pub qd_max: [f64; 18],
}

/// Default `|x|`, `|y|` bound of the base, m (an odometry frame kilometres wide).
pub const BASE_XY_MAX: f64 = 1e4;
/// Default `|z|` bound of the base, m.
pub const BASE_Z_MAX: f64 = 1e3;
/// Default `|roll|`, `|pitch|` bound, rad: short of the ZYX Euler singularity at pitch ±π/2.
pub const BASE_TILT_MAX: f64 = 1.4;
/// Default `|yaw|` bound, rad (yaw may be unwrapped over many turns).
pub const BASE_YAW_MAX: f64 = 1e3;
/// Default `|ẋ|, |ẏ|, |ż|` bound, m/s.
pub const BASE_SPEED_MAX: f64 = 20.0;
/// Default bound of the Euler-angle rates, rad/s.
pub const BASE_ANGULAR_RATE_MAX: f64 = 50.0;
/// Default joint rate bound, rad/s.
pub const JOINT_RATE_MAX: f64 = 100.0;
/// Default joint range where the URDF gives none, rad.
pub const JOINT_ANGLE_MAX: f64 = 2.0 * std::f64::consts::PI;
/// How far past its URDF range a joint may be measured before the state is refused, rad.
pub const JOINT_RANGE_MARGIN: f64 = 0.5;

impl StateBounds {
    /// The defaults for `robot`: joint ranges from the URDF's `<limit lower upper>`
    /// widened by [`JOINT_RANGE_MARGIN`] (±[`JOINT_ANGLE_MAX`] where the URDF
    /// gives none), and the documented constants of this module elsewhere.
    pub fn for_robot(robot: &Robot) -> Self {
        let mut b = Self::without_joint_ranges();
        for (j, range) in robot.joint_ranges.iter().enumerate() {
            if let Some([lo, hi]) = range {
                (b.q_lower[6 + j], b.q_upper[6 + j]) = (lo - JOINT_RANGE_MARGIN, hi + JOINT_RANGE_MARGIN);
            }
        }
        b
    }

    /// The defaults with every joint range ±[`JOINT_ANGLE_MAX`].
    pub fn without_joint_ranges() -> Self {
        let base_q = [BASE_XY_MAX, BASE_XY_MAX, BASE_Z_MAX, BASE_TILT_MAX, BASE_TILT_MAX, BASE_YAW_MAX];
        let base_qd = [BASE_SPEED_MAX, BASE_SPEED_MAX, BASE_SPEED_MAX];
        let q_upper = std::array::from_fn(|i| if i < 6 { base_q[i] } else { JOINT_ANGLE_MAX });
        let qd_max = std::array::from_fn(|i| match i {
            0..=2 => base_qd[i],
            3..=5 => BASE_ANGULAR_RATE_MAX,
            _ => JOINT_RATE_MAX,
        });
        StateBounds { q_lower: q_upper.map(|v: f64| -v), q_upper, qd_max }
    }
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
