//! Message types generated at build time from `brake_controller.dbc`.
//!
//! Each message is a struct over its 8-byte payload with a getter (`None` for the invalid
//! value), a range-checked setter returning [`RangeError`], a `set_…_invalid` where the DBC
//! defines an invalid value, raw accessors, and for protected messages `seal`/`crc_ok`.
//! A value of such a struct always holds in-range or invalid signals: `from_bytes` checks
//! every signal once, and setters refuse out-of-range values.
//!
//! ```
//! use brake_can_codec::messages::{EgoMotion, Message};
//! use brake_can_codec::RangeError;
//! let mut m = EgoMotion::new();
//! assert_eq!(m.speed(), None);
//! m.set_speed(13.89).unwrap().seal(5);
//! assert!(m.crc_ok());
//! assert_eq!(m.set_speed(120.0).err(), Some(RangeError::OutOfRange { signal: "Speed" }));
//! let Ok(Message::EgoMotion(back)) = Message::decode(EgoMotion::ID, m.data()) else { panic!() };
//! assert!((back.speed().unwrap() - 13.89).abs() < 0.005);
//! ```

// The DBC's ±3.1415 rad heading range is a number, not an approximation of π.
#![allow(clippy::approx_constant)]

use crate::frame::CanFrame;
use crate::signal::{DecodeError, MessageMeta, RangeError, Scale, ScaleKind, SignalMeta};

// Committed, generated from the DBC by `brake-dbc-codegen`; the `generated` test checks it is
// current (bless: `BLESS=1 cargo test -p brake-can-codec --test generated`).
include!("generated.rs");

/// The description of the message with this id.
///
/// ```
/// assert_eq!(brake_can_codec::messages::meta_by_id(0x100).unwrap().name, "BrakeRequest");
/// assert!(brake_can_codec::messages::meta_by_id(0x7FF).is_none());
/// ```
pub fn meta_by_id(id: u16) -> Option<&'static MessageMeta> {
    MESSAGES.iter().copied().find(|m| m.id == id)
}
