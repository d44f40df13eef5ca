//! Wrapper around the Clarabel interior-point solver.
//!
//! The Clarabel problem is `min ½xᵀPx + qᵀx` s.t. `A_c x + s = b_c`,
//! `s ∈ {0}ⁿᵉᵠ × ℝ₊^(M−n_eq)`; we pass `A_c = −A`, `b_c = −b`, so Clarabel's
//! dual `z` equals our multiplier `λ`. An ignored row (`bᵢ = −∞`) becomes
//! `0ᵀx + s = 1`. `P` (upper triangle) and `A_c` are stored dense, zeros
//! included, so the sparsity pattern never changes: the solver is built on
//! the first solve (or when `n_eq` changes) and then updated in place with
//! presolve and zero-dropping disabled.
//!
//! After setup, `solve` makes one heap allocation inside Clarabel (about 400
//! bytes, for both the 6×48 and 18×54 problems); the `alloc` integration test
//! measures and prints this.

use crate::problem::{QpInfo, QpProblem, QpSolver, QpStatus};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

/// Settings of [`ClarabelQp`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClarabelQpSettings {
    /// Interior-point iteration cap.
    pub max_iterations: u32,
    /// Used for Clarabel's `tol_gap_abs`, `tol_gap_rel` and `tol_feas`.
    pub tolerance: f64,
    /// Ruiz equilibration, computed from the data of the first solve and
    /// reused afterwards.
    pub equilibrate: bool,
}

impl Default for ClarabelQpSettings {
    fn default() -> Self {
        Self { max_iterations: 200, tolerance: 1e-8, equilibrate: true }
    }
}

/// QP backend built on Clarabel (interior point), for reference and fallback.
///
/// `x` is written on [`QpStatus::Solved`], which includes Clarabel's
/// reduced-accuracy `AlmostSolved`. `active_set_size` counts equalities plus
/// inequalities whose multiplier exceeds their slack.
pub struct ClarabelQp<const N: usize, const M: usize> {
    settings: ClarabelQpSettings,
    solver: Option<DefaultSolver<f64>>,
    n_eq: usize,
    p_val: Vec<f64>,
    q_val: Vec<f64>,
    a_val: Vec<f64>,
    b_val: Vec<f64>,
    lambda: [f64; M],
}

impl<const N: usize, const M: usize> Default for ClarabelQp<N, M> {
    fn default() -> Self {
        Self::new(ClarabelQpSettings::default())
    }
}

impl<const N: usize, const M: usize> ClarabelQp<N, M> {
    /// A wrapper with the given settings; the Clarabel solver is created on the first solve.
    pub fn new(settings: ClarabelQpSettings) -> Self {
        Self {
            settings,
            solver: None,
            n_eq: 0,
            p_val: vec![0.0; N * (N + 1) / 2],
            q_val: vec![0.0; N],
            a_val: vec![0.0; N * M],
            b_val: vec![0.0; M],
            lambda: [0.0; M],
        }
    }

    /// Current settings.
    pub fn settings(&self) -> &ClarabelQpSettings {
        &self.settings
    }

    /// Clarabel's own status after the last solve (`None` before the first).
    pub fn clarabel_status(&self) -> Option<SolverStatus> {
        self.solver.as_ref().map(|s| s.solution.status)
    }

    /// Copies the problem into Clarabel's dense column-major layout.
    fn fill(&mut self, p: &QpProblem<N, M>) {
        let mut k = 0;
        for j in 0..N {
            for i in 0..=j {
                self.p_val[k] = p.hessian[i][j];
                k += 1;
            }
        }
        self.q_val.copy_from_slice(&p.linear);
        for j in 0..N {
            for i in 0..M {
                let on = p.is_row_enabled(i);
                self.a_val[j * M + i] = if on { -p.rows[i][j] } else { 0.0 };
            }
        }
        for i in 0..M {
            self.b_val[i] = if p.is_row_enabled(i) { -p.bounds[i] } else { 1.0 };
        }
    }

    /// Builds a new Clarabel solver with the dense pattern and current data.
    fn setup(&mut self, n_eq: usize) -> bool {
        let p_colptr = (0..=N).map(|j| j * (j + 1) / 2).collect();
        let p_rowval = (0..N).flat_map(|j| 0..=j).collect();
        let pm = CscMatrix::new(N, N, p_colptr, p_rowval, self.p_val.clone());
        let a_colptr = (0..=N).map(|j| j * M).collect();
        let a_rowval = (0..N).flat_map(|_| 0..M).collect();
        let am = CscMatrix::new(M, N, a_colptr, a_rowval, self.a_val.clone());
        let mut cones = Vec::with_capacity(2);
        if n_eq > 0 {
            cones.push(SupportedConeT::ZeroConeT(n_eq));
        }
        if M > n_eq {
            cones.push(SupportedConeT::NonnegativeConeT(M - n_eq));
        }
        let s = &self.settings;
        let settings = DefaultSettings {
            max_iter: s.max_iterations,
            verbose: false,
            tol_gap_abs: s.tolerance,
            tol_gap_rel: s.tolerance,
            tol_feas: s.tolerance,
            equilibrate_enable: s.equilibrate,
            presolve_enable: false,
            input_sparse_dropzeros: false,
            ..DefaultSettings::default()
        };
        let solver = DefaultSolver::new(&pm, &self.q_val, &am, &self.b_val, &cones, settings);
        self.solver = solver.ok();
        self.n_eq = n_eq;
        self.solver.is_some()
    }

    /// Creates the solver or updates its data in place; `false` on failure.
    fn load(&mut self, p: &QpProblem<N, M>) -> bool {
        self.fill(p);
        match self.solver.as_mut() {
            Some(solver) if self.n_eq == p.n_eq => {
                solver.update_data(&self.p_val, &self.q_val, &self.a_val, &self.b_val).is_ok()
            }
            _ => self.setup(p.n_eq),
        }
    }

    fn run(&mut self, p: &QpProblem<N, M>, x: &mut [f64; N]) -> QpInfo {
        if !p.is_well_formed() || !self.load(p) {
            return QpInfo::failed(QpStatus::NumericalError);
        }
        let Some(solver) = self.solver.as_mut() else {
            return QpInfo::failed(QpStatus::NumericalError);
        };
        solver.solve();
        let sol = &solver.solution;
        let mut status = map_status(sol.status);
        let finite = sol.x.iter().chain(&sol.z).all(|v| v.is_finite());
        if status == QpStatus::Solved && !finite {
            status = QpStatus::NumericalError;
        }
        let mut active = p.n_eq;
        if status == QpStatus::Solved {
            x.copy_from_slice(&sol.x);
            self.lambda.copy_from_slice(&sol.z);
            active += (p.n_eq..M).filter(|&i| sol.z[i] > sol.s[i]).count();
        }
        QpInfo { status, iterations: sol.iterations, active_set_size: active, warm_started: false }
    }
}

/// Maps Clarabel's status onto [`QpStatus`].
fn map_status(status: SolverStatus) -> QpStatus {
    match status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => QpStatus::Solved,
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => QpStatus::Infeasible,
        SolverStatus::MaxIterations | SolverStatus::MaxTime => QpStatus::MaxIterations,
        _ => QpStatus::NumericalError,
    }
}

impl<const N: usize, const M: usize> QpSolver<N, M> for ClarabelQp<N, M> {
    fn solve(&mut self, problem: &QpProblem<N, M>, x: &mut [f64; N]) -> QpInfo {
        self.run(problem, x)
    }

    fn multipliers(&self) -> &[f64; M] {
        &self.lambda
    }

    fn name(&self) -> &'static str {
        "clarabel"
    }
}
