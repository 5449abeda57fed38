//! Arbitrary bytes through `v2x::cam::decode`: it must never panic, and whatever it accepts
//! must encode and decode again to the same fields (so `decode` returns only what `encode`
//! can send). Seeds in `seeds/`: the car and the cyclist of the `cam` tests (`cam/fixtures.rs`)
//! as asn1tools encodes them, and the car with extension additions
//! (`unknown_extension_additions_are_skipped` in `cam/uper_ext.rs`).
#![no_main]

use libfuzzer_sys::fuzz_target;
use v2x::cam;

fuzz_target!(|data: &[u8]| {
    if let Ok(fields) = cam::decode(data) {
        let again = match cam::encode(&fields) {
            Ok(bytes) => bytes,
            Err(e) => panic!("decoded {fields:?}, but encoding it again failed: {e}"),
        };
        assert_eq!(cam::decode(&again), Ok(fields), "{again:02x?}");
    }
});
