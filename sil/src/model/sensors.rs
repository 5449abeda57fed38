//! Sensor sectors with line-of-sight occlusion, and the messages the controller receives.

use crate::model::config::{Recognition, SensorSpec};
use crate::model::geometry::{heading, Aabb, Point2, Sector};
use crate::model::vehicle::Vehicle;

/// A sensor as the world evaluates it each slot (its angle's cosine computed once).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sensor {
    /// Its specification.
    pub spec: SensorSpec,
    cos_half_angle: f64,
}

impl Sensor {
    /// From its specification.
    pub fn new(spec: SensorSpec) -> Sensor {
        let probe = Sector::new(
            Point2::origin(),
            heading(0.0, 1.0),
            spec.range_m,
            spec.angle_deg,
        );
        Sensor {
            spec,
            cos_half_angle: probe.cos_half_angle,
        }
    }

    /// The sector on the ego in its current pose.
    pub fn sector(&self, ego: &Vehicle) -> Sector {
        Sector {
            apex: ego.behind_front(self.spec.mount_m),
            heading: ego.heading,
            range: self.spec.range_m,
            cos_half_angle: self.cos_half_angle,
        }
    }

    /// Whether the opponent's point of recognition is in the sector and in line of sight.
    pub fn sees(&self, ego: &Vehicle, opp: &Vehicle, obstructions: &[Aabb]) -> bool {
        let sector = self.sector(ego);
        let p = recognition_point(opp, self.spec.point);
        sector.contains(&p)
            && !(self.spec.occluded && obstructions.iter().any(|o| o.blocks(&sector.apex, &p)))
    }

    /// Whether a standing object of footprint `b` is seen: the point of `b` nearest the
    /// sensor is in the sector and in line of sight past every box of `occluders` but `b`.
    pub fn sees_standing(&self, ego: &Vehicle, b: &Aabb, occluders: &[Aabb]) -> bool {
        let sector = self.sector(ego);
        let a = sector.apex;
        let p = Point2::new(a.x.clamp(b.min.x, b.max.x), a.y.clamp(b.min.y, b.max.y));
        if !sector.contains(&p) {
            return false;
        }
        let (lo, hi) = (
            Point2::new(a.x.min(p.x), a.y.min(p.y)),
            Point2::new(a.x.max(p.x), a.y.max(p.y)),
        );
        !(self.spec.occluded
            && occluders.iter().any(|o| {
                // Only a box that overlaps the sight line's bounding box can block it.
                o != b
                    && o.min.x <= hi.x
                    && o.max.x >= lo.x
                    && o.min.y <= hi.y
                    && o.max.y >= lo.y
                    && o.blocks(&a, &p)
            }))
    }
}

/// The opponent's point a sensor must see.
pub fn recognition_point(opp: &Vehicle, point: Recognition) -> Point2<f64> {
    match point {
        Recognition::Front => opp.front_center(),
        Recognition::Centre => opp.center,
        Recognition::Antenna => opp.behind_front(opp.shape.antenna_behind_front_m),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;

    fn world() -> (Config, Vehicle, Vehicle) {
        let cfg = Config::default();
        let ego = Vehicle::new(
            cfg.vehicles.car,
            Point2::new(0.0, -20.0),
            heading(0.0, 1.0),
            10.0,
        );
        let opp = Vehicle::new(
            cfg.vehicles.car,
            Point2::new(20.0, 0.0),
            heading(-1.0, 0.0),
            10.0,
        );
        (cfg, ego, opp)
    }

    #[test]
    fn points_of_recognition() {
        let (_, _, opp) = world();
        assert_eq!(
            recognition_point(&opp, Recognition::Front),
            Point2::new(17.7, 0.0)
        );
        assert_eq!(
            recognition_point(&opp, Recognition::Centre),
            Point2::new(20.0, 0.0)
        );
        assert!((recognition_point(&opp, Recognition::Antenna).x - 21.45).abs() < 1e-12);
    }

    #[test]
    fn medium_sector_edge_hand_computed() {
        // Mid: apex 0.25 m behind the front of an ego centred at (0, −20): (0, −17.95).
        // 120°: the edge runs at 30° above east. A front point at height 0 is on the edge
        // when x = 17.95 / tan 30° = 31.090…; just inside a hair nearer, outside a hair farther.
        let (cfg, ego, mut opp) = world();
        let s = Sensor::new(cfg.sensors.mid);
        let edge = 17.95 / 30.0_f64.to_radians().tan();
        opp.center.x = edge + 2.3 - 1e-6;
        assert!(s.sees(&ego, &opp, &[]));
        opp.center.x = edge + 2.3 + 1e-6;
        assert!(!s.sees(&ego, &opp, &[]));
    }

    #[test]
    fn building_corner_hides_and_reveals_hand_computed() {
        // Building corner (3.25, −6.75). Apex (0, −17.95); the line through the corner meets
        // y = 0 at x = 3.25 · 17.95 / (17.95 − 6.75) = 5.2087…
        let (cfg, ego, mut opp) = world();
        let s = Sensor::new(cfg.sensors.mid);
        let building = [Aabb::from_corners(
            Point2::new(3.25, -6.75),
            Point2::new(1000.0, -1000.0),
        )];
        let x_edge = 3.25 * 17.95 / (17.95 - 6.75);
        opp.center.x = x_edge + 2.3 - 1e-6;
        assert!(s.sees(&ego, &opp, &building), "just visible");
        opp.center.x = x_edge + 2.3 + 1e-6;
        assert!(!s.sees(&ego, &opp, &building), "just hidden");
        // V2X is never occluded.
        let v2x = Sensor::new(cfg.sensors.v2x);
        assert!(v2x.sees(&ego, &opp, &building));
    }

    #[test]
    fn minimal_set_needs_the_centre_and_its_own_mount() {
        // Min: apex 1.40 m behind the front: (0, −19.1); 100°: edge 40° above east.
        let (cfg, ego, mut opp) = world();
        let s = Sensor::new(cfg.sensors.min);
        let edge = 19.1 / 40.0_f64.to_radians().tan();
        opp.center.x = edge - 1e-6;
        assert!(s.sees(&ego, &opp, &[]));
        opp.center.x = edge + 1e-6;
        assert!(!s.sees(&ego, &opp, &[]));
    }
}
