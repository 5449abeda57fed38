//! The synthetic full-load cycle the cost budget is measured on: every list at capacity and
//! every object on a collision course, so each of the step's collision predictions runs to
//! the end instead of leaving early. Every object carries its details (the V2X objects'
//! reported motion, confidences and origin, the sensor objects' acceleration and existence),
//! so the bus carries every detail frame and the adapter decodes all of them.

use controller::geometry::Vec2;
use controller::io::{
    Confidence, EgoState, Ellipse, Inputs, ObjectClass, ReportedMotion, SensorObject, StationType,
    V2xMessage, V2xObject, V2xOrigin,
};
use controller::time::Instant;
use controller::{MAX_SENSOR_OBJECTS, MAX_V2X_OBJECTS};

/// The `now` of the full-load cycle.
pub const NOW: Instant = Instant::from_millis(1_000);
/// Ego speed (m/s), driving north from the origin.
const EGO_SPEED: f32 = 15.0;
/// Speed of every opponent (m/s) across the ego's path.
const OPPONENT_SPEED: f32 = 10.0;
/// Where the nearest opponent crosses the ego's path, and the spacing of the others (m).
const FIRST_CROSSING: f32 = 8.0;
const CROSSING_SPACING: f32 = 2.5;
/// Ages of the reports, as the SIL's detection delays make them (s): every object is
/// extrapolated.
const V2X_AGE_S: f32 = 0.3;
const SENSOR_AGE_S: f32 = 0.2;
/// The CAM's 95 % confidences of a car with a good GNSS fix, the ellipse along the road and
/// smaller across it (assumption: typical of an automotive receiver without RTK, within the
/// ranges of ETSI TS 102 894-2 `PosConfidenceEllipse`, `SpeedConfidence`,
/// `HeadingConfidence`).
const SEMI_MAJOR_M: f32 = 2.5;
const SEMI_MINOR_M: f32 = 1.0;
const SPEED_CONF_MPS: f32 = 0.1;
const HEADING_CONF_RAD: f32 = 2.0 * core::f32::consts::PI / 180.0;
/// A tracker's longitudinal acceleration of a car cruising (m/s²) and its existence
/// probability of a confirmed track (assumption).
const SENSOR_ACCEL: f32 = -0.3;
const EXISTENCE: f32 = 0.98;

/// How the sensor objects relate to the V2X objects in a full-load cycle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Mix {
    /// Each sensor object is the same road user as one V2X object: 8 fused tracks.
    Associated,
    /// Sensor objects come from the other side: 16 candidates, 8 dropped at capacity.
    Distinct,
}

/// Both mixes: the budget is the worse of the two.
pub const MIXES: [Mix; 2] = [Mix::Associated, Mix::Distinct];

/// A cycle with [`MAX_V2X_OBJECTS`] V2X and [`MAX_SENSOR_OBJECTS`] sensor objects, every one
/// of them on a collision course with the ego within the prediction horizon, at [`NOW`].
///
/// ```
/// use fw_app::load::{full_load, Mix, NOW};
/// let inputs = full_load(Mix::Distinct);
/// assert_eq!((inputs.v2x.len(), inputs.sensor.len()), (8, 8));
/// assert!(inputs.sensor.iter().all(|o| o.timestamp < NOW));
/// ```
pub fn full_load(mix: Mix) -> Inputs {
    let mut inputs = Inputs {
        ego: EgoState {
            heading: Vec2::new(0.0, 1.0),
            speed: EGO_SPEED,
            ..EgoState::default()
        },
        ..Inputs::default()
    };
    for i in 0..MAX_V2X_OBJECTS {
        let _ = inputs.v2x.push(v2x_opponent(i));
    }
    let side = match mix {
        Mix::Associated => 1.0,
        Mix::Distinct => -1.0,
    };
    for i in 0..MAX_SENSOR_OBJECTS {
        let _ = inputs.sensor.push(sensor_opponent(i, side));
    }
    inputs
}

/// The period of consecutive full-load cycles (µs): the task's 10 ms.
const PERIOD_US: i64 = 10_000;

/// Turns a full-load cycle (its `now` and inputs) into the next one: `now` and every report's
/// stamp one period later, so every report keeps its age. So each cycle brings a new report
/// of every object: from the second cycle on, the improved mode knows every object's
/// deceleration (0: they keep their speed) and predicts every one of them, as the paper mode
/// does from the first. (With the stamps held it never learns one: its sensor objects wait
/// for a second report and are never predicted, less than the mode's real worst case.)
///
/// ```
/// use fw_app::load::{full_load, next_cycle, Mix, NOW};
/// let (mut now, mut inputs) = (NOW, full_load(Mix::Associated));
/// let age = now.micros() - inputs.v2x[0].timestamp.micros();
/// next_cycle(&mut now, &mut inputs);
/// next_cycle(&mut now, &mut inputs);
/// assert_eq!(now.micros(), NOW.micros() + 20_000);
/// assert_eq!(now.micros() - inputs.v2x[0].timestamp.micros(), age);
/// assert_eq!(inputs.v2x[0].position, full_load(Mix::Associated).v2x[0].position);
/// ```
pub fn next_cycle(now: &mut Instant, inputs: &mut Inputs) {
    for o in inputs.v2x.iter_mut() {
        later(&mut o.timestamp);
    }
    for o in inputs.sensor.iter_mut() {
        later(&mut o.timestamp);
    }
    later(now);
}

/// `t` one period later. Not inlined: [`next_cycle`]'s loops stay loops in the PIL image's
/// flash (inlined and unrolled, they took 0.5 KB).
#[inline(never)]
fn later(t: &mut Instant) {
    *t = Instant::from_micros(t.micros() + PERIOD_US);
}

/// Where opponent `i` crosses the ego's path (m north of the ego) and how far east of the
/// crossing it is now (m): both reach the crossing point at the same time.
fn crossing(i: usize) -> (f32, f32) {
    let y = FIRST_CROSSING + CROSSING_SPACING * i as f32;
    (y, OPPONENT_SPEED * y / EGO_SPEED)
}

/// Opponent `i`, coming from the east, reported over V2X (local frame), as it was
/// [`V2X_AGE_S`] ago.
fn v2x_opponent(i: usize) -> V2xObject {
    let (y, x) = crossing(i);
    V2xObject {
        id: 100 + i as u16,
        timestamp: before_now(V2X_AGE_S),
        position: Vec2::new(x + OPPONENT_SPEED * V2X_AGE_S, y),
        velocity: Vec2::new(-OPPONENT_SPEED, 0.0),
        length: 4.6,
        width: 1.8,
        class: ObjectClass::Car,
        // Driving west at constant speed, as its CAM says; every other one reported by a
        // roadside unit's CPM instead.
        motion: ReportedMotion {
            heading: Some(Vec2::new(-1.0, 0.0)),
            yaw_rate: Some(0.0),
            accel: Some(0.0),
        },
        confidence: Confidence {
            position: Some(Ellipse {
                semi_major: SEMI_MAJOR_M,
                semi_minor: SEMI_MINOR_M,
                major_axis: Vec2::new(-1.0, 0.0),
            }),
            speed: Some(SPEED_CONF_MPS),
            heading: Some(HEADING_CONF_RAD),
        },
        origin: if i % 2 == 0 {
            V2xOrigin {
                message: V2xMessage::Cam,
                sender: StationType::PassengerCar,
            }
        } else {
            V2xOrigin {
                message: V2xMessage::Cpm,
                sender: StationType::RoadSideUnit,
            }
        },
    }
}

/// Opponent `i` seen by the onboard sensors (ego frame: x forward = north, y left = west), as
/// it was [`SENSOR_AGE_S`] ago; `side` +1 is the V2X opponent itself, −1 its mirror image
/// coming from the west.
fn sensor_opponent(i: usize, side: f32) -> SensorObject {
    let (forward, east) = crossing(i);
    // Velocity relative to the ego: the opponent's (∓v, 0) minus the ego's (0, v_ego).
    let velocity = Vec2::new(-EGO_SPEED, side * OPPONENT_SPEED);
    let now_pos = Vec2::new(forward, -side * east);
    SensorObject {
        id: 200 + i as u16,
        timestamp: before_now(SENSOR_AGE_S),
        position: now_pos - velocity * SENSOR_AGE_S,
        velocity,
        length: 4.6,
        width: 1.8,
        class: ObjectClass::Car,
        accel: Some(SENSOR_ACCEL),
        existence: Some(EXISTENCE),
    }
}

fn before_now(age_s: f32) -> Instant {
    Instant::from_micros(NOW.micros() - (age_s * 1.0e6) as i64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use controller::io::BrakeLevel;
    use controller::params::Params;
    use controller::Controller;

    fn step(inputs: &Inputs) -> controller::io::Outputs {
        Controller::new(Params::default().validate().unwrap()).step(NOW, inputs)
    }

    #[test]
    fn the_full_load_goes_out_as_61_frames_and_every_detail_arrives() {
        use brake_can_bridge::adapter::{Adapter, AdapterConfig};
        use brake_can_bridge::encode::VehicleEncoder;
        for mix in MIXES {
            let sent = full_load(mix);
            let frames = VehicleEncoder::new().encode_cycle(NOW, &sent).unwrap();
            assert_eq!(frames.len(), 61);
            assert!(frames.len() <= crate::can_io::MAX_FRAMES_PER_CYCLE);
            let mut adapter = Adapter::new(AdapterConfig::default());
            for f in &frames {
                adapter.receive(NOW, f).unwrap();
            }
            let got = adapter.inputs(NOW);
            assert_eq!((got.v2x.len(), got.sensor.len()), (8, 8));
            for (a, b) in sent.v2x.iter().zip(got.v2x.iter()) {
                assert_eq!(b.origin, a.origin);
                let (e, f) = (
                    a.confidence.position.unwrap(),
                    b.confidence.position.unwrap(),
                );
                assert_eq!((f.semi_major, f.semi_minor), (e.semi_major, e.semi_minor));
                assert!((f.major_axis - e.major_axis).norm() < 1e-3);
                assert!((b.motion.heading.unwrap() - a.motion.heading.unwrap()).norm() < 1e-3);
                assert_eq!((b.motion.yaw_rate, b.motion.accel), (Some(0.0), Some(0.0)));
                assert!((b.confidence.heading.unwrap() - HEADING_CONF_RAD).abs() < 1e-3);
                assert_eq!(b.confidence.speed, Some(SPEED_CONF_MPS));
            }
            for s in got.sensor.iter() {
                assert_eq!(
                    (s.accel, s.existence),
                    (Some(SENSOR_ACCEL), Some(EXISTENCE))
                );
            }
        }
    }

    #[test]
    fn every_v2x_object_alone_is_a_predicted_crash() {
        let full = full_load(Mix::Associated);
        for o in full.v2x.iter() {
            let mut one = Inputs {
                ego: full.ego,
                ..Inputs::default()
            };
            one.v2x.push(*o).unwrap();
            let out = step(&one);
            assert!(out.diagnostics.partial.threat, "v2x {}", o.id);
            assert_eq!(out.diagnostics.counters.total_rejected(), 0);
        }
    }

    #[test]
    fn every_sensor_object_alone_is_a_predicted_crash_for_both_stages() {
        for mix in MIXES {
            let full = full_load(mix);
            for o in full.sensor.iter() {
                let mut one = Inputs {
                    ego: full.ego,
                    ..Inputs::default()
                };
                one.sensor.push(*o).unwrap();
                let out = step(&one);
                assert!(out.diagnostics.partial.threat, "{mix:?} sensor {}", o.id);
                assert!(out.diagnostics.emergency.threat, "{mix:?} sensor {}", o.id);
            }
        }
    }

    #[test]
    fn associated_mix_fuses_into_eight_tracks_and_brakes_at_once() {
        let out = step(&full_load(Mix::Associated));
        let d = out.diagnostics;
        assert_eq!((d.tracks, d.sensor_objects), (8, 8));
        assert_eq!(d.counters.dropped_at_capacity, 0);
        assert_eq!(out.request.level, BrakeLevel::Emergency);
        assert_eq!(d.critical.map(|c| c.sources.bits()), Some(0b11));
    }

    #[test]
    fn distinct_mix_fills_the_track_list_and_drops_the_farthest_eight() {
        let out = step(&full_load(Mix::Distinct));
        let d = out.diagnostics;
        assert_eq!((d.tracks, d.sensor_objects), (8, 8));
        assert_eq!(d.counters.dropped_at_capacity, 8);
        assert_eq!(d.counters.total_rejected(), 0);
        assert_eq!(out.request.level, BrakeLevel::Emergency);
    }
}
