//! What a V2X object says beyond its state, as the controller takes it: the sender's own
//! heading, yaw rate and longitudinal acceleration ([`ReportedMotion`]), its 95 % confidences
//! ([`Confidence`]) and the message and station it came from ([`V2xOrigin`]).
//!
//! From a CAM every field is the message's (ETSI TS 102 894-2 v1.3.1 data elements, in their
//! units); *unavailable* becomes `None`, *outOfRange* the smallest value beyond the range (a
//! confidence at least that large). From a CPM track: the position ellipse and speed
//! confidence of its covariance and σ, at the same 95 % level, its heading (`zAngle`) and the
//! acceleration along it where the CPM states them.

use crate::association::Cov;
use crate::cam::{
    CamFields, ACCELERATION_UNAVAILABLE, CONFIDENCE_UNAVAILABLE, HEADING_UNAVAILABLE,
    SEMI_AXIS_UNAVAILABLE, YAW_RATE_UNAVAILABLE,
};
use crate::cpm::PerceivedObject;
use controller::geometry::Vec2;
use controller::io::{Confidence, Ellipse, ReportedMotion, StationType, V2xMessage, V2xOrigin};

/// `CartesianAngleValue` 3601: unavailable (CDD 2.x).
const CPM_ANGLE_UNAVAILABLE: u16 = 3601;
/// `AccelerationValue` ±161: unavailable (CDD 2.x).
const CPM_ACCELERATION_UNAVAILABLE: i32 = 161;
/// `SemiAxisLength` 4094: larger than 40.93 m (CDD).
const SEMI_AXIS_OUT_OF_RANGE: u16 = 4094;
/// `HeadingConfidence` / `SpeedConfidence` 126: larger than 125 units (CDD).
const CONFIDENCE_OUT_OF_RANGE: u8 = 126;

/// The factor from the σ of a circular 2-D Gaussian to the radius holding 95 % of it:
/// √(−2 ln 0.05) = 2.4477 (the χ² quantile of 2 degrees of freedom).
pub const ELLIPSE_95: f64 = 2.447_746_830_680_816;
/// The factor from σ to the 95 % half-width of a 1-D Gaussian.
pub const INTERVAL_95: f64 = 1.959_963_984_540_054;

/// The motion a CAM reports: its heading, yaw rate and longitudinal acceleration.
///
/// ```
/// use v2x::cam::CamFields;
/// use v2x::details::cam_motion;
/// let mut f = CamFields::unavailable(7, 5);
/// assert_eq!(cam_motion(&f).accel, None);
/// f.heading_value = 900; // east
/// f.longitudinal_acceleration_value = -35;
/// let m = cam_motion(&f);
/// assert!((m.heading.unwrap().x - 1.0).abs() < 1e-6);
/// assert_eq!(m.accel, Some(-3.5));
/// ```
pub fn cam_motion(f: &CamFields) -> ReportedMotion<f32> {
    ReportedMotion {
        heading: (f.heading_value < HEADING_UNAVAILABLE).then(|| unit(f.heading_value)),
        // YawRateValue: 0.01 °/s, positive counter-clockwise (a left turn).
        yaw_rate: (f.yaw_rate_value != YAW_RATE_UNAVAILABLE)
            .then(|| (f64::from(f.yaw_rate_value) * 0.01).to_radians() as f32),
        // LongitudinalAccelerationValue: 0.1 m/s², −160..160, braking negative.
        accel: (f.longitudinal_acceleration_value != ACCELERATION_UNAVAILABLE)
            .then(|| (f64::from(f.longitudinal_acceleration_value) * 0.1) as f32),
    }
}

/// The confidences a CAM states: its position ellipse, speed and heading confidence.
///
/// ```
/// use v2x::cam::CamFields;
/// use v2x::details::cam_confidence;
/// let mut f = CamFields::unavailable(7, 5);
/// assert_eq!(cam_confidence(&f).position, None);
/// (f.semi_major_confidence, f.semi_minor_confidence, f.semi_major_orientation) = (300, 200, 0);
/// f.speed_confidence = 126; // outOfRange: more than 1.25 m/s
/// let c = cam_confidence(&f);
/// let e = c.position.unwrap();
/// assert_eq!((e.semi_major, e.semi_minor), (3.0, 2.0));
/// assert!((e.major_axis.y - 1.0).abs() < 1e-6); // along north
/// assert_eq!(c.speed, Some(1.26));
/// ```
pub fn cam_confidence(f: &CamFields) -> Confidence<f32> {
    let axis = |c: u16| {
        (c > 0 && c < SEMI_AXIS_UNAVAILABLE)
            .then(|| f32::from(c.min(SEMI_AXIS_OUT_OF_RANGE)) * 0.01)
    };
    let position = match (axis(f.semi_major_confidence), axis(f.semi_minor_confidence)) {
        (Some(a), Some(b)) if f.semi_major_orientation < HEADING_UNAVAILABLE => Some(Ellipse {
            semi_major: a.max(b),
            semi_minor: a.min(b),
            major_axis: unit(f.semi_major_orientation),
        }),
        // No orientation: the circle of the larger axis holds the ellipse whatever its
        // orientation.
        (Some(a), Some(b)) => Some(Ellipse {
            semi_major: a.max(b),
            semi_minor: a.max(b),
            major_axis: Vec2::new(1.0, 0.0),
        }),
        _ => None,
    };
    Confidence {
        position,
        speed: units(f.speed_confidence).map(|c| c * 0.01),
        heading: units(f.heading_confidence).map(|c| (c * 0.1).to_radians()),
    }
}

/// A CAM's origin: the message and its station type (a type above 15 is `Unknown`).
///
/// ```
/// use controller::io::{StationType, V2xMessage};
/// use v2x::details::cam_origin;
/// let o = cam_origin(2);
/// assert_eq!((o.message, o.sender), (V2xMessage::Cam, StationType::Cyclist));
/// ```
pub fn cam_origin(station_type: u8) -> V2xOrigin {
    V2xOrigin {
        message: V2xMessage::Cam,
        sender: StationType::from_value(station_type).unwrap_or_default(),
    }
}

/// The confidences of a CPM track: the 95 % ellipse of its position covariance, and its
/// velocity's σ per axis as a 95 % speed confidence; `None` where the track has none.
///
/// ```
/// use v2x::details::cpm_confidence;
/// let c = cpm_confidence(Some([[4.0, 0.0], [0.0, 1.0]]), 0.5);
/// let e = c.position.unwrap();
/// assert!((e.semi_major - 2.0 * 2.4477).abs() < 1e-3 && (e.semi_minor - 2.4477).abs() < 1e-3);
/// assert!((e.major_axis.x.abs() - 1.0).abs() < 1e-6);
/// assert!((c.speed.unwrap() - 0.98).abs() < 1e-3);
/// ```
pub fn cpm_confidence(cov: Option<Cov>, velocity_sigma: f64) -> Confidence<f32> {
    Confidence {
        position: cov.and_then(ellipse_95),
        speed: (velocity_sigma.is_finite() && velocity_sigma >= 0.0)
            .then_some((velocity_sigma * INTERVAL_95) as f32),
        heading: None,
    }
}

/// The motion a CPM states of a perceived object: its heading (`zAngle`, counter-clockwise
/// from the x axis, east) and its acceleration along that heading (of the cartesian
/// acceleration), each `None` where unavailable.
///
/// ```
/// use v2x::cpm::{CartesianPair, PerceivedObject, ValueConfidence};
/// use v2x::details::cpm_motion;
/// let o = PerceivedObject {
///     object_id: 1, measurement_delta_time: 0, x: 0, x_confidence: 10, y: 0, y_confidence: 10,
///     velocity: None, length: None, width: None, object_age: None, perception_quality: None,
///     classification: None,
///     z_angle: Some(ValueConfidence { value: 1800, confidence: 20 }), // west
///     acceleration: Some(CartesianPair { x: 30, x_confidence: 5, y: 0, y_confidence: 5 }),
/// };
/// let m = cpm_motion(&o);
/// assert!((m.heading.unwrap().x + 1.0).abs() < 1e-6);
/// assert!((m.accel.unwrap() + 3.0).abs() < 1e-5); // 3 m/s² towards east: braking
/// ```
pub fn cpm_motion(o: &PerceivedObject) -> ReportedMotion<f32> {
    let heading = o
        .z_angle
        .filter(|a| a.value < CPM_ANGLE_UNAVAILABLE)
        .map(|a| {
            let r = (f64::from(a.value) * 0.1).to_radians();
            Vec2::new(r.cos() as f32, r.sin() as f32)
        });
    let accel = match (o.acceleration, heading) {
        (Some(a), Some(h))
            if a.x.abs() < CPM_ACCELERATION_UNAVAILABLE
                && a.y.abs() < CPM_ACCELERATION_UNAVAILABLE =>
        {
            Some((a.x as f32 * h.x + a.y as f32 * h.y) * 0.1)
        }
        _ => None,
    };
    ReportedMotion {
        heading,
        yaw_rate: None,
        accel,
    }
}

/// A CPM object's heading confidence (rad, 95 %): `AngleConfidence` 1..125 in 0.1°, 126
/// (outOfRange) as 12.6°, 127 (unavailable) and 0 as `None`.
pub fn cpm_heading_confidence(o: &PerceivedObject) -> Option<f32> {
    let c = o.z_angle?.confidence;
    (1..=126)
        .contains(&c)
        .then(|| (f32::from(c) * 0.1).to_radians())
}

/// A CPM's origin: sent by a station of type `sender`.
pub fn cpm_origin(sender: StationType) -> V2xOrigin {
    V2xOrigin {
        message: V2xMessage::Cpm,
        sender,
    }
}

/// The 95 % ellipse of a 2×2 covariance (its eigen-decomposition); `None` when it is not a
/// finite covariance.
fn ellipse_95(c: Cov) -> Option<Ellipse<f32>> {
    let (a, b, d) = (c[0][0], c[0][1], c[1][1]);
    let mean = 0.5 * (a + d);
    let r = (0.25 * (a - d) * (a - d) + b * b).sqrt();
    let (major, minor) = (mean + r, mean - r);
    if !(major.is_finite() && minor >= -1e-12 && a >= 0.0 && d >= 0.0) {
        return None;
    }
    // The major eigenvector: (b, major − a), or the axis itself when b = 0.
    let (x, y) = if b.abs() > 1e-12 {
        (b, major - a)
    } else if a >= d {
        (1.0, 0.0)
    } else {
        (0.0, 1.0)
    };
    let n = (x * x + y * y).sqrt();
    Some(Ellipse {
        semi_major: (ELLIPSE_95 * major.sqrt()) as f32,
        semi_minor: (ELLIPSE_95 * minor.max(0.0).sqrt()) as f32,
        major_axis: Vec2::new((x / n) as f32, (y / n) as f32),
    })
}

/// A heading in 0.1° from north, clockwise, as a local (east, north) unit vector.
fn unit(v01deg: u16) -> Vec2<f32> {
    let [e, n] = crate::heading::unit_vector_exact(v01deg);
    Vec2::new(e as f32, n as f32)
}

/// `HeadingConfidence` / `SpeedConfidence` in its units: 1..125 as is, 126 (outOfRange) as
/// 126, 127 (unavailable) and 0 as `None`.
fn units(c: u8) -> Option<f32> {
    (c > 0 && c < CONFIDENCE_UNAVAILABLE).then(|| f32::from(c.min(CONFIDENCE_OUT_OF_RANGE)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cam_of_every_field_unavailable_reports_nothing() {
        let f = CamFields::unavailable(1, 5);
        assert_eq!(cam_motion(&f), ReportedMotion::UNKNOWN);
        assert_eq!(cam_confidence(&f), Confidence::UNKNOWN);
    }

    #[test]
    fn yaw_rate_and_acceleration_keep_their_sign_and_unit() {
        let mut f = CamFields::unavailable(1, 5);
        f.yaw_rate_value = -1000; // 10 °/s clockwise
        f.longitudinal_acceleration_value = 160;
        let m = cam_motion(&f);
        assert!((m.yaw_rate.unwrap() + 10f32.to_radians()).abs() < 1e-6);
        assert_eq!(m.accel, Some(16.0));
        assert_eq!(m.heading, None);
    }

    #[test]
    fn the_ellipse_takes_the_larger_axis_as_major_and_its_orientation_clockwise_from_north() {
        let mut f = CamFields::unavailable(1, 5);
        (f.semi_major_confidence, f.semi_minor_confidence) = (150, 400);
        f.semi_major_orientation = 900; // east
        f.heading_confidence = 10;
        let c = cam_confidence(&f);
        let e = c.position.unwrap();
        assert_eq!((e.semi_major, e.semi_minor), (4.0, 1.5));
        assert!((e.major_axis.x - 1.0).abs() < 1e-6 && e.major_axis.y.abs() < 1e-6);
        assert!((c.heading.unwrap() - 1f32.to_radians()).abs() < 1e-6);
        // Out of range: at least 40.94 m.
        f.semi_major_confidence = SEMI_AXIS_OUT_OF_RANGE;
        assert_eq!(cam_confidence(&f).position.unwrap().semi_major, 40.94);
        // No orientation: the circle of the larger axis.
        f.semi_major_orientation = HEADING_UNAVAILABLE;
        let e = cam_confidence(&f).position.unwrap();
        assert_eq!((e.semi_major, e.semi_minor), (40.94, 40.94));
    }

    #[test]
    fn a_rotated_covariance_gives_its_eigen_axes() {
        // σ² 9 along (1, 1)/√2, 1 across.
        let cov = [[5.0, 4.0], [4.0, 5.0]];
        let e = ellipse_95(cov).unwrap();
        assert!((e.semi_major - (3.0 * ELLIPSE_95) as f32).abs() < 1e-4);
        assert!((e.semi_minor - ELLIPSE_95 as f32).abs() < 1e-4);
        let s = core::f32::consts::FRAC_1_SQRT_2;
        assert!((e.major_axis.x - s).abs() < 1e-5 && (e.major_axis.y - s).abs() < 1e-5);
        assert_eq!(ellipse_95([[f64::NAN, 0.0], [0.0, 1.0]]), None);
        assert_eq!(ellipse_95([[-1.0, 0.0], [0.0, 1.0]]), None);
    }
}
