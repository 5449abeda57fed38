//! The improved mode's stop-aware prediction (`Params::stop_aware`): an object braking hard
//! enough to stop outside the ego's corridor is no threat. Off in the paper's configuration.
//!
//! Each source keeps the last report of every object it saw ([`History`]); an object's
//! deceleration is the drop of its velocity along its own heading between two reports of
//! the same id with different stamps. Along its own heading, because the ego-motion
//! compensation of a sensor report errs along the *ego's* heading while the brake's jerk
//! ramps (it takes the ego's acceleration as constant over the report's age).

use crate::geometry::{unit_or_none, MovingRect, Vec2};
use crate::params::ValidParams;
use crate::scalar::Real;
use crate::time::Instant;
use heapless::Vec;

/// Whether the mode is built in (the `stop-aware` feature).
pub(crate) const BUILT: bool = cfg!(feature = "stop-aware");

/// The sensor history's capacity: the sensor list's, or none without the feature.
pub(crate) const SENSOR_HISTORY: usize = if BUILT { crate::MAX_SENSOR_OBJECTS } else { 0 };

/// The V2X history's capacity: the V2X list's, or none without the feature.
pub(crate) const V2X_HISTORY: usize = if BUILT { crate::MAX_V2X_OBJECTS } else { 0 };

/// A stated acceleration beyond this (m/s²) is not believed and the reports are compared
/// instead: 16 m/s², the end of the CAM's `LongitudinalAccelerationValue` range (TS 102 894-2)
/// and beyond any car's braking.
pub(crate) const MAX_STATED_ACCEL: f32 = 16.0;

/// Below this speed an object's heading is undefined and it is taken as not braking (m/s).
const MIN_SPEED: f32 = 0.1;

/// Reports further apart than this are not compared (s): the object may have been out of
/// sight in between. CAMs of a slow or standing car come 1 s apart (T_GenCamMax, EN 302 637-2
/// §6.1.3), and a lost one doubles that: at 0.5 s (the first choice, made for a report in
/// every cycle) the deceleration of such a station was never known and the mode ignored it.
const MAX_GAP_S: f32 = 2.5;

/// One object's last report.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Seen<S> {
    pub(crate) id: u16,
    pub(crate) stamp: Instant,
    pub(crate) velocity: Vec2<S>,
    /// `None` until a second report of the object.
    pub(crate) decel: Option<S>,
}

/// The last reports of one source, at most `N` (its list's capacity).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct History<S, const N: usize> {
    seen: Vec<Seen<S>, N>,
}

impl<S: Real, const N: usize> History<S, N> {
    pub(crate) fn new() -> Self {
        History { seen: Vec::new() }
    }

    pub(crate) fn is_empty(&self) -> bool {
        self.seen.is_empty()
    }

    pub(crate) fn clear(&mut self) {
        self.seen.clear();
    }

    /// The deceleration (m/s², > 0 when slowing) of object `id` reported at `stamp` moving at
    /// `velocity`: from its previous report (0 if that one stood still), the previous
    /// estimate for a repeated report; `None` for a new object or one not seen for
    /// [`MAX_GAP_S`], whose deceleration is not known yet.
    pub(crate) fn decel_of(&self, id: u16, stamp: Instant, velocity: Vec2<S>) -> Option<S> {
        let prev = self.seen.iter().find(|s| s.id == id)?;
        if stamp == prev.stamp {
            return prev.decel;
        }
        let gap = stamp.seconds_since(prev.stamp);
        if !(gap > 0.0 && gap <= MAX_GAP_S) {
            return None;
        }
        Some(match unit_or_none(prev.velocity, S::from_f32(MIN_SPEED)) {
            Some(heading) => (prev.velocity - velocity).dot(heading) / S::from_f32(gap),
            None => S::zero(),
        })
    }

    /// Replaces the reports with this cycle's; those beyond the capacity are dropped.
    pub(crate) fn replace(&mut self, now: impl Iterator<Item = Seen<S>>) {
        self.seen.clear();
        for s in now {
            if self.seen.push(s).is_err() {
                break;
            }
        }
    }

    /// This cycle's reports at `now`, and then, as room allows, the earlier ones of objects
    /// missing from this cycle whose report is at most [`MAX_GAP_S`] old: an object rejected
    /// for a few cycles (a CAM past `max_object_age` until the next arrives) keeps its history,
    /// so that its next report is compared rather than taken for a first one.
    pub(crate) fn update(&mut self, now: Instant, current: impl Iterator<Item = Seen<S>>) {
        let before = core::mem::take(&mut self.seen);
        self.replace(current);
        for old in before.iter() {
            let missing = !self.seen.iter().any(|s| s.id == old.id);
            let gap = now.seconds_since(old.stamp);
            if missing && gap <= MAX_GAP_S && self.seen.push(*old).is_err() {
                break;
            }
        }
    }
}

/// Whether the stop-aware mode takes `obj` for no threat in this cycle: its deceleration is
/// not known yet (its first report: it waits for the second, one cycle), or it is braking at
/// `decel` to rest clear of the ego's corridor (its path, `ego`'s half width plus the margin
/// either side) and is outside it now, on the same side. Always `false` with the mode off.
pub(crate) fn no_threat<S: Real>(
    ego: &MovingRect<S>,
    obj: &MovingRect<S>,
    decel: Option<S>,
    params: &ValidParams<S>,
) -> bool {
    let mode = &params.raw.stop_aware;
    if !(BUILT && mode.enabled) {
        return false;
    }
    let Some(decel) = decel else {
        return true;
    };
    stops_clear(ego, obj, decel, params)
}

/// Whether `obj`, decelerating at `decel`, comes to rest clear of the ego's corridor and is
/// outside it now, on the same side (see [`no_threat`]).
pub(crate) fn stops_clear<S: Real>(
    ego: &MovingRect<S>,
    obj: &MovingRect<S>,
    decel: S,
    params: &ValidParams<S>,
) -> bool {
    let mode = &params.raw.stop_aware;
    if !(BUILT && mode.enabled) || decel < S::from_f32(mode.min_decel) {
        return false;
    }
    let Some(dir) = unit_or_none(obj.velocity, S::from_f32(MIN_SPEED)) else {
        return false;
    };
    let stop = obj.center + dir * (obj.velocity.norm_sq() / (S::from_f32(2.0) * decel));
    let n = ego.heading.perp();
    let reach = obj.half_extent_along(n) + ego.half_width + S::from_f32(mode.corridor_margin);
    let (now_off, stop_off) = ((obj.center - ego.center).dot(n), (stop - ego.center).dot(n));
    let same_side = (now_off > S::zero()) == (stop_off > S::zero());
    same_side && now_off.abs() > reach && stop_off.abs() > reach
}

#[cfg(all(test, feature = "stop-aware"))]
mod tests {
    use super::*;

    #[test]
    fn an_object_missing_for_a_while_keeps_its_history_for_its_next_report() {
        let seen = |id, ms, vx: f32| Seen {
            id,
            stamp: Instant::from_millis(ms),
            velocity: Vec2::new(vx, 0.0),
            decel: Some(0.0),
        };
        let mut h: History<f32, 4> = History::new();
        h.update(
            Instant::from_millis(0),
            [seen(1, 0, -8.0), seen(2, 0, -5.0)].into_iter(),
        );
        // Object 1 rejected (too old) from 1.0 s to 1.3 s: its report of 0 s is kept.
        h.update(
            Instant::from_millis(1100),
            [seen(2, 1000, -5.0)].into_iter(),
        );
        let d = h.decel_of(1, Instant::from_millis(1000), Vec2::new(-7.0, 0.0));
        assert!(d.is_some_and(|d| (d - 1.0).abs() < 1e-4), "{d:?}");
        // Past the longest gap compared, it is forgotten.
        h.update(
            Instant::from_millis(2600),
            [seen(2, 2600, -5.0)].into_iter(),
        );
        assert_eq!(
            h.decel_of(1, Instant::from_millis(2600), Vec2::new(-7.0, 0.0)),
            None
        );
    }

    use crate::params::{Params, StopAware};

    fn params(enabled: bool) -> ValidParams<f32> {
        let p = Params {
            stop_aware: StopAware {
                enabled,
                ..StopAware::default()
            },
            ..Params::default()
        };
        p.validate().unwrap()
    }

    fn rect(x: f32, y: f32, vx: f32, vy: f32) -> MovingRect<f32> {
        let v = Vec2::new(vx, vy);
        MovingRect {
            center: Vec2::new(x, y),
            heading: unit_or_none(v, 0.1).unwrap_or(Vec2::new(1.0, 0.0)),
            half_length: 2.3,
            half_width: 0.9,
            velocity: v,
        }
    }

    #[test]
    fn an_object_stopping_beside_the_path_is_clear_and_one_stopping_in_it_is_not() {
        let p = params(true);
        let ego = rect(0.0, -20.0, 0.0, 15.0);
        // Westbound at 8 m/s, 20 m east of the path: at 3 m/s² it stops after 10.7 m, its
        // centre 9.3 m east (clear); at 1.5 m/s² after 21.3 m, in the path (not clear).
        let car = rect(20.0, 0.0, -8.0, 0.0);
        assert!(stops_clear(&ego, &car, 3.0, &p));
        assert!(!stops_clear(&ego, &car, 1.5, &p));
        // Not braking enough to count, or the mode off: never clear.
        assert!(!stops_clear(&ego, &car, 0.5, &p));
        assert!(!stops_clear(&ego, &car, 3.0, &params(false)));
        // Already in the corridor: not clear, however it brakes.
        assert!(!stops_clear(&ego, &rect(1.0, 0.0, -8.0, 0.0), 9.0, &p));
        // Standing: its heading is unknown, its constant-velocity prediction is exact.
        assert!(!stops_clear(&ego, &rect(20.0, 0.0, 0.0, 0.0), 9.0, &p));
    }

    #[test]
    fn deceleration_is_measured_along_the_objects_own_heading() {
        let mut h: History<f32, 4> = History::new();
        let t0 = Instant::from_millis(0);
        assert_eq!(h.decel_of(1, t0, Vec2::new(-8.0, 0.0)), None);
        h.replace(
            [Seen {
                id: 1,
                stamp: t0,
                velocity: Vec2::new(-8.0, 0.0),
                decel: None,
            }]
            .into_iter(),
        );
        let t1 = Instant::from_millis(100);
        // 0.3 m/s slower along its heading in 0.1 s, plus an error across it: 3 m/s².
        let d = h.decel_of(1, t1, Vec2::new(-7.7, 0.9)).unwrap();
        assert!((d - 3.0).abs() < 1e-4, "{d}");
        // A repeated report keeps the previous estimate; an unknown id or a long gap is 0.
        assert_eq!(h.decel_of(2, t1, Vec2::new(-7.7, 0.0)), None);
        // A CAM 1 s later (T_GenCamMax) is still compared; one after a gap of 2.5 s is not.
        let late = h.decel_of(1, Instant::from_millis(1000), Vec2::new(-7.0, 0.0));
        assert!(late.is_some_and(|d| (d - 1.0).abs() < 1e-4), "{late:?}");
        assert_eq!(
            h.decel_of(1, Instant::from_millis(2600), Vec2::new(-1.0, 0.0)),
            None
        );
        h.replace(
            [Seen {
                id: 1,
                stamp: t1,
                velocity: Vec2::new(-7.7, 0.0),
                decel: Some(3.0),
            }]
            .into_iter(),
        );
        assert_eq!(h.decel_of(1, t1, Vec2::new(-7.7, 0.0)), Some(3.0));
        // With the mode on, an object of unknown deceleration waits for its second report.
        let ego = rect(0.0, -20.0, 0.0, 15.0);
        let car = rect(20.0, 0.0, -8.0, 0.0);
        assert!(no_threat(&ego, &car, None, &params(true)));
        assert!(!no_threat(&ego, &car, None, &params(false)));
        assert!(!no_threat(&ego, &car, Some(0.0), &params(true)));
        assert!(!h.is_empty());
        h.clear();
        assert!(h.is_empty());
    }
}
