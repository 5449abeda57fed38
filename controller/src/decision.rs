//! Braking decision: stopping distance (paper Eq. 1) and the trigger conditions of one stage.

use crate::geometry::MovingRect;
use crate::params::{StageScalars, ValidParams};
use crate::prediction::first_overlap;
use crate::scalar::Real;
use crate::scene::{SensorConfirmed, Track};

/// Stopping distance from speed `v` with deceleration `a`, jerk `j` and application delay `δ`.
///
/// Paper Eq. 1 holds while the brake reaches `a` before standstill (`v ≥ a²/(2j)`); below that
/// the vehicle stops during the jerk ramp: `x_stop = v·δ + (2/3)·v·sqrt(2v/j)`.
///
/// ```
/// use controller::decision::stopping_distance;
/// let v = 60.0 / 3.6;
/// assert!((stopping_distance(v, 4.0_f32, 45.0, 0.12) - 37.462).abs() < 1e-3);
/// assert!((stopping_distance(v, 9.0_f32, 45.0, 0.12) - 19.084).abs() < 1e-3);
/// ```
pub fn stopping_distance<S: Real>(v: S, a: S, j: S, delay: S) -> S {
    let z = S::zero();
    if v <= z || a <= z || j <= z {
        return z;
    }
    let two = S::from_f32(2.0);
    let ramp_speed = a * a / (two * j);
    if v >= ramp_speed {
        a * v / (two * j) - a * a * a / (S::from_f32(24.0) * j * j) + v * v / (two * a) + v * delay
    } else {
        v * delay + S::from_f32(2.0 / 3.0) * v * (two * v / j).sqrt()
    }
}

/// The two conditions of one stage for one predicted crash.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Conditions {
    /// `x_crash − v·T_cycle ≤ x_stop`: stopping short needs braking now (one cycle anticipated).
    pub distance: bool,
    /// `TTC ≤ T̄` (inclusive, with tolerance).
    pub ttc: bool,
}

impl Conditions {
    /// Both hold: the stage triggers.
    pub fn fire(self) -> bool {
        self.distance && self.ttc
    }
}

/// Evaluates both trigger conditions for a crash predicted at `ttc`.
///
/// The condition is sampled once per cycle, so it anticipates one cycle's travel: checked
/// literally it would first hold up to a cycle after the last moment to stop short.
pub(crate) fn conditions<S: Real>(
    speed: S,
    ttc: S,
    x_stop: S,
    stage: &StageScalars<S>,
    cycle_time: S,
    ttc_tolerance: S,
) -> Conditions {
    let x_crash = speed * ttc;
    Conditions {
        distance: x_crash - speed * cycle_time <= x_stop,
        ttc: ttc <= stage.ttc_threshold + ttc_tolerance,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kph(v: f32) -> f32 {
        v / 3.6
    }

    #[test]
    fn hand_computed_stopping_distances() {
        let cases = [
            (60.0, 4.0, 37.462),
            (60.0, 9.0, 19.084),
            (20.0, 4.0, 4.770),
            (20.0, 9.0, 2.922),
        ];
        for (v, a, expected) in cases {
            let x = stopping_distance(kph(v), a, 45.0, 0.12);
            assert!(
                (x - expected).abs() < 1.5e-3,
                "{v} km/h, {a} m/s²: {x} != {expected}"
            );
        }
    }

    #[test]
    fn both_branches_meet_at_the_ramp_speed() {
        for a in [4.0_f32, 9.0] {
            let j = 45.0;
            let v0 = a * a / (2.0 * j);
            let below = stopping_distance(v0 * (1.0 - 1e-5), a, j, 0.12);
            let above = stopping_distance(v0, a, j, 0.12);
            assert!((below - above).abs() < 1e-5, "a = {a}: {below} vs {above}");
            // Both equal v·δ + a³/(3 j²) there.
            assert!((above - (v0 * 0.12 + a * a * a / (3.0 * j * j))).abs() < 1e-5);
        }
    }

    #[test]
    fn low_speed_branch_is_the_jerk_ramp_stop() {
        // v = 0.5 m/s < 81/90: the stop happens during the ramp.
        let v = 0.5_f32;
        let expected = v * 0.12 + 2.0 / 3.0 * v * (2.0 * v / 45.0).sqrt();
        assert!((stopping_distance(v, 9.0, 45.0, 0.12) - expected).abs() < 1e-6);
    }

    #[test]
    fn stopping_distance_grows_with_speed() {
        let mut last = 0.0;
        for k in 1..200 {
            let x = stopping_distance(k as f32 * 0.1, 9.0, 45.0, 0.12);
            assert!(x > last);
            last = x;
        }
        assert_eq!(stopping_distance(0.0_f32, 9.0, 45.0, 0.12), 0.0);
        assert_eq!(stopping_distance(-1.0_f32, 9.0, 45.0, 0.12), 0.0);
    }

    #[test]
    fn no_deceleration_or_no_jerk_gives_no_stopping_distance() {
        // Not reachable with validated parameters, but the function is public and total.
        assert_eq!(stopping_distance(10.0_f32, 0.0, 45.0, 0.12), 0.0);
        assert_eq!(stopping_distance(10.0_f32, 9.0, 0.0, 0.12), 0.0);
        assert_eq!(stopping_distance(10.0_f32, -9.0, -45.0, 0.12), 0.0);
    }

    #[test]
    fn just_above_the_ramp_speed_eq_1_applies() {
        // a = 9, j = 45: the ramp speed is 0.9 m/s. At 1.6 m/s, Eq. 1:
        // 9·1.6/90 − 729/48600 + 1.6²/18 + 1.6·0.12 = 0.479222…
        let x = stopping_distance(1.6_f32, 9.0, 45.0, 0.12);
        assert!((x - 0.479_222).abs() < 1e-5, "{x}");
    }

    #[test]
    fn of_equally_early_crashes_the_first_object_is_the_earliest() {
        let p = crate::params::Params::default().validate::<f32>().unwrap();
        let ego = MovingRect {
            center: crate::geometry::Vec2::new(0.0, -20.0),
            heading: crate::geometry::Vec2::new(0.0, 1.0),
            half_length: 2.3,
            half_width: 0.9,
            velocity: crate::geometry::Vec2::new(0.0, 15.0),
        };
        let standing = MovingRect {
            center: crate::geometry::Vec2::new(0.0, 0.0),
            velocity: crate::geometry::Vec2::new(0.0, 0.0),
            ..ego
        };
        let track = |id| Track {
            id,
            sources: crate::io::Sources {
                v2x: true,
                sensor: false,
            },
            class: crate::io::ObjectClass::Car,
            rect: standing,
        };
        let e = partial_brake(&ego, 15.0, &[track(1), track(2)], &p);
        let (index, ttc) = e.earliest.unwrap();
        assert_eq!(index, 0);
        assert!((ttc - 15.4 / 15.0).abs() < 1e-5, "{ttc}");
    }

    #[cfg(feature = "fixed")]
    #[test]
    fn fixed_point_agrees_with_f32() {
        use crate::scalar::Fixed;
        for v in [0.3_f32, 5.0, 16.7, 30.0] {
            let f = stopping_distance(v, 9.0, 45.0, 0.12);
            let q = stopping_distance(
                Fixed::from_f32(v),
                Fixed::from_f32(9.0),
                Fixed::from_f32(45.0),
                Fixed::from_f32(0.12),
            );
            assert!((f - q.to_f32()).abs() < 1e-4);
        }
    }
}

/// What one stage's decision found in one cycle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StageEvaluation<S = f32> {
    /// Stopping distance at the current speed (m).
    pub x_stop: S,
    /// Some object met the distance condition.
    pub distance_condition: bool,
    /// Some object met the TTC condition.
    pub ttc_condition: bool,
    /// Some object met both.
    pub triggered: bool,
    /// Some object has a predicted crash within the horizon.
    pub threat: bool,
    /// Index and TTC of the earliest predicted crash.
    pub earliest: Option<(usize, S)>,
}

/// Predicts and decides for one stage over `rects`; the shared core of both stages' entries.
fn evaluate<'a, S: Real + 'a>(
    ego: &MovingRect<S>,
    speed: S,
    rects: impl Iterator<Item = &'a MovingRect<S>>,
    stage: &StageScalars<S>,
    params: &ValidParams<S>,
) -> StageEvaluation<S> {
    let ttcs = rects.map(|r| first_overlap(ego, r, params.horizon));
    decide(speed, stop_of(speed, stage), ttcs, stage, params)
}

/// The stopping distance of `stage` from `speed`.
pub(crate) fn stop_of<S: Real>(speed: S, stage: &StageScalars<S>) -> S {
    stopping_distance(speed, stage.decel, stage.jerk, stage.application_delay)
}

/// Decides for one stage, whose stopping distance from `speed` is `x_stop`, over the
/// predicted crash times of its objects, in their order (`None`: no overlap within the
/// horizon).
fn decide<S: Real>(
    speed: S,
    x_stop: S,
    ttcs: impl Iterator<Item = Option<S>>,
    stage: &StageScalars<S>,
    params: &ValidParams<S>,
) -> StageEvaluation<S> {
    let mut out = StageEvaluation {
        x_stop,
        distance_condition: false,
        ttc_condition: false,
        triggered: false,
        threat: false,
        earliest: None,
    };
    for (i, ttc) in ttcs.enumerate() {
        let Some(ttc) = ttc else {
            continue;
        };
        out.threat = true;
        if out.earliest.is_none_or(|(_, t)| ttc < t) {
            out.earliest = Some((i, ttc));
        }
        let c = conditions(
            speed,
            ttc,
            x_stop,
            stage,
            params.cycle_time,
            params.ttc_tolerance,
        );
        out.distance_condition |= c.distance;
        out.ttc_condition |= c.ttc;
        out.triggered |= stage.enabled && c.fire();
    }
    out
}

/// The collision prediction of one sensor-confirmed object against the ego: made only from a
/// [`SensorConfirmed`], so the AEB's decision over predictions still sees no V2X data.
///
/// ```
/// use controller::decision::ConfirmedPrediction;
/// use controller::geometry::{MovingRect, Vec2};
/// use controller::io::{EgoState, ObjectClass, SensorObject};
/// use controller::params::Params;
/// use controller::scene::SensorConfirmed;
/// use controller::time::Instant;
/// let p = Params::default().validate::<f32>().unwrap();
/// let ego = EgoState { heading: Vec2::new(0.0, 1.0), speed: 10.0, ..EgoState::default() };
/// let seen = SensorObject { id: 7, timestamp: Instant::from_millis(0),
///     position: Vec2::new(20.0, 0.0), velocity: Vec2::new(-10.0, 0.0),
///     length: 4.6, width: 1.8, class: ObjectClass::Car, accel: None, existence: None, };
/// let c = SensorConfirmed::from_sensor(&seen, &ego, Instant::from_millis(0), &p).unwrap();
/// let ego_rect = MovingRect { center: ego.position, heading: ego.heading, half_length: 2.3,
///     half_width: 0.9, velocity: ego.velocity() };
/// // A car standing 20 m ahead, lengthwise: (20 − 2.3 − 2.3) m at 10 m/s.
/// let ttc = ConfirmedPrediction::of(&ego_rect, &c, &p).ttc().unwrap();
/// assert!((ttc - 1.54).abs() < 1e-5, "{ttc}");
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConfirmedPrediction<S = f32> {
    id: u16,
    ttc: Option<S>,
}

impl<S: Real> ConfirmedPrediction<S> {
    /// The first overlap of `c` with `ego` within the horizon.
    pub fn of(ego: &MovingRect<S>, c: &SensorConfirmed<S>, params: &ValidParams<S>) -> Self {
        ConfirmedPrediction {
            id: c.id(),
            ttc: first_overlap(ego, c.rect(), params.horizon),
        }
    }

    /// No threat from `c`: the stop-aware mode found it stopping clear of the ego's path.
    pub(crate) fn without_threat(c: &SensorConfirmed<S>) -> Self {
        ConfirmedPrediction {
            id: c.id(),
            ttc: None,
        }
    }

    /// The predicted time to collision, if any within the horizon.
    pub fn ttc(&self) -> Option<S> {
        self.ttc
    }

    /// The object's (sensor) id.
    pub fn id(&self) -> u16 {
        self.id
    }
}

/// [`emergency_brake`] over the predictions of the same objects, in the same order: the same
/// evaluation, without predicting again.
///
/// ```
/// use controller::decision::{emergency_brake_predicted, ConfirmedPrediction};
/// use controller::params::Params;
/// let p = Params::default().validate::<f32>().unwrap();
/// let none: [ConfirmedPrediction; 0] = [];
/// assert!(!emergency_brake_predicted(15.0, &none, &p).threat);
/// ```
pub fn emergency_brake_predicted<S: Real>(
    speed: S,
    predictions: &[ConfirmedPrediction<S>],
    params: &ValidParams<S>,
) -> StageEvaluation<S> {
    let x_stop = stop_of(speed, &params.emergency);
    emergency_brake_stopping(speed, x_stop, predictions, params)
}

/// [`emergency_brake_predicted`] with the AEB's stopping distance from `speed` known
/// (`x_stop`).
pub(crate) fn emergency_brake_stopping<S: Real>(
    speed: S,
    x_stop: S,
    predictions: &[ConfirmedPrediction<S>],
    params: &ValidParams<S>,
) -> StageEvaluation<S> {
    let ttcs = predictions.iter().map(|c| c.ttc);
    decide(speed, x_stop, ttcs, &params.emergency, params)
}

/// [`partial_brake`] reusing the predictions of sensor-confirmed objects: a track the sensors
/// saw has the rectangle of the confirmed object of its id, so its prediction is that one's;
/// every other track is predicted here. The same evaluation as [`partial_brake`].
///
/// ```
/// use controller::decision::partial_brake_reusing;
/// use controller::geometry::{MovingRect, Vec2};
/// use controller::params::Params;
/// let p = Params::default().validate::<f32>().unwrap();
/// let ego = MovingRect { center: Vec2::new(0.0, -20.0), heading: Vec2::new(0.0, 1.0),
///     half_length: 2.3, half_width: 0.9, velocity: Vec2::new(0.0, 15.0) };
/// assert!(!partial_brake_reusing(&ego, 15.0, &[], &[], &p).threat);
/// ```
pub fn partial_brake_reusing<S: Real>(
    ego: &MovingRect<S>,
    speed: S,
    tracks: &[Track<S>],
    confirmed: &[ConfirmedPrediction<S>],
    params: &ValidParams<S>,
) -> StageEvaluation<S> {
    let ttcs = tracks.iter().map(|t| track_ttc(ego, t, confirmed, params));
    decide(
        speed,
        stop_of(speed, &params.partial),
        ttcs,
        &params.partial,
        params,
    )
}

/// The predicted crash time of one track: a track the sensors saw takes the prediction of
/// the confirmed object of its id (the same rectangle, so the same result), every other one
/// is predicted here.
pub(crate) fn track_ttc<S: Real>(
    ego: &MovingRect<S>,
    track: &Track<S>,
    confirmed: &[ConfirmedPrediction<S>],
    params: &ValidParams<S>,
) -> Option<S> {
    let known = track
        .sources
        .sensor
        .then(|| confirmed.iter().find(|c| c.id == track.id))
        .flatten();
    match known {
        Some(c) => c.ttc,
        None => first_overlap(ego, &track.rect, params.horizon),
    }
}

/// Stage 1's decision over the predicted crash times of its tracks, in track order (`None`:
/// no overlap within the horizon), with its stopping distance from `speed` known (`x_stop`):
/// [`partial_brake`] without predicting again.
pub(crate) fn partial_brake_stopping<S: Real>(
    speed: S,
    x_stop: S,
    ttcs: impl Iterator<Item = Option<S>>,
    params: &ValidParams<S>,
) -> StageEvaluation<S> {
    decide(speed, x_stop, ttcs, &params.partial, params)
}

/// Stage 1, the partial brake: decides over fused tracks, which may come from V2X.
///
/// ```
/// use controller::decision::partial_brake;
/// use controller::geometry::{MovingRect, Vec2};
/// use controller::io::{ObjectClass, Sources};
/// use controller::params::Params;
/// use controller::scene::Track;
/// let p = Params::default().validate::<f32>().unwrap();
/// let ego = MovingRect { center: Vec2::new(0.0, -20.0), heading: Vec2::new(0.0, 1.0),
///     half_length: 2.3, half_width: 0.9, velocity: Vec2::new(0.0, 15.0) };
/// let standing = MovingRect { center: Vec2::new(0.0, 0.0), heading: Vec2::new(1.0, 0.0),
///     half_length: 2.3, half_width: 0.9, velocity: Vec2::new(0.0, 0.0) };
/// let v2x_only = Track { id: 1, sources: Sources { v2x: true, sensor: false },
///     class: ObjectClass::Car, rect: standing };
/// // TTC 1.12 s ≤ 1.5 s and x_crash 16.8 m ≤ x_stop 30.6 m: the partial brake fires.
/// let e = partial_brake(&ego, 15.0, &[v2x_only], &p);
/// assert!(e.triggered);
/// ```
pub fn partial_brake<S: Real>(
    ego: &MovingRect<S>,
    speed: S,
    tracks: &[Track<S>],
    params: &ValidParams<S>,
) -> StageEvaluation<S> {
    evaluate(
        ego,
        speed,
        tracks.iter().map(|t| &t.rect),
        &params.partial,
        params,
    )
}

/// Stage 2, the AEB: decides over sensor-confirmed objects only; V2X data cannot be passed.
///
/// ```
/// use controller::decision::emergency_brake;
/// use controller::geometry::{MovingRect, Vec2};
/// use controller::params::Params;
/// let p = Params::default().validate::<f32>().unwrap();
/// let ego = MovingRect { center: Vec2::new(0.0, -20.0), heading: Vec2::new(0.0, 1.0),
///     half_length: 2.3, half_width: 0.9, velocity: Vec2::new(0.0, 15.0) };
/// let e = emergency_brake(&ego, 15.0, &[], &p);
/// assert!(!e.triggered && !e.threat);
/// ```
pub fn emergency_brake<S: Real>(
    ego: &MovingRect<S>,
    speed: S,
    objects: &[SensorConfirmed<S>],
    params: &ValidParams<S>,
) -> StageEvaluation<S> {
    evaluate(
        ego,
        speed,
        objects.iter().map(|o| o.rect()),
        &params.emergency,
        params,
    )
}
