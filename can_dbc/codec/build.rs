//! Regenerates the message types from `../brake_controller.dbc` into `OUT_DIR/messages.rs`.
//!
//! The crate compiles the committed copy, `src/generated.rs`; the test `generated` fails when
//! the two differ. `BLESS=1` makes this script also overwrite the committed copy (run
//! `BLESS=1 cargo test -p brake-can-codec --test generated` after changing the DBC or the
//! generator, and commit the result). That works even when the old copy no longer compiles.

use std::{env, fs, path::Path};

const DBC: &str = "../brake_controller.dbc";
const COMMITTED: &str = "src/generated.rs";

fn main() {
    println!("cargo:rerun-if-changed={DBC}");
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-env-changed=BLESS");
    let text = fs::read_to_string(DBC).unwrap_or_else(|e| panic!("cannot read {DBC}: {e}"));
    let code = brake_dbc_codegen::generate(&text).unwrap_or_else(|e| panic!("{DBC}: {e}"));
    let out_dir = env::var_os("OUT_DIR").unwrap_or_else(|| panic!("cargo sets OUT_DIR"));
    let out = Path::new(&out_dir).join("messages.rs");
    fs::write(&out, &code).unwrap_or_else(|e| panic!("cannot write {}: {e}", out.display()));
    if env::var_os("BLESS").is_some_and(|v| v != "0") {
        fs::write(COMMITTED, &code).unwrap_or_else(|e| panic!("cannot write {COMMITTED}: {e}"));
    }
}
