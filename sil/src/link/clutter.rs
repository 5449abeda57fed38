//! The V2X-only road users of the clutter family (`Encounter::Clutter`): equipped cars that
//! are no conflict but send CAMs through the same chain and GNSS model as the opponent.
//!
//! The ego drives north along x = 0 in a 3.5 m lane (`EGO_LANE_HALF_WIDTH_M`); an oncoming
//! lane of the same width lies to its west. Parked cars stand at the kerbs, 0.2 m from the
//! lane edge: three on the ego's side (east), one on the far side of the oncoming lane, their
//! centres 12, 22 and 32 m (east) and 17 m (west) short of the crossing (y = 0), where the ego
//! passes them in the last seconds before the crossing. One car follows the ego at its
//! starting speed, 15 m behind. Unbraked, none of them ever comes closer than 0.9 m to the
//! ego's footprint (tested): every activation on them is a false one.

use crate::model::geometry::{Point2, Vector2};
use crate::model::{World, EGO_LANE_HALF_WIDTH_M};
use v2x::chain::Station as Sender;

/// A parked car's gap to the lane edge (m).
pub const KERB_GAP_M: f64 = 0.2;
/// The centres of the cars parked on the ego's side, before the crossing (m).
pub const PARKED_EGO_SIDE_M: [f64; 3] = [12.0, 22.0, 32.0];
/// The centre of the car parked beyond the oncoming lane, before the crossing (m).
pub const PARKED_FAR_SIDE_M: f64 = 17.0;
/// The follower's gap, front to rear, behind the ego (m).
pub const FOLLOWER_GAP_M: f64 = 15.0;

/// A clutter station: a parked car, or the car following the ego.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Station {
    /// Its centre at time 0 (m).
    centre: Point2<f64>,
    /// Its unit heading.
    heading: Vector2<f64>,
    /// Its speed (m/s), constant.
    speed: f64,
    length_m: f64,
    width_m: f64,
    /// Its V2X antenna behind its front (m).
    antenna_m: f64,
}

impl Station {
    /// What the chain needs of it: a passenger car.
    pub fn station(&self) -> Sender {
        Sender {
            station_type: v2x::cam::station_type::PASSENGER_CAR,
            length_m: self.length_m,
            width_m: self.width_m,
        }
    }

    /// Its centre at `t` (s).
    pub fn centre_at(&self, t: f64) -> Point2<f64> {
        self.centre + self.heading * (self.speed * t)
    }

    /// At `t` (s): its front's centre, unit heading, speed and antenna.
    pub fn at(&self, t: f64) -> (Point2<f64>, Vector2<f64>, f64, Point2<f64>) {
        let c = self.centre_at(t);
        let front = c + self.heading * (0.5 * self.length_m);
        let antenna = front - self.heading * self.antenna_m;
        (front, self.heading, self.speed, antenna)
    }
}

/// The clutter stations of a case whose world starts as `world`: cars of the ego's shape.
pub fn stations(world: &World) -> Vec<Station> {
    let car = world.ego.shape;
    let half_w = 0.5 * car.width_m;
    let north = Vector2::new(0.0, 1.0);
    let parked = |x: f64, y: f64, heading: Vector2<f64>| Station {
        centre: Point2::new(x, y),
        heading,
        speed: 0.0,
        length_m: car.length_m,
        width_m: car.width_m,
        antenna_m: car.antenna_behind_front_m,
    };
    let east_kerb = EGO_LANE_HALF_WIDTH_M + KERB_GAP_M + half_w;
    let west_kerb = -(3.0 * EGO_LANE_HALF_WIDTH_M + KERB_GAP_M + half_w);
    let mut out: Vec<Station> = PARKED_EGO_SIDE_M
        .iter()
        .map(|&d| parked(east_kerb, -d, north))
        .collect();
    out.push(parked(west_kerb, -PARKED_FAR_SIDE_M, -north));
    let ego = &world.ego;
    out.push(Station {
        centre: Point2::new(ego.center.x, ego.center.y - car.length_m - FOLLOWER_GAP_M),
        heading: north,
        speed: ego.speed,
        length_m: car.length_m,
        width_m: car.width_m,
        antenna_m: car.antenna_behind_front_m,
    });
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;
    use crate::model::scenarios::{cases, Case, Encounter};

    #[test]
    fn no_clutter_station_comes_near_the_unbraked_ego() {
        let cfg = Config::default();
        for case in cases(&cfg).into_iter().step_by(97) {
            let case = Case {
                encounter: Encounter::Clutter { pet_s: 2.0 },
                ..case
            };
            let w = World::place(&case, &cfg);
            let st = stations(&w);
            assert_eq!(st.len(), 5);
            for k in 0..1200 {
                let t = k as f64 * 0.01;
                let ego_y = w.ego.center.y + w.ego.speed * t;
                for s in &st {
                    let c = s.centre_at(t);
                    let dx = c.x.abs() - half(w.ego.shape.width_m, s.width_m);
                    let dy = (c.y - ego_y).abs() - half(w.ego.shape.length_m, s.length_m);
                    assert!(dx.max(dy) >= 0.9 - 1e-9, "{case:?} {s:?} at {t}");
                }
            }
        }
    }

    fn half(a: f64, b: f64) -> f64 {
        0.5 * (a + b)
    }
}
