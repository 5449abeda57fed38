//! Puts the board's memory.x (the same AN386 memory map) where cortex-m-rt's link.x finds it.
use std::{env, fs, path::PathBuf};

fn main() {
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    fs::copy("../board/memory.x", out.join("memory.x")).expect("../board/memory.x is readable");
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed=../board/memory.x");
    println!("cargo:rerun-if-changed=build.rs");
}
