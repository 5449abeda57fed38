//! Time as the caller passes it in: the step never reads a clock.

use serde::{Deserialize, Serialize};

/// A point in time, in microseconds since an arbitrary epoch shared by all inputs.
///
/// ```
/// use controller::time::Instant;
/// let t = Instant::from_millis(10);
/// assert_eq!(t.micros(), 10_000);
/// assert_eq!(Instant::from_micros(12_500).seconds_since(t), 0.0025);
/// ```
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize,
)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Instant(i64);

impl Instant {
    /// From microseconds.
    #[inline]
    pub const fn from_micros(us: i64) -> Self {
        Instant(us)
    }

    /// From milliseconds (saturating).
    #[inline]
    pub const fn from_millis(ms: i64) -> Self {
        Instant(ms.saturating_mul(1000))
    }

    /// Microseconds since the epoch.
    #[inline]
    pub const fn micros(self) -> i64 {
        self.0
    }

    /// `self − earlier` in seconds (negative when `earlier` is later).
    #[inline]
    pub fn seconds_since(self, earlier: Instant) -> f32 {
        self.0.saturating_sub(earlier.0) as f32 * 1.0e-6
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn conversions_and_differences() {
        assert_eq!(Instant::from_micros(-7).micros(), -7);
        assert_eq!(Instant::from_millis(3).micros(), 3_000);
        assert_eq!(Instant::from_millis(i64::MAX).micros(), i64::MAX);
        assert_eq!(Instant::from_millis(i64::MIN).micros(), i64::MIN);
        let t = Instant::from_millis(10);
        assert_eq!(Instant::from_micros(12_500).seconds_since(t), 0.0025);
        assert_eq!(t.seconds_since(Instant::from_micros(12_500)), -0.0025);
        assert_eq!(
            Instant::from_micros(i64::MAX).seconds_since(Instant::from_micros(-1)),
            i64::MAX as f32 * 1.0e-6
        );
    }
}
