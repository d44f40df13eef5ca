//! Problem, status, info and the solver trait shared by all backends.

/// A dense convex QP with `N` variables and `M` constraint rows.
///
/// Rows `0..n_eq` are equalities `aᵢᵀ x = bᵢ`, rows `n_eq..M` are
/// inequalities `aᵢᵀ x ≥ bᵢ`. An inequality whose bound is `f64::NEG_INFINITY`
/// is ignored. Every other number must be finite, otherwise solvers report
/// [`QpStatus::NumericalError`].
#[derive(Clone, Debug, PartialEq)]
pub struct QpProblem<const N: usize, const M: usize> {
    /// Hessian `H` (row-major, symmetric positive definite). Solvers read only
    /// the upper triangle `hessian[i][j]`, `i <= j`.
    pub hessian: [[f64; N]; N],
    /// Linear cost term `f`.
    pub linear: [f64; N],
    /// Constraint matrix `A`, one row `aᵢ` per constraint.
    pub rows: [[f64; N]; M],
    /// Constraint bounds `b`.
    pub bounds: [f64; M],
    /// Number of leading rows that are equalities (at most `M`).
    pub n_eq: usize,
}

impl<const N: usize, const M: usize> QpProblem<N, M> {
    /// A problem with every entry zero and no equalities (fill it in before solving).
    pub const fn zeroed() -> Self {
        Self { hessian: [[0.0; N]; N], linear: [0.0; N], rows: [[0.0; N]; M], bounds: [0.0; M], n_eq: 0 }
    }

    /// Objective value `½ xᵀ H x + fᵀ x` (both triangles of `H` as stored).
    pub fn objective(&self, x: &[f64; N]) -> f64 {
        let quad: f64 = (0..N).map(|i| x[i] * dot(&self.hessian[i], x)).sum::<f64>();
        0.5 * quad + dot(&self.linear, x)
    }

    /// Residual `aᵢᵀ x − bᵢ` of row `i` (`+∞` for an ignored row).
    pub fn residual(&self, i: usize, x: &[f64; N]) -> f64 {
        dot(&self.rows[i], x) - self.bounds[i]
    }

    /// Whether row `i` takes part in the problem (equalities always do).
    pub fn is_row_enabled(&self, i: usize) -> bool {
        i < self.n_eq || self.bounds[i] != f64::NEG_INFINITY
    }

    /// Whether the data are well formed: all numbers finite (bar `-∞` bounds of
    /// inequality rows) and `n_eq <= M`.
    pub fn is_well_formed(&self) -> bool {
        // A fold without early exit, so that the checks vectorise.
        let finite = |v: &[f64]| v.iter().fold(true, |ok, a| ok & a.is_finite());
        self.n_eq <= M
            && self.hessian.iter().all(|r| finite(r))
            && finite(&self.linear)
            && self.rows.iter().all(|r| finite(r))
            && self
                .bounds
                .iter()
                .enumerate()
                .all(|(i, b)| b.is_finite() || (i >= self.n_eq && *b == f64::NEG_INFINITY))
    }
}

/// Outcome of a solve. Errors in the data are a status, not a panic.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum QpStatus {
    /// An optimal solution was found and written to `x`.
    Solved,
    /// The constraints cannot all be satisfied.
    Infeasible,
    /// The iteration cap was reached before convergence.
    MaxIterations,
    /// Bad data (NaN/∞, `n_eq > M`, `H` not positive definite) or a numerical
    /// breakdown inside the solver.
    NumericalError,
}

/// Summary of one solve.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct QpInfo {
    /// Outcome; `x` is only written when this is [`QpStatus::Solved`].
    pub status: QpStatus,
    /// Backend-specific iteration count: active-set changes for
    /// [`DenseQp`](crate::DenseQp), interior-point iterations for
    /// [`ClarabelQp`](crate::ClarabelQp).
    pub iterations: u32,
    /// Number of active constraints at the solution (equalities included).
    pub active_set_size: usize,
    /// Whether the solve was warm-started from the previous active set.
    pub warm_started: bool,
}

impl QpInfo {
    /// An info with the given status and zero counters.
    pub const fn failed(status: QpStatus) -> Self {
        Self { status, iterations: 0, active_set_size: 0, warm_started: false }
    }
}

/// A QP backend for problems of capacity `N` variables by `M` rows.
pub trait QpSolver<const N: usize, const M: usize> {
    /// Solves `problem`. On [`QpStatus::Solved`] the minimiser is written to
    /// `x`; on any other status `x` is left untouched.
    fn solve(&mut self, problem: &QpProblem<N, M>, x: &mut [f64; N]) -> QpInfo;

    /// Lagrange multipliers `λ` of the last successful solve, one per row, with
    /// `H x + f = Aᵀ λ` and `λᵢ >= 0` on inequality rows.
    fn multipliers(&self) -> &[f64; M];

    /// Short backend name for logs and benchmarks.
    fn name(&self) -> &'static str;
}

/// Dot product of two equally long slices.
#[inline]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}
