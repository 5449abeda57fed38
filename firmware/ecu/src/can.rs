//! The CAN controller stand-in: an embedded-can `nb::Can` over mailboxes in RAM.
//!
//! The AN386 has no CAN controller. On the ECU a driver for its controller takes this place;
//! here the receive and transmit rings live in RAM and are read and written with volatile
//! accesses, as a controller's message RAM would be: the compiler cannot know what a frame
//! holds, so the whole decoding path stays in the image (and in the panic-never proof). The
//! producer of received frames (the controller's interrupt, a debugger) advances `rx_head`;
//! the consumer of transmitted frames advances `tx_tail`.

use brake_can_bridge::CanFrame;
use core::cell::UnsafeCell;
use core::ptr::{addr_of, addr_of_mut};
use embedded_can::{Frame, Id};

/// Receive ring slots (a power of two).
const RX_SLOTS: usize = 64;
/// Transmit ring slots (a power of two).
const TX_SLOTS: usize = 4;

/// One frame as the message RAM holds it.
#[derive(Clone, Copy)]
#[repr(C)]
struct Slot {
    id: u16,
    len: u8,
    data: [u8; 8],
}

const EMPTY: Slot = Slot {
    id: 0,
    len: 0,
    data: [0; 8],
};

/// The message RAM: rings and their indices (free-running; the slot is the index modulo the
/// ring's size).
#[repr(C)]
struct MessageRam {
    rx_head: u32,
    rx: [Slot; RX_SLOTS],
    tx_tail: u32,
    tx: [Slot; TX_SLOTS],
}

struct Shared(UnsafeCell<MessageRam>);

// SAFETY: only the main loop touches the rings through `Mailbox`, and every access is a
// volatile read or write of one field.
unsafe impl Sync for Shared {}

static RAM: Shared = Shared(UnsafeCell::new(MessageRam {
    rx_head: 0,
    rx: [EMPTY; RX_SLOTS],
    tx_tail: 0,
    tx: [EMPTY; TX_SLOTS],
}));

/// The device: the task's ends of both rings.
pub struct Mailbox {
    rx_tail: u32,
    tx_head: u32,
}

impl Mailbox {
    /// The one device (call once).
    pub fn new() -> Self {
        Mailbox {
            rx_tail: 0,
            tx_head: 0,
        }
    }
}

/// Never raised: the stand-in has no bus errors.
#[derive(Debug)]
pub struct NoError;

impl embedded_can::Error for NoError {
    fn kind(&self) -> embedded_can::ErrorKind {
        embedded_can::ErrorKind::Other
    }
}

impl embedded_can::nb::Can for Mailbox {
    type Frame = CanFrame;
    type Error = NoError;

    /// Queued in the transmit ring; a full ring is `WouldBlock`, as full mailboxes are.
    fn transmit(&mut self, frame: &CanFrame) -> nb::Result<Option<CanFrame>, NoError> {
        let ram = RAM.0.get();
        // SAFETY: a volatile read of an aligned u32 of the static message RAM.
        let tail = unsafe { addr_of!((*ram).tx_tail).read_volatile() };
        let id = match frame.id() {
            Id::Standard(id) => id.as_raw(),
            Id::Extended(_) => return Err(nb::Error::WouldBlock),
        };
        if self.tx_head.wrapping_sub(tail) as usize >= TX_SLOTS {
            return Err(nb::Error::WouldBlock);
        }
        let mut slot = EMPTY;
        for (dst, src) in slot.data.iter_mut().zip(frame.data()) {
            *dst = *src;
        }
        slot.id = id;
        slot.len = frame.dlc() as u8;
        let i = self.tx_head as usize & (TX_SLOTS - 1);
        // SAFETY: `i < TX_SLOTS`: a volatile write of one slot of the static message RAM.
        unsafe {
            addr_of_mut!((*ram).tx)
                .cast::<Slot>()
                .add(i)
                .write_volatile(slot)
        };
        self.tx_head = self.tx_head.wrapping_add(1);
        Ok(None)
    }

    fn receive(&mut self) -> nb::Result<CanFrame, NoError> {
        let ram = RAM.0.get();
        // SAFETY: a volatile read of an aligned u32 of the static message RAM.
        let head = unsafe { addr_of!((*ram).rx_head).read_volatile() };
        if head == self.rx_tail {
            return Err(nb::Error::WouldBlock);
        }
        let i = self.rx_tail as usize & (RX_SLOTS - 1);
        // SAFETY: `i < RX_SLOTS`: a volatile read of one slot of the static message RAM.
        let slot = unsafe { addr_of!((*ram).rx).cast::<Slot>().add(i).read_volatile() };
        self.rx_tail = self.rx_tail.wrapping_add(1);
        Ok(CanFrame::from_parts(
            slot.id,
            &slot.data,
            usize::from(slot.len),
        ))
    }
}
