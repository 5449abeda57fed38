//! Values in, frames out: the vehicle and ECU side of the bus (what the SIL's world sends)
//! and the controller's transmit side ([`encode_outputs`]).
//!
//! Non-finite values become the signal's invalid value, so a NaN the world produces arrives
//! as "not available"; finite values outside a signal's range are errors.

use crate::adapter::{confidence_range, fault_state_of, FaultState, LIST_CAPACITY};
use crate::frame::CanFrame;
use crate::messages::{
    BrakeRequest, Class, ControllerStatus, DriverInputs, EgoMotion, EgoPose, FaultActuator,
    FaultDriver, FaultEgo, FaultEgoSpeed, FaultSensor, FaultV2x, HeadingConf, SemiMajor, SemiMinor,
    SensorListHeader, SensorObjA, SensorObjB, SensorObjC, SpeedConf, Stage, StationType,
    TriggerCause, V2xListHeader, V2xObjA, V2xObjB, V2xObjC, V2xObjCMessage, V2xObjD, WarningLamp,
};
use crate::signal::RangeError;
use controller::geometry::Vec2;
use controller::io::{
    BrakeLevel, DriverInputs as Driver, EgoState, Inputs, ObjectClass, Outputs, SensorObject,
    V2xMessage, V2xObject,
};
use controller::time::Instant;
use heapless::Vec;

/// Frames per sensor object: A, B and C.
pub const SENSOR_OBJECT_FRAMES: usize = 3;

/// Frames per V2X object: A, B, C and D.
pub const V2X_OBJECT_FRAMES: usize = 4;

/// Frames of one object list: the header and up to four frames per object (three for a
/// sensor object).
pub type ListFrames = Vec<CanFrame, { 1 + V2X_OBJECT_FRAMES * LIST_CAPACITY }>;

/// Frames of one input cycle: ego motion, ego pose, driver inputs, sensor list, V2X list
/// (61 at full lists).
pub type CycleFrames = Vec<
    CanFrame,
    { 3 + (1 + SENSOR_OBJECT_FRAMES * LIST_CAPACITY) + (1 + V2X_OBJECT_FRAMES * LIST_CAPACITY) },
>;

/// Sets a float signal, or marks it invalid when the value is not finite.
macro_rules! set_or_invalid {
    ($msg:expr, $set:ident, $inv:ident, $v:expr) => {{
        let v: f32 = $v;
        if v.is_finite() {
            $msg.$set(v)?;
        } else {
            $msg.$inv();
        }
    }};
}

/// `EgoPose.Heading`'s range, `[-3.1415, 3.1415]` rad in the DBC (tested there).
#[allow(clippy::approx_constant)] // a range limit, deliberately not π
const HEADING_LIMIT: f32 = 3.1415;

/// Heading angle of a unit vector, `None` when it is not one (norm outside 0.9..1.1).
fn heading_angle(h: Vec2<f32>) -> Option<f32> {
    let norm2 = h.x * h.x + h.y * h.y;
    (norm2.is_finite() && (0.81..=1.21).contains(&norm2)).then(|| libm::atan2f(h.y, h.x))
}

/// `EgoMotion` and `EgoPose` of one cycle.
///
/// ```
/// use brake_can_bridge::{encode::encode_ego, messages::EgoMotion};
/// use controller::io::EgoState;
/// let ego = EgoState { speed: 12.5, ..EgoState::default() };
/// let [motion, _pose] = encode_ego(&ego, 3).unwrap();
/// let m = EgoMotion::from_bytes(embedded_can::Frame::data(&motion)).unwrap();
/// assert_eq!((m.speed(), m.alive_counter()), (Some(12.5), 3));
/// ```
pub fn encode_ego(ego: &EgoState, counter: u8) -> Result<[CanFrame; 2], RangeError> {
    let mut m = EgoMotion::new();
    set_or_invalid!(m, set_speed, set_speed_invalid, ego.speed);
    set_or_invalid!(m, set_long_accel, set_long_accel_invalid, ego.accel);
    set_or_invalid!(m, set_yaw_rate, set_yaw_rate_invalid, ego.yaw_rate);
    set_or_invalid!(
        m,
        set_steering_angle,
        set_steering_angle_invalid,
        ego.steering_angle
    );
    m.seal(counter);
    let mut p = EgoPose::new();
    set_or_invalid!(p, set_pos_x, set_pos_x_invalid, ego.position.x);
    set_or_invalid!(p, set_pos_y, set_pos_y_invalid, ego.position.y);
    match heading_angle(ego.heading) {
        // ±π sits a fraction of an LSB beyond the largest raw value: clamp onto the range.
        Some(a) => drop(p.set_heading(a.clamp(-HEADING_LIMIT, HEADING_LIMIT))?),
        None => drop(p.set_heading_invalid()),
    }
    p.seal(counter);
    Ok([m.to_frame(), p.to_frame()])
}

/// `DriverInputs` of one cycle (pedals 0…1 become 0…100 %).
///
/// ```
/// use brake_can_bridge::{encode::encode_driver, messages::DriverInputs};
/// use controller::io::DriverInputs as Driver;
/// let f = encode_driver(&Driver { accelerator: 0.25, ..Driver::default() }, 0).unwrap();
/// let d = DriverInputs::from_bytes(embedded_can::Frame::data(&f)).unwrap();
/// assert_eq!(d.accel_pedal(), Some(25.0));
/// ```
pub fn encode_driver(d: &Driver, counter: u8) -> Result<CanFrame, RangeError> {
    let mut m = DriverInputs::new();
    set_or_invalid!(
        m,
        set_accel_pedal,
        set_accel_pedal_invalid,
        d.accelerator * 100.0
    );
    set_or_invalid!(
        m,
        set_brake_pedal,
        set_brake_pedal_invalid,
        d.brake_pedal * 100.0
    );
    set_or_invalid!(
        m,
        set_steering_wheel_rate,
        set_steering_wheel_rate_invalid,
        d.steering_wheel_rate
    );
    m.seal(counter);
    Ok(m.to_frame())
}

/// The bus `Class` of the controller's object class.
fn class(c: ObjectClass) -> Class {
    match c {
        ObjectClass::Unknown => Class::Unknown,
        ObjectClass::Car => Class::Car,
        ObjectClass::Truck => Class::Truck,
        ObjectClass::Motorcycle => Class::Motorcycle,
        ObjectClass::Bicycle => Class::Bicycle,
        ObjectClass::Pedestrian => Class::Pedestrian,
    }
}

/// Age on the bus: whole milliseconds from the measurement to the list cycle `now`.
fn age_ms(now: Instant, timestamp: Instant) -> i64 {
    let us = now.micros().saturating_sub(timestamp.micros());
    (us + 500).div_euclid(1000)
}

/// Degrees per radian.
const DEG_PER_RAD: f32 = 180.0 / core::f32::consts::PI;

/// The angle of a unit vector in degrees, counter-clockwise from +x, on the bus's grid of
/// 0.1° in `[0, 359.9]` (359.95° and above wrap to 0); `None` when it is not a unit vector.
fn angle_deg(h: Vec2<f32>) -> Option<f32> {
    let deg = heading_angle(h)? * DEG_PER_RAD;
    let deg = if deg < 0.0 { deg + 360.0 } else { deg };
    let tenths = libm::roundf(deg * 10.0);
    Some(if tenths >= 3600.0 { 0.0 } else { tenths / 10.0 })
}

/// Sets an optional value: `None` or not finite → the invalid value (`Unavailable`); out of
/// range → an error, as every other signal.
macro_rules! set_opt {
    ($msg:expr, $set:ident, $inv:ident, $v:expr) => {{
        match $v {
            Some(v) if v.is_finite() => drop($msg.$set(v)?),
            _ => drop($msg.$inv()),
        }
    }};
}

/// Sets a confidence (ETSI TS 102 894-2 coding): `None` or not finite → `Unavailable`; beyond
/// the largest value → `OutOfRange`; below the smallest (one LSB: "within") → the smallest;
/// negative → an error.
macro_rules! set_confidence {
    ($msg:expr, $set:ident, $special:ident, $ty:ident, $signal:literal, $min:expr, $v:expr) => {{
        match $v {
            Some(v) if v.is_finite() => {
                if v < 0.0 {
                    return Err(RangeError::OutOfRange { signal: $signal });
                }
                if $msg.$set(v.max($min)).is_err() {
                    // Only from above: v ≥ min and finite.
                    $msg.$special(<$ty>::OutOfRange);
                }
            }
            _ => drop($msg.$special(<$ty>::Unavailable)),
        }
    }};
}

/// `SensorObjC` of object `i`: acceleration and existence (0…1 → whole %).
fn sensor_c(o: &SensorObject, i: u8, counter: u8) -> Result<CanFrame, RangeError> {
    let mut c = SensorObjC::new();
    c.set_obj_index(i)?;
    set_opt!(c, set_long_accel, set_long_accel_invalid, o.accel);
    match o.existence {
        Some(p) if p.is_finite() => {
            let pct = libm::roundf(p * 100.0);
            if !(0.0..=100.0).contains(&pct) {
                return Err(RangeError::OutOfRange {
                    signal: "Existence",
                });
            }
            c.set_existence(pct as u8)?;
        }
        _ => drop(c.set_existence_invalid()),
    }
    c.seal(counter);
    Ok(c.to_frame())
}

/// `V2xObjC` of object `i`: reported motion (rad → °), heading confidence, origin.
fn v2x_c(o: &V2xObject, i: u8, counter: u8) -> Result<CanFrame, RangeError> {
    let mut c = V2xObjC::new();
    c.set_obj_index(i)?;
    set_opt!(
        c,
        set_heading,
        set_heading_invalid,
        o.motion.heading.and_then(angle_deg)
    );
    set_opt!(
        c,
        set_yaw_rate,
        set_yaw_rate_invalid,
        o.motion.yaw_rate.map(|r| r * DEG_PER_RAD)
    );
    set_opt!(c, set_long_accel, set_long_accel_invalid, o.motion.accel);
    set_confidence!(
        c,
        set_heading_conf,
        set_heading_conf_special,
        HeadingConf,
        "HeadingConf",
        confidence_range::HEADING_DEG_MIN,
        o.confidence.heading.map(|r| r * DEG_PER_RAD)
    );
    c.set_message(match o.origin.message {
        V2xMessage::Cam => V2xObjCMessage::Cam,
        V2xMessage::Cpm => V2xObjCMessage::Cpm,
    });
    // The bus table and the controller's enum are both TS 102 894-2's values 0–15.
    c.set_station_type(
        StationType::from_raw(o.origin.sender as u8).unwrap_or(StationType::Unknown),
    );
    c.seal(counter);
    Ok(c.to_frame())
}

/// `V2xObjD` of object `i`: the position's confidence ellipse and the speed confidence.
fn v2x_d(o: &V2xObject, i: u8, counter: u8) -> Result<CanFrame, RangeError> {
    let mut d = V2xObjD::new();
    d.set_obj_index(i)?;
    let e = o.confidence.position;
    set_confidence!(
        d,
        set_semi_major,
        set_semi_major_special,
        SemiMajor,
        "SemiMajor",
        confidence_range::SEMI_AXIS_MIN,
        e.map(|e| e.semi_major)
    );
    set_confidence!(
        d,
        set_semi_minor,
        set_semi_minor_special,
        SemiMinor,
        "SemiMinor",
        confidence_range::SEMI_AXIS_MIN,
        e.map(|e| e.semi_minor)
    );
    set_opt!(
        d,
        set_major_orientation,
        set_major_orientation_invalid,
        e.and_then(|e| angle_deg(e.major_axis))
    );
    set_confidence!(
        d,
        set_speed_conf,
        set_speed_conf_special,
        SpeedConf,
        "SpeedConf",
        confidence_range::SPEED_MIN,
        o.confidence.speed
    );
    d.seal(counter);
    Ok(d.to_frame())
}

macro_rules! encode_list {
    ($(#[$doc:meta])* $fn:ident, $obj:ty, $hdr:ident, $a:ident, $b:ident, [$($detail:ident),*]) => {
        $(#[$doc])*
        pub fn $fn(now: Instant, objects: &[$obj], counter: u8) -> Result<ListFrames, RangeError> {
            let mut frames = ListFrames::new();
            let objects = objects.get(..LIST_CAPACITY).unwrap_or(objects);
            let mut h = $hdr::new();
            h.set_num_objects(objects.len() as u8)?.seal(counter);
            let _ = frames.push(h.to_frame());
            for (i, o) in objects.iter().enumerate() {
                let mut a = $a::new();
                a.set_obj_index(i as u8)?.set_class(class(o.class));
                let age = age_ms(now, o.timestamp);
                a.set_age(u16::try_from(age).map_err(|_| RangeError::OutOfRange { signal: "Age" })?)?;
                set_or_invalid!(a, set_pos_x, set_pos_x_invalid, o.position.x);
                set_or_invalid!(a, set_pos_y, set_pos_y_invalid, o.position.y);
                a.seal(counter);
                let mut b = $b::new();
                let id = u8::try_from(o.id).map_err(|_| RangeError::OutOfRange { signal: "ObjId" })?;
                b.set_obj_index(i as u8)?.set_obj_id(id)?;
                set_or_invalid!(b, set_vel_x, set_vel_x_invalid, o.velocity.x);
                set_or_invalid!(b, set_vel_y, set_vel_y_invalid, o.velocity.y);
                set_or_invalid!(b, set_length, set_length_invalid, o.length);
                set_or_invalid!(b, set_width, set_width_invalid, o.width);
                b.seal(counter);
                let _ = frames.push(a.to_frame());
                let _ = frames.push(b.to_frame());
                $(let _ = frames.push($detail(o, i as u8, counter)?);)*
            }
            Ok(frames)
        }
    };
}

encode_list!(
    /// The sensor fusion's list for the cycle at `now`: header, then A, B and C per object.
    /// At most 8 objects go out (the rest are cut: the producer keeps the nearest);
    /// ids must be ≤ 254 and ages 0…1000 ms.
    ///
    /// ```
    /// use brake_can_bridge::encode::encode_sensor_list;
    /// use controller::time::Instant;
    /// let frames = encode_sensor_list(Instant::from_millis(10), &[], 0).unwrap();
    /// assert_eq!(frames.len(), 1);
    /// ```
    encode_sensor_list, SensorObject, SensorListHeader, SensorObjA, SensorObjB, [sensor_c]
);
encode_list!(
    /// The V2X unit's list for the cycle at `now`, laid out like [`encode_sensor_list`], with
    /// A, B, C and D per object.
    ///
    /// ```
    /// use brake_can_bridge::encode::encode_v2x_list;
    /// use controller::time::Instant;
    /// let frames = encode_v2x_list(Instant::from_millis(10), &[], 0).unwrap();
    /// assert_eq!(frames.len(), 1);
    /// ```
    encode_v2x_list, V2xObject, V2xListHeader, V2xObjA, V2xObjB, [v2x_c, v2x_d]
);

/// Every input frame of one cycle, in transmission order.
///
/// ```
/// use brake_can_bridge::encode::encode_inputs;
/// use controller::{io::Inputs, time::Instant};
/// let frames = encode_inputs(Instant::from_millis(0), &Inputs::default(), 0).unwrap();
/// assert_eq!(frames.len(), 5);
/// ```
pub fn encode_inputs(
    now: Instant,
    inputs: &Inputs,
    counter: u8,
) -> Result<CycleFrames, RangeError> {
    let mut out = CycleFrames::new();
    let [motion, pose] = encode_ego(&inputs.ego, counter)?;
    let sensor = encode_sensor_list(now, &inputs.sensor, counter)?;
    let v2x = encode_v2x_list(now, &inputs.v2x, counter)?;
    let singles = [motion, pose, encode_driver(&inputs.driver, counter)?];
    for f in singles.iter().chain(sensor.iter()).chain(v2x.iter()) {
        let _ = out.push(*f);
    }
    Ok(out)
}

/// The world side of the bus: [`encode_inputs`] with an alive counter that advances per cycle.
///
/// ```
/// use brake_can_bridge::encode::VehicleEncoder;
/// use controller::{io::Inputs, time::Instant};
/// let mut enc = VehicleEncoder::new();
/// let a = enc.encode_cycle(Instant::from_millis(0), &Inputs::default()).unwrap();
/// let b = enc.encode_cycle(Instant::from_millis(10), &Inputs::default()).unwrap();
/// assert_ne!(a, b, "the counter moved on");
/// ```
#[derive(Clone, Debug, Default)]
pub struct VehicleEncoder {
    counter: u8,
}

impl VehicleEncoder {
    /// Starts at counter 0.
    pub fn new() -> Self {
        VehicleEncoder::default()
    }

    /// Frames of the cycle at `now`; the counter advances even when encoding fails.
    pub fn encode_cycle(
        &mut self,
        now: Instant,
        inputs: &Inputs,
    ) -> Result<CycleFrames, RangeError> {
        let c = self.counter;
        self.counter = (c + 1) & 0x0F;
        encode_inputs(now, inputs, c)
    }
}

/// The controller's two frames of a cycle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct OutputFrames {
    /// `BrakeRequest`, to the brake system.
    pub brake_request: CanFrame,
    /// `ControllerStatus`, diagnostics.
    pub status: CanFrame,
}

/// What drives the request (`TriggerCause`).
fn trigger_cause(out: &Outputs) -> TriggerCause {
    let d = &out.diagnostics;
    match (d.partial.triggered, d.emergency.triggered) {
        (true, true) => TriggerCause::PartialAndEmergency,
        (false, true) => TriggerCause::Emergency,
        (true, false) => TriggerCause::Partial,
        _ if d.driver_override => TriggerCause::DriverOverride,
        _ if d.partial.active || d.emergency.active => TriggerCause::Holding,
        _ => TriggerCause::None,
    }
}

/// Diagnostic values are clamped into their range rather than rejected; NaN is "invalid".
fn clamp_to(v: f32, sig: &crate::signal::SignalMeta) -> f32 {
    v.clamp(sig.min, sig.max)
}

fn encode_status(out: &Outputs, counter: u8) -> Result<ControllerStatus, RangeError> {
    let d = &out.diagnostics;
    let mut s = ControllerStatus::new();
    let sig = |n| ControllerStatus::META.signal(n);
    if let (Some(c), Some(ttc), Some(xc)) = (d.critical, sig("Ttc"), sig("XCrash")) {
        set_or_invalid!(s, set_ttc, set_ttc_invalid, clamp_to(c.ttc, ttc));
        set_or_invalid!(s, set_x_crash, set_x_crash_invalid, clamp_to(c.x_crash, xc));
        s.set_critical_sources(c.sources.bits())?;
    }
    if let (Some(p), Some(e)) = (sig("XStopPartial"), sig("XStopEmergency")) {
        set_or_invalid!(
            s,
            set_x_stop_partial,
            set_x_stop_partial_invalid,
            clamp_to(d.partial.x_stop, p)
        );
        set_or_invalid!(
            s,
            set_x_stop_emergency,
            set_x_stop_emergency_invalid,
            clamp_to(d.emergency.x_stop, e)
        );
    }
    s.set_trigger_cause(trigger_cause(out));
    s.set_warning_lamp(if out.warning_lamp() {
        WarningLamp::On
    } else {
        WarningLamp::Off
    });
    s.seal(counter);
    Ok(s)
}

/// `BrakeRequest` and `ControllerStatus` for one step's outputs.
///
/// A request the database cannot carry (deceleration > 20 m/s², jerk > 100 m/s³, NaN) is an
/// error: the caller must not send a request other than the one decided. `FaultState` is the
/// worse of `fault` (the adapter's) and the controller's own health in `out`.
///
/// ```
/// use brake_can_bridge::{adapter::FaultState, encode::encode_outputs};
/// use brake_can_bridge::messages::{BrakeRequest, Stage};
/// use controller::io::{BrakeLevel, BrakeRequest as Req, Diagnostics, Outputs};
/// let out = Outputs {
///     request: Req { level: BrakeLevel::Emergency, target_decel: 9.0, jerk: 45.0 },
///     diagnostics: Diagnostics::default(),
/// };
/// let frames = encode_outputs(&out, FaultState::Ok, 7).unwrap();
/// let m = BrakeRequest::from_bytes(embedded_can::Frame::data(&frames.brake_request)).unwrap();
/// assert_eq!((m.stage(), m.target_decel(), m.jerk()), (Some(Stage::Emergency), Some(9.0), Some(45.0)));
/// // Each reported fault has a signal of its own.
/// use brake_can_bridge::messages::{FaultEgoSpeed, FaultSensor};
/// let mut out = out;
/// out.diagnostics.faults.ego_speed = true;
/// let frames = encode_outputs(&out, FaultState::Ok, 8).unwrap();
/// let m = BrakeRequest::from_bytes(embedded_can::Frame::data(&frames.brake_request)).unwrap();
/// assert_eq!((m.fault_ego_speed(), m.fault_sensor()), (Some(FaultEgoSpeed::Fault), Some(FaultSensor::Ok)));
/// assert_eq!(m.fault_state(), Some(FaultState::Fault));
/// ```
pub fn encode_outputs(
    out: &Outputs,
    fault: FaultState,
    counter: u8,
) -> Result<OutputFrames, RangeError> {
    let r = &out.request;
    let mut m = BrakeRequest::new();
    let stage = match r.level {
        BrakeLevel::None => Stage::None,
        BrakeLevel::Partial => Stage::Partial,
        BrakeLevel::Emergency => Stage::Emergency,
    };
    // The reported (qualified) faults, one signal each: zero bits when none.
    let f = &out.diagnostics.faults;
    m.set_stage(stage)
        .set_fault_state(fault.max(fault_state_of(f.health())))
        .set_fault_ego(if f.ego { FaultEgo::Fault } else { FaultEgo::Ok })
        .set_fault_sensor(if f.sensor {
            FaultSensor::Fault
        } else {
            FaultSensor::Ok
        })
        .set_fault_v2x(if f.v2x { FaultV2x::Fault } else { FaultV2x::Ok })
        .set_fault_driver(if f.driver {
            FaultDriver::Fault
        } else {
            FaultDriver::Ok
        })
        .set_fault_actuator(if f.actuator {
            FaultActuator::Fault
        } else {
            FaultActuator::Ok
        })
        .set_fault_ego_speed(if f.ego_speed {
            FaultEgoSpeed::Fault
        } else {
            FaultEgoSpeed::Ok
        })
        .set_target_decel(r.target_decel)?
        .set_jerk(r.jerk)?
        .seal(counter);
    Ok(OutputFrames {
        brake_request: m.to_frame(),
        status: encode_status(out, counter)?.to_frame(),
    })
}

/// The controller's transmit side: [`encode_outputs`] with a counter that advances per cycle.
///
/// ```
/// use brake_can_bridge::{adapter::FaultState, encode::OutputEncoder};
/// use controller::io::{BrakeRequest, Diagnostics, Outputs};
/// let out = Outputs { request: BrakeRequest::none(), diagnostics: Diagnostics::default() };
/// let mut enc = OutputEncoder::new();
/// assert!(enc.encode(&out, FaultState::Ok).is_ok());
/// ```
#[derive(Clone, Debug, Default)]
pub struct OutputEncoder {
    counter: u8,
}

impl OutputEncoder {
    /// Starts at counter 0.
    pub fn new() -> Self {
        OutputEncoder::default()
    }

    /// Frames of this cycle; the counter advances even when encoding fails.
    pub fn encode(&mut self, out: &Outputs, fault: FaultState) -> Result<OutputFrames, RangeError> {
        let c = self.counter;
        self.counter = (c + 1) & 0x0F;
        encode_outputs(out, fault, c)
    }
}
