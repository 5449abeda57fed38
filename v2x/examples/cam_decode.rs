//! Decodes CAMs for the cross-check against Python `asn1tools` (`ci/cam_asn1tools.py`).
//!
//! Reads one UPER CAM a line from stdin as hex and prints one JSON object a line: the
//! decoded CAM's `CamFields::flatten()` map, or `{"error": "…"}`. With `--reencode` it prints
//! `{"uper_hex": "…"}` instead: the decoded fields encoded again, to compare bytes.
//!
//! `echo 0202… | cargo run -q --release -p v2x --example cam_decode`

use serde_json::{json, Value};
use std::io::{self, BufRead, Write};
use v2x::cam;

fn unhex(s: &str) -> Option<Vec<u8>> {
    if s.len() % 2 != 0 || !s.bytes().all(|b| b.is_ascii_hexdigit()) {
        return None;
    }
    (0..s.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&s[i..i + 2], 16).ok())
        .collect()
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

fn line(text: &str, reencode: bool) -> Value {
    let Some(bytes) = unhex(text.trim()) else {
        return json!({ "error": "not an even number of hex digits" });
    };
    match cam::decode(&bytes) {
        Err(e) => json!({ "error": e.to_string() }),
        Ok(f) if reencode => match cam::encode(&f) {
            Ok(again) => json!({ "uper_hex": hex(&again) }),
            Err(e) => json!({ "error": format!("decoded, but encoding again failed: {e}") }),
        },
        Ok(f) => Value::Object(f.flatten()),
    }
}

fn main() -> io::Result<()> {
    let reencode = match std::env::args().nth(1).as_deref() {
        None => false,
        Some("--reencode") => true,
        Some(other) => {
            eprintln!("cam_decode: unknown argument {other:?} (only --reencode)");
            std::process::exit(2);
        }
    };
    let stdout = io::stdout();
    let mut out = stdout.lock();
    for text in io::stdin().lock().lines() {
        writeln!(out, "{}", line(&text?, reencode))?;
    }
    out.flush()
}
