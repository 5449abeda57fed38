//! End-to-end protection in the manner of AUTOSAR E2E profile 1.
//!
//! Byte 0 is the CRC, the low nibble of byte 1 the alive counter. The CRC is CRC-8/SAE-J1850
//! (polynomial 0x1D, initial value 0xFF, final XOR 0xFF) over the data id, low byte first,
//! then payload bytes 1..8. The data id is the CAN id, so a frame copied onto another id fails.

/// The CRC of every byte value, built at compile time: one lookup per byte instead of eight
/// shifts (256 bytes of flash on the ECU; the SIL runs it for every frame of every slot).
const TABLE: [u8; 256] = {
    let mut table = [0u8; 256];
    let mut rest: &mut [u8] = &mut table;
    let mut byte = 0u8;
    while let [entry, tail @ ..] = rest {
        let mut crc = byte;
        let mut bit = 0;
        while bit < 8 {
            crc = if crc & 0x80 != 0 {
                (crc << 1) ^ 0x1D
            } else {
                crc << 1
            };
            bit += 1;
        }
        *entry = crc;
        byte = byte.wrapping_add(1);
        rest = tail;
    }
    table
};

/// `TABLE[i]`, without an indexing panic path: every `u8` is an index of the 256 entries, so
/// the fallback never happens (and compiles to nothing).
const fn table(i: u8) -> u8 {
    match TABLE.split_at_checked(i as usize) {
        Some((_, [entry, ..])) => *entry,
        _ => 0,
    }
}

/// CRC-8/SAE-J1850 over `bytes`, continuing from `crc` (pass 0xFF to start).
const fn crc8_update(mut crc: u8, mut bytes: &[u8]) -> u8 {
    while let [byte, rest @ ..] = bytes {
        crc = table(crc ^ *byte);
        bytes = rest;
    }
    crc
}

/// CRC-8/SAE-J1850 of `bytes`.
///
/// ```
/// // The catalogued check value of CRC-8/SAE-J1850.
/// assert_eq!(brake_can_codec::e2e::crc8(b"123456789"), 0x4B);
/// ```
pub const fn crc8(bytes: &[u8]) -> u8 {
    crc8_update(0xFF, bytes) ^ 0xFF
}

/// The CRC of a protected payload with data id `data_id`.
///
/// ```
/// let data = [0u8, 0x03, 0, 0, 0, 0, 0, 0];
/// let crc = brake_can_codec::e2e::compute(0x100, &data);
/// assert_eq!(crc, brake_can_codec::e2e::crc8(&[0x00, 0x01, 0x03, 0, 0, 0, 0, 0, 0]));
/// ```
pub fn compute(data_id: u16, data: &[u8; 8]) -> u8 {
    let [lo, hi] = data_id.to_le_bytes();
    let crc = crc8_update(0xFF, &[lo, hi]);
    let [_, rest @ ..] = data;
    crc8_update(crc, rest) ^ 0xFF
}

/// Writes the counter (mod 16) into byte 1's low nibble, then the CRC into byte 0.
///
/// ```
/// let mut data = [0u8; 8];
/// brake_can_codec::e2e::seal(0x110, &mut data, 17);
/// assert_eq!(data[1] & 0x0F, 1);
/// assert!(brake_can_codec::e2e::crc_ok(0x110, &data));
/// ```
pub fn seal(data_id: u16, data: &mut [u8; 8], counter: u8) {
    let [_, status, ..] = data;
    *status = (*status & 0xF0) | (counter & 0x0F);
    let crc = compute(data_id, data);
    let [crc_byte, ..] = data;
    *crc_byte = crc;
}

/// Whether byte 0 is the CRC of the rest.
pub fn crc_ok(data_id: u16, data: &[u8; 8]) -> bool {
    let [crc, ..] = data;
    *crc == compute(data_id, data)
}

/// The alive counter of a protected payload.
pub fn counter(data: &[u8; 8]) -> u8 {
    let [_, status, ..] = data;
    status & 0x0F
}

/// How a received counter relates to the last accepted one.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CounterCheck {
    /// No reference yet (first frame, or after a timeout): accepted, re-synchronises.
    Initial,
    /// Advanced by 1..=max_jump.
    Ok,
    /// Same as the last one: a repeated (stuck) frame.
    Repeated,
    /// Advanced by more than max_jump: frames were lost.
    Skipped,
}

/// Checks counter `new` against the last accepted `last`, allowing a step of up to `max_jump`.
///
/// ```
/// use brake_can_codec::e2e::{check_counter, CounterCheck};
/// assert_eq!(check_counter(Some(15), 0, 1), CounterCheck::Ok);
/// assert_eq!(check_counter(Some(3), 3, 1), CounterCheck::Repeated);
/// assert_eq!(check_counter(Some(3), 5, 1), CounterCheck::Skipped);
/// assert_eq!(check_counter(None, 9, 1), CounterCheck::Initial);
/// ```
pub fn check_counter(last: Option<u8>, new: u8, max_jump: u8) -> CounterCheck {
    match last {
        None => CounterCheck::Initial,
        Some(l) => match new.wrapping_sub(l) & 0x0F {
            0 => CounterCheck::Repeated,
            d if d <= max_jump => CounterCheck::Ok,
            _ => CounterCheck::Skipped,
        },
    }
}
