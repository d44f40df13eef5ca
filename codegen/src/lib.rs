//! # pushrec-codegen
//!
//! The robot model and its rigid-body algorithms, and (feature `emit`) the
//! generator that turns them into straight-line Rust kernels.
//!
//! - [`robot`] is a loaded robot; `load` (feature `load`) reads `robot.toml` +
//!   URDF, folds fixed joints and validates; `init` (feature `load`) writes a
//!   `robot.toml` from a URDF alone.
//! - [`algo`] holds FK, RNEA, CRBA, point Jacobians, `J̇q̇`, the stance map and
//!   the edge-moment rows, forward dynamics, `M⁻¹` and the derivatives of the
//!   dynamics ([`dual`] numbers, and the RNEA's analytic derivatives), written
//!   once over a [`Scalar`].
//! - [`stance`] composes the stance map and edge rows of any stance set.
//! - With `f64` they are the generic reference ([`mod@reference`]); with
//!   `sym::Expr` they record the expression graph that `emit` prints.

#![warn(missing_docs)]

pub mod algo;
pub mod dual;
pub mod error;
#[cfg(feature = "load")]
pub mod geometry;
#[cfg(feature = "load")]
pub mod init;
pub mod kernels;
pub mod linalg;
#[cfg(feature = "load")]
pub mod load;
pub mod model;
pub mod reach;
pub mod reference;
pub mod robot;
pub mod scalar;
pub mod spatial;
pub mod stance;
pub mod trig;
#[cfg(feature = "load")]
pub mod urdf;

#[cfg(feature = "emit")]
pub mod emit;
#[cfg(feature = "emit")]
pub mod lanes;
#[cfg(feature = "emit")]
pub mod sym;

pub use error::RobotError;
pub use kernels::{
    FdDerivativeOutputs, ForwardDynamicsParts, KernelCost, KernelOutputs, Kernels, LegVector, Normals,
    RneaDerivativeOutputs, StanceMapDerivativeOutputs, FLAT_GROUND,
};
pub use robot::Robot;
pub use scalar::Scalar;
