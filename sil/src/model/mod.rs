//! The simulated world: geometry, vehicles, the brake actuator, sensors, the scenarios and
//! their variations, and the two vehicles of one case at the crossing (placement, motion over
//! a slot, contact and settling).

pub mod actuator;
pub mod config;
pub mod geometry;
pub mod injury;
pub mod limits;
pub mod openscenario;
pub mod others;
pub mod scenarios;
pub mod sensors;
pub mod vehicle;

use crate::model::actuator::SlotMotion;
use crate::model::config::{OpponentKind, SimConfig, VehicleShape};
use crate::model::geometry::{direction, heading, overlaps, point, Point2, Rect};
use crate::model::others::{Others, ABSENT_OPPONENT_M};
use crate::model::scenarios::ScenarioGeometry;
use crate::model::scenarios::{Case, Encounter};
use crate::model::vehicle::Vehicle;

/// Bisection steps of the contact refinement (a slot of 10 ms resolved to < 1e-14 s).
const REFINE_STEPS: usize = 40;

pub use sil_schema::{Contact, Zone};

/// The zone of a location given as a fraction of the opponent's length from its front.
pub fn zone_of(location: f64) -> Zone {
    if location < 1.0 / 3.0 {
        Zone::A
    } else if location <= 2.0 / 3.0 {
        Zone::B
    } else {
        Zone::C
    }
}

/// The two vehicles (the obstructions stay with the scenario: they never move).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct World {
    /// Ego (heading north along x = 0).
    pub ego: Vehicle,
    /// Opponent (along y = 0).
    pub opp: Vehicle,
    /// Where and how hard the opponent brakes to a stop, if it does (a yielding opponent);
    /// otherwise it keeps its speed.
    pub opp_stop: Option<Stop>,
    /// The parked cars and the oncoming car of the parked-and-oncoming family.
    pub others: Option<Others>,
    /// Settled only once the ego has crossed the opponent's road (an attack encounter: the
    /// genuine opponent has long passed, what the attacker claims may still act).
    pub until_ego_crosses: bool,
}

/// Half the width of the ego's lane (m): a 3.5 m urban lane (the standard cross-sections of
/// the German RASt 06 use 3.25–3.50 m), centred on the ego's path. A yielding opponent stops
/// its front short of it.
pub const EGO_LANE_HALF_WIDTH_M: f64 = 1.75;

/// A stop the opponent brakes for: its front comes to rest at `point`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stop {
    /// Where its front stops.
    pub point: Point2<f64>,
    /// Its deceleration (m/s², > 0).
    pub decel: f64,
}

impl Stop {
    /// When the opponent `v` (front `remaining` metres short of the stop) starts to brake,
    /// in seconds from now: once only its braking distance `v² / (2 decel)` is left (0 when
    /// that is already so; `None` when it stands). The same rule as [`Stop::motion`].
    ///
    /// ```
    /// use sil::model::{geometry::Point2, Stop};
    /// let stop = Stop { point: Point2::new(0.0, 0.0), decel: 2.0 };
    /// // 10 m/s, 45 m short: 25 m of braking distance, so 20 m (2 s) at speed first.
    /// assert_eq!(stop.onset_s(45.0, 10.0), Some(2.0));
    /// assert_eq!(stop.onset_s(10.0, 10.0), Some(0.0));
    /// assert_eq!(stop.onset_s(10.0, 0.0), None);
    /// ```
    pub fn onset_s(&self, remaining: f64, v: f64) -> Option<f64> {
        (v > 0.0).then(|| ((remaining - v * v / (2.0 * self.decel)) / v).max(0.0))
    }

    /// How far the opponent `v` (front `remaining` metres short of the stop) moves in `h`
    /// seconds and its speed then: at `v` until its braking distance is all that is left,
    /// then braking at `decel` to rest exactly at the stop.
    pub fn motion(&self, remaining: f64, v: f64, h: f64) -> (f64, f64) {
        if v <= 0.0 {
            return (0.0, 0.0);
        }
        let a = self.decel;
        let coast = (remaining - v * v / (2.0 * a)).max(0.0);
        if coast >= v * h {
            return (v * h, v);
        }
        let braking = h - coast / v;
        let v1 = v - a * braking;
        if v1 <= 0.0 {
            (coast + v * v / (2.0 * a), 0.0)
        } else {
            (coast + 0.5 * (v + v1) * braking, v1)
        }
    }
}

/// The shape of an opponent kind.
pub fn opponent_shape(cfg: &SimConfig, kind: OpponentKind) -> VehicleShape {
    match kind {
        OpponentKind::Car => cfg.vehicles.car,
        OpponentKind::Bicycle => cfg.vehicles.bicycle,
    }
}

impl World {
    /// Places both vehicles. The paper's encounter: unbraked, the ego's front-centre touches
    /// the opponent's near side at fraction `p` of its length from its front exactly at
    /// `contact_time_s`. The other encounters keep the ego's timing (its front reaches the
    /// opponent's path at `contact_time_s`) and move the opponent as [`Encounter`] says.
    pub fn place(case: &Case, cfg: &SimConfig) -> World {
        let sc = &case.scenario;
        let var = &case.variation;
        let s = sc.side();
        let ego_shape = cfg.vehicles.car;
        let opp_shape = opponent_shape(cfg, sc.opponent);
        let t_c = cfg.world.contact_time_s;
        let (v_e, v_o) = (var.ego_kph / 3.6, var.opp_kph / 3.6);
        let p = var.impact_pct / 100.0;
        let ego_y = -(0.5 * opp_shape.width_m + 0.5 * ego_shape.length_m) - v_e * t_c;
        let paper_x = s * (opp_shape.length_m * (0.5 - p) + v_o * t_c);
        // When the opponent's front reaches the near edge of the ego's path, for a gap.
        let front_in =
            |t_in: f64| s * (0.5 * ego_shape.width_m + 0.5 * opp_shape.length_m + v_o * t_in);
        let (opp_x, opp_stop) = match case.encounter {
            Encounter::Paper => (paper_x, None),
            Encounter::Gap { pet_s }
            | Encounter::Clutter { pet_s }
            | Encounter::Attack { pet_s, .. }
                if pet_s > 0.0 =>
            {
                // Its rear leaves the far edge of the ego's path pet_s before t_c.
                let cross = (ego_shape.width_m + opp_shape.length_m) / v_o;
                (front_in(t_c - pet_s - cross), None)
            }
            Encounter::Gap { pet_s }
            | Encounter::Clutter { pet_s }
            | Encounter::Attack { pet_s, .. } => {
                // Its front reaches the ego's path |pet_s| after the ego's rear has left its own.
                let ego_clear = (opp_shape.width_m + ego_shape.length_m) / v_e;
                (front_in(t_c + ego_clear - pet_s), None)
            }
            Encounter::Yield {
                decel_mps2,
                stop_gap_m,
            } => {
                let stop = Stop {
                    point: Point2::new(s * (EGO_LANE_HALF_WIDTH_M + stop_gap_m), 0.0),
                    decel: decel_mps2,
                };
                (paper_x, Some(stop))
            }
            // The crossing road is empty: the opponent stands out of every source's reach.
            Encounter::ParkedOncoming { .. } => (s * ABSENT_OPPONENT_M, None),
        };
        let ego = Vehicle::new(ego_shape, Point2::new(0.0, ego_y), heading(0.0, 1.0), v_e);
        let (opp_v, others) = match case.encounter {
            Encounter::ParkedOncoming { gap_m, meet_s } => {
                let rows = match sc.obstruction {
                    crate::model::config::ObstructionKind::Building => Vec::new(),
                    _ => sc.obstructions(&cfg.obstruction),
                };
                let oncoming =
                    (sc.use_case != crate::model::config::UseCase::ScpLdOneWay).then(|| {
                        // Its front level with the ego's `meet_s` before the ego's front reaches
                        // the crossing (at t_c), driving south at the variation's opponent speed.
                        let t_m = t_c - meet_s;
                        let y_meet = -0.5 * opp_shape.width_m - v_e * meet_s;
                        let front_y = y_meet + v_o * t_m;
                        let x = Others::oncoming_x(gap_m, ego_shape.width_m);
                        let centre = Point2::new(x, front_y + 0.5 * ego_shape.length_m);
                        Vehicle::new(ego_shape, centre, heading(0.0, -1.0), v_o)
                    });
                let others = Others {
                    oncoming,
                    rows: [rows.first().copied(), rows.get(1).copied()],
                };
                (0.0, Some(others))
            }
            _ => (v_o, None),
        };
        World {
            ego,
            opp: Vehicle::new(opp_shape, Point2::new(opp_x, 0.0), heading(-s, 0.0), opp_v),
            opp_stop,
            others,
            until_ego_crosses: matches!(case.encounter, Encounter::Attack { .. }),
        }
    }

    /// Moves the oncoming car, if there is one, over `h` seconds at its speed.
    fn move_others(&mut self, h: f64) {
        if let Some(o) = self.others.as_mut().and_then(|o| o.oncoming.as_mut()) {
            let d = o.speed * h;
            o.drive(d);
        }
    }

    /// Moves the opponent over `h` seconds: at its speed, or braking for its stop.
    fn move_opponent(&mut self, h: f64) {
        match self.opp_stop {
            None => {
                let d = self.opp.speed * h;
                self.opp.drive(d);
            }
            Some(stop) => {
                let to_stop = self.opp_to_stop(&stop);
                let (ds, v) = stop.motion(to_stop, self.opp.speed, h);
                self.opp.drive(ds);
                self.opp.speed = v;
            }
        }
    }

    /// How far the opponent's front is short of `stop`, along its heading (m).
    fn opp_to_stop(&self, stop: &Stop) -> f64 {
        (stop.point - self.opp.front_center()).dot(&direction(&self.opp.heading))
    }

    /// When a yielding opponent starts to brake, in seconds from this state (for a placed
    /// world: from the case's start); `None` when it does not brake for a stop (or stands).
    /// The motion itself is [`Stop::motion`]'s: this only reads when its braking begins.
    pub fn opp_braking_onset_s(&self) -> Option<f64> {
        let stop = self.opp_stop?;
        stop.onset_s(self.opp_to_stop(&stop), self.opp.speed)
    }

    /// The opponent's longitudinal acceleration now (m/s², braking negative): its stop's
    /// deceleration while it brakes for it ([`Stop::motion`]'s rule: once no more than its
    /// braking distance is left), otherwise 0.
    pub fn opp_accel(&self) -> f64 {
        match self.opp_stop {
            Some(stop) if self.opp.speed > 0.0 => {
                let v = self.opp.speed;
                let coast = self.opp_to_stop(&stop) - v * v / (2.0 * stop.decel);
                // Within rounding of the braking distance: braking.
                if coast <= 1e-9 * v.max(1.0) {
                    -stop.decel
                } else {
                    0.0
                }
            }
            _ => 0.0,
        }
    }

    /// The world `t` seconds into a slot that starts in `self` with the ego's `motion`.
    pub fn at(&self, motion: &SlotMotion, t: f64) -> World {
        let (ds, v) = motion.at(t);
        let mut w = *self;
        w.ego.drive(ds);
        w.ego.speed = v;
        w.move_opponent(t);
        w.move_others(t);
        w
    }

    /// Advances one slot of length `h` in place.
    pub fn advance(&mut self, motion: &SlotMotion, h: f64) {
        let (ds, v) = motion.at(h);
        self.ego.drive(ds);
        self.ego.speed = v;
        self.move_opponent(h);
        self.move_others(h);
    }

    /// Whether the rectangles overlap (touching counts).
    pub fn in_contact(&self) -> bool {
        let (a, b) = (self.ego.rect(), self.opp.rect());
        // Overlapping rectangles have centres within the sum of their half lengths and half
        // widths along each axis; rounding in `overlaps` is ~1e-12 m, far inside the margin,
        // so this only skips pairs that `overlaps` would find apart.
        let reach = a.half_length + a.half_width + b.half_length + b.half_width + APART_MARGIN_M;
        let d = b.center - a.center;
        if d.x.abs() > reach || d.y.abs() > reach {
            return false;
        }
        overlaps(&a, &b)
    }

    /// The contact as it is in this state.
    pub fn contact_here(&self, time: f64) -> Contact {
        let opp_front = self.opp.front_center();
        let along = (self.ego.front_center() - opp_front).dot(&-direction(&self.opp.heading));
        let location = (along / self.opp.shape.length_m).clamp(0.0, 1.0);
        Contact {
            time,
            ego_speed: self.ego.speed,
            location,
            zone: zone_of(location),
            ego_center: point(&self.ego.center),
            opp_center: point(&self.opp.center),
        }
    }

    /// Refines the first contact inside a slot that started (apart) at `start` at time
    /// `t0` and ended in contact: bisection on the exact intra-slot motion.
    pub fn refine_contact(start: &World, motion: &SlotMotion, t0: f64, h: f64) -> Contact {
        let (mut lo, mut hi) = (0.0, h);
        for _ in 0..REFINE_STEPS {
            let mid = 0.5 * (lo + hi);
            if start.at(motion, mid).in_contact() {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        start.at(motion, hi).contact_here(t0 + hi)
    }

    /// A case is settled once the opponent's rear has passed the ego's far side or the ego's
    /// rear has passed the opponent's far side: no contact can follow (in an attack
    /// encounter only the second: the ego has crossed the opponent's road).
    pub fn settled(&self) -> bool {
        let ego_crossed = passed(&self.ego.rect(), &self.opp.rect());
        if self.until_ego_crosses {
            return ego_crossed;
        }
        passed(&self.opp.rect(), &self.ego.rect()) || ego_crossed
    }
}

/// Margin of the quick "clearly apart" tests before the exact ones (m): a million times the
/// rounding of the exact tests at the world's coordinates, far below any geometry.
const APART_MARGIN_M: f64 = 1e-6;

/// Whether `mover`'s rear lies beyond `other`'s far side along `mover`'s heading.
fn passed(mover: &Rect, other: &Rect) -> bool {
    let u = direction(&mover.heading);
    let rear = mover.center.coords.dot(&u) - mover.half_length;
    // The far side lies at least at the other's centre (the corners are symmetric about it,
    // up to ~1e-12 m of rounding): short of that, the corners need not be computed.
    if rear < other.center.coords.dot(&u) - APART_MARGIN_M {
        return false;
    }
    let far = other
        .corners()
        .iter()
        .map(|c| c.coords.dot(&u))
        .fold(f64::MIN, f64::max);
    rear > far
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;
    use crate::model::actuator::Piece;
    use crate::model::scenarios::{cases, Case};

    fn coast(v: f64) -> SlotMotion {
        SlotMotion {
            v0: v,
            pieces: [
                Piece {
                    decel: 0.0,
                    rate: 0.0,
                    duration: 0.01,
                },
                Piece::default(),
            ],
        }
    }

    /// Runs a case unbraked, returning its contact.
    fn unbraked(case: &Case, cfg: &Config) -> Option<Contact> {
        let mut w = World::place(case, cfg);
        let h = cfg.world.slot_s;
        for k in 1..=cfg.slots(cfg.world.max_time_s) {
            let m = coast(w.ego.speed);
            let start = w;
            w.advance(&m, h);
            if w.in_contact() {
                return Some(World::refine_contact(&start, &m, (k - 1) as f64 * h, h));
            }
            if w.settled() {
                return None;
            }
        }
        None
    }

    #[test]
    fn without_braking_every_case_crashes_where_and_when_intended() {
        let cfg = Config::default();
        for case in cases(&cfg) {
            let c = unbraked(&case, &cfg).expect("an unbraked case crashes");
            let v = &case.variation;
            assert!(
                (c.time - cfg.world.contact_time_s).abs() < 1e-9,
                "{case:?}: {c:?}"
            );
            assert!((c.ego_speed - v.ego_kph / 3.6).abs() < 1e-12);
            // Within 1 % of the opponent's length.
            assert!(
                (c.location - v.impact_pct / 100.0).abs() < 0.01,
                "{case:?}: {c:?}"
            );
        }
    }

    #[test]
    fn zones_split_the_side_in_thirds() {
        assert_eq!(zone_of(0.0), Zone::A);
        assert_eq!(zone_of(0.25), Zone::A);
        assert_eq!(zone_of(0.5), Zone::B);
        assert_eq!(zone_of(0.75), Zone::C);
        assert_eq!(zone_of(1.0), Zone::C);
    }

    #[test]
    fn a_stopped_ego_settles_once_the_opponent_is_past() {
        let cfg = Config::default();
        let case = cases(&cfg)[0];
        let mut w = World::place(&case, &cfg);
        w.ego.center.y = -10.0;
        w.ego.speed = 0.0;
        w.opp.center.x = 2.0;
        assert!(!w.settled());
        // Opponent (car, westbound) rear beyond the ego's west side x = −0.9.
        w.opp.center.x = -0.9 - 2.3 - 1e-9;
        assert!(w.settled());
    }
}
