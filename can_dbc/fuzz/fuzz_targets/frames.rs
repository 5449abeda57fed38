//! Arbitrary frame sequences through the decoder, the adapter and the actuator decoder.
//! The body lives in `brake_can_bridge::fuzzing::run`, so `bridge/tests/fuzz_corpus.rs` replays the corpus
//! through exactly this code in the normal test suite.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = brake_can_bridge::fuzzing::run(data);
});
