//! Software-in-the-loop harness of the V2X-enhanced 2-stage brake: the simulated world,
//! its case loop around the controller, and the reports.
//!
//! The modules read like the flow of a run:
//! - [`world`]: geometry, vehicles, the brake actuator, sensors with occlusion, the paper's
//!   35 scenarios and 4175 variations, and the two vehicles at the crossing. The world
//!   advances in fixed 10 ms slots: vehicles as rectangles on the kinematic bicycle model, a
//!   brake actuator with dead time and jerk, buildings and parked-car rows that block the
//!   onboard sensors' line of sight, V2X, detection delays.
//! - [`run`]: a configuration prepared once ([`run::Harness`]), the controller behind its
//!   direct or CAN link ([`run::ecu`]), the slot loop of one case ([`run::case`]), the
//!   parallel run of whole configurations ([`run::batch`]) and the host timing of the step.
//!   Each slot drives the `controller` crate once through its public API.
//! - [`report`]: KPIs and severities, Table V beside the paper's, the timeline of one case,
//!   and the SVG drawings.
//!
//! - [`v2x`]: which V2X a configuration gets: the paper's ideal one, none, or the `v2x`
//!   crate's CAM chain (profiles in `config/v2x/`), and the attribution of each 2-stage
//!   case to V2X.
//!
//! [`schema`] (the `sil-schema` crate) holds the types of what `sil run --json` records.
//! [`config`] holds every default, shipped as `config/default.toml`. The `sil` command line
//! is the binary's own code and nothing here depends on it.
#![deny(missing_docs)]

pub use sil_schema as schema;

pub mod config;
pub mod families;
pub mod faults;
pub mod report;
pub mod run;
pub mod v2x;
pub mod world;
