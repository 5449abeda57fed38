//! The on-board unit's security entity: [`TrustStore`] (root and AAs, checked once),
//! [`Verifier`] with a bounded certificate cache, a bounded replay memory and a counter per
//! [`Drop`] reason.
//!
//! The order of the checks (each failure counted under its reason):
//! decode → unsigned → PSID of the payload (with [`Verifier::receive_checked`]: the
//! `headerInfo.psid` must be the one the payload's message calls for, a CAM's 36, a CPM's
//! 639) → signer (a digest must be in the cache; a full-certificate message
//! fills it) → chain (AT issued by a known AA, its signature; verified once per AT and
//! cached; then at the receiver's time the AT, AA and root are valid and the AT and the
//! AA permit the header's PSID) → signature → freshness → replay.
//!
//! Freshness defaults: a CAM older than 2 s or more than 40 ms ahead of the receiver's clock
//! is dropped (C2C-CC Basic System Profile v1.1.0 RS_BSP_168, as Vanetza's
//! `check_generation_time` implements it: 2 s for CA, 10 min for other services, 40 ms future).

use super::cert::{Certificate, HashedId8, Time64, Validity};
use super::error::DecodeError;
use super::message::{
    parse, signing_input, signing_input_hashed, Attestation, GenuineSigner, Parsed, ParsedSigner,
};
use core::fmt;
use p256::ecdsa::signature::Verifier as _;
use p256::ecdsa::{Signature, VerifyingKey};
use sha2::{Digest, Sha256};
use std::collections::{HashMap, HashSet, VecDeque};

/// Why a message was dropped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Drop {
    /// Not an `Ieee1609Dot2Data` of the subset.
    Decode,
    /// No signature: `unsecuredData`, or bytes without a 1609.2 envelope (a bare CAM).
    Unsigned,
    /// `headerInfo.psid` is not the one the payload calls for (a CAM under the CP PSID 639,
    /// a CPM under the CA PSID 36: ETSI TS 103 097 v2.1.1 §7.1.1 (CAM profile, ITS-AID CA)
    /// and §7.1.3 (the generic profile the CPM is signed under, with its own service's
    /// ITS-AID); the ITS-AIDs of TS 102 965).
    PsidMismatch,
    /// The signer digest is not in the certificate cache.
    UnknownSigner,
    /// The AT's issuer is not a trusted AA (a self-signed AT, an unknown AA).
    ChainIssuer,
    /// The AA's signature of the AT does not verify (or the AT key is not a curve point).
    ChainSignature,
    /// The AT, its AA or the root is not valid at the receiver's time.
    ChainValidity,
    /// The AT (or its AA) does not permit the message's PSID.
    ChainPsid,
    /// The message signature does not verify.
    Signature,
    /// Generated longer ago than the past window.
    Stale,
    /// Generated further ahead than the future tolerance.
    Future,
    /// The same signer and generation time were accepted before.
    Replay,
}

impl Drop {
    /// Every reason, in the order of the checks.
    pub const ALL: [Drop; 12] = [
        Drop::Decode,
        Drop::Unsigned,
        Drop::PsidMismatch,
        Drop::UnknownSigner,
        Drop::ChainIssuer,
        Drop::ChainSignature,
        Drop::ChainValidity,
        Drop::ChainPsid,
        Drop::Signature,
        Drop::Stale,
        Drop::Future,
        Drop::Replay,
    ];

    /// The name in logs and JSON.
    pub fn name(self) -> &'static str {
        match self {
            Drop::Decode => "decode",
            Drop::Unsigned => "unsigned",
            Drop::PsidMismatch => "psid_mismatch",
            Drop::UnknownSigner => "unknown_signer",
            Drop::ChainIssuer => "chain_issuer",
            Drop::ChainSignature => "chain_signature",
            Drop::ChainValidity => "chain_validity",
            Drop::ChainPsid => "chain_psid",
            Drop::Signature => "signature",
            Drop::Stale => "stale",
            Drop::Future => "future",
            Drop::Replay => "replay",
        }
    }

    fn index(self) -> usize {
        Drop::ALL.iter().position(|d| *d == self).unwrap_or(0)
    }
}

impl fmt::Display for Drop {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// What passed.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Verified<'a> {
    /// The payload (the CAM's UPER).
    pub payload: &'a [u8],
    /// `headerInfo.psid` (for an unsecured message in no-security mode: [`super::cert::PSID_CA`]).
    pub psid: u64,
    /// `headerInfo.generationTime` (`None` for an unsecured message).
    pub generation_time: Option<Time64>,
    /// The AT's HashedId8 (`None` for an unsecured message).
    pub signer: Option<HashedId8>,
}

/// Why a trust store could not be built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TrustError {
    /// The root is not self-signed, or its key or self-signature is invalid.
    Root,
    /// An AA is not issued by the root, or the root's signature of it does not verify; the
    /// index of the AA.
    Aa(usize),
}

impl fmt::Display for TrustError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Root => write!(
                f,
                "the root certificate is not a valid self-signed certificate"
            ),
            Self::Aa(i) => write!(f, "AA {i} is not validly signed by the root"),
        }
    }
}

impl std::error::Error for TrustError {}

#[derive(Clone, Debug)]
struct Authority {
    cert: Certificate,
    coer_hash: [u8; 32],
    key: VerifyingKey,
}

/// The trusted root and the AAs it signed (each signature checked once, here).
#[derive(Clone, Debug)]
pub struct TrustStore {
    root: Authority,
    aas: HashMap<HashedId8, Authority>,
}

fn verify_cert(cert: &Certificate, issuer_coer_hash: &[u8; 32], issuer_key: &VerifyingKey) -> bool {
    let msg = signing_input_hashed(&cert.tbs_coer(), issuer_coer_hash);
    verify_sig(issuer_key, &msg, &cert.signature.r, &cert.signature.s)
}

/// Certificate signatures already checked in this process, by what was checked: an AT's
/// signature by its AA is a pure function of the AA and the AT, and the same ATs are met
/// in case after case of a campaign (each case's unit still starts with an empty
/// certificate cache: only the ECDSA is not repeated).
type Memo = std::sync::Mutex<HashMap<[u8; 32], bool>>;

/// The most memoised certificate checks (then the memo starts afresh).
const MEMO_CAPACITY: usize = 4096;

fn memo() -> &'static Memo {
    static MEMO: std::sync::OnceLock<Memo> = std::sync::OnceLock::new();
    MEMO.get_or_init(|| std::sync::Mutex::new(HashMap::new()))
}

fn memo_key(issuer: &[u8; 32], input: &[u8], r: &[u8; 32], s: &[u8; 32]) -> [u8; 32] {
    let mut h = Sha256::new();
    h.update(issuer);
    h.update(input);
    h.update(r);
    h.update(s);
    h.finalize().into()
}

fn certificate_memo(issuer: &[u8; 32], input: &[u8], r: &[u8; 32], s: &[u8; 32]) -> Option<bool> {
    let key = memo_key(issuer, input, r, s);
    let m = memo().lock().unwrap_or_else(|p| p.into_inner());
    m.get(&key).copied()
}

fn remember_certificate(issuer: &[u8; 32], input: &[u8], r: &[u8; 32], s: &[u8; 32], v: bool) {
    let key = memo_key(issuer, input, r, s);
    let mut m = memo().lock().unwrap_or_else(|p| p.into_inner());
    if m.len() >= MEMO_CAPACITY {
        m.clear();
    }
    m.insert(key, v);
}

fn verify_sig(key: &VerifyingKey, msg: &[u8], r: &[u8; 32], s: &[u8; 32]) -> bool {
    match Signature::from_scalars(*r, *s) {
        Ok(sig) => key.verify(msg, &sig).is_ok(),
        Err(_) => false,
    }
}

impl TrustStore {
    /// Checks the root's self-signature and each AA's signature by the root.
    pub fn new(root: Certificate, aas: Vec<Certificate>) -> Result<Self, TrustError> {
        let root_key = VerifyingKey::from_sec1_bytes(&root.key).map_err(|_| TrustError::Root)?;
        let self_signed = root.issuer == super::cert::Issuer::SelfSigned
            && verify_sig(
                &root_key,
                &signing_input(&root.tbs_coer(), &[]),
                &root.signature.r,
                &root.signature.s,
            );
        if !self_signed {
            return Err(TrustError::Root);
        }
        let root_coer = root.coer();
        let root = Authority {
            coer_hash: Sha256::digest(&root_coer).into(),
            cert: root,
            key: root_key,
        };
        let mut map = HashMap::new();
        for (i, aa) in aas.into_iter().enumerate() {
            let key = VerifyingKey::from_sec1_bytes(&aa.key).map_err(|_| TrustError::Aa(i))?;
            if aa.issuer != super::cert::Issuer::Digest(HashedId8::of(&root_coer))
                || !verify_cert(&aa, &root.coer_hash, &root.key)
            {
                return Err(TrustError::Aa(i));
            }
            let coer = aa.coer();
            map.insert(
                HashedId8::of(&coer),
                Authority {
                    coer_hash: Sha256::digest(&coer).into(),
                    cert: aa,
                    key,
                },
            );
        }
        Ok(Self { root, aas: map })
    }
}

/// Whether the verifier checks anything.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// Every check (the default).
    Secured,
    /// No security: a bare CAM, the payload of `unsecuredData` and that of `signedData`
    /// pass unchecked; only bytes that are a 1609.2 envelope but do not decode are dropped.
    NoSecurity,
}

/// The verifier's parameters.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct VerifierConfig {
    /// [`Mode::Secured`] or [`Mode::NoSecurity`].
    pub mode: Mode,
    /// Oldest accepted `generationTime` before the receiver's clock, µs (default 2 s:
    /// C2C-CC BSP v1.1.0 RS_BSP_168 for CA).
    pub past_window_us: u64,
    /// Furthest accepted `generationTime` ahead of the receiver's clock, µs (default 40 ms,
    /// RS_BSP_168).
    pub future_tolerance_us: u64,
    /// Verified ATs kept (default 256: ASSUMPTION, several times the stations in range).
    pub cert_cache_capacity: usize,
    /// (signer, generation time) pairs kept for the replay check (default 4096: ASSUMPTION,
    /// above 2 s of CAMs from 200 stations at 10 Hz).
    pub replay_capacity: usize,
    /// The time one verification takes, µs, reported for the caller to add to a message's
    /// age (default 2000: ASSUMPTION, "a few ms" of an automotive HSM; the NXP ASIC of
    /// Knežević, Nikov, Rombouts, "Low-Latency ECDSA Signature Verification – A Road Towards
    /// Safer Traffic", 2014, reaches 27 000 verifications/s, i.e. far less per message when
    /// not queued).
    pub latency_us: u64,
}

impl Default for VerifierConfig {
    fn default() -> Self {
        Self {
            mode: Mode::Secured,
            past_window_us: 2_000_000,
            future_tolerance_us: 40_000,
            cert_cache_capacity: 256,
            replay_capacity: 4096,
            latency_us: 2_000,
        }
    }
}

/// A chain-verified AT.
#[derive(Clone, Debug)]
struct CachedTicket {
    validity: Validity,
    app_permissions: Vec<u64>,
    aa: HashedId8,
    coer_hash: [u8; 32],
    key: VerifyingKey,
}

/// Counts of accepted and dropped messages, by reason.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counters {
    /// Messages that passed.
    pub accepted: u64,
    /// Of them, how many skipped the message ECDSA by the fast path.
    pub fast_path: u64,
    /// ECDSA verifications done (messages and certificates).
    pub ecdsa: u64,
    dropped: [u64; 12],
}

impl Counters {
    /// Messages dropped for `reason`.
    pub fn dropped(&self, reason: Drop) -> u64 {
        self.dropped.get(reason.index()).copied().unwrap_or(0)
    }

    /// Every reason with its count.
    pub fn by_reason(&self) -> impl Iterator<Item = (Drop, u64)> + '_ {
        Drop::ALL.iter().map(|d| (*d, self.dropped(*d)))
    }
}

/// The OBU's security entity.
#[derive(Clone, Debug)]
pub struct Verifier {
    trust: TrustStore,
    config: VerifierConfig,
    cache: HashMap<HashedId8, CachedTicket>,
    cache_order: VecDeque<HashedId8>,
    replay: HashSet<(HashedId8, Time64)>,
    replay_order: VecDeque<(HashedId8, Time64)>,
    fast_path: Option<GenuineSigner>,
    counters: Counters,
}

impl Verifier {
    /// A verifier with `trust` and `config`.
    pub fn new(trust: TrustStore, config: VerifierConfig) -> Self {
        Self {
            trust,
            config,
            cache: HashMap::new(),
            cache_order: VecDeque::new(),
            replay: HashSet::new(),
            replay_order: VecDeque::new(),
            fast_path: None,
            counters: Counters::default(),
        }
    }

    /// The campaigns' fast path: a message whose [`Attestation`] is `genuine`'s attestation
    /// of its exact bytes skips the ECDSA of the message signature only (decode, signer,
    /// chain, freshness and replay are checked as always). Sound because
    /// [`super::message::sign_attested`] attests only messages it has just signed with the
    /// key of the certificate they name, and any change to the bytes changes the
    /// attestation; outcomes equal full verification.
    pub fn with_fast_path(mut self, genuine: GenuineSigner) -> Self {
        self.fast_path = Some(genuine);
        self
    }

    /// The configuration.
    pub fn config(&self) -> &VerifierConfig {
        &self.config
    }

    /// µs one verification takes, for the caller to add to the message's age.
    pub fn latency_us(&self) -> u64 {
        self.config.latency_us
    }

    /// The counters.
    pub fn counters(&self) -> &Counters {
        &self.counters
    }

    /// Verifies `bytes` received at `now` (µs since 2004, the receiver's clock).
    pub fn receive<'a>(&mut self, bytes: &'a [u8], now: Time64) -> Result<Verified<'a>, Drop> {
        self.receive_attested(bytes, None, now)
    }

    /// [`Verifier::receive`] with the sender's fast-path token, if any.
    pub fn receive_attested<'a>(
        &mut self,
        bytes: &'a [u8],
        attestation: Option<&Attestation>,
        now: Time64,
    ) -> Result<Verified<'a>, Drop> {
        self.receive_checked(bytes, attestation, now, |_| None)
    }

    /// [`Verifier::receive_attested`], also requiring a signed message's `headerInfo.psid`
    /// to be `psid_of(payload)` when that says one ([`Drop::PsidMismatch`] otherwise; checked
    /// before the signer, so no signature is verified for it). The on-board unit passes the
    /// PSID its message calls for (the payload's ITS PDU header: CAM 36, CPM 639). Not
    /// checked in [`Mode::NoSecurity`], which checks nothing.
    ///
    /// ```
    /// use v2x::security::cert::{PSID_CA, PSID_CP};
    /// use v2x::security::message::{sign, SignerChoice};
    /// use v2x::security::pki::{time64, Pki, PkiConfig, EPOCH_2025};
    /// use v2x::security::verify::{Drop, Verifier, VerifierConfig};
    /// let pki = Pki::new(7, PkiConfig::default());
    /// let mut obu = Verifier::new(pki.trust_store().unwrap(), VerifierConfig::default());
    /// let now = time64(EPOCH_2025, 0);
    /// let payload = [2u8, 2, 0, 0, 0, 42];
    /// let cam_psid = |_: &[u8]| Some(PSID_CA);
    /// let wrong = sign(&pki.ticket(42, 0), &payload, PSID_CP, now, SignerChoice::Certificate)?;
    /// assert_eq!(obu.receive_checked(&wrong.bytes, None, now, cam_psid), Err(Drop::PsidMismatch));
    /// let right = sign(&pki.ticket(42, 0), &payload, PSID_CA, now, SignerChoice::Certificate)?;
    /// assert!(obu.receive_checked(&right.bytes, None, now, cam_psid).is_ok());
    /// # Ok::<(), v2x::security::message::SignError>(())
    /// ```
    pub fn receive_checked<'a>(
        &mut self,
        bytes: &'a [u8],
        attestation: Option<&Attestation>,
        now: Time64,
        psid_of: impl Fn(&[u8]) -> Option<u64>,
    ) -> Result<Verified<'a>, Drop> {
        let out = self.check(bytes, attestation, now, psid_of);
        match &out {
            Ok(_) => self.counters.accepted += 1,
            Err(d) => {
                if let Some(c) = self.counters.dropped.get_mut(d.index()) {
                    *c += 1;
                }
            }
        }
        out
    }

    fn check<'a>(
        &mut self,
        bytes: &'a [u8],
        attestation: Option<&Attestation>,
        now: Time64,
        psid_of: impl Fn(&[u8]) -> Option<u64>,
    ) -> Result<Verified<'a>, Drop> {
        let unsecured = |payload| Verified {
            payload,
            psid: super::cert::PSID_CA,
            generation_time: None,
            signer: None,
        };
        if bytes.first() != Some(&3) {
            // No 1609.2 envelope (a bare CAM starts with its protocolVersion 2).
            return match self.config.mode {
                Mode::NoSecurity => Ok(unsecured(bytes)),
                Mode::Secured => Err(Drop::Unsigned),
            };
        }
        let msg = match parse(bytes).map_err(|_: DecodeError| Drop::Decode)? {
            Parsed::Unsecured(payload) => {
                return match self.config.mode {
                    Mode::NoSecurity => Ok(unsecured(payload)),
                    Mode::Secured => Err(Drop::Unsigned),
                }
            }
            Parsed::Signed(m) => m,
        };
        if self.config.mode == Mode::NoSecurity {
            return Ok(Verified {
                payload: msg.payload,
                psid: msg.psid,
                generation_time: Some(msg.generation_time),
                signer: None,
            });
        }
        if psid_of(msg.payload).is_some_and(|p| p != msg.psid) {
            return Err(Drop::PsidMismatch);
        }
        let digest = match &msg.signer {
            ParsedSigner::Digest(d) => {
                if !self.cache.contains_key(d) {
                    return Err(Drop::UnknownSigner);
                }
                *d
            }
            ParsedSigner::Certificate { cert, coer, tbs } => {
                let d = HashedId8::of(coer);
                if !self.cache.contains_key(&d) {
                    let ticket = self.chain(cert, coer, tbs)?;
                    self.remember_ticket(d, ticket);
                }
                d
            }
        };
        let ticket = self.cache.get(&digest).ok_or(Drop::UnknownSigner)?;
        self.check_validity_and_psid(ticket, msg.psid, now)?;
        let fast = match (&self.fast_path, attestation) {
            (Some(g), Some(a)) => g.attest(bytes) == *a,
            _ => false,
        };
        if fast {
            self.counters.fast_path += 1;
        } else {
            let input = signing_input_hashed(msg.tbs, &ticket.coer_hash);
            self.counters.ecdsa += 1;
            if !verify_sig(&ticket.key, &input, &msg.signature.r, &msg.signature.s) {
                return Err(Drop::Signature);
            }
        }
        let t = msg.generation_time;
        if t.saturating_add(self.config.past_window_us) < now {
            return Err(Drop::Stale);
        }
        if t > now.saturating_add(self.config.future_tolerance_us) {
            return Err(Drop::Future);
        }
        if self.replay.contains(&(digest, t)) {
            return Err(Drop::Replay);
        }
        self.remember_replay((digest, t));
        Ok(Verified {
            payload: msg.payload,
            psid: msg.psid,
            generation_time: Some(t),
            signer: Some(digest),
        })
    }

    /// Issuer and signature of an AT not yet cached (validity and PSID come per message).
    fn chain(&mut self, cert: &Certificate, coer: &[u8], tbs: &[u8]) -> Result<CachedTicket, Drop> {
        let aa_digest = match cert.issuer {
            super::cert::Issuer::Digest(d) => d,
            super::cert::Issuer::SelfSigned => return Err(Drop::ChainIssuer),
        };
        let aa = self.trust.aas.get(&aa_digest).ok_or(Drop::ChainIssuer)?;
        let input = signing_input_hashed(tbs, &aa.coer_hash);
        let (r, s) = (&cert.signature.r, &cert.signature.s);
        let valid = match certificate_memo(&aa.coer_hash, &input, r, s) {
            Some(known) => known,
            None => {
                self.counters.ecdsa += 1;
                let v = verify_sig(&aa.key, &input, r, s);
                remember_certificate(&aa.coer_hash, &input, r, s, v);
                v
            }
        };
        if !valid {
            return Err(Drop::ChainSignature);
        }
        let key = VerifyingKey::from_sec1_bytes(&cert.key).map_err(|_| Drop::ChainSignature)?;
        Ok(CachedTicket {
            validity: cert.validity,
            app_permissions: cert.app_permissions.clone().unwrap_or_default(),
            aa: aa_digest,
            coer_hash: Sha256::digest(coer).into(),
            key,
        })
    }

    fn check_validity_and_psid(
        &self,
        ticket: &CachedTicket,
        psid: u64,
        now: Time64,
    ) -> Result<(), Drop> {
        let aa = self.trust.aas.get(&ticket.aa).ok_or(Drop::ChainIssuer)?;
        let valid = ticket.validity.contains(now)
            && aa.cert.validity.contains(now)
            && self.trust.root.cert.validity.contains(now);
        if !valid {
            return Err(Drop::ChainValidity);
        }
        let aa_permits = aa
            .cert
            .issue_permissions
            .as_ref()
            .is_some_and(|p| p.permits(psid));
        if !ticket.app_permissions.contains(&psid) || !aa_permits {
            return Err(Drop::ChainPsid);
        }
        Ok(())
    }

    fn remember_ticket(&mut self, digest: HashedId8, ticket: CachedTicket) {
        if self.config.cert_cache_capacity == 0 {
            return;
        }
        while self.cache.len() >= self.config.cert_cache_capacity {
            match self.cache_order.pop_front() {
                Some(old) => {
                    self.cache.remove(&old);
                }
                None => break,
            }
        }
        self.cache.insert(digest, ticket);
        self.cache_order.push_back(digest);
    }

    fn remember_replay(&mut self, key: (HashedId8, Time64)) {
        if self.config.replay_capacity == 0 {
            return;
        }
        while self.replay.len() >= self.config.replay_capacity {
            match self.replay_order.pop_front() {
                Some(old) => {
                    self.replay.remove(&old);
                }
                None => break,
            }
        }
        self.replay.insert(key);
        self.replay_order.push_back(key);
    }
}
