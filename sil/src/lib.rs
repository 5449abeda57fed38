//! Software-in-the-loop harness of the V2X-enhanced 2-stage brake: the simulated world,
//! the link to the controller, the case loop, the reports and the studies built on them.
//!
//! Six layers, each importing only those below it (`tests/layers.rs` fails the build
//! otherwise; ARCHITECTURE.md has the code map):
//! 1. [`model`]: the simulated world — geometry, vehicles, the brake actuator, sensors with
//!    occlusion, the paper's 35 scenarios and their variations, injury risk, the input
//!    limits, and [`model::config::SimConfig`], what a run needs.
//! 2. [`link`]: what a configuration's controller is told and how — a configuration
//!    prepared once ([`link::harness::Harness`]), its V2X (ideal, none, or the `v2x` crate's
//!    CAM chain), the messages of a slot, the controller behind its direct or CAN link.
//! 3. [`engine`]: the slot loop of a case, the cohort that runs one case for many
//!    configurations at once, and the parallel executor.
//! 4. [`report`]: KPIs and severities, the Table V report, the attribution of cases to V2X,
//!    the timeline of one case and the drawings.
//! 5. [`studies`]: Table V's reproduction, the encounter families, the fault sweep, sweeps
//!    and their shards, the back-to-back run of both scalars: each owns its configuration
//!    section, its checks, its cases and its rows.
//! 6. [`config`]: a configuration file, composed of the run's and the studies' sections.
//!
//! [`schema`] (the `sil-schema` crate) holds the types of what `sil run --json` records.
//! The `sil` command line is the binary's own code and nothing here depends on it.
#![deny(missing_docs)]

pub use sil_schema as schema;

pub mod config;
pub mod engine;
pub mod link;
pub mod model;
pub mod report;
pub mod studies;
