//! The on-board unit: verifies each message that arrives (when stations sign), reads from its
//! ITS PDU header which message it is and hands it on: a CAM is decoded (what does not decode
//! is counted and dropped), checked, placed in the scenario's frame and kept as its station's
//! newest; a CPM (ETSI TS 103 324) is decoded and each of its perceived objects placed and
//! kept as a track of its sender and object id, the ego among them recognised
//! ([`crate::association::ego_score`]). In every slot it hands the controller one V2X object
//! per road user ([`Receiver::objects_near`]): each CAM station, fused with the CPM tracks
//! of the same road user ([`crate::association::same_road_user`]), and the CPM tracks of
//! road users that send no CAM, each stamped with its measurement time, so the controller's
//! age compensation and `max_object_age` act on the real age.

use crate::association::{self, cov_of_axes, cov_of_ellipse, Ego, Gates, Report, Winner};
use crate::cam::{self, CamFields};
use crate::cpm::{self, CpmFields, PerceivedObject};
use crate::geo::LocalFrame;
use crate::heading;
use crate::misbehaviour::{Check, Detector, Observation, Verdict};
use crate::security::cert::{PSID_CA, PSID_CP};
use crate::security::message::{parse, Attestation, Parsed};
use crate::security::verify::{Drop, Verifier};
use controller::geometry::Vec2;
use controller::io::{Confidence, ObjectClass, ReportedMotion, StationType, V2xObject};
use controller::time::Instant;
use controller::MAX_V2X_OBJECTS;

/// Stations the unit keeps at most: the controller's V2X list (more are dropped, newest
/// first kept).
pub const MAX_STATIONS: usize = MAX_V2X_OBJECTS;

/// CPM tracks (sender, object id) the unit keeps at most; a new one with the table full
/// evicts the least recently refreshed. 32: ASSUMPTION, two roadside units' full CPMs
/// ([`cpm::MAX_PERCEIVED_OBJECTS`] each), far above the few road users of a crossing.
pub const MAX_CPM_TRACKS: usize = 32;

/// The ego states the unit remembers for the ego test ([`Receiver::set_motion`]): 64 slots of
/// 10 ms, 0.64 s, above a CPM's age on arrival (a roadside sensor's ~0.1 s processing plus the
/// channel); an older measurement is compared with the oldest state extrapolated.
const EGO_HISTORY: usize = 64;

/// The generation delta time's modulus (EN 302 637-2: TimestampIts mod 65 536 ms).
const DELTA_MODULUS_MS: i64 = 65_536;

/// The first id of a CPM object in the controller's list: CPM objects take
/// `0x8000 | (object id & 0x7fff)` (the highest free one when that is taken), CAM stations
/// their station id's low 16 bits as always.
pub const CPM_ID_BASE: u16 = 0x8000;

/// A CAM as the unit keeps it.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Latest {
    station_id: u32,
    object: V2xObject<f32>,
    /// The same state with the CAM's confidences, for the association.
    report: Report,
}

/// A perceived object of a CPM as the unit keeps it.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Track {
    /// The CPM's sender (its ITS PDU header's station id).
    sender: u32,
    /// Its `objectId`.
    object_id: u16,
    /// Its state (measurement time, centre, velocity, confidences, class).
    report: Report,
    /// Length and width (m).
    length: f32,
    width: f32,
    /// Its heading (the CPM's `zAngle`) and the acceleration along it, where stated.
    motion: ReportedMotion<f32>,
    /// The heading's 95 % confidence (rad).
    heading_confidence: Option<f32>,
    /// When its newest measurement arrived (SIL µs): the eviction order.
    refreshed_us: i64,
    /// Recognised as the ego in its newest CPM: never handed over.
    ego: bool,
}

impl Track {
    fn key(&self) -> (u32, u16) {
        (self.sender, self.object_id)
    }
}

/// The order of the road users handed over: (0, station id, 0) for a CAM station, (1, sender,
/// object id) of its first track for a CPM road user.
type UserKey = (u8, u32, u16);

/// One remembered ego state.
#[derive(Clone, Copy, Debug, PartialEq)]
struct EgoState {
    t_us: i64,
    at: [f64; 2],
    velocity: [f64; 2],
}

/// What one arrival did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Arrival {
    /// Decoded and kept: its station, generation time (SIL µs) and age on arrival (µs).
    Kept {
        /// Station id.
        station_id: u32,
        /// Generation time, in the SIL's clock (µs).
        generated_us: i64,
        /// Now minus the generation time (µs).
        age_us: i64,
    },
    /// A CPM decoded and its perceived objects kept as tracks (those not older than their
    /// track's newest).
    Perceived {
        /// The sender's station id.
        station_id: u32,
        /// Its `referenceTime`, in the SIL's clock (µs).
        generated_us: i64,
        /// Now minus the reference time (µs).
        age_us: i64,
        /// Perceived objects kept (new or refreshed tracks), the ego among them.
        objects: u8,
        /// Of them, recognised as the ego (kept, never handed over).
        ego: u8,
        /// Perceived objects older than their track's newest (dropped).
        stale: u8,
    },
    /// Decoded, but older than the station's CAM already kept (overtaken by jitter); for a
    /// CPM: each of its objects older than its track's newest.
    Stale {
        /// Station id.
        station_id: u32,
    },
    /// Did not decode (counted).
    Malformed,
    /// A new station with the table full (counted).
    Full,
    /// Decoded, and refused by the unit's defences (counted by reason).
    Refused {
        /// Station id.
        station_id: u32,
        /// Why.
        why: Refusal,
    },
}

/// Why the unit's defences refused a message.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Refusal {
    /// The security layer dropped it (ETSI TS 103 097: signer, PSID, chain, signature,
    /// freshness, replay).
    Security(Drop),
    /// It failed this misbehaviour check: the station is distrusted from now on.
    Failed(Check),
    /// Its station is distrusted (after a failed check).
    Distrusted,
}

impl Refusal {
    /// Its name in logs: the check's (`position_speed`, …) or `distrusted`.
    pub fn name(self) -> &'static str {
        match self {
            Refusal::Security(d) => d.name(),
            Refusal::Failed(c) => c.name(),
            Refusal::Distrusted => "distrusted",
        }
    }
}

/// Which message a payload is, from its ITS PDU header (UPER: octet 0 `protocolVersion`,
/// octet 1 `messageId`, both 8 bits, for the CAM 1.4.1 and the CPM 2.1.1 alike).
fn message_id(payload: &[u8]) -> Option<u8> {
    payload.get(1).copied()
}

/// The PSID a payload's message is signed under: a CAM's CA 36, a CPM's CP 639 (TS 102 965);
/// `None` for any other message (refused as malformed after verification).
pub fn psid_of_payload(payload: &[u8]) -> Option<u64> {
    match message_id(payload)? {
        cam::MESSAGE_ID_CAM => Some(PSID_CA),
        cpm::MESSAGE_ID_CPM => Some(PSID_CP),
        _ => None,
    }
}

/// The on-board unit.
///
/// ```
/// use v2x::geo::LocalFrame;
/// use v2x::receiver::{Arrival, Receiver};
/// let mut rx = Receiver::new(LocalFrame::new(48.7758, 9.1829), 0);
/// assert_eq!(rx.receive(0, &[0xff, 0x00]), Arrival::Malformed);
/// assert_eq!(rx.malformed(), 1);
/// assert_eq!(rx.objects().count(), 0);
/// ```
#[derive(Clone, Debug)]
pub struct Receiver {
    frame: LocalFrame,
    epoch_its_ms: i64,
    stations: heapless::Vec<Latest, MAX_STATIONS>,
    malformed: u32,
    full: u32,
    /// The misbehaviour checks, when the unit runs them.
    detector: Option<Detector>,
    /// Where the unit is (the ego's centre, m), for the checks that need it.
    at: [f64; 2],
    /// The security entity, when stations sign, and the `Time64` of the SIL's time 0.
    security: Option<(Verifier, u64)>,
    /// The CPM tracks, by (sender, object id).
    tracks: heapless::Vec<Track, MAX_CPM_TRACKS>,
    /// CPM tracks evicted for a new one.
    evicted: u32,
    /// The ego's recent states ([`Receiver::set_motion`]), oldest first.
    ego: heapless::Deque<EgoState, EGO_HISTORY>,
    /// The association's gates.
    gates: Gates,
}

impl Receiver {
    /// A unit with no station yet; `epoch_its_ms` is the TimestampIts of the SIL's time 0.
    pub fn new(frame: LocalFrame, epoch_its_ms: u64) -> Receiver {
        Receiver {
            frame,
            epoch_its_ms: epoch_its_ms as i64,
            stations: heapless::Vec::new(),
            malformed: 0,
            full: 0,
            detector: None,
            at: [0.0, 0.0],
            security: None,
            tracks: heapless::Vec::new(),
            evicted: 0,
            ego: heapless::Deque::new(),
            gates: Gates::default(),
        }
    }

    /// The same unit, verifying every message with `verifier` before it decodes it;
    /// `epoch_us` is the `Time64` (µs since 2004) of the SIL's time 0.
    pub fn verifying(mut self, verifier: Verifier, epoch_us: u64) -> Receiver {
        self.security = Some((verifier, epoch_us));
        self
    }

    /// The security entity, when the unit verifies.
    pub fn verifier(&self) -> Option<&Verifier> {
        self.security.as_ref().map(|(v, _)| v)
    }

    /// The same unit, running the misbehaviour checks of `detector` on every CAM that
    /// decodes (a CPM's sender, when distrusted, is refused too).
    pub fn checking(mut self, detector: Detector) -> Receiver {
        self.detector = Some(detector);
        self
    }

    /// The same unit with other association gates than [`Gates::default`].
    pub fn with_gates(mut self, gates: Gates) -> Receiver {
        self.gates = gates;
        self
    }

    /// Where the unit is now (the ego's centre, m): the checks of range and sudden
    /// appearance measure from here; without [`Receiver::set_motion`], also where the ego
    /// test looks for the ego (position only).
    pub fn set_position(&mut self, at: [f64; 2]) {
        self.at = at;
    }

    /// The ego at `now_us`: its centre `at` (m, as [`Receiver::set_position`]) and its
    /// velocity (m/s, east and north), remembered for the ego test of the CPMs that arrive
    /// later (their objects were measured earlier; the unit interpolates its states, the
    /// last `EGO_HISTORY` of them). A time before the last one starts the memory afresh.
    ///
    /// ```
    /// use v2x::geo::LocalFrame;
    /// use v2x::receiver::Receiver;
    /// let mut rx = Receiver::new(LocalFrame::new(48.7758, 9.1829), 0);
    /// rx.set_motion(0, [0.0, -50.0], [0.0, 10.0]);
    /// rx.set_motion(10_000, [0.0, -49.9], [0.0, 10.0]);
    /// ```
    pub fn set_motion(&mut self, now_us: i64, at: [f64; 2], velocity: [f64; 2]) {
        self.at = at;
        if self.ego.back().is_some_and(|e| e.t_us > now_us) {
            self.ego.clear();
        }
        if self.ego.is_full() {
            let _ = self.ego.pop_front();
        }
        let _ = self.ego.push_back(EgoState {
            t_us: now_us,
            at,
            velocity,
        });
    }

    /// The ego's state at `t_us`: interpolated between the remembered states around it,
    /// extrapolated at its velocity from the nearest one outside them, or the last position
    /// without a velocity when no motion was given.
    fn ego_at(&self, t_us: i64) -> Ego {
        let extrapolate = |e: &EgoState| {
            let dt = t_us.saturating_sub(e.t_us) as f64 * 1e-6;
            Ego {
                position: [e.at[0] + e.velocity[0] * dt, e.at[1] + e.velocity[1] * dt],
                velocity: Some(e.velocity),
            }
        };
        let (Some(first), Some(last)) = (self.ego.front(), self.ego.back()) else {
            return Ego {
                position: self.at,
                velocity: None,
            };
        };
        if t_us <= first.t_us {
            return extrapolate(first);
        }
        if t_us >= last.t_us {
            return extrapolate(last);
        }
        let mut before = first;
        for e in self.ego.iter() {
            if e.t_us > t_us {
                let span = (e.t_us - before.t_us) as f64;
                let w = if span > 0.0 {
                    (t_us - before.t_us) as f64 / span
                } else {
                    0.0
                };
                let mix =
                    |a: [f64; 2], b: [f64; 2]| [a[0] + (b[0] - a[0]) * w, a[1] + (b[1] - a[1]) * w];
                return Ego {
                    position: mix(before.at, e.at),
                    velocity: Some(mix(before.velocity, e.velocity)),
                };
            }
            before = e;
        }
        extrapolate(last)
    }

    /// The checks, when the unit runs them.
    pub fn detector(&self) -> Option<&Detector> {
        self.detector.as_ref()
    }

    /// Distrusts `station_id` from `now_us` on for a check made outside the unit (the
    /// sensor cross-check): its object is dropped now and its CAMs while distrusted (and its
    /// CPM tracks and CPMs, when it is a CPM's sender). Without checks the unit has no
    /// distrust: nothing happens.
    pub fn distrust(&mut self, station_id: u32, now_us: i64, check: Check) {
        if let Some(d) = self.detector.as_mut() {
            d.distrust(station_id, now_us, check);
            self.stations.retain(|s| s.station_id != station_id);
            self.tracks.retain(|t| t.sender != station_id);
        }
    }

    /// One message's bytes arriving at `now_us` (SIL clock).
    pub fn receive(&mut self, now_us: i64, bytes: &[u8]) -> Arrival {
        self.receive_on_air(now_us, bytes, None)
    }

    /// One message's bytes as received on air at `now_us`, with a genuine sender's
    /// fast-path token if it has one: verified first when the unit verifies (its PSID must
    /// be its payload's: a CAM's 36, a CPM's 639), then, by the payload's `messageId`, a CAM
    /// decoded, checked and kept, a CPM decoded and its objects kept as tracks; any other
    /// message is malformed.
    pub fn receive_on_air(
        &mut self,
        now_us: i64,
        bytes: &[u8],
        attestation: Option<Attestation>,
    ) -> Arrival {
        let payload = match self.security.as_mut() {
            None => bytes,
            Some((v, epoch_us)) => {
                let now = epoch_us.saturating_add_signed(now_us);
                match v.receive_checked(bytes, attestation.as_ref(), now, psid_of_payload) {
                    Ok(ok) => ok.payload,
                    Err(d) => {
                        return Arrival::Refused {
                            station_id: claimed_station(bytes),
                            why: Refusal::Security(d),
                        }
                    }
                }
            }
        };
        match message_id(payload) {
            Some(cam::MESSAGE_ID_CAM) => self.receive_cam(now_us, payload),
            Some(cpm::MESSAGE_ID_CPM) => match cpm::decode(payload) {
                Ok(f) => self.receive_cpm_fields(now_us, &f),
                Err(_) => {
                    self.malformed += 1;
                    Arrival::Malformed
                }
            },
            _ => {
                self.malformed += 1;
                Arrival::Malformed
            }
        }
    }

    /// A CAM's UPER (verified, when the unit verifies) arriving at `now_us`.
    fn receive_cam(&mut self, now_us: i64, cam_bytes: &[u8]) -> Arrival {
        let Ok(f) = cam::decode(cam_bytes) else {
            self.malformed += 1;
            return Arrival::Malformed;
        };
        let generated_us = self.generation_us(now_us, f.generation_delta_time);
        let station_id = f.station_id;
        if let Some(why) = self.refusal(&f, now_us, generated_us) {
            return Arrival::Refused { station_id, why };
        }
        let object = self.object(&f, generated_us);
        let report = cam_report(&f, &object);
        match self
            .stations
            .iter_mut()
            .find(|s| s.station_id == station_id)
        {
            Some(s) if s.object.timestamp.micros() > generated_us => {
                return Arrival::Stale { station_id };
            }
            Some(s) => {
                s.object = object;
                s.report = report;
            }
            None => {
                let latest = Latest {
                    station_id,
                    object,
                    report,
                };
                if self.stations.push(latest).is_err() {
                    self.full += 1;
                    return Arrival::Full;
                }
            }
        }
        Arrival::Kept {
            station_id,
            generated_us,
            age_us: now_us - generated_us,
        }
    }

    /// A decoded CPM arriving at `now_us` (what [`Receiver::receive_on_air`] does with a CPM
    /// after verifying and decoding it; called directly, no security applies): each perceived
    /// object placed (the reference position in the scenario's frame plus its x east and y
    /// north), stamped with its measurement time (`referenceTime` + `measurementDeltaTime`)
    /// and kept as the track of (sender, object id) unless older than the track's newest; of
    /// the objects within the ego gate at most the closest is the ego. A sender distrusted
    /// by the checks is refused.
    ///
    /// ```
    /// use v2x::cpm::{CpmFields, PerceivedObject, MESSAGE_ID_CPM};
    /// use v2x::geo::{to_cam_units, LocalFrame};
    /// use v2x::receiver::{Arrival, Receiver};
    /// let frame = LocalFrame::new(48.7758, 9.1829);
    /// let epoch = 725_846_400_000;
    /// let mut rx = Receiver::new(frame, epoch);
    /// let (lat, lon) = frame.to_wgs84(10.0, -5.0);
    /// let (latitude, longitude) = to_cam_units(lat, lon);
    /// let object = PerceivedObject {
    ///     object_id: 7, measurement_delta_time: -50, x: 1234, x_confidence: 40, y: -567,
    ///     y_confidence: 40, velocity: None, acceleration: None, z_angle: None, length: None,
    ///     width: None, object_age: None, perception_quality: None, classification: None,
    /// };
    /// let cpm = CpmFields {
    ///     protocol_version: 2, message_id: MESSAGE_ID_CPM, station_id: 900,
    ///     reference_time: epoch + 1_000, latitude, longitude, semi_major_confidence: 100,
    ///     semi_minor_confidence: 100, semi_major_orientation: 0, altitude_value: 800_001,
    ///     sensors: heapless::Vec::new(), objects: heapless::Vec::from_slice(&[object]).unwrap(),
    /// };
    /// rx.set_position([0.0, -60.0]);
    /// let got = rx.receive_cpm_fields(1_200_000, &cpm);
    /// assert!(matches!(got, Arrival::Perceived { station_id: 900, objects: 1, ego: 0, .. }));
    /// let o = rx.objects_near([0.0, -60.0], 150.0)[0];
    /// assert_eq!((o.id, o.timestamp.micros()), (0x8007, 950_000));
    /// assert!((o.position.x - 22.34).abs() < 0.01 && (o.position.y + 10.67).abs() < 0.01);
    /// ```
    pub fn receive_cpm_fields(&mut self, now_us: i64, f: &CpmFields) -> Arrival {
        let station_id = f.station_id;
        if let Some(d) = self.detector.as_ref() {
            if d.distrusted_until(station_id, now_us).is_some() {
                return Arrival::Refused {
                    station_id,
                    why: Refusal::Distrusted,
                };
            }
        }
        let generated_us = (f.reference_time as i64)
            .saturating_sub(self.epoch_its_ms)
            .saturating_mul(1000);
        let (lat, lon) = crate::geo::from_cam_units(f.latitude, f.longitude);
        let origin = self.frame.to_local(lat, lon);
        let mut placed: heapless::Vec<Track, { cpm::MAX_PERCEIVED_OBJECTS }> = heapless::Vec::new();
        for o in &f.objects {
            let t = perceived_track(station_id, o, origin, generated_us, now_us);
            if placed.push(t).is_err() {
                break;
            }
        }
        // The ego: of the objects within its gate, the closest one.
        let ego = placed
            .iter()
            .enumerate()
            .filter_map(|(i, t)| {
                let e = self.ego_at(t.report.t_us);
                association::ego_score(&t.report, &e, &self.gates).map(|s| (i, s))
            })
            .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)))
            .map(|(i, _)| i);
        if let Some(t) = ego.and_then(|i| placed.get_mut(i)) {
            t.ego = true;
        }
        let (mut kept, mut egos, mut stale) = (0u8, 0u8, 0u8);
        for t in placed {
            match self.tracks.iter_mut().find(|k| k.key() == t.key()) {
                Some(k) if k.report.t_us > t.report.t_us => {
                    stale = stale.saturating_add(1);
                    continue;
                }
                Some(k) => *k = t,
                None => self.insert_track(t),
            }
            kept = kept.saturating_add(1);
            egos = egos.saturating_add(u8::from(t.ego));
        }
        if kept == 0 && stale > 0 {
            return Arrival::Stale { station_id };
        }
        Arrival::Perceived {
            station_id,
            generated_us,
            age_us: now_us.saturating_sub(generated_us),
            objects: kept,
            ego: egos,
            stale,
        }
    }

    /// Adds a new track, evicting the least recently refreshed one (ties: the smallest
    /// sender, then object id) when the table is full.
    fn insert_track(&mut self, t: Track) {
        if self.tracks.is_full() {
            let lru = self
                .tracks
                .iter()
                .enumerate()
                .min_by_key(|(_, k)| (k.refreshed_us, k.key()))
                .map(|(i, _)| i);
            if let Some(i) = lru {
                self.tracks.swap_remove(i);
                self.evicted += 1;
            }
        }
        let _ = self.tracks.push(t);
    }

    /// What the checks say against a decoded CAM, if they refuse it (a failed check also
    /// drops the station's object kept so far).
    fn refusal(&mut self, f: &CamFields, now_us: i64, generated_us: i64) -> Option<Refusal> {
        let d = self.detector.as_mut()?;
        let o = Observation::from_cam(f, &self.frame, now_us, generated_us, self.at)?;
        let why = match d.observe(&o) {
            Verdict::Trusted | Verdict::Suspected(_) => return None,
            Verdict::Failed(c) => Refusal::Failed(c),
            Verdict::Distrusted { .. } => Refusal::Distrusted,
        };
        self.stations.retain(|s| s.station_id != f.station_id);
        Some(why)
    }

    /// The objects delivered this slot: each station's newest CAM.
    pub fn objects(&self) -> impl Iterator<Item = V2xObject<f32>> + '_ {
        self.stations.iter().map(|s| s.object)
    }

    /// The CPM tracks kept (recognised ego included), with their sender and object id, in
    /// the table's order.
    pub fn cpm_tracks(&self) -> impl Iterator<Item = (u32, u16, V2xObject<f32>, bool)> + '_ {
        self.tracks
            .iter()
            .map(|t| (t.sender, t.object_id, track_object(t, t.object_id), t.ego))
    }

    /// The objects handed to the controller this slot, within `relevance_m` of `at` (the
    /// ego's centre), however old (the controller judges the age):
    ///
    /// - each CAM station's newest CAM (its id: the station id's low 16 bits), with the CPM
    ///   tracks of the same road user fused into it ([`association::same_road_user`]): its
    ///   id, class (unless unknown) and size stay the CAM's, its state (measurement time,
    ///   position, velocity) is the one of smaller position variance at the newer of their
    ///   measurement times ([`association::winner`]);
    /// - each CPM road user no CAM station is: its tracks of different senders fused the same
    ///   way, its id `0x8000 | (object id & 0x7fff)` of its first track (by sender, object
    ///   id); if a station or an earlier CPM road user has that id already, the highest id in
    ///   `0x8000..=0xffff` that is neither taken nor another road user's own;
    /// - never a track recognised as the ego.
    ///
    /// Pairs are fused greedily, the closest first (no two CAM stations, and no two tracks
    /// of one sender, in one road user). When more than [`MAX_STATIONS`] road users are
    /// within the relevance area, the nearest to `at` are kept. The list is in the order of
    /// the CAM station ids, then the CPM road users by (sender, object id), so it does not
    /// depend on which was heard first. With no CPM track it is each CAM station's object,
    /// by station id.
    pub fn objects_near(
        &self,
        at: [f64; 2],
        relevance_m: f64,
    ) -> heapless::Vec<V2xObject<f32>, MAX_STATIONS> {
        if self.tracks.is_empty() {
            return self.stations_near(at, relevance_m);
        }
        self.fused_near(at, relevance_m)
    }

    /// Each CAM station's newest object within `relevance_m` of `at`, by station id.
    fn stations_near(
        &self,
        at: [f64; 2],
        relevance_m: f64,
    ) -> heapless::Vec<V2xObject<f32>, MAX_STATIONS> {
        let mut near: heapless::Vec<Latest, MAX_STATIONS> = self
            .stations
            .iter()
            .filter(|s| within(&s.object, at, relevance_m))
            .copied()
            .collect();
        near.sort_unstable_by_key(|s| s.station_id);
        near.iter().map(|s| s.object).collect()
    }

    /// [`Receiver::objects_near`] with CPM tracks.
    fn fused_near(
        &self,
        at: [f64; 2],
        relevance_m: f64,
    ) -> heapless::Vec<V2xObject<f32>, MAX_STATIONS> {
        // Members: the CAM stations 0..n, then the tracks that are not the ego.
        let tracks: Vec<&Track> = self.tracks.iter().filter(|t| !t.ego).collect();
        let n = self.stations.len();
        let report = |m: usize| match m.checked_sub(n) {
            None => self.stations.get(m).map(|s| s.report),
            Some(j) => tracks.get(j).map(|t| t.report),
        };
        let sender = |m: usize| {
            m.checked_sub(n)
                .and_then(|j| tracks.get(j))
                .map(|t| t.sender)
        };
        let total = n + tracks.len();
        // Candidate pairs: station–track and track–track of two senders, closest first.
        let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
        for a in 0..total {
            for b in (a + 1).max(n)..total {
                if a >= n && sender(a) == sender(b) {
                    continue;
                }
                let (Some(ra), Some(rb)) = (report(a), report(b)) else {
                    continue;
                };
                if let Some(score) = association::same_road_user(&ra, &rb, &self.gates) {
                    pairs.push((score, a, b));
                }
            }
        }
        pairs.sort_by(|x, y| x.0.total_cmp(&y.0).then((x.1, x.2).cmp(&(y.1, y.2))));
        // Greedy grouping: group[m] is the group of member m (its smallest member).
        let mut group: Vec<usize> = (0..total).collect();
        for (_, a, b) in pairs {
            let (ga, gb) = (group.get(a).copied(), group.get(b).copied());
            let (Some(ga), Some(gb)) = (ga, gb) else {
                continue;
            };
            if ga == gb {
                continue;
            }
            let joined: Vec<usize> = (0..total)
                .filter(|&m| matches!(group.get(m), Some(&g) if g == ga || g == gb))
                .collect();
            let stations = joined.iter().filter(|&&m| m < n).count();
            let mut senders: Vec<u32> = joined.iter().filter_map(|&m| sender(m)).collect();
            let all = senders.len();
            senders.sort_unstable();
            senders.dedup();
            if stations > 1 || senders.len() < all {
                continue;
            }
            let (keep, gone) = (ga.min(gb), ga.max(gb));
            for g in group.iter_mut() {
                if *g == gone {
                    *g = keep;
                }
            }
        }
        // One road user per group: its key, object and distance from `at`.
        let mut users: Vec<(UserKey, V2xObject<f32>, f64)> = Vec::new();
        for g in 0..total {
            let members: Vec<usize> = (0..total).filter(|&m| group.get(m) == Some(&g)).collect();
            let Some(&first) = members.first() else {
                continue;
            };
            // The state: the first member's (the CAM station's, when there is one), replaced
            // by each other member whose position variance is smaller.
            let mut best = first;
            for &m in members.iter().skip(1) {
                if let (Some(rb), Some(rm)) = (report(best), report(m)) {
                    if association::winner(&rb, &rm) == Winner::Second {
                        best = m;
                    }
                }
            }
            let state = |m: usize| match m.checked_sub(n) {
                None => self.stations.get(m).map(|s| s.object),
                Some(j) => tracks.get(j).map(|t| track_object(t, 0)),
            };
            // The velocity: the member's whose velocity σ is smallest (a CAM's speed and
            // heading are the station's own, an RSU tracker's velocity is noisier; a tie
            // stays with the first).
            let mut best_v = best;
            for &m in &members {
                if let (Some(rb), Some(rm)) = (report(best_v), report(m)) {
                    if association::velocity_winner(&rb, &rm) == Winner::Second {
                        best_v = m;
                    }
                }
            }
            let (Some(mut object), Some(chosen), Some(moving)) =
                (state(first), state(best), state(best_v))
            else {
                continue;
            };
            object.timestamp = chosen.timestamp;
            object.position = chosen.position;
            object.velocity = moving.velocity;
            if object.class == ObjectClass::Unknown {
                object.class = members
                    .iter()
                    .filter_map(|&m| state(m))
                    .map(|o| o.class)
                    .find(|c| *c != ObjectClass::Unknown)
                    .unwrap_or(ObjectClass::Unknown);
            }
            let key = match first.checked_sub(n) {
                None => (0, self.stations.get(first).map_or(0, |s| s.station_id), 0),
                Some(j) => tracks
                    .get(j)
                    .map_or((1, 0, 0), |t| (1, t.sender, t.object_id)),
            };
            if !within(&object, at, relevance_m) {
                continue;
            }
            let d =
                (f64::from(object.position.x) - at[0]).hypot(f64::from(object.position.y) - at[1]);
            users.push((key, object, d));
        }
        users.sort_by_key(|u| u.0);
        if users.len() > MAX_STATIONS {
            users.sort_by(|a, b| a.2.total_cmp(&b.2).then(a.0.cmp(&b.0)));
            users.truncate(MAX_STATIONS);
            users.sort_by_key(|u| u.0);
        }
        // Ids: the stations' as always; each CPM road user's its natural one, or, when a
        // station or an earlier road user has that, the highest one in 0x8000..=0xffff that
        // no one has and that is no other road user's natural id (so a collision moves only
        // the road user it hits).
        let natural = |key: UserKey| CPM_ID_BASE | (key.2 & 0x7fff);
        let naturals: heapless::Vec<u16, MAX_STATIONS> = users
            .iter()
            .filter(|u| u.0 .0 == 1)
            .map(|u| natural(u.0))
            .collect();
        let mut taken: heapless::Vec<u16, MAX_STATIONS> = users
            .iter()
            .filter(|u| u.0 .0 == 0)
            .map(|u| u.1.id)
            .collect();
        let mut out = heapless::Vec::new();
        for (key, mut object, _) in users {
            if key.0 == 1 {
                let mut id = natural(key);
                if taken.contains(&id) {
                    // At most 2 × MAX_STATIONS ids are excluded: one is free among the top ones.
                    id = (CPM_ID_BASE..=u16::MAX)
                        .rev()
                        .find(|i| !taken.contains(i) && !naturals.contains(i))
                        .unwrap_or(id);
                }
                object.id = id;
                let _ = taken.push(id);
            }
            let _ = out.push(object);
        }
        out
    }

    /// CAMs and CPMs that did not decode.
    pub fn malformed(&self) -> u32 {
        self.malformed
    }

    /// CAMs of new stations dropped because the table was full.
    pub fn dropped_full(&self) -> u32 {
        self.full
    }

    /// CPM tracks evicted (the least recently refreshed) for a new one.
    pub fn evicted(&self) -> u32 {
        self.evicted
    }

    /// The generation time (SIL µs) of a CAM arriving at `now_us` with `delta` ms: the
    /// latest TimestampIts at or before now whose value mod 65 536 is `delta` (exact while
    /// CAMs are younger than 65.5 s).
    fn generation_us(&self, now_us: i64, delta: u16) -> i64 {
        let now_its = self.epoch_its_ms + now_us.div_euclid(1000);
        let back = (now_its - i64::from(delta)).rem_euclid(DELTA_MODULUS_MS);
        (now_its - back - self.epoch_its_ms) * 1000
    }

    /// The controller's object of a CAM: the reference point (the front's centre) moved half
    /// a length back along the heading to the centre the controller expects.
    fn object(&self, f: &CamFields, generated_us: i64) -> V2xObject<f32> {
        let (lat, lon) = crate::geo::from_cam_units(f.latitude, f.longitude);
        let (east, north) = self.frame.to_local(lat, lon);
        let [ux, uy] = heading::unit_vector(f.heading_value);
        let length = f32::from(f.vehicle_length_value) / 10.0;
        let half = f64::from(length) / 2.0;
        let speed = f32::from(f.speed_value) / 100.0;
        V2xObject {
            id: (f.station_id & 0xffff) as u16,
            timestamp: Instant::from_micros(generated_us),
            position: Vec2::new(
                (east - half * f64::from(ux)) as f32,
                (north - half * f64::from(uy)) as f32,
            ),
            velocity: Vec2::new(speed * ux, speed * uy),
            length,
            width: f32::from(f.vehicle_width) / 10.0,
            class: class_of(f.station_type),
            motion: crate::details::cam_motion(f),
            confidence: crate::details::cam_confidence(f),
            origin: crate::details::cam_origin(f.station_type),
        }
    }
}

/// Whether `o`'s position lies within `relevance_m` of `at`.
fn within(o: &V2xObject<f32>, at: [f64; 2], relevance_m: f64) -> bool {
    let (dx, dy) = (
        f64::from(o.position.x) - at[0],
        f64::from(o.position.y) - at[1],
    );
    dx * dx + dy * dy <= relevance_m * relevance_m
}

/// 95 % confidence values at or above this are `outOfRange` or `unavailable`: CAM
/// `SemiAxisLength` 4094 / 4095 (CDD TS 102 894-2 v1.3.1), CPM `CoordinateConfidence`
/// 4095 / 4096 (CDD 2.2.1).
const CAM_SEMI_AXIS_USABLE: u16 = 4093;
const CPM_COORDINATE_USABLE: u16 = 4094;

/// `SpeedConfidence` and `HeadingConfidence` (CDD): 1..125 a value, 126 outOfRange, 127
/// unavailable; an unavailable one is taken as the largest value (1.25 m/s, 12.5°:
/// ASSUMPTION, the value may still be valid, CDD 2.2.1's note on SpeedConfidence).
const CONFIDENCE_LARGEST: u16 = 125;
const CONFIDENCE_OUT_OF_RANGE: u16 = 126;

/// A 95 % confidence of 1..125 units (126 outOfRange: `None`; 127 unavailable: 125).
fn confidence_units(c: u16) -> Option<f64> {
    match c {
        CONFIDENCE_OUT_OF_RANGE => None,
        c if c > CONFIDENCE_LARGEST => Some(f64::from(CONFIDENCE_LARGEST)),
        c => Some(f64::from(c.max(1))),
    }
}

/// The CAM's state with its confidences: the ellipse (95 %) for the position, the speed and
/// heading confidences (95 %) for the velocity's σ (the larger of along and across).
fn cam_report(f: &CamFields, o: &V2xObject<f32>) -> Report {
    let usable = |c: u16| (1..=CAM_SEMI_AXIS_USABLE).contains(&c);
    let position_cov =
        (usable(f.semi_major_confidence) && usable(f.semi_minor_confidence)).then(|| {
            let (a, b) = (
                f64::from(f.semi_major_confidence) * 0.01,
                f64::from(f.semi_minor_confidence) * 0.01,
            );
            // Orientation unavailable (3601): the major axis every way.
            if f.semi_major_orientation > 3600 {
                cov_of_ellipse(a, a, 0.0)
            } else {
                cov_of_ellipse(a, b, f64::from(f.semi_major_orientation) * 0.1)
            }
        });
    let speed = f64::from(f.speed_value) * 0.01;
    let along = confidence_units(u16::from(f.speed_confidence)).map(|c| c * 0.01);
    let across =
        confidence_units(u16::from(f.heading_confidence)).map(|c| speed * (c * 0.1).to_radians());
    let velocity_ok = f.speed_value != cam::SPEED_UNAVAILABLE && f.heading_value <= 3600;
    let (velocity, sigma) = match (along, across) {
        (Some(a), Some(c)) if velocity_ok => (
            Some([f64::from(o.velocity.x), f64::from(o.velocity.y)]),
            a.max(c) / association::AXIS_95_SIGMAS,
        ),
        _ => (None, 0.0),
    };
    Report {
        t_us: o.timestamp.micros(),
        position: [f64::from(o.position.x), f64::from(o.position.y)],
        position_cov,
        velocity,
        velocity_sigma: sigma,
        class: o.class,
    }
}

/// `VelocityComponentValue` unavailable (CDD 2.2.1).
const VELOCITY_UNAVAILABLE: i32 = 16_383;

/// `ObjectDimensionValue` 1..254 (0.1 m); 255 outOfRange, 256 unavailable (CDD 2.2.1).
const DIMENSION_USABLE: u16 = 254;

/// The size of a perceived object without its dimensions (length, width; m), by class:
/// car 4.6 × 1.8 m and bicycle 1.8 × 0.6 m as the SIL's vehicles (`sil/config/default.toml`,
/// the Euro NCAP targets' sizes); truck 10 × 2.5 m, motorcycle 2.2 × 0.8 m, pedestrian
/// 0.5 × 0.5 m, unknown 1 × 1 m: ASSUMPTION.
pub fn default_size(class: ObjectClass) -> (f32, f32) {
    match class {
        ObjectClass::Car => (4.6, 1.8),
        ObjectClass::Truck => (10.0, 2.5),
        ObjectClass::Motorcycle => (2.2, 0.8),
        ObjectClass::Bicycle => (1.8, 0.6),
        ObjectClass::Pedestrian => (0.5, 0.5),
        ObjectClass::Unknown => (1.0, 1.0),
    }
}

/// The controller's class of a CPM object's classification (CDD 2.2.1 ObjectClass):
/// `vehicleSubClass` by TrafficParticipantType (5 passengerCar → car, 6 bus, 7 lightTruck,
/// 8 heavyTruck → truck, 3 moped, 4 motorcycle → motorcycle, 2 cyclist, 12 lightVruVehicle →
/// bicycle, 1 pedestrian), a bicyclist → bicycle, a pedestrian → pedestrian; anything else,
/// or none, unknown.
pub fn class_of_perceived(c: Option<cpm::Classification>) -> ObjectClass {
    match c.map(|c| c.class) {
        Some(cpm::ObjectClass::Vehicle(t)) => match t {
            1 => ObjectClass::Pedestrian,
            2 | 12 => ObjectClass::Bicycle,
            3 | 4 => ObjectClass::Motorcycle,
            5 => ObjectClass::Car,
            6..=8 => ObjectClass::Truck,
            _ => ObjectClass::Unknown,
        },
        Some(cpm::ObjectClass::Bicyclist(_)) => ObjectClass::Bicycle,
        Some(cpm::ObjectClass::Pedestrian(_)) => ObjectClass::Pedestrian,
        None => ObjectClass::Unknown,
    }
}

/// A perceived object as a track of `sender`, placed from the reference position `origin`
/// (scenario frame, m) and stamped from the reference time `generated_us` (SIL µs).
///
/// The CPM's x and y are east and north of the reference position in its own tangent
/// plane, taken as the scenario frame's axes: the two planes turn against each other by
/// (distance / R) · tan φ, 2·10⁻⁵ rad at 100 m from the anchor, 1 mm over 50 m.
fn perceived_track(
    sender: u32,
    o: &PerceivedObject,
    origin: (f64, f64),
    generated_us: i64,
    now_us: i64,
) -> Track {
    let class = class_of_perceived(o.classification);
    let usable = |c: u16| (1..=CPM_COORDINATE_USABLE).contains(&c);
    let position_cov = (usable(o.x_confidence) && usable(o.y_confidence)).then(|| {
        cov_of_axes(
            f64::from(o.x_confidence) * 0.01,
            f64::from(o.y_confidence) * 0.01,
        )
    });
    let velocity = o.velocity.and_then(|v| {
        let ok = v.x.abs() < VELOCITY_UNAVAILABLE && v.y.abs() < VELOCITY_UNAVAILABLE;
        let cx = confidence_units(v.x_confidence)?;
        let cy = confidence_units(v.y_confidence)?;
        ok.then(|| {
            (
                [f64::from(v.x) * 0.01, f64::from(v.y) * 0.01],
                cx.max(cy) * 0.01 / association::AXIS_95_SIGMAS,
            )
        })
    });
    let (dl, dw) = default_size(class);
    let dim = |d: Option<cpm::ValueConfidence>, default: f32| {
        d.filter(|d| (1..=DIMENSION_USABLE).contains(&d.value))
            .map_or(default, |d| f32::from(d.value) / 10.0)
    };
    Track {
        sender,
        object_id: o.object_id,
        report: Report {
            t_us: generated_us.saturating_add(i64::from(o.measurement_delta_time) * 1000),
            position: [
                origin.0 + f64::from(o.x) * 0.01,
                origin.1 + f64::from(o.y) * 0.01,
            ],
            position_cov,
            velocity: velocity.map(|v| v.0),
            velocity_sigma: velocity.map_or(0.0, |v| v.1),
            class,
        },
        length: dim(o.length, dl),
        width: dim(o.width, dw),
        motion: crate::details::cpm_motion(o),
        heading_confidence: crate::details::cpm_heading_confidence(o),
        refreshed_us: now_us,
        ego: false,
    }
}

/// The controller's object of a track, with `id`: a missing velocity is handed over as 0
/// (ASSUMPTION: a CPM object without a velocity is taken as standing, the controller has no
/// "unknown velocity"; our roadside units always send it).
fn track_object(t: &Track, id: u16) -> V2xObject<f32> {
    let v = t.report.velocity.unwrap_or([0.0, 0.0]);
    V2xObject {
        id,
        timestamp: Instant::from_micros(t.report.t_us),
        position: Vec2::new(t.report.position[0] as f32, t.report.position[1] as f32),
        velocity: Vec2::new(v[0] as f32, v[1] as f32),
        length: t.length,
        width: t.width,
        class: t.report.class,
        motion: t.motion,
        confidence: Confidence {
            heading: t.heading_confidence,
            ..crate::details::cpm_confidence(t.report.position_cov, t.report.velocity_sigma)
        },
        // ASSUMPTION: the CPMs reaching the unit are a roadside unit's (the project's only
        // CPM sender); the track does not keep its sender's station type.
        origin: crate::details::cpm_origin(StationType::RoadSideUnit),
    }
}

/// The station a refused message claims to be, for the log: its CAM's station id, a CPM's
/// header station id, or 0.
fn claimed_station(bytes: &[u8]) -> u32 {
    let payload = match parse(bytes) {
        Ok(Parsed::Signed(m)) => m.payload,
        Ok(Parsed::Unsecured(p)) => p,
        Err(_) => bytes,
    };
    if message_id(payload) == Some(cpm::MESSAGE_ID_CPM) {
        return match payload.get(2..6) {
            Some(&[a, b, c, d]) => u32::from_be_bytes([a, b, c, d]),
            _ => 0,
        };
    }
    cam::decode(payload).map_or(0, |f| f.station_id)
}

/// The controller's class of a station type (TS 102 894-2 StationType).
pub fn class_of(station_type: u8) -> ObjectClass {
    match station_type {
        2 => ObjectClass::Bicycle,
        4 => ObjectClass::Motorcycle,
        5 => ObjectClass::Car,
        6..=8 => ObjectClass::Truck,
        _ => ObjectClass::Unknown,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chain::{fill, Filled, Station};
    use crate::cpm::{CartesianPair, Classification, ValueConfidence};
    use crate::generation::Kinematics;
    use crate::gnss::Confidence;
    use crate::radio::{Event, EventKind};
    use crate::security::message::{sign, SignerChoice};
    use crate::security::pki::{time64, Pki, PkiConfig, EPOCH_2025};
    use crate::security::verify::VerifierConfig;

    const EPOCH: u64 = 725_846_400_000;

    fn frame() -> LocalFrame {
        LocalFrame::new(48.7758, 9.1829)
    }

    fn rx() -> Receiver {
        Receiver::new(frame(), EPOCH)
    }

    /// A perceived object `id` measured `delta_ms` after the reference time at (x, y) m from
    /// the reference position, moving at `v` m/s, with 95 % confidences `conf_m` (velocity
    /// 0.2 m/s), classified `class` (none if `None`).
    fn object(
        id: u16,
        delta_ms: i16,
        xy: [f64; 2],
        v: [f64; 2],
        conf_m: f64,
        class: Option<cpm::ObjectClass>,
    ) -> PerceivedObject {
        let cm = |m: f64| (m * 100.0).round() as i32;
        PerceivedObject {
            object_id: id,
            measurement_delta_time: delta_ms,
            x: cm(xy[0]),
            x_confidence: cm(conf_m) as u16,
            y: cm(xy[1]),
            y_confidence: cm(conf_m) as u16,
            velocity: Some(CartesianPair {
                x: cm(v[0]),
                x_confidence: 20,
                y: cm(v[1]),
                y_confidence: 20,
            }),
            acceleration: None,
            z_angle: None,
            length: None,
            width: None,
            object_age: None,
            perception_quality: None,
            classification: class.map(|class| Classification {
                class,
                confidence: 90,
            }),
        }
    }

    const CAR: Option<cpm::ObjectClass> = Some(cpm::ObjectClass::Vehicle(5));
    const BICYCLIST: Option<cpm::ObjectClass> = Some(cpm::ObjectClass::Bicyclist(1));

    /// The RSU at `rsu` (scenario frame, m) reports `objects` at reference time `t_ms`.
    fn cpm_of(sender: u32, rsu: [f64; 2], t_ms: i64, objects: &[PerceivedObject]) -> CpmFields {
        let (lat, lon) = frame().to_wgs84(rsu[0], rsu[1]);
        let (latitude, longitude) = crate::geo::to_cam_units(lat, lon);
        CpmFields {
            protocol_version: 2,
            message_id: cpm::MESSAGE_ID_CPM,
            station_id: sender,
            reference_time: EPOCH + t_ms as u64,
            latitude,
            longitude,
            semi_major_confidence: 50,
            semi_minor_confidence: 50,
            semi_major_orientation: 0,
            altitude_value: 800_001,
            sensors: heapless::Vec::new(),
            objects: heapless::Vec::from_slice(objects).unwrap(),
        }
    }

    /// A car's CAM generated at `t_ms`: its centre at `centre`, driving at `speed` m/s with
    /// ETSI heading `heading_deg`, its 95 % position radius `radius_m`.
    fn cam_bytes(
        station: u32,
        t_ms: i64,
        centre: [f64; 2],
        heading_deg: f64,
        speed: f64,
        radius_m: f64,
    ) -> Vec<u8> {
        let (s, c) = heading_deg.to_radians().sin_cos();
        let front = [centre[0] + 2.3 * s, centre[1] + 2.3 * c];
        let f = fill(Filled {
            station_id: station,
            generation_delta_time: ((EPOCH as i64 + t_ms) % 65_536) as u16,
            station: Station {
                station_type: cam::station_type::PASSENGER_CAR,
                length_m: 4.6,
                width_m: 1.8,
            },
            wgs84: frame().to_wgs84(front[0], front[1]),
            confidence: Confidence {
                semi_major_m: radius_m,
                semi_minor_m: radius_m,
                orientation_deg: 0.0,
                heading_deg: 1.0,
                speed_mps: 0.2,
            },
            kinematics: Kinematics {
                position: front,
                heading_deg,
                speed_mps: speed,
            },
            accel_mps2: 0.0,
            low_frequency: false,
        });
        cam::encode(&f).unwrap()
    }

    #[test]
    fn a_cpm_object_is_placed_at_its_position_and_measurement_time() {
        let mut r = rx();
        r.set_position([0.0, -80.0]);
        let o = PerceivedObject {
            length: Some(ValueConfidence {
                value: 43,
                confidence: 2,
            }),
            width: Some(ValueConfidence {
                value: 17,
                confidence: 2,
            }),
            ..object(3, -120, [23.45, -6.78], [-8.5, 0.25], 0.4, CAR)
        };
        let f = cpm_of(900, [-7.5, -7.5], 20_000, &[o]);
        let got = r.receive_cpm_fields(20_150_000, &f);
        assert_eq!(
            got,
            Arrival::Perceived {
                station_id: 900,
                generated_us: 20_000_000,
                age_us: 150_000,
                objects: 1,
                ego: 0,
                stale: 0
            }
        );
        let near = r.objects_near([0.0, -80.0], 150.0);
        assert_eq!(near.len(), 1);
        let v = near[0];
        // The RSU's position quantised to 1e-7° (≤ 0.6 cm) plus the object's offset.
        assert!((f64::from(v.position.x) - 15.95).abs() < 0.01, "{v:?}");
        assert!((f64::from(v.position.y) + 14.28).abs() < 0.01, "{v:?}");
        assert_eq!(v.timestamp.micros(), 19_880_000);
        assert_eq!((v.velocity.x, v.velocity.y), (-8.5, 0.25));
        assert_eq!((v.length, v.width, v.class), (4.3, 1.7, ObjectClass::Car));
        assert_eq!(v.id, 0x8003);
        // Out of the relevance area: not handed over.
        assert!(r.objects_near([0.0, -80.0], 50.0).is_empty());
        // Its event is a reception with its age.
        let e = Event::of_arrival(20_150_000, 0, got, &[]);
        assert_eq!(
            (e.kind, e.station_id, e.age_us),
            (EventKind::Received, 900, Some(150_000))
        );
    }

    #[test]
    fn missing_dimensions_velocity_and_class_take_their_defaults() {
        let mut r = rx();
        let bare = PerceivedObject {
            velocity: None,
            ..object(9, 0, [5.0, 5.0], [0.0, 0.0], 0.4, None)
        };
        let cyclist = object(10, 0, [8.0, 5.0], [0.0, 4.0], 0.4, BICYCLIST);
        r.receive_cpm_fields(1_000_000, &cpm_of(900, [0.0, 0.0], 1_000, &[bare, cyclist]));
        let near = r.objects_near([0.0, 0.0], 150.0);
        assert_eq!(near.len(), 2);
        assert_eq!((near[0].length, near[0].width), (1.0, 1.0));
        assert_eq!(near[0].class, ObjectClass::Unknown);
        assert_eq!((near[0].velocity.x, near[0].velocity.y), (0.0, 0.0));
        assert_eq!((near[1].length, near[1].width), (1.8, 0.6));
        assert_eq!(near[1].class, ObjectClass::Bicycle);
        assert_eq!(class_of_perceived(None), ObjectClass::Unknown);
        let vehicle = |t| {
            class_of_perceived(Some(Classification {
                class: cpm::ObjectClass::Vehicle(t),
                confidence: 50,
            }))
        };
        assert_eq!(
            [vehicle(5), vehicle(6), vehicle(4), vehicle(2), vehicle(15)],
            [
                ObjectClass::Car,
                ObjectClass::Truck,
                ObjectClass::Motorcycle,
                ObjectClass::Bicycle,
                ObjectClass::Unknown
            ]
        );
    }

    /// The ego driving north along x = 0 at `v` m/s, its centre at y = −30 + v·t, given to
    /// the unit every 10 ms up to `until_ms`.
    fn drive_ego(r: &mut Receiver, v: f64, until_ms: i64) -> impl Fn(i64) -> [f64; 2] {
        let at = move |t_ms: i64| [0.0, -30.0 + v * t_ms as f64 * 1e-3];
        for t in (0..=until_ms).step_by(10) {
            r.set_motion(t * 1000, at(t), [0.0, v]);
        }
        at
    }

    #[test]
    fn the_ego_is_dropped_and_the_crossing_cyclist_near_it_kept() {
        let mut r = rx();
        let v = 20.0 / 3.6;
        let at = drive_ego(&mut r, v, 3_000);
        let rsu = [-8.0, -8.0];
        // Measured at 2.8 s (reference 2.9 s, delta −100 ms), the CPM arrives at 3.0 s: the
        // ego 0.4 m off where it was then (not where it is now, 0.55 m further), the cyclist
        // riding west at 5 km/h, its centre 1.8 m east of the ego's.
        let ego_then = at(2_800);
        let rel = |p: [f64; 2]| [p[0] - rsu[0], p[1] - rsu[1]];
        let ego = object(
            1,
            -100,
            rel([0.3, ego_then[1] - 0.25]),
            [0.05, v - 0.1],
            0.5,
            CAR,
        );
        let cyclist = object(
            2,
            -100,
            rel([1.8, ego_then[1]]),
            [-1.39, 0.0],
            0.5,
            BICYCLIST,
        );
        let got = r.receive_cpm_fields(3_000_000, &cpm_of(900, rsu, 2_900, &[ego, cyclist]));
        assert!(
            matches!(
                got,
                Arrival::Perceived {
                    objects: 2,
                    ego: 1,
                    ..
                }
            ),
            "{got:?}"
        );
        let near = r.objects_near(at(3_000), 150.0);
        assert_eq!(near.len(), 1, "{near:?}");
        assert_eq!((near[0].id, near[0].class), (0x8002, ObjectClass::Bicycle));
        assert_eq!(r.cpm_tracks().filter(|t| t.3).count(), 1);
        // Compared with where the ego is at arrival instead, the first object lies 1.4 m
        // behind it, outside its gate: the ego test uses the measurement time.
        let (_, _, seen, _) = r.cpm_tracks().find(|t| t.3).unwrap();
        let report = Report {
            t_us: 2_800_000,
            position: [f64::from(seen.position.x), f64::from(seen.position.y)],
            position_cov: Some(cov_of_axes(0.5, 0.5)),
            velocity: Some([0.05, v - 0.1]),
            velocity_sigma: 0.1,
            class: ObjectClass::Car,
        };
        let ego_now = Ego {
            position: at(3_000),
            velocity: Some([0.0, v]),
        };
        assert!(association::ego_score(&report, &ego_now, &Gates::default()).is_none());
        assert!(association::ego_score(&report, &r.ego_at(2_800_000), &Gates::default()).is_some());
    }

    #[test]
    fn of_two_candidates_in_one_cpm_only_the_closer_is_the_ego() {
        let mut r = rx();
        // The ego stands at (0, −30); a pedestrian stands 0.9 m beside it.
        let _ = drive_ego(&mut r, 0.0, 1_000);
        let me = object(1, 0, [0.1, -30.0], [0.0, 0.0], 0.3, CAR);
        let walker = object(
            2,
            0,
            [0.9, -30.0],
            [0.0, 0.0],
            0.3,
            Some(cpm::ObjectClass::Pedestrian(1)),
        );
        let got = r.receive_cpm_fields(1_000_000, &cpm_of(900, [0.0, 0.0], 1_000, &[walker, me]));
        assert!(
            matches!(
                got,
                Arrival::Perceived {
                    objects: 2,
                    ego: 1,
                    ..
                }
            ),
            "{got:?}"
        );
        let near = r.objects_near([0.0, -30.0], 150.0);
        assert_eq!(near.len(), 1);
        assert_eq!(near[0].class, ObjectClass::Pedestrian);
    }

    #[test]
    fn without_motion_the_ego_test_uses_the_position_alone() {
        let mut r = rx();
        r.set_position([0.0, -30.0]);
        let me = object(1, 0, [0.2, -30.1], [0.0, 5.0], 0.3, CAR);
        let other = object(2, 0, [0.0, -20.0], [0.0, 5.0], 0.3, CAR);
        r.receive_cpm_fields(1_000_000, &cpm_of(900, [0.0, 0.0], 1_000, &[me, other]));
        let near = r.objects_near([0.0, -30.0], 150.0);
        assert_eq!(near.len(), 1);
        assert_eq!(near[0].id, 0x8002);
    }

    #[test]
    fn an_object_carries_what_its_cam_or_cpm_says_beyond_the_state() {
        use controller::io::{StationType, V2xMessage};
        let mut r = rx();
        r.set_position([0.0, -60.0]);
        let cam = cam_bytes(100, 1_000, [30.0, 0.0], 270.0, 10.0, 3.7);
        r.receive(1_100_000, &cam);
        let behind = object(6, 0, [60.0, 0.0], [-10.0, 0.0], 0.4, CAR);
        r.receive_cpm_fields(1_150_000, &cpm_of(900, [0.0, 0.0], 1_000, &[behind]));
        let near = r.objects_near([0.0, -60.0], 150.0);
        let (c, p) = (near[0], near[1]);
        assert_eq!((c.id, p.id), (100, 0x8006));
        // The CAM: heading west, no acceleration, the 95 % circle of 3.7 m, speed and
        // heading confidence 0.2 m/s and 1°, a passenger car's own message.
        let h = c.motion.heading.unwrap();
        assert!((h.x + 1.0).abs() < 1e-6 && h.y.abs() < 1e-6, "{h:?}");
        assert_eq!((c.motion.accel, c.motion.yaw_rate), (Some(0.0), Some(0.0)));
        let e = c.confidence.position.unwrap();
        assert!((e.semi_major - 3.7).abs() < 1e-5 && (e.semi_minor - 3.7).abs() < 1e-5);
        assert!(c.confidence.speed.is_some_and(|s| (s - 0.2).abs() < 1e-6));
        assert!((c.confidence.heading.unwrap() - 1f32.to_radians()).abs() < 1e-6);
        assert_eq!(
            (c.origin.message, c.origin.sender),
            (V2xMessage::Cam, StationType::PassengerCar)
        );
        // The CPM object: its confidences from the track, no acceleration (none stated), a
        // roadside unit's message.
        assert_eq!(p.motion.accel, None);
        assert!(p.confidence.position.is_some_and(|e| e.semi_major > 0.0));
        assert_eq!(
            (p.origin.message, p.origin.sender),
            (V2xMessage::Cpm, StationType::RoadSideUnit)
        );
    }

    #[test]
    fn a_cam_and_a_cpm_of_one_car_are_one_object_with_the_more_precise_state() {
        let mut r = rx();
        r.set_position([0.0, -60.0]);
        // The opponent drives west along y = 0 at 10 m/s; its CAM of 1.0 s (urban GNSS, 95 %
        // radius 3.7 m) places it 1.2 m off, the RSU's measurement of 0.9 s (σ 0.2 m) 0.1 m.
        let truth = |t_ms: i64| [40.0 - 10.0 * t_ms as f64 * 1e-3, 0.0];
        let t = truth(1_000);
        let cam = cam_bytes(100, 1_000, [t[0] + 1.2, 0.0], 270.0, 10.0, 3.7);
        assert!(matches!(r.receive(1_100_000, &cam), Arrival::Kept { .. }));
        let alone = r.objects_near([0.0, -60.0], 150.0);
        assert_eq!(alone.len(), 1);
        let p = truth(900);
        let o = object(5, -50, [p[0] - 0.1, 0.05], [-10.0, 0.0], 0.4, CAR);
        r.receive_cpm_fields(1_150_000, &cpm_of(900, [0.0, 0.0], 950, &[o]));
        let near = r.objects_near([0.0, -60.0], 150.0);
        assert_eq!(near.len(), 1, "{near:?}");
        let v = near[0];
        // The CAM station's id, class and size, the CPM's state (σ 0.2 m, 0.1 s older, against
        // σ 1.5 m).
        assert_eq!(
            (v.id, v.class, v.length, v.width),
            (100, ObjectClass::Car, 4.6, 1.8)
        );
        assert_eq!(v.timestamp.micros(), 900_000);
        assert!(
            (f64::from(v.position.x) - (p[0] - 0.1)).abs() < 0.01,
            "{v:?}"
        );
        // A precise CAM (95 % radius 0.3 m, σ 0.12 m) wins against the older CPM.
        let mut precise = rx();
        let cam = cam_bytes(100, 1_000, [t[0] + 0.05, 0.0], 270.0, 10.0, 0.3);
        precise.receive(1_100_000, &cam);
        let cam_alone = precise.objects_near([0.0, -60.0], 150.0);
        precise.receive_cpm_fields(1_150_000, &cpm_of(900, [0.0, 0.0], 950, &[o]));
        let near = precise.objects_near([0.0, -60.0], 150.0);
        assert_eq!(near, cam_alone);
        assert_eq!(near[0].timestamp.micros(), 1_000_000);
        assert_eq!(precise.cpm_tracks().count(), 1, "fused, not forgotten");
    }

    #[test]
    fn two_road_users_stay_two_objects() {
        let mut r = rx();
        r.set_position([0.0, -60.0]);
        // The CAM car drives west at (30, 0); the RSU sees it and a second car 8 m behind it
        // that sends no CAM.
        let cam = cam_bytes(100, 1_000, [30.0, 0.0], 270.0, 10.0, 3.7);
        r.receive(1_100_000, &cam);
        let seen = object(5, 0, [30.2, 0.0], [-10.0, 0.0], 0.4, CAR);
        let behind = object(6, 0, [38.0, 0.0], [-10.0, 0.0], 0.4, CAR);
        r.receive_cpm_fields(1_150_000, &cpm_of(900, [0.0, 0.0], 1_000, &[seen, behind]));
        let near = r.objects_near([0.0, -60.0], 150.0);
        let ids: Vec<u16> = near.iter().map(|o| o.id).collect();
        assert_eq!(ids, [100, 0x8006]);
        assert!((near[1].position.x - 38.0).abs() < 0.01);
    }

    #[test]
    fn two_senders_of_one_road_user_give_one_object_and_one_sender_never_fuses_with_itself() {
        let mut r = rx();
        let a = object(5, 0, [30.0, 0.0], [-10.0, 0.0], 0.4, CAR);
        let b = object(77, 0, [30.3, 0.1], [-10.0, 0.0], 0.6, CAR);
        r.receive_cpm_fields(1_100_000, &cpm_of(900, [0.0, 0.0], 1_000, &[a]));
        r.receive_cpm_fields(1_100_000, &cpm_of(901, [0.0, 0.0], 1_000, &[b]));
        let near = r.objects_near([0.0, 0.0], 150.0);
        assert_eq!(near.len(), 1, "{near:?}");
        // The first track's id (sender 900), the smaller variance's state (900's σ 0.2 m).
        assert_eq!(near[0].id, 0x8005);
        assert!((near[0].position.x - 30.0).abs() < 0.01);
        // Two objects of one sender at the same place are two road users (the sensor said so).
        let mut one = rx();
        one.receive_cpm_fields(
            1_100_000,
            &cpm_of(
                900,
                [0.0, 0.0],
                1_000,
                &[a, object(6, 0, [30.3, 0.1], [-10.0, 0.0], 0.6, CAR)],
            ),
        );
        assert_eq!(one.objects_near([0.0, 0.0], 150.0).len(), 2);
    }

    #[test]
    fn a_stale_measurement_does_not_replace_its_track() {
        let mut r = rx();
        let new = object(5, 0, [30.0, 0.0], [-10.0, 0.0], 0.4, CAR);
        let old = object(5, -200, [32.0, 0.0], [-10.0, 0.0], 0.4, CAR);
        r.receive_cpm_fields(1_100_000, &cpm_of(900, [0.0, 0.0], 1_000, &[new]));
        // The same object measured earlier, arriving later: stale.
        let got = r.receive_cpm_fields(1_200_000, &cpm_of(900, [0.0, 0.0], 1_000, &[old]));
        assert_eq!(got, Arrival::Stale { station_id: 900 });
        let near = r.objects_near([0.0, 0.0], 150.0);
        assert_eq!(near[0].timestamp.micros(), 1_000_000);
        // With a fresh one beside it: perceived, one stale.
        let other = object(6, 0, [10.0, 0.0], [-10.0, 0.0], 0.4, CAR);
        let got = r.receive_cpm_fields(1_200_000, &cpm_of(900, [0.0, 0.0], 1_000, &[old, other]));
        assert!(
            matches!(
                got,
                Arrival::Perceived {
                    objects: 1,
                    stale: 1,
                    ..
                }
            ),
            "{got:?}"
        );
        assert_eq!(
            Event::of_arrival(0, 0, Arrival::Stale { station_id: 900 }, &[]).kind,
            EventKind::Stale
        );
    }

    #[test]
    fn a_full_table_evicts_the_least_recently_refreshed_track() {
        let mut r = rx();
        // 32 tracks, object k refreshed at k ms.
        for k in 0..MAX_CPM_TRACKS as u16 {
            let o = object(k, 0, [f64::from(k) * 3.0, 50.0], [0.0, 0.0], 0.4, CAR);
            r.receive_cpm_fields(i64::from(k) * 1000, &cpm_of(900, [0.0, 0.0], 0, &[o]));
        }
        assert_eq!((r.cpm_tracks().count(), r.evicted()), (MAX_CPM_TRACKS, 0));
        // Refresh object 0: object 1 is now the least recently refreshed.
        let o0 = object(0, 0, [0.0, 50.0], [0.0, 0.0], 0.4, CAR);
        r.receive_cpm_fields(100_000, &cpm_of(900, [0.0, 0.0], 100, &[o0]));
        let o = object(500, 0, [0.0, 90.0], [0.0, 0.0], 0.4, CAR);
        r.receive_cpm_fields(101_000, &cpm_of(900, [0.0, 0.0], 100, &[o]));
        assert_eq!((r.cpm_tracks().count(), r.evicted()), (MAX_CPM_TRACKS, 1));
        let ids: Vec<u16> = r.cpm_tracks().map(|t| t.1).collect();
        assert!(
            ids.contains(&0) && ids.contains(&500) && !ids.contains(&1),
            "{ids:?}"
        );
    }

    #[test]
    fn more_road_users_than_the_list_holds_are_kept_nearest_first_with_unique_ids() {
        let mut r = rx();
        r.set_position([0.0, 0.0]);
        // A CAM station whose low 16 bits are 0x8003: the CPM object 3 moves to 0x8004.
        let cam = cam_bytes(0x0001_8003, 1_000, [0.0, 100.0], 90.0, 5.0, 3.7);
        r.receive(1_100_000, &cam);
        // Ten perceived objects at 10, 20, … m, moving south (not the CAM car); objects 3 and
        // 4 of two senders far apart.
        let objects: Vec<PerceivedObject> = (1..=10)
            .map(|k| {
                object(
                    k,
                    0,
                    [0.0, f64::from(k) * 10.0 - 5.0],
                    [0.0, -3.0],
                    0.4,
                    CAR,
                )
            })
            .collect();
        r.receive_cpm_fields(1_100_000, &cpm_of(900, [0.0, 0.0], 1_000, &objects));
        let near = r.objects_near([0.0, 0.0], 150.0);
        assert_eq!(near.len(), MAX_STATIONS);
        let ids: Vec<u16> = near.iter().map(|o| o.id).collect();
        // The 8 nearest: objects 1..8 (5 … 75 m); the CAM car at 100 m and objects 9, 10 out.
        assert_eq!(
            ids,
            [0x8001, 0x8002, 0x8003, 0x8004, 0x8005, 0x8006, 0x8007, 0x8008]
        );
        // Within 60 m: objects 1..6 and nothing else.
        let mut r2 = r.clone();
        r2.receive(
            1_100_000,
            &cam_bytes(0x0001_8003, 1_050, [0.0, 20.0], 90.0, 5.0, 3.7),
        );
        let ids: Vec<u16> = r2
            .objects_near([0.0, 0.0], 60.0)
            .iter()
            .map(|o| o.id)
            .collect();
        // The station first with its id; object 3 moves to the highest free id, the others
        // keep theirs.
        assert_eq!(
            ids,
            [0x8003, 0x8001, 0x8002, 0xffff, 0x8004, 0x8005, 0x8006]
        );
    }

    #[test]
    fn with_no_cpm_the_list_is_the_stations_by_station_id() {
        let mut r = rx();
        for (station, x) in [(300, 10.0), (100, 20.0), (200, 30.0)] {
            r.receive(
                1_100_000,
                &cam_bytes(station, 1_000, [x, 0.0], 270.0, 10.0, 3.7),
            );
        }
        let near = r.objects_near([0.0, 0.0], 150.0);
        let ids: Vec<u16> = near.iter().map(|o| o.id).collect();
        assert_eq!(ids, [100, 200, 300]);
        let mut order: Vec<V2xObject<f32>> = r.objects().collect();
        order.sort_by_key(|o| o.id);
        assert_eq!(near.as_slice(), order.as_slice());
    }

    fn verifying() -> (Pki, Receiver) {
        let pki = Pki::new(1, PkiConfig::default());
        let v = Verifier::new(pki.trust_store().unwrap(), VerifierConfig::default());
        let epoch_its_ms = u64::from(EPOCH_2025) * 1000;
        let r = Receiver::new(frame(), epoch_its_ms).verifying(v, time64(EPOCH_2025, 0));
        (pki, r)
    }

    /// The first octets of a CPM of station 900 (header only: the verifier refuses before
    /// decoding).
    const CPM_HEADER: [u8; 8] = [2, 14, 0, 0, 3, 132, 0, 0];

    #[test]
    fn a_cam_under_the_cp_psid_and_a_cpm_under_the_ca_psid_are_refused() {
        let (pki, mut r) = verifying();
        let now = time64(EPOCH_2025, 50_000);
        let at = pki.ticket(42, 0);
        let cam = cam::encode(&CamFields::unavailable(42, 5)).unwrap();
        let c = SignerChoice::Certificate;
        let wrong = sign(&at, &cam, PSID_CP, now, c).unwrap();
        assert_eq!(
            r.receive(50_000, &wrong.bytes),
            Arrival::Refused {
                station_id: 42,
                why: Refusal::Security(Drop::PsidMismatch)
            }
        );
        let right = sign(&at, &cam, PSID_CA, now, c).unwrap();
        assert!(matches!(
            r.receive(50_000, &right.bytes),
            Arrival::Kept { station_id: 42, .. }
        ));
        let cpm = sign(&pki.ticket(900, 0), &CPM_HEADER, PSID_CA, now, c).unwrap();
        assert_eq!(
            r.receive(50_000, &cpm.bytes),
            Arrival::Refused {
                station_id: 900,
                why: Refusal::Security(Drop::PsidMismatch)
            }
        );
        let counters = r.verifier().unwrap().counters();
        assert_eq!(counters.dropped(Drop::PsidMismatch), 2);
        assert_eq!(
            Refusal::Security(Drop::PsidMismatch).name(),
            "psid_mismatch"
        );
    }

    #[test]
    fn a_cpm_signed_by_a_ticket_without_the_cp_psid_is_refused() {
        let (pki, mut r) = verifying();
        let now = time64(EPOCH_2025, 50_000);
        let ca_only = pki.ticket_without_cp(900);
        let cpm = sign(
            &ca_only,
            &CPM_HEADER,
            PSID_CP,
            now,
            SignerChoice::Certificate,
        )
        .unwrap();
        assert_eq!(
            r.receive(50_000, &cpm.bytes),
            Arrival::Refused {
                station_id: 900,
                why: Refusal::Security(Drop::ChainPsid)
            }
        );
        // Its CAMs pass.
        let cam = cam::encode(&CamFields::unavailable(900, 15)).unwrap();
        let ok = sign(&ca_only, &cam, PSID_CA, now + 1, SignerChoice::Certificate).unwrap();
        assert!(matches!(r.receive(50_000, &ok.bytes), Arrival::Kept { .. }));
    }

    #[test]
    fn other_messages_are_malformed_and_a_distrusted_sender_refused() {
        let mut r = rx();
        // A DENM (message id 1) and an empty payload.
        assert_eq!(r.receive(0, &[2, 1, 0, 0, 0, 1]), Arrival::Malformed);
        assert_eq!(r.receive(0, &[]), Arrival::Malformed);
        assert_eq!(r.malformed(), 2);
        assert_eq!(psid_of_payload(&[2, 2]), Some(PSID_CA));
        assert_eq!(psid_of_payload(&CPM_HEADER), Some(PSID_CP));
        assert_eq!(psid_of_payload(&[2, 1]), None);
        let mut checked =
            rx().checking(Detector::new(crate::misbehaviour::ChecksConfig::default()).unwrap());
        let o = object(5, 0, [30.0, 0.0], [-10.0, 0.0], 0.4, CAR);
        checked.receive_cpm_fields(1_000_000, &cpm_of(900, [0.0, 0.0], 1_000, &[o]));
        assert_eq!(checked.cpm_tracks().count(), 1);
        checked.distrust(900, 1_000_000, Check::SensorMismatch);
        assert_eq!(checked.cpm_tracks().count(), 0);
        assert_eq!(
            checked.receive_cpm_fields(1_100_000, &cpm_of(900, [0.0, 0.0], 1_100, &[o])),
            Arrival::Refused {
                station_id: 900,
                why: Refusal::Distrusted
            }
        );
    }

    #[test]
    fn the_ego_state_is_interpolated_between_and_extrapolated_beyond_its_history() {
        let mut r = rx();
        assert_eq!(r.ego_at(0).velocity, None);
        r.set_motion(0, [0.0, 0.0], [0.0, 10.0]);
        r.set_motion(10_000, [0.0, 0.1], [0.0, 8.0]);
        let mid = r.ego_at(5_000);
        assert!((mid.position[1] - 0.05).abs() < 1e-12 && mid.velocity == Some([0.0, 9.0]));
        let after = r.ego_at(110_000);
        assert!((after.position[1] - 0.9).abs() < 1e-12);
        let before = r.ego_at(-100_000);
        assert!((before.position[1] + 1.0).abs() < 1e-12);
        // A later case starting at 0 again starts afresh.
        r.set_motion(0, [5.0, 5.0], [0.0, 0.0]);
        assert_eq!(r.ego_at(10_000).position, [5.0, 5.0]);
        // The memory is bounded.
        for k in 0..200 {
            r.set_motion(k * 10_000, [0.0, 0.0], [0.0, 0.0]);
        }
        assert_eq!(r.ego.len(), EGO_HISTORY);
    }

    #[test]
    fn generation_time_is_recovered_from_the_delta_across_its_wrap() {
        let r = rx();
        for gen_ms in [0_i64, 1, 4_000, 65_535, 65_536, 70_000, 131_071] {
            let delta = ((725_846_400_000 + gen_ms) % 65_536) as u16;
            for age_ms in [0_i64, 10, 999, 5_000, 65_535] {
                let now = (gen_ms + age_ms) * 1000 + 7;
                assert_eq!(
                    r.generation_us(now, delta),
                    gen_ms * 1000,
                    "{gen_ms} {age_ms}"
                );
            }
        }
    }

    #[test]
    fn station_types_map_to_classes() {
        assert_eq!(class_of(5), ObjectClass::Car);
        assert_eq!(class_of(2), ObjectClass::Bicycle);
        assert_eq!(class_of(0), ObjectClass::Unknown);
    }
}
