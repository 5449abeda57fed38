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
use crate::link::v2x_feed::{chain_seed, V2xSource};
use crate::model::actuator::Actuator;
use crate::model::config::{OpponentKind, SensorSet, SimConfig, System, SystemConfig};
use crate::model::scenarios::{Case, ScenarioGeometry as _};
use crate::model::sensors::Sensor;
use crate::model::{opponent_shape, World};
use serde::{Deserialize, Serialize};
use v2x::chain::{Chain, Station};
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
    let station = Station {
        station_type: match case.scenario.opponent {
            OpponentKind::Car => 5,
            OpponentKind::Bicycle => 2,
        },
        length_m: shape.length_m,
        width_m: shape.width_m,
    };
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
