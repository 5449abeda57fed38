//! The CAN boundary of the 10 ms task: receive the cycle's frames, decode, step, encode,
//! transmit.
//!
//! **Seam for `can_dbc`.** [`Codec`] is what the CAN database crate will implement (decode
//! each received frame into the cycle's `Inputs`, encode the brake request). This crate has
//! no implementation of it, on purpose: nothing is stubbed. Until `can_dbc` lands, the PIL
//! replays recorded `Inputs` and calls [`Task::cycle`](crate::Task::cycle) directly, which is
//! exactly what [`can_cycle`] calls after decoding; inserting the decoder changes only where
//! the `Inputs` come from.

use crate::{LineError, Task};
use controller::io::{BrakeRequest, Inputs, Outputs};
use controller::time::Instant;
use embedded_can::nb::Can;
use embedded_can::Frame;
use embedded_hal::digital::OutputPin;

/// At most this many frames are taken from the bus per cycle, so a babbling node cannot
/// stretch the task past its deadline; the rest wait for the next cycle.
pub const MAX_FRAMES_PER_CYCLE: usize = 64;

/// Frames to and from the controller's types: implemented by `can_dbc`.
pub trait Codec<F: Frame> {
    /// Prepares `inputs` for a new cycle (e.g. clears the object lists, keeps the last ego
    /// state until a newer one arrives).
    fn start_cycle(&mut self, inputs: &mut Inputs);
    /// Folds one received frame into `inputs`; `false` when the frame is not one the
    /// controller reads or does not decode (counted, not fatal).
    fn decode(&mut self, frame: &F, inputs: &mut Inputs) -> bool;
    /// The frame that carries `request`.
    fn encode(&mut self, request: &BrakeRequest) -> F;
}

/// What the bus did in one cycle.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct BusStats {
    /// Frames received and decoded.
    pub decoded: u16,
    /// Frames received that the codec did not take.
    pub ignored: u16,
    /// Receive errors reported by the controller (overrun, bus errors).
    pub rx_errors: u16,
    /// The request frame could not be queued for transmission this cycle.
    pub tx_failed: bool,
}

/// One cycle of the task on a CAN bus: drain up to [`MAX_FRAMES_PER_CYCLE`] frames into
/// `inputs` through `codec`, run [`Task::cycle`], transmit the request.
///
/// `inputs` lives across cycles so the codec decides what a cycle without a frame keeps.
pub fn can_cycle<C, K, B, L>(
    task: &mut Task<B, L>,
    can: &mut C,
    codec: &mut K,
    now: Instant,
    inputs: &mut Inputs,
) -> (Result<Outputs, LineError>, BusStats)
where
    C: Can,
    K: Codec<C::Frame>,
    B: OutputPin,
    L: OutputPin,
{
    let mut stats = receive(can, codec, inputs);
    let result = task.cycle(now, inputs);
    if let Ok(outputs) = &result {
        stats.tx_failed = !transmit(can, &codec.encode(&outputs.request));
    }
    (result, stats)
}

/// Drains the receive queue into `inputs`.
fn receive<C: Can, K: Codec<C::Frame>>(
    can: &mut C,
    codec: &mut K,
    inputs: &mut Inputs,
) -> BusStats {
    let mut stats = BusStats::default();
    codec.start_cycle(inputs);
    for _ in 0..MAX_FRAMES_PER_CYCLE {
        match can.receive() {
            Ok(frame) if codec.decode(&frame, inputs) => stats.decoded += 1,
            Ok(_) => stats.ignored += 1,
            Err(nb::Error::WouldBlock) => break,
            Err(nb::Error::Other(_)) => stats.rx_errors += 1,
        }
    }
    stats
}

/// Queues `frame`; `false` when the controller could not take it now. A lower-priority frame
/// the controller hands back to make room is dropped: the request is what must go out.
fn transmit<C: Can>(can: &mut C, frame: &C::Frame) -> bool {
    can.transmit(frame).is_ok()
}
