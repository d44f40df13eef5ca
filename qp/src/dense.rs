//! Goldfarb–Idnani dual active-set solver with fixed-size, preallocated storage.
//!
//! The method (Goldfarb & Idnani 1983, as in `quadprog`/`eiquadprog`) starts
//! from the unconstrained minimiser `x = −H⁻¹ f`, which is dual feasible, and
//! repeatedly adds the most violated constraint, dropping active ones whose
//! multiplier would turn negative. It keeps `J = L⁻ᵀ Q` (with `H = L Lᵀ`) and
//! the upper-triangular `R` of `Jᵀ N_active` and updates both with Givens
//! rotations, so each step costs `O(N²)` and needs no factorisation.

use crate::problem::{dot, QpInfo, QpProblem, QpSolver, QpStatus};

/// Settings of [`DenseQp`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DenseQpSettings {
    /// Cap on active-set changes (adds and drops) per solve.
    pub max_iterations: u32,
    /// A row counts as satisfied when `aᵢᵀx − bᵢ ≥ −tol·(1 + |bᵢ|)`.
    pub feasibility_tol: f64,
    /// A row is linearly dependent on the active set when the part of
    /// `L⁻¹ aᵢ` outside the active span is below this fraction of its norm.
    pub dependency_tol: f64,
    /// Warm start from the previous solve's active set (see [`DenseQp`]).
    pub warm_start: bool,
}

impl Default for DenseQpSettings {
    fn default() -> Self {
        Self { max_iterations: 500, feasibility_tol: 1e-10, dependency_tol: 1e-10, warm_start: true }
    }
}

/// Dense Goldfarb–Idnani QP solver for `N` variables and `M` rows.
///
/// All workspace lives in the struct (about `3N² + 7N + 2M` words), so
/// [`QpSolver::solve`] never touches the heap. Keep the solver in a `Box` or a
/// `static` if the stack is tight. [`QpInfo::iterations`] counts active-set
/// changes (adds and drops, equality rows included).
///
/// # Warm start
///
/// With [`DenseQpSettings::warm_start`] (the default) and a previous
/// [`QpStatus::Solved`] solve, the solve runs in two phases: first only the
/// inequality rows active last time are candidates for entering the active
/// set, then all rows are. Both phases take ordinary Goldfarb–Idnani steps
/// from a dual-feasible start, so a stale active set can never give a wrong
/// answer: rows that no longer apply are skipped (out of range, now an
/// equality, disabled) or dropped again by the usual ratio test, and the
/// second phase is the cold-start fall-back. When the active set is unchanged
/// the first phase rebuilds it in exactly `|A|` steps, each scanning only the
/// previous set instead of all `M` rows. Any other status clears the stored
/// set, so the next solve is cold.
#[derive(Clone, Debug)]
pub struct DenseQp<const N: usize, const M: usize> {
    settings: DenseQpSettings,
    /// Columns of `L⁻ᵀ` from the last factorisation.
    j0: [[f64; N]; N],
    /// Columns of `J = L⁻ᵀ Q`.
    j: [[f64; N]; N],
    /// Columns of `R` (upper triangular, `r[col][row]`); scratch for `L`.
    r: [[f64; N]; N],
    /// Active rows, equalities first.
    act: [usize; N],
    /// Multipliers of the active rows.
    u: [f64; N],
    /// Multiplier of the row being added.
    u_p: f64,
    /// Number of active rows.
    q: usize,
    /// Number of active equality rows (positions `0..q_eq`).
    q_eq: usize,
    /// Whether each row is active.
    active: [bool; M],
    /// Current primal iterate.
    x: [f64; N],
    /// `Jᵀ n` for the row being added.
    d: [f64; N],
    /// Primal step direction.
    z: [f64; N],
    /// Dual step direction (`R⁻¹ d₁`).
    rv: [f64; N],
    /// Multipliers of the last successful solve.
    lambda: [f64; M],
    /// Inequality rows active at the last successful solve.
    warm: [usize; N],
    /// Number of entries in `warm`.
    n_warm: usize,
    /// Active-set changes in the current solve.
    iterations: u32,
}

impl<const N: usize, const M: usize> Default for DenseQp<N, M> {
    fn default() -> Self {
        Self::new(DenseQpSettings::default())
    }
}

impl<const N: usize, const M: usize> DenseQp<N, M> {
    /// A solver with the given settings and no warm-start history.
    pub fn new(settings: DenseQpSettings) -> Self {
        Self {
            settings,
            j0: [[0.0; N]; N],
            j: [[0.0; N]; N],
            r: [[0.0; N]; N],
            act: [0; N],
            u: [0.0; N],
            u_p: 0.0,
            q: 0,
            q_eq: 0,
            active: [false; M],
            x: [0.0; N],
            d: [0.0; N],
            z: [0.0; N],
            rv: [0.0; N],
            lambda: [0.0; M],
            warm: [0; N],
            n_warm: 0,
            iterations: 0,
        }
    }

    /// Current settings.
    pub fn settings(&self) -> &DenseQpSettings {
        &self.settings
    }

    /// Mutable access to the settings (takes effect at the next solve).
    pub fn settings_mut(&mut self) -> &mut DenseQpSettings {
        &mut self.settings
    }

    /// Forgets the stored active set, so the next solve starts cold.
    pub fn clear_warm_start(&mut self) {
        self.n_warm = 0;
    }

    /// Inequality rows active at the last successful solve (the warm start).
    pub fn active_inequalities(&self) -> &[usize] {
        &self.warm[..self.n_warm]
    }

    fn run(&mut self, p: &QpProblem<N, M>) -> QpInfo {
        self.iterations = 0;
        if !p.is_well_formed() || !self.factor(&p.hessian) {
            return QpInfo::failed(QpStatus::NumericalError);
        }
        let warm_started = self.settings.warm_start && self.n_warm > 0;
        let status = match self.start(p).and_then(|()| self.main_loop(p, warm_started)) {
            Ok(()) => self.finish(),
            Err(s) => s,
        };
        QpInfo { status, iterations: self.iterations, active_set_size: self.q, warm_started }
    }

    /// Cholesky `H = L Lᵀ` from the upper triangle, then `j0 = L⁻ᵀ` by columns.
    /// Returns `false` when `H` is not (numerically) positive definite.
    #[allow(clippy::needless_range_loop)] // triangular index arithmetic reads best as loops
    fn factor(&mut self, h: &[[f64; N]; N]) -> bool {
        let l = &mut self.r;
        for i in 0..N {
            for jj in 0..=i {
                let s = h[jj][i] - dot(&l[i][..jj], &l[jj][..jj]);
                if i == jj {
                    if s.is_nan() || s <= 0.0 {
                        return false;
                    }
                    l[i][i] = s.sqrt();
                } else {
                    l[i][jj] = s / l[jj][jj];
                }
            }
        }
        // X = L⁻¹ (lower triangular, row-major); column k of L⁻ᵀ is row k of X.
        let x = &mut self.j0;
        for c in 0..N {
            x[c] = [0.0; N];
            x[c][c] = 1.0 / l[c][c];
        }
        for c in 0..N {
            for i in c + 1..N {
                let s: f64 = (c..i).map(|k| l[i][k] * x[k][c]).sum();
                x[i][c] = -s / l[i][i];
            }
        }
        true
    }

    /// Unconstrained minimiser, then every equality row.
    fn start(&mut self, p: &QpProblem<N, M>) -> Result<(), QpStatus> {
        self.j = self.j0;
        self.q = 0;
        self.q_eq = 0;
        self.active = [false; M];
        for k in 0..N {
            self.d[k] = dot(&self.j[k], &p.linear);
        }
        self.x = [0.0; N];
        for k in 0..N {
            axpy(-self.d[k], &self.j[k], &mut self.x);
        }
        self.add_equalities(p)
    }

    fn add_equalities(&mut self, p: &QpProblem<N, M>) -> Result<(), QpStatus> {
        for i in 0..p.n_eq {
            let s = p.residual(i, &self.x);
            let Some(d2) = self.directions(&p.rows[i]) else {
                if s.abs() <= self.tol(p.bounds[i]) {
                    continue; // redundant but consistent
                }
                return Err(QpStatus::Infeasible);
            };
            self.u_p = 0.0;
            self.full_step(-s / d2);
            self.iterations += 1;
            self.push(i, self.u_p);
        }
        self.q_eq = self.q;
        Ok(())
    }

    /// Adds violated inequality rows until none is left: first (when `warm`)
    /// only rows of the previous active set, then all rows.
    fn main_loop(&mut self, p: &QpProblem<N, M>, warm: bool) -> Result<(), QpStatus> {
        if warm {
            let (rows, n) = (self.warm, self.n_warm);
            let rows = &rows[..n];
            while let Some(i) = self.most_violated(p, rows.iter().copied())? {
                self.add_inequality(p, i)?;
            }
        }
        while let Some(i) = self.most_violated(p, p.n_eq..M)? {
            self.add_inequality(p, i)?;
        }
        Ok(())
    }

    /// The inactive inequality row with the most negative residual beyond
    /// tolerance, if any.
    fn most_violated(
        &self,
        p: &QpProblem<N, M>,
        rows: impl Iterator<Item = usize>,
    ) -> Result<Option<usize>, QpStatus> {
        let mut best = None;
        let mut worst = 0.0;
        for i in rows {
            if i < p.n_eq || i >= M || self.active[i] || !p.is_row_enabled(i) {
                continue;
            }
            let s = p.residual(i, &self.x);
            if s.is_nan() {
                return Err(QpStatus::NumericalError);
            }
            if s < -self.tol(p.bounds[i]) && s < worst {
                worst = s;
                best = Some(i);
            }
        }
        Ok(best)
    }

    /// One Goldfarb–Idnani major step: makes row `i` active, dropping
    /// blocking rows on the way.
    fn add_inequality(&mut self, p: &QpProblem<N, M>, i: usize) -> Result<(), QpStatus> {
        self.u_p = 0.0;
        loop {
            if self.iterations >= self.settings.max_iterations {
                return Err(QpStatus::MaxIterations);
            }
            self.iterations += 1;
            let s = p.residual(i, &self.x);
            let t2 = self.directions(&p.rows[i]).map_or(f64::INFINITY, |d2| -s / d2);
            let (t1, blocking) = self.dual_step_limit();
            if t1.is_nan() || t2.is_nan() {
                return Err(QpStatus::NumericalError);
            }
            let t = t1.min(t2);
            if t == f64::INFINITY {
                return Err(QpStatus::Infeasible);
            }
            if t2 <= t1 {
                self.full_step(t);
                self.push(i, self.u_p);
                return Ok(());
            }
            self.dual_step(t, t2.is_finite());
            self.remove(blocking);
        }
    }

    /// Computes `d = Jᵀ n`, the primal direction `z`, the dual direction
    /// `rv`, and returns `‖d₂‖² = zᵀn`, or `None` if `n` depends on the active set.
    fn directions(&mut self, n: &[f64; N]) -> Option<f64> {
        let q = self.q;
        for k in 0..N {
            self.d[k] = dot(&self.j[k], n);
        }
        self.z = [0.0; N];
        for k in q..N {
            axpy(self.d[k], &self.j[k], &mut self.z);
        }
        for k in (0..q).rev() {
            let tail: f64 = (k + 1..q).map(|c| self.r[c][k] * self.rv[c]).sum();
            self.rv[k] = (self.d[k] - tail) / self.r[k][k];
        }
        let d2: f64 = self.d[q..].iter().map(|v| v * v).sum();
        let dn = d2 + self.d[..q].iter().map(|v| v * v).sum::<f64>();
        let tol = self.settings.dependency_tol;
        (d2 > tol * tol * dn).then_some(d2)
    }

    /// Largest dual step before an active inequality multiplier hits zero,
    /// with the position of that row.
    fn dual_step_limit(&self) -> (f64, usize) {
        let rv = &self.rv[..self.q];
        let rmax = rv.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        let thresh = 1e3 * f64::EPSILON * rmax;
        let mut best = (f64::INFINITY, 0);
        let u = &self.u[..self.q];
        for (k, (&r, &uk)) in rv.iter().zip(u).enumerate().skip(self.q_eq) {
            if r > thresh && uk / r < best.0 {
                best = (uk / r, k);
            }
        }
        best
    }

    /// `x += t z`, then the dual update.
    fn full_step(&mut self, t: f64) {
        axpy(t, &self.z, &mut self.x);
        self.dual_step(t, false);
    }

    /// `u ← u − t rv`, `u_p ← u_p + t`; with `primal` also `x += t z`.
    fn dual_step(&mut self, t: f64, primal: bool) {
        if primal {
            axpy(t, &self.z, &mut self.x);
        }
        for k in 0..self.q {
            self.u[k] -= t * self.rv[k];
        }
        self.u_p += t;
    }

    /// Appends row `i` (whose `d = Jᵀ aᵢ` is current) to the active set.
    fn push(&mut self, i: usize, multiplier: f64) {
        let q = self.q;
        for jj in (q + 1..N).rev() {
            if let Some((c, s)) = givens(&mut self.d, jj - 1) {
                rotate_pair(&mut self.j, jj - 1, c, s);
            }
        }
        self.r[q] = [0.0; N];
        self.r[q][..=q].copy_from_slice(&self.d[..=q]);
        self.act[q] = i;
        self.u[q] = multiplier;
        self.active[i] = true;
        self.q = q + 1;
    }

    /// Removes the active row at position `pos` and restores `R` to triangular form.
    fn remove(&mut self, pos: usize) {
        self.active[self.act[pos]] = false;
        let q = self.q - 1;
        for i in pos..q {
            self.act[i] = self.act[i + 1];
            self.u[i] = self.u[i + 1];
            self.r[i] = self.r[i + 1];
        }
        self.r[q] = [0.0; N];
        self.q = q;
        for jj in pos..q {
            if let Some((c, s)) = givens(&mut self.r[jj], jj) {
                for k in jj + 1..q {
                    rotate(&mut self.r[k], jj, c, s);
                }
                rotate_pair(&mut self.j, jj, c, s);
            }
        }
    }

    /// Stores multipliers and the warm-start set; checks the result is finite.
    fn finish(&mut self) -> QpStatus {
        let (q, q_eq) = (self.q, self.q_eq);
        if !self.x.iter().chain(&self.u[..q]).all(|v| v.is_finite()) {
            return QpStatus::NumericalError;
        }
        self.lambda = [0.0; M];
        for k in 0..q {
            self.lambda[self.act[k]] = self.u[k];
        }
        self.n_warm = q - q_eq;
        self.warm[..q - q_eq].copy_from_slice(&self.act[q_eq..q]);
        QpStatus::Solved
    }

    fn tol(&self, b: f64) -> f64 {
        self.settings.feasibility_tol * (1.0 + b.abs())
    }
}

impl<const N: usize, const M: usize> QpSolver<N, M> for DenseQp<N, M> {
    fn solve(&mut self, problem: &QpProblem<N, M>, x: &mut [f64; N]) -> QpInfo {
        let info = self.run(problem);
        if info.status == QpStatus::Solved {
            *x = self.x;
        } else {
            self.n_warm = 0;
        }
        info
    }

    fn multipliers(&self) -> &[f64; M] {
        &self.lambda
    }

    fn name(&self) -> &'static str {
        "dense-goldfarb-idnani"
    }
}

/// `y += a x`.
#[inline]
fn axpy(a: f64, x: &[f64], y: &mut [f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += a * xi;
    }
}

/// Reflection zeroing `v[k + 1]` into `v[k]`; returns `(c, s)` with `c >= 0`,
/// or `None` when `v[k + 1]` is already zero.
fn givens(v: &mut [f64], k: usize) -> Option<(f64, f64)> {
    let (a, b) = (v[k], v[k + 1]);
    if b == 0.0 {
        return None;
    }
    let h = a.hypot(b);
    let (c, s) = if a < 0.0 { (-a / h, -b / h) } else { (a / h, b / h) };
    v[k] = if a < 0.0 { -h } else { h };
    v[k + 1] = 0.0;
    Some((c, s))
}

/// Applies the reflection `[[c, s], [s, −c]]` to entries `k, k + 1` of `v`.
#[inline]
fn rotate(v: &mut [f64], k: usize, c: f64, s: f64) {
    let (a, b) = (v[k], v[k + 1]);
    v[k] = c * a + s * b;
    v[k + 1] = s * a - c * b;
}

/// Applies the reflection to columns `k, k + 1` of a column-stored matrix.
#[inline]
fn rotate_pair<const N: usize>(cols: &mut [[f64; N]; N], k: usize, c: f64, s: f64) {
    let (left, right) = cols.split_at_mut(k + 1);
    for (a, b) in left[k].iter_mut().zip(right[0].iter_mut()) {
        let (ai, bi) = (*a, *b);
        *a = c * ai + s * bi;
        *b = s * ai - c * bi;
    }
}
