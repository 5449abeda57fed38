//! V2X-enhanced 2-stage brake controller.
//!
//! One [`Controller::step`] per 10 ms cycle runs the blocks of the paper's flow diagram, each
//! a module: [`scene`] understanding, collision [`prediction`], braking [`decision`],
//! [`driver_override`] and the intervention [`manager`]. Stage 1 (partial brake, 4 m/s²) may
//! use V2X and onboard sensor objects; stage 2 (AEB, 9 m/s²) takes only
//! [`scene::SensorConfirmed`] objects, which no V2X data can become.
//!
//! `no_std`, no heap, no `unsafe`, no panics; every list is bounded by a named capacity and the
//! math is generic over [`scalar::Real`] (`f32`, or fixed point with the `fixed` feature).
//!
//! ```
//! use controller::{Controller, geometry::Vec2, io::*, params::Params, time::Instant};
//!
//! let mut ctl = Controller::new(Params::default().validate().unwrap());
//! let mut inputs = Inputs::default();
//! inputs.ego = EgoState { heading: Vec2::new(0.0, 1.0), speed: 10.0, ..EgoState::default() };
//! // A car crossing 12 m ahead, known only over V2X.
//! inputs.v2x.push(V2xObject {
//!     id: 1, timestamp: Instant::from_millis(0),
//!     position: Vec2::new(9.0, 12.0), velocity: Vec2::new(-8.0, 0.0),
//!     length: 4.6, width: 1.8, class: ObjectClass::Car,
//!     motion: Default::default(), confidence: Default::default(), origin: Default::default(), }).unwrap();
//! let out = ctl.step(Instant::from_millis(0), &inputs);
//! assert_eq!(out.request.level, BrakeLevel::Partial);
//! assert!(!out.diagnostics.emergency.threat, "the AEB never sees V2X objects");
//! ```
#![cfg_attr(not(test), no_std)]
#![forbid(unsafe_code)]
#![deny(missing_docs)]
#![cfg_attr(
    not(test),
    deny(
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::panic,
        clippy::indexing_slicing
    )
)]

pub mod decision;
pub mod driver_override;
pub mod fail_safe;
pub mod geometry;
pub mod io;
pub mod manager;
pub mod params;
pub mod perception;
pub mod prediction;
pub mod range;
pub mod scalar;
pub mod scene;
mod stopping;
pub mod time;

#[cfg(test)]
mod step_tests;

use fail_safe::{ActuatorMonitor, LossHold, Qualifier, Response, SpeedCheck, SpeedTolerance};
use geometry::Vec2;
use io::{
    BrakeRequest, CheckedInputs, Counters, CriticalObject, Diagnostics, EgoState, Faults, Inputs,
    NonFinite, Outputs, Sources, StageDiagnostics,
};
use manager::{HoldRules, Phase, StageInput};
use params::ValidParams;
use scalar::Real;
use time::Instant;

/// Capacity of the V2X object list of one cycle.
pub const MAX_V2X_OBJECTS: usize = 8;
/// Capacity of the onboard sensor object list of one cycle; the AEB sees all of them.
pub const MAX_SENSOR_OBJECTS: usize = 8;
/// Capacity of stage 1's fused track list; beyond it the farthest objects are dropped.
pub const MAX_TRACKS: usize = 8;

// Diagnostics report list lengths as u8, and capacity must not drop sensor objects on their own.
const _: () = assert!(MAX_TRACKS <= u8::MAX as usize && MAX_SENSOR_OBJECTS <= u8::MAX as usize);
const _: () = assert!(MAX_TRACKS >= MAX_SENSOR_OBJECTS);

/// Largest plausible ego speed (m/s).
const MAX_EGO_SPEED: f32 = 100.0;
/// Largest plausible |longitudinal acceleration| (m/s²), |yaw rate| (rad/s), |steering| (rad).
const MAX_EGO_ACCEL: f32 = 30.0;
const MAX_YAW_RATE: f32 = 5.0;
const MAX_STEERING: f32 = 1.5;
/// Accepted band of the heading vector's length before normalisation.
const HEADING_NORM_BAND: (f32, f32) = (0.9, 1.1);

/// The 2-stage brake controller: its parameters and the state carried between cycles.
///
/// ```
/// use controller::{Controller, io::{BrakeLevel, Inputs}, params::Params, time::Instant};
/// let mut ctl = Controller::new(Params::default().validate().unwrap());
/// let out = ctl.step(Instant::from_millis(10), &Inputs::default());
/// assert_eq!(out.request.level, BrakeLevel::None);
/// ```
#[derive(Clone, Debug)]
pub struct Controller<S: Real = f32> {
    params: ValidParams<S>,
    rules: HoldRules,
    partial: Phase,
    emergency: Phase,
    counters: Counters,
    /// The stop-aware mode's last sensor reports (empty with the mode off).
    sensor_seen: stopping::History<S, { stopping::SENSOR_HISTORY }>,
    /// Its last V2X reports of V2X-only tracks (empty with the mode off).
    v2x_seen: stopping::History<S, { stopping::V2X_HISTORY }>,
    /// The fail-safe rules' times (µs): the AEB's hold through a loss, the actuator's response.
    lost_hold_us: i64,
    actuator_response_us: i64,
    /// How long the braking AEB has been blind; how long braking stage 1 has had no ego state.
    loss: LossHold,
    partial_loss: LossHold,
    /// Whether the actuator answers.
    actuator: ActuatorMonitor,
    /// Whether the ego speed agrees with the ego's acceleration, and its tolerance.
    speed_check: SpeedCheck<S>,
    speed_tolerance: SpeedTolerance<S>,
    /// What the faults' reports are, and their qualification and dequalification times (µs).
    qualifier: Qualifier,
    qualify_us: i64,
    dequalify_us: i64,
    /// When the warning lamp's terms were last on, while its hold lasts.
    lamp_on_at: Option<Instant>,
}

impl<S: Real> Controller<S> {
    /// A controller in its initial state (no stage braking).
    pub fn new(params: ValidParams<S>) -> Self {
        let to_us = |s: f32| (s as f64 * 1.0e6) as i64;
        let fs = params.raw.fail_safe;
        let rules = HoldRules {
            release_us: to_us(params.raw.release_after_threat_absent),
            standstill_hold_us: to_us(params.raw.standstill_hold),
        };
        Controller {
            params,
            rules,
            partial: Phase::Idle,
            emergency: Phase::Idle,
            sensor_seen: stopping::History::new(),
            v2x_seen: stopping::History::new(),
            counters: Counters::default(),
            lost_hold_us: to_us(params.raw.fail_safe.lost_input_hold),
            actuator_response_us: to_us(params.raw.fail_safe.actuator_response_time),
            loss: LossHold::default(),
            partial_loss: LossHold::default(),
            actuator: ActuatorMonitor::default(),
            speed_check: SpeedCheck::default(),
            speed_tolerance: SpeedTolerance {
                window_us: to_us(fs.speed_check_window),
                speed: S::from_f32(fs.speed_check_speed_tolerance),
                accel: S::from_f32(fs.speed_check_accel_tolerance),
            },
            qualifier: Qualifier::default(),
            qualify_us: to_us(fs.fault_qualification_time),
            dequalify_us: to_us(fs.fault_dequalification_time),
            lamp_on_at: None,
        }
    }

    /// The parameters in force.
    ///
    /// ```
    /// use controller::{Controller, params::Params};
    /// let ctl: Controller = Controller::new(Params::default().validate().unwrap());
    /// assert_eq!(ctl.params().params().horizon, 5.0);
    /// ```
    pub fn params(&self) -> &ValidParams<S> {
        &self.params
    }

    /// Back to the initial state, counters cleared.
    ///
    /// ```
    /// use controller::{Controller, params::Params};
    /// let mut ctl: Controller = Controller::new(Params::default().validate().unwrap());
    /// ctl.reset();
    /// assert_eq!(ctl.phases().0, controller::manager::Phase::Idle);
    /// ```
    pub fn reset(&mut self) {
        self.partial = Phase::Idle;
        self.emergency = Phase::Idle;
        self.counters = Counters::default();
        self.loss = LossHold::default();
        self.partial_loss = LossHold::default();
        self.actuator = ActuatorMonitor::default();
        self.speed_check = SpeedCheck::default();
        self.qualifier = Qualifier::default();
        self.lamp_on_at = None;
    }

    /// The phases of stage 1 and stage 2.
    ///
    /// ```
    /// use controller::{Controller, manager::Phase, params::Params};
    /// let ctl: Controller = Controller::new(Params::default().validate().unwrap());
    /// assert_eq!(ctl.phases(), (Phase::Idle, Phase::Idle));
    /// ```
    pub fn phases(&self) -> (Phase, Phase) {
        (self.partial, self.emergency)
    }

    /// Whether the controller's own state lets a cycle idle ([`Controller::would_idle`] less
    /// what it reads of the inputs, for inputs without a timeout): both stages idle, the
    /// ego speed check resting, and no fault being qualified or cleared.
    ///
    /// ```
    /// use controller::{Controller, params::Params};
    /// let ctl: Controller = Controller::new(Params::default().validate().unwrap());
    /// assert!(ctl.rests());
    /// ```
    pub fn rests(&self) -> bool {
        self.partial == Phase::Idle
            && self.emergency == Phase::Idle
            && self.lamp_on_at.is_none()
            && self.speed_check.rests()
            && self
                .qualifier
                .settled(&self.resting_faults(&io::Timeouts::default()))
    }

    /// The faults a cycle with a usable ego state and driver inputs and these timeouts
    /// finds: its timeouts and the latched faults.
    fn resting_faults(&self, timeouts: &io::Timeouts) -> Faults {
        Faults {
            ego: false,
            sensor: timeouts.sensor,
            v2x: timeouts.v2x,
            driver: false,
            actuator: self.actuator.failed,
            ego_speed: self.speed_check.failed,
        }
    }

    /// Whether a step on `inputs` is known to change nothing: both stages idle, no object in
    /// either list, a usable ego state and plausible driver inputs, the ego speed check
    /// resting and no fault being qualified or cleared.
    ///
    /// Such a step triggers neither stage, requests [`Controller::idle_request`] and leaves the
    /// controller exactly as it was (phases and counters; only its diagnostics would describe
    /// the empty scene), so a simulation may skip it and stay bit-identical to stepping. It
    /// costs the ego and driver checks, none of the scene or prediction work.
    ///
    /// ```
    /// use controller::{Controller, geometry::Vec2, io::*, params::Params, time::Instant};
    /// let mut ctl: Controller = Controller::new(Params::default().validate().unwrap());
    /// let mut inputs = Inputs::default();
    /// inputs.ego = EgoState { heading: Vec2::new(0.0, 1.0), speed: 10.0, ..EgoState::default() };
    /// assert!(ctl.would_idle(&inputs));
    /// assert_eq!(ctl.step(Instant::from_millis(0), &inputs).request, ctl.idle_request());
    /// inputs.ego.speed = -1.0; // unusable: the step would count it
    /// assert!(!ctl.would_idle(&inputs));
    /// ```
    pub fn would_idle(&self, inputs: &Inputs<S>) -> bool {
        self.partial == Phase::Idle
            && self.emergency == Phase::Idle
            && self.sensor_seen.is_empty()
            && self.v2x_seen.is_empty()
            && inputs.v2x.is_empty()
            && inputs.sensor.is_empty()
            && driver_override::is_plausible(&inputs.driver)
            && valid_ego(&inputs.ego).is_some()
            && self.lamp_on_at.is_none()
            && self.speed_check.rests()
            && self
                .qualifier
                .settled(&self.resting_faults(&inputs.timeouts))
    }

    /// [`Controller::would_idle`] for inputs that enter through [`Controller::step_checked`]:
    /// also `false` when the ego state or the driver inputs were non-finite before the
    /// conversion (the step would count them).
    pub fn would_idle_checked(&self, inputs: &CheckedInputs<S>) -> bool {
        let nf = inputs.non_finite();
        !nf.ego && !nf.driver && self.would_idle(inputs.inputs())
    }

    /// [`Controller::would_idle`] for `f32` (wire) inputs that enter through
    /// [`Controller::step_f32`].
    ///
    /// ```
    /// use controller::{Controller, geometry::Vec2, io::*, params::Params};
    /// let ctl: Controller = Controller::new(Params::default().validate().unwrap());
    /// let mut wire = Inputs::default();
    /// wire.ego = EgoState { heading: Vec2::new(0.0, 1.0), speed: 10.0, ..EgoState::default() };
    /// assert!(ctl.would_idle_f32(&wire));
    /// wire.driver.accelerator = f32::NAN;
    /// assert!(!ctl.would_idle_f32(&wire));
    /// ```
    pub fn would_idle_f32(&self, inputs: &Inputs<f32>) -> bool {
        self.would_idle_checked(&CheckedInputs::from_f32(inputs))
    }

    /// The request of a cycle in which both stages are idle: no brake.
    ///
    /// ```
    /// use controller::{Controller, io::BrakeLevel, params::Params};
    /// let ctl: Controller = Controller::new(Params::default().validate().unwrap());
    /// assert_eq!(ctl.idle_request().level, BrakeLevel::None);
    /// ```
    pub fn idle_request(&self) -> BrakeRequest<S> {
        manager::arbitrate(Phase::Idle, Phase::Idle, &self.params)
    }

    /// One 10 ms cycle at time `now`.
    ///
    /// Inputs are checked with [`Real::is_finite`], which is always `true` for fixed point: a
    /// NaN converted to fixed point is a zero here. Inputs that come as `f32` data should
    /// enter through [`Controller::step_f32`] or [`Controller::step_checked`] instead.
    pub fn step(&mut self, now: Instant, inputs: &Inputs<S>) -> Outputs<S> {
        self.run(now, inputs, &NonFinite::default())
    }

    /// One cycle on inputs converted from `f32`: those that were NaN or infinite before the
    /// conversion are rejected and counted exactly as [`Controller::step`] rejects and counts
    /// non-finite `f32` inputs, whatever the scalar.
    ///
    /// ```
    /// use controller::{Controller, io::{CheckedInputs, Inputs}, params::Params, time::Instant};
    /// let mut ctl: Controller = Controller::new(Params::default().validate().unwrap());
    /// let mut wire = Inputs::default();
    /// wire.ego.speed = f32::NAN;
    /// let out = ctl.step_checked(Instant::from_millis(0), &CheckedInputs::from_f32(&wire));
    /// assert_eq!(out.diagnostics.counters.ego_invalid, 1);
    /// ```
    pub fn step_checked(&mut self, now: Instant, inputs: &CheckedInputs<S>) -> Outputs<S> {
        self.run(now, inputs.inputs(), inputs.non_finite())
    }

    /// One cycle on `f32` (wire) inputs, converted to the scalar at this boundary: the same
    /// as [`Controller::step_checked`] on [`CheckedInputs::from_f32`]. For `f32` it gives
    /// what [`Controller::step`] gives.
    pub fn step_f32(&mut self, now: Instant, inputs: &Inputs<f32>) -> Outputs<S> {
        self.step_checked(now, &CheckedInputs::from_f32(inputs))
    }

    /// The step, with `non_finite` marking inputs already known to be unusable: what the
    /// inputs show ([`perception::find`]), then this controller's decision on it.
    fn run(&mut self, now: Instant, inputs: &Inputs<S>, non_finite: &NonFinite) -> Outputs<S> {
        // The stop-aware mode's histories are read and updated by the perception; without
        // the mode they stay empty and are not passed.
        let histories = (stopping::BUILT && self.params.raw.stop_aware.enabled).then_some(
            perception::Histories {
                sensor: &mut self.sensor_seen,
                v2x: &mut self.v2x_seen,
            },
        );
        let mut found = perception::Found::nothing();
        perception::find(&mut found, &self.params, now, inputs, non_finite, histories);
        self.finish(now, inputs, &found)
    }

    /// The part of the step that is this controller's own: counting, the driver override,
    /// both stages' decisions on the predictions `found`, the fail-safe rules, the manager and
    /// the actuator monitor.
    fn finish(
        &mut self,
        now: Instant,
        inputs: &Inputs<S>,
        found: &perception::Found<S>,
    ) -> Outputs<S> {
        let p = &self.params;
        // The ego speed's plausibility, while the speed is used for a decision (an object
        // in either list, or a stage braking).
        let deciding = self.partial != Phase::Idle
            || self.emergency != Phase::Idle
            || !inputs.v2x.is_empty()
            || !inputs.sensor.is_empty();
        if deciding {
            let sample = found.ego.map(|e| (e.speed, e.accel));
            self.speed_check.observe(sample, now, &self.speed_tolerance);
        } else {
            self.speed_check.rest();
        }
        // A latched implausible speed is reported, not acted on (`fail_safe`).
        let ego = found.ego;
        if ego.is_none() {
            self.counters.ego_invalid = self.counters.ego_invalid.saturating_add(1);
        }
        let driver_usable = found.driver_usable;
        if !driver_usable {
            self.counters.driver_invalid = self.counters.driver_invalid.saturating_add(1);
        }
        // The scene's rejections: one saturating sum per counter is the sum of its steps.
        self.counters.add_saturating(&found.counters);
        // Finite, plausible and beyond a threshold: `driver_override::overrides` on finite
        // inputs.
        let overridden = driver_usable && driver_override::exceeds(&inputs.driver, &p.raw);

        let mut diagnostics = Diagnostics {
            driver_override: overridden,
            ..Diagnostics::default()
        };
        let mut partial = StageInput {
            triggered: false,
            threat: false,
            overridden,
        };
        let mut emergency = StageInput {
            triggered: false,
            threat: false,
            overridden: false,
        };
        let mut standstill = false;

        if let Some(ego) = ego {
            standstill = ego.speed <= S::from_f32(p.raw.standstill_speed);
            let ttcs = found.tracks.iter().map(|t| t.ttc);
            let x1 = found.stop_of(ego.speed, &p.partial);
            let e1 = decision::partial_brake_stopping(ego.speed, x1, ttcs, p);
            let x2 = found.stop_of(ego.speed, &p.emergency);
            let e2 = decision::emergency_brake_stopping(ego.speed, x2, &found.sensor, p);
            partial.triggered = e1.triggered;
            partial.threat = e1.threat;
            emergency.triggered = e2.triggered;
            emergency.threat = e2.threat;
            diagnostics.partial = stage_diagnostics(&e1);
            diagnostics.emergency = stage_diagnostics(&e2);
            diagnostics.critical = critical_object(found, &e1, &e2, ego.speed);
            diagnostics.tracks = found.tracks.len() as u8;
            diagnostics.sensor_objects = found.sensor.len() as u8;
        }

        // Fail-safe: a braking stage does not release because its inputs vanished — the AEB
        // through a lost sensor list or ego state, stage 1 through a lost ego state only.
        let blind = ego.is_none() || inputs.timeouts.sensor;
        let braking = self.emergency.is_braking();
        if self.loss.holds(braking, blind, now, self.lost_hold_us) {
            emergency.threat = true;
        }
        let braking = self.partial.is_braking();
        if self
            .partial_loss
            .holds(braking, ego.is_none(), now, self.lost_hold_us)
        {
            partial.threat = true;
        }

        self.partial = manager::advance(self.partial, partial, standstill, now, &self.rules);
        self.emergency = manager::advance(self.emergency, emergency, standstill, now, &self.rules);
        // Idle cycles must leave the state as it is (`would_idle`).
        if !self.emergency.is_braking() {
            self.loss = LossHold::default();
        }
        if !self.partial.is_braking() {
            self.partial_loss = LossHold::default();
        }
        let request = manager::arbitrate(self.partial, self.emergency, p);
        let moving_brake = |ph: Phase| matches!(ph, Phase::Braking { .. });
        self.actuator.observe(
            Response {
                braking: moving_brake(self.partial) || moving_brake(self.emergency),
                target_decel: request.target_decel,
                ego: ego.map(|e| (e.speed, e.accel)),
            },
            S::from_f32(p.raw.standstill_speed),
            S::from_f32(p.raw.fail_safe.actuator_min_share),
            self.actuator_response_us,
            now,
        );
        diagnostics.partial.active = self.partial.is_braking();
        diagnostics.emergency.active = self.emergency.is_braking();
        diagnostics.counters = self.counters;
        diagnostics.raw_faults = Faults {
            ego: found.ego.is_none(),
            sensor: inputs.timeouts.sensor,
            v2x: inputs.timeouts.v2x,
            driver: !driver_usable,
            actuator: self.actuator.failed,
            ego_speed: self.speed_check.failed,
        };
        diagnostics.faults = self.qualifier.qualify(
            &diagnostics.raw_faults,
            now,
            self.qualify_us,
            self.dequalify_us,
        );
        let mut out = Outputs {
            request,
            diagnostics,
        };
        // The lamp's hold: on at once, off once no term has been on for the
        // dequalification time.
        if out.lamp_terms() {
            self.lamp_on_at = Some(now);
        } else if self
            .lamp_on_at
            .is_some_and(|t| now.micros().saturating_sub(t.micros()) >= self.dequalify_us)
        {
            self.lamp_on_at = None;
        }
        out.diagnostics.lamp_held = !out.lamp_terms() && self.lamp_on_at.is_some();
        out
    }
}

/// This cycle's report of object `id`, stamped `stamp` (its velocity at the cycle time),
/// with its deceleration: the one its report states (`stated`, its longitudinal
/// acceleration, when usable), otherwise from its source's history `seen`.
fn report<S: Real, const N: usize>(
    id: u16,
    stamp: Option<Instant>,
    velocity: Vec2<S>,
    stated: Option<S>,
    seen: &stopping::History<S, N>,
) -> stopping::Seen<S> {
    // Every object of the scene came from this cycle's list: the stamp is always found.
    let stamp = stamp.unwrap_or(Instant::from_millis(0));
    let limit = S::from_f32(stopping::MAX_STATED_ACCEL);
    let stated = stated.filter(|a| a.is_finite() && a.abs() <= limit);
    stopping::Seen {
        id,
        stamp,
        velocity,
        decel: match stated {
            Some(a) => Some(-a),
            None => seen.decel_of(id, stamp, velocity),
        },
    }
}

/// The ego state with a unit heading, or `None` when it is unusable.
fn valid_ego<S: Real>(ego: &EgoState<S>) -> Option<EgoState<S>> {
    let finite = [
        ego.position.x,
        ego.position.y,
        ego.heading.x,
        ego.heading.y,
        ego.speed,
        ego.accel,
    ]
    .iter()
    .chain([ego.yaw_rate, ego.steering_angle].iter())
    .all(|v| v.is_finite());
    if !finite {
        return None;
    }
    let f = S::from_f32;
    let (lo, hi) = HEADING_NORM_BAND;
    let n2 = ego.heading.norm_sq();
    let in_range = ego.speed >= S::zero()
        && ego.speed <= f(MAX_EGO_SPEED)
        && ego.accel.abs() <= f(MAX_EGO_ACCEL)
        && ego.yaw_rate.abs() <= f(MAX_YAW_RATE)
        && ego.steering_angle.abs() <= f(MAX_STEERING)
        && ego.position.x.abs() <= f(10_000.0)
        && ego.position.y.abs() <= f(10_000.0)
        && n2 >= f(lo * lo)
        && n2 <= f(hi * hi);
    if !in_range {
        return None;
    }
    let heading = geometry::unit_or_none(ego.heading, f(lo))?;
    Some(EgoState { heading, ..*ego })
}

fn stage_diagnostics<S: Real>(e: &decision::StageEvaluation<S>) -> StageDiagnostics<S> {
    StageDiagnostics {
        x_stop: e.x_stop,
        distance_condition: e.distance_condition,
        ttc_condition: e.ttc_condition,
        triggered: e.triggered,
        active: false,
        threat: e.threat,
    }
}

/// The earliest predicted crash over both stages' objects.
fn critical_object<S: Real>(
    found: &perception::Found<S>,
    e1: &decision::StageEvaluation<S>,
    e2: &decision::StageEvaluation<S>,
    speed: S,
) -> Option<CriticalObject<S>> {
    let from_track = e1.earliest.and_then(|(i, ttc)| {
        found.tracks.get(i).map(|t| CriticalObject {
            id: t.id,
            sources: t.sources,
            class: t.class,
            ttc,
            x_crash: speed * ttc,
        })
    });
    let from_sensor = e2.earliest.and_then(|(i, ttc)| {
        let class = found.sensor_class.get(i).copied();
        found
            .sensor
            .get(i)
            .zip(class)
            .map(|(c, class)| CriticalObject {
                id: c.id(),
                sources: Sources {
                    v2x: false,
                    sensor: true,
                },
                class,
                ttc,
                x_crash: speed * ttc,
            })
    });
    match (from_track, from_sensor) {
        (Some(t), Some(s)) if s.ttc < t.ttc => Some(s),
        (Some(t), _) => Some(t),
        (None, s) => s,
    }
}
