//! A V2X profile: what the SIL's V2X is, read from TOML (`sil/config/v2x/*.toml`).
//!
//! `ideal` is the paper's V2X (the opponent's exact state in every slot, one fixed delay
//! late): the SIL keeps its own code for it, byte for byte. Every other profile is a
//! [`ChainConfig`]: the CAM chain of this crate with its models' parameters.

use crate::channel::ChannelConfig;
use crate::generation::GenerationConfig;
use crate::gnss::GnssConfig;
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
    pub rsu: crate::roadside::RsuConfig,
}

/// What guards the on-board unit against forged and lying stations.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Defence {
    /// Nothing: every CAM that decodes is placed (the stations send bare CAMs).
    #[default]
    None,
    /// ETSI TS 103 097 signatures: stations sign, the unit verifies (signer, chain,
    /// signature, freshness, replay) and drops what fails.
    Signatures,
    /// Signatures, and the misbehaviour checks: the unit's plausibility and consistency
    /// checks (`misbehaviour`) and each configuration's sensor cross-check.
    #[serde(rename = "signatures+checks")]
    SignaturesAndChecks,
}

impl Defence {
    /// Every defence, weakest first.
    pub const ALL: [Defence; 3] = [
        Defence::None,
        Defence::Signatures,
        Defence::SignaturesAndChecks,
    ];

    /// Its name in reports and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Defence::None => "none",
            Defence::Signatures => "signatures",
            Defence::SignaturesAndChecks => "signatures+checks",
        }
    }

    /// The defence of a name.
    pub fn from_name(name: &str) -> Option<Defence> {
        Defence::ALL.into_iter().find(|d| d.name() == name)
    }

    /// Whether stations sign and the unit verifies.
    pub fn signs(self) -> bool {
        self != Defence::None
    }

    /// Whether the misbehaviour checks run.
    pub fn checks(self) -> bool {
        self == Defence::SignaturesAndChecks
    }
}

/// The security of a chain (`[chain.security]`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SecurityConfig {
    /// What guards the unit.
    pub defence: Defence,
    /// How long the unit takes to verify one message (ms), added to its age: 2 ms, an
    /// **assumption** for an automotive HSM's "few ms" (see `security::verify`).
    pub verification_latency_ms: f64,
    /// Oldest `generationTime` accepted before the unit's clock (ms): 2 s, C2C-CC Basic
    /// System Profile RS_BSP_168 (CA).
    pub freshness_ms: f64,
    /// Furthest `generationTime` accepted ahead of the unit's clock (ms): 40 ms, RS_BSP_168.
    pub future_tolerance_ms: f64,
    /// A station sends its whole certificate at least this often (ms), and after it hears
    /// a new station; the digest otherwise: 1 s, ETSI TS 103 097 v2.1.1 §7.1.1.
    pub certificate_interval_ms: f64,
    /// Sign every message and verify every signature. Off, a campaign's genuine messages
    /// carry an attestation of the case's in-process signer and skip the message ECDSA
    /// only (every other check runs); the outcomes are the same (a test compares them on
    /// Table V's cases). `sil run` always verifies fully.
    pub full_crypto: bool,
}

impl Default for SecurityConfig {
    fn default() -> SecurityConfig {
        SecurityConfig {
            defence: Defence::None,
            verification_latency_ms: 2.0,
            freshness_ms: 2000.0,
            future_tolerance_ms: 40.0,
            certificate_interval_ms: 1000.0,
            full_crypto: false,
        }
    }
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
            rsu: crate::roadside::RsuConfig::default(),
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
}

/// Why a profile was refused.
#[derive(Clone, Debug, PartialEq)]
pub enum ProfileError {
    /// Not TOML, or keys or types that a profile does not have.
    Parse(String),
    /// A value outside its range.
    Value(&'static str),
}

impl std::fmt::Display for ProfileError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ProfileError::Parse(e) => write!(f, "not a V2X profile: {e}"),
            ProfileError::Value(e) => f.write_str(e),
        }
    }
}

impl std::error::Error for ProfileError {}
