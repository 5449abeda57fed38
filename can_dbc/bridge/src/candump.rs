//! candump log format (`(1700000000.010000) can0 1A0#0011223344556677`), as written by
//! `candump -l` and read by `canplayer` and cantools, for the SIL's `--candump`.

use crate::frame::CanFrame;
use controller::time::Instant;
use embedded_can::{ExtendedId, Frame, Id, StandardId};
use std::fmt::Write as _;
use std::string::String;

/// Unix time (s) that the SIL's time zero is written as: logs look like real recordings.
pub const DEFAULT_EPOCH_S: i64 = 1_700_000_000;

/// One line of a log.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Record {
    /// Timestamp (µs since the Unix epoch).
    pub unix_us: i64,
    /// Interface name.
    pub iface: String,
    /// The frame.
    pub frame: CanFrame,
}

/// A line that is not a candump log line.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ParseError {
    /// What is wrong.
    pub what: &'static str,
}

impl core::fmt::Display for ParseError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "not a candump log line: {}", self.what)
    }
}

impl core::error::Error for ParseError {}

/// Formats one frame as a log line (without newline).
///
/// ```
/// use brake_can_bridge::{candump::format_line, frame::CanFrame};
/// let f = CanFrame::from_parts(0x1A0, &[0, 0x11, 0x22, 0x33, 0x44, 0x55, 0x66, 0x77], 8);
/// assert_eq!(format_line(1_700_000_000_010_000, "can0", &f),
///            "(1700000000.010000) can0 1A0#0011223344556677");
/// ```
pub fn format_line(unix_us: i64, iface: &str, frame: &CanFrame) -> String {
    let mut s = String::with_capacity(48);
    let (secs, us) = (unix_us.div_euclid(1_000_000), unix_us.rem_euclid(1_000_000));
    let _ = write!(s, "({secs}.{us:06}) {iface} ");
    if frame.is_extended() {
        let _ = write!(s, "{:08X}#", frame.raw_id());
    } else {
        let _ = write!(s, "{:03X}#", frame.raw_id());
    }
    if frame.is_remote_frame() {
        s.push('R');
    } else {
        for b in frame.data() {
            let _ = write!(s, "{b:02X}");
        }
    }
    s
}

/// Parses one log line.
///
/// ```
/// let r = brake_can_bridge::candump::parse_line("(1700000000.010000) can0 1A0#0011").unwrap();
/// assert_eq!((r.unix_us, r.iface.as_str(), r.frame.raw_id()), (1_700_000_000_010_000, "can0", 0x1A0));
/// assert_eq!(embedded_can::Frame::data(&r.frame), &[0x00, 0x11]);
/// assert!(brake_can_bridge::candump::parse_line("garbage").is_err());
/// ```
pub fn parse_line(line: &str) -> Result<Record, ParseError> {
    let err = |what| ParseError { what };
    let mut parts = line.split_whitespace();
    let time = parts.next().ok_or(err("empty line"))?;
    let iface = parts.next().ok_or(err("no interface"))?;
    let body = parts.next().ok_or(err("no frame"))?;
    let time = time
        .strip_prefix('(')
        .and_then(|t| t.strip_suffix(')'))
        .ok_or(err("timestamp not in parentheses"))?;
    let (secs, frac) = time
        .split_once('.')
        .ok_or(err("timestamp without fraction"))?;
    let secs: i64 = secs.parse().map_err(|_| err("bad seconds"))?;
    if frac.len() != 6 {
        return Err(err("timestamp fraction is not 6 digits"));
    }
    let us: i64 = frac.parse().map_err(|_| err("bad microseconds"))?;
    let (id, data) = body.split_once('#').ok_or(err("no '#'"))?;
    let raw = u32::from_str_radix(id, 16).map_err(|_| err("bad id"))?;
    let id = match id.len() {
        3 => StandardId::new(raw as u16).map(Id::Standard),
        8 => ExtendedId::new(raw).map(Id::Extended),
        _ => None,
    }
    .ok_or(err("id is neither 3 nor 8 hex digits in range"))?;
    let frame = if data == "R" {
        CanFrame::new_remote(id, 0)
    } else {
        let bytes = hex_bytes(data).ok_or(err("bad data"))?;
        CanFrame::new(id, bytes.as_slice())
    }
    .ok_or(err("more than 8 data bytes"))?;
    Ok(Record {
        unix_us: secs * 1_000_000 + us,
        iface: iface.into(),
        frame,
    })
}

fn hex_bytes(s: &str) -> Option<heapless::Vec<u8, 8>> {
    if s.len() % 2 != 0 || !s.is_ascii() {
        return None;
    }
    let mut out = heapless::Vec::new();
    for i in (0..s.len()).step_by(2) {
        let b = u8::from_str_radix(s.get(i..i + 2)?, 16).ok()?;
        out.push(b).ok()?;
    }
    Some(out)
}

/// Writes a case's bus traffic, one line per frame, with SIL time mapped onto Unix time.
///
/// ```
/// use brake_can_bridge::{candump::Writer, frame::CanFrame};
/// use controller::time::Instant;
/// let mut w = Writer::new(Vec::new(), "can0");
/// w.write(Instant::from_millis(10), &CanFrame::from_parts(0x100, &[0; 8], 8)).unwrap();
/// let text = String::from_utf8(w.into_inner()).unwrap();
/// assert_eq!(text, "(1700000000.010000) can0 100#0000000000000000\n");
/// ```
pub struct Writer<W: std::io::Write> {
    out: W,
    iface: String,
    epoch_us: i64,
}

impl<W: std::io::Write> Writer<W> {
    /// A writer for interface `iface` with time zero at [`DEFAULT_EPOCH_S`].
    pub fn new(out: W, iface: &str) -> Self {
        Writer {
            out,
            iface: iface.into(),
            epoch_us: DEFAULT_EPOCH_S * 1_000_000,
        }
    }

    /// Writes one frame sent at `t`.
    pub fn write(&mut self, t: Instant, frame: &CanFrame) -> std::io::Result<()> {
        let line = format_line(self.epoch_us.saturating_add(t.micros()), &self.iface, frame);
        writeln!(self.out, "{line}")
    }

    /// The SIL time of a record written by this writer.
    pub fn instant_of(&self, record: &Record) -> Instant {
        Instant::from_micros(record.unix_us - self.epoch_us)
    }

    /// The underlying writer.
    pub fn into_inner(self) -> W {
        self.out
    }
}
