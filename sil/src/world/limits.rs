//! What a case may be: the speeds and impact locations the world accepts, checked once where
//! they enter (the command line, a configuration file) so that nothing later meets a NaN, a
//! standing vehicle that never reaches the crossing, or an impact point off the opponent.

use std::fmt;

/// Largest speed of either vehicle (km/h): the controller's plausibility limit for the ego
/// speed (100 m/s, `controller`'s `MAX_EGO_SPEED`), so that no accepted case feeds the
/// controller an ego state it rejects. The paper's cases use 20–60 km/h (cars) and 5–25 km/h
/// (bicycles).
pub const MAX_KPH: f64 = 360.0;

/// A value outside its allowed range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RangeError {
    /// What the value is (`"ego speed"`).
    pub what: &'static str,
    /// The value.
    pub value: f64,
    /// The allowed range, in words.
    pub allowed: &'static str,
}

impl fmt::Display for RangeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} is not a valid {}: {}",
            self.value, self.what, self.allowed
        )
    }
}

impl std::error::Error for RangeError {}

/// The allowed range of a speed, in words.
pub const SPEED_RANGE: &str = "a speed is a finite number of km/h, 0 < v ≤ 360";

/// The allowed range of an impact location, in words.
pub const IMPACT_RANGE: &str = "an impact location is a finite percentage, 0 ≤ p ≤ 100";

/// `kph` as the speed `what`, if it is one: finite, positive, at most [`MAX_KPH`].
///
/// ```
/// use sil::world::limits::speed_kph;
/// assert_eq!(speed_kph("ego speed", 60.0), Ok(60.0));
/// assert!(speed_kph("ego speed", 0.0).is_err());
/// assert!(speed_kph("ego speed", f64::NAN).is_err());
/// assert_eq!(
///     speed_kph("ego speed", -5.0).unwrap_err().to_string(),
///     "-5 is not a valid ego speed: a speed is a finite number of km/h, 0 < v ≤ 360"
/// );
/// ```
pub fn speed_kph(what: &'static str, kph: f64) -> Result<f64, RangeError> {
    if kph.is_finite() && kph > 0.0 && kph <= MAX_KPH {
        Ok(kph)
    } else {
        Err(RangeError {
            what,
            value: kph,
            allowed: SPEED_RANGE,
        })
    }
}

/// `pct` as an impact location, if it is one: finite, 0–100 % of the opponent's length.
///
/// ```
/// use sil::world::limits::impact_pct;
/// assert_eq!(impact_pct(100.0), Ok(100.0));
/// assert!(impact_pct(100.5).is_err());
/// assert!(impact_pct(f64::INFINITY).is_err());
/// ```
pub fn impact_pct(pct: f64) -> Result<f64, RangeError> {
    if pct.is_finite() && (0.0..=100.0).contains(&pct) {
        Ok(pct)
    } else {
        Err(RangeError {
            what: "impact location",
            value: pct,
            allowed: IMPACT_RANGE,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bounds_are_where_the_words_put_them() {
        for ok in [f64::MIN_POSITIVE, 0.1, 5.0, 60.0, MAX_KPH] {
            assert_eq!(speed_kph("ego speed", ok), Ok(ok), "{ok}");
        }
        for bad in [
            0.0,
            -0.0,
            -1.0,
            MAX_KPH + 1e-9,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ] {
            let e = speed_kph("opponent speed", bad).unwrap_err();
            assert_eq!(
                (e.what, e.allowed),
                ("opponent speed", SPEED_RANGE),
                "{bad}"
            );
        }
        for ok in [0.0, 12.5, 100.0] {
            assert_eq!(impact_pct(ok), Ok(ok));
        }
        for bad in [-1e-9, 100.000_001, f64::NAN, f64::NEG_INFINITY] {
            assert_eq!(impact_pct(bad).unwrap_err().allowed, IMPACT_RANGE, "{bad}");
        }
    }
}
