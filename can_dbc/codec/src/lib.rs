//! The brake controller's CAN database `brake_controller.dbc` as a codec: the message types
//! generated from it, the signal and message descriptions they share, classic CAN frames and
//! E2E protection (CRC-8 and alive counter). It knows nothing of the controller; the mapping
//! between frames and the controller's inputs and outputs is `brake-can-bridge`.
//!
//! `no_std`, no heap, no `unsafe`, no panics on wire data: every received payload is checked
//! once at the boundary ([`signal::MessageMeta::validate`]) and then read through fixed-size
//! arrays.
//!
//! ```
//! use brake_can_codec::messages::{BrakeRequest, Message, Stage};
//! let mut m = BrakeRequest::new();
//! m.set_stage(Stage::Partial).set_target_decel(4.0).unwrap().seal(3);
//! let frame = m.to_frame();
//! let Ok(Message::BrakeRequest(back)) = Message::decode(BrakeRequest::ID, m.data()) else {
//!     panic!("not decoded")
//! };
//! assert_eq!((back.stage(), back.target_decel()), (Some(Stage::Partial), Some(4.0)));
//! assert!(back.crc_ok());
//! assert_eq!(embedded_can::Frame::dlc(&frame), 8);
//! ```
#![cfg_attr(not(test), no_std)]
#![forbid(unsafe_code)]
#![deny(missing_docs)]
#![cfg_attr(
    not(test),
    deny(
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::panic,
        clippy::indexing_slicing
    )
)]

pub mod e2e;
pub mod frame;
pub mod messages;
pub mod signal;

pub use frame::{pad8, CanFrame};
pub use signal::{DecodeError, RangeError};
