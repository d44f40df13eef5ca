//! What one control tick of a simulated run leaves behind: the data of the
//! CSV log, the figures and the summary.

use pushrec_codegen::stance::StanceSet;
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
    /// Desired base rates `β̇_d`.
    pub base_rate_desired: [f64; 6],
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
    /// Edge moments `L¹β̈ + L²` with the admissible β̈, N·m: edges 41, 34, 23, 12
    /// with four feet down, else the stance set's support edges in the
    /// conventions' order ([`Sample::edge_names`]) and 0 in the unused entries.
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
    /// The feet on the ground this tick (the controller's stance set), leg order.
    pub stance: [bool; 4],
    /// Each swing foot's target contact point, world, m (zero for a stance foot).
    pub swing_target: [[f64; 3]; 4],
    /// The impulse of each foot that touched down during this tick's period, world, N·s (else zero).
    pub impulse: [[f64; 3]; 4],
    /// The step supervisor's state after this tick (runs with `[stepping]`).
    pub stepping: Option<crate::footwork::StepSample>,
}

impl Sample {
    /// The stance set of the tick.
    pub fn stance_set(&self) -> StanceSet {
        StanceSet::new(self.stance).unwrap_or_default()
    }

    /// The support edges of the tick's stance set in the conventions' order, as
    /// `"ij"` names; [`Sample::edge_moments`] holds their moments in this order.
    pub fn edge_names(&self) -> Vec<String> {
        let (edges, count) = self.stance_set().edges();
        edges[..count].iter().map(|(i, j)| format!("{}{}", i + 1, j + 1)).collect()
    }

    /// Minimum edge moment over the tick's support edges, N·m.
    pub fn min_edge_moment(&self) -> f64 {
        let count = self.stance_set().edges().1;
        self.edge_moments[..count].iter().copied().fold(f64::INFINITY, f64::min)
    }
}
