//! What the controller is told each slot: the ego's state now, and the V2X and sensor
//! reports of what was seen one detection delay ago. The delay line (`Sightings`) holds
//! what each distinct source saw, so that the configurations of a cohort read it together.

use crate::link::harness::Harness;
use crate::link::station::station_type;
use crate::link::tracker::Tracks;
use crate::model::config::OpponentKind;
use crate::model::config::TrackerConfig;
use crate::model::geometry::{direction, Vector2};
use crate::model::others::{Others, ONCOMING_V2X_ID};
use crate::model::sensors::Sensor;
use crate::model::vehicle::Vehicle;
use crate::model::World;
use controller::geometry::Vec2;
use controller::io::{
    EgoState, Inputs, ObjectClass, ReportedMotion, SensorObject, StationType, V2xMessage,
    V2xObject, V2xOrigin,
};
use controller::time::Instant;
use controller::MAX_SENSOR_OBJECTS;

/// Id of the opponent in the V2X list (its station id).
pub const V2X_ID: u16 = 100;
/// Id of the opponent in the sensor list (the fusion unit's track id).
pub const SENSOR_ID: u16 = 1;

/// What every source saw over the delay line: V2X and each distinct onboard sensor.
#[derive(Clone, Debug)]
pub(crate) struct Sightings {
    pub(crate) v2x: Vec<Option<V2xObject<f32>>>,
    pub(crate) onboard: Vec<Option<SensorObject<f32>>>,
    pub(crate) sensors: usize,
    /// What they saw of the world's other road users, if it has some.
    pub(crate) others: Option<OthersSeen>,
    /// Each onboard sensor's tracker.
    pub(crate) tracks: Vec<Tracks>,
}

impl Sightings {
    /// Room for at least `ring` slots: a power of two, so that a slot's place is a mask
    /// rather than a division.
    pub(crate) fn new(ring: usize, tracks: Vec<Tracks>, others: bool) -> Sightings {
        let ring = ring.next_power_of_two();
        let sensors = tracks.len();
        Sightings {
            v2x: vec![None; ring],
            onboard: vec![None; ring * sensors],
            sensors,
            others: others.then(|| OthersSeen::new(ring, sensors)),
            tracks,
        }
    }

    /// Slot `k`'s place in the ring.
    pub(crate) fn at(&self, k: usize) -> usize {
        k & (self.v2x.len() - 1)
    }

    pub(crate) fn v2x(&self, k: usize) -> Option<V2xObject<f32>> {
        self.v2x[self.at(k)]
    }

    pub(crate) fn onboard(&self, k: usize, s: usize) -> Option<SensorObject<f32>> {
        self.onboard[self.at(k) * self.sensors + s]
    }

    /// What each source delivers in slot `k` (what [`fill`] would put in the lists; the
    /// delays are the world's, the same for every configuration).
    pub(crate) fn delivered(&self, h: &Harness, k: usize) -> Delivered {
        let mut d = Delivered {
            v2x: k >= h.v2x_delay() && self.v2x(k - h.v2x_delay()).is_some(),
            onboard: [false; MAX_SENSORS],
        };
        if k >= h.sensor_delay() {
            let row = self.at(k - h.sensor_delay()) * self.sensors;
            for (s, seen) in d.onboard.iter_mut().enumerate().take(self.sensors) {
                *seen = self.onboard[row + s].is_some();
            }
        }
        if let Some(o) = &self.others {
            // Whether a member takes the ideal V2X is its own (`Harness::uses_ideal_v2x`).
            d.v2x |= o.delivers(k, Some(h.v2x_delay()), usize::MAX, 0);
            for (s, seen) in d.onboard.iter_mut().enumerate().take(self.sensors) {
                *seen |= o.delivers(k, None, h.sensor_delay(), s);
            }
        }
        d
    }
}

/// Which sources deliver an object in one slot: V2X, and each distinct onboard sensor (up to
/// [`MAX_SENSORS`]; beyond, a sensor counts as delivering, which only costs a step).
pub(crate) struct Delivered {
    v2x: bool,
    onboard: [bool; MAX_SENSORS],
}

/// Distinct onboard sensors whose deliveries are precomputed per slot (the paper has three).
pub(crate) const MAX_SENSORS: usize = 8;

impl Delivered {
    /// Whether the ideal V2X delivers an object ([`fill`] puts one in the V2X list of a
    /// configuration that takes it); when not, that list stays empty.
    pub(crate) fn ideal_v2x(&self) -> bool {
        self.v2x
    }

    /// Whether any source delivers an object, to a cohort with `sensors` onboard sensors.
    pub(crate) fn anything(&self, sensors: usize) -> bool {
        self.v2x || sensors > MAX_SENSORS || self.onboard.iter().take(sensors).any(|&d| d)
    }

    /// Whether onboard sensor `sensor` delivers an object ([`fill`] puts one in the sensor
    /// list of a configuration with it); when not, that list stays empty.
    pub(crate) fn sensor(&self, sensor: usize) -> bool {
        self.onboard.get(sensor).is_none_or(|&d| d)
    }
}

/// A member's inputs of slot `k`: the ego (already in `inputs`), and what its own sources saw
/// one delay ago.
pub(crate) fn fill(
    inputs: &mut Inputs<f32>,
    seen: &Sightings,
    h: &Harness,
    sensor: usize,
    k: usize,
) {
    inputs.v2x.clear();
    inputs.sensor.clear();
    if h.uses_ideal_v2x() && k >= h.v2x_delay() {
        if let Some(m) = seen.v2x(k - h.v2x_delay()) {
            let _ = inputs.v2x.push(m);
        }
    }
    if k >= h.sensor_delay() {
        if let Some(m) = seen.onboard(k - h.sensor_delay(), sensor) {
            let _ = inputs.sensor.push(m);
        }
    }
    if let Some(o) = &seen.others {
        // An ideal V2X only: a chain's oncoming car comes with the chain's objects.
        let v2x_delay = if h.uses_ideal_v2x() {
            h.v2x_delay()
        } else {
            usize::MAX
        };
        o.deliver(inputs, k, v2x_delay, h.sensor_delay(), sensor);
    }
}

/// What a slot's sensor reports of the other road users hold (the controller's list).
pub(crate) type SensorList = heapless::Vec<SensorObject<f32>, MAX_SENSOR_OBJECTS>;

/// What the sources saw of the world's other road users over the delay line: the ideal V2X
/// of the oncoming car, and each onboard sensor's reports (nearest first, as many as the
/// controller's list holds).
#[derive(Clone, Debug)]
pub(crate) struct OthersSeen {
    v2x: Vec<Option<V2xObject<f32>>>,
    onboard: Vec<SensorList>,
    sensors: usize,
}

impl OthersSeen {
    /// Room for at least `ring` slots of `sensors` sensors.
    pub(crate) fn new(ring: usize, sensors: usize) -> OthersSeen {
        let ring = ring.next_power_of_two();
        OthersSeen {
            v2x: vec![None; ring],
            onboard: vec![SensorList::new(); ring * sensors],
            sensors,
        }
    }

    fn at(&self, k: usize) -> usize {
        k & (self.v2x.len() - 1)
    }

    /// Senses slot `k` of `w`: the oncoming car through `ideal_v2x` (when some member has the
    /// ideal V2X), every parked and oncoming car through each sensor `wanted` and its tracker
    /// (`tracks`, `tracker`; slots of `dt` seconds).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn sense(
        &mut self,
        (k, stamp, dt): (usize, Instant, f64),
        w: &World,
        others: &Others,
        ideal_v2x: Option<&Sensor>,
        sensors: &[Sensor],
        wanted: &[bool],
        (tracks, tracker): (&mut [Tracks], &TrackerConfig),
    ) {
        let slot = self.at(k);
        self.v2x[slot] = match (ideal_v2x, &others.oncoming) {
            (Some(s), Some(car)) if s.sees(&w.ego, car, &[]) => Some(V2xObject {
                id: ONCOMING_V2X_ID,
                ..v2x_message_of(car, 0.0, stamp, ObjectClass::Car)
            }),
            _ => None,
        };
        for (s, sensor) in sensors.iter().enumerate() {
            let list = &mut self.onboard[slot * self.sensors + s];
            list.clear();
            if !wanted[s] {
                continue;
            }
            for (id, car) in others.seen_by::<MAX_SENSOR_OBJECTS>(sensor, &w.ego) {
                let m = sensor_message_of(w, &car, id, stamp, ObjectClass::Car);
                // Parked and oncoming cars keep their speed.
                let _ = list.push(tracks[s].report(tracker, k, dt, 0.0, m));
            }
        }
    }

    /// Whether anything reaches a configuration with sensor `s` in slot `k` (its delays).
    pub(crate) fn delivers(
        &self,
        k: usize,
        v2x_delay: Option<usize>,
        sensor_delay: usize,
        s: usize,
    ) -> bool {
        v2x_delay.is_some_and(|d| k >= d && self.v2x[self.at(k - d)].is_some())
            || (k >= sensor_delay
                && !self.onboard[self.at(k - sensor_delay) * self.sensors + s].is_empty())
    }

    /// Appends what was seen one delay ago to `inputs` (the V2X only for an ideal V2X).
    pub(crate) fn deliver(
        &self,
        inputs: &mut Inputs<f32>,
        k: usize,
        v2x_delay: usize,
        sensor_delay: usize,
        s: usize,
    ) {
        if k >= v2x_delay {
            if let Some(m) = self.v2x[self.at(k - v2x_delay)] {
                let _ = inputs.v2x.push(m);
            }
        }
        if k >= sensor_delay {
            for m in &self.onboard[self.at(k - sensor_delay) * self.sensors + s] {
                let _ = inputs.sensor.push(*m);
            }
        }
    }
}

/// The ideal V2X message of a car's true state at `stamp` (`accel` its longitudinal
/// acceleration): what a CAM says of it, exactly; no confidence is stated.
fn v2x_message_of(v: &Vehicle, accel: f64, stamp: Instant, class: ObjectClass) -> V2xObject<f32> {
    V2xObject {
        id: V2X_ID,
        timestamp: stamp,
        position: v32(&v.center.coords),
        velocity: v32(&v.velocity()),
        length: v.shape.length_m as f32,
        width: v.shape.width_m as f32,
        class,
        motion: ReportedMotion {
            heading: Some(v32(&direction(&v.heading))),
            // The paper's paths are straight.
            yaw_rate: Some(0.0),
            accel: Some(accel as f32),
        },
        confidence: Default::default(),
        origin: cam_of(class),
    }
}

/// The origin of an ideal V2X object: the CAM of its own station.
fn cam_of(class: ObjectClass) -> V2xOrigin {
    let kind = match class {
        ObjectClass::Bicycle => OpponentKind::Bicycle,
        _ => OpponentKind::Car,
    };
    V2xOrigin {
        message: V2xMessage::Cam,
        sender: StationType::from_value(station_type(kind)).unwrap_or_default(),
    }
}

/// The sensor message of another road user `v`: relative to the ego's centre, in its body
/// frame, as [`sensor_message`] reports the opponent.
pub fn sensor_message_of(
    w: &World,
    v: &Vehicle,
    id: u16,
    stamp: Instant,
    class: ObjectClass,
) -> SensorObject<f32> {
    let body = w.ego.pose();
    SensorObject {
        id,
        timestamp: stamp,
        position: v32(&body.inverse_transform_point(&v.center).coords),
        velocity: v32(&body.inverse_transform_vector(&(v.velocity() - w.ego.velocity()))),
        length: v.shape.length_m as f32,
        width: v.shape.width_m as f32,
        class,
        accel: None,
        existence: None,
    }
}

fn v32(v: &Vector2<f64>) -> Vec2<f32> {
    Vec2::new(v.x as f32, v.y as f32)
}

/// The object class the controller is told for an opponent kind.
pub fn class_of(kind: OpponentKind) -> ObjectClass {
    match kind {
        OpponentKind::Car => ObjectClass::Car,
        OpponentKind::Bicycle => ObjectClass::Bicycle,
    }
}

/// The V2X message of the opponent's true state at `stamp`.
pub fn v2x_message(w: &World, stamp: Instant, class: ObjectClass) -> V2xObject<f32> {
    v2x_message_of(&w.opp, w.opp_accel(), stamp, class)
}

/// The sensor message: the opponent relative to the ego's centre, in the ego's body frame.
pub fn sensor_message(w: &World, stamp: Instant, class: ObjectClass) -> SensorObject<f32> {
    let body = w.ego.pose();
    SensorObject {
        id: SENSOR_ID,
        timestamp: stamp,
        position: v32(&body.inverse_transform_point(&w.opp.center).coords),
        velocity: v32(&body.inverse_transform_vector(&(w.opp.velocity() - w.ego.velocity()))),
        length: w.opp.shape.length_m as f32,
        width: w.opp.shape.width_m as f32,
        class,
        accel: None,
        existence: None,
    }
}

/// The ego state the controller reads: the brake's deceleration while moving.
pub fn ego_state(w: &World, decel: f64) -> EgoState<f32> {
    let accel = if w.ego.speed > 0.0 { -decel } else { 0.0 };
    EgoState {
        position: v32(&w.ego.center.coords),
        heading: v32(&direction(&w.ego.heading)),
        speed: w.ego.speed as f32,
        accel: accel as f32,
        yaw_rate: 0.0,
        steering_angle: w.ego.steering as f32,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;
    use crate::model::geometry::{heading, Point2};
    use crate::model::vehicle::Vehicle;

    fn world() -> World {
        let car = Config::default().vehicles.car;
        World {
            ego: Vehicle::new(car, Point2::new(0.0, -20.0), heading(0.0, 1.0), 10.0),
            opp: Vehicle::new(car, Point2::new(20.0, 0.0), heading(-1.0, 0.0), 10.0),
            opp_stop: None,
            others: None,
            until_ego_crosses: false,
        }
    }

    #[test]
    fn sensor_message_is_relative_in_the_body_frame() {
        let m = sensor_message(&world(), Instant::from_millis(70), ObjectClass::Car);
        // 20 m ahead, 20 m to the right (east); relative velocity 10 m/s towards the ego
        // and 10 m/s to its left (westward).
        assert_eq!(m.position, Vec2::new(20.0, -20.0));
        assert_eq!(m.velocity, Vec2::new(-10.0, 10.0));
        assert_eq!(m.timestamp, Instant::from_millis(70));
        let v = v2x_message(&world(), Instant::from_millis(70), ObjectClass::Car);
        assert_eq!(
            (v.position, v.velocity),
            (Vec2::new(20.0, 0.0), Vec2::new(-10.0, 0.0))
        );
    }

    #[test]
    fn ego_reports_the_brake_as_negative_acceleration_while_moving() {
        let mut w = world();
        assert_eq!(ego_state(&w, 4.0).accel, -4.0);
        w.ego.speed = 0.0;
        assert_eq!(
            ego_state(&w, 4.0).accel,
            0.0,
            "a stopped car does not decelerate"
        );
    }
}
