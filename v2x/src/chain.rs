//! The chain of one sending station: its generation, GNSS and CAM, and the channel to the
//! ego, whose on-board unit ([`Receiver`]) all of a case's stations share. The SIL calls
//! [`Chain::slot`] once per 10 ms slot with the station's true state and the unit, then asks
//! the unit for the objects the controller is handed ([`Receiver::objects_near`]).

use crate::cam::{self, CamFields};
use crate::channel::Channel;
use crate::credentials::{OnAir, Security, StationSigner};
use crate::generation::{CamGenerator, Kinematics};
use crate::geo::LocalFrame;
use crate::gnss::GnssError;
use crate::profile::ChainConfig;
use crate::radio::{Event, EventKind, Link, Radio};
use crate::receiver::{Arrival, Receiver};
use crate::rng::{stream, Stream};
use rand::RngExt as _;

/// What the sending station is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Station {
    /// TS 102 894-2 StationType: 5 passenger car, 2 cyclist.
    pub station_type: u8,
    /// Bounding box length (m).
    pub length_m: f64,
    /// Bounding box width (m).
    pub width_m: f64,
}

/// The sender's true state in a slot (scenario frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Truth {
    /// The CAM's reference point: the centre of the front of the bounding box (east, north; m).
    pub reference: [f64; 2],
    /// Heading (°, 0 north, clockwise).
    pub heading_deg: f64,
    /// Speed (m/s).
    pub speed_mps: f64,
    /// Longitudinal acceleration (m/s², braking negative).
    pub accel_mps2: f64,
}

/// Counters of one case's chain.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counters {
    /// CAMs generated.
    pub sent: u32,
    /// CAMs the channel lost.
    pub lost: u32,
    /// CAMs received and kept.
    pub received: u32,
    /// CAMs that arrived after a newer one of their station (dropped).
    pub stale: u32,
    /// CAMs that did not decode.
    pub malformed: u32,
    /// CAMs the unit's defences refused.
    pub refused: u32,
}

/// The chain of one case.
#[derive(Clone, Debug)]
pub struct Chain {
    station: Station,
    station_id: u32,
    epoch_its_ms: u64,
    equipped: bool,
    frame: LocalFrame,
    generator: CamGenerator,
    check_ms: i64,
    next_check_ms: i64,
    gnss: GnssError,
    radio: Radio,
    /// Its security when the defence signs: the case's, and its own signer.
    security: Option<(Security, StationSigner)>,
    /// What it sent this slot, kept for an attacker that listens (when one does).
    overheard: Option<Option<OnAir>>,
    counters: Counters,
    log: Option<Vec<Event>>,
}

impl Chain {
    /// The chain of a case whose draws come from `seed` (derive it with
    /// [`crate::rng::case_seed`]). The first check falls on a 10 ms slot drawn uniformly
    /// within the first check interval: stations are not synchronised with the scenario.
    pub fn new(cfg: &ChainConfig, seed: u64, station: Station) -> Chain {
        let equipped = stream(seed, Stream::Equipped).random::<f64>() < cfg.penetration;
        let check_ms = cfg.generation.check_interval_ms.max(10);
        let phases = (check_ms / 10).max(1);
        let first_check_ms = 10 * stream(seed, Stream::Phase).random_range(0..phases);
        let frame = LocalFrame::new(cfg.anchor.lat_deg, cfg.anchor.lon_deg);
        Chain {
            station,
            station_id: cfg.station_id,
            epoch_its_ms: cfg.epoch_its_ms,
            equipped,
            frame,
            generator: CamGenerator::new(cfg.generation, first_check_ms),
            check_ms,
            next_check_ms: first_check_ms,
            gnss: GnssError::new(&cfg.gnss, stream(seed, Stream::Gnss)),
            radio: Radio::new(Channel::new(&cfg.channel, stream(seed, Stream::Channel))),
            security: None,
            overheard: None,
            counters: Counters::default(),
            log: None,
        }
    }

    /// The same chain, its station signing under `security` (when its defence signs).
    pub fn securing(mut self, security: &Security) -> Chain {
        if security.signs() {
            self.security = Some((security.clone(), security.station(self.station_id)));
        }
        self
    }

    /// The same chain, keeping what it sends for a listener ([`Chain::take_overheard`]).
    pub fn overheard(mut self) -> Chain {
        self.overheard = Some(None);
        self
    }

    /// What it sent on the air since the last call, if it is overheard.
    pub fn take_overheard(&mut self) -> Option<OnAir> {
        self.overheard.as_mut().and_then(Option::take)
    }

    /// The same chain, keeping every CAM event (for `sil run`).
    pub fn logging(mut self) -> Chain {
        self.log = Some(Vec::new());
        self
    }

    /// Its station id.
    pub fn station_id(&self) -> u32 {
        self.station_id
    }

    /// Whether the opponent is equipped in this case (penetration).
    pub fn equipped(&self) -> bool {
        self.equipped
    }

    /// Slot `now_us`: the station may send a CAM of `truth` over the link `link()` (asked
    /// only then), and its CAMs due by now reach the on-board unit `rx`.
    pub fn slot(
        &mut self,
        now_us: i64,
        truth: &Truth,
        link: impl FnOnce() -> Link,
        rx: &mut Receiver,
    ) {
        if self.equipped {
            self.send(now_us, truth, link);
            self.arrive(now_us, rx);
        }
    }

    /// The events so far (empty unless logging).
    pub fn events(&self) -> &[Event] {
        self.log.as_deref().unwrap_or(&[])
    }

    /// The events since the last call, handed over (empty unless logging).
    pub fn take_events(&mut self) -> Vec<Event> {
        self.log.as_mut().map(std::mem::take).unwrap_or_default()
    }

    /// The counters so far.
    pub fn counters(&self) -> Counters {
        self.counters
    }

    fn send(&mut self, now_us: i64, truth: &Truth, link: impl FnOnce() -> Link) {
        let now_ms = now_us.div_euclid(1000);
        if now_ms < self.next_check_ms {
            return;
        }
        while self.next_check_ms <= now_ms {
            self.next_check_ms += self.check_ms;
        }
        let fix = self.gnss.at(now_us as f64 * 1e-6);
        let believed = Kinematics {
            position: [
                truth.reference[0] + fix.offset_m[0],
                truth.reference[1] + fix.offset_m[1],
            ],
            heading_deg: (truth.heading_deg + fix.heading_deg).rem_euclid(360.0),
            speed_mps: (truth.speed_mps + fix.speed_mps).max(0.0),
        };
        let Some(generated) = self.generator.poll(now_ms, &believed) else {
            return;
        };
        let fields = self.fields(now_ms, &believed, truth, generated.low_frequency);
        let Ok(bytes) = cam::encode(&fields) else {
            // Our own values are clamped into the standard's ranges: not reached.
            return;
        };
        self.counters.sent += 1;
        let l = link();
        let (message, extra_us) = match self.security.as_mut() {
            Some((sec, signer)) => (sec.secure(signer, &bytes, now_us), sec.latency_us()),
            None => (OnAir::bare(bytes.clone()), 0),
        };
        self.note_secured(
            now_us,
            EventKind::Sent,
            None,
            &bytes,
            Some(fields),
            &message,
        );
        if let Some(heard) = self.overheard.as_mut() {
            *heard = Some(message.clone());
        }
        if let Err(message) = self.radio.transmit(now_us, message, l, extra_us) {
            self.counters.lost += 1;
            self.note_secured(now_us, EventKind::Lost, None, &bytes, None, &message);
        }
    }

    /// Delivers the CAMs due by `now_us`, oldest arrival first.
    fn arrive(&mut self, now_us: i64, rx: &mut Receiver) {
        for message in self.radio.arrived(now_us) {
            let arrival = rx.receive_on_air(now_us, &message.bytes, message.attestation());
            let uper = message.payload();
            match arrival {
                Arrival::Kept { age_us, .. } | Arrival::Perceived { age_us, .. } => {
                    self.counters.received += 1;
                    let kind = EventKind::Received;
                    self.note_secured(now_us, kind, Some(age_us), uper, None, &message);
                }
                Arrival::Stale { .. } => self.counters.stale += 1,
                Arrival::Refused { .. } => {
                    self.counters.refused += 1;
                    if let Some(log) = self.log.as_mut() {
                        let mut e = Event::of_arrival(now_us, self.station_id, arrival, uper);
                        e.secured = message.secured.clone();
                        log.push(e);
                    }
                }
                Arrival::Malformed | Arrival::Full => {
                    self.counters.malformed += 1;
                    self.note_secured(now_us, EventKind::Malformed, None, uper, None, &message);
                }
            }
        }
    }

    fn note_secured(
        &mut self,
        t_us: i64,
        kind: EventKind,
        age_us: Option<i64>,
        bytes: &[u8],
        fields: Option<CamFields>,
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
                fields,
                cpm: None,
            });
        }
    }

    /// The CAM of what the station believes at `now_ms`, with the confidences its GNSS
    /// model states.
    fn fields(&self, now_ms: i64, k: &Kinematics, truth: &Truth, low_frequency: bool) -> CamFields {
        let (lat, lon) = self.frame.to_wgs84(k.position[0], k.position[1]);
        let its = self.epoch_its_ms as i64 + now_ms;
        fill(Filled {
            station_id: self.station_id,
            generation_delta_time: its.rem_euclid(65_536) as u16,
            station: self.station,
            wgs84: (lat, lon),
            confidence: self.gnss.confidence(),
            kinematics: *k,
            accel_mps2: truth.accel_mps2,
            low_frequency,
        })
    }
}

/// What a CAM is filled from, in SI units.
#[derive(Clone, Copy, Debug)]
pub struct Filled {
    /// Station id.
    pub station_id: u32,
    /// TimestampIts mod 65 536 (ms).
    pub generation_delta_time: u16,
    /// The station.
    pub station: Station,
    /// Its reference point (°, WGS84).
    pub wgs84: (f64, f64),
    /// What its GNSS model states (95 %).
    pub confidence: crate::gnss::Confidence,
    /// Its believed heading and speed.
    pub kinematics: Kinematics,
    /// Its longitudinal acceleration (m/s²).
    pub accel_mps2: f64,
    /// Whether the low-frequency container goes along.
    pub low_frequency: bool,
}

/// Rounds `x / unit` to the nearest integer and clamps it into `lo..=hi`.
fn units(x: f64, unit: f64, lo: i64, hi: i64) -> i64 {
    let v = (x / unit).round();
    if v.is_nan() {
        return hi;
    }
    (v as i64).clamp(lo, hi)
}

/// The CAM of `f`, every value in the units and ranges of TS 102 894-2 v1.3.1: a confidence
/// larger than the largest value is `outOfRange`, not clamped down.
pub fn fill(f: Filled) -> CamFields {
    use crate::cam::{
        CurvatureCalculationMode, CurvatureConfidence, DriveDirection, LowFrequency,
        VehicleLengthConfidenceIndication, VehicleRole, YawRateConfidence,
    };
    let (lat, lon) = crate::geo::to_cam_units(f.wgs84.0, f.wgs84.1);
    let c = f.confidence;
    // SemiAxisLength: 1 cm units, 1..4093, 4094 outOfRange.
    let axis = |m: f64| units(m, 0.01, 1, 4094) as u16;
    // HeadingConfidence / SpeedConfidence: 0.1° / 1 cm/s, 1..125, 126 outOfRange.
    let conf = |x: f64, unit: f64| units(x, unit, 1, 126) as u8;
    let k = f.kinematics;
    CamFields {
        generation_delta_time: f.generation_delta_time,
        latitude: lat,
        longitude: lon,
        semi_major_confidence: axis(c.semi_major_m),
        semi_minor_confidence: axis(c.semi_minor_m),
        semi_major_orientation: units(c.orientation_deg.rem_euclid(360.0), 0.1, 0, 3599) as u16,
        // HeadingValue: 0.1°, 0..3599 (3600 would be north again).
        heading_value: (units(k.heading_deg.rem_euclid(360.0), 0.1, 0, 3600) % 3600) as u16,
        heading_confidence: conf(c.heading_deg, 0.1),
        // SpeedValue: 0.01 m/s, 0..16382.
        speed_value: units(k.speed_mps, 0.01, 0, 16382) as u16,
        speed_confidence: conf(c.speed_mps, 0.01),
        drive_direction: DriveDirection::Forward,
        // VehicleLengthValue 0.1 m 1..1022; VehicleWidth 0.1 m 1..61.
        vehicle_length_value: units(f.station.length_m, 0.1, 1, 1022) as u16,
        vehicle_length_confidence_indication: VehicleLengthConfidenceIndication::NoTrailerPresent,
        vehicle_width: units(f.station.width_m, 0.1, 1, 61) as u8,
        // LongitudinalAccelerationValue 0.1 m/s², -160..160; the vehicle's own IMU: its
        // confidence (0.1 m/s² units) is an assumed 0.5 m/s².
        longitudinal_acceleration_value: units(f.accel_mps2, 0.1, -160, 160) as i16,
        longitudinal_acceleration_confidence: 5,
        // Straight paths: curvature and yaw rate 0, from the yaw rate sensor.
        curvature_value: 0,
        curvature_confidence: CurvatureConfidence::OnePerMeter0_0001,
        curvature_calculation_mode: CurvatureCalculationMode::YawRateUsed,
        yaw_rate_value: 0,
        yaw_rate_confidence: YawRateConfidence::DegSec000_10,
        low_frequency: f.low_frequency.then_some(LowFrequency {
            vehicle_role: VehicleRole::Default,
            exterior_lights: 0,
        }),
        ..CamFields::unavailable(f.station_id, f.station.station_type)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::channel::{ChannelConfig, Jitter, Latency, Mode, Path};
    use crate::gnss::GnssConfig;
    use controller::io::V2xObject;

    const CAR: Station = Station {
        station_type: crate::cam::station_type::PASSENGER_CAR,
        length_m: 4.6,
        width_m: 1.8,
    };

    fn etsi() -> ChainConfig {
        ChainConfig {
            channel: ChannelConfig {
                mode: Mode::Perfect,
                latency: Latency {
                    fixed_ms: 300.0,
                    jitter: Jitter::None,
                },
            },
            ..ChainConfig::default()
        }
    }

    /// A car driving west along y = 0 at `v` m/s, its front at x = 100 − v·t.
    fn truth(t_us: i64, v: f64) -> Truth {
        Truth {
            reference: [100.0 - v * t_us as f64 * 1e-6, 0.0],
            heading_deg: 270.0,
            speed_mps: v,
            accel_mps2: 0.0,
        }
    }

    fn link() -> Link {
        Link {
            distance_m: 50.0,
            path: Path::Los,
        }
    }

    /// Runs `slots` 10 ms slots of `chain` into a unit of its own at (0, −20); the object
    /// handed over per slot (within `cfg`'s relevance area).
    fn run_with(
        chain: &mut Chain,
        cfg: &ChainConfig,
        slots: i64,
        v: f64,
    ) -> Vec<(i64, Option<V2xObject<f32>>)> {
        let frame = LocalFrame::new(cfg.anchor.lat_deg, cfg.anchor.lon_deg);
        let mut rx = Receiver::new(frame, cfg.epoch_its_ms);
        (0..slots)
            .map(|k| {
                let t = k * 10_000;
                chain.slot(t, &truth(t, v), link, &mut rx);
                let near = rx.objects_near([0.0, -20.0], cfg.relevance_m);
                (t, near.first().copied())
            })
            .collect()
    }

    /// The same under the default relevance area.
    fn run(chain: &mut Chain, slots: i64, v: f64) -> Vec<(i64, Option<V2xObject<f32>>)> {
        run_with(chain, &ChainConfig::default(), slots, v)
    }

    #[test]
    fn a_perfect_chain_delivers_the_cams_true_state_one_latency_late() {
        let mut chain = Chain::new(&etsi(), 7, CAR).logging();
        let v = 50.0 / 3.6;
        let out = run(&mut chain, 300, v);
        let c = chain.counters();
        assert!(chain.equipped());
        // 13.9 m/s: 4 m in 0.29 s, so a CAM at every third check (300 ms); the last one is
        // still on its way at 3 s.
        assert_eq!((c.sent, c.lost, c.received, c.malformed), (10, 0, 9, 0));
        let first = out.iter().position(|(_, o)| o.is_some()).unwrap();
        let sent = chain
            .events()
            .iter()
            .find(|e| e.kind == EventKind::Sent)
            .unwrap();
        assert_eq!(
            out[first].0,
            sent.t_us + 300_000,
            "delivered one latency late"
        );
        for (t, o) in out.iter().skip(first) {
            let o = o.expect("held between CAMs");
            let gen = o.timestamp.micros();
            assert!(t - gen >= 300_000 && t - gen < 600_000, "{t} {gen}");
            // The centre, half a length behind the reference point, at the generation time.
            let centre = truth(gen, v).reference[0] + 2.3;
            assert!((f64::from(o.position.x) - centre).abs() < 0.01, "{o:?}");
            assert!(f64::from(o.position.y).abs() < 0.01, "{o:?}");
            assert!((f64::from(o.velocity.x) + v).abs() < 0.01 && o.velocity.y.abs() < 0.02);
            assert_eq!((o.length, o.width, o.id), (4.6, 1.8, 100));
        }
        let kinds: Vec<&str> = chain.events().iter().map(|e| e.kind.name()).collect();
        assert_eq!(kinds.iter().filter(|k| **k == "sent").count(), 10);
        let sent: Vec<&Event> = chain
            .events()
            .iter()
            .filter(|e| e.kind == EventKind::Sent)
            .collect();
        let got: Vec<&Event> = chain
            .events()
            .iter()
            .filter(|e| e.kind == EventKind::Received)
            .collect();
        assert_eq!(
            (sent.len(), got.len()),
            (10, 9),
            "the last one still on its way"
        );
        for (s, r) in sent.iter().zip(&got) {
            assert_eq!(s.bytes, r.bytes, "the same bytes sent and received");
            assert_eq!(r.age_us, Some(300_000));
            assert!(s.fields.is_some() && r.fields.is_none());
        }
    }

    #[test]
    fn the_same_seed_draws_the_same_and_streams_stay_apart() {
        let mut urban = etsi();
        urban.gnss = GnssConfig::urban();
        urban.channel.mode = Mode::Loss { p: 0.5 };
        let objects = |cfg: &ChainConfig, seed| run(&mut Chain::new(cfg, seed, CAR), 500, 10.0);
        assert_eq!(objects(&urban, 3), objects(&urban, 3));
        assert_ne!(objects(&urban, 3), objects(&urban, 4));
        // Changing the loss does not move the GNSS errors or the phase: with no loss every
        // CAM of the lossy run arrives with the same bytes.
        let mut lossless = urban;
        lossless.channel.mode = Mode::Perfect;
        let (mut a, mut b) = (
            Chain::new(&urban, 3, CAR).logging(),
            Chain::new(&lossless, 3, CAR).logging(),
        );
        run(&mut a, 500, 10.0);
        run(&mut b, 500, 10.0);
        let sent = |c: &Chain| -> Vec<Vec<u8>> {
            c.events()
                .iter()
                .filter(|e| e.kind == EventKind::Sent)
                .map(|e| e.bytes.clone())
                .collect()
        };
        assert_eq!(sent(&a), sent(&b));
        assert!(a.counters().lost > 0 && b.counters().lost == 0);
    }

    #[test]
    fn an_unequipped_opponent_sends_nothing() {
        let mut none = etsi();
        none.penetration = 0.0;
        let mut chain = Chain::new(&none, 1, CAR);
        assert!(!chain.equipped());
        assert!(run(&mut chain, 200, 10.0).iter().all(|(_, o)| o.is_none()));
        assert_eq!(chain.counters(), Counters::default());
        let mut all = etsi();
        all.penetration = 1.0;
        assert!(Chain::new(&all, 1, CAR).equipped());
    }

    #[test]
    fn the_unit_hands_over_only_stations_within_its_relevance_area() {
        let mut near = etsi();
        near.relevance_m = 50.0;
        let mut chain = Chain::new(&near, 7, CAR);
        let out = run_with(&mut chain, &near, 900, 10.0);
        let handed: Vec<(i64, V2xObject<f32>)> =
            out.iter().filter_map(|&(t, o)| Some((t, o?))).collect();
        // The car's centre, 100 m east at first, comes within 50 m of (0, −20) after ~5 s.
        assert!(out[..400].iter().all(|(_, o)| o.is_none()));
        assert!(out[700..].iter().all(|(_, o)| o.is_some()));
        assert!((200..=500).contains(&handed.len()), "{}", handed.len());
        for (t, o) in handed {
            let d = f64::from(o.position.x).hypot(f64::from(o.position.y) + 20.0);
            assert!(d <= 50.0, "{t}: {d}");
        }
    }
}
