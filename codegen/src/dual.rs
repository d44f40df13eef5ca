//! Forward-mode dual numbers over any [`Scalar`]: `value + tangent·ε`, `ε² = 0`.
//!
//! Running an algorithm of [`crate::algo`] on `Dual<S>` with one input's
//! tangent set to 1 gives the algorithm's outputs and their derivatives along
//! that input. On `sym::Expr` the values are the nodes the plain algorithm
//! records (hash-consing shares them between directions) and every tangent
//! that is structurally zero folds away, so a direction costs only the nodes
//! it reaches (a leg joint's derivative never touches the other legs).

use crate::scalar::Scalar;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// `value + tangent·ε`: a scalar and its derivative along one direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dual<S> {
    /// The value.
    pub value: S,
    /// Its derivative along the seeded direction.
    pub tangent: S,
}

impl<S: Scalar> Dual<S> {
    /// A value that does not depend on the seeded direction (tangent 0).
    pub fn constant(value: S) -> Self {
        Dual { value, tangent: S::zero() }
    }
    /// The seeded variable itself (tangent 1).
    pub fn variable(value: S) -> Self {
        Dual { value, tangent: S::one() }
    }
}

impl<S: Scalar> Add for Dual<S> {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Dual { value: self.value + o.value, tangent: self.tangent + o.tangent }
    }
}
impl<S: Scalar> Sub for Dual<S> {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        Dual { value: self.value - o.value, tangent: self.tangent - o.tangent }
    }
}
impl<S: Scalar> Mul for Dual<S> {
    type Output = Self;
    fn mul(self, o: Self) -> Self {
        Dual { value: self.value * o.value, tangent: self.value * o.tangent + self.tangent * o.value }
    }
}
impl<S: Scalar> Div for Dual<S> {
    type Output = Self;
    /// `(a/b)' = (a' − (a/b)·b') / b`.
    fn div(self, o: Self) -> Self {
        let value = self.value / o.value;
        Dual { value, tangent: (self.tangent - value * o.tangent) / o.value }
    }
}
impl<S: Scalar> Neg for Dual<S> {
    type Output = Self;
    fn neg(self) -> Self {
        Dual { value: -self.value, tangent: -self.tangent }
    }
}

impl<S: Scalar> Scalar for Dual<S> {
    fn from_f64(value: f64) -> Self {
        Dual::constant(S::from_f64(value))
    }
    fn sin(self) -> Self {
        Dual { value: self.value.sin(), tangent: self.value.cos() * self.tangent }
    }
    fn cos(self) -> Self {
        Dual { value: self.value.cos(), tangent: -(self.value.sin() * self.tangent) }
    }
    fn sqrt(self) -> Self {
        let value = self.value.sqrt();
        Dual { value, tangent: self.tangent / (value + value) }
    }
    /// Labels the value (the node the plain algorithm records); tangents stay unnamed.
    fn label(self, name: &str) -> Self {
        Dual { value: self.value.label(name), tangent: self.tangent }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    type Function = fn(Dual<f64>) -> Dual<f64>;

    /// Each operation's tangent against a central difference of its value.
    #[test]
    fn tangents_are_derivatives() {
        let fs: [(&str, Function); 6] = [
            ("product", |x| x * x * Dual::constant(3.0)),
            ("quotient", |x| Dual::constant(2.0) / (x + Dual::constant(0.5))),
            ("difference", |x| Dual::constant(1.0) - x * Dual::constant(4.0)),
            ("sin, cos", |x| x.sin() * x.cos()),
            ("sqrt", |x| (x * x + Dual::constant(1.0)).sqrt()),
            ("negation", |x| -(x / x.cos())),
        ];
        for (name, f) in fs {
            for x in [-1.3, -0.2, 0.4, 1.1] {
                let h = 1e-6;
                let fd = (f(Dual::constant(x + h)).value - f(Dual::constant(x - h)).value) / (2.0 * h);
                let d = f(Dual::variable(x)).tangent;
                assert!((d - fd).abs() < 1e-8 * (1.0 + fd.abs()), "{name} at {x}: {d} vs {fd}");
            }
        }
    }
}
