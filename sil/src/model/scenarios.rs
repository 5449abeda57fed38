//! The paper's 35 scenarios (Table II), their obstructions, and the variations (Table III).

use crate::model::config::{
    ObstructionConfig, ObstructionKind, OpponentKind, SimConfig, UseCase, VariationLists,
};
use crate::model::geometry::{Aabb, Point2};
pub use sil_schema::{Case, Encounter, Scenario, Variation};

/// What a scenario means on the ground: the side its opponent comes from, and the
/// rectangles that block the sensors' sight.
pub trait ScenarioGeometry {
    /// `+1` when the opponent comes from the right (east), `−1` from the left.
    fn side(&self) -> f64;

    /// The obstructions of the scenario (building or parked rows), as rectangles.
    fn obstructions(&self, o: &ObstructionConfig) -> Vec<Aabb>;
}

impl ScenarioGeometry for Scenario {
    fn side(&self) -> f64 {
        match self.use_case {
            UseCase::ScpRd => 1.0,
            UseCase::ScpLd | UseCase::ScpLdOneWay => -1.0,
        }
    }

    fn obstructions(&self, o: &ObstructionConfig) -> Vec<Aabb> {
        let s = self.side();
        let (de, dp) = (self.d_ego, self.d_opp);
        let ego_row = || {
            let near = dp + o.parked_row_gap_m;
            Aabb::from_corners(
                Point2::new(s * de, -near),
                Point2::new(
                    s * (de + o.parked_row_width_m),
                    -(near + o.parked_row_length_m),
                ),
            )
        };
        let opp_row = || {
            let near = de + o.parked_row_gap_m;
            Aabb::from_corners(
                Point2::new(s * near, -dp),
                Point2::new(
                    s * (near + o.parked_row_length_m),
                    -(dp + o.parked_row_width_m),
                ),
            )
        };
        match self.obstruction {
            ObstructionKind::Building => vec![Aabb::from_corners(
                Point2::new(s * de, -dp),
                Point2::new(s * (de + o.building_extent_m), -(dp + o.building_extent_m)),
            )],
            ObstructionKind::ParkedCars => vec![ego_row(), opp_row()],
            ObstructionKind::ParkedCarsEgoRow => vec![ego_row()],
            ObstructionKind::None => Vec::new(),
        }
    }
}

/// The scenarios of the configuration, in order; their numbers must run 1, 2, 3, …
pub fn scenarios(cfg: &SimConfig) -> Vec<Scenario> {
    let mut out = Vec::new();
    for b in &cfg.scenarios {
        let mut id = b.first;
        for &d_ego in &b.d_ego_m {
            for &d_opp in &b.d_opp_m {
                out.push(Scenario {
                    id,
                    use_case: b.use_case,
                    opponent: b.opponent,
                    obstruction: b.obstruction,
                    d_ego,
                    d_opp,
                });
                id += 1;
            }
        }
    }
    out
}

/// Every combination: opponent speed outermost, then ego speed, then impact location.
pub fn variations(lists: &VariationLists) -> Vec<Variation> {
    let mut out = Vec::new();
    for &opp_kph in &lists.opp_kph {
        for &ego_kph in &lists.ego_kph {
            for &impact_pct in &lists.impact_pct {
                out.push(Variation {
                    ego_kph,
                    opp_kph,
                    impact_pct,
                });
            }
        }
    }
    out
}

/// The paper's case of scenario `id` with `variation`, if the configuration has the scenario.
///
/// ```
/// use sil::config::SimConfig;
/// use sil::model::scenarios::{paper_case, Variation};
/// let v = Variation { ego_kph: 50.0, opp_kph: 30.0, impact_pct: 50.0 };
/// assert_eq!(paper_case(&SimConfig::default(), 2, v).unwrap().scenario.id, 2);
/// assert!(paper_case(&SimConfig::default(), 99, v).is_none());
/// ```
pub fn paper_case(cfg: &SimConfig, id: u32, variation: Variation) -> Option<Case> {
    scenarios(cfg)
        .into_iter()
        .find(|s| s.id == id)
        .map(|scenario| Case {
            scenario,
            variation,
            encounter: Encounter::Paper,
        })
}

/// The variation lists of an opponent kind.
pub fn lists(cfg: &SimConfig, kind: OpponentKind) -> &VariationLists {
    match kind {
        OpponentKind::Car => &cfg.variations.car,
        OpponentKind::Bicycle => &cfg.variations.bicycle,
    }
}

/// Every case of one configuration, scenario by scenario; within a scenario the opponent
/// speed is the outer loop, then the ego speed, then the impact location.
pub fn cases(cfg: &SimConfig) -> Vec<Case> {
    scenarios(cfg)
        .into_iter()
        .flat_map(|scenario| {
            variations(lists(cfg, scenario.opponent))
                .into_iter()
                .map(move |variation| Case {
                    scenario,
                    variation,
                    encounter: Encounter::Paper,
                })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;

    #[test]
    fn thirty_five_scenarios_and_4175_cases() {
        let cfg = Config::default();
        let s = scenarios(&cfg);
        assert_eq!(s.len(), 35);
        assert!(s.iter().enumerate().all(|(i, sc)| sc.id == i as u32 + 1));
        assert_eq!((s[1].d_ego, s[1].d_opp), (3.25, 6.75));
        assert_eq!((s[2].d_ego, s[2].d_opp), (3.25, 7.25));
        assert_eq!((s[4].d_ego, s[4].d_opp), (3.75, 6.75));
        assert_eq!((s[19].d_ego, s[19].d_opp), (7.75, 4.25));
        assert_eq!(s[34].obstruction, ObstructionKind::ParkedCarsEgoRow);
        assert_eq!(
            s.iter()
                .filter(|x| x.opponent == OpponentKind::Bicycle)
                .count(),
            4
        );
        let c = cases(&cfg);
        assert_eq!(c.len(), 4175);
        let first = c[0].variation;
        assert_eq!(
            (first.opp_kph, first.ego_kph, first.impact_pct),
            (20.0, 20.0, 0.0)
        );
        assert_eq!(c[1].variation.impact_pct, 25.0);
        assert_eq!(c[5].variation.ego_kph, 30.0);
        assert_eq!(c[25].variation.opp_kph, 30.0);
    }

    #[test]
    fn building_corner_and_parked_rows_sit_in_the_quadrant_between_the_approaches() {
        let cfg = Config::default();
        let s = scenarios(&cfg);
        let b = s[1].obstructions(&cfg.obstruction);
        assert_eq!(b[0].min.x, 3.25);
        assert_eq!(b[0].max.y, -6.75);
        // Scenario 11 (LD, parked cars): rows on the west side.
        let rows = s[10].obstructions(&cfg.obstruction);
        assert_eq!(rows[0].max.x, -5.425);
        assert_eq!(rows[0].min.x, -5.425 - 1.8);
        assert_eq!(rows[0].max.y, -1.925 - 5.0);
        assert_eq!(rows[1].max.y, -1.925);
        assert_eq!(rows[1].max.x, -(5.425 + 5.0));
        assert_eq!(rows[1].min.x, -(5.425 + 5.0 + 60.0));
        // Scenario 35: one row along the ego path, its end 25 m south of the crossing.
        let one = s[34].obstructions(&cfg.obstruction);
        assert_eq!(one.len(), 1);
        assert_eq!(
            (one[0].min.x, one[0].max.y, one[0].min.y),
            (1.65, -25.0, -85.0)
        );
    }
}
