//! What the controller is told each slot: the ego's state now, and the V2X and sensor
//! reports of what was seen one detection delay ago.

use crate::model::config::OpponentKind;
use crate::link::harness::Harness;
use crate::model::geometry::{direction, Vector2};
use crate::model::others::{Others, ONCOMING_V2X_ID};
use crate::model::sensors::Sensor;
use crate::model::vehicle::Vehicle;
use crate::model::World;
use controller::geometry::Vec2;
use controller::io::{EgoState, Inputs, ObjectClass, SensorObject, V2xObject};
use controller::time::Instant;
use controller::MAX_SENSOR_OBJECTS;

/// Id of the opponent in the V2X list (its station id).
pub const V2X_ID: u16 = 100;
/// Id of the opponent in the sensor list (the fusion unit's track id).
pub const SENSOR_ID: u16 = 1;

/// The reports of one slot, kept until their delay has passed.
#[derive(Clone, Copy, Debug, Default)]
struct Seen {
    v2x: Option<V2xObject<f32>>,
    sensor: Option<SensorObject<f32>>,
}

/// The reports of the last slots, long enough for the longer of the two delays.
#[derive(Clone, Debug)]
pub(crate) struct Reports {
    ring: Vec<Seen>,
    v2x_delay: usize,
    sensor_delay: usize,
    /// The CAM chain's objects of this slot (chain profiles: the on-board unit's, undelayed).
    v2x_now: crate::link::v2x_feed::V2xList,
    /// What the sources saw of the world's other road users (when it has some), and what
    /// senses them: the onboard set, and the V2X sector for an ideal V2X.
    others: Option<OthersSeen>,
    onboard: Sensor,
    ideal_v2x: Option<Sensor>,
    slot_us: i64,
}

impl Reports {
    pub(crate) fn new(h: &Harness) -> Reports {
        let len = h.v2x_delay().max(h.sensor_delay()) + 1;
        Reports {
            ring: vec![Seen::default(); len],
            v2x_delay: h.v2x_delay(),
            sensor_delay: h.sensor_delay(),
            v2x_now: crate::link::v2x_feed::V2xList::new(),
            others: None,
            onboard: *h.onboard(),
            ideal_v2x: h.uses_ideal_v2x().then(|| *h.v2x()),
            slot_us: h.slot_us(),
        }
    }

    /// Keeps the messages of what each source saw of the opponent in slot `k`.
    pub(crate) fn record(
        &mut self,
        k: usize,
        v2x: Option<V2xObject<f32>>,
        sensor: Option<SensorObject<f32>>,
    ) {
        let n = self.ring.len();
        self.ring[k % n] = Seen { v2x, sensor };
    }

    /// The CAM chain's objects for the slot being filled next (delivered as they are).
    pub(crate) fn set_v2x_now(&mut self, v2x: crate::link::v2x_feed::V2xList) {
        self.v2x_now = v2x;
    }

    /// Slot `k`'s inputs: the ego now, and what was seen one delay ago (the chain's object
    /// as the on-board unit holds it now). The world's other road users, if any, are sensed
    /// here, in the slot's world `w`, and delivered after the opponent.
    pub(crate) fn fill(&mut self, inputs: &mut Inputs<f32>, k: usize, w: &World, decel: f64) {
        if let Some(others) = &w.others {
            let ring = self.ring.len();
            let seen = self.others.get_or_insert_with(|| OthersSeen::new(ring, 1));
            let stamp = Instant::from_micros(k as i64 * self.slot_us);
            seen.sense(
                k,
                stamp,
                w,
                others,
                self.ideal_v2x.as_ref(),
                std::slice::from_ref(&self.onboard),
                &[true],
            );
        }
        let n = self.ring.len();
        inputs.ego = ego_state(w, decel);
        inputs.v2x.clear();
        inputs.sensor.clear();
        for m in &self.v2x_now {
            let _ = inputs.v2x.push(*m);
        }
        if k >= self.v2x_delay {
            if let Some(m) = self.ring[(k - self.v2x_delay) % n].v2x {
                let _ = inputs.v2x.push(m);
            }
        }
        if k >= self.sensor_delay {
            if let Some(m) = self.ring[(k - self.sensor_delay) % n].sensor {
                let _ = inputs.sensor.push(m);
            }
        }
        if let Some(seen) = &self.others {
            seen.deliver(inputs, k, self.v2x_delay, self.sensor_delay, 0);
        }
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
    /// ideal V2X), every parked and oncoming car through each sensor `wanted`.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn sense(
        &mut self,
        k: usize,
        stamp: Instant,
        w: &World,
        others: &Others,
        ideal_v2x: Option<&Sensor>,
        sensors: &[Sensor],
        wanted: &[bool],
    ) {
        let slot = self.at(k);
        self.v2x[slot] = match (ideal_v2x, &others.oncoming) {
            (Some(s), Some(car)) if s.sees(&w.ego, car, &[]) => Some(V2xObject {
                id: ONCOMING_V2X_ID,
                ..v2x_message_of(car, stamp, ObjectClass::Car)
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
                let _ = list.push(sensor_message_of(w, &car, id, stamp, ObjectClass::Car));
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

/// The V2X message of a car's true state at `stamp`.
fn v2x_message_of(v: &Vehicle, stamp: Instant, class: ObjectClass) -> V2xObject<f32> {
    V2xObject {
        id: V2X_ID,
        timestamp: stamp,
        position: v32(&v.center.coords),
        velocity: v32(&v.velocity()),
        length: v.shape.length_m as f32,
        width: v.shape.width_m as f32,
        class,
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
    V2xObject {
        id: V2X_ID,
        timestamp: stamp,
        position: v32(&w.opp.center.coords),
        velocity: v32(&w.opp.velocity()),
        length: w.opp.shape.length_m as f32,
        width: w.opp.shape.width_m as f32,
        class,
    }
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
