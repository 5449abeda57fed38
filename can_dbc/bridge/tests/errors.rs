//! The bridge's errors say what is wrong, as `Display` and as `core::error::Error`; a
//! `LinkError` gives the error it wraps as its `source`.

use brake_can_bridge::candump::parse_line;
use brake_can_bridge::{LinkError, RangeError, RejectReason};
use core::error::Error;

#[test]
fn reject_reasons_display_their_meaning() {
    let cases = [
        (
            RejectReason::UnknownId,
            "not a standard data frame of a message the controller receives",
        ),
        (
            RejectReason::WrongLength,
            "length differs from the message's DLC",
        ),
        (RejectReason::Crc, "CRC does not match data id and payload"),
        (
            RejectReason::Counter,
            "alive counter repeated, skipped or not the open list's",
        ),
        (
            RejectReason::Range,
            "a signal is outside its range and not its invalid value",
        ),
        (
            RejectReason::Inconsistent,
            "object frame belongs to no open list",
        ),
        (
            RejectReason::Timeout,
            "message not received for longer than the timeout",
        ),
    ];
    for (e, text) in cases {
        assert_eq!(e.to_string(), text);
        assert!(e.source().is_none());
    }
}

#[test]
fn link_errors_wrap_their_cause() {
    let range = RangeError::OutOfRange { signal: "ObjId" };
    let e = LinkError::Encode(range);
    assert_eq!(e.to_string(), "a value the CAN database cannot carry");
    let source = e.source().unwrap();
    assert_eq!(source.to_string(), "ObjId: value is out of range");
    assert_eq!(source.downcast_ref::<RangeError>(), Some(&range));

    let e = LinkError::Rejected(RejectReason::Crc);
    assert_eq!(
        e.to_string(),
        "a frame of the link was rejected by its receiver"
    );
    let source = e.source().unwrap();
    assert_eq!(
        source.downcast_ref::<RejectReason>(),
        Some(&RejectReason::Crc)
    );
}

#[test]
fn candump_parse_errors_say_what_is_wrong() {
    let e = parse_line("(1700000000.01) can0 1A0#00").unwrap_err();
    assert_eq!(
        e.to_string(),
        "not a candump log line: timestamp fraction is not 6 digits"
    );
    assert!(e.source().is_none());
}
