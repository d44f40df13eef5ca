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
use pushrec_codegen::model::EDGES;
use pushrec_codegen::{KernelOutputs, Kernels};
#[cfg(feature = "clarabel")]
use pushrec_qp::{ClarabelQp, ClarabelQpSettings};
use pushrec_qp::{DenseQp, DenseQpSettings, QpInfo, QpProblem, QpSolver, QpStatus};
use qp_rows::{
    slack_of, RowData, RowGroups, ELASTIC_ROWS, FRICTION, LIMITS, ROWS, SLACKS, STABILITY, TORQUE,
};
use reduced::{Affine12, Reduced};
pub use settings::{
    torque_limits, Backend, ControllerSettings, MissingTorqueLimit, StabilityModel, StateBounds, TorqueLaw,
    BASE_ANGULAR_RATE_MAX, BASE_SPEED_MAX, BASE_TILT_MAX, BASE_XY_MAX, BASE_YAW_MAX, BASE_Z_MAX,
    JOINT_ANGLE_MAX, JOINT_RANGE_MARGIN, JOINT_RATE_MAX, LEG_CONDITION_MAX,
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

/// QP solvers sized for the two problem shapes: the plain QP and its elastic
/// form (25 more variables: a slack per stability and friction row, one for the position-limit rows).
enum Solvers {
    /// Paper and consistent laws: 6 variables (β̈).
    Base(Stage<6, ROWS>, Stage<{ 6 + SLACKS }, ELASTIC_ROWS>),
    /// Optimal law: β̈ and 6 internal-force coordinates.
    Internal(Stage<12, ROWS>, Stage<{ 12 + SLACKS }, ELASTIC_ROWS>),
}

/// The push-recovery controller over kernels `K`.
pub struct Controller<K: Kernels> {
    settings: ControllerSettings,
    kernels: K,
    outputs: Box<KernelOutputs>,
    reduced: Box<Reduced>,
    solvers: Solvers,
    /// The position-limit rows of the tick (workspace).
    limit_rows: Box<LimitRowData>,
    safe_tau: [f64; 12],
    /// `β̈` applied on the last tick that was not refused, for the elastic QP's continuity term.
    last_acc: [f64; 6],
}

impl<K: Kernels> Controller<K> {
    /// Sets the controller up (all allocation happens here). `safe_tau` is
    /// returned, clamped into the torque limits, when the state is unusable
    /// (NaN, out of bounds, singular leg).
    pub fn new(settings: ControllerSettings, kernels: K, safe_tau: [f64; 12]) -> Self {
        let solvers = match (settings.torque_law, settings.backend) {
            (TorqueLaw::Optimal, backend) => Solvers::Internal(Stage::new(backend), Stage::new(backend)),
            (_, backend) => Solvers::Base(Stage::new(backend), Stage::new(backend)),
        };
        let (outputs, reduced) = (Box::default(), Box::new(Reduced::zeros()));
        let limit_rows = Box::new(LimitRowData::off());
        Controller { settings, kernels, outputs, reduced, solvers, limit_rows, safe_tau, last_acc: [0.0; 6] }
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
            Err(error) => self.refuse(error),
        }
    }

    fn refuse(&self, error: TickError) -> TickOutput {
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
        };
        TickOutput { tau: clamp_torques(&self.safe_tau, &self.settings.torque_limits), diagnostics }
    }

    fn try_tick(&mut self, input: &TickInput) -> Result<TickOutput, TickError> {
        if !input.q.iter().chain(&input.qd).all(|v| v.is_finite()) {
            return Err(TickError::NonFiniteState);
        }
        check_bounds(&self.settings.state_bounds, input)?;
        self.kernels.all(&input.q, &input.qd, &input.ground_normals(), &mut self.outputs);
        check_legs(&self.outputs)?;
        let singular_values = leg_singular_values(&self.outputs);
        check_conditioning(&singular_values, self.settings.max_leg_condition)?;
        self.settings.limits.write(&self.outputs, &input.q, &input.qd, &mut self.limit_rows);
        self.reduced.update(&self.outputs);
        let reduced = &*self.reduced;
        let forces = reduced.min_norm_forces().ok_or(TickError::DegenerateSupport)?;
        let acc_desired = pd_law(&self.settings, input);
        let edges = self.edge_rows(input);
        let context = QpContext {
            settings: &self.settings,
            input,
            acc_desired: &acc_desired,
            edges: &edges,
            limits: &self.limit_rows,
            last_acc: &self.last_acc,
        };
        let started = Instant::now();
        let solved = match &mut self.solvers {
            Solvers::Base(plain, elastic) => {
                let torques =
                    reduced.torques(self.settings.torque_law, &forces).ok_or(TickError::DegenerateSupport)?;
                solve_law(plain, elastic, &context, &forces, &torques)
            }
            Solvers::Internal(plain, elastic) => {
                let basis = reduced.internal_force_basis().ok_or(TickError::DegenerateSupport)?;
                let forces = with_internal(&forces, &basis);
                let torques = reduced.torques_realising(&forces);
                solve_law(plain, elastic, &context, &forces, &torques)
            }
        };
        let qp_time_ns = started.elapsed().as_nanos() as u64;
        let acc = solved.acc;
        self.last_acc = acc;
        let edge_moments = std::array::from_fn(|e| dot6(&edges.0[e], &acc) + edges.1[e]);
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
        };
        Ok(TickOutput { tau: solved.tau, diagnostics })
    }

    /// Edge rows of the chosen stability model (the full model's for `none`,
    /// for the diagnostics only).
    fn edge_rows(&self, input: &TickInput) -> ([[f64; 6]; 4], [f64; 4]) {
        match self.settings.stability {
            StabilityModel::Full | StabilityModel::None => (self.outputs.edge_gain, self.outputs.edge_offset),
            StabilityModel::Zmp => zmp_rows(&self.outputs.feet, &input.q, self.settings.total_mass),
        }
    }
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

/// Point-mass tumbling rows: all mass at the base origin, accelerating with the base.
pub fn zmp_rows(feet: &[[f64; 3]; 4], q: &[f64; 18], mass: f64) -> ([[f64; 6]; 4], [f64; 4]) {
    let p = Vector3::new(q[0], q[1], q[2]);
    let g = Vector3::from(pushrec_codegen::model::GRAVITY);
    let mut gain = [[0.0; 6]; 4];
    let mut offset = [0.0; 4];
    for (e, &(i, j)) in EDGES.iter().enumerate() {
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

/// `F = A_F β̈ + b_F + N z`: the minimum-norm forces plus internal forces.
fn with_internal(forces: &Affine12<6>, basis: &nalgebra::SMatrix<f64, 12, 6>) -> Affine12<12> {
    let mut gain = nalgebra::SMatrix::<f64, 12, 12>::zeros();
    gain.fixed_columns_mut::<6>(0).copy_from(&forces.gain);
    gain.fixed_columns_mut::<6>(6).copy_from(basis);
    Affine12 { gain, offset: forces.offset }
}

/// Extends a 6-variable map to `N` variables (zero columns).
fn widen<const N: usize>(map: &Affine12<6>) -> Affine12<N> {
    let mut gain = nalgebra::SMatrix::<f64, 12, N>::zeros();
    gain.fixed_columns_mut::<6>(0).copy_from(&map.gain);
    Affine12 { gain, offset: map.offset }
}

fn dot6(a: &[f64; 6], b: &[f64; 6]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The solved tick.
struct Solved {
    acc: [f64; 6],
    forces: [f64; 12],
    tau: [f64; 12],
    info: QpInfo,
    fallback: Fallback,
    /// Largest slack of a stability, a friction and a position-limit row
    /// (elastic QP), N·m, N and rad/s².
    slack: [f64; 3],
}

trait AsAffine<const N: usize> {
    fn as_n(&self) -> Affine12<N>;
}

impl<const N: usize> AsAffine<N> for Affine12<6> {
    fn as_n(&self) -> Affine12<N> {
        widen(self)
    }
}

impl AsAffine<12> for Affine12<12> {
    fn as_n(&self) -> Affine12<12> {
        *self
    }
}

/// What every law's QP is built from, besides its force and torque maps.
struct QpContext<'a> {
    settings: &'a ControllerSettings,
    input: &'a TickInput,
    acc_desired: &'a [f64; 6],
    edges: &'a ([[f64; 6]; 4], [f64; 4]),
    /// Position-limit rows.
    limits: &'a LimitRowData,
    /// `β̈` applied on the previous tick (zero before the first).
    last_acc: &'a [f64; 6],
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

/// Builds and solves the QP and maps x back to β̈, F and τ. If the full QP
/// has no usable answer, the elastic QP is solved instead (stability and
/// friction rows soft, torque rows hard, β̈ kept near the last tick's); if
/// that has none either, the tick holds (`β̈ = 0`). The torques are clamped into their limits in every case.
fn solve_law<const N: usize, const NE: usize, A: AsAffine<N>>(
    plain: &mut Stage<N, ROWS>,
    elastic: &mut Stage<NE, ELASTIC_ROWS>,
    context: &QpContext,
    forces: &A,
    torques: &A,
) -> Solved {
    let QpContext { settings: s, input, acc_desired, edges, limits, last_acc } = *context;
    let (forces, torques) = (forces.as_n(), torques.as_n());
    let data = RowData {
        edges: (&edges.0, &edges.1),
        min_edge_moment: s.min_edge_moment,
        forces: &forces,
        frames: &input.contact_frames,
        mu_pyramid: s.mu / std::f64::consts::SQRT_2,
        min_normal_force: s.min_normal_force,
        limits,
        torques: &torques,
        torque_limits: &s.torque_limits,
    };
    let problem = &mut *plain.problem;
    qp_rows::write_cost(problem, &s.weights, acc_desired, s.force_regularization);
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
        forces: std::array::from_fn(|i| forces_v[i]),
        tau: clamp_torques(&std::array::from_fn(|i| tau_v[i]), &s.torque_limits),
        info,
        fallback,
        slack,
    }
}
