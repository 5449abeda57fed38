//! `DbcCodec` through `can_cycle` on a fake bus: the frames the firmware sends must be the
//! SIL's (`brake_can_bridge::CanLink`), bit for bit, for the same world.

use brake_can_bridge::{actuator, AdapterConfig, CanFrame, CanLink};
use controller::geometry::Vec2;
use controller::io::{BrakeLevel, BrakeRequest, Diagnostics, EgoState, Inputs, ObjectClass};
use controller::io::{Outputs, V2xObject};
use controller::params::Params;
use controller::time::Instant;
use controller::Controller;
use embedded_can::{ErrorKind, Frame};
use embedded_hal::digital::{ErrorType, OutputPin};
use embedded_hal_mock::eh1::digital::{Mock as Pin, State, Transaction as T};
use fw_app::can_io::{can_cycle, can_cycle_metered, Codec, DbcCodec, Meter, Phase};
use fw_app::Task;
use std::collections::VecDeque;

#[derive(Debug)]
struct Never;

impl embedded_can::Error for Never {
    fn kind(&self) -> ErrorKind {
        ErrorKind::Other
    }
}

/// Frames waiting to be received, frames transmitted.
#[derive(Default)]
struct FakeBus {
    rx: VecDeque<CanFrame>,
    tx: Vec<CanFrame>,
}

impl embedded_can::nb::Can for FakeBus {
    type Frame = CanFrame;
    type Error = Never;
    fn transmit(&mut self, frame: &CanFrame) -> nb::Result<Option<CanFrame>, Never> {
        self.tx.push(*frame);
        Ok(None)
    }
    fn receive(&mut self) -> nb::Result<CanFrame, Never> {
        self.rx.pop_front().ok_or(nb::Error::WouldBlock)
    }
}

/// A line that accepts every level (for runs of many cycles).
struct AnyLevel;

impl ErrorType for AnyLevel {
    type Error = core::convert::Infallible;
}

impl OutputPin for AnyLevel {
    fn set_low(&mut self) -> Result<(), Self::Error> {
        Ok(())
    }
    fn set_high(&mut self) -> Result<(), Self::Error> {
        Ok(())
    }
}

fn params() -> controller::params::ValidParams {
    Params::default().validate().unwrap()
}

/// The ego at 10 m/s northbound; a car from the east, over V2X, both at the crossing at 3 s.
fn world(k: i64) -> Inputs {
    let t = k as f32 * 0.01;
    let mut w = Inputs {
        ego: EgoState {
            position: Vec2::new(0.0, 10.0 * t - 30.0),
            heading: Vec2::new(0.0, 1.0),
            speed: 10.0,
            ..EgoState::default()
        },
        ..Inputs::default()
    };
    let car = V2xObject {
        id: 100,
        timestamp: Instant::from_millis(10 * k),
        position: Vec2::new(24.0 - 8.0 * t, 0.0),
        velocity: Vec2::new(-8.0, 0.0),
        length: 4.6,
        width: 1.8,
        class: ObjectClass::Car,
        motion: Default::default(),
        confidence: Default::default(),
        origin: Default::default(),
    };
    w.v2x.push(car).unwrap();
    w
}

/// One SIL slot over `CanLink`: its input frames and its output frames.
fn sil_slot(link: &mut CanLink, ctl: &mut Controller, k: i64) -> (Vec<CanFrame>, Vec<CanFrame>) {
    let now = Instant::from_millis(10 * k);
    let mut input = Vec::new();
    let inputs = link.inputs(now, &world(k), |f| input.push(*f)).unwrap();
    let outputs = ctl.step(now, &inputs);
    let mut output = Vec::new();
    link.request(now, &outputs, |f| output.push(*f)).unwrap();
    (input, output)
}

#[test]
fn every_transmitted_frame_is_the_sils_bit_for_bit_through_a_braking_episode() {
    let (mut link, mut ctl) = (
        CanLink::new(AdapterConfig::default()),
        Controller::new(params()),
    );
    let mut task = Task::new(params(), AnyLevel, AnyLevel);
    let mut codec = DbcCodec::new(AdapterConfig::default());
    let mut levels = Vec::new();
    for k in 0..300 {
        let (input, expected) = sil_slot(&mut link, &mut ctl, k);
        let mut bus = FakeBus {
            rx: input.iter().copied().collect(),
            ..FakeBus::default()
        };
        let (result, stats) = can_cycle(
            &mut task,
            &mut bus,
            &mut codec,
            Instant::from_millis(10 * k),
        );
        assert_eq!(bus.tx, expected, "cycle {k}");
        assert_eq!((stats.accepted as usize, stats.rejected), (input.len(), 0));
        let out = result.unwrap();
        assert_eq!(actuator::decode(&bus.tx[0]).unwrap().request, out.request);
        levels.push(out.request.level);
    }
    // V2X alone never confirms the AEB; stage 1 triggers 1.74 s before the crossing.
    assert_eq!(
        levels.iter().position(|l| *l == BrakeLevel::Partial),
        Some(126)
    );
    assert!(!levels.contains(&BrakeLevel::Emergency));
    assert_eq!(codec.counters().rejected_frames(), 0);
    assert_eq!(codec.encode_errors(), 0);
}

#[test]
fn decoded_inputs_are_the_world_within_one_lsb() {
    let mut codec = DbcCodec::new(AdapterConfig::default());
    let (mut link, mut ctl) = (
        CanLink::new(AdapterConfig::default()),
        Controller::new(params()),
    );
    let (input, _) = sil_slot(&mut link, &mut ctl, 0);
    let now = Instant::from_millis(0);
    assert!(input
        .iter()
        .all(|f| Codec::<CanFrame>::receive(&mut codec, now, f)));
    let mut got = Inputs::default();
    Codec::<CanFrame>::inputs(&mut codec, now, &mut got);
    let w = world(0);
    assert!((got.ego.speed - 10.0).abs() <= 0.005);
    assert!((got.ego.position.y - w.ego.position.y).abs() <= 0.005);
    assert_eq!(got.v2x.len(), 1);
    let (o, e) = (got.v2x[0], w.v2x[0]);
    assert_eq!(
        (o.id, o.class, o.timestamp),
        (100, ObjectClass::Car, e.timestamp)
    );
    assert!((o.position.x - 24.0).abs() <= 0.005 && (o.velocity.x + 8.0).abs() <= 0.005);
}

#[test]
fn a_corrupted_frame_is_rejected_counted_and_the_request_still_goes_out() {
    // The corrupted frame is the cycle's only EgoMotion: no ego state this cycle. The
    // controller's Fault waits for its qualification (0.1 s), so one bad frame lights no lamp;
    // FaultState is the adapter's Degraded (an input not fresh).
    let mut task = Task::new(
        params(),
        Pin::new(&[T::set(State::Low)]),
        Pin::new(&[T::set(State::Low)]),
    );
    let mut codec = DbcCodec::new(AdapterConfig::default());
    let (mut link, mut ctl) = (
        CanLink::new(AdapterConfig::default()),
        Controller::new(params()),
    );
    let (mut input, _) = sil_slot(&mut link, &mut ctl, 0);
    let mut data = [0u8; 8];
    data.copy_from_slice(input[0].data());
    data[3] ^= 0x10;
    input[0] = CanFrame::new(input[0].id(), &data).unwrap();
    let mut bus = FakeBus {
        rx: input.iter().copied().collect(),
        ..FakeBus::default()
    };
    let (result, stats) = can_cycle(&mut task, &mut bus, &mut codec, Instant::from_millis(0));
    assert_eq!(
        (stats.accepted as usize, stats.rejected),
        (input.len() - 1, 1)
    );
    assert_eq!(codec.counters().crc, 1);
    assert_eq!(result.unwrap().request.level, BrakeLevel::None);
    let ids: Vec<u32> = bus.tx.iter().map(CanFrame::raw_id).collect();
    assert_eq!(ids, [0x100, 0x400]);
    assert_eq!(
        input[0].id(),
        embedded_can::StandardId::new(0x110).unwrap().into()
    );
    let request = brake_can_bridge::actuator::decode(&bus.tx[0]).unwrap();
    assert_eq!(request.fault, brake_can_bridge::FaultState::Degraded);
    let (mut b, mut l) = task.release();
    b.done();
    l.done();
}

#[test]
fn a_request_the_database_cannot_carry_sends_nothing_and_is_counted() {
    let mut codec = DbcCodec::new(AdapterConfig::default());
    let out = Outputs {
        request: BrakeRequest {
            level: BrakeLevel::Emergency,
            target_decel: f32::NAN,
            jerk: 45.0,
        },
        diagnostics: Diagnostics::default(),
    };
    let tx = Codec::<CanFrame>::encode(&mut codec, Instant::from_millis(0), &out);
    assert!(tx.is_empty());
    assert_eq!(codec.encode_errors(), 1);
}

/// Records the phases in the order they ran.
#[derive(Default)]
struct Phases(Vec<Phase>);

impl Meter for Phases {
    fn measure<R>(&mut self, phase: Phase, f: impl FnOnce() -> R) -> R {
        self.0.push(phase);
        f()
    }
}

#[test]
fn the_meter_sees_receive_step_transmit_in_order() {
    let mut task = Task::new(params(), AnyLevel, AnyLevel);
    let mut codec = DbcCodec::new(AdapterConfig::default());
    let mut bus = FakeBus::default();
    let mut phases = Phases::default();
    let now = Instant::from_millis(0);
    let (result, _) = can_cycle_metered(&mut task, &mut bus, &mut codec, now, &mut phases);
    assert!(result.is_ok());
    assert_eq!(phases.0, [Phase::Receive, Phase::Step, Phase::Transmit]);
    assert_eq!(bus.tx.len(), 2);
}
