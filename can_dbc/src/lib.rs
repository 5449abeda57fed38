//! The brake controller's CAN interface: the database `brake_controller.dbc`, message types
//! generated from it at build time, E2E protection, and the adapters between frames and the
//! controller's [`controller::io::Inputs`] / [`controller::io::Outputs`].
//!
//! `no_std`, no heap, no `unsafe`, no panics on wire data: every received payload is checked
//! once at the boundary ([`signal::MessageMeta::validate`]) and then read through fixed-size
//! arrays. The `std` feature (default) adds the [`candump`] log format for host tools; build
//! firmware with `default-features = false`.
//!
//! ```
//! use can_dbc::{adapter::{Adapter, AdapterConfig, FaultState}, encode::{OutputEncoder, VehicleEncoder}};
//! use can_dbc::actuator;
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

#[cfg(feature = "std")]
extern crate std;

pub mod actuator;
pub mod adapter;
#[cfg(feature = "std")]
pub mod candump;
pub mod e2e;
pub mod encode;
pub mod frame;
pub mod fuzzing;
pub mod link;
pub mod messages;
pub mod signal;

pub use adapter::{Adapter, AdapterConfig, FaultState, RejectCounters, RejectReason};
pub use frame::CanFrame;
pub use link::{CanLink, LinkError};
pub use signal::{DecodeError, RangeError};
