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

pub mod qp_rows;
pub mod reduced;
mod settings;

use nalgebra::{Matrix3, SVector, Vector3};
use pushrec_codegen::model::EDGES;
use pushrec_codegen::{KernelOutputs, Kernels};
#[cfg(feature = "clarabel")]
use pushrec_qp::{ClarabelQp, ClarabelQpSettings};
use pushrec_qp::{DenseQp, DenseQpSettings, QpInfo, QpProblem, QpSolver, QpStatus};
use qp_rows::{RowData, RowGroups, ROWS};
use reduced::{Affine12, Reduced};
pub use settings::{
    torque_limits, Backend, ControllerSettings, MissingTorqueLimit, StabilityModel, TorqueLaw,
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

/// What the controller did when the QP gave no answer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub enum Fallback {
    /// No fallback: the full QP was solved.
    None,
    /// The full QP failed; solved again without the stability rows.
    WithoutStabilityRows,
    /// That failed too; solved with the torque rows only.
    TorqueRowsOnly,
    /// Even that failed: `β̈ = 0` (hold), torques clamped to their limits.
    Hold,
    /// The state was unusable; the safe torques were returned.
    SafeTorques,
}

/// A state the controller refuses to act on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub enum TickError {
    /// NaN or ±∞ in `q` or `q̇`.
    #[error("the state contains NaN or infinity")]
    NonFiniteState,
    /// A leg's 3×3 Jacobian is singular (stretched or folded leg).
    #[error("leg {0} is at a singular configuration")]
    SingularLeg(usize),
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
}

/// Torques and diagnostics of one tick.
#[derive(Clone, Debug, PartialEq)]
pub struct TickOutput {
    /// Joint torques, N·m (leg order).
    pub tau: [f64; 12],
    /// What happened.
    pub diagnostics: Diagnostics,
}

/// QP solvers sized for the two problem shapes.
enum Solvers {
    /// Paper and consistent laws: 6 variables (β̈).
    Base(Box<dyn QpSolver<6, ROWS> + Send>, Box<QpProblem<6, ROWS>>),
    /// Optimal law: β̈ and 6 internal-force coordinates.
    Internal(Box<dyn QpSolver<12, ROWS> + Send>, Box<QpProblem<12, ROWS>>),
}

/// The push-recovery controller over kernels `K`.
pub struct Controller<K: Kernels> {
    settings: ControllerSettings,
    kernels: K,
    outputs: Box<KernelOutputs>,
    solvers: Solvers,
    safe_tau: [f64; 12],
}

impl<K: Kernels> Controller<K> {
    /// Sets the controller up (all allocation happens here). `safe_tau` is
    /// returned when the state is unusable (NaN, singular leg).
    pub fn new(settings: ControllerSettings, kernels: K, safe_tau: [f64; 12]) -> Self {
        let solvers = match (settings.torque_law, settings.backend) {
            (TorqueLaw::Optimal, backend) => {
                Solvers::Internal(solver(backend), Box::new(QpProblem::zeroed()))
            }
            (_, backend) => Solvers::Base(solver(backend), Box::new(QpProblem::zeroed())),
        };
        Controller { settings, kernels, outputs: Box::default(), solvers, safe_tau }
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

    /// One control tick.
    pub fn tick(&mut self, input: &TickInput) -> TickOutput {
        match self.try_tick(input) {
            Ok(out) => out,
            Err(error) => self.refuse(error),
        }
    }

    fn refuse(&self, error: TickError) -> TickOutput {
        let diagnostics = Diagnostics {
            acc_desired: [0.0; 6],
            acc_admissible: [0.0; 6],
            forces_predicted: [[0.0; 3]; 4],
            edge_moments: [0.0; 4],
            qp: QpInfo::failed(QpStatus::NumericalError),
            fallback: Fallback::SafeTorques,
            error: Some(error),
            qp_time_ns: 0,
        };
        TickOutput { tau: self.safe_tau, diagnostics }
    }

    fn try_tick(&mut self, input: &TickInput) -> Result<TickOutput, TickError> {
        if !input.q.iter().chain(&input.qd).all(|v| v.is_finite()) {
            return Err(TickError::NonFiniteState);
        }
        self.kernels.all(&input.q, &input.qd, &mut self.outputs);
        check_legs(&self.outputs)?;
        let reduced = Reduced::new(&self.outputs);
        let forces = reduced.min_norm_forces().ok_or(TickError::DegenerateSupport)?;
        let acc_desired = pd_law(&self.settings, input);
        let edges = self.edge_rows(input);
        let context = QpContext { settings: &self.settings, input, acc_desired: &acc_desired, edges: &edges };
        let started = Instant::now();
        let solved = match &mut self.solvers {
            Solvers::Base(solver, problem) => {
                let torques =
                    reduced.torques(self.settings.torque_law, &forces).ok_or(TickError::DegenerateSupport)?;
                solve_law(solver.as_mut(), problem, &context, &forces, &torques)
            }
            Solvers::Internal(solver, problem) => {
                let basis = reduced.internal_force_basis().ok_or(TickError::DegenerateSupport)?;
                let forces = with_internal(&forces, &basis);
                let torques = reduced.torques_realising(&forces);
                solve_law(solver.as_mut(), problem, &context, &forces, &torques)
            }
        };
        let qp_time_ns = started.elapsed().as_nanos() as u64;
        let acc = solved.acc;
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

fn solver<const N: usize>(backend: Backend) -> Box<dyn QpSolver<N, ROWS> + Send> {
    match backend {
        Backend::Dense => Box::new(DenseQp::<N, ROWS>::new(DenseQpSettings::default())),
        #[cfg(feature = "clarabel")]
        Backend::Clarabel => Box::new(ClarabelQp::<N, ROWS>::new(ClarabelQpSettings::default())),
    }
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

/// The QP is tried with fewer row groups until one is solved: all rows; no
/// stability rows; torque rows only. If none is, the tick holds (`β̈ = 0`).
fn fallback_tiers(s: &ControllerSettings) -> [(RowGroups, Fallback); 3] {
    let stability = s.stability != StabilityModel::None;
    [
        (RowGroups { stability, friction: s.friction_rows, torque: true }, Fallback::None),
        (
            RowGroups { stability: false, friction: s.friction_rows, torque: true },
            Fallback::WithoutStabilityRows,
        ),
        (RowGroups { stability: false, friction: false, torque: true }, Fallback::TorqueRowsOnly),
    ]
}

/// What every law's QP is built from, besides its force and torque maps.
struct QpContext<'a> {
    settings: &'a ControllerSettings,
    input: &'a TickInput,
    acc_desired: &'a [f64; 6],
    edges: &'a ([[f64; 6]; 4], [f64; 4]),
}

/// Builds and solves the QP, with the fallbacks, and maps x back to β̈, F and τ.
fn solve_law<const N: usize, A: AsAffine<N>>(
    solver: &mut dyn QpSolver<N, ROWS>,
    problem: &mut QpProblem<N, ROWS>,
    context: &QpContext,
    forces: &A,
    torques: &A,
) -> Solved {
    let QpContext { settings: s, input, acc_desired, edges } = *context;
    let (forces, torques) = (forces.as_n(), torques.as_n());
    let data = RowData {
        edges: (&edges.0, &edges.1),
        min_edge_moment: s.min_edge_moment,
        forces: &forces,
        frames: &input.contact_frames,
        mu_pyramid: s.mu / std::f64::consts::SQRT_2,
        min_normal_force: s.min_normal_force,
        torques: &torques,
        torque_limits: &s.torque_limits,
    };
    qp_rows::write_cost(problem, &s.weights, acc_desired, s.force_regularization);
    let mut x = [0.0; N];
    let (mut info, mut fallback) = (QpInfo::failed(QpStatus::Infeasible), Fallback::Hold);
    for (groups, tier) in fallback_tiers(s) {
        qp_rows::write_rows(problem, &data, groups);
        info = solver.solve(problem, &mut x);
        if info.status == QpStatus::Solved {
            fallback = tier;
            break;
        }
    }
    if fallback == Fallback::Hold {
        x = [0.0; N];
    }
    let xv = SVector::<f64, N>::from(x);
    let forces_v = forces.at(&xv);
    let mut tau_v = torques.at(&xv);
    if fallback == Fallback::Hold {
        for (t, limit) in tau_v.iter_mut().zip(&s.torque_limits) {
            *t = t.clamp(-limit.abs(), limit.abs());
        }
    }
    Solved {
        acc: std::array::from_fn(|i| x[i]),
        forces: std::array::from_fn(|i| forces_v[i]),
        tau: std::array::from_fn(|i| tau_v[i]),
        info,
        fallback,
    }
}
