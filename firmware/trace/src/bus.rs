//! The CAN controller of the PIL: an embedded-can `nb::Can` whose receive queue is one cycle
//! of the trace and whose transmit queue is kept for the host. The board replays each cycle
//! through it, and the host's oracle (`pil-host check`) runs the same `fw_app::can_io` cycle
//! over the same bus, so both see the frames in the same order and the same queue limits.
//!
//! ```
//! use embedded_can::nb::Can;
//! use pil_trace::{RawFrame, TraceBus};
//! let rx = [RawFrame::new(0x110, &[1, 2]).unwrap()];
//! let mut bus = TraceBus::new(&rx);
//! let got = bus.receive().unwrap();
//! assert_eq!(embedded_can::Frame::data(&got), &[1, 2]);
//! assert!(matches!(bus.receive(), Err(nb::Error::WouldBlock)));
//! bus.transmit(&got).unwrap();
//! assert_eq!(bus.transmitted().as_slice(), &rx);
//! ```

use crate::{RawFrame, MAX_TX_FRAMES};
use brake_can_bridge::CanFrame;
use embedded_can::Frame;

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

#[cfg(test)]
mod tests {
    use super::*;
    use embedded_can::nb::Can;

    #[test]
    fn frames_come_in_order_and_the_transmit_queue_is_bounded() {
        let rx: heapless::Vec<RawFrame, 3> = (0..3u8)
            .map(|i| RawFrame::new(0x100 + u16::from(i), &[i; 8]).unwrap())
            .collect();
        let mut bus = TraceBus::new(&rx);
        for want in &rx {
            let f = bus.receive().unwrap();
            assert_eq!(f.data(), want.bytes());
            assert_eq!(
                f.id(),
                embedded_can::StandardId::new(want.id).unwrap().into()
            );
        }
        assert!(matches!(bus.receive(), Err(nb::Error::WouldBlock)));
        let f = CanFrame::from_parts(0x100, &[7; 8], 8);
        for _ in 0..MAX_TX_FRAMES {
            assert!(matches!(bus.transmit(&f), Ok(None)));
        }
        assert!(matches!(bus.transmit(&f), Err(nb::Error::WouldBlock)));
        assert_eq!(bus.transmitted().len(), MAX_TX_FRAMES);
    }
}
