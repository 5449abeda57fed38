//! What a configuration's controller is told, and how (layer 2 of 6, above [`crate::model`]):
//! a configuration prepared once ([`harness`]), which V2X it gets and the glue from the world
//! to the `v2x` crate's CAM chain ([`v2x_feed`], [`clutter`]), the messages of one slot
//! ([`inputs`]), the controller behind its direct or CAN link ([`ecu`]), the host timing of
//! its step ([`timing`]) and what can go wrong on the way ([`error`]); the attacker of an
//! attack encounter on the air ([`attack_feed`]) and each configuration's sensor
//! cross-check of its V2X objects ([`crosscheck`]), the radio path of every station
//! ([`radio_path`]), the V2X station a road user is ([`station`]), and the roadside unit's
//! site and what it sees of the world ([`rsu_feed`]).

pub mod attack_feed;
pub mod clutter;
pub mod crosscheck;
pub mod ecu;
pub mod error;
pub mod harness;
pub mod inputs;
pub mod radio_path;
pub mod rsu_feed;
pub mod station;
pub mod timing;
pub mod tracker;
pub mod v2x_feed;
