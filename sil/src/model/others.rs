//! The other road users of the parked-and-oncoming family (`Encounter::ParkedOncoming`):
//! the cars standing in the scenario's parked rows, which the onboard sensors report, and a
//! car coming the other way in the oncoming lane.
//!
//! The ego drives north along x = 0 in its 3.5 m lane (`EGO_LANE_HALF_WIDTH_M`); the
//! oncoming lane lies to its west (right-hand traffic). A one-way road (`scp_ld_one_way`)
//! has none. The oncoming car is the ego's car, heading south at constant speed on a line
//! parallel to the ego's path, its side `gap_m` from the ego's. No obstruction of the 35
//! scenarios lies between the two lanes (buildings and rows on the west start at 5.425 m or
//! more from the ego's path, on a one-way road there is no oncoming car): the oncoming car is
//! never hidden, and only a parked car could hide it.
//!
//! A parked row (a 1.8 m × 60 m rectangle in the scenario) holds one car of the ego's shape per
//! [`PARKING_STALL_M`] from its end nearest the crossing, centred in the row's width. A
//! standing car has no front for a sensor to recognise: it is seen when the point of its
//! footprint nearest the sensor is in the sector and in line of sight past the other parked
//! cars (the opponent's sight lines keep the scenario's continuous rows).

use crate::model::geometry::{heading, Aabb, Point2};
use crate::model::sensors::Sensor;
use crate::model::vehicle::Vehicle;

/// The length of road a parked car takes (m): a parallel-parking stall of the German EAR 05
/// (FGSV, *Empfehlungen für Anlagen des ruhenden Verkehrs*), 5.70 m.
pub const PARKING_STALL_M: f64 = 5.7;
/// Where the absent opponent stands: this far down the crossing road (m), beyond every
/// sensor's range (50 m), the V2X sector (56 m) and the on-board unit's relevance (150 m).
pub const ABSENT_OPPONENT_M: f64 = 1000.0;
/// The oncoming car's track id in the sensor list (the opponent's is 1).
pub const ONCOMING_SENSOR_ID: u16 = 2;
/// The first parked car's track id; row `r`'s car `j` is this + 32·r + j.
pub const PARKED_SENSOR_ID: u16 = 10;
/// The oncoming car's station id in the ideal V2X list (the opponent's is 100).
pub const ONCOMING_V2X_ID: u16 = 101;
/// Parked cars per row at most (a 60 m row holds 10).
pub const MAX_PARKED_PER_ROW: usize = 32;

/// The road users besides the ego and the opponent.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Others {
    /// The oncoming car, if the road has an oncoming lane.
    pub oncoming: Option<Vehicle>,
    /// The parked rows whose cars the sensors report.
    pub rows: [Option<Aabb>; 2],
}

/// A parked car: its track id, its footprint and the car.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Parked {
    /// Its track id.
    pub id: u16,
    /// Its footprint.
    pub footprint: Aabb,
    /// The car, standing.
    pub car: Vehicle,
}

impl Others {
    /// The oncoming car's centre line (x, m) for a side-to-side `gap_m` to the ego, both of
    /// width `car_w`.
    pub fn oncoming_x(gap_m: f64, car_w: f64) -> f64 {
        -(car_w + gap_m)
    }

    /// The parked cars of every row, row by row from the end nearest the crossing.
    pub fn parked(&self, ego: &Vehicle) -> impl Iterator<Item = Parked> + '_ {
        let shape = ego.shape;
        self.rows
            .iter()
            .enumerate()
            .filter_map(|(r, row)| row.map(|b| (r, b)))
            .flat_map(move |(r, b)| {
                let (dx, dy) = (b.max.x - b.min.x, b.max.y - b.min.y);
                let along_x = dx > dy;
                let len = dx.max(dy);
                let n = ((len / PARKING_STALL_M).floor() as usize).min(MAX_PARKED_PER_ROW);
                // From the end nearest the crossing (the origin) outward.
                let (near, dir) = if along_x {
                    if b.min.x.abs() < b.max.x.abs() {
                        (b.min.x, 1.0)
                    } else {
                        (b.max.x, -1.0)
                    }
                } else if b.min.y.abs() < b.max.y.abs() {
                    (b.min.y, 1.0)
                } else {
                    (b.max.y, -1.0)
                };
                (0..n).map(move |j| {
                    let a = near + dir * PARKING_STALL_M * (j as f64 + 0.5);
                    let (centre, h, half) = if along_x {
                        let c = Point2::new(a, 0.5 * (b.min.y + b.max.y));
                        (
                            c,
                            heading(-dir, 0.0),
                            (0.5 * shape.length_m, 0.5 * shape.width_m),
                        )
                    } else {
                        let c = Point2::new(0.5 * (b.min.x + b.max.x), a);
                        (
                            c,
                            heading(0.0, -dir),
                            (0.5 * shape.width_m, 0.5 * shape.length_m),
                        )
                    };
                    let footprint = Aabb::from_corners(
                        Point2::new(centre.x - half.0, centre.y - half.1),
                        Point2::new(centre.x + half.0, centre.y + half.1),
                    );
                    Parked {
                        id: PARKED_SENSOR_ID + 32 * r as u16 + j as u16,
                        footprint,
                        car: Vehicle::new(shape, centre, h, 0.0),
                    }
                })
            })
    }

    /// What `sensor` on `ego` sees of them: the oncoming car and the parked cars in line of
    /// sight, `(id, car)`, nearest to the ego first (ties by id), at most `N`.
    pub fn seen_by<const N: usize>(
        &self,
        sensor: &Sensor,
        ego: &Vehicle,
    ) -> heapless::Vec<(u16, Vehicle), N> {
        let parked: heapless::Vec<Parked, { 2 * MAX_PARKED_PER_ROW }> = self.parked(ego).collect();
        let mut boxes: heapless::Vec<Aabb, { 2 * MAX_PARKED_PER_ROW }> = heapless::Vec::new();
        for p in &parked {
            let _ = boxes.push(p.footprint);
        }
        let mut seen: heapless::Vec<(f64, u16, Vehicle), { 2 * MAX_PARKED_PER_ROW + 1 }> =
            heapless::Vec::new();
        let d2 = |v: &Vehicle| (v.center - ego.center).norm_squared();
        if let Some(o) = &self.oncoming {
            if sensor.sees(ego, o, &boxes) {
                let _ = seen.push((d2(o), ONCOMING_SENSOR_ID, *o));
            }
        }
        for p in &parked {
            if sensor.sees_standing(ego, &p.footprint, &boxes) {
                let _ = seen.push((d2(&p.car), p.id, p.car));
            }
        }
        seen.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        seen.iter().take(N).map(|&(_, id, v)| (id, v)).collect()
    }

    /// The smallest gap between the ego's footprint and any of them (m), axis by axis (every
    /// footprint here is parallel to the axes): the near-miss margin.
    pub fn clearance(&self, ego: &Vehicle) -> f64 {
        let half = |v: &Vehicle| {
            let d = crate::model::geometry::direction(&v.heading);
            let (l, w) = (0.5 * v.shape.length_m, 0.5 * v.shape.width_m);
            (l * d.x.abs() + w * d.y.abs(), l * d.y.abs() + w * d.x.abs())
        };
        let (ex, ey) = half(ego);
        let gap = |v: &Vehicle| {
            let (hx, hy) = half(v);
            let dx = (v.center.x - ego.center.x).abs() - ex - hx;
            let dy = (v.center.y - ego.center.y).abs() - ey - hy;
            dx.max(dy)
        };
        self.oncoming
            .iter()
            .copied()
            .chain(self.parked(ego).map(|p| p.car))
            .map(|v| gap(&v))
            .fold(f64::INFINITY, f64::min)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;
    use crate::model::scenarios::ScenarioGeometry;
    use crate::model::scenarios::{scenarios, Case, Encounter, Variation};
    use crate::model::World;

    fn case(id: u32, ego_kph: f64) -> Case {
        let cfg = Config::default();
        Case {
            scenario: scenarios(&cfg)[id as usize - 1],
            variation: Variation {
                ego_kph,
                opp_kph: 50.0,
                impact_pct: 50.0,
            },
            encounter: Encounter::ParkedOncoming {
                gap_m: 1.0,
                meet_s: 2.0,
            },
        }
    }

    #[test]
    fn rows_hold_a_car_per_stall_inside_the_row() {
        let cfg = Config::default();
        let w = World::place(&case(1, 50.0), &cfg);
        let o = w.others.unwrap();
        let rows = case(1, 50.0).scenario.obstructions(&cfg.obstruction);
        let parked: Vec<Parked> = o.parked(&w.ego).collect();
        // Two 60 m rows, 10 stalls of 5.7 m each.
        assert_eq!(parked.len(), 20);
        for p in &parked {
            let row = rows
                .iter()
                .find(|r| {
                    r.min.x <= p.footprint.min.x + 1e-9
                        && p.footprint.max.x <= r.max.x + 1e-9
                        && r.min.y <= p.footprint.min.y + 1e-9
                        && p.footprint.max.y <= r.max.y + 1e-9
                })
                .unwrap_or_else(|| panic!("{p:?} outside its row"));
            let _ = row;
        }
        // The ego row's first car: its near end 0.55 m from the row's near end.
        assert!((parked[0].footprint.max.y - (rows[0].max.y - 0.55)).abs() < 1e-9);
        let ids: std::collections::BTreeSet<u16> = parked.iter().map(|p| p.id).collect();
        assert_eq!(ids.len(), 20);
    }

    #[test]
    fn a_one_way_road_has_no_oncoming_car_and_a_building_no_parked_cars() {
        let cfg = Config::default();
        let one_way = World::place(&case(21, 50.0), &cfg).others.unwrap();
        assert!(one_way.oncoming.is_none());
        assert_eq!(one_way.rows.iter().flatten().count(), 2);
        let building = World::place(&case(2, 50.0), &cfg).others.unwrap();
        assert!(building.oncoming.is_some());
        assert!(building.rows.iter().all(Option::is_none));
    }

    #[test]
    fn parked_cars_hide_each_other_along_the_crossing_road() {
        // Scenario 1: the opponent's row runs east along y ∈ [−7.225, −5.425], the ego's row
        // ends at y = −10.425. From between the two, the south faces of the opponent's row are
        // in view; from level with it only the nearest car's end.
        let cfg = Config::default();
        let mut w = World::place(&case(1, 50.0), &cfg);
        let prem = Sensor::new(cfg.sensors.prem);
        let o = w.others.unwrap();
        let opp_row = |w: &World| -> usize {
            o.seen_by::<64>(&prem, &w.ego)
                .iter()
                .filter(|(id, _)| *id >= PARKED_SENSOR_ID + 32)
                .count()
        };
        w.ego.center.y = -9.0 - 2.05;
        assert!(opp_row(&w) >= 3, "{}", opp_row(&w));
        // Sensor 0.25 m behind the front: at y = −6.3 level with the row.
        w.ego.center.y = -6.3 - 2.05;
        assert_eq!(opp_row(&w), 1);
    }
}
