//! What a run of the SIL needs ([`SimConfig`]): every default of the world (slots, vehicles,
//! brake actuator, delays, obstructions, sensors, scenarios, variations), of the severity
//! models, of the step timing and of the configurations Table V runs. It lives in
//! `config/default.toml`, which is compiled in and which `--config` files override key by
//! key; the studies' own sections (`[sweep]`, `[families]`, `[faults]`) are theirs, and
//! [`crate::config::SimConfig`] composes them with this one.

use crate::model::limits;
use serde::{Deserialize, Serialize};
pub use sil_schema::{ObstructionKind, OpponentKind, SensorSet, System, SystemConfig, UseCase};
use std::fmt;
use std::path::PathBuf;

/// The shipped defaults, as text (also what `sil reproduce` prints the values of).
pub const DEFAULT_TOML: &str = include_str!("../../config/default.toml");

/// Everything the world, the link, the engine and the KPIs need.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimConfig {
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
    /// What the sensor fusion's tracker reports beyond the state (acceleration, existence).
    #[serde(default)]
    pub tracker: TrackerConfig,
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
    /// The controller's mode (the paper's unless `stop_aware`).
    #[serde(default)]
    pub controller: ControllerConfig,
    /// The scalar the controller computes with: a choice of the command line (`--scalar`),
    /// not a key of the file, and not part of the values in force it prints.
    #[serde(skip)]
    pub scalar: Scalar,
}

/// The controller's scalar in the SIL (`--scalar` on the command line).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum Scalar {
    /// `Controller<f32>`, stepped with `Inputs<f32>` as the world gives them (the default).
    #[default]
    #[value(help = "`Controller<f32>` (the default)")]
    F32,
    /// `Controller<Fixed>` (Q32.32), stepped through `step_f32`: the `f32` inputs are
    /// converted at the controller's boundary and its outputs converted back to `f32`, as an
    /// ECU's CAN signals would carry them.
    #[value(help = "`Controller<Fixed>`, Q32.32")]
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

/// The sensor fusion's tracker: its estimate of an object's longitudinal acceleration (the
/// truth through a first-order lag, with low-pass noise) and its existence probability
/// (rising from a first value as the object stays in view). The paper's controller reads
/// neither; the improved mode may.
///
/// ```
/// use sil::model::config::TrackerConfig;
/// let t = TrackerConfig::default();
/// assert_eq!((t.accel_lag_s, t.accel_sigma_mps2), (0.3, 0.3));
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrackerConfig {
    /// Time constant of the acceleration estimate's lag (s): 0.3 s. ASSUMPTION: a
    /// constant-acceleration Kalman tracker on a 20 Hz radar (50 ms cycle, the update rate
    /// of series automotive radars such as Continental's ARS 408) settles an acceleration
    /// step in 5–8 updates; 0.3 s is the first-order equivalent of that.
    pub accel_lag_s: f64,
    /// σ of the estimate's noise (m/s², after the lag): 0.3 m/s². ASSUMPTION: the order of
    /// the second derivative a tracker recovers from 0.1 m position noise over its lag.
    pub accel_sigma_mps2: f64,
    /// How long a new track has no acceleration (s): 0.1 s, the three measurements of a
    /// 20 Hz radar a second derivative needs (ASSUMPTION, with the 20 Hz above).
    pub accel_init_s: f64,
    /// Existence probability at the first report: 0.5. ASSUMPTION: a new track, neither
    /// confirmed nor rejected (the IPDA tracker's usual initial value, Mušicki et al.,
    /// "Integrated probabilistic data association", IEEE TAC 39(6), 1994).
    pub existence_first: f64,
    /// Time constant of its rise while the object stays in view (s): 0.1 s (two radar
    /// cycles), so 0.9 is passed 0.16 s after the first report. ASSUMPTION.
    pub existence_rise_s: f64,
    /// The base seed of the tracker's noise; each case derives its own.
    pub seed: u64,
}

impl Default for TrackerConfig {
    fn default() -> Self {
        TrackerConfig {
            accel_lag_s: 0.3,
            accel_sigma_mps2: 0.3,
            accel_init_s: 0.1,
            existence_first: 0.5,
            existence_rise_s: 0.1,
            seed: 7,
        }
    }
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
    /// The improved mode's rules when set (`[controller.improved]`, the keys of
    /// `controller::params::StopAware` but `enabled`, which is `stop_aware`'s): absent, the
    /// controller's shipped defaults.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub improved: Option<controller::params::StopAware>,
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
    /// A study's section breaks one of its rules (the study's error says which).
    Study(Box<dyn std::error::Error + Send + Sync>),
    /// The configuration could not be written as TOML.
    Write(toml::ser::Error),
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
            ConfigError::Write(_) => f.write_str("cannot write the configuration as TOML"),
            ConfigError::Study(e) => write!(f, "invalid configuration: {e}"),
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
            ConfigError::Write(e) => Some(e),
            ConfigError::Study(_) => None,
            ConfigError::File { source, .. } => Some(source.as_ref()),
        }
    }
}

impl Default for SimConfig {
    fn default() -> Self {
        let table: toml::Table = DEFAULT_TOML
            .parse()
            .expect("the shipped default configuration is TOML");
        SimConfig::from_table(table).expect("the shipped default configuration is valid")
    }
}

impl SimConfig {
    /// The configuration of a (merged) TOML table that holds nothing but its sections.
    pub fn from_table(table: toml::Table) -> Result<SimConfig, ConfigError> {
        let cfg: SimConfig = toml::Value::Table(table)
            .try_into()
            .map_err(ConfigError::Toml)?;
        cfg.check()?;
        Ok(cfg)
    }

    /// The configuration as TOML (what the report shows as the values in force).
    pub fn to_toml(&self) -> Result<String, ConfigError> {
        toml::to_string(self).map_err(ConfigError::Write)
    }

    /// The same configuration run slot by slot: the controller stepped in every slot and
    /// every step timed (`--every-slot`; the results are the same, only the cost differs).
    pub fn every_slot(mut self) -> SimConfig {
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
            (
                (0.01..=5.0).contains(&self.tracker.accel_lag_s)
                    && (0.0..=5.0).contains(&self.tracker.accel_sigma_mps2)
                    && (0.0..=5.0).contains(&self.tracker.accel_init_s),
                "tracker.accel_lag_s must be in 0.01…5 s, tracker.accel_sigma_mps2 in 0…5 m/s² \
                 and tracker.accel_init_s in 0…5 s",
            ),
            (
                (0.0..=1.0).contains(&self.tracker.existence_first)
                    && (0.001..=10.0).contains(&self.tracker.existence_rise_s),
                "tracker.existence_first must be in 0…1 and tracker.existence_rise_s in 0.001…10 s",
            ),
        ];
        if let Some((_, rule)) = checks.iter().find(|(ok, _)| !ok) {
            return Err(ConfigError::Rule(rule));
        }
        for (kind, l) in [
            ("car", &self.variations.car),
            ("bicycle", &self.variations.bicycle),
        ] {
            check_speeds(
                &format!("variations.{kind}.ego_kph"),
                "ego speed",
                &l.ego_kph,
            )?;
            check_speeds(
                &format!("variations.{kind}.opp_kph"),
                "opponent speed",
                &l.opp_kph,
            )?;
            check_impacts(&format!("variations.{kind}.impact_pct"), &l.impact_pct)?;
        }
        check_systems("configurations", &self.configurations)
    }
}

/// A `limits` error as the configuration error of the entry `key`.
pub fn value_error(key: String) -> impl FnOnce(limits::RangeError) -> ConfigError {
    move |e| ConfigError::Value {
        key,
        why: e.to_string(),
    }
}

/// Every speed of `list` (the key `key`, `what` for the message) within the world's limits
/// ([`crate::model::limits`]): the same rule as `sil run`'s arguments.
pub fn check_speeds(key: &str, what: &'static str, list: &[f64]) -> Result<(), ConfigError> {
    for (i, v) in list.iter().enumerate() {
        limits::speed_kph(what, *v).map_err(value_error(format!("{key}[{i}]")))?;
    }
    Ok(())
}

/// Every impact location of `list` within 0–100 %.
pub fn check_impacts(key: &str, list: &[f64]) -> Result<(), ConfigError> {
    for (i, v) in list.iter().enumerate() {
        limits::impact_pct(*v).map_err(value_error(format!("{key}[{i}]")))?;
    }
    Ok(())
}

/// A threshold only where the system has a stage 1, and then a positive, finite one (its upper
/// bound, the prediction horizon, is the controller parameters' to check).
pub fn check_systems(key: &str, systems: &[SystemConfig]) -> Result<(), ConfigError> {
    for (i, s) in systems.iter().enumerate() {
        let why = match limits::ttc_threshold(s.system, s.ttc_threshold_s) {
            Err(limits::TtcError::WithoutStage1(t)) => format!(
                "ttc_threshold_s = {t} with system = \"aeb\": the threshold is stage 1's, and the AEB alone has no stage 1"
            ),
            Err(limits::TtcError::NotPositive(t)) => format!(
                "ttc_threshold_s = {t}: a finite number of seconds, 0 < t ≤ the prediction horizon"
            ),
            Ok(()) => continue,
        };
        return Err(ConfigError::Value {
            key: format!("{key}[{i}]"),
            why,
        });
    }
    Ok(())
}

/// Merges `over` into `base`: tables recursively, everything else replaced.
pub fn merge(base: &mut toml::Table, over: toml::Table) {
    for (key, value) in over {
        match (base.get_mut(&key), value) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            (_, v) => {
                base.insert(key, v);
            }
        }
    }
}
