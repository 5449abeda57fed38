//! OpenSCENARIO XML 1.2 and OpenDRIVE 1.7: a case written as a scenario file ([`xosc`]) and
//! its road network ([`xodr`]) by a small writer of our own ([`xml`]), a scenario's variations
//! as a `ParameterValueDistribution` ([`xosc::distribution_document`]), and the subset read
//! back into a case ([`import`], with the parameters and expressions of [`expr`]).
//!
//! The SIL's frame is the files' world frame: the junction at the origin, x east, y north,
//! headings in rad from x. Numbers are written in Rust's shortest round-trip form and speeds
//! as `${$EgoSpeedKph / 3.6}` of declared km/h parameters, so that an exported case reads
//! back bit for bit.

pub mod expr;
pub mod import;
pub mod xml;
pub mod xodr;
pub mod xosc;
