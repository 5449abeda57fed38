//! Reading a UPER CPM one piece at a time, for a limit of the UPER decoder of rasn 0.28: it
//! skips the extension additions of an extensible SEQUENCE only where the type declares some.
//! `ManagementContainer`, `SensorInformation` and `PerceivedObject` declare none, so the
//! additions that a newer sender puts there would shift every bit after them (the following
//! container list, sensor or object). [`Cursor`] decodes one rasn value at a time from a bit
//! position ([`Cursor::take`]) and, for those SEQUENCEs, skips their additions (X.691: a
//! normally small length, the presence bitmap, one open type each) once rasn has read the
//! root ([`Cursor::take_extensible`]); it also reads the few bits of the SEQUENCE OF headers
//! that the codec reads itself, to bound the lists before rasn decodes their elements.
//!
//! The extensible SEQUENCEs whose additions would come last (`CpmPayload` after the
//! containers, `OriginatingRsuContainer` and `PerceivedObjectContainer` at the end of their
//! open types) need nothing: what follows them is not read.

use super::DecodeError;
use rasn::types::BitStr;

/// A read position in a bit string (X.691 order: the first bit the most significant of
/// octet 0).
pub(super) struct Cursor<'a> {
    bits: &'a BitStr,
    at: usize,
}

impl<'a> Cursor<'a> {
    /// At the first bit of `bytes`.
    pub(super) fn new(bytes: &'a [u8]) -> Self {
        Self {
            bits: BitStr::from_slice(bytes),
            at: 0,
        }
    }

    /// The bits from the position on.
    fn rest(&self) -> &'a BitStr {
        self.bits.get(self.at..).unwrap_or_default()
    }

    /// The bit `n` bits after the position, not moving.
    pub(super) fn peek(&self, n: usize) -> Result<bool, DecodeError> {
        self.at
            .checked_add(n)
            .and_then(|i| self.bits.get(i))
            .map(|b| *b)
            .ok_or(DecodeError::Uper)
    }

    /// One bit.
    pub(super) fn bit(&mut self) -> Result<bool, DecodeError> {
        let b = self.peek(0)?;
        self.at += 1;
        Ok(b)
    }

    /// `n` (≤ 16) bits as an unsigned number.
    pub(super) fn read(&mut self, n: usize) -> Result<usize, DecodeError> {
        let mut v = 0;
        for _ in 0..n {
            v = v << 1 | usize::from(self.bit()?);
        }
        Ok(v)
    }

    /// An unconstrained length determinant of X.691: `Some(n)`, or `None` for the `11` of a
    /// fragment (its 6-bit multiplier follows, unread).
    fn length(&mut self) -> Result<Option<usize>, DecodeError> {
        match self.read(2)? {
            0 | 1 => {
                self.at -= 1;
                Ok(Some(self.read(7)?))
            }
            2 => Ok(Some(self.read(14)?)),
            _ => Ok(None),
        }
    }

    /// One value of `T` decoded by rasn from the position, which moves past it.
    pub(super) fn take<T: rasn::Decode>(&mut self) -> Result<T, DecodeError> {
        let rest = self.rest();
        let mut decoder =
            rasn::uper::Decoder::<0, 0>::new(rest, rasn::uper::de::DecoderOptions::unaligned());
        let value = T::decode(&mut decoder).map_err(|_| DecodeError::Uper)?;
        self.at += rest.len() - decoder.input().len();
        Ok(value)
    }

    /// One value of the extensible SEQUENCE `T` (whose first bit is its extension bit) that
    /// declares no extension additions: rasn decodes the root, then the additions, if any,
    /// are skipped.
    pub(super) fn take_extensible<T: rasn::Decode>(&mut self) -> Result<T, DecodeError> {
        let extended = self.peek(0)?;
        let value = self.take()?;
        if extended {
            self.skip_extension_additions()?;
        }
        Ok(value)
    }

    /// Past the extension additions of a SEQUENCE whose extension bit is set: the number of
    /// additions (a normally small length), their presence bitmap, then each present one as
    /// an open type (its octets, in fragments of 16K × m and a last whole length).
    fn skip_extension_additions(&mut self) -> Result<(), DecodeError> {
        let additions = if self.bit()? {
            // Over 64 additions; a fragmented count (16K or more) is no CPM.
            self.length()?.ok_or(DecodeError::Uper)?
        } else {
            self.read(6)? + 1
        };
        let bitmap = self.at;
        self.advance(additions)?;
        for i in 0..additions {
            let present = self.bits.get(bitmap + i).map(|b| *b);
            if present.ok_or(DecodeError::Uper)? {
                loop {
                    let (octets, last) = match self.length()? {
                        Some(n) => (n, true),
                        None => match self.read(6)? {
                            m @ 1..=4 => (m * 16384, false),
                            _ => return Err(DecodeError::Uper),
                        },
                    };
                    self.advance(octets.checked_mul(8).ok_or(DecodeError::Uper)?)?;
                    if last {
                        break;
                    }
                }
            }
        }
        Ok(())
    }

    /// `n` bits on; an error past the end.
    fn advance(&mut self, n: usize) -> Result<(), DecodeError> {
        self.at = self
            .at
            .checked_add(n)
            .filter(|&end| end <= self.bits.len())
            .ok_or(DecodeError::Uper)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::super::decode;
    use super::super::fixtures::{crossing, unhex};
    use super::*;

    #[test]
    fn reads_bits_and_lengths() {
        let bytes = [0b1010_0000, 0b0000_0101, 0b1000_0000, 0x03, 0x00];
        let mut c = Cursor::new(&bytes);
        assert_eq!(c.read(3), Ok(0b101));
        assert_eq!(c.read(5), Ok(0));
        // 0 then 7 bits: 5.
        assert_eq!(c.length(), Ok(Some(5)));
        // 10 then 14 bits.
        assert_eq!(c.length(), Ok(Some(3)));
        assert_eq!(c.peek(7), Ok(false));
        assert_eq!(c.peek(8), Err(DecodeError::Uper));
        c.advance(8).unwrap();
        assert_eq!(c.bit(), Err(DecodeError::Uper));
        assert_eq!(c.rest().len(), 0);
    }

    #[test]
    fn skips_additions_and_refuses_a_cut_one() {
        // Two additions, the second present with 2 octets, then the bits 1 and 0.
        // 0 000001 | 01 | 00000010 | 0xab 0xcd | 1 0
        let bits = "0000001010000001010101011110011011";
        let mut bytes = vec![0u8; bits.len().div_ceil(8)];
        for (i, b) in bits.bytes().enumerate() {
            if b == b'1' {
                bytes[i / 8] |= 0x80 >> (i % 8);
            }
        }
        let mut c = Cursor::new(&bytes);
        c.skip_extension_additions().unwrap();
        assert_eq!((c.bit(), c.bit()), (Ok(true), Ok(false)));
        let mut cut = Cursor::new(&bytes[..3]);
        assert_eq!(cut.skip_extension_additions(), Err(DecodeError::Uper));
    }

    /// Made by asn1tools from the CPM modules with extension additions declared after the
    /// `...` of ManagementContainer (`futureManagement OCTET STRING OPTIONAL`), of
    /// SensorInformation (`futureSensor INTEGER (0..1000) OPTIONAL`) and of PerceivedObject
    /// (`futureObject OCTET STRING OPTIONAL, futureFlag BOOLEAN OPTIONAL`): `crossing()` with
    /// `futureManagement = 'hello'`, `futureSensor = 777` on its first sensor and
    /// `futureObject = 'abc'`, `futureFlag = TRUE` on its first object (ci/cpm_asn1tools.py
    /// makes such CPMs at random).
    #[test]
    fn unknown_extension_additions_are_skipped() {
        let extended = unhex(EXTENDED_CROSSING);
        assert_eq!(decode(&extended), Ok(crossing()));
        // Cut inside the additions: an error, not a shifted CPM.
        for len in 0..extended.len() {
            assert!(decode(&extended[..len]).is_err(), "{len}");
        }
    }

    const EXTENDED_CROSSING: &str = concat!(
        "020e000003854268b18901ee929fbc3b917785a80a0078e1128e07808302b432b6363790808010a00e01",
        "1a03208cac4e80816120207120fff000e1022080805f1e80031e20ff51018c139c09f3fff3aea493ca00",
        "a94105461d110960aee600b640e0806c2c4c60300c00bfffe000fc7c7ffbfcb9fff422b26fffc9824720",
        "00"
    );
}
