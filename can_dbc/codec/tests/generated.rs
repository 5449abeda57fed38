//! The committed message types are exactly what the generator makes of the DBC today.
//!
//! The codec compiles `src/generated.rs`, which is committed so that it can be read and
//! reviewed; the build script regenerates the same file into `OUT_DIR`. After a change to
//! `brake_controller.dbc` or to `brake-dbc-codegen`, bless and commit:
//! `BLESS=1 cargo test -p brake-can-codec --test generated`.

const COMMITTED: &str = include_str!("../src/generated.rs");
const REGENERATED: &str = include_str!(concat!(env!("OUT_DIR"), "/messages.rs"));

#[test]
fn generated_code_is_current() {
    if COMMITTED != REGENERATED {
        let line = COMMITTED
            .lines()
            .zip(REGENERATED.lines())
            .position(|(a, b)| a != b)
            .map_or_else(|| "the length".to_string(), |i| format!("line {}", i + 1));
        panic!(
            "src/generated.rs differs from what brake-dbc-codegen makes of the DBC (first at \
             {line}); regenerate with `BLESS=1 cargo test -p brake-can-codec --test generated` \
             and commit it"
        );
    }
}
