//! Replays the fuzz corpus (`can_dbc/fuzz/corpus/frames`) through the fuzz target's body, and keeps
//! the generated seeds current (`CAN_DBC_BLESS=1 cargo test -p brake-can-bridge --test fuzz_corpus`
//! rewrites them after a database change).

mod common;

use brake_can_bridge::encode::VehicleEncoder;
use brake_can_bridge::fuzzing::{record, run};
use controller::geometry::Vec2;
use controller::io::*;
use controller::time::Instant;
use std::path::PathBuf;

fn corpus_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../fuzz/corpus/frames")
}

/// Three cycles of a crossing with one V2X and one sensor object: 12 frames each.
fn valid_cycles() -> Vec<u8> {
    let mut world = Inputs::default();
    world.ego.speed = 10.0;
    let object = |id| V2xObject {
        id,
        timestamp: Instant::from_millis(0),
        position: Vec2::new(9.0, 12.0),
        velocity: Vec2::new(-8.0, 0.0),
        length: 4.6,
        width: 1.8,
        class: ObjectClass::Car,
        motion: Default::default(),
        confidence: Default::default(),
        origin: Default::default(),
    };
    world.v2x.push(object(1)).unwrap();
    let o = object(2);
    world.sensor.push(common::seen_by_sensors(&o)).unwrap();
    let mut enc = VehicleEncoder::new();
    let mut out = Vec::new();
    for k in 0..3 {
        let frames = enc
            .encode_cycle(Instant::from_millis(10 * k), &world)
            .unwrap();
        for (i, f) in frames.iter().enumerate() {
            out.extend_from_slice(&record(if i == 0 && k > 0 { 10 } else { 0 }, f));
        }
    }
    out
}

#[test]
fn generated_seeds_are_current() {
    let path = corpus_dir().join("valid_cycles");
    let now = valid_cycles();
    if std::env::var_os("CAN_DBC_BLESS").is_some() {
        std::fs::write(&path, &now).unwrap();
    }
    assert_eq!(
        std::fs::read(&path).unwrap(),
        now,
        "re-bless the corpus seeds"
    );
    assert_eq!(
        run(&now),
        36,
        "every frame of three clean cycles is accepted"
    );
}

#[test]
fn corpus_replays_without_panic() {
    let mut files: Vec<_> = std::fs::read_dir(corpus_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    assert!(files.len() >= 4, "the committed seeds are there");
    for f in &files {
        let data = std::fs::read(f).unwrap();
        let accepted = run(&data);
        let frames_at_most = data.len() as u32 / 4;
        assert!(
            accepted <= frames_at_most,
            "{}: {accepted} accepted",
            f.display()
        );
    }
}

#[test]
fn corrupted_seeds_are_rejected() {
    let mut data = valid_cycles();
    // Flip one payload bit of every record: every frame then fails its CRC.
    let mut i = 0;
    while i + 4 < data.len() {
        let len = usize::from(data[i + 1] >> 4);
        data[i + 5] ^= 0x04;
        i += 4 + len;
    }
    assert_eq!(run(&data), 0);
}

#[test]
fn known_seeds_give_known_results() {
    let accepted = |name: &str| run(&std::fs::read(corpus_dir().join(name)).unwrap());
    assert_eq!(accepted("valid_cycles"), 36);
    assert_eq!(accepted("truncated"), 12, "only whole records count");
    assert_eq!(
        accepted("silent_gap"),
        27,
        "after a timeout the counters re-synchronise"
    );
    assert_eq!(
        accepted("odd_frames"),
        0,
        "extended, remote, over-long, empty: all rejected"
    );
    assert_eq!(accepted("garbage"), 0);
}
