//! Arbitrary bytes through `v2x::cpm::decode`: it must never panic, and whatever it accepts
//! must encode and decode again to the same fields (so `decode` returns only what `encode`
//! can send). Seeds in `seeds_cpm/`: the crossing and the lone roadside unit of the `cpm`
//! tests (`cpm/fixtures.rs`) as asn1tools encodes them, and the crossing with extension
//! additions (`unknown_extension_additions_are_skipped` in `cpm/uper_ext.rs`).
#![no_main]

use libfuzzer_sys::fuzz_target;
use v2x::cpm;

fuzz_target!(|data: &[u8]| {
    if let Ok(fields) = cpm::decode(data) {
        let again = match cpm::encode(&fields) {
            Ok(bytes) => bytes,
            Err(e) => panic!("decoded {fields:?}, but encoding it again failed: {e}"),
        };
        assert_eq!(cpm::decode(&again), Ok(fields), "{again:02x?}");
    }
});
