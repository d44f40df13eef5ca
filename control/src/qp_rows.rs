//! The QP of the tick (paper Eqs. 42–43) in the form `½xᵀHx + fᵀx`,
//! `A x ≥ b`, over `N` variables whose first six are `β̈`.
//!
//! Row layout (48 rows): 4 stability rows (edges 41, 34, 23, 12), 20
//! friction rows (5 per foot: ±t1, ±t2 against `μ_n f_n`, and `f_n ≥ f_min`),
//! 24 torque rows (`τ ≤ τ_max`, then `τ ≥ τ_min`). A disabled row has the
//! bound `−∞`.

use super::reduced::Affine12;
use nalgebra::Matrix3;
use pushrec_qp::QpProblem;

/// Rows of the QP.
pub const ROWS: usize = 48;
/// First stability row.
pub const STABILITY: usize = 0;
/// First friction row.
pub const FRICTION: usize = 4;
/// First torque row.
pub const TORQUE: usize = 24;

/// Which row groups take part.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RowGroups {
    /// Stability rows.
    pub stability: bool,
    /// Friction rows.
    pub friction: bool,
    /// Torque rows.
    pub torque: bool,
}

/// Everything the rows are built from.
pub struct RowData<'a, const N: usize> {
    /// Edge rows `L¹` (4 × 6) and `L²` (4).
    pub edges: (&'a [[f64; 6]; 4], &'a [f64; 4]),
    /// Margin `m_min`, N·m.
    pub min_edge_moment: f64,
    /// Contact forces, world, as a map of x.
    pub forces: &'a Affine12<N>,
    /// Contact frames (columns t1, t2, n), world.
    pub frames: &'a [Matrix3<f64>; 4],
    /// Pyramid coefficient `μ_n = μ/√2`.
    pub mu_pyramid: f64,
    /// `f_min`, N.
    pub min_normal_force: f64,
    /// Torques as a map of x.
    pub torques: &'a Affine12<N>,
    /// Torque limits (symmetric), N·m.
    pub torque_limits: &'a [f64; 12],
}

/// Writes the cost: `W`-weighted distance of `β̈` to `acc_desired`, plus
/// `regularization · |x[6..]|²`.
pub fn write_cost<const N: usize>(
    p: &mut QpProblem<N, ROWS>,
    weights: &[f64; 6],
    acc_desired: &[f64; 6],
    regularization: f64,
) {
    p.hessian = [[0.0; N]; N];
    p.linear = [0.0; N];
    for i in 0..N {
        if i < 6 {
            p.hessian[i][i] = 2.0 * weights[i];
            p.linear[i] = -2.0 * weights[i] * acc_desired[i];
        } else {
            p.hessian[i][i] = 2.0 * regularization;
        }
    }
}

/// Writes all 48 rows.
pub fn write_rows<const N: usize>(p: &mut QpProblem<N, ROWS>, d: &RowData<N>, groups: RowGroups) {
    p.n_eq = 0;
    write_stability(p, d, groups.stability);
    write_friction(p, d, groups.friction);
    write_torque(p, d, groups.torque);
}

fn write_stability<const N: usize>(p: &mut QpProblem<N, ROWS>, d: &RowData<N>, enabled: bool) {
    let (gain, offset) = d.edges;
    for e in 0..4 {
        let row = &mut p.rows[STABILITY + e];
        *row = [0.0; N];
        row[..6].copy_from_slice(&gain[e]);
        p.bounds[STABILITY + e] = if enabled { d.min_edge_moment - offset[e] } else { f64::NEG_INFINITY };
    }
}

fn write_friction<const N: usize>(p: &mut QpProblem<N, ROWS>, d: &RowData<N>, enabled: bool) {
    let mu = d.mu_pyramid;
    // Each row c gives c·f_local ≥ bound_extra, f_local = Rᵀ F.
    let pyramid: [([f64; 3], f64); 5] = [
        ([-1.0, 0.0, mu], 0.0),
        ([1.0, 0.0, mu], 0.0),
        ([0.0, -1.0, mu], 0.0),
        ([0.0, 1.0, mu], 0.0),
        ([0.0, 0.0, 1.0], d.min_normal_force),
    ];
    for foot in 0..4 {
        let frame = &d.frames[foot];
        let gain = d.forces.gain.fixed_rows::<3>(3 * foot);
        let offset = d.forces.offset.fixed_rows::<3>(3 * foot);
        for (k, (c_local, least)) in pyramid.iter().enumerate() {
            let r = FRICTION + 5 * foot + k;
            let c_world = frame * nalgebra::Vector3::from(*c_local);
            let row = c_world.transpose() * gain;
            for (j, value) in p.rows[r].iter_mut().enumerate() {
                *value = row[j];
            }
            p.bounds[r] = if enabled { least - c_world.dot(&offset) } else { f64::NEG_INFINITY };
        }
    }
}

fn write_torque<const N: usize>(p: &mut QpProblem<N, ROWS>, d: &RowData<N>, enabled: bool) {
    for j in 0..12 {
        let (upper, lower) = (TORQUE + j, TORQUE + 12 + j);
        for k in 0..N {
            p.rows[upper][k] = -d.torques.gain[(j, k)];
            p.rows[lower][k] = d.torques.gain[(j, k)];
        }
        let (b, limit) = (d.torques.offset[j], d.torque_limits[j]);
        p.bounds[upper] = if enabled { b - limit } else { f64::NEG_INFINITY };
        p.bounds[lower] = if enabled { -limit - b } else { f64::NEG_INFINITY };
    }
}
