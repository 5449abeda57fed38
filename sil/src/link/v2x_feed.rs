//! V2X in the SIL: which V2X a configuration gets ([`V2xSource`]), the shipped profiles
//! (`config/v2x/*.toml`), and the glue that feeds one case's world into the `v2x` crate's
//! CAM chain ([`CaseChain`]). [`attribution`] classes each 2-stage case by what V2X did for
//! it.

use crate::link::attack_feed::Hostile;
use crate::link::clutter;
use crate::link::radio_path::link;
use crate::link::rsu_feed::{Site, Targets};
use crate::link::station::opponent_station;
use crate::model::config::ObstructionKind;
use crate::model::geometry::{direction, Aabb};
use crate::model::scenarios::{Case, Encounter, ScenarioGeometry as _};
use crate::model::World;
use controller::io::V2xObject;
use controller::MAX_V2X_OBJECTS;
use std::sync::Arc;
use v2x::chain::{Chain, Station, Truth};
use v2x::channel::Path;
use v2x::credentials::{Defence, Security};
use v2x::inject::Injection;
use v2x::misbehaviour::{ChecksConfig, Detector};
use v2x::profile::{ChainConfig, Profile};
use v2x::radio::{Event, EventKind};
use v2x::receiver::Receiver;
use v2x::roadside::Roadside;

/// The profiles shipped in `config/v2x/`, by name.
pub const PROFILES: [(&str, &str); 5] = [
    ("ideal", include_str!("../../config/v2x/ideal.toml")),
    ("etsi", include_str!("../../config/v2x/etsi.toml")),
    ("urban", include_str!("../../config/v2x/urban.toml")),
    ("urban-rsu", include_str!("../../config/v2x/urban-rsu.toml")),
    ("rsu-only", include_str!("../../config/v2x/rsu-only.toml")),
];

/// A shipped profile by name, or a profile file by path.
pub fn load_profile(name_or_path: &str) -> Result<Profile, ProfileLoadError> {
    let text = match PROFILES.iter().find(|(n, _)| *n == name_or_path) {
        Some((_, text)) => (*text).to_owned(),
        None => std::fs::read_to_string(name_or_path).map_err(|e| ProfileLoadError {
            what: name_or_path.to_owned(),
            why: format!(
                "neither a shipped profile ({}) nor a readable file: {e}",
                PROFILES.map(|p| p.0).join(", ")
            ),
        })?,
    };
    Profile::from_toml(&text).map_err(|e| ProfileLoadError {
        what: name_or_path.to_owned(),
        why: e.to_string(),
    })
}

/// `profile` with its chain's defence replaced by `defence` (its name says so:
/// `urban (signatures+checks)`); the ideal V2X has no on-board unit to defend.
pub fn with_defence(mut profile: Profile, defence: Defence) -> Result<Profile, ProfileLoadError> {
    if profile.chain().is_none() {
        return Err(ProfileLoadError {
            what: profile.name,
            why: "a defence needs a CAM-chain profile (etsi, urban or a file): the ideal V2X has no on-board unit".into(),
        });
    }
    profile.chain.security.defence = defence;
    profile.name = format!("{} ({})", profile.name, defence.name());
    Ok(profile)
}

/// A defence by name, as the command line gives it.
pub fn parse_defence(name: &str) -> Result<Defence, String> {
    Defence::from_name(name).ok_or_else(|| {
        format!(
            "unknown defence `{name}`: one of {}",
            Defence::ALL.map(Defence::name).join(", ")
        )
    })
}

/// A profile that could not be loaded.
#[derive(Debug)]
pub struct ProfileLoadError {
    /// The name or path asked for.
    pub what: String,
    /// Why.
    pub why: String,
}

impl std::fmt::Display for ProfileLoadError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "V2X profile {}: {}", self.what, self.why)
    }
}

impl std::error::Error for ProfileLoadError {}

/// Which V2X a configuration's controller is given (the 2-stage system only; the AEB-only
/// system never has V2X).
#[derive(Clone, Debug, Default, PartialEq)]
pub enum V2xSource {
    /// The paper's: the opponent's exact state in every slot in which the V2X sector sees
    /// it, one fixed delay late (`[delays] v2x_s`).
    #[default]
    Ideal,
    /// None at all: the attribution's twin of a 2-stage configuration.
    Off,
    /// The CAM chain of a profile; every case's draws from its seed and the case.
    Chain(Arc<ChainConfig>),
}

impl V2xSource {
    /// The source a profile describes.
    pub fn of(profile: &Profile) -> V2xSource {
        match profile.chain() {
            None => V2xSource::Ideal,
            Some(c) => V2xSource::Chain(Arc::new(*c)),
        }
    }

    /// The chain's parameters, if it is one.
    pub fn chain(&self) -> Option<&ChainConfig> {
        match self {
            V2xSource::Chain(c) => Some(c),
            _ => None,
        }
    }
}

/// The seed of one case's chain: the profile's seed, the scenario, the variation and the
/// encounter, so that every case draws its own numbers whatever runs beside it.
pub fn chain_seed(cfg: &ChainConfig, case: &Case) -> u64 {
    let v = &case.variation;
    let (family, a, b) = match case.encounter {
        Encounter::Paper => (0, 0.0, 0.0),
        Encounter::Gap { pet_s } => (1, pet_s, 0.0),
        Encounter::Yield {
            decel_mps2,
            stop_gap_m,
        } => (2, decel_mps2, stop_gap_m),
        Encounter::Clutter { pet_s } => (3, pet_s, 0.0),
        Encounter::ParkedOncoming { gap_m, meet_s } => (4, gap_m, meet_s),
        Encounter::Attack { kind, pet_s } => (5 + kind.index() as u64, pet_s, 0.0),
    };
    v2x::rng::case_seed(
        cfg.seed,
        &[
            u64::from(case.scenario.id),
            v.ego_kph.to_bits(),
            v.opp_kph.to_bits(),
            v.impact_pct.to_bits(),
            family,
            a.to_bits(),
            b.to_bits(),
        ],
    )
}

/// What the on-board unit hands the controller in one slot: one object per station.
pub type V2xList = heapless::Vec<V2xObject<f32>, MAX_V2X_OBJECTS>;

/// Where a sending station is in each slot.
#[derive(Clone, Copy, Debug)]
enum Mover {
    /// The world's opponent.
    Opponent,
    /// A V2X-only road user of the clutter family.
    Clutter(clutter::Station),
    /// The oncoming car of the parked-and-oncoming family (the world's).
    Oncoming,
}

/// One sending station: its chain and what it needs between slots.
#[derive(Clone, Debug)]
struct Sender {
    chain: Chain,
    mover: Mover,
    last_speed: Option<f64>,
}

/// A case's roadside unit: its CPMs, its site and what it is given of the world.
#[derive(Clone, Debug)]
struct Rsu {
    roadside: Roadside,
    site: Site,
    targets: Targets,
    /// The opponent's and the oncoming car's station ids, when they send CAMs.
    cam_stations: [Option<u32>; 2],
}

/// The key of the roadside unit's draws among a case's stations (the clutter family's
/// stations use 1, 2, …).
const RSU_SEED_KEY: u64 = 900;

/// One case's chains (the opponent's and, in the clutter family, every other station's), its
/// roadside unit when the profile has one, and what they need of the world between slots.
#[derive(Clone, Debug)]
pub struct CaseChain {
    senders: Vec<Sender>,
    rsu: Option<Rsu>,
    receiver: Receiver,
    relevance_m: f64,
    hostile: Option<Hostile>,
    /// The opponent's speed in the last slot, for the acceleration the attacker believes.
    hostile_speed: Option<f64>,
    injection: Option<(Arc<Injection>, usize)>,
    log: Option<Vec<Event>>,
    path_when_blocked: Path,
    slot_s: f64,
}

impl CaseChain {
    /// The chains of `case` under `cfg`: the opponent, the clutter family's stations and an
    /// attack encounter's attacker. Each station draws from its own seed (the case's, and
    /// its index). Stations sign, and the unit verifies and checks, as the chain's defence
    /// says; with `full_crypto` every signature is made and verified (`sil run`), else
    /// genuine messages skip the message ECDSA (the same outcomes).
    pub fn new(
        cfg: &ChainConfig,
        case: &Case,
        world: &World,
        obstructions: &[Aabb],
        slot_s: f64,
        full_crypto: bool,
    ) -> CaseChain {
        let shape = world.opp.shape;
        let opponent = opponent_station(case.scenario.opponent, &shape);
        let seed = chain_seed(cfg, case);
        let mut security = Security::new(&cfg.security, cfg.seed, cfg.epoch_its_ms, seed);
        if full_crypto {
            security = security.full();
        }
        let hostile = match case.encounter {
            Encounter::Attack { kind, .. } => Some(Hostile::new(
                kind,
                cfg,
                seed,
                case.scenario.side(),
                &security,
            )),
            _ => None,
        };
        let mut senders = vec![Sender {
            chain: Chain::new(cfg, seed, opponent),
            mover: Mover::Opponent,
            last_speed: None,
        }];
        let mut oncoming_station = None;
        if let Encounter::Clutter { .. } = case.encounter {
            for (i, st) in clutter::stations(world).into_iter().enumerate() {
                let mut own = *cfg;
                own.station_id = cfg.station_id + 1 + i as u32;
                let own_seed = v2x::rng::case_seed(seed, &[1 + i as u64]);
                senders.push(Sender {
                    chain: Chain::new(&own, own_seed, st.station()),
                    mover: Mover::Clutter(st),
                    last_speed: None,
                });
            }
        }
        if let Some(car) = world.others.and_then(|o| o.oncoming) {
            // Equipped like the opponent, its own station with its own draws.
            let mut own = *cfg;
            own.station_id = cfg.station_id + 1;
            oncoming_station = Some(own.station_id);
            senders.push(Sender {
                chain: Chain::new(
                    &own,
                    v2x::rng::case_seed(seed, &[1]),
                    Station {
                        station_type: 5,
                        length_m: car.shape.length_m,
                        width_m: car.shape.width_m,
                    },
                ),
                mover: Mover::Oncoming,
                last_speed: None,
            });
        }
        let listened = hostile.is_some();
        for s in &mut senders {
            s.chain = s.chain.clone().securing(&security);
            if listened {
                s.chain = s.chain.clone().overheard();
            }
        }
        if hostile.as_ref().is_some_and(Hostile::silences_opponent) {
            // The opponent's unit is the attacker: its own CAMs stop.
            senders.retain(|s| !matches!(s.mover, Mover::Opponent));
        }
        if !cfg.cams {
            // The V2X is the roadside unit's alone.
            senders.clear();
        }
        let sends = |mover: fn(&Mover) -> bool, id: Option<u32>| {
            id.filter(|_| {
                senders
                    .iter()
                    .any(|s| mover(&s.mover) && s.chain.equipped())
            })
        };
        let cam_stations = [
            sends(|m| matches!(m, Mover::Opponent), Some(cfg.station_id)),
            sends(|m| matches!(m, Mover::Oncoming), oncoming_station),
        ];
        let rsu = cfg.rsu.enabled.then(|| {
            let site = Site::of(case, &cfg.rsu, obstructions);
            Rsu {
                roadside: Roadside::new(
                    &cfg.rsu_setting(),
                    &cfg.rsu,
                    [site.at.x, site.at.y],
                    site.facing_deg,
                    v2x::rng::case_seed(seed, &[RSU_SEED_KEY]),
                )
                .securing(&security),
                site,
                targets: Targets::new(case, slot_s),
                cam_stations,
            }
        });
        let frame = v2x::geo::LocalFrame::new(cfg.anchor.lat_deg, cfg.anchor.lon_deg);
        let mut receiver = Receiver::new(frame, cfg.epoch_its_ms);
        if security.signs() {
            receiver = receiver.verifying(security.verifier(), security.time64(0));
        }
        if cfg.security.defence.checks() {
            // The default checks pass their own check (a test says so).
            let d = Detector::new(ChecksConfig::default())
                .unwrap_or_else(|e| unreachable!("the default checks: {e}"));
            receiver = receiver.checking(d);
        }
        CaseChain {
            senders,
            rsu,
            receiver,
            relevance_m: cfg.relevance_m,
            hostile,
            hostile_speed: None,
            injection: None,
            log: None,
            path_when_blocked: match case.scenario.obstruction {
                ObstructionKind::Building => Path::NlosBuilding,
                ObstructionKind::ParkedCars | ObstructionKind::ParkedCarsEgoRow => {
                    Path::NlosVehicle
                }
                // Nothing to block it: the sight line is never blocked, so never asked for.
                ObstructionKind::None => Path::Los,
            },
            slot_s,
        }
    }

    /// The same, keeping every CAM event.
    pub fn logging(mut self) -> CaseChain {
        for s in &mut self.senders {
            s.chain = s.chain.clone().logging();
        }
        self.hostile = self.hostile.take().map(Hostile::logging);
        if let Some(r) = self.rsu.as_mut() {
            r.roadside = r.roadside.clone().logging();
        }
        self.log = Some(Vec::new());
        self
    }

    /// The CPM events since the last call: the roadside unit's (empty without one, or
    /// unless logging).
    pub fn take_cpm_events(&mut self) -> Vec<Event> {
        self.rsu
            .as_mut()
            .map_or_else(Vec::new, |r| r.roadside.take_events())
    }

    /// The same, with `injection`'s messages received at their times as if from the air.
    pub fn injecting(mut self, injection: Arc<Injection>) -> CaseChain {
        self.injection = Some((injection, 0));
        self
    }

    /// The CAM events since the last call, station by station, then the injected messages
    /// and what the unit did with each.
    pub fn take_events(&mut self) -> Vec<Event> {
        let mut events: Vec<Event> = self
            .senders
            .iter_mut()
            .flat_map(|s| s.chain.take_events())
            .collect();
        if let Some(h) = self.hostile.as_mut() {
            events.extend(h.take_events());
        }
        if let Some(log) = self.log.as_mut() {
            events.append(log);
        }
        events
    }

    /// How many times the unit's misbehaviour checks distrusted a station (0 without them).
    pub fn distrusted(&self) -> u32 {
        self.receiver.detector().map_or(0, |d| {
            v2x::misbehaviour::Check::ALL
                .iter()
                .map(|&c| d.failures(c))
                .sum()
        })
    }

    /// Hands the unit the injected messages due by `now_us`.
    fn inject(&mut self, now_us: i64) {
        let Some((injection, cursor)) = self.injection.as_mut() else {
            return;
        };
        for m in injection.due(cursor, now_us) {
            let arrival = self.receiver.receive(now_us, &m.bytes);
            if let Some(log) = self.log.as_mut() {
                let mut sent = Event::of_arrival(now_us, 0, arrival, &m.bytes);
                let verdict = sent.clone();
                sent.kind = EventKind::Injected;
                sent.age_us = None;
                sent.why = None;
                log.push(sent);
                log.push(verdict);
            }
        }
    }

    /// Slot `now_us` of `world`: the V2X objects the on-board unit delivers.
    pub fn slot(&mut self, now_us: i64, world: &World, obstructions: &[Aabb]) -> V2xList {
        let ego = [world.ego.center.x, world.ego.center.y];
        let t = now_us as f64 * 1e-6;
        if self.rsu.is_some() {
            // The unit recognises the ego among the RSU's objects by where it was and how it
            // moved when they were measured.
            let v = world.ego.velocity();
            self.receiver.set_motion(now_us, ego, [v.x, v.y]);
        } else {
            self.receiver.set_position(ego);
        }
        let mut heard = Vec::new();
        for s in &mut self.senders {
            let (front, heading, speed, antenna) = match s.mover {
                Mover::Opponent => {
                    let opp = &world.opp;
                    let antenna = opp.behind_front(opp.shape.antenna_behind_front_m);
                    (
                        opp.front_center(),
                        direction(&opp.heading),
                        opp.speed,
                        antenna,
                    )
                }
                Mover::Clutter(st) => st.at(t),
                Mover::Oncoming => {
                    let Some(car) = world.others.and_then(|o| o.oncoming) else {
                        continue;
                    };
                    let antenna = car.behind_front(car.shape.antenna_behind_front_m);
                    (
                        car.front_center(),
                        direction(&car.heading),
                        car.speed,
                        antenna,
                    )
                }
            };
            let accel = s.last_speed.map_or(0.0, |v| (speed - v) / self.slot_s);
            s.last_speed = Some(speed);
            let truth = Truth {
                reference: [front.x, front.y],
                heading_deg: v2x::heading::etsi_heading_deg(heading.x, heading.y),
                speed_mps: speed,
                accel_mps2: accel,
            };
            let blocked = self.path_when_blocked;
            s.chain.slot(
                now_us,
                &truth,
                || link(antenna, world, obstructions, blocked),
                &mut self.receiver,
            );
            if let Some(m) = s.chain.take_overheard() {
                heard.push((s.chain.station_id(), m));
            }
        }
        if let Some(h) = self.hostile.as_mut() {
            let opp = &world.opp;
            let accel = self
                .hostile_speed
                .map_or(0.0, |v| (opp.speed - v) / self.slot_s);
            self.hostile_speed = Some(opp.speed);
            let front = opp.front_center();
            let u = direction(&opp.heading);
            let truth = Truth {
                reference: [front.x, front.y],
                heading_deg: v2x::heading::etsi_heading_deg(u.x, u.y),
                speed_mps: opp.speed,
                accel_mps2: accel,
            };
            let blocked = self.path_when_blocked;
            h.slot(
                now_us,
                world,
                &truth,
                heard,
                obstructions,
                blocked,
                &mut self.receiver,
            );
        }
        if let Some(r) = self.rsu.as_mut() {
            let targets = r.targets.of(world, &r.site, r.cam_stations);
            let site = &r.site;
            r.roadside
                .slot(now_us, &targets, || site.link(world), &mut self.receiver);
        }
        self.inject(now_us);
        // As many stations as the controller's list holds at most (`clutter` keeps the
        // family within it).
        self.receiver
            .objects_near(ego, self.relevance_m)
            .into_iter()
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{system_config, Config, SensorSet, System};
    use crate::engine::{run_case, run_harnesses, Harness, NoObserver};
    use crate::model::scenarios::cases;

    fn sample(cfg: &Config) -> Vec<Case> {
        cases(cfg).into_iter().step_by(41).collect()
    }

    #[test]
    fn the_shipped_profiles_load_and_ideal_is_the_papers() {
        assert_eq!(PROFILES.len(), 5);
        for (name, _) in PROFILES {
            let p = load_profile(name).unwrap();
            assert_eq!(p.name, name);
        }
        assert_eq!(
            V2xSource::of(&load_profile("ideal").unwrap()),
            V2xSource::Ideal
        );
        let urban = load_profile("urban").unwrap();
        let c = urban.chain().expect("a chain");
        assert_eq!(c.gnss.sigma_m, 1.5);
        assert!(!c.rsu.enabled);
        // The RSU profiles are urban with an RSU; rsu-only has no equipped road user.
        let with = *load_profile("urban-rsu").unwrap().chain().unwrap();
        let alone = *load_profile("rsu-only").unwrap().chain().unwrap();
        assert!(with.rsu.enabled && alone.rsu.enabled);
        assert_eq!((with.penetration, alone.penetration), (1.0, 0.0));
        assert_eq!(ChainConfig { rsu: c.rsu, ..with }, *c);
        assert_eq!(
            ChainConfig {
                penetration: 1.0,
                ..alone
            },
            with
        );
        let e = load_profile("no/such/profile.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("ideal, etsi, urban, urban-rsu, rsu-only"), "{e}");
    }

    #[test]
    fn shared_worlds_give_each_configuration_exactly_its_own_run_under_a_chain() {
        // Configurations of different V2X (ideal, urban, off, an AEB) share one world per
        // case until their requests differ: each must end as it does alone, slot by slot.
        let cfg = Config::default();
        let urban = V2xSource::of(&load_profile("urban").unwrap());
        let two = system_config(SensorSet::Mid, System::TwoStage, Some(1.25));
        let harnesses = vec![
            Harness::new(&cfg, two).unwrap().with_v2x(urban.clone()),
            Harness::new(&cfg, two).unwrap(),
            Harness::new(&cfg, two).unwrap().with_v2x(V2xSource::Off),
            Harness::new(&cfg, system_config(SensorSet::Min, System::Aeb, None))
                .unwrap()
                .with_v2x(urban),
        ];
        let few = sample(&cfg);
        let shared = run_harnesses(&harnesses, &few, &|_| {}).unwrap();
        let alone_cfg = cfg.clone().every_slot();
        assert_eq!(shared.len(), harnesses.len());
        for (h, run) in harnesses.iter().zip(&shared) {
            assert_eq!(run.results.len(), few.len());
            let h = Harness::new(&alone_cfg, *h.sys())
                .unwrap()
                .with_v2x(h.v2x_source().clone());
            for r in &run.results {
                let alone = run_case(&h, &r.case, None, &mut NoObserver).unwrap();
                assert_eq!(alone, r.outcome, "{:?} {:?}", h.v2x_source(), r.case);
            }
        }
    }

    #[test]
    fn a_chain_run_is_the_same_on_any_number_of_threads() {
        let cfg = Config::default();
        let urban = V2xSource::of(&load_profile("urban").unwrap());
        let sys = system_config(SensorSet::Mid, System::TwoStage, Some(1.5));
        let harnesses = vec![Harness::new(&cfg, sys).unwrap().with_v2x(urban)];
        let few = sample(&cfg);
        let runs = run_harnesses(&harnesses, &few, &|_| {}).unwrap();
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let alone = one.install(|| run_harnesses(&harnesses, &few, &|_| {}).unwrap());
        assert_eq!(runs[0].results, alone[0].results);
        // And the seed matters: another base seed moves some outcome.
        let mut other = *load_profile("urban").unwrap().chain().unwrap();
        other.seed = 2;
        let h2 = vec![Harness::new(&cfg, sys)
            .unwrap()
            .with_v2x(V2xSource::Chain(Arc::new(other)))];
        let moved = run_harnesses(&h2, &few, &|_| {}).unwrap();
        assert_ne!(runs[0].results, moved[0].results);
    }

    #[test]
    fn without_v2x_no_case_is_avoided_that_v2x_crashes() {
        let cfg = Config::default();
        let urban = V2xSource::of(&load_profile("urban").unwrap());
        let sys = system_config(SensorSet::Min, System::TwoStage, Some(1.5));
        let harnesses = vec![
            Harness::new(&cfg, sys).unwrap().with_v2x(urban),
            Harness::new(&cfg, sys).unwrap().with_v2x(V2xSource::Off),
        ];
        let few = sample(&cfg);
        let mut runs = run_harnesses(&harnesses, &few, &|_| {}).unwrap();
        let without = runs.split_off(1);
        let a = crate::report::attribution::Attribution::new("urban", &runs, &without);
        let t = a.rows[0].total;
        assert_eq!(t.total() as usize, few.len());
        assert_eq!(t.crashed_only_with_v2x, 0);
        assert!(t.avoided_only_with_v2x > 10, "{t:?}");
        assert!(t.crashed_either_way > 0, "{t:?}");
    }
}
