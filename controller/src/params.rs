//! Calibration parameters (the paper's Table IV), validated once at the boundary.

use crate::scalar::Real;
use core::fmt;
use serde::{Deserialize, Serialize};

/// Parameters of one braking stage.
///
/// ```
/// use controller::params::StageParams;
/// let p = StageParams::partial_brake(1.5);
/// assert_eq!((p.decel, p.jerk, p.ttc_threshold), (4.0, 45.0, 1.5));
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct StageParams {
    /// Whether the stage may trigger at all.
    pub enabled: bool,
    /// TTC threshold T̄ (s): the stage triggers only when `TTC ≤ T̄`.
    pub ttc_threshold: f32,
    /// Requested deceleration a (m/s², positive).
    pub decel: f32,
    /// Requested jerk j (m/s³, positive).
    pub jerk: f32,
    /// Brake application delay δ (s).
    pub application_delay: f32,
}

impl StageParams {
    /// Stage 1, the partial brake: 4 m/s², 45 m/s³, 0.12 s, with the given TTC threshold.
    pub const fn partial_brake(ttc_threshold: f32) -> Self {
        StageParams {
            enabled: true,
            ttc_threshold,
            decel: 4.0,
            jerk: 45.0,
            application_delay: 0.12,
        }
    }

    /// Stage 2, the AEB: 9 m/s², 45 m/s³, 0.12 s, TTC threshold 1.25 s.
    pub const fn emergency_brake() -> Self {
        StageParams {
            enabled: true,
            ttc_threshold: 1.25,
            decel: 9.0,
            jerk: 45.0,
            application_delay: 0.12,
        }
    }
}

/// Every calibration value of the controller.
///
/// ```
/// use controller::params::Params;
/// let p = Params::default();
/// assert_eq!(p.horizon, 5.0);
/// assert!(p.validate::<f32>().is_ok());
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[serde(default)]
pub struct Params {
    /// Stage 1: partial brake, fed by V2X and onboard sensors.
    pub partial: StageParams,
    /// Stage 2: AEB, fed by onboard sensors only.
    pub emergency: StageParams,
    /// Cycle time of the step (s). The decision anticipates one cycle of travel: sampled once a
    /// cycle, the distance condition would otherwise first hold up to a cycle too late.
    pub cycle_time: f32,
    /// Collision prediction horizon (s).
    pub horizon: f32,
    /// Tolerance of the inclusive `TTC ≤ T̄` comparison (s).
    pub ttc_tolerance: f32,
    /// Ego length (m), for its rectangle.
    pub ego_length: f32,
    /// Ego width (m).
    pub ego_width: f32,
    /// Objects older than this are stale and rejected (s).
    pub max_object_age: f32,
    /// Objects stamped later than `now` by more than this are rejected (s).
    pub max_future_skew: f32,
    /// V2X and sensor objects closer than this after age compensation may be one road user (m).
    pub association_gate_position: f32,
    /// … and only if their velocities differ by less than this (m/s).
    pub association_gate_velocity: f32,
    /// Accelerator pedal position (0…1) at or above which the driver overrides stage 1.
    pub override_accelerator: f32,
    /// Steering wheel rate magnitude (rad/s) at or above which the driver overrides stage 1.
    pub override_steering_rate: f32,
    /// A triggered stage releases after the threat has been absent this long (s).
    pub release_after_threat_absent: f32,
    /// Speed at or below which the ego is at standstill (m/s).
    pub standstill_speed: f32,
    /// A triggered stage holds this long after standstill, then releases (s).
    pub standstill_hold: f32,
    /// The improved mode's stop-aware prediction; off in the paper's configuration.
    pub stop_aware: StopAware,
    /// What the controller does when its inputs or its actuator fail ([`crate::fail_safe`]).
    pub fail_safe: FailSafe,
}

/// The fail-safe behaviour's parameters (see [`crate::fail_safe`] for the rules).
///
/// ```
/// use controller::params::FailSafe;
/// let f = FailSafe::default();
/// assert_eq!((f.lost_input_hold, f.actuator_response_time), (3.0, 0.5));
/// assert_eq!((f.fault_qualification_time, f.fault_dequalification_time), (0.1, 1.0));
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[serde(default)]
pub struct FailSafe {
    /// An AEB that is braking keeps braking for up to this long (s) while its sensor input
    /// or the ego state is lost, then releases after the release time: 3.0 s, a 9 m/s² stop
    /// from 80 km/h (2.5 s, the highest speed of Euro NCAP's AEB car-to-car tests) plus the
    /// 45 m/s³ ramp (0.2 s), rounded up.
    pub lost_input_hold: f32,
    /// The actuator counts as not answering once the ego has decelerated by less than
    /// [`FailSafe::actuator_min_share`] of the request for this long (s) while a stage
    /// brakes above standstill: 0.5 s, three times what the SIL's actuator needs to reach
    /// half the partial brake (0.12 s dead time + 2 m/s² at 45 m/s³ = 0.16 s) and above the
    /// 0.2–0.3 s a hydraulic brake takes to build pressure.
    pub actuator_response_time: f32,
    /// Share of the requested deceleration (0…1] below which the actuator is not answering:
    /// 0.25 (1 m/s² of the partial brake), far below what any working brake delivers.
    pub actuator_min_share: f32,
    /// A fault found by a cycle's checks is reported (`Faults`, `FaultState`, the lamp) once
    /// it has held for this long (s), in every cycle: 0.1 s, ten cycles. The time-based
    /// debouncing of AUTOSAR's Diagnostic Event Manager (SWS DEM, `DemDebounceTimeBase`,
    /// its `DemDebounceTimeFailedThreshold`). The behaviour does not wait for it (it acts on
    /// each cycle's checks), so it only delays the warning, by less than a tenth of a
    /// driver's ~1 s reaction time (assumption), inside any fault tolerant time interval
    /// (ISO 26262-1:2018, 3.61) the warning has to meet. A lost message reaches the
    /// controller after the adapter's three cycles; to be reported it must then stay away
    /// ten more, which frame loss alone does at 10 % loss with probability 10⁻¹² per cycle.
    /// 0 reports every cycle's checks as they are.
    pub fault_qualification_time: f32,
    /// A reported fault is cleared once the checks have passed for this long (s), in every
    /// cycle: 1.0 s, so the fault term of the warning lamp changes at most once a second
    /// (the issue's goal; AUTOSAR's `DemDebounceTimePassedThreshold`, slower than the failed
    /// one: quick to warn, slow to clear; the value is an assumption). Latched faults never
    /// clear.
    pub fault_dequalification_time: f32,
    /// The ego speed's plausibility check ([`crate::fail_safe`]) compares the speed's change
    /// since a reference cycle with the integral of the reported acceleration over the same
    /// time, the reference renewed every half window, kept at most this long (s): 0.5 s,
    /// the time budget for detecting a frozen speed (the issue's goal) against an
    /// acceleration bias that grows into the tolerance with the reference's age.
    pub speed_check_window: f32,
    /// The check's tolerance at a fresh reference (m/s): 0.4 m/s. Over CAN the speed and
    /// the acceleration are quantised at 0.01 m/s and 0.01 m/s² (`EgoMotion`); one cycle of
    /// lag between the two is at most 9 m/s² × 10 ms = 0.09 m/s; up to three stale
    /// `EgoMotion` frames (a lost or late frame before the adapter's timeout) integrate an
    /// AEB's 9 m/s² for 30 ms more, 0.27 m/s: 0.37 m/s together, rounded up.
    pub speed_check_speed_tolerance: f32,
    /// The tolerance's growth with the reference's age (m/s²): 0.5 m/s², the bias of an
    /// accelerometer on a 5 % grade (g · 0.05; assumption: urban roads and the paper's
    /// crossings, steeper grades need more) and sensor offsets.
    pub speed_check_accel_tolerance: f32,
}

impl Default for FailSafe {
    fn default() -> Self {
        FailSafe {
            lost_input_hold: 3.0,
            actuator_response_time: 0.5,
            actuator_min_share: 0.25,
            fault_qualification_time: 0.1,
            fault_dequalification_time: 1.0,
            speed_check_window: 0.5,
            speed_check_speed_tolerance: 0.4,
            speed_check_accel_tolerance: 0.5,
        }
    }
}

/// The improved mode: an object that is braking hard enough to stop outside the ego's
/// corridor is no threat, however its constant-velocity prediction looks. Its deceleration is
/// estimated along its own heading from consecutive reports of the same id (sensor reports
/// for the AEB, V2X reports for V2X-only tracks: V2X never reaches the AEB this way either).
/// Off in the paper's configuration, which predicts at constant velocity only.
///
/// ```
/// use controller::params::{Params, StopAware};
/// assert!(!Params::default().stop_aware.enabled);
/// let mut p = Params::default();
/// p.stop_aware = StopAware { enabled: true, ..StopAware::default() };
/// // Only a controller built with the `stop-aware` feature takes it.
/// assert_eq!(p.validate::<f32>().is_ok(), cfg!(feature = "stop-aware"));
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[serde(default)]
pub struct StopAware {
    /// Whether the mode is on.
    pub enabled: bool,
    /// Deceleration along its heading (m/s²) from which an object counts as stopping: 1 m/s²,
    /// above the speed noise of a tracked object and below the 2–5 m/s² of a yielding car.
    pub min_decel: f32,
    /// Margin beyond the ego's half width (m) that the stopped object must keep from the
    /// ego's path: 0 m, the ego's own corridor. The first choice, 0.3 m (a lateral clearance
    /// below which a passing driver would swerve), was dominated on the trade-off chart
    /// (`sil false-activations --trade`): 0 m keeps Table V and cuts the false activations
    /// under both V2X (mid 1.5 s, ideal: stage 1 212.7 → 201.4, AEB 21.1 → 14.8 per 1,000).
    pub corridor_margin: f32,
    /// Take a V2X object's deceleration from the longitudinal acceleration its message
    /// states (a CAM's, a CPM's) where it states one, and from consecutive reports only where
    /// it does not. Read for V2X-only tracks of stage 1: V2X can neither trigger nor suppress
    /// the AEB.
    pub reported_accel: bool,
    /// The same for sensor objects, from the tracker's acceleration estimate (both stages).
    /// Off by default: with the velocities a sensor reports every cycle the differences of
    /// consecutive reports are known a cycle after first sight, before a tracker's estimate
    /// has settled (measured in the SIL: the estimate's lag costs more false activations than
    /// it saves; `docs/results.md`).
    pub tracker_accel: bool,
    /// Orient a V2X object too slow to have a direction of travel by the heading its message
    /// reports (a CAM's `heading`), rather than by the ego's. Off by default: a standing car's
    /// CAM heading comes from its GNSS, and under `urban` it fired stage 1 more often than the
    /// ego's heading does (V2X clutter 530.3 against 522.9 per 1,000 at mid 1.5 s; measured).
    pub reported_heading: bool,
    /// How stage 1 takes a V2X object's position confidence (its 95 % ellipse): each half
    /// extent of the object's rectangle grows by this share of the ellipse's reach along it
    /// (negative: shrinks, down to [`StopAware::MIN_HALF_EXTENT`]). 0 takes the rectangle as
    /// reported, as the paper does; 1 covers every position the ellipse allows (earlier
    /// triggers, more false activations); −1 keeps only what is certain (fewer false
    /// activations from a GNSS error that puts a parked car in the lane, later triggers).
    pub confidence_scale: f32,
    /// A sensor object whose tracker states an existence probability below this is no threat
    /// yet, for either stage (0: every object counts, as in the paper's mode). Objects
    /// without a stated probability always count.
    pub min_existence: f32,
}

impl StopAware {
    /// The smallest half extent (m) a V2X rectangle shrinks to under a negative
    /// [`StopAware::confidence_scale`]: 5 cm, so the rectangle keeps an area.
    pub const MIN_HALF_EXTENT: f32 = 0.05;
}

impl Default for StopAware {
    fn default() -> Self {
        StopAware {
            enabled: false,
            min_decel: 1.0,
            corridor_margin: 0.0,
            reported_accel: true,
            tracker_accel: false,
            reported_heading: false,
            confidence_scale: 0.0,
            min_existence: 0.0,
        }
    }
}

impl Default for Params {
    fn default() -> Self {
        Params {
            partial: StageParams::partial_brake(1.5),
            emergency: StageParams::emergency_brake(),
            cycle_time: 0.01,
            horizon: 5.0,
            ttc_tolerance: 1.0e-6,
            ego_length: 4.6,
            ego_width: 1.8,
            max_object_age: 1.0,
            max_future_skew: 0.001,
            association_gate_position: 2.5,
            association_gate_velocity: 3.0,
            override_accelerator: 0.1,
            override_steering_rate: 3.5,
            release_after_threat_absent: 0.5,
            standstill_speed: 0.05,
            standstill_hold: 1.0,
            stop_aware: StopAware::default(),
            fail_safe: FailSafe::default(),
        }
    }
}

/// Which parameter failed validation.
///
/// ```
/// use controller::params::{ParamError, Params};
/// let mut p = Params::default();
/// p.horizon = -1.0;
/// assert_eq!(p.validate::<f32>().err(), Some(ParamError::Horizon));
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum ParamError {
    /// A stage's TTC threshold is outside (0, horizon].
    TtcThreshold,
    /// A deceleration is outside (0, 15] m/s².
    Decel,
    /// A jerk is outside (0, 500] m/s³.
    Jerk,
    /// An application delay is outside [0, 2] s.
    ApplicationDelay,
    /// The partial brake is not gentler than the AEB.
    StageOrder,
    /// Cycle time outside (0, 0.1] s.
    CycleTime,
    /// Horizon outside (0, 10] s.
    Horizon,
    /// TTC tolerance outside [0, 0.01] s.
    TtcTolerance,
    /// Ego dimensions outside (0, 20] m × (0, 5] m.
    EgoSize,
    /// Object age limit or future skew outside (0, 5] s.
    ObjectAge,
    /// Association gates outside (0, 100] m and (0, 100] m/s.
    AssociationGate,
    /// Override thresholds outside (0, 1] and (0, 50] rad/s.
    Override,
    /// Release and hold times outside [0, 10] s, standstill speed outside [0, 1] m/s.
    Hold,
    /// The stop-aware mode's deceleration outside (0, 15] m/s², margin outside [0, 5] m,
    /// confidence scale outside [−1, 1] or existence threshold outside [0, 1].
    StopAware,
    /// The stop-aware mode enabled in a build without it (the `stop-aware` feature).
    StopAwareNotBuilt,
    /// The fail-safe hold outside [0, 10] s, response time outside (0, 5] s or share
    /// outside (0, 1].
    FailSafe,
}

impl fmt::Display for ParamError {
    /// Names the parameter (as in [`Params`]) and the range it must lie in.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            ParamError::TtcThreshold => {
                "partial.ttc_threshold or emergency.ttc_threshold outside (0, horizon] s"
            }
            ParamError::Decel => "partial.decel or emergency.decel outside (0, 15] m/s²",
            ParamError::Jerk => "partial.jerk or emergency.jerk outside (0, 500] m/s³",
            ParamError::ApplicationDelay => {
                "partial.application_delay or emergency.application_delay outside [0, 2] s"
            }
            ParamError::StageOrder => {
                "partial.decel greater than emergency.decel: the partial brake must not be \
                 stronger than the AEB"
            }
            ParamError::CycleTime => "cycle_time outside (0, 0.1] s",
            ParamError::Horizon => "horizon outside (0, 10] s",
            ParamError::TtcTolerance => "ttc_tolerance outside [0, 0.01] s",
            ParamError::EgoSize => "ego_length outside (0, 20] m or ego_width outside (0, 5] m",
            ParamError::ObjectAge => "max_object_age or max_future_skew outside (0, 5] s",
            ParamError::AssociationGate => {
                "association_gate_position outside (0, 100] m or association_gate_velocity \
                 outside (0, 100] m/s"
            }
            ParamError::Override => {
                "override_accelerator outside (0, 1] or override_steering_rate outside \
                 (0, 50] rad/s"
            }
            ParamError::Hold => {
                "release_after_threat_absent or standstill_hold outside [0, 10] s, or \
                 standstill_speed outside [0, 1] m/s"
            }
            ParamError::StopAware => {
                "stop_aware.min_decel outside (0, 15] m/s², stop_aware.corridor_margin \
                 outside [0, 5] m, stop_aware.confidence_scale outside [-1, 1] or \
                 stop_aware.min_existence outside [0, 1]"
            }
            ParamError::StopAwareNotBuilt => {
                "stop_aware.enabled in a controller built without the stop-aware feature"
            }
            ParamError::FailSafe => {
                "fail_safe.lost_input_hold outside [0, 10] s, fail_safe.actuator_response_time \
                 outside (0, 5] s, fail_safe.actuator_min_share outside (0, 1], \
                 fail_safe.fault_qualification_time outside [0, 1] s, \
                 fail_safe.fault_dequalification_time outside [0, 10] s, \
                 fail_safe.speed_check_window outside (0, 2] s, \
                 fail_safe.speed_check_speed_tolerance outside (0, 5] m/s or \
                 fail_safe.speed_check_accel_tolerance outside [0, 5] m/s²"
            }
        })
    }
}

impl core::error::Error for ParamError {}

/// Parameters that passed [`Params::validate`], converted to the step's scalar.
///
/// Only [`Params::validate`] makes one, so a [`crate::Controller`] cannot hold unchecked values.
#[derive(Clone, Copy, Debug)]
pub struct ValidParams<S = f32> {
    pub(crate) raw: Params,
    pub(crate) partial: StageScalars<S>,
    pub(crate) emergency: StageScalars<S>,
    pub(crate) cycle_time: S,
    pub(crate) horizon: S,
    pub(crate) ttc_tolerance: S,
    pub(crate) ego_half_length: S,
    pub(crate) ego_half_width: S,
    pub(crate) gate_position_sq: S,
    pub(crate) gate_velocity_sq: S,
}

/// One stage's parameters in the step's scalar.
#[derive(Clone, Copy, Debug)]
pub(crate) struct StageScalars<S> {
    /// The bits of the `f32` deceleration, jerk and application delay these are made from:
    /// stages with equal ones have the same stopping distance from any speed.
    pub(crate) motion_bits: [u32; 3],
    pub(crate) enabled: bool,
    pub(crate) ttc_threshold: S,
    pub(crate) decel: S,
    pub(crate) jerk: S,
    pub(crate) application_delay: S,
}

impl<S: Real> ValidParams<S> {
    /// The parameters as given.
    ///
    /// ```
    /// use controller::params::Params;
    /// let v = Params::default().validate::<f32>().unwrap();
    /// assert_eq!(v.params().cycle_time, 0.01);
    /// ```
    pub fn params(&self) -> &Params {
        &self.raw
    }
}

fn within(v: f32, lo_excl: f32, hi_incl: f32) -> bool {
    v.is_finite() && v > lo_excl && v <= hi_incl
}

fn within_incl(v: f32, lo: f32, hi: f32) -> bool {
    v.is_finite() && v >= lo && v <= hi
}

impl StageParams {
    fn check(&self, horizon: f32) -> Result<(), ParamError> {
        let checks = [
            (
                within(self.ttc_threshold, 0.0, horizon),
                ParamError::TtcThreshold,
            ),
            (within(self.decel, 0.0, 15.0), ParamError::Decel),
            (within(self.jerk, 0.0, 500.0), ParamError::Jerk),
            (
                within_incl(self.application_delay, 0.0, 2.0),
                ParamError::ApplicationDelay,
            ),
        ];
        first_failure(&checks)
    }

    fn scalars<S: Real>(&self) -> StageScalars<S> {
        StageScalars {
            motion_bits: [self.decel, self.jerk, self.application_delay].map(f32::to_bits),
            enabled: self.enabled,
            ttc_threshold: S::from_f32(self.ttc_threshold),
            decel: S::from_f32(self.decel),
            jerk: S::from_f32(self.jerk),
            application_delay: S::from_f32(self.application_delay),
        }
    }
}

fn first_failure(checks: &[(bool, ParamError)]) -> Result<(), ParamError> {
    match checks.iter().find(|(ok, _)| !ok) {
        Some((_, e)) => Err(*e),
        None => Ok(()),
    }
}

impl Params {
    /// Checks every value once, so nothing later has to.
    pub fn validate<S: Real>(&self) -> Result<ValidParams<S>, ParamError> {
        first_failure(&[
            (within(self.horizon, 0.0, 10.0), ParamError::Horizon),
            (within(self.cycle_time, 0.0, 0.1), ParamError::CycleTime),
            (
                within_incl(self.ttc_tolerance, 0.0, 0.01),
                ParamError::TtcTolerance,
            ),
        ])?;
        self.partial.check(self.horizon)?;
        self.emergency.check(self.horizon)?;
        first_failure(&[
            (
                self.partial.decel <= self.emergency.decel,
                ParamError::StageOrder,
            ),
            (
                within(self.ego_length, 0.0, 20.0) && within(self.ego_width, 0.0, 5.0),
                ParamError::EgoSize,
            ),
            (
                within(self.max_object_age, 0.0, 5.0) && within(self.max_future_skew, 0.0, 5.0),
                ParamError::ObjectAge,
            ),
            (
                within(self.association_gate_position, 0.0, 100.0)
                    && within(self.association_gate_velocity, 0.0, 100.0),
                ParamError::AssociationGate,
            ),
            (
                within(self.override_accelerator, 0.0, 1.0)
                    && within(self.override_steering_rate, 0.0, 50.0),
                ParamError::Override,
            ),
            (
                within_incl(self.release_after_threat_absent, 0.0, 10.0)
                    && within_incl(self.standstill_hold, 0.0, 10.0)
                    && within_incl(self.standstill_speed, 0.0, 1.0),
                ParamError::Hold,
            ),
            (
                within(self.stop_aware.min_decel, 0.0, 15.0)
                    && within_incl(self.stop_aware.corridor_margin, 0.0, 5.0)
                    && within_incl(self.stop_aware.confidence_scale, -1.0, 1.0)
                    && within_incl(self.stop_aware.min_existence, 0.0, 1.0),
                ParamError::StopAware,
            ),
            (
                !self.stop_aware.enabled || cfg!(feature = "stop-aware"),
                ParamError::StopAwareNotBuilt,
            ),
            (
                within_incl(self.fail_safe.lost_input_hold, 0.0, 10.0)
                    && within(self.fail_safe.actuator_response_time, 0.0, 5.0)
                    && within(self.fail_safe.actuator_min_share, 0.0, 1.0)
                    && within_incl(self.fail_safe.fault_qualification_time, 0.0, 1.0)
                    && within_incl(self.fail_safe.fault_dequalification_time, 0.0, 10.0)
                    && within(self.fail_safe.speed_check_window, 0.0, 2.0)
                    && within(self.fail_safe.speed_check_speed_tolerance, 0.0, 5.0)
                    && within_incl(self.fail_safe.speed_check_accel_tolerance, 0.0, 5.0),
                ParamError::FailSafe,
            ),
        ])?;
        let gp = S::from_f32(self.association_gate_position);
        let gv = S::from_f32(self.association_gate_velocity);
        Ok(ValidParams {
            raw: *self,
            partial: self.partial.scalars(),
            emergency: self.emergency.scalars(),
            cycle_time: S::from_f32(self.cycle_time),
            horizon: S::from_f32(self.horizon),
            ttc_tolerance: S::from_f32(self.ttc_tolerance),
            ego_half_length: S::from_f32(self.ego_length * 0.5),
            ego_half_width: S::from_f32(self.ego_width * 0.5),
            gate_position_sq: gp * gp,
            gate_velocity_sq: gv * gv,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_papers_table_iv() {
        let p = Params::default();
        assert_eq!(p.partial.decel, 4.0);
        assert_eq!(p.emergency.decel, 9.0);
        assert_eq!(p.partial.jerk, 45.0);
        assert_eq!(p.emergency.ttc_threshold, 1.25);
        assert_eq!(p.emergency.application_delay, 0.12);
    }

    #[test]
    fn each_bad_value_names_its_parameter() {
        type Mutation = fn(&mut Params);
        let cases: [(Mutation, ParamError); 8] = [
            (
                |p| p.partial.ttc_threshold = f32::NAN,
                ParamError::TtcThreshold,
            ),
            (
                |p| p.emergency.ttc_threshold = 6.0,
                ParamError::TtcThreshold,
            ),
            (|p| p.partial.decel = 0.0, ParamError::Decel),
            (|p| p.emergency.jerk = f32::INFINITY, ParamError::Jerk),
            (|p| p.partial.decel = 10.0, ParamError::StageOrder),
            (|p| p.cycle_time = 0.0, ParamError::CycleTime),
            (|p| p.ego_width = -1.0, ParamError::EgoSize),
            (|p| p.standstill_hold = 11.0, ParamError::Hold),
        ];
        for (mutate, expected) in cases {
            let mut p = Params::default();
            mutate(&mut p);
            assert_eq!(p.validate::<f32>().err(), Some(expected));
        }
    }

    #[test]
    fn every_error_message_names_its_parameter_and_range() {
        let cases = [
            (
                ParamError::TtcThreshold,
                "partial.ttc_threshold or emergency.ttc_threshold outside (0, horizon] s",
            ),
            (
                ParamError::Decel,
                "partial.decel or emergency.decel outside (0, 15] m/s²",
            ),
            (
                ParamError::Jerk,
                "partial.jerk or emergency.jerk outside (0, 500] m/s³",
            ),
            (
                ParamError::ApplicationDelay,
                "partial.application_delay or emergency.application_delay outside [0, 2] s",
            ),
            (
                ParamError::StageOrder,
                "partial.decel greater than emergency.decel: the partial brake must not be \
                 stronger than the AEB",
            ),
            (ParamError::CycleTime, "cycle_time outside (0, 0.1] s"),
            (ParamError::Horizon, "horizon outside (0, 10] s"),
            (
                ParamError::TtcTolerance,
                "ttc_tolerance outside [0, 0.01] s",
            ),
            (
                ParamError::EgoSize,
                "ego_length outside (0, 20] m or ego_width outside (0, 5] m",
            ),
            (
                ParamError::ObjectAge,
                "max_object_age or max_future_skew outside (0, 5] s",
            ),
            (
                ParamError::AssociationGate,
                "association_gate_position outside (0, 100] m or association_gate_velocity \
                 outside (0, 100] m/s",
            ),
            (
                ParamError::Override,
                "override_accelerator outside (0, 1] or override_steering_rate outside \
                 (0, 50] rad/s",
            ),
            (
                ParamError::Hold,
                "release_after_threat_absent or standstill_hold outside [0, 10] s, or \
                 standstill_speed outside [0, 1] m/s",
            ),
        ];
        for (e, message) in cases {
            assert_eq!(e.to_string(), message);
            let as_error: &dyn core::error::Error = &e;
            assert!(as_error.source().is_none());
        }
    }

    #[test]
    fn params_returns_the_validated_values() {
        let p = Params {
            horizon: 4.0,
            cycle_time: 0.02,
            ego_length: 5.0,
            ..Params::default()
        };
        let v = p.validate::<f32>().unwrap();
        assert_eq!(*v.params(), p);
        assert_ne!(*v.params(), Params::default());
    }

    #[test]
    fn each_side_of_every_combined_check_is_required() {
        type Mutation = fn(&mut Params);
        let cases: [(Mutation, ParamError); 20] = [
            (|p| p.fail_safe.lost_input_hold = 10.5, ParamError::FailSafe),
            (
                |p| p.fail_safe.fault_qualification_time = 1.5,
                ParamError::FailSafe,
            ),
            (
                |p| p.fail_safe.fault_dequalification_time = -0.1,
                ParamError::FailSafe,
            ),
            (
                |p| p.fail_safe.speed_check_window = 0.0,
                ParamError::FailSafe,
            ),
            (
                |p| p.fail_safe.speed_check_speed_tolerance = f32::NAN,
                ParamError::FailSafe,
            ),
            (
                |p| p.fail_safe.speed_check_accel_tolerance = 5.5,
                ParamError::FailSafe,
            ),
            (
                |p| p.fail_safe.actuator_response_time = 0.0,
                ParamError::FailSafe,
            ),
            (
                |p| p.fail_safe.actuator_min_share = 1.5,
                ParamError::FailSafe,
            ),
            (|p| p.ego_length = 20.5, ParamError::EgoSize),
            (|p| p.ego_width = 5.5, ParamError::EgoSize),
            (|p| p.max_object_age = 0.0, ParamError::ObjectAge),
            (|p| p.max_future_skew = 5.5, ParamError::ObjectAge),
            (
                |p| p.association_gate_position = 0.0,
                ParamError::AssociationGate,
            ),
            (
                |p| p.association_gate_velocity = 100.5,
                ParamError::AssociationGate,
            ),
            (|p| p.override_accelerator = 1.5, ParamError::Override),
            (|p| p.override_steering_rate = 0.0, ParamError::Override),
            (|p| p.release_after_threat_absent = -0.5, ParamError::Hold),
            (|p| p.standstill_hold = f32::NAN, ParamError::Hold),
            (|p| p.standstill_speed = 1.5, ParamError::Hold),
            (
                |p| p.partial.application_delay = 2.5,
                ParamError::ApplicationDelay,
            ),
        ];
        for (mutate, expected) in cases {
            let mut p = Params::default();
            mutate(&mut p);
            assert_eq!(p.validate::<f32>().err(), Some(expected));
        }
    }

    #[test]
    fn range_limits_are_inclusive_where_documented() {
        type Mutation = fn(&mut Params);
        let at_limits: [Mutation; 11] = [
            |p| p.fail_safe.lost_input_hold = 0.0,
            |p| p.fail_safe.fault_qualification_time = 0.0,
            |p| p.fail_safe.fault_dequalification_time = 10.0,
            |p| p.fail_safe.speed_check_accel_tolerance = 0.0,
            |p| p.fail_safe.actuator_min_share = 1.0,
            |p| p.ego_length = 20.0,
            |p| p.ego_width = 5.0,
            |p| p.max_object_age = 5.0,
            |p| p.association_gate_velocity = 100.0,
            |p| p.override_accelerator = 1.0,
            |p| p.standstill_speed = 0.0,
        ];
        for mutate in at_limits {
            let mut p = Params::default();
            mutate(&mut p);
            assert!(p.validate::<f32>().is_ok(), "{p:?}");
        }
    }

    #[test]
    fn derived_scalars_are_halves_and_squares() {
        let p = Params {
            ego_length: 4.0,
            ego_width: 2.0,
            association_gate_position: 3.0,
            association_gate_velocity: 4.0,
            ..Params::default()
        };
        let v = p.validate::<f32>().unwrap();
        assert_eq!(v.ego_half_length, 2.0);
        assert_eq!(v.ego_half_width, 1.0);
        assert_eq!(v.gate_position_sq, 9.0);
        assert_eq!(v.gate_velocity_sq, 16.0);
    }

    #[test]
    fn params_round_trip_through_serde() {
        let p = Params::default();
        let json = serde_json::to_string(&p).unwrap();
        let back: Params = serde_json::from_str(&json).unwrap();
        assert_eq!(back, p);
        // Missing keys take their defaults.
        let partial: Params = serde_json::from_str(r#"{"horizon": 4.0}"#).unwrap();
        assert_eq!(partial.horizon, 4.0);
        assert_eq!(partial.cycle_time, 0.01);
    }
}
