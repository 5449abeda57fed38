//! The V2X axes of `sil sweep` (`[sweep.v2x]`): a profile, one parameter at a time varied
//! over its list (loss probability, latency, GNSS σ, penetration), each point run with
//! several seeds; and the benefit curves drawn from the rows.

use crate::link::v2x_feed::{load_profile, ProfileLoadError, V2xSource};
use crate::model::config::{
    check_impacts, check_speeds, check_systems, ConfigError, SimConfig, System, SystemConfig,
};
use crate::model::scenarios::{cases, Case};
use serde::{Deserialize, Serialize};
use std::sync::Arc;
use v2x::channel::Mode;
use v2x::profile::{ChainConfig, Profile};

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
    pub v2x: Option<SweepV2x>,
}

impl SweepConfig {
    /// Every listed value within its range, and the V2X axes valid (a profile that loads,
    /// values within their ranges), named by key and entry.
    pub fn check(&self) -> Result<(), ConfigError> {
        check_speeds(
            "sweep.ego_kph",
            "ego speed",
            self.ego_kph.as_deref().unwrap_or(&[]),
        )?;
        check_speeds(
            "sweep.opp_kph",
            "opponent speed",
            self.opp_kph.as_deref().unwrap_or(&[]),
        )?;
        check_impacts(
            "sweep.impact_pct",
            self.impact_pct.as_deref().unwrap_or(&[]),
        )?;
        check_systems(
            "sweep.configurations",
            self.configurations.as_deref().unwrap_or(&[]),
        )?;
        match &self.v2x {
            Some(v) => v.check().map_err(|e| ConfigError::Study(Box::new(e))),
            None => Ok(()),
        }
    }

    /// The cases it selects, in the order of [`cases`].
    pub fn cases(&self, cfg: &SimConfig) -> Vec<Case> {
        let keep = |list: &Option<Vec<f64>>, v: f64| list.as_ref().is_none_or(|l| l.contains(&v));
        cases(cfg)
            .into_iter()
            .filter(|c| {
                self.scenarios
                    .as_ref()
                    .is_none_or(|l| l.contains(&c.scenario.id))
            })
            .filter(|c| {
                keep(&self.ego_kph, c.variation.ego_kph)
                    && keep(&self.opp_kph, c.variation.opp_kph)
                    && keep(&self.impact_pct, c.variation.impact_pct)
            })
            .collect()
    }
}

/// `[sweep.v2x]`: the axes and the seeds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepV2x {
    /// The profile every point starts from (a shipped name or a file; a CAM-chain profile).
    pub profile: String,
    /// Seeds per point (≥ 1): seed `s` adds `s` to the profile's seed.
    pub seeds: u32,
    /// Loss probabilities (0…1): the channel becomes "loss probability p" (its latency
    /// kept).
    #[serde(default)]
    pub loss_p: Vec<f64>,
    /// Fixed latencies (s, 0…5; the jitter kept).
    #[serde(default)]
    pub latency_s: Vec<f64>,
    /// GNSS σ per axis (m, 0…3).
    #[serde(default)]
    pub gnss_sigma_m: Vec<f64>,
    /// Penetration rates (0…1): the opponent is equipped with this probability.
    #[serde(default)]
    pub penetration: Vec<f64>,
    /// The roadside unit off (0) or on (1), its other parameters the profile's.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub rsu: Vec<f64>,
    /// The RSU sensor's position error σ per axis at zero range (m, 0…5; on).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub rsu_sigma_m: Vec<f64>,
    /// The RSU sensor's detection probability per update at zero range (0…1; on).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub rsu_detection_p: Vec<f64>,
    /// The RSU's processing latency (s, 0…2; on).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub rsu_latency_s: Vec<f64>,
}

/// One column of a V2X sweep: a configuration, the V2X of one point of one axis, one seed.
#[derive(Clone, Debug, PartialEq)]
pub struct Column {
    /// The configuration.
    pub sys: SystemConfig,
    /// Its V2X.
    pub source: V2xSource,
    /// The profile's name.
    pub profile: String,
    /// The axis (`loss_p`, `latency_s`, `gnss_sigma_m`, `penetration`).
    pub axis: &'static str,
    /// The axis's value.
    pub value: f64,
    /// The seed index.
    pub seed: u32,
}

/// One V2X axis of a sweep.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Axis {
    /// The channel's loss probability (0…1).
    LossP,
    /// A fixed latency (s, 0…5).
    LatencyS,
    /// The GNSS σ per axis (m, 0…3).
    GnssSigmaM,
    /// The penetration rate (0…1).
    Penetration,
    /// The roadside unit off (0) or on (1).
    Rsu,
    /// The RSU sensor's σ at zero range (m, 0…5), the RSU on.
    RsuSigmaM,
    /// The RSU sensor's detection probability (0…1), the RSU on.
    RsuDetectionP,
    /// The RSU's processing latency (s, 0…2), the RSU on.
    RsuLatencyS,
}

impl Axis {
    /// Every axis, in the order of the columns.
    pub const ALL: [Axis; 8] = [
        Axis::LossP,
        Axis::LatencyS,
        Axis::GnssSigmaM,
        Axis::Penetration,
        Axis::Rsu,
        Axis::RsuSigmaM,
        Axis::RsuDetectionP,
        Axis::RsuLatencyS,
    ];

    /// Its key in `[sweep.v2x]` and its name in the CSV.
    pub fn name(self) -> &'static str {
        match self {
            Axis::LossP => "loss_p",
            Axis::LatencyS => "latency_s",
            Axis::GnssSigmaM => "gnss_sigma_m",
            Axis::Penetration => "penetration",
            Axis::Rsu => "rsu",
            Axis::RsuSigmaM => "rsu_sigma_m",
            Axis::RsuDetectionP => "rsu_detection_p",
            Axis::RsuLatencyS => "rsu_latency_s",
        }
    }

    /// The values it may take.
    fn range(self) -> (f64, f64) {
        match self {
            Axis::LossP | Axis::Penetration | Axis::Rsu | Axis::RsuDetectionP => (0.0, 1.0),
            Axis::LatencyS => (0.0, 5.0),
            Axis::GnssSigmaM => (0.0, 3.0),
            Axis::RsuSigmaM => (0.0, 5.0),
            Axis::RsuLatencyS => (0.0, 2.0),
        }
    }
}

/// Why the V2X axes cannot be run.
#[derive(Debug)]
pub enum SweepV2xError {
    /// The profile could not be loaded.
    Profile(ProfileLoadError),
    /// The profile is the ideal V2X: it has no parameters to vary.
    Ideal(String),
    /// A value is outside its axis's range.
    Value(String),
}

impl std::fmt::Display for SweepV2xError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SweepV2xError::Profile(e) => e.fmt(f),
            SweepV2xError::Ideal(p) => write!(
                f,
                "sweep.v2x.profile = {p:?} is the ideal V2X: the axes need a CAM-chain profile"
            ),
            SweepV2xError::Value(e) => f.write_str(e),
        }
    }
}

impl std::error::Error for SweepV2xError {}

impl SweepV2x {
    /// The values of an axis.
    fn values(&self, axis: Axis) -> &[f64] {
        match axis {
            Axis::LossP => &self.loss_p,
            Axis::LatencyS => &self.latency_s,
            Axis::GnssSigmaM => &self.gnss_sigma_m,
            Axis::Penetration => &self.penetration,
            Axis::Rsu => &self.rsu,
            Axis::RsuSigmaM => &self.rsu_sigma_m,
            Axis::RsuDetectionP => &self.rsu_detection_p,
            Axis::RsuLatencyS => &self.rsu_latency_s,
        }
    }

    /// Checks the axes' values and the seed count.
    pub fn check(&self) -> Result<(), SweepV2xError> {
        self.check_values()?;
        self.chain_base().map(|_| ())
    }

    /// The seed count and every axis value within its range (no file read).
    fn check_values(&self) -> Result<(), SweepV2xError> {
        if self.seeds == 0 {
            return Err(SweepV2xError::Value(
                "sweep.v2x.seeds must be at least 1".into(),
            ));
        }
        for axis in Axis::ALL {
            let (lo, hi) = axis.range();
            for (i, v) in self.values(axis).iter().enumerate() {
                if !(lo..=hi).contains(v) {
                    return Err(SweepV2xError::Value(format!(
                        "sweep.v2x.{}[{i}]: {v} is outside {lo}…{hi}",
                        axis.name()
                    )));
                }
                if axis == Axis::Rsu && *v != 0.0 && *v != 1.0 {
                    return Err(SweepV2xError::Value(format!(
                        "sweep.v2x.rsu[{i}]: {v} is neither 0 (off) nor 1 (on)"
                    )));
                }
            }
        }
        Ok(())
    }

    /// The profile every point starts from, and its CAM chain (the ideal V2X has none).
    fn chain_base(&self) -> Result<(Profile, ChainConfig), SweepV2xError> {
        let profile = load_profile(&self.profile).map_err(SweepV2xError::Profile)?;
        let base = *profile
            .chain()
            .ok_or_else(|| SweepV2xError::Ideal(self.profile.clone()))?;
        Ok((profile, base))
    }

    /// The columns: per configuration, per axis, per value, per seed (in that order). The
    /// AEB-only configurations have no V2X: they get one column per seed (axis `none`).
    pub fn columns(&self, systems: &[SystemConfig]) -> Result<Vec<Column>, SweepV2xError> {
        self.check_values()?;
        let (profile, base) = self.chain_base()?;
        let mut out = Vec::new();
        for sys in systems {
            let column = |axis, value, seed, cfg: ChainConfig| Column {
                sys: *sys,
                source: V2xSource::Chain(Arc::new(cfg)),
                profile: profile.name.clone(),
                axis,
                value,
                seed,
            };
            if sys.system == System::Aeb {
                for s in 0..self.seeds {
                    out.push(column("none", 0.0, s, seeded(base, s)));
                }
                continue;
            }
            for axis in Axis::ALL {
                for &v in self.values(axis) {
                    for s in 0..self.seeds {
                        let cfg = with_axis(seeded(base, s), axis, v);
                        out.push(column(axis.name(), v, s, cfg));
                    }
                }
            }
        }
        Ok(out)
    }
}

fn seeded(mut c: ChainConfig, s: u32) -> ChainConfig {
    c.seed = c.seed.wrapping_add(u64::from(s));
    c
}

/// `c` with one axis set to `v`.
pub fn with_axis(mut c: ChainConfig, axis: Axis, v: f64) -> ChainConfig {
    match axis {
        Axis::LossP => c.channel.mode = Mode::Loss { p: v },
        Axis::LatencyS => c.channel.latency.fixed_ms = v * 1e3,
        Axis::GnssSigmaM => c.gnss.sigma_m = v,
        Axis::Penetration => c.penetration = v,
        Axis::Rsu => c.rsu.enabled = v >= 0.5,
        Axis::RsuSigmaM => {
            c.rsu.enabled = true;
            c.rsu.sensor.sigma_m = v;
        }
        Axis::RsuDetectionP => {
            c.rsu.enabled = true;
            c.rsu.sensor.detection_p = v;
        }
        Axis::RsuLatencyS => {
            c.rsu.enabled = true;
            c.rsu.sensor.latency_ms = v * 1e3;
        }
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;

    #[test]
    fn sweep_selects_subsets_in_case_order() {
        let text = "[sweep]\nscenarios = [2, 31]\nego_kph = [60.0]\nimpact_pct = [50.0]\n";
        let cfg = Config::from_toml(text).unwrap();
        let c = cfg.sweep_or_all().cases(&cfg);
        // Scenario 2: 5 opponent speeds; scenario 31: 5 bicycle speeds.
        assert_eq!(c.len(), 10);
        assert!(c[..5].iter().all(|c| c.scenario.id == 2));
        assert_eq!(c[5].scenario.id, 31);
        assert!(c
            .iter()
            .all(|c| c.variation.ego_kph == 60.0 && c.variation.impact_pct == 50.0));
        assert_eq!(
            SweepConfig::default().cases(&SimConfig::default()),
            cases(&SimConfig::default())
        );
    }

    #[test]
    fn the_shipped_sweep_example_parses_and_selects() {
        let cfg = Config::from_toml(include_str!("../../config/sweep_example.toml")).unwrap();
        // Three car scenarios × 5 × 3 × 5 and one bicycle scenario × 5 × 3 × 3.
        assert_eq!(cfg.sweep_or_all().cases(&cfg).len(), 3 * 75 + 45);
        let systems = cfg.sweep.unwrap().configurations.unwrap();
        assert_eq!(systems.len(), 2);
        assert_eq!(systems[1].ttc_threshold_s, Some(1.25));
    }
}
