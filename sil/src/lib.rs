//! Software-in-the-loop harness of the V2X-enhanced 2-stage brake (SPEC §2-§4).
//!
//! The world advances in fixed 10 ms slots: vehicles as rectangles on the kinematic bicycle
//! model, a brake actuator with dead time and jerk, buildings and parked-car rows that block
//! the onboard sensors' line of sight, V2X, detection delays, the paper's 35 scenarios and
//! 4175 variations. Each slot drives the `controller` crate once through its public API.
//! Results are aggregated as the paper does (and pooled), and compared with its Table V.
#![deny(missing_docs)]

pub mod actuator;
pub mod cli;
pub mod cli_run;
pub mod config;
pub mod geometry;
pub mod kpi;
pub mod plot;
pub mod report;
pub mod runner;
pub mod scenarios;
pub mod sensors;
pub mod timing;
pub mod vehicle;
pub mod world;
