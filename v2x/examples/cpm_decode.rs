//! Decodes CPMs for the cross-check against Python `asn1tools` (`ci/cpm_asn1tools.py`).
//!
//! Reads one UPER CPM a line from stdin as hex and prints one JSON object a line: the
//! decoded CPM's `CpmFields::flatten()` map, or `{"error": "…"}`. With `--reencode` it prints
//! `{"uper_hex": "…"}` instead: the decoded fields encoded again, to compare bytes.
//!
//! `echo 020e… | cargo run -q --release -p v2x --example cpm_decode`
//!
//! With `--sample-log CSV JSON` it reads nothing and writes a small recording in the form of
//! a `sil run --cpm-log CSV --json JSON` pair instead (a roadside unit's CPMs over one second,
//! sent, received and lost), for `ci/cpm_asn1tools.py selftest` to test its `check` on.

use serde_json::{json, Value};
use std::io::{self, BufRead, Write};
use v2x::cpm::{self, sensor_type, vehicle_sub_class, CartesianPair, Classification};
use v2x::cpm::{CpmFields, ObjectClass, PerceivedObject, SensorInformation, ValueConfidence};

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
    match cpm::decode(&bytes) {
        Err(e) => json!({ "error": e.to_string() }),
        Ok(f) if reencode => match cpm::encode(&f) {
            Ok(again) => json!({ "uper_hex": hex(&again) }),
            Err(e) => json!({ "error": format!("decoded, but encoding again failed: {e}") }),
        },
        Ok(f) => Value::Object(f.flatten()),
    }
}

/// The CPMs of a roadside unit over one second at 10 Hz: a car coming from the north at
/// 50 km/h, a pedestrian from the east from the fourth CPM on, the camera described in every
/// fifth.
fn sample() -> Vec<CpmFields> {
    (0..10i32)
        .map(|k| {
            let mut f = CpmFields {
                reference_time: 662_169_600_000 + 100 * u64::from(k.unsigned_abs()),
                latitude: 481_234_567,
                longitude: 115_678_901,
                semi_major_confidence: 10,
                semi_minor_confidence: 10,
                semi_major_orientation: 0,
                altitude_value: 52_000,
                ..CpmFields::unavailable(901)
            };
            if k % 5 == 0 {
                let camera = SensorInformation {
                    sensor_id: 1,
                    sensor_type: sensor_type::MONOVIDEO,
                    range: 600,
                    opening_start: 450,
                    opening_end: 1350,
                    shadowing_applies: true,
                };
                let _ = f.sensors.push(camera);
            }
            let car = PerceivedObject {
                measurement_delta_time: -50,
                x_confidence: 40,
                y_confidence: 60,
                velocity: Some(CartesianPair {
                    x: 0,
                    x_confidence: 30,
                    y: -1389,
                    y_confidence: 30,
                }),
                z_angle: Some(ValueConfidence {
                    value: 2700,
                    confidence: 20,
                }),
                length: Some(ValueConfidence {
                    value: 45,
                    confidence: 3,
                }),
                width: Some(ValueConfidence {
                    value: 18,
                    confidence: 2,
                }),
                object_age: Some(u16::try_from(300 + 100 * k).unwrap_or(2047)),
                classification: Some(Classification {
                    class: ObjectClass::Vehicle(vehicle_sub_class::PASSENGER_CAR),
                    confidence: 85,
                }),
                ..PerceivedObject::at(1, -250, 4000 - 139 * k)
            };
            let _ = f.objects.push(car);
            if k >= 3 {
                let walker = PerceivedObject {
                    velocity: Some(CartesianPair {
                        x: -140,
                        x_confidence: 20,
                        y: 0,
                        y_confidence: 20,
                    }),
                    classification: Some(Classification {
                        class: ObjectClass::Pedestrian(cpm::pedestrian::ORDINARY_PEDESTRIAN),
                        confidence: 70,
                    }),
                    ..PerceivedObject::at(2, 1500 - 14 * k, 300)
                };
                let _ = f.objects.push(walker);
            }
            f
        })
        .collect()
}

/// Writes [`sample`] as a CPM log (`t_s,station_id,event,uper_hex`) and a recording whose
/// `cpms` has the same rows, `fields` on the sent ones; every third CPM is lost.
fn sample_log(csv_path: &str, json_path: &str) -> io::Result<()> {
    let mut csv = String::from("t_s,station_id,event,uper_hex\n");
    let mut rows = Vec::new();
    for (k, f) in sample().iter().enumerate() {
        let bytes = cpm::encode(f).map_err(|e| io::Error::other(e.to_string()))?;
        let t = 0.1 * k as f64;
        let fate = if k % 3 == 2 { "lost" } else { "received" };
        for (t_s, event) in [(t, "sent"), (t + 0.002, fate)] {
            csv.push_str(&format!(
                "{t_s:.3},{},{event},{}\n",
                f.station_id,
                hex(&bytes)
            ));
            let mut row = json!({ "t_s": t_s, "station_id": f.station_id, "event": event });
            if event == "sent" {
                row["fields"] = Value::Object(f.flatten());
            }
            rows.push(row);
        }
    }
    std::fs::write(csv_path, csv)?;
    std::fs::write(json_path, json!({ "cpms": rows }).to_string())
}

fn main() -> io::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let reencode = match args.iter().map(String::as_str).collect::<Vec<_>>()[..] {
        [] => false,
        ["--reencode"] => true,
        ["--sample-log", csv, json] => return sample_log(csv, json),
        _ => {
            eprintln!(
                "cpm_decode: unknown arguments {args:?} (--reencode, or --sample-log CSV JSON)"
            );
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
