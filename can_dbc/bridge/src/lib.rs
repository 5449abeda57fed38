//! The mapping between the brake controller's CAN bus and the `controller` crate: the
//! adapter from frames to the controller's [`controller::io::Inputs`], the encoders of the
//! world's inputs and of the controller's [`controller::io::Outputs`], the brake system's
//! receiver, the whole bus of one SIL slot ([`CanLink`]), the candump log format and the fuzz
//! target's body. The messages themselves are `brake-can-codec`, re-exported as [`codec`]
//! (and its modules under their old names, so `brake_can_bridge::messages` works).
//!
//! `no_std`, no heap, no `unsafe`, no panics on wire data. The `std` feature (default) adds
//! the [`candump`] log format for host tools; build firmware with `default-features = false`.
//!
//! ```
//! use brake_can_bridge::{adapter::{Adapter, AdapterConfig, FaultState}, encode::{OutputEncoder, VehicleEncoder}};
//! use brake_can_bridge::actuator;
//! use controller::{Controller, io::*, params::Params, time::Instant};
//!
//! let mut world = Inputs::default();
//! world.ego.speed = 10.0;
//! let (mut bus, mut adapter) = (VehicleEncoder::new(), Adapter::new(AdapterConfig::default()));
//! let (mut ctl, mut tx) = (Controller::new(Params::default().validate().unwrap()), OutputEncoder::new());
//! let now = Instant::from_millis(0);
//! for frame in bus.encode_cycle(now, &world).unwrap() {
//!     adapter.receive(now, &frame).unwrap();
//! }
//! let out = ctl.step(now, &adapter.inputs(now));
//! let frames = tx.encode(&out, adapter.fault_state(now)).unwrap();
//! let cmd = actuator::decode(&frames.brake_request).unwrap();
//! assert_eq!(cmd.request.level, BrakeLevel::None);
//! assert_eq!(cmd.fault, FaultState::Ok);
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

#[cfg(feature = "std")]
extern crate std;

pub mod actuator;
pub mod adapter;
#[cfg(feature = "std")]
pub mod candump;
pub mod encode;
pub mod fault;
pub mod fuzzing;
pub mod link;
pub mod trig;

pub use brake_can_codec as codec;
pub use brake_can_codec::{e2e, frame, messages, signal};

pub use adapter::{
    fault_state_of, Adapter, AdapterConfig, FaultState, RejectCounters, RejectReason,
};
pub use brake_can_codec::{CanFrame, DecodeError, RangeError};
pub use link::{CanLink, LinkError};
