//! The task in fixed point (`--features fixed`): the same decisions as in `f32` on the
//! full-capacity cycle, and a NaN from the wire rejected, not taken as a zero.
#![cfg(feature = "fixed")]

use controller::params::Params;
use controller::scalar::Fixed;
use controller::time::Instant;
use embedded_hal_mock::eh1::digital::{Mock as Pin, State, Transaction as T};
use fw_app::load::{full_load, MIXES, NOW};
use fw_app::Task;

fn pin(states: &[State]) -> Pin {
    Pin::new(&states.iter().map(|s| T::set(*s)).collect::<Vec<_>>())
}

#[test]
fn fixed_point_decides_as_f32_on_the_full_load_cycle() {
    for mix in MIXES {
        let inputs = full_load(mix);
        let mut f = Task::new(Params::default().validate().unwrap(), pin(&[]), pin(&[]));
        let mut q: Task<Pin, Pin, Fixed> =
            Task::with_scalar(Params::default().validate().unwrap(), pin(&[]), pin(&[]));
        for k in 0..3 {
            let now = Instant::from_micros(NOW.micros() + k * 10_000);
            let (a, b) = (f.step(now, &inputs), q.step(now, &inputs));
            assert_eq!(a.request.level, b.request.level, "{mix:?} step {k}");
            assert!((a.request.target_decel - b.request.target_decel).abs() < 1e-3);
            assert_eq!(a.diagnostics.tracks, b.diagnostics.tracks);
        }
        for (mut a, mut b) in [f.release(), q.release()] {
            a.done();
            b.done();
        }
    }
}

#[test]
fn a_nan_ego_speed_is_rejected_in_fixed_point() {
    let mut inputs = full_load(MIXES[0]);
    inputs.ego.speed = f32::NAN;
    // No usable ego state: no brake; the fault is raw until its qualification (0.1 s), so
    // the lamp stays off in this one cycle.
    let mut q: Task<Pin, Pin, Fixed> = Task::with_scalar(
        Params::default().validate().unwrap(),
        pin(&[State::Low]),
        pin(&[State::Low]),
    );
    let out = q.cycle(NOW, &inputs).unwrap();
    assert_eq!(out.diagnostics.counters.ego_invalid, 1);
    assert!(out.diagnostics.raw_faults.ego && !out.diagnostics.faults.ego);
    assert_eq!(out.request.level, controller::io::BrakeLevel::None);
    let (mut a, mut b) = q.release();
    a.done();
    b.done();
}
