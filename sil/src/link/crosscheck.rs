//! The sensor cross-check: a V2X object that the onboard sensors should see (inside their
//! field of view and range by a margin, with no known occluder on any sight line) but that no
//! sensor object matches for [`CrossCheckConfig::cycles`] consecutive slots names its
//! station as distrusted (`v2x::misbehaviour::Check::SensorMismatch`). It catches what the
//! on-board unit's plausibility checks cannot: a ghost vehicle with a self-consistent track
//! sent by an insider with a valid certificate.
//!
//! **Why in the link layer.** The check needs three things at once: the V2X objects as the
//! ego's V2X stack hands them over, the sensors' object list of the same slot, and the map of
//! what blocks the sensors' view (the scenario's obstructions, the parked cars). The ego's
//! V2X stack in the vehicle has exactly these (its map and the fusion unit's object list);
//! in the SIL that stack is the link layer, which holds the world's geometry from
//! [`crate::model`] and what each source delivers. The on-board unit (`v2x`) sees only CAMs
//! and knows neither sensors nor map. The controller must not do it: it has no map, must stay
//! `no_std` and bounded, and its stage 1 acts on V2X objects by design; letting it weigh
//! sensor silence against V2X would blur the separation that keeps V2X data out of stage 2.
//! The verdict stays with the configuration ([`EgoCrossCheck`]): its sensors made it, and
//! configurations with other sensors share the case's on-board unit, so the station's
//! objects are dropped from this configuration's V2X list for the distrust time, before
//! they reach its controller.

use crate::model::config::SimConfig;
use crate::model::geometry::{direction, Aabb, Point2, Sector, Vector2};
use crate::model::scenarios::{Case, ScenarioGeometry};
use crate::model::sensors::Sensor;
use crate::model::vehicle::Vehicle;
use crate::model::World;
use controller::io::{SensorObject, V2xObject};
use controller::time::Instant;
use controller::{MAX_SENSOR_OBJECTS, MAX_V2X_OBJECTS};

/// The thresholds of the cross-check. None has a published source for this use; each is an
/// **assumption** with its reason.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CrossCheckConfig {
    /// Consecutive slots (10 ms each) an expected-visible V2X object may go unmatched
    /// before its station is reported. 30 (0.3 s): **assumption**, the sensors' detection
    /// delay (0.2 s, `[delays] sensor_s`) plus a fusion unit's few cycles of track
    /// confirmation.
    pub cycles: u32,
    /// How near a sensor object must be to the V2X object (both centres, the V2X object
    /// predicted to the sensor object's time) beyond its position confidence (m). 2.0:
    /// **assumption**, about half a car's length for the two sources' reference points.
    pub gate_m: f64,
    /// The V2X object's position confidence (m): added to the gate, and the radius (beyond
    /// the object's half diagonal) that must lie in view. 8.5: the radius a circular GNSS
    /// error of σ 1.5 m per axis (the urban receiver, `v2x::gnss::GnssConfig::urban`)
    /// exceeds with probability 1e−7 (5.68 σ), so that a real opponent is neither
    /// "expected" where it cannot be seen nor missed by the gate.
    pub position_confidence_m: f64,
    /// The largest acceleration of a road user (m/s²): the prediction of a V2X object over
    /// its age is off by at most ½·a·age², added to the gate. 10.0: tyre–road friction
    /// μ ≈ 1 (as the on-board unit's `max_decel_mps2`).
    pub max_accel_mps2: f64,
    /// How far inside the field of view and range every point of the object must lie (m).
    /// 3.0: **assumption**, the ego's travel during the sensor delay at 50 km/h (13.9 m/s ×
    /// 0.2 s = 2.8 m), for a caller that evaluates the view with the ego of this slot
    /// rather than of the sensors' measurement.
    pub margin_m: f64,
    /// The radius beyond the object's half diagonal that must be in view and in line of
    /// sight (m). 1.0: **assumption**, chosen by measurement: with the position confidence
    /// (8.5 m) here, an object behind the paper's parked rows or building is never "expected"
    /// until it has crossed the ego's path, so no ghost is ever flagged; 1.0 m flags ghosts
    /// as they come out of the occlusion and distrusts no genuine opponent of Table V
    /// (`sil attacks`' cost table). The gate still allows the full position confidence.
    pub visibility_margin_m: f64,
}

impl Default for CrossCheckConfig {
    fn default() -> Self {
        CrossCheckConfig {
            cycles: 30,
            gate_m: 2.0,
            position_confidence_m: 8.5,
            max_accel_mps2: 10.0,
            margin_m: 3.0,
            visibility_margin_m: 1.0,
        }
    }
}

impl CrossCheckConfig {
    /// Refuses values the check cannot work with, naming the field.
    pub fn check(&self) -> Result<(), String> {
        if self.cycles == 0 {
            return Err("crosscheck.cycles must be at least 1".into());
        }
        for (name, v) in [
            ("gate_m", self.gate_m),
            ("position_confidence_m", self.position_confidence_m),
            ("max_accel_mps2", self.max_accel_mps2),
            ("margin_m", self.margin_m),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("crosscheck.{name} must be ≥ 0 and finite, not {v}"));
            }
        }
        Ok(())
    }
}

/// A sensor object in the local frame: where the sensors saw a road user's centre, and when.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sensed {
    /// Its centre (local frame, m).
    pub position: Point2<f64>,
    /// When it was measured.
    pub at: Instant,
}

/// The sensor objects of a slot (relative to the ego, in its body frame) in the local frame,
/// with `ego` as it was when the sensors measured them (the current ego adds its travel
/// over the sensor delay as an error, which [`CrossCheckConfig::margin_m`] and the gate
/// absorb).
pub fn sensed_in_world(
    ego: &Vehicle,
    sensed: &[SensorObject<f32>],
) -> heapless::Vec<Sensed, MAX_SENSOR_OBJECTS> {
    let pose = ego.pose();
    sensed
        .iter()
        .map(|s| Sensed {
            position: pose.transform_point(&Point2::new(
                f64::from(s.position.x),
                f64::from(s.position.y),
            )),
            at: s.timestamp,
        })
        .collect()
}

/// Where a V2X object is predicted to be at `at` (its centre moved by its velocity over the
/// time since its timestamp), and that time (s, negative for a later timestamp).
fn predicted(o: &V2xObject<f32>, at: Instant) -> (Point2<f64>, f64) {
    let dt = (at.micros() - o.timestamp.micros()) as f64 * 1e-6;
    let p = Point2::new(f64::from(o.position.x), f64::from(o.position.y));
    let v = Vector2::new(f64::from(o.velocity.x), f64::from(o.velocity.y));
    (p + v * dt, dt)
}

/// One station's count of unmatched expected-visible slots.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Unseen {
    id: u16,
    slots: u32,
}

/// The cross-check of one configuration's ego: the count of consecutive unmatched slots per
/// V2X object (bounded by the controller's V2X list: an object absent from a slot's list is
/// forgotten).
#[derive(Clone, Debug)]
pub struct SensorCrossCheck {
    cfg: CrossCheckConfig,
    unseen: heapless::Vec<Unseen, MAX_V2X_OBJECTS>,
}

impl SensorCrossCheck {
    /// A cross-check with nothing counted; refuses a configuration
    /// [`CrossCheckConfig::check`] refuses.
    pub fn new(cfg: CrossCheckConfig) -> Result<SensorCrossCheck, String> {
        cfg.check()?;
        Ok(SensorCrossCheck {
            cfg,
            unseen: heapless::Vec::new(),
        })
    }

    /// Its configuration.
    pub fn config(&self) -> &CrossCheckConfig {
        &self.cfg
    }

    /// One slot: every V2X object that `expected_visible` says the sensors should see and
    /// that no `sensed` object matches counts one more slot (any other resets its count);
    /// the ids (`V2xObject::id`) whose count reaches [`CrossCheckConfig::cycles`] are
    /// returned (and counted afresh).
    pub fn slot(
        &mut self,
        v2x: &[V2xObject<f32>],
        sensed: &[Sensed],
        expected_visible: impl Fn(&V2xObject<f32>) -> bool,
    ) -> heapless::Vec<u16, MAX_V2X_OBJECTS> {
        let mut next: heapless::Vec<Unseen, MAX_V2X_OBJECTS> = heapless::Vec::new();
        let mut failed = heapless::Vec::new();
        for o in v2x.iter().take(MAX_V2X_OBJECTS) {
            let before = self
                .unseen
                .iter()
                .find(|u| u.id == o.id)
                .map_or(0, |u| u.slots);
            let missed = expected_visible(o) && !self.matched(o, sensed);
            let mut slots = if missed { before + 1 } else { 0 };
            if slots >= self.cfg.cycles {
                let _ = failed.push(o.id);
                slots = 0;
            }
            let _ = next.push(Unseen { id: o.id, slots });
        }
        self.unseen = next;
        failed
    }

    /// Whether a sensor object lies within the gate of the V2X object predicted to its time.
    fn matched(&self, o: &V2xObject<f32>, sensed: &[Sensed]) -> bool {
        sensed.iter().any(|s| {
            let (p, dt) = predicted(o, s.at);
            let gate = self.cfg.gate_m
                + self.cfg.position_confidence_m
                + 0.5 * self.cfg.max_accel_mps2 * dt * dt;
            (s.position - p).norm() <= gate
        })
    }
}

/// How long a station the cross-check flagged stays distrusted (µs): 10 s, as the on-board
/// unit's checks distrust (`v2x::misbehaviour::ChecksConfig::distrust_us`, an assumption).
pub const DISTRUST_US: i64 = 10_000_000;

/// The cross-check of one configuration with its verdicts: the V2X objects of the stations
/// it flagged are dropped from the configuration's list until their distrust ends.
#[derive(Clone, Debug)]
pub struct EgoCrossCheck {
    check: SensorCrossCheck,
    distrusted: heapless::Vec<(u16, i64), MAX_V2X_OBJECTS>,
    flagged: u32,
}

impl EgoCrossCheck {
    /// With the default thresholds.
    pub fn new() -> EgoCrossCheck {
        EgoCrossCheck {
            // The defaults pass their own check (a test says so).
            check: SensorCrossCheck {
                cfg: CrossCheckConfig::default(),
                unseen: heapless::Vec::new(),
            },
            distrusted: heapless::Vec::new(),
            flagged: 0,
        }
    }

    /// How many times a station was flagged.
    pub fn flagged(&self) -> u32 {
        self.flagged
    }

    /// One slot at `now`: drops from `v2x` the objects of distrusted stations, checks the
    /// rest against the `sensed` objects (`sensor` on `ego`, past `occluders`), and
    /// distrusts (and drops) those that fail; returns their ids.
    pub fn filter(
        &mut self,
        v2x: &mut heapless::Vec<V2xObject<f32>, MAX_V2X_OBJECTS>,
        sensed: &[SensorObject<f32>],
        (sensor, ego, occluders): (&Sensor, &Vehicle, &[Aabb]),
        now: Instant,
    ) -> heapless::Vec<u16, MAX_V2X_OBJECTS> {
        let t = now.micros();
        self.distrusted.retain(|&(_, until)| until > t);
        v2x.retain(|o| !self.distrusted.iter().any(|&(id, _)| id == o.id));
        // No object within the sensor's range: none is expected, so every count would go
        // back to 0 — the same as forgetting them, without the work.
        let apex = sensor.sector(ego).apex;
        let in_range =
            |o: &V2xObject<f32>| (predicted(o, now).0 - apex).norm() <= sensor.spec.range_m;
        if !v2x.iter().any(in_range) {
            self.check.unseen.clear();
            return heapless::Vec::new();
        }
        let seen = sensed_in_world(ego, sensed);
        let cfg = self.check.cfg;
        let expected = expected_visible(&cfg, sensor, ego, occluders, now);
        let failed = self.check.slot(v2x, &seen, expected);
        for &id in &failed {
            self.flagged += 1;
            // Bounded by the list: every failed id is one of its objects.
            let _ = self.distrusted.push((id, t + DISTRUST_US));
        }
        v2x.retain(|o| !self.distrusted.iter().any(|&(id, _)| id == o.id));
        failed
    }
}

impl Default for EgoCrossCheck {
    fn default() -> EgoCrossCheck {
        EgoCrossCheck::new()
    }
}

/// Points around the object's predicted centre that must all be in view: the centre and 16
/// on the circle of its half diagonal plus the position confidence (orientation-free, so a
/// wrong heading cannot shrink it).
const RING_POINTS: usize = 16;

/// Whether `p` lies in the sector at least `margin` inside its range and both edges.
pub fn inside_by(sector: &Sector, p: &Point2<f64>, margin: f64) -> bool {
    inside_by_half(sector, half_angle(sector), p, margin)
}

/// The sector's half opening angle (rad), for [`inside_by_half`].
fn half_angle(sector: &Sector) -> f64 {
    sector.cos_half_angle.clamp(-1.0, 1.0).acos()
}

/// [`inside_by`] with the sector's half angle computed once by the caller.
fn inside_by_half(sector: &Sector, half: f64, p: &Point2<f64>, margin: f64) -> bool {
    let d = p - sector.apex;
    let r = d.norm();
    if r > sector.range - margin {
        return false;
    }
    if sector.cos_half_angle <= -1.0 {
        return true;
    }
    let axis = direction(&sector.heading);
    let off = (d.dot(&axis) / r.max(f64::MIN_POSITIVE))
        .clamp(-1.0, 1.0)
        .acos();
    // The distance to the nearer edge ray: r·sin(half − off) while that angle is acute.
    let to_edge = half - off;
    to_edge >= 0.0 && (to_edge >= std::f64::consts::FRAC_PI_2 || r * to_edge.sin() >= margin)
}

/// The view test for [`SensorCrossCheck::slot`]: whether `sensor` on `ego` should see the
/// V2X object predicted to `at` (the sensors' measurement time): every point of a circle of
/// its half diagonal plus the position confidence inside the sector by `margin_m`, and, for
/// a sensor that obstructions block, no occluder on any sight line to them. Near the edge of
/// the view or without line of sight it is not expected, so it cannot count.
pub fn expected_visible<'a>(
    cfg: &'a CrossCheckConfig,
    sensor: &'a Sensor,
    ego: &'a Vehicle,
    occluders: &'a [Aabb],
    at: Instant,
) -> impl Fn(&V2xObject<f32>) -> bool + 'a {
    let sector = sensor.sector(ego);
    let half = half_angle(&sector);
    move |o| {
        let (c, _) = predicted(o, at);
        let half_diag = 0.5 * f64::from(o.length).hypot(f64::from(o.width));
        let radius = half_diag + cfg.visibility_margin_m;
        let ring = (0..RING_POINTS).map(|k| {
            let a = std::f64::consts::TAU * k as f64 / RING_POINTS as f64;
            c + Vector2::new(a.cos(), a.sin()) * radius
        });
        std::iter::once(c).chain(ring).all(|p| {
            inside_by_half(&sector, half, &p, cfg.margin_m)
                && !(sensor.spec.occluded && occluders.iter().any(|b| b.blocks(&sector.apex, &p)))
        })
    }
}

/// The occluders the ego's map knows in a case: the scenario's obstructions (building or
/// parked rows) and the parked cars of the parked-and-oncoming family (the ego's sensors see
/// them).
pub fn known_occluders(case: &Case, cfg: &SimConfig, world: &World) -> Vec<Aabb> {
    let mut boxes = case.scenario.obstructions(&cfg.obstruction);
    if let Some(others) = &world.others {
        boxes.extend(others.parked(&world.ego).map(|p| p.footprint));
    }
    boxes
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::link::inputs::sensor_message_of;
    use crate::model::geometry::heading;
    use controller::geometry::Vec2;
    use controller::io::ObjectClass;

    /// The ego at (0, −20) heading north at 10 m/s, the mid sensor (120°, 50 m, apex at
    /// (0, −17.95)).
    fn setup() -> (SimConfig, Vehicle, Sensor) {
        let cfg = SimConfig::default();
        let ego = Vehicle::new(
            cfg.vehicles.car,
            Point2::new(0.0, -20.0),
            heading(0.0, 1.0),
            10.0,
        );
        let mid = Sensor::new(cfg.sensors.mid);
        (cfg, ego, mid)
    }

    fn car(cfg: &SimConfig, x: f64, y: f64) -> Vehicle {
        Vehicle::new(cfg.vehicles.car, Point2::new(x, y), heading(-1.0, 0.0), 8.0)
    }

    fn v2x_of(v: &Vehicle, id: u16, at: Instant) -> V2xObject<f32> {
        let vel = v.velocity();
        V2xObject {
            id,
            timestamp: at,
            position: Vec2::new(v.center.x as f32, v.center.y as f32),
            velocity: Vec2::new(vel.x as f32, vel.y as f32),
            length: v.shape.length_m as f32,
            width: v.shape.width_m as f32,
            class: ObjectClass::Car,
            motion: Default::default(),
            confidence: Default::default(),
            origin: Default::default(),
        }
    }

    fn building() -> [Aabb; 1] {
        [Aabb::from_corners(
            Point2::new(3.25, -6.75),
            Point2::new(1000.0, -1000.0),
        )]
    }

    fn check() -> SensorCrossCheck {
        SensorCrossCheck::new(CrossCheckConfig::default()).unwrap()
    }

    #[test]
    fn a_real_opponent_in_view_that_the_sensors_see_is_never_flagged() {
        let (cfg, ego, mid) = setup();
        let cc = CrossCheckConfig::default();
        let (mut x, mut blind) = (check(), check());
        let (mut expected, mut unseen) = (0, 0);
        let w = World {
            ego,
            opp: car(&cfg, 14.0, 10.0),
            opp_stop: None,
            others: None,
            until_ego_crosses: false,
        };
        for k in 0..200_i64 {
            let now = Instant::from_millis(10 * k);
            let mut opp = w.opp;
            opp.drive(0.08 * k as f64);
            // The V2X object 0.3 s old and 2 m off (GNSS), the sensors' of now.
            let mut v = v2x_of(&opp, 100, now);
            v.timestamp = Instant::from_millis(10 * k - 300);
            v.position.x += (8.0 * 0.3 + 2.0) as f32;
            let world = World { opp, ..w };
            let seen = mid.sees(&ego, &opp, &[]);
            let s = [sensor_message_of(&world, &opp, 1, now, ObjectClass::Car)];
            let sensed = sensed_in_world(&ego, if seen { &s[..] } else { &[] });
            let vis = expected_visible(&cc, &mid, &ego, &[], now);
            expected += u32::from(vis(&v));
            assert!(x.slot(&[v], &sensed, &vis).is_empty(), "slot {k}");
            // The same object unseen would be counted: the match is what keeps it trusted.
            unseen += u32::from(!blind.slot(&[v], &[], &vis).is_empty());
        }
        assert!(expected >= 150, "expected visible in {expected} slots only");
        assert_eq!(unseen, expected / cc.cycles);
    }

    #[test]
    fn a_ghost_in_open_view_is_flagged_after_exactly_n_cycles() {
        let (cfg, ego, mid) = setup();
        let cc = CrossCheckConfig::default();
        let ghost = car(&cfg, 0.0, 10.0);
        let mut x = check();
        let now = Instant::from_millis(0);
        assert!(expected_visible(&cc, &mid, &ego, &[], now)(&v2x_of(
            &ghost, 7, now
        )));
        for k in 1..=2 * cc.cycles {
            let failed = x.slot(
                &[v2x_of(&ghost, 7, now)],
                &[],
                expected_visible(&cc, &mid, &ego, &[], now),
            );
            if k % cc.cycles == 0 {
                assert_eq!(failed.as_slice(), &[7], "slot {k}");
            } else {
                assert!(failed.is_empty(), "slot {k}");
            }
        }
        // A sensor object elsewhere does not help; one at the ghost resets the count.
        let far = [Sensed {
            position: Point2::new(20.0, 20.0),
            at: now,
        }];
        let at_ghost = [Sensed {
            position: Point2::new(1.0, 10.0),
            at: now,
        }];
        let vis = || expected_visible(&cc, &mid, &ego, &[], now);
        for _ in 0..cc.cycles - 1 {
            assert!(x.slot(&[v2x_of(&ghost, 7, now)], &far, vis()).is_empty());
        }
        assert!(x
            .slot(&[v2x_of(&ghost, 7, now)], &at_ghost, vis())
            .is_empty());
        for _ in 0..cc.cycles - 1 {
            assert!(x.slot(&[v2x_of(&ghost, 7, now)], &[], vis()).is_empty());
        }
        assert_eq!(
            x.slot(&[v2x_of(&ghost, 7, now)], &[], vis()).as_slice(),
            &[7]
        );
    }

    #[test]
    fn a_ghost_behind_the_building_is_never_flagged() {
        let (cfg, ego, mid) = setup();
        let cc = CrossCheckConfig::default();
        let b = building();
        // North of the building, but every sight line from the apex (0, −17.95) to its
        // centre crosses the building (at x = 3.25 the line to (12, 10) is at y = −10.4).
        let ghost = car(&cfg, 12.0, 10.0);
        assert!(!mid.sees(&ego, &ghost, &b), "the sensors cannot see it");
        let mut x = check();
        let now = Instant::from_millis(0);
        for _ in 0..3 * cc.cycles {
            let vis = expected_visible(&cc, &mid, &ego, &b, now);
            assert!(x.slot(&[v2x_of(&ghost, 7, now)], &[], vis).is_empty());
        }
        // Without the building it would be: the occluder is what keeps it quiet.
        assert!(expected_visible(&cc, &mid, &ego, &[], now)(&v2x_of(
            &ghost, 7, now
        )));
    }

    #[test]
    fn a_ghost_outside_the_sensor_range_or_near_the_edge_is_never_flagged() {
        let (cfg, ego, mid) = setup();
        let cc = CrossCheckConfig::default();
        let now = Instant::from_millis(0);
        // Straight ahead 60 m from the apex (range 50); then 45 m (within range, but its
        // circle of 2.6 + 8.5 m reaches beyond 50 − 3); then near the 60° edge.
        for ghost in [
            car(&cfg, 0.0, 42.0),
            car(&cfg, 0.0, 27.0),
            car(&cfg, 25.0, -3.0),
        ] {
            let mut x = check();
            for _ in 0..3 * cc.cycles {
                let vis = expected_visible(&cc, &mid, &ego, &[], now);
                assert!(x.slot(&[v2x_of(&ghost, 7, now)], &[], vis).is_empty());
            }
        }
    }

    #[test]
    fn inside_by_measures_the_margin_to_range_and_edges() {
        let s = Sector::new(Point2::new(0.0, 0.0), heading(0.0, 1.0), 50.0, 90.0);
        assert!(inside_by(&s, &Point2::new(0.0, 46.9), 3.0));
        assert!(!inside_by(&s, &Point2::new(0.0, 47.1), 3.0));
        // On the 45° edge ray at distance 20; 3 m inside it perpendicular.
        let u = Vector2::new(1.0, 1.0).normalize();
        let n = Vector2::new(-1.0, 1.0).normalize();
        let on_edge = Point2::new(0.0, 0.0) + u * 20.0;
        assert!(!inside_by(&s, &(on_edge + n * 2.9), 3.0));
        assert!(inside_by(&s, &(on_edge + n * 3.1), 3.0));
        let full = Sector::new(Point2::new(0.0, 0.0), heading(0.0, 1.0), 50.0, 360.0);
        assert!(inside_by(&full, &Point2::new(0.0, -40.0), 3.0));
    }

    #[test]
    fn the_known_occluders_of_a_building_case_hide_the_crossing_road() {
        use crate::model::scenarios::cases;
        let cfg = SimConfig::default();
        let case = cases(&cfg)
            .into_iter()
            .find(|c| c.scenario.obstruction == crate::model::config::ObstructionKind::Building)
            .expect("a building scenario");
        let w = World::place(&case, &cfg);
        let boxes = known_occluders(&case, &cfg, &w);
        assert_eq!(boxes, case.scenario.obstructions(&cfg.obstruction));
        // The opponent at its start, hidden from every onboard set, is not expected.
        let cc = CrossCheckConfig::default();
        let now = Instant::from_millis(0);
        let v = v2x_of(&w.opp, 100, now);
        for spec in [cfg.sensors.min, cfg.sensors.mid, cfg.sensors.prem] {
            let s = Sensor::new(spec);
            assert!(!s.sees(&w.ego, &w.opp, &boxes));
            assert!(!expected_visible(&cc, &s, &w.ego, &boxes, now)(&v));
        }
    }

    /// The on-board unit's checks on the genuine opponent's CAMs of every 7th paper case
    /// through the urban chain (GNSS σ 1.5 m, TR 37.885 channel, jitter), unbraked to the
    /// contact time: none fails; and where its first CAM is received (the sudden-appearance
    /// measurement the module's text rests on).
    #[test]
    fn genuine_opponents_through_the_urban_chain_pass_the_on_board_checks() {
        use crate::link::v2x_feed::{load_profile, CaseChain};
        use crate::model::actuator::{Piece, SlotMotion};
        use crate::model::scenarios::cases;
        use v2x::misbehaviour::{Check, ChecksConfig, Detector, Observation};
        use v2x::radio::EventKind;
        let cfg = SimConfig::default();
        let chain = load_profile("urban").unwrap().chain;
        let frame = v2x::geo::LocalFrame::new(chain.anchor.lat_deg, chain.anchor.lon_deg);
        let h = cfg.world.slot_s;
        let slots = (cfg.world.contact_time_s / h).round() as i64;
        let (mut firsts, mut cams) = (Vec::new(), 0);
        for case in cases(&cfg).into_iter().step_by(7) {
            let mut w = World::place(&case, &cfg);
            let obstructions = case.scenario.obstructions(&cfg.obstruction);
            let mut cc = CaseChain::new(&chain, &case, &w, &obstructions, h, true).logging();
            let mut det = Detector::new(ChecksConfig::default()).unwrap();
            let motion = SlotMotion {
                v0: w.ego.speed,
                pieces: [
                    Piece {
                        duration: h,
                        ..Piece::default()
                    },
                    Piece::default(),
                ],
            };
            let mut first = None;
            for k in 0..slots {
                let now_us = k * (h * 1e6).round() as i64;
                cc.slot(now_us, &w, &obstructions);
                for e in cc.take_events() {
                    if e.kind != EventKind::Received {
                        continue;
                    }
                    let f = v2x::cam::decode(&e.bytes).unwrap();
                    let generated = e.t_us - e.age_us.unwrap_or(0);
                    let ego = [w.ego.center.x, w.ego.center.y];
                    let o = Observation::from_cam(&f, &frame, e.t_us, generated, ego).unwrap();
                    first.get_or_insert((o.position[0] - ego[0]).hypot(o.position[1] - ego[1]));
                    cams += 1;
                    let v = det.observe(&o);
                    assert!(v.accepted(), "{case:?} at {} µs: {v:?}", e.t_us);
                }
                w.advance(&motion, h);
            }
            for c in Check::ALL {
                assert_eq!(det.failures(c), 0, "{}", c.name());
            }
            firsts.extend(first);
        }
        firsts.sort_by(f64::total_cmp);
        let within = firsts.iter().filter(|&&d| d < 210.0).count();
        eprintln!(
            "{} cases with CAMs, {cams} CAMs; first CAM received at {:.1} m (min) / {:.1} m \
             (median) / {:.1} m (max) from the ego; {within} within 210 m",
            firsts.len(),
            firsts[0],
            firsts[firsts.len() / 2],
            firsts[firsts.len() - 1],
        );
        assert!(firsts.len() > 10 && cams > 1000);
        // Measured: 590 of 597 within F2MD's 210 m, so distrusting on sudden appearance
        // would drop nearly every genuine opponent (why it only raises suspicion).
        assert!(
            10 * within > 9 * firsts.len(),
            "{within} of {}",
            firsts.len()
        );
    }

    #[test]
    fn a_bad_configuration_is_refused_by_name() {
        let bad = CrossCheckConfig {
            cycles: 0,
            ..CrossCheckConfig::default()
        };
        assert!(SensorCrossCheck::new(bad).unwrap_err().contains("cycles"));
        let bad = CrossCheckConfig {
            gate_m: f64::NAN,
            ..CrossCheckConfig::default()
        };
        assert!(SensorCrossCheck::new(bad).unwrap_err().contains("gate_m"));
    }
}
