//! A deterministic PKI for the simulation: a self-signed root CA, one authorization
//! authority (AA) it signs, and per-station authorization tickets (ATs) the AA signs
//! (the ETSI C-ITS trust model, TS 102 941 §4; without an enrolment authority, which plays
//! no part in verifying a CAM). Every key derives from a `u64` seed (SHA-256 of the seed and
//! a label, retried on an invalid scalar) and signing is deterministic (RFC 6979, the `p256`
//! default), so a run is reproducible. Also the credentials an attacker uses.

use super::cert::{
    CertId, Certificate, EcdsaP256Signature, HashedId8, IssuePermissions, Issuer, Time32, Time64,
    Validity, PSID_CA, PSID_CP,
};
use super::message::signing_input;
use super::verify::{TrustError, TrustStore};
use p256::ecdsa::signature::Signer as _;
use p256::ecdsa::{Signature, SigningKey};
use sha2::{Digest, Sha256};

/// The default start of the simulated clock: 2025-01-01 00:00:00 UTC as a [`Time32`]
/// (7670 days after the 2004 epoch of IEEE 1609.2 §6.4.14). A campaign's receiver time is
/// `EPOCH_2025 × 10⁶ + the simulated µs`.
pub const EPOCH_2025: Time32 = 7_670 * 86_400;

/// Validity periods and start of the PKI.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PkiConfig {
    /// When every certificate's validity starts (default: one day before [`EPOCH_2025`]).
    pub start: Time32,
    /// Root CA validity, hours (default 7 years: ASSUMPTION, of the order the EU C-ITS
    /// certificate policy allows a root).
    pub root_hours: u16,
    /// AA validity, hours (default 4 years: ASSUMPTION, same source of practice).
    pub aa_hours: u16,
    /// AT validity, hours (default one week, the C2C-CC / ETSI TS 102 941 practice for
    /// pseudonym certificates: ASSUMPTION as to the exact value).
    pub at_hours: u16,
}

impl Default for PkiConfig {
    fn default() -> Self {
        Self {
            start: EPOCH_2025 - 86_400,
            root_hours: 7 * 8_760,
            aa_hours: 4 * 8_760,
            at_hours: 168,
        }
    }
}

/// A certificate with its private key: what a CA or a station signs with.
#[derive(Clone, Debug)]
pub struct Credential {
    cert: Certificate,
    coer: Vec<u8>,
    coer_hash: [u8; 32],
    digest: HashedId8,
    key: SigningKey,
    /// The certificate's key, SEC 1 uncompressed (decompressed once, here).
    public: [u8; 65],
    /// Whether the private key is the certificate's (computed once, here).
    key_matches: bool,
}

impl Credential {
    fn new(cert: Certificate, key: SigningKey) -> Self {
        let coer = cert.coer();
        let coer_hash = Sha256::digest(&coer).into();
        let digest = HashedId8::of(&coer);
        let mut public = [0u8; 65];
        if let Ok(vk) = p256::ecdsa::VerifyingKey::from_sec1_bytes(&cert.key) {
            public.copy_from_slice(vk.to_sec1_point(false).as_bytes());
        }
        let key_matches = compressed(&key) == cert.key;
        Self {
            cert,
            coer,
            coer_hash,
            digest,
            key,
            public,
            key_matches,
        }
    }

    /// The certificate.
    pub fn certificate(&self) -> &Certificate {
        &self.cert
    }

    /// Its COER.
    pub fn coer(&self) -> &[u8] {
        &self.coer
    }

    /// SHA-256 of its COER (the signer part of every signing input it makes).
    pub fn coer_hash(&self) -> &[u8; 32] {
        &self.coer_hash
    }

    /// Its HashedId8.
    pub fn digest(&self) -> HashedId8 {
        self.digest
    }

    /// The private scalar, 32 big-endian octets (for the Python cross-check only).
    pub fn private_key_bytes(&self) -> [u8; 32] {
        self.key.to_bytes().into()
    }

    /// Whether the private key is the certificate's (false only for the "wrong key" attacker).
    pub fn key_matches_certificate(&self) -> bool {
        self.key_matches
    }

    /// The certificate's public key, SEC 1 uncompressed (65 octets; zeros if the certificate
    /// key is not a curve point, which our PKI never makes).
    pub fn certified_key_uncompressed(&self) -> [u8; 65] {
        self.public
    }

    /// ECDSA P-256 / SHA-256 of `msg` (RFC 6979).
    pub(crate) fn sign_raw(&self, msg: &[u8]) -> EcdsaP256Signature {
        let sig: Signature = self.key.sign(msg);
        let bytes = sig.to_bytes();
        let mut r = [0u8; 32];
        let mut s = [0u8; 32];
        r.copy_from_slice(bytes.get(..32).unwrap_or(&[0; 32]));
        s.copy_from_slice(bytes.get(32..).unwrap_or(&[0; 32]));
        EcdsaP256Signature { r, s }
    }
}

fn compressed(key: &SigningKey) -> [u8; 33] {
    let mut out = [0u8; 33];
    out.copy_from_slice(key.verifying_key().to_sec1_point(true).as_bytes());
    out
}

/// A key from `seed` and `label`: SHA-256("v2x/security/key" ‖ seed ‖ label ‖ counter) as
/// the scalar, the counter increased until it is a valid one (in `[1, n)`).
pub fn derive_key(seed: u64, label: &str) -> SigningKey {
    let mut counter = 0u32;
    loop {
        let mut h = Sha256::new();
        h.update(b"v2x/security/key");
        h.update(seed.to_le_bytes());
        h.update(label.as_bytes());
        h.update(counter.to_le_bytes());
        let bytes: [u8; 32] = h.finalize().into();
        if let Ok(key) = SigningKey::from_bytes(&bytes.into()) {
            return key;
        }
        counter = counter.wrapping_add(1);
    }
}

/// Signs `cert` (whose signature field is replaced) by `issuer`, or by its own key if
/// `issuer` is `None` (self-signed): ECDSA over SHA-256(tbs) ‖ SHA-256(issuer COER or "").
fn issue(mut cert: Certificate, key: SigningKey, issuer: Option<&Credential>) -> Credential {
    let tbs = cert.tbs_coer();
    let sig = match issuer {
        Some(ca) => {
            cert.issuer = Issuer::Digest(ca.digest());
            ca.sign_raw(&signing_input(&tbs, ca.coer()))
        }
        None => {
            cert.issuer = Issuer::SelfSigned;
            let me = Credential::new(cert.clone(), key.clone());
            me.sign_raw(&signing_input(&tbs, &[]))
        }
    };
    cert.signature = sig;
    Credential::new(cert, key)
}

fn template(id: CertId, validity: Validity, key: &SigningKey) -> Certificate {
    Certificate {
        issuer: Issuer::SelfSigned,
        id,
        validity,
        app_permissions: None,
        issue_permissions: None,
        key: compressed(key),
        signature: EcdsaP256Signature {
            r: [0; 32],
            s: [0; 32],
        },
    }
}

/// The PKI of one campaign.
#[derive(Clone, Debug)]
pub struct Pki {
    seed: u64,
    config: PkiConfig,
    root: Credential,
    aa: Credential,
}

impl Pki {
    /// The root (may issue everything, `minChainLength` 2) and the AA (may issue CA and CP
    /// permissions) of `seed`.
    pub fn new(seed: u64, config: PkiConfig) -> Self {
        let root = ca(
            seed,
            "root",
            "root-ca",
            config.start,
            config.root_hours,
            None,
            None,
        );
        let aa = ca(
            seed,
            "aa",
            "aa",
            config.start,
            config.aa_hours,
            Some(vec![PSID_CA, PSID_CP]),
            Some(&root),
        );
        Self {
            seed,
            config,
            root,
            aa,
        }
    }

    /// The root CA.
    pub fn root(&self) -> &Credential {
        &self.root
    }

    /// The authorization authority.
    pub fn aa(&self) -> &Credential {
        &self.aa
    }

    /// The receivers' trust store: this root and this AA.
    pub fn trust_store(&self) -> Result<TrustStore, TrustError> {
        TrustStore::new(
            self.root.certificate().clone(),
            vec![self.aa.certificate().clone()],
        )
    }

    /// The authorization ticket of `station` (its `pseudonym`-th: a new one for a pseudonym
    /// change), permitted CA (36) and CP (639).
    pub fn ticket(&self, station: u32, pseudonym: u32) -> Credential {
        let label = format!("at/{station}/{pseudonym}");
        self.at(
            &label,
            Validity {
                start: self.config.start,
                hours: self.config.at_hours,
            },
            vec![PSID_CA, PSID_CP],
            Some(&self.aa),
        )
    }

    /// Attacker: a self-signed AT (no CA behind it).
    pub fn self_signed_ticket(&self, station: u32) -> Credential {
        let label = format!("attacker/self/{station}");
        self.at(
            &label,
            Validity {
                start: self.config.start,
                hours: self.config.at_hours,
            },
            vec![PSID_CA],
            None,
        )
    }

    /// Attacker: an AT issued by an AA the receivers do not know (itself under an unknown
    /// root).
    pub fn unknown_aa_ticket(&self, station: u32) -> Credential {
        let s = self.config.start;
        let root = ca(
            self.seed ^ 0x5eed,
            "rogue-root",
            "rogue-root",
            s,
            self.config.root_hours,
            None,
            None,
        );
        let aa = ca(
            self.seed ^ 0x5eed,
            "rogue-aa",
            "rogue-aa",
            s,
            self.config.aa_hours,
            Some(vec![PSID_CA]),
            Some(&root),
        );
        let label = format!("attacker/unknown-aa/{station}");
        self.at(
            &label,
            Validity {
                start: s,
                hours: self.config.at_hours,
            },
            vec![PSID_CA],
            Some(&aa),
        )
    }

    /// Attacker: an AT of the genuine AA whose validity ended before the PKI's start.
    pub fn expired_ticket(&self, station: u32) -> Credential {
        let label = format!("attacker/expired/{station}");
        let start = self
            .config
            .start
            .saturating_sub(u32::from(self.config.at_hours) * 3_600 + 3_600);
        self.at(
            &label,
            Validity {
                start,
                hours: self.config.at_hours,
            },
            vec![PSID_CA],
            Some(&self.aa),
        )
    }

    /// Attacker: a genuine AT permitted CP (639) only, not CA.
    pub fn ticket_without_ca(&self, station: u32) -> Credential {
        let label = format!("attacker/no-ca/{station}");
        self.at(
            &label,
            Validity {
                start: self.config.start,
                hours: self.config.at_hours,
            },
            vec![PSID_CP],
            Some(&self.aa),
        )
    }

    /// A genuine AT permitted CA (36) only, not CP (639): its CPMs are refused
    /// (`chain_psid`), as a vehicle's ticket without the collective perception service.
    pub fn ticket_without_cp(&self, station: u32) -> Credential {
        let label = format!("at-ca-only/{station}");
        self.at(
            &label,
            Validity {
                start: self.config.start,
                hours: self.config.at_hours,
            },
            vec![PSID_CA],
            Some(&self.aa),
        )
    }

    /// Attacker: `station`'s genuine AT (pseudonym 0) with another private key: its messages
    /// carry a valid certificate and a signature that does not verify.
    pub fn wrong_key_ticket(&self, station: u32) -> Credential {
        let genuine = self.ticket(station, 0);
        let key = derive_key(self.seed, &format!("attacker/wrong-key/{station}"));
        Credential::new(genuine.cert, key)
    }

    fn at(
        &self,
        label: &str,
        validity: Validity,
        psids: Vec<u64>,
        issuer: Option<&Credential>,
    ) -> Credential {
        let key = derive_key(self.seed, label);
        let mut cert = template(CertId::None, validity, &key);
        cert.app_permissions = Some(psids);
        issue(cert, key, issuer)
    }
}

fn ca(
    seed: u64,
    label: &str,
    name: &str,
    start: Time32,
    hours: u16,
    psids: Option<Vec<u64>>,
    issuer: Option<&Credential>,
) -> Credential {
    let key = derive_key(seed, label);
    let mut cert = template(
        CertId::Name(name.to_owned()),
        Validity { start, hours },
        &key,
    );
    let min_chain_length = if issuer.is_none() { 2 } else { 1 };
    cert.issue_permissions = Some(IssuePermissions {
        psids,
        min_chain_length,
    });
    issue(cert, key, issuer)
}

/// `Time64` of a `Time32` plus µs.
pub fn time64(seconds: Time32, micros: u64) -> Time64 {
    u64::from(seconds) * 1_000_000 + micros
}
