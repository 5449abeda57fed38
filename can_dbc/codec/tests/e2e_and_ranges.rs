//! Behaviour of the E2E protection and of the range checks, asserted value by value (these
//! are what `cargo mutants` mutates; see the codec's README).

use brake_can_codec::e2e::{self, check_counter, CounterCheck};
use brake_can_codec::messages::{BrakeRequest, EgoMotion, EgoPose, SensorListHeader, MESSAGES};
use brake_can_codec::signal::{MessageMeta, Scale, ScaleKind, SignalMeta};
use brake_can_codec::{DecodeError, RangeError};

/// CRC-8/SAE-J1850 bit by bit: the definition the table-driven code must match.
fn crc8_reference(bytes: &[u8]) -> u8 {
    let mut crc = 0xFFu8;
    for &b in bytes {
        crc ^= b;
        for _ in 0..8 {
            crc = if crc & 0x80 != 0 {
                (crc << 1) ^ 0x1D
            } else {
                crc << 1
            };
        }
    }
    crc ^ 0xFF
}

fn sig(meta: &'static MessageMeta, name: &str) -> &'static SignalMeta {
    meta.signal(name).unwrap()
}

#[test]
fn crc8_matches_the_bitwise_definition_for_every_byte_and_pair() {
    assert_eq!(e2e::crc8(b"123456789"), 0x4B);
    assert_eq!(e2e::crc8(&[]), 0x00);
    for a in 0..=255u8 {
        assert_eq!(e2e::crc8(&[a]), crc8_reference(&[a]), "{a:#04x}");
        for b in [0x00, 0x01, 0x5A, 0x80, 0xFF] {
            assert_eq!(e2e::crc8(&[a, b]), crc8_reference(&[a, b]));
        }
    }
}

#[test]
fn crc8_is_usable_in_constants() {
    const CHECK: u8 = e2e::crc8(b"123456789");
    assert_eq!(CHECK, 0x4B);
}

#[test]
fn compute_covers_the_data_id_low_byte_first_and_bytes_1_to_7() {
    let data = [0xAB, 0x13, 0x22, 0x33, 0x44, 0x55, 0x66, 0x77];
    let expected = crc8_reference(&[0x10, 0x01, 0x13, 0x22, 0x33, 0x44, 0x55, 0x66, 0x77]);
    assert_eq!(e2e::compute(0x110, &data), expected);
    // Byte 0 (the CRC itself) is not covered.
    let mut other = data;
    other[0] = 0x00;
    assert_eq!(e2e::compute(0x110, &other), expected);
    // Every other byte and both id bytes are.
    for i in 1..8 {
        let mut changed = data;
        changed[i] ^= 0x01;
        assert_ne!(e2e::compute(0x110, &changed), expected, "byte {i}");
    }
    assert_ne!(e2e::compute(0x111, &data), expected);
    assert_ne!(e2e::compute(0x210, &data), expected);
}

#[test]
fn seal_writes_counter_then_crc_and_keeps_the_high_nibble() {
    let mut data = [0x00, 0xA7, 1, 2, 3, 4, 5, 6];
    e2e::seal(0x100, &mut data, 0x15);
    assert_eq!(
        data[1], 0xA5,
        "counter mod 16 in the low nibble, high nibble kept"
    );
    assert_eq!(&data[2..], &[1, 2, 3, 4, 5, 6]);
    assert_eq!(
        data[0],
        crc8_reference(&[0x00, 0x01, 0xA5, 1, 2, 3, 4, 5, 6])
    );
    assert_eq!(e2e::counter(&data), 5);
    assert!(e2e::crc_ok(0x100, &data));
    for i in 0..8 {
        for bit in 0..8 {
            let mut bad = data;
            bad[i] ^= 1 << bit;
            assert!(!e2e::crc_ok(0x100, &bad), "byte {i} bit {bit}");
        }
    }
    assert!(!e2e::crc_ok(0x101, &data), "copied onto another id");
}

#[test]
fn counter_reads_the_low_nibble_of_byte_1() {
    assert_eq!(e2e::counter(&[0xFF, 0xF0, 0xFF, 0, 0, 0, 0, 0]), 0);
    assert_eq!(e2e::counter(&[0x00, 0x0F, 0, 0, 0, 0, 0, 0]), 15);
    assert_eq!(e2e::counter(&[0x0F, 0x39, 0x0F, 0, 0, 0, 0, 0]), 9);
}

#[test]
fn counter_check_covers_every_step_modulo_16() {
    for last in 0..16u8 {
        assert_eq!(check_counter(None, last, 1), CounterCheck::Initial);
        for step in 0..16u8 {
            let new = (last + step) % 16;
            let jump1 = match step {
                0 => CounterCheck::Repeated,
                1 => CounterCheck::Ok,
                _ => CounterCheck::Skipped,
            };
            assert_eq!(check_counter(Some(last), new, 1), jump1, "{last}->{new}");
            let jump3 = match step {
                0 => CounterCheck::Repeated,
                1..=3 => CounterCheck::Ok,
                _ => CounterCheck::Skipped,
            };
            assert_eq!(check_counter(Some(last), new, 3), jump3, "{last}->{new}");
        }
    }
    // Garbage in the high nibble of the counter byte does not matter.
    assert_eq!(check_counter(Some(0x13), 0x24, 1), CounterCheck::Ok);
}

#[test]
fn generated_seal_and_crc_ok_use_the_message_id() {
    let mut m = BrakeRequest::new();
    m.seal(7);
    assert_eq!(e2e::counter(m.data()), 7);
    assert!(m.crc_ok());
    assert!(e2e::crc_ok(BrakeRequest::ID, m.data()));
    assert!(!e2e::crc_ok(BrakeRequest::ID + 1, m.data()));
    let mut data = *m.data();
    data[0] ^= 0x01;
    let tampered = BrakeRequest::from_bytes(&data).unwrap();
    assert!(!tampered.crc_ok());
}

#[test]
fn unsigned_range_limits_are_inclusive() {
    let speed = sig(EgoMotion::META, "Speed");
    assert_eq!(
        (speed.raw_min, speed.raw_max, speed.invalid),
        (0, 10000, Some(16383))
    );
    for (raw, ok) in [
        (0, true),
        (10000, true),
        (10001, false),
        (16383, true),
        (16382, false),
        (-1, false),
    ] {
        assert_eq!(speed.accepts(raw), ok, "{raw}");
    }
    let mut data = [0u8; 8];
    assert_eq!(speed.write_raw(&mut data, 10000), Ok(()));
    assert_eq!(speed.read_raw(&data), 10000);
    assert_eq!(speed.write_raw(&mut data, 0), Ok(()));
    assert_eq!(speed.read_raw(&data), 0);
    let before = [0x5Au8; 8];
    for raw in [-1, 10001, 16383] {
        let mut d = before;
        assert_eq!(
            speed.write_raw(&mut d, raw),
            Err(RangeError::OutOfRange { signal: "Speed" })
        );
        assert_eq!(d, before, "no change on error");
    }
}

#[test]
fn signed_fields_sign_extend_and_keep_their_neighbours() {
    let accel = sig(EgoMotion::META, "LongAccel");
    assert_eq!(
        (accel.raw_min, accel.raw_max, accel.invalid),
        (-3000, 3000, Some(-4096))
    );
    let mut data = [0xFFu8; 8];
    accel.write_raw(&mut data, -3000).unwrap();
    assert_eq!(accel.read_raw(&data), -3000);
    accel.write_raw(&mut data, 3000).unwrap();
    assert_eq!(accel.read_raw(&data), 3000);
    accel.write_raw(&mut data, -1).unwrap();
    assert_eq!(accel.read_raw(&data), -1);
    // Only bits 26..39 changed: the neighbours are still all ones.
    let bits = u64::from_le_bytes(data);
    let mask = ((1u64 << 13) - 1) << 26;
    assert_eq!(bits | mask, u64::MAX);
    assert_eq!((bits & mask) >> 26, (1 << 13) - 1);
    accel.write_invalid(&mut data);
    assert_eq!(accel.read_raw(&data), -4096);
    assert!(accel.is_invalid(-4096));
    assert!(!accel.is_invalid(-4095));
    for (raw, ok) in [
        (-3001, false),
        (-3000, true),
        (3000, true),
        (3001, false),
        (-4096, true),
    ] {
        assert_eq!(accel.accepts(raw), ok, "{raw}");
    }
    // A positive value with the top bit clear reads as itself, the largest negative as such.
    let mut d = [0u8; 8];
    d = (u64::from_le_bytes(d) | (0x0FFFu64 << 26)).to_le_bytes();
    assert_eq!(accel.read_raw(&d), 4095);
    d = (0x1000u64 << 26).to_le_bytes();
    assert_eq!(accel.read_raw(&d), -4096);
}

#[test]
fn to_raw_rounds_and_checks_the_physical_range() {
    let speed = sig(EgoMotion::META, "Speed");
    assert_eq!(speed.to_raw(0.0), Ok(0));
    assert_eq!(speed.to_raw(100.0), Ok(10000));
    assert_eq!(speed.to_raw(12.344), Ok(1234));
    assert_eq!(speed.to_raw(12.346), Ok(1235));
    assert_eq!(speed.to_raw(100.004), Ok(10000), "rounds back into range");
    assert_eq!(
        speed.to_raw(100.006),
        Err(RangeError::OutOfRange { signal: "Speed" })
    );
    assert_eq!(speed.to_raw(-0.004), Ok(0));
    assert_eq!(
        speed.to_raw(-0.006),
        Err(RangeError::OutOfRange { signal: "Speed" })
    );
    for v in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        assert_eq!(
            speed.to_raw(v),
            Err(RangeError::NotFinite { signal: "Speed" })
        );
    }
    let accel = sig(EgoMotion::META, "LongAccel");
    assert_eq!(accel.to_raw(-30.0), Ok(-3000));
    assert_eq!(
        accel.to_raw(-30.01),
        Err(RangeError::OutOfRange {
            signal: "LongAccel"
        })
    );
    assert_eq!(
        accel.to_raw(30.01),
        Err(RangeError::OutOfRange {
            signal: "LongAccel"
        })
    );
    // A factor that is no integer's reciprocal: multiplication and division.
    let heading = sig(EgoPose::META, "Heading");
    let raw = heading.to_raw(1.0).unwrap();
    assert_eq!(raw, 10430);
    assert!((heading.to_phys(raw) - 1.0).abs() < 1e-4);
    assert_eq!(heading.to_phys(-raw), -heading.to_phys(raw));
    assert_eq!(speed.to_phys(1234), 12.34_f32);
    assert_eq!(accel.to_phys(-1), -0.01_f32);
}

#[test]
fn generated_setters_refuse_and_leave_the_payload_alone() {
    let mut m = EgoMotion::new();
    m.set_speed(50.0).unwrap();
    let before = *m.data();
    assert_eq!(
        m.set_speed(100.01).err(),
        Some(RangeError::OutOfRange { signal: "Speed" })
    );
    assert_eq!(
        m.set_speed(f32::NAN).err(),
        Some(RangeError::NotFinite { signal: "Speed" })
    );
    assert_eq!(*m.data(), before);
    assert_eq!(m.speed(), Some(50.0));
    m.set_speed_invalid();
    assert_eq!(m.speed(), None);
    assert_eq!(m.speed_raw(), 16383);
    // Integer signals: the range is the DBC's, not the field's.
    let mut h = SensorListHeader::new();
    assert!(h.set_num_objects(8).is_ok());
    assert_eq!(
        h.set_num_objects(9).err(),
        Some(RangeError::OutOfRange {
            signal: "NumObjects"
        })
    );
    assert_eq!(h.num_objects(), Some(8));
}

#[test]
fn validate_checks_the_length_then_every_signal() {
    let meta = EgoMotion::META;
    let ok = EgoMotion::new();
    assert_eq!(meta.validate(ok.data()), Ok(*ok.data()));
    assert_eq!(
        meta.validate(&ok.data()[..7]),
        Err(DecodeError::WrongLength)
    );
    assert_eq!(meta.validate(&[0; 9]), Err(DecodeError::WrongLength));
    assert_eq!(meta.validate(&[]), Err(DecodeError::WrongLength));
    // Speed one above its range, then at its largest valid value.
    let speed = sig(meta, "Speed");
    let mut data = *ok.data();
    data = (u64::from_le_bytes(data) & !(0x3FFFu64 << 12) | (10001u64 << 12)).to_le_bytes();
    assert_eq!(
        meta.validate(&data),
        Err(DecodeError::Range { signal: "Speed" })
    );
    assert_eq!(
        EgoMotion::from_bytes(&data),
        Err(DecodeError::Range { signal: "Speed" })
    );
    speed.write_raw(&mut data, 10000).unwrap();
    assert_eq!(meta.validate(&data), Ok(data));
    // The first offending signal in DBC order is named.
    let accel = sig(meta, "LongAccel");
    data = (u64::from_le_bytes(data) & !(0x1FFFu64 << 26) | (3001u64 << 26)).to_le_bytes();
    assert_eq!(
        meta.validate(&data),
        Err(DecodeError::Range {
            signal: "LongAccel"
        })
    );
    accel.write_raw(&mut data, 3000).unwrap();
    assert_eq!(meta.validate(&data), Ok(data));
    // A shorter DLC elsewhere would pad with zeros: here every message is 8 bytes.
    assert!(MESSAGES.iter().all(|m| m.dlc == 8));
}

#[test]
fn initial_data_holds_every_invalid_value() {
    for meta in MESSAGES {
        let data = meta.initial_data();
        for s in meta.signals {
            assert_eq!(
                s.read_raw(&data),
                s.invalid.unwrap_or(0),
                "{}.{}",
                meta.name,
                s.name
            );
        }
        assert_eq!(meta.validate(&data), Ok(data), "{}", meta.name);
    }
}

/// A signal with an offset, as another database could describe it: the codec is generic
/// even though every signal of this DBC has offset 0.
const TEMPERATURE: SignalMeta = SignalMeta {
    name: "Temperature",
    start: 16,
    len: 8,
    signed: false,
    factor: 0.5,
    offset: -40.0,
    scale: Scale {
        kind: ScaleKind::StepsPerUnit(2.0),
        offset: -40.0,
    },
    min: -40.0,
    max: 80.0,
    raw_min: 0,
    raw_max: 240,
    invalid: Some(255),
    unit: "degC",
    choices: &[],
};

#[test]
fn offsets_are_added_on_decode_and_subtracted_on_encode() {
    let t = TEMPERATURE;
    assert_eq!(t.to_phys(0), -40.0);
    assert_eq!(t.to_phys(100), 10.0);
    assert_eq!(t.to_phys(240), 80.0);
    assert_eq!(t.to_raw(-40.0), Ok(0));
    assert_eq!(t.to_raw(10.0), Ok(100));
    assert_eq!(t.to_raw(80.0), Ok(240));
    assert_eq!(
        t.to_raw(81.0),
        Err(RangeError::OutOfRange {
            signal: "Temperature"
        })
    );
    let factor = SignalMeta {
        scale: Scale {
            kind: ScaleKind::Factor(0.5),
            offset: -40.0,
        },
        ..TEMPERATURE
    };
    assert_eq!(factor.to_phys(100), 10.0);
    assert_eq!(factor.to_raw(10.0), Ok(100));
}

/// The generated `from_bytes` (the checks written out per message) agrees with
/// `MessageMeta::validate` on every message: random payloads, and every signal at each raw
/// value around its range, its invalid value and its table's values.
#[test]
fn generated_checks_agree_with_validate() {
    use brake_can_codec::messages::{Message, MESSAGES};
    let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut next = move || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        x
    };
    let mut compared = 0;
    for meta in MESSAGES {
        let check = |data: &[u8; 8]| {
            let ours = Message::decode(meta.id, data).map(|m| *m.data());
            assert_eq!(ours, meta.validate(data), "{} {data:02X?}", meta.name);
        };
        for _ in 0..2000 {
            check(&next().to_le_bytes());
            compared += 1;
        }
        let base = meta.initial_data();
        for s in meta.signals {
            let mut raws = vec![s.raw_min - 1, s.raw_min, s.raw_max, s.raw_max + 1];
            raws.extend(s.invalid);
            raws.extend(s.choices.iter().map(|(v, _)| *v));
            raws.extend(raws.clone().iter().map(|r| r + 1));
            for raw in raws {
                let mut data = base;
                let bits = u64::from_le_bytes(data) & !(((1u64 << s.len) - 1) << s.start);
                let field = (raw as u64) & ((1u64 << s.len) - 1);
                data = (bits | field << s.start).to_le_bytes();
                check(&data);
                compared += 1;
            }
        }
        // A wrong length is refused first.
        assert_eq!(
            Message::decode(meta.id, &[0u8; 7]),
            Err(DecodeError::WrongLength)
        );
    }
    assert!(compared > 2000 * MESSAGES.len());
}
