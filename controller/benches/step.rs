//! Host timing of the 10 ms step and of one collision prediction.
//!
//! `cargo bench -p controller --bench step`. The object lists are on a collision course so
//! each prediction runs to the end (the worst case per object); "full" is both lists at
//! capacity with V2X and sensor objects distinct, so the track list also drops the farthest.

use controller::geometry::{MovingRect, Vec2};
use controller::io::{EgoState, Inputs, ObjectClass, SensorObject, V2xObject};
use controller::params::Params;
use controller::prediction::first_overlap;
use controller::time::Instant;
use controller::{Controller, MAX_SENSOR_OBJECTS, MAX_V2X_OBJECTS};
use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion};
use std::time::Duration;

const NOW: Instant = Instant::from_millis(1_000);
const EGO_SPEED: f32 = 15.0;
const OPPONENT_SPEED: f32 = 10.0;

/// Opponent `i` crosses the ego's path `8 + 2.5 i` m ahead when the ego gets there.
fn crossing(i: usize) -> (f32, f32) {
    let y = 8.0 + 2.5 * i as f32;
    (y, OPPONENT_SPEED * y / EGO_SPEED)
}

fn v2x(i: usize) -> V2xObject {
    let (y, x) = crossing(i);
    V2xObject {
        id: 100 + i as u16,
        timestamp: NOW,
        position: Vec2::new(x, y),
        velocity: Vec2::new(-OPPONENT_SPEED, 0.0),
        length: 4.6,
        width: 1.8,
        class: ObjectClass::Car,
        motion: Default::default(),
        confidence: Default::default(),
        origin: Default::default(),
    }
}

/// From the west (mirror of the V2X ones): distinct road users, ego frame.
fn sensor(i: usize) -> SensorObject {
    let (forward, east) = crossing(i);
    SensorObject {
        id: 200 + i as u16,
        timestamp: NOW,
        position: Vec2::new(forward, east),
        velocity: Vec2::new(-EGO_SPEED, -OPPONENT_SPEED),
        length: 4.6,
        width: 1.8,
        class: ObjectClass::Car,
        accel: None,
        existence: None,
    }
}

fn inputs(n_v2x: usize, n_sensor: usize) -> Inputs {
    let mut inputs = Inputs {
        ego: EgoState {
            heading: Vec2::new(0.0, 1.0),
            speed: EGO_SPEED,
            ..EgoState::default()
        },
        ..Inputs::default()
    };
    for i in 0..n_v2x {
        inputs.v2x.push(v2x(i)).expect("within capacity");
    }
    for i in 0..n_sensor {
        inputs.sensor.push(sensor(i)).expect("within capacity");
    }
    inputs
}

fn bench_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("step");
    let cases = [
        ("0", inputs(0, 0)),
        ("1", inputs(1, 0)),
        ("8", inputs(MAX_V2X_OBJECTS, 0)),
        ("full", inputs(MAX_V2X_OBJECTS, MAX_SENSOR_OBJECTS)),
    ];
    for (name, inputs) in cases {
        let mut ctl = Controller::new(Params::default().validate().expect("defaults valid"));
        group.bench_with_input(BenchmarkId::new("objects", name), &inputs, |b, i| {
            b.iter(|| ctl.step(black_box(NOW), black_box(i)))
        });
    }
    group.finish();
}

fn rect(center: Vec2, heading: Vec2, velocity: Vec2) -> MovingRect {
    MovingRect {
        center,
        heading,
        half_length: 2.3,
        half_width: 0.9,
        velocity,
    }
}

fn bench_prediction(c: &mut Criterion) {
    let ego = rect(
        Vec2::new(0.0, 0.0),
        Vec2::new(0.0, 1.0),
        Vec2::new(0.0, EGO_SPEED),
    );
    let (y, x) = crossing(3);
    let hit = rect(
        Vec2::new(x, y),
        Vec2::new(-1.0, 0.0),
        Vec2::new(-OPPONENT_SPEED, 0.0),
    );
    let miss = rect(
        Vec2::new(-x, y),
        Vec2::new(-1.0, 0.0),
        Vec2::new(-OPPONENT_SPEED, 0.0),
    );
    assert!(first_overlap(&ego, &hit, 5.0).is_some());
    assert!(first_overlap(&ego, &miss, 5.0).is_none());
    let mut group = c.benchmark_group("prediction");
    for (name, obj) in [("collision", hit), ("no_collision", miss)] {
        group.bench_with_input(BenchmarkId::new("per_object", name), &obj, |b, o| {
            b.iter(|| first_overlap(black_box(&ego), black_box(o), 5.0))
        });
    }
    group.finish();
}

fn config() -> Criterion {
    Criterion::default()
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2))
}

criterion_group! {
    name = benches;
    config = config();
    targets = bench_step, bench_prediction
}
criterion_main!(benches);
