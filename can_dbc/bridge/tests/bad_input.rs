//! Bad input never reaches the step: frames with a wrong length, a bad CRC, a repeated or
//! skipped counter, out-of-range raw values, unknown ids, inconsistent object lists and a
//! silent bus. Each test checks the adapter's output and counters, and that the controller
//! requests no braking because of it — against a threat that would brake if it got through.

use brake_can_bridge::adapter::{Adapter, AdapterConfig, FaultState, RejectCounters, RejectReason};
use brake_can_bridge::codec::pad8;
use brake_can_bridge::e2e;
use brake_can_bridge::encode::encode_inputs;
use brake_can_bridge::messages::{EgoMotion, V2xListHeader, V2xObjA, V2xObjB};
use brake_can_bridge::CanFrame;
use controller::geometry::Vec2;
use controller::io::*;
use controller::time::Instant;
use controller::{params::Params, Controller};
use embedded_can::{ExtendedId, Frame, StandardId};

fn at(cycle: i64) -> Instant {
    Instant::from_millis(1_000 + 10 * cycle)
}

fn calm_world() -> Inputs {
    Inputs {
        ego: EgoState {
            heading: Vec2::new(0.0, 1.0),
            speed: 10.0,
            ..EgoState::default()
        },
        ..Inputs::default()
    }
}

/// A car crossing 12 m ahead, known over V2X: the partial brake triggers on it.
fn v2x_threat(now: Instant) -> Inputs {
    let mut w = calm_world();
    w.v2x
        .push(V2xObject {
            id: 1,
            timestamp: now,
            position: Vec2::new(9.0, 12.0),
            velocity: Vec2::new(-8.0, 0.0),
            length: 4.6,
            width: 1.8,
            class: ObjectClass::Car,
            motion: Default::default(),
            confidence: Default::default(),
            origin: Default::default(),
        })
        .unwrap();
    w
}

/// A car crossing close ahead, seen by the sensors: the AEB triggers on it.
fn sensor_threat(now: Instant) -> Inputs {
    let mut w = calm_world();
    w.sensor
        .push(SensorObject {
            id: 2,
            timestamp: now,
            position: Vec2::new(8.0, -5.0),
            velocity: Vec2::new(-10.0, 8.0),
            length: 4.6,
            width: 1.8,
            class: ObjectClass::Car,
            accel: None,
            existence: None,
        })
        .unwrap();
    w
}

fn frames(now: Instant, world: &Inputs, counter: u8) -> Vec<CanFrame> {
    encode_inputs(now, world, counter)
        .unwrap()
        .into_iter()
        .collect()
}

struct Rig {
    adapter: Adapter,
    ctl: Controller,
}

impl Rig {
    fn new() -> Self {
        Rig {
            adapter: Adapter::new(AdapterConfig::default()),
            ctl: Controller::new(Params::default().validate().unwrap()),
        }
    }

    /// Feeds the frames, returns the receive results, the inputs and the step's level.
    fn cycle(
        &mut self,
        now: Instant,
        frames: &[CanFrame],
    ) -> (Vec<Result<(), RejectReason>>, Inputs, BrakeLevel) {
        let results = frames
            .iter()
            .map(|f| self.adapter.receive(now, f))
            .collect();
        let inputs = self.adapter.inputs(now);
        let level = self.ctl.step(now, &inputs).request.level;
        (results, inputs, level)
    }

    fn counters(&self) -> RejectCounters {
        *self.adapter.counters()
    }
}

fn id_of(f: &CanFrame) -> u32 {
    f.raw_id()
}

fn payload(f: &CanFrame) -> [u8; 8] {
    pad8(f.data())
}

/// Overwrites a bit field (Intel) without any range check, then re-seals with a valid CRC.
fn forge(f: &CanFrame, start: u32, len: u32, raw: i64) -> CanFrame {
    let mask = ((1u64 << len) - 1) << start;
    let bits = (u64::from_le_bytes(payload(f)) & !mask) | (((raw as u64) << start) & mask);
    let mut data = bits.to_le_bytes();
    let counter = e2e::counter(&data);
    e2e::seal(id_of(f) as u16, &mut data, counter);
    CanFrame::from_parts(id_of(f) as u16, &data, 8)
}

fn replace(frames: &mut [CanFrame], id: u16, f: impl Fn(&CanFrame) -> CanFrame) {
    let slot = frames
        .iter_mut()
        .find(|x| id_of(x) == u32::from(id))
        .unwrap();
    *slot = f(slot);
}

#[test]
fn the_threats_brake_when_the_frames_are_clean() {
    let mut rig = Rig::new();
    let (results, inputs, level) = rig.cycle(at(0), &frames(at(0), &v2x_threat(at(0)), 0));
    assert!(results.iter().all(Result::is_ok));
    assert_eq!((inputs.v2x.len(), level), (1, BrakeLevel::Partial));
    let mut rig = Rig::new();
    let (_, inputs, level) = rig.cycle(at(0), &frames(at(0), &sensor_threat(at(0)), 0));
    assert_eq!((inputs.sensor.len(), level), (1, BrakeLevel::Emergency));
    assert_eq!(rig.counters(), RejectCounters::default());
}

#[test]
fn wrong_length_is_rejected() {
    let mut rig = Rig::new();
    let mut fs = frames(at(0), &v2x_threat(at(0)), 0);
    replace(&mut fs, V2xObjA::ID, |f| {
        CanFrame::new(StandardId::new(V2xObjA::ID).unwrap(), &f.data()[..7]).unwrap()
    });
    let (results, inputs, level) = rig.cycle(at(0), &fs);
    assert_eq!(
        results
            .iter()
            .filter(|r| **r == Err(RejectReason::WrongLength))
            .count(),
        1
    );
    assert!(
        inputs.v2x.is_empty(),
        "the list is incomplete and not published"
    );
    assert_eq!(level, BrakeLevel::None);
    assert_eq!(rig.counters().wrong_length, 1);
    // The next header abandons the incomplete list.
    rig.cycle(at(1), &frames(at(1), &calm_world(), 1));
    assert_eq!(
        (
            rig.counters().incomplete_lists,
            rig.counters().rejected_frames()
        ),
        (1, 1)
    );
}

#[test]
fn bad_crc_is_rejected() {
    let mut rig = Rig::new();
    let mut fs = frames(at(0), &v2x_threat(at(0)), 0);
    replace(&mut fs, V2xObjB::ID, |f| {
        let mut d = payload(f);
        d[3] ^= 0x10; // one flipped bit in VelX
        CanFrame::from_parts(V2xObjB::ID, &d, 8)
    });
    let (results, inputs, level) = rig.cycle(at(0), &fs);
    assert_eq!(
        results
            .iter()
            .filter(|r| **r == Err(RejectReason::Crc))
            .count(),
        1
    );
    assert!(inputs.v2x.is_empty());
    assert_eq!(level, BrakeLevel::None);
    assert_eq!(
        (rig.counters().crc, rig.counters().rejected_frames()),
        (1, 1)
    );
}

#[test]
fn a_corrupted_ego_state_leaves_the_ego_unknown_and_the_aeb_silent() {
    let mut rig = Rig::new();
    let mut fs = frames(at(0), &sensor_threat(at(0)), 0);
    replace(&mut fs, EgoMotion::ID, |f| {
        let mut d = payload(f);
        d[2] ^= 0x01;
        CanFrame::from_parts(EgoMotion::ID, &d, 8)
    });
    let (results, inputs, level) = rig.cycle(at(0), &fs);
    assert_eq!(results[0], Err(RejectReason::Crc));
    assert!(inputs.ego.speed.is_nan(), "no ego speed was ever accepted");
    assert_eq!(inputs.sensor.len(), 1);
    assert_eq!(
        level,
        BrakeLevel::None,
        "no triggering on an unknown ego state"
    );
    assert_eq!(rig.adapter.fault_state(at(0)), FaultState::Degraded);
}

#[test]
fn repeated_counter_is_rejected() {
    let mut rig = Rig::new();
    rig.cycle(at(0), &frames(at(0), &calm_world(), 5));
    // Next cycle, a threat arrives with the same counter: a stuck or replayed sender.
    let (results, inputs, level) = rig.cycle(at(1), &frames(at(1), &v2x_threat(at(1)), 5));
    let counter = results
        .iter()
        .filter(|r| **r == Err(RejectReason::Counter))
        .count();
    let orphan = results
        .iter()
        .filter(|r| **r == Err(RejectReason::Inconsistent))
        .count();
    assert_eq!(
        (counter, orphan),
        (5, 4),
        "3 single messages and 2 headers; the object's 4 frames (A, B, C, D) have no list"
    );
    assert!(
        inputs.v2x.is_empty(),
        "the last accepted (empty) list stands"
    );
    assert_eq!(
        inputs.ego.speed, 10.0,
        "the last accepted ego state is still fresh"
    );
    assert_eq!(level, BrakeLevel::None);
    let c = rig.counters();
    assert_eq!((c.counter, c.inconsistent, c.rejected_frames()), (5, 4, 9));
}

#[test]
fn skipped_counter_is_rejected_then_resynchronises() {
    let mut rig = Rig::new();
    rig.cycle(at(0), &frames(at(0), &calm_world(), 0));
    // One lost frame (counter 0 → 2) is tolerated ...
    let (results, _, _) = rig.cycle(at(1), &frames(at(1), &calm_world(), 2));
    assert!(results.iter().all(Result::is_ok));
    // ... two (2 → 5) are not.
    let (results, inputs, level) = rig.cycle(at(2), &frames(at(2), &v2x_threat(at(2)), 5));
    assert_eq!(
        results
            .iter()
            .filter(|r| **r == Err(RejectReason::Counter))
            .count(),
        5
    );
    assert!(inputs.v2x.is_empty());
    assert_eq!(level, BrakeLevel::None);
    // The next frames in sequence with the skipped one are accepted again.
    let (results, inputs, level) = rig.cycle(at(3), &frames(at(3), &v2x_threat(at(3)), 6));
    assert!(results.iter().all(Result::is_ok));
    assert_eq!((inputs.v2x.len(), level), (1, BrakeLevel::Partial));
    assert_eq!(rig.counters().counter, 5);
}

#[test]
fn out_of_range_raw_values_are_rejected() {
    let mut rig = Rig::new();
    let mut fs = frames(at(0), &v2x_threat(at(0)), 0);
    // PosX raw 131071 = 1310.71 m > 1300 m; Speed raw 16000 = 160 m/s > 100 m/s. CRCs valid.
    replace(&mut fs, V2xObjA::ID, |f| forge(f, 28, 18, 131_071));
    replace(&mut fs, EgoMotion::ID, |f| forge(f, 12, 14, 16_000));
    let (results, inputs, level) = rig.cycle(at(0), &fs);
    assert_eq!(
        results
            .iter()
            .filter(|r| **r == Err(RejectReason::Range))
            .count(),
        2
    );
    assert!(inputs.v2x.is_empty() && inputs.ego.speed.is_nan());
    assert_eq!(level, BrakeLevel::None);
    assert_eq!(
        (rig.counters().range, rig.counters().rejected_frames()),
        (2, 2)
    );
}

#[test]
fn unknown_ids_are_rejected_and_change_nothing() {
    let mut clean = Rig::new();
    let (_, expected, _) = clean.cycle(at(0), &frames(at(0), &calm_world(), 0));
    let mut rig = Rig::new();
    let mut fs = frames(at(0), &calm_world(), 0);
    let data = payload(&fs[0]);
    fs.push(CanFrame::from_parts(0x555, &data, 8));
    fs.push(CanFrame::new(ExtendedId::new(0x110).unwrap(), &data).unwrap());
    fs.push(CanFrame::new_remote(StandardId::new(EgoMotion::ID).unwrap(), 8).unwrap());
    fs.push(CanFrame::from_parts(
        brake_can_bridge::messages::BrakeRequest::ID,
        &data,
        8,
    ));
    let (results, inputs, level) = rig.cycle(at(0), &fs);
    assert_eq!(
        results
            .iter()
            .filter(|r| **r == Err(RejectReason::UnknownId))
            .count(),
        4
    );
    assert_eq!(format!("{inputs:?}"), format!("{expected:?}"));
    assert_eq!(level, BrakeLevel::None);
    assert_eq!(
        (rig.counters().unknown_id, rig.counters().rejected_frames()),
        (4, 4)
    );
}

#[test]
fn inconsistent_object_lists_are_not_published() {
    let mut rig = Rig::new();
    let fs = frames(at(0), &v2x_threat(at(0)), 0);
    let (header, a, b) = (fs[4], fs[5], fs[6]);
    assert_eq!(id_of(&header), u32::from(V2xListHeader::ID));
    // Object frames without a header.
    assert_eq!(
        rig.adapter.receive(at(0), &a),
        Err(RejectReason::Inconsistent)
    );
    // ObjIndex 1 in a list of one.
    rig.adapter.receive(at(0), &header).unwrap();
    assert_eq!(
        rig.adapter.receive(at(0), &forge(&a, 12, 3, 1)),
        Err(RejectReason::Inconsistent)
    );
    // A part carrying another cycle's counter.
    let mut other = payload(&b);
    e2e::seal(V2xObjB::ID, &mut other, 9);
    let other = CanFrame::from_parts(V2xObjB::ID, &other, 8);
    assert_eq!(
        rig.adapter.receive(at(0), &other),
        Err(RejectReason::Counter)
    );
    // The same part twice.
    rig.adapter.receive(at(0), &a).unwrap();
    assert_eq!(
        rig.adapter.receive(at(0), &a),
        Err(RejectReason::Inconsistent)
    );
    let inputs = rig.adapter.inputs(at(0));
    assert!(inputs.v2x.is_empty(), "part B never came");
    assert_eq!(rig.ctl.step(at(0), &inputs).request.level, BrakeLevel::None);
    let c = rig.counters();
    assert_eq!((c.inconsistent, c.counter), (3, 1));
}

#[test]
fn objects_with_invalid_signals_are_dropped_and_counted() {
    let mut rig = Rig::new();
    let mut fs = frames(at(0), &v2x_threat(at(0)), 0);
    replace(&mut fs, V2xObjA::ID, |f| forge(f, 28, 18, -131_072)); // PosX "not available"
    let (results, inputs, level) = rig.cycle(at(0), &fs);
    assert!(
        results.iter().all(Result::is_ok),
        "an invalid value is a valid frame"
    );
    assert!(inputs.v2x.is_empty());
    assert_eq!(level, BrakeLevel::None);
    assert_eq!(rig.counters().invalid_objects, 1);
}

#[test]
fn a_silent_bus_times_out_every_input_once() {
    let mut rig = Rig::new();
    for k in 0..5 {
        rig.cycle(at(k), &frames(at(k), &calm_world(), k as u8));
    }
    // Three missed cycles are tolerated ...
    let (_, inputs, _) = rig.cycle(at(7), &[]);
    assert_eq!(inputs.ego.speed, 10.0);
    assert_eq!(rig.adapter.fault_state(at(7)), FaultState::Ok);
    // ... the fourth is a timeout: of ego motion, ego pose, driver inputs and both lists.
    for k in 8..20 {
        let (_, inputs, level) = rig.cycle(at(k), &[]);
        assert!(inputs.ego.speed.is_nan() && inputs.ego.heading.x.is_nan());
        assert!(inputs.driver.accelerator.is_nan());
        assert!(inputs.v2x.is_empty() && inputs.sensor.is_empty());
        assert_eq!(level, BrakeLevel::None);
    }
    assert_eq!(
        rig.counters().timeout,
        5,
        "counted once per outage, not per cycle"
    );
    assert_eq!(rig.adapter.fault_state(at(19)), FaultState::Degraded);
    // The bus comes back with another counter: its first frames re-synchronise (refused, as
    // after a lost frame: a stuck counter must not be taken afresh after each timeout), the
    // next are accepted.
    let (results, inputs, _) = rig.cycle(at(20), &frames(at(20), &v2x_threat(at(20)), 11));
    let resync = |r: &Result<(), RejectReason>| {
        matches!(r, Err(RejectReason::Counter | RejectReason::Inconsistent))
    };
    assert!(results.iter().all(resync), "{results:?}");
    assert!(inputs.ego.speed.is_nan());
    let (results, inputs, level) = rig.cycle(at(21), &frames(at(21), &v2x_threat(at(21)), 12));
    assert!(results.iter().all(Result::is_ok));
    assert_eq!((inputs.v2x.len(), level), (1, BrakeLevel::Partial));
}
