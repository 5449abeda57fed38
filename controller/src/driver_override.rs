//! Driver override: a pressed accelerator or an evasive steering rate cancels stage 1.

use crate::io::DriverInputs;
use crate::params::Params;
use crate::scalar::Real;

/// Whether the driver input is physically plausible (pedals 0…1, steering rate ≤ 50 rad/s).
///
/// ```
/// use controller::driver_override::is_plausible;
/// use controller::io::DriverInputs;
/// assert!(is_plausible(&DriverInputs { accelerator: 0.5, ..DriverInputs::default() }));
/// assert!(!is_plausible(&DriverInputs { accelerator: f32::NAN, ..DriverInputs::default() }));
/// ```
pub fn is_plausible<S: Real>(d: &DriverInputs<S>) -> bool {
    let pedal_ok = |p: S| p.is_finite() && p >= S::zero() && p <= S::from_f32(1.0);
    let rate_ok =
        d.steering_wheel_rate.is_finite() && d.steering_wheel_rate.abs() <= S::from_f32(50.0);
    pedal_ok(d.accelerator) && pedal_ok(d.brake_pedal) && rate_ok
}

/// Whether the driver overrides stage 1 now. Implausible input never overrides.
///
/// ```
/// use controller::driver_override::overrides;
/// use controller::io::DriverInputs;
/// use controller::params::Params;
/// let p = Params::default();
/// assert!(overrides(&DriverInputs { accelerator: 0.3, ..DriverInputs::default() }, &p));
/// assert!(overrides(&DriverInputs { steering_wheel_rate: -4.0, ..DriverInputs::default() }, &p));
/// assert!(!overrides(&DriverInputs { brake_pedal: 1.0, ..DriverInputs::default() }, &p));
/// ```
pub fn overrides<S: Real>(d: &DriverInputs<S>, params: &Params) -> bool {
    is_plausible(d) && exceeds(d, params)
}

/// Whether the pedal or the steering rate reach an override threshold, plausible or not.
pub(crate) fn exceeds<S: Real>(d: &DriverInputs<S>, params: &Params) -> bool {
    d.accelerator >= S::from_f32(params.override_accelerator)
        || d.steering_wheel_rate.abs() >= S::from_f32(params.override_steering_rate)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn driver(accelerator: f32, brake_pedal: f32, steering_wheel_rate: f32) -> DriverInputs {
        DriverInputs {
            accelerator,
            brake_pedal,
            steering_wheel_rate,
        }
    }

    #[test]
    fn each_input_is_checked_on_its_own_with_inclusive_bounds() {
        for ok in [
            driver(0.0, 0.0, 0.0),
            driver(1.0, 1.0, 50.0),
            driver(0.5, 0.2, -50.0),
        ] {
            assert!(is_plausible(&ok), "{ok:?}");
        }
        for bad in [
            driver(-0.01, 0.0, 0.0),
            driver(1.01, 0.0, 0.0),
            driver(0.0, -0.01, 0.0),
            driver(0.0, 1.01, 0.0),
            driver(0.0, 0.0, 50.01),
            driver(0.0, 0.0, -50.01),
            driver(0.0, f32::NAN, 0.0),
            driver(0.0, 0.0, f32::INFINITY),
        ] {
            assert!(!is_plausible(&bad), "{bad:?}");
        }
    }

    #[test]
    fn override_thresholds_are_inclusive_and_either_suffices() {
        let p = Params::default();
        assert!(overrides(&driver(0.1, 0.0, 0.0), &p));
        assert!(!overrides(&driver(0.09, 0.0, 0.0), &p));
        assert!(overrides(&driver(0.0, 0.0, 3.5), &p));
        assert!(overrides(&driver(0.0, 0.0, -3.5), &p));
        assert!(!overrides(&driver(0.0, 0.0, 3.49), &p));
        assert!(!overrides(&driver(0.0, 0.0, 0.0), &p));
        // Implausible input never overrides, however hard the pedal.
        assert!(!overrides(&driver(1.0, 2.0, 0.0), &p));
        assert!(!overrides(&driver(0.0, 0.0, 60.0), &p));
    }
}
