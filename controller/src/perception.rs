//! The many-configuration step: what one cycle's inputs show, found once for every
//! controller that would find the same, and decided on by each of them.
//!
//! A [`Controller::step`] is two parts, run one after the other by the same code:
//!
//! 1. the **perception**, which reads only the inputs and the parameters that shape it: the
//!    ego check, [`crate::scene`] understanding (validation, age compensation, association,
//!    the nearest tracks at capacity) and the collision [`crate::prediction`] of every sensor
//!    object and every track;
//! 2. the controller's **own part**: the counters, the driver override, both stages'
//!    decisions on those predictions (thresholds, decelerations, whether a stage is enabled),
//!    the fail-safe rules, the intervention manager and the actuator monitor.
//!
//! Controllers with equal [`SharingKey`]s find the same perception on the same inputs, so one
//! [`Controller::perceive`] serves them all and [`Controller::step_perceived`] runs only part
//! 2 for each: every controller gets, to the bit, the outputs and the state its own
//! [`Controller::step`] would give. A perception is only ever used by a controller of its
//! key; any other one (another key, or the stop-aware mode, whose report histories are each
//! controller's own state) steps on the perception's inputs by itself. Sharing is never wrong;
//! at worst it does not happen.
//!
//! ```
//! use controller::{Controller, geometry::Vec2, io::*, params::Params, time::Instant};
//!
//! // Stage 1 at two TTC thresholds: the same perception, two decisions.
//! let with = |t: f32| {
//!     let mut p = Params::default();
//!     p.partial.ttc_threshold = t;
//!     Controller::new(p.validate().unwrap())
//! };
//! let (mut early, mut late) = (with(2.0), with(1.0));
//! let mut inputs = Inputs::default();
//! inputs.ego = EgoState { heading: Vec2::new(0.0, 1.0), speed: 10.0, ..EgoState::default() };
//! // A car crossing 15 m ahead, known only over V2X: the crash is 1.5 s away.
//! inputs.v2x.push(V2xObject {
//!     id: 1, timestamp: Instant::from_millis(0),
//!     position: Vec2::new(12.0, 15.0), velocity: Vec2::new(-8.0, 0.0),
//!     length: 4.6, width: 1.8, class: ObjectClass::Car,
//!     motion: Default::default(), confidence: Default::default(), origin: Default::default(), }).unwrap();
//! assert_eq!(early.sharing_key(), late.sharing_key());
//! let now = Instant::from_millis(0);
//! let seen = early.perceive(now, &inputs);
//! let (a, b) = (early.step_perceived(&seen), late.step_perceived(&seen));
//! assert_eq!(a.request.level, BrakeLevel::Partial);
//! assert_eq!(b.request.level, BrakeLevel::None);
//! // Exactly what each one's own step gives.
//! assert_eq!(with(2.0).step(now, &inputs), a);
//! assert_eq!(with(1.0).step(now, &inputs), b);
//! ```

use crate::decision::{self, ConfirmedPrediction};
use crate::driver_override;
use crate::geometry::MovingRect;
use crate::io::{CheckedInputs, Counters, EgoState, Inputs, NonFinite, Outputs};
use crate::io::{ObjectClass, SensorObject, Sources, V2xObject};
use crate::params::{StageScalars, ValidParams};
use crate::scalar::Real;
use crate::scene::{self, Scene, Track};
use crate::time::Instant;
use crate::{report, stopping, valid_ego, Controller};
use crate::{MAX_SENSOR_OBJECTS, MAX_TRACKS, MAX_V2X_OBJECTS};
use heapless::Vec;

/// The parameters a perception depends on, compared by their bits: the object age limit and
/// future skew, both association gates, the ego's length and width (its rectangle) and the
/// prediction horizon. Every scalar the perception computes with is derived from these `f32`
/// values by [`crate::params::Params::validate`] alone, so equal keys (and the same scalar
/// type, which the types require) mean the same perception of the same inputs.
///
/// Only a controller without the stop-aware mode has one: that mode's perception also reads
/// and updates the controller's own report histories ([`ValidParams::sharing_key`] is `None`).
///
/// ```
/// use controller::params::Params;
/// let mut p = Params::default();
/// let key = p.validate::<f32>().unwrap().sharing_key();
/// p.partial.ttc_threshold = 2.0; // a decision parameter: the same perception
/// assert_eq!(p.validate::<f32>().unwrap().sharing_key(), key);
/// p.horizon = 4.0; // a perception parameter: another one
/// assert_ne!(p.validate::<f32>().unwrap().sharing_key(), key);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct SharingKey {
    bits: [u32; 7],
}

impl<S: Real> ValidParams<S> {
    /// The key of the perception these parameters make ([`SharingKey`]); `None` in the
    /// stop-aware mode, whose perception is each controller's own.
    pub fn sharing_key(&self) -> Option<SharingKey> {
        let r = &self.raw;
        if r.stop_aware.enabled {
            return None;
        }
        let values = [
            r.max_object_age,
            r.max_future_skew,
            r.association_gate_position,
            r.association_gate_velocity,
            r.ego_length,
            r.ego_width,
            r.horizon,
        ];
        Some(SharingKey {
            bits: values.map(f32::to_bits),
        })
    }
}

/// No input was non-finite before conversion (the inputs of [`Controller::perceive`]).
const ALL_FINITE: NonFinite = NonFinite {
    ego: false,
    driver: false,
    v2x: [false; MAX_V2X_OBJECTS],
    sensor: [false; MAX_SENSOR_OBJECTS],
};

/// The stop-aware mode's report histories of one controller, which its perception reads and
/// updates.
pub(crate) struct Histories<'h, S> {
    pub(crate) sensor: &'h mut stopping::History<S, { stopping::SENSOR_HISTORY }>,
    pub(crate) v2x: &'h mut stopping::History<S, { stopping::V2X_HISTORY }>,
}

/// What the inputs of one cycle show: part 1 of the step. Of the scene it keeps what the
/// decisions and the diagnostics read (no shapes), so that it is small to pass on.
#[derive(Clone, Debug)]
pub(crate) struct Found<S> {
    /// Whether the driver inputs are usable: finite and plausible.
    pub(crate) driver_usable: bool,
    /// The ego state with a unit heading, `None` when unusable (then no object is found).
    pub(crate) ego: Option<EgoState<S>>,
    /// The objects scene understanding rejected or dropped, by reason.
    pub(crate) counters: Counters,
    /// The prediction of each sensor-confirmed object (the AEB's objects), in the scene's
    /// order.
    pub(crate) sensor: Vec<ConfirmedPrediction<S>, MAX_SENSOR_OBJECTS>,
    /// The class of each, in the same order.
    pub(crate) sensor_class: Vec<ObjectClass, MAX_SENSOR_OBJECTS>,
    /// Each of stage 1's tracks, in the scene's order.
    pub(crate) tracks: Vec<TrackFound<S>, MAX_TRACKS>,
    /// The stopping distances of the perceiving controller's two stages from the ego's
    /// speed, by the stage's motion ([`crate::params::StageScalars::motion_bits`]): a
    /// controller whose stage moves alike takes its distance from here.
    pub(crate) stops: [Option<([u32; 3], S)>; 2],
}

/// One of stage 1's tracks as the decision and the diagnostics read it.
#[derive(Clone, Copy, Debug)]
pub(crate) struct TrackFound<S> {
    pub(crate) id: u16,
    pub(crate) sources: Sources,
    pub(crate) class: ObjectClass,
    /// Its predicted crash time, if any within the horizon.
    pub(crate) ttc: Option<S>,
}

impl<S> Found<S> {
    /// Nothing found yet.
    pub(crate) fn nothing() -> Self {
        Found {
            driver_usable: false,
            ego: None,
            counters: Counters::default(),
            sensor: Vec::new(),
            sensor_class: Vec::new(),
            tracks: Vec::new(),
            stops: [None, None],
        }
    }
}

impl<S: Real> Found<S> {
    /// The stopping distance of `stage` from the ego's `speed`: found, or computed.
    pub(crate) fn stop_of(&self, speed: S, stage: &StageScalars<S>) -> S {
        let found = self.stops.iter().flatten();
        match found
            .into_iter()
            .find(|(bits, _)| *bits == stage.motion_bits)
        {
            Some((_, x_stop)) => *x_stop,
            None => decision::stop_of(speed, stage),
        }
    }
}

/// Part 1 of the step on `inputs` at `now` (`non_finite`: those already known unusable),
/// into `found` ([`Found::nothing`]; written in place, not moved). `histories` are the
/// stop-aware mode's, passed exactly when the mode is on.
pub(crate) fn find<S: Real>(
    found: &mut Found<S>,
    p: &ValidParams<S>,
    now: Instant,
    inputs: &Inputs<S>,
    non_finite: &NonFinite,
    histories: Option<Histories<'_, S>>,
) {
    found.driver_usable = !non_finite.driver && driver_override::is_plausible(&inputs.driver);
    let ego = if non_finite.ego {
        None
    } else {
        valid_ego(&inputs.ego)
    };
    let Some(ego) = ego else {
        // Without a usable ego no report is compared across this cycle.
        if let Some(h) = histories {
            h.sensor.clear();
            h.v2x.clear();
        }
        return;
    };
    found.ego = Some(ego);
    found.stops = [&p.partial, &p.emergency]
        .map(|stage| Some((stage.motion_bits, decision::stop_of(ego.speed, stage))));
    // A timed-out list is ignored whatever it holds ([`crate::io::Timeouts`]).
    let v2x_in: &[V2xObject<S>] = if inputs.timeouts.v2x {
        &[]
    } else {
        &inputs.v2x
    };
    let sensor_in: &[SensorObject<S>] = if inputs.timeouts.sensor {
        &[]
    } else {
        &inputs.sensor
    };
    let mut scene = Scene::empty();
    scene::understand_checked(
        &mut scene,
        now,
        &ego,
        (v2x_in, &non_finite.v2x),
        (sensor_in, &non_finite.sensor),
        p,
        &mut found.counters,
    );
    let ego_rect = MovingRect {
        center: ego.position,
        heading: ego.heading,
        half_length: p.ego_half_length,
        half_width: p.ego_half_width,
        velocity: ego.velocity(),
    };
    let track = |t: &Track<S>, ttc| TrackFound {
        id: t.id,
        sources: t.sources,
        class: t.class,
        ttc,
    };
    // Each sensor object is predicted once: stage 1 reuses the AEB's predictions for the
    // tracks the sensors saw (the same rectangles, so the same results).
    let Some(h) = histories else {
        for c in scene.confirmed.iter() {
            // Capacity equals the confirmed list's: this cannot fail; stay total anyway.
            let _ = found.sensor.push(ConfirmedPrediction::of(&ego_rect, c, p));
            let _ = found.sensor_class.push(c.class());
        }
        for t in scene.tracks.iter() {
            let ttc = decision::track_ttc(&ego_rect, t, &found.sensor, p);
            let _ = found.tracks.push(track(t, ttc));
        }
        return;
    };
    // In the stop-aware mode an object stopping clear of the ego's corridor has no
    // prediction, nor one whose deceleration is not known yet (its first report).
    let mode = &p.raw.stop_aware;
    // Each object's input, looked for after the previous one's (the scene keeps the lists'
    // order where it can).
    let mut next = 0;
    for c in scene.confirmed.iter() {
        let obj = stopping::find_hinted(sensor_in, next, |o| o.id == c.id()).map(|(i, o)| {
            next = i + 1;
            o
        });
        let stated = stated_accel(obj.and_then(|o| o.accel), mode.tracker_accel);
        let seen = report(
            c.id(),
            obj.map(|o| o.timestamp),
            c.rect().velocity,
            stated,
            h.sensor,
        );
        h.sensor.record(seen);
        let unconfirmed = obj
            .and_then(|o| o.existence)
            .is_some_and(|e| e < mode.min_existence);
        let prediction = if unconfirmed || stopping::no_threat(&ego_rect, c.rect(), seen.decel, p) {
            ConfirmedPrediction::without_threat(c)
        } else {
            ConfirmedPrediction::of(&ego_rect, c, p)
        };
        let _ = found.sensor.push(prediction);
        let _ = found.sensor_class.push(c.class());
    }
    let mut next = 0;
    for t in scene.tracks.iter() {
        // A V2X-only track's verdict is asked once, in list order.
        let clear = !t.sources.sensor && {
            let obj = stopping::find_hinted(v2x_in, next, |o| o.id == t.id).map(|(i, o)| {
                next = i + 1;
                o
            });
            let stated = stated_accel(obj.and_then(|o| o.motion.accel), mode.reported_accel);
            let seen = report(
                t.id,
                obj.map(|o| o.timestamp),
                t.rect.velocity,
                stated,
                h.v2x,
            );
            h.v2x.record(seen);
            stopping::no_threat(&ego_rect, &t.rect, seen.decel, p)
        };
        let ttc = if clear {
            None
        } else {
            decision::track_ttc(&ego_rect, t, &found.sensor, p)
        };
        let _ = found.tracks.push(track(t, ttc));
    }
    h.sensor.commit(now);
    h.v2x.commit(now);
}

/// A stated acceleration (wire `f32`) in the step's scalar, when its rule is on and it is
/// finite.
fn stated_accel<S: Real>(stated: Option<f32>, on: bool) -> Option<S> {
    stated.filter(|a| on && a.is_finite()).map(S::from_f32)
}

/// What one cycle's inputs show, found once for every controller of its [`SharingKey`]
/// ([`Controller::perceive`]); each of them decides on it with
/// [`Controller::step_perceived`]. It borrows the inputs, so that a controller of another
/// key steps on them by itself.
#[derive(Clone, Debug)]
pub struct Perception<'a, S = f32> {
    now: Instant,
    inputs: &'a Inputs<S>,
    non_finite: &'a NonFinite,
    /// `None`: made by a stop-aware controller, for no one (nothing was found).
    key: Option<SharingKey>,
    found: Found<S>,
}

impl<'a, S: Real> Perception<'a, S> {
    /// The cycle's time.
    pub fn now(&self) -> Instant {
        self.now
    }

    /// The inputs perceived.
    pub fn inputs(&self) -> &'a Inputs<S> {
        self.inputs
    }

    /// The key of the controllers it serves; `None` when it serves none (made by a
    /// stop-aware controller).
    pub fn key(&self) -> Option<SharingKey> {
        self.key
    }

    /// What was found (for the tests of the key).
    #[cfg(test)]
    pub(crate) fn found(&self) -> &Found<S> {
        &self.found
    }
}

impl<S: Real> Controller<S> {
    /// The key of this controller's perception ([`ValidParams::sharing_key`]).
    pub fn sharing_key(&self) -> Option<SharingKey> {
        self.params.sharing_key()
    }

    /// Part 1 of a [`Controller::step`] on `inputs` at `now`, for every controller of this
    /// one's key. Reads no state: it changes nothing, and a stop-aware controller (no key)
    /// finds nothing here (its steps on it are its own).
    pub fn perceive<'a>(&self, now: Instant, inputs: &'a Inputs<S>) -> Perception<'a, S> {
        self.perceive_with(now, inputs, &ALL_FINITE)
    }

    /// [`Controller::perceive`] for inputs that enter through [`Controller::step_checked`]
    /// (converted from `f32` data).
    ///
    /// ```
    /// use controller::{Controller, io::*, params::Params, time::Instant};
    /// // `Controller<controller::scalar::Fixed>` alike, with the `fixed` feature.
    /// let mut ctl: Controller = Controller::new(Params::default().validate().unwrap());
    /// let mut wire = Inputs::default();
    /// wire.ego.speed = f32::NAN;
    /// let checked = CheckedInputs::from_f32(&wire);
    /// let out = ctl.step_perceived(&ctl.perceive_checked(Instant::from_millis(0), &checked));
    /// assert_eq!(out.diagnostics.counters.ego_invalid, 1);
    /// ```
    pub fn perceive_checked<'a>(
        &self,
        now: Instant,
        inputs: &'a CheckedInputs<S>,
    ) -> Perception<'a, S> {
        self.perceive_with(now, inputs.inputs(), inputs.non_finite())
    }

    fn perceive_with<'a>(
        &self,
        now: Instant,
        inputs: &'a Inputs<S>,
        non_finite: &'a NonFinite,
    ) -> Perception<'a, S> {
        let key = self.sharing_key();
        let mut perception = Perception {
            now,
            inputs,
            non_finite,
            key,
            found: Found::nothing(),
        };
        if key.is_some() {
            find(
                &mut perception.found,
                &self.params,
                now,
                inputs,
                non_finite,
                None,
            );
        }
        perception
    }

    /// Whether [`Controller::step_perceived`] decides on `perception` (rather than stepping
    /// on its inputs by itself): it was made for this controller's key.
    pub fn shares(&self, perception: &Perception<'_, S>) -> bool {
        perception.key.is_some() && perception.key == self.sharing_key()
    }

    /// One cycle on the inputs of `perception`, at its time: exactly (bit for bit, outputs
    /// and state) what [`Controller::step`] (or [`Controller::step_checked`], for a
    /// [`Controller::perceive_checked`] one) on them gives. When the perception was made for
    /// this controller's key only part 2 of the step runs; otherwise the whole step does.
    pub fn step_perceived(&mut self, perception: &Perception<'_, S>) -> Outputs<S> {
        let p = perception;
        if self.shares(p) {
            self.finish(p.now, p.inputs, &p.found)
        } else {
            self.run(p.now, p.inputs, p.non_finite)
        }
    }
}

/// Steps every controller of `controllers` on the same `inputs` at `now`, handing each one's
/// outputs to `each` with its index, in order: one perception for each run of consecutive
/// controllers with the same key. Returns how many perceptions were made (1 for controllers
/// of one key; a stop-aware controller perceives by itself and counts as one).
///
/// ```
/// use controller::{Controller, io::*, params::Params, perception::step_all, time::Instant};
/// let aeb = { let mut p = Params::default(); p.partial.enabled = false; p };
/// let mut ctls: [Controller; 3] = [Params::default(), aeb, Params::default()]
///     .map(|p| Controller::new(p.validate().unwrap()));
/// let mut levels = [BrakeLevel::Emergency; 3];
/// let made = step_all(&mut ctls, Instant::from_millis(0), &Inputs::default(), |i, out| {
///     levels[i] = out.request.level;
/// });
/// assert_eq!((made, levels), (1, [BrakeLevel::None; 3]));
/// ```
pub fn step_all<S: Real>(
    controllers: &mut [Controller<S>],
    now: Instant,
    inputs: &Inputs<S>,
    mut each: impl FnMut(usize, &Outputs<S>),
) -> usize {
    let mut made = 0;
    let mut current: Option<Perception<'_, S>> = None;
    for (i, ctl) in controllers.iter_mut().enumerate() {
        let perception = match current {
            Some(ref p) if ctl.shares(p) => p,
            _ => {
                made += 1;
                current.insert(ctl.perceive(now, inputs))
            }
        };
        let out = ctl.step_perceived(perception);
        each(i, &out);
    }
    made
}
