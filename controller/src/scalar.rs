//! The scalar the step computes with.
//!
//! Every block of the step is generic over [`Real`], so the same source runs on `f32` (the
//! default, with the Cortex-M4F's FPU) and on a fixed-point number ([`Fixed`], behind the
//! `fixed` feature) without rewriting. The trait asks only for what fixed point can do
//! exactly: the four operations, comparisons, `sqrt` and `abs`. No trigonometry, no `exp`.

use core::fmt::{self, Debug, Display};
use core::ops::{Add, Div, Mul, Neg, Sub};

/// A NaN or an infinity met where a checked conversion needs a finite number.
///
/// ```
/// use controller::scalar::NotFinite;
/// assert_eq!(NotFinite.to_string(), "not a finite number (NaN or infinite)");
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct NotFinite;

impl Display for NotFinite {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("not a finite number (NaN or infinite)")
    }
}

impl core::error::Error for NotFinite {}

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
    /// Converts from `f32`, saturating at the type's range; total, never panics.
    ///
    /// A type without NaN maps NaN to zero, so after this conversion [`Real::is_finite`] can
    /// no longer see that the value was not a number. Inputs from `f32` data enter the step
    /// through [`crate::io::CheckedInputs`], which records that before converting.
    fn from_f32(v: f32) -> Self;
    /// Converts to `f32`.
    fn to_f32(self) -> f32;
    /// Square root; `0` for negative input.
    fn sqrt(self) -> Self;
    /// Absolute value.
    fn abs(self) -> Self;
    /// `false` for NaN and infinities; always `true` for fixed point, which has neither (a
    /// non-finite `f32` has to be caught before conversion: see [`Real::from_f32`]).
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
    use super::{NotFinite, Real};
    use core::ops::{Add, Div, Mul, Neg, Sub};
    use fixed::types::I32F32;

    /// Q32.32 fixed point with saturating arithmetic: range ±2³¹, resolution 2⁻³².
    ///
    /// There is no NaN and no infinity. [`Real::from_f32`] is total (NaN becomes zero, ±∞ and
    /// out-of-range values saturate) and so forgets that an input was not a number;
    /// [`Fixed::try_from_f32`] (or `Fixed::try_from`) refuses NaN and ±∞ instead.
    ///
    /// ```
    /// use controller::scalar::{Fixed, NotFinite, Real};
    /// let x = Fixed::from_f32(2.25);
    /// assert_eq!(x.sqrt().to_f32(), 1.5);
    /// // Division by zero saturates instead of panicking.
    /// assert!((Fixed::from_f32(1.0) / Fixed::zero()).to_f32() > 1.0e9);
    /// // NaN converts to zero, or is refused by the checked conversion.
    /// assert_eq!(Fixed::from_f32(f32::NAN), Fixed::zero());
    /// assert_eq!(Fixed::try_from_f32(f32::NAN), Err(NotFinite));
    /// ```
    #[derive(Clone, Copy, Debug, Default, PartialEq, PartialOrd)]
    pub struct Fixed(pub I32F32);

    impl Fixed {
        /// The largest value, where positive overflow and `+∞` saturate.
        pub const MAX: Fixed = Fixed(I32F32::MAX);
        /// The smallest value, where negative overflow and `−∞` saturate.
        pub const MIN: Fixed = Fixed(I32F32::MIN);

        /// The nearest value to a finite `v` (saturating beyond ±2³¹), or [`NotFinite`] for
        /// NaN and ±∞.
        ///
        /// ```
        /// use controller::scalar::{Fixed, NotFinite, Real};
        /// assert_eq!(Fixed::try_from_f32(0.5).map(Real::to_f32), Ok(0.5));
        /// assert_eq!(Fixed::try_from_f32(f32::MAX), Ok(Fixed::MAX));
        /// assert_eq!(Fixed::try_from_f32(f32::NEG_INFINITY), Err(NotFinite));
        /// ```
        pub fn try_from_f32(v: f32) -> Result<Self, NotFinite> {
            if !v.is_finite() {
                return Err(NotFinite);
            }
            // Not `saturating_from_num`: it keeps a panic path for NaN even behind the check
            // above, and the ECU image must link without any (ci/panic_never.sh).
            Ok(Fixed(I32F32::checked_from_num(v).unwrap_or(if v < 0.0 {
                I32F32::MIN
            } else {
                I32F32::MAX
            })))
        }
    }

    impl TryFrom<f32> for Fixed {
        type Error = NotFinite;
        #[inline]
        fn try_from(v: f32) -> Result<Self, NotFinite> {
            Fixed::try_from_f32(v)
        }
    }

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
            match Fixed::try_from_f32(v) {
                Ok(x) => x,
                // `saturating_from_num` panics on NaN: give every non-finite input a value.
                Err(NotFinite) if v > 0.0 => Fixed::MAX,
                Err(NotFinite) if v < 0.0 => Fixed::MIN,
                Err(NotFinite) => Fixed(I32F32::ZERO),
            }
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
        assert_eq!(Real::min(2.0_f32, 1.0), 1.0);
        assert_eq!(Real::max(2.0_f32, 1.0), 2.0);
        assert_eq!(Real::min(-3.0_f32, -3.0), -3.0);
    }

    #[test]
    fn f32_is_its_own_scalar() {
        assert_eq!(<f32 as Real>::from_f32(2.5), 2.5);
        assert_eq!(Real::to_f32(-2.5_f32), -2.5);
        assert_eq!(Real::abs(-2.5_f32), 2.5);
        assert_eq!(Real::abs(2.5_f32), 2.5);
        assert_eq!(<f32 as Real>::zero(), 0.0);
        assert!(Real::is_finite(1.0e30_f32));
        for v in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
            assert!(!Real::is_finite(v));
        }
    }

    #[cfg(feature = "fixed")]
    #[test]
    fn fixed_division_by_zero_saturates_with_the_sign_of_the_quotient() {
        let f = Fixed::from_f32;
        assert_eq!(f(1.0) / Fixed::zero(), Fixed::MAX);
        assert_eq!(f(-1.0) / Fixed::zero(), Fixed::MIN);
        // Zero over zero has no sign: it takes the positive end.
        assert_eq!(Fixed::zero() / Fixed::zero(), Fixed::MAX);
        // The one overflowing quotient: −2³¹ / −1.
        assert_eq!(Fixed::MIN / f(-1.0), Fixed::MAX);
        assert_eq!(Fixed::MIN / f(1.0), Fixed::MIN);
        assert_eq!((f(3.0) / f(-2.0)).to_f32(), -1.5);
    }

    #[cfg(feature = "fixed")]
    #[test]
    fn fixed_arithmetic_is_exact_in_range() {
        let f = Fixed::from_f32;
        assert_eq!((f(1.5) + f(2.25)).to_f32(), 3.75);
        assert_eq!((f(1.5) - f(2.25)).to_f32(), -0.75);
        assert_eq!((f(1.5) * f(-2.0)).to_f32(), -3.0);
        assert_eq!((-f(1.5)).to_f32(), -1.5);
        assert_eq!(f(-1.5).abs().to_f32(), 1.5);
        assert_eq!(f(2.25).sqrt().to_f32(), 1.5);
        assert_eq!(Real::min(f(1.0), f(2.0)), f(1.0));
        assert_eq!(Real::max(f(2.0), f(1.0)), f(2.0));
        assert!(Fixed::MAX.is_finite() && Fixed::MIN.is_finite());
        assert_eq!((-Fixed::MIN), Fixed::MAX);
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

    #[cfg(feature = "fixed")]
    #[test]
    fn fixed_conversion_is_total_and_the_checked_one_refuses_non_finite() {
        use fixed::types::I32F32;
        // NaN (of either sign) becomes zero, infinities saturate; none of them panics.
        assert_eq!(Fixed::from_f32(f32::NAN), Fixed::zero());
        assert_eq!(Fixed::from_f32(-f32::NAN), Fixed::zero());
        assert_eq!(Fixed::from_f32(f32::INFINITY), Fixed::MAX);
        assert_eq!(Fixed::from_f32(f32::NEG_INFINITY), Fixed::MIN);
        for v in [f32::NAN, -f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
            assert_eq!(Fixed::try_from_f32(v), Err(NotFinite), "{v}");
            assert_eq!(Fixed::try_from(v), Err(NotFinite), "{v}");
        }
        // Finite values beyond the range saturate and are accepted.
        assert_eq!(Fixed::from_f32(f32::MAX), Fixed::MAX);
        assert_eq!(Fixed::from_f32(f32::MIN), Fixed::MIN);
        assert_eq!(Fixed::try_from_f32(f32::MAX), Ok(Fixed::MAX));
        assert_eq!(Fixed::try_from_f32(-f32::MAX), Ok(Fixed::MIN));
        assert_eq!(Fixed::MAX.0, I32F32::MAX);
        assert_eq!(Fixed::MIN.0, I32F32::MIN);
        // Subnormals are finite and below the resolution: they round to zero.
        let tiny = f32::from_bits(1);
        assert!(tiny.is_subnormal() && (-tiny).is_subnormal());
        for v in [tiny, -tiny, f32::MIN_POSITIVE / 2.0] {
            assert_eq!(Fixed::try_from_f32(v), Ok(Fixed::zero()), "{v:e}");
            assert_eq!(Fixed::from_f32(v), Fixed::zero(), "{v:e}");
        }
        // In range, both conversions agree to the resolution.
        for v in [0.0_f32, -0.0, 1.0, -2.5, 0.12, 1.0e9, -1.0e9] {
            let x = Fixed::try_from_f32(v).unwrap();
            assert_eq!(x, Fixed::from_f32(v));
            assert!((x.to_f32() - v).abs() <= v.abs() * 1.0e-7, "{v}");
        }
    }

    #[test]
    fn not_finite_is_an_error_with_a_message() {
        let e: &dyn core::error::Error = &NotFinite;
        assert_eq!(e.to_string(), "not a finite number (NaN or infinite)");
        assert!(e.source().is_none());
    }
}
