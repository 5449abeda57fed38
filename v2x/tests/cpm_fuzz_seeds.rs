//! The cpm_decode fuzz target's seeds, replayed in `cargo test` (the fuzzer itself is a
//! documented command): each decodes, and its fields survive encoding and decoding again.

use v2x::cpm::{decode, encode};

#[test]
fn every_seed_decodes_and_round_trips() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/seeds_cpm");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let bytes = std::fs::read(&path).unwrap();
        let fields = decode(&bytes).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let again = encode(&fields).unwrap();
        assert_eq!(decode(&again).unwrap(), fields, "{}", path.display());
        // Every container is an open type with its own length, and the last one ends the
        // message: a truncated seed is refused, never read as other values, never a panic.
        for cut in 0..bytes.len() {
            assert!(
                decode(&bytes[..cut]).is_err(),
                "{} cut at {cut}",
                path.display()
            );
        }
        n += 1;
    }
    assert_eq!(n, 3, "the three committed seeds");
}
