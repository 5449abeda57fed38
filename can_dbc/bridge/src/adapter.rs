//! Frames in, [`Inputs`] out: the controller's receive side.
//!
//! Every frame passes one boundary check (id, length, CRC, signal ranges, alive counter, list
//! consistency); a frame that fails is counted by [`RejectReason`] and changes nothing, so it
//! can never reach the step. Messages that stay away longer than the configured number of
//! cycles time out: their fields become NaN (the controller's own "unusable" marker: no
//! triggering on an unknown ego state, no override on unknown driver inputs) and object lists
//! become empty.

use crate::e2e::{self, check_counter, CounterCheck};
use crate::frame::{pad8, standard_parts};
use crate::messages::{
    Class, DriverInputs, EgoMotion, EgoPose, HeadingConf, Message, SemiMajor, SemiMinor,
    SensorListHeader, SensorObjA, SensorObjB, SensorObjC, SpeedConf, V2xListHeader, V2xObjA,
    V2xObjB, V2xObjC, V2xObjCMessage, V2xObjD,
};
use crate::signal::DecodeError;
use crate::trig::sin_cos;
use controller::geometry::Vec2;
use controller::io::{
    DriverInputs as Driver, EgoState, Health, Inputs, ObjectClass, SensorObject, Timeouts,
    V2xObject,
};
use controller::io::{Ellipse, StationType, V2xMessage, V2xOrigin};
use controller::time::Instant;
use controller::{MAX_SENSOR_OBJECTS, MAX_V2X_OBJECTS};
use embedded_can::Frame;
use heapless::Vec;

/// Objects one list message block can carry (`NumObjects` ≤ 8, `ObjIndex` 0..=7).
pub const LIST_CAPACITY: usize = 8;

// The bus must carry the controller's full capacity, and no more than it can take.
const _: () = assert!(MAX_V2X_OBJECTS == LIST_CAPACITY && MAX_SENSOR_OBJECTS == LIST_CAPACITY);

/// Ranges of the confidence signals (ETSI TS 102 894-2 `HeadingConfidence`,
/// `SemiAxisLength`, `SpeedConfidence`): the largest value is what their `OutOfRange` code
/// decodes to (a confidence at least that large), the smallest (one LSB, "within") what the
/// encoder sends for a smaller confidence. Checked against the DBC in `tests/dbc_contract.rs`.
pub mod confidence_range {
    /// `V2xObjC.HeadingConf`, smallest (°).
    pub const HEADING_DEG_MIN: f32 = 0.1;
    /// `V2xObjC.HeadingConf`, largest (°).
    pub const HEADING_DEG_MAX: f32 = 12.5;
    /// `V2xObjD.SemiMajor` and `SemiMinor`, smallest (m).
    pub const SEMI_AXIS_MIN: f32 = 0.0;
    /// `V2xObjD.SemiMajor` and `SemiMinor`, largest (m).
    pub const SEMI_AXIS_MAX: f32 = 40.93;
    /// `V2xObjD.SpeedConf`, smallest (m/s).
    pub const SPEED_MIN: f32 = 0.01;
    /// `V2xObjD.SpeedConf`, largest (m/s).
    pub const SPEED_MAX: f32 = 1.25;
}

/// Why a frame was rejected (or, for `Timeout`, why a message is no longer used).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RejectReason {
    /// Not a standard data frame of a message the controller receives.
    UnknownId,
    /// Length differs from the message's DLC.
    WrongLength,
    /// CRC does not match data id and payload.
    Crc,
    /// Alive counter repeated, skipped, or not the open object list's.
    Counter,
    /// A signal's raw value is outside its range (and not its invalid value).
    Range,
    /// An object frame that belongs to no open list: no header, index ≥ count, or a duplicate.
    Inconsistent,
    /// The message was not received for longer than the timeout.
    Timeout,
}

impl core::fmt::Display for RejectReason {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            RejectReason::UnknownId => {
                "not a standard data frame of a message the controller receives"
            }
            RejectReason::WrongLength => "length differs from the message's DLC",
            RejectReason::Crc => "CRC does not match data id and payload",
            RejectReason::Counter => "alive counter repeated, skipped or not the open list's",
            RejectReason::Range => "a signal is outside its range and not its invalid value",
            RejectReason::Inconsistent => "object frame belongs to no open list",
            RejectReason::Timeout => "message not received for longer than the timeout",
        })
    }
}

impl core::error::Error for RejectReason {}

/// Rejections since the adapter was made, by reason (saturating).
///
/// ```
/// let c = brake_can_bridge::adapter::RejectCounters::default();
/// assert_eq!(c.rejected_frames(), 0);
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RejectCounters {
    /// Frames with an unknown id (or extended / remote frames).
    pub unknown_id: u32,
    /// Frames with a wrong length.
    pub wrong_length: u32,
    /// Frames with a bad CRC.
    pub crc: u32,
    /// Frames with a bad alive counter.
    pub counter: u32,
    /// Frames with a signal out of range.
    pub range: u32,
    /// Object frames belonging to no open list.
    pub inconsistent: u32,
    /// Times a message timed out (counted once per outage).
    pub timeout: u32,
    /// Object lists discarded because the next header came before they were complete.
    pub incomplete_lists: u32,
    /// Objects of complete lists dropped because a signal was at its invalid value.
    pub invalid_objects: u32,
}

impl RejectCounters {
    fn bump(&mut self, reason: RejectReason) {
        let c = match reason {
            RejectReason::UnknownId => &mut self.unknown_id,
            RejectReason::WrongLength => &mut self.wrong_length,
            RejectReason::Crc => &mut self.crc,
            RejectReason::Counter => &mut self.counter,
            RejectReason::Range => &mut self.range,
            RejectReason::Inconsistent => &mut self.inconsistent,
            RejectReason::Timeout => &mut self.timeout,
        };
        *c = c.saturating_add(1);
    }

    /// Frames rejected by [`Adapter::receive`], all reasons.
    pub fn rejected_frames(&self) -> u32 {
        [
            self.unknown_id,
            self.wrong_length,
            self.crc,
            self.counter,
            self.range,
            self.inconsistent,
        ]
        .iter()
        .fold(0u32, |a, b| a.saturating_add(*b))
    }
}

/// What the brake request reports about the controller (`FaultState`), the enum generated
/// from the DBC's value table: the worse of the adapter's view of its input messages
/// ([`Adapter::fault_state`]) and the controller's own health ([`fault_state_of`]).
pub use crate::messages::FaultState;

/// The `FaultState` that reports the controller's health (`controller::fail_safe`): the same
/// three levels. (A function, not `From`: both types are foreign to this crate.)
///
/// ```
/// use brake_can_bridge::{adapter::fault_state_of, FaultState};
/// use controller::io::Health;
/// assert_eq!(fault_state_of(Health::Fault), FaultState::Fault);
/// assert_eq!(FaultState::Degraded.max(fault_state_of(Health::Ok)), FaultState::Degraded);
/// ```
pub const fn fault_state_of(health: Health) -> FaultState {
    match health {
        Health::Ok => FaultState::Ok,
        Health::Degraded => FaultState::Degraded,
        Health::Fault => FaultState::Fault,
    }
}

/// Adapter settings.
///
/// ```
/// let cfg = brake_can_bridge::adapter::AdapterConfig::default();
/// assert_eq!((cfg.timeout_cycles, cfg.max_counter_jump), (3, 2));
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct AdapterConfig {
    /// A message times out once more than this many of its cycles pass without a valid frame.
    pub timeout_cycles: u32,
    /// Largest accepted alive-counter step: 2 (the default) accepts the frame after one lost
    /// frame; a larger step rejects that frame and re-synchronises on it. With 1, every lost
    /// frame costs the next one too, and two losses two cycles apart make a four-cycle gap —
    /// a timeout: under 1 % frame loss a quarter of the fault sweep's cases then saw a
    /// `Fault` (`sil faults`).
    pub max_counter_jump: u8,
}

impl Default for AdapterConfig {
    fn default() -> Self {
        AdapterConfig {
            timeout_cycles: 3,
            max_counter_jump: 2,
        }
    }
}

impl AdapterConfig {
    fn timeout_us(&self, cycle_ms: u32) -> i64 {
        i64::from(self.timeout_cycles).saturating_mul(i64::from(cycle_ms) * 1000)
    }
}

/// Reception state shared by single messages and list headers.
#[derive(Clone, Copy, Debug, Default)]
struct Freshness {
    counter: Option<u8>,
    last_rx: Option<Instant>,
    timed_out: bool,
}

impl Freshness {
    fn fresh(&self, now: Instant, timeout_us: i64) -> bool {
        self.last_rx
            .is_some_and(|t| now.micros().saturating_sub(t.micros()) <= timeout_us)
    }

    /// Alive-counter check; a skipped counter re-synchronises the reference. The reference
    /// outlives a timeout: a sender whose counter is stuck stays refused (and timed out)
    /// instead of being taken afresh once per timeout; one that comes back after an outage
    /// loses one frame to the re-synchronisation, as after a lost frame.
    fn check(&mut self, counter: u8, max_jump: u8) -> bool {
        match check_counter(self.counter, counter, max_jump) {
            CounterCheck::Initial | CounterCheck::Ok => true,
            CounterCheck::Repeated => false,
            CounterCheck::Skipped => {
                self.counter = Some(counter);
                false
            }
        }
    }

    fn accept(&mut self, now: Instant, counter: u8) {
        self.counter = Some(counter);
        self.last_rx = Some(now);
        self.timed_out = false;
    }

    /// Whether usable now; counts a timeout once when a received message goes stale.
    fn poll(&mut self, now: Instant, timeout_us: i64, counters: &mut RejectCounters) -> bool {
        let fresh = self.fresh(now, timeout_us);
        if !fresh && self.last_rx.is_some() && !self.timed_out {
            self.timed_out = true;
            counters.bump(RejectReason::Timeout);
        }
        fresh
    }
}

/// A single cyclic message: the last accepted value and its freshness.
#[derive(Clone, Copy, Debug)]
struct Slot<M> {
    msg: Option<M>,
    rx: Freshness,
}

impl<M> Default for Slot<M> {
    fn default() -> Self {
        Slot {
            msg: None,
            rx: Freshness::default(),
        }
    }
}

/// One part (A or B) of an object in a list.
trait ListPart: Copy {
    fn obj_index(&self) -> u8;
    fn counter(&self) -> u8;
}

macro_rules! list_part {
    ($($t:ty),*) => {$(
        impl ListPart for $t {
            fn obj_index(&self) -> u8 {
                <$t>::obj_index(self)
            }
            fn counter(&self) -> u8 {
                <$t>::alive_counter(self)
            }
        }
    )*};
}
list_part!(SensorObjA, SensorObjB, SensorObjC, V2xObjA, V2xObjB, V2xObjC, V2xObjD);

/// The part a list does not have (the sensor list's D): never received.
#[derive(Clone, Copy)]
enum NoPart {}

impl ListPart for NoPart {
    fn obj_index(&self) -> u8 {
        match *self {}
    }
    fn counter(&self) -> u8 {
        match *self {}
    }
}

/// The two object lists differ in their frames and object type only. A and B make an
/// object; C and D are optional details, filled in when they arrive in the same list.
trait ListKind {
    type A: ListPart;
    type B: ListPart;
    type C: ListPart;
    type D: ListPart;
    type Object: Copy;
    /// The object with unknown details, or `None` when a signal is at its invalid value.
    fn object(a: &Self::A, b: &Self::B, cycle: Instant) -> Option<Self::Object>;
    /// Fills the details part C carries.
    fn with_c(o: &mut Self::Object, c: &Self::C);
    /// Fills the details part D carries.
    fn with_d(o: &mut Self::Object, d: &Self::D);
}

/// The controller's class of an object's `Class` (invalid: `Unknown`).
fn class_of(class: Option<Class>) -> ObjectClass {
    match class {
        Some(Class::Car) => ObjectClass::Car,
        Some(Class::Truck) => ObjectClass::Truck,
        Some(Class::Motorcycle) => ObjectClass::Motorcycle,
        Some(Class::Bicycle) => ObjectClass::Bicycle,
        Some(Class::Pedestrian) => ObjectClass::Pedestrian,
        Some(Class::Unknown) | None => ObjectClass::Unknown,
    }
}

macro_rules! list_kind {
    ($kind:ident, $a:ty, $b:ty, $c:ty, $d:ty, $with_c:path, $with_d:path, $obj:ident { $($detail:ident: $value:expr),* }) => {
        struct $kind;
        impl ListKind for $kind {
            type A = $a;
            type B = $b;
            type C = $c;
            type D = $d;
            type Object = $obj;
            fn with_c(o: &mut $obj, c: &$c) {
                $with_c(o, c)
            }
            fn with_d(o: &mut $obj, d: &$d) {
                $with_d(o, d)
            }
            fn object(a: &$a, b: &$b, cycle: Instant) -> Option<$obj> {
                let age_us = i64::from(a.age()?) * 1000;
                Some($obj {
                    id: u16::from(b.obj_id()?),
                    timestamp: Instant::from_micros(cycle.micros().saturating_sub(age_us)),
                    position: Vec2::new(a.pos_x()?, a.pos_y()?),
                    velocity: Vec2::new(b.vel_x()?, b.vel_y()?),
                    length: b.length()?,
                    width: b.width()?,
                    class: class_of(a.class()),
                    $($detail: $value,)*
                })
            }
        }
    };
}
list_kind!(
    SensorKind,
    SensorObjA,
    SensorObjB,
    SensorObjC,
    NoPart,
    sensor_details,
    no_details,
    SensorObject {
        accel: None,
        existence: None
    }
);
list_kind!(
    V2xKind,
    V2xObjA,
    V2xObjB,
    V2xObjC,
    V2xObjD,
    v2x_motion,
    v2x_confidence,
    V2xObject {
        motion: controller::io::ReportedMotion::UNKNOWN,
        confidence: controller::io::Confidence::UNKNOWN,
        origin: V2xOrigin::default()
    }
);

/// Radians per degree.
const RAD_PER_DEG: f32 = core::f32::consts::PI / 180.0;

/// The unit vector of an angle in degrees, counter-clockwise from +x.
fn unit_vector_deg(deg: f32) -> Vec2<f32> {
    let (sin, cos) = sin_cos(deg * RAD_PER_DEG);
    Vec2::new(cos, sin)
}

/// A confidence signal's value: in range as is, `OutOfRange` as the largest value (a
/// confidence at least that large), `Unavailable` as `None`.
fn confidence(value: Option<f32>, out_of_range: bool, max: f32) -> Option<f32> {
    if out_of_range {
        Some(max)
    } else {
        value
    }
}

/// `SensorObjC`: the tracker's acceleration and existence probability (% → 0…1).
fn sensor_details(o: &mut SensorObject, c: &SensorObjC) {
    o.accel = c.long_accel();
    o.existence = c.existence().map(|p| f32::from(p) / 100.0);
}

fn no_details<O>(_: &mut O, d: &NoPart) {
    match *d {}
}

/// `V2xObjC`: reported motion (° → rad), heading confidence and origin.
fn v2x_motion(o: &mut V2xObject, c: &V2xObjC) {
    o.motion.heading = c.heading().map(unit_vector_deg);
    o.motion.yaw_rate = c.yaw_rate().map(|r| r * RAD_PER_DEG);
    o.motion.accel = c.long_accel();
    let out_of_range = c.heading_conf_special() == Some(HeadingConf::OutOfRange);
    o.confidence.heading = confidence(
        c.heading_conf(),
        out_of_range,
        confidence_range::HEADING_DEG_MAX,
    )
    .map(|d| d * RAD_PER_DEG);
    o.origin = V2xOrigin {
        message: match c.message() {
            V2xObjCMessage::Cam => V2xMessage::Cam,
            V2xObjCMessage::Cpm => V2xMessage::Cpm,
        },
        // The bus table and the controller's enum are both TS 102 894-2's values 0–15.
        sender: StationType::from_value(c.station_type().raw()).unwrap_or_default(),
    };
}

/// `V2xObjD`: the position's confidence ellipse (needs both axes and the orientation) and the
/// speed confidence.
fn v2x_confidence(o: &mut V2xObject, d: &V2xObjD) {
    let max = confidence_range::SEMI_AXIS_MAX;
    let major = confidence(
        d.semi_major(),
        d.semi_major_special() == Some(SemiMajor::OutOfRange),
        max,
    );
    let minor = confidence(
        d.semi_minor(),
        d.semi_minor_special() == Some(SemiMinor::OutOfRange),
        max,
    );
    o.confidence.position = match (major, minor, d.major_orientation()) {
        (Some(semi_major), Some(semi_minor), Some(deg)) => Some(Ellipse {
            semi_major,
            semi_minor,
            major_axis: unit_vector_deg(deg),
        }),
        _ => None,
    };
    let out_of_range = d.speed_conf_special() == Some(SpeedConf::OutOfRange);
    o.confidence.speed = confidence(d.speed_conf(), out_of_range, confidence_range::SPEED_MAX);
}

/// A list being assembled: its header and the parts received so far. Once A and B of every
/// object are in, it is published and stays open for details (C, D) until the next header.
struct OpenList<K: ListKind> {
    counter: u8,
    count: u8,
    cycle: Instant,
    a: [Option<K::A>; LIST_CAPACITY],
    b: [Option<K::B>; LIST_CAPACITY],
    c: [Option<K::C>; LIST_CAPACITY],
    d: [Option<K::D>; LIST_CAPACITY],
    /// Published: where each index's object went in the published list (`None`: dropped).
    published: Option<[Option<u8>; LIST_CAPACITY]>,
}

impl<K: ListKind> OpenList<K> {
    fn parts(&self) -> impl Iterator<Item = (Option<&K::A>, Option<&K::B>)> {
        let n = usize::from(self.count);
        self.a
            .iter()
            .zip(self.b.iter())
            .take(n)
            .map(|(a, b)| (a.as_ref(), b.as_ref()))
    }

    fn complete(&self) -> bool {
        self.parts().all(|(a, b)| a.is_some() && b.is_some())
    }

    /// The index a part may fill: in range, belonging to this list, not yet received.
    fn slot<P: ListPart>(
        counter: u8,
        count: u8,
        slots: &mut [Option<P>; LIST_CAPACITY],
        part: &P,
    ) -> Result<usize, RejectReason> {
        if part.counter() != counter {
            return Err(RejectReason::Counter);
        }
        let i = usize::from(part.obj_index());
        match slots.get(i) {
            Some(None) if i < usize::from(count) => Ok(i),
            _ => Err(RejectReason::Inconsistent),
        }
    }
}

/// Assembles an object list; publishes it only when complete and consistent.
struct ListRx<K: ListKind> {
    header: Freshness,
    open: Option<OpenList<K>>,
    published: Vec<K::Object, LIST_CAPACITY>,
    complete: Freshness,
}

impl<K: ListKind> Default for ListRx<K> {
    fn default() -> Self {
        ListRx {
            header: Freshness::default(),
            open: None,
            published: Vec::new(),
            complete: Freshness::default(),
        }
    }
}

impl<K: ListKind> ListRx<K> {
    fn on_header(
        &mut self,
        now: Instant,
        counter: u8,
        count: Option<u8>,
        cfg: &Ctx,
        counters: &mut RejectCounters,
    ) -> Result<(), RejectReason> {
        let count = count.ok_or(RejectReason::Range)?;
        // A repeat of the open list's header (a duplicated frame) leaves that list alone.
        if self.open.as_ref().is_some_and(|o| o.counter == counter) {
            return Err(RejectReason::Counter);
        }
        if !self.header.check(counter, cfg.max_jump) {
            self.abandon(counters);
            return Err(RejectReason::Counter);
        }
        self.header.accept(now, counter);
        self.abandon(counters);
        self.open = Some(OpenList {
            counter,
            count,
            cycle: now,
            a: [None; LIST_CAPACITY],
            b: [None; LIST_CAPACITY],
            c: [None; LIST_CAPACITY],
            d: [None; LIST_CAPACITY],
            published: None,
        });
        self.try_publish(now, counters);
        Ok(())
    }

    fn abandon(&mut self, counters: &mut RejectCounters) {
        if self.open.take().is_some_and(|o| o.published.is_none()) {
            counters.incomplete_lists = counters.incomplete_lists.saturating_add(1);
        }
    }

    fn on_a(
        &mut self,
        now: Instant,
        a: K::A,
        counters: &mut RejectCounters,
    ) -> Result<(), RejectReason> {
        let open = self.unpublished()?;
        let i = OpenList::<K>::slot(open.counter, open.count, &mut open.a, &a)?;
        if let Some(s) = open.a.get_mut(i) {
            *s = Some(a);
        }
        self.try_publish(now, counters);
        Ok(())
    }

    fn on_b(
        &mut self,
        now: Instant,
        b: K::B,
        counters: &mut RejectCounters,
    ) -> Result<(), RejectReason> {
        let open = self.unpublished()?;
        let i = OpenList::<K>::slot(open.counter, open.count, &mut open.b, &b)?;
        if let Some(s) = open.b.get_mut(i) {
            *s = Some(b);
        }
        self.try_publish(now, counters);
        Ok(())
    }

    /// The open list while it still takes A and B parts (before it is published).
    fn unpublished(&mut self) -> Result<&mut OpenList<K>, RejectReason> {
        self.open
            .as_mut()
            .filter(|o| o.published.is_none())
            .ok_or(RejectReason::Inconsistent)
    }

    /// Part C of an object of the open list: kept for publication, or filled into the
    /// published object.
    fn on_c(&mut self, c: K::C) -> Result<(), RejectReason> {
        let open = self.open.as_mut().ok_or(RejectReason::Inconsistent)?;
        let i = OpenList::<K>::slot(open.counter, open.count, &mut open.c, &c)?;
        if let Some(s) = open.c.get_mut(i) {
            *s = Some(c);
        }
        if let Some(o) = Self::published_object(open, &mut self.published, i) {
            K::with_c(o, &c);
        }
        Ok(())
    }

    /// Part D, as [`Self::on_c`].
    fn on_d(&mut self, d: K::D) -> Result<(), RejectReason> {
        let open = self.open.as_mut().ok_or(RejectReason::Inconsistent)?;
        let i = OpenList::<K>::slot(open.counter, open.count, &mut open.d, &d)?;
        if let Some(s) = open.d.get_mut(i) {
            *s = Some(d);
        }
        if let Some(o) = Self::published_object(open, &mut self.published, i) {
            K::with_d(o, &d);
        }
        Ok(())
    }

    /// The published object of index `i` of `open`, if `open` is published and kept it.
    fn published_object<'a>(
        open: &OpenList<K>,
        published: &'a mut Vec<K::Object, LIST_CAPACITY>,
        i: usize,
    ) -> Option<&'a mut K::Object> {
        let at = open.published.as_ref()?.get(i).copied().flatten()?;
        published.get_mut(usize::from(at))
    }

    fn try_publish(&mut self, now: Instant, counters: &mut RejectCounters) {
        let Some(open) = self
            .open
            .as_mut()
            .filter(|o| o.published.is_none() && o.complete())
        else {
            return;
        };
        self.published.clear();
        let mut at = [None; LIST_CAPACITY];
        let details = open.c.iter().zip(open.d.iter());
        for ((slot, (a, b)), (c, d)) in at.iter_mut().zip(open.parts()).zip(details) {
            let object = a.zip(b).and_then(|(a, b)| K::object(a, b, open.cycle));
            match object {
                Some(mut o) => {
                    if let Some(c) = c {
                        K::with_c(&mut o, c);
                    }
                    if let Some(d) = d {
                        K::with_d(&mut o, d);
                    }
                    *slot = u8::try_from(self.published.len()).ok();
                    // Cannot fail: at most LIST_CAPACITY parts.
                    let _ = self.published.push(o);
                }
                None => counters.invalid_objects = counters.invalid_objects.saturating_add(1),
            }
        }
        open.published = Some(at);
        self.complete.accept(now, open.counter);
    }

    /// The published list into `out` (left empty when the list is not fresh): written in
    /// place, so the caller's `Inputs` is not assembled from by-value copies (stack).
    /// `false` when the list has timed out (or never arrived).
    fn poll_into(
        &mut self,
        now: Instant,
        timeout_us: i64,
        counters: &mut RejectCounters,
        out: &mut Vec<K::Object, LIST_CAPACITY>,
    ) -> bool {
        out.clear();
        let fresh = self.complete.poll(now, timeout_us, counters);
        if fresh {
            // Same capacity: cannot fail.
            let _ = out.extend_from_slice(&self.published);
        }
        fresh
    }
}

/// What the controller sends: on the bus, but never an input.
const OWN_MESSAGES: [u16; 2] = [
    crate::messages::BrakeRequest::ID,
    crate::messages::ControllerStatus::ID,
];

/// Settings resolved for one message's cycle.
struct Ctx {
    max_jump: u8,
}

/// The controller's receive side: feed it every frame, then take one [`Inputs`] per cycle.
///
/// ```
/// use brake_can_bridge::adapter::{Adapter, AdapterConfig};
/// use brake_can_bridge::encode::VehicleEncoder;
/// use controller::{io::Inputs, time::Instant};
///
/// let mut world = Inputs::default();
/// world.ego.speed = 10.0;
/// let mut bus = VehicleEncoder::new();
/// let mut adapter = Adapter::new(AdapterConfig::default());
/// let now = Instant::from_millis(10);
/// for frame in bus.encode_cycle(now, &world).unwrap() {
///     adapter.receive(now, &frame).unwrap();
/// }
/// let inputs = adapter.inputs(now);
/// assert!((inputs.ego.speed - 10.0).abs() <= 0.005);
/// assert_eq!(adapter.counters().rejected_frames(), 0);
/// ```
pub struct Adapter {
    cfg: AdapterConfig,
    ego_motion: Slot<EgoMotion>,
    ego_pose: Slot<EgoPose>,
    driver: Slot<DriverInputs>,
    sensor: ListRx<SensorKind>,
    v2x: ListRx<V2xKind>,
    counters: RejectCounters,
}

impl Adapter {
    /// An adapter that has received nothing: every input unavailable.
    pub fn new(cfg: AdapterConfig) -> Self {
        Adapter {
            cfg,
            ego_motion: Slot::default(),
            ego_pose: Slot::default(),
            driver: Slot::default(),
            sensor: ListRx::default(),
            v2x: ListRx::default(),
            counters: RejectCounters::default(),
        }
    }

    /// Rejection counters so far.
    pub fn counters(&self) -> &RejectCounters {
        &self.counters
    }

    /// Takes one received frame at time `now`; a rejected frame changes nothing but a counter.
    pub fn receive<F: Frame>(&mut self, now: Instant, frame: &F) -> Result<(), RejectReason> {
        let result = self.accept(now, frame);
        if let Err(reason) = result {
            self.counters.bump(reason);
        }
        result
    }

    fn ctx(&self) -> Ctx {
        Ctx {
            max_jump: self.cfg.max_counter_jump,
        }
    }

    fn accept<F: Frame>(&mut self, now: Instant, frame: &F) -> Result<(), RejectReason> {
        let (id, data) = standard_parts(frame).ok_or(RejectReason::UnknownId)?;
        // The frame's format from the generated match, not the messages' descriptions: those
        // need not be in the ECU's flash.
        let (dlc, protected) = Message::frame_format(id)
            .filter(|_| !OWN_MESSAGES.contains(&id))
            .ok_or(RejectReason::UnknownId)?;
        if data.len() != dlc {
            return Err(RejectReason::WrongLength);
        }
        let raw = pad8(data);
        // The CRC is checked before ranges: a corrupted frame is a CRC error.
        if protected && !e2e::crc_ok(id, &raw) {
            return Err(RejectReason::Crc);
        }
        // One range check of every signal, inside decode.
        let msg = Message::decode(id, data).map_err(|e| match e {
            DecodeError::UnknownId => RejectReason::UnknownId,
            DecodeError::WrongLength => RejectReason::WrongLength,
            DecodeError::Range { .. } => RejectReason::Range,
        })?;
        let ctx = self.ctx();
        let counter = e2e::counter(&raw);
        let c = &mut self.counters;
        match msg {
            Message::EgoMotion(m) => accept_single(&mut self.ego_motion, now, m, counter, &ctx),
            Message::EgoPose(m) => accept_single(&mut self.ego_pose, now, m, counter, &ctx),
            Message::DriverInputs(m) => accept_single(&mut self.driver, now, m, counter, &ctx),
            Message::SensorListHeader(h) => {
                self.sensor
                    .on_header(now, counter, h.num_objects(), &ctx, c)
            }
            Message::V2xListHeader(h) => self.v2x.on_header(now, counter, h.num_objects(), &ctx, c),
            Message::SensorObjA(a) => self.sensor.on_a(now, a, c),
            Message::SensorObjB(b) => self.sensor.on_b(now, b, c),
            Message::V2xObjA(a) => self.v2x.on_a(now, a, c),
            Message::V2xObjB(b) => self.v2x.on_b(now, b, c),
            Message::SensorObjC(p) => self.sensor.on_c(p),
            Message::V2xObjC(p) => self.v2x.on_c(p),
            Message::V2xObjD(p) => self.v2x.on_d(p),
            // The controller's own transmissions are not inputs.
            Message::BrakeRequest(_) | Message::ControllerStatus(_) => Err(RejectReason::UnknownId),
        }
    }

    /// The inputs of the step at `now`, from the latest accepted frames.
    ///
    /// Timed-out or invalid ego and driver signals are NaN; a timed-out object list is empty
    /// and flagged in [`Inputs::timeouts`] (the controller then knows it is lost, not empty).
    /// Object timestamps are the list cycle (header reception) minus each object's age.
    pub fn inputs(&mut self, now: Instant) -> Inputs {
        let mut inputs = Inputs::default();
        self.inputs_into(now, &mut inputs);
        inputs
    }

    /// [`Adapter::inputs`] written into `out`, every field of it: for a caller that keeps the
    /// cycle's one `Inputs` (1.3 KB) rather than take a copy by value (the ECU's task).
    ///
    /// ```
    /// use brake_can_bridge::adapter::{Adapter, AdapterConfig};
    /// use controller::io::Inputs;
    /// use controller::time::Instant;
    /// let mut adapter = Adapter::new(AdapterConfig::default());
    /// let mut out = Inputs::default();
    /// adapter.inputs_into(Instant::from_millis(0), &mut out);
    /// // Nothing received: the lists are timed out, the ego unavailable.
    /// assert!(out.timeouts.v2x && out.timeouts.sensor && out.ego.speed.is_nan());
    /// ```
    pub fn inputs_into(&mut self, now: Instant, out: &mut Inputs) {
        let cfg = self.cfg;
        let c = &mut self.counters;
        let motion = poll_single(
            &mut self.ego_motion,
            now,
            cfg.timeout_us(EgoMotion::CYCLE_TIME_MS),
            c,
        );
        let pose = poll_single(
            &mut self.ego_pose,
            now,
            cfg.timeout_us(EgoPose::CYCLE_TIME_MS),
            c,
        );
        let t = cfg.timeout_us(DriverInputs::CYCLE_TIME_MS);
        let driver = poll_single(&mut self.driver, now, t, c);
        out.ego = ego_state(motion.as_ref(), pose.as_ref());
        out.driver = driver_inputs(driver.as_ref());
        let t = self.cfg.timeout_us(V2xListHeader::CYCLE_TIME_MS);
        let v2x = !self.v2x.poll_into(now, t, c, &mut out.v2x);
        let t = self.cfg.timeout_us(SensorListHeader::CYCLE_TIME_MS);
        let sensor = !self.sensor.poll_into(now, t, c, &mut out.sensor);
        out.timeouts = Timeouts { v2x, sensor };
    }

    /// `Degraded` unless every input message is fresh at `now`.
    pub fn fault_state(&self, now: Instant) -> FaultState {
        let t = |ms| self.cfg.timeout_us(ms);
        let all_fresh = self.ego_motion.rx.fresh(now, t(EgoMotion::CYCLE_TIME_MS))
            && self.ego_pose.rx.fresh(now, t(EgoPose::CYCLE_TIME_MS))
            && self.driver.rx.fresh(now, t(DriverInputs::CYCLE_TIME_MS))
            && self
                .v2x
                .complete
                .fresh(now, t(V2xListHeader::CYCLE_TIME_MS))
            && self
                .sensor
                .complete
                .fresh(now, t(SensorListHeader::CYCLE_TIME_MS));
        if all_fresh {
            FaultState::Ok
        } else {
            FaultState::Degraded
        }
    }
}

fn accept_single<M: Copy>(
    slot: &mut Slot<M>,
    now: Instant,
    msg: M,
    counter: u8,
    ctx: &Ctx,
) -> Result<(), RejectReason> {
    if !slot.rx.check(counter, ctx.max_jump) {
        return Err(RejectReason::Counter);
    }
    slot.rx.accept(now, counter);
    slot.msg = Some(msg);
    Ok(())
}

fn poll_single<M: Copy>(
    slot: &mut Slot<M>,
    now: Instant,
    timeout_us: i64,
    counters: &mut RejectCounters,
) -> Option<M> {
    if slot.rx.poll(now, timeout_us, counters) {
        slot.msg
    } else {
        None
    }
}

fn or_nan(v: Option<f32>) -> f32 {
    v.unwrap_or(f32::NAN)
}

fn ego_state(motion: Option<&EgoMotion>, pose: Option<&EgoPose>) -> EgoState {
    let heading = pose.and_then(EgoPose::heading);
    let (sin, cos) = heading.map_or((f32::NAN, f32::NAN), sin_cos);
    EgoState {
        position: Vec2::new(
            or_nan(pose.and_then(EgoPose::pos_x)),
            or_nan(pose.and_then(EgoPose::pos_y)),
        ),
        heading: Vec2::new(cos, sin),
        speed: or_nan(motion.and_then(EgoMotion::speed)),
        accel: or_nan(motion.and_then(EgoMotion::long_accel)),
        yaw_rate: or_nan(motion.and_then(EgoMotion::yaw_rate)),
        steering_angle: or_nan(motion.and_then(EgoMotion::steering_angle)),
    }
}

fn driver_inputs(d: Option<&DriverInputs>) -> Driver {
    let pct = |v: Option<f32>| or_nan(v) * 0.01;
    Driver {
        accelerator: pct(d.and_then(DriverInputs::accel_pedal)),
        brake_pedal: pct(d.and_then(DriverInputs::brake_pedal)),
        steering_wheel_rate: or_nan(d.and_then(DriverInputs::steering_wheel_rate)),
    }
}
