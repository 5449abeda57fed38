//! Heading ↔ direction vector.
//!
//! ETSI heading (EN 302 637-2 / TS 102 894-2 `HeadingValue`): 0° = WGS84 north, clockwise,
//! in units of 0.1°. The scenario frame is x = east, y = north, so a heading θ points along
//! (east, north) = (sin θ, cos θ).

use micromath::F32Ext;

/// The ETSI heading in degrees, in `[0, 360)`, of the direction (east, north): 0 = north, 90 =
/// east. The sender's side, in `f64` with the standard library.
///
/// The zero vector gives 0 (north); a NaN component gives NaN; infinite components give
/// the direction of the infinite one(s) as `atan2` defines it.
pub fn etsi_heading_deg(east: f64, north: f64) -> f64 {
    let h = east.atan2(north).to_degrees();
    // atan2 is in (-180, 180]; -0.0 and tiny negatives would map to -0.0 or to 360.0.
    let h = if h < 0.0 { h + 360.0 } else { h + 0.0 };
    if h >= 360.0 {
        0.0
    } else {
        h
    }
}

/// The angle in radians of a CAM heading value, reduced to one turn first so that `f32`
/// keeps its precision. Values above 3599 wrap (3600 = north again); note that 3601 is the
/// CAM's "unavailable", which the caller must handle before asking for a direction.
fn radians_f32(heading_01deg: u16) -> f32 {
    (heading_01deg % 3600) as f32 * (core::f32::consts::PI / 1800.0)
}

/// The unit vector (east, north) of a CAM heading in 0.1° as the receiver computes it: `f32`
/// with `micromath`'s fast sine and cosine (a parabolic approximation, documented max error
/// 0.002). Not renormalised. Measured over all 3600 headings (test below): direction error
/// at most 0.063°, component error at most 1.1e-3, length error at most 1.0e-3.
pub fn unit_vector(heading_01deg: u16) -> [f32; 2] {
    let a = radians_f32(heading_01deg);
    // Called through the trait: the inherent `f32::sin` of std would win method lookup.
    [F32Ext::sin(a), F32Ext::cos(a)]
}

/// The exact unit vector (east, north) of a CAM heading in 0.1°, in `f64` with libm.
pub fn unit_vector_exact(heading_01deg: u16) -> [f64; 2] {
    let a = f64::from(heading_01deg % 3600).to_radians() / 10.0;
    [libm::sin(a), libm::cos(a)]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn etsi_heading_convention() {
        let cases = [
            ((0.0, 1.0), 0.0),
            ((1.0, 0.0), 90.0),
            ((0.0, -1.0), 180.0),
            ((-1.0, 0.0), 270.0),
            ((1.0, 1.0), 45.0),
            ((-1.0, 1.0), 315.0),
            ((0.0, 0.0), 0.0),
        ];
        for ((e, n), want) in cases {
            let h = etsi_heading_deg(e, n);
            assert!((h - want).abs() < 1e-12, "({e}, {n}) -> {h}");
        }
        // The sign of zero and tiny negatives never give -0 or 360.
        assert_eq!(etsi_heading_deg(-0.0, 1.0).to_bits(), 0.0f64.to_bits());
        let h = etsi_heading_deg(-1e-300, 1.0);
        assert!((0.0..360.0).contains(&h));
        assert!(etsi_heading_deg(f64::NAN, 1.0).is_nan());
    }

    #[test]
    fn exact_vector_round_trips_the_heading() {
        for h in 0..3600u16 {
            let [e, n] = unit_vector_exact(h);
            assert!(((e * e + n * n) - 1.0).abs() < 1e-15);
            let back = etsi_heading_deg(e, n) * 10.0;
            let d = (back - f64::from(h)).abs();
            assert!(d.min(3600.0 - d) < 1e-9, "{h}: {back}");
        }
        assert_eq!(unit_vector_exact(3600), unit_vector_exact(0));
        assert_eq!(unit_vector(3600), unit_vector(0));
    }

    /// Measures micromath against libm over every CAM heading.
    #[test]
    fn micromath_error_over_all_headings() {
        let (mut max_angle_deg, mut max_component, mut max_len_err) = (0.0f64, 0.0f64, 0.0f64);
        let mut worst = 0u16;
        for h in 0..3600u16 {
            let [e, n] = unit_vector(h);
            let [ex, nx] = unit_vector_exact(h);
            let (e, n) = (f64::from(e), f64::from(n));
            let comp = (e - ex).abs().max((n - nx).abs());
            // Angle between the approximate and exact directions.
            let ang = libm::atan2(e * nx - n * ex, e * ex + n * nx)
                .abs()
                .to_degrees();
            if ang > max_angle_deg {
                max_angle_deg = ang;
                worst = h;
            }
            max_component = max_component.max(comp);
            max_len_err = max_len_err.max(((e * e + n * n).sqrt() - 1.0).abs());
        }
        println!(
            "micromath unit_vector over 3600 headings: max angle error {max_angle_deg:.4}° \
             (at {:.1}°), max component error {max_component:.2e}, max length error \
             {max_len_err:.2e}",
            f64::from(worst) / 10.0
        );
        // Measured: 0.0627° angle (at 258.7°), 1.09e-3 component, 9.98e-4 length. That is
        // worse than the CAM's 0.05° half-resolution: micromath adds up to ~1.25 half-steps
        // of direction error, ~1.1 mm of lateral offset per metre of range.
        assert!(max_angle_deg < 0.065, "{max_angle_deg}");
        assert!(max_component < 1.2e-3, "{max_component}");
        assert!(max_len_err < 1.05e-3, "{max_len_err}");
    }
}
