//! The CAN controller of the PIL: an embedded-can `nb::Can` whose receive queue is one cycle
//! of the trace and whose transmit queue is kept for the host.

use brake_can_bridge::CanFrame;
use embedded_can::Frame;
use pil_trace::{RawFrame, MAX_TX_FRAMES};

/// One cycle's bus: the trace's frames to receive, in order, and what was transmitted.
pub struct TraceBus<'a> {
    rx: core::slice::Iter<'a, RawFrame>,
    tx: heapless::Vec<RawFrame, MAX_TX_FRAMES>,
}

impl<'a> TraceBus<'a> {
    /// A bus that will deliver `frames`.
    pub fn new(frames: &'a [RawFrame]) -> Self {
        TraceBus {
            rx: frames.iter(),
            tx: heapless::Vec::new(),
        }
    }

    /// The frames transmitted, in order.
    pub fn transmitted(self) -> heapless::Vec<RawFrame, MAX_TX_FRAMES> {
        self.tx
    }
}

/// Never raised: the trace holds only well-formed frames.
#[derive(Debug)]
pub struct NoError;

impl embedded_can::Error for NoError {
    fn kind(&self) -> embedded_can::ErrorKind {
        embedded_can::ErrorKind::Other
    }
}

impl embedded_can::nb::Can for TraceBus<'_> {
    type Frame = CanFrame;
    type Error = NoError;

    /// Queued for the host; a full queue is `WouldBlock`, as on a controller's mailboxes.
    fn transmit(&mut self, frame: &CanFrame) -> nb::Result<Option<CanFrame>, NoError> {
        let raw = match frame.id() {
            embedded_can::Id::Standard(id) => RawFrame::new(id.as_raw(), frame.data()),
            embedded_can::Id::Extended(_) => None,
        };
        match raw.map(|r| self.tx.push(r)) {
            Some(Ok(())) => Ok(None),
            _ => Err(nb::Error::WouldBlock),
        }
    }

    fn receive(&mut self) -> nb::Result<CanFrame, NoError> {
        let f = self.rx.next().ok_or(nb::Error::WouldBlock)?;
        Ok(CanFrame::from_parts(f.id, &f.data, usize::from(f.len)))
    }
}
