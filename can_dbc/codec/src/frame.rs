//! A classic CAN frame that implements [`embedded_can::Frame`], so firmware can hand the
//! adapter whatever its driver receives and the SIL can use this type directly.

use embedded_can::{ExtendedId, Frame, Id, StandardId};

/// A classic CAN frame: standard or extended id, 0..=8 data bytes, data or remote.
///
/// ```
/// use brake_can_codec::frame::CanFrame;
/// use embedded_can::{Frame, StandardId};
/// let f = CanFrame::new(StandardId::new(0x1A0).unwrap(), &[1, 2, 3]).unwrap();
/// assert_eq!((f.raw_id(), f.dlc(), f.data()), (0x1A0, 3, &[1u8, 2, 3][..]));
/// assert!(CanFrame::new(StandardId::ZERO, &[0; 9]).is_none());
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CanFrame {
    raw_id: u32,
    extended: bool,
    remote: bool,
    len: u8,
    data: [u8; 8],
}

impl CanFrame {
    /// A standard data frame with the first `len` bytes of `data` (`len` clamped to 8).
    pub fn from_parts(id: u16, data: &[u8; 8], len: usize) -> Self {
        CanFrame {
            raw_id: u32::from(id & 0x7FF),
            extended: false,
            remote: false,
            len: len.min(8) as u8,
            data: *data,
        }
    }

    /// The id as a number (11 or 29 bits).
    pub fn raw_id(&self) -> u32 {
        self.raw_id
    }

    /// The standard id, when this is a standard data frame: the only kind the database uses.
    pub fn standard_data_id(&self) -> Option<u16> {
        (!self.extended && !self.remote).then_some(self.raw_id as u16)
    }
}

impl Frame for CanFrame {
    fn new(id: impl Into<Id>, data: &[u8]) -> Option<Self> {
        if data.len() > 8 {
            return None;
        }
        let (raw_id, extended) = split_id(id.into());
        Some(CanFrame {
            raw_id,
            extended,
            remote: false,
            len: data.len() as u8,
            data: pad8(data),
        })
    }

    fn new_remote(id: impl Into<Id>, dlc: usize) -> Option<Self> {
        if dlc > 8 {
            return None;
        }
        let (raw_id, extended) = split_id(id.into());
        Some(CanFrame {
            raw_id,
            extended,
            remote: true,
            len: dlc as u8,
            data: [0; 8],
        })
    }

    fn is_extended(&self) -> bool {
        self.extended
    }

    fn is_remote_frame(&self) -> bool {
        self.remote
    }

    fn id(&self) -> Id {
        if self.extended {
            Id::Extended(ExtendedId::new(self.raw_id).unwrap_or(ExtendedId::ZERO))
        } else {
            Id::Standard(StandardId::new(self.raw_id as u16).unwrap_or(StandardId::ZERO))
        }
    }

    fn dlc(&self) -> usize {
        self.len as usize
    }

    fn data(&self) -> &[u8] {
        let n = self.len.min(8) as usize;
        self.data.get(..n).unwrap_or(&[])
    }
}

/// A frame's data as the 8-byte payload the message types and E2E functions take: the first
/// (at most 8) bytes of `data`, zero-padded.
///
/// ```
/// use brake_can_codec::frame::pad8;
/// assert_eq!(pad8(&[1, 2, 3]), [1, 2, 3, 0, 0, 0, 0, 0]);
/// assert_eq!(pad8(&[9; 10]), [9; 8]);
/// ```
pub fn pad8(data: &[u8]) -> [u8; 8] {
    let mut buf = [0u8; 8];
    for (dst, src) in buf.iter_mut().zip(data) {
        *dst = *src;
    }
    buf
}

fn split_id(id: Id) -> (u32, bool) {
    match id {
        Id::Standard(s) => (u32::from(s.as_raw()), false),
        Id::Extended(e) => (e.as_raw(), true),
    }
}

/// The standard id and payload of any embedded-can frame, or `None` for extended or remote
/// frames, which the database does not use.
pub fn standard_parts<F: Frame>(frame: &F) -> Option<(u16, &[u8])> {
    match frame.id() {
        Id::Standard(s) if frame.is_data_frame() => Some((s.as_raw(), frame.data())),
        _ => None,
    }
}
