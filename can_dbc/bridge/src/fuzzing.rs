//! The fuzz target's body, here so that the corpus replay test runs exactly what the fuzzer
//! runs.

use crate::adapter::{Adapter, AdapterConfig};
use crate::frame::CanFrame;
use crate::messages::Message;
use controller::time::Instant;
use embedded_can::{ExtendedId, Frame, Id, StandardId};

/// Interprets `data` as a sequence of frames and feeds them to a decoder and an adapter.
///
/// Each record: 1 byte time step (ms), 1 byte flags (bit 0 extended, bit 1 remote, bits 4..8
/// length 0..=15; above 8 is cut to 8 with the rest of the record ignored), 2 (standard) or 4
/// (extended) id bytes little-endian, then the data. Returns the number of frames accepted.
///
/// ```
/// assert_eq!(brake_can_bridge::fuzzing::run(&[]), 0);
/// assert_eq!(brake_can_bridge::fuzzing::run(&[0xFF; 64]), 0);
/// ```
pub fn run(mut data: &[u8]) -> u32 {
    let mut adapter = Adapter::new(AdapterConfig::default());
    let mut now = Instant::from_millis(0);
    let mut accepted = 0u32;
    while let Some((frame, dt, rest)) = next_frame(data) {
        data = rest;
        now = Instant::from_micros(now.micros() + i64::from(dt) * 1000);
        if let Some(id) = frame.standard_data_id() {
            let _ = Message::decode(id, frame.data());
        }
        if adapter.receive(now, &frame).is_ok() {
            accepted += 1;
        }
        let inputs = adapter.inputs(now);
        let _ = (inputs.v2x.len(), inputs.sensor.len());
        let _ = crate::actuator::decode(&frame);
    }
    accepted
}

/// One frame as a record of the format [`run`] reads, for writing corpus seeds.
///
/// ```
/// use brake_can_bridge::{fuzzing, CanFrame};
/// let rec = fuzzing::record(10, &CanFrame::from_parts(0x110, &[0; 8], 8));
/// assert_eq!(&rec[..4], &[10, 0x80, 0x10, 0x01]);
/// assert_eq!(rec.len(), 12);
/// ```
pub fn record(dt_ms: u8, frame: &CanFrame) -> heapless::Vec<u8, 14> {
    let mut out = heapless::Vec::new();
    let flags = (frame.is_extended() as u8) | ((frame.is_remote_frame() as u8) << 1);
    let _ = out.push(dt_ms);
    let _ = out.push(flags | ((frame.dlc() as u8) << 4));
    let id = frame.raw_id().to_le_bytes();
    let id_len = if frame.is_extended() { 4 } else { 2 };
    let _ = out.extend_from_slice(id.get(..id_len).unwrap_or(&[]));
    if !frame.is_remote_frame() {
        let _ = out.extend_from_slice(frame.data());
    }
    out
}

fn next_frame(data: &[u8]) -> Option<(CanFrame, u8, &[u8])> {
    let (&dt, rest) = data.split_first()?;
    let (&flags, rest) = rest.split_first()?;
    let (extended, remote, len) = (flags & 1 != 0, flags & 2 != 0, usize::from(flags >> 4));
    let id_len = if extended { 4 } else { 2 };
    let (id, rest) = (rest.get(..id_len)?, rest.get(id_len..)?);
    let mut raw = [0u8; 4];
    for (d, s) in raw.iter_mut().zip(id) {
        *d = *s;
    }
    let raw = u32::from_le_bytes(raw);
    let id = if extended {
        Id::Extended(ExtendedId::new(raw & 0x1FFF_FFFF)?)
    } else {
        Id::Standard(StandardId::new((raw & 0x7FF) as u16)?)
    };
    let n = len.min(8);
    let payload = if remote {
        &[][..]
    } else {
        rest.get(..n).unwrap_or(rest)
    };
    let rest = rest.get(payload.len()..).unwrap_or(&[]);
    let frame = if remote {
        CanFrame::new_remote(id, n)?
    } else {
        CanFrame::new(id, payload)?
    };
    Some((frame, dt, rest))
}
