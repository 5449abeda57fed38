//! The roadside unit of a case in the SIL: where it stands in the scenario, which of the
//! world's road users its sensor has a line of sight to, and its radio path to the ego. The
//! `v2x` crate's [`Roadside`] does the rest (sensor errors, the CPM service, the radio).

use crate::link::station::station_type;
use crate::model::config::ObstructionKind;
use crate::model::geometry::{direction, Aabb, Point2};
use crate::model::scenarios::{Case, ScenarioGeometry as _};
use crate::model::vehicle::Vehicle;
use crate::model::World;
use v2x::channel::Path;
use v2x::radio::Link;
use v2x::roadside::{Placement, RsuConfig, Target};

/// How far the default RSU stands from the crossing's centre lines, along each road (m):
/// across the ego's road from the obstruction, at the kerb of the crossing's far corner. The
/// ego's lane is 3.5 m (`model::EGO_LANE_HALF_WIDTH_M`), an opposite lane as wide and a 1 m
/// strip to the kerb give 1.75 + 3.5 + 0.75 ≈ 6 m (assumption: a two-lane urban street of the
/// German RASt 06 cross-sections).
pub const CORNER_SETBACK_M: f64 = 6.0;

/// The sensor mast is higher than a car: parked rows do not hide road users from it or
/// block its radio path, only a building does (assumption: a 5–6 m signal-head pole looks
/// over 1.5 m parked cars; the ground right behind them is the only blind part).
pub const MAST_OVER_CARS_M: f64 = 2.0;

/// Keys of the road users in [`Target::key`].
const EGO_KEY: u32 = 0;
const OPPONENT_KEY: u32 = 1;
const ONCOMING_KEY: u32 = 2;
const PARKED_KEY: u32 = 100;

/// Where a case's RSU stands and what can hide road users from it.
#[derive(Clone, Debug, PartialEq)]
pub struct Site {
    /// Its position (scenario frame, m).
    pub at: Point2<f64>,
    /// Its sensor's axis (°, counter-clockwise from east).
    pub facing_deg: f64,
    /// What blocks its sensor's and its radio's line of sight.
    pub occluders: Vec<Aabb>,
}

impl Site {
    /// The RSU of `case` as `rsu` places it; `obstructions` are the scenario's.
    ///
    /// The default, [`Placement::ObstructedCorner`], stands at the corner of the crossing
    /// diagonally opposite the obstruction, its sensor aimed at the obstruction's corner:
    /// from there the ego's approach and the opponent's both lie within one quadrant, in
    /// view past the obstruction's two faces.
    pub fn of(case: &Case, rsu: &RsuConfig, obstructions: &[Aabb]) -> Site {
        let occluders = match case.scenario.obstruction {
            ObstructionKind::Building => obstructions.to_vec(),
            ObstructionKind::ParkedCars
            | ObstructionKind::ParkedCarsEgoRow
            | ObstructionKind::None => {
                if rsu.antenna_height_m >= MAST_OVER_CARS_M {
                    Vec::new()
                } else {
                    obstructions.to_vec()
                }
            }
        };
        match rsu.placement {
            Placement::At {
                x_m,
                y_m,
                facing_deg,
            } => Site {
                at: Point2::new(x_m, y_m),
                facing_deg,
                occluders,
            },
            Placement::ObstructedCorner => {
                let s = case.scenario.side();
                let c = CORNER_SETBACK_M;
                let at = Point2::new(-s * c, c);
                let corner = Point2::new(s * case.scenario.d_ego, -case.scenario.d_opp);
                let aim = corner - at;
                Site {
                    at,
                    facing_deg: aim.y.atan2(aim.x).to_degrees(),
                    occluders,
                }
            }
        }
    }

    /// Whether the line from the RSU to `p` is clear.
    fn sees(&self, p: &Point2<f64>) -> bool {
        !self.occluders.iter().any(|o| o.blocks(&self.at, p))
    }

    /// The radio path from its antenna to the ego's: line of sight unless a building is in
    /// the way (then the building's NLOS path).
    pub fn link(&self, world: &World) -> Link {
        let rx = world
            .ego
            .behind_front(world.ego.shape.antenna_behind_front_m);
        let path = if self.occluders.iter().any(|o| o.blocks(&self.at, &rx)) {
            Path::NlosBuilding
        } else {
            Path::Los
        };
        Link {
            distance_m: (self.at - rx).norm(),
            path,
        }
    }
}

/// The road users of one case as the RSU's sensor is given them, slot by slot (it keeps
/// their last speeds, for their acceleration).
#[derive(Clone, Debug)]
pub struct Targets {
    last_speed: [Option<f64>; 3],
    slot_s: f64,
    opponent_type: u8,
}

impl Targets {
    /// For `case`, slots of `slot_s`.
    pub fn new(case: &Case, slot_s: f64) -> Targets {
        Targets {
            last_speed: [None; 3],
            slot_s,
            opponent_type: station_type(case.scenario.opponent),
        }
    }

    /// This slot's road users: the ego, the opponent, the oncoming car and the parked cars,
    /// each with whether `site` has a line of sight to it; `cam_stations` are the station ids
    /// of the opponent and of the oncoming car when they send CAMs.
    pub fn of(
        &mut self,
        world: &World,
        site: &Site,
        cam_stations: [Option<u32>; 2],
    ) -> Vec<Target> {
        let mut out = Vec::with_capacity(4);
        out.push(self.moving(EGO_KEY, 5, &world.ego, site, None));
        out.push(self.moving(
            OPPONENT_KEY,
            self.opponent_type,
            &world.opp,
            site,
            cam_stations[0],
        ));
        if let Some(others) = world.others {
            if let Some(car) = others.oncoming {
                out.push(self.moving(ONCOMING_KEY, 5, &car, site, cam_stations[1]));
            }
            for (i, p) in others.parked(&world.ego).enumerate() {
                let mut t = target(PARKED_KEY + i as u32, 5, &p.car, site, None);
                t.parked = true;
                out.push(t);
            }
        }
        out
    }

    fn moving(
        &mut self,
        key: u32,
        participant_type: u8,
        v: &Vehicle,
        site: &Site,
        cam_station: Option<u32>,
    ) -> Target {
        let mut t = target(key, participant_type, v, site, cam_station);
        let last = &mut self.last_speed[key as usize];
        t.accel_mps2 = last.map_or(0.0, |s| (v.speed - s) / self.slot_s);
        *last = Some(v.speed);
        t
    }
}

fn target(
    key: u32,
    participant_type: u8,
    v: &Vehicle,
    site: &Site,
    cam_station: Option<u32>,
) -> Target {
    let u = direction(&v.heading);
    Target {
        key,
        participant_type,
        center: [v.center.x, v.center.y],
        heading_deg: u.y.atan2(u.x).to_degrees(),
        speed_mps: v.speed,
        accel_mps2: 0.0,
        length_m: v.shape.length_m,
        width_m: v.shape.width_m,
        visible: site.sees(&v.center),
        parked: false,
        cam_station,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;
    use crate::model::scenarios::cases;

    fn site_of(kind: ObstructionKind) -> (Case, Site) {
        let cfg = Config::default();
        let case = cases(&cfg)
            .into_iter()
            .find(|c| c.scenario.obstruction == kind)
            .unwrap();
        let obstructions = case.scenario.obstructions(&cfg.obstruction);
        let site = Site::of(&case, &RsuConfig::default(), &obstructions);
        (case, site)
    }

    #[test]
    fn the_default_rsu_sees_both_approaches_past_the_building() {
        // The RSU stands across the crossing from the building.
        let (case, site) = site_of(ObstructionKind::Building);
        let s = case.scenario.side();
        assert_eq!(
            site.at,
            Point2::new(-s * CORNER_SETBACK_M, CORNER_SETBACK_M)
        );
        // The ego's road (x = 0, south of the crossing) and the opponent's (y = 0, on its
        // side) are in line of sight out to 80 m.
        for d in [5.0, 20.0, 40.0, 80.0] {
            assert!(site.sees(&Point2::new(0.0, -d)), "ego road at {d} m");
            assert!(
                site.sees(&Point2::new(s * d, 0.0)),
                "opponent road at {d} m"
            );
            // And within ±60° of its axis.
            for p in [Point2::new(0.0, -d), Point2::new(s * d, 0.0)] {
                let a = (p - site.at).y.atan2((p - site.at).x).to_degrees();
                let off = (a - site.facing_deg + 540.0).rem_euclid(360.0) - 180.0;
                assert!(off.abs() < 60.0, "{p:?} is {off}° off the axis");
            }
        }
        // Behind the building's corner it sees nothing.
        let inside = Point2::new(
            s * (case.scenario.d_ego + 10.0),
            -(case.scenario.d_opp + 10.0),
        );
        assert!(!site.sees(&inside));
    }

    #[test]
    fn parked_rows_do_not_hide_road_users_from_the_mast() {
        let (case, high) = site_of(ObstructionKind::ParkedCars);
        let obstructions = case.scenario.obstructions(&Config::default().obstruction);
        assert!(high.occluders.is_empty());
        let low = RsuConfig {
            antenna_height_m: 1.0,
            ..RsuConfig::default()
        };
        assert_eq!(Site::of(&case, &low, &obstructions).occluders.len(), 2);
    }
}
