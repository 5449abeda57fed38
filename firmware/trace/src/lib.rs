//! The processor-in-the-loop (PIL) trace format, shared by the host that records and checks
//! traces and the firmware that replays them.
//!
//! A file is [`MAGIC`] followed by frames. A frame is a little-endian `u16` body length and a
//! body of that many bytes: one value serialized with [postcard] 1.x (the serde data model of
//! the controller's own types, so there is one definition of every field).
//!
//! - **Trace** (host → target, `traces.bin`): for each case one [`Record::Case`] then its
//!   [`Record::Cycle`]s in order, and one [`Record::End`] after the last case. A cycle is the
//!   CAN frames the controller received in that 10 ms slot (version 2; version 1 carried
//!   decoded `Inputs`).
//! - **Results** (target → host, `outputs.bin`): one [`CycleResult`] frame per cycle replayed
//!   (the frames the target transmitted, its outputs, the instructions per phase);
//!   `report.bin`: one [`TargetReport`] frame.
//! - **Bus** ([`TraceBus`]): the `nb::Can` a cycle of the trace is replayed through, on the
//!   target and in the host's run of the same code.
//!
//! ```
//! use controller::{params::Params, time::Instant};
//! use pil_trace::{frame, CaseHeader, Frames, Record, MAX_FRAME};
//!
//! let mut buf = [0u8; MAX_FRAME];
//! let case = Record::Case(CaseHeader { id: 7, params: Params::default(), cycles: 1 });
//! let bytes = frame(&case, &mut buf).unwrap().to_vec();
//! let mut frames = Frames::new(&bytes);
//! let back: Record = pil_trace::decode(frames.next().unwrap().unwrap()).unwrap();
//! assert_eq!(back, case);
//! assert!(frames.next().is_none());
//! ```
#![cfg_attr(not(feature = "std"), no_std)]
#![forbid(unsafe_code)]
#![deny(missing_docs)]

mod bus;

pub use bus::{NoError, TraceBus};

use controller::io::Outputs;
use controller::params::Params;
use controller::time::Instant;
use serde::{de::DeserializeOwned, Deserialize, Serialize};

/// First bytes of a trace file: format name and version 2 (frames per cycle).
pub const MAGIC: [u8; 8] = *b"V2XPIL02";

/// Largest frame body: a cycle of [`MAX_RX_FRAMES`] CAN frames is about 700 bytes.
pub const MAX_FRAME: usize = 1024;

/// CAN frames one cycle may carry: the firmware's per-cycle drain limit (the database's full
/// capacity is 61 input frames).
pub const MAX_RX_FRAMES: usize = 64;

/// Frames the target may report as transmitted in one cycle (it sends 2).
pub const MAX_TX_FRAMES: usize = 4;

/// A classic CAN data frame with a standard id: the only kind the database uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct RawFrame {
    /// 11-bit identifier.
    pub id: u16,
    /// Data length (0..=8).
    pub len: u8,
    /// Data; bytes from `len` on are zero.
    pub data: [u8; 8],
}

impl RawFrame {
    /// A frame with id `id` (11 bits) and `bytes` (at most 8), or `None`.
    ///
    /// ```
    /// let f = pil_trace::RawFrame::new(0x100, &[1, 2]).unwrap();
    /// assert_eq!((f.id, f.bytes()), (0x100, &[1u8, 2][..]));
    /// assert!(pil_trace::RawFrame::new(0x800, &[]).is_none());
    /// ```
    pub fn new(id: u16, bytes: &[u8]) -> Option<Self> {
        if id > 0x7FF || bytes.len() > 8 {
            return None;
        }
        let mut data = [0u8; 8];
        data[..bytes.len()].copy_from_slice(bytes);
        Some(RawFrame {
            id,
            len: bytes.len() as u8,
            data,
        })
    }

    /// The data bytes.
    pub fn bytes(&self) -> &[u8] {
        &self.data[..usize::from(self.len).min(8)]
    }
}

/// Bytes of the length prefix of a frame.
pub const LEN_BYTES: usize = 2;

/// Start of one case: the controller is made anew from `params`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CaseHeader {
    /// Case number, unique in the file.
    pub id: u32,
    /// The controller parameters in force: for a SIL case, those its recording names
    /// (`sil run --json`'s `params`).
    pub params: Params,
    /// Number of [`Record::Cycle`] records that follow.
    pub cycles: u32,
}

/// One 10 ms cycle of a case: the frames received in it, in bus order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Cycle {
    /// The slot's time: every frame's reception time and the `now` of the step.
    pub now: Instant,
    /// The frames, in the order they were on the bus.
    pub frames: heapless::Vec<RawFrame, MAX_RX_FRAMES>,
}

/// One frame of a trace file.
#[expect(
    clippy::large_enum_variant,
    reason = "no heap on the target: one record at a time is decoded in place"
)]
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Record {
    /// A new case starts.
    Case(CaseHeader),
    /// A cycle of the current case.
    Cycle(Cycle),
    /// No more cases.
    End,
}

/// Instructions of one cycle on the target, by phase (see the firmware's README for the
/// method).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Cost {
    /// Draining the frames into the decoder and taking the step's inputs.
    pub receive: u32,
    /// `Controller::step`.
    pub step: u32,
    /// Encoding the outputs and queueing the frames.
    pub transmit: u32,
}

impl Cost {
    /// Decode + step + encode.
    pub fn total(&self) -> u32 {
        self.receive
            .saturating_add(self.step)
            .saturating_add(self.transmit)
    }
}

/// What the target reports for one cycle.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CycleResult {
    /// [`CaseHeader::id`] of the case.
    pub case: u32,
    /// Index of the cycle within its case, from 0.
    pub cycle: u32,
    /// Instructions per phase.
    pub cost: Cost,
    /// Received frames the decoder rejected.
    pub rejected: u16,
    /// The frames transmitted, in order.
    pub frames: heapless::Vec<RawFrame, MAX_TX_FRAMES>,
    /// What `step` returned.
    pub outputs: Outputs,
}

/// What the target measured besides the per-cycle results (`report.bin`, one frame).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct TargetReport {
    /// Cycles replayed.
    pub cycles: u32,
    /// Cycles that finished after their absolute deadline.
    pub deadline_misses: u32,
    /// Instructions of the worst full-capacity step, per mix (associated, distinct).
    pub full_load_instructions: [u32; 2],
    /// Stack high-water mark (bytes), by painting.
    pub stack_bytes: u32,
    /// The counter's reading for a block of exactly [`CALIBRATION_NOPS`] `nop`s: equal to it
    /// when the instruction count is exact.
    pub calibration_nops: u32,
}

/// Length of the straight-line `nop` block the target measures to check its counter.
pub const CALIBRATION_NOPS: u32 = 100;

/// Why a frame could not be made or read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Error {
    /// The body does not fit [`MAX_FRAME`] (or the caller's buffer).
    TooLong,
    /// The bytes end inside a frame.
    Truncated,
    /// The body is not a valid postcard value of the expected type.
    Malformed,
    /// The file does not start with [`MAGIC`].
    BadMagic,
}

impl core::fmt::Display for Error {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Error::TooLong => "frame longer than the format allows",
            Error::Truncated => "the bytes end inside a frame",
            Error::Malformed => "frame body is not a postcard value of the expected type",
            Error::BadMagic => "not a PIL trace (bad magic)",
        })
    }
}

impl core::error::Error for Error {}

/// Serializes `value` as one frame (length prefix and body) into `buf`; returns the frame.
pub fn frame<'b, T: Serialize>(value: &T, buf: &'b mut [u8]) -> Result<&'b [u8], Error> {
    if buf.len() < LEN_BYTES {
        return Err(Error::TooLong);
    }
    let (head, tail) = buf.split_at_mut(LEN_BYTES);
    let tail_len = tail.len().min(MAX_FRAME);
    let body_len = postcard::to_slice(value, &mut tail[..tail_len])
        .map_err(|_| Error::TooLong)?
        .len();
    head.copy_from_slice(&(body_len as u16).to_le_bytes());
    Ok(&buf[..LEN_BYTES + body_len])
}

/// The body length a frame's prefix announces, checked against [`MAX_FRAME`].
pub fn body_len(prefix: [u8; LEN_BYTES]) -> Result<usize, Error> {
    let n = u16::from_le_bytes(prefix) as usize;
    if n > MAX_FRAME {
        Err(Error::TooLong)
    } else {
        Ok(n)
    }
}

/// Deserializes one frame body.
pub fn decode<T: DeserializeOwned>(body: &[u8]) -> Result<T, Error> {
    postcard::from_bytes(body).map_err(|_| Error::Malformed)
}

/// The frames after [`MAGIC`], or [`Error::BadMagic`].
pub fn after_magic(file: &[u8]) -> Result<Frames<'_>, Error> {
    match file.strip_prefix(&MAGIC[..]) {
        Some(rest) => Ok(Frames::new(rest)),
        None => Err(Error::BadMagic),
    }
}

/// The frame bodies of a byte string, in order.
#[derive(Clone, Debug)]
pub struct Frames<'a> {
    rest: &'a [u8],
}

impl<'a> Frames<'a> {
    /// Frames of `bytes` (no magic: see [`after_magic`]).
    pub fn new(bytes: &'a [u8]) -> Self {
        Frames { rest: bytes }
    }
}

impl<'a> Iterator for Frames<'a> {
    type Item = Result<&'a [u8], Error>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.rest.is_empty() {
            return None;
        }
        let Some((prefix, rest)) = self.rest.split_first_chunk::<LEN_BYTES>() else {
            self.rest = &[];
            return Some(Err(Error::Truncated));
        };
        let item = body_len(*prefix).and_then(|n| {
            if rest.len() < n {
                Err(Error::Truncated)
            } else {
                Ok(rest.split_at(n))
            }
        });
        Some(match item {
            Ok((body, after)) => {
                self.rest = after;
                Ok(body)
            }
            Err(e) => {
                self.rest = &[];
                Err(e)
            }
        })
    }
}

/// Appends `value` as one frame to `out`.
#[cfg(feature = "std")]
pub fn write_frame<T: Serialize, W: std::io::Write>(out: &mut W, value: &T) -> std::io::Result<()> {
    let mut buf = [0u8; LEN_BYTES + MAX_FRAME];
    let bytes = frame(value, &mut buf)
        .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidInput, format!("{e:?}")))?;
    out.write_all(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// [`MAX_RX_FRAMES`] frames of 8 bytes at the latest time: the largest cycle.
    fn full_cycle() -> Cycle {
        let mut frames = heapless::Vec::new();
        for i in 0..MAX_RX_FRAMES as u16 {
            frames
                .push(RawFrame::new(0x7F0 + i % 16, &[0xFF; 8]).unwrap())
                .unwrap();
        }
        Cycle {
            now: Instant::from_micros(i64::MAX),
            frames,
        }
    }

    #[test]
    fn a_full_capacity_cycle_fits_one_frame_and_round_trips() {
        let cycle = Record::Cycle(full_cycle());
        let mut buf = [0u8; LEN_BYTES + MAX_FRAME];
        let bytes = frame(&cycle, &mut buf).unwrap();
        assert!(bytes.len() < 800, "{} bytes", bytes.len());
        assert!(RawFrame::new(1, &[0; 9]).is_none());
        let body = Frames::new(bytes).next().unwrap().unwrap();
        assert_eq!(decode::<Record>(body).unwrap(), cycle);
    }

    #[test]
    fn the_length_prefix_is_little_endian() {
        let mut buf = [0u8; 16];
        let bytes = frame(&Record::End, &mut buf).unwrap();
        // `End` is variant 2 of the enum: one varint byte.
        assert_eq!(bytes, &[1, 0, 2]);
    }

    #[test]
    fn truncated_and_oversized_frames_are_errors_not_panics() {
        assert_eq!(Frames::new(&[5, 0, 1]).next(), Some(Err(Error::Truncated)));
        assert_eq!(Frames::new(&[7]).next(), Some(Err(Error::Truncated)));
        assert_eq!(body_len([0xff, 0xff]), Err(Error::TooLong));
        assert_eq!(after_magic(b"V2XPIL00").err(), Some(Error::BadMagic));
        assert_eq!(decode::<Record>(&[9]), Err(Error::Malformed));
    }

    #[test]
    fn a_too_small_buffer_is_refused() {
        let mut buf = [0u8; 8];
        assert_eq!(
            frame(&Record::Cycle(full_cycle()), &mut buf),
            Err(Error::TooLong)
        );
    }
}
