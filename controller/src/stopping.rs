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

/// The last reports of one source, at most `N` (its list's capacity), and this cycle's as
/// they are recorded: two lists that swap roles at [`History::commit`], so that no list of
/// reports is copied in a step (on the M4F a copy of one costs hundreds of instructions).
#[derive(Clone, Debug)]
pub(crate) struct History<S, const N: usize> {
    lists: [Vec<Seen<S>, N>; 2],
    /// Whether the second of `lists` holds the last reports (else the first); the other
    /// takes this cycle's.
    last_is_second: bool,
}

/// Equal when the last reports and this cycle's recorded ones are, whichever list holds them.
impl<S: PartialEq, const N: usize> PartialEq for History<S, N> {
    fn eq(&self, other: &Self) -> bool {
        self.last() == other.last() && self.recording() == other.recording()
    }
}

/// The element of `list` that `is` picks, with its index, looked for at `hint` first: the
/// lists of consecutive cycles mostly keep their order, so a lookup is one comparison rather
/// than a scan. Only for lists whose ids are unique (the scene rejects a repeated id, the
/// histories hold one report per id), where the first match is the only one.
pub(crate) fn find_hinted<T>(
    list: &[T],
    hint: usize,
    is: impl Fn(&T) -> bool,
) -> Option<(usize, &T)> {
    match list.get(hint) {
        Some(x) if is(x) => Some((hint, x)),
        _ => list.iter().enumerate().find(|(_, x)| is(x)),
    }
}

/// Whether a report stamped `earlier` may still be compared with one stamped `later`: at most
/// [`MAX_GAP_S`] apart (in whole microseconds, as the stamps are, without a float).
fn within_gap(later: Instant, earlier: Instant) -> bool {
    const MAX_GAP_US: i64 = (MAX_GAP_S as f64 * 1.0e6) as i64;
    later.micros().saturating_sub(earlier.micros()) <= MAX_GAP_US
}

impl<S, const N: usize> History<S, N> {
    /// The last cycle's reports.
    fn last(&self) -> &Vec<Seen<S>, N> {
        let [first, second] = &self.lists;
        if self.last_is_second {
            second
        } else {
            first
        }
    }

    /// This cycle's reports, recorded so far.
    fn recording(&self) -> &Vec<Seen<S>, N> {
        let [first, second] = &self.lists;
        if self.last_is_second {
            first
        } else {
            second
        }
    }

    fn recording_mut(&mut self) -> &mut Vec<Seen<S>, N> {
        let [first, second] = &mut self.lists;
        if self.last_is_second {
            first
        } else {
            second
        }
    }
}

impl<S: Real, const N: usize> History<S, N> {
    pub(crate) fn new() -> Self {
        History {
            lists: [Vec::new(), Vec::new()],
            last_is_second: false,
        }
    }

    pub(crate) fn is_empty(&self) -> bool {
        self.last().is_empty() && self.recording().is_empty()
    }

    pub(crate) fn clear(&mut self) {
        self.lists[0].clear();
        self.lists[1].clear();
    }

    /// The deceleration (m/s², > 0 when slowing) of object `id` reported at `stamp` moving at
    /// `velocity`: from its previous report (0 if that one stood still), the previous
    /// estimate for a repeated report; `None` for a new object or one not seen for
    /// [`MAX_GAP_S`], whose deceleration is not known yet.
    pub(crate) fn decel_of(&self, id: u16, stamp: Instant, velocity: Vec2<S>) -> Option<S> {
        // Asked in the order this cycle's reports are recorded: at the same place last time.
        let (_, prev) = find_hinted(self.last(), self.recording().len(), |s| s.id == id)?;
        if stamp == prev.stamp {
            return prev.decel;
        }
        if !(stamp > prev.stamp && within_gap(stamp, prev.stamp)) {
            return None;
        }
        let gap = stamp.seconds_since(prev.stamp);
        Some(match unit_or_none(prev.velocity, S::from_f32(MIN_SPEED)) {
            Some(heading) => (prev.velocity - velocity).dot(heading) / S::from_f32(gap),
            None => S::zero(),
        })
    }

    /// Records this cycle's report of one object; those beyond the capacity are dropped.
    pub(crate) fn record(&mut self, seen: Seen<S>) {
        let _ = self.recording_mut().push(seen);
    }

    /// Ends the cycle at `now`: this cycle's reports become the last ones, followed, as room
    /// allows, by the earlier ones of objects missing from this cycle whose report is at
    /// most [`MAX_GAP_S`] old: an object rejected for a few cycles (a CAM past
    /// `max_object_age` until the next arrives) keeps its history, so that its next report
    /// is compared rather than taken for a first one.
    ///
    /// Not inlined: both sources' histories are of one type, so the step carries one copy.
    #[inline(never)]
    pub(crate) fn commit(&mut self, now: Instant) {
        let [first, second] = &mut self.lists;
        let (before, current) = if self.last_is_second {
            (second, first)
        } else {
            (first, second)
        };
        for (j, old) in before.iter().enumerate() {
            if current.is_full() {
                break;
            }
            let missing = find_hinted(current, j, |s| s.id == old.id).is_none();
            if missing && within_gap(now, old.stamp) {
                let _ = current.push(*old);
            }
        }
        before.clear();
        self.last_is_second = !self.last_is_second;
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
    fn a_hinted_lookup_finds_what_a_scan_finds() {
        let ids = [7u16, 3, 9, 4];
        for hint in 0..6 {
            for id in [7u16, 3, 9, 4, 5] {
                let scan = ids.iter().enumerate().find(|(_, &x)| x == id);
                assert_eq!(find_hinted(&ids, hint, |&x| x == id), scan, "{hint} {id}");
            }
        }
    }

    #[test]
    fn recording_reads_the_last_cycle_and_commit_swaps() {
        let seen = |id, ms| Seen {
            id,
            stamp: Instant::from_millis(ms),
            velocity: Vec2::new(-8.0_f32, 0.0),
            decel: Some(0.0),
        };
        let mut h: History<f32, 2> = History::new();
        h.record(seen(1, 0));
        // Recorded, not yet the last cycle's: nothing to compare with.
        assert_eq!(
            h.decel_of(1, Instant::from_millis(10), Vec2::new(-8.0, 0.0)),
            None
        );
        h.commit(Instant::from_millis(0));
        h.record(seen(2, 10));
        h.record(seen(3, 10));
        // Beyond the capacity: dropped.
        h.record(seen(4, 10));
        assert!(h
            .decel_of(1, Instant::from_millis(10), Vec2::new(-8.0, 0.0))
            .is_some());
        h.commit(Instant::from_millis(10));
        // Full with this cycle's two: object 1's older report is not kept.
        assert_eq!(
            h.decel_of(1, Instant::from_millis(20), Vec2::new(-8.0, 0.0)),
            None
        );
        assert!(h
            .decel_of(3, Instant::from_millis(20), Vec2::new(-8.0, 0.0))
            .is_some());
        let mut g: History<f32, 2> = History::new();
        g.record(seen(2, 10));
        g.record(seen(3, 10));
        g.commit(Instant::from_millis(10));
        // Equal whichever of the two lists holds the reports.
        assert_eq!(h, g);
    }

    #[test]
    fn an_object_missing_for_a_while_keeps_its_history_for_its_next_report() {
        let seen = |id, ms, vx: f32| Seen {
            id,
            stamp: Instant::from_millis(ms),
            velocity: Vec2::new(vx, 0.0),
            decel: Some(0.0),
        };
        let mut h: History<f32, 4> = History::new();
        h.record(seen(1, 0, -8.0));
        h.record(seen(2, 0, -5.0));
        h.commit(Instant::from_millis(0));
        // Object 1 rejected (too old) from 1.0 s to 1.3 s: its report of 0 s is kept.
        h.record(seen(2, 1000, -5.0));
        h.commit(Instant::from_millis(1100));
        let d = h.decel_of(1, Instant::from_millis(1000), Vec2::new(-7.0, 0.0));
        assert!(d.is_some_and(|d| (d - 1.0).abs() < 1e-4), "{d:?}");
        // Past the longest gap compared, it is forgotten.
        h.record(seen(2, 2600, -5.0));
        h.commit(Instant::from_millis(2600));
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
        h.record(Seen {
            id: 1,
            stamp: t0,
            velocity: Vec2::new(-8.0, 0.0),
            decel: None,
        });
        h.commit(t0);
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
        h.record(Seen {
            id: 1,
            stamp: t1,
            velocity: Vec2::new(-7.7, 0.0),
            decel: Some(3.0),
        });
        h.commit(t1);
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
