//! The cam_decode fuzz target's seeds, replayed in `cargo test` (the fuzzer itself is a
//! documented command): each decodes, and its fields survive encoding and decoding again.

use v2x::cam::{decode, encode};

#[test]
fn every_seed_decodes_and_round_trips() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/seeds");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let bytes = std::fs::read(&path).unwrap();
        let fields = decode(&bytes).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let again = encode(&fields).unwrap();
        assert_eq!(decode(&again).unwrap(), fields, "{}", path.display());
        // A truncated seed is refused, or (cut within extension additions we skip anyway)
        // decodes to the same fields: never to other values, never a panic.
        for cut in 0..bytes.len() {
            let got = decode(&bytes[..cut]);
            assert!(
                got.is_err() || got == Ok(fields),
                "{} cut at {cut}",
                path.display()
            );
        }
        n += 1;
    }
    assert_eq!(n, 3, "the three committed seeds");
}
