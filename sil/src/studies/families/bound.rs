//! The information bound of the false activations: in each yielding encounter, when the
//! opponent's braking first became observable to the controller, and whether that was no
//! later than the paper mode's trigger of a stage. An activation in an encounter whose
//! braking was not observable by then is one no causal controller could have avoided with
//! the paper's knowledge of the opponent: the floor of the family.
//!
//! A source makes the braking observable one delay and one report interval after it first
//! reports the braking opponent: onset (or, when the opponent is out of the source's view at
//! onset, the first slot after it in which it is in view) + the source's delay + its report
//! interval ([`Report`]). The sources are the ones that can deliver the opponent to a stage:
//! stage 1 takes the earlier of the V2X and the onboard sensors, the AEB the sensors alone
//! (stage 2 takes only sensor-confirmed objects).
//!
//! The views are those of the unbraked world (the ego at its speed): up to the first brake of
//! the paper mode's run it is that run's world, so the verdict for the first stage that fires
//! is exact; the AEB's verdict after a stage 1 brake keeps the unbraked ego's view
//! (assumption: a braked ego is farther from the crossing and sees no earlier). The times are
//! the earliest the models allow: a CAM chain's jitter and packet losses only add to them, so
//! the unobservable activations are a lower bound of the floor.

use crate::engine::CaseResult;
use crate::link::station::opponent_station;
use crate::link::v2x_feed::{chain_seed, V2xSource};
use crate::model::actuator::Actuator;
use crate::model::config::{SensorSet, SimConfig, System, SystemConfig};
use crate::model::scenarios::{Case, ScenarioGeometry as _};
use crate::model::sensors::Sensor;
use crate::model::{opponent_shape, World};
use serde::{Deserialize, Serialize};
use v2x::chain::Chain;
use v2x::generation::{CamGenerator, GenerationConfig, Kinematics};
use v2x::profile::ChainConfig;

/// Slack of the comparison of an observable time with a trigger time (s): far below a slot,
/// far above the rounding of times on the slot grid.
const TIME_EPS_S: f64 = 1e-9;

/// How a source reports the opponent: how late, and how often.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Report {
    /// From the state to the controller's input (s).
    pub delay_s: f64,
    /// Between two reports (s).
    pub interval_s: f64,
}

impl Report {
    /// When a change first seen at `seen_s` is observable to the controller: one delay and
    /// one report interval later.
    ///
    /// ```
    /// use sil::studies::families::bound::Report;
    /// let r = Report { delay_s: 0.2, interval_s: 0.01 };
    /// assert!((r.observable_s(7.0) - 7.21).abs() < 1e-12);
    /// ```
    pub fn observable_s(&self, seen_s: f64) -> f64 {
        seen_s + self.delay_s + self.interval_s
    }
}

/// The onboard sensors: the detection delay `[delays] sensor_s` (paper Table VI, 0.2 s) and
/// a report every slot (the sensors are sampled in every slot of the world).
pub fn sensor_report(cfg: &SimConfig) -> Report {
    Report {
        delay_s: cfg.delays.sensor_s,
        interval_s: cfg.world.slot_s,
    }
}

/// The ideal V2X (`ideal` profile): the fixed delay `[delays] v2x_s` (paper's δ_comm,
/// 0.3 s) and the opponent's state in every slot.
pub fn ideal_v2x_report(cfg: &SimConfig) -> Report {
    Report {
        delay_s: cfg.delays.v2x_s,
        interval_s: cfg.world.slot_s,
    }
}

/// A CAM chain's report of a station at `speed_mps`: the channel's fixed latency (its jitter
/// is never negative, `v2x::channel`) plus the unit's verification latency when the stations
/// sign, and the CAM interval of the generation rules ([`cam_interval_s`]).
pub fn cam_report(chain: &ChainConfig, speed_mps: f64) -> Report {
    let verify_ms = if chain.security.defence.signs() {
        chain.security.verification_latency_ms.max(0.0)
    } else {
        0.0
    };
    Report {
        delay_s: (chain.channel.latency.fixed_ms.max(0.0) + verify_ms) / 1000.0,
        interval_s: cam_interval_s(&chain.generation, speed_mps),
    }
}

/// The interval of CAMs a station sends at a constant `speed_mps` on a straight road, as the
/// chain's generator ([`CamGenerator`], EN 302 637-2 §6.1.3) makes them: run for 10 s of
/// 10 ms polls, the last gap between two CAMs (s). At 30 km/h the 4 m position rule gives a
/// CAM every 0.5 s; standing, T_GenCamMax.
///
/// ```
/// use sil::studies::families::bound::cam_interval_s;
/// use v2x::generation::GenerationConfig;
/// let g = GenerationConfig::default();
/// assert_eq!(cam_interval_s(&g, 30.0 / 3.6), 0.5);
/// assert_eq!(cam_interval_s(&g, 0.0), 1.0);
/// ```
pub fn cam_interval_s(generation: &GenerationConfig, speed_mps: f64) -> f64 {
    let mut g = CamGenerator::new(*generation, 0);
    let mut last: Option<i64> = None;
    let mut gap_ms = generation.gen_cam_max_ms.max(1);
    for i in 0..=1000_i64 {
        let now_ms = 10 * i;
        let k = Kinematics {
            position: [0.0, speed_mps * now_ms as f64 / 1000.0],
            heading_deg: 0.0,
            speed_mps,
        };
        if let Some(c) = g.poll(now_ms, &k) {
            if let Some(l) = last {
                gap_ms = c.at_ms - l;
            }
            last = Some(c.at_ms);
        }
    }
    gap_ms as f64 / 1000.0
}

/// What each source saw of a yielding opponent from its braking onset on, in the unbraked
/// world: the first time (s, on the slot grid, but not before the onset) it was in view.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Seen {
    /// When the opponent starts to brake (s from the case's start).
    pub onset_s: f64,
    /// The ideal V2X's sector (`[sensors.v2x]`).
    pub v2x_sector_s: Option<f64>,
    /// A CAM chain's relevance area (`relevance_m` around the ego), when the opponent sends.
    pub cam_s: Option<f64>,
    /// The onboard sets, `min`, `mid`, `prem`.
    pub onboard_s: [Option<f64>; 3],
    /// The opponent's speed before it brakes (m/s).
    pub speed_mps: f64,
}

/// The onboard set's index in [`Seen::onboard_s`].
fn set_index(set: SensorSet) -> usize {
    match set {
        SensorSet::Min => 0,
        SensorSet::Mid => 1,
        SensorSet::Prem => 2,
    }
}

/// Whether the opponent of `case` sends CAMs through `chain`: CAMs on, and equipped by the
/// case's own draw (the chain's penetration, `v2x::chain::Chain::new`).
fn sends_cams(chain: &ChainConfig, case: &Case, cfg: &SimConfig) -> bool {
    let shape = opponent_shape(cfg, case.scenario.opponent);
    // The station as `link::v2x_feed::CaseChain` makes it (its type draws nothing).
    let station = opponent_station(case.scenario.opponent, &shape);
    chain.cams && Chain::new(chain, chain_seed(chain, case), station).equipped()
}

/// What the sources see of the yielding opponent of `case` from its braking onset on (`None`
/// when the case's opponent does not yield), `v2x` the 2-stage systems' V2X.
pub fn seen(case: &Case, cfg: &SimConfig, v2x: &V2xSource) -> Option<Seen> {
    let mut w = World::place(case, cfg);
    let onset_s = w.opp_braking_onset_s()?;
    let speed_mps = w.opp.speed;
    let dt = cfg.world.slot_s;
    let obstructions = case.scenario.obstructions(&cfg.obstruction);
    let sector = Sensor::new(cfg.sensors.v2x);
    let onboard = [
        Sensor::new(cfg.sensors.min),
        Sensor::new(cfg.sensors.mid),
        Sensor::new(cfg.sensors.prem),
    ];
    let cam = match v2x {
        V2xSource::Chain(c) if sends_cams(c, case, cfg) => Some(c.relevance_m),
        _ => None,
    };
    let mut out = Seen {
        onset_s,
        v2x_sector_s: None,
        cam_s: None,
        onboard_s: [None; 3],
        speed_mps,
    };
    let mut act = Actuator::new(0, cfg.actuator.release_jerk_mps3);
    for k in 0..=cfg.slots(cfg.world.max_time_s) {
        let t = k as f64 * dt;
        // The slot whose state holds the onset, and every later one.
        if t + dt > onset_s {
            let at = t.max(onset_s);
            let first = |slot: &mut Option<f64>, now: bool| {
                if slot.is_none() && now {
                    *slot = Some(at);
                }
            };
            first(
                &mut out.v2x_sector_s,
                sector.sees(&w.ego, &w.opp, &obstructions),
            );
            if let Some(r) = cam {
                first(&mut out.cam_s, (w.opp.center - w.ego.center).norm() <= r);
            }
            for (slot, s) in out.onboard_s.iter_mut().zip(&onboard) {
                first(slot, s.sees(&w.ego, &w.opp, &obstructions));
            }
            let all = out.v2x_sector_s.is_some()
                && (cam.is_none() || out.cam_s.is_some())
                && out.onboard_s.iter().all(Option::is_some);
            if all || w.settled() {
                break;
            }
        }
        let motion = act.advance(w.ego.speed, dt);
        w.advance(&motion, dt);
    }
    Some(out)
}

/// [`seen`] of every case, in order (in parallel: each case is its own).
pub fn seen_all(cases: &[Case], cfg: &SimConfig, v2x: &V2xSource) -> Vec<Option<Seen>> {
    use rayon::prelude::*;
    cases.par_iter().map(|c| seen(c, cfg, v2x)).collect()
}

/// When the braking became observable to each stage of a configuration (s; `None`: never
/// within the case).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StageTimes {
    /// Stage 1 (the 2-stage system: V2X or sensors, whichever is first; the AEB alone has
    /// none).
    pub partial_s: Option<f64>,
    /// The AEB (sensors only).
    pub aeb_s: Option<f64>,
}

impl Seen {
    /// The times of `sys`, whose 2-stage system has the V2X `v2x`.
    pub fn stage_times(&self, cfg: &SimConfig, sys: &SystemConfig, v2x: &V2xSource) -> StageTimes {
        let sensor =
            self.onboard_s[set_index(sys.sensor_set)].map(|t| sensor_report(cfg).observable_s(t));
        let partial = match sys.system {
            System::Aeb => None,
            System::TwoStage => {
                let radio = match v2x {
                    V2xSource::Ideal => self
                        .v2x_sector_s
                        .map(|t| ideal_v2x_report(cfg).observable_s(t)),
                    V2xSource::Chain(c) => self
                        .cam_s
                        .map(|t| cam_report(c, self.speed_mps).observable_s(t)),
                    V2xSource::Off => None,
                };
                match (radio, sensor) {
                    (Some(a), Some(b)) => Some(a.min(b)),
                    (a, b) => a.or(b),
                }
            }
        };
        StageTimes {
            partial_s: partial,
            aeb_s: sensor,
        }
    }
}

/// Whether braking observable at `observable_s` was so by the paper mode's trigger
/// `paper_trigger_s` (a stage the paper mode does not trigger: observable).
pub fn observable_by(observable_s: Option<f64>, paper_trigger_s: Option<f64>) -> bool {
    match (observable_s, paper_trigger_s) {
        (_, None) => true,
        (None, Some(_)) => false,
        (Some(o), Some(t)) => o <= t + TIME_EPS_S,
    }
}

/// A row's activations split by observability: among the encounters whose braking was
/// observable by the paper mode's trigger of the stage (every encounter of a family without
/// yielding), the encounters and the activations.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Observable {
    /// Encounters observable for the configuration's first stage (stage 1 of the 2-stage
    /// system, the AEB alone's AEB).
    pub observable_encounters: u64,
    /// Encounters observable for the AEB.
    pub observable_aeb_encounters: u64,
    /// Stage 1's activations among the encounters observable for stage 1.
    pub observable_partial_activations: u64,
    /// The AEB's activations among the encounters observable for the AEB.
    pub observable_aeb_activations: u64,
    /// Stage 1's observable activations per 1,000 observable encounters.
    pub observable_partial_per_1000: f64,
    /// The AEB's observable activations per 1,000 encounters observable for the AEB.
    pub observable_aeb_per_1000: f64,
}

/// The split of `results` (one configuration `sys`, one mode) by observability: `paper` are
/// the paper mode's results of the same cases under `sys`, `times` each case's
/// [`StageTimes`] (`None`: the case does not yield, every stage observable).
pub fn split(
    sys: &SystemConfig,
    results: &[CaseResult],
    paper: &[CaseResult],
    times: &[Option<StageTimes>],
) -> Observable {
    let (mut enc, mut enc_aeb, mut partial, mut aeb) = (0u64, 0u64, 0u64, 0u64);
    for ((r, p), t) in results.iter().zip(paper).zip(times) {
        let (obs_partial, obs_aeb) = match t {
            None => (true, true),
            Some(t) => (
                observable_by(t.partial_s, p.outcome.partial_trigger_s),
                observable_by(t.aeb_s, p.outcome.emergency_trigger_s),
            ),
        };
        let first = match sys.system {
            System::TwoStage => obs_partial,
            System::Aeb => obs_aeb,
        };
        enc += u64::from(first);
        enc_aeb += u64::from(obs_aeb);
        partial += u64::from(obs_partial && r.outcome.partial_trigger_s.is_some());
        aeb += u64::from(obs_aeb && r.outcome.emergency_trigger_s.is_some());
    }
    let per_1000 = |k: u64, n: u64| {
        if n == 0 {
            0.0
        } else {
            1000.0 * k as f64 / n as f64
        }
    };
    Observable {
        observable_encounters: enc,
        observable_aeb_encounters: enc_aeb,
        observable_partial_activations: partial,
        observable_aeb_activations: aeb,
        observable_partial_per_1000: per_1000(partial, enc),
        observable_aeb_per_1000: per_1000(aeb, enc_aeb),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{system_config, Config};
    use crate::engine::run_all;
    use crate::model::config::{ObstructionKind, OpponentKind};
    use crate::model::scenarios::Encounter;
    use crate::studies::families::Family;
    use std::sync::Arc;

    /// A yielding car at 30 km/h, impact 50 %, 3.5 m/s² to 1.5 m before the lane, the ego at
    /// 60 km/h, on the open crossing (no obstruction: every source sees it at onset).
    fn open_yield(cfg: &Config) -> Case {
        let fam = cfg.families.clone().unwrap();
        let mut case = *fam
            .cases(cfg, Family::Yield)
            .iter()
            .find(|c| {
                c.scenario.opponent == OpponentKind::Car
                    && c.variation.opp_kph == 30.0
                    && c.variation.ego_kph == 60.0
                    && c.encounter
                        == Encounter::Yield {
                            decel_mps2: 3.5,
                            stop_gap_m: 1.5,
                        }
            })
            .unwrap();
        case.scenario.obstruction = ObstructionKind::None;
        case
    }

    #[test]
    fn a_yielding_car_is_observable_one_delay_and_one_report_after_its_onset() {
        let cfg = Config::families_default();
        let case = open_yield(&cfg);
        // By hand: its front starts v t_c − L/2 = 83.33 − 2.3 m from the crossing's centre,
        // stops 1.75 + 1.5 m from it, and brakes over v²/(2a) = 9.92 m:
        // onset = (81.03 − 3.25 − 9.92) / 8.33 = 8.1435 s.
        let v: f64 = 30.0 / 3.6;
        let hand = (v * 10.0 - 2.3 - 3.25 - v * v / 7.0) / v;
        assert!((hand - 8.143_53).abs() < 1e-4, "{hand}");
        let s = seen(&case, &cfg, &V2xSource::Ideal).unwrap();
        assert!((s.onset_s - hand).abs() < 1e-9, "{}", s.onset_s);
        // The exported scenario's trigger says the same, and the world's motion agrees: at
        // its speed up to the onset's slot, slower after it.
        let w0 = World::place(&case, &cfg);
        let xosc =
            crate::model::openscenario::xosc::yield_brake_time(&w0, 3.5, 1.5, case.scenario.side());
        assert!((xosc - hand).abs() < 1e-9, "{xosc}");
        let (mut w, dt) = (w0, cfg.world.slot_s);
        let mut act = Actuator::new(0, 45.0);
        let k_on = (hand / dt).floor() as usize;
        for k in 0..=k_on + 1 {
            if k == k_on {
                assert_eq!(w.opp.speed, v);
            }
            let m = act.advance(w.ego.speed, dt);
            w.advance(&m, dt);
        }
        assert!(w.opp.speed < v);
        // At onset the ego is 34 m short of the crossing, the car's front 13 m out: inside
        // every sector, nothing in the way.
        assert_eq!(s.v2x_sector_s, Some(s.onset_s));
        assert_eq!(s.onboard_s, [Some(s.onset_s); 3]);
        assert_eq!(s.cam_s, None, "the ideal V2X sends no CAMs");
        let two = system_config(SensorSet::Mid, System::TwoStage, Some(2.0));
        let t = s.stage_times(&cfg, &two, &V2xSource::Ideal);
        // The sensors (0.2 s + one 10 ms slot) beat the ideal V2X (0.3 s + one slot).
        assert!((t.partial_s.unwrap() - (hand + 0.21)).abs() < 1e-9, "{t:?}");
        assert!((t.aeb_s.unwrap() - (hand + 0.21)).abs() < 1e-9, "{t:?}");
        let aeb = system_config(SensorSet::Mid, System::Aeb, None);
        let t = s.stage_times(&cfg, &aeb, &V2xSource::Ideal);
        assert_eq!(t.partial_s, None, "the AEB alone has no stage 1");
        // The etsi chain: the car sends (penetration 1), 0.3 s latency, a CAM every 0.5 s
        // at 30 km/h (the 4 m rule on the 100 ms checks).
        let etsi = crate::link::v2x_feed::load_profile("etsi").unwrap();
        let chain = *etsi.chain().unwrap();
        let r = cam_report(&chain, v);
        assert!(
            (r.delay_s - 0.3).abs() < 1e-12 && r.interval_s == 0.5,
            "{r:?}"
        );
        let src = V2xSource::Chain(Arc::new(chain));
        let s = seen(&case, &cfg, &src).unwrap();
        assert_eq!(s.cam_s, Some(s.onset_s));
        let t = s.stage_times(&cfg, &two, &src);
        assert!((t.partial_s.unwrap() - (hand + 0.21)).abs() < 1e-9);
        // Without V2X and without sensors: never.
        let blind = Seen {
            onboard_s: [None; 3],
            ..s
        };
        let t = blind.stage_times(&cfg, &two, &src);
        assert!((t.partial_s.unwrap() - (hand + 0.8)).abs() < 1e-9, "{t:?}");
        assert_eq!(t.aeb_s, None);
        assert_eq!(
            blind.stage_times(&cfg, &two, &V2xSource::Off).partial_s,
            None
        );
        // A paper case does not yield.
        let mut paper = case;
        paper.encounter = Encounter::Paper;
        assert_eq!(seen(&paper, &cfg, &V2xSource::Ideal), None);
    }

    #[test]
    fn behind_the_building_the_sensors_see_the_braking_car_only_later() {
        let cfg = Config::families_default();
        let mut case = open_yield(&cfg);
        case.scenario.obstruction = ObstructionKind::Building;
        let s = seen(&case, &cfg, &V2xSource::Ideal).unwrap();
        // The V2X sector is not occluded; the sensors are.
        assert_eq!(s.v2x_sector_s, Some(s.onset_s));
        let mid = s.onboard_s[1].unwrap();
        assert!(mid > s.onset_s, "{s:?}");
        // Seen on the slot grid.
        let k = mid / cfg.world.slot_s;
        assert!((k - k.round()).abs() < 1e-6, "{mid}");
        let two = system_config(SensorSet::Mid, System::TwoStage, Some(2.0));
        let t = s.stage_times(&cfg, &two, &V2xSource::Ideal);
        assert!((t.partial_s.unwrap() - (s.onset_s + 0.31)).abs() < 1e-9);
        assert!((t.aeb_s.unwrap() - (mid + 0.21)).abs() < 1e-9);
    }

    #[test]
    fn observable_by_the_trigger_or_when_there_is_none() {
        assert!(observable_by(None, None));
        assert!(observable_by(Some(3.0), None));
        assert!(!observable_by(None, Some(3.0)));
        assert!(observable_by(Some(3.0), Some(3.0)));
        assert!(observable_by(Some(2.99), Some(3.0)));
        assert!(!observable_by(Some(3.01), Some(3.0)));
    }

    #[test]
    fn cam_intervals_follow_the_generation_rules() {
        let g = GenerationConfig::default();
        // > 4 m between CAMs on 100 ms checks: 60 km/h 0.3 s, 20 km/h 0.8 s, 10 km/h 1 s
        // (T_GenCamMax), 200 km/h T_GenCamMin.
        for (kph, gap) in [(60.0, 0.3), (20.0, 0.8), (10.0, 1.0), (200.0, 0.1)] {
            assert_eq!(cam_interval_s(&g, kph / 3.6), gap, "{kph}");
        }
    }

    #[test]
    fn the_split_adds_up_and_counts_what_a_direct_computation_counts() {
        let mut cfg = Config::families_default();
        let fam = cfg.families.as_mut().unwrap();
        fam.scenarios = Some(vec![1, 2, 21, 28]);
        fam.car.ego_kph = vec![30.0, 60.0];
        fam.car.opp_kph = vec![30.0, 50.0];
        let fam = fam.clone();
        let systems = [
            system_config(SensorSet::Mid, System::TwoStage, Some(2.0)),
            system_config(SensorSet::Min, System::TwoStage, Some(1.5)),
            system_config(SensorSet::Prem, System::Aeb, None),
        ];
        let cases = fam.cases(&cfg, Family::Yield);
        assert_eq!(cases.len(), 4 * 4 * 9);
        let paper = run_all(&cfg, &systems, &cases, &|_| {}).unwrap();
        let mut improved_cfg = cfg.clone();
        improved_cfg.controller.stop_aware = true;
        let improved = run_all(&improved_cfg, &systems, &cases, &|_| {}).unwrap();
        let seen = seen_all(&cases, &cfg, &V2xSource::Ideal);
        assert!(seen.iter().all(Option::is_some));
        let (mut unobservable, mut activations) = (0, 0);
        for (p, i) in paper.iter().zip(&improved) {
            let sys = p.sys;
            let times: Vec<_> = seen
                .iter()
                .map(|s| s.map(|s| s.stage_times(&cfg, &sys, &V2xSource::Ideal)))
                .collect();
            for run in [p, i] {
                let o = split(&sys, &run.results, &p.results, &times);
                // Directly: per case, the stage's time against the paper's trigger.
                let (mut enc, mut enc_aeb, mut part, mut aeb) = (0, 0, 0, 0);
                for ((r, pr), t) in run.results.iter().zip(&p.results).zip(&times) {
                    let t = t.unwrap();
                    let ok = |obs: Option<f64>, trig: Option<f64>| match trig {
                        None => true,
                        Some(trig) => obs.is_some_and(|o| o <= trig + 1e-9),
                    };
                    let ok_p = ok(t.partial_s, pr.outcome.partial_trigger_s);
                    let ok_a = ok(t.aeb_s, pr.outcome.emergency_trigger_s);
                    enc += u64::from(if sys.system == System::Aeb {
                        ok_a
                    } else {
                        ok_p
                    });
                    enc_aeb += u64::from(ok_a);
                    part += u64::from(ok_p && r.outcome.partial_trigger_s.is_some());
                    aeb += u64::from(ok_a && r.outcome.emergency_trigger_s.is_some());
                }
                assert_eq!(
                    (
                        o.observable_encounters,
                        o.observable_aeb_encounters,
                        o.observable_partial_activations,
                        o.observable_aeb_activations
                    ),
                    (enc, enc_aeb, part, aeb),
                    "{sys:?}"
                );
                let fired =
                    |f: fn(&CaseResult) -> bool| run.results.iter().filter(|r| f(r)).count() as u64;
                let all_p = fired(|r| r.outcome.partial_trigger_s.is_some());
                let all_a = fired(|r| r.outcome.emergency_trigger_s.is_some());
                // Observable + unobservable = activations: the observable are a part.
                assert!(o.observable_partial_activations <= all_p);
                assert!(o.observable_aeb_activations <= all_a);
                assert!(o.observable_encounters <= cases.len() as u64);
                activations += all_p + all_a;
                unobservable +=
                    all_p + all_a - o.observable_partial_activations - o.observable_aeb_activations;
            }
            // In the paper mode a stage that fires before the braking was observable makes
            // the encounter unobservable for it: its own activation is then unobservable.
            let o = split(&sys, &p.results, &p.results, &times);
            let fired_in_time = p
                .results
                .iter()
                .zip(&times)
                .filter(|(r, t)| {
                    r.outcome.partial_trigger_s.is_some()
                        && observable_by(t.unwrap().partial_s, r.outcome.partial_trigger_s)
                })
                .count() as u64;
            assert_eq!(o.observable_partial_activations, fired_in_time);
        }
        assert!(activations > 0);
        assert!(
            unobservable > 0,
            "some activations come before the braking shows"
        );
        assert!(unobservable < activations, "and not all of them");
        // A family without yielding: every encounter observable.
        let gap = fam.cases(&cfg, Family::Gap);
        let runs = run_all(&cfg, &systems[..1], &gap, &|_| {}).unwrap();
        let none = seen_all(&gap, &cfg, &V2xSource::Ideal);
        assert!(none.iter().all(Option::is_none));
        let times: Vec<_> = none.iter().map(|_| None).collect();
        let o = split(&runs[0].sys, &runs[0].results, &runs[0].results, &times);
        assert_eq!(o.observable_encounters, gap.len() as u64);
        let p = runs[0]
            .results
            .iter()
            .filter(|r| r.outcome.partial_trigger_s.is_some())
            .count() as u64;
        assert_eq!(o.observable_partial_activations, p);
    }
}
