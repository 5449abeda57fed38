//! Arbitrary cycles of `Inputs` through `Controller::step` (see `step_body.rs`): no panic, no
//! AEB from V2X-only inputs, `step_f32` equal to `step`, every request a valid deceleration.
#![no_main]

use libfuzzer_sys::fuzz_target;

#[path = "step_body.rs"]
mod step_body;

fuzz_target!(|data: &[u8]| {
    if let Err(v) = step_body::run(data, 4096) {
        panic!("{v:?}");
    }
});
