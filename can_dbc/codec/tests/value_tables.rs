//! The enums generated from the DBC's value tables: their variants are exactly the table's
//! valid entries, raw conversions refuse everything else, and the typed accessors write the
//! same bytes as the raw codec.

use brake_can_codec::messages::{
    BrakeRequest, Class, ControllerStatus, FaultState, SensorObjA, Stage, TriggerCause, V2xObjA,
    WarningLamp,
};
use brake_can_codec::signal::{MessageMeta, SignalMeta};
use brake_can_codec::RangeError;

fn sig(meta: &'static MessageMeta, name: &str) -> &'static SignalMeta {
    meta.signal(name).unwrap()
}

/// The DBC's table of a signal without its invalid value: what the enum must hold.
fn valid_choices(s: &SignalMeta) -> Vec<(i64, &'static str)> {
    s.choices
        .iter()
        .copied()
        .filter(|(v, _)| Some(*v) != s.invalid)
        .collect()
}

macro_rules! check_enum {
    ($ty:ident, $meta:expr, $signal:literal) => {{
        let s = sig($meta, $signal);
        let variants: Vec<(i64, &str)> = $ty::ALL
            .iter()
            .map(|v| (i64::from(v.raw()), v.name()))
            .collect();
        assert_eq!(variants, valid_choices(s), "{}", $signal);
        for raw in 0..=u8::MAX {
            let named = variants.iter().any(|(v, _)| *v == i64::from(raw));
            assert_eq!($ty::from_raw(raw).is_some(), named, "{} raw {raw}", $signal);
            match $ty::try_from(raw) {
                Ok(v) => assert_eq!(u8::from(v), raw),
                Err(e) => {
                    assert!(!named);
                    assert_eq!(e, RangeError::OutOfRange { signal: $signal });
                }
            }
        }
        let invalid = u8::try_from(s.invalid.unwrap()).unwrap();
        assert_eq!(
            $ty::from_raw(invalid),
            None,
            "the invalid value is no variant"
        );
    }};
}

#[test]
fn enums_hold_exactly_the_valid_entries_of_their_tables() {
    check_enum!(Stage, BrakeRequest::META, "Stage");
    check_enum!(FaultState, BrakeRequest::META, "FaultState");
    check_enum!(Class, SensorObjA::META, "Class");
    check_enum!(Class, V2xObjA::META, "Class");
    check_enum!(TriggerCause, ControllerStatus::META, "TriggerCause");
    check_enum!(WarningLamp, ControllerStatus::META, "WarningLamp");
    assert_eq!(
        (
            FaultState::Ok.raw(),
            FaultState::Degraded.raw(),
            FaultState::Fault.raw()
        ),
        (0, 1, 2)
    );
    assert!(FaultState::Ok < FaultState::Degraded && FaultState::Degraded < FaultState::Fault);
}

#[test]
fn typed_setters_write_the_raw_codes_and_getters_read_them_back() {
    for stage in Stage::ALL {
        for fault in FaultState::ALL {
            let mut m = BrakeRequest::new();
            m.set_stage(stage).set_fault_state(fault);
            assert_eq!((m.stage(), m.fault_state()), (Some(stage), Some(fault)));
            assert_eq!(
                (m.stage_raw(), m.fault_state_raw()),
                (i64::from(stage as u8), i64::from(fault as u8))
            );
            // The same bytes as the generic codec writing the raw values.
            let mut raw = BrakeRequest::new().data().to_owned();
            sig(BrakeRequest::META, "Stage")
                .write_raw(&mut raw, i64::from(stage.raw()))
                .unwrap();
            sig(BrakeRequest::META, "FaultState")
                .write_raw(&mut raw, i64::from(fault.raw()))
                .unwrap();
            assert_eq!(*m.data(), raw);
            m.set_stage_invalid().set_fault_state_invalid();
            assert_eq!((m.stage(), m.fault_state()), (None, None));
            assert_eq!((m.stage_raw(), m.fault_state_raw()), (3, 3));
        }
    }
    let mut s = ControllerStatus::new();
    assert_eq!((s.trigger_cause(), s.warning_lamp()), (None, None));
    s.set_trigger_cause(TriggerCause::DriverOverride)
        .set_warning_lamp(WarningLamp::On);
    assert_eq!(
        (s.trigger_cause(), s.warning_lamp()),
        (Some(TriggerCause::DriverOverride), Some(WarningLamp::On))
    );
    assert_eq!((s.trigger_cause_raw(), s.warning_lamp_raw()), (5, 1));
    for class in Class::ALL {
        let mut a = V2xObjA::new();
        a.set_class(class);
        assert_eq!(a.class(), Some(class));
        let back = V2xObjA::from_bytes(a.data()).unwrap();
        assert_eq!(back.class_raw(), i64::from(class.raw()));
    }
    assert_eq!(SensorObjA::new().class(), None, "a new message is invalid");
}

/// Tables of special values (the CAM's `OutOfRange`, `Unavailable`) become enums of exactly
/// those codes; the codec accepts them on the bus; the value getter reads them as `None`.
#[test]
fn special_value_enums_hold_exactly_their_tables_and_decode() {
    use brake_can_codec::messages::{
        Existence, Heading, HeadingConf, LongAccel, MajorOrientation, SemiMajor, SemiMinor,
        SensorObjC, SpeedConf, V2xObjC, V2xObjD, YawRate,
    };
    macro_rules! check_special {
        ($ty:ident, $meta:expr, $signal:literal) => {{
            let s = sig($meta, $signal);
            let variants: Vec<(i64, &str)> = $ty::ALL.iter().map(|v| (v.raw(), v.name())).collect();
            assert_eq!(variants, s.choices.to_vec(), "{}", $signal);
            for (raw, _) in &variants {
                assert!(!s.in_range(*raw) && s.accepts(*raw), "{} {raw}", $signal);
                assert_eq!($ty::from_raw(*raw).map($ty::raw), Some(*raw));
            }
            assert_eq!($ty::from_raw(s.raw_max), None);
            assert!(!s.accepts(s.raw_max + 1) || variants.iter().any(|(v, _)| *v == s.raw_max + 1));
        }};
    }
    check_special!(Heading, V2xObjC::META, "Heading");
    check_special!(YawRate, V2xObjC::META, "YawRate");
    check_special!(LongAccel, V2xObjC::META, "LongAccel");
    check_special!(LongAccel, SensorObjC::META, "LongAccel");
    check_special!(HeadingConf, V2xObjC::META, "HeadingConf");
    check_special!(Existence, SensorObjC::META, "Existence");
    check_special!(SemiMajor, V2xObjD::META, "SemiMajor");
    check_special!(SemiMinor, V2xObjD::META, "SemiMinor");
    check_special!(MajorOrientation, V2xObjD::META, "MajorOrientation");
    check_special!(SpeedConf, V2xObjD::META, "SpeedConf");

    let mut c = V2xObjC::new();
    assert_eq!(c.heading_conf_special(), Some(HeadingConf::Unavailable));
    c.set_heading_conf_special(HeadingConf::OutOfRange).seal(0);
    let back = V2xObjC::from_bytes(c.data()).unwrap();
    assert_eq!((back.heading_conf_raw(), back.heading_conf()), (126, None));
    assert_eq!(back.heading_conf_special(), Some(HeadingConf::OutOfRange));
    c.set_heading_conf(12.5).unwrap();
    assert_eq!(
        (c.heading_conf(), c.heading_conf_special()),
        (Some(12.5), None)
    );
    // 128 and above do not fit; 0 is below the range and no special value.
    // HeadingConf is bits 52..59.
    let data = (u64::from_le_bytes(*c.data()) & !(0x7F << 52)).to_le_bytes();
    assert_eq!(sig(V2xObjC::META, "HeadingConf").read_raw(&data), 0);
    assert!(
        V2xObjC::from_bytes(&data).is_err(),
        "raw 0 is no HeadingConf"
    );
}

/// A table naming every code of the field: no invalid value, the getter returns a variant.
#[test]
fn total_value_tables_need_no_invalid_value() {
    use brake_can_codec::messages::{StationType, V2xObjC, V2xObjCMessage};
    let mut c = V2xObjC::new();
    assert_eq!(
        (c.message(), c.station_type()),
        (V2xObjCMessage::Cam, StationType::Unknown)
    );
    assert_eq!(sig(V2xObjC::META, "StationType").invalid, None);
    for st in StationType::ALL {
        c.set_station_type(st).set_message(V2xObjCMessage::Cpm);
        assert_eq!((c.station_type(), c.message()), (st, V2xObjCMessage::Cpm));
        assert_eq!(c.station_type_raw(), i64::from(st.raw()));
    }
    assert_eq!(StationType::ALL.len(), 16);
    assert_eq!(StationType::RoadSideUnit.raw(), 15);
}
