//! The output lines against embedded-hal-mock pins, over a braking episode.

use controller::geometry::Vec2;
use controller::io::{BrakeLevel, EgoState, Inputs, ObjectClass, V2xObject};
use controller::params::Params;
use controller::time::Instant;
use embedded_hal::digital::ErrorKind;
use embedded_hal_mock::eh1::digital::{Mock as Pin, State, Transaction as T};
use embedded_hal_mock::eh1::MockError;
use fw_app::{Line, LineError, Task};

fn crossing_car() -> Inputs {
    let mut inputs = Inputs {
        ego: EgoState {
            heading: Vec2::new(0.0, 1.0),
            speed: 10.0,
            ..EgoState::default()
        },
        ..Inputs::default()
    };
    inputs
        .v2x
        .push(V2xObject {
            id: 1,
            timestamp: Instant::from_millis(0),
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
    inputs
}

#[test]
fn lines_follow_the_request_and_fall_once_the_threat_is_gone_for_half_a_second() {
    // Cycle 0 brakes; 50 cycles without objects hold the brake (0.5 s), then it releases.
    // The lamp is held on for the fault dequalification time (1 s) after its last term, the
    // request of cycle 49: on through all 60.
    let mut brake = vec![T::set(State::High)];
    let mut lamp = vec![T::set(State::High)];
    for k in 1..=60 {
        let s = if k < 50 { State::High } else { State::Low };
        brake.push(T::set(s));
        lamp.push(T::set(State::High));
    }
    let mut task = Task::new(
        Params::default().validate().unwrap(),
        Pin::new(&brake),
        Pin::new(&lamp),
    );
    let first = task
        .cycle(Instant::from_millis(0), &crossing_car())
        .unwrap();
    assert_eq!(first.request.level, BrakeLevel::Partial);
    let quiet = Inputs {
        ego: crossing_car().ego,
        ..Inputs::default()
    };
    let mut levels = vec![];
    for k in 1..=60 {
        let out = task.cycle(Instant::from_millis(10 * k), &quiet).unwrap();
        levels.push(out.request.level);
    }
    assert_eq!(levels[48], BrakeLevel::Partial);
    assert_eq!(levels[49], BrakeLevel::None);
    let (mut b, mut l) = task.release();
    b.done();
    l.done();
}

#[test]
fn a_failing_lamp_is_reported_but_the_brake_line_is_still_driven() {
    let brake = [T::set(State::High)];
    let lamp = [T::set(State::High).with_error(MockError::Io(std::io::ErrorKind::Other))];
    let mut task = Task::new(
        Params::default().validate().unwrap(),
        Pin::new(&brake),
        Pin::new(&lamp),
    );
    let err = task
        .cycle(Instant::from_millis(0), &crossing_car())
        .unwrap_err();
    assert_eq!(
        err,
        LineError {
            line: Line::WarningLamp,
            kind: ErrorKind::Other
        }
    );
    let (mut b, mut l) = task.release();
    b.done();
    l.done();
}
