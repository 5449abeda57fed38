//! Running cases: a configuration prepared once ([`Harness`]), the controller behind its
//! link ([`ecu`]), what it is told each slot ([`inputs`]), the slot loop of one case
//! ([`case`]), the parallel run of whole configurations ([`batch`]) and the host timing of
//! the controller step ([`timing`]); sweeps split into shards and merged again ([`shard`]).

pub mod batch;
pub mod case;
pub mod ecu;
pub mod error;
pub mod harness;
pub mod inputs;
pub mod shard;
pub mod timing;

pub use batch::{run_all, run_all_over, CaseResult, ConfigRun};
pub use case::{run_case, NoObserver, Observer, Outcome, SlotView};
pub use ecu::{BusStats, Transport};
pub use error::HarnessError;
pub use harness::{controller_params, with_ego_shape, Harness};
