//! Sine and cosine of the bus's angles, without the general argument reduction.
//!
//! Every angle the adapter turns into a unit vector comes from a signal whose range is at most
//! one turn (the ego's heading in ±π, the objects' headings and ellipse orientations in
//! 0…359.9°). For such angles `libm::sincosf` needs only its short path: the angle in `f64`
//! moved by a multiple of π/2 to within ±π/4, then two small polynomials. Its general
//! reduction (Payne–Hanek, for |x| up to 3.4e38) is the larger part of its 6.8 KB in the ECU's
//! flash and can never run here. [`sin_cos`] is that short path on its own, the same
//! arithmetic in the same order, so its results equal `libm::sincosf`'s bit for bit wherever
//! it is defined (tested over every value of the three signals).
//!
//! The kernels' coefficients are those of FreeBSD's `k_sinf.c` and `k_cosf.c` (minimax
//! polynomials on ±π/4, errors below 2^-37 and 2^-34), as `libm` has them.

/// π/2 rounded to `f64`.
const PI_2: f64 = 0.5 * core::f64::consts::PI;

/// The largest |x| (rad) [`sin_cos`] is defined for: 9π/4 as the `f32` bit pattern
/// `libm::sincosf` compares with, past which it would need the general reduction.
const MAX_ABS_BITS: u32 = 0x40e2_31d5;

/// Sine and cosine of `x` (rad): those of `libm::sincosf`, bit for bit, for |x| ≤ 9π/4
/// (beyond every angle on the bus); NaN for both beyond it and for a NaN or infinite `x`.
///
/// ```
/// use brake_can_bridge::trig::sin_cos;
/// let (s, c) = sin_cos(core::f32::consts::FRAC_PI_6);
/// assert!((s - 0.5).abs() < 1e-7 && (c - 0.75f32.sqrt()).abs() < 1e-7);
/// assert!(sin_cos(100.0).0.is_nan());
/// ```
// Not inlined: the ego's heading and the objects' angles share one copy in the flash.
#[inline(never)]
pub fn sin_cos(x: f32) -> (f32, f32) {
    let bits = x.to_bits() & 0x7fff_ffff;
    let negative = x.is_sign_negative();
    let d = f64::from(x);
    // The quadrant's boundaries as `libm::sincosf` draws them (f32 bit patterns of about
    // π/4, 3π/4, 5π/4, 7π/4), and which multiple of π/2 brings `x` within ±π/4.
    if bits <= 0x3f49_0fda {
        if bits < 0x3980_0000 {
            // |x| < 2^-12: sin x = x and cos x = 1 in f32.
            return (x, 1.0);
        }
        (k_sin(d), k_cos(d))
    } else if bits <= 0x4016_cbe3 {
        if negative {
            (-k_cos(d + PI_2), k_sin(d + PI_2))
        } else {
            (k_cos(PI_2 - d), k_sin(PI_2 - d))
        }
    } else if bits <= 0x407b_53d1 {
        let y = if negative {
            d + 2.0 * PI_2
        } else {
            d - 2.0 * PI_2
        };
        (-k_sin(y), -k_cos(y))
    } else if bits <= 0x40af_eddf {
        if negative {
            let y = d + 3.0 * PI_2;
            (k_cos(y), -k_sin(y))
        } else {
            let y = d - 3.0 * PI_2;
            (-k_cos(y), k_sin(y))
        }
    } else if bits <= MAX_ABS_BITS {
        let y = if negative {
            d + 4.0 * PI_2
        } else {
            d - 4.0 * PI_2
        };
        (k_sin(y), k_cos(y))
    } else {
        (f32::NAN, f32::NAN)
    }
}

/// sin on ±π/4 (FreeBSD `__kernel_sindf`).
// The coefficients as published (and as `libm` has them), digits beyond f64's included.
#[allow(clippy::excessive_precision)]
fn k_sin(x: f64) -> f32 {
    const S1: f64 = -0.166666666416265235595;
    const S2: f64 = 0.0083333293858894631756;
    const S3: f64 = -0.000198393348360966317347;
    const S4: f64 = 0.0000027183114939898219064;
    let z = x * x;
    let w = z * z;
    let r = S3 + z * S4;
    let s = z * x;
    ((x + s * (S1 + z * S2)) + s * w * r) as f32
}

/// cos on ±π/4 (FreeBSD `__kernel_cosdf`).
// The coefficients as published (and as `libm` has them), digits beyond f64's included.
#[allow(clippy::excessive_precision)]
fn k_cos(x: f64) -> f32 {
    const C0: f64 = -0.499999997251031003120;
    const C1: f64 = 0.0416666233237390631894;
    const C2: f64 = -0.00138867637746099294692;
    const C3: f64 = 0.0000243904487962774090654;
    let z = x * x;
    let w = z * z;
    let r = C2 + z * C3;
    (((1.0 + z * C0) + w * C1) + (w * z) * r) as f32
}

#[cfg(test)]
mod tests {
    use super::*;

    fn same(x: f32) {
        let (a, b) = (sin_cos(x), libm::sincosf(x));
        assert!(
            a.0.to_bits() == b.0.to_bits() && a.1.to_bits() == b.1.to_bits(),
            "{x}: {a:?} against libm's {b:?}"
        );
    }

    #[test]
    fn every_ego_heading_on_the_bus_as_libm() {
        // EgoPose.Heading (bits 48–63, little-endian, signed): every raw value the codec
        // accepts, decoded by the codec as the adapter reads it.
        use crate::codec::messages::EgoPose;
        let (mut lo, mut hi) = (0.0f32, 0.0f32);
        for raw in -32767i16..=32767 {
            let mut data = *EgoPose::new().data();
            data[6..8].copy_from_slice(&raw.to_le_bytes());
            let heading = EgoPose::from_bytes(&data).unwrap().heading().unwrap();
            same(heading);
            (lo, hi) = (lo.min(heading), hi.max(heading));
        }
        // The whole signal, one turn.
        let pi = core::f32::consts::PI;
        assert!(
            (lo + pi).abs() < 1e-3 && (hi - pi).abs() < 1e-3,
            "{lo} {hi}"
        );
    }

    #[test]
    fn every_object_angle_on_the_bus_as_libm() {
        // V2xObjC.Heading and V2xObjD.MajorOrientation: 0…359.9° in 0.1° steps, turned into
        // radians as the adapter does.
        let rad_per_deg = core::f32::consts::PI / 180.0;
        for tenths in 0..=3599u16 {
            same(f32::from(tenths) * 0.1 * rad_per_deg);
        }
    }

    #[test]
    fn the_whole_defined_range_as_libm() {
        // Every f32 from 0 to 9π/4 at a stride, and its negative; the quadrant edges exactly.
        let top = f32::from_bits(MAX_ABS_BITS);
        let mut bits = 0u32;
        while bits <= MAX_ABS_BITS {
            let x = f32::from_bits(bits);
            same(x);
            same(-x);
            bits += 997;
        }
        for edge in [
            0x3980_0000u32,
            0x3f49_0fda,
            0x4016_cbe3,
            0x407b_53d1,
            0x40af_eddf,
        ] {
            for b in [edge - 1, edge, edge + 1] {
                same(f32::from_bits(b));
                same(-f32::from_bits(b));
            }
        }
        same(top);
        same(-top);
    }

    #[test]
    fn beyond_the_range_and_not_finite_is_nan() {
        for x in [
            f32::from_bits(MAX_ABS_BITS + 1),
            -f32::from_bits(MAX_ABS_BITS + 1),
            1.0e6,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
        ] {
            let (s, c) = sin_cos(x);
            assert!(s.is_nan() && c.is_nan(), "{x}");
        }
    }
}
