//! Running cases (layer 3 of 6, above [`crate::link`]): the slot loop of one case
//! ([`case`]), one case for many configurations at once ([`cohort`]: configurations whose
//! brake requests agree share one world), and the parallel run of whole configurations with
//! its one chunk rule ([`batch`]).

pub mod batch;
pub mod case;
pub mod cohort;

pub use crate::link::ecu::BusStats;
pub use crate::link::error::HarnessError;
pub use crate::link::harness::{
    controller_params, mode_params, with_ego_shape, Harness, Transport,
};
pub use batch::{run_all, run_all_over, run_harnesses, CaseResult, ConfigRun};
pub use case::{NoObserver, Observer, Outcome, SlotView};
pub use cohort::run_case;
