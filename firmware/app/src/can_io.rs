//! The CAN boundary of the 10 ms task: receive the cycle's frames, decode, step, encode,
//! transmit.
//!
//! **Seam for `can_dbc`.** [`Codec`] is what the CAN database crate provides (take each
//! received frame, assemble the cycle's `Inputs`, encode the outputs). This crate has no
//! implementation of it, on purpose: nothing is stubbed. Until the board uses `can_dbc`, the
//! PIL replays recorded `Inputs` and calls [`Task::step`](crate::Task::step) and
//! [`Task::drive`](crate::Task::drive), exactly what [`can_cycle`] runs after decoding;
//! inserting the decoder changes only where the `Inputs` come from.

use crate::{LineError, Task};
use controller::io::{Inputs, Outputs};
use controller::time::Instant;
use embedded_can::nb::Can;
use embedded_can::Frame;
use embedded_hal::digital::OutputPin;

/// At most this many frames are taken from the bus per cycle, so a babbling node cannot
/// stretch the task past its deadline; the rest wait for the next cycle.
pub const MAX_FRAMES_PER_CYCLE: usize = 64;

/// Frames to and from the controller's types: implemented by `can_dbc` (its `Adapter` for
/// receiving, its `OutputEncoder` for sending), wrapped in a small type on the board.
pub trait Codec<F: Frame> {
    /// What [`Codec::encode`] hands back to transmit, in order.
    type Tx: IntoIterator<Item = F>;
    /// Takes one received frame at `now`; `false` when rejected (unknown id, bad length,
    /// E2E failure…), which the codec counts by reason.
    fn receive(&mut self, now: Instant, frame: &F) -> bool;
    /// The step's inputs at `now` from what has been received (timeouts are the codec's).
    fn inputs(&mut self, now: Instant) -> Inputs;
    /// The frames that carry this cycle's outputs.
    fn encode(&mut self, now: Instant, outputs: &Outputs) -> Self::Tx;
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

/// One cycle of the task on a CAN bus: take up to [`MAX_FRAMES_PER_CYCLE`] frames into the
/// codec, run [`Task::cycle`] on its inputs, transmit what it encodes.
pub fn can_cycle<C, K, B, L>(
    task: &mut Task<B, L>,
    can: &mut C,
    codec: &mut K,
    now: Instant,
) -> (Result<Outputs, LineError>, BusStats)
where
    C: Can,
    K: Codec<C::Frame>,
    B: OutputPin,
    L: OutputPin,
{
    let mut stats = receive(can, codec, now);
    let result = task.cycle(now, &codec.inputs(now));
    if let Ok(outputs) = &result {
        for frame in codec.encode(now, outputs) {
            if !transmit(can, &frame) {
                stats.tx_failed += 1;
            }
        }
    }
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

/// Queues `frame`; `false` when the controller could not take it now. A lower-priority frame
/// the controller hands back to make room is dropped: the controller's own frames must go.
fn transmit<C: Can>(can: &mut C, frame: &C::Frame) -> bool {
    can.transmit(frame).is_ok()
}
