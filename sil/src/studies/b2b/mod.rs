//! The fixed-point controller back to back with the `f32` one: each case run by both
//! ([`run`]) and what that showed ([`report`]).

pub mod report;
pub mod run;
