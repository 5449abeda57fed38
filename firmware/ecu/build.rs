//! Puts the board's memory map (the same AN386 map, `board/memory/mps2.x`) where cortex-m-rt's
//! link.x finds it, and sets `cfg(board = "an386")` for the board's output lines.
use std::{env, fs, path::PathBuf};

fn main() {
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    fs::copy("../board/memory/mps2.x", out.join("memory.x"))
        .expect("../board/memory/mps2.x is readable");
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rustc-check-cfg=cfg(board, values(\"an385\", \"an386\", \"microbit\"))");
    println!("cargo:rustc-cfg=board=\"an386\"");
    println!("cargo:rerun-if-changed=../board/memory/mps2.x");
    println!("cargo:rerun-if-changed=build.rs");
}
