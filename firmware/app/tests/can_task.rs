//! The CAN path of the task against a fake bus and embedded-hal-mock pins.
//!
//! The codec here is a minimal test double (one frame carries the ego speed, one a V2X object,
//! one the request), for the cycle's own logic; `dbc_codec.rs` tests the real one.

use controller::geometry::Vec2;
use controller::io::{BrakeLevel, Inputs, ObjectClass, Outputs, V2xObject};
use controller::params::Params;
use controller::time::Instant;
use embedded_can::{ErrorKind, Frame, Id, StandardId};
use embedded_hal_mock::eh1::digital::{Mock as Pin, State, Transaction as T};
use embedded_hal_mock::eh1::MockError;
use fw_app::can_io::{can_cycle, Codec, MAX_FRAMES_PER_CYCLE};
use fw_app::{Line, Task};
use std::collections::VecDeque;

const EGO: u16 = 0x100;
const OBJECT: u16 = 0x200;
const REQUEST: u16 = 0x300;

#[derive(Clone, Debug, PartialEq)]
struct TestFrame {
    id: u16,
    data: Vec<u8>,
}

impl Frame for TestFrame {
    fn new(id: impl Into<Id>, data: &[u8]) -> Option<Self> {
        match id.into() {
            Id::Standard(s) if data.len() <= 8 => Some(TestFrame {
                id: s.as_raw(),
                data: data.to_vec(),
            }),
            _ => None,
        }
    }
    fn new_remote(_: impl Into<Id>, _: usize) -> Option<Self> {
        None
    }
    fn is_extended(&self) -> bool {
        false
    }
    fn is_remote_frame(&self) -> bool {
        false
    }
    fn id(&self) -> Id {
        Id::Standard(StandardId::new(self.id).unwrap())
    }
    fn dlc(&self) -> usize {
        self.data.len()
    }
    fn data(&self) -> &[u8] {
        &self.data
    }
}

fn frame(id: u16, data: &[u8]) -> TestFrame {
    TestFrame::new(StandardId::new(id).unwrap(), data).unwrap()
}

#[derive(Debug)]
struct BusError;

impl embedded_can::Error for BusError {
    fn kind(&self) -> ErrorKind {
        ErrorKind::Overrun
    }
}

/// Frames waiting to be received (`None` is a receive error), frames transmitted.
#[derive(Default)]
struct FakeBus {
    rx: VecDeque<Option<TestFrame>>,
    tx: Vec<TestFrame>,
    tx_full: bool,
}

impl embedded_can::nb::Can for FakeBus {
    type Frame = TestFrame;
    type Error = BusError;
    fn transmit(&mut self, frame: &TestFrame) -> nb::Result<Option<TestFrame>, BusError> {
        if self.tx_full {
            return Err(nb::Error::WouldBlock);
        }
        self.tx.push(frame.clone());
        Ok(None)
    }
    fn receive(&mut self) -> nb::Result<TestFrame, BusError> {
        match self.rx.pop_front() {
            Some(Some(f)) => Ok(f),
            Some(None) => Err(nb::Error::Other(BusError)),
            None => Err(nb::Error::WouldBlock),
        }
    }
}

/// Ego speed: f32 LE (heading north). Object: x, y as f32 LE, moving west at 8 m/s.
/// Request: level byte then target deceleration as f32 LE. Objects last one cycle.
#[derive(Default)]
struct TestCodec {
    inputs: Inputs,
}

fn f32_at(d: &[u8], at: usize) -> f32 {
    f32::from_le_bytes(d[at..at + 4].try_into().unwrap())
}

impl Codec<TestFrame> for TestCodec {
    type Tx = Option<TestFrame>;
    fn receive(&mut self, now: Instant, f: &TestFrame) -> bool {
        let inputs = &mut self.inputs;
        match f.id {
            EGO => {
                inputs.ego.heading = Vec2::new(0.0, 1.0);
                inputs.ego.speed = f32_at(&f.data, 0);
                true
            }
            OBJECT => inputs
                .v2x
                .push(V2xObject {
                    id: inputs.v2x.len() as u16 + 1,
                    timestamp: now,
                    position: Vec2::new(f32_at(&f.data, 0), f32_at(&f.data, 4)),
                    velocity: Vec2::new(-8.0, 0.0),
                    length: 4.6,
                    width: 1.8,
                    class: ObjectClass::Car,
                    motion: Default::default(),
                    confidence: Default::default(),
                    origin: Default::default(),
                })
                .is_ok(),
            _ => false,
        }
    }
    fn inputs(&mut self, _now: Instant, out: &mut Inputs) {
        *out = self.inputs.clone();
        self.inputs.v2x.clear();
        self.inputs.sensor.clear();
    }
    fn encode(&mut self, _now: Instant, out: &Outputs) -> Option<TestFrame> {
        let r = &out.request;
        let mut data = vec![r.level as u8];
        data.extend_from_slice(&r.target_decel.to_le_bytes());
        Some(frame(REQUEST, &data))
    }
}

fn object_frame(x: f32, y: f32) -> TestFrame {
    let mut d = x.to_le_bytes().to_vec();
    d.extend_from_slice(&y.to_le_bytes());
    frame(OBJECT, &d)
}

fn task(brake: &[T], lamp: &[T]) -> Task<Pin, Pin> {
    Task::new(
        Params::default().validate().unwrap(),
        Pin::new(brake),
        Pin::new(lamp),
    )
}

fn done(task: Task<Pin, Pin>) {
    let (mut b, mut l) = task.release();
    b.done();
    l.done();
}

#[test]
fn a_crossing_car_on_the_bus_raises_both_lines_and_sends_a_partial_request() {
    let mut task = task(&[T::set(State::High)], &[T::set(State::High)]);
    let mut bus = FakeBus::default();
    bus.rx.push_back(Some(frame(EGO, &10.0f32.to_le_bytes())));
    bus.rx.push_back(Some(object_frame(9.0, 12.0)));
    bus.rx.push_back(Some(frame(0x7ff, &[1, 2]))); // not ours
    let mut codec = TestCodec::default();
    let (result, stats) = can_cycle(&mut task, &mut bus, &mut codec, Instant::from_millis(0));
    let out = result.unwrap();
    assert_eq!(out.request.level, BrakeLevel::Partial);
    assert_eq!((stats.accepted, stats.rejected, stats.rx_errors), (2, 1, 0));
    assert_eq!(stats.tx_failed, 0);
    assert_eq!(bus.tx.len(), 1);
    assert_eq!(bus.tx[0].id, REQUEST);
    assert_eq!(bus.tx[0].data[0], BrakeLevel::Partial as u8);
    assert_eq!(f32_at(&bus.tx[0].data, 1), 4.0);
    done(task);
}

#[test]
fn an_empty_bus_keeps_lines_low_and_still_sends_the_none_request() {
    let mut task = task(&[T::set(State::Low)], &[T::set(State::Low)]);
    let mut bus = FakeBus::default();
    let mut codec = TestCodec::default();
    let (result, stats) = can_cycle(&mut task, &mut bus, &mut codec, Instant::from_millis(10));
    assert_eq!(result.unwrap().request.level, BrakeLevel::None);
    assert_eq!(stats.accepted + stats.rejected, 0);
    assert_eq!(bus.tx[0].data[0], 0);
    done(task);
}

#[test]
fn receive_errors_are_counted_and_the_drain_is_bounded() {
    let mut task = task(&[T::set(State::Low)], &[T::set(State::Low)]);
    let mut bus = FakeBus {
        tx_full: true,
        ..FakeBus::default()
    };
    bus.rx.push_back(None);
    for _ in 0..MAX_FRAMES_PER_CYCLE + 5 {
        bus.rx.push_back(Some(frame(0x7ff, &[])));
    }
    let mut codec = TestCodec::default();
    let (_, stats) = can_cycle(&mut task, &mut bus, &mut codec, Instant::from_millis(10));
    assert_eq!(stats.rx_errors, 1);
    assert_eq!(stats.rejected as usize, MAX_FRAMES_PER_CYCLE - 1);
    assert_eq!(bus.rx.len(), 6, "the rest waits for the next cycle");
    assert_eq!(stats.tx_failed, 1);
    done(task);
}

#[test]
fn a_failed_lamp_is_reported_and_the_request_still_goes_out() {
    let lamp = [T::set(State::High).with_error(MockError::Io(std::io::ErrorKind::Other))];
    let mut task = task(&[T::set(State::High)], &lamp);
    let mut bus = FakeBus::default();
    bus.rx.push_back(Some(frame(EGO, &10.0f32.to_le_bytes())));
    bus.rx.push_back(Some(object_frame(9.0, 12.0)));
    let mut codec = TestCodec::default();
    let (result, _) = can_cycle(&mut task, &mut bus, &mut codec, Instant::from_millis(0));
    assert_eq!(result.unwrap_err().line, Line::WarningLamp);
    assert_eq!(bus.tx.len(), 1);
    assert_eq!(bus.tx[0].data[0], BrakeLevel::Partial as u8);
    done(task);
}
