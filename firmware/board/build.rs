//! Picks the board from the target and puts its memory map where cortex-m-rt's link.x finds
//! it: `thumbv7em-none-eabihf` is QEMU's mps2-an386 (Cortex-M4F), `thumbv7m-none-eabi` its
//! mps2-an385 (Cortex-M3), `thumbv6m-none-eabi` its microbit (nRF51, Cortex-M0). Sets
//! `cfg(board = "…")` for the code that differs (core clock, output lines).
use std::{env, fs, path::PathBuf};

fn main() {
    let target = env::var("TARGET").unwrap_or_default();
    let (board, memory) = match target.as_str() {
        "thumbv6m-none-eabi" => ("microbit", "memory/microbit.x"),
        "thumbv7m-none-eabi" => ("an385", "memory/mps2.x"),
        _ => ("an386", "memory/mps2.x"),
    };
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    fs::copy(memory, out.join("memory.x")).expect("the board's memory map is readable");
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rustc-check-cfg=cfg(board, values(\"an385\", \"an386\", \"microbit\"))");
    println!("cargo:rustc-cfg=board=\"{board}\"");
    println!("cargo:rerun-if-changed=memory");
    println!("cargo:rerun-if-changed=build.rs");
}
