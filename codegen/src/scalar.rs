//! The scalar type the rigid-body algorithms are written over.
//!
//! `f64` gives the generic numeric reference; `sym::Expr` (feature `emit`)
//! records an expression graph from which the kernels are generated.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// A real scalar: the arithmetic the algorithms in [`crate::algo`] need.
pub trait Scalar:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self> + Neg<Output = Self>
{
    /// A constant.
    fn from_f64(value: f64) -> Self;
    /// Sine of an angle in radians.
    fn sin(self) -> Self;
    /// Cosine of an angle in radians.
    fn cos(self) -> Self;
    /// Square root.
    fn sqrt(self) -> Self;
    /// Names the value for readers of generated code; a no-op for numbers.
    fn label(self, _name: &str) -> Self {
        self
    }
    /// The constant 0.
    fn zero() -> Self {
        Self::from_f64(0.0)
    }
    /// The constant 1.
    fn one() -> Self {
        Self::from_f64(1.0)
    }
}

impl Scalar for f64 {
    fn from_f64(value: f64) -> Self {
        value
    }
    fn sin(self) -> Self {
        f64::sin(self)
    }
    fn cos(self) -> Self {
        f64::cos(self)
    }
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
}
