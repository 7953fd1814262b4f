//! Forward-mode automatic differentiation: dual numbers with a fixed-size gradient.
//!
//! A [`Dual<N>`] is a value together with its derivatives with respect to N independent
//! inputs (one *lane* each): a = v + Σ_k g_k·ε_k with ε_k ε_l = 0. Arithmetic on duals is
//! the chain rule,
//!
//! ```text
//! (a·b).g = a.v·b.g + b.v·a.g,   (a/b).g = (a.g − (a/b).v·b.g)/b.v,   f(a).g = f'(a.v)·a.g,
//! ```
//!
//! so running code written over [`Real`] with duals seeded by unit gradients yields its
//! Jacobian exactly (to rounding), with no step size to choose. Gradients wider than one
//! register are plain arrays; the lane loops are simple enough for the compiler to
//! vectorise. Where a computation has more inputs than lanes, run it once per chunk of
//! inputs (the value part is the same every time).
//!
//! Comparisons and branches look at the value only: a branch taken by the value is
//! differentiated as it stands, which is the one-sided derivative at a switch.
//!
//! Not for: reverse mode, higher derivatives, or anything allocating.

use std::fmt::Debug;
use std::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

/// A scalar the generic kernels can run on: `f64` itself, or a [`Dual`].
///
/// Everything an interpolant fit and its evaluation need: field arithmetic, mixed
/// arithmetic with `f64` constants, and access to the value for comparisons and checks.
pub trait Real:
    Copy
    + Debug
    + PartialEq
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
    + AddAssign
    + SubAssign
{
    /// A constant (zero derivatives).
    fn constant(value: f64) -> Self;
    /// The value, without derivatives.
    fn value(self) -> f64;
    /// Whether the value and every derivative are finite.
    fn is_finite(self) -> bool;
}

impl Real for f64 {
    #[inline]
    fn constant(value: f64) -> Self {
        value
    }
    #[inline]
    fn value(self) -> f64 {
        self
    }
    #[inline]
    fn is_finite(self) -> bool {
        f64::is_finite(self)
    }
}

/// A value and its derivatives with respect to `N` inputs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dual<const N: usize> {
    /// The value.
    pub value: f64,
    /// ∂value/∂input_k, k = 0 … N − 1.
    pub grad: [f64; N],
}

impl<const N: usize> Dual<N> {
    /// A constant: every derivative zero.
    #[inline]
    pub const fn constant(value: f64) -> Self {
        Self {
            value,
            grad: [0.0; N],
        }
    }

    /// Input number `lane` with the given value: derivative 1 in its lane, 0 elsewhere
    /// (a constant when `lane ≥ N`).
    #[inline]
    pub fn variable(value: f64, lane: usize) -> Self {
        let mut grad = [0.0; N];
        if let Some(g) = grad.get_mut(lane) {
            *g = 1.0;
        }
        Self { value, grad }
    }

    /// f(self) for a function whose value `f` and derivative `df` at `self.value` the
    /// caller has computed: the chain rule, grad = df·self.grad.
    #[inline]
    pub fn chain(self, f: f64, df: f64) -> Self {
        Self {
            value: f,
            grad: self.grad.map(|g| df * g),
        }
    }

    /// Σ_k grad_k² — with unit-variance independent inputs, the variance of the
    /// linearised value.
    #[inline]
    pub fn grad_norm_squared(&self) -> f64 {
        self.grad.iter().map(|g| g * g).sum()
    }
}

impl<const N: usize> Real for Dual<N> {
    #[inline]
    fn constant(value: f64) -> Self {
        Dual::constant(value)
    }
    #[inline]
    fn value(self) -> f64 {
        self.value
    }
    #[inline]
    fn is_finite(self) -> bool {
        self.value.is_finite() && self.grad.iter().all(|g| g.is_finite())
    }
}

impl<const N: usize> From<f64> for Dual<N> {
    #[inline]
    fn from(value: f64) -> Self {
        Dual::constant(value)
    }
}

impl<const N: usize> Add for Dual<N> {
    type Output = Self;
    #[inline]
    fn add(mut self, b: Self) -> Self {
        self += b;
        self
    }
}

impl<const N: usize> AddAssign for Dual<N> {
    #[inline]
    fn add_assign(&mut self, b: Self) {
        self.value += b.value;
        for (g, h) in self.grad.iter_mut().zip(&b.grad) {
            *g += h;
        }
    }
}

impl<const N: usize> Sub for Dual<N> {
    type Output = Self;
    #[inline]
    fn sub(mut self, b: Self) -> Self {
        self -= b;
        self
    }
}

impl<const N: usize> SubAssign for Dual<N> {
    #[inline]
    fn sub_assign(&mut self, b: Self) {
        self.value -= b.value;
        for (g, h) in self.grad.iter_mut().zip(&b.grad) {
            *g -= h;
        }
    }
}

impl<const N: usize> Mul for Dual<N> {
    type Output = Self;
    #[inline]
    #[allow(clippy::suspicious_arithmetic_impl)] // the product rule has a sum
    fn mul(self, b: Self) -> Self {
        Self {
            value: self.value * b.value,
            grad: std::array::from_fn(|k| self.value * b.grad[k] + b.value * self.grad[k]),
        }
    }
}

impl<const N: usize> MulAssign for Dual<N> {
    #[inline]
    fn mul_assign(&mut self, b: Self) {
        *self = *self * b;
    }
}

impl<const N: usize> Div for Dual<N> {
    type Output = Self;
    #[inline]
    fn div(self, b: Self) -> Self {
        let value = self.value / b.value;
        let inv = 1.0 / b.value;
        Self {
            value,
            grad: std::array::from_fn(|k| (self.grad[k] - value * b.grad[k]) * inv),
        }
    }
}

impl<const N: usize> Neg for Dual<N> {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        Self {
            value: -self.value,
            grad: self.grad.map(|g| -g),
        }
    }
}

impl<const N: usize> Add<f64> for Dual<N> {
    type Output = Self;
    #[inline]
    fn add(mut self, b: f64) -> Self {
        self.value += b;
        self
    }
}

impl<const N: usize> Sub<f64> for Dual<N> {
    type Output = Self;
    #[inline]
    fn sub(mut self, b: f64) -> Self {
        self.value -= b;
        self
    }
}

impl<const N: usize> Mul<f64> for Dual<N> {
    type Output = Self;
    #[inline]
    fn mul(self, b: f64) -> Self {
        Self {
            value: self.value * b,
            grad: self.grad.map(|g| g * b),
        }
    }
}

impl<const N: usize> Div<f64> for Dual<N> {
    type Output = Self;
    #[inline]
    fn div(self, b: f64) -> Self {
        // A division, not a multiplication by 1/b, so the value is the f64 result bit
        // for bit.
        Self {
            value: self.value / b,
            grad: self.grad.map(|g| g / b),
        }
    }
}

impl<const N: usize> Mul<Dual<N>> for f64 {
    type Output = Dual<N>;
    #[inline]
    fn mul(self, b: Dual<N>) -> Dual<N> {
        Dual {
            value: self * b.value,
            grad: b.grad.map(|g| self * g),
        }
    }
}

impl<const N: usize> Add<Dual<N>> for f64 {
    type Output = Dual<N>;
    #[inline]
    fn add(self, mut b: Dual<N>) -> Dual<N> {
        b.value += self;
        b
    }
}

impl<const N: usize> Sub<Dual<N>> for f64 {
    type Output = Dual<N>;
    #[inline]
    fn sub(self, b: Dual<N>) -> Dual<N> {
        Dual {
            value: self - b.value,
            grad: b.grad.map(|g| -g),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    type D = Dual<2>;

    /// f(x, y) = (x·y − 3)/(x + y²)·2 + 1 − x, against its hand derivatives.
    #[test]
    fn arithmetic_is_the_chain_rule() {
        let (x, y) = (1.3, -0.7);
        let f = |a: D, b: D| (a * b - 3.0) / (a + b * b) * 2.0 + 1.0 - a;
        let r = f(D::variable(x, 0), D::variable(y, 1));
        let (num, den) = (x * y - 3.0, x + y * y);
        assert_eq!(r.value, num / den * 2.0 + 1.0 - x);
        let dx = 2.0 * (y * den - num) / (den * den) - 1.0;
        let dy = 2.0 * (x * den - num * 2.0 * y) / (den * den);
        assert!((r.grad[0] - dx).abs() < 1e-14, "{} vs {dx}", r.grad[0]);
        assert!((r.grad[1] - dy).abs() < 1e-14, "{} vs {dy}", r.grad[1]);
    }

    #[test]
    fn mixed_operations_and_helpers() {
        let a = D::variable(2.0, 0);
        let b = 3.0 * a + 1.0;
        assert_eq!((b.value, b.grad), (7.0, [3.0, 0.0]));
        let c = 1.0 - a;
        assert_eq!((c.value, c.grad), (-1.0, [-1.0, 0.0]));
        let d = (-a) / 4.0 - 1.0;
        assert_eq!((d.value, d.grad), (-1.5, [-0.25, 0.0]));
        let e = a.chain(a.value.exp(), a.value.exp());
        assert_eq!(e.grad[0], 2.0_f64.exp());
        assert_eq!(D::variable(1.0, 5).grad, [0.0, 0.0]);
        assert_eq!(D::from(4.0), D::constant(4.0));
        assert_eq!((a * a).grad_norm_squared(), 16.0);
        assert!(Real::is_finite(a) && !Real::is_finite(a / 0.0));
    }
}
