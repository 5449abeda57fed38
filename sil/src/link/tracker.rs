//! What one onboard sensor's tracker adds to its reports beyond the state: its estimate of
//! each object's longitudinal acceleration and the probability that the object exists
//! ([`TrackerConfig`]).
//!
//! A new track has no acceleration for its first `accel_init_s` (a second derivative needs
//! three measurements); then the estimate starts at the truth and follows it through a
//! first-order lag, with noise that passes the same lag (a tracker's estimate is smooth, not
//! white). The existence rises from its first value while the object stays in view. A track ends when its object is out of
//! view in a slot; it starts again (acceleration 0, the first existence) when it comes back.
//!
//! The noise of a report is a function of the case's seed, the slot, the sensor's
//! specification and the object's id, never of which configurations run beside it: `sil run`
//! and `reproduce` see the same numbers.

use crate::link::harness::case_key;
use crate::model::config::{SensorSpec, TrackerConfig};
use crate::model::scenarios::Case;
use controller::io::SensorObject;

/// One object's track.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Track {
    id: u16,
    first_us: i64,
    /// The lagged estimate (m/s²); `None` until the track has an acceleration.
    accel: Option<f64>,
    /// Updated in the current slot.
    fresh: bool,
}

/// The tracks of one sensor.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct Tracks {
    tracks: Vec<Track>,
    key: u64,
}

/// The seed of a case's tracker noise: the tracker's base seed and the case.
pub(crate) fn tracker_seed(cfg: &TrackerConfig, case: &Case) -> u64 {
    v2x::rng::case_seed(cfg.seed, &case_key(case))
}

impl Tracks {
    /// The tracks of the sensor of `spec` in a case of `seed`.
    pub(crate) fn new(seed: u64, spec: &SensorSpec) -> Tracks {
        Tracks {
            tracks: Vec::new(),
            key: v2x::rng::case_seed(
                seed,
                &[
                    spec.angle_deg.to_bits(),
                    spec.range_m.to_bits(),
                    spec.mount_m.to_bits(),
                ],
            ),
        }
    }

    /// `report` (seen in slot `k`) with the tracker's acceleration and existence, given the
    /// object's true longitudinal acceleration `truth` (m/s²) and a slot of `dt` seconds.
    pub(crate) fn report(
        &mut self,
        cfg: &TrackerConfig,
        k: usize,
        dt: f64,
        truth: f64,
        mut report: SensorObject<f32>,
    ) -> SensorObject<f32> {
        let stamp = report.timestamp.micros();
        let alpha = 1.0 - (-dt / cfg.accel_lag_s).exp();
        // The input noise whose lagged output has σ = accel_sigma: σ_out² = σ_in² α / (2 − α).
        let sigma_in = cfg.accel_sigma_mps2 * ((2.0 - alpha) / alpha).sqrt();
        let n = normal(self.key, k as u64, u64::from(report.id));
        let i = match self.tracks.iter().position(|t| t.id == report.id) {
            Some(i) => i,
            None => {
                self.tracks.push(Track {
                    id: report.id,
                    first_us: stamp,
                    accel: None,
                    fresh: false,
                });
                self.tracks.len() - 1
            }
        };
        let track = &mut self.tracks[i];
        let in_view_s = (stamp - track.first_us) as f64 * 1e-6;
        if !track.fresh {
            track.accel = match track.accel {
                Some(a) => Some(a + alpha * (truth + sigma_in * n - a)),
                // Initialised from the first measurements: the truth, with the noise of the
                // settled estimate.
                None if in_view_s >= cfg.accel_init_s - 1e-9 => {
                    Some(truth + cfg.accel_sigma_mps2 * n)
                }
                None => None,
            };
            track.fresh = true;
        }
        let existence =
            1.0 - (1.0 - cfg.existence_first) * (-in_view_s / cfg.existence_rise_s).exp();
        report.accel = track.accel.map(|a| a as f32);
        report.existence = Some(existence as f32);
        report
    }

    /// Ends the slot: tracks not reported in it end.
    pub(crate) fn end_slot(&mut self) {
        self.tracks.retain(|t| t.fresh);
        for t in &mut self.tracks {
            t.fresh = false;
        }
    }
}

/// A standard normal draw for (`key`, `slot`, `id`): Box–Muller on two uniforms of a
/// splitmix64 hash, so a draw depends on nothing else.
fn normal(key: u64, slot: u64, id: u64) -> f64 {
    let h1 = v2x::rng::case_seed(key, &[slot, id, 1]);
    let h2 = v2x::rng::case_seed(key, &[slot, id, 2]);
    // 53-bit uniforms in (0, 1] and [0, 1).
    let u1 = ((h1 >> 11) as f64 + 1.0) / (1u64 << 53) as f64;
    let u2 = (h2 >> 11) as f64 / (1u64 << 53) as f64;
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

#[cfg(test)]
mod tests {
    use super::*;
    use controller::geometry::Vec2;
    use controller::io::ObjectClass;
    use controller::time::Instant;

    fn spec() -> SensorSpec {
        crate::model::config::SimConfig::default().sensors.mid
    }

    fn seen(ms: i64) -> SensorObject<f32> {
        SensorObject {
            id: 1,
            timestamp: Instant::from_millis(ms),
            position: Vec2::new(20.0, 0.0),
            velocity: Vec2::new(0.0, -8.0),
            length: 4.6,
            width: 1.8,
            class: ObjectClass::Car,
            accel: None,
            existence: None,
        }
    }

    #[test]
    fn without_noise_the_estimate_follows_a_braking_step_through_the_lag() {
        let cfg = TrackerConfig {
            accel_sigma_mps2: 0.0,
            ..TrackerConfig::default()
        };
        let mut t = Tracks::new(1, &spec());
        // No acceleration for the first 0.1 s, then the truth (standing: 0).
        for k in 0..10 {
            assert_eq!(
                t.report(&cfg, k, 0.01, 0.0, seen(10 * k as i64)).accel,
                None
            );
            t.end_slot();
        }
        let mut last = 0.0;
        for k in 10..=40 {
            let truth = if k == 10 { 0.0 } else { -4.0 };
            last = t
                .report(&cfg, k, 0.01, truth, seen(10 * k as i64))
                .accel
                .unwrap();
            t.end_slot();
        }
        // 30 updates of α = 1 − e^(−0.01/0.3) towards −4 from 0: −4 (1 − e^(−0.3/0.3)) = −2.53.
        let alpha: f64 = 1.0 - (-0.01f64 / 0.3).exp();
        let want = -4.0 * (1.0 - (1.0 - alpha).powi(30));
        assert!((f64::from(last) - want).abs() < 1e-4, "{last} vs {want}");
        assert!((want + 2.53).abs() < 0.02);
    }

    #[test]
    fn the_existence_rises_while_in_view_and_starts_again_after_a_gap() {
        let cfg = TrackerConfig::default();
        let mut t = Tracks::new(1, &spec());
        let first = t.report(&cfg, 0, 0.01, 0.0, seen(0)).existence.unwrap();
        t.end_slot();
        assert_eq!(first, 0.5);
        let mut later = first;
        for k in 1..=20 {
            later = t
                .report(&cfg, k, 0.01, 0.0, seen(10 * k as i64))
                .existence
                .unwrap();
            t.end_slot();
        }
        // 0.2 s in view: 1 − 0.5 e^(−2) = 0.932.
        assert!((later - 0.932).abs() < 1e-3, "{later}");
        t.end_slot(); // a slot without it: the track ends
        let again = t.report(&cfg, 22, 0.01, 0.0, seen(220)).existence.unwrap();
        assert_eq!(again, 0.5);
    }

    #[test]
    fn the_noise_after_the_lag_has_its_sigma_and_depends_only_on_its_key() {
        let cfg = TrackerConfig::default();
        let run = |seed| {
            let mut t = Tracks::new(seed, &spec());
            (0..20_000)
                .map(|k| {
                    let a = t.report(&cfg, k, 0.01, 0.0, seen(10 * k as i64)).accel;
                    t.end_slot();
                    a.map_or(0.0, f64::from)
                })
                .collect::<Vec<_>>()
        };
        let a = run(3);
        assert_eq!(a, run(3));
        assert_ne!(a, run(4));
        let tail = &a[1000..];
        let mean = tail.iter().sum::<f64>() / tail.len() as f64;
        let sd = (tail.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / tail.len() as f64).sqrt();
        assert!(mean.abs() < 0.05, "{mean}");
        assert!((sd - 0.3).abs() < 0.05, "{sd}");
    }
}
