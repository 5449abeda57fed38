//! The roadside unit (RSU): a sensor at the crossing that sees road users whether they send
//! or not, and the collective perception service that tells the ego what it saw (ETSI
//! TS 103 324 v2.1.1 CPMs), over its own radio.
//!
//! world → (the SIL: targets with line of sight from the RSU's sensor) → `sensor` (field of
//! view, detection probability over range, errors, latency, false detections) → `service`
//! (which objects a CPM includes, when it is sent; object ids) → [`crate::cpm`] (UPER) →
//! the channel → the on-board unit ([`crate::receiver`]).

//!
//! Where each default comes from is said at its `Default`; "assumption" marks a value no
//! source gave. The sources: the DAIR-V2X dataset's roadside LiDAR (Yu et al., CVPR 2022,
//! the dataset's published sensor specification: 10 Hz, 100° horizontal field of view,
//! 280 m maximum range), the Mcity field evaluation of roadside perception systems (Zhang
//! et al., "Evaluating Roadside Perception for Autonomous Vehicles: Insights from Field
//! Testing", arXiv:2401.12392, 2024: LiDAR-based systems localise clearly better than
//! camera-based ones, which miss a 1.5 m position threshold more often and have a higher
//! latency), ETSI TS 103 324 v2.1.1 (the CPM and its generation rules), ETSI TS 102 894-2
//! (CDD, the confidences' definitions) and Artery's `CpService` (riebl/artery). Figures of
//! the papers were taken from their abstracts and the dataset's specification; their
//! tables were not at hand, so every σ and probability below is an assumption of that
//! order, not a quoted value.

pub mod sensor;
pub mod service;

use crate::channel::{Channel, ChannelConfig};
use crate::cpm::{
    self, CartesianPair, Classification, CpmFields, ObjectClass, PerceivedObject,
    SensorInformation, ValueConfidence,
};
use crate::credentials::{OnAir, Security, StationSigner};
use crate::geo::LocalFrame;
use crate::radio::{Event, EventKind, Link, Radio};
use crate::receiver::{Arrival, Receiver};
use crate::rng::{stream, Stream};
use crate::security::cert::PSID_CP;
use rand::RngExt as _;
use sensor::{Perceived, Sensor, SensorCounters};
use serde::{Deserialize, Serialize};
use service::{Selection, Service, ServiceCounters};

/// The RSU of a profile (`[chain.rsu]`); off unless the profile says so.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RsuConfig {
    /// Whether the scenario has an RSU.
    pub enabled: bool,
    /// Its station id (ITS PDU header).
    pub station_id: u32,
    /// Where it stands (the SIL resolves the placement against the scenario).
    pub placement: Placement,
    /// Its antenna's height above the road (m), for the radio link.
    pub antenna_height_m: f64,
    /// Its sensor.
    pub sensor: SensorConfig,
    /// Its CPM generation.
    pub service: ServiceConfig,
}

/// Where an RSU stands.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Placement {
    /// At the obstructed corner of the crossing, set back so that it sees both approaches
    /// (the SIL computes where).
    #[default]
    ObstructedCorner,
    /// At a point of the scenario's frame, its sensor facing `facing_deg` (counter-clockwise
    /// from east).
    At {
        /// East (m).
        x_m: f64,
        /// North (m).
        y_m: f64,
        /// The sensor's axis (°, counter-clockwise from east).
        facing_deg: f64,
    },
}

/// The RSU sensor's kind (CDD SensorType).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SensorKind {
    /// Camera (monovideo, 3).
    #[default]
    Camera,
    /// LiDAR (2).
    Lidar,
    /// Radar (1).
    Radar,
}

/// The RSU sensor's model (each default cited in the code).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorConfig {
    /// Its kind.
    pub kind: SensorKind,
    /// Range (m).
    pub range_m: f64,
    /// Full horizontal opening (°), centred on the axis.
    pub opening_deg: f64,
    /// Update period (ms).
    pub update_ms: i64,
    /// Detection probability per update at zero range …
    pub detection_p: f64,
    /// … falling linearly to this factor of it at full range.
    pub detection_p_at_range: f64,
    /// Position error σ per axis at zero range (m) …
    pub sigma_m: f64,
    /// … growing by this much per metre of range (m/m).
    pub sigma_per_m: f64,
    /// Velocity error σ per axis (m/s).
    pub velocity_sigma_mps: f64,
    /// Heading error σ (°).
    pub heading_sigma_deg: f64,
    /// Processing latency from measurement to the service (ms).
    pub latency_ms: f64,
    /// Correlation time of a track's errors (ms): each error of a track is a first-order
    /// Gauss–Markov process of this time constant (stationary σ as configured), as a
    /// tracker's smoothed output is; 0: independent errors in every update.
    pub error_correlation_ms: f64,
    /// Ghost objects (false detections that move like road users) per hour.
    pub ghosts_per_hour: f64,
    /// Probability per update that a parked car in view is reported as a moving object
    /// (clutter).
    pub clutter_p: f64,
}

/// The collective perception service (TS 103 324 v2.1.1 §6.1, as Artery's `CpService`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ServiceConfig {
    /// How often generation is checked (ms).
    pub check_ms: i64,
    /// Shortest interval between CPMs (ms).
    pub min_interval_ms: i64,
    /// Longest interval between CPMs (ms).
    pub max_interval_ms: i64,
    /// An object is included when it moved more than this since its last inclusion (m) …
    pub position_delta_m: f64,
    /// … or changed speed by more than this (m/s) …
    pub speed_delta_mps: f64,
    /// … or heading by at least this (°) …
    pub heading_delta_deg: f64,
    /// … or was last included this long ago (ms).
    pub object_max_interval_ms: i64,
    /// The sensor information container is sent at least this often (ms).
    pub sensor_info_interval_ms: i64,
    /// A released object id is not reused for this long (ms).
    pub id_hold_off_ms: i64,
    /// Redundancy mitigation: objects that send their own CAMs are left out.
    pub omit_cam_senders: bool,
}

/// What a case's RSU shares with the rest of its case's chain (a profile's
/// `ChainConfig::rsu_setting`): the channel model its CPMs go over, the scenario's frame on
/// the earth and the ITS time of the SIL's time 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Setting {
    /// Delivery and latency of its CPMs: the chain's channel (its own draws).
    pub channel: ChannelConfig,
    /// The scenario's local frame (the chain's anchor).
    pub frame: LocalFrame,
    /// TimestampIts (ms since 2004-01-01 UTC) of the SIL's time 0: its CPMs' reference time
    /// is this plus the slot time.
    pub epoch_its_ms: u64,
}

/// Why an RSU's configuration was refused: the value outside its range, as the profile
/// names it (`chain.rsu.…`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RsuConfigError(pub &'static str);

impl std::fmt::Display for RsuConfigError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.0)
    }
}

impl std::error::Error for RsuConfigError {}

/// One road user as the world has it, given to the RSU each slot by the SIL.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Target {
    /// The world's identity of it (stable over the case).
    pub key: u32,
    /// TrafficParticipantType (5 passenger car, 2 cyclist).
    pub participant_type: u8,
    /// Centre of its bounding box (east, north; m).
    pub center: [f64; 2],
    /// Heading (°, counter-clockwise from east).
    pub heading_deg: f64,
    /// Speed (m/s).
    pub speed_mps: f64,
    /// Longitudinal acceleration (m/s²).
    pub accel_mps2: f64,
    /// Length and width (m).
    pub length_m: f64,
    /// Width (m).
    pub width_m: f64,
    /// Whether the RSU's sensor has a line of sight to it (the SIL's occlusion geometry).
    pub visible: bool,
    /// A parked car (a clutter candidate, never a moving object).
    pub parked: bool,
    /// Its station id, when it sends CAMs (redundancy mitigation).
    pub cam_station: Option<u32>,
}

/// The RSU's own position as surveyed: σ per axis (m) of its reference position. An
/// **assumption** (an RSU's position is measured once at installation, to centimetres).
pub const SURVEY_SIGMA_M: f64 = 0.02;

/// σ of the reported object dimensions (m): an **assumption** (roadside LiDAR boxes are
/// good to about a decimetre).
pub const DIMENSION_SIGMA_M: f64 = 0.15;

/// The classification confidence the RSU states (%, ConfidenceLevel): an **assumption**.
pub const CLASS_CONFIDENCE: u8 = 90;

/// 95 % of a normal distribution lies within this many σ of its mean: the one-dimensional
/// confidences of the CDD (TS 102 894-2 v2.2.1: each component's confidence "at 95 %").
pub const K95_1D: f64 = 1.96;

/// 95 % of a circular two-dimensional normal distribution lies within this many σ (√χ²₂(0.95)
/// = 2.4477): the position confidence ellipse of the reference position.
pub const K95_2D: f64 = 2.4477;

/// Counters of one case's RSU: what its radio did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RsuCounters {
    /// CPMs handed to the radio.
    pub sent: u32,
    /// CPMs the channel lost.
    pub lost: u32,
    /// CPMs that arrived and the unit kept.
    pub received: u32,
    /// CPMs that arrived after a newer one.
    pub stale: u32,
    /// CPMs the unit could not decode (or had no room for).
    pub malformed: u32,
    /// CPMs the unit's defences refused.
    pub refused: u32,
    /// CPMs the codec or the security layer refused to make (never for our values).
    pub unencodable: u32,
}

/// One case's RSU: sensor, service and radio.
#[derive(Clone, Debug)]
pub struct Roadside {
    station_id: u32,
    at: [f64; 2],
    facing_deg: f64,
    epoch_its_ms: u64,
    frame: LocalFrame,
    sensor: Sensor,
    service: Service,
    radio: Radio,
    security: Option<(Security, StationSigner)>,
    counters: RsuCounters,
    log: Option<Vec<Event>>,
}

impl Roadside {
    /// The RSU of a case at `at` (scenario frame, m) with its sensor facing `facing_deg`;
    /// its draws from `seed`; its channel, frame and epoch those of `setting` (its chain's).
    ///
    /// ```
    /// use v2x::channel::ChannelConfig;
    /// use v2x::geo::LocalFrame;
    /// use v2x::roadside::{Roadside, RsuConfig, Setting};
    /// let setting = Setting {
    ///     channel: ChannelConfig::default(),
    ///     frame: LocalFrame::new(48.7758, 9.1829),
    ///     epoch_its_ms: 725_846_400_000,
    /// };
    /// let rsu = RsuConfig { enabled: true, ..RsuConfig::default() };
    /// let r = Roadside::new(&setting, &rsu, [-8.0, -8.0], 45.0, 3);
    /// assert_eq!(r.station_id(), 900);
    /// assert_eq!(r.counters().sent, 0);
    /// ```
    pub fn new(
        setting: &Setting,
        rsu: &RsuConfig,
        at: [f64; 2],
        facing_deg: f64,
        seed: u64,
    ) -> Roadside {
        let mut phase = stream(seed, Stream::RsuPhase);
        let mut first = |period_ms: i64| 10 * phase.random_range(0..(period_ms / 10).max(1));
        let first_update_ms = first(rsu.sensor.update_ms);
        let first_check_ms = first(rsu.service.check_ms);
        Roadside {
            station_id: rsu.station_id,
            at,
            facing_deg,
            epoch_its_ms: setting.epoch_its_ms,
            frame: setting.frame,
            sensor: Sensor::new(&rsu.sensor, at, facing_deg, seed, first_update_ms),
            service: Service::new(&rsu.service, first_check_ms, stream(seed, Stream::RsuIds)),
            radio: Radio::new(Channel::new(
                &setting.channel,
                stream(seed, Stream::RsuChannel),
            )),
            security: None,
            counters: RsuCounters::default(),
            log: None,
        }
    }

    /// The same RSU, signing its CPMs (PSID 639, its own certificate) when `security` signs.
    pub fn securing(mut self, security: &Security) -> Roadside {
        if security.signs() {
            self.security = Some((security.clone(), security.station(self.station_id)));
        }
        self
    }

    /// The same RSU, keeping every CPM event (for `sil run --cpm-log`).
    pub fn logging(mut self) -> Roadside {
        self.log = Some(Vec::new());
        self
    }

    /// Its station id.
    pub fn station_id(&self) -> u32 {
        self.station_id
    }

    /// Where it stands (m) and its sensor's axis (°, counter-clockwise from east).
    pub fn pose(&self) -> ([f64; 2], f64) {
        (self.at, self.facing_deg)
    }

    /// Its radio's counters.
    pub fn counters(&self) -> RsuCounters {
        self.counters
    }

    /// Its sensor's counters.
    pub fn sensor_counters(&self) -> SensorCounters {
        self.sensor.counters()
    }

    /// Its service's counters.
    pub fn service_counters(&self) -> ServiceCounters {
        self.service.counters()
    }

    /// Slot `now_us`: the sensor measures `targets`, the service may send a CPM over the
    /// link `link()` (asked only then), and its CPMs due by now reach the unit `rx`.
    pub fn slot(
        &mut self,
        now_us: i64,
        targets: &[Target],
        link: impl FnOnce() -> Link,
        rx: &mut Receiver,
    ) {
        if let Some(fields) = self.generate(now_us, targets) {
            self.send(now_us, fields, link);
        }
        self.arrive(now_us, rx);
    }

    /// The events so far (empty unless logging).
    pub fn events(&self) -> &[Event] {
        self.log.as_deref().unwrap_or(&[])
    }

    /// The CPM events since the last call (empty unless logging).
    pub fn take_events(&mut self) -> Vec<Event> {
        self.log.as_mut().map(std::mem::take).unwrap_or_default()
    }

    /// Sensor and service at `now_us`: the CPM to send now, if one is due (before encoding).
    pub(crate) fn generate(&mut self, now_us: i64, targets: &[Target]) -> Option<CpmFields> {
        for frame in self.sensor.slot(now_us, targets) {
            self.service.update(&frame, now_us);
        }
        let selection = self.service.poll(now_us)?;
        Some(self.fields(now_us, &selection))
    }

    fn send(&mut self, now_us: i64, fields: CpmFields, link: impl FnOnce() -> Link) {
        let Ok(bytes) = cpm::encode(&fields) else {
            // Our values are clamped into the standard's ranges: not reached.
            self.counters.unencodable += 1;
            return;
        };
        let (message, extra_us) = match self.security.as_mut() {
            Some((sec, signer)) => match sec.secure_for(signer, &bytes, PSID_CP, now_us) {
                Ok(m) => (m, sec.latency_us()),
                Err(_) => {
                    // A CPM of at most 16 objects is far below the layer's 2 048 octets.
                    self.counters.unencodable += 1;
                    return;
                }
            },
            None => (OnAir::bare(bytes.clone()), 0),
        };
        self.counters.sent += 1;
        let l = link();
        self.note(
            now_us,
            EventKind::Sent,
            None,
            &bytes,
            Some(fields),
            &message,
        );
        if let Err(message) = self.radio.transmit(now_us, message, l, extra_us) {
            self.counters.lost += 1;
            self.note(now_us, EventKind::Lost, None, &bytes, None, &message);
        }
    }

    /// Delivers the CPMs due by `now_us`, oldest arrival first.
    fn arrive(&mut self, now_us: i64, rx: &mut Receiver) {
        for message in self.radio.arrived(now_us) {
            let arrival = rx.receive_on_air(now_us, &message.bytes, message.attestation());
            let uper = message.payload().to_vec();
            match arrival {
                Arrival::Kept { age_us, .. } | Arrival::Perceived { age_us, .. } => {
                    self.counters.received += 1;
                    let kind = EventKind::Received;
                    self.note(now_us, kind, Some(age_us), &uper, None, &message);
                }
                Arrival::Stale { .. } => self.counters.stale += 1,
                Arrival::Refused { .. } => {
                    self.counters.refused += 1;
                    if let Some(log) = self.log.as_mut() {
                        let mut e = Event::of_arrival(now_us, self.station_id, arrival, &uper);
                        e.secured = message.secured.clone();
                        log.push(e);
                    }
                }
                Arrival::Malformed | Arrival::Full => {
                    self.counters.malformed += 1;
                    self.note(now_us, EventKind::Malformed, None, &uper, None, &message);
                }
            }
        }
    }

    fn note(
        &mut self,
        t_us: i64,
        kind: EventKind,
        age_us: Option<i64>,
        bytes: &[u8],
        cpm: Option<CpmFields>,
        message: &OnAir,
    ) {
        if let Some(log) = self.log.as_mut() {
            log.push(Event {
                t_us,
                station_id: self.station_id,
                kind,
                age_us,
                bytes: bytes.to_vec(),
                why: None,
                secured: message.secured.clone(),
                fields: None,
                cpm: cpm.map(Box::new),
            });
        }
    }

    /// The CPM of `selection` generated at `now_us`.
    fn fields(&self, now_us: i64, selection: &Selection) -> CpmFields {
        let now_ms = now_us.div_euclid(1000);
        let (lat, lon) = self.frame.to_wgs84(self.at[0], self.at[1]);
        let (latitude, longitude) = crate::geo::to_cam_units(lat, lon);
        let survey = units(K95_2D * SURVEY_SIGMA_M, 0.01, 1, 4094) as u16;
        let cfg = self.sensor.config();
        let mut sensors = heapless::Vec::new();
        if selection.sensor_info {
            let angle = |deg: f64| (units(deg.rem_euclid(360.0), 0.1, 0, 3600) % 3600) as u16;
            let half = cfg.opening_deg / 2.0;
            let _ = sensors.push(SensorInformation {
                sensor_id: 1,
                sensor_type: cfg.kind.sensor_type(),
                range: units(cfg.range_m, 0.1, 0, 4095) as u16,
                opening_start: angle(self.facing_deg - half),
                opening_end: angle(self.facing_deg + half),
                shadowing_applies: true,
            });
        }
        let mut objects = heapless::Vec::new();
        for s in &selection.objects {
            let o = self.object(now_us, s.object_id, &s.perceived);
            if objects.push(o).is_err() {
                break;
            }
        }
        CpmFields {
            protocol_version: 2,
            message_id: cpm::MESSAGE_ID_CPM,
            station_id: self.station_id,
            reference_time: self.epoch_its_ms.saturating_add_signed(now_ms),
            latitude,
            longitude,
            semi_major_confidence: survey,
            semi_minor_confidence: survey,
            semi_major_orientation: 0,
            // AltitudeValue unavailable: the crossing is flat and the SIL 2-D.
            altitude_value: 800_001,
            sensors,
            objects,
        }
    }

    /// One perceived object of a CPM generated at `now_us`, relative to the RSU.
    fn object(&self, now_us: i64, object_id: u16, p: &Perceived) -> PerceivedObject {
        let cfg = self.sensor.config();
        // CoordinateConfidence 0.01 m, 1..4094 (4095 outOfRange); SpeedConfidence 0.01 m/s
        // and AngleConfidence 0.1°, 1..125 (126 outOfRange); ObjectDimensionConfidence 0.1 m,
        // 1..30 (31 outOfRange).
        let xy_conf = units(K95_1D * p.sigma_m, 0.01, 1, 4095) as u16;
        let v_conf = units(K95_1D * cfg.velocity_sigma_mps, 0.01, 1, 126) as u16;
        let dim_conf = units(K95_1D * DIMENSION_SIGMA_M, 0.1, 1, 31) as u16;
        let delta_ms = p.measured_us.div_euclid(1000) - now_us.div_euclid(1000);
        let class = match p.participant_type {
            1 => ObjectClass::Pedestrian(1),
            2 => ObjectClass::Bicyclist(1),
            t => ObjectClass::Vehicle(t),
        };
        PerceivedObject {
            object_id,
            measurement_delta_time: delta_ms.clamp(-2048, 2047) as i16,
            x: units(p.center[0] - self.at[0], 0.01, -131_072, 131_071) as i32,
            x_confidence: xy_conf,
            y: units(p.center[1] - self.at[1], 0.01, -131_072, 131_071) as i32,
            y_confidence: xy_conf,
            velocity: Some(CartesianPair {
                x: units(p.velocity[0], 0.01, -16_383, 16_383) as i32,
                x_confidence: v_conf,
                y: units(p.velocity[1], 0.01, -16_383, 16_383) as i32,
                y_confidence: v_conf,
            }),
            // The tracker does not filter, so it has no acceleration estimate: unavailable.
            acceleration: None,
            z_angle: Some(ValueConfidence {
                value: (units(p.heading_deg.rem_euclid(360.0), 0.1, 0, 3600) % 3600) as u16,
                confidence: units(K95_1D * cfg.heading_sigma_deg, 0.1, 1, 126) as u16,
            }),
            length: Some(ValueConfidence {
                value: units(p.length_m, 0.1, 1, 256) as u16,
                confidence: dim_conf,
            }),
            width: Some(ValueConfidence {
                value: units(p.width_m, 0.1, 1, 256) as u16,
                confidence: dim_conf,
            }),
            object_age: Some(units((now_us - p.first_us) as f64 * 1e-3, 1.0, 0, 2047) as u16),
            perception_quality: Some(p.quality.min(15)),
            classification: Some(Classification {
                class,
                confidence: CLASS_CONFIDENCE,
            }),
        }
    }
}

/// Rounds `x / unit` to the nearest integer and clamps it into `lo..=hi` (NaN: `hi`).
fn units(x: f64, unit: f64, lo: i64, hi: i64) -> i64 {
    let v = (x / unit).round();
    if v.is_nan() {
        return hi;
    }
    (v as i64).clamp(lo, hi)
}

impl SensorKind {
    /// The CDD SensorType of the kind (1 radar, 2 lidar, 3 monovideo).
    pub fn sensor_type(self) -> u8 {
        match self {
            SensorKind::Radar => 1,
            SensorKind::Lidar => 2,
            SensorKind::Camera => 3,
        }
    }
}

impl RsuConfig {
    /// Refuses values no model can run with (ranges, probabilities in 0 … 1, positive
    /// periods); the profile's `ChainConfig::check` calls it when the RSU is enabled.
    ///
    /// ```
    /// use v2x::roadside::RsuConfig;
    /// let mut rsu = RsuConfig::default();
    /// assert!(rsu.check().is_ok());
    /// rsu.sensor.detection_p = 1.5;
    /// assert!(rsu.check().is_err());
    /// ```
    pub fn check(&self) -> Result<(), RsuConfigError> {
        let bad = |what: &'static str| Err(RsuConfigError(what));
        let within = |x: f64, lo: f64, hi: f64| (lo..=hi).contains(&x);
        if let Placement::At {
            x_m,
            y_m,
            facing_deg,
        } = self.placement
        {
            if !(x_m.is_finite() && y_m.is_finite() && facing_deg.is_finite()) {
                return bad("chain.rsu.placement: x_m, y_m and facing_deg must be finite");
            }
        }
        if !within(self.antenna_height_m, 0.0, 100.0) {
            return bad("chain.rsu.antenna_height_m outside 0…100 m");
        }
        let s = &self.sensor;
        // The detection area's range is a StandardLength12b (0.1 m, at most 409.5 m).
        if !(s.range_m > 0.0 && s.range_m <= 409.5) {
            return bad("chain.rsu.sensor.range_m outside (0, 409.5] m");
        }
        if !(s.opening_deg > 0.0 && s.opening_deg <= 360.0) {
            return bad("chain.rsu.sensor.opening_deg outside (0, 360] °");
        }
        if !(10..=10_000).contains(&s.update_ms) {
            return bad("chain.rsu.sensor.update_ms outside 10…10 000 ms");
        }
        if !within(s.detection_p, 0.0, 1.0) || !within(s.detection_p_at_range, 0.0, 1.0) {
            return bad("chain.rsu.sensor detection probabilities outside 0…1");
        }
        if !within(s.sigma_m, 0.0, 10.0) || !within(s.sigma_per_m, 0.0, 1.0) {
            return bad("chain.rsu.sensor position σ outside 0…10 m (+ 0…1 m/m)");
        }
        if !within(s.velocity_sigma_mps, 0.0, 10.0) {
            return bad("chain.rsu.sensor.velocity_sigma_mps outside 0…10 m/s");
        }
        if !within(s.heading_sigma_deg, 0.0, 180.0) {
            return bad("chain.rsu.sensor.heading_sigma_deg outside 0…180 °");
        }
        // A coasting object's measurement, up to 1 s + the latency old, must fit the CPM's
        // measurementDeltaTime (−2048 ms at the oldest).
        if !within(s.latency_ms, 0.0, 500.0) {
            return bad("chain.rsu.sensor.latency_ms outside 0…500 ms");
        }
        if !within(s.error_correlation_ms, 0.0, 60_000.0) {
            return bad("chain.rsu.sensor.error_correlation_ms outside 0…60 000 ms");
        }
        if !within(s.ghosts_per_hour, 0.0, 3600.0) {
            return bad("chain.rsu.sensor.ghosts_per_hour outside 0…3600");
        }
        if !within(s.clutter_p, 0.0, 1.0) {
            return bad("chain.rsu.sensor.clutter_p outside 0…1");
        }
        let v = &self.service;
        if !(10..=1000).contains(&v.check_ms) {
            return bad("chain.rsu.service.check_ms outside 10…1000 ms");
        }
        if !(v.min_interval_ms > 0 && v.min_interval_ms <= v.max_interval_ms) {
            return bad("chain.rsu.service: need 0 < min_interval_ms ≤ max_interval_ms");
        }
        if v.max_interval_ms > 60_000 {
            return bad("chain.rsu.service.max_interval_ms above 60 000 ms");
        }
        if !(within(v.position_delta_m, 0.0, 1000.0)
            && within(v.speed_delta_mps, 0.0, 100.0)
            && within(v.heading_delta_deg, 0.0, 180.0))
        {
            return bad("chain.rsu.service inclusion deltas outside 0…1000 m, 0…100 m/s, 0…180 °");
        }
        if !(v.object_max_interval_ms > 0 && v.object_max_interval_ms <= 60_000) {
            return bad("chain.rsu.service.object_max_interval_ms outside 1…60 000 ms");
        }
        if !(v.sensor_info_interval_ms > 0 && v.sensor_info_interval_ms <= 60_000) {
            return bad("chain.rsu.service.sensor_info_interval_ms outside 1…60 000 ms");
        }
        if !(0..=600_000).contains(&v.id_hold_off_ms) {
            return bad("chain.rsu.service.id_hold_off_ms outside 0…600 000 ms");
        }
        Ok(())
    }
}

impl Default for RsuConfig {
    /// Off; station id 900 (any id not used by the scenario's stations, which are 100 and
    /// up: an arbitrary choice); at the obstructed corner; antenna 5 m above the road (an
    /// **assumption**: a signal or light pole's mounting height, as the DAIR-V2X and A9 /
    /// TUMTraf intersections mount their sensors on poles and gantries of several metres).
    fn default() -> RsuConfig {
        RsuConfig {
            enabled: false,
            station_id: 900,
            placement: Placement::ObstructedCorner,
            antenna_height_m: 5.0,
            sensor: SensorConfig::default(),
            service: ServiceConfig::default(),
        }
    }
}

impl Default for SensorConfig {
    /// A roadside LiDAR at an urban crossing:
    /// - `kind` LiDAR, `update_ms` 100 and `opening_deg` 100: the DAIR-V2X infrastructure
    ///   LiDAR (10 Hz, 100° horizontal field of view). Placed across the crossing from the
    ///   obstruction and aimed past its corner (`sil::link::rsu_feed`), 100° takes in both
    ///   approaches (≥ 90°).
    /// - `range_m` 80: an **assumption** for the range at which cars and cyclists are
    ///   still detected reliably, well below the DAIR-V2X LiDAR's 280 m maximum range (its
    ///   returns on a cyclist thin out with distance); it covers ≥ 60 m along each approach
    ///   from the corner.
    /// - `detection_p` 0.95 falling to 0.8 × that at full range: an **assumption** of the
    ///   order of roadside detectors' recall on DAIR-V2X-I and TUMTraf (detection quality
    ///   falls with distance in both datasets' evaluations).
    /// - `sigma_m` 0.2 m + `sigma_per_m` 0.005 m/m (0.6 m at 80 m): an **assumption** of
    ///   LiDAR box-centre errors, well inside the 1.5 m threshold the Mcity evaluation applied
    ///   (where the LiDAR-based system localised best); the DAIR-V2X LiDAR's ≤ 3 cm ranging
    ///   accuracy is the point accuracy, not the object's.
    /// - `velocity_sigma_mps` 0.3 and `heading_sigma_deg` 3: **assumptions** of a tracker's
    ///   speed and heading errors (the Mcity and the IoV system-level evaluations measure
    ///   both; their figures were not at hand).
    /// - `latency_ms` 100: an **assumption**: one 10 Hz scan plus detection, the order of
    ///   the LiDAR-based system's latency in the Mcity evaluation (camera-based ones were
    ///   slower).
    /// - `error_correlation_ms` 1000: an **assumption** (as the GNSS model's heading and
    ///   speed errors, `gnss`): a tracker's output errors drift slowly rather than jump
    ///   every update. With independent errors the 4° heading and 0.5 m/s speed rules of
    ///   the service fire on noise alone (σ 3° per update gives |Δ| ≥ 4° in a third of the
    ///   checks), so nearly every check would send a CPM.
    /// - `ghosts_per_hour` 6 and `clutter_p` 0.005: **assumptions** (no source counts a
    ///   roadside detector's false tracks per hour).
    fn default() -> SensorConfig {
        SensorConfig {
            kind: SensorKind::Lidar,
            range_m: 80.0,
            opening_deg: 100.0,
            update_ms: 100,
            detection_p: 0.95,
            detection_p_at_range: 0.8,
            sigma_m: 0.2,
            sigma_per_m: 0.005,
            velocity_sigma_mps: 0.3,
            heading_sigma_deg: 3.0,
            latency_ms: 100.0,
            error_correlation_ms: 1000.0,
            ghosts_per_hour: 6.0,
            clutter_p: 0.005,
        }
    }
}

impl Default for ServiceConfig {
    /// ETSI TS 103 324 v2.1.1 §6.1.2 (CPM generation) and §6.1.2.3 (perceived object
    /// inclusion), as Artery's `CpService` parameters: generation checked every 100 ms
    /// (T_GenCpmMin, the largest check period that keeps it); T_GenCpmMin 100 ms,
    /// T_GenCpmMax 1000 ms; an object is included when it moved more than 4 m, changed speed
    /// by more than 0.5 m/s or heading by at least 4°, or was last included 1 s ago or more;
    /// the sensor information container at least once per second. The id hold-off, 1 s, is
    /// an **assumption** (the longest inclusion interval, so that a receiver has dropped an
    /// object before its id can reappear). Redundancy mitigation off: it is optional in the
    /// standard (the self-announcement rule of TR 103 562 v2.1.1 §4.5), and the ego should
    /// hear a road user from the RSU when its own CAMs are lost. The clause numbers are
    /// given as this implementation reads the standard.
    fn default() -> ServiceConfig {
        ServiceConfig {
            check_ms: 100,
            min_interval_ms: 100,
            max_interval_ms: 1000,
            position_delta_m: 4.0,
            speed_delta_mps: 0.5,
            heading_delta_deg: 4.0,
            object_max_interval_ms: 1000,
            sensor_info_interval_ms: 1000,
            id_hold_off_ms: 1000,
            omit_cam_senders: false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::channel::{ChannelConfig, Jitter, Latency, Mode, Path};
    use crate::credentials::{Defence, SecurityConfig};
    use crate::profile::ChainConfig;
    use crate::security::message::{parse, Parsed};

    /// An RSU at (−10, −10) facing north-east, no false objects; `sensor` tweaks its sensor.
    fn rsu(sensor: impl FnOnce(&mut SensorConfig)) -> RsuConfig {
        let mut r = RsuConfig {
            enabled: true,
            ..RsuConfig::default()
        };
        r.sensor.ghosts_per_hour = 0.0;
        r.sensor.clutter_p = 0.0;
        sensor(&mut r.sensor);
        r
    }

    const AT: [f64; 2] = [-10.0, -10.0];

    fn car(t_us: i64) -> Target {
        Target {
            key: 1,
            participant_type: 5,
            center: [40.0 - 10.0 * t_us as f64 * 1e-6, -2.0],
            heading_deg: 180.0,
            speed_mps: 10.0,
            accel_mps2: 0.0,
            length_m: 4.6,
            width_m: 1.8,
            visible: true,
            parked: false,
            cam_station: Some(100),
        }
    }

    fn cyclist(t_us: i64) -> Target {
        Target {
            key: 2,
            participant_type: 2,
            center: [-2.0, 30.0 - 5.0 * t_us as f64 * 1e-6],
            heading_deg: 270.0,
            speed_mps: 5.0,
            length_m: 1.8,
            width_m: 0.6,
            cam_station: None,
            ..car(t_us)
        }
    }

    /// The CPMs (time, fields) of `seconds` of slots, generated but not encoded.
    fn cpms(r: &mut Roadside, seconds: i64) -> Vec<(i64, CpmFields)> {
        (0..seconds * 100)
            .filter_map(|k| {
                let t = k * 10_000;
                Some((t, r.generate(t, &[car(t), cyclist(t)])?))
            })
            .collect()
    }

    #[test]
    fn a_cpm_places_its_objects_relative_to_the_rsu_with_95_percent_confidences() {
        let chain = ChainConfig::default();
        let cfg = rsu(|s| {
            s.detection_p = 1.0;
            s.detection_p_at_range = 1.0;
            (s.sigma_m, s.sigma_per_m) = (0.0, 0.0);
            (s.velocity_sigma_mps, s.heading_sigma_deg) = (0.3, 3.0);
        });
        let mut r = Roadside::new(&chain.rsu_setting(), &cfg, AT, 45.0, 5);
        let out = cpms(&mut r, 3);
        assert!(out.len() >= 3, "{}", out.len());
        let frame = LocalFrame::new(chain.anchor.lat_deg, chain.anchor.lon_deg);
        let (lat, lon) = frame.to_wgs84(AT[0], AT[1]);
        let here = crate::geo::to_cam_units(lat, lon);
        for (t, f) in &out {
            assert_eq!(
                (f.protocol_version, f.message_id, f.station_id),
                (2, 14, 900)
            );
            assert_eq!(f.reference_time, chain.epoch_its_ms + (*t / 1000) as u64);
            assert_eq!((f.latitude, f.longitude), here);
            // 2.45 × 2 cm survey σ.
            assert_eq!((f.semi_major_confidence, f.altitude_value), (5, 800_001));
            for o in &f.objects {
                let dt = i64::from(o.measurement_delta_time);
                assert!(
                    (-199..=-100).contains(&dt),
                    "{dt}: one latency or a bit more"
                );
                let measured = t + dt * 1000;
                let v = o.velocity.unwrap_or_else(|| unreachable!());
                let angle = o.z_angle.unwrap_or_else(|| unreachable!());
                let class = o.classification.unwrap_or_else(|| unreachable!()).class;
                let (truth, class_want, len) = match class {
                    ObjectClass::Vehicle(5) => (car(measured), ObjectClass::Vehicle(5), 46),
                    ObjectClass::Bicyclist(1) => (cyclist(measured), class, 18),
                    other => unreachable!("{other:?}"),
                };
                assert_eq!(class, class_want);
                // Exact with no position error: the centre relative to the RSU, 0.01 m.
                let want_x = ((truth.center[0] - AT[0]) * 100.0).round() as i32;
                let want_y = ((truth.center[1] - AT[1]) * 100.0).round() as i32;
                assert_eq!((o.x, o.y), (want_x, want_y), "{o:?}");
                assert_eq!((o.x_confidence, o.y_confidence), (1, 1));
                // 1.96 × 0.3 m/s = 0.588 m/s; 1.96 × 3° = 5.88°.
                assert_eq!(
                    (v.x_confidence, v.y_confidence, angle.confidence),
                    (59, 59, 59)
                );
                let heading = truth.heading_deg.to_radians();
                let (vx, vy) = (
                    truth.speed_mps * heading.cos(),
                    truth.speed_mps * heading.sin(),
                );
                assert!(
                    (f64::from(v.x) / 100.0 - vx).abs() < 5.0 * 0.3 + 0.01,
                    "{v:?}"
                );
                assert!(
                    (f64::from(v.y) / 100.0 - vy).abs() < 5.0 * 0.3 + 0.01,
                    "{v:?}"
                );
                let da = f64::from(angle.value) / 10.0 - truth.heading_deg;
                assert!(sensor::angle_diff_deg(da, 0.0) < 5.0 * 3.0, "{angle:?}");
                assert_eq!(o.length.map(|l| l.value), Some(len));
                assert_eq!(o.acceleration, None);
                assert!(o.object_age.is_some_and(|a| i64::from(a) <= *t / 1000));
                assert!(o.perception_quality.is_some_and(|q| q <= 15));
            }
        }
        // The sensor information container of the first CPM: LiDAR, 80 m, 355° … 95°.
        let s = out[0]
            .1
            .sensors
            .first()
            .copied()
            .unwrap_or_else(|| unreachable!());
        assert_eq!(
            (s.sensor_type, s.range, s.opening_start, s.opening_end),
            (2, 800, 3550, 950)
        );
        assert!(s.shadowing_applies);
        // Both road users appear, each under one id throughout.
        let ids: std::collections::BTreeSet<u16> = out
            .iter()
            .flat_map(|(_, f)| f.objects.iter().map(|o| o.object_id))
            .collect();
        assert_eq!(ids.len(), 2, "{ids:?}");
    }

    #[test]
    fn position_confidence_is_1_96_sigma_at_the_objects_range() {
        let cfg = rsu(|s| {
            (s.sigma_m, s.sigma_per_m) = (0.5, 0.01);
        });
        let mut r = Roadside::new(&ChainConfig::default().rsu_setting(), &cfg, AT, 45.0, 8);
        let out = cpms(&mut r, 2);
        let mut seen = 0;
        for (_, f) in &out {
            for o in &f.objects {
                let range = (f64::from(o.x) / 100.0).hypot(f64::from(o.y) / 100.0);
                // σ(r) at the true range; the measured one differs by the error: ±3 cm.
                let want = 196.0 * (0.5 + 0.01 * range);
                assert!((f64::from(o.x_confidence) - want).abs() <= 4.0, "{o:?}");
                assert_eq!(o.x_confidence, o.y_confidence);
                seen += 1;
            }
        }
        assert!(seen >= 2);
    }

    #[test]
    fn the_sensor_information_container_goes_at_least_once_per_second() {
        let mut r = Roadside::new(
            &ChainConfig::default().rsu_setting(),
            &rsu(|_| {}),
            AT,
            45.0,
            13,
        );
        let out = cpms(&mut r, 30);
        let with: Vec<i64> = out
            .iter()
            .filter(|(_, f)| !f.sensors.is_empty())
            .map(|(t, _)| *t)
            .collect();
        assert_eq!(with.first().copied(), out.first().map(|(t, _)| *t));
        assert!(with.len() >= 29, "{}", with.len());
        for w in with.windows(2) {
            assert!(w[1] - w[0] <= 1_000_000, "{w:?}");
        }
        // And not in every CPM: moving road users make CPMs more often than once a second.
        assert!(out.len() > with.len());
    }

    #[test]
    fn the_same_seed_sends_the_same_cpms() {
        let cfg = rsu(|s| {
            s.ghosts_per_hour = 600.0;
            s.clutter_p = 0.05;
        });
        let run = |seed| {
            cpms(
                &mut Roadside::new(&ChainConfig::default().rsu_setting(), &cfg, AT, 45.0, seed),
                10,
            )
        };
        assert_eq!(run(4), run(4));
        assert_ne!(run(4), run(5));
    }

    #[test]
    fn redundancy_mitigation_drops_the_cam_sending_car() {
        let mut cfg = rsu(|_| {});
        cfg.service.omit_cam_senders = true;
        let mut r = Roadside::new(&ChainConfig::default().rsu_setting(), &cfg, AT, 45.0, 6);
        let classes: Vec<ObjectClass> = cpms(&mut r, 5)
            .iter()
            .flat_map(|(_, f)| f.objects.iter().filter_map(|o| o.classification))
            .map(|c| c.class)
            .collect();
        assert!(!classes.is_empty());
        assert!(classes.iter().all(|c| *c == ObjectClass::Bicyclist(1)));
    }

    #[test]
    fn the_checks_refuse_what_no_model_runs_with() {
        assert_eq!(RsuConfig::default().check(), Ok(()));
        type Edit = fn(&mut RsuConfig);
        let bad: [Edit; 14] = [
            |r| r.sensor.range_m = 0.0,
            |r| r.sensor.range_m = 500.0,
            |r| r.sensor.opening_deg = 0.0,
            |r| r.sensor.update_ms = 0,
            |r| r.sensor.detection_p = 1.01,
            |r| r.sensor.detection_p_at_range = -0.1,
            |r| r.sensor.sigma_m = f64::NAN,
            |r| r.sensor.latency_ms = -1.0,
            |r| r.sensor.clutter_p = 2.0,
            |r| r.service.check_ms = 0,
            |r| r.service.min_interval_ms = 2000,
            |r| r.service.object_max_interval_ms = 0,
            |r| r.service.sensor_info_interval_ms = -5,
            |r| {
                r.placement = Placement::At {
                    x_m: f64::INFINITY,
                    y_m: 0.0,
                    facing_deg: 0.0,
                }
            },
        ];
        for (i, edit) in bad.iter().enumerate() {
            let mut r = RsuConfig::default();
            edit(&mut r);
            assert!(matches!(r.check(), Err(RsuConfigError(_))), "{i}");
            // The chain checks the RSU only when it is enabled.
            let mut chain = ChainConfig {
                rsu: r,
                ..ChainConfig::default()
            };
            assert_eq!(chain.check(), Ok(()), "{i}");
            chain.rsu.enabled = true;
            // The profile's error says what the RSU's says.
            let (Err(e), Err(want)) = (chain.check(), r.check()) else {
                unreachable!("{i}: refused")
            };
            assert_eq!((e.to_string(), e), (want.to_string(), want.into()), "{i}");
        }
    }

    fn perfect(latency_ms: f64) -> ChainConfig {
        ChainConfig {
            channel: ChannelConfig {
                mode: Mode::Perfect,
                latency: Latency {
                    fixed_ms: latency_ms,
                    jitter: Jitter::None,
                },
            },
            ..ChainConfig::default()
        }
    }

    fn link() -> Link {
        Link {
            distance_m: 30.0,
            path: Path::Los,
        }
    }

    /// Runs `seconds` of slots of `r` into `rx`.
    fn run_slots(r: &mut Roadside, rx: &mut Receiver, seconds: i64) {
        for k in 0..seconds * 100 {
            let t = k * 10_000;
            r.slot(t, &[car(t), cyclist(t)], link, rx);
        }
    }

    #[test]
    fn cpms_go_on_the_air_signed_under_psid_639_and_arrive() {
        let chain = ChainConfig {
            security: SecurityConfig {
                defence: Defence::Signatures,
                ..SecurityConfig::default()
            },
            ..perfect(20.0)
        };
        let sec = Security::new(&chain.security, chain.seed, chain.epoch_its_ms, 3).full();
        let frame = LocalFrame::new(chain.anchor.lat_deg, chain.anchor.lon_deg);
        let mut rx = Receiver::new(frame, chain.epoch_its_ms)
            .verifying(sec.verifier(), chain.epoch_its_ms * 1000);
        let mut r = Roadside::new(&chain.rsu_setting(), &rsu(|_| {}), AT, 45.0, 3)
            .securing(&sec)
            .logging();
        run_slots(&mut r, &mut rx, 10);
        let c = r.counters();
        let sent: Vec<&Event> = r
            .events()
            .iter()
            .filter(|e| e.kind == EventKind::Sent)
            .collect();
        assert_eq!(sent.len() as u32, c.sent);
        assert!(c.sent >= 10, "{c:?}");
        assert_eq!((c.lost, c.unencodable), (0, 0));
        // Every CPM is handed to the unit 20 ms + 2 ms verification later, except those
        // still on the air at the end.
        let arrived = c.received + c.stale + c.malformed + c.refused;
        assert!(c.sent - arrived <= 1, "{c:?}");
        for e in &sent {
            let fields = e
                .cpm
                .as_deref()
                .unwrap_or_else(|| unreachable!("a sent CPM"));
            assert_eq!(cpm::encode(fields).ok().as_deref(), Some(&e.bytes[..]));
            let secured = e
                .secured
                .as_deref()
                .unwrap_or_else(|| unreachable!("signed"));
            match parse(&secured.bytes) {
                Ok(Parsed::Signed(m)) => {
                    assert_eq!(m.psid, PSID_CP);
                    assert_eq!(m.payload, &e.bytes[..]);
                }
                other => unreachable!("{other:?}"),
            }
        }
    }

    #[test]
    fn a_lossy_channel_loses_cpms_on_the_rsus_own_stream() {
        let mut chain = perfect(20.0);
        chain.channel.mode = Mode::Loss { p: 0.5 };
        let frame = LocalFrame::new(chain.anchor.lat_deg, chain.anchor.lon_deg);
        let mut rx = Receiver::new(frame, chain.epoch_its_ms);
        let mut r = Roadside::new(&chain.rsu_setting(), &rsu(|_| {}), AT, 45.0, 3).logging();
        run_slots(&mut r, &mut rx, 30);
        let c = r.counters();
        assert!(c.sent >= 30, "{c:?}");
        assert!(binomial(c.lost, c.sent, 0.5), "{c:?}");
        let lost = r
            .events()
            .iter()
            .filter(|e| e.kind == EventKind::Lost)
            .count();
        assert_eq!(lost as u32, c.lost);
        // The same CPMs as without loss: the loss draws do not move the sensor's.
        let mut clean =
            Roadside::new(&perfect(20.0).rsu_setting(), &rsu(|_| {}), AT, 45.0, 3).logging();
        let mut rx2 = Receiver::new(frame, chain.epoch_its_ms);
        run_slots(&mut clean, &mut rx2, 30);
        let bytes = |r: &Roadside| -> Vec<Vec<u8>> {
            r.events()
                .iter()
                .filter(|e| e.kind == EventKind::Sent)
                .map(|e| e.bytes.clone())
                .collect()
        };
        assert_eq!(bytes(&r), bytes(&clean));
        assert!(clean.take_events().len() as u32 >= clean.counters().sent);
        assert!(clean.take_events().is_empty(), "handed over");
    }

    fn binomial(k: u32, n: u32, p: f64) -> bool {
        let (k, n) = (f64::from(k), f64::from(n));
        (k - n * p).abs() <= 4.5 * (n * p * (1.0 - p)).sqrt()
    }
}
