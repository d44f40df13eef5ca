//! Small, dense, fixed-size convex quadratic programs for the push-recovery
//! controller, solved every control tick.
//!
//! The problem form is
//!
//! ```text
//!     minimise    ½ xᵀ H x + fᵀ x
//!     subject to  aᵢᵀ x  = bᵢ   for the first `n_eq` rows
//!                 aᵢᵀ x ≥ bᵢ   for the remaining rows
//! ```
//!
//! with `H` symmetric positive definite. Sizes are compile-time capacities:
//! `N` variables and `M` constraint rows (equalities included); the number of
//! equality rows is the runtime field [`QpProblem::n_eq`]. An inequality row
//! whose bound is `-∞` is ignored, so one problem type can carry a varying
//! number of active rows.
//!
//! Data are plain row-major arrays (`[[f64; N]; M]`), which keeps the crate
//! free of linear-algebra dependencies and makes the memory layout obvious.
//!
//! Two backends implement [`QpSolver`]:
//!
//! * [`DenseQp`]: Goldfarb–Idnani dual active-set method, allocation-free,
//!   optionally warm-started from the previous active set. This is the one to
//!   run in the control loop.
//! * [`ClarabelQp`]: a wrapper around the Clarabel interior-point solver,
//!   set up once with a dense pattern and updated in place; a reference and
//!   fallback. After setup one solve makes one heap allocation (about 400
//!   bytes, measured by `tests/alloc.rs`) and costs roughly 40× a `DenseQp`
//!   solve on the 6×48 problem.
//!
//! ```
//! use pushrec_qp::{DenseQp, QpProblem, QpSolver, QpStatus};
//!
//! // minimise ½(x² + y²) + x  subject to  x + 2y ≥ 1
//! let mut p = QpProblem::<2, 1>::zeroed();
//! p.hessian = [[1.0, 0.0], [0.0, 1.0]];
//! p.linear = [1.0, 0.0];
//! p.rows = [[1.0, 2.0]];
//! p.bounds = [1.0];
//! let mut solver = DenseQp::<2, 1>::default();
//! let mut x = [0.0; 2];
//! let info = solver.solve(&p, &mut x);
//! assert_eq!(info.status, QpStatus::Solved);
//! assert!((x[0] + 0.6).abs() < 1e-12 && (x[1] - 0.8).abs() < 1e-12);
//! ```

#![warn(missing_docs)]

#[cfg(feature = "clarabel")]
mod clarabel_qp;
mod dense;
mod problem;

#[cfg(feature = "clarabel")]
pub use clarabel_qp::{ClarabelQp, ClarabelQpSettings};
pub use dense::{DenseQp, DenseQpSettings};
pub use problem::{QpInfo, QpProblem, QpSolver, QpStatus};
