//! The fault injector and what the receive side makes of each fault: every corrupted frame
//! rejected (every single bit flip by the CRC), duplicates and stale delayed frames refused by
//! the alive counter, silences and frozen counters turned into timeouts the controller sees,
//! the frozen speed passed as the valid value it looks like, the dead actuator ignoring
//! requests; and the same seed always breaking the same frames.

use brake_can_bridge::adapter::{Adapter, AdapterConfig};
use brake_can_bridge::codec::pad8;
use brake_can_bridge::encode::VehicleEncoder;
use brake_can_bridge::fault::{Fault, Injector, Message, Start};
use brake_can_bridge::{CanFrame, CanLink, FaultState};
use controller::geometry::Vec2;
use controller::io::*;
use controller::time::Instant;
use controller::{params::Params, Controller};
use embedded_can::Frame;

fn at(cycle: i64) -> Instant {
    Instant::from_millis(10 * cycle)
}

/// Ego at 10 m/s (slowing by 0.01 m/s per cycle), two V2X and three sensor objects.
fn world(cycle: i64) -> Inputs {
    let now = at(cycle);
    let mut w = Inputs {
        ego: EgoState {
            heading: Vec2::new(0.0, 1.0),
            speed: 10.0 - 0.01 * cycle as f32,
            ..EgoState::default()
        },
        ..Inputs::default()
    };
    for id in 0..2u16 {
        let o = V2xObject {
            id,
            timestamp: now,
            position: Vec2::new(40.0 + f32::from(id), 60.0),
            velocity: Vec2::new(-8.0, 0.0),
            length: 4.6,
            width: 1.8,
            class: ObjectClass::Car,
            motion: Default::default(),
            confidence: Default::default(),
            origin: Default::default(),
        };
        w.v2x.push(o).unwrap();
    }
    for id in 0..3u16 {
        let o = SensorObject {
            id: 10 + id,
            timestamp: now,
            position: Vec2::new(50.0, 5.0 * f32::from(id)),
            velocity: Vec2::new(0.0, 0.0),
            length: 4.6,
            width: 1.8,
            class: ObjectClass::Car,
            accel: None,
            existence: None,
        };
        w.sensor.push(o).unwrap();
    }
    w
}

/// Runs `cycles` cycles of `world` through a link with `fault`; the inputs read per cycle.
fn run(fault: Fault, seed: u64, cycles: i64) -> (CanLink, Vec<Inputs>) {
    let mut link = CanLink::with_faults(AdapterConfig::default(), fault, seed);
    let read = (0..cycles)
        .map(|k| link.inputs(at(k), &world(k), |_| ()).unwrap())
        .collect();
    (link, read)
}

#[test]
fn every_single_bit_flip_of_every_input_frame_is_caught_by_the_crc() {
    let frames = VehicleEncoder::new()
        .encode_cycle(at(0), &world(0))
        .unwrap();
    let mut flips = 0;
    for (i, frame) in frames.iter().enumerate() {
        for bit in 0..8 * frame.data().len() {
            let mut data = pad8(frame.data());
            data[bit / 8] ^= 1 << (bit % 8);
            let bad = CanFrame::new(frame.id(), &data[..frame.data().len()]).unwrap();
            // A fresh adapter that has received the frames before this one.
            let mut adapter = Adapter::new(AdapterConfig::default());
            for f in &frames[..i] {
                adapter.receive(at(0), f).unwrap();
            }
            assert!(adapter.receive(at(0), &bad).is_err());
            assert_eq!(adapter.counters().crc, 1, "frame {i} bit {bit}");
            assert_eq!(adapter.counters().rejected_frames(), 1);
            flips += 1;
        }
    }
    assert_eq!(flips, 64 * frames.len());
}

#[test]
fn injected_bit_flips_are_all_rejected_as_crc_errors() {
    let (link, read) = run(Fault::BitFlip { p: 0.3 }, 11, 300);
    let s = link.fault_stats().unwrap();
    assert!(s.flipped > 500, "{s:?}");
    assert_eq!(link.counters().crc, s.flipped);
    // A corrupted frame never becomes an input: every object read is one the world sent.
    for (k, r) in read.iter().enumerate() {
        let w = world(k as i64);
        for o in &r.sensor {
            assert!(w
                .sensor
                .iter()
                .any(|s| s.id == o.id && s.position.x == o.position.x));
        }
    }
}

#[test]
fn the_same_seed_breaks_the_same_frames_and_another_seed_others() {
    let stats = |seed| {
        *run(Fault::Drop { p: 0.2 }, seed, 200)
            .0
            .fault_stats()
            .unwrap()
    };
    assert_eq!(stats(3), stats(3));
    assert_ne!(stats(3), stats(4));
    let s = stats(3);
    let share = f64::from(s.dropped) / f64::from(s.frames);
    assert!((share - 0.2).abs() < 0.02, "{share}");
}

#[test]
fn duplicates_are_refused_by_the_alive_counter_and_change_nothing() {
    let (link, read) = run(Fault::Duplicate { p: 0.5 }, 5, 200);
    let s = link.fault_stats().unwrap();
    assert!(s.duplicated > 0);
    // A repeated single or header is a repeated counter; a repeated object part fills no slot.
    let c = link.counters();
    assert_eq!(c.counter + c.inconsistent, s.duplicated, "{c:?}");
    assert_eq!(c.incomplete_lists + c.timeout, 0, "{c:?}");
    let (_, clean) = run(Fault::None, 5, 200);
    assert_eq!(read, clean);
}

#[test]
fn frames_delayed_by_one_cycle_arrive_late_and_the_lists_still_assemble() {
    let (link, read) = run(
        Fault::Delay {
            p: 1.0,
            max_cycles: 1,
        },
        2,
        50,
    );
    // 22 frames a cycle: 3 singles, the sensor list (1 + 3 × 3), the V2X list (1 + 2 × 4).
    assert_eq!(link.fault_stats().unwrap().delayed, 50 * 22);
    assert!(
        read[0].timeouts.sensor,
        "nothing arrived in the first cycle"
    );
    for (k, r) in read.iter().enumerate().skip(1) {
        assert!(!r.timeouts.sensor && !r.timeouts.v2x, "cycle {k}");
        assert_eq!(r.ego.speed, world(k as i64 - 1).ego.speed, "a cycle old");
    }
}

#[test]
fn a_silent_sensor_list_times_out_and_comes_back() {
    let fault = Fault::Silence {
        message: Message::SensorList,
        from: Start::At(at(20)),
        duration_ms: 200,
    };
    let (link, read) = run(fault, 0, 60);
    let lost: Vec<usize> = (0..60).filter(|&k| read[k].timeouts.sensor).collect();
    // Last list at cycle 19; timed out after three missed cycles (from 23); sent again from
    // cycle 40, whose header re-synchronises the counter; accepted from 41.
    assert_eq!(lost, (23..41).collect::<Vec<_>>());
    assert!(read
        .iter()
        .all(|r| !r.timeouts.v2x && r.ego.speed.is_finite()));
    // 20 cycles of the sensor list: its header and A, B, C of three objects.
    assert_eq!(link.fault_stats().unwrap().silenced, 20 * 10);
}

#[test]
fn a_frozen_alive_counter_is_a_timeout_not_a_stale_value() {
    let fault = Fault::FrozenCounter {
        message: Message::EgoMotion,
        from: Start::At(at(10)),
    };
    let (link, read) = run(fault, 0, 30);
    assert!(read[12].ego.speed.is_finite());
    for r in &read[14..] {
        assert!(
            r.ego.speed.is_nan(),
            "the repeated counter is refused: timed out"
        );
    }
    assert_eq!(link.counters().counter, 19, "cycles 11–29 refused");
}

#[test]
fn a_frozen_speed_passes_as_the_valid_value_it_looks_like() {
    let fault = Fault::FrozenSpeed {
        from: Start::At(at(10)),
    };
    let (link, read) = run(fault, 0, 30);
    for (k, r) in read.iter().enumerate().skip(10) {
        assert_eq!(r.ego.speed, read[10].ego.speed, "cycle {k}");
    }
    assert_ne!(read[9].ego.speed, read[10].ego.speed);
    assert_eq!(link.counters().rejected_frames(), 0);
    assert_eq!(link.fault_stats().unwrap().speed_frozen, 20);
}

#[test]
fn a_dead_actuator_ignores_requests_from_the_first_one_on_and_the_controller_says_fault() {
    let fault = Fault::ActuatorDead {
        from: Start::AfterFirstRequest { ms: 0 },
    };
    let mut link = CanLink::with_faults(AdapterConfig::default(), fault, 0);
    let mut ctl = Controller::new(Params::default().validate().unwrap());
    let mut w = world(0);
    w.sensor.clear();
    // A car standing 7 m ahead of the ego's front, seen by the sensors: the AEB fires.
    w.sensor
        .push(SensorObject {
            id: 5,
            timestamp: at(0),
            position: Vec2::new(2.3 + 7.0 + 0.9, 0.0),
            velocity: Vec2::new(-10.0, 0.0),
            length: 4.6,
            width: 1.8,
            class: ObjectClass::Car,
            accel: None,
            existence: None,
        })
        .unwrap();
    let mut faults = Vec::new();
    for k in 0..80 {
        let mut now_world = w.clone();
        now_world.sensor[0].timestamp = at(k);
        let read = link.inputs(at(k), &now_world, |_| ()).unwrap();
        let out = ctl.step(at(k), &read);
        assert_eq!(out.request.level, BrakeLevel::Emergency);
        let mut fault = None;
        let request = link
            .request(at(k), &out, |f| {
                if f.raw_id() == 0x100 {
                    fault = Some(brake_can_bridge::actuator::decode(f).unwrap().fault);
                }
            })
            .unwrap();
        assert_eq!(request.level, BrakeLevel::None, "the actuator does not act");
        faults.push(fault.unwrap());
    }
    assert_eq!(link.fault_stats().unwrap().requests_ignored, 80);
    // The ego never decelerates (accel 0): after 0.5 s FaultState is Fault.
    assert_eq!(faults[49], FaultState::Ok);
    assert_eq!(faults[50], FaultState::Fault);
    assert!(faults[50..].iter().all(|f| *f == FaultState::Fault));
}

#[test]
fn without_a_fault_the_injector_passes_every_frame_unchanged() {
    let mut inj = Injector::new(Fault::None, 9);
    let frames = VehicleEncoder::new()
        .encode_cycle(at(0), &world(0))
        .unwrap();
    let mut out = Vec::new();
    inj.pass(at(0), &frames, |f| out.push(*f));
    assert_eq!(out.as_slice(), frames.as_slice());
    assert_eq!(inj.stats().frames as usize, frames.len());
}
