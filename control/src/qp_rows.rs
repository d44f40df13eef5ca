//! The QP of the tick (paper Eqs. 42–43) in the form `½xᵀHx + fᵀx`,
//! `A x ≥ b`, over `N` variables whose first are `β̈` (six with four feet
//! down, nine with three: the base, then the swing leg's joints).
//!
//! Row layout (76 rows): 4 stability rows (edges 41, 34, 23, 12; with three
//! feet the triangle's three edges and the fourth off; with two, the first
//! is the line support's equality and the others off), 20
//! friction rows (5 per foot: ±t1, ±t2 against `μ_n f_n`, and `f_n ≥ f_min`;
//! a swing foot's off),
//! 28 position-limit rows ([`crate::limits`]: 4 knees, then 12 joints' upper
//! and 12 lower range bounds), 24 torque rows (`τ ≤ τ_max`, then `τ ≥ τ_min`),
//! 4 normal-force rows (`f_n ≤ upper` per foot, leg order: the load moves
//! gradually; off without a bound).
//! A disabled row has the bound `−∞`.

use super::limits::{LimitRowData, LIMIT_ROWS};
use super::reduced::Affine12;
use nalgebra::Matrix3;
use pushrec_codegen::stance::MAX_BETA;
use pushrec_qp::QpProblem;

/// Rows of the QP.
pub const ROWS: usize = NORMAL_UPPER + 4;
/// First stability row.
pub const STABILITY: usize = 0;
/// First friction row.
pub const FRICTION: usize = 4;
/// First position-limit row (knees, then joint ranges).
pub const LIMITS: usize = 24;
/// First torque row.
pub const TORQUE: usize = LIMITS + LIMIT_ROWS;
/// First upper normal-force row (one per foot, leg order).
pub const NORMAL_UPPER: usize = TORQUE + 24;
/// Slack variables of the elastic QP, whose soft rows are the stability,
/// friction, position-limit and upper normal-force rows: one for each
/// stability and friction row, one shared by all position-limit rows; a
/// foot's upper normal-force row shares the slack of its `f_n ≥ f_min` row.
pub const SLACKS: usize = LIMITS - STABILITY + 1;
/// Rows of the elastic QP: the [`ROWS`] rows, then `s ≥ 0` for each slack.
pub const ELASTIC_ROWS: usize = ROWS + SLACKS;

/// Elastic QP: cost per N·m of slack on a stability row (a linear, exact
/// penalty: a slack stays at the least that makes its row feasible unless that
/// costs more than this in the β̈ cost). The violations are summed (an L¹
/// penalty), so the QP violates as few rows as it can, by as little as it can.
pub const STABILITY_SLACK_LINEAR: f64 = 1.0;
/// Elastic QP: `H` entry of each stability slack, per (N·m)² (keeps `H` positive definite).
pub const STABILITY_SLACK_QUADRATIC: f64 = 1.0;
/// Elastic QP: cost per N of slack on a friction row, 100× the stability
/// slack's, so the tumbling margin gives way before the friction pyramid (as
/// the old fallback dropped the stability rows before the friction rows).
pub const FRICTION_SLACK_LINEAR: f64 = 100.0;
/// Elastic QP: `H` entry of each friction slack, per N².
pub const FRICTION_SLACK_QUADRATIC: f64 = 100.0;

/// Elastic QP: cost per rad/s² of the position-limit rows' shared slack, 10×
/// the friction slack's per N: a knee or a joint range gives way last (a leg
/// driven through straight with its foot down flips its knee for good). The
/// one slack gives every limit row the same allowance, so the QP minimises
/// their largest violation.
pub const LIMIT_SLACK_LINEAR: f64 = 1000.0;
/// Elastic QP: `H` entry of the position-limit slack, per (rad/s²)².
pub const LIMIT_SLACK_QUADRATIC: f64 = 100.0;

/// Elastic QP: weight `λ` of the continuity term `λ Σ wᵢ (β̈ᵢ − β̈ᵢ,prev)²`
/// (relative to the tracking weights `W`), which keeps an infeasible tick's
/// accelerations near the last applied ones. Without it the slack is bought
/// with accelerations that jump for a tick (case A, `paper` law: pitch
/// −119 then +113 rad/s² and a 111 N one-tick tangential force on the hind
/// feet); with 10 the tangential forces change by at most 18 N a tick there.
pub const ELASTIC_CONTINUITY_WEIGHT: f64 = 10.0;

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
    /// Entries of `β̈` (the first of the `N` variables): 6 with four feet down, 9 with three.
    pub beta: usize,
    /// The feet in stance, leg order: a swing foot's friction rows are off.
    pub stance: [bool; 4],
    /// Edge rows `L¹` (`edge_count` × `beta` in use) and `L²`.
    pub edges: (&'a [[f64; MAX_BETA]; 4], &'a [f64; 4]),
    /// Support edges in use (4 with four feet down, 3 with three); the other stability rows are off.
    pub edge_count: usize,
    /// On a line support (two feet down), the equality `g · β̈ = b` its
    /// dynamics imposes (`reduced::LineSupport`): row [`STABILITY`], the
    /// QP's only equality; `edge_count` is then 0.
    pub equality: Option<(&'a [f64; MAX_BETA], f64)>,
    /// Margin `m_min`, N·m.
    pub min_edge_moment: f64,
    /// Contact forces, world, as a map of x.
    pub forces: &'a Affine12<N>,
    /// Contact frames (columns t1, t2, n), world.
    pub frames: &'a [Matrix3<f64>; 4],
    /// Pyramid coefficient `μ_n = μ/√2`.
    pub mu_pyramid: f64,
    /// Each foot's normal-force range `[lower, upper]`, N: `f_min` (or more)
    /// and its upper bound (`+∞`: none). A swing foot's rows are off.
    pub normal_force_range: [[f64; 2]; 4],
    /// Position-limit rows over `β̈`.
    pub limits: &'a LimitRowData,
    /// Torques as a map of x.
    pub torques: &'a Affine12<N>,
    /// Torque limits (symmetric), N·m.
    pub torque_limits: &'a [f64; 12],
}

/// Writes the cost: `W`-weighted distance of the base accelerations `x[..6]`
/// to `acc_desired`, plus `regularization · |x[beta..]|²` (the internal
/// forces). A swing leg's entries `x[6..beta]` get their cost from
/// [`add_tracking`].
pub fn write_cost<const N: usize>(
    p: &mut QpProblem<N, ROWS>,
    weights: &[f64; 6],
    acc_desired: &[f64; 6],
    regularization: f64,
    beta: usize,
) {
    p.hessian = [[0.0; N]; N];
    p.linear = [0.0; N];
    for i in 0..N {
        if i < 6 {
            p.hessian[i][i] = 2.0 * weights[i];
            p.linear[i] = -2.0 * weights[i] * acc_desired[i];
        } else if i >= beta {
            p.hessian[i][i] = 2.0 * regularization;
        }
    }
}

/// Adds `weight · (gain · x − target)²` to the cost (`gain` over the first
/// `gain.len()` variables): one axis of a swing foot's acceleration tracking.
pub fn add_tracking<const N: usize>(p: &mut QpProblem<N, ROWS>, gain: &[f64], target: f64, weight: f64) {
    for (i, &gi) in gain.iter().enumerate() {
        for (j, &gj) in gain.iter().enumerate() {
            p.hessian[i][j] += 2.0 * weight * gi * gj;
        }
        p.linear[i] -= 2.0 * weight * target * gi;
    }
}

/// Writes all [`ROWS`] rows.
pub fn write_rows<const N: usize>(p: &mut QpProblem<N, ROWS>, d: &RowData<N>, groups: RowGroups) {
    p.n_eq = 0;
    write_stability(p, d, groups.stability);
    if let Some((gain, bound)) = d.equality {
        p.rows[STABILITY] = [0.0; N];
        p.rows[STABILITY][..d.beta].copy_from_slice(&gain[..d.beta]);
        p.bounds[STABILITY] = bound;
        p.n_eq = 1;
    }
    write_friction(p, d, groups.friction);
    write_limits(p, d.limits, d.beta);
    write_torque(p, d, groups.torque);
    write_normal_upper(p, d);
}

/// Writes the elastic form of `plain` into `elastic` (`NE = N + 25`): the same
/// cost and rows over `x`, plus one slack `s ≥ 0` (variable `N + k`) added to
/// each stability row (N·m) and each friction row (N), and one shared by the
/// 28 position-limit rows (rad/s²), penalised by the constants above; a
/// foot's normal-force upper bound takes its `f_min` row's slack. The torque
/// rows and an equality row (a line support's dynamics) stay hard. A disabled row stays disabled; with every position-limit
/// row off, their slack costs nothing (`H` entry 1, no linear
/// term), so it stays 0 and never enters the active set, and the elastic QP
/// takes the steps it took before the limit rows existed.
pub fn write_elastic<const N: usize, const NE: usize>(
    plain: &QpProblem<N, ROWS>,
    elastic: &mut QpProblem<NE, ELASTIC_ROWS>,
) {
    const { assert!(NE == N + SLACKS, "the elastic QP has one variable per slack") };
    elastic.hessian = [[0.0; NE]; NE];
    elastic.linear = [0.0; NE];
    for i in 0..N {
        elastic.hessian[i][..N].copy_from_slice(&plain.hessian[i]);
        elastic.linear[i] = plain.linear[i];
    }
    elastic.n_eq = plain.n_eq;
    for r in 0..ROWS {
        elastic.rows[r] = [0.0; NE];
        elastic.rows[r][..N].copy_from_slice(&plain.rows[r]);
        elastic.bounds[r] = plain.bounds[r];
    }
    // The equality rows (the first `n_eq`, from STABILITY = 0) stay hard: no slack.
    const { assert!(STABILITY == 0, "the equality rows lead the stability rows") };
    for r in (plain.n_eq..TORQUE).chain(NORMAL_UPPER..ROWS) {
        elastic.rows[r][N + slack_of(r)] = 1.0;
    }
    let limits_on = (LIMITS..TORQUE).any(|r| plain.is_row_enabled(r));
    for k in 0..SLACKS {
        let slack = N + k;
        (elastic.hessian[slack][slack], elastic.linear[slack]) = slack_cost(STABILITY + k, limits_on);
        elastic.rows[ROWS + k] = [0.0; NE];
        elastic.rows[ROWS + k][slack] = 1.0;
        elastic.bounds[ROWS + k] = 0.0;
    }
}

/// The slack (`0..SLACKS`) of soft row `r`: its own, the position-limit
/// rows' shared one, or for an upper normal-force row its foot's `f_n ≥ f_min` row's.
pub fn slack_of(r: usize) -> usize {
    match r >= NORMAL_UPPER {
        true => FRICTION + 5 * (r - NORMAL_UPPER) + 4 - STABILITY,
        false => r.min(LIMITS) - STABILITY,
    }
}

/// The `H` entry and the linear cost of soft row `r`'s slack (`limits_on`:
/// whether any position-limit row is enabled).
fn slack_cost(r: usize, limits_on: bool) -> (f64, f64) {
    match r {
        _ if r < FRICTION => (STABILITY_SLACK_QUADRATIC, STABILITY_SLACK_LINEAR),
        _ if r < LIMITS => (FRICTION_SLACK_QUADRATIC, FRICTION_SLACK_LINEAR),
        _ if limits_on => (LIMIT_SLACK_QUADRATIC, LIMIT_SLACK_LINEAR),
        _ => (1.0, 0.0),
    }
}

/// Adds the continuity term `λ Σ wᵢ (β̈ᵢ − last_accᵢ)²`, `λ` =
/// [`ELASTIC_CONTINUITY_WEIGHT`], to the cost of the elastic QP (`β̈` is `x[0..6]`).
pub fn add_continuity<const NE: usize>(
    elastic: &mut QpProblem<NE, ELASTIC_ROWS>,
    weights: &[f64; 6],
    last_acc: &[f64; 6],
) {
    for i in 0..6 {
        let w = 2.0 * ELASTIC_CONTINUITY_WEIGHT * weights[i];
        elastic.hessian[i][i] += w;
        elastic.linear[i] -= w * last_acc[i];
    }
}

fn write_stability<const N: usize>(p: &mut QpProblem<N, ROWS>, d: &RowData<N>, enabled: bool) {
    let (gain, offset) = d.edges;
    for e in 0..4 {
        let row = &mut p.rows[STABILITY + e];
        *row = [0.0; N];
        row[..d.beta].copy_from_slice(&gain[e][..d.beta]);
        let on = enabled && e < d.edge_count;
        p.bounds[STABILITY + e] = if on { d.min_edge_moment - offset[e] } else { f64::NEG_INFINITY };
    }
}

fn write_friction<const N: usize>(p: &mut QpProblem<N, ROWS>, d: &RowData<N>, enabled: bool) {
    let mu = d.mu_pyramid;
    // Each row c gives c·f_local ≥ its bound, f_local = Rᵀ F: the four pyramid
    // faces (bound 0), then the normal force's lower bound.
    let pyramid: [[f64; 3]; 5] =
        [[-1.0, 0.0, mu], [1.0, 0.0, mu], [0.0, -1.0, mu], [0.0, 1.0, mu], [0.0, 0.0, 1.0]];
    for foot in 0..4 {
        let frame = &d.frames[foot];
        let gain = d.forces.gain.fixed_rows::<3>(3 * foot);
        let offset = d.forces.offset.fixed_rows::<3>(3 * foot);
        for (k, c_local) in pyramid.iter().enumerate() {
            let r = FRICTION + 5 * foot + k;
            let c_world = frame * nalgebra::Vector3::from(*c_local);
            let row = c_world.transpose() * gain;
            for (j, value) in p.rows[r].iter_mut().enumerate() {
                *value = row[j];
            }
            let least = if k == 4 { d.normal_force_range[foot][0] } else { 0.0 };
            let on = enabled && d.stance[foot];
            p.bounds[r] = if on { least - c_world.dot(&offset) } else { f64::NEG_INFINITY };
        }
    }
}

/// `f_n ≤ upper` per foot in stance with a finite bound: `−n·(A x + b) ≥ −upper`.
fn write_normal_upper<const N: usize>(p: &mut QpProblem<N, ROWS>, d: &RowData<N>) {
    for foot in 0..4 {
        let normal = d.frames[foot].column(2);
        let gain = d.forces.gain.fixed_rows::<3>(3 * foot);
        let offset = d.forces.offset.fixed_rows::<3>(3 * foot);
        let row = -(normal.transpose() * gain);
        let r = NORMAL_UPPER + foot;
        for (j, value) in p.rows[r].iter_mut().enumerate() {
            *value = row[j];
        }
        let upper = d.normal_force_range[foot][1];
        let on = d.stance[foot] && upper.is_finite();
        p.bounds[r] = if on { normal.dot(&offset) - upper } else { f64::NEG_INFINITY };
    }
}

fn write_limits<const N: usize>(p: &mut QpProblem<N, ROWS>, limits: &LimitRowData, beta: usize) {
    for (r, (gain, bound)) in limits.gain.iter().zip(&limits.bound).enumerate() {
        let row = &mut p.rows[LIMITS + r];
        *row = [0.0; N];
        row[..beta].copy_from_slice(&gain[..beta]);
        p.bounds[LIMITS + r] = *bound;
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
