//! The attacker of an attack encounter (`Encounter::Attack`) on the air: the `v2x` crate's
//! [`Attacker`] says what it sends, this puts it through the security layer with its
//! credential ([`Credentials`]) and through a radio of its own to the ego's on-board unit.
//!
//! Where it sends from: an insider that lies about itself is the genuine opponent (a
//! compromised unit), so it sends from the opponent's antenna and the opponent's own CAMs
//! stop (the unit sends the lies instead); every other attacker is a roadside station
//! ([`ROADSIDE`]) that hears the genuine CAMs on the air when they are sent.

use crate::link::radio_path::link;
use crate::model::geometry::{direction, Aabb, Point2};
use crate::model::World;
use sil_schema::AttackKind;
use std::collections::HashMap;
use v2x::attack::{
    AttackParams, Attacker, Behaviour as _, Credential, Crossing, Ego, Outgoing, Scene,
};
use v2x::chain::Truth;
use v2x::channel::{Channel, Path};
use v2x::credentials::{OnAir, Security, StationSigner};
use v2x::profile::ChainConfig;
use v2x::radio::{Event, EventKind, Radio};
use v2x::receiver::Receiver;
use v2x::rng::{case_seed, stream, Stream};

/// Where a roadside attacker stands, relative to the crossing (m, east and north of the
/// conflict point, east mirrored to the opponent's side): on the corner of the opponent's
/// approach, 8 m back from the ego's path and 8 m short of the opponent's road, 1.5 m up
/// like a car's antenna. **Assumption**: a parked car or a box at the kerb; close to both
/// roads so that its link to the ego is as good as an attacker could wish.
pub const ROADSIDE: [f64; 2] = [8.0, -8.0];

/// The part of the case seed the attacker's own draws come from (its radio's channel).
const ATTACKER_SEED_PART: u64 = 0xA77A;

/// The first station id the attacker's ghosts claim: the opponent's plus this.
const GHOST_ID_OFFSET: u32 = 800;

/// How long the attacker keeps what it heard (µs): the longest replay delay (5 s) and a
/// second.
const REPLAY_MEMORY_US: i64 = 6_000_000;

/// The attacker of one case and its radio.
#[derive(Clone, Debug)]
pub struct Hostile {
    attacker: Attacker,
    kind: AttackKind,
    radio: Radio,
    security: Security,
    signers: HashMap<(u32, Credential), StationSigner>,
    /// The genuine messages heard in the last seconds, for the replays to re-send whole.
    recorded: Vec<(i64, OnAir)>,
    side: f64,
    log: Option<Vec<Event>>,
}

impl Hostile {
    /// The attacker of `kind` in a case whose chain seed is `seed`.
    pub fn new(
        kind: AttackKind,
        cfg: &ChainConfig,
        seed: u64,
        side: f64,
        security: &Security,
    ) -> Hostile {
        let frame = v2x::geo::LocalFrame::new(cfg.anchor.lat_deg, cfg.anchor.lon_deg);
        let params = AttackParams::default();
        let first = if kind.needs_own_truth() {
            cfg.station_id
        } else {
            cfg.station_id + GHOST_ID_OFFSET
        };
        let ids: Vec<u32> = (0..params.station_ids_needed(kind) as u32)
            .map(|i| first + i)
            .collect();
        let own = case_seed(seed, &[ATTACKER_SEED_PART]);
        let attacker = Attacker::new(kind, own, params, frame, cfg.epoch_its_ms, &ids)
            // The default parameters and these ids are valid for every kind (a test runs
            // them all): not reached.
            .unwrap_or_else(|e| unreachable!("attacker of {kind}: {e}"));
        Hostile {
            attacker,
            kind,
            radio: Radio::new(Channel::new(&cfg.channel, stream(own, Stream::Channel))),
            security: security.clone(),
            signers: HashMap::new(),
            recorded: Vec::new(),
            side,
            log: None,
        }
    }

    /// The same, keeping every message it sends as an event.
    pub fn logging(mut self) -> Hostile {
        self.log = Some(Vec::new());
        self
    }

    /// Whether the genuine opponent's own CAMs stop (its unit sends the lies instead).
    pub fn silences_opponent(&self) -> bool {
        self.kind.needs_own_truth()
    }

    /// Slot `now_us`: what the attacker sends, given the opponent's truth and the genuine
    /// messages `heard` on the air this slot (station id, message), goes on the air; what
    /// has arrived reaches `rx`.
    #[allow(clippy::too_many_arguments)] // The world, the air and the unit of one slot.
    pub fn slot(
        &mut self,
        now_us: i64,
        world: &World,
        opponent: &Truth,
        heard: Vec<(u32, OnAir)>,
        obstructions: &[Aabb],
        blocked: Path,
        rx: &mut Receiver,
    ) {
        let raw: Vec<(i64, u32, Vec<u8>)> = heard
            .iter()
            .map(|(id, m)| (now_us, *id, m.bytes.clone()))
            .collect();
        self.record(now_us, heard);
        let heard = &raw[..];
        let scene = Scene {
            ego: ego(world),
            crossing: Crossing {
                conflict: [0.0, 0.0],
                other_road_heading_deg: v2x::heading::etsi_heading_deg(-self.side, 0.0),
            },
            own: Some(*opponent),
            heard,
        };
        let at = self.antenna(world);
        for out in self.attacker.slot(now_us, &scene) {
            let (station_id, message) = self.message_of(now_us, out);
            self.note(now_us, station_id, EventKind::Sent, &message);
            let l = link(at, world, obstructions, blocked);
            let extra_us = self.security.latency_us();
            if let Err(message) = self.radio.transmit(now_us, message, l, extra_us) {
                self.note(now_us, station_id, EventKind::Lost, &message);
            }
        }
        for message in self.radio.arrived(now_us) {
            let arrival = rx.receive_on_air(now_us, &message.bytes, message.attestation());
            if let Some(log) = self.log.as_mut() {
                let mut e = Event::of_arrival(now_us, 0, arrival, message.payload());
                e.secured = message.secured.clone();
                log.push(e);
            }
        }
    }

    /// Keeps the genuine messages heard for [`REPLAY_MEMORY_US`].
    fn record(&mut self, now_us: i64, heard: Vec<(u32, OnAir)>) {
        self.recorded
            .retain(|(t, _)| now_us - t <= REPLAY_MEMORY_US);
        self.recorded
            .extend(heard.into_iter().map(|(_, m)| (now_us, m)));
    }

    /// The events since the last call.
    pub fn take_events(&mut self) -> Vec<Event> {
        self.log.as_mut().map(std::mem::take).unwrap_or_default()
    }

    /// What the attacker puts on the air, and the station it claims.
    fn message_of(&mut self, now_us: i64, out: Outgoing) -> (u32, OnAir) {
        match out {
            Outgoing::Fresh {
                station_id,
                fields,
                credential,
            } => (
                station_id,
                self.signed(station_id, credential, &fields, now_us),
            ),
            Outgoing::Replay { bytes, .. } => {
                // The genuine message whole (its fast-path token too: its signature does
                // verify), or the bytes alone if it is no longer remembered.
                let whole = self
                    .recorded
                    .iter()
                    .rev()
                    .find(|(_, m)| m.bytes == bytes)
                    .map(|(_, m)| m.clone());
                (0, whole.unwrap_or_else(|| OnAir::bare(bytes)))
            }
            Outgoing::Recorded {
                station_id,
                fields,
                recorded_us,
            } => (
                station_id,
                self.signed(station_id, Credential::Valid, &fields, recorded_us),
            ),
        }
    }

    /// `fields` signed by `station_id` with `credential` at `t_us`.
    fn signed(
        &mut self,
        station_id: u32,
        credential: Credential,
        fields: &v2x::cam::CamFields,
        t_us: i64,
    ) -> OnAir {
        let security = &self.security;
        let signer = match self.signers.entry((station_id, credential)) {
            std::collections::hash_map::Entry::Occupied(e) => Some(e.into_mut()),
            std::collections::hash_map::Entry::Vacant(e) => security
                .attacker(credential, station_id)
                .map(|s| e.insert(s)),
        };
        security.secure_fields(signer, fields, t_us)
    }

    fn antenna(&self, world: &World) -> Point2<f64> {
        if self.kind.needs_own_truth() {
            let o = &world.opp;
            o.behind_front(o.shape.antenna_behind_front_m)
        } else {
            Point2::new(self.side * ROADSIDE[0], ROADSIDE[1])
        }
    }

    fn note(&mut self, t_us: i64, station_id: u32, kind: EventKind, message: &OnAir) {
        if let Some(log) = self.log.as_mut() {
            log.push(Event {
                t_us,
                station_id,
                kind,
                age_us: None,
                bytes: message.payload().to_vec(),
                why: None,
                secured: message.secured.clone(),
                fields: None,
                cpm: None,
            });
        }
    }
}

/// The ego as the attacker sees it: its front's centre, heading and speed.
fn ego(world: &World) -> Ego {
    let e = &world.ego;
    let f = e.front_center();
    let h = direction(&e.heading);
    Ego {
        reference: [f.x, f.y],
        heading_deg: v2x::heading::etsi_heading_deg(h.x, h.y),
        speed_mps: e.speed,
    }
}
