//! The sender's GNSS error: what its receiver believes, minus the truth.
//!
//! Horizontal position, heading and speed errors are independent first-order Gauss–Markov
//! processes (exponentially correlated, stationary), plus a constant horizontal position
//! bias whose direction is drawn per case. Time is `f64` seconds, passed in by the caller.
//!
//! Gauss–Markov step over `dt` for a process of standard deviation σ and correlation time τ:
//! `x(t+dt) = e^{−dt/τ}·x(t) + σ·sqrt(1 − e^{−2dt/τ})·w`, `w ~ N(0, 1)`, started from the
//! stationary N(0, σ²). The update is exact for any `dt` (not an Euler step), so irregular
//! sampling (the CAM times) keeps the stated statistics.

use crate::rng::Rng;
use rand::RngExt;
use rand_distr::{Distribution, StandardNormal};

/// GNSS error model parameters. σ values are 1σ of the stationary Gauss–Markov part.
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct GnssConfig {
    /// Horizontal position error, per axis (east and north independently), metres; meant for
    /// 0..=3 m.
    pub sigma_m: f64,
    /// Correlation time of the position error, seconds.
    pub tau_s: f64,
    /// Magnitude of a constant horizontal position bias, metres; its direction is drawn
    /// uniformly per case.
    pub bias_m: f64,
    /// Heading error, degrees.
    pub heading_sigma_deg: f64,
    /// Correlation time of the heading error, seconds.
    pub heading_tau_s: f64,
    /// Speed error, m/s.
    pub speed_sigma_mps: f64,
    /// Correlation time of the speed error, seconds.
    pub speed_tau_s: f64,
}

impl Default for GnssConfig {
    /// A perfect receiver: every σ and the bias are 0, so every output is exactly the truth
    /// (the baseline; no source needed). The correlation times are those of
    /// [`GnssConfig::urban`], so that setting only a σ gives the urban dynamics.
    fn default() -> Self {
        Self {
            sigma_m: 0.0,
            bias_m: 0.0,
            heading_sigma_deg: 0.0,
            speed_sigma_mps: 0.0,
            ..Self::urban()
        }
    }
}

impl GnssConfig {
    /// An automotive single-frequency receiver in an urban street. Sources and assumptions:
    /// - `sigma_m` 1.5 m per axis (CEP ≈ 1.18·σ = 1.8 m, 95 % radius 2.45·σ = 3.7 m): the
    ///   project's urban case. For scale, u-blox M8 datasheets state 2.0–2.5 m CEP for open
    ///   sky; streets are worse, so this is a moderate, not a pessimistic, urban value.
    /// - `tau_s` 30 s: **assumption**. Multipath- and atmosphere-dominated errors of
    ///   single-frequency code solutions wander over tens of seconds to minutes; 30 s is
    ///   chosen inside that range, not taken from a measurement.
    /// - `bias_m` 0: left to sweeps (a slowly varying bias is already covered by τ).
    /// - `heading_sigma_deg` 1° and `speed_sigma_mps` 0.1 m/s: **assumed** for
    ///   Doppler-derived velocity in a street, roughly 2–3× the u-blox M8 datasheet values
    ///   (0.3° heading, 0.05 m/s speed, 50 % at 30 m/s, open sky). Heading noise from Doppler
    ///   grows as speed falls; that is not modelled.
    /// - `heading_tau_s`, `speed_tau_s` 1 s: **assumption**, of the order of the receiver's
    ///   velocity filter time constant.
    pub fn urban() -> Self {
        Self {
            sigma_m: 1.5,
            tau_s: 30.0,
            bias_m: 0.0,
            heading_sigma_deg: 1.0,
            heading_tau_s: 1.0,
            speed_sigma_mps: 0.1,
            speed_tau_s: 1.0,
        }
    }
}

/// One sample of the error. Add it to the truth to get what the receiver believes (the
/// caller wraps the heading and clamps the speed at 0).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Fix {
    /// Horizontal position error (east, north), metres, bias included.
    pub offset_m: [f64; 2],
    /// Heading error, degrees.
    pub heading_deg: f64,
    /// Speed error, m/s.
    pub speed_mps: f64,
}

/// The 95 % confidence the model implies, for the CAM's confidence fields (which are 95 %
/// values, EN 302 637-2 / TS 102 894-2).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Confidence {
    /// Semi-major axis of the position confidence ellipse, metres.
    pub semi_major_m: f64,
    /// Semi-minor axis, metres (equal to the major: the error is circular).
    pub semi_minor_m: f64,
    /// Orientation of the major axis, degrees from north (0: arbitrary for a circle).
    pub orientation_deg: f64,
    /// Heading confidence, degrees (1.96 σ).
    pub heading_deg: f64,
    /// Speed confidence, m/s (1.96 σ).
    pub speed_mps: f64,
}

/// A first-order Gauss–Markov process.
#[derive(Clone, Debug)]
struct GaussMarkov {
    x: f64,
    sigma: f64,
    tau: f64,
}

impl GaussMarkov {
    /// σ NaN, infinite or negative → 0 (no error); τ NaN or ≤ 0 → white noise; τ = +∞ → a
    /// random constant.
    fn new(sigma: f64, tau: f64, w: f64) -> Self {
        let sigma = if sigma.is_finite() && sigma > 0.0 {
            sigma
        } else {
            0.0
        };
        let tau = if tau > 0.0 { tau } else { 0.0 };
        Self {
            x: sigma * w,
            sigma,
            tau,
        }
    }

    /// Advances by `dt` > 0 with the standard normal draw `w`.
    fn step(&mut self, dt: f64, w: f64) {
        let (phi, q) = if self.tau == f64::INFINITY {
            (1.0, 0.0)
        } else if self.tau == 0.0 {
            (0.0, 1.0)
        } else {
            let r = dt / self.tau;
            // sqrt(1 − e^{−2r}) via expm1: accurate for dt ≪ τ.
            ((-r).exp(), (-(-2.0 * r).exp_m1()).sqrt())
        };
        // With σ = 0 both terms are exactly 0.
        self.x = phi * self.x + self.sigma * q * w;
    }
}

/// The 95 % radius, in units of σ, of |b + n| for a fixed offset of length `k`·σ plus a
/// circular Gaussian n of per-axis σ: the quantile of the Rice distribution. With k = 0 it
/// is sqrt(−2 ln 0.05) = 2.4477; for k ≫ 1 it tends to k + 1.645.
fn rice_95(k: f64) -> f64 {
    if k == 0.0 {
        // The Rayleigh quantile in closed form (and no quadrature per case: this runs for
        // every case of a sweep).
        return (-2.0 * 0.05_f64.ln()).sqrt();
    }
    // Density in u = r/σ: u·exp(−(u−k)²/2)·I0e(u·k), with I0e(x) = e^{−x} I0(x) (no overflow).
    let pdf = |u: f64| u * (-(u - k) * (u - k) / 2.0).exp() * bessel_i0e(u * k);
    let (lo, hi) = ((k - 12.0).max(0.0), k + 12.0);
    const STEPS: usize = 4000;
    let h = (hi - lo) / STEPS as f64;
    let mut cdf = Vec::with_capacity(STEPS + 1);
    let (mut acc, mut prev) = (0.0, pdf(lo));
    cdf.push(0.0);
    for i in 1..=STEPS {
        let cur = pdf(lo + h * i as f64);
        acc += 0.5 * h * (prev + cur);
        cdf.push(acc);
        prev = cur;
    }
    // Normalise by the computed total: removes most of the quadrature error.
    let target = 0.95 * acc;
    let i = cdf.partition_point(|&c| c < target).clamp(1, STEPS);
    let (c0, c1) = (cdf[i - 1], cdf[i]);
    let frac = if c1 > c0 {
        (target - c0) / (c1 - c0)
    } else {
        0.0
    };
    lo + h * ((i - 1) as f64 + frac)
}

/// The exponentially scaled modified Bessel function e^{−x}·I0(x) for x ≥ 0: the polynomial
/// approximations of Abramowitz & Stegun 9.8.1 and 9.8.2 (relative error < 2e-7).
fn bessel_i0e(x: f64) -> f64 {
    let x = x.abs();
    if x <= 3.75 {
        let t = (x / 3.75) * (x / 3.75);
        let i0 = 1.0
            + t * (3.515_622_9
                + t * (3.089_942_4
                    + t * (1.206_749_2 + t * (0.265_973_2 + t * (0.036_076_8 + t * 0.004_581_3)))));
        i0 * (-x).exp()
    } else {
        let t = 3.75 / x;
        let p = 0.398_942_28
            + t * (0.013_285_92
                + t * (0.002_253_19
                    + t * (-0.001_575_65
                        + t * (0.009_162_81
                            + t * (-0.020_577_06
                                + t * (0.026_355_37 + t * (-0.016_476_33 + t * 0.003_923_77)))))));
        p / x.sqrt()
    }
}

/// The GNSS error of one station over a case.
#[derive(Clone, Debug)]
pub struct GnssError {
    rng: Rng,
    east: GaussMarkov,
    north: GaussMarkov,
    heading: GaussMarkov,
    speed: GaussMarkov,
    bias: [f64; 2],
    last_t: Option<f64>,
    confidence: Confidence,
}

impl GnssError {
    /// The error processes for one station, drawn from `rng` (its GNSS stream).
    ///
    /// Draws, always in this order and whatever the configuration: one uniform for the bias
    /// direction, four standard normals for the stationary start (east, north, heading,
    /// speed), then four standard normals per advancing [`at`](Self::at). A σ of 0 still
    /// consumes its draws, so across a sweep of σ every case sees the same underlying noise
    /// (its error scales with σ), and with σ = 0 the output is exactly 0.
    pub fn new(cfg: &GnssConfig, mut rng: Rng) -> Self {
        let angle = rng.random::<f64>() * core::f64::consts::TAU;
        let bias_m = if cfg.bias_m.is_finite() && cfg.bias_m > 0.0 {
            cfg.bias_m
        } else {
            0.0
        };
        let mut w = || -> f64 { StandardNormal.sample(&mut rng) };
        let east = GaussMarkov::new(cfg.sigma_m, cfg.tau_s, w());
        let north = GaussMarkov::new(cfg.sigma_m, cfg.tau_s, w());
        let heading = GaussMarkov::new(cfg.heading_sigma_deg, cfg.heading_tau_s, w());
        let speed = GaussMarkov::new(cfg.speed_sigma_mps, cfg.speed_tau_s, w());
        let radius = Self::radius_95(east.sigma, bias_m);
        let confidence = Confidence {
            semi_major_m: radius,
            semi_minor_m: radius,
            orientation_deg: 0.0,
            heading_deg: 1.96 * heading.sigma,
            speed_mps: 1.96 * speed.sigma,
        };
        Self {
            rng,
            east,
            north,
            heading,
            speed,
            // sin/cos of the same angle: with bias 0 both are exactly 0.
            bias: [bias_m * angle.sin(), bias_m * angle.cos()],
            last_t: None,
            confidence,
        }
    }

    /// The 95 % radius of bias + noise (see [`confidence`](Self::confidence)).
    fn radius_95(sigma: f64, bias: f64) -> f64 {
        if sigma == 0.0 {
            bias
        } else {
            sigma * rice_95(bias / sigma)
        }
    }

    /// The error at time `t_s` (seconds). Times must be non-decreasing: the processes advance
    /// from the last sample time; an equal, earlier or NaN time returns the current error
    /// unchanged without drawing. The first call only sets the clock (the processes start
    /// stationary, so their value there is already a proper sample).
    pub fn at(&mut self, t_s: f64) -> Fix {
        match self.last_t {
            None if !t_s.is_nan() => self.last_t = Some(t_s),
            Some(last) if t_s > last => {
                let dt = t_s - last;
                for p in [
                    &mut self.east,
                    &mut self.north,
                    &mut self.heading,
                    &mut self.speed,
                ] {
                    let w: f64 = StandardNormal.sample(&mut self.rng);
                    p.step(dt, w);
                }
                self.last_t = Some(t_s);
            }
            _ => {}
        }
        self.current()
    }

    /// The error at the last sample time, without advancing.
    pub fn current(&self) -> Fix {
        Fix {
            offset_m: [self.east.x + self.bias[0], self.north.x + self.bias[1]],
            heading_deg: self.heading.x,
            speed_mps: self.speed.x,
        }
    }

    /// The 95 % confidence an honest receiver would report for this model. Position: the
    /// radius that contains the total error (bias + Gauss–Markov part) with 95 %
    /// probability. The receiver knows how large its bias can be but not its direction, so
    /// that radius is the 95 % quantile of the Rice distribution (σ·2.448 without bias,
    /// → bias + 1.645·σ for a dominant bias, the bias itself with σ = 0). The error is
    /// circular, so semi-major = semi-minor and the orientation is 0. Heading and speed:
    /// 1.96 σ. Constant over the case (computed once in [`new`](Self::new)).
    pub fn confidence(&self) -> Confidence {
        self.confidence
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{stream, Stream};

    fn series(cfg: &GnssConfig, seed: u64, dt: f64, n: usize) -> Vec<Fix> {
        let mut g = GnssError::new(cfg, stream(seed, Stream::Gnss));
        (0..n).map(|i| g.at(i as f64 * dt)).collect()
    }

    fn std(v: &[f64]) -> f64 {
        let m = v.iter().sum::<f64>() / v.len() as f64;
        (v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / v.len() as f64).sqrt()
    }

    fn autocorr(v: &[f64], lag: usize) -> f64 {
        let m = v.iter().sum::<f64>() / v.len() as f64;
        let var = v.iter().map(|x| (x - m) * (x - m)).sum::<f64>();
        let cov: f64 = v.windows(lag + 1).map(|w| (w[0] - m) * (w[lag] - m)).sum();
        cov / var
    }

    #[test]
    fn stationary_sigma_and_autocorrelation() {
        let cfg = GnssConfig {
            sigma_m: 1.5,
            tau_s: 10.0,
            heading_sigma_deg: 1.0,
            heading_tau_s: 10.0,
            speed_sigma_mps: 0.1,
            speed_tau_s: 10.0,
            ..GnssConfig::default()
        };
        // 400 000 samples 1 s apart: 40 000 τ of data.
        let s = series(&cfg, 11, 1.0, 400_000);
        let comps: [(&str, Vec<f64>, f64); 4] = [
            ("east", s.iter().map(|f| f.offset_m[0]).collect(), 1.5),
            ("north", s.iter().map(|f| f.offset_m[1]).collect(), 1.5),
            ("heading", s.iter().map(|f| f.heading_deg).collect(), 1.0),
            ("speed", s.iter().map(|f| f.speed_mps).collect(), 0.1),
        ];
        for (name, v, sigma) in &comps {
            let (sd, r) = (std(v), autocorr(v, 10));
            println!(
                "GNSS {name}: σ measured {sd:.4} vs {sigma} ({:+.2} %), autocorrelation at \
                 lag τ {r:.4} vs e^-1 = {:.4}",
                (sd / sigma - 1.0) * 100.0,
                (-1.0f64).exp()
            );
            assert!((sd / sigma - 1.0).abs() < 0.03, "{name}: {sd}");
            assert!((r - (-1.0f64).exp()).abs() < 0.02, "{name}: {r}");
        }
        // East and north are independent.
        let (e, n) = (&comps[0].1, &comps[1].1);
        let cross: f64 = e.iter().zip(n).map(|(a, b)| a * b).sum::<f64>() / e.len() as f64;
        assert!((cross / (1.5 * 1.5)).abs() < 0.03, "{cross}");
    }

    #[test]
    fn irregular_sampling_keeps_the_statistics() {
        let cfg = GnssConfig {
            sigma_m: 2.0,
            tau_s: 5.0,
            ..GnssConfig::default()
        };
        let mut g = GnssError::new(&cfg, stream(5, Stream::Gnss));
        let (mut t, mut v) = (0.0, Vec::new());
        for i in 0..200_000 {
            t += if i % 2 == 0 { 0.1 } else { 4.9 };
            v.push(g.at(t).offset_m[0]);
        }
        // Samples 1, 2 (5.0 s, 5.1 s), 3, 4 … pair up 0.1 s apart: correlation e^{-0.02}.
        let sd = std(&v);
        assert!((sd / 2.0 - 1.0).abs() < 0.03, "{sd}");
        let pairs: Vec<(f64, f64)> = v[1..].chunks_exact(2).map(|c| (c[0], c[1])).collect();
        let r = pairs.iter().map(|(a, b)| a * b).sum::<f64>() / pairs.len() as f64 / 4.0;
        assert!((r - (-0.02f64).exp()).abs() < 0.03, "{r}");
        // and pairs 4.9 s apart correlate e^{-0.98}.
        let far: Vec<(f64, f64)> = v.chunks_exact(2).map(|c| (c[0], c[1])).collect();
        let r = far.iter().map(|(a, b)| a * b).sum::<f64>() / far.len() as f64 / 4.0;
        assert!((r - (-0.98f64).exp()).abs() < 0.03, "{r}");
    }

    #[test]
    fn sigma_zero_is_exact() {
        let cfg = GnssConfig::default();
        for f in series(&cfg, 1, 0.1, 10_000) {
            assert_eq!(f, Fix::default());
        }
        let g = GnssError::new(&cfg, stream(1, Stream::Gnss));
        assert_eq!(g.confidence(), Confidence::default());
        // A bias alone is exactly the bias, constant.
        let cfg = GnssConfig {
            bias_m: 2.0,
            ..GnssConfig::default()
        };
        let s = series(&cfg, 3, 0.1, 100);
        assert!(s.iter().all(|f| f.offset_m == s[0].offset_m));
        assert!((s[0].offset_m[0].hypot(s[0].offset_m[1]) - 2.0).abs() < 1e-12);
        let c = GnssError::new(&cfg, stream(3, Stream::Gnss)).confidence();
        assert_eq!((c.semi_major_m, c.heading_deg), (2.0, 0.0));
    }

    #[test]
    fn sigma_sweep_scales_the_same_noise() {
        let a = GnssConfig {
            sigma_m: 1.0,
            ..GnssConfig::urban()
        };
        let b = GnssConfig {
            sigma_m: 2.5,
            ..GnssConfig::urban()
        };
        let (sa, sb) = (series(&a, 9, 0.1, 500), series(&b, 9, 0.1, 500));
        for (x, y) in sa.iter().zip(&sb) {
            assert!((y.offset_m[0] - 2.5 * x.offset_m[0]).abs() < 1e-12);
            assert_eq!(x.heading_deg, y.heading_deg);
        }
    }

    #[test]
    fn deterministic_for_a_seed() {
        let cfg = GnssConfig {
            bias_m: 0.7,
            ..GnssConfig::urban()
        };
        assert_eq!(series(&cfg, 77, 0.1, 1000), series(&cfg, 77, 0.1, 1000));
        assert_ne!(series(&cfg, 77, 0.1, 10), series(&cfg, 78, 0.1, 10));
    }

    #[test]
    fn correlation_time_limits() {
        // τ = ∞: a random constant.
        let cfg = GnssConfig {
            sigma_m: 1.0,
            tau_s: f64::INFINITY,
            ..GnssConfig::default()
        };
        let s = series(&cfg, 2, 1.0, 100);
        assert!(s[0].offset_m[0] != 0.0 && s.iter().all(|f| f.offset_m == s[0].offset_m));
        // τ = 0 (or NaN, negative): white noise.
        for tau in [0.0, -1.0, f64::NAN] {
            let cfg = GnssConfig {
                sigma_m: 1.0,
                tau_s: tau,
                ..GnssConfig::default()
            };
            let v: Vec<f64> = series(&cfg, 2, 1.0, 100_000)
                .iter()
                .map(|f| f.offset_m[0])
                .collect();
            assert!(autocorr(&v, 1).abs() < 0.02 && (std(&v) - 1.0).abs() < 0.02);
        }
    }

    #[test]
    fn non_monotonic_and_non_finite_times() {
        let cfg = GnssConfig::urban();
        let mut g = GnssError::new(&cfg, stream(4, Stream::Gnss));
        let a = g.at(1.0);
        assert_eq!(g.at(1.0), a);
        assert_eq!(g.at(0.5), a);
        assert_eq!(g.at(f64::NAN), a);
        let b = g.at(f64::INFINITY);
        assert!(b.offset_m[0].is_finite() && b.speed_mps.is_finite());
        assert_eq!(g.at(5.0), b);
        // Invalid σ means no error.
        let cfg = GnssConfig {
            sigma_m: f64::NAN,
            heading_sigma_deg: -1.0,
            speed_sigma_mps: f64::INFINITY,
            bias_m: f64::NAN,
            ..GnssConfig::urban()
        };
        let mut g = GnssError::new(&cfg, stream(4, Stream::Gnss));
        assert_eq!(g.at(0.0), Fix::default());
        assert_eq!(g.at(3.0), Fix::default());
    }

    #[test]
    fn confidence_is_the_95_percent_radius() {
        assert!((rice_95(0.0) - (-2.0 * 0.05f64.ln()).sqrt()).abs() < 1e-4);
        // A dominant bias: k + 1.645 plus the ~1/(2k) of the tangential spread.
        assert!((rice_95(30.0) - 31.66).abs() < 0.02, "{}", rice_95(30.0));
        let c = GnssError::new(&GnssConfig::urban(), stream(0, Stream::Gnss)).confidence();
        assert!((c.semi_major_m - 1.5 * 2.4477).abs() < 1e-3);
        assert!((c.heading_deg - 1.96).abs() < 1e-12 && (c.speed_mps - 0.196).abs() < 1e-12);
        // Coverage over many cases with a bias: about 95 % of errors fall inside.
        let cfg = GnssConfig {
            sigma_m: 1.0,
            bias_m: 1.5,
            ..GnssConfig::urban()
        };
        let (mut inside, n) = (0, 20_000);
        let mut r = 0.0;
        for seed in 0..n {
            let mut g = GnssError::new(&cfg, stream(seed, Stream::Gnss));
            r = g.confidence().semi_major_m;
            let o = g.at(0.0).offset_m;
            inside += usize::from(o[0].hypot(o[1]) <= r);
        }
        let p = inside as f64 / n as f64;
        println!("GNSS 95 % radius with σ 1 m, bias 1.5 m: {r:.4} m, coverage {p:.4}");
        assert!((p - 0.95).abs() < 0.005, "{p}");
    }

    proptest::proptest! {
        #[test]
        fn finite_config_gives_finite_errors(
            sigma in 0f64..3.0, tau in 0f64..1e4, bias in 0f64..5.0,
            hs in 0f64..10.0, ss in 0f64..2.0,
            dts in proptest::collection::vec(0f64..100.0, 1..50),
        ) {
            let cfg = GnssConfig {
                sigma_m: sigma, tau_s: tau, bias_m: bias,
                heading_sigma_deg: hs, heading_tau_s: tau,
                speed_sigma_mps: ss, speed_tau_s: tau,
            };
            let mut g = GnssError::new(&cfg, stream(1, Stream::Gnss));
            let mut t = 0.0;
            for dt in dts {
                t += dt;
                let f = g.at(t);
                proptest::prop_assert!(f.offset_m.iter().all(|x| x.is_finite()));
                proptest::prop_assert!(f.heading_deg.is_finite() && f.speed_mps.is_finite());
            }
            let c = g.confidence();
            proptest::prop_assert!(c.semi_major_m.is_finite() && c.semi_major_m >= bias - 1e-9);
        }
    }
}
