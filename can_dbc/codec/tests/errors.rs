//! The codec's errors say what is wrong, as `Display` and as `core::error::Error`.

use brake_can_codec::messages::{EgoMotion, Message};
use brake_can_codec::{DecodeError, RangeError};
use core::error::Error;

#[test]
fn range_errors_name_the_signal() {
    let mut m = EgoMotion::new();
    let e = m.set_speed(120.0).unwrap_err();
    assert_eq!(e.to_string(), "Speed: value is out of range");
    let e = m.set_speed(f32::NAN).unwrap_err();
    assert_eq!(e, RangeError::NotFinite { signal: "Speed" });
    assert_eq!(e.to_string(), "Speed: value is not finite");
    assert!(e.source().is_none());
}

#[test]
fn decode_errors_say_what_is_wrong() {
    let cases = [
        (
            Message::decode(0x7FF, &[0; 8]).unwrap_err(),
            "no message of the database has this id",
        ),
        (
            Message::decode(EgoMotion::ID, &[0; 7]).unwrap_err(),
            "payload length is not the message's DLC",
        ),
        (
            DecodeError::Range { signal: "Speed" },
            "Speed: raw value is neither in range nor the invalid value",
        ),
    ];
    for (e, text) in cases {
        assert_eq!(e.to_string(), text);
        let dynamic: &dyn Error = &e;
        assert!(dynamic.source().is_none());
    }
}
