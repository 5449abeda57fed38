//! Round-trip properties: encode then decode is the identity up to half an LSB of each
//! signal (the bound of rounding to the nearest raw value, plus a few ULPs of `f32`
//! arithmetic), for all in-range values — per signal through the database's codec, and end
//! to end from the controller's `Inputs`/`Outputs` through frames and back.

mod common;

use brake_can_bridge::actuator;
use brake_can_bridge::adapter::{Adapter, AdapterConfig, FaultState};
use brake_can_bridge::encode::{encode_inputs, encode_outputs};
use brake_can_bridge::messages::{Message, MESSAGES};
use controller::geometry::Vec2;
use controller::io::*;
use controller::time::Instant;
use proptest::prelude::*;

/// `a` and `b` differ by at most half an LSB, the bound of rounding to the nearest raw
/// value, plus `f32` rounding at their magnitude: the scaling (`v · n`, `raw / n`) rounds
/// twice, half an ULP each; four ULPs leave room for the pedals' `× 100` and `× 0.01`.
fn within(a: f32, b: f32, lsb: f32) -> bool {
    within_eps(a, b, lsb, 4.0 * f32::EPSILON * a.abs().max(b.abs()))
}

fn within_eps(a: f32, b: f32, lsb: f32, eps: f32) -> bool {
    (a - b).abs() <= 0.5 * lsb + eps
}

#[test]
fn within_is_half_an_lsb() {
    assert!(within(12.345, 12.34, 0.01));
    assert!(!within(12.3451, 12.34, 0.01), "beyond half an LSB");
    assert!(!within(12.35, 12.34, 0.01), "one LSB is too much");
    assert!(within(1299.995, 1300.0, 0.01), "f32 rounding at 1300 m");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    /// Every signal of every message: set a physical value anywhere in [min, max], decode.
    #[test]
    fn every_signal_round_trips(msg in 0..MESSAGES.len(), fracs in prop::collection::vec(0.0f64..=1.0, 8)) {
        let meta = MESSAGES[msg];
        let mut data = [0u8; 8];
        let mut set = Vec::new();
        for (s, f) in meta.signals.iter().zip(&fracs) {
            let v = (f64::from(s.min) + f * f64::from(s.max - s.min)) as f32;
            let raw = s.to_raw(v).unwrap();
            s.write_raw(&mut data, raw).unwrap();
            set.push(v);
        }
        let checked = meta.validate(&data[..meta.dlc as usize]).unwrap();
        let decoded = Message::decode(meta.id, &checked).unwrap();
        prop_assert_eq!(decoded.meta().name, meta.name);
        for (s, v) in meta.signals.iter().zip(set) {
            let back = s.to_phys(s.read_raw(decoded.data()));
            prop_assert!(within(back, v, s.factor as f32), "{}.{}: set {v}, got {back}", meta.name, s.name);
        }
    }
}

fn ego_strategy() -> impl Strategy<Value = EgoState> {
    (
        (-1300.0f32..1300.0, -1300.0f32..1300.0, -3.1f32..3.1),
        (0.0f32..100.0, -30.0f32..30.0, -5.0f32..5.0, -1.5f32..1.5),
    )
        .prop_map(
            |((x, y, h), (speed, accel, yaw_rate, steering_angle))| EgoState {
                position: Vec2::new(x, y),
                heading: Vec2::new(h.cos(), h.sin()),
                speed,
                accel,
                yaw_rate,
                steering_angle,
            },
        )
}

fn class_strategy() -> impl Strategy<Value = ObjectClass> {
    prop::sample::select(vec![
        ObjectClass::Unknown,
        ObjectClass::Car,
        ObjectClass::Truck,
        ObjectClass::Motorcycle,
        ObjectClass::Bicycle,
        ObjectClass::Pedestrian,
    ])
}

type Fields = (u16, u16, (f32, f32), (f32, f32), (f32, f32), ObjectClass);

fn fields(pos: f32) -> impl Strategy<Value = Fields> {
    (
        0u16..=254,
        0u16..=1000,
        (-pos..pos, -pos..pos),
        (-80.0f32..80.0, -80.0f32..80.0),
        (0.0f32..25.0, 0.0f32..3.0),
        class_strategy(),
    )
}

const NOW_MS: i64 = 5_000;

fn v2x(f: Fields) -> V2xObject {
    let (id, age, (x, y), (vx, vy), (length, width), class) = f;
    V2xObject {
        id,
        timestamp: Instant::from_millis(NOW_MS - i64::from(age)),
        position: Vec2::new(x, y),
        velocity: Vec2::new(vx, vy),
        length,
        width,
        class,
        motion: Default::default(),
        confidence: Default::default(),
        origin: Default::default(),
    }
}

fn sensor(f: Fields) -> SensorObject {
    common::seen_by_sensors(&v2x(f))
}

macro_rules! assert_objects {
    ($sent:expr, $got:expr) => {{
        prop_assert_eq!($sent.len(), $got.len());
        for (a, b) in $sent.iter().zip($got.iter()) {
            prop_assert_eq!((a.id, a.timestamp, a.class), (b.id, b.timestamp, b.class));
            prop_assert!(
                within(a.position.x, b.position.x, 0.01)
                    && within(a.position.y, b.position.y, 0.01)
            );
            prop_assert!(
                within(a.velocity.x, b.velocity.x, 0.01)
                    && within(a.velocity.y, b.velocity.y, 0.01)
            );
            prop_assert!(within(a.length, b.length, 0.1) && within(a.width, b.width, 0.1));
        }
    }};
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// World `Inputs` → frames → adapter → `Inputs`: the same within half an LSB, timestamps exact.
    #[test]
    fn inputs_round_trip(
        ego in ego_strategy(),
        pedals in (0.0f32..=1.0, 0.0f32..=1.0, -30.0f32..30.0),
        v2x_objs in prop::collection::vec(fields(1300.0), 0..=8),
        sensor_objs in prop::collection::vec(fields(300.0), 0..=8),
        counter in 0u8..16,
    ) {
        let mut sent = Inputs { ego, ..Inputs::default() };
        sent.driver = DriverInputs { accelerator: pedals.0, brake_pedal: pedals.1, steering_wheel_rate: pedals.2 };
        for f in v2x_objs { sent.v2x.push(v2x(f)).unwrap(); }
        for f in sensor_objs { sent.sensor.push(sensor(f)).unwrap(); }
        let now = Instant::from_millis(NOW_MS);
        let mut adapter = Adapter::new(AdapterConfig::default());
        for frame in encode_inputs(now, &sent, counter).unwrap() {
            adapter.receive(now, &frame).unwrap();
        }
        let got = adapter.inputs(now);
        let (e, g) = (&sent.ego, &got.ego);
        prop_assert!(within(e.position.x, g.position.x, 0.01) && within(e.position.y, g.position.y, 0.01));
        // Heading: half an LSB of the binary angle, seen on the unit vector (a component
        // moves by at most the angle's error), plus a few ULPs of π for atan2f and sincosf.
        let lsb = core::f32::consts::TAU / 65536.0;
        let eps = 8.0 * f32::EPSILON * core::f32::consts::PI;
        prop_assert!(
            within_eps(e.heading.x, g.heading.x, lsb, eps) && within_eps(e.heading.y, g.heading.y, lsb, eps),
            "heading {:?} vs {:?}", e.heading, g.heading
        );
        prop_assert!(within(e.speed, g.speed, 0.01) && within(e.accel, g.accel, 0.01));
        prop_assert!(within(e.yaw_rate, g.yaw_rate, 0.002) && within(e.steering_angle, g.steering_angle, 0.001));
        let (d, h) = (&sent.driver, &got.driver);
        prop_assert!(within(d.accelerator, h.accelerator, 0.001) && within(d.brake_pedal, h.brake_pedal, 0.001));
        prop_assert!(within(d.steering_wheel_rate, h.steering_wheel_rate, 0.001));
        assert_objects!(sent.v2x, got.v2x);
        assert_objects!(sent.sensor, got.sensor);
        prop_assert_eq!(adapter.counters().rejected_frames(), 0);
        prop_assert_eq!(adapter.fault_state(now), FaultState::Ok);
    }

    /// `Outputs` → `BrakeRequest` frame → the actuator's request: the same within half an LSB.
    #[test]
    fn brake_request_round_trips(level in 0u8..3, decel in 0.0f32..=20.0, jerk in 0.0f32..=100.0, counter in 0u8..16) {
        let level = [BrakeLevel::None, BrakeLevel::Partial, BrakeLevel::Emergency][usize::from(level)];
        let out = Outputs {
            request: BrakeRequest { level, target_decel: decel, jerk },
            diagnostics: Diagnostics::default(),
        };
        let frames = encode_outputs(&out, FaultState::Degraded, counter).unwrap();
        let cmd = actuator::decode(&frames.brake_request).unwrap();
        prop_assert_eq!(cmd.request.level, level);
        prop_assert_eq!(cmd.fault, FaultState::Degraded);
        prop_assert!(within(cmd.request.target_decel, decel, 0.01) && within(cmd.request.jerk, jerk, 0.1));
    }
}

/// The requests the controller actually makes are carried exactly.
#[test]
fn controller_requests_are_exact() {
    for (level, decel) in [(BrakeLevel::Partial, 4.0), (BrakeLevel::Emergency, 9.0)] {
        let request = BrakeRequest {
            level,
            target_decel: decel,
            jerk: 45.0,
        };
        let out = Outputs {
            request,
            diagnostics: Diagnostics::default(),
        };
        let frames = encode_outputs(&out, FaultState::Ok, 0).unwrap();
        assert_eq!(
            actuator::decode(&frames.brake_request).unwrap().request,
            request
        );
    }
}

/// The object list's timestamps are reconstructed as list cycle − age, exactly to the ms.
#[test]
fn timestamps_are_reconstructed_from_age() {
    let now = Instant::from_millis(NOW_MS);
    let mut sent = Inputs::default();
    sent.v2x
        .push(v2x((
            1,
            300,
            (9.0, 12.0),
            (-8.0, 0.0),
            (4.6, 1.8),
            ObjectClass::Car,
        )))
        .unwrap();
    let mut adapter = Adapter::new(AdapterConfig::default());
    for frame in encode_inputs(now, &sent, 0).unwrap() {
        adapter.receive(now, &frame).unwrap();
    }
    let got = adapter.inputs(now);
    assert_eq!(got.v2x[0].timestamp, Instant::from_millis(NOW_MS - 300));
    assert_eq!((got.v2x[0].length, got.v2x[0].width), (4.6, 1.8));
}
