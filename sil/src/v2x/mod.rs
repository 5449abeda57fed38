//! V2X in the SIL: which V2X a configuration gets ([`V2xSource`]), the shipped profiles
//! (`config/v2x/*.toml`), and the glue that feeds one case's world into the `v2x` crate's
//! CAM chain ([`CaseChain`]). [`attribution`] classes each 2-stage case by what V2X did for
//! it.

pub mod attribution;
pub mod curves;
pub mod sweep;

use crate::config::ObstructionKind;
use crate::config::OpponentKind;
use crate::world::geometry::{direction, Aabb};
use crate::world::scenarios::{Case, Encounter};
use crate::world::World;
use controller::io::V2xObject;
use std::sync::Arc;
use v2x::chain::{Chain, Link, Station, Truth};
use v2x::channel::Path;
use v2x::profile::{ChainConfig, Profile};

/// The profiles shipped in `config/v2x/`, by name.
pub const PROFILES: [(&str, &str); 3] = [
    ("ideal", include_str!("../../config/v2x/ideal.toml")),
    ("etsi", include_str!("../../config/v2x/etsi.toml")),
    ("urban", include_str!("../../config/v2x/urban.toml")),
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
pub fn case_seed(cfg: &ChainConfig, case: &Case) -> u64 {
    let v = &case.variation;
    let (family, a, b) = match case.encounter {
        Encounter::Paper => (0, 0.0, 0.0),
        Encounter::Gap { pet_s } => (1, pet_s, 0.0),
        Encounter::Yield {
            decel_mps2,
            stop_gap_m,
        } => (2, decel_mps2, stop_gap_m),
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

/// One case's chain and what it needs of the world between slots.
#[derive(Clone, Debug)]
pub struct CaseChain {
    chain: Chain,
    path_when_blocked: Path,
    last_speed: Option<f64>,
    slot_s: f64,
}

impl CaseChain {
    /// The chain of `case` under `cfg`, its opponent the sender.
    pub fn new(cfg: &ChainConfig, case: &Case, world: &World, slot_s: f64) -> CaseChain {
        let shape = world.opp.shape;
        let station = Station {
            station_type: match case.scenario.opponent {
                OpponentKind::Car => 5,
                OpponentKind::Bicycle => 2,
            },
            length_m: shape.length_m,
            width_m: shape.width_m,
        };
        CaseChain {
            chain: Chain::new(cfg, case_seed(cfg, case), station),
            path_when_blocked: match case.scenario.obstruction {
                ObstructionKind::Building => Path::NlosBuilding,
                ObstructionKind::ParkedCars | ObstructionKind::ParkedCarsEgoRow => {
                    Path::NlosVehicle
                }
            },
            last_speed: None,
            slot_s,
        }
    }

    /// The same, keeping every CAM event.
    pub fn logging(mut self) -> CaseChain {
        self.chain = self.chain.logging();
        self
    }

    /// The chain itself (events, counters).
    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// Slot `now_us` of `world`: the V2X object the on-board unit delivers.
    pub fn slot(
        &mut self,
        now_us: i64,
        world: &World,
        obstructions: &[Aabb],
    ) -> Option<V2xObject<f32>> {
        let opp = &world.opp;
        let accel = self
            .last_speed
            .map_or(0.0, |v| (opp.speed - v) / self.slot_s);
        self.last_speed = Some(opp.speed);
        let u = direction(&opp.heading);
        let front = opp.front_center();
        let truth = Truth {
            reference: [front.x, front.y],
            heading_deg: v2x::heading::etsi_heading_deg(u.x, u.y),
            speed_mps: opp.speed,
            accel_mps2: accel,
        };
        let blocked = self.path_when_blocked;
        let ego = [world.ego.center.x, world.ego.center.y];
        self.chain
            .slot(now_us, &truth, ego, || link(world, obstructions, blocked))
    }
}

/// The radio path between the two antennas: line of sight unless an obstruction is in the
/// way (a building, or a parked row: the scenario says which).
fn link(world: &World, obstructions: &[Aabb], blocked: Path) -> Link {
    let tx = world
        .opp
        .behind_front(world.opp.shape.antenna_behind_front_m);
    let rx = world
        .ego
        .behind_front(world.ego.shape.antenna_behind_front_m);
    let path = if obstructions.iter().any(|o| o.blocks(&tx, &rx)) {
        blocked
    } else {
        Path::Los
    };
    Link {
        distance_m: (tx - rx).norm(),
        path,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{system_config, Config, SensorSet, System};
    use crate::run::{run_case, run_harnesses, Harness, NoObserver};
    use crate::world::scenarios::cases;

    fn sample(cfg: &Config) -> Vec<Case> {
        cases(cfg).into_iter().step_by(41).collect()
    }

    #[test]
    fn the_shipped_profiles_load_and_ideal_is_the_papers() {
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
        let e = load_profile("no/such/profile.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("ideal, etsi, urban"), "{e}");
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
        for (h, run) in harnesses.iter().zip(&shared) {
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
        let a = attribution::Attribution::new("urban", &runs, &without);
        let t = a.rows[0].total;
        assert_eq!(t.total() as usize, few.len());
        assert_eq!(t.crashed_only_with_v2x, 0);
        assert!(t.avoided_only_with_v2x > 10, "{t:?}");
        assert!(t.crashed_either_way > 0, "{t:?}");
    }
}
