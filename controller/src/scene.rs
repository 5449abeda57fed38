//! Scene understanding: validate every object, compensate its age, associate V2X and sensor
//! objects that are the same road user, and keep the nearest ones at capacity.
//!
//! Two lists leave this block. [`Track`]s feed stage 1 and may come from V2X. The AEB gets
//! [`SensorConfirmed`] objects, which can only be made from a [`SensorObject`]: no V2X data
//! can reach stage 2, by construction. The compile-fail tests in `tests/ui/` hold the code
//! that must not compile (a V2X object converted to, or passed as, a sensor-confirmed one; a
//! sensor-confirmed one assembled from parts) with the compiler error each must give.

use crate::geometry::{unit_or_none, MovingRect, Vec2};
use crate::io::{Counters, EgoState, Ellipse, ObjectClass, SensorObject, Sources, V2xObject};
use crate::params::ValidParams;
use crate::scalar::Real;
use crate::time::Instant;
use crate::{MAX_SENSOR_OBJECTS, MAX_TRACKS, MAX_V2X_OBJECTS};
use heapless::Vec;

/// Why an input was not used.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Rejection {
    /// NaN or infinite value.
    NonFinite,
    /// A value outside its physical range.
    OutOfRange,
    /// Older than the age limit.
    Stale,
    /// Stamped in the future.
    Future,
    /// Its id appears more than once in its list.
    DuplicateId,
}

impl core::fmt::Display for Rejection {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Rejection::NonFinite => "a position, velocity or size is NaN or infinite",
            Rejection::OutOfRange => "a position, velocity or size is outside its physical range",
            Rejection::Stale => "older than max_object_age",
            Rejection::Future => "stamped later than now by more than max_future_skew",
            Rejection::DuplicateId => "its id appears more than once in its list",
        })
    }
}

impl core::error::Error for Rejection {}

impl Rejection {
    fn count(self, c: &mut Counters) {
        let slot = match self {
            Rejection::NonFinite => &mut c.non_finite,
            Rejection::OutOfRange => &mut c.out_of_range,
            Rejection::Stale => &mut c.stale,
            Rejection::Future => &mut c.future,
            Rejection::DuplicateId => &mut c.duplicate_id,
        };
        *slot = slot.saturating_add(1);
    }
}

/// Largest plausible local coordinate (m).
const MAX_LOCAL_COORD: f32 = 10_000.0;
/// Largest plausible sensor range (m).
const MAX_SENSOR_RANGE: f32 = 300.0;
/// Largest plausible speed over ground (m/s).
const MAX_SPEED: f32 = 100.0;
/// Largest plausible object length and width (m).
const MAX_LENGTH: f32 = 30.0;
const MAX_WIDTH: f32 = 5.0;
/// Below this speed an object's velocity gives no heading (m/s).
const MIN_HEADING_SPEED: f32 = 0.3;

/// An object of stage 1: fused from V2X and/or onboard sensors, at the cycle time.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Track<S = f32> {
    /// The sensor id when the sensors saw it, else the V2X id.
    pub id: u16,
    /// Which sources saw it.
    pub sources: Sources,
    /// Class.
    pub class: ObjectClass,
    /// Shape and motion at the cycle time (local frame).
    pub rect: MovingRect<S>,
}

/// An object the onboard sensors reported, at the cycle time: the only input of the AEB.
///
/// Its one constructor takes a [`SensorObject`]; no path leads from V2X data to this type.
///
/// ```
/// use controller::io::{EgoState, ObjectClass, SensorObject};
/// use controller::geometry::Vec2;
/// use controller::params::Params;
/// use controller::scene::SensorConfirmed;
/// use controller::time::Instant;
/// let p = Params::default().validate::<f32>().unwrap();
/// let ego = EgoState { heading: Vec2::new(0.0, 1.0), speed: 10.0, ..EgoState::default() };
/// let obj = SensorObject {
///     id: 7, timestamp: Instant::from_millis(0),
///     position: Vec2::new(20.0, 0.0), velocity: Vec2::new(-10.0, 0.0),
///     length: 4.6, width: 1.8, class: ObjectClass::Car,
///     accel: None, existence: None, };
/// let c = SensorConfirmed::from_sensor(&obj, &ego, Instant::from_millis(200), &p).unwrap();
/// // 0.2 s old: moved 2 m closer along the ego's axis, which is north here.
/// assert!((c.rect().center.y - 18.0).abs() < 1e-4);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct SensorConfirmed<S = f32> {
    id: u16,
    class: ObjectClass,
    rect: MovingRect<S>,
}

impl<S: Real> SensorConfirmed<S> {
    /// Validates a sensor object and brings it to time `now` in the local frame.
    pub fn from_sensor(
        obj: &SensorObject<S>,
        ego: &EgoState<S>,
        now: Instant,
        params: &ValidParams<S>,
    ) -> Result<Self, Rejection> {
        Self::from_sensor_checked(obj, ego, now, params, false)
    }

    /// [`SensorConfirmed::from_sensor`] for an object already known to have been non-finite
    /// before conversion (`non_finite`), which it rejects as such at the same point.
    fn from_sensor_checked(
        obj: &SensorObject<S>,
        ego: &EgoState<S>,
        now: Instant,
        params: &ValidParams<S>,
        non_finite: bool,
    ) -> Result<Self, Rejection> {
        let age = check_age(obj.timestamp, now, params)?;
        let reach = (MAX_SENSOR_RANGE, 2.0 * MAX_SPEED);
        let fields = (obj.position, obj.velocity, obj.length, obj.width);
        check_fields(fields, non_finite, reach)?;
        // Relative motion over the age, with the ego's own acceleration taken as constant.
        let ego_dv = S::from_f32(0.5) * ego.accel * age * age;
        let rel_pos = obj.position + obj.velocity * age - Vec2::new(ego_dv, S::zero());
        let rel_vel = obj.velocity - Vec2::new(ego.accel * age, S::zero());
        let center = ego.position + rel_pos.rotate_by(ego.heading);
        let velocity = rel_vel.rotate_by(ego.heading) + ego.velocity();
        check_bound(velocity, MAX_SPEED)?;
        let heading = unit_or_none(velocity, S::from_f32(MIN_HEADING_SPEED)).unwrap_or(ego.heading);
        Ok(SensorConfirmed {
            id: obj.id,
            class: obj.class,
            rect: rect(center, heading, obj.length, obj.width, velocity),
        })
    }

    /// Id of the fusion unit.
    pub fn id(&self) -> u16 {
        self.id
    }

    /// Class.
    pub fn class(&self) -> ObjectClass {
        self.class
    }

    /// Shape and motion at the cycle time (local frame).
    pub fn rect(&self) -> &MovingRect<S> {
        &self.rect
    }
}

/// Validates a V2X object and brings it to time `now` (constant velocity over its age).
///
/// ```
/// use controller::io::{ObjectClass, V2xObject};
/// use controller::geometry::Vec2;
/// use controller::params::Params;
/// use controller::scene::{v2x_rect, Rejection};
/// use controller::time::Instant;
/// let p = Params::default().validate::<f32>().unwrap();
/// let mut obj = V2xObject {
///     id: 1, timestamp: Instant::from_millis(0),
///     position: Vec2::new(30.0, 0.0), velocity: Vec2::new(-10.0, 0.0),
///     length: 4.6, width: 1.8, class: ObjectClass::Car,
///     motion: Default::default(), confidence: Default::default(), origin: Default::default(), };
/// let r = v2x_rect(&obj, Instant::from_millis(300), &p).unwrap();
/// assert!((r.center.x - 27.0).abs() < 1e-4);
/// obj.length = f32::NAN;
/// assert_eq!(v2x_rect(&obj, Instant::from_millis(300), &p), Err(Rejection::NonFinite));
/// ```
pub fn v2x_rect<S: Real>(
    obj: &V2xObject<S>,
    now: Instant,
    params: &ValidParams<S>,
) -> Result<MovingRect<S>, Rejection> {
    v2x_rect_checked(obj, now, params, false, east())
}

/// The heading of a V2X object too slow to have one of its own in the paper's mode: east.
fn east<S: Real>() -> Vec2<S> {
    Vec2::new(S::from_f32(1.0), S::zero())
}

/// The heading given to a V2X object too slow to have one of its own (the V2X list carries
/// no heading): east in the paper's mode; in the stop-aware mode the ego's heading, as for a
/// sensor object, since a standing car near the ego's road (parked, queued) lies along it far
/// more often than across it.
fn standing_v2x_heading<S: Real>(ego: &EgoState<S>, params: &ValidParams<S>) -> Vec2<S> {
    if crate::stopping::BUILT && params.raw.stop_aware.enabled {
        ego.heading
    } else {
        east()
    }
}

/// [`v2x_rect`] for an object already known to have been non-finite before conversion.
fn v2x_rect_checked<S: Real>(
    obj: &V2xObject<S>,
    now: Instant,
    params: &ValidParams<S>,
    non_finite: bool,
    standing: Vec2<S>,
) -> Result<MovingRect<S>, Rejection> {
    let age = check_age(obj.timestamp, now, params)?;
    let reach = (MAX_LOCAL_COORD, MAX_SPEED);
    let fields = (obj.position, obj.velocity, obj.length, obj.width);
    check_fields(fields, non_finite, reach)?;
    let center = obj.position + obj.velocity * age;
    let improved = crate::stopping::BUILT && params.raw.stop_aware.enabled;
    let standing = match obj.motion.heading.filter(|h| h.is_finite()) {
        Some(h) if improved && params.raw.stop_aware.reported_heading => {
            unit_or_none(Vec2::from_f32(h), S::from_f32(0.5)).unwrap_or(standing)
        }
        _ => standing,
    };
    let heading = unit_or_none(obj.velocity, S::from_f32(MIN_HEADING_SPEED)).unwrap_or(standing);
    let r = rect(center, heading, obj.length, obj.width, obj.velocity);
    Ok(if improved {
        with_confidence(r, obj, params.raw.stop_aware.confidence_scale)
    } else {
        r
    })
}

/// The improved mode's V2X rectangle under its position confidence: each half extent grows
/// by `scale` times the 95 % ellipse's reach along it, or shrinks for a negative `scale`
/// (down to [`StopAware::MIN_HALF_EXTENT`]); unchanged without an ellipse or at 0.
///
/// [`StopAware::MIN_HALF_EXTENT`]: crate::params::StopAware::MIN_HALF_EXTENT
fn with_confidence<S: Real>(r: MovingRect<S>, obj: &V2xObject<S>, scale: f32) -> MovingRect<S> {
    let Some(e) = obj.confidence.position.filter(|_| scale != 0.0) else {
        return r;
    };
    let valid = e.semi_major.is_finite()
        && e.semi_minor.is_finite()
        && e.semi_major >= 0.0
        && e.semi_minor >= 0.0
        && e.major_axis.is_finite();
    if !valid {
        return r;
    }
    let e = Ellipse {
        semi_major: S::from_f32(e.semi_major),
        semi_minor: S::from_f32(e.semi_minor),
        major_axis: Vec2::from_f32(e.major_axis),
    };
    let (k, floor) = (
        S::from_f32(scale),
        S::from_f32(crate::params::StopAware::MIN_HALF_EXTENT),
    );
    let grow = |half: S, along: Vec2<S>| (half + k * e.half_extent_along(along)).max(floor);
    MovingRect {
        half_length: grow(r.half_length, r.heading),
        half_width: grow(r.half_width, r.heading.perp()),
        ..r
    }
}

fn rect<S: Real>(
    center: Vec2<S>,
    heading: Vec2<S>,
    length: S,
    width: S,
    velocity: Vec2<S>,
) -> MovingRect<S> {
    let half = S::from_f32(0.5);
    MovingRect {
        center,
        heading,
        half_length: length * half,
        half_width: width * half,
        velocity,
    }
}

/// Age in seconds, or why the timestamp is unusable.
fn check_age<S: Real>(
    stamp: Instant,
    now: Instant,
    params: &ValidParams<S>,
) -> Result<S, Rejection> {
    let age = now.seconds_since(stamp);
    if age < -params.raw.max_future_skew {
        Err(Rejection::Future)
    } else if age > params.raw.max_object_age {
        Err(Rejection::Stale)
    } else {
        Ok(S::from_f32(age.max(0.0)))
    }
}

/// Every field finite (and not `non_finite` before conversion), position and velocity within
/// `(position, speed)` limits, size plausible.
fn check_fields<S: Real>(
    (position, velocity, length, width): (Vec2<S>, Vec2<S>, S, S),
    non_finite: bool,
    (max_position, max_speed): (f32, f32),
) -> Result<(), Rejection> {
    if non_finite {
        return Err(Rejection::NonFinite);
    }
    check_finite(&[
        position.x, position.y, velocity.x, velocity.y, length, width,
    ])?;
    check_bound(position, max_position)?;
    check_bound(velocity, max_speed)?;
    check_size(length, width)
}

fn check_finite<S: Real>(values: &[S]) -> Result<(), Rejection> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(Rejection::NonFinite)
    }
}

fn check_bound<S: Real>(v: Vec2<S>, limit: f32) -> Result<(), Rejection> {
    let l = S::from_f32(limit);
    if v.x.abs() <= l && v.y.abs() <= l && v.norm_sq() <= l * l {
        Ok(())
    } else {
        Err(Rejection::OutOfRange)
    }
}

fn check_size<S: Real>(length: S, width: S) -> Result<(), Rejection> {
    let z = S::zero();
    if length > z
        && width > z
        && length <= S::from_f32(MAX_LENGTH)
        && width <= S::from_f32(MAX_WIDTH)
    {
        Ok(())
    } else {
        Err(Rejection::OutOfRange)
    }
}

/// Whether `ids[i]` occurs anywhere else in `ids`.
fn is_duplicate(ids: impl Iterator<Item = u16> + Clone, i: usize, id: u16) -> bool {
    ids.enumerate().any(|(k, other)| k != i && other == id)
}

/// The outcome of scene understanding for one cycle.
#[derive(Clone, Debug, Default)]
pub struct Scene<S = f32> {
    /// Stage 1's objects, at most [`MAX_TRACKS`], the nearest kept.
    pub tracks: Vec<Track<S>, MAX_TRACKS>,
    /// Stage 2's objects: every valid sensor object.
    pub confirmed: Vec<SensorConfirmed<S>, MAX_SENSOR_OBJECTS>,
}

/// Builds the scene of one cycle, counting every rejected or dropped object in `counters`.
///
/// `ego` must already be valid.
///
/// ```
/// use controller::geometry::Vec2;
/// use controller::io::{Counters, EgoState, ObjectClass, SensorObject, V2xObject};
/// use controller::params::Params;
/// use controller::scene::understand;
/// use controller::time::Instant;
/// let p = Params::default().validate::<f32>().unwrap();
/// let now = Instant::from_millis(300);
/// let ego = EgoState { heading: Vec2::new(0.0, 1.0), speed: 10.0, ..EgoState::default() };
/// // The same car over V2X (local frame, 0.3 s old) and from the sensors (ego frame, 0.2 s old).
/// let v2x = V2xObject { id: 1, timestamp: Instant::from_millis(0), position: Vec2::new(8.0, 20.0),
///     velocity: Vec2::new(-5.0, 0.0), length: 4.6, width: 1.8, class: ObjectClass::Car, motion: Default::default(), confidence: Default::default(), origin: Default::default(), };
/// let seen = SensorObject { id: 7, timestamp: Instant::from_millis(100),
///     position: Vec2::new(22.0, -7.0), velocity: Vec2::new(-10.0, 5.0),
///     length: 4.6, width: 1.8, class: ObjectClass::Car, accel: None, existence: None, };
/// let mut counters = Counters::default();
/// let scene = understand(now, &ego, &[v2x], &[seen], &p, &mut counters);
/// assert_eq!(scene.tracks.len(), 1, "associated into one track");
/// assert!(scene.tracks[0].sources.v2x && scene.tracks[0].sources.sensor);
/// assert_eq!(scene.confirmed.len(), 1);
/// assert_eq!(counters.total_rejected(), 0);
/// ```
pub fn understand<S: Real>(
    now: Instant,
    ego: &EgoState<S>,
    v2x: &[V2xObject<S>],
    sensor: &[SensorObject<S>],
    params: &ValidParams<S>,
    counters: &mut Counters,
) -> Scene<S> {
    let none = ([false; MAX_V2X_OBJECTS], [false; MAX_SENSOR_OBJECTS]);
    let mut scene = Scene::empty();
    understand_checked(
        &mut scene,
        now,
        ego,
        (v2x, &none.0),
        (sensor, &none.1),
        params,
        counters,
    );
    scene
}

impl<S> Scene<S> {
    /// No track, no object.
    pub(crate) const fn empty() -> Self {
        Scene {
            tracks: Vec::new(),
            confirmed: Vec::new(),
        }
    }
}

/// [`understand`] into `scene` (which must be empty), each list paired with the flags of the
/// objects that were non-finite before conversion to the scalar (in list order). Written in
/// place: a scene is large to move.
pub(crate) fn understand_checked<S: Real>(
    scene: &mut Scene<S>,
    now: Instant,
    ego: &EgoState<S>,
    (v2x, v2x_non_finite): (&[V2xObject<S>], &[bool]),
    (sensor, sensor_non_finite): (&[SensorObject<S>], &[bool]),
    params: &ValidParams<S>,
    counters: &mut Counters,
) {
    let standing = standing_v2x_heading(ego, params);
    let mut v2x_states = Vec::new();
    let flags = (v2x_non_finite, standing);
    validate_v2x(&mut v2x_states, now, v2x, flags, params, counters);
    let sensor_ids = sensor.iter().map(|o| o.id);
    for (i, obj) in sensor.iter().take(MAX_SENSOR_OBJECTS).enumerate() {
        let confirmed = if is_duplicate(sensor_ids.clone(), i, obj.id) {
            Err(Rejection::DuplicateId)
        } else {
            let non_finite = sensor_non_finite.get(i).copied().unwrap_or(false);
            SensorConfirmed::from_sensor_checked(obj, ego, now, params, non_finite)
        };
        match confirmed {
            Ok(c) => {
                // Capacity equals the input list's, so this cannot fail; stay total anyway.
                let _ = scene.confirmed.push(c);
            }
            Err(r) => r.count(counters),
        }
    }
    // Which V2X states a sensor object has claimed; indices beyond the list stay unused.
    let mut v2x_used = [false; MAX_V2X_OBJECTS];
    for c in scene.confirmed.iter() {
        let partner = associate(&c.rect, &v2x_states, &v2x_used, params);
        if let Some(slot) = partner.and_then(|k| v2x_used.get_mut(k)) {
            *slot = true;
        }
        let sources = Sources {
            v2x: partner.is_some(),
            sensor: true,
        };
        insert_nearest(
            &mut scene.tracks,
            Track {
                id: c.id,
                sources,
                class: c.class,
                rect: c.rect,
            },
            ego,
            counters,
        );
    }
    for ((id, class, r), used) in v2x_states.iter().zip(v2x_used.iter()) {
        if !used {
            let sources = Sources {
                v2x: true,
                sensor: false,
            };
            insert_nearest(
                &mut scene.tracks,
                Track {
                    id: *id,
                    sources,
                    class: *class,
                    rect: *r,
                },
                ego,
                counters,
            );
        }
    }
}

type V2xState<S> = (u16, ObjectClass, MovingRect<S>);

/// The valid V2X objects of `v2x` at `now`, into `out` (empty): those `non_finite` flags are
/// rejected as such, one too slow for a heading of its own gets `standing`'s.
fn validate_v2x<S: Real>(
    out: &mut Vec<V2xState<S>, MAX_V2X_OBJECTS>,
    now: Instant,
    v2x: &[V2xObject<S>],
    (non_finite, standing): (&[bool], Vec2<S>),
    params: &ValidParams<S>,
    counters: &mut Counters,
) {
    let ids = v2x.iter().map(|o| o.id);
    for (i, obj) in v2x.iter().take(MAX_V2X_OBJECTS).enumerate() {
        let r = if is_duplicate(ids.clone(), i, obj.id) {
            Err(Rejection::DuplicateId)
        } else {
            let bad = non_finite.get(i).copied().unwrap_or(false);
            v2x_rect_checked(obj, now, params, bad, standing)
        };
        match r {
            Ok(rect) => {
                let _ = out.push((obj.id, obj.class, rect));
            }
            Err(r) => r.count(counters),
        }
    }
}

/// The nearest unused V2X state within both gates of a sensor object.
fn associate<S: Real>(
    sensor: &MovingRect<S>,
    v2x: &[V2xState<S>],
    used: &[bool],
    params: &ValidParams<S>,
) -> Option<usize> {
    let mut best: Option<(usize, S)> = None;
    for (k, ((_, _, r), taken)) in v2x.iter().zip(used.iter()).enumerate() {
        let d2 = (r.center - sensor.center).norm_sq();
        let v2 = (r.velocity - sensor.velocity).norm_sq();
        let closer = best.is_none_or(|(_, b)| d2 < b);
        if !taken && d2 <= params.gate_position_sq && v2 <= params.gate_velocity_sq && closer {
            best = Some((k, d2));
        }
    }
    best.map(|(k, _)| k)
}

/// Inserts a track; when the list is full the farthest of the list and the new one is dropped
/// (from the ego). On a tie the track already listed stays, and of equally far listed tracks
/// the first goes.
fn insert_nearest<S: Real>(
    tracks: &mut Vec<Track<S>, MAX_TRACKS>,
    track: Track<S>,
    ego: &EgoState<S>,
    counters: &mut Counters,
) {
    let Err(track) = tracks.push(track) else {
        return;
    };
    counters.dropped_at_capacity = counters.dropped_at_capacity.saturating_add(1);
    let dist = |t: &Track<S>| (t.rect.center - ego.position).norm_sq();
    let mut farthest: Option<&mut Track<S>> = None;
    for t in tracks.iter_mut() {
        if farthest.as_ref().is_none_or(|f| dist(t) > dist(f)) {
            farthest = Some(t);
        }
    }
    if let Some(f) = farthest.filter(|f| dist(&track) < dist(f)) {
        *f = track;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Params;

    fn params() -> ValidParams {
        Params::default().validate().unwrap()
    }

    fn ms(v: i64) -> Instant {
        Instant::from_millis(v)
    }

    fn v2x(id: u16, position: Vec2, velocity: Vec2) -> V2xObject {
        V2xObject {
            id,
            timestamp: ms(0),
            position,
            velocity,
            length: 4.6,
            width: 1.8,
            class: ObjectClass::Car,
            motion: Default::default(),
            confidence: Default::default(),
            origin: Default::default(),
        }
    }

    /// A sensor object of an ego at the origin heading north (ego frame: x north, y west).
    fn sensor(id: u16, north: f32, west: f32, velocity: Vec2) -> SensorObject {
        SensorObject {
            id,
            timestamp: ms(0),
            position: Vec2::new(north, west),
            velocity,
            length: 4.6,
            width: 1.8,
            class: ObjectClass::Car,
            accel: None,
            existence: None,
        }
    }

    fn ego_at(position: Vec2, speed: f32) -> EgoState {
        EgoState {
            position,
            heading: Vec2::new(0.0, 1.0),
            speed,
            ..EgoState::default()
        }
    }

    fn close(a: Vec2, b: Vec2) -> bool {
        (a - b).norm() < 1e-4
    }

    #[test]
    fn a_sensor_object_is_brought_to_the_cycle_time_with_the_egos_acceleration() {
        let ego = EgoState {
            accel: -4.0,
            ..ego_at(Vec2::new(5.0, 10.0), 10.0)
        };
        let mut obj = sensor(3, 20.0, 1.0, Vec2::new(-10.0, 2.0));
        obj.class = ObjectClass::Bicycle;
        obj.length = 1.8;
        obj.width = 0.6;
        let c = SensorConfirmed::from_sensor(&obj, &ego, ms(200), &params()).unwrap();
        // Relative position 0.2 s later: (20, 1) + 0.2·(−10, 2) − (½·(−4)·0.2², 0) = (18.08, 1.4);
        // relative velocity (−10, 2) − (−4·0.2, 0) = (−9.2, 2). Rotated north and placed:
        let r = c.rect();
        assert!(close(r.center, Vec2::new(3.6, 28.08)), "{:?}", r.center);
        assert!(close(r.velocity, Vec2::new(-2.0, 0.8)), "{:?}", r.velocity);
        let n = Vec2::new(-2.0_f32, 0.8).norm();
        assert!(close(r.heading, Vec2::new(-2.0 / n, 0.8 / n)));
        assert!((r.half_length - 0.9).abs() < 1e-6 && (r.half_width - 0.3).abs() < 1e-6);
        assert_eq!((c.id(), c.class()), (3, ObjectClass::Bicycle));
    }

    #[test]
    fn a_sensor_object_too_fast_over_ground_is_out_of_range() {
        // Closing at 160 m/s on an ego at 50 m/s: 110 m/s over ground.
        let ego = ego_at(Vec2::zero(), 50.0);
        let fast = sensor(1, 30.0, 0.0, Vec2::new(-160.0, 0.0));
        let p = params();
        assert_eq!(
            SensorConfirmed::from_sensor(&fast, &ego, ms(0), &p),
            Err(Rejection::OutOfRange)
        );
        let ok = sensor(1, 30.0, 0.0, Vec2::new(-150.0, 0.0));
        assert!(SensorConfirmed::from_sensor(&ok, &ego, ms(0), &p).is_ok());
    }

    #[test]
    fn a_v2x_object_moves_at_constant_velocity_over_its_age() {
        let obj = v2x(1, Vec2::new(30.0, 4.0), Vec2::new(-10.0, 0.0));
        let r = v2x_rect(&obj, ms(300), &params()).unwrap();
        assert!(close(r.center, Vec2::new(27.0, 4.0)), "{:?}", r.center);
        assert!(close(r.heading, Vec2::new(-1.0, 0.0)));
        assert_eq!(r.velocity, obj.velocity);
        assert!((r.half_length - 2.3).abs() < 1e-6 && (r.half_width - 0.9).abs() < 1e-6);
        // Too slow to have a heading of its own: east.
        let slow = v2x(1, Vec2::new(30.0, 4.0), Vec2::new(0.0, 0.2));
        let r = v2x_rect(&slow, ms(0), &params()).unwrap();
        assert_eq!(r.heading, Vec2::new(1.0, 0.0));
    }

    #[test]
    fn the_age_limits_are_inclusive() {
        let p = params();
        let at = |stamp: Instant| check_age(stamp, ms(10_000), &p).map(|_| ());
        assert_eq!(at(ms(9_000)), Ok(()), "exactly max_object_age old");
        assert_eq!(at(Instant::from_micros(8_999_999)), Err(Rejection::Stale));
        assert_eq!(
            at(Instant::from_micros(10_001_000)),
            Ok(()),
            "exactly the skew"
        );
        assert_eq!(at(Instant::from_micros(10_001_001)), Err(Rejection::Future));
        // A future stamp within the skew counts as age zero, not negative.
        assert_eq!(
            check_age(Instant::from_micros(10_000_500), ms(10_000), &p),
            Ok(0.0)
        );
        assert!((check_age(ms(9_700), ms(10_000), &p).unwrap() - 0.3).abs() < 1e-6);
    }

    #[test]
    fn bounds_and_sizes_reject_each_value_on_its_own() {
        let l = 100.0;
        assert_eq!(check_bound(Vec2::new(100.0, 0.0), l), Ok(()));
        assert_eq!(check_bound(Vec2::new(0.0, -100.0), l), Ok(()));
        assert_eq!(check_bound(Vec2::new(60.0, 80.0), l), Ok(()));
        for bad in [
            Vec2::new(100.5, 0.0),
            Vec2::new(0.0, -100.5),
            Vec2::new(80.0, 80.0),
        ] {
            assert_eq!(check_bound(bad, l), Err(Rejection::OutOfRange), "{bad:?}");
        }
        assert_eq!(check_size(30.0_f32, 5.0), Ok(()));
        for (length, width) in [(0.0, 1.0), (1.0, 0.0), (30.5, 1.0), (1.0, 5.5), (-1.0, 1.0)] {
            assert_eq!(
                check_size(length, width),
                Err(Rejection::OutOfRange),
                "{length} × {width}"
            );
        }
    }

    #[test]
    fn a_sensor_object_is_fused_with_the_nearest_v2x_state_within_both_gates() {
        let p = params();
        let ego = ego_at(Vec2::zero(), 0.0);
        // Ego frame: 20 m north, moving west (its left) at 5 m/s.
        let seen = sensor(7, 20.0, 0.0, Vec2::new(0.0, 5.0));
        let fused = |v2x_list: &[V2xObject]| {
            let mut c = Counters::default();
            let scene = understand(ms(0), &ego, v2x_list, &[seen], &p, &mut c);
            assert_eq!(c.total_rejected(), 0);
            let mut ids: heapless::Vec<(u16, bool), MAX_TRACKS> =
                scene.tracks.iter().map(|t| (t.id, t.sources.v2x)).collect();
            ids.sort_unstable();
            ids
        };
        // The sensor object is at (0, 20) moving west at 5 m/s over ground.
        let near = v2x(1, Vec2::new(1.0, 20.0), Vec2::new(-5.0, 0.0));
        let nearer = v2x(2, Vec2::new(0.5, 20.0), Vec2::new(-5.0, 0.0));
        let far = v2x(3, Vec2::new(2.6, 20.0), Vec2::new(-5.0, 0.0));
        let too_fast = v2x(4, Vec2::new(0.0, 20.0), Vec2::new(-8.1, 0.0));
        assert_eq!(&fused(&[near])[..], &[(7, true)][..]);
        assert_eq!(&fused(&[near, nearer])[..], &[(1, true), (7, true)][..]);
        assert_eq!(&fused(&[nearer, near])[..], &[(1, true), (7, true)][..]);
        assert_eq!(&fused(&[far])[..], &[(3, true), (7, false)][..]);
        assert_eq!(&fused(&[too_fast])[..], &[(4, true), (7, false)][..]);
        // Equally near: the first in the list is taken.
        let mirror = v2x(5, Vec2::new(-1.0, 20.0), Vec2::new(-5.0, 0.0));
        assert_eq!(&fused(&[near, mirror])[..], &[(5, true), (7, true)][..]);
        assert_eq!(&fused(&[mirror, near])[..], &[(1, true), (7, true)][..]);
    }

    #[test]
    fn a_v2x_state_is_fused_with_one_sensor_object_at_most() {
        let p = params();
        let ego = ego_at(Vec2::zero(), 0.0);
        let a = sensor(7, 20.0, 0.0, Vec2::zero());
        let b = sensor(8, 20.0, -1.0, Vec2::zero());
        let shared = v2x(1, Vec2::new(0.5, 20.0), Vec2::zero());
        let mut c = Counters::default();
        let scene = understand(ms(0), &ego, &[shared], &[a, b], &p, &mut c);
        let sources: heapless::Vec<(u16, bool), MAX_TRACKS> =
            scene.tracks.iter().map(|t| (t.id, t.sources.v2x)).collect();
        assert_eq!(&sources[..], &[(7, true), (8, false)][..]);
    }

    #[test]
    fn a_full_track_list_drops_the_farthest_from_the_ego() {
        let p = params();
        // Away from the origin, so that distances are measured from the ego.
        let ego = ego_at(Vec2::new(500.0, -300.0), 0.0);
        let at = |k: u16, d: f32| v2x(k, Vec2::new(500.0 + d, -300.0), Vec2::zero());
        let mut list: heapless::Vec<V2xObject, MAX_V2X_OBJECTS> = heapless::Vec::new();
        for k in 0..MAX_V2X_OBJECTS as u16 {
            list.push(at(k, 10.0 + 10.0 * f32::from(k))).unwrap();
        }
        // Sensor objects come first in the track list. The farthest of all is west of the ego,
        // the others east: only distances from the ego give the right order.
        let near = sensor(51, 0.0, -5.0, Vec2::zero());
        let far = sensor(50, 0.0, 95.0, Vec2::zero());
        let mut c = Counters::default();
        let scene = understand(ms(0), &ego, &list, &[near, far], &p, &mut c);
        assert_eq!(c.dropped_at_capacity, 2);
        let mut ids: heapless::Vec<u16, MAX_TRACKS> = scene.tracks.iter().map(|t| t.id).collect();
        ids.sort_unstable();
        // Kept: the near sensor object and the seven nearest V2X (10 … 70 m); dropped: the
        // sensor object at 95 m and the V2X at 80 m.
        assert_eq!(&ids[..], &[0, 1, 2, 3, 4, 5, 6, 51][..]);
        assert_eq!(scene.confirmed.len(), 2, "the AEB keeps both");
    }

    #[test]
    fn at_equal_distance_the_track_already_listed_stays() {
        let p = params();
        let ego = ego_at(Vec2::new(500.0, -300.0), 0.0);
        let east = |k: u16, d: f32| v2x(k, Vec2::new(500.0 + d, -300.0), Vec2::zero());
        // Tracks: 51 (5 m), 52 (70 m south), 0…4 (10 … 50 m east), 5 (70 m east): full.
        let mut list: heapless::Vec<V2xObject, MAX_V2X_OBJECTS> = (0..5u16)
            .map(|k| east(k, 10.0 + 10.0 * f32::from(k)))
            .collect();
        list.push(east(5, 70.0)).unwrap();
        // 6 at 35 m replaces the first of the two farthest (52); 7, 70 m north, ties with the
        // farthest left (5) and is dropped.
        list.push(east(6, 35.0)).unwrap();
        list.push(v2x(7, Vec2::new(500.0, -230.0), Vec2::zero()))
            .unwrap();
        let sensors = [
            sensor(51, 0.0, -5.0, Vec2::zero()),
            sensor(52, -70.0, 0.0, Vec2::zero()),
        ];
        let mut c = Counters::default();
        let scene = understand(ms(0), &ego, &list, &sensors, &p, &mut c);
        assert_eq!(c.dropped_at_capacity, 2);
        let mut ids: heapless::Vec<u16, MAX_TRACKS> = scene.tracks.iter().map(|t| t.id).collect();
        ids.sort_unstable();
        assert_eq!(&ids[..], &[0, 1, 2, 3, 4, 5, 6, 51][..]);
    }

    #[test]
    fn every_rejection_says_what_was_wrong() {
        let cases = [
            (
                Rejection::NonFinite,
                "a position, velocity or size is NaN or infinite",
            ),
            (
                Rejection::OutOfRange,
                "a position, velocity or size is outside its physical range",
            ),
            (Rejection::Stale, "older than max_object_age"),
            (
                Rejection::Future,
                "stamped later than now by more than max_future_skew",
            ),
            (
                Rejection::DuplicateId,
                "its id appears more than once in its list",
            ),
        ];
        for (r, message) in cases {
            assert_eq!(r.to_string(), message);
            let as_error: &dyn core::error::Error = &r;
            assert!(as_error.source().is_none());
        }
    }
}
