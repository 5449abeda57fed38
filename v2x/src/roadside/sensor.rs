//! The roadside unit's sensor and its tracker: what the RSU perceives of the road users the
//! SIL hands it, every update, and when its perception pipeline hands that to the service.
//!
//! Every `update_ms` (the first update on a 10 ms slot drawn from the seed within the first
//! period), for each [`Target`] that is `visible` (the SIL's line of sight), not parked,
//! within `range_m` of the sensor and inside its opening (the test is on the target's centre,
//! not its bounding box: a car half inside the opening is seen or not by where its centre
//! is):
//! - it is detected with p(r) = `detection_p` × (1 − (1 − `detection_p_at_range`) · r /
//!   `range_m`), r the distance from the sensor to its centre;
//! - a detection measures centre + N(0, σ(r)²) per axis with σ(r) = `sigma_m` +
//!   `sigma_per_m` · r, velocity + N(0, `velocity_sigma_mps`²) per axis, heading +
//!   N(0, `heading_sigma_deg`²); its measurement time is the update's. The five errors of
//!   a track are first-order Gauss–Markov processes in units of their σ: at a detection Δt
//!   after the track's last one, z ← ρ·z + √(1 − ρ²)·w with ρ = exp(−Δt / τ), τ =
//!   `error_correlation_ms`, w ~ N(0, 1) (a new track draws z ~ N(0, 1); τ = 0 makes every
//!   update's errors independent). Each error is its z times its σ (σ(r) at the current
//!   range), so its distribution at any one time is the N(0, σ²) above;
//! - the update's objects reach the service `latency_ms` after the update (at the first
//!   slot at or after that time).
//!
//! The tracker keeps one track per road user (and per ghost, and per cluttering parked car):
//! a track persists while its object is detected, coasting through missed detections for
//! less than [`COAST_MS`] (reported with its last measurement); after that it is dropped, and
//! a later detection starts a new track. Tracks are numbered in the order they start; the
//! service gives each its CPM object id.
//!
//! False objects:
//! - ghosts: a Poisson process of rate `ghosts_per_hour`; each appears at a point drawn
//!   uniformly in range (20 … 90 % of `range_m`) and bearing (within the opening), moving
//!   straight on a heading drawn uniformly, as a car (5 … 14 m/s) or a cyclist (3 … 6 m/s)
//!   with equal probability, for 2 … 5 s (uniform), reported in every update while it is in
//!   view, with the measurement errors of a real object. All of it is an **assumption**:
//!   no published model of roadside ghost objects was found (F2MD models misbehaving
//!   senders, not sensor ghosts);
//! - clutter: a parked car in view (visible, in range and opening) is reported in an update
//!   with probability `clutter_p` as a moving object: its centre with the position error, and
//!   a speed drawn once per clutter track uniformly in 1 … 3 m/s along the car's axis (either
//!   way), an **assumption** for a detector that mistakes a parked car's door or a person
//!   beside it for a slow road user. A parked car is otherwise not reported (static background,
//!   an **assumption** for the background subtraction of roadside pipelines).

use super::{SensorConfig, Target};
use crate::rng::{stream, Rng, Stream};
use rand::RngExt as _;
use rand_distr::{Distribution, Exp1, StandardNormal};
use std::collections::VecDeque;

/// A track survives missed detections for less than this (ms), then is dropped: an
/// **assumption** (the coasting window of simple roadside trackers, 10 updates at 10 Hz).
pub const COAST_MS: i64 = 1000;

/// The updates the perception quality looks back over.
pub const QUALITY_WINDOW: u32 = 10;

/// What a perceived object is, in the world's terms (for tests and logs; the CPM never says).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Source {
    /// A real road user, by its world key.
    Target(u32),
    /// A ghost, by its number in the case.
    Ghost(u32),
    /// A parked car (its world key) reported as a moving object.
    Clutter(u32),
}

/// One object of a sensor update, as the tracker has it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Perceived {
    /// The tracker's number of its track (stable while the track lives, never reused).
    pub track: u64,
    /// What it really is.
    pub source: Source,
    /// Whether it was detected in this update (else its track coasts on its last one).
    pub detected: bool,
    /// When its measurement was taken (SIL µs).
    pub measured_us: i64,
    /// Measured centre (east, north; m, scenario frame).
    pub center: [f64; 2],
    /// Measured velocity (east, north; m/s).
    pub velocity: [f64; 2],
    /// Measured heading (°, counter-clockwise from east).
    pub heading_deg: f64,
    /// The position error σ per axis of its measurement (m): σ(r).
    pub sigma_m: f64,
    /// Length (m).
    pub length_m: f64,
    /// Width (m).
    pub width_m: f64,
    /// TrafficParticipantType as classified (5 passenger car, 2 cyclist, 1 pedestrian).
    pub participant_type: u8,
    /// Its station id, when it is a road user that sends CAMs.
    pub cam_station: Option<u32>,
    /// When its track started (SIL µs).
    pub first_us: i64,
    /// Perception quality 0 … 15: 15 × (detections in the last [`QUALITY_WINDOW`] updates
    /// of the track) / [`QUALITY_WINDOW`], rounded down (so a young track starts low).
    pub quality: u8,
}

impl Perceived {
    /// Its measured speed (m/s).
    pub fn speed_mps(&self) -> f64 {
        self.velocity[0].hypot(self.velocity[1])
    }
}

/// The objects of one sensor update.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// The update's time (SIL µs): the measurement time of its fresh detections.
    pub measured_us: i64,
    /// When it reaches the service (SIL µs): `measured_us` + the latency.
    pub delivered_us: i64,
    /// Its objects: every live track, detected or coasting.
    pub objects: Vec<Perceived>,
}

/// Counters of the sensor.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SensorCounters {
    /// Updates made.
    pub updates: u32,
    /// Real targets in view over all updates (the detection trials).
    pub in_view: u32,
    /// Of those, detected.
    pub detected: u32,
    /// Ghost reports.
    pub ghost_reports: u32,
    /// Ghosts that appeared.
    pub ghosts: u32,
    /// Clutter reports.
    pub clutter_reports: u32,
    /// Tracks started.
    pub tracks: u32,
}

#[derive(Clone, Copy, Debug)]
struct Ghost {
    number: u32,
    born_us: i64,
    dies_us: i64,
    start: [f64; 2],
    velocity: [f64; 2],
    participant_type: u8,
    length_m: f64,
    width_m: f64,
}

impl Ghost {
    fn at(&self, t_us: i64) -> [f64; 2] {
        let dt = (t_us - self.born_us) as f64 * 1e-6;
        [
            self.start[0] + self.velocity[0] * dt,
            self.start[1] + self.velocity[1] * dt,
        ]
    }
}

#[derive(Clone, Copy, Debug)]
struct Track {
    last: Perceived,
    last_detected_us: i64,
    /// Bit i: detected i updates ago (bit 0 this update).
    history: u32,
    /// A clutter track's fake speed along the parked car's axis (m/s, signed).
    clutter_speed: f64,
    /// Its errors in units of their σ: x, y, velocity x, velocity y, heading.
    z: [f64; 5],
}

/// The RSU's sensor, its tracker and its pipeline delay.
#[derive(Clone, Debug)]
pub struct Sensor {
    cfg: SensorConfig,
    at: [f64; 2],
    facing_deg: f64,
    update_us: i64,
    latency_us: i64,
    next_update_us: i64,
    detection: Rng,
    noise: Rng,
    ghost_rng: Rng,
    clutter: Rng,
    next_ghost_us: i64,
    ghosts: Vec<Ghost>,
    ghost_count: u32,
    tracks: Vec<Track>,
    next_track: u64,
    pending: VecDeque<Frame>,
    counters: SensorCounters,
}

impl Sensor {
    /// The sensor of `cfg` at `at` (m) facing `facing_deg` (counter-clockwise from east),
    /// drawing from `seed`'s RSU streams; its first update on the 10 ms slot `first_update_ms`
    /// (the RSU draws it within the first period).
    ///
    /// ```
    /// use v2x::roadside::{SensorConfig, Target};
    /// use v2x::roadside::sensor::Sensor;
    /// let cfg = SensorConfig { detection_p: 1.0, detection_p_at_range: 1.0, ghosts_per_hour: 0.0,
    ///     ..SensorConfig::default() };
    /// let mut s = Sensor::new(&cfg, [0.0, 0.0], 0.0, 7, 0);
    /// let car = Target { key: 1, participant_type: 5, center: [30.0, 0.0], heading_deg: 180.0,
    ///     speed_mps: 10.0, accel_mps2: 0.0, length_m: 4.6, width_m: 1.8, visible: true,
    ///     parked: false, cam_station: None };
    /// assert!(s.slot(0, &[car]).is_empty(), "still in the pipeline");
    /// let frames = s.slot(cfg.latency_ms as i64 * 1000, &[car]);
    /// assert_eq!(frames.len(), 1);
    /// assert_eq!(frames[0].objects.len(), 1);
    /// ```
    pub fn new(
        cfg: &SensorConfig,
        at: [f64; 2],
        facing_deg: f64,
        seed: u64,
        first_update_ms: i64,
    ) -> Sensor {
        let mut ghost_rng = stream(seed, Stream::RsuGhost);
        let next_ghost_us = next_arrival_us(&mut ghost_rng, 0, cfg.ghosts_per_hour);
        Sensor {
            cfg: *cfg,
            at,
            facing_deg,
            update_us: cfg.update_ms.max(10) * 1000,
            latency_us: (cfg.latency_ms.max(0.0) * 1000.0).round() as i64,
            next_update_us: first_update_ms.max(0) * 1000,
            detection: stream(seed, Stream::RsuDetection),
            noise: stream(seed, Stream::RsuNoise),
            ghost_rng,
            clutter: stream(seed, Stream::RsuClutter),
            next_ghost_us,
            ghosts: Vec::new(),
            ghost_count: 0,
            tracks: Vec::new(),
            next_track: 0,
            pending: VecDeque::new(),
            counters: SensorCounters::default(),
        }
    }

    /// The configuration.
    pub fn config(&self) -> &SensorConfig {
        &self.cfg
    }

    /// Where it stands (m) and its axis (°, counter-clockwise from east).
    pub fn pose(&self) -> ([f64; 2], f64) {
        (self.at, self.facing_deg)
    }

    /// The counters so far.
    pub fn counters(&self) -> SensorCounters {
        self.counters
    }

    /// The distance from the sensor to `p` (m), if `p` is within its range and opening.
    pub fn in_view(&self, p: [f64; 2]) -> Option<f64> {
        let (dx, dy) = (p[0] - self.at[0], p[1] - self.at[1]);
        let r = dx.hypot(dy);
        if r.is_nan() || r > self.cfg.range_m {
            return None;
        }
        if r == 0.0 {
            return Some(0.0);
        }
        let off = angle_diff_deg(dy.atan2(dx).to_degrees(), self.facing_deg);
        (off <= self.cfg.opening_deg / 2.0).then_some(r)
    }

    /// The detection probability per update at `range_m` (m) from the sensor.
    pub fn detection_p(&self, range_m: f64) -> f64 {
        let c = &self.cfg;
        let frac = if c.range_m > 0.0 {
            (range_m / c.range_m).clamp(0.0, 1.0)
        } else {
            1.0
        };
        (c.detection_p * (1.0 - (1.0 - c.detection_p_at_range) * frac)).clamp(0.0, 1.0)
    }

    /// The position error σ per axis at `range_m` (m).
    pub fn sigma_at(&self, range_m: f64) -> f64 {
        self.cfg.sigma_m + self.cfg.sigma_per_m * range_m.max(0.0)
    }

    /// Slot `now_us`: updates when one is due (measuring `targets`), and hands over the
    /// frames whose latency has passed by now, oldest first.
    pub fn slot(&mut self, now_us: i64, targets: &[Target]) -> Vec<Frame> {
        if now_us >= self.next_update_us {
            let t = self.next_update_us;
            while self.next_update_us <= now_us {
                self.next_update_us += self.update_us;
            }
            let frame = self.update(t, targets);
            self.pending.push_back(frame);
        }
        let mut out = Vec::new();
        while self
            .pending
            .front()
            .is_some_and(|f| f.delivered_us <= now_us)
        {
            if let Some(f) = self.pending.pop_front() {
                out.push(f);
            }
        }
        out
    }

    /// One update at `t_us`.
    fn update(&mut self, t_us: i64, targets: &[Target]) -> Frame {
        self.counters.updates += 1;
        for tr in &mut self.tracks {
            tr.history <<= 1;
        }
        for target in targets {
            if !target.visible {
                continue;
            }
            let Some(r) = self.in_view(target.center) else {
                continue;
            };
            if target.parked {
                if self.clutter.random::<f64>() < self.cfg.clutter_p {
                    self.counters.clutter_reports += 1;
                    self.clutter_report(t_us, target, r);
                }
                continue;
            }
            self.counters.in_view += 1;
            if self.detection.random::<f64>() < self.detection_p(r) {
                self.counters.detected += 1;
                let (vx, vy) = heading_vector(target.heading_deg);
                let truth = (
                    target.center,
                    [target.speed_mps * vx, target.speed_mps * vy],
                    target.heading_deg,
                );
                let m = self.measure(Source::Target(target.key), t_us, r, truth);
                self.observe(
                    Source::Target(target.key),
                    m,
                    (target.length_m, target.width_m),
                    target.participant_type,
                    target.cam_station,
                    0.0,
                );
            }
        }
        self.ghosts_at(t_us);
        // Tracks not detected within the coasting window are dropped.
        self.tracks
            .retain(|tr| t_us - tr.last_detected_us < COAST_MS * 1000);
        let objects = self
            .tracks
            .iter()
            .map(|tr| {
                let mut p = tr.last;
                p.detected = tr.history & 1 == 1;
                let seen = (tr.history & ((1 << QUALITY_WINDOW) - 1)).count_ones();
                p.quality = (15 * seen / QUALITY_WINDOW).min(15) as u8;
                p
            })
            .collect();
        Frame {
            measured_us: t_us,
            delivered_us: t_us + self.latency_us,
            objects,
        }
    }

    /// Ghosts: new arrivals up to `t_us`, then a report of every live one in view.
    fn ghosts_at(&mut self, t_us: i64) {
        while self.next_ghost_us <= t_us {
            let born = self.next_ghost_us;
            self.spawn_ghost(born);
            self.next_ghost_us =
                next_arrival_us(&mut self.ghost_rng, born, self.cfg.ghosts_per_hour);
        }
        self.ghosts.retain(|g| g.dies_us > t_us);
        let ghosts: Vec<Ghost> = self.ghosts.clone();
        for g in ghosts {
            let p = g.at(t_us);
            let Some(r) = self.in_view(p) else {
                continue;
            };
            self.counters.ghost_reports += 1;
            let speed = g.velocity[0].hypot(g.velocity[1]);
            let heading = g.velocity[1].atan2(g.velocity[0]).to_degrees();
            let (vx, vy) = heading_vector(heading);
            let source = Source::Ghost(g.number);
            let m = self.measure(source, t_us, r, (p, [speed * vx, speed * vy], heading));
            self.observe(
                Source::Ghost(g.number),
                m,
                (g.length_m, g.width_m),
                g.participant_type,
                None,
                0.0,
            );
        }
    }

    fn spawn_ghost(&mut self, born_us: i64) {
        let rng = &mut self.ghost_rng;
        let range = self.cfg.range_m * rng.random_range(0.2..0.9);
        let bearing = self.facing_deg + self.cfg.opening_deg * (rng.random::<f64>() - 0.5);
        let heading = rng.random_range(0.0..360.0);
        let cyclist = rng.random::<bool>();
        let (speed, participant_type, length_m, width_m) = if cyclist {
            (rng.random_range(3.0..6.0), 2, 1.8, 0.6)
        } else {
            (rng.random_range(5.0..14.0), 5, 4.6, 1.8)
        };
        let life_us = (rng.random_range(2.0..5.0) * 1e6) as i64;
        let (bx, by) = heading_vector(bearing);
        let (hx, hy) = heading_vector(heading);
        self.ghost_count += 1;
        self.counters.ghosts += 1;
        self.ghosts.push(Ghost {
            number: self.ghost_count,
            born_us,
            dies_us: born_us + life_us,
            start: [self.at[0] + range * bx, self.at[1] + range * by],
            velocity: [speed * hx, speed * hy],
            participant_type,
            length_m,
            width_m,
        });
    }

    fn clutter_report(&mut self, t_us: i64, car: &Target, r: f64) {
        let source = Source::Clutter(car.key);
        // The fake speed is drawn once per clutter track.
        let speed = match self.tracks.iter().find(|tr| tr.last.source == source) {
            Some(tr) => tr.clutter_speed,
            None => {
                let s = self.clutter.random_range(1.0..3.0);
                if self.clutter.random::<bool>() {
                    s
                } else {
                    -s
                }
            }
        };
        let (ux, uy) = heading_vector(car.heading_deg);
        let heading = if speed >= 0.0 {
            car.heading_deg
        } else {
            car.heading_deg + 180.0
        };
        let truth = (car.center, [speed * ux, speed * uy], heading);
        let m = self.measure(source, t_us, r, truth);
        self.observe(
            source,
            m,
            (car.length_m, car.width_m),
            car.participant_type,
            car.cam_station,
            speed,
        );
    }

    /// A measurement of `source` at `t_us` of a true state `r` m from the sensor: its
    /// track's errors carried on (or fresh ones for a new track).
    fn measure(
        &mut self,
        source: Source,
        t_us: i64,
        r: f64,
        (center, velocity, heading_deg): ([f64; 2], [f64; 2], f64),
    ) -> Measurement {
        let sigma = self.sigma_at(r);
        let mut w = [0.0; 5];
        for x in &mut w {
            *x = StandardNormal.sample(&mut self.noise);
        }
        let tau_us = self.cfg.error_correlation_ms * 1000.0;
        let track = self
            .tracks
            .iter()
            .find(|tr| tr.last.source == source && live(tr, t_us));
        let z = match track {
            Some(tr) if tau_us > 0.0 => {
                let rho = (-((t_us - tr.last_detected_us) as f64) / tau_us).exp();
                let k = (1.0 - rho * rho).max(0.0).sqrt();
                let mut z = tr.z;
                for (z, w) in z.iter_mut().zip(w) {
                    *z = rho * *z + k * w;
                }
                z
            }
            _ => w,
        };
        let [ex, ey, evx, evy, eh] = z;
        let c = &self.cfg;
        Measurement {
            t_us,
            z,
            sigma,
            center: [center[0] + sigma * ex, center[1] + sigma * ey],
            velocity: [
                velocity[0] + c.velocity_sigma_mps * evx,
                velocity[1] + c.velocity_sigma_mps * evy,
            ],
            heading_deg: (heading_deg + c.heading_sigma_deg * eh).rem_euclid(360.0),
        }
    }

    /// A detection of `source`: updates its track, or starts one.
    fn observe(
        &mut self,
        source: Source,
        m: Measurement,
        (length_m, width_m): (f64, f64),
        participant_type: u8,
        cam_station: Option<u32>,
        clutter_speed: f64,
    ) {
        let p = |track: u64, first_us: i64| Perceived {
            track,
            source,
            detected: true,
            measured_us: m.t_us,
            center: m.center,
            velocity: m.velocity,
            heading_deg: m.heading_deg,
            sigma_m: m.sigma,
            length_m,
            width_m,
            participant_type,
            cam_station,
            first_us,
            quality: 0,
        };
        if let Some(tr) = self
            .tracks
            .iter_mut()
            .find(|tr| tr.last.source == source && live(tr, m.t_us))
        {
            tr.last = p(tr.last.track, tr.last.first_us);
            tr.last_detected_us = m.t_us;
            tr.history |= 1;
            tr.z = m.z;
            return;
        }
        self.tracks.retain(|tr| tr.last.source != source);
        self.counters.tracks += 1;
        let track = self.next_track;
        self.next_track += 1;
        self.tracks.push(Track {
            last: p(track, m.t_us),
            last_detected_us: m.t_us,
            history: 1,
            clutter_speed,
            z: m.z,
        });
    }
}

/// Whether `tr` is still alive at `t_us` (detected less than [`COAST_MS`] ago).
fn live(tr: &Track, t_us: i64) -> bool {
    t_us - tr.last_detected_us < COAST_MS * 1000
}

#[derive(Clone, Copy, Debug)]
struct Measurement {
    t_us: i64,
    z: [f64; 5],
    sigma: f64,
    center: [f64; 2],
    velocity: [f64; 2],
    heading_deg: f64,
}

/// The next arrival of a Poisson process of `per_hour` after `after_us` (never, at a rate
/// that is not positive).
fn next_arrival_us(rng: &mut Rng, after_us: i64, per_hour: f64) -> i64 {
    if per_hour.is_nan() || per_hour <= 0.0 {
        return i64::MAX;
    }
    let e: f64 = Exp1.sample(rng);
    let gap_us = (e * 3600.0 / per_hour * 1e6).min(1e15);
    after_us.saturating_add((gap_us as i64).max(1))
}

/// The unit vector of a heading (°, counter-clockwise from east).
fn heading_vector(deg: f64) -> (f64, f64) {
    let (s, c) = deg.to_radians().sin_cos();
    (c, s)
}

/// The absolute difference of two angles (°), 0 … 180.
pub fn angle_diff_deg(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(360.0);
    if d > 180.0 {
        360.0 - d
    } else {
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sensor at the origin facing east, with no false objects and no errors unless a
    /// test sets them.
    fn quiet() -> SensorConfig {
        SensorConfig {
            range_m: 80.0,
            opening_deg: 100.0,
            update_ms: 100,
            detection_p: 1.0,
            detection_p_at_range: 1.0,
            sigma_m: 0.0,
            sigma_per_m: 0.0,
            velocity_sigma_mps: 0.0,
            heading_sigma_deg: 0.0,
            latency_ms: 100.0,
            error_correlation_ms: 0.0,
            ghosts_per_hour: 0.0,
            clutter_p: 0.0,
            ..SensorConfig::default()
        }
    }

    fn car(key: u32, center: [f64; 2]) -> Target {
        Target {
            key,
            participant_type: 5,
            center,
            heading_deg: 180.0,
            speed_mps: 10.0,
            accel_mps2: 0.0,
            length_m: 4.6,
            width_m: 1.8,
            visible: true,
            parked: false,
            cam_station: None,
        }
    }

    /// Runs `seconds` of 10 ms slots with the targets of `at(t_us)`; every frame delivered.
    fn run(s: &mut Sensor, seconds: i64, at: impl Fn(i64) -> Vec<Target>) -> Vec<Frame> {
        (0..seconds * 100)
            .flat_map(|k| {
                let t = k * 10_000;
                s.slot(t, &at(t))
            })
            .collect()
    }

    fn of(frames: &[Frame], source: Source) -> Vec<(i64, Perceived)> {
        frames
            .iter()
            .flat_map(|f| {
                f.objects
                    .iter()
                    .filter(move |p| p.source == source)
                    .map(move |p| (f.measured_us, *p))
            })
            .collect()
    }

    /// |k − n·p| within 4.5 binomial σ.
    fn binomial_ok(k: usize, n: usize, p: f64) -> bool {
        let (n, k) = (n as f64, k as f64);
        (k - n * p).abs() <= 4.5 * (n * p * (1.0 - p)).sqrt()
    }

    #[test]
    fn detection_rate_falls_linearly_with_range_within_binomial_bounds() {
        let cfg = SensorConfig {
            detection_p: 0.9,
            detection_p_at_range: 0.5,
            ..quiet()
        };
        let mut s = Sensor::new(&cfg, [0.0, 0.0], 0.0, 11, 0);
        assert!((s.detection_p(10.0) - 0.9 * (1.0 - 0.5 * 0.125)).abs() < 1e-12);
        assert!((s.detection_p(80.0) - 0.45).abs() < 1e-12);
        let (near, far) = (car(1, [10.0, 0.0]), car(2, [70.0, 0.0]));
        let frames = run(&mut s, 600, |_| vec![near, far]);
        let n = frames.len();
        assert!(n >= 5990, "{n} updates delivered");
        for (key, r) in [(1, 10.0), (2, 70.0)] {
            let hits = of(&frames, Source::Target(key))
                .iter()
                .filter(|(_, p)| p.detected)
                .count();
            let p = s.detection_p(r);
            assert!(binomial_ok(hits, n, p), "r {r}: {hits}/{n} vs p {p}");
        }
        // And the two rates differ as the model says (0.84 vs 0.51), not by chance.
        let c = s.counters();
        assert_eq!(c.in_view as usize, 2 * c.updates as usize);
    }

    #[test]
    fn measurement_errors_have_the_configured_sigmas_growing_with_range() {
        let cfg = SensorConfig {
            sigma_m: 0.5,
            sigma_per_m: 0.01,
            velocity_sigma_mps: 0.4,
            heading_sigma_deg: 2.0,
            ..quiet()
        };
        let mut s = Sensor::new(&cfg, [0.0, 0.0], 0.0, 5, 0);
        // Standing targets at 10 m and 60 m (σ 0.6 m and 1.1 m); velocity (−10, 0).
        let (a, b) = (car(1, [10.0, 0.0]), car(2, [60.0, 0.0]));
        let frames = run(&mut s, 500, |_| vec![a, b]);
        let std = |xs: &[f64]| {
            let m = xs.iter().sum::<f64>() / xs.len() as f64;
            let v = xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (xs.len() - 1) as f64;
            (m, v.sqrt())
        };
        for (t, sigma) in [(a, 0.6), (b, 1.1)] {
            let got = of(&frames, Source::Target(t.key));
            let n = got.len() as f64;
            let ex: Vec<f64> = got.iter().map(|(_, p)| p.center[0] - t.center[0]).collect();
            let ey: Vec<f64> = got.iter().map(|(_, p)| p.center[1] - t.center[1]).collect();
            for e in [&ex, &ey] {
                let (m, sd) = std(e);
                assert!(m.abs() < 4.0 * sigma / n.sqrt(), "mean {m}");
                assert!((sd / sigma - 1.0).abs() < 0.05, "σ {sd} vs {sigma}");
            }
            assert!(got.iter().all(|(_, p)| (p.sigma_m - sigma).abs() < 1e-12));
            let evx: Vec<f64> = got.iter().map(|(_, p)| p.velocity[0] + 10.0).collect();
            let (_, sd) = std(&evx);
            assert!((sd / 0.4 - 1.0).abs() < 0.05, "velocity σ {sd}");
            let eh: Vec<f64> = got
                .iter()
                .map(|(_, p)| (p.heading_deg - 180.0 + 180.0).rem_euclid(360.0) - 180.0)
                .collect();
            let (_, sd) = std(&eh);
            assert!((sd / 2.0 - 1.0).abs() < 0.05, "heading σ {sd}");
        }
    }

    #[test]
    fn a_tracks_errors_are_gauss_markov_with_the_configured_sigma_and_time_constant() {
        let lag1 = |tau_ms: f64| {
            let cfg = SensorConfig {
                sigma_m: 1.0,
                error_correlation_ms: tau_ms,
                ..quiet()
            };
            let mut s = Sensor::new(&cfg, [0.0, 0.0], 0.0, 17, 0);
            let t = car(1, [30.0, 0.0]);
            let frames = run(&mut s, 3000, |_| vec![t]);
            let got = of(&frames, Source::Target(1));
            assert_eq!(got.iter().map(|(_, p)| p.track).max(), Some(0), "one track");
            let e: Vec<f64> = got.iter().map(|(_, p)| p.center[0] - 30.0).collect();
            let n = e.len() as f64;
            let m = e.iter().sum::<f64>() / n;
            let var = e.iter().map(|x| (x - m).powi(2)).sum::<f64>() / n;
            let cov = e.windows(2).map(|w| (w[0] - m) * (w[1] - m)).sum::<f64>() / (n - 1.0);
            (var.sqrt(), cov / var)
        };
        // τ 1 s at 10 Hz: ρ = e^−0.1 = 0.905 between updates; σ stays 1 m.
        let (sd, rho) = lag1(1000.0);
        assert!((rho - (-0.1f64).exp()).abs() < 0.01, "ρ {rho}");
        assert!((sd - 1.0).abs() < 0.08, "σ {sd}");
        // τ 0: independent.
        let (sd, rho) = lag1(0.0);
        assert!(rho.abs() < 0.03, "ρ {rho}");
        assert!((sd - 1.0).abs() < 0.03, "σ {sd}");
    }

    #[test]
    fn frames_reach_the_service_exactly_one_latency_after_the_update() {
        let cfg = SensorConfig {
            latency_ms: 120.0,
            ..quiet()
        };
        let mut s = Sensor::new(&cfg, [0.0, 0.0], 0.0, 1, 30);
        let t = [car(1, [20.0, 0.0])];
        // The first update at 30 ms, delivered at 150 ms: nothing before.
        for ms in (0..=140).step_by(10) {
            let frames = s.slot(ms * 1000, &t);
            assert!(frames.is_empty(), "{ms}: {frames:?}");
        }
        let frames = s.slot(150_000, &t);
        assert_eq!(frames.len(), 1);
        let f = &frames[0];
        assert_eq!((f.measured_us, f.delivered_us), (30_000, 150_000));
        assert_eq!(f.objects[0].measured_us, 30_000);
        // The next: measured at 130 ms, delivered at 250 ms.
        assert!(s.slot(240_000, &t).is_empty());
        let next = s.slot(250_000, &t);
        assert_eq!(next.len(), 1);
        assert_eq!(next[0].measured_us, 130_000);
    }

    #[test]
    fn nothing_is_seen_without_line_of_sight_or_outside_range_and_opening() {
        let mut s = Sensor::new(&quiet(), [0.0, 0.0], 90.0, 2, 0);
        let hidden = Target {
            visible: false,
            ..car(1, [0.0, 30.0])
        };
        // Opening 100° about north: 51° off the axis is outside, 49° inside.
        let (off, on) = (51f64.to_radians(), 49f64.to_radians());
        let outside = car(2, [30.0 * off.sin(), 30.0 * off.cos()]);
        let inside = car(3, [30.0 * on.sin(), 30.0 * on.cos()]);
        let far = car(4, [0.0, 80.5]);
        let edge = car(5, [0.0, 79.9]);
        let frames = run(&mut s, 60, |_| vec![hidden, outside, inside, far, edge]);
        for key in [1, 2, 4] {
            assert!(of(&frames, Source::Target(key)).is_empty(), "{key} seen");
        }
        for key in [3, 5] {
            assert_eq!(
                of(&frames, Source::Target(key)).len(),
                frames.len(),
                "{key}"
            );
        }
    }

    #[test]
    fn a_track_coasts_through_gaps_under_a_second_and_restarts_after() {
        let mut s = Sensor::new(&quiet(), [0.0, 0.0], 0.0, 3, 0);
        // Visible 0–2 s, hidden 2–2.5 s (a 0.5 s gap), visible 2.5–4 s, hidden 4–5.2 s
        // (1.2 s), visible after.
        let frames = run(&mut s, 7, |t| {
            let hidden = (2_000_000..2_500_000).contains(&t) || (4_000_000..5_200_000).contains(&t);
            vec![Target {
                visible: !hidden,
                ..car(1, [20.0, 0.0])
            }]
        });
        let got = of(&frames, Source::Target(1));
        let tracks = |from: i64, to: i64| -> Vec<u64> {
            let mut v: Vec<u64> = got
                .iter()
                .filter(|(t, _)| (from..to).contains(t))
                .map(|(_, p)| p.track)
                .collect();
            v.dedup();
            v
        };
        assert_eq!(
            tracks(0, 4_000_000),
            vec![0],
            "one track through the short gap"
        );
        // Coasting while hidden: reported, not detected, its last measurement kept.
        let coasting: Vec<&(i64, Perceived)> = got
            .iter()
            .filter(|(t, _)| (2_000_000..2_500_000).contains(t))
            .collect();
        assert!(coasting
            .iter()
            .all(|(_, p)| !p.detected && p.measured_us == 1_900_000));
        // Dropped after 1 s without a detection: from 5.0 s nothing, then a new track.
        assert!(tracks(4_000_000, 5_000_000) == vec![0]);
        assert!(tracks(5_000_000, 5_200_000).is_empty());
        assert_eq!(tracks(5_200_000, 7_000_000), vec![1]);
        assert_eq!(s.counters().tracks, 2);
    }

    #[test]
    fn perception_quality_follows_the_detection_history() {
        let mut s = Sensor::new(&quiet(), [0.0, 0.0], 0.0, 3, 0);
        let frames = run(&mut s, 3, |t| {
            vec![Target {
                visible: !(2_000_000..2_300_000).contains(&t),
                ..car(1, [20.0, 0.0])
            }]
        });
        let q: Vec<u8> = of(&frames, Source::Target(1))
            .iter()
            .map(|(_, p)| p.quality)
            .collect();
        // 1, 2, …, 10 detections of the window: 15·k/10 rounded down.
        assert_eq!(&q[..10], &[1, 3, 4, 6, 7, 9, 10, 12, 13, 15]);
        assert_eq!(q[19], 15);
        // Three misses (at 2.0, 2.1, 2.2 s): 7/10 → 10.
        assert_eq!(q[22], 10);
    }

    #[test]
    fn ghosts_arrive_as_a_poisson_process_and_move_plausibly() {
        let cfg = SensorConfig {
            ghosts_per_hour: 3600.0,
            ..quiet()
        };
        let mut s = Sensor::new(&cfg, [0.0, 0.0], 0.0, 9, 0);
        let frames = run(&mut s, 600, |_| Vec::new());
        let c = s.counters();
        // 600 s at one per second: 600 ± 4.5·√600.
        assert!(
            (c.ghosts as f64 - 600.0).abs() < 4.5 * 600f64.sqrt(),
            "{c:?}"
        );
        assert!(c.ghost_reports > 10 * c.ghosts, "{c:?}");
        for f in &frames {
            for p in &f.objects {
                assert!(matches!(p.source, Source::Ghost(_)));
                let v = p.speed_mps();
                match p.participant_type {
                    2 => assert!((3.0..6.0).contains(&v), "{v}"),
                    _ => assert!((5.0..14.0).contains(&v), "{v}"),
                }
                assert!(s.in_view(p.center).is_some() || !p.detected);
            }
        }
        let mut none = Sensor::new(&quiet(), [0.0, 0.0], 0.0, 9, 0);
        run(&mut none, 600, |_| Vec::new());
        assert_eq!(none.counters().ghosts, 0);
    }

    #[test]
    fn parked_cars_are_clutter_only_at_the_clutter_rate() {
        let parked = Target {
            parked: true,
            speed_mps: 0.0,
            heading_deg: 90.0,
            ..car(7, [30.0, 5.0])
        };
        let cfg = SensorConfig {
            clutter_p: 0.1,
            ..quiet()
        };
        let mut s = Sensor::new(&cfg, [0.0, 0.0], 0.0, 4, 0);
        let frames = run(&mut s, 600, |_| vec![parked]);
        let c = s.counters();
        assert!(
            binomial_ok(c.clutter_reports as usize, c.updates as usize, 0.1),
            "{c:?}"
        );
        let got = of(&frames, Source::Clutter(7));
        assert!(!got.is_empty());
        for (_, p) in &got {
            let v = p.speed_mps();
            assert!((1.0..3.0).contains(&v), "{v}");
            // Along the car's axis (north or south).
            assert!(p.velocity[0].abs() < 1e-9, "{p:?}");
        }
        assert!(of(&frames, Source::Target(7)).is_empty(), "never as itself");
        let mut clean = Sensor::new(&quiet(), [0.0, 0.0], 0.0, 4, 0);
        assert!(run(&mut clean, 60, |_| vec![parked])
            .iter()
            .all(|f| f.objects.is_empty()));
    }

    #[test]
    fn the_same_seed_perceives_the_same() {
        let cfg = SensorConfig {
            ghosts_per_hour: 600.0,
            clutter_p: 0.05,
            ..SensorConfig::default()
        };
        let targets = |t: i64| {
            vec![
                car(1, [60.0 - 10.0 * t as f64 * 1e-6, 2.0]),
                Target {
                    parked: true,
                    ..car(2, [25.0, -4.0])
                },
            ]
        };
        let once = |seed| {
            run(
                &mut Sensor::new(&cfg, [0.0, 0.0], 0.0, seed, 0),
                30,
                targets,
            )
        };
        assert_eq!(once(21), once(21));
        assert_ne!(once(21), once(22));
    }
}
