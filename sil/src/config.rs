//! The configuration a command is given (the top layer of the library): the run's
//! [`SimConfig`] and the studies' own sections (`[sweep]`, `[families]`, `[faults]`), each
//! parsed and checked by the study that owns it. It composes them and checks nothing itself.

pub use crate::model::config::*;
use crate::studies::families::FamiliesConfig;
use crate::studies::faults::FaultsConfig;
use crate::studies::sweep::SweepConfig;
use crate::studies::trade::TradeConfig;
use serde::Serialize;
use std::ops::{Deref, DerefMut};
use std::path::Path;

/// A whole configuration file: what a run needs, and the sections of the studies.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Config {
    /// What every run needs (world, sensors, actuator, severities, timing, configurations).
    pub sim: SimConfig,
    /// What `sil sweep` runs (`[sweep]`).
    pub sweep: Option<SweepConfig>,
    /// The encounter families of `sil false-activations` (`[families]`,
    /// `config/families.toml`).
    pub families: Option<FamiliesConfig>,
    /// The fault sweep of `sil faults` (`[faults]`, `config/faults.toml`).
    pub faults: Option<FaultsConfig>,
    /// The trade-off chart of `sil false-activations --trade` (`[trade]`,
    /// `config/trade.toml`).
    pub trade: Option<TradeConfig>,
}

/// A configuration reads as the run's: `cfg.world`, `Harness::new(&cfg, …)`.
impl Deref for Config {
    type Target = SimConfig;
    fn deref(&self) -> &SimConfig {
        &self.sim
    }
}

impl DerefMut for Config {
    fn deref_mut(&mut self) -> &mut SimConfig {
        &mut self.sim
    }
}

/// The sections in the order the configuration is written (the order `to_toml` has always
/// had, so the shard hash of a configuration is what it was).
#[derive(Serialize)]
struct Written<'a> {
    world: &'a WorldConfig,
    vehicles: &'a Vehicles,
    actuator: &'a ActuatorConfig,
    delays: &'a Delays,
    obstruction: &'a ObstructionConfig,
    sensors: &'a Sensors,
    variations: &'a VariationsConfig,
    scenarios: &'a [ScenarioBlock],
    severity: &'a SeverityConfig,
    timing: &'a TimingConfig,
    stepping: &'a SteppingConfig,
    configurations: &'a [SystemConfig],
    #[serde(skip_serializing_if = "Option::is_none")]
    sweep: Option<&'a SweepConfig>,
    controller: &'a ControllerConfig,
    #[serde(skip_serializing_if = "Option::is_none")]
    families: Option<&'a FamiliesConfig>,
    #[serde(skip_serializing_if = "Option::is_none")]
    faults: Option<&'a FaultsConfig>,
    #[serde(skip_serializing_if = "Option::is_none")]
    trade: Option<&'a TradeConfig>,
}

/// Takes the section `key` out of `table` and parses it as `T`.
fn section<T: serde::de::DeserializeOwned>(
    table: &mut toml::Table,
    key: &str,
) -> Result<Option<T>, ConfigError> {
    table
        .remove(key)
        .map(|v| v.try_into().map_err(ConfigError::Toml))
        .transpose()
}

impl Config {
    /// The defaults overridden by `text` (a TOML document; tables merge, arrays replace).
    pub fn from_toml(text: &str) -> Result<Config, ConfigError> {
        let mut base: toml::Table = DEFAULT_TOML.parse().map_err(ConfigError::Defaults)?;
        let over: toml::Table = text.parse().map_err(ConfigError::Toml)?;
        merge(&mut base, over);
        let sweep: Option<SweepConfig> = section(&mut base, "sweep")?;
        let families: Option<FamiliesConfig> = section(&mut base, "families")?;
        let faults: Option<FaultsConfig> = section(&mut base, "faults")?;
        let trade: Option<TradeConfig> = section(&mut base, "trade")?;
        let sim = SimConfig::from_table(base)?;
        if let Some(s) = &sweep {
            s.check()?;
        }
        if let Some(f) = &families {
            f.check()?;
        }
        if let Some(f) = &faults {
            f.check()?;
        }
        if let Some(t) = &trade {
            t.check()?;
        }
        Ok(Config {
            sim,
            sweep,
            families,
            faults,
            trade,
        })
    }

    /// Reads a configuration file on top of the defaults.
    pub fn load(path: &Path) -> Result<Config, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Read {
            path: path.to_owned(),
            source,
        })?;
        Config::from_toml(&text).map_err(|e| ConfigError::File {
            path: path.to_owned(),
            source: Box::new(e),
        })
    }

    /// The whole configuration as TOML, every default in force (what a shard's
    /// configuration hash is taken of).
    pub fn to_toml(&self) -> Result<String, ConfigError> {
        let s = &self.sim;
        let written = Written {
            world: &s.world,
            vehicles: &s.vehicles,
            actuator: &s.actuator,
            delays: &s.delays,
            obstruction: &s.obstruction,
            sensors: &s.sensors,
            variations: &s.variations,
            scenarios: &s.scenarios,
            severity: &s.severity,
            timing: &s.timing,
            stepping: &s.stepping,
            configurations: &s.configurations,
            sweep: self.sweep.as_ref(),
            controller: &s.controller,
            families: self.families.as_ref(),
            faults: self.faults.as_ref(),
            trade: self.trade.as_ref(),
        };
        toml::to_string(&written).map_err(ConfigError::Write)
    }

    /// The same configuration run slot by slot ([`SimConfig::every_slot`]).
    pub fn every_slot(mut self) -> Config {
        self.sim = self.sim.every_slot();
        self
    }

    /// The shipped encounter families (`config/families.toml`) on the shipped defaults.
    ///
    /// ```
    /// let cfg = sil::config::Config::families_default();
    /// assert!(cfg.families.is_some());
    /// ```
    pub fn families_default() -> Config {
        Config::from_toml(crate::studies::families::FAMILIES_TOML)
            .expect("the shipped families are valid")
    }

    /// The shipped trade-off sweep (`config/trade.toml`) with the shipped families on the
    /// shipped defaults.
    ///
    /// ```
    /// let cfg = sil::config::Config::trade_default();
    /// assert!(cfg.trade.is_some() && cfg.families.is_some());
    /// ```
    pub fn trade_default() -> Config {
        Config::from_toml(&format!(
            "{}\n{}",
            crate::studies::families::FAMILIES_TOML,
            crate::studies::trade::TRADE_TOML
        ))
        .expect("the shipped trade-off sweep is valid")
    }

    /// The shipped fault sweep (`config/faults.toml`) on the shipped defaults.
    ///
    /// ```
    /// let cfg = sil::config::Config::faults_default();
    /// assert!(cfg.faults.is_some() && cfg.families.is_some());
    /// ```
    pub fn faults_default() -> Config {
        Config::from_toml(crate::studies::faults::FAULTS_TOML)
            .expect("the shipped fault sweep is valid")
    }

    /// The hash a shard manifest keeps of the configuration
    /// ([`crate::studies::shard::config_hash`] of [`Config::to_toml`]).
    pub fn hash(&self) -> Result<String, ConfigError> {
        Ok(crate::studies::shard::config_hash(&self.to_toml()?))
    }

    /// The sweep's selection, or "everything" when the file has no `[sweep]`.
    pub fn sweep_or_all(&self) -> SweepConfig {
        self.sweep.clone().unwrap_or_default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn listed_values_outside_their_ranges_are_refused_by_key_and_entry() {
        let refused = |text: &str| Config::from_toml(text).unwrap_err().to_string();
        assert_eq!(
            refused("[variations.car]\nego_kph = [20.0, -3.0]\n"),
            "invalid configuration: variations.car.ego_kph[1]: -3 is not a valid ego speed: \
             a speed is a finite number of km/h, 0 < v ≤ 360"
        );
        assert!(refused("[variations.bicycle]\nopp_kph = [0.0]\n")
            .starts_with("invalid configuration: variations.bicycle.opp_kph[0]: 0 is not"));
        assert!(refused("[variations.car]\nimpact_pct = [50.0, 100.5]\n")
            .starts_with("invalid configuration: variations.car.impact_pct[1]: 100.5 is not a valid impact location"));
        assert!(refused("[sweep]\nego_kph = [nan]\n")
            .starts_with("invalid configuration: sweep.ego_kph[0]: NaN is not a valid ego speed"));
        assert!(refused("[sweep]\nopp_kph = [inf]\n")
            .starts_with("invalid configuration: sweep.opp_kph[0]: inf is not"));
        assert!(refused("[sweep]\nimpact_pct = [-1.0]\n")
            .starts_with("invalid configuration: sweep.impact_pct[0]: -1 is not"));
        let aeb = "[sweep]\nconfigurations = [{ sensor_set = \"min\", system = \"two_stage\", \
                   ttc_threshold_s = 1.5 }, { sensor_set = \"min\", system = \"aeb\", ttc_threshold_s = 2.0 }]\n";
        assert!(refused(aeb).starts_with(
            "invalid configuration: sweep.configurations[1]: ttc_threshold_s = 2 with system = \"aeb\""
        ));
        let neg = "configurations = [{ sensor_set = \"mid\", system = \"two_stage\", ttc_threshold_s = -1.0 }]\n";
        assert!(refused(neg).starts_with(
            "invalid configuration: configurations[0]: ttc_threshold_s = -1: a finite number"
        ));
        // The shipped sweeps pass.
        for f in [
            "sweep_example.toml",
            "sweep_campaign.toml",
            "sweep_shard_test.toml",
        ] {
            let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("config")
                .join(f);
            Config::load(&path).unwrap();
        }
    }

    #[test]
    fn defaults_are_those_of_the_specification() {
        let c = Config::default();
        assert_eq!(c.world.slot_s, 0.01);
        assert_eq!(c.vehicles.car.length_m, 4.6);
        assert_eq!(c.sensors.mid.mount_m, 0.25);
        assert_eq!(c.sensors.min.point, Recognition::Centre);
        assert_eq!(c.configurations.len(), 12);
        assert_eq!(c.slots(c.delays.v2x_s), 30);
        assert_eq!(c.slots(c.delays.sensor_s), 20);
        assert_eq!(c.slots(c.actuator.dead_time_s), 12);
    }

    #[test]
    fn an_override_changes_one_key_and_keeps_the_rest() {
        let c = Config::from_toml("[sensors.min]\nrange_m = 40.0\n").unwrap();
        assert_eq!(c.sensors.min.range_m, 40.0);
        assert_eq!(c.sensors.min.angle_deg, 100.0);
        assert_eq!(c.scenarios, Config::default().scenarios);
    }

    #[test]
    fn the_printed_configuration_reads_back_identically() {
        let c = Config::default();
        assert_eq!(Config::from_toml(&c.to_toml().unwrap()).unwrap(), c);
    }

    #[test]
    fn unknown_keys_and_fractional_delays_are_refused() {
        assert!(Config::from_toml("[world]\nslot = 1.0\n").is_err());
        assert!(Config::from_toml("[delays]\nv2x_s = 0.305\n").is_err());
    }

    #[test]
    fn errors_say_what_is_wrong_and_keep_their_cause() {
        use std::error::Error as _;
        let e = Config::from_toml("[delays]\nv2x_s = 0.305\n").unwrap_err();
        assert_eq!(
            e.to_string(),
            "invalid configuration: delays must be whole numbers of slots"
        );
        assert!(e.source().is_none());
        let e = Config::from_toml("[world]\nslot = 1.0\n").unwrap_err();
        assert_eq!(e.to_string(), "invalid configuration");
        let toml = e.source().expect("the TOML error").to_string();
        assert!(toml.contains("unknown field `slot`"), "{toml}");
        let path = Path::new("no/such/sil.toml");
        let e = Config::load(path).unwrap_err();
        assert_eq!(e.to_string(), "cannot read no/such/sil.toml");
        assert!(e
            .source()
            .unwrap()
            .downcast_ref::<std::io::Error>()
            .is_some());
    }

    #[test]
    fn a_study_section_is_checked_when_the_file_is_read() {
        let refused = |text: &str| Config::from_toml(text).unwrap_err().to_string();
        let v2x = "[sweep.v2x]\nprofile = \"urban\"\nseeds = 1\n";
        assert!(Config::from_toml(v2x).unwrap().sweep.unwrap().v2x.is_some());
        assert_eq!(
            refused("[sweep.v2x]\nprofile = \"ideal\"\nseeds = 1\nloss_p = [0.1]\n"),
            "invalid configuration: sweep.v2x.profile = \"ideal\" is the ideal V2X: the axes need \
             a CAM-chain profile"
        );
        assert_eq!(
            refused("[sweep.v2x]\nprofile = \"urban\"\nseeds = 1\nloss_p = [1.5]\n"),
            "invalid configuration: sweep.v2x.loss_p[0]: 1.5 is outside 0…1"
        );
        assert!(refused("[sweep.v2x]\nprofile = \"nowhere\"\nseeds = 1\n")
            .starts_with("invalid configuration: "));
        // An axis that does not exist is an unknown key, not an axis ignored.
        assert!(Config::from_toml(
            "[sweep.v2x]\nprofile = \"urban\"\nseeds = 1\njitter_s = [0.1]\n"
        )
        .is_err());
        // A sensor set of the fault sweep is one of the three, or the file does not parse.
        let faults = crate::studies::faults::FAULTS_TOML;
        assert!(faults.contains("sensor_sets = [\"mid\"]"));
        let typo = faults.replace("sensor_sets = [\"mid\"]", "sensor_sets = [\"mdi\"]");
        assert!(Config::from_toml(&typo).is_err());
    }

    #[test]
    fn the_written_configuration_keeps_the_sections_and_their_order() {
        let c = Config::from_toml("[sweep]\nscenarios = [2]\n").unwrap();
        let text = c.to_toml().unwrap();
        let at = |key: &str| text.find(key).unwrap_or_else(|| panic!("{key} in {text}"));
        assert!(at("[world]") < at("[sweep]") && at("[sweep]") < at("[controller]"));
        assert_eq!(Config::from_toml(&text).unwrap(), c);
        let f = Config::faults_default();
        let text = f.to_toml().unwrap();
        assert!(at_in(&text, "[families") < at_in(&text, "[faults]"));
        assert_eq!(Config::from_toml(&text).unwrap(), f);
    }

    fn at_in(text: &str, key: &str) -> usize {
        text.find(key).unwrap_or_else(|| panic!("{key} in {text}"))
    }
}
