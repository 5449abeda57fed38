//! Running cases: a configuration prepared once ([`Harness`]), the controller behind its
//! link ([`ecu`]), what it is told each slot ([`inputs`]), the slot loop of one case
//! ([`case`]), one case for many configurations at once (`shared`: configurations whose
//! brake requests agree share one world), the parallel run of whole configurations
//! ([`batch`]), the fixed-point controller back to back with the `f32` one ([`b2b`]) and
//! the host timing of the controller step ([`timing`]); sweeps split into shards and merged
//! again ([`shard`]).

pub mod b2b;
pub mod batch;
pub mod case;
pub mod ecu;
pub mod error;
pub mod harness;
pub mod inputs;
pub mod shard;
mod shared;
pub mod timing;

pub use batch::{run_all, run_all_over, run_harnesses, CaseResult, ConfigRun};
pub use case::{run_case, NoObserver, Observer, Outcome, SlotView};
pub use ecu::{outputs_f32, BusStats, Transport};
pub use error::HarnessError;
pub use harness::{controller_params, with_ego_shape, Harness};
