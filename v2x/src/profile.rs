//! A V2X profile: what the SIL's V2X is, read from TOML (`sil/config/v2x/*.toml`).
//!
//! `ideal` is the paper's V2X (the opponent's exact state in every slot, one fixed delay
//! late): the SIL keeps its own code for it, byte for byte. Every other profile is a
//! [`ChainConfig`]: the CAM chain of this crate with its models' parameters.

use crate::channel::ChannelConfig;
use crate::credentials::SecurityConfig;
use crate::generation::GenerationConfig;
use crate::geo::LocalFrame;
use crate::gnss::GnssConfig;
use crate::roadside::{RsuConfig, RsuConfigError, Setting};
use serde::{Deserialize, Serialize};

/// A profile as its file holds it.
///
/// ```
/// let p = v2x::profile::Profile::from_toml("name = \"p\"\nmodel = \"ideal\"\n").unwrap();
/// assert!(p.chain().is_none());
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Profile {
    /// Its name in reports.
    pub name: String,
    /// Which V2X the profile is.
    pub model: Model,
    /// The chain's parameters (`model = "chain"` only).
    #[serde(default)]
    pub chain: ChainConfig,
}

/// Which V2X a profile is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Model {
    /// The paper's idealised V2X (the SIL's own model).
    Ideal,
    /// The CAM chain: generation, GNSS, channel, on-board unit.
    Chain,
}

impl Profile {
    /// Parses and checks a profile.
    pub fn from_toml(text: &str) -> Result<Profile, ProfileError> {
        let p: Profile = toml::from_str(text).map_err(|e| ProfileError::Parse(e.to_string()))?;
        p.chain.check()?;
        Ok(p)
    }

    /// The chain's parameters, unless the profile is the ideal V2X.
    pub fn chain(&self) -> Option<&ChainConfig> {
        match self.model {
            Model::Ideal => None,
            Model::Chain => Some(&self.chain),
        }
    }
}

/// Where the scenario's local frame is on the earth (its origin, the crossing's corner).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Anchor {
    /// Latitude (°, WGS84).
    pub lat_deg: f64,
    /// Longitude (°, WGS84).
    pub lon_deg: f64,
}

impl Default for Anchor {
    /// A crossing in Stuttgart (48.7758° N, 9.1829° E): any place serves, the chain is
    /// exact to well under a centimetre within 200 m of it (`geo`'s tests).
    fn default() -> Anchor {
        Anchor {
            lat_deg: 48.7758,
            lon_deg: 9.1829,
        }
    }
}

/// The default relevance distance of the on-board unit (m). The intersection-collision
/// application (ETSI TS 101 539-2) leaves its relevance area to the implementation; 150 m
/// is 4.5 s of closing at 60 km/h each (the paper's top speeds): beyond it no object can
/// reach the ego within stage 1's largest TTC threshold (2 s), so in the paper's mode the
/// filter changes no decision, only what the controller has to compute.
pub const RELEVANCE_M: f64 = 150.0;

/// The parameters of the CAM chain.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ChainConfig {
    /// Base of every case's seed (a sweep's seed index is added to it).
    pub seed: u64,
    /// Probability that the opponent is equipped (sends CAMs), 0…1; drawn per case.
    pub penetration: f64,
    /// Whether road users send CAMs at all (`false`: the V2X is the roadside unit's CPMs
    /// alone, as the attribution by source switches the CAMs off).
    pub cams: bool,
    /// The opponent's station id (ITS PDU header).
    pub station_id: u32,
    /// TimestampIts (ms since 2004-01-01 UTC, EN 302 637-2 / TS 102 894-2) of the SIL's
    /// time 0: the generation delta time is this plus the slot time, mod 65 536.
    pub epoch_its_ms: u64,
    /// The scenario's place on the earth.
    pub anchor: Anchor,
    /// The on-board unit hands the controller only stations whose reported position lies
    /// within this distance of the ego (m): the relevance area of its application.
    pub relevance_m: f64,
    /// When the station sends.
    pub generation: GenerationConfig,
    /// The sender's GNSS error.
    pub gnss: GnssConfig,
    /// Delivery and latency.
    pub channel: ChannelConfig,
    /// Signatures and misbehaviour checks (none unless the profile or the command asks).
    pub security: SecurityConfig,
    /// The roadside unit and its collective perception (off unless the profile says so).
    pub rsu: RsuConfig,
}

impl Default for ChainConfig {
    /// Seed 1; every opponent equipped; relevance [`RELEVANCE_M`]; station id 100 (the ideal V2X's object id);
    /// epoch 2027-01-01 00:00 UTC as TimestampIts (8,401 days after 2004-01-01: an
    /// arbitrary instant, only its value mod 65 536 matters); the models' own defaults.
    fn default() -> ChainConfig {
        ChainConfig {
            seed: 1,
            penetration: 1.0,
            cams: true,
            station_id: 100,
            epoch_its_ms: 725_846_400_000,
            anchor: Anchor::default(),
            relevance_m: RELEVANCE_M,
            generation: GenerationConfig::default(),
            gnss: GnssConfig::default(),
            channel: ChannelConfig::default(),
            security: SecurityConfig::default(),
            rsu: RsuConfig::default(),
        }
    }
}

impl ChainConfig {
    /// Refuses values no model can run with.
    pub fn check(&self) -> Result<(), ProfileError> {
        let bad = |what: &'static str| Err(ProfileError::Value(what));
        if !(0.0..=1.0).contains(&self.penetration) {
            return bad("chain.penetration outside 0…1");
        }
        if !(-90.0..=90.0).contains(&self.anchor.lat_deg)
            || !(-180.0..=180.0).contains(&self.anchor.lon_deg)
        {
            return bad("chain.anchor outside the earth");
        }
        if self.relevance_m.is_nan() || self.relevance_m <= 0.0 {
            return bad("chain.relevance_m must be positive (m)");
        }
        if !(0.0..=3.0).contains(&self.gnss.sigma_m) {
            return bad("chain.gnss.sigma_m outside 0…3 m");
        }
        let sec = &self.security;
        let within = |x: f64, hi: f64| (0.0..=hi).contains(&x);
        if !within(sec.verification_latency_ms, 1000.0) {
            return bad("chain.security.verification_latency_ms outside 0…1000 ms");
        }
        if !within(sec.freshness_ms, 60_000.0) || !within(sec.future_tolerance_ms, 60_000.0) {
            return bad("chain.security freshness windows outside 0…60 000 ms");
        }
        if !(sec.certificate_interval_ms > 0.0 && sec.certificate_interval_ms <= 60_000.0) {
            return bad("chain.security.certificate_interval_ms outside 0…60 000 ms");
        }
        if self.rsu.enabled {
            self.rsu.check()?;
        }
        Ok(())
    }

    /// What its roadside unit shares with the rest of its chain: the channel, the
    /// scenario's frame on the earth (its anchor) and the epoch.
    ///
    /// ```
    /// use v2x::profile::ChainConfig;
    /// let cfg = ChainConfig::default();
    /// let s = cfg.rsu_setting();
    /// assert_eq!((s.channel, s.epoch_its_ms), (cfg.channel, cfg.epoch_its_ms));
    /// ```
    pub fn rsu_setting(&self) -> Setting {
        Setting {
            channel: self.channel,
            frame: LocalFrame::new(self.anchor.lat_deg, self.anchor.lon_deg),
            epoch_its_ms: self.epoch_its_ms,
        }
    }
}

/// Why a profile was refused.
#[derive(Clone, Debug, PartialEq)]
pub enum ProfileError {
    /// Not TOML, or keys or types that a profile does not have.
    Parse(String),
    /// A value outside its range.
    Value(&'static str),
    /// A value of the roadside unit's (`[chain.rsu]`) outside its range.
    Rsu(RsuConfigError),
}

impl From<RsuConfigError> for ProfileError {
    fn from(e: RsuConfigError) -> ProfileError {
        ProfileError::Rsu(e)
    }
}

impl std::fmt::Display for ProfileError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ProfileError::Parse(e) => write!(f, "not a V2X profile: {e}"),
            ProfileError::Value(e) => f.write_str(e),
            ProfileError::Rsu(e) => e.fmt(f),
        }
    }
}

impl std::error::Error for ProfileError {}
