//! The one configuration of the SIL: every default of the world (slots, vehicles, brake
//! actuator, delays, obstructions, sensors, scenarios, variations) and of the severity models
//! lives in `config/default.toml`, which is compiled in and which `--config` files override
//! key by key.

use crate::world::limits;
use serde::{Deserialize, Serialize};
pub use sil_schema::{ObstructionKind, OpponentKind, SensorSet, System, SystemConfig, UseCase};
use std::fmt;
use std::path::{Path, PathBuf};

/// The shipped defaults, as text (also what `sil reproduce` prints the values of).
pub const DEFAULT_TOML: &str = include_str!("../config/default.toml");

/// Everything the world, the KPIs and the command need.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// Slot, start and cut-off times.
    pub world: WorldConfig,
    /// Vehicle shapes.
    pub vehicles: Vehicles,
    /// Brake actuator.
    pub actuator: ActuatorConfig,
    /// Detection delays.
    pub delays: Delays,
    /// Obstruction geometry.
    pub obstruction: ObstructionConfig,
    /// Sensor sectors.
    pub sensors: Sensors,
    /// Variations per opponent kind.
    pub variations: VariationsConfig,
    /// Scenario blocks (paper Table II).
    pub scenarios: Vec<ScenarioBlock>,
    /// Severity models.
    pub severity: SeverityConfig,
    /// Host timing of the controller step.
    pub timing: TimingConfig,
    /// Which slots step the controller.
    pub stepping: SteppingConfig,
    /// The configurations `reproduce` runs, in Table V order.
    pub configurations: Vec<SystemConfig>,
    /// What `sweep` runs (only read by `sweep`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sweep: Option<SweepConfig>,
    /// The controller's mode (the paper's unless `stop_aware`).
    #[serde(default)]
    pub controller: ControllerConfig,
    /// The encounter families of `sil false-activations` (`config/families.toml`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub families: Option<crate::families::FamiliesConfig>,
    /// The fault sweep of `sil faults` (`config/faults.toml`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub faults: Option<crate::faults::FaultsConfig>,
    /// The scalar the controller computes with: a choice of the command line (`--scalar`),
    /// not a key of the file, and not part of the values in force it prints.
    #[serde(skip)]
    pub scalar: Scalar,
}

/// The controller's scalar in the SIL.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Scalar {
    /// `Controller<f32>`, stepped with `Inputs<f32>` as the world gives them (the default).
    #[default]
    F32,
    /// `Controller<Fixed>` (Q32.32), stepped through `step_f32`: the `f32` inputs are
    /// converted at the controller's boundary and its outputs converted back to `f32`, as an
    /// ECU's CAN signals would carry them.
    Fixed,
}

impl Scalar {
    /// `f32` or `fixed`, as on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Scalar::F32 => "f32",
            Scalar::Fixed => "fixed",
        }
    }
}

/// Time base of a case.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldConfig {
    /// Slot length (s).
    pub slot_s: f64,
    /// Time of the unbraked first contact (s).
    pub contact_time_s: f64,
    /// Cut-off (s).
    pub max_time_s: f64,
}

/// Shape of one vehicle kind.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleShape {
    /// Length (m).
    pub length_m: f64,
    /// Width (m).
    pub width_m: f64,
    /// Wheelbase of the kinematic bicycle model (m).
    pub wheelbase_m: f64,
    /// Where its V2X antenna (point of recognition of V2X) sits behind its front (m).
    pub antenna_behind_front_m: f64,
}

/// The two vehicle kinds.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Vehicles {
    /// Passenger car (the ego is one).
    pub car: VehicleShape,
    /// Bicycle with rider.
    pub bicycle: VehicleShape,
}

/// Brake actuator.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActuatorConfig {
    /// Dead time of every request change, release included (s).
    pub dead_time_s: f64,
    /// Ramp-down rate of a release (m/s³).
    pub release_jerk_mps3: f64,
}

/// Detection delays.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Delays {
    /// V2X (s).
    pub v2x_s: f64,
    /// Onboard sensors (s).
    pub sensor_s: f64,
}

/// Obstruction geometry beyond the scenario distances.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstructionConfig {
    /// Width of a parked-car row (m).
    pub parked_row_width_m: f64,
    /// Gap between a row's end and the corner point (m).
    pub parked_row_gap_m: f64,
    /// Length of a row (m).
    pub parked_row_length_m: f64,
    /// Size of the building beyond its corner (m).
    pub building_extent_m: f64,
}

/// Which point of the opponent a sensor must see.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Recognition {
    /// Front-centre point.
    Front,
    /// Centre point ("0.5 length").
    Centre,
    /// The V2X antenna.
    Antenna,
}

/// One sensor sector.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorSpec {
    /// Full opening angle (degrees).
    pub angle_deg: f64,
    /// Range (m).
    pub range_m: f64,
    /// Apex behind the front bumper (m).
    pub mount_m: f64,
    /// Point of recognition.
    pub point: Recognition,
    /// Whether obstructions block it.
    pub occluded: bool,
}

/// The sectors of V2X and the three onboard sets.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sensors {
    /// V2X "sensor".
    pub v2x: SensorSpec,
    /// Minimal set (camera).
    pub min: SensorSpec,
    /// Medium set (radar + camera).
    pub mid: SensorSpec,
    /// Premium set (5 radars + camera).
    pub prem: SensorSpec,
}

impl Sensors {
    /// The sector of an onboard set.
    pub fn onboard(&self, set: SensorSet) -> &SensorSpec {
        match set {
            SensorSet::Min => &self.min,
            SensorSet::Mid => &self.mid,
            SensorSet::Prem => &self.prem,
        }
    }
}

/// Variation lists of one opponent kind.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VariationLists {
    /// Opponent speeds (km/h), outer loop.
    pub opp_kph: Vec<f64>,
    /// Ego speeds (km/h).
    pub ego_kph: Vec<f64>,
    /// Unbraked impact locations (% of the opponent's length from its front), inner loop.
    pub impact_pct: Vec<f64>,
}

/// Variations per opponent kind.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VariationsConfig {
    /// Car opponents.
    pub car: VariationLists,
    /// Bicycle opponents.
    pub bicycle: VariationLists,
}

/// A block of scenarios: every (d_ego, d_opp) combination, numbered from `first`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioBlock {
    /// Number of the first scenario of the block.
    pub first: u32,
    /// Use case.
    pub use_case: UseCase,
    /// Opponent kind.
    pub opponent: OpponentKind,
    /// Obstruction kind.
    pub obstruction: ObstructionKind,
    /// Distances of the ego path to the obstruction (m), outer loop.
    pub d_ego_m: Vec<f64>,
    /// Distances of the opponent path to the obstruction (m), inner loop.
    pub d_opp_m: Vec<f64>,
}

/// Logistic severity model `1 / (1 + exp(a·v + b))`, v in km/h.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Logistic {
    /// Slope (per km/h).
    pub a: f64,
    /// Offset.
    pub b: f64,
}

/// The four severity models.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SeverityConfig {
    /// Bicycle opponent (no zones).
    pub bicycle: Logistic,
    /// Car opponent hit in zone B.
    pub car_zone_b: Logistic,
    /// Car opponent hit in zone A or C.
    pub car_zone_ac: Logistic,
    /// Ego occupants in a front crash with a car.
    pub ego_front_car: Logistic,
}

/// Host timing of the controller step.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimingConfig {
    /// Budget of one step (ns).
    pub budget_ns: u64,
    /// Whether steps are timed at all.
    pub enabled: bool,
    /// Time one step in this many (1: every step); the others cost no clock read.
    pub sample_every: u32,
}

/// Which mode the controller runs in.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerConfig {
    /// The improved mode's stop-aware prediction (`controller::params::StopAware`): off is
    /// the paper's controller.
    pub stop_aware: bool,
    /// The controller's `max_object_age` (s) when set: objects older than this are
    /// rejected. Absent: the controller's default (1.0 s), which the paper's runs use.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_object_age_s: Option<f64>,
}

/// Which slots step the controller.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SteppingConfig {
    /// Step the controller in every slot. When `false`, a direct run skips the slots in which
    /// a step provably changes nothing (`controller::Controller::would_idle`); the results
    /// are bit-identical either way.
    pub every_slot: bool,
}

/// A configuration from the command line's words: the threshold is dropped for `aeb` and
/// defaults to 1.5 s for `two_stage`.
pub fn system_config(sensor: SensorSet, system: System, ttc: Option<f64>) -> SystemConfig {
    SystemConfig {
        sensor_set: sensor,
        system,
        ttc_threshold_s: match system {
            System::Aeb => None,
            System::TwoStage => Some(ttc.unwrap_or(1.5)),
        },
    }
}

/// What `sil sweep` runs: subsets of scenarios and variations over some configurations.
/// Missing lists mean "all".
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepConfig {
    /// Scenario numbers.
    #[serde(default)]
    pub scenarios: Option<Vec<u32>>,
    /// Ego speeds (km/h).
    #[serde(default)]
    pub ego_kph: Option<Vec<f64>>,
    /// Opponent speeds (km/h).
    #[serde(default)]
    pub opp_kph: Option<Vec<f64>>,
    /// Unbraked impact locations (%).
    #[serde(default)]
    pub impact_pct: Option<Vec<f64>>,
    /// Configurations; the top-level `configurations` when absent.
    #[serde(default)]
    pub configurations: Option<Vec<SystemConfig>>,
    /// V2X axes and seeds (`[sweep.v2x]`): one column per configuration, axis value and
    /// seed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub v2x: Option<crate::v2x::sweep::SweepV2x>,
}

/// Why a configuration could not be used.
#[derive(Debug)]
pub enum ConfigError {
    /// The shipped defaults do not parse (a bug of this crate).
    Defaults(toml::de::Error),
    /// The text is not TOML, or its keys and values do not fit the configuration.
    Toml(toml::de::Error),
    /// A value breaks a rule of the world (the message says which).
    Rule(&'static str),
    /// A listed value is outside its range: which key, which entry, and why.
    Value {
        /// The key and the entry (`variations.car.ego_kph[2]`).
        key: String,
        /// The value and its allowed range.
        why: String,
    },
    /// A configuration file could not be read.
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A configuration file is not a valid configuration.
    File {
        /// The file.
        path: PathBuf,
        /// Why.
        source: Box<ConfigError>,
    },
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ConfigError::Defaults(_) => f.write_str("the shipped default configuration is invalid"),
            ConfigError::Toml(_) => f.write_str("invalid configuration"),
            ConfigError::Rule(rule) => write!(f, "invalid configuration: {rule}"),
            ConfigError::Value { key, why } => write!(f, "invalid configuration: {key}: {why}"),
            ConfigError::Read { path, .. } => write!(f, "cannot read {}", path.display()),
            ConfigError::File { path, .. } => write!(f, "{}", path.display()),
        }
    }
}

impl std::error::Error for ConfigError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            ConfigError::Defaults(e) | ConfigError::Toml(e) => Some(e),
            ConfigError::Rule(_) | ConfigError::Value { .. } => None,
            ConfigError::Read { source, .. } => Some(source),
            ConfigError::File { source, .. } => Some(source.as_ref()),
        }
    }
}

impl Default for Config {
    fn default() -> Self {
        Config::from_toml("").expect("the shipped default configuration is valid")
    }
}

impl Config {
    /// The defaults overridden by `text` (a TOML document; tables merge, arrays replace).
    pub fn from_toml(text: &str) -> Result<Config, ConfigError> {
        let mut base: toml::Table = DEFAULT_TOML.parse().map_err(ConfigError::Defaults)?;
        let over: toml::Table = text.parse().map_err(ConfigError::Toml)?;
        merge(&mut base, over);
        let cfg: Config = toml::Value::Table(base)
            .try_into()
            .map_err(ConfigError::Toml)?;
        cfg.check()?;
        Ok(cfg)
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

    /// The configuration as TOML (what the report shows as the values in force).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_default()
    }

    /// The same configuration run slot by slot: the controller stepped in every slot and
    /// every step timed (`--every-slot`; the results are the same, only the cost differs).
    pub fn every_slot(mut self) -> Config {
        self.stepping.every_slot = true;
        self.timing.sample_every = 1;
        self
    }

    /// Slots of a delay, which must be a whole number of slots.
    pub fn slots(&self, seconds: f64) -> usize {
        (seconds / self.world.slot_s).round() as usize
    }

    fn check(&self) -> Result<(), ConfigError> {
        let whole =
            |s: f64| ((s / self.world.slot_s) - (s / self.world.slot_s).round()).abs() < 1e-9;
        let checks = [
            (self.world.slot_s > 0.0, "world.slot_s must be positive"),
            (
                self.timing.sample_every >= 1,
                "timing.sample_every must be at least 1",
            ),
            (
                whole(self.world.contact_time_s),
                "world.contact_time_s must be a whole number of slots",
            ),
            (
                self.world.max_time_s > self.world.contact_time_s,
                "world.max_time_s must exceed contact_time_s",
            ),
            (
                whole(self.actuator.dead_time_s),
                "actuator.dead_time_s must be a whole number of slots",
            ),
            (
                whole(self.delays.v2x_s) && whole(self.delays.sensor_s),
                "delays must be whole numbers of slots",
            ),
            (
                self.actuator.release_jerk_mps3 > 0.0,
                "actuator.release_jerk_mps3 must be positive",
            ),
        ];
        if let Some((_, rule)) = checks.iter().find(|(ok, _)| !ok) {
            return Err(ConfigError::Rule(rule));
        }
        if let Some(Err((key, why))) = self.faults.as_ref().map(|f| f.check()) {
            return Err(ConfigError::Value { key, why });
        }
        self.check_cases()
    }

    /// Every listed speed and impact location within the world's limits
    /// ([`crate::world::limits`]), and every configuration's threshold where its system has
    /// one: the same rules as `sil run`'s arguments.
    fn check_cases(&self) -> Result<(), ConfigError> {
        let value = |key: String| {
            move |e: limits::RangeError| ConfigError::Value {
                key,
                why: e.to_string(),
            }
        };
        let speeds = |key: &str, what: &'static str, list: &[f64]| -> Result<(), ConfigError> {
            for (i, v) in list.iter().enumerate() {
                limits::speed_kph(what, *v).map_err(value(format!("{key}[{i}]")))?;
            }
            Ok(())
        };
        let impacts = |key: &str, list: &[f64]| -> Result<(), ConfigError> {
            for (i, v) in list.iter().enumerate() {
                limits::impact_pct(*v).map_err(value(format!("{key}[{i}]")))?;
            }
            Ok(())
        };
        for (kind, l) in [
            ("car", &self.variations.car),
            ("bicycle", &self.variations.bicycle),
        ] {
            speeds(
                &format!("variations.{kind}.ego_kph"),
                "ego speed",
                &l.ego_kph,
            )?;
            speeds(
                &format!("variations.{kind}.opp_kph"),
                "opponent speed",
                &l.opp_kph,
            )?;
            impacts(&format!("variations.{kind}.impact_pct"), &l.impact_pct)?;
        }
        check_systems("configurations", &self.configurations)?;
        if let Some(sw) = &self.sweep {
            speeds(
                "sweep.ego_kph",
                "ego speed",
                sw.ego_kph.as_deref().unwrap_or(&[]),
            )?;
            speeds(
                "sweep.opp_kph",
                "opponent speed",
                sw.opp_kph.as_deref().unwrap_or(&[]),
            )?;
            impacts("sweep.impact_pct", sw.impact_pct.as_deref().unwrap_or(&[]))?;
            check_systems(
                "sweep.configurations",
                sw.configurations.as_deref().unwrap_or(&[]),
            )?;
        }
        if let Some(f) = &self.families {
            for (kind, l) in [("car", &f.car), ("bicycle", &f.bicycle)] {
                speeds(&format!("families.{kind}.ego_kph"), "ego speed", &l.ego_kph)?;
                speeds(
                    &format!("families.{kind}.opp_kph"),
                    "opponent speed",
                    &l.opp_kph,
                )?;
            }
            for (i, &pet_s) in f.gap.pet_s.iter().enumerate() {
                limits::check_encounter(crate::world::scenarios::Encounter::Gap { pet_s })
                    .map_err(value(format!("families.gap.pet_s[{i}]")))?;
            }
            for (i, &pet_s) in f
                .v2x_clutter
                .iter()
                .flat_map(|c| c.pet_s.iter())
                .enumerate()
            {
                limits::check_encounter(crate::world::scenarios::Encounter::Clutter { pet_s })
                    .map_err(value(format!("families.v2x_clutter.pet_s[{i}]")))?;
            }
            if let Some(p) = &f.parked_oncoming {
                for (i, &gap_m) in p.gap_m.iter().enumerate() {
                    let e =
                        crate::world::scenarios::Encounter::ParkedOncoming { gap_m, meet_s: 0.0 };
                    limits::check_encounter(e)
                        .map_err(value(format!("families.parked_oncoming.gap_m[{i}]")))?;
                }
                for (i, &meet_s) in p.meet_s.iter().enumerate() {
                    let e =
                        crate::world::scenarios::Encounter::ParkedOncoming { gap_m: 1.0, meet_s };
                    limits::check_encounter(e)
                        .map_err(value(format!("families.parked_oncoming.meet_s[{i}]")))?;
                }
            }
            let y = &f.yielding;
            for (i, &decel_mps2) in y.decel_mps2.iter().enumerate() {
                let e = crate::world::scenarios::Encounter::Yield {
                    decel_mps2,
                    stop_gap_m: 0.0,
                };
                limits::check_encounter(e)
                    .map_err(value(format!("families.yield.decel_mps2[{i}]")))?;
            }
            for (i, &stop_gap_m) in y.stop_gap_m.iter().enumerate() {
                let e = crate::world::scenarios::Encounter::Yield {
                    decel_mps2: 1.0,
                    stop_gap_m,
                };
                limits::check_encounter(e)
                    .map_err(value(format!("families.yield.stop_gap_m[{i}]")))?;
            }
            impacts("families.yield.impact_pct", &y.impact_pct)?;
        }
        Ok(())
    }
}

/// A threshold only where the system has a stage 1, and then a positive, finite one (its upper
/// bound, the prediction horizon, is the controller parameters' to check).
fn check_systems(key: &str, systems: &[SystemConfig]) -> Result<(), ConfigError> {
    for (i, s) in systems.iter().enumerate() {
        let why = match (s.system, s.ttc_threshold_s) {
            (System::Aeb, Some(t)) => format!(
                "ttc_threshold_s = {t} with system = \"aeb\": the threshold is stage 1's, and the AEB alone has no stage 1"
            ),
            (System::TwoStage, Some(t)) if !(t.is_finite() && t > 0.0) => format!(
                "ttc_threshold_s = {t}: a finite number of seconds, 0 < t ≤ the prediction horizon"
            ),
            _ => continue,
        };
        return Err(ConfigError::Value {
            key: format!("{key}[{i}]"),
            why,
        });
    }
    Ok(())
}

/// Merges `over` into `base`: tables recursively, everything else replaced.
fn merge(base: &mut toml::Table, over: toml::Table) {
    for (key, value) in over {
        match (base.get_mut(&key), value) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            (_, v) => {
                base.insert(key, v);
            }
        }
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
        assert_eq!(Config::from_toml(&c.to_toml()).unwrap(), c);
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
}
