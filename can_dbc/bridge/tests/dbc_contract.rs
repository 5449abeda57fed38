//! What the database promises, checked on the generated description: the brake request
//! carries stage, target deceleration, jerk, fault state, alive counter and CRC; every message
//! is cyclic and E2E protected and every value signal has an invalid value; the object lists
//! carry the controller's capacity; and the worst-case bus load.

use brake_can_bridge::adapter::LIST_CAPACITY;
use brake_can_bridge::messages::{BrakeRequest, EgoPose, BAUDRATE, MESSAGES};
use brake_can_bridge::signal::MessageMeta;

/// Frames of a message per cycle: object parts go once per object.
fn frames_per_cycle(m: &MessageMeta) -> u32 {
    if m.name.contains("Obj") && !m.name.contains("Header") {
        LIST_CAPACITY as u32
    } else {
        1
    }
}

/// Bits of a classic standard-id data frame with `n` bytes, with worst-case bit stuffing,
/// including the 3-bit interframe space.
fn worst_case_bits(n: u32) -> u32 {
    let stuffable = 34 + 8 * n;
    stuffable + (stuffable - 1) / 4 + 13
}

#[test]
fn brake_request_has_the_required_signals() {
    let names: Vec<_> = BrakeRequest::META.signals.iter().map(|s| s.name).collect();
    for n in [
        "Stage",
        "TargetDecel",
        "Jerk",
        "FaultState",
        "AliveCounter",
        "Crc",
    ] {
        assert!(names.contains(&n), "{n}");
    }
    assert_eq!(
        BrakeRequest::META.signal("TargetDecel").unwrap().unit,
        "m/s^2"
    );
    assert_eq!(BrakeRequest::META.signal("Jerk").unwrap().unit, "m/s^3");
}

#[test]
fn every_message_is_cyclic_protected_and_every_value_signal_has_an_invalid_value() {
    for m in MESSAGES {
        assert_eq!((m.dlc, m.cycle_ms), (8, 10), "{}", m.name);
        assert!(m.e2e, "{} carries AliveCounter and Crc", m.name);
        for s in m.signals {
            let exempt = matches!(s.name, "Crc" | "AliveCounter" | "ObjIndex");
            // A value table naming every code of the field leaves none for an invalid value
            // (`V2xObjC.Message`, `V2xObjC.StationType`).
            let every_code = (0..1i64 << s.len).all(|raw| s.choices.iter().any(|(v, _)| *v == raw));
            assert!(
                exempt || s.invalid.is_some() || (every_code && !s.signed),
                "{}.{}",
                m.name,
                s.name
            );
        }
    }
}

#[test]
fn object_lists_carry_the_controllers_capacity() {
    for name in ["V2xListHeader", "SensorListHeader"] {
        let m = MESSAGES.iter().find(|m| m.name == name).unwrap();
        assert_eq!(
            m.signal("NumObjects").unwrap().raw_max,
            controller::MAX_V2X_OBJECTS as i64
        );
    }
    for name in [
        "V2xObjA",
        "V2xObjB",
        "V2xObjC",
        "V2xObjD",
        "SensorObjA",
        "SensorObjB",
        "SensorObjC",
    ] {
        let m = MESSAGES.iter().find(|m| m.name == name).unwrap();
        assert_eq!(
            m.signal("ObjIndex").unwrap().raw_max + 1,
            controller::MAX_SENSOR_OBJECTS as i64
        );
    }
}

#[test]
#[allow(clippy::approx_constant)]
fn heading_limit_matches_the_dbc() {
    let h = EgoPose::META.signal("Heading").unwrap();
    assert_eq!((h.min, h.max), (-3.1415, 3.1415));
}

/// The confidence ranges the bridge codes with are the DBC's.
#[test]
fn confidence_ranges_match_the_dbc() {
    use brake_can_bridge::adapter::confidence_range as r;
    let range = |m: &str, s: &str| {
        let m = MESSAGES.iter().find(|x| x.name == m).unwrap();
        let s = m.signal(s).unwrap();
        (s.min, s.max)
    };
    assert_eq!(
        range("V2xObjC", "HeadingConf"),
        (r::HEADING_DEG_MIN, r::HEADING_DEG_MAX)
    );
    for s in ["SemiMajor", "SemiMinor"] {
        assert_eq!(range("V2xObjD", s), (r::SEMI_AXIS_MIN, r::SEMI_AXIS_MAX));
    }
    assert_eq!(range("V2xObjD", "SpeedConf"), (r::SPEED_MIN, r::SPEED_MAX));
}

/// 63 frames per 10 ms at full capacity (3 + 4 per V2X object, 2 + 3 per sensor object of
/// each list, plus 5 single messages): 85.1 % of 1 Mbit/s with worst-case stuffing.
#[test]
fn worst_case_bus_load_is_known() {
    let frames: u32 = MESSAGES.iter().map(|m| frames_per_cycle(m)).sum();
    let bits: u32 = MESSAGES
        .iter()
        .map(|m| frames_per_cycle(m) * worst_case_bits(u32::from(m.dlc)))
        .sum();
    let load = f64::from(bits) / (f64::from(BAUDRATE) * 0.010);
    assert_eq!((frames, worst_case_bits(8), BAUDRATE), (63, 135, 1_000_000));
    assert!((load - 0.8505).abs() < 1e-4, "{load}");
}
