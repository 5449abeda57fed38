//! The security of one case's stations and on-board unit, from a chain's
//! [`SecurityConfig`] (`[chain.security]`, with its [`Defence`]): the campaign's PKI (one per profile seed, built once and shared), each
//! station's authorization ticket and sign-header policy, the unit's trust store and
//! verifier, and the credentials an attacker uses.
//!
//! **Campaigns and `sil run`.** In a campaign a genuine station's message is not signed: it
//! carries an [`Attestation`] of its exact bytes from the case's [`GenuineSigner`], and the
//! unit built with [`Security::verifier`] skips only the ECDSA of attested messages (decode,
//! signer, chain, freshness and replay are checked as always). An attacker's message with a
//! wrong key is signed and verified for real. With `full_crypto` (`sil run` always; a test
//! compares the two on Table V's cases) every message is signed and every signature
//! verified.

use crate::cam::{self, CamFields};
use crate::security::cert::{Time64, PSID_CA};
use crate::security::message::{
    self, attested_unsigned, sign_attested, Attestation, GenuineSigner, Secured, SignHeaderPolicy,
    SignerChoice,
};
use crate::security::pki::{Credential as Ticket, Pki, PkiConfig};
use crate::security::verify::{Mode, TrustStore, Verifier, VerifierConfig};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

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
    ///
    /// ```
    /// use v2x::credentials::Defence;
    /// let d = Defence::from_name("signatures+checks");
    /// assert_eq!(d, Some(Defence::SignaturesAndChecks));
    /// assert!(d.is_some_and(|d| d.signs() && d.checks()));
    /// assert_eq!(Defence::from_name("none").map(Defence::name), Some("none"));
    /// ```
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

/// A day (s): the PKI's certificates start their validity a day before the SIL's time 0.
const DAY_S: u32 = 86_400;

/// A campaign's PKI with what every case of it needs: the trust store (its root's and
/// AA's signatures checked once) and the genuine stations' tickets.
#[derive(Debug)]
pub struct Campaign {
    pki: Pki,
    trust: TrustStore,
    tickets: Mutex<HashMap<u32, Ticket>>,
}

impl Campaign {
    /// The authorization ticket of `station` (pseudonym 0), made once.
    fn ticket(&self, station: u32) -> Ticket {
        let mut t = self.tickets.lock().unwrap_or_else(|p| p.into_inner());
        t.entry(station)
            .or_insert_with(|| self.pki.ticket(station, 0))
            .clone()
    }
}

type Campaigns = Mutex<HashMap<(u64, u64), Arc<Campaign>>>;

/// The campaign's PKI of `seed` whose certificates are valid from a day before the ITS
/// time `epoch_its_ms` (the SIL's time 0): built once per (seed, epoch) and shared, since
/// it depends on nothing else (every key derives from the seed and the station id, so a
/// station has the same ticket in every case, as one vehicle keeps a pseudonym for a while).
pub fn shared_pki(seed: u64, epoch_its_ms: u64) -> Arc<Campaign> {
    static PKIS: OnceLock<Campaigns> = OnceLock::new();
    let map = PKIS.get_or_init(|| Mutex::new(HashMap::new()));
    let mut map = map.lock().unwrap_or_else(|p| p.into_inner());
    map.entry((seed, epoch_its_ms))
        .or_insert_with(|| {
            let start = (epoch_its_ms / 1000) as u32 - DAY_S;
            let pki = Pki::new(
                seed,
                PkiConfig {
                    start,
                    ..PkiConfig::default()
                },
            );
            // The PKI's own root and AA always make a trust store.
            let trust = pki
                .trust_store()
                .unwrap_or_else(|e| unreachable!("the PKI's trust store: {e:?}"));
            Arc::new(Campaign {
                pki,
                trust,
                tickets: Mutex::new(HashMap::new()),
            })
        })
        .clone()
}

/// The authorization ticket of `station` in the campaign PKI of `seed` and `epoch_its_ms`
/// (what a `sil run` under that profile trusts): for tools that sign messages to inject.
pub fn ticket_for(seed: u64, epoch_its_ms: u64, station: u32) -> Ticket {
    shared_pki(seed, epoch_its_ms).ticket(station)
}

/// A case's security: its PKI, its genuine signer, the unit's parameters.
#[derive(Clone, Debug)]
pub struct Security {
    pki: Arc<Campaign>,
    genuine: GenuineSigner,
    config: SecurityConfig,
    epoch_us: u64,
    full_crypto: bool,
}

impl Security {
    /// The security of a case under `config` (signing only where its defence says), the
    /// PKI of the profile's `pki_seed`, the genuine signer of the case's `seed`.
    pub fn new(config: &SecurityConfig, pki_seed: u64, epoch_its_ms: u64, seed: u64) -> Security {
        Security {
            pki: shared_pki(pki_seed, epoch_its_ms),
            genuine: GenuineSigner::new(seed),
            config: *config,
            epoch_us: epoch_its_ms * 1000,
            full_crypto: config.full_crypto,
        }
    }

    /// The same, signing every message and verifying every signature (`sil run`).
    pub fn full(mut self) -> Security {
        self.full_crypto = true;
        self
    }

    /// Whether messages are signed at all.
    pub fn signs(&self) -> bool {
        self.config.defence.signs()
    }

    /// The `Time64` of SIL time `t_us` (µs since 2004-01-01, the ITS epoch).
    pub fn time64(&self, t_us: i64) -> Time64 {
        self.epoch_us.saturating_add_signed(t_us)
    }

    /// The on-board unit's security entity: verifying, or (defence `none`) letting bare
    /// CAMs through.
    pub fn verifier(&self) -> Verifier {
        let mode = if self.signs() {
            Mode::Secured
        } else {
            Mode::NoSecurity
        };
        let cfg = VerifierConfig {
            mode,
            past_window_us: (self.config.freshness_ms * 1000.0) as u64,
            future_tolerance_us: (self.config.future_tolerance_ms * 1000.0) as u64,
            latency_us: (self.config.verification_latency_ms * 1000.0) as u64,
            ..VerifierConfig::default()
        };
        let v = Verifier::new(self.pki.trust.clone(), cfg);
        if self.full_crypto {
            v
        } else {
            v.with_fast_path(self.genuine.clone())
        }
    }

    /// The verification latency the unit adds to every signed message's age (µs).
    pub fn latency_us(&self) -> i64 {
        if self.signs() {
            (self.config.verification_latency_ms * 1000.0).round() as i64
        } else {
            0
        }
    }

    /// The station `station_id`'s signer: its AT (pseudonym 0) and sign-header policy.
    pub fn station(&self, station_id: u32) -> StationSigner {
        StationSigner {
            ticket: self.pki.ticket(station_id),
            policy: SignHeaderPolicy::new((self.config.certificate_interval_ms * 1000.0) as u64),
        }
    }

    /// The credential an attacker signs with as `station_id`.
    pub fn attacker(&self, kind: Credential, station_id: u32) -> Option<StationSigner> {
        let ticket = match kind {
            Credential::Unsigned => return None,
            Credential::Valid => self.pki.ticket(station_id),
            Credential::WrongKey => self.pki.pki.wrong_key_ticket(station_id),
            Credential::SelfSigned => self.pki.pki.self_signed_ticket(station_id),
            Credential::Expired => self.pki.pki.expired_ticket(station_id),
            Credential::WrongPsid => self.pki.pki.ticket_without_ca(station_id),
        };
        Some(StationSigner {
            ticket,
            policy: SignHeaderPolicy::new((self.config.certificate_interval_ms * 1000.0) as u64),
        })
    }

    /// `payload` (a CAM's UPER) as sent at SIL time `t_us` by `signer`: signed when the
    /// defence signs (an attestation with it for a genuine key), else the bare CAM.
    /// [`Security::secure_for`] under the CA PSID 36.
    pub fn secure(&self, signer: &mut StationSigner, payload: &[u8], t_us: i64) -> OnAir {
        // Our payloads are CAMs of at most a few hundred bytes: never too long.
        self.secure_for(signer, payload, PSID_CA, t_us)
            .unwrap_or_else(|e| unreachable!("signing a CAM: {e}"))
    }

    /// `payload` of the service `psid` (ITS-AID, ETSI TS 102 965: 36 CA, 639 CP) as sent
    /// at SIL time `t_us` by `signer`, as [`Security::secure`] does for CAMs; refused when
    /// the payload is longer than the security layer takes.
    ///
    /// ```
    /// use v2x::credentials::{Defence, Security, SecurityConfig};
    /// use v2x::security::cert::PSID_CP;
    /// let cfg = SecurityConfig { defence: Defence::Signatures, ..SecurityConfig::default() };
    /// let sec = Security::new(&cfg, 1, 725_846_400_000, 7);
    /// let mut rsu = sec.station(900);
    /// let on_air = sec.secure_for(&mut rsu, &[1, 2, 3], PSID_CP, 0).unwrap();
    /// assert_eq!(on_air.payload(), &[1, 2, 3]);
    /// assert!(sec.secure_for(&mut rsu, &[0; 4096], PSID_CP, 0).is_err());
    /// ```
    pub fn secure_for(
        &self,
        signer: &mut StationSigner,
        payload: &[u8],
        psid: u64,
        t_us: i64,
    ) -> Result<OnAir, message::SignError> {
        if !self.signs() {
            return Ok(OnAir::bare(payload.to_vec()));
        }
        let t = self.time64(t_us);
        let choice = signer.policy.choose(t);
        let sign = if self.full_crypto {
            sign_attested
        } else {
            attested_unsigned
        };
        let secured = sign(&signer.ticket, payload, psid, t, choice, &self.genuine)?;
        Ok(OnAir::secured(secured))
    }

    /// A CAM's fields as an attacker with `signer` (or none: unsigned) sends them at `t_us`;
    /// an unsigned one is the bare CAM even under a signing defence.
    pub fn secure_fields(
        &self,
        signer: Option<&mut StationSigner>,
        fields: &CamFields,
        t_us: i64,
    ) -> OnAir {
        // An attacker's fields are filled in the standard's ranges: they always encode.
        let uper = cam::encode(fields).unwrap_or_else(|e| unreachable!("attacker CAM: {e}"));
        match signer {
            Some(s) => self.secure(s, &uper, t_us),
            None => OnAir::bare(uper),
        }
    }
}

/// A station's signing state.
#[derive(Clone, Debug)]
pub struct StationSigner {
    ticket: Ticket,
    policy: SignHeaderPolicy,
}

impl StationSigner {
    /// The station heard a station it had not heard before: its next message carries the
    /// whole certificate.
    pub fn new_station_heard(&mut self) {
        self.policy.new_station_heard();
    }
}

/// A message as it goes on the air, with what the cross-check and the fast path need.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct OnAir {
    /// The bytes on the air.
    pub bytes: Vec<u8>,
    /// The secured message's parts, when it is signed.
    pub secured: Option<Box<Secured>>,
}

impl OnAir {
    /// A bare CAM.
    pub fn bare(bytes: Vec<u8>) -> OnAir {
        OnAir {
            bytes,
            secured: None,
        }
    }

    fn secured(s: Secured) -> OnAir {
        OnAir {
            bytes: s.bytes.clone(),
            secured: Some(Box::new(s)),
        }
    }

    /// The attestation, if a genuine signer made one.
    pub fn attestation(&self) -> Option<Attestation> {
        self.secured.as_ref().and_then(|s| s.attestation)
    }

    /// The CAM inside, as UPER: the bytes themselves when bare.
    pub fn payload(&self) -> &[u8] {
        if self.secured.is_none() {
            return &self.bytes;
        }
        match message::parse(&self.bytes) {
            Ok(message::Parsed::Signed(m)) => m.payload,
            Ok(message::Parsed::Unsecured(p)) => p,
            Err(_) => &self.bytes,
        }
    }

    /// Whether a genuine station's signer chose the whole certificate.
    pub fn carries_certificate(&self) -> bool {
        self.secured
            .as_ref()
            .is_some_and(|s| s.signer == SignerChoice::Certificate)
    }
}

/// How a fresh message is to be secured (ETSI TS 103 097): what the caller maps onto its
/// security layer.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Credential {
    /// Sent without a signature.
    Unsigned,
    /// Signed with a valid authorization ticket for PSID 36 (CA).
    Valid,
    /// Signed with a key that is not the one of the certificate it carries.
    WrongKey,
    /// Signed under a certificate the attacker made and signed itself.
    SelfSigned,
    /// Signed under a certificate whose validity period is over.
    Expired,
    /// Signed under an AT whose application permissions lack PSID 36.
    WrongPsid,
}

impl Credential {
    /// The snake_case name.
    pub fn name(self) -> &'static str {
        match self {
            Credential::Unsigned => "unsigned",
            Credential::Valid => "valid",
            Credential::WrongKey => "wrong_key",
            Credential::SelfSigned => "self_signed",
            Credential::Expired => "expired",
            Credential::WrongPsid => "wrong_psid",
        }
    }
}
