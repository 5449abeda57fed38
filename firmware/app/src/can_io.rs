//! The CAN boundary of the 10 ms task: receive the cycle's frames, decode, step, encode,
//! transmit.
//!
//! [`Codec`] is the frame boundary (take each received frame, assemble the cycle's `Inputs`,
//! encode the outputs); [`DbcCodec`] implements it with `can_dbc` (its `Adapter` and
//! `OutputEncoder`). [`can_cycle`] is the whole cycle; [`can_cycle_metered`] the same with a
//! [`Meter`] around each phase, so a board can count what decoding, `step` and encoding cost.

use crate::{LineError, Scalar, Task};
use brake_can_bridge::adapter::{Adapter, AdapterConfig, RejectCounters};
use brake_can_bridge::encode::OutputEncoder;
use controller::io::{Inputs, Outputs};
use controller::time::Instant;
use embedded_can::nb::Can;
use embedded_can::Frame;
use embedded_hal::digital::OutputPin;

/// At most this many frames are taken from the bus per cycle, so a babbling node cannot
/// stretch the task past its deadline; the rest wait for the next cycle. The database's full
/// capacity is 61 input frames per cycle.
pub const MAX_FRAMES_PER_CYCLE: usize = 64;

/// Frames the controller transmits per cycle: `BrakeRequest` and `ControllerStatus`.
pub const TX_FRAMES: usize = 2;

/// Frames to and from the controller's types.
pub trait Codec<F: Frame> {
    /// What [`Codec::encode`] hands back to transmit, in order.
    type Tx: IntoIterator<Item = F>;
    /// Takes one received frame at `now`; `false` when rejected (unknown id, bad length,
    /// E2E failure…), which the codec counts by reason.
    fn receive(&mut self, now: Instant, frame: &F) -> bool;
    /// The step's inputs at `now` from what has been received (timeouts are the codec's),
    /// into `out`: the cycle keeps one `Inputs` for the step (1.3 KB), and a copy of one
    /// handed back by value through the meter's closure would sit beside it in the cycle's
    /// stack frame, under the step's.
    fn inputs(&mut self, now: Instant, out: &mut Inputs);
    /// The frames that carry this cycle's outputs.
    fn encode(&mut self, now: Instant, outputs: &Outputs) -> Self::Tx;
}

/// The controller's side of the CAN database: `can_dbc`'s `Adapter` receives, its
/// `OutputEncoder` sends `BrakeRequest` and `ControllerStatus` with the adapter's
/// `FaultState` — the same calls, in the same order, as the SIL's `CanLink`.
pub struct DbcCodec {
    adapter: Adapter,
    tx: OutputEncoder,
    encode_errors: u32,
}

impl DbcCodec {
    /// A codec that has received nothing (every input unavailable, counter 0).
    pub fn new(cfg: AdapterConfig) -> Self {
        DbcCodec {
            adapter: Adapter::new(cfg),
            tx: OutputEncoder::new(),
            encode_errors: 0,
        }
    }

    /// Back to [`DbcCodec::new`]'s state (a new case). Not inlined: the new codec (about
    /// 1.2 KiB) is built in this call's frame, not in the caller's for the rest of its life.
    #[inline(never)]
    pub fn reset(&mut self, cfg: AdapterConfig) {
        *self = DbcCodec::new(cfg);
    }

    /// The adapter's rejections, by reason.
    pub fn counters(&self) -> &RejectCounters {
        self.adapter.counters()
    }

    /// Cycles whose outputs the database could not carry (nothing was sent for them).
    pub fn encode_errors(&self) -> u32 {
        self.encode_errors
    }
}

impl<F: Frame> Codec<F> for DbcCodec {
    type Tx = heapless::Vec<F, TX_FRAMES>;

    fn receive(&mut self, now: Instant, frame: &F) -> bool {
        self.adapter.receive(now, frame).is_ok()
    }

    fn inputs(&mut self, now: Instant, out: &mut Inputs) {
        self.adapter.inputs_into(now, out);
    }

    /// Both frames, or none: a request the database cannot carry (NaN, out of range) must not
    /// go out as some other request.
    fn encode(&mut self, now: Instant, outputs: &Outputs) -> Self::Tx {
        let fault = self.adapter.fault_state(now);
        let mut tx = heapless::Vec::new();
        match self.tx.encode(outputs, fault) {
            Ok(frames) => {
                for f in [frames.brake_request, frames.status] {
                    if let Some(f) = F::new(f.id(), f.data()) {
                        let _ = tx.push(f); // cannot fail: TX_FRAMES frames
                    }
                }
            }
            Err(_) => self.encode_errors = self.encode_errors.saturating_add(1),
        }
        tx
    }
}

/// What the bus did in one cycle.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct BusStats {
    /// Frames received and accepted.
    pub accepted: u16,
    /// Frames received that the codec rejected.
    pub rejected: u16,
    /// Receive errors reported by the CAN controller (overrun, bus errors).
    pub rx_errors: u16,
    /// Frames that could not be queued for transmission this cycle.
    pub tx_failed: u16,
}

/// The three measured phases of a cycle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Phase {
    /// Drain the receive queue into the codec and take the step's inputs (decode).
    Receive,
    /// `Controller::step`.
    Step,
    /// Encode the outputs and queue the frames (encode).
    Transmit,
}

/// Runs each phase of [`can_cycle_metered`], e.g. between two readings of a cycle counter.
pub trait Meter {
    /// Runs `f`, the whole of `phase`.
    fn measure<R>(&mut self, phase: Phase, f: impl FnOnce() -> R) -> R;
}

/// Measures nothing.
pub struct Unmetered;

impl Meter for Unmetered {
    fn measure<R>(&mut self, _: Phase, f: impl FnOnce() -> R) -> R {
        f()
    }
}

/// One cycle of the task on a CAN bus: take up to [`MAX_FRAMES_PER_CYCLE`] frames into the
/// codec, step on its inputs, transmit what it encodes, drive the lines.
pub fn can_cycle<C, K, B, L, S>(
    task: &mut Task<B, L, S>,
    can: &mut C,
    codec: &mut K,
    now: Instant,
) -> (Result<Outputs, LineError>, BusStats)
where
    C: Can,
    K: Codec<C::Frame>,
    B: OutputPin,
    L: OutputPin,
    S: Scalar,
{
    can_cycle_metered(task, can, codec, now, &mut Unmetered)
}

/// [`can_cycle`] with `meter` around each [`Phase`]. The frames go out before the lines are
/// driven, and whatever the lines do: a failed lamp must not hold back the brake request.
pub fn can_cycle_metered<C, K, B, L, S, M>(
    task: &mut Task<B, L, S>,
    can: &mut C,
    codec: &mut K,
    now: Instant,
    meter: &mut M,
) -> (Result<Outputs, LineError>, BusStats)
where
    C: Can,
    K: Codec<C::Frame>,
    B: OutputPin,
    L: OutputPin,
    S: Scalar,
    M: Meter,
{
    let mut inputs = Inputs::default();
    let mut stats = meter.measure(Phase::Receive, || {
        let stats = receive(can, codec, now);
        codec.inputs(now, &mut inputs);
        stats
    });
    let outputs = meter.measure(Phase::Step, || task.step(now, &inputs));
    stats.tx_failed = meter.measure(Phase::Transmit, || send(can, codec, now, &outputs));
    let result = task.drive(&outputs).map(|()| outputs);
    (result, stats)
}

/// Drains the receive queue into the codec.
fn receive<C: Can, K: Codec<C::Frame>>(can: &mut C, codec: &mut K, now: Instant) -> BusStats {
    let mut stats = BusStats::default();
    for _ in 0..MAX_FRAMES_PER_CYCLE {
        match can.receive() {
            Ok(frame) if codec.receive(now, &frame) => stats.accepted += 1,
            Ok(_) => stats.rejected += 1,
            Err(nb::Error::WouldBlock) => break,
            Err(nb::Error::Other(_)) => stats.rx_errors += 1,
        }
    }
    stats
}

/// Encodes and queues the cycle's frames; returns how many could not be queued.
fn send<C: Can, K: Codec<C::Frame>>(
    can: &mut C,
    codec: &mut K,
    now: Instant,
    outputs: &Outputs,
) -> u16 {
    let mut failed = 0;
    for frame in codec.encode(now, outputs) {
        if !transmit(can, &frame) {
            failed += 1;
        }
    }
    failed
}

/// Queues `frame`; `false` when the controller could not take it now. A lower-priority frame
/// the controller hands back to make room is dropped: the controller's own frames must go.
fn transmit<C: Can>(can: &mut C, frame: &C::Frame) -> bool {
    can.transmit(frame).is_ok()
}
