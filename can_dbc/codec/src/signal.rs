//! The database's description of messages and signals, and the bit-level codec the generated
//! types share.
//!
//! All signals are Intel (little-endian) and fit in 8 bytes, so a payload is read as one
//! `u64`: no per-bit loops, no indexing that could panic.

use crate::frame::CanFrame;

/// Why a value could not be set.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RangeError {
    /// NaN or infinite.
    NotFinite {
        /// DBC name of the signal.
        signal: &'static str,
    },
    /// Outside the signal's `[min, max]`.
    OutOfRange {
        /// DBC name of the signal.
        signal: &'static str,
    },
}

impl core::fmt::Display for RangeError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            RangeError::NotFinite { signal } => write!(f, "{signal}: value is not finite"),
            RangeError::OutOfRange { signal } => write!(f, "{signal}: value is out of range"),
        }
    }
}

impl core::error::Error for RangeError {}

/// Why a payload is not a valid message.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DecodeError {
    /// No message of the database has this id.
    UnknownId,
    /// The payload length is not the message's DLC.
    WrongLength,
    /// A signal's raw value is neither in its range nor its invalid value.
    Range {
        /// DBC name of the signal.
        signal: &'static str,
    },
}

impl core::fmt::Display for DecodeError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            DecodeError::UnknownId => write!(f, "no message of the database has this id"),
            DecodeError::WrongLength => write!(f, "payload length is not the message's DLC"),
            DecodeError::Range { signal } => {
                write!(
                    f,
                    "{signal}: raw value is neither in range nor the invalid value"
                )
            }
        }
    }
}

impl core::error::Error for DecodeError {}

/// One signal, as the DBC describes it.
///
/// ```
/// use brake_can_codec::messages::EgoMotion;
/// let speed = EgoMotion::META.signal("Speed").unwrap();
/// assert_eq!((speed.start, speed.len, speed.factor), (12, 14, 0.01_f64));
/// assert_eq!(speed.invalid, Some(16383));
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SignalMeta {
    /// DBC name.
    pub name: &'static str,
    /// Start bit (Intel: least significant bit).
    pub start: u8,
    /// Length in bits (1..=32).
    pub len: u8,
    /// Two's complement.
    pub signed: bool,
    /// Physical = raw · factor + offset, as the DBC writes it.
    pub factor: f64,
    /// Physical = raw · factor + offset, as the DBC writes it.
    pub offset: f64,
    /// The same scaling in `f32`, the form the codec computes with.
    pub scale: Scale,
    /// Smallest valid physical value.
    pub min: f32,
    /// Largest valid physical value.
    pub max: f32,
    /// Smallest valid raw value (that of `min`).
    pub raw_min: i64,
    /// Largest valid raw value (that of `max`).
    pub raw_max: i64,
    /// Raw value meaning "not available" (`GenSigInvalidValue`), outside the valid range.
    pub invalid: Option<i64>,
    /// Unit.
    pub unit: &'static str,
    /// Named values (`VAL_`).
    pub choices: &'static [(i64, &'static str)],
}

impl SignalMeta {
    fn mask(&self) -> u64 {
        (1u64 << self.len) - 1
    }

    /// The raw value in `data` (sign-extended for signed signals).
    pub fn read_raw(&self, data: &[u8; 8]) -> i64 {
        let field = (u64::from_le_bytes(*data) >> self.start) & self.mask();
        if self.signed && field >> (self.len - 1) & 1 == 1 {
            (field | !self.mask()) as i64
        } else {
            field as i64
        }
    }

    /// Whether `raw` is the invalid value.
    pub fn is_invalid(&self, raw: i64) -> bool {
        self.invalid == Some(raw)
    }

    /// Whether `raw` is in the signal's valid range.
    pub fn in_range(&self, raw: i64) -> bool {
        (self.raw_min..=self.raw_max).contains(&raw)
    }

    /// Whether `raw` may appear on the bus: in range, the invalid value, or a special value
    /// its value table names (`OutOfRange`, …).
    pub fn accepts(&self, raw: i64) -> bool {
        self.in_range(raw)
            || self.is_invalid(raw)
            || (!self.choices.is_empty() && names(self.choices, raw))
    }

    /// Writes `raw` after checking it is in range (the invalid value is not accepted here).
    pub fn write_raw(&self, data: &mut [u8; 8], raw: i64) -> Result<(), RangeError> {
        if !(self.raw_min..=self.raw_max).contains(&raw) {
            return Err(RangeError::OutOfRange { signal: self.name });
        }
        self.put(data, raw);
        Ok(())
    }

    /// Writes a special value its value table names outside the range (`OutOfRange`, the
    /// invalid value, …); an error, and no change, for any other raw value.
    ///
    /// ```
    /// use brake_can_codec::messages::V2xObjC;
    /// let conf = V2xObjC::META.signal("HeadingConf").unwrap();
    /// let mut data = [0u8; 8];
    /// conf.write_special(&mut data, 126).unwrap();
    /// assert_eq!(conf.read_raw(&data), 126);
    /// assert!(conf.write_special(&mut data, 125).is_err(), "in range: no special value");
    /// ```
    pub fn write_special(&self, data: &mut [u8; 8], raw: i64) -> Result<(), RangeError> {
        let named = self.choices.iter().any(|(v, _)| *v == raw);
        if self.in_range(raw) || !(named || self.is_invalid(raw)) {
            return Err(RangeError::OutOfRange { signal: self.name });
        }
        self.put(data, raw);
        Ok(())
    }

    /// Writes the invalid value (or 0 for signals without one).
    pub fn write_invalid(&self, data: &mut [u8; 8]) {
        self.put(data, self.invalid.unwrap_or(0));
    }

    /// Writes `raw` without a range check: for the generated setters of value-table enums,
    /// whose variants the generator has checked to be in range.
    pub(crate) fn put(&self, data: &mut [u8; 8], raw: i64) {
        let bits = u64::from_le_bytes(*data) & !(self.mask() << self.start);
        let field = (raw as u64) & self.mask();
        *data = (bits | field << self.start).to_le_bytes();
    }

    /// Physical value of `raw`.
    pub fn to_phys(&self, raw: i64) -> f32 {
        // Scaled signals are at most 24 bits wide (checked at build time): exact in f32.
        let r = raw as i32 as f32;
        let scaled = match self.scale.kind {
            ScaleKind::StepsPerUnit(n) => r / n,
            ScaleKind::Factor(f) => r * f,
        };
        scaled + self.scale.offset
    }

    /// Nearest raw value of a physical value, range-checked.
    pub fn to_raw(&self, phys: f32) -> Result<i64, RangeError> {
        if !phys.is_finite() {
            return Err(RangeError::NotFinite { signal: self.name });
        }
        let x = phys - self.scale.offset;
        let raw = libm::roundf(match self.scale.kind {
            ScaleKind::StepsPerUnit(n) => x * n,
            ScaleKind::Factor(f) => x / f,
        });
        if raw < self.raw_min as f32 || raw > self.raw_max as f32 {
            return Err(RangeError::OutOfRange { signal: self.name });
        }
        Ok(raw as i64)
    }
}

/// Whether a value table names `raw`. Out of line: [`MessageMeta::validate`] over a
/// message's constant signals then still unrolls into immediate range checks (no signal
/// descriptions in the ECU's flash), with one call per signal that has a table.
#[inline(never)]
fn names(choices: &[(i64, &str)], raw: i64) -> bool {
    choices.iter().any(|(v, _)| *v == raw)
}

/// A signal's scaling in single precision: the ECU's FPU has no double precision.
///
/// ```
/// use brake_can_codec::messages::EgoMotion;
/// use brake_can_codec::signal::ScaleKind;
/// let speed = EgoMotion::META.signal("Speed").unwrap();
/// assert_eq!(speed.scale.kind, ScaleKind::StepsPerUnit(100.0));
/// assert_eq!(speed.to_phys(1234), 12.34_f32);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scale {
    /// How raw steps become physical units.
    pub kind: ScaleKind,
    /// Added after scaling.
    pub offset: f32,
}

/// Raw-to-physical scaling.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ScaleKind {
    /// `phys = raw / n`: the factor is `1/n` for an integer `n`; division rounds correctly, so
    /// decimal factors decode to the nearest `f32` of the exact value.
    StepsPerUnit(f32),
    /// `phys = raw · f`, for factors that are no integer's reciprocal.
    Factor(f32),
}

/// One message, as the DBC describes it.
///
/// ```
/// use brake_can_codec::messages::{BrakeRequest, MESSAGES};
/// assert_eq!(BrakeRequest::META.id, 0x100);
/// assert!(MESSAGES.iter().all(|m| m.dlc == 8 && m.cycle_ms == 10));
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MessageMeta {
    /// DBC name.
    pub name: &'static str,
    /// Standard CAN id.
    pub id: u16,
    /// Data length.
    pub dlc: u8,
    /// Cycle time (ms), `GenMsgCycleTime`.
    pub cycle_ms: u32,
    /// Protected by `Crc` and `AliveCounter` (see [`crate::e2e`]).
    pub e2e: bool,
    /// Transmitting node.
    pub sender: &'static str,
    /// DBC comment.
    pub comment: &'static str,
    /// Signals, in DBC order.
    pub signals: &'static [SignalMeta],
}

impl MessageMeta {
    /// The signal of that name.
    pub fn signal(&self, name: &str) -> Option<&'static SignalMeta> {
        self.signals.iter().find(|s| s.name == name)
    }

    /// A payload with every signal at its invalid value (0 where there is none).
    pub const fn initial_data(&self) -> [u8; 8] {
        let mut bits = 0u64;
        let mut rest = self.signals;
        while let [s, tail @ ..] = rest {
            let raw = match s.invalid {
                Some(v) => v,
                None => 0,
            };
            bits |= ((raw as u64) & ((1u64 << s.len) - 1)) << s.start;
            rest = tail;
        }
        bits.to_le_bytes()
    }

    /// The boundary check every received payload passes once: length, then every signal.
    pub fn validate(&self, data: &[u8]) -> Result<[u8; 8], DecodeError> {
        if data.len() != self.dlc as usize {
            return Err(DecodeError::WrongLength);
        }
        let buf = crate::frame::pad8(data);
        match self.signals.iter().find(|s| !s.accepts(s.read_raw(&buf))) {
            Some(s) => Err(DecodeError::Range { signal: s.name }),
            None => Ok(buf),
        }
    }

    /// The message's frame with `data`.
    pub fn frame(&self, data: &[u8; 8]) -> CanFrame {
        CanFrame::from_parts(self.id, data, self.dlc as usize)
    }
}
