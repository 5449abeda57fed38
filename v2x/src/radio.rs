//! A station's radio and the log of what became of its messages: the path a message takes
//! to the ego ([`Link`]), the messages on their way over the station's channel ([`Radio`]),
//! and each message's events ([`Event`]: sent, lost, received, refused, …). A CAM-sending
//! station ([`crate::chain`]), the roadside unit's CPM service ([`crate::roadside`]) and an
//! attacker's station each have their own radio; the on-board unit they all reach is the
//! case's one [`Receiver`](crate::receiver::Receiver).

use crate::cam::CamFields;
use crate::channel::{Channel, Delivery, Path};
use crate::cpm::CpmFields;
use crate::credentials::OnAir;
use crate::receiver::Arrival;
use crate::security::message::Secured;

/// The radio path between sender and receiver when a CAM is sent.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Link {
    /// Antenna to antenna (m).
    pub distance_m: f64,
    /// Line of sight, or what blocks it.
    pub path: Path,
}

/// What happened to a CAM.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EventKind {
    /// Generated and handed to the radio.
    Sent,
    /// Not delivered by the channel.
    Lost,
    /// Delivered to the on-board unit and decoded.
    Received,
    /// Delivered, but did not decode (never for our own CAMs; counted as the unit does).
    Malformed,
    /// Handed to the unit from outside the simulation (`sil run --inject`); the unit's
    /// verdict follows as its own event.
    Injected,
    /// Decoded, but older than the station's newest (logged for injected messages; counted
    /// for the SIL's own).
    Stale,
    /// A new station with the unit's table full.
    Full,
    /// Refused by the unit's defences (the event says why).
    Refused,
}

impl EventKind {
    /// The name in the CAM log (`sent`, `lost`, `received`, `malformed`, `injected`,
    /// `stale`, `full`).
    pub fn name(self) -> &'static str {
        match self {
            EventKind::Sent => "sent",
            EventKind::Lost => "lost",
            EventKind::Received => "received",
            EventKind::Malformed => "malformed",
            EventKind::Injected => "injected",
            EventKind::Stale => "stale",
            EventKind::Full => "full",
            EventKind::Refused => "refused",
        }
    }
}

/// One CAM event, for the timeline and the CAM log (kept only when logging).
#[derive(Clone, Debug, PartialEq)]
pub struct Event {
    /// When (SIL µs): the generation for `sent` and `lost`, the slot it reached the unit
    /// for `received`.
    pub t_us: i64,
    /// Station id.
    pub station_id: u32,
    /// What happened.
    pub kind: EventKind,
    /// Age on arrival (µs), `received` only.
    pub age_us: Option<i64>,
    /// The UPER bytes (the same for a CAM's `sent` and `received`).
    pub bytes: Vec<u8>,
    /// Why the unit refused it (`refused` only): the security layer's or a check's reason.
    pub why: Option<&'static str>,
    /// The secured message's parts, when it was signed (sent and received events).
    pub secured: Option<Box<Secured>>,
    /// What was meant to be sent (`sent` only).
    pub fields: Option<CamFields>,
    /// What a CPM was meant to carry (a CPM's `sent` only).
    pub cpm: Option<Box<CpmFields>>,
}

impl Event {
    /// The event of what the unit did with a message that arrived at `t_us` (`station_id`
    /// when it did not decode to one).
    pub fn of_arrival(t_us: i64, station_id: u32, arrival: Arrival, bytes: &[u8]) -> Event {
        let (kind, station_id, age_us) = match arrival {
            Arrival::Kept {
                station_id, age_us, ..
            }
            | Arrival::Perceived {
                station_id, age_us, ..
            } => (EventKind::Received, station_id, Some(age_us)),
            Arrival::Stale { station_id } => (EventKind::Stale, station_id, None),
            Arrival::Malformed => (EventKind::Malformed, station_id, None),
            Arrival::Full => (EventKind::Full, station_id, None),
            Arrival::Refused { station_id, .. } => (EventKind::Refused, station_id, None),
        };
        let why = match arrival {
            Arrival::Refused { why, .. } => Some(why.name()),
            _ => None,
        };
        Event {
            t_us,
            station_id,
            kind,
            age_us,
            bytes: bytes.to_vec(),
            why,
            secured: None,
            fields: None,
            cpm: None,
        }
    }

    /// Its event in the CAM log: the kind, and for a refused CAM why (`refused:signature`).
    pub fn label(&self) -> String {
        match self.why {
            Some(why) => format!("{}:{why}", self.kind.name()),
            None => self.kind.name().to_owned(),
        }
    }
}

/// A message on its way.
#[derive(Clone, Debug)]
struct InFlight {
    arrives_us: i64,
    message: OnAir,
}

/// A station's radio: its channel to the ego and the messages on their way.
#[derive(Clone, Debug)]
pub struct Radio {
    channel: Channel,
    in_flight: Vec<InFlight>,
}

impl Radio {
    /// A radio over `channel`.
    pub fn new(channel: Channel) -> Radio {
        Radio {
            channel,
            in_flight: Vec::new(),
        }
    }

    /// Sends `message` at `now_us` over `link`; it arrives after the channel's latency and
    /// `extra_us` (the unit's verification), or is handed back if the channel loses it.
    pub fn transmit(
        &mut self,
        now_us: i64,
        message: OnAir,
        link: Link,
        extra_us: i64,
    ) -> Result<(), OnAir> {
        match self.channel.transmit(link.distance_m, link.path) {
            Delivery::Lost => Err(message),
            Delivery::Received { latency_us } => {
                self.in_flight.push(InFlight {
                    arrives_us: now_us + latency_us.max(0) + extra_us,
                    message,
                });
                Ok(())
            }
        }
    }

    /// The messages that have arrived by `now_us`, in the order of their arrival.
    pub fn arrived(&mut self, now_us: i64) -> Vec<OnAir> {
        if self.in_flight.iter().all(|m| m.arrives_us > now_us) {
            return Vec::new();
        }
        self.in_flight.sort_by_key(|m| m.arrives_us);
        let due = self.in_flight.partition_point(|m| m.arrives_us <= now_us);
        self.in_flight.drain(..due).map(|m| m.message).collect()
    }
}
