//! A seeded fault injector on the vehicle's side of the bus, in the spirit of smoltcp's
//! fault-injecting device: it sits between the vehicle encoders and the controller's adapter
//! ([`crate::CanLink::with_faults`]) and breaks what the controller receives, one fault at a
//! time, reproducibly from a seed.
//!
//! - Frame faults, each frame on its own with probability `p`: **dropped**, **delayed** by
//!   1…`max_cycles` whole cycles (it arrives later, before that cycle's own frames),
//!   **duplicated** (sent twice in a row), **bit-flipped** (one data bit of the 64, uniform).
//! - Message faults, from a [`Start`] on: a message **silent** for a duration, a sender's
//!   **alive counter frozen** (valid CRC, the same counter every cycle), the **ego speed
//!   frozen** at its last value (valid frames: a value fault the E2E cannot see).
//! - The **brake actuator not answering**: the brake system receives the requests but does
//!   not act on them ([`Injector::actuator_answers`]).
//!
//! [`FaultStats`] counts what was done, so a test can check that every corrupted frame was
//! rejected (each single bit flip by the CRC).

use crate::frame::{pad8, CanFrame};
use crate::messages::{
    DriverInputs, EgoMotion, EgoPose, SensorListHeader, SensorObjA, SensorObjB, SensorObjC,
    V2xListHeader, V2xObjA, V2xObjB, V2xObjC, V2xObjD,
};
use controller::io::{BrakeLevel, Inputs};
use controller::time::Instant;
use embedded_can::Frame;
use heapless::Vec;

/// Frames the delay line holds; beyond it a delayed frame is dropped (and counted so).
pub const DELAY_CAPACITY: usize = 128;

/// One input message, or a list with its object frames.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Message {
    /// `EgoMotion` (speed, acceleration, yaw rate, steering).
    EgoMotion,
    /// `EgoPose`.
    EgoPose,
    /// `DriverInputs`.
    DriverInputs,
    /// The sensor object list: its header and object frames.
    SensorList,
    /// The V2X object list: its header and object frames.
    V2xList,
}

impl Message {
    /// All of them.
    pub const ALL: [Message; 5] = [
        Message::EgoMotion,
        Message::EgoPose,
        Message::DriverInputs,
        Message::SensorList,
        Message::V2xList,
    ];

    /// Whether a frame with `id` belongs to this message.
    ///
    /// ```
    /// use brake_can_bridge::fault::Message;
    /// assert!(Message::SensorList.carries(0x201) && !Message::SensorList.carries(0x301));
    /// ```
    pub fn carries(self, id: u16) -> bool {
        let ids: &[u16] = match self {
            Message::EgoMotion => &[EgoMotion::ID],
            Message::EgoPose => &[EgoPose::ID],
            Message::DriverInputs => &[DriverInputs::ID],
            Message::SensorList => &[
                SensorListHeader::ID,
                SensorObjA::ID,
                SensorObjB::ID,
                SensorObjC::ID,
            ],
            Message::V2xList => &[
                V2xListHeader::ID,
                V2xObjA::ID,
                V2xObjB::ID,
                V2xObjC::ID,
                V2xObjD::ID,
            ],
        };
        ids.contains(&id)
    }

    /// Its name in reports (`ego_motion`, `sensor_list`, …).
    pub fn name(self) -> &'static str {
        match self {
            Message::EgoMotion => "ego_motion",
            Message::EgoPose => "ego_pose",
            Message::DriverInputs => "driver_inputs",
            Message::SensorList => "sensor_list",
            Message::V2xList => "v2x_list",
        }
    }
}

/// When a message fault begins.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Start {
    /// At this time.
    At(Instant),
    /// This long after the brake system first receives a brake request (mid-intervention);
    /// never in a case without one.
    AfterFirstRequest {
        /// Delay after the first request (ms).
        ms: u32,
    },
}

/// The fault one injector applies.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Fault {
    /// Nothing: frames pass unchanged.
    None,
    /// Each frame lost with probability `p`.
    Drop {
        /// Probability per frame.
        p: f32,
    },
    /// Each frame held back 1…`max_cycles` cycles (uniform) with probability `p`.
    Delay {
        /// Probability per frame.
        p: f32,
        /// Longest delay (cycles, ≥ 1).
        max_cycles: u8,
    },
    /// Each frame sent twice in a row with probability `p`.
    Duplicate {
        /// Probability per frame.
        p: f32,
    },
    /// One uniformly chosen data bit of each frame flipped with probability `p`.
    BitFlip {
        /// Probability per frame.
        p: f32,
    },
    /// `message` not sent for `duration_ms` from `from` on.
    Silence {
        /// The message.
        message: Message,
        /// Beginning.
        from: Start,
        /// Duration (ms).
        duration_ms: u32,
    },
    /// `message`'s alive counter stuck from `from` on (the CRC stays valid).
    FrozenCounter {
        /// The message.
        message: Message,
        /// Beginning.
        from: Start,
    },
    /// The ego speed stuck at its value at `from` (valid frames).
    FrozenSpeed {
        /// Beginning.
        from: Start,
    },
    /// The brake actuator ignores every request from `from` on.
    ActuatorDead {
        /// Beginning.
        from: Start,
    },
}

/// What the injector did (saturating counts).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FaultStats {
    /// Frames the vehicle sent.
    pub frames: u32,
    /// Frames dropped (including delayed frames the delay line could not hold).
    pub dropped: u32,
    /// Frames delayed.
    pub delayed: u32,
    /// Extra copies sent.
    pub duplicated: u32,
    /// Frames with a bit flipped.
    pub flipped: u32,
    /// Frames not sent during a silence.
    pub silenced: u32,
    /// Frames sent with a frozen counter.
    pub counter_frozen: u32,
    /// Cycles whose ego speed was frozen.
    pub speed_frozen: u32,
    /// Cycles in which the actuator ignored a brake request.
    pub requests_ignored: u32,
}

/// SplitMix64: small, fast, and the same sequence on every target.
#[derive(Clone, Copy, Debug)]
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    fn unit(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }

    fn chance(&mut self, p: f32) -> bool {
        self.unit() < p
    }

    /// Uniform in 0..n (n ≥ 1).
    fn below(&mut self, n: u32) -> u32 {
        ((self.next_u64() >> 32) % u64::from(n.max(1))) as u32
    }
}

/// The injector of one case.
///
/// ```
/// use brake_can_bridge::fault::{Fault, Injector};
/// use brake_can_bridge::encode::VehicleEncoder;
/// use controller::{io::Inputs, time::Instant};
/// let mut inj = Injector::new(Fault::Drop { p: 1.0 }, 7);
/// let now = Instant::from_millis(0);
/// let frames = VehicleEncoder::new().encode_cycle(now, &Inputs::default()).unwrap();
/// let mut passed = 0;
/// inj.pass(now, &frames, |_| passed += 1);
/// assert_eq!((passed, inj.stats().dropped as usize), (0, frames.len()));
/// ```
#[derive(Clone, Debug)]
pub struct Injector {
    fault: Fault,
    rng: Rng,
    cycle: u32,
    delayed: Vec<(u32, CanFrame), DELAY_CAPACITY>,
    first_request: Option<Instant>,
    /// The counter a frozen message keeps, per frame id, once its fault has begun.
    frozen_counters: Vec<(u16, u8), 8>,
    frozen_speed: Option<f32>,
    stats: FaultStats,
}

impl Injector {
    /// An injector of `fault` whose random choices follow `seed`.
    pub fn new(fault: Fault, seed: u64) -> Self {
        Injector {
            fault,
            rng: Rng(seed),
            cycle: 0,
            delayed: Vec::new(),
            first_request: None,
            frozen_counters: Vec::new(),
            frozen_speed: None,
            stats: FaultStats::default(),
        }
    }

    /// The fault.
    pub fn fault(&self) -> Fault {
        self.fault
    }

    /// What it did so far.
    pub fn stats(&self) -> &FaultStats {
        &self.stats
    }

    /// When a fault that starts at `from` begins (not known yet before the first request).
    fn begin(&self, from: Start) -> Option<Instant> {
        match from {
            Start::At(t) => Some(t),
            Start::AfterFirstRequest { ms } => self
                .first_request
                .map(|t| Instant::from_micros(t.micros().saturating_add(i64::from(ms) * 1000))),
        }
    }

    /// Whether a fault that starts at `from` is active at `now`.
    fn started(&self, from: Start, now: Instant) -> bool {
        self.begin(from).is_some_and(|t| now >= t)
    }

    /// The world's view before it is encoded: a frozen ego speed replaces the real one.
    pub fn world(&mut self, now: Instant, inputs: &mut Inputs) {
        if let Fault::FrozenSpeed { from } = self.fault {
            if self.started(from, now) {
                let v = *self.frozen_speed.get_or_insert(inputs.ego.speed);
                inputs.ego.speed = v;
                self.stats.speed_frozen = self.stats.speed_frozen.saturating_add(1);
            }
        }
    }

    /// Passes the cycle's `frames` at `now` to `out` as the faulty bus delivers them: first
    /// the delayed frames now due, then this cycle's, each with its fault applied.
    pub fn pass(&mut self, now: Instant, frames: &[CanFrame], mut out: impl FnMut(&CanFrame)) {
        let cycle = self.cycle;
        self.cycle = self.cycle.wrapping_add(1);
        let mut i = 0;
        while i < self.delayed.len() {
            match self.delayed.get(i) {
                Some(&(due, f)) if due <= cycle => {
                    self.delayed.remove(i);
                    out(&f);
                }
                _ => i += 1,
            }
        }
        for f in frames {
            self.stats.frames = self.stats.frames.saturating_add(1);
            self.one(now, cycle, f, &mut out);
        }
    }

    fn one(&mut self, now: Instant, cycle: u32, f: &CanFrame, out: &mut impl FnMut(&CanFrame)) {
        let id = f.standard_data_id().unwrap_or(0);
        match self.fault {
            Fault::Drop { p } if self.rng.chance(p) => {
                self.stats.dropped = self.stats.dropped.saturating_add(1);
            }
            Fault::Delay { p, max_cycles } if self.rng.chance(p) => {
                let due = cycle.saturating_add(1 + self.rng.below(u32::from(max_cycles.max(1))));
                if self.delayed.push((due, *f)).is_ok() {
                    self.stats.delayed = self.stats.delayed.saturating_add(1);
                } else {
                    self.stats.dropped = self.stats.dropped.saturating_add(1);
                }
            }
            Fault::Duplicate { p } if self.rng.chance(p) => {
                self.stats.duplicated = self.stats.duplicated.saturating_add(1);
                out(f);
                out(f);
            }
            Fault::BitFlip { p } if self.rng.chance(p) => {
                let bit = self.rng.below(64) as usize;
                let mut data = pad8(f.data());
                if let Some(byte) = data.get_mut(bit / 8) {
                    *byte ^= 1 << (bit % 8);
                }
                self.stats.flipped = self.stats.flipped.saturating_add(1);
                out(&CanFrame::from_parts(id, &data, f.data().len()));
            }
            Fault::Silence {
                message,
                from,
                duration_ms,
            } if message.carries(id) && self.silent(from, duration_ms, now) => {
                self.stats.silenced = self.stats.silenced.saturating_add(1);
            }
            Fault::FrozenCounter { message, from }
                if message.carries(id) && self.started(from, now) =>
            {
                let mut data = pad8(f.data());
                let counter = match self.frozen_counters.iter().find(|(i, _)| *i == id) {
                    Some(&(_, c)) => c,
                    None => {
                        let c = crate::e2e::counter(&data);
                        let _ = self.frozen_counters.push((id, c));
                        c
                    }
                };
                crate::e2e::seal(id, &mut data, counter);
                self.stats.counter_frozen = self.stats.counter_frozen.saturating_add(1);
                out(&CanFrame::from_parts(id, &data, f.data().len()));
            }
            _ => out(f),
        }
    }

    fn silent(&self, from: Start, duration_ms: u32, now: Instant) -> bool {
        self.begin(from).is_some_and(|b| {
            now >= b && now.micros() < b.micros().saturating_add(i64::from(duration_ms) * 1000)
        })
    }

    /// Tells the injector the request the brake system received at `now` (it starts the
    /// faults that wait for the first request).
    pub fn observe_request(&mut self, now: Instant, level: BrakeLevel) {
        if level != BrakeLevel::None && self.first_request.is_none() {
            self.first_request = Some(now);
        }
    }

    /// Whether the brake actuator acts on the request it receives at `now` (counts the
    /// ignored ones).
    pub fn actuator_answers(&mut self, now: Instant, level: BrakeLevel) -> bool {
        match self.fault {
            Fault::ActuatorDead { from } if self.started(from, now) => {
                if level != BrakeLevel::None {
                    self.stats.requests_ignored = self.stats.requests_ignored.saturating_add(1);
                }
                false
            }
            _ => true,
        }
    }
}
