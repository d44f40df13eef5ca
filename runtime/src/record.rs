//! What one control tick of a simulated run leaves behind: the data of the
//! CSV log, the figures and the summary.

use serde::Serialize;

/// One control tick of a run, SI units, world frame unless noted.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Sample {
    /// Time, s.
    pub t: f64,
    /// True configuration `q` (18).
    pub q: [f64; 18],
    /// True velocity `q̇` (18).
    pub qd: [f64; 18],
    /// Desired base pose `β_d`: x, y, z, roll, pitch, yaw.
    pub base_desired: [f64; 6],
    /// Desired base accelerations `β̈_d` from the PD law.
    pub acc_desired: [f64; 6],
    /// Admissible base accelerations `β̈` from the QP.
    pub acc_admissible: [f64; 6],
    /// Joint torques applied, N·m (12, leg order).
    pub tau: [f64; 12],
    /// Joint torque limits, N·m (12, symmetric ±).
    pub tau_limit: [f64; 12],
    /// Contact forces the controller predicted, world, N (4 × 3, leg order).
    pub force_predicted: [[f64; 3]; 4],
    /// True contact forces of the simulator, world, N.
    pub force_true: [[f64; 3]; 4],
    /// True contact forces in each foot's contact frame (t1, t2, n), N.
    pub force_true_local: [[f64; 3]; 4],
    /// Predicted contact forces in each foot's contact frame (t1, t2, n), N.
    pub force_predicted_local: [[f64; 3]; 4],
    /// Edge moments `L¹β̈ + L²` with the admissible β̈ (edges 41, 34, 23, 12), N·m.
    pub edge_moments: [f64; 4],
    /// Friction coefficient μ of the ground (for slip limits).
    pub mu: f64,
    /// Foot positions, world, m.
    pub feet: [[f64; 3]; 4],
    /// Push force acting, world, N.
    pub push: [f64; 3],
    /// QP iterations of this tick.
    pub qp_iterations: u32,
    /// Whether the controller took its fallback this tick.
    pub fallback: bool,
    /// Each leg's hip–foot distance over its full extension (1: straight), leg order.
    pub leg_reach: [f64; 4],
    /// Each leg's knee bend from straight, rad, positive the way its stance
    /// bends it (negative: the knee is bent the wrong way round).
    pub knee_bend: [f64; 4],
    /// Wall time of the QP solve, µs (not deterministic; excluded from log comparisons).
    pub qp_time_us: f64,
}

impl Sample {
    /// Minimum edge moment, N·m.
    pub fn min_edge_moment(&self) -> f64 {
        self.edge_moments.iter().copied().fold(f64::INFINITY, f64::min)
    }
}
