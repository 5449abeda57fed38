//! The scalar the step computes with.
//!
//! Every block of the step is generic over [`Real`], so the same source runs on `f32` (the
//! default, with the Cortex-M4F's FPU) and on a fixed-point number ([`Fixed`], behind the
//! `fixed` feature) without rewriting. The trait asks only for what fixed point can do
//! exactly: the four operations, comparisons, `sqrt` and `abs`. No trigonometry, no `exp`.

use core::fmt::Debug;
use core::ops::{Add, Div, Mul, Neg, Sub};

/// A real number as the controller needs it.
///
/// Implementations must not panic: division by zero and overflow saturate.
///
/// ```
/// use controller::scalar::Real;
/// fn hypot<S: Real>(a: S, b: S) -> S {
///     (a * a + b * b).sqrt()
/// }
/// assert_eq!(hypot(3.0_f32, 4.0), 5.0);
/// ```
pub trait Real:
    Copy
    + Default
    + PartialOrd
    + Debug
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// Converts from `f32`, saturating at the type's range.
    fn from_f32(v: f32) -> Self;
    /// Converts to `f32`.
    fn to_f32(self) -> f32;
    /// Square root; `0` for negative input.
    fn sqrt(self) -> Self;
    /// Absolute value.
    fn abs(self) -> Self;
    /// `false` for NaN and infinities; always `true` for fixed point.
    fn is_finite(self) -> bool;

    /// Zero.
    #[inline]
    fn zero() -> Self {
        Self::from_f32(0.0)
    }
    /// The smaller of two values.
    #[inline]
    fn min(self, other: Self) -> Self {
        if other < self {
            other
        } else {
            self
        }
    }
    /// The larger of two values.
    #[inline]
    fn max(self, other: Self) -> Self {
        if other > self {
            other
        } else {
            self
        }
    }
}

impl Real for f32 {
    #[inline]
    fn from_f32(v: f32) -> Self {
        v
    }
    #[inline]
    fn to_f32(self) -> f32 {
        self
    }
    #[inline]
    fn sqrt(self) -> Self {
        if self > 0.0 {
            // Correctly rounded, unlike the fast approximations of no_std math crates.
            libm::sqrtf(self)
        } else {
            0.0
        }
    }
    #[inline]
    fn abs(self) -> Self {
        libm::fabsf(self)
    }
    #[inline]
    fn is_finite(self) -> bool {
        f32::is_finite(self)
    }
}

#[cfg(feature = "fixed")]
pub use fixed_impl::Fixed;

#[cfg(feature = "fixed")]
mod fixed_impl {
    use super::Real;
    use core::ops::{Add, Div, Mul, Neg, Sub};
    use fixed::types::I32F32;

    /// Q32.32 fixed point with saturating arithmetic: range ±2³¹, resolution 2⁻³².
    ///
    /// ```
    /// use controller::scalar::{Fixed, Real};
    /// let x = Fixed::from_f32(2.25);
    /// assert_eq!(x.sqrt().to_f32(), 1.5);
    /// // Division by zero saturates instead of panicking.
    /// assert!((Fixed::from_f32(1.0) / Fixed::zero()).to_f32() > 1.0e9);
    /// ```
    #[derive(Clone, Copy, Debug, Default, PartialEq, PartialOrd)]
    pub struct Fixed(pub I32F32);

    impl Add for Fixed {
        type Output = Self;
        #[inline]
        fn add(self, rhs: Self) -> Self {
            Fixed(self.0.saturating_add(rhs.0))
        }
    }
    impl Sub for Fixed {
        type Output = Self;
        #[inline]
        fn sub(self, rhs: Self) -> Self {
            Fixed(self.0.saturating_sub(rhs.0))
        }
    }
    impl Mul for Fixed {
        type Output = Self;
        #[inline]
        fn mul(self, rhs: Self) -> Self {
            Fixed(self.0.saturating_mul(rhs.0))
        }
    }
    impl Div for Fixed {
        type Output = Self;
        #[inline]
        fn div(self, rhs: Self) -> Self {
            match self.0.checked_div(rhs.0) {
                Some(q) => Fixed(q),
                None if (self.0 < 0) != (rhs.0 < 0) => Fixed(I32F32::MIN),
                None => Fixed(I32F32::MAX),
            }
        }
    }
    impl Neg for Fixed {
        type Output = Self;
        #[inline]
        fn neg(self) -> Self {
            Fixed(self.0.saturating_neg())
        }
    }

    impl Real for Fixed {
        #[inline]
        fn from_f32(v: f32) -> Self {
            Fixed(I32F32::saturating_from_num(v))
        }
        #[inline]
        fn to_f32(self) -> f32 {
            self.0.to_num()
        }
        #[inline]
        fn sqrt(self) -> Self {
            Fixed(self.0.checked_sqrt().unwrap_or(I32F32::ZERO))
        }
        #[inline]
        fn abs(self) -> Self {
            Fixed(self.0.saturating_abs())
        }
        #[inline]
        fn is_finite(self) -> bool {
            true
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn f32_sqrt_of_negative_is_zero() {
        assert_eq!(Real::sqrt(-4.0_f32), 0.0);
        assert_eq!(Real::sqrt(16.0_f32), 4.0);
    }

    #[test]
    fn min_max_follow_ordering() {
        assert_eq!(Real::min(1.0_f32, 2.0), 1.0);
        assert_eq!(Real::max(1.0_f32, 2.0), 2.0);
    }

    #[cfg(feature = "fixed")]
    #[test]
    fn fixed_saturates_instead_of_panicking() {
        let big = Fixed::from_f32(1.0e12);
        assert!(big.to_f32() > 2.0e9);
        assert!((big * big).to_f32() > 2.0e9);
        assert!((-big - big).to_f32() < -2.0e9);
        assert_eq!(Fixed::from_f32(-1.0).sqrt().to_f32(), 0.0);
    }
}
