//! # pushrec-control
//!
//! The push-recovery controller (paper Section 3–4): PD law on the base,
//! a QP for the largest admissible base accelerations under tumbling,
//! friction and torque constraints, and inverse dynamics to joint torques.
//!
//! It runs on any [`Kernels`] implementation (the generated kernels of
//! `pushrec-generated`, or the generic reference) and knows nothing of files,
//! simulators or threads: what a robot's control computer needs, and no more.
//! A tick works in preallocated state only: after [`Controller::new`] it
//! makes no heap allocation with the `dense` backend.

#![warn(missing_docs)]

pub mod limits;
pub mod qp_rows;
pub mod reduced;
mod settings;

use limits::LimitRowData;
pub use limits::{KneeLimit, LimitRows};
use nalgebra::{Matrix3, SVector, Vector3};
pub use pushrec_codegen::stance::{StanceError, StanceSet};
use pushrec_codegen::stance::{StanceRows, MAX_BETA};
use pushrec_codegen::{KernelOutputs, Kernels};
#[cfg(feature = "clarabel")]
use pushrec_qp::{ClarabelQp, ClarabelQpSettings};
use pushrec_qp::{DenseQp, DenseQpSettings, QpInfo, QpProblem, QpSolver, QpStatus};
use qp_rows::{
    slack_of, RowData, RowGroups, ELASTIC_ROWS, FRICTION, LIMITS, ROWS, SLACKS, STABILITY, TORQUE,
};
use reduced::{Affine12, Reduced};
pub use settings::{
    torque_limits, Backend, ControllerSettings, MissingTorqueLimit, StabilityModel, StateBounds, SwingGains,
    TorqueLaw, BASE_ANGULAR_RATE_MAX, BASE_SPEED_MAX, BASE_TILT_MAX, BASE_XY_MAX, BASE_YAW_MAX, BASE_Z_MAX,
    JOINT_ANGLE_MAX, JOINT_RANGE_MARGIN, JOINT_RATE_MAX, LEG_CONDITION_MAX, SWING_KP, SWING_KV, SWING_WEIGHT,
};
use std::time::Instant;

/// The measured state and the targets of one tick.
#[derive(Clone, Debug, PartialEq)]
pub struct TickInput {
    /// Measured `q` (18).
    pub q: [f64; 18],
    /// Measured `q̇` (18).
    pub qd: [f64; 18],
    /// Desired base pose `β_d` (x, y, z, roll, pitch, yaw).
    pub base_desired: [f64; 6],
    /// Desired base rates `β̇_d`.
    pub base_rate_desired: [f64; 6],
    /// Contact frame of each foot (columns t1, t2, n), world.
    pub contact_frames: [Matrix3<f64>; 4],
    /// The feet on the ground this tick (three or four; all four by default).
    pub stance: StanceSet,
    /// Each swing foot's target (ignored for a stance foot), world.
    pub swing_targets: [SwingTarget; 4],
}

/// Where a swing foot should be: its contact point's position (m), velocity
/// (m/s) and acceleration (m/s², the feed-forward term), world frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SwingTarget {
    /// Position, m.
    pub position: [f64; 3],
    /// Velocity, m/s.
    pub velocity: [f64; 3],
    /// Acceleration, m/s².
    pub acceleration: [f64; 3],
}

impl Default for TickInput {
    /// At the origin, at rest, flat ground's contact frames, four feet down.
    fn default() -> Self {
        TickInput {
            q: [0.0; 18],
            qd: [0.0; 18],
            base_desired: [0.0; 6],
            base_rate_desired: [0.0; 6],
            contact_frames: [Matrix3::identity(); 4],
            stance: StanceSet::ALL,
            swing_targets: [SwingTarget::default(); 4],
        }
    }
}

impl TickInput {
    /// The ground normal under each foot (the `n` column of its contact frame),
    /// which places a ball foot's contact point and its rolling constraint.
    pub fn ground_normals(&self) -> pushrec_codegen::Normals {
        self.contact_frames.map(|f| [f[(0, 2)], f[(1, 2)], f[(2, 2)]])
    }
}

/// What the controller did when the QP gave no answer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub enum Fallback {
    /// No fallback: the full QP was solved.
    None,
    /// The full QP was infeasible; the elastic QP (slack on the stability and
    /// friction rows, torque rows hard) was solved. The slack used is in
    /// [`Diagnostics::stability_slack`] and [`Diagnostics::friction_slack`].
    Elastic,
    /// Even that failed: `β̈ = 0` (hold), torques clamped to their limits.
    Hold,
    /// The state was unusable; the safe torques were returned.
    SafeTorques,
}

/// A state the controller refuses to act on.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub enum TickError {
    /// NaN or ±∞ in `q` or `q̇`.
    #[error("the state contains NaN or infinity")]
    NonFiniteState,
    /// NaN or ±∞ in a swing foot's target.
    #[error("leg {leg}'s swing target contains NaN or infinity")]
    NonFiniteSwingTarget {
        /// The swing leg, conventions' order (0 = LF, 1 = LH, 2 = RH, 3 = RF).
        leg: usize,
    },
    /// A coordinate of the state lies outside [`ControllerSettings::state_bounds`].
    #[error(
        "state refused: {} = {value:e} {} is outside [{lower:e}, {upper:e}]",
        coordinate_label(*coordinate),
        coordinate_unit(*coordinate)
    )]
    StateOutOfBounds {
        /// `0..18`: `q[i]`; `18..36`: `q̇[i − 18]` (conventions' order, see [`COORDINATES`]).
        coordinate: usize,
        /// The measured value, m, rad, m/s or rad/s.
        value: f64,
        /// The lower bound it broke.
        lower: f64,
        /// The upper bound it broke.
        upper: f64,
    },
    /// A leg's 3×3 Jacobian is singular (stretched or folded leg).
    #[error("leg {0} is at a singular configuration")]
    SingularLeg(usize),
    /// A leg's 3×3 foot Jacobian is too close to singular: its condition number
    /// passes [`ControllerSettings::max_leg_condition`] (a nearly stretched or folded leg).
    #[error(
        "leg {leg} is nearly singular: its foot Jacobian's condition number {condition:.0} passes {limit:.0}"
    )]
    IllConditionedLeg {
        /// The leg, conventions' order (0 = LF, 1 = LH, 2 = RH, 3 = RF).
        leg: usize,
        /// Its condition number `σ_max / σ_min`.
        condition: f64,
        /// The limit it passed.
        limit: f64,
    },
    /// The feet do not span the base wrench (degenerate support).
    #[error("the support is degenerate")]
    DegenerateSupport,
    /// A stance set of two feet with a torque law other than `optimal`: on a
    /// segment the contact forces have one internal direction (the squeeze
    /// along it) that only the `optimal` law's QP chooses.
    #[error(
        "stance set {}: on two feet the controller needs the `optimal` torque law; the `paper` and `consistent` laws need three or four feet down",
        stance_label(feet)
    )]
    TwoFootStance {
        /// The stance set, leg order (`true` = on the ground).
        feet: [bool; 4],
    },
}

/// Diagnostics of one tick.
#[derive(Clone, Debug, PartialEq)]
pub struct Diagnostics {
    /// `β̈_d` of the PD law.
    pub acc_desired: [f64; 6],
    /// Admissible `β̈` applied.
    pub acc_admissible: [f64; 6],
    /// Contact forces the torques are meant to produce, world, N.
    pub forces_predicted: [[f64; 3]; 4],
    /// Edge moments `L¹β̈ + L²` of the stability model used (full model if `none`), N·m.
    pub edge_moments: [f64; 4],
    /// QP outcome.
    pub qp: QpInfo,
    /// Fallback taken.
    pub fallback: Fallback,
    /// Refused state, if any.
    pub error: Option<TickError>,
    /// Wall time of the QP solve(s), ns.
    pub qp_time_ns: u64,
    /// Largest slack the elastic QP gave a stability row (the largest violation
    /// of `L¹β̈ + L² ≥ m_min` it allowed), N·m; 0 unless [`Fallback::Elastic`].
    pub stability_slack: f64,
    /// Largest slack the elastic QP gave a friction row (pyramid and
    /// `f_n ≥ f_min`), N; 0 unless [`Fallback::Elastic`].
    pub friction_slack: f64,
    /// Largest slack the elastic QP gave a position-limit row (knee or joint
    /// range, see [`limits`]), rad/s²; 0 unless [`Fallback::Elastic`].
    pub limit_slack: f64,
    /// Least singular value of each leg's 3×3 foot Jacobian (joint rates to
    /// foot velocity), m/rad, leg order; 0 where the state was refused before the kernels ran.
    pub leg_sigma_min: [f64; 4],
    /// The stance set of the tick: [`Diagnostics::edge_moments`] are its support
    /// edges ([`StanceSet::edges`], the unused entries 0) and a swing foot's predicted force is 0.
    pub stance: StanceSet,
}

/// The legs on the ground as digits in cycle order, e.g. `123`.
fn stance_label(feet: &[bool; 4]) -> String {
    StanceSet::new(*feet).map_or_else(|_| format!("{feet:?}"), |set| set.to_string())
}

/// Names of the 18 coordinates of `q` in the conventions' order (base, then legs LF, LH, RH, RF).
pub const COORDINATES: [&str; 18] = [
    "x", "y", "z", "roll", "pitch", "yaw", "LF_HAA", "LF_HFE", "LF_KFE", "LH_HAA", "LH_HFE", "LH_KFE",
    "RH_HAA", "RH_HFE", "RH_KFE", "RF_HAA", "RF_HFE", "RF_KFE",
];

/// `q[i]`'s name, or `rate of …` for `q̇` (`coordinate` in `18..36`).
fn coordinate_label(coordinate: usize) -> String {
    match COORDINATES.get(coordinate) {
        Some(name) => (*name).to_string(),
        None => format!("rate of {}", COORDINATES.get(coordinate - 18).unwrap_or(&"?")),
    }
}

fn coordinate_unit(coordinate: usize) -> &'static str {
    match (coordinate % 18 < 3, coordinate < 18) {
        (true, true) => "m",
        (true, false) => "m/s",
        (false, true) => "rad",
        (false, false) => "rad/s",
    }
}

/// Torques and diagnostics of one tick.
#[derive(Clone, Debug, PartialEq)]
pub struct TickOutput {
    /// Joint torques, N·m (leg order).
    pub tau: [f64; 12],
    /// What happened.
    pub diagnostics: Diagnostics,
}

/// A QP solver and its problem, allocated once.
struct Stage<const N: usize, const M: usize> {
    solver: Box<dyn QpSolver<N, M> + Send>,
    problem: Box<QpProblem<N, M>>,
}

impl<const N: usize, const M: usize> Stage<N, M> {
    fn new(backend: Backend) -> Self {
        Stage { solver: solver(backend), problem: Box::new(QpProblem::zeroed()) }
    }
}

/// A plain QP of `N` variables and its elastic form (25 more variables: a
/// slack per stability and friction row, one for the position-limit rows).
struct Pair<const N: usize, const NE: usize> {
    plain: Stage<N, ROWS>,
    elastic: Stage<NE, ELASTIC_ROWS>,
}

impl<const N: usize, const NE: usize> Pair<N, NE> {
    fn new(backend: Backend) -> Self {
        Pair { plain: Stage::new(backend), elastic: Stage::new(backend) }
    }
}

/// QP solvers sized for every problem shape, all allocated at set-up.
enum Solvers {
    /// Paper and consistent laws over β̈: 6 variables with four feet down, 9 with three.
    Base(Pair<6, { 6 + SLACKS }>, Pair<9, { 9 + SLACKS }>),
    /// Optimal law: β̈ and the 3P − 6 internal-force coordinates, 12 variables
    /// with four or three feet; on two feet (a line support) β̈'s 12 and the one
    /// internal force along the line, 13.
    Internal(Pair<12, { 12 + SLACKS }>, Box<Pair<13, { 13 + SLACKS }>>),
}

/// The push-recovery controller over kernels `K`.
pub struct Controller<K: Kernels> {
    settings: ControllerSettings,
    kernels: K,
    outputs: Box<KernelOutputs>,
    /// `S_P`, `c_P` and the edge rows of the tick's stance set (workspace).
    stance_rows: Box<StanceRows>,
    /// The reduced dynamics with four feet down and with three (workspaces).
    reduced: Box<Reduced<6>>,
    reduced_triangle: Box<Reduced<9>>,
    /// The reduced dynamics with two feet down (workspace).
    reduced_line: Box<Reduced<12>>,
    solvers: Solvers,
    /// The position-limit rows of the tick (workspace).
    limit_rows: Box<LimitRowData>,
    safe_tau: [f64; 12],
    /// `β̈` applied on the last tick that was not refused, for the elastic QP's continuity term.
    last_acc: [f64; 6],
    /// Each foot's predicted normal force on that tick, N (0 in the air; `None` before it).
    last_normals: Option<[f64; 4]>,
}

impl<K: Kernels> Controller<K> {
    /// Sets the controller up (all allocation happens here). `safe_tau` is
    /// returned, clamped into the torque limits, when the state is unusable
    /// (NaN, out of bounds, singular leg).
    pub fn new(settings: ControllerSettings, kernels: K, safe_tau: [f64; 12]) -> Self {
        let solvers = match (settings.torque_law, settings.backend) {
            (TorqueLaw::Optimal, backend) => {
                Solvers::Internal(Pair::new(backend), Box::new(Pair::new(backend)))
            }
            (_, backend) => Solvers::Base(Pair::new(backend), Pair::new(backend)),
        };
        Controller {
            settings,
            kernels,
            outputs: Box::default(),
            stance_rows: Box::default(),
            reduced: Box::new(Reduced::zeros()),
            reduced_triangle: Box::new(Reduced::zeros()),
            reduced_line: Box::new(Reduced::zeros()),
            solvers,
            limit_rows: Box::new(LimitRowData::off()),
            safe_tau,
            last_acc: [0.0; 6],
            last_normals: None,
        }
    }

    /// Replaces the torques returned for an unusable state.
    pub fn set_safe_torques(&mut self, tau: [f64; 12]) {
        self.safe_tau = tau;
    }

    /// The settings.
    pub fn settings(&self) -> &ControllerSettings {
        &self.settings
    }

    /// The kernel outputs of the last tick.
    pub fn kernel_outputs(&self) -> &KernelOutputs {
        &self.outputs
    }

    /// One control tick. Whatever the input, the torques returned are finite
    /// and within `settings.torque_limits`.
    pub fn tick(&mut self, input: &TickInput) -> TickOutput {
        match self.try_tick(input) {
            Ok(out) => out,
            Err(error) => self.refuse(error, input.stance),
        }
    }

    fn refuse(&self, error: TickError, stance: StanceSet) -> TickOutput {
        let leg_sigma_min = match error {
            TickError::SingularLeg(_)
            | TickError::IllConditionedLeg { .. }
            | TickError::DegenerateSupport => leg_singular_values(&self.outputs).map(|s| s[0]),
            _ => [0.0; 4],
        };
        let diagnostics = Diagnostics {
            acc_desired: [0.0; 6],
            acc_admissible: [0.0; 6],
            forces_predicted: [[0.0; 3]; 4],
            edge_moments: [0.0; 4],
            qp: QpInfo::failed(QpStatus::NumericalError),
            fallback: Fallback::SafeTorques,
            error: Some(error),
            qp_time_ns: 0,
            stability_slack: 0.0,
            friction_slack: 0.0,
            limit_slack: 0.0,
            leg_sigma_min,
            stance,
        };
        TickOutput { tau: clamp_torques(&self.safe_tau, &self.settings.torque_limits), diagnostics }
    }

    fn try_tick(&mut self, input: &TickInput) -> Result<TickOutput, TickError> {
        if !input.q.iter().chain(&input.qd).all(|v| v.is_finite()) {
            return Err(TickError::NonFiniteState);
        }
        check_bounds(&self.settings.state_bounds, input)?;
        if input.stance.count() < 3 && self.settings.torque_law != TorqueLaw::Optimal {
            return Err(TickError::TwoFootStance { feet: input.stance.feet() });
        }
        for leg in (0..4).filter(|&l| !input.stance.in_stance(l)) {
            let t = &input.swing_targets[leg];
            if !t.position.iter().chain(&t.velocity).chain(&t.acceleration).all(|v| v.is_finite()) {
                return Err(TickError::NonFiniteSwingTarget { leg });
            }
        }
        self.kernels.all(&input.q, &input.qd, &input.ground_normals(), &mut self.outputs);
        check_legs(&self.outputs)?;
        let singular_values = leg_singular_values(&self.outputs);
        check_conditioning(&singular_values, self.settings.max_leg_condition)?;
        self.stance_rows.update(&self.outputs, input.stance);
        if self.settings.foot_damping > 0.0 {
            self.stance_rows.damp_feet(&self.outputs, &input.qd, self.settings.foot_damping);
        }
        self.settings.limits.write(&self.stance_rows, &input.q, &input.qd, &mut self.limit_rows);
        let acc_desired = pd_law(&self.settings, input);
        let edges = self.edge_rows(input);
        let context = QpContext {
            settings: &self.settings,
            input,
            outputs: &self.outputs,
            stance: &self.stance_rows,
            acc_desired: &acc_desired,
            edges: &edges,
            limits: &self.limit_rows,
            last_acc: &self.last_acc,
            last_normals: self.last_normals.as_ref(),
        };
        let law = self.settings.torque_law;
        let (solved, qp_time_ns) = match (&mut self.solvers, input.stance.count()) {
            (Solvers::Base(four, _), 4) => base_law(&mut self.reduced, four, &context, law)?,
            (Solvers::Base(_, three), _) => base_law(&mut self.reduced_triangle, three, &context, law)?,
            (Solvers::Internal(pair, _), 4) => {
                internal_law::<6, 6, 12, _>(&mut self.reduced, pair, &context)?
            }
            (Solvers::Internal(pair, _), 3) => {
                internal_law::<9, 3, 12, _>(&mut self.reduced_triangle, pair, &context)?
            }
            (Solvers::Internal(_, line), _) => line_law(&mut self.reduced_line, line, &context)?,
        };
        let acc = solved.acc;
        self.last_acc = acc;
        self.last_normals = Some(std::array::from_fn(|f| {
            (0..3).map(|k| input.contact_frames[f][(k, 2)] * solved.forces[3 * f + k]).sum()
        }));
        let beta = input.stance.dim();
        let edge_moments = std::array::from_fn(|e| match e < edges.2 {
            true => {
                edges.0[e][..beta].iter().zip(&solved.beta_acc[..beta]).map(|(x, y)| x * y).sum::<f64>()
                    + edges.1[e]
            }
            false => 0.0,
        });
        let diagnostics = Diagnostics {
            acc_desired,
            acc_admissible: acc,
            forces_predicted: std::array::from_fn(|f| std::array::from_fn(|k| solved.forces[3 * f + k])),
            edge_moments,
            qp: solved.info,
            fallback: solved.fallback,
            error: None,
            qp_time_ns,
            stability_slack: solved.slack[0],
            friction_slack: solved.slack[1],
            limit_slack: solved.slack[2],
            leg_sigma_min: singular_values.map(|s| s[0]),
            stance: input.stance,
        };
        Ok(TickOutput { tau: solved.tau, diagnostics })
    }

    /// Edge rows of the chosen stability model over β̈ (the full model's for
    /// `none`, for the diagnostics only), and how many support edges there are.
    fn edge_rows(&self, input: &TickInput) -> EdgeRows {
        let rows = &*self.stance_rows;
        match self.settings.stability {
            StabilityModel::Full | StabilityModel::None => {
                (rows.edge_gain, rows.edge_offset, rows.edge_count)
            }
            StabilityModel::Zmp => {
                let (gain, offset) =
                    zmp_edge_rows(&self.outputs.feet, &input.q, self.settings.total_mass, input.stance);
                (gain, offset, rows.edge_count)
            }
        }
    }
}

/// Edge rows `L¹` (over β̈), `L²` and the number of support edges in use.
type EdgeRows = ([[f64; MAX_BETA]; 4], [f64; 4], usize);

/// The paper and consistent laws' tick over the `B` entries of β̈: the reduced
/// dynamics, the minimum-norm forces, the law's torques, then the QP. Returns
/// the solve and its wall time, ns (the reduced dynamics and forces excluded).
fn base_law<const B: usize, const NE: usize>(
    reduced: &mut Reduced<B>,
    pair: &mut Pair<B, NE>,
    context: &QpContext,
    law: TorqueLaw,
) -> Result<(Solved, u64), TickError> {
    reduced.update(context.outputs, context.stance);
    let forces = reduced.min_norm_forces().ok_or(TickError::DegenerateSupport)?;
    let started = Instant::now();
    let torques = reduced.torques(law, &forces).ok_or(TickError::DegenerateSupport)?;
    let solved = solve_law(pair, context, &forces, &torques, None);
    Ok((solved, started.elapsed().as_nanos() as u64))
}

/// The optimal law's tick: β̈ (`B`) and `Z = 3P − 6` internal-force
/// coordinates, `N = B + Z` variables.
fn internal_law<const B: usize, const Z: usize, const N: usize, const NE: usize>(
    reduced: &mut Reduced<B>,
    pair: &mut Pair<N, NE>,
    context: &QpContext,
) -> Result<(Solved, u64), TickError> {
    const { assert!(N == B + Z, "β̈ and the internal forces") };
    reduced.update(context.outputs, context.stance);
    let forces = reduced.min_norm_forces().ok_or(TickError::DegenerateSupport)?;
    let started = Instant::now();
    let basis = reduced.internal_force_basis::<Z>().ok_or(TickError::DegenerateSupport)?;
    let forces = with_internal::<B, Z, N>(&forces, &basis);
    let torques = reduced.torques_realising(&forces);
    let solved = solve_law(pair, context, &forces, &torques, None);
    Ok((solved, started.elapsed().as_nanos() as u64))
}

/// The optimal law's tick on two feet (a line support, [`reduced::LineSupport`]):
/// β̈ (12: the base, then the two swing legs' joints) and the internal force
/// along the line, with the line's dynamics as the QP's one equality.
fn line_law<const NE: usize>(
    reduced: &mut Reduced<12>,
    pair: &mut Pair<13, NE>,
    context: &QpContext,
) -> Result<(Solved, u64), TickError> {
    reduced.update(context.outputs, context.stance);
    let line = reduced.line_support().ok_or(TickError::DegenerateSupport)?;
    let forces = reduced.line_forces(&line).ok_or(TickError::DegenerateSupport)?;
    let started = Instant::now();
    let basis = nalgebra::SMatrix::<f64, 12, 1>::from_column_slice(line.internal_force.as_slice());
    let forces = with_internal::<12, 1, 13>(&forces, &basis);
    let torques = reduced.torques_realising(&forces);
    let equality = (&line.equality_gain, line.equality_bound);
    let solved = solve_law(pair, context, &forces, &torques, Some(equality));
    Ok((solved, started.elapsed().as_nanos() as u64))
}

fn solver<const N: usize, const M: usize>(backend: Backend) -> Box<dyn QpSolver<N, M> + Send> {
    match backend {
        Backend::Dense => Box::new(DenseQp::<N, M>::new(DenseQpSettings::default())),
        #[cfg(feature = "clarabel")]
        Backend::Clarabel => Box::new(ClarabelQp::<N, M>::new(ClarabelQpSettings::default())),
    }
}

/// Refuses a state with a coordinate outside `bounds`, naming the first one.
fn check_bounds(bounds: &StateBounds, input: &TickInput) -> Result<(), TickError> {
    for i in 0..18 {
        let (value, lower, upper) = (input.q[i], bounds.q_lower[i], bounds.q_upper[i]);
        if !(lower..=upper).contains(&value) {
            return Err(TickError::StateOutOfBounds { coordinate: i, value, lower, upper });
        }
    }
    for i in 0..18 {
        let (value, limit) = (input.qd[i], bounds.qd_max[i]);
        if value.abs() > limit {
            return Err(TickError::StateOutOfBounds {
                coordinate: 18 + i,
                value,
                lower: -limit,
                upper: limit,
            });
        }
    }
    Ok(())
}

/// `tau` clamped into `±|limit|`, a non-finite entry replaced by 0.
fn clamp_torques(tau: &[f64; 12], limits: &[f64; 12]) -> [f64; 12] {
    std::array::from_fn(|j| {
        if tau[j].is_finite() {
            tau[j].clamp(-limits[j].abs(), limits[j].abs())
        } else {
            0.0
        }
    })
}

/// `β̈_d = K_p (β_d − β) + K_v (β̇_d − β̇)` (Eq. 24).
pub fn pd_law(s: &ControllerSettings, input: &TickInput) -> [f64; 6] {
    std::array::from_fn(|i| {
        s.kp[i] * (input.base_desired[i] - input.q[i]) + s.kv[i] * (input.base_rate_desired[i] - input.qd[i])
    })
}

/// Rejects a state where a leg's Jacobian is (nearly) singular.
fn check_legs(k: &KernelOutputs) -> Result<(), TickError> {
    for leg in 0..4 {
        let jl = Matrix3::from_fn(|r, c| k.foot_jacobian[3 * leg + r][6 + 3 * leg + c]);
        let scale = jl.norm().powi(3).max(1e-300);
        let rows_finite = k.stance_map[6 + 3 * leg..9 + 3 * leg].iter().flatten().all(|v| v.is_finite());
        if (jl.determinant() / scale).abs() < 1e-6 || !rows_finite {
            return Err(TickError::SingularLeg(leg));
        }
    }
    Ok(())
}

/// Singular values of each leg's 3×3 foot Jacobian, ascending, m/rad (the
/// square roots of the eigenvalues of `J_Lᵀ J_L`, closed form).
fn leg_singular_values(k: &KernelOutputs) -> [[f64; 3]; 4] {
    std::array::from_fn(|leg| {
        let jl = Matrix3::from_fn(|r, c| k.foot_jacobian[3 * leg + r][6 + 3 * leg + c]);
        let gram = jl.transpose() * jl;
        let eigen = pushrec_codegen::spatial::symmetric_eigenvalues(&std::array::from_fn(|r| {
            std::array::from_fn(|c| gram[(r, c)])
        }));
        eigen.map(|e| e.max(0.0).sqrt())
    })
}

/// Refuses a state where a leg's foot Jacobian has a condition number above `limit`.
fn check_conditioning(singular_values: &[[f64; 3]; 4], limit: f64) -> Result<(), TickError> {
    for (leg, s) in singular_values.iter().enumerate() {
        let condition = s[2] / s[0];
        if condition.is_nan() || condition > limit {
            return Err(TickError::IllConditionedLeg { leg, condition, limit });
        }
    }
    Ok(())
}

/// Point-mass tumbling rows about the four support edges (41, 34, 23, 12): all
/// mass at the base origin, accelerating with the base.
pub fn zmp_rows(feet: &[[f64; 3]; 4], q: &[f64; 18], mass: f64) -> ([[f64; 6]; 4], [f64; 4]) {
    let (gain, offset) = zmp_edge_rows(feet, q, mass, StanceSet::ALL);
    (gain.map(|row| std::array::from_fn(|b| row[b])), offset)
}

/// Point-mass tumbling rows about the support edges of `stance` (the unused ones 0), over β̈.
fn zmp_edge_rows(
    feet: &[[f64; 3]; 4],
    q: &[f64; 18],
    mass: f64,
    stance: StanceSet,
) -> ([[f64; MAX_BETA]; 4], [f64; 4]) {
    let p = Vector3::new(q[0], q[1], q[2]);
    let g = Vector3::from(pushrec_codegen::model::GRAVITY);
    let mut gain = [[0.0; MAX_BETA]; 4];
    let mut offset = [0.0; 4];
    let (edges, count) = stance.edges();
    for (e, &(i, j)) in edges.iter().enumerate().take(count) {
        let (pi, pj) = (Vector3::from(feet[i]), Vector3::from(feet[j]));
        let dir = (pi - pj).normalize();
        let r = p - pj;
        for (k, g) in gain[e].iter_mut().enumerate().take(3) {
            *g = -mass * dir.dot(&r.cross(&Vector3::ith(k, 1.0)));
        }
        offset[e] = mass * dir.dot(&r.cross(&g));
    }
    (gain, offset)
}

/// `F = A_F β̈ + b_F + N z`: the minimum-norm forces plus internal forces
/// (`N = B + Z` variables).
fn with_internal<const B: usize, const Z: usize, const N: usize>(
    forces: &Affine12<B>,
    basis: &nalgebra::SMatrix<f64, 12, Z>,
) -> Affine12<N> {
    let mut gain = nalgebra::SMatrix::<f64, 12, N>::zeros();
    gain.fixed_columns_mut::<B>(0).copy_from(&forces.gain);
    gain.fixed_columns_mut::<Z>(B).copy_from(basis);
    Affine12 { gain, offset: forces.offset }
}

/// The solved tick.
struct Solved {
    /// The base accelerations `β̈[..6]`.
    acc: [f64; 6],
    /// All of `β̈` (its first `dim β` entries).
    beta_acc: [f64; MAX_BETA],
    forces: [f64; 12],
    tau: [f64; 12],
    info: QpInfo,
    fallback: Fallback,
    /// Largest slack of a stability, a friction and a position-limit row
    /// (elastic QP), N·m, N and rad/s².
    slack: [f64; 3],
}

/// What every law's QP is built from, besides its force and torque maps.
struct QpContext<'a> {
    settings: &'a ControllerSettings,
    input: &'a TickInput,
    outputs: &'a KernelOutputs,
    /// `S_P`, `c_P` of the tick's stance set.
    stance: &'a StanceRows,
    acc_desired: &'a [f64; 6],
    edges: &'a EdgeRows,
    /// Position-limit rows.
    limits: &'a LimitRowData,
    /// `β̈` applied on the previous tick (zero before the first).
    last_acc: &'a [f64; 6],
    /// Each foot's predicted normal force on the previous tick, N (`None` before the first).
    last_normals: Option<&'a [f64; 4]>,
}

/// Relative tolerance on `|τ| ≤ τ_max` for a solver's answer to count as
/// feasible (the dense solver's row tolerance is 1e-10 of the bound).
const TORQUE_TOLERANCE: f64 = 1e-6;

/// Whether `x` is finite and its torques are finite and within the limits
/// (to [`TORQUE_TOLERANCE`]): no solver's answer is used otherwise.
fn usable<const N: usize>(x: &[f64; N], tau: &SVector<f64, 12>, limits: &[f64; 12]) -> bool {
    x.iter().all(|v| v.is_finite())
        && tau.iter().zip(limits).all(|(t, l)| t.is_finite() && t.abs() <= l.abs() * (1.0 + TORQUE_TOLERANCE))
}

/// Adds each swing foot's tracking to the cost: with `q̈ = S_P β̈ + c_P` its
/// acceleration is `a = J_f S_P β̈ + J_f c_P + J̇_f q̇`, and the cost
/// `w |a − a_d|²`, `a_d = a_ref + K_p (p_ref − p) + K_v (v_ref − J_f q̇)`.
fn write_swing_tracking<const N: usize>(problem: &mut QpProblem<N, ROWS>, context: &QpContext) {
    let QpContext { settings, input, outputs: k, stance, .. } = *context;
    let gains = &settings.swing;
    let beta = stance.dim;
    for leg in (0..4).filter(|&l| !input.stance.in_stance(l)) {
        let target = &input.swing_targets[leg];
        for axis in 0..3 {
            let row = &k.foot_jacobian[3 * leg + axis];
            let mut gain = [0.0; MAX_BETA];
            let (mut bias, mut velocity) = (k.foot_bias[3 * leg + axis], 0.0);
            for (v, &j) in row.iter().enumerate() {
                for (g, s) in gain.iter_mut().zip(&stance.stance_map[v]) {
                    *g += j * s;
                }
                bias += j * stance.stance_offset[v];
                velocity += j * input.qd[v];
            }
            let desired = target.acceleration[axis]
                + gains.kp * (target.position[axis] - k.feet[leg][axis])
                + gains.kv * (target.velocity[axis] - velocity);
            qp_rows::add_tracking(problem, &gain[..beta], desired - bias, gains.weight);
        }
    }
}

/// Each foot's normal-force range `[lower, upper]` this tick, N: at least
/// `f_min`; with internal forces (`optimal`), also within
/// `max_normal_force_step` of the last tick's (0 for a foot that was in the
/// air), and never below `f_min`. Without internal forces the forces follow
/// from β̈, and a bound on them would bend β̈ instead.
fn normal_force_range(context: &QpContext, internal_forces: bool) -> [[f64; 2]; 4] {
    let QpContext { settings: s, last_normals, .. } = *context;
    let step = s.max_normal_force_step;
    std::array::from_fn(|f| match (internal_forces, last_normals) {
        (true, Some(last)) if step.is_finite() => {
            let upper = (last[f] + step).max(s.min_normal_force);
            [(last[f] - step).clamp(s.min_normal_force, upper), upper]
        }
        _ => [s.min_normal_force, f64::INFINITY],
    })
}

/// Builds and solves the QP and maps x back to β̈, F and τ. If the full QP
/// has no usable answer, the elastic QP is solved instead (stability and
/// friction rows soft, torque rows hard, β̈ kept near the last tick's); if
/// that has none either, the tick holds (`β̈ = 0`). The torques are clamped into their limits in every case.
/// `equality`: a line support's equality row over β̈ (its tumbling rows are then off).
fn solve_law<const N: usize, const NE: usize>(
    pair: &mut Pair<N, NE>,
    context: &QpContext,
    forces: &Affine12<N>,
    torques: &Affine12<N>,
    equality: Option<(&[f64; MAX_BETA], f64)>,
) -> Solved {
    let QpContext { settings: s, input, stance, acc_desired, edges, limits, last_acc, .. } = *context;
    let beta = stance.dim;
    let data = RowData {
        beta,
        stance: input.stance.feet(),
        edges: (&edges.0, &edges.1),
        edge_count: if equality.is_some() { 0 } else { edges.2 },
        equality,
        min_edge_moment: s.min_edge_moment,
        forces,
        frames: &input.contact_frames,
        mu_pyramid: s.mu / std::f64::consts::SQRT_2,
        normal_force_range: normal_force_range(context, N > beta),
        limits,
        torques,
        torque_limits: &s.torque_limits,
    };
    let Pair { plain, elastic } = pair;
    let problem = &mut *plain.problem;
    qp_rows::write_cost(problem, &s.weights, acc_desired, s.force_regularization, beta);
    write_swing_tracking(problem, context);
    let groups =
        RowGroups { stability: s.stability != StabilityModel::None, friction: s.friction_rows, torque: true };
    qp_rows::write_rows(problem, &data, groups);
    let mut x = [0.0; N];
    let (mut info, mut fallback, mut slack) = (plain.solver.solve(problem, &mut x), Fallback::None, [0.0; 3]);
    let mut tau_v = torques.at(&SVector::from(x));
    if info.status != QpStatus::Solved || !usable(&x, &tau_v, &s.torque_limits) {
        qp_rows::write_elastic(problem, &mut elastic.problem);
        qp_rows::add_continuity(&mut elastic.problem, &s.weights, last_acc);
        let mut xe = [0.0; NE];
        info = elastic.solver.solve(&elastic.problem, &mut xe);
        x = std::array::from_fn(|i| xe[i]);
        tau_v = torques.at(&SVector::from(x));
        fallback = Fallback::Elastic;
        let largest = |rows: std::ops::Range<usize>| rows.map(|r| xe[N + slack_of(r)]).fold(0.0, f64::max);
        slack = [largest(STABILITY..FRICTION), largest(FRICTION..LIMITS), largest(LIMITS..TORQUE)];
        if info.status != QpStatus::Solved || !usable(&x, &tau_v, &s.torque_limits) {
            (x, fallback, slack) = ([0.0; N], Fallback::Hold, [0.0; 3]);
            tau_v = torques.at(&SVector::from(x));
        }
    }
    let forces_v = forces.at(&SVector::from(x));
    Solved {
        acc: std::array::from_fn(|i| x[i]),
        beta_acc: std::array::from_fn(|i| if i < beta { x[i] } else { 0.0 }),
        forces: std::array::from_fn(|i| forces_v[i]),
        tau: clamp_torques(&std::array::from_fn(|i| tau_v[i]), &s.torque_limits),
        info,
        fallback,
        slack,
    }
}
