//! The brake system's side: `BrakeRequest` frames back into a
//! [`controller::io::BrakeRequest`], with the same E2E and timeout checks as the adapter.

use crate::adapter::{FaultState, RejectReason};
use crate::e2e::{self, check_counter, CounterCheck};
use crate::frame::{pad8, standard_parts};
use crate::messages::{BrakeRequest, Stage};
use controller::io::{BrakeLevel, BrakeRequest as Request};
use controller::time::Instant;
use embedded_can::Frame;

/// A decoded brake request and the controller's reported input health.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Command {
    /// The request.
    pub request: Request,
    /// `FaultState`.
    pub fault: FaultState,
}

/// Decodes one `BrakeRequest` frame without counter state: id, length, CRC, ranges.
///
/// An invalid `Stage`, deceleration or jerk is rejected as `Range`: the brake system must fall
/// back to its own safe state rather than guess.
///
/// ```
/// use brake_can_bridge::{actuator::decode, adapter::FaultState, encode::encode_outputs};
/// use controller::io::{BrakeLevel, BrakeRequest, Diagnostics, Outputs};
/// let req = BrakeRequest { level: BrakeLevel::Partial, target_decel: 4.0, jerk: 45.0 };
/// let out = Outputs { request: req, diagnostics: Diagnostics::default() };
/// let f = encode_outputs(&out, FaultState::Ok, 0).unwrap().brake_request;
/// assert_eq!(decode(&f).unwrap().request, req);
/// ```
pub fn decode<F: Frame>(frame: &F) -> Result<Command, RejectReason> {
    let (id, data) = standard_parts(frame).ok_or(RejectReason::UnknownId)?;
    if id != BrakeRequest::ID {
        return Err(RejectReason::UnknownId);
    }
    if data.len() != BrakeRequest::DLC {
        return Err(RejectReason::WrongLength);
    }
    if !e2e::crc_ok(BrakeRequest::ID, &pad8(data)) {
        return Err(RejectReason::Crc);
    }
    let m = BrakeRequest::from_bytes(data).map_err(|_| RejectReason::Range)?;
    let level = match m.stage().ok_or(RejectReason::Range)? {
        Stage::None => BrakeLevel::None,
        Stage::Partial => BrakeLevel::Partial,
        Stage::Emergency => BrakeLevel::Emergency,
    };
    // An invalid `FaultState` is taken as the worst.
    let fault = m.fault_state().unwrap_or(FaultState::Fault);
    let request = Request {
        level,
        target_decel: m.target_decel().ok_or(RejectReason::Range)?,
        jerk: m.jerk().ok_or(RejectReason::Range)?,
    };
    Ok(Command { request, fault })
}

/// The brake system's receiver: [`decode`] plus alive counter and timeout.
///
/// ```
/// use brake_can_bridge::{actuator::Receiver, adapter::FaultState, encode::OutputEncoder};
/// use controller::{io::{BrakeRequest, Diagnostics, Outputs}, time::Instant};
/// let out = Outputs { request: BrakeRequest::none(), diagnostics: Diagnostics::default() };
/// let frame = OutputEncoder::new().encode(&out, FaultState::Ok).unwrap().brake_request;
/// let mut rx = Receiver::new(3);
/// let now = Instant::from_millis(10);
/// assert!(rx.receive(now, &frame).is_ok());
/// assert!(rx.receive(now, &frame).is_err(), "a repeated counter");
/// assert!(rx.current(now).is_some() && rx.current(Instant::from_millis(50)).is_none());
/// ```
#[derive(Clone, Debug)]
pub struct Receiver {
    timeout_us: i64,
    counter: Option<u8>,
    last: Option<(Instant, Command)>,
}

impl Receiver {
    /// Times out after `timeout_cycles` missed 10 ms cycles.
    pub fn new(timeout_cycles: u32) -> Self {
        Receiver {
            timeout_us: i64::from(timeout_cycles) * i64::from(BrakeRequest::CYCLE_TIME_MS) * 1000,
            counter: None,
            last: None,
        }
    }

    /// Takes one frame; a rejected frame changes nothing.
    pub fn receive<F: Frame>(&mut self, now: Instant, frame: &F) -> Result<Command, RejectReason> {
        let cmd = decode(frame)?;
        let counter = frame.data().get(1).map_or(0, |b| b & 0x0F);
        let reference = self.current(now).and(self.counter);
        match check_counter(reference, counter, 1) {
            CounterCheck::Initial | CounterCheck::Ok => {}
            CounterCheck::Repeated => return Err(RejectReason::Counter),
            CounterCheck::Skipped => {
                self.counter = Some(counter);
                return Err(RejectReason::Counter);
            }
        }
        self.counter = Some(counter);
        self.last = Some((now, cmd));
        Ok(cmd)
    }

    /// The last accepted command, unless it has timed out at `now`.
    pub fn current(&self, now: Instant) -> Option<Command> {
        self.last
            .filter(|(t, _)| now.micros().saturating_sub(t.micros()) <= self.timeout_us)
            .map(|(_, c)| c)
    }
}
