//! What one step reads and what it writes.

use crate::geometry::Vec2;
use crate::scalar::Real;
use crate::time::Instant;
use crate::{MAX_SENSOR_OBJECTS, MAX_V2X_OBJECTS};
use heapless::Vec;
use serde::{Deserialize, Serialize};

/// Kind of road user, as the source classified it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[repr(u8)]
pub enum ObjectClass {
    /// Not classified.
    #[default]
    Unknown = 0,
    /// Passenger car.
    Car = 1,
    /// Truck or bus.
    Truck = 2,
    /// Motorcycle.
    Motorcycle = 3,
    /// Bicycle (with rider).
    Bicycle = 4,
    /// Pedestrian.
    Pedestrian = 5,
}

/// The ego vehicle's state, in the local frame that V2X objects use.
///
/// ```
/// use controller::io::EgoState;
/// use controller::geometry::Vec2;
/// let ego = EgoState { speed: 10.0, heading: Vec2::new(0.0, 1.0), ..EgoState::default() };
/// assert_eq!(ego.velocity(), Vec2::new(0.0, 10.0));
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct EgoState<S = f32> {
    /// Centre of the ego rectangle (m).
    pub position: Vec2<S>,
    /// Unit vector of the heading (carried as a vector: no trigonometry in the step).
    pub heading: Vec2<S>,
    /// Speed over ground (m/s, ≥ 0).
    pub speed: S,
    /// Longitudinal acceleration (m/s², negative when braking).
    pub accel: S,
    /// Yaw rate (rad/s).
    pub yaw_rate: S,
    /// Road-wheel steering angle (rad).
    pub steering_angle: S,
}

impl Default for EgoState<f32> {
    fn default() -> Self {
        EgoState {
            position: Vec2::new(0.0, 0.0),
            heading: Vec2::new(1.0, 0.0),
            speed: 0.0,
            accel: 0.0,
            yaw_rate: 0.0,
            steering_angle: 0.0,
        }
    }
}

impl<S: Real> EgoState<S> {
    /// Velocity vector over ground.
    pub fn velocity(&self) -> Vec2<S> {
        self.heading * self.speed
    }
}

/// What the driver does.
///
/// ```
/// use controller::io::DriverInputs;
/// let d = DriverInputs::<f32>::default();
/// assert_eq!(d.accelerator, 0.0);
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct DriverInputs<S = f32> {
    /// Accelerator pedal position, 0 (released) … 1 (floored).
    pub accelerator: S,
    /// Brake pedal position, 0 … 1.
    pub brake_pedal: S,
    /// Steering wheel rate (rad/s).
    pub steering_wheel_rate: S,
}

/// A road user reported over V2X (cooperative awareness or collective perception).
///
/// Position and velocity are in the local frame, so they do not depend on the ego's motion.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct V2xObject<S = f32> {
    /// Station or object id; unique within the list.
    pub id: u16,
    /// When the state was measured.
    pub timestamp: Instant,
    /// Centre of the object (local frame, m).
    pub position: Vec2<S>,
    /// Velocity over ground (local frame, m/s).
    pub velocity: Vec2<S>,
    /// Length (m).
    pub length: S,
    /// Width (m).
    pub width: S,
    /// Class.
    pub class: ObjectClass,
    /// What the message says of the object's own motion: heading, yaw rate, acceleration.
    /// As the wire states it, in `f32` whatever the step's scalar (the improved mode converts
    /// what it reads): the paper's mode reads none of it, and a fixed-point list of details
    /// would double their memory on the targets.
    #[serde(default)]
    pub motion: ReportedMotion,
    /// How sure the sender is of the position, speed and heading (95 % level), in `f32`.
    #[serde(default)]
    pub confidence: Confidence,
    /// Which message reported it and what kind of station sent that.
    #[serde(default)]
    pub origin: V2xOrigin,
}

/// What a V2X message reports of an object's own motion beyond position and velocity, each
/// field `None` where the message says *unavailable* (ETSI TS 102 894-2 `Heading`,
/// `YawRate`, `LongitudinalAcceleration`; a CPM's `yawAngle`, `zAngularVelocity` and
/// acceleration).
///
/// The paper's mode reads none of it. A value that is not finite counts as not reported.
///
/// ```
/// use controller::io::ReportedMotion;
/// let m = ReportedMotion::<f32>::UNKNOWN;
/// assert_eq!((m.heading, m.yaw_rate, m.accel), (None, None, None));
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct ReportedMotion<S = f32> {
    /// Unit vector of the object's heading (local frame): where its body points, also at
    /// standstill, when a velocity has no direction.
    pub heading: Option<Vec2<S>>,
    /// Yaw rate (rad/s, counter-clockwise positive).
    pub yaw_rate: Option<S>,
    /// Longitudinal acceleration along its heading (m/s², negative when braking).
    pub accel: Option<S>,
}

impl<S> ReportedMotion<S> {
    /// Nothing reported.
    pub const UNKNOWN: Self = ReportedMotion {
        heading: None,
        yaw_rate: None,
        accel: None,
    };
}

impl<S> Default for ReportedMotion<S> {
    fn default() -> Self {
        Self::UNKNOWN
    }
}

/// The sender's confidence in what it reports, at the 95 % level of the CAM's and CPM's
/// confidence fields (ETSI TS 102 894-2 `PosConfidenceEllipse`, `SpeedConfidence`,
/// `HeadingConfidence`); `None` where *unavailable*.
///
/// ```
/// use controller::geometry::Vec2;
/// use controller::io::{Confidence, Ellipse};
/// let c = Confidence::<f32> {
///     position: Some(Ellipse { semi_major: 3.0, semi_minor: 2.0, major_axis: Vec2::new(0.0, 1.0) }),
///     ..Confidence::UNKNOWN
/// };
/// // 3 m along north, 2 m along east:
/// assert_eq!(c.position.unwrap().half_extent_along(Vec2::new(1.0, 0.0)), 2.0);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Confidence<S = f32> {
    /// The position's confidence ellipse.
    pub position: Option<Ellipse<S>>,
    /// The speed's confidence (m/s).
    pub speed: Option<S>,
    /// The heading's confidence (rad).
    pub heading: Option<S>,
}

impl<S> Confidence<S> {
    /// Nothing reported.
    pub const UNKNOWN: Self = Confidence {
        position: None,
        speed: None,
        heading: None,
    };
}

impl<S> Default for Confidence<S> {
    fn default() -> Self {
        Self::UNKNOWN
    }
}

/// Serde's default of an optional field that older recordings do not have.
fn none<T>() -> Option<T> {
    None
}

/// A confidence ellipse: the true position lies within it with the stated probability.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Ellipse<S = f32> {
    /// Half the major axis (m).
    pub semi_major: S,
    /// Half the minor axis (m).
    pub semi_minor: S,
    /// Unit vector along the major axis (local frame).
    pub major_axis: Vec2<S>,
}

impl<S: Real> Ellipse<S> {
    /// How far the ellipse reaches from its centre along the unit vector `u` (m): its support
    /// function, `√((a·u_major)² + (b·u_minor)²)`.
    pub fn half_extent_along(&self, u: Vec2<S>) -> S {
        let major = self.semi_major * u.dot(self.major_axis);
        let minor = self.semi_minor * u.dot(self.major_axis.perp());
        (major * major + minor * minor).sqrt()
    }
}

/// Which message reported a V2X object: the object's own CAM (cooperative awareness), or a
/// CPM (collective perception) of a station that perceived it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[repr(u8)]
pub enum V2xMessage {
    /// A CAM of the object itself (EN 302 637-2).
    #[default]
    Cam = 0,
    /// A CPM of another station (TS 103 324).
    Cpm = 1,
}

/// ETSI station types (TS 102 894-2 `StationType`, the values 0–15).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[repr(u8)]
#[allow(missing_docs)] // the standard's names
pub enum StationType {
    #[default]
    Unknown = 0,
    Pedestrian = 1,
    Cyclist = 2,
    Moped = 3,
    Motorcycle = 4,
    PassengerCar = 5,
    Bus = 6,
    LightTruck = 7,
    HeavyTruck = 8,
    Trailer = 9,
    SpecialVehicle = 10,
    Tram = 11,
    LightVruVehicle = 12,
    Animal = 13,
    Agricultural = 14,
    RoadSideUnit = 15,
}

impl StationType {
    /// Every station type, in the order of its value.
    pub const ALL: [StationType; 16] = [
        StationType::Unknown,
        StationType::Pedestrian,
        StationType::Cyclist,
        StationType::Moped,
        StationType::Motorcycle,
        StationType::PassengerCar,
        StationType::Bus,
        StationType::LightTruck,
        StationType::HeavyTruck,
        StationType::Trailer,
        StationType::SpecialVehicle,
        StationType::Tram,
        StationType::LightVruVehicle,
        StationType::Animal,
        StationType::Agricultural,
        StationType::RoadSideUnit,
    ];

    /// The station type of an ETSI value; `None` above 15.
    ///
    /// ```
    /// use controller::io::StationType;
    /// assert_eq!(StationType::from_value(5), Some(StationType::PassengerCar));
    /// assert_eq!(StationType::from_value(16), None);
    /// ```
    pub fn from_value(v: u8) -> Option<Self> {
        Self::ALL.get(usize::from(v)).copied()
    }
}

/// Where a V2X object came from: the message, and the type of the station that sent it (for
/// a CAM the object itself, for a CPM the perceiving station, e.g. a roadside unit).
///
/// ```
/// use controller::io::{StationType, V2xMessage, V2xOrigin};
/// let s = V2xOrigin { message: V2xMessage::Cpm, sender: StationType::RoadSideUnit };
/// assert_ne!(s, V2xOrigin::default());
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct V2xOrigin {
    /// The message.
    pub message: V2xMessage,
    /// The sending station's type.
    pub sender: StationType,
}

/// A road user reported by the onboard sensor fusion (camera/radar): the only source the AEB
/// may use.
///
/// Position and velocity are relative to the ego, in its body frame (x forward, y left),
/// referred to the ego's centre, as the sensors measured them at `timestamp`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct SensorObject<S = f32> {
    /// Track id of the fusion unit; unique within the list.
    pub id: u16,
    /// When the state was measured.
    pub timestamp: Instant,
    /// Centre of the object relative to the ego's centre (ego frame, m).
    pub position: Vec2<S>,
    /// Velocity relative to the ego (ego frame, m/s).
    pub velocity: Vec2<S>,
    /// Length (m).
    pub length: S,
    /// Width (m).
    pub width: S,
    /// Class.
    pub class: ObjectClass,
    /// The tracker's estimate of the object's longitudinal acceleration over ground along its
    /// direction of travel (m/s², negative when braking); `None` when not reported. In `f32`
    /// whatever the step's scalar, as [`V2xObject::motion`].
    #[serde(default = "none")]
    pub accel: Option<f32>,
    /// The tracker's probability (0…1) that the object exists; `None` when not reported.
    #[serde(default = "none")]
    pub existence: Option<f32>,
}

/// Everything one step reads.
///
/// The lists are bounded: a producer whose `push` fails has more objects than the controller
/// can take and should keep the nearest ones.
///
/// ```
/// use controller::io::Inputs;
/// let mut inputs = Inputs::default();
/// assert!(inputs.v2x.is_empty() && inputs.sensor.is_empty());
/// inputs.ego.speed = 8.0;
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Inputs<S = f32> {
    /// Ego state.
    pub ego: EgoState<S>,
    /// Driver inputs.
    pub driver: DriverInputs<S>,
    /// Objects received over V2X.
    pub v2x: Vec<V2xObject<S>, MAX_V2X_OBJECTS>,
    /// Objects from the onboard sensors.
    pub sensor: Vec<SensorObject<S>, MAX_SENSOR_OBJECTS>,
    /// Which lists did not arrive in time: a timed-out list is ignored, whatever it holds.
    #[serde(default)]
    pub timeouts: Timeouts,
}

impl Default for Inputs<f32> {
    fn default() -> Self {
        Inputs {
            ego: EgoState::default(),
            driver: DriverInputs::default(),
            v2x: Vec::new(),
            sensor: Vec::new(),
            timeouts: Timeouts::default(),
        }
    }
}

/// Object lists whose receivers timed out this cycle (set by the producer, e.g. the CAN
/// adapter; the ego state and driver inputs time out as NaN instead).
///
/// A timed-out list is not an empty one: it says nothing about the objects it would carry.
/// The controller ignores its objects and reacts as [`crate::fail_safe`] describes.
///
/// ```
/// use controller::io::{Inputs, Timeouts};
/// let mut inputs = Inputs::default();
/// assert_eq!(inputs.timeouts, Timeouts { sensor: false, v2x: false });
/// inputs.timeouts.sensor = true; // the sensor fusion's list stayed away
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Timeouts {
    /// The onboard sensor object list.
    pub sensor: bool,
    /// The V2X object list.
    pub v2x: bool,
}

/// The brake request's level.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[repr(u8)]
pub enum BrakeLevel {
    /// No request.
    #[default]
    None = 0,
    /// Stage 1, partial brake (QM).
    Partial = 1,
    /// Stage 2, AEB (ASIL B).
    Emergency = 2,
}

/// The one brake request the intervention manager sends.
///
/// ```
/// use controller::io::{BrakeLevel, BrakeRequest};
/// assert_eq!(BrakeRequest::<f32>::none().level, BrakeLevel::None);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct BrakeRequest<S = f32> {
    /// Level.
    pub level: BrakeLevel,
    /// Target deceleration (m/s², positive; 0 with no request).
    pub target_decel: S,
    /// Jerk to build it up with (m/s³; 0 with no request).
    pub jerk: S,
}

impl<S: Real> BrakeRequest<S> {
    /// No request.
    pub fn none() -> Self {
        BrakeRequest {
            level: BrakeLevel::None,
            target_decel: S::zero(),
            jerk: S::zero(),
        }
    }
}

/// Which sources reported an object.
///
/// ```
/// use controller::io::Sources;
/// let s = Sources { v2x: true, sensor: false };
/// assert_eq!(s.bits(), 1);
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Sources {
    /// Seen over V2X.
    pub v2x: bool,
    /// Seen by the onboard sensors.
    pub sensor: bool,
}

impl Sources {
    /// Bit 0: V2X, bit 1: sensor.
    pub const fn bits(self) -> u8 {
        (self.v2x as u8) | ((self.sensor as u8) << 1)
    }
}

/// What one stage found in this cycle, over all of its objects.
///
/// ```
/// use controller::io::StageDiagnostics;
/// let d = StageDiagnostics::<f32>::default();
/// assert!(!d.triggered && !d.distance_condition && !d.ttc_condition);
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct StageDiagnostics<S = f32> {
    /// Stopping distance at the current speed (m).
    pub x_stop: S,
    /// `x_crash − v·T_cycle ≤ x_stop` held for some object.
    pub distance_condition: bool,
    /// `TTC ≤ T̄` held for some object.
    pub ttc_condition: bool,
    /// Both held for one object: the stage's trigger condition fired this cycle.
    pub triggered: bool,
    /// The stage is requesting braking after this cycle (triggered now or holding).
    pub active: bool,
    /// The stage has a predicted crash within the horizon.
    pub threat: bool,
}

/// The most critical object of the cycle: the earliest predicted crash.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct CriticalObject<S = f32> {
    /// Id (the sensor id when the sensors saw it, else the V2X id).
    pub id: u16,
    /// Which sources saw it.
    pub sources: Sources,
    /// Class.
    pub class: ObjectClass,
    /// Predicted time to collision (s).
    pub ttc: S,
    /// Ego distance to the predicted crash position, `v · TTC` (m).
    pub x_crash: S,
}

/// Counters of inputs the step did not use, since the controller was made (saturating).
///
/// ```
/// use controller::io::Counters;
/// let c = Counters::default();
/// assert_eq!(c.total_rejected(), 0);
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Counters {
    /// Cycles whose ego state was unusable (no triggering in them).
    pub ego_invalid: u32,
    /// Cycles whose driver inputs were unusable (taken as no override).
    pub driver_invalid: u32,
    /// Objects with a NaN or infinite value.
    pub non_finite: u32,
    /// Objects with a value outside its physical range.
    pub out_of_range: u32,
    /// Objects older than the age limit.
    pub stale: u32,
    /// Objects stamped in the future.
    pub future: u32,
    /// Objects whose id was already in their list this cycle.
    pub duplicate_id: u32,
    /// Valid objects dropped because the track list was full (the farthest go).
    pub dropped_at_capacity: u32,
}

impl Counters {
    /// Adds `other` field by field, saturating: the same as adding its counts one at a time.
    pub(crate) fn add_saturating(&mut self, other: &Counters) {
        // Destructured whole: a counter added later cannot be left out here.
        let Counters {
            ego_invalid,
            driver_invalid,
            non_finite,
            out_of_range,
            stale,
            future,
            duplicate_id,
            dropped_at_capacity,
        } = *other;
        let fields = [
            (&mut self.ego_invalid, ego_invalid),
            (&mut self.driver_invalid, driver_invalid),
            (&mut self.non_finite, non_finite),
            (&mut self.out_of_range, out_of_range),
            (&mut self.stale, stale),
            (&mut self.future, future),
            (&mut self.duplicate_id, duplicate_id),
            (&mut self.dropped_at_capacity, dropped_at_capacity),
        ];
        for (mine, theirs) in fields {
            *mine = mine.saturating_add(theirs);
        }
    }

    /// Objects rejected for any reason (not counting ego/driver cycles or capacity drops).
    pub fn total_rejected(&self) -> u32 {
        self.non_finite
            .saturating_add(self.out_of_range)
            .saturating_add(self.stale)
            .saturating_add(self.future)
            .saturating_add(self.duplicate_id)
    }
}

/// What a calibration engineer needs to see of one cycle.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Diagnostics<S = f32> {
    /// The earliest predicted crash among both stages' objects, if any.
    pub critical: Option<CriticalObject<S>>,
    /// Stage 1 (partial brake).
    pub partial: StageDiagnostics<S>,
    /// Stage 2 (AEB).
    pub emergency: StageDiagnostics<S>,
    /// The driver is overriding stage 1 this cycle.
    pub driver_override: bool,
    /// Number of tracks stage 1 evaluated.
    pub tracks: u8,
    /// Number of sensor-confirmed objects stage 2 evaluated.
    pub sensor_objects: u8,
    /// Rejection counters.
    pub counters: Counters,
    /// What failed, as reported: each of this cycle's checks ([`Diagnostics::raw_faults`])
    /// through its qualification and dequalification time ([`crate::fail_safe`]);
    /// [`Faults::health`] sums it up.
    #[serde(default)]
    pub faults: Faults,
    /// What this cycle's checks found, before qualification: what the controller's
    /// behaviour acts on (diagnostics only; the health is reported from
    /// [`Diagnostics::faults`]).
    #[serde(default)]
    pub raw_faults: Faults,
    /// The warning lamp is held on: its terms ([`Outputs::warning_lamp`]) were on less than
    /// the fault dequalification time ago, so a term that flickers (a TTC condition under
    /// frame loss) does not make the lamp flicker.
    #[serde(default)]
    pub lamp_held: bool,
}

/// The controller's health: what the brake request's `FaultState` reports.
///
/// ```
/// use controller::io::Health;
/// assert!(Health::Ok < Health::Degraded && Health::Degraded < Health::Fault);
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Health {
    /// Every function available.
    #[default]
    Ok,
    /// Stage 1 works with less than it should: no V2X list, or no usable driver inputs (no
    /// override possible). The AEB is fully available.
    Degraded,
    /// The AEB is not available (no usable ego state, an implausible ego speed, no sensor
    /// list) or the brake actuator does not answer: the driver must be warned.
    Fault,
}

/// What failed in one cycle (see [`crate::fail_safe`]).
///
/// ```
/// use controller::io::{Faults, Health};
/// assert_eq!(Faults::default().health(), Health::Ok);
/// assert_eq!(Faults { v2x: true, ..Faults::default() }.health(), Health::Degraded);
/// assert_eq!(Faults { sensor: true, ..Faults::default() }.health(), Health::Fault);
/// assert_eq!(Faults { ego_speed: true, ..Faults::default() }.health(), Health::Fault);
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Faults {
    /// The ego state is unusable (timed out, NaN or implausible).
    pub ego: bool,
    /// The sensor object list timed out.
    pub sensor: bool,
    /// The V2X object list timed out.
    pub v2x: bool,
    /// The driver inputs are unusable.
    pub driver: bool,
    /// The brake actuator did not answer a request (latched until [`crate::Controller::reset`]).
    pub actuator: bool,
    /// The ego speed is implausible against the ego's own longitudinal acceleration (frozen
    /// or jumping; latched until [`crate::Controller::reset`]): the ego state is then
    /// treated as unusable ([`crate::fail_safe`]).
    #[serde(default)]
    pub ego_speed: bool,
}

impl Faults {
    /// The health these faults leave.
    pub fn health(&self) -> Health {
        if self.ego || self.sensor || self.actuator || self.ego_speed {
            Health::Fault
        } else if self.v2x || self.driver {
            Health::Degraded
        } else {
            Health::Ok
        }
    }
}

/// Everything one step writes.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Outputs<S = f32> {
    /// The brake request.
    pub request: BrakeRequest<S>,
    /// Diagnostics.
    pub diagnostics: Diagnostics<S>,
}

impl<S> Outputs<S> {
    /// Whether the driver's warning lamp is on: while a request is out, while either stage's
    /// TTC condition holds (a crash near enough to matter, before or while the brake acts),
    /// and while the reported health is [`Health::Fault`] (the AEB cannot help, or the brake
    /// does not answer). Only the last term is qualified ([`Diagnostics::faults`]); the
    /// request and the TTC conditions are this cycle's. It goes on at once and off only when
    /// no term has been on for the dequalification time ([`Diagnostics::lamp_held`]).
    ///
    /// ```
    /// use controller::io::{BrakeRequest, Diagnostics, Outputs};
    /// let mut out: Outputs = Outputs { request: BrakeRequest::none(), diagnostics: Diagnostics::default() };
    /// assert!(!out.warning_lamp());
    /// out.diagnostics.faults.sensor = true;
    /// assert!(out.warning_lamp());
    /// ```
    pub fn warning_lamp(&self) -> bool {
        self.lamp_terms() || self.diagnostics.lamp_held
    }

    /// The lamp's terms in this cycle, before its hold.
    pub(crate) fn lamp_terms(&self) -> bool {
        let d = &self.diagnostics;
        self.request.level != BrakeLevel::None
            || d.partial.ttc_condition
            || d.emergency.ttc_condition
            || d.faults.health() == Health::Fault
    }
}

impl<S: Real> Outputs<S> {
    /// Every number converted to `f32` with [`Real::to_f32`], every flag, id and counter as it
    /// is: the outputs as the CAN encoder takes them (and as they are compared across scalars).
    /// For `f32` it is the identity, bit for bit (NaN patterns included).
    ///
    /// ```
    /// use controller::io::{BrakeLevel, BrakeRequest, Diagnostics, Outputs};
    /// use controller::scalar::Real;
    /// fn on_the_wire<S: Real>(decel: f32) -> Outputs<f32> {
    ///     let request = BrakeRequest { level: BrakeLevel::Partial, target_decel: S::from_f32(decel), jerk: S::zero() };
    ///     let mut diagnostics = Diagnostics::<S>::default();
    ///     diagnostics.partial.x_stop = S::from_f32(12.5);
    ///     Outputs { request, diagnostics }.to_f32()
    /// }
    /// let out = on_the_wire::<f32>(4.0);
    /// assert_eq!((out.request.level, out.request.target_decel), (BrakeLevel::Partial, 4.0));
    /// assert_eq!(out.diagnostics.partial.x_stop, 12.5);
    /// #[cfg(feature = "fixed")]
    /// assert_eq!(on_the_wire::<controller::scalar::Fixed>(4.0), out); // exact in Q32.32
    /// ```
    pub fn to_f32(&self) -> Outputs<f32> {
        Outputs {
            request: self.request.to_f32(),
            diagnostics: self.diagnostics.to_f32(),
        }
    }
}

impl<S: Real> BrakeRequest<S> {
    /// The request with its numbers in `f32` (the level as it is); see [`Outputs::to_f32`].
    pub fn to_f32(&self) -> BrakeRequest<f32> {
        BrakeRequest {
            level: self.level,
            target_decel: self.target_decel.to_f32(),
            jerk: self.jerk.to_f32(),
        }
    }
}

impl<S: Real> Diagnostics<S> {
    /// The diagnostics with their numbers in `f32` (flags, counts, counters and faults as
    /// they are); see [`Outputs::to_f32`].
    pub fn to_f32(&self) -> Diagnostics<f32> {
        Diagnostics {
            critical: self.critical.map(|c| c.to_f32()),
            partial: self.partial.to_f32(),
            emergency: self.emergency.to_f32(),
            driver_override: self.driver_override,
            tracks: self.tracks,
            sensor_objects: self.sensor_objects,
            counters: self.counters,
            faults: self.faults,
            raw_faults: self.raw_faults,
            lamp_held: self.lamp_held,
        }
    }
}

impl<S: Real> StageDiagnostics<S> {
    /// `x_stop` in `f32`, the flags as they are; see [`Outputs::to_f32`].
    pub fn to_f32(&self) -> StageDiagnostics<f32> {
        StageDiagnostics {
            x_stop: self.x_stop.to_f32(),
            distance_condition: self.distance_condition,
            ttc_condition: self.ttc_condition,
            triggered: self.triggered,
            active: self.active,
            threat: self.threat,
        }
    }
}

impl<S: Real> CriticalObject<S> {
    /// `ttc` and `x_crash` in `f32`, id, sources and class as they are; see
    /// [`Outputs::to_f32`].
    pub fn to_f32(&self) -> CriticalObject<f32> {
        CriticalObject {
            id: self.id,
            sources: self.sources,
            class: self.class,
            ttc: self.ttc.to_f32(),
            x_crash: self.x_crash.to_f32(),
        }
    }
}

/// Which inputs carried a NaN or an infinity before they were converted to the step's scalar.
///
/// A fixed-point scalar has no NaN: once converted, a NaN is a plain zero that the step would
/// take at face value. [`CheckedInputs::from_f32`] therefore looks at the `f32` values first and
/// records here what it found, and [`crate::Controller::step_checked`] rejects and counts those
/// inputs exactly where and how it rejects a non-finite `f32`: an ego state makes the cycle
/// unusable, driver inputs are taken as no override, an object counts as non-finite.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct NonFinite {
    /// Some field of the ego state.
    pub ego: bool,
    /// Some field of the driver inputs.
    pub driver: bool,
    /// Some position, velocity or size field of V2X object `i` (the list's order).
    pub v2x: [bool; MAX_V2X_OBJECTS],
    /// Some position, velocity or size field of sensor object `i` (the list's order).
    pub sensor: [bool; MAX_SENSOR_OBJECTS],
}

/// Inputs converted from `f32` (wire) data to the step's scalar: the boundary where a NaN or an
/// infinity is still visible.
///
/// Only [`CheckedInputs::from_f32`] makes one, so the record always matches the inputs.
///
/// ```
/// use controller::io::{CheckedInputs, Inputs};
/// let mut wire = Inputs::default();
/// wire.driver.accelerator = f32::NAN;
/// let checked = CheckedInputs::<f32>::from_f32(&wire);
/// assert!(checked.non_finite().driver && !checked.non_finite().ego);
/// assert!(checked.inputs().driver.accelerator.is_nan());
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct CheckedInputs<S = f32> {
    pub(crate) inputs: Inputs<S>,
    pub(crate) non_finite: NonFinite,
}

impl<S: Real> CheckedInputs<S> {
    /// Converts every value with [`Real::from_f32`] (total: NaN becomes zero in fixed point,
    /// infinities saturate) and records which inputs were not finite before.
    pub fn from_f32(wire: &Inputs<f32>) -> Self {
        let mut non_finite = NonFinite::default();
        let e = &wire.ego;
        non_finite.ego = !all_finite(&[
            e.position.x,
            e.position.y,
            e.heading.x,
            e.heading.y,
            e.speed,
            e.accel,
            e.yaw_rate,
            e.steering_angle,
        ]);
        let d = &wire.driver;
        non_finite.driver = !all_finite(&[d.accelerator, d.brake_pedal, d.steering_wheel_rate]);
        for (flag, o) in non_finite.v2x.iter_mut().zip(wire.v2x.iter()) {
            *flag = !object_finite(o.position, o.velocity, o.length, o.width);
        }
        for (flag, o) in non_finite.sensor.iter_mut().zip(wire.sensor.iter()) {
            *flag = !object_finite(o.position, o.velocity, o.length, o.width);
        }
        let f = S::from_f32;
        let mut inputs = Inputs {
            ego: EgoState {
                position: Vec2::from_f32(e.position),
                heading: Vec2::from_f32(e.heading),
                speed: f(e.speed),
                accel: f(e.accel),
                yaw_rate: f(e.yaw_rate),
                steering_angle: f(e.steering_angle),
            },
            driver: DriverInputs {
                accelerator: f(d.accelerator),
                brake_pedal: f(d.brake_pedal),
                steering_wheel_rate: f(d.steering_wheel_rate),
            },
            v2x: heapless::Vec::new(),
            sensor: heapless::Vec::new(),
            timeouts: wire.timeouts,
        };
        // A loop of pushes, not `collect`: heapless's `FromIterator` keeps a panic path for
        // overflow. The capacities are the wire's, so no push can fail.
        for o in &wire.v2x {
            let _ = inputs.v2x.push(V2xObject {
                id: o.id,
                timestamp: o.timestamp,
                position: Vec2::from_f32(o.position),
                velocity: Vec2::from_f32(o.velocity),
                length: f(o.length),
                width: f(o.width),
                class: o.class,
                motion: ReportedMotion {
                    heading: o.motion.heading.filter(|h| h.is_finite()),
                    yaw_rate: o.motion.yaw_rate.filter(|v| v.is_finite()),
                    accel: o.motion.accel.filter(|v| v.is_finite()),
                },
                confidence: Confidence {
                    position: o.confidence.position.filter(|e| {
                        e.semi_major.is_finite()
                            && e.semi_minor.is_finite()
                            && e.major_axis.is_finite()
                    }),
                    speed: o.confidence.speed.filter(|v| v.is_finite()),
                    heading: o.confidence.heading.filter(|v| v.is_finite()),
                },
                origin: o.origin,
            });
        }
        for o in &wire.sensor {
            let _ = inputs.sensor.push(SensorObject {
                id: o.id,
                timestamp: o.timestamp,
                position: Vec2::from_f32(o.position),
                velocity: Vec2::from_f32(o.velocity),
                length: f(o.length),
                width: f(o.width),
                class: o.class,
                accel: o.accel.filter(|v| v.is_finite()),
                existence: o.existence.filter(|v| v.is_finite()),
            });
        }
        CheckedInputs { inputs, non_finite }
    }

    /// The converted inputs.
    pub fn inputs(&self) -> &Inputs<S> {
        &self.inputs
    }

    /// Which inputs were not finite before conversion.
    pub fn non_finite(&self) -> &NonFinite {
        &self.non_finite
    }
}

fn all_finite(values: &[f32]) -> bool {
    values.iter().all(|v| v.is_finite())
}

/// The fields scene understanding checks for finiteness.
fn object_finite(position: Vec2<f32>, velocity: Vec2<f32>, length: f32, width: f32) -> bool {
    all_finite(&[
        position.x, position.y, velocity.x, velocity.y, length, width,
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The conversion the SIL and the firmware each wrote before [`Outputs::to_f32`] existed,
    /// verbatim: the new one must give the same bits.
    fn outputs_f32_as_before<S: Real>(out: &Outputs<S>) -> Outputs<f32> {
        let stage = |s: &StageDiagnostics<S>| StageDiagnostics {
            x_stop: s.x_stop.to_f32(),
            distance_condition: s.distance_condition,
            ttc_condition: s.ttc_condition,
            triggered: s.triggered,
            active: s.active,
            threat: s.threat,
        };
        let d = &out.diagnostics;
        Outputs {
            request: BrakeRequest {
                level: out.request.level,
                target_decel: out.request.target_decel.to_f32(),
                jerk: out.request.jerk.to_f32(),
            },
            diagnostics: Diagnostics {
                critical: d.critical.map(|c| CriticalObject {
                    id: c.id,
                    sources: c.sources,
                    class: c.class,
                    ttc: c.ttc.to_f32(),
                    x_crash: c.x_crash.to_f32(),
                }),
                partial: stage(&d.partial),
                emergency: stage(&d.emergency),
                driver_override: d.driver_override,
                tracks: d.tracks,
                sensor_objects: d.sensor_objects,
                counters: d.counters,
                faults: d.faults,
                raw_faults: d.raw_faults,
                lamp_held: d.lamp_held,
            },
        }
    }

    /// Outputs with every field set to something other than its default, numbers from `v`.
    fn busy_outputs<S: Real>(v: [S; 7]) -> Outputs<S> {
        let stage = |x_stop, flag| StageDiagnostics {
            x_stop,
            distance_condition: flag,
            ttc_condition: !flag,
            triggered: flag,
            active: !flag,
            threat: flag,
        };
        Outputs {
            request: BrakeRequest {
                level: BrakeLevel::Emergency,
                target_decel: v[0],
                jerk: v[1],
            },
            diagnostics: Diagnostics {
                critical: Some(CriticalObject {
                    id: 4711,
                    sources: Sources {
                        v2x: true,
                        sensor: false,
                    },
                    class: ObjectClass::Bicycle,
                    ttc: v[2],
                    x_crash: v[3],
                }),
                partial: stage(v[4], true),
                emergency: stage(v[5], false),
                driver_override: true,
                tracks: 7,
                sensor_objects: 3,
                counters: Counters {
                    ego_invalid: 1,
                    driver_invalid: 2,
                    non_finite: 3,
                    out_of_range: 4,
                    stale: 5,
                    future: 6,
                    duplicate_id: 7,
                    dropped_at_capacity: 8,
                },
                faults: Faults {
                    ego: true,
                    sensor: false,
                    v2x: true,
                    driver: false,
                    actuator: true,
                    ego_speed: false,
                },
                raw_faults: Faults {
                    ego: false,
                    sensor: true,
                    v2x: false,
                    driver: true,
                    actuator: false,
                    ego_speed: true,
                },
                lamp_held: true,
            },
        }
    }

    /// Every `f32` of `out`, as bits, in field order.
    fn bits(out: &Outputs<f32>) -> [u32; 7] {
        let c = out
            .diagnostics
            .critical
            .map_or((0, 0), |c| (c.ttc.to_bits(), c.x_crash.to_bits()));
        [
            out.request.target_decel.to_bits(),
            out.request.jerk.to_bits(),
            c.0,
            c.1,
            out.diagnostics.partial.x_stop.to_bits(),
            out.diagnostics.emergency.x_stop.to_bits(),
            u32::from(out.diagnostics.critical.is_some()),
        ]
    }

    #[test]
    fn to_f32_of_f32_is_the_identity_bit_for_bit() {
        let nan = f32::from_bits(0x7fc0_1234);
        let out = busy_outputs([4.0, nan, -0.0, f32::INFINITY, 1.0e-40, f32::MAX, 0.1]);
        let got = out.to_f32();
        assert_eq!(bits(&got), bits(&out));
        assert_eq!(got.request.jerk.to_bits(), 0x7fc0_1234);
        // Everything else: `PartialEq` (the NaN aside, which it cannot see).
        let mut same = got;
        same.request.jerk = 0.0;
        let mut want = out;
        want.request.jerk = 0.0;
        assert_eq!(same, want);
        assert_eq!(bits(&outputs_f32_as_before(&out)), bits(&got));
        let none = Diagnostics {
            critical: None,
            ..out.diagnostics
        };
        assert_eq!(none.to_f32().critical, None);
    }

    #[cfg(feature = "fixed")]
    #[test]
    fn to_f32_of_fixed_is_the_conversion_the_sil_and_the_firmware_made() {
        use crate::scalar::Fixed;
        // Values that round in f32 (not exactly representable), negative ones, the extremes.
        let samples = [
            0.1_f32,
            -2.75,
            1.0e-6,
            3.0e4,
            -7.5e5,
            1.0 / 3.0,
            123.456,
            f32::MAX,
            f32::MIN,
        ];
        for (k, first) in samples.iter().enumerate() {
            let mut v = [Fixed::zero(); 7];
            for (i, x) in v.iter_mut().enumerate() {
                let f = samples
                    .get((k + i) % samples.len())
                    .copied()
                    .unwrap_or(*first);
                *x = Fixed::from_f32(f) / Fixed::from_f32(3.0);
            }
            let out = busy_outputs(v);
            let got = out.to_f32();
            let before = outputs_f32_as_before(&out);
            assert_eq!(bits(&got), bits(&before), "{v:?}");
            assert_eq!(got, before);
            for (g, x) in bits(&got).iter().zip(v.iter()).take(6) {
                assert_eq!(*g, x.to_f32().to_bits());
            }
        }
    }

    #[test]
    fn sources_bits_for_every_combination() {
        let bits = |v2x, sensor| Sources { v2x, sensor }.bits();
        assert_eq!(bits(false, false), 0);
        assert_eq!(bits(true, false), 1);
        assert_eq!(bits(false, true), 2);
        assert_eq!(bits(true, true), 3);
    }
}
