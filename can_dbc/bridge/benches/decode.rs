//! Host timing of frame decoding: `cargo bench -p brake-can-bridge --bench decode`.
//!
//! The frames are a full-capacity cycle (8 V2X + 8 sensor objects: 37 input frames) as the
//! vehicle's encoders send them. "adapter receive" is the controller's whole receive path per
//! frame (id, length, CRC, ranges, alive counter, list assembly); "decode" is the
//! database part alone (validate + `Message::decode`).

use brake_can_bridge::adapter::{Adapter, AdapterConfig};
use brake_can_bridge::encode::VehicleEncoder;
use brake_can_bridge::messages::{meta_by_id, Message};
use brake_can_bridge::CanFrame;
use controller::geometry::Vec2;
use controller::io::{EgoState, Inputs, ObjectClass, SensorObject, V2xObject};
use controller::time::Instant;
use criterion::{black_box, criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use embedded_can::Frame;
use std::time::Duration;

const NOW: Instant = Instant::from_millis(1_000);

fn object_at(i: usize) -> (Vec2, Vec2) {
    let y = 8.0 + 2.5 * i as f32;
    (Vec2::new(10.0 * y / 15.0 + 3.0, y), Vec2::new(-10.0, 0.0))
}

/// Every list at capacity.
fn full_inputs() -> Inputs {
    let mut inputs = Inputs {
        ego: EgoState {
            heading: Vec2::new(0.0, 1.0),
            speed: 15.0,
            ..EgoState::default()
        },
        ..Inputs::default()
    };
    for i in 0..8 {
        let (position, velocity) = object_at(i);
        let v = V2xObject {
            id: 100 + i as u16,
            timestamp: Instant::from_millis(700),
            position,
            velocity,
            length: 4.6,
            width: 1.8,
            class: ObjectClass::Car,
            motion: Default::default(),
            confidence: Default::default(),
            origin: Default::default(),
        };
        inputs.v2x.push(v).unwrap();
        let s = SensorObject {
            id: 200 + i as u16,
            timestamp: Instant::from_millis(800),
            position: Vec2::new(position.y, -position.x),
            velocity: Vec2::new(-15.0, 10.0),
            length: 4.6,
            width: 1.8,
            class: ObjectClass::Car,
            accel: None,
            existence: None,
        };
        inputs.sensor.push(s).unwrap();
    }
    inputs
}

fn cycle_frames() -> Vec<CanFrame> {
    let frames = VehicleEncoder::new()
        .encode_cycle(NOW, &full_inputs())
        .unwrap();
    frames.iter().copied().collect()
}

fn receive(c: &mut Criterion) {
    let frames = cycle_frames();
    assert_eq!(frames.len(), 37);
    let mut g = c.benchmark_group("frame decode");
    g.throughput(Throughput::Elements(frames.len() as u64));
    g.bench_function("adapter receive, full cycle (37 frames)", |b| {
        b.iter_batched_ref(
            || Adapter::new(AdapterConfig::default()),
            |adapter| {
                for f in &frames {
                    let _ = black_box(adapter.receive(NOW, black_box(f)));
                }
            },
            BatchSize::SmallInput,
        )
    });
    g.bench_function("validate + decode, full cycle (37 frames)", |b| {
        b.iter(|| {
            for f in &frames {
                let id = f.raw_id() as u16;
                let meta = meta_by_id(id).unwrap();
                let buf = meta.validate(black_box(f.data())).unwrap();
                black_box(Message::decode(id, &buf).unwrap());
            }
        })
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().measurement_time(Duration::from_secs(3));
    targets = receive
}
criterion_main!(benches);
