//! V2X as it really arrives. The chain of one case, in the order of the flow:
//!
//! world → [`generation`] (when a station sends a CAM, EN 302 637-2 §6.1.3) → [`gnss`]
//! (what its receiver believes its position is) → [`cam`] (the message, UPER) → the
//! station's [`radio`] over the [`channel`] (lost or late) → [`receiver`] (the on-board
//! unit: decode, [`geo`] WGS84 to the scenario's frame, latest CAM per station) → the
//! controller's V2X objects.
//!
//! Collective perception beside it: [`roadside`] (a roadside unit's sensor and its CPM
//! service, ETSI TS 103 324) → [`cpm`] (the CPM, UPER) → the channel → [`receiver`] (the ego
//! recognised among the objects, CAM stations and CPM objects of one road user fused by
//! [`association`]). A roadside
//! unit's CPMs ([`roadside`], [`cpm`]) reach the same unit: each perceived object a track,
//! the ego among them recognised and CAM stations and tracks of one road user fused
//! ([`association`]).
//!
//! [`cam`] is a directory with one file per job: `mod.rs` the public types and the entry
//! points `encode` and `decode`, `dictionary.rs` the data dictionary (fields, "unavailable"
//! values, enumerations, ranges), `asn1.rs` the mapping to and from `c-its-parser`'s types and
//! UPER, `flat.rs` the field-by-field form Python `asn1tools` is compared in, `uper_ext.rs` the
//! workaround that cuts out unknown extension additions rasn 0.28 cannot skip.
//!
//! Each module owns its configuration ([`credentials::SecurityConfig`],
//! [`roadside::RsuConfig`], [`channel::ChannelConfig`], …); [`profile`] composes them into a
//! chain's and sits above them. The modules import each other without a cycle (bottom up:
//! the codecs, models and security, [`credentials`], [`receiver`], [`radio`], [`roadside`],
//! [`profile`], [`chain`], [`attack`]; `tests/layers.rs` fails on a cycle).
//!
//! Every random draw comes from [`rng`]: a seed derived from the case, one stream per
//! stage, so a run is reproducible and independent of the thread count.
#![deny(missing_docs)]

pub mod association;
pub mod attack;
pub mod cam;
pub mod chain;
pub mod channel;
pub mod cpm;
pub mod credentials;
pub mod details;
pub mod generation;
pub mod geo;
pub mod gnss;
pub mod heading;
pub mod inject;
pub mod misbehaviour;
pub mod profile;
pub mod radio;
pub mod receiver;
pub mod rng;
pub mod roadside;
pub mod security;
