//! The body of the `step` fuzz target, included by path by the target and by the controller's
//! corpus replay test (`controller/tests/fuzz_corpus.rs`), so both run exactly this code.
//!
//! The bytes are a sequence of cycles. Each cycle: a time step (1 byte, ms: 0 repeats a time,
//! 255 jumps ahead), the ego state, the driver inputs, then a V2X and a sensor object list
//! (1 count byte each, up to one past the capacity, so full lists and one too many are both
//! reached; ids from a small range, so duplicates are common), then 1 byte that may mark
//! either list as timed out (1 in 8 each). Every number is 1 selector
//! byte and then either 4 raw bytes (`f32` bits: NaN, infinities, subnormals, huge) or 1 byte
//! mapped to a plausible value, so that the fuzzer also reaches valid scenes that brake.
//!
//! Four controllers step in every cycle:
//! - `f32` on the inputs, through `step`; and through `step_f32`: both must agree exactly;
//! - `f32` on the same inputs with the sensor list emptied: V2X only, so its AEB must never
//!   request, threaten or trigger;
//! - `Fixed` (Q32.32, with the `fixed` feature) through `step_f32`: it must not panic.
//!
//! Every request must be a finite, non-negative deceleration of at most the AEB's.

use controller::io::{
    BrakeLevel, DriverInputs, EgoState, Inputs, ObjectClass, Outputs, SensorObject, Timeouts,
    V2xObject,
};
use controller::params::Params;
use controller::time::Instant;
use controller::{geometry::Vec2, Controller, MAX_SENSOR_OBJECTS, MAX_V2X_OBJECTS};

/// What one run of the body found: the cycles stepped and how often each stage requested.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Ran {
    /// Cycles stepped (by each controller).
    pub cycles: u64,
    /// Cycles with a partial-brake request (full inputs).
    pub partial: u64,
    /// Cycles with an AEB request (full inputs).
    pub emergency: u64,
}

/// A broken promise of the controller, with the cycle it happened in.
#[derive(Clone, Debug, PartialEq)]
pub enum Violation {
    /// The V2X-only controller's AEB requested, threatened or triggered.
    AebFromV2x(u64),
    /// `step` and `step_f32` gave different outputs on the same `f32` inputs.
    CheckedDiffers(u64),
    /// A request that is not a finite deceleration in `[0, AEB]`.
    BadRequest(u64, f32),
}

/// Reads numbers and small integers from the fuzzer's bytes; zeros once they run out.
struct Bytes<'a>(&'a [u8]);

impl Bytes<'_> {
    fn u8(&mut self) -> u8 {
        match self.0.split_first() {
            Some((b, rest)) => {
                self.0 = rest;
                *b
            }
            None => 0,
        }
    }

    fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// Raw `f32` bits (selector 0..16 of 256), else a plausible value: `b` mapped onto
    /// `lo..=hi`.
    fn f32(&mut self, lo: f32, hi: f32) -> f32 {
        if self.u8() < 16 {
            f32::from_le_bytes([self.u8(), self.u8(), self.u8(), self.u8()])
        } else {
            lo + (hi - lo) * f32::from(self.u8()) / 255.0
        }
    }

    fn class(&mut self) -> ObjectClass {
        match self.u8() % 6 {
            0 => ObjectClass::Unknown,
            1 => ObjectClass::Car,
            2 => ObjectClass::Truck,
            3 => ObjectClass::Motorcycle,
            4 => ObjectClass::Bicycle,
            _ => ObjectClass::Pedestrian,
        }
    }

    /// A timestamp up to 2.55 s before `now`, or (1 in 8) up to 0.3 s after it.
    fn stamp(&mut self, now: i64) -> Instant {
        let b = i64::from(self.u8());
        if b % 8 == 7 {
            Instant::from_millis(now + b / 8 * 10)
        } else {
            Instant::from_millis(now - b * 10)
        }
    }
}

/// One object's fields: id, stamp, position, velocity, size, class.
type Fields = (u16, Instant, Vec2<f32>, Vec2<f32>, f32, f32, ObjectClass);

fn object(b: &mut Bytes<'_>, now: i64) -> Fields {
    let id = u16::from(b.u8() % 12);
    let stamp = b.stamp(now);
    let position = Vec2::new(b.f32(-60.0, 60.0), b.f32(-60.0, 60.0));
    let velocity = Vec2::new(b.f32(-30.0, 30.0), b.f32(-30.0, 30.0));
    let (length, width) = (b.f32(0.0, 8.0), b.f32(0.0, 3.0));
    (id, stamp, position, velocity, length, width, b.class())
}

fn cycle(b: &mut Bytes<'_>, now: i64) -> Inputs<f32> {
    // Fields are read in the order written: ego, driver, then the lists.
    let mut i = Inputs::<f32> {
        ego: EgoState {
            position: Vec2::new(b.f32(-100.0, 100.0), b.f32(-100.0, 100.0)),
            heading: Vec2::new(b.f32(-1.0, 1.0), b.f32(-1.0, 1.0)),
            speed: b.f32(0.0, 40.0),
            accel: b.f32(-10.0, 10.0),
            yaw_rate: b.f32(-1.0, 1.0),
            steering_angle: b.f32(-0.5, 0.5),
        },
        driver: DriverInputs {
            accelerator: b.f32(0.0, 1.0),
            brake_pedal: b.f32(0.0, 1.0),
            steering_wheel_rate: b.f32(-5.0, 5.0),
        },
        v2x: Default::default(),
        sensor: Default::default(),
        timeouts: Timeouts::default(),
    };
    for _ in 0..usize::from(b.u8()) % (MAX_V2X_OBJECTS + 2) {
        let (id, timestamp, position, velocity, length, width, class) = object(b, now);
        let o = V2xObject {
            id,
            timestamp,
            position,
            velocity,
            length,
            width,
            class,
            motion: Default::default(),
            confidence: Default::default(),
            origin: Default::default(),
        };
        // One past the capacity does not fit: the list is full, as a bus adapter leaves it.
        let _ = i.v2x.push(o);
    }
    for _ in 0..usize::from(b.u8()) % (MAX_SENSOR_OBJECTS + 2) {
        let (id, timestamp, position, velocity, length, width, class) = object(b, now);
        let o = SensorObject {
            id,
            timestamp,
            position,
            velocity,
            length,
            width,
            class,
            accel: None,
            existence: None,
        };
        let _ = i.sensor.push(o);
    }
    let t = b.u8();
    i.timeouts = Timeouts {
        sensor: t % 8 == 1,
        v2x: t / 8 % 8 == 1,
    };
    i
}

fn request_ok(out: &Outputs<f32>, aeb: f32) -> Result<(), f32> {
    let d = out.request.target_decel;
    if d.is_finite() && (0.0..=aeb).contains(&d) {
        Ok(())
    } else {
        Err(d)
    }
}

/// Runs the cycles `data` describes through the four controllers; at most `max_cycles`.
pub fn run(data: &[u8], max_cycles: u64) -> Result<Ran, Violation> {
    let params = Params::default();
    let aeb = params.emergency.decel;
    let Ok(valid) = params.validate::<f32>() else {
        return Ok(Ran::default());
    };
    let mut plain = Controller::new(valid);
    let mut checked = Controller::new(valid);
    let mut v2x_only = Controller::new(valid);
    #[cfg(feature = "fixed")]
    let mut fixed = params
        .validate::<controller::scalar::Fixed>()
        .ok()
        .map(Controller::new);
    let mut b = Bytes(data);
    let mut now = 0i64;
    let mut ran = Ran::default();
    while !b.is_empty() && ran.cycles < max_cycles {
        let dt = b.u8();
        now += if dt == 255 { 10_000 } else { i64::from(dt) };
        let t = Instant::from_millis(now);
        let inputs = cycle(&mut b, now);
        let k = ran.cycles;
        let out = plain.step(t, &inputs);
        if checked.step_f32(t, &inputs) != out {
            return Err(Violation::CheckedDiffers(k));
        }
        request_ok(&out, aeb).map_err(|d| Violation::BadRequest(k, d))?;
        let mut alone = inputs.clone();
        alone.sensor.clear();
        let v = v2x_only.step(t, &alone);
        let e = v.diagnostics.emergency;
        if v.request.level == BrakeLevel::Emergency || e.threat || e.triggered || e.active {
            return Err(Violation::AebFromV2x(k));
        }
        request_ok(&v, aeb).map_err(|d| Violation::BadRequest(k, d))?;
        #[cfg(feature = "fixed")]
        if let Some(f) = fixed.as_mut() {
            let _ = f.step_f32(t, &inputs);
        }
        ran.cycles += 1;
        ran.partial += u64::from(out.request.level == BrakeLevel::Partial);
        ran.emergency += u64::from(out.request.level == BrakeLevel::Emergency);
    }
    Ok(ran)
}
