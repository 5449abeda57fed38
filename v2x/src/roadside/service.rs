//! The collective perception service of the RSU: when a CPM is generated and which perceived
//! objects it carries (ETSI TS 103 324 v2.1.1 §6.1.2, as Artery's `CpService` reads it), and
//! the objects' ids.
//!
//! - Generation is checked every `check_ms` (the first check on a slot drawn from the seed).
//!   A CPM is generated at a check when at least `min_interval_ms` (T_GenCpmMin) has passed
//!   since the last one and (a) an object qualifies for inclusion, or (b) the sensor
//!   information container is due (`sensor_info_interval_ms` since it was last sent), or
//!   (c) `max_interval_ms` (T_GenCpmMax) has passed: then it goes with the qualifying
//!   objects only, possibly none (the standard includes objects only by the rules below).
//! - An object qualifies when it has not been included yet, or since its last inclusion
//!   its measured centre moved more than `position_delta_m`, its measured speed changed by
//!   more than `speed_delta_mps`, its heading by at least `heading_delta_deg`, or its last
//!   inclusion is `object_max_interval_ms` or more ago.
//! - VRUs (pedestrians, cyclists): when one qualifies, every VRU the sensor has goes along
//!   (the standard's rule for objects of the VRU class, which keeps VRU groups together).
//! - At most [`MAX_PERCEIVED_OBJECTS`] objects per CPM (no segmentation): those included
//!   longest ago first, new ones first of all; the rest wait for the next CPM (counted).
//! - Object ids are drawn at random (seeded, [`crate::rng::Stream::RsuIds`]) when a track
//!   first reaches the service, kept while the track lives, and not reused for
//!   `id_hold_off_ms` after the track is dropped (so a receiver cannot confuse a new object
//!   with an old one). Random rather than sequential ids: an **assumption** for a privacy
//!   minded implementation (TS 103 324 v2.1.1 leaves the assignment to the implementation).
//! - Redundancy mitigation (`omit_cam_senders`): objects that send their own CAMs are left
//!   out, the "self-announcement" rule of ETSI TR 103 562 v2.1.1 §4.5 (optional in the
//!   standard; off by default, see [`super::ServiceConfig`]).

use super::sensor::{angle_diff_deg, Frame, Perceived};
use super::ServiceConfig;
use crate::cpm::MAX_PERCEIVED_OBJECTS;
use crate::rng::Rng;
use rand::RngExt as _;
use std::collections::VecDeque;

/// Why an object went into a CPM.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Reason {
    /// Never included before.
    New,
    /// Moved more than the position delta.
    Moved,
    /// Changed speed by more than the speed delta.
    Speed,
    /// Turned by at least the heading delta.
    Heading,
    /// Last included the object maximum interval ago or more.
    Time,
    /// A VRU going along with another VRU that qualified.
    Vru,
}

/// One object a CPM carries.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Selected {
    /// Its CPM object id.
    pub object_id: u16,
    /// What the sensor has of it.
    pub perceived: Perceived,
    /// Why it goes.
    pub reason: Reason,
}

/// What one CPM is to carry.
#[derive(Clone, Debug, PartialEq)]
pub struct Selection {
    /// The perceived objects (at most [`MAX_PERCEIVED_OBJECTS`]).
    pub objects: Vec<Selected>,
    /// Whether the sensor information container goes.
    pub sensor_info: bool,
}

/// Counters of the service.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ServiceCounters {
    /// CPMs generated.
    pub cpms: u32,
    /// Objects included, over all CPMs.
    pub objects: u32,
    /// CPMs that carried the sensor information container.
    pub sensor_info: u32,
    /// Qualifying objects left for a later CPM because one CPM was full.
    pub deferred: u32,
    /// Perceived objects left out because they send CAMs (redundancy mitigation), counted
    /// once per sensor frame that had them.
    pub omitted: u32,
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct Inclusion {
    at_us: i64,
    center: [f64; 2],
    speed: f64,
    heading_deg: f64,
}

#[derive(Clone, Copy, Debug)]
struct Object {
    perceived: Perceived,
    object_id: u16,
    last: Option<Inclusion>,
}

/// The service's object ids: random, unique among live objects, held off after release.
#[derive(Clone, Debug)]
pub struct IdPool {
    rng: Rng,
    hold_off_us: i64,
    in_use: Vec<u16>,
    released: VecDeque<(u16, i64)>,
}

impl IdPool {
    /// A pool drawing from `rng`, holding a released id back for `hold_off_ms`.
    pub fn new(rng: Rng, hold_off_ms: i64) -> IdPool {
        IdPool {
            rng,
            hold_off_us: hold_off_ms.max(0) * 1000,
            in_use: Vec::new(),
            released: VecDeque::new(),
        }
    }

    /// A fresh id at `now_us`: not in use, not released within the hold-off.
    pub fn take(&mut self, now_us: i64) -> u16 {
        let hold = self.hold_off_us;
        self.released.retain(|&(_, t)| now_us - t < hold);
        let free = |id: u16, pool: &IdPool| {
            !pool.in_use.contains(&id) && !pool.released.iter().any(|&(r, _)| r == id)
        };
        // Live and held ids are a few dozen of 65 536: a draw is nearly always free.
        let mut id = None;
        for _ in 0..64 {
            let c = self.rng.random::<u16>();
            if free(c, self) {
                id = Some(c);
                break;
            }
        }
        let id = id
            .or_else(|| (0..=u16::MAX).find(|&c| free(c, self)))
            .unwrap_or(0);
        self.in_use.push(id);
        id
    }

    /// `id` is no longer used, from `now_us`.
    pub fn release(&mut self, id: u16, now_us: i64) {
        self.in_use.retain(|&u| u != id);
        self.released.push_back((id, now_us));
    }
}

/// The collective perception service.
#[derive(Clone, Debug)]
pub struct Service {
    cfg: ServiceConfig,
    check_us: i64,
    next_check_us: i64,
    last_cpm_us: Option<i64>,
    last_sensor_info_us: Option<i64>,
    objects: Vec<Object>,
    ids: IdPool,
    counters: ServiceCounters,
}

impl Service {
    /// The service of `cfg`, first checking at `first_check_ms`, its ids from `ids`.
    pub fn new(cfg: &ServiceConfig, first_check_ms: i64, ids: Rng) -> Service {
        Service {
            cfg: *cfg,
            check_us: cfg.check_ms.max(10) * 1000,
            next_check_us: first_check_ms.max(0) * 1000,
            last_cpm_us: None,
            last_sensor_info_us: None,
            objects: Vec::new(),
            ids: IdPool::new(ids, cfg.id_hold_off_ms),
            counters: ServiceCounters::default(),
        }
    }

    /// The counters so far.
    pub fn counters(&self) -> ServiceCounters {
        self.counters
    }

    /// The object id of the sensor's track `track`, while the service has it.
    pub fn object_id(&self, track: u64) -> Option<u16> {
        self.objects
            .iter()
            .find(|o| o.perceived.track == track)
            .map(|o| o.object_id)
    }

    /// The sensor's newest frame reached the service at `now_us`: its objects replace the
    /// old ones (a track's id and inclusion history go on; a dropped track's id is
    /// released).
    pub fn update(&mut self, frame: &Frame, now_us: i64) {
        let mut next = Vec::with_capacity(frame.objects.len());
        for p in &frame.objects {
            if self.cfg.omit_cam_senders && p.cam_station.is_some() {
                self.counters.omitted += 1;
                continue;
            }
            let old = self
                .objects
                .iter()
                .position(|o| o.perceived.track == p.track);
            let o = match old {
                Some(i) => {
                    let mut o = self.objects.swap_remove(i);
                    o.perceived = *p;
                    o
                }
                None => Object {
                    perceived: *p,
                    object_id: self.ids.take(now_us),
                    last: None,
                },
            };
            next.push(o);
        }
        for gone in std::mem::replace(&mut self.objects, next) {
            self.ids.release(gone.object_id, now_us);
        }
    }

    /// Check `now_us`: the CPM to generate now, if one is due.
    pub fn poll(&mut self, now_us: i64) -> Option<Selection> {
        if now_us < self.next_check_us {
            return None;
        }
        while self.next_check_us <= now_us {
            self.next_check_us += self.check_us;
        }
        let ms = |x: i64| x * 1000;
        if let Some(last) = self.last_cpm_us {
            if now_us - last < ms(self.cfg.min_interval_ms) {
                return None;
            }
        }
        let mut chosen: Vec<(usize, Reason)> = self
            .objects
            .iter()
            .enumerate()
            .filter_map(|(i, o)| Some((i, self.reason(o, now_us)?)))
            .collect();
        if chosen
            .iter()
            .any(|&(i, _)| self.objects.get(i).is_some_and(|o| is_vru(&o.perceived)))
        {
            for (i, o) in self.objects.iter().enumerate() {
                if is_vru(&o.perceived) && !chosen.iter().any(|&(j, _)| j == i) {
                    chosen.push((i, Reason::Vru));
                }
            }
        }
        let sensor_due = self
            .last_sensor_info_us
            .is_none_or(|t| now_us - t >= ms(self.cfg.sensor_info_interval_ms));
        let max_due = self
            .last_cpm_us
            .is_none_or(|t| now_us - t >= ms(self.cfg.max_interval_ms));
        if chosen.is_empty() && !sensor_due && !max_due {
            return None;
        }
        // Full: new objects first, then those included longest ago.
        let last_at = |i: usize| {
            self.objects
                .get(i)
                .and_then(|o| o.last)
                .map_or(i64::MIN, |l| l.at_us)
        };
        chosen.sort_by_key(|&(i, _)| (last_at(i), i));
        if chosen.len() > MAX_PERCEIVED_OBJECTS {
            self.counters.deferred += (chosen.len() - MAX_PERCEIVED_OBJECTS) as u32;
            chosen.truncate(MAX_PERCEIVED_OBJECTS);
        }
        let mut objects = Vec::with_capacity(chosen.len());
        for (i, reason) in chosen {
            let Some(o) = self.objects.get_mut(i) else {
                continue;
            };
            let p = o.perceived;
            o.last = Some(Inclusion {
                at_us: now_us,
                center: p.center,
                speed: p.speed_mps(),
                heading_deg: p.heading_deg,
            });
            objects.push(Selected {
                object_id: o.object_id,
                perceived: p,
                reason,
            });
        }
        objects.sort_by_key(|s| s.perceived.track);
        self.last_cpm_us = Some(now_us);
        if sensor_due {
            self.last_sensor_info_us = Some(now_us);
            self.counters.sensor_info += 1;
        }
        self.counters.cpms += 1;
        self.counters.objects += objects.len() as u32;
        Some(Selection {
            objects,
            sensor_info: sensor_due,
        })
    }

    /// Why `o` qualifies for inclusion at `now_us`, if it does.
    fn reason(&self, o: &Object, now_us: i64) -> Option<Reason> {
        let Some(last) = o.last else {
            return Some(Reason::New);
        };
        let p = &o.perceived;
        let c = &self.cfg;
        let moved = (p.center[0] - last.center[0]).hypot(p.center[1] - last.center[1]);
        if moved > c.position_delta_m {
            Some(Reason::Moved)
        } else if (p.speed_mps() - last.speed).abs() > c.speed_delta_mps {
            Some(Reason::Speed)
        } else if angle_diff_deg(p.heading_deg, last.heading_deg) >= c.heading_delta_deg {
            Some(Reason::Heading)
        } else if now_us - last.at_us >= c.object_max_interval_ms * 1000 {
            Some(Reason::Time)
        } else {
            None
        }
    }
}

/// Whether a perceived object is a VRU (TrafficParticipantType 1 pedestrian, 2 cyclist,
/// 3 moped, 4 motorcycle count as VRUs in TS 103 300; here pedestrians and cyclists).
pub fn is_vru(p: &Perceived) -> bool {
    matches!(p.participant_type, 1 | 2)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{stream, Stream};
    use crate::roadside::sensor::Source;

    fn service(cfg: ServiceConfig) -> Service {
        Service::new(&cfg, 0, stream(1, Stream::RsuIds))
    }

    fn object(track: u64, participant_type: u8, center: [f64; 2]) -> Perceived {
        Perceived {
            track,
            source: Source::Target(track as u32),
            detected: true,
            measured_us: 0,
            center,
            velocity: [5.0, 0.0],
            heading_deg: 0.0,
            sigma_m: 0.3,
            length_m: 4.6,
            width_m: 1.8,
            participant_type,
            cam_station: None,
            first_us: 0,
            quality: 15,
        }
    }

    fn frame(t_us: i64, objects: &[Perceived]) -> Frame {
        Frame {
            measured_us: t_us,
            delivered_us: t_us,
            objects: objects.to_vec(),
        }
    }

    /// Feeds `objects` at `t_ms` and polls: the reasons of the CPM's objects by track, or
    /// `None` without a CPM.
    fn at(s: &mut Service, t_ms: i64, objects: &[Perceived]) -> Option<Vec<(u64, Reason)>> {
        s.update(&frame(t_ms * 1000, objects), t_ms * 1000);
        let sel = s.poll(t_ms * 1000)?;
        Some(
            sel.objects
                .iter()
                .map(|o| (o.perceived.track, o.reason))
                .collect(),
        )
    }

    #[test]
    fn each_inclusion_rule_triggers_above_its_threshold_and_not_below() {
        let base = object(1, 5, [10.0, 0.0]);
        type Change = fn(&mut Perceived);
        let cases: [(Change, Change, Reason); 3] = [
            (
                |p| p.center[0] += 4.01,
                |p| p.center[0] += 3.99,
                Reason::Moved,
            ),
            (
                |p| p.velocity = [5.51, 0.0],
                |p| p.velocity = [5.49, 0.0],
                Reason::Speed,
            ),
            (
                |p| p.heading_deg = 4.0,
                |p| p.heading_deg = 3.9,
                Reason::Heading,
            ),
        ];
        for (above, below, reason) in cases {
            let mut s = service(ServiceConfig::default());
            assert_eq!(at(&mut s, 0, &[base]), Some(vec![(1, Reason::New)]));
            // 100 ms later: unchanged, not due: no CPM at all.
            assert_eq!(at(&mut s, 100, &[base]), None);
            let mut small = base;
            below(&mut small);
            assert_eq!(at(&mut s, 200, &[small]), None, "{reason:?} below");
            let mut big = base;
            above(&mut big);
            assert_eq!(at(&mut s, 300, &[big]), Some(vec![(1, reason)]));
        }
        // Heading compares the short way round: 358° → 2° is 4°.
        let mut s = service(ServiceConfig::default());
        let north = Perceived {
            heading_deg: 358.0,
            ..base
        };
        at(&mut s, 0, &[north]);
        let turned = Perceived {
            heading_deg: 2.0,
            ..base
        };
        assert_eq!(at(&mut s, 100, &[turned]), Some(vec![(1, Reason::Heading)]));
    }

    #[test]
    fn an_unchanged_object_goes_again_after_the_object_maximum_interval() {
        let cfg = ServiceConfig {
            object_max_interval_ms: 500,
            ..ServiceConfig::default()
        };
        let mut s = service(cfg);
        let o = object(1, 5, [10.0, 0.0]);
        assert_eq!(at(&mut s, 0, &[o]), Some(vec![(1, Reason::New)]));
        for t in (100..500).step_by(100) {
            assert_eq!(at(&mut s, t, &[o]), None, "{t}");
        }
        assert_eq!(at(&mut s, 500, &[o]), Some(vec![(1, Reason::Time)]));
    }

    #[test]
    fn when_one_vru_qualifies_every_vru_goes_and_vehicles_do_not() {
        let mut s = service(ServiceConfig::default());
        let (a, b, car) = (
            object(1, 2, [10.0, 0.0]),
            object(2, 2, [20.0, 0.0]),
            object(3, 5, [30.0, 0.0]),
        );
        let new = Some(vec![(1, Reason::New), (2, Reason::New), (3, Reason::New)]);
        assert_eq!(at(&mut s, 0, &[a, b, car]), new);
        let moved = Perceived {
            center: [15.0, 0.0],
            ..a
        };
        assert_eq!(
            at(&mut s, 100, &[moved, b, car]),
            Some(vec![(1, Reason::Moved), (2, Reason::Vru)])
        );
        // A vehicle that qualifies takes no VRU along.
        let car_moved = Perceived {
            center: [35.0, 0.0],
            ..car
        };
        assert_eq!(
            at(&mut s, 200, &[moved, b, car_moved]),
            Some(vec![(3, Reason::Moved)])
        );
    }

    #[test]
    fn cpms_keep_the_minimum_interval_and_come_at_least_every_maximum_interval() {
        let cfg = ServiceConfig {
            min_interval_ms: 300,
            ..ServiceConfig::default()
        };
        let mut s = service(cfg);
        // An object that moves 5 m per 100 ms qualifies at every check.
        let mut sent = Vec::new();
        for k in 0..30 {
            let o = object(1, 5, [5.0 * k as f64, 0.0]);
            if at(&mut s, k * 100, &[o]).is_some() {
                sent.push(k * 100);
            }
        }
        assert_eq!(
            sent,
            (0..30).step_by(3).map(|k| k * 100).collect::<Vec<_>>()
        );
        // With nothing to say: one CPM per maximum interval, without objects, each with
        // the sensor information container (due every second).
        let mut s = service(ServiceConfig::default());
        let mut empty = Vec::new();
        for t in (0..5000).step_by(100) {
            s.update(&frame(t * 1000, &[]), t * 1000);
            if let Some(sel) = s.poll(t * 1000) {
                assert!(sel.objects.is_empty() && sel.sensor_info);
                empty.push(t);
            }
        }
        assert_eq!(empty, vec![0, 1000, 2000, 3000, 4000]);
    }

    #[test]
    fn redundancy_mitigation_leaves_out_cam_senders_only_when_asked() {
        let sender = Perceived {
            cam_station: Some(100),
            ..object(1, 5, [10.0, 0.0])
        };
        let silent = object(2, 2, [20.0, 0.0]);
        let mut off = service(ServiceConfig::default());
        assert_eq!(
            at(&mut off, 0, &[sender, silent]),
            Some(vec![(1, Reason::New), (2, Reason::New)])
        );
        let mut on = service(ServiceConfig {
            omit_cam_senders: true,
            ..ServiceConfig::default()
        });
        assert_eq!(
            at(&mut on, 0, &[sender, silent]),
            Some(vec![(2, Reason::New)])
        );
        assert_eq!(on.counters().omitted, 1);
    }

    #[test]
    fn a_full_cpm_takes_new_objects_first_and_defers_the_rest() {
        let mut s = service(ServiceConfig::default());
        let many: Vec<Perceived> = (0..20).map(|k| object(k, 5, [k as f64, 0.0])).collect();
        let first = at(&mut s, 0, &many).unwrap_or_default();
        assert_eq!(first.len(), MAX_PERCEIVED_OBJECTS);
        assert_eq!(s.counters().deferred, 4);
        // The four left out go first next time (never included: new).
        let next = at(&mut s, 100, &many).unwrap_or_default();
        let tracks: Vec<u64> = next.iter().map(|(t, _)| *t).collect();
        assert_eq!(tracks, vec![16, 17, 18, 19]);
    }

    #[test]
    fn object_ids_are_unique_and_not_reused_within_the_hold_off() {
        // Track ids persist: the same track keeps its object id.
        let mut s = service(ServiceConfig::default());
        let o = object(1, 5, [10.0, 0.0]);
        s.update(&frame(0, &[o]), 0);
        let id = s.object_id(1);
        s.update(&frame(100_000, &[o]), 100_000);
        assert_eq!(s.object_id(1), id);
        // A crowded pool (thousands live of 65 536, churning) collides often, so the
        // uniqueness and hold-off checks are exercised.
        let hold_ms = 5_000;
        let mut pool = IdPool::new(stream(3, Stream::RsuIds), hold_ms);
        let mut live: VecDeque<u16> = VecDeque::new();
        let mut released: Vec<(u16, i64)> = Vec::new();
        for k in 0..20_000i64 {
            let now = k * 1000;
            let id = pool.take(now);
            assert!(!live.contains(&id), "{id} live");
            assert!(
                !released
                    .iter()
                    .any(|&(r, t)| r == id && now - t < hold_ms * 1000),
                "{id} reused within the hold-off at {now}"
            );
            live.push_back(id);
            if live.len() > 3000 {
                if let Some(old) = live.pop_front() {
                    pool.release(old, now);
                    released.push((old, now));
                }
            }
            released.retain(|&(_, t)| now - t < hold_ms * 1000);
        }
        // The same stream gives the same ids.
        let ids = |seed| {
            let mut p = IdPool::new(stream(seed, Stream::RsuIds), 1000);
            (0..10).map(|_| p.take(0)).collect::<Vec<u16>>()
        };
        assert_eq!(ids(1), ids(1));
        assert_ne!(ids(1), ids(2));
    }
}
