//! The scalar the step computes with.
//!
//! Every block of the step is generic over [`Real`], so the same source runs on `f32` (the
//! default, with the Cortex-M4F's FPU) and on a fixed-point number ([`Fixed`], behind the
//! `fixed` feature) without rewriting. The trait asks only for what fixed point can do
//! exactly: the four operations, comparisons, `sqrt` and `abs`. No trigonometry, no `exp`.
//!
//! How large every intermediate of the step can get for the inputs the controller accepts,
//! and why Q32.32 neither overflows nor loses the resolution the decision needs (and why a
//! 32-bit format would not do as the step is written), is [`crate::range`]. With the host-only
//! feature `saturation-count`, every saturation of `Fixed` is counted (`saturation`).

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
            match I32F32::checked_from_num(v) {
                Some(x) => Ok(Fixed(x)),
                None => {
                    #[cfg(feature = "saturation-count")]
                    super::saturation::note(super::saturation::Op::FromF32);
                    Ok(if v < 0.0 { Fixed::MIN } else { Fixed::MAX })
                }
            }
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
            #[cfg(feature = "saturation-count")]
            if self.0.checked_add(rhs.0).is_none() {
                super::saturation::note(super::saturation::Op::Add);
            }
            Fixed(self.0.saturating_add(rhs.0))
        }
    }
    impl Sub for Fixed {
        type Output = Self;
        #[inline]
        fn sub(self, rhs: Self) -> Self {
            #[cfg(feature = "saturation-count")]
            if self.0.checked_sub(rhs.0).is_none() {
                super::saturation::note(super::saturation::Op::Sub);
            }
            Fixed(self.0.saturating_sub(rhs.0))
        }
    }
    impl Mul for Fixed {
        type Output = Self;
        #[inline]
        fn mul(self, rhs: Self) -> Self {
            #[cfg(feature = "saturation-count")]
            if self.0.checked_mul(rhs.0).is_none() {
                super::saturation::note(super::saturation::Op::Mul);
            }
            Fixed(self.0.saturating_mul(rhs.0))
        }
    }
    impl Div for Fixed {
        type Output = Self;
        #[inline]
        fn div(self, rhs: Self) -> Self {
            match self.0.checked_div(rhs.0) {
                Some(q) => Fixed(q),
                None => {
                    #[cfg(feature = "saturation-count")]
                    super::saturation::note(super::saturation::Op::Div);
                    if (self.0 < 0) != (rhs.0 < 0) {
                        Fixed(I32F32::MIN)
                    } else {
                        Fixed(I32F32::MAX)
                    }
                }
            }
        }
    }
    impl Neg for Fixed {
        type Output = Self;
        #[inline]
        fn neg(self) -> Self {
            #[cfg(feature = "saturation-count")]
            if self.0.checked_neg().is_none() {
                super::saturation::note(super::saturation::Op::Neg);
            }
            Fixed(self.0.saturating_neg())
        }
    }

    impl Real for Fixed {
        #[inline]
        fn from_f32(v: f32) -> Self {
            match Fixed::try_from_f32(v) {
                Ok(x) => x,
                // `saturating_from_num` panics on NaN: give every non-finite input a value.
                // ±∞ saturates (and is counted as such); NaN is not a saturation.
                Err(NotFinite) if v > 0.0 => {
                    #[cfg(feature = "saturation-count")]
                    super::saturation::note(super::saturation::Op::FromF32);
                    Fixed::MAX
                }
                Err(NotFinite) if v < 0.0 => {
                    #[cfg(feature = "saturation-count")]
                    super::saturation::note(super::saturation::Op::FromF32);
                    Fixed::MIN
                }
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
            #[cfg(feature = "saturation-count")]
            if self.0.checked_abs().is_none() {
                super::saturation::note(super::saturation::Op::Abs);
            }
            Fixed(self.0.saturating_abs())
        }
        #[inline]
        fn is_finite(self) -> bool {
            true
        }
    }
}

/// Saturations of [`Fixed`] arithmetic, counted per thread: the host-only feature
/// `saturation-count` (it needs `std` for the thread-local counters, so it is for the SIL and
/// tests, never for a firmware image; [`Fixed`] computes exactly the same values with it).
///
/// Every operation that saturates is counted by kind: an add, subtract, multiply, divide
/// (overflowing quotient or division by zero), negation or absolute value beyond ±2³¹, and a
/// conversion from `f32` beyond ±2³¹ or of ±∞ (NaN maps to zero and is not a saturation). The
/// counters are per thread so that a case run on one thread reads its own count, whatever
/// runs beside it; [`take`](saturation::take) reads and clears them.
///
/// ```
/// use controller::scalar::{saturation, Fixed, Real};
/// saturation::take();
/// let big = Fixed::from_f32(2.0e9);
/// let _ = big + big;
/// let _ = big * Fixed::from_f32(0.5);
/// let s = saturation::take();
/// assert_eq!((s.add, s.mul, s.total()), (1, 0, 1));
/// assert_eq!(saturation::get().total(), 0, "take clears");
/// ```
#[cfg(feature = "saturation-count")]
pub mod saturation {
    extern crate std;
    use core::cell::Cell;
    use core::ops::Add;

    /// Saturations by the kind of operation.
    #[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
    pub struct Saturations {
        /// Additions.
        pub add: u64,
        /// Subtractions.
        pub sub: u64,
        /// Multiplications.
        pub mul: u64,
        /// Divisions (overflowing quotient or division by zero).
        pub div: u64,
        /// Negations (of −2³¹).
        pub neg: u64,
        /// Absolute values (of −2³¹).
        pub abs: u64,
        /// Conversions from `f32` beyond ±2³¹ or of ±∞.
        pub from_f32: u64,
    }

    impl Saturations {
        /// No saturation.
        pub const ZERO: Saturations = Saturations {
            add: 0,
            sub: 0,
            mul: 0,
            div: 0,
            neg: 0,
            abs: 0,
            from_f32: 0,
        };

        /// All kinds together.
        pub fn total(&self) -> u64 {
            self.add
                .saturating_add(self.sub)
                .saturating_add(self.mul)
                .saturating_add(self.div)
                .saturating_add(self.neg)
                .saturating_add(self.abs)
                .saturating_add(self.from_f32)
        }
    }

    impl Add for Saturations {
        type Output = Saturations;
        fn add(self, o: Saturations) -> Saturations {
            Saturations {
                add: self.add.saturating_add(o.add),
                sub: self.sub.saturating_add(o.sub),
                mul: self.mul.saturating_add(o.mul),
                div: self.div.saturating_add(o.div),
                neg: self.neg.saturating_add(o.neg),
                abs: self.abs.saturating_add(o.abs),
                from_f32: self.from_f32.saturating_add(o.from_f32),
            }
        }
    }

    /// The kind of a saturating operation.
    #[derive(Clone, Copy, Debug)]
    pub(crate) enum Op {
        Add,
        Sub,
        Mul,
        Div,
        Neg,
        Abs,
        FromF32,
    }

    std::thread_local! {
        static COUNTS: Cell<Saturations> = const { Cell::new(Saturations::ZERO) };
    }

    /// Counts one saturation on this thread.
    pub(crate) fn note(op: Op) {
        // `try_with` fails only while the thread is being torn down: nothing to count then.
        let _ = COUNTS.try_with(|c| {
            let mut s = c.get();
            let n = match op {
                Op::Add => &mut s.add,
                Op::Sub => &mut s.sub,
                Op::Mul => &mut s.mul,
                Op::Div => &mut s.div,
                Op::Neg => &mut s.neg,
                Op::Abs => &mut s.abs,
                Op::FromF32 => &mut s.from_f32,
            };
            *n = n.saturating_add(1);
            c.set(s);
        });
    }

    /// This thread's saturations since the last [`take`].
    pub fn get() -> Saturations {
        COUNTS.try_with(Cell::get).unwrap_or_default()
    }

    /// This thread's saturations since the last [`take`], and the counters cleared.
    pub fn take() -> Saturations {
        COUNTS
            .try_with(|c| c.replace(Saturations::ZERO))
            .unwrap_or_default()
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

    #[cfg(feature = "saturation-count")]
    #[test]
    fn every_kind_of_saturation_is_counted_and_values_do_not_change() {
        use super::saturation::{take, Saturations};
        let f = Fixed::from_f32;
        take();
        // In range: nothing counted.
        let _ = f(3.0) + f(4.0) - f(1.0) * f(2.0) / f(0.5);
        let _ = (-f(1.0)).abs();
        let _ = f(2.0e9);
        assert_eq!(take(), Saturations::ZERO);
        assert_eq!(f(2.0e9) + f(2.0e9), Fixed::MAX);
        assert_eq!(f(-2.0e9) - f(2.0e9), Fixed::MIN);
        assert_eq!(f(1.0e5) * f(1.0e5), Fixed::MAX);
        assert_eq!(f(1.0) / Fixed::zero(), Fixed::MAX);
        assert_eq!(f(1.0e9) / f(1.0e-3), Fixed::MAX);
        assert_eq!(-Fixed::MIN, Fixed::MAX);
        assert_eq!(Fixed::MIN.abs(), Fixed::MAX);
        assert_eq!(f(3.0e9), Fixed::MAX);
        assert_eq!(f(f32::NEG_INFINITY), Fixed::MIN);
        assert_eq!(Fixed::try_from_f32(-3.0e9), Ok(Fixed::MIN));
        // NaN becomes zero: not a saturation; a negative square root is zero by contract.
        assert_eq!(f(f32::NAN), Fixed::zero());
        assert_eq!(f(-1.0).sqrt(), Fixed::zero());
        let s = take();
        assert_eq!(
            s,
            Saturations {
                add: 1,
                sub: 1,
                mul: 1,
                div: 2,
                neg: 1,
                abs: 1,
                from_f32: 3,
            }
        );
        assert_eq!(s.total(), 10);
        assert_eq!((s + s).total(), 20);
        assert_eq!(take(), Saturations::ZERO, "take cleared the counters");
    }

    #[cfg(feature = "saturation-count")]
    #[test]
    fn saturations_are_counted_per_thread() {
        use super::saturation::{get, take};
        take();
        let other = std::thread::spawn(|| {
            let _ = Fixed::MAX + Fixed::MAX;
            take().total()
        });
        assert_eq!(other.join().unwrap(), 1);
        assert_eq!(
            get().total(),
            0,
            "another thread's saturation is not this one's"
        );
    }
}
