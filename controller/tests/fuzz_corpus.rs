//! Replays the `step` fuzz corpus (`controller/fuzz/corpus/step`) through the fuzz target's
//! body, checks that the body reaches both stages, and keeps the generated seeds current
//! (`CONTROLLER_BLESS=1 cargo test -p controller --test fuzz_corpus` rewrites them). The long
//! run over generated inputs is `#[ignore]`d: see the README for its command and figures.

#[path = "../fuzz/fuzz_targets/step_body.rs"]
mod step_body;

use std::path::PathBuf;
use step_body::{run, Ran};

fn corpus_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fuzz/corpus/step")
}

/// Writes inputs in the body's format, every number as raw `f32` bits.
#[derive(Default)]
struct Enc(Vec<u8>);

impl Enc {
    fn num(&mut self, v: f32) {
        self.0.push(0);
        self.0.extend_from_slice(&v.to_le_bytes());
    }

    fn nums(&mut self, vs: &[f32]) {
        vs.iter().for_each(|v| self.num(*v));
    }

    /// An object `age` slots old: id, stamp, position, velocity, a car's size, class car.
    fn object(&mut self, id: u8, position: [f32; 2], velocity: [f32; 2]) {
        self.0.extend_from_slice(&[id, 0]);
        self.nums(&[position[0], position[1], velocity[0], velocity[1], 4.6, 1.8]);
        self.0.push(1);
    }
}

/// `cycles` cycles of the ego at 15 m/s heading north towards a car standing 30 m ahead,
/// reported over V2X (local frame) and, if `sensor`, by the sensors (ego frame); the sensor
/// list times out from cycle `sensor_lost_from` on.
fn approach(cycles: usize, sensor: bool, sensor_lost_from: usize) -> Vec<u8> {
    let mut e = Enc::default();
    for k in 0..cycles {
        let y = 15.0 * 0.01 * k as f32;
        e.0.push(if k == 0 { 0 } else { 10 });
        e.nums(&[0.0, y, 0.0, 1.0, 15.0, 0.0, 0.0, 0.0]); // ego
        e.nums(&[0.0, 0.0, 0.0]); // driver still
        e.0.push(1);
        e.object(1, [0.0, 30.0], [0.0, 0.0]);
        e.0.push(u8::from(sensor));
        if sensor {
            e.object(2, [30.0 - y, 0.0], [-15.0, 0.0]);
        }
        e.0.push(u8::from(k >= sensor_lost_from)); // the timeouts byte
    }
    e.0
}

/// Full lists, duplicated ids, NaN and huge values, stale and future stamps.
fn hostile(cycles: usize) -> Vec<u8> {
    let mut e = Enc::default();
    for k in 0..cycles {
        e.0.push(if k % 7 == 0 { 0 } else { 10 });
        let odd = [f32::NAN, f32::INFINITY, -1e30, 1e-40, f32::MAX][k % 5];
        e.nums(&[0.0, 0.15 * k as f32, 0.0, 1.0, 15.0, 0.0, 0.0, 0.0]);
        e.nums(&[0.0, 0.0, 0.0]);
        e.0.push(9); // one more than fits
        for i in 0..9u8 {
            e.0.extend_from_slice(&[i % 3, if i % 4 == 0 { 200 } else { 0 }]);
            e.nums(&[odd * f32::from(i % 2), 20.0, 0.0, 0.0, 4.6, 1.8]);
            e.0.push(i);
        }
        e.0.push(9);
        for i in 0..9u8 {
            e.0.extend_from_slice(&[i % 2, if i % 8 == 7 { 15 } else { 0 }]);
            e.nums(&[
                20.0 - 0.15 * k as f32,
                odd * f32::from(i % 3),
                -15.0,
                0.0,
                4.6,
                1.8,
            ]);
            e.0.push(1);
        }
        e.0.push([0, 1, 8, 9][k % 4]); // no list, the sensor's, the V2X's, both timed out
    }
    e.0
}

fn seeds() -> Vec<(&'static str, Vec<u8>)> {
    vec![
        ("approach-v2x-and-sensor", approach(160, true, usize::MAX)),
        ("approach-v2x-only", approach(160, false, usize::MAX)),
        ("approach-sensor-lost", approach(160, true, 120)),
        ("hostile-full-lists", hostile(40)),
    ]
}

#[test]
fn the_seeds_reach_both_stages_and_v2x_alone_reaches_only_stage_1() {
    let both = run(&approach(160, true, usize::MAX), u64::MAX).unwrap();
    assert_eq!(both.cycles, 160);
    assert!(both.partial > 0 && both.emergency > 0, "{both:?}");
    // The AEB holds through the loss of its sensor list: as many AEB cycles as without it.
    let lost = run(&approach(160, true, 120), u64::MAX).unwrap();
    assert_eq!(lost.emergency, both.emergency, "{lost:?} vs {both:?}");
    let v2x = run(&approach(160, false, usize::MAX), u64::MAX).unwrap();
    assert!(v2x.partial > 0, "{v2x:?}");
    assert_eq!(v2x.emergency, 0, "{v2x:?}");
    let hostile = run(&hostile(40), u64::MAX).unwrap();
    assert_eq!(hostile.cycles, 40);
    assert_eq!(run(&[], 10), Ok(Ran::default()));
}

#[test]
fn the_corpus_replays_without_a_violation_and_its_seeds_are_current() {
    let dir = corpus_dir();
    if std::env::var_os("CONTROLLER_BLESS").is_some() {
        std::fs::create_dir_all(&dir).unwrap();
        for (name, bytes) in seeds() {
            std::fs::write(dir.join(name), bytes).unwrap();
        }
    }
    for (name, bytes) in seeds() {
        let stored = std::fs::read(dir.join(name)).unwrap_or_default();
        assert!(
            stored == bytes,
            "seed {name} is stale: CONTROLLER_BLESS=1 cargo test -p controller --test fuzz_corpus"
        );
    }
    let mut files = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let data = std::fs::read(&path).unwrap();
        if let Err(v) = run(&data, 4096) {
            panic!("{}: {v:?}", path.display());
        }
        files += 1;
    }
    assert!(files >= 3, "{files} corpus files");
}

/// xorshift64*: bytes for the long run, the same for every seed on every machine.
fn bytes(seed: u64, n: usize) -> Vec<u8> {
    let mut x = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    (0..n)
        .map(|_| {
            x ^= x >> 12;
            x ^= x << 25;
            x ^= x >> 27;
            (x.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 56) as u8
        })
        .collect()
}

/// `LONG_RUN_CYCLES` (default 10⁸) generated cycles, each input 256 random bytes (a few
/// cycles each, so every controller starts afresh often), on every core.
#[test]
#[ignore = "long: run it with --ignored (see the README)"]
fn long_run_over_generated_inputs() {
    let target: u64 = std::env::var("LONG_RUN_CYCLES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(100_000_000);
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let start = std::time::Instant::now();
    let totals: Vec<Ran> = std::thread::scope(|s| {
        let workers: Vec<_> = (0..threads as u64)
            .map(|t| {
                s.spawn(move || {
                    let mut sum = Ran::default();
                    let mut seed = t;
                    while sum.cycles < target / threads as u64 {
                        let data = bytes(seed, 256);
                        let r = run(&data, u64::MAX).unwrap_or_else(|v| {
                            panic!("seed {seed}: {v:?}");
                        });
                        sum.cycles += r.cycles;
                        sum.partial += r.partial;
                        sum.emergency += r.emergency;
                        seed += threads as u64;
                    }
                    sum
                })
            })
            .collect();
        workers.into_iter().map(|w| w.join().unwrap()).collect()
    });
    let cycles: u64 = totals.iter().map(|r| r.cycles).sum();
    let partial: u64 = totals.iter().map(|r| r.partial).sum();
    let emergency: u64 = totals.iter().map(|r| r.emergency).sum();
    println!(
        "long run: {cycles} cycles on {threads} threads in {:.1} s, no violation; partial requests {partial}, AEB requests {emergency}",
        start.elapsed().as_secs_f64()
    );
    assert!(cycles >= target - target % threads as u64);
}
