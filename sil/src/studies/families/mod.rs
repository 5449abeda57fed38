//! Encounters that must not brake: families of near misses on the paper's 35 scenarios, the
//! cases they make, and what the controller did in them (`sil false-activations`).
//!
//! - **Gap acceptance** ([`Encounter::Gap`]): the opponent crosses a post-encroachment time
//!   ahead of the ego, or the ego passes first and the opponent arrives that long after it.
//! - **Yielding** ([`Encounter::Yield`]): timed like the paper's case, the opponent brakes
//!   and stops before the ego's lane.
//! - **V2X clutter** ([`Encounter::Clutter`], CAM chains only): equipped parked and following
//!   cars, a crossing car that has passed.
//! - **Parked and oncoming** ([`Encounter::ParkedOncoming`]): the parked rows as standing cars
//!   the sensors report, a car in the oncoming lane, an empty crossing road
//!   (`crate::model::others`).
//!
//! Every case is a near miss by construction: unbraked, the two never touch (tested for
//! every case of the shipped families). Any activation in them is a false one. The command
//! runs them, and Table V, in the paper's mode and the improved one (`[controller]
//! stop_aware`).

pub mod bound;
pub mod plot;
pub mod report;

use crate::model::config::{check_impacts, check_speeds, value_error, ConfigError, SimConfig};
use crate::model::limits;
use crate::model::scenarios::{scenarios, Case, Encounter, Variation};
use serde::{Deserialize, Serialize};

/// The shipped families (`config/families.toml`), a file on top of the defaults.
pub const FAMILIES_TOML: &str = include_str!("../../../config/families.toml");

/// `[families]`: which scenarios and speeds, and each family's parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FamiliesConfig {
    /// Scenario numbers (all when absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scenarios: Option<Vec<u32>>,
    /// Speeds with a car opponent.
    pub car: SpeedLists,
    /// Speeds with a bicycle opponent.
    pub bicycle: SpeedLists,
    /// Gap acceptance.
    pub gap: GapFamily,
    /// Yielding opponents.
    #[serde(rename = "yield")]
    pub yielding: YieldFamily,
    /// V2X clutter (absent: the family is not run).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub v2x_clutter: Option<GapFamily>,
    /// Parked rows and oncoming traffic (absent: the family is not run).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub parked_oncoming: Option<ParkedOncomingFamily>,
}

/// Parked rows and oncoming traffic: the oncoming car's side-to-side gaps and meeting times.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParkedOncomingFamily {
    /// Side-to-side gaps between the oncoming car and the ego (m).
    pub gap_m: Vec<f64>,
    /// When the two fronts are level, before the ego's front reaches the crossing (s).
    pub meet_s: Vec<f64>,
}

/// Ego and opponent speeds (km/h).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpeedLists {
    /// Ego speeds.
    pub ego_kph: Vec<f64>,
    /// Opponent speeds.
    pub opp_kph: Vec<f64>,
}

/// Gap acceptance: post-encroachment times (s).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GapFamily {
    /// Post-encroachment times (s), see [`Encounter::Gap`].
    pub pet_s: Vec<f64>,
}

/// Yielding opponents: decelerations, stop gaps and the impact timing they keep.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct YieldFamily {
    /// Decelerations (m/s²).
    pub decel_mps2: Vec<f64>,
    /// Gaps between the stopped front and the ego's lane (m).
    pub stop_gap_m: Vec<f64>,
    /// Impact locations (%) whose timing they keep.
    pub impact_pct: Vec<f64>,
}

/// A family of encounters.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Family {
    /// Gap acceptance.
    Gap,
    /// Yielding opponent.
    Yield,
    /// V2X clutter: parked and following equipped cars, a crossing car that has passed.
    Clutter,
    /// Parked rows the sensors report, a car in the oncoming lane, no crossing traffic.
    ParkedOncoming,
}

impl Family {
    /// Every family, in report order.
    pub const ALL: [Family; 4] = [
        Family::Gap,
        Family::Yield,
        Family::Clutter,
        Family::ParkedOncoming,
    ];

    /// Its name (`gap`, `yield`), as in [`Encounter::family`].
    pub fn name(self) -> &'static str {
        match self {
            Family::Gap => "gap",
            Family::Yield => "yield",
            Family::Clutter => "v2x_clutter",
            Family::ParkedOncoming => "parked_oncoming",
        }
    }
}

impl FamiliesConfig {
    /// The encounters of `family` with their impact location: one variation each.
    fn encounters(&self, family: Family) -> Vec<(Encounter, f64)> {
        match family {
            Family::Gap => self
                .gap
                .pet_s
                .iter()
                .map(|&pet_s| (Encounter::Gap { pet_s }, 50.0))
                .collect(),
            Family::Clutter => self
                .v2x_clutter
                .iter()
                .flat_map(|c| c.pet_s.iter())
                .map(|&pet_s| (Encounter::Clutter { pet_s }, 50.0))
                .collect(),
            Family::ParkedOncoming => {
                let mut out = Vec::new();
                for p in self.parked_oncoming.iter() {
                    for &meet_s in &p.meet_s {
                        for &gap_m in &p.gap_m {
                            out.push((Encounter::ParkedOncoming { gap_m, meet_s }, 50.0));
                        }
                    }
                }
                out
            }
            Family::Yield => {
                let y = &self.yielding;
                let mut out = Vec::new();
                for &impact in &y.impact_pct {
                    for &decel_mps2 in &y.decel_mps2 {
                        for &stop_gap_m in &y.stop_gap_m {
                            let e = Encounter::Yield {
                                decel_mps2,
                                stop_gap_m,
                            };
                            out.push((e, impact));
                        }
                    }
                }
                out
            }
        }
    }

    /// Every case of `family`: scenario by scenario, then opponent speed, ego speed and the
    /// family's encounters.
    pub fn cases(&self, cfg: &SimConfig, family: Family) -> Vec<Case> {
        let encounters = self.encounters(family);
        let mut out = Vec::new();
        for scenario in scenarios(cfg) {
            if self
                .scenarios
                .as_ref()
                .is_some_and(|l| !l.contains(&scenario.id))
            {
                continue;
            }
            let speeds = match (family, scenario.opponent) {
                // Its moving road user is the oncoming car, whatever crosses elsewhere.
                (Family::ParkedOncoming, _) | (_, crate::model::config::OpponentKind::Car) => {
                    &self.car
                }
                (_, crate::model::config::OpponentKind::Bicycle) => &self.bicycle,
            };
            // A one-way road has no oncoming car: its speed and gap change nothing, so one
            // encounter per ego speed (the lists' first) is all there is.
            let one_way = family == Family::ParkedOncoming
                && scenario.use_case == crate::model::config::UseCase::ScpLdOneWay;
            let (opp_list, enc_list) = if one_way {
                (
                    &speeds.opp_kph[..speeds.opp_kph.len().min(1)],
                    &encounters[..encounters.len().min(1)],
                )
            } else {
                (&speeds.opp_kph[..], &encounters[..])
            };
            for &opp_kph in opp_list {
                for &ego_kph in &speeds.ego_kph {
                    for &(encounter, impact_pct) in enc_list {
                        out.push(Case {
                            scenario,
                            variation: Variation {
                                ego_kph,
                                opp_kph,
                                impact_pct,
                            },
                            encounter,
                        });
                    }
                }
            }
        }
        out
    }
}

impl FamiliesConfig {
    /// The families `sil false-activations` runs under a V2X, in report order, each with its
    /// cases: those with cases, the clutter family only when `chain` (its stations exist only
    /// in a CAM chain; under the ideal V2X its cases would be gap cases counted twice).
    pub fn runs(&self, cfg: &SimConfig, chain: bool) -> Vec<(Family, Vec<Case>)> {
        Family::ALL
            .iter()
            .map(|&f| (f, self.cases(cfg, f)))
            .filter(|(_, c)| !c.is_empty())
            .filter(|(f, _)| *f != Family::Clutter || chain)
            .collect()
    }
}

impl FamiliesConfig {
    /// Every listed speed and encounter parameter within the world's limits
    /// ([`crate::model::limits`]), named by key and entry.
    pub fn check(&self) -> Result<(), ConfigError> {
        for (kind, l) in [("car", &self.car), ("bicycle", &self.bicycle)] {
            check_speeds(&format!("families.{kind}.ego_kph"), "ego speed", &l.ego_kph)?;
            check_speeds(
                &format!("families.{kind}.opp_kph"),
                "opponent speed",
                &l.opp_kph,
            )?;
        }
        for (i, &pet_s) in self.gap.pet_s.iter().enumerate() {
            limits::check_encounter(Encounter::Gap { pet_s })
                .map_err(value_error(format!("families.gap.pet_s[{i}]")))?;
        }
        for (i, &pet_s) in self
            .v2x_clutter
            .iter()
            .flat_map(|c| c.pet_s.iter())
            .enumerate()
        {
            limits::check_encounter(Encounter::Clutter { pet_s })
                .map_err(value_error(format!("families.v2x_clutter.pet_s[{i}]")))?;
        }
        if let Some(p) = &self.parked_oncoming {
            for (i, &gap_m) in p.gap_m.iter().enumerate() {
                let e = Encounter::ParkedOncoming { gap_m, meet_s: 0.0 };
                limits::check_encounter(e)
                    .map_err(value_error(format!("families.parked_oncoming.gap_m[{i}]")))?;
            }
            for (i, &meet_s) in p.meet_s.iter().enumerate() {
                let e = Encounter::ParkedOncoming { gap_m: 1.0, meet_s };
                limits::check_encounter(e)
                    .map_err(value_error(format!("families.parked_oncoming.meet_s[{i}]")))?;
            }
        }
        let y = &self.yielding;
        for (i, &decel_mps2) in y.decel_mps2.iter().enumerate() {
            let e = Encounter::Yield {
                decel_mps2,
                stop_gap_m: 0.0,
            };
            limits::check_encounter(e)
                .map_err(value_error(format!("families.yield.decel_mps2[{i}]")))?;
        }
        for (i, &stop_gap_m) in y.stop_gap_m.iter().enumerate() {
            let e = Encounter::Yield {
                decel_mps2: 1.0,
                stop_gap_m,
            };
            limits::check_encounter(e)
                .map_err(value_error(format!("families.yield.stop_gap_m[{i}]")))?;
        }
        check_impacts("families.yield.impact_pct", &y.impact_pct)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;
    use crate::model::actuator::Actuator;
    use crate::model::{World, EGO_LANE_HALF_WIDTH_M};

    /// The world of `case` without any braking, slot by slot to its end (settled, or with
    /// `to_cap` the time cap): the states, and whether the two ever touched.
    fn unbraked(case: &Case, cfg: &Config) -> (Vec<World>, bool) {
        run_unbraked(case, cfg, false)
    }

    fn run_unbraked(case: &Case, cfg: &Config, to_cap: bool) -> (Vec<World>, bool) {
        let dt = cfg.world.slot_s;
        let mut act = Actuator::new(12, cfg.actuator.release_jerk_mps3);
        let mut w = World::place(case, cfg);
        let mut states = vec![w];
        for _ in 0..cfg.slots(cfg.world.max_time_s) {
            let motion = act.advance(w.ego.speed, dt);
            w.advance(&motion, dt);
            states.push(w);
            if w.in_contact() {
                return (states, true);
            }
            if w.settled() && !to_cap {
                break;
            }
        }
        (states, false)
    }

    #[test]
    fn every_shipped_encounter_is_a_near_miss_unbraked() {
        let cfg = crate::config::Config::families_default();
        let fam = cfg.families.clone().unwrap();
        let mut parked_oncoming = 0;
        for family in Family::ALL {
            let cases = fam.cases(&cfg, family);
            assert!(cases.len() > 1000, "{}: {}", family.name(), cases.len());
            for case in &cases {
                let (states, touched) = unbraked(case, &cfg);
                assert!(!touched, "{case:?}");
                // The parked and oncoming cars: never nearer than 0.75 m (scenario 35's row,
                // 1.65 m from the ego's path) to the ego's footprint, to its end at the
                // crossing.
                if let Encounter::ParkedOncoming { .. } = case.encounter {
                    parked_oncoming += 1;
                    let last = states.last().unwrap();
                    assert!(
                        last.ego.center.y > 0.0,
                        "{case:?}: ended before the crossing"
                    );
                    let margin = states
                        .iter()
                        .map(|w| w.others.unwrap().clearance(&w.ego))
                        .fold(f64::INFINITY, f64::min);
                    assert!(margin >= 0.75 - 1e-9, "{case:?}: {margin}");
                }
            }
        }
        assert_eq!(
            parked_oncoming,
            fam.cases(&cfg, Family::ParkedOncoming).len(),
            "every parked-and-oncoming case had its margin measured"
        );
        // The margin is measured: the oncoming car moved into the ego's lane touches it.
        let mut near = fam.cases(&cfg, Family::ParkedOncoming)[0];
        near.encounter = Encounter::ParkedOncoming {
            gap_m: 0.05,
            meet_s: 2.0,
        };
        let (states, _) = unbraked(&near, &cfg);
        let margin = states
            .iter()
            .map(|w| w.others.unwrap().clearance(&w.ego))
            .fold(f64::INFINITY, f64::min);
        assert!((margin - 0.05).abs() < 1e-9, "{margin}");
        // The same placement as a paper case does touch: the check can fail.
        let mut paper = fam.cases(&cfg, Family::Yield)[0];
        paper.encounter = Encounter::Paper;
        assert!(unbraked(&paper, &cfg).1);
    }

    #[test]
    fn a_yielding_opponent_stops_its_front_at_the_gap_before_the_lane() {
        let cfg = crate::config::Config::families_default();
        let fam = cfg.families.clone().unwrap();
        let sample: Vec<_> = fam
            .cases(&cfg, Family::Yield)
            .into_iter()
            .step_by(97)
            .collect();
        assert!(sample.len() > 10, "{} yielding cases", sample.len());
        for case in &sample {
            let Encounter::Yield { stop_gap_m, .. } = case.encounter else {
                unreachable!()
            };
            let (states, _) = run_unbraked(case, &cfg, true);
            let last = states.last().unwrap();
            assert_eq!(last.opp.speed, 0.0, "{case:?}");
            let front = last.opp.front_center().x.abs();
            assert!(
                (front - (EGO_LANE_HALF_WIDTH_M + stop_gap_m)).abs() < 1e-6,
                "{case:?}: {front}"
            );
            // It kept its speed until it braked, then slowed monotonically.
            let v0 = case.variation.opp_kph / 3.6;
            assert!((states[1].opp.speed - v0).abs() < 1e-12);
            assert!(states.windows(2).all(|w| w[1].opp.speed <= w[0].opp.speed));
        }
    }

    /// The post-encroachment time the world shows: from one leaving the conflict zone to the
    /// other entering it, measured on the slot grid.
    fn measured_pet(case: &Case, cfg: &Config) -> f64 {
        let (states, touched) = run_unbraked(case, cfg, true);
        assert!(!touched);
        let dt = cfg.world.slot_s;
        let (half_opp_w, half_ego_w) = (
            0.5 * states[0].opp.shape.width_m,
            0.5 * states[0].ego.shape.width_m,
        );
        let (l_e, l_o) = (states[0].ego.shape.length_m, states[0].opp.shape.length_m);
        // Along each one's own direction of travel: the ego along +y, the opponent along x.
        let dir = crate::model::geometry::direction(&states[0].opp.heading).x;
        let ego_in = |w: &World| w.ego.front_center().y >= -half_opp_w;
        let ego_out = |w: &World| w.ego.front_center().y - l_e > half_opp_w;
        let opp_in = |w: &World| w.opp.front_center().x * dir >= -half_ego_w;
        let opp_out = |w: &World| w.opp.front_center().x * dir - l_o > half_ego_w;
        let first =
            |f: &dyn Fn(&World) -> bool| states.iter().position(f).map(|k| k as f64 * dt).unwrap();
        match case.encounter {
            Encounter::Gap { pet_s } if pet_s > 0.0 => first(&ego_in) - first(&opp_out),
            Encounter::Gap { .. } => -(first(&opp_in) - first(&ego_out)),
            _ => unreachable!(),
        }
    }

    #[test]
    fn a_gap_has_the_post_encroachment_time_it_names() {
        let cfg = crate::config::Config::families_default();
        let fam = cfg.families.clone().unwrap();
        let sample: Vec<_> = fam
            .cases(&cfg, Family::Gap)
            .into_iter()
            .step_by(53)
            .collect();
        assert!(sample.len() > 10, "{} gap cases", sample.len());
        for case in &sample {
            let Encounter::Gap { pet_s } = case.encounter else {
                unreachable!()
            };
            let pet = measured_pet(case, &cfg);
            assert!(
                (pet - pet_s).abs() <= 2.0 * cfg.world.slot_s,
                "{case:?}: {pet}"
            );
        }
    }

    #[test]
    fn the_oncoming_car_keeps_its_gap_and_meets_the_ego_when_it_says() {
        let cfg = crate::config::Config::families_default();
        let fam = cfg.families.clone().unwrap();
        let mut checked = 0;
        for case in fam.cases(&cfg, Family::ParkedOncoming).iter().step_by(7) {
            let Encounter::ParkedOncoming { gap_m, meet_s } = case.encounter else {
                unreachable!()
            };
            let (states, _) = unbraked(case, &cfg);
            let one_way = case.scenario.use_case == crate::config::UseCase::ScpLdOneWay;
            assert_eq!(states[0].others.unwrap().oncoming.is_none(), one_way);
            if one_way {
                continue;
            }
            let dt = cfg.world.slot_s;
            let k_meet = ((cfg.world.contact_time_s - meet_s) / dt).round() as usize;
            for (k, w) in states.iter().enumerate() {
                let o = w.others.unwrap().oncoming.unwrap();
                // Side to side: centre lines a car's width plus the gap apart, the oncoming
                // car to the ego's west, both straight.
                let side =
                    (w.ego.center.x - o.center.x) - 0.5 * (w.ego.shape.width_m + o.shape.width_m);
                assert!((side - gap_m).abs() < 1e-9, "{case:?} at {k}: {side}");
                assert_eq!(o.heading, crate::model::geometry::heading(0.0, -1.0));
                assert!((o.speed - case.variation.opp_kph / 3.6).abs() < 1e-12);
                if k == k_meet {
                    let level = o.front_center().y - w.ego.front_center().y;
                    assert!(level.abs() < 1e-6, "{case:?}: fronts {level} m apart");
                }
            }
            checked += 1;
        }
        assert!(checked > 100, "{checked}");
    }

    /// Watches which sensor and V2X objects the controller is given, slot by slot.
    #[derive(Default)]
    struct Ids {
        sensor: Vec<Vec<u16>>,
        v2x: Vec<Vec<u16>>,
    }

    impl crate::engine::Observer for Ids {
        fn slot(&mut self, view: &crate::engine::SlotView<'_>) {
            self.sensor
                .push(view.inputs.sensor.iter().map(|o| o.id).collect());
            self.v2x
                .push(view.inputs.v2x.iter().map(|o| o.id).collect());
        }
    }

    #[test]
    fn parked_cars_and_the_oncoming_car_reach_the_controller_and_both_paths_agree() {
        use crate::config::{system_config, SensorSet, System};
        use crate::engine::{run_case, run_harnesses, Harness, NoObserver};
        use crate::model::others::{ONCOMING_SENSOR_ID, ONCOMING_V2X_ID, PARKED_SENSOR_ID};
        let mut cfg = crate::config::Config::families_default();
        let fam = cfg.families.as_mut().unwrap();
        fam.scenarios = Some(vec![1, 2, 21, 35]);
        fam.car.ego_kph = vec![30.0, 60.0];
        fam.car.opp_kph = vec![50.0];
        let fam = fam.clone();
        let cases = fam.cases(&cfg, Family::ParkedOncoming);
        // Scenarios 1, 2, 35: 2 ego speeds × 2 gaps × 2 meets; the one-way 21: 2 ego speeds.
        assert_eq!(cases.len(), 3 * 8 + 2);
        let two = system_config(SensorSet::Mid, System::TwoStage, Some(2.0));
        let h = Harness::new(&cfg, two).unwrap();
        let parked = |ids: &Ids| {
            ids.sensor
                .iter()
                .filter(|l| l.iter().any(|&i| i >= PARKED_SENSOR_ID))
                .count()
        };
        for case in &cases {
            let mut ids = Ids::default();
            run_case(&h, case, None, &mut ids).unwrap();
            let n = parked(&ids);
            match case.scenario.id {
                // Parked rows: standing cars in the sensor list of some slots, not of all.
                1 | 21 | 35 => assert!(n > 10 && n < ids.sensor.len(), "{case:?}: {n}"),
                _ => assert_eq!(n, 0, "{case:?}: a building has no parked cars"),
            }
            assert!(ids
                .sensor
                .iter()
                .all(|l| l.len() <= controller::MAX_SENSOR_OBJECTS));
            let oncoming = ids.sensor.iter().any(|l| l.contains(&ONCOMING_SENSOR_ID));
            let equipped = ids.v2x.iter().any(|l| l.contains(&ONCOMING_V2X_ID));
            let one_way = case.scenario.id == 21;
            assert_eq!((oncoming, equipped), (!one_way, !one_way), "{case:?}");
        }
        // The shared run of several configurations is each one's own run, in both modes.
        let systems = [
            two,
            system_config(SensorSet::Prem, System::TwoStage, Some(1.25)),
            system_config(SensorSet::Min, System::Aeb, None),
        ];
        for stop_aware in [false, true] {
            cfg.controller.stop_aware = stop_aware;
            let hs: Vec<Harness> = systems
                .iter()
                .map(|s| Harness::new(&cfg, *s).unwrap())
                .collect();
            let shared = run_harnesses(&hs, &cases, &|_| {}).unwrap();
            let alone_cfg = cfg.clone().every_slot();
            assert_eq!(shared.len(), hs.len());
            for (h, run) in hs.iter().zip(&shared) {
                assert_eq!(run.results.len(), cases.len());
                let alone = Harness::new(&alone_cfg, *h.sys()).unwrap();
                for r in &run.results {
                    let o = run_case(&alone, &r.case, None, &mut NoObserver).unwrap();
                    assert_eq!(o, r.outcome, "{:?} {:?}", h.sys(), r.case);
                }
            }
        }
    }

    #[test]
    fn the_families_make_their_cases_in_order_and_the_paper_config_has_none() {
        assert!(Config::default().families.is_none());
        let cfg = crate::config::Config::families_default();
        let fam = cfg.families.clone().unwrap();
        let gap = fam.cases(&cfg, Family::Gap);
        // 35 scenarios × 5 × 5 speeds × 6 PETs.
        assert_eq!(gap.len(), 35 * 25 * 6);
        assert_eq!(fam.cases(&cfg, Family::Yield).len(), 35 * 25 * 9);
        // 24 two-way scenarios × 5 × 5 speeds × 2 gaps × 2 meets; 11 one-way × 5 ego speeds.
        let po = fam.cases(&cfg, Family::ParkedOncoming);
        assert_eq!(po.len(), 24 * 25 * 4 + 11 * 5);
        assert!(po.iter().all(|c| c.encounter.family() == "parked_oncoming"));
        // Car speeds in every scenario, a bicycle scenario's included.
        assert!(po
            .iter()
            .filter(|c| c.scenario.id == 31)
            .all(|c| c.variation.opp_kph >= 20.0));
        assert!(gap.iter().all(|c| c.encounter.family() == "gap"));
        assert_eq!(gap[0].encounter, Encounter::Gap { pet_s: -3.0 });
        assert_eq!(gap[6].variation.ego_kph, 30.0);
        let only = Config::from_toml(&format!("{FAMILIES_TOML}\n")).unwrap();
        assert_eq!(only, cfg);
    }
}
