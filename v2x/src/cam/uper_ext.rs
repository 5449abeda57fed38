//! A workaround for the UPER decoder of rasn 0.28: it skips the extension additions of an
//! extensible SEQUENCE only where the type declares some. `BasicContainer` declares none, so
//! additions that a newer sender puts there would shift every bit after them; [`decode_cam`]
//! cuts them out of the bits (X.691: a normally small length, the presence bitmap, one open
//! type each) before rasn decodes the `CAM`.

use super::DecodeError;
use c_its_parser::standards::cam_1_4_1::cam_pdu_descriptions as asn;

/// The `CAM` in `bytes`, decoded by rasn once the extension additions of `BasicContainer`, if
/// any, are cut out.
pub(super) fn decode_cam(bytes: &[u8]) -> Result<asn::CAM, DecodeError> {
    match without_basic_container_extensions(bytes)? {
        None => rasn::uper::decode(bytes),
        // Exactly the bits that are left: padding them to octets again could stand in for
        // bits that a truncated input lacks.
        Some(bits) => rasn::Decode::decode(&mut rasn::uper::Decoder::<0, 0>::new(
            &bits,
            rasn::uper::de::DecoderOptions::unaligned(),
        )),
    }
    .map_err(|_| DecodeError::Malformed)
}

/// Bit offsets in a UPER CAM: header (8 + 8 + 32) and generationDeltaTime (16), then
/// CamParameters' extension bit and its 2 presence bits, then BasicContainer's extension bit
/// and its root: stationType (8) and referencePosition (31 + 32 + 3 × 12 + 20 + 4), all of
/// fixed width in X.691 (constrained whole numbers).
const BASIC_EXTENSION_BIT: usize = 48 + 16 + 3;
const BASIC_ROOT_END: usize = BASIC_EXTENSION_BIT + 1 + 8 + 123;

/// rasn (0.28) skips the extension additions of an extensible SEQUENCE only where the type
/// declares some; BasicContainer declares none, so additions from a newer sender would shift
/// every bit after them. This drops them (X.691: a normally small length, the
/// presence bitmap, one open type each) and clears the bit; `None` when it is clear.
fn without_basic_container_extensions(
    bytes: &[u8],
) -> Result<Option<rasn::types::BitString>, DecodeError> {
    let bits = Bits(bytes);
    if bits.get(BASIC_EXTENSION_BIT) != Some(true) {
        return Ok(None);
    }
    let mut at = BASIC_ROOT_END;
    let additions = if bits.read(&mut at, 1)? == 0 {
        bits.read(&mut at, 6)? + 1
    } else {
        // Over 64 additions; a fragmented count (16K or more) is no CAM.
        bits.length(&mut at)?.ok_or(DecodeError::Malformed)?
    };
    let bitmap = at;
    at += additions;
    for i in 0..additions {
        if bits.get(bitmap + i).ok_or(DecodeError::Malformed)? {
            // The open type's octets, in fragments of 16K × m and a last whole length.
            loop {
                let (octets, last) = match bits.length(&mut at)? {
                    Some(n) => (n, true),
                    None => match bits.read(&mut at, 6)? {
                        m @ 1..=4 => (m * 16384, false),
                        _ => return Err(DecodeError::Malformed),
                    },
                };
                at = octets
                    .checked_mul(8)
                    .and_then(|n| n.checked_add(at))
                    .filter(|&end| end <= bytes.len() * 8)
                    .ok_or(DecodeError::Malformed)?;
                if last {
                    break;
                }
            }
        }
    }
    if at > bytes.len() * 8 {
        return Err(DecodeError::Malformed);
    }
    let mut out = rasn::types::BitString::from_slice(bytes);
    out.set(BASIC_EXTENSION_BIT, false);
    out.drain(BASIC_ROOT_END..at);
    Ok(Some(out))
}

/// An octet string read as bits, the first the most significant of octet 0 (X.691 order).
struct Bits<'a>(&'a [u8]);

impl Bits<'_> {
    fn get(&self, i: usize) -> Option<bool> {
        self.0.get(i / 8).map(|b| b & (0x80 >> (i % 8)) != 0)
    }

    /// `n` (≤ 16) bits from `*at` as an unsigned number.
    fn read(&self, at: &mut usize, n: usize) -> Result<usize, DecodeError> {
        let mut v = 0;
        for _ in 0..n {
            v = v << 1 | usize::from(self.get(*at).ok_or(DecodeError::Malformed)?);
            *at += 1;
        }
        Ok(v)
    }

    /// An unconstrained length determinant of X.691: `Some(n)`, or `None` for the
    /// `11` of a fragment (its 6-bit multiplier follows, unread).
    fn length(&self, at: &mut usize) -> Result<Option<usize>, DecodeError> {
        match self.read(at, 2)? {
            0 | 1 => {
                *at -= 1;
                Ok(Some(self.read(at, 7)?))
            }
            2 => Ok(Some(self.read(at, 14)?)),
            _ => Ok(None),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::decode;
    use super::super::fixtures::{car_50_kph, cyclist, unhex};

    /// A newer sender's extension additions are skipped. Made by asn1tools from
    /// the CAM module with `futureBasic OCTET STRING OPTIONAL` added after BasicContainer's
    /// `...` and `futureThing INTEGER (0..1000) OPTIONAL, futureFlag BOOLEAN OPTIONAL` after
    /// CamParameters': the car with all three, the cyclist with `futureBasic` only (both
    /// `futureBasic = 'hello'`, `futureThing = 777`, `futureFlag = TRUE`).
    #[test]
    fn unknown_extension_additions_are_skipped() {
        let car = concat!(
            "0202000003e9a112d05a4a7ef0ee45de16a12c0c8709b7743e020c0ad0cad8d8de00384122b68902",
            "c08a502bff21fff88110001c0b09000600"
        );
        let cyclist_ext = concat!(
            "0202000007d2ffff102431d657e22550ffc3e8259c1fb7743e020c0ad0cad8d8de00a8c621161301",
            "182a8c53cd65e88900"
        );
        assert_eq!(decode(&unhex(car)), Ok(car_50_kph()));
        assert_eq!(decode(&unhex(cyclist_ext)), Ok(cyclist()));
        // Cut inside the additions: an error, not a shifted CAM.
        let bytes = unhex(cyclist_ext);
        for len in 25..bytes.len() {
            assert!(decode(&bytes[..len]).is_err(), "{len}");
        }
    }
}
