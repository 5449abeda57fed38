//! The object details over the bus (`SensorObjC`, `V2xObjC`, `V2xObjD`): every detail round
//! trips within its resolution at its limits, `None` is `Unavailable` both ways, a
//! confidence beyond its range is `OutOfRange` and comes back as the largest value, and the
//! details are optional parts of an object: lost, or of another list, they stay unknown while
//! A and B still make the object.

mod common;

use brake_can_bridge::adapter::{confidence_range as range, Adapter, AdapterConfig, RejectReason};
use brake_can_bridge::encode::{encode_inputs, encode_sensor_list, encode_v2x_list};
use brake_can_bridge::messages::{
    HeadingConf, SemiMajor, SensorObjC, SpeedConf, StationType as BusStation, V2xObjC, V2xObjD,
};
use brake_can_bridge::{CanFrame, RangeError};
use controller::geometry::Vec2;
use controller::io::*;
use controller::time::Instant;
use embedded_can::Frame;
use proptest::prelude::*;

const NOW_MS: i64 = 5_000;
const DEG: f32 = core::f32::consts::PI / 180.0;

fn now() -> Instant {
    Instant::from_millis(NOW_MS)
}

fn v2x_object(id: u16) -> V2xObject {
    V2xObject {
        id,
        timestamp: Instant::from_millis(NOW_MS - 100),
        position: Vec2::new(9.0, 12.0),
        velocity: Vec2::new(-8.0, 0.0),
        length: 4.6,
        width: 1.8,
        class: ObjectClass::Car,
        motion: ReportedMotion::UNKNOWN,
        confidence: Confidence::UNKNOWN,
        origin: V2xOrigin::default(),
    }
}

fn sensor_object(id: u16) -> SensorObject {
    common::seen_by_sensors(&v2x_object(id))
}

fn unit(deg: f32) -> Vec2<f32> {
    Vec2::new((deg * DEG).cos(), (deg * DEG).sin())
}

/// A V2X object with every detail known.
fn detailed(id: u16, heading_deg: f32) -> V2xObject {
    V2xObject {
        motion: ReportedMotion {
            heading: Some(unit(heading_deg)),
            yaw_rate: Some(0.3),
            accel: Some(-4.2),
        },
        confidence: Confidence {
            position: Some(Ellipse {
                semi_major: 3.21,
                semi_minor: 1.5,
                major_axis: unit(30.0),
            }),
            speed: Some(0.27),
            heading: Some(2.5 * DEG),
        },
        origin: V2xOrigin {
            message: V2xMessage::Cpm,
            sender: StationType::RoadSideUnit,
        },
        ..v2x_object(id)
    }
}

/// Sends `frames` to a fresh adapter (every one must be accepted) and reads the inputs.
fn receive(frames: &[CanFrame]) -> (Adapter, Inputs) {
    let mut adapter = Adapter::new(AdapterConfig::default());
    for f in frames {
        adapter.receive(now(), f).unwrap();
    }
    let inputs = adapter.inputs(now());
    (adapter, inputs)
}

fn round_trip_v2x(o: V2xObject) -> V2xObject {
    let frames = encode_v2x_list(now(), &[o], 0).unwrap();
    let (_, inputs) = receive(&frames);
    assert_eq!(inputs.v2x.len(), 1);
    inputs.v2x[0]
}

fn round_trip_sensor(o: SensorObject) -> SensorObject {
    let frames = encode_sensor_list(now(), &[o], 0).unwrap();
    let (_, inputs) = receive(&frames);
    assert_eq!(inputs.sensor.len(), 1);
    inputs.sensor[0]
}

/// Half an LSB plus a few ULPs of the value's magnitude.
fn within(a: f32, b: f32, lsb: f32) -> bool {
    (a - b).abs() <= 0.5 * lsb + 8.0 * f32::EPSILON * a.abs().max(b.abs()).max(1.0)
}

/// Two unit vectors whose angles differ by at most half of 0.1° (plus ULPs).
fn same_direction(a: Vec2<f32>, b: Vec2<f32>) -> bool {
    let cross = a.x * b.y - a.y * b.x;
    let dot = a.x * b.x + a.y * b.y;
    let err = cross.atan2(dot).abs();
    err <= 0.05 * DEG + 1e-5 && (b.x * b.x + b.y * b.y - 1.0).abs() < 1e-5
}

#[test]
fn frames_per_object_are_a_b_c_and_d() {
    let v = encode_v2x_list(now(), &[v2x_object(1), v2x_object(2)], 3).unwrap();
    let ids: Vec<u32> = v.iter().map(|f| f.raw_id()).collect();
    assert_eq!(
        ids,
        [0x300, 0x301, 0x302, 0x303, 0x304, 0x301, 0x302, 0x303, 0x304]
    );
    let s = encode_sensor_list(now(), &[sensor_object(1)], 3).unwrap();
    let ids: Vec<u32> = s.iter().map(|f| f.raw_id()).collect();
    assert_eq!(ids, [0x200, 0x201, 0x202, 0x203]);
    // Full lists: 3 singles + (1 + 3 · 8) + (1 + 4 · 8) = 61 frames.
    let mut full = Inputs::default();
    for id in 0..8 {
        full.v2x.push(v2x_object(id)).unwrap();
        full.sensor.push(sensor_object(id)).unwrap();
    }
    assert_eq!(encode_inputs(now(), &full, 0).unwrap().len(), 61);
}

#[test]
fn unknown_details_are_unavailable_on_the_bus_and_come_back_unknown() {
    let frames = encode_v2x_list(now(), &[v2x_object(1)], 0).unwrap();
    let c = V2xObjC::from_bytes(frames[3].data()).unwrap();
    assert_eq!(
        (
            c.heading_raw(),
            c.yaw_rate_raw(),
            c.long_accel_raw(),
            c.heading_conf_raw()
        ),
        (4095, 32767, 161, 127)
    );
    assert_eq!(c.heading_conf_special(), Some(HeadingConf::Unavailable));
    let d = V2xObjD::from_bytes(frames[4].data()).unwrap();
    assert_eq!(
        (
            d.semi_major_raw(),
            d.semi_minor_raw(),
            d.major_orientation_raw(),
            d.speed_conf_raw()
        ),
        (4095, 4095, 4095, 127)
    );
    let back = round_trip_v2x(v2x_object(1));
    assert_eq!(back.motion, ReportedMotion::UNKNOWN);
    assert_eq!(back.confidence, Confidence::UNKNOWN);
    assert_eq!(back.origin, V2xOrigin::default());
    let s = encode_sensor_list(now(), &[sensor_object(1)], 0).unwrap();
    let c = SensorObjC::from_bytes(s[3].data()).unwrap();
    assert_eq!((c.long_accel_raw(), c.existence_raw()), (161, 127));
    let back = round_trip_sensor(sensor_object(1));
    assert_eq!((back.accel, back.existence), (None, None));
    // Not finite is not reported, too.
    let mut o = detailed(1, 10.0);
    o.motion.yaw_rate = Some(f32::NAN);
    o.confidence.speed = Some(f32::INFINITY);
    o.motion.heading = Some(Vec2::new(0.0, 0.0)); // no unit vector
    let back = round_trip_v2x(o);
    assert_eq!(
        (
            back.motion.yaw_rate,
            back.confidence.speed,
            back.motion.heading
        ),
        (None, None, None)
    );
    assert_eq!(back.motion.accel, Some(-4.2));
}

#[test]
fn details_round_trip_at_their_limits() {
    for heading in [0.0, 0.04, 90.0, 179.95, 180.0, 270.0, 359.9, 359.94] {
        let back = round_trip_v2x(detailed(1, heading));
        assert!(
            same_direction(unit(heading), back.motion.heading.unwrap()),
            "{heading}: {:?}",
            back.motion.heading
        );
    }
    // Just below 360° rounds to 0°, not to the out-of-range 360.0.
    let c = encode_v2x_list(now(), &[detailed(1, 359.97)], 0).unwrap();
    assert_eq!(V2xObjC::from_bytes(c[3].data()).unwrap().heading_raw(), 0);
    let limits = 327.66 * DEG;
    for yaw in [-limits, -0.0001, 0.0, 1.0, limits] {
        let mut o = detailed(1, 0.0);
        o.motion.yaw_rate = Some(yaw);
        let back = round_trip_v2x(o).motion.yaw_rate.unwrap();
        assert!(within(back, yaw, 0.01 * DEG), "{yaw} → {back}");
    }
    for accel in [-16.0, -0.05, 0.0, 16.0] {
        let mut o = detailed(1, 0.0);
        o.motion.accel = Some(accel);
        assert!(within(round_trip_v2x(o).motion.accel.unwrap(), accel, 0.1));
        let s = SensorObject {
            accel: Some(accel),
            existence: Some(0.5),
            ..sensor_object(1)
        };
        let back = round_trip_sensor(s);
        assert!(within(back.accel.unwrap(), accel, 0.1));
        assert_eq!(back.existence, Some(0.5));
    }
    for (p, want) in [
        (0.0, 0.0),
        (0.004, 0.0),
        (0.996, 1.0),
        (1.0, 1.0),
        (0.73, 0.73),
    ] {
        let s = SensorObject {
            existence: Some(p),
            ..sensor_object(1)
        };
        assert_eq!(round_trip_sensor(s).existence, Some(want), "{p}");
    }
    for conf in [0.1, 5.0, 12.5] {
        let mut o = detailed(1, 0.0);
        o.confidence.heading = Some(conf * DEG);
        let back = round_trip_v2x(o).confidence.heading.unwrap() / DEG;
        assert!(within(back, conf, 0.1), "{conf} → {back}");
    }
    for (a, b) in [(0.0, 0.0), (40.93, 40.93), (12.34, 0.01)] {
        let mut o = detailed(1, 0.0);
        o.confidence.position = Some(Ellipse {
            semi_major: a,
            semi_minor: b,
            major_axis: unit(359.9),
        });
        let e = round_trip_v2x(o).confidence.position.unwrap();
        assert!(within(e.semi_major, a, 0.01) && within(e.semi_minor, b, 0.01));
        assert!(same_direction(e.major_axis, unit(359.9)));
    }
    for s in [0.01, 0.5, 1.25] {
        let mut o = detailed(1, 0.0);
        o.confidence.speed = Some(s);
        assert!(within(round_trip_v2x(o).confidence.speed.unwrap(), s, 0.01));
    }
    for message in [V2xMessage::Cam, V2xMessage::Cpm] {
        for sender in StationType::ALL {
            let mut o = detailed(1, 0.0);
            o.origin = V2xOrigin { message, sender };
            assert_eq!(round_trip_v2x(o).origin, o.origin);
        }
    }
}

#[test]
fn station_types_have_the_same_names_on_the_bus() {
    for (bus, ours) in BusStation::ALL.iter().zip(StationType::ALL) {
        assert_eq!(bus.name(), format!("{ours:?}"));
        assert_eq!(bus.raw(), ours as u8);
    }
}

#[test]
fn confidences_beyond_the_range_are_out_of_range_and_come_back_as_the_largest_value() {
    let mut o = detailed(1, 0.0);
    o.confidence.heading = Some(12.56 * DEG);
    o.confidence.speed = Some(3.0);
    o.confidence.position = Some(Ellipse {
        semi_major: 100.0,
        semi_minor: 40.93,
        major_axis: unit(45.0),
    });
    let frames = encode_v2x_list(now(), &[o], 0).unwrap();
    let c = V2xObjC::from_bytes(frames[3].data()).unwrap();
    assert_eq!(c.heading_conf_special(), Some(HeadingConf::OutOfRange));
    assert_eq!((c.heading_conf_raw(), c.heading_conf()), (126, None));
    let d = V2xObjD::from_bytes(frames[4].data()).unwrap();
    assert_eq!(d.semi_major_special(), Some(SemiMajor::OutOfRange));
    assert_eq!((d.semi_major_raw(), d.semi_minor_raw()), (4094, 4093));
    assert_eq!(d.speed_conf_special(), Some(SpeedConf::OutOfRange));
    let back = round_trip_v2x(o);
    let e = back.confidence.position.unwrap();
    assert_eq!((e.semi_major, e.semi_minor), (range::SEMI_AXIS_MAX, 40.93));
    assert_eq!(back.confidence.speed, Some(range::SPEED_MAX));
    assert!(within(
        back.confidence.heading.unwrap(),
        range::HEADING_DEG_MAX * DEG,
        1e-6
    ));
    // Below one LSB is "within" the smallest value.
    let mut o = detailed(1, 0.0);
    o.confidence.heading = Some(0.0);
    o.confidence.speed = Some(0.001);
    let back = round_trip_v2x(o);
    assert!(within(
        back.confidence.heading.unwrap(),
        range::HEADING_DEG_MIN * DEG,
        1e-6
    ));
    assert_eq!(back.confidence.speed, Some(range::SPEED_MIN));
}

#[test]
fn values_the_bus_cannot_carry_are_errors() {
    type Change = fn(&mut V2xObject);
    let cases: [(Change, &str); 4] = [
        (|o| o.motion.yaw_rate = Some(6.0), "YawRate"),
        (|o| o.motion.accel = Some(-16.2), "LongAccel"),
        (|o| o.confidence.speed = Some(-0.1), "SpeedConf"),
        (
            |o| {
                o.confidence.position = Some(Ellipse {
                    semi_major: -1.0,
                    semi_minor: 1.0,
                    major_axis: Vec2::new(1.0, 0.0),
                })
            },
            "SemiMajor",
        ),
    ];
    for (change, signal) in cases {
        let mut o = detailed(1, 0.0);
        change(&mut o);
        assert_eq!(
            encode_v2x_list(now(), &[o], 0).unwrap_err(),
            RangeError::OutOfRange { signal }
        );
    }
    let s = SensorObject {
        existence: Some(1.2),
        ..sensor_object(1)
    };
    assert_eq!(
        encode_sensor_list(now(), &[s], 0).unwrap_err(),
        RangeError::OutOfRange {
            signal: "Existence"
        }
    );
}

/// Both lists of two objects each, with every detail known.
fn detailed_inputs() -> Inputs {
    let mut inputs = Inputs::default();
    inputs.ego.speed = 10.0;
    for id in [1, 2] {
        inputs.v2x.push(detailed(id, 30.0)).unwrap();
        let s = SensorObject {
            accel: Some(-2.0),
            existence: Some(0.9),
            ..sensor_object(id)
        };
        inputs.sensor.push(s).unwrap();
    }
    inputs
}

#[test]
fn an_object_whose_detail_frame_is_lost_keeps_a_and_b_with_unknown_details() {
    let frames = encode_inputs(now(), &detailed_inputs(), 4).unwrap();
    let (_, all) = receive(&frames);
    // Lose the first V2X object's C and the second's D, and the first sensor object's C.
    let lost = |f: &&CanFrame| {
        let (id, index) = (f.raw_id(), f.data()[1] >> 4 & 0x07);
        !matches!((id, index), (0x303, 0) | (0x304, 1) | (0x203, 0))
    };
    let kept: Vec<CanFrame> = frames.iter().filter(lost).copied().collect();
    assert_eq!(kept.len(), frames.len() - 3);
    let (adapter, got) = receive(&kept);
    assert_eq!(adapter.counters().rejected_frames(), 0);
    assert_eq!(got.v2x.len(), 2);
    assert_eq!(got.sensor.len(), 2);
    let (a, b) = (&got.v2x[0], &all.v2x[0]);
    assert_eq!(
        (a.id, a.position, a.velocity, a.timestamp),
        (b.id, b.position, b.velocity, b.timestamp)
    );
    assert_eq!(a.motion, ReportedMotion::UNKNOWN);
    assert_eq!(a.confidence.heading, None, "C lost");
    assert_eq!(a.origin, V2xOrigin::default());
    assert_eq!(
        (a.confidence.position, a.confidence.speed),
        (b.confidence.position, b.confidence.speed),
        "D came"
    );
    let (a, b) = (&got.v2x[1], &all.v2x[1]);
    assert_eq!(
        (a.motion, a.origin, a.confidence.heading),
        (b.motion, b.origin, b.confidence.heading),
        "C came"
    );
    assert_eq!(
        (a.confidence.position, a.confidence.speed),
        (None, None),
        "D lost"
    );
    assert_eq!((got.sensor[0].accel, got.sensor[0].existence), (None, None));
    assert_eq!(got.sensor[1], all.sensor[1]);
    assert_eq!(
        (got.sensor[0].id, got.sensor[0].position),
        (all.sensor[0].id, all.sensor[0].position)
    );
    // With every frame, every detail came.
    assert_eq!(all.v2x[1].origin.sender, StationType::RoadSideUnit);
    assert_eq!(all.sensor[0].existence, Some(0.9));
}

#[test]
fn a_detail_frame_of_another_list_is_ignored() {
    // Cycle 0 with unknown details, then cycle 1 (counter 1) whose own C and D are lost but
    // whose C and D frames of cycle 0 (counter 0) arrive late: refused, details unknown.
    let mut plain = detailed_inputs();
    for o in plain.v2x.iter_mut() {
        o.motion = ReportedMotion::UNKNOWN;
    }
    let old = encode_inputs(now(), &detailed_inputs(), 0).unwrap();
    let new = encode_inputs(now(), &plain, 1).unwrap();
    let mut adapter = Adapter::new(AdapterConfig::default());
    for f in new
        .iter()
        .filter(|f| !matches!(f.raw_id(), 0x303 | 0x304 | 0x203))
    {
        adapter.receive(now(), f).unwrap();
    }
    for f in old
        .iter()
        .filter(|f| matches!(f.raw_id(), 0x303 | 0x304 | 0x203))
    {
        assert_eq!(adapter.receive(now(), f), Err(RejectReason::Counter));
    }
    let got = adapter.inputs(now());
    assert_eq!(got.v2x.len(), 2);
    for o in &got.v2x {
        assert_eq!(
            (o.motion, o.confidence, o.origin),
            (
                ReportedMotion::UNKNOWN,
                Confidence::UNKNOWN,
                V2xOrigin::default()
            )
        );
    }
    assert!(got
        .sensor
        .iter()
        .all(|s| s.accel.is_none() && s.existence.is_none()));
    assert_eq!(adapter.counters().counter, 6);
    // A repeated detail frame fills no slot twice.
    let c = new.iter().find(|f| f.raw_id() == 0x303).unwrap();
    assert_eq!(adapter.receive(now(), c), Ok(()));
    assert_eq!(adapter.receive(now(), c), Err(RejectReason::Inconsistent));
}

#[test]
fn details_before_a_and_b_are_kept_for_the_object() {
    let frames = encode_v2x_list(now(), &[detailed(7, 123.4)], 2).unwrap();
    let (_, straight) = receive(&frames);
    // Header, then D, C, B, A.
    let reordered = [frames[0], frames[4], frames[3], frames[2], frames[1]];
    let (_, got) = receive(&reordered);
    assert_eq!(got.v2x, straight.v2x);
    assert!(got.v2x[0].motion.heading.is_some());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Every detail anywhere in its range, or unknown: adapter ∘ encoder is the identity up
    /// to half an LSB; `None` stays `None`.
    #[test]
    fn details_round_trip(
        heading in prop::option::of(0.0f32..360.0),
        yaw in prop::option::of(-5.7f32..5.7),
        accel in prop::option::of(-16.0f32..=16.0),
        heading_conf in prop::option::of(0.1f32..=12.5),
        axes in prop::option::of((0.0f32..=40.93, 0.0f32..=40.93, 0.0f32..360.0)),
        speed_conf in prop::option::of(0.01f32..=1.25),
        station in 0u8..16,
        cpm in any::<bool>(),
        sensor_accel in prop::option::of(-16.0f32..=16.0),
        existence in prop::option::of(0u8..=100),
    ) {
        let o = V2xObject {
            motion: ReportedMotion { heading: heading.map(unit), yaw_rate: yaw, accel },
            confidence: Confidence {
                position: axes.map(|(a, b, t)| Ellipse { semi_major: a, semi_minor: b, major_axis: unit(t) }),
                speed: speed_conf,
                heading: heading_conf.map(|c| c * DEG),
            },
            origin: V2xOrigin {
                message: if cpm { V2xMessage::Cpm } else { V2xMessage::Cam },
                sender: StationType::from_value(station).unwrap(),
            },
            ..v2x_object(3)
        };
        let back = round_trip_v2x(o);
        prop_assert_eq!(back.origin, o.origin);
        prop_assert_eq!(back.motion.heading.is_some(), heading.is_some());
        if let (Some(h), Some(b)) = (o.motion.heading, back.motion.heading) {
            prop_assert!(same_direction(h, b), "{:?} vs {:?}", h, b);
        }
        prop_assert_eq!(back.motion.yaw_rate.is_some(), yaw.is_some());
        if let (Some(y), Some(b)) = (yaw, back.motion.yaw_rate) {
            prop_assert!(within(b, y, 0.01 * DEG));
        }
        prop_assert_eq!(back.motion.accel.is_some(), accel.is_some());
        if let (Some(a), Some(b)) = (accel, back.motion.accel) {
            prop_assert!(within(b, a, 0.1));
        }
        prop_assert_eq!(back.confidence.heading.is_some(), heading_conf.is_some());
        if let (Some(c), Some(b)) = (heading_conf, back.confidence.heading) {
            prop_assert!(within(b / DEG, c, 0.1));
        }
        prop_assert_eq!(back.confidence.position.is_some(), axes.is_some());
        if let (Some(e), Some(b)) = (o.confidence.position, back.confidence.position) {
            prop_assert!(within(b.semi_major, e.semi_major, 0.01) && within(b.semi_minor, e.semi_minor, 0.01));
            prop_assert!(same_direction(e.major_axis, b.major_axis));
        }
        prop_assert_eq!(back.confidence.speed.is_some(), speed_conf.is_some());
        if let (Some(s), Some(b)) = (speed_conf, back.confidence.speed) {
            prop_assert!(within(b, s, 0.01));
        }
        let s = SensorObject {
            accel: sensor_accel,
            existence: existence.map(|p| f32::from(p) / 100.0),
            ..sensor_object(4)
        };
        let back = round_trip_sensor(s);
        prop_assert_eq!(back.existence, s.existence, "whole percent are exact");
        prop_assert_eq!(back.accel.is_some(), sensor_accel.is_some());
        if let (Some(a), Some(b)) = (sensor_accel, back.accel) {
            prop_assert!(within(b, a, 0.1));
        }
    }
}
