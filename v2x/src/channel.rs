//! Packet delivery and latency of one link: is a CAM received, and how late.
//!
//! Delivery is either perfect, a fixed loss probability, or the 3GPP urban V2V path-loss
//! model (TR 37.885 v15, §6.2.1, Table 6.2.1-1) with log-normal shadowing against a receiver
//! sensitivity. Latency is a fixed part plus a non-negative jitter. Distances are metres,
//! latency configuration milliseconds (`f64`), delivered latency integer microseconds.
//!
//! Shadowing is drawn independently per packet: the spatial correlation of TR 37.885
//! (decorrelation distance 10 m LOS, 13 m NLOS/NLOSv as ns-3 implements it) is **not**
//! modelled. Real losses are
//! therefore burstier than these: consecutive CAMs of a slow car see nearly the same fade.

use crate::rng::{sibling, Rng};
use rand::RngExt;
use rand_distr::{Distribution, Exp1, StandardNormal};

/// The propagation condition of a link, decided by the scenario.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Path {
    /// Line of sight.
    Los,
    /// Blocked by a building (TR 37.885 "NLOS").
    NlosBuilding,
    /// Blocked by a vehicle (TR 37.885 "NLOSv").
    NlosVehicle,
}

/// How packets are lost. In TOML: `[channel.mode]` with `kind = "perfect"`,
/// `kind = "loss"` and `p = 0.1`, or `kind = "path_loss"` and any [`PathLossConfig`] field.
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Mode {
    /// Every packet is received.
    Perfect,
    /// Every packet is lost independently with probability `p` (clamped to [0, 1]; NaN
    /// loses every packet, so an invalid setting cannot pass as a good channel).
    Loss {
        /// Loss probability.
        p: f64,
    },
    /// The 3GPP urban V2V path-loss model.
    PathLoss(PathLossConfig),
}

impl Default for Mode {
    /// [`Mode::Perfect`]: the ideal baseline.
    fn default() -> Self {
        Mode::Perfect
    }
}

/// The link budget and the 3GPP TR 37.885 urban V2V model. Median path loss, d in metres,
/// f in GHz: LOS 38.77 + 16.7·log10 d + 18.2·log10 f; NLOS (building) 36.85 + 30·log10 d +
/// 18.9·log10 f; NLOSv = LOS + a vehicle blockage loss max(0, N(μ(d), σ_b²)) with μ(d) =
/// `blockage_mean_db` + max(0, 15·log10 d − 41). A packet is received when
/// P_tx + G_tx + G_rx − PL(d) − X ≥ sensitivity, X ~ N(0, σ²) the shadowing.
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct PathLossConfig {
    /// Carrier frequency, GHz.
    pub carrier_ghz: f64,
    /// Transmit power at the antenna port, dBm.
    pub tx_power_dbm: f64,
    /// Transmit antenna gain, dBi.
    pub tx_antenna_gain_dbi: f64,
    /// Receive antenna gain, dBi.
    pub rx_antenna_gain_dbi: f64,
    /// Receiver sensitivity: the lowest received power that decodes, dBm.
    pub sensitivity_dbm: f64,
    /// Distances below this (and ≤ 0) are taken as this, metres (not positive: 3 m).
    pub min_distance_m: f64,
    /// Shadowing standard deviation for LOS and NLOSv, dB.
    pub los_shadowing_db: f64,
    /// Shadowing standard deviation for NLOS (building), dB.
    pub nlos_shadowing_db: f64,
    /// Mean of the NLOSv blockage loss at d ≤ 540 m, dB.
    pub blockage_mean_db: f64,
    /// Standard deviation of the NLOSv blockage loss, dB.
    pub blockage_sigma_db: f64,
}

impl Default for PathLossConfig {
    /// Sources of each default:
    /// - `carrier_ghz` 5.9: the ITS-G5 control channel, 5 900 MHz (ETSI EN 302 663).
    /// - `tx_power_dbm` 23 and both antenna gains 3 dBi: the vehicle UE of the 3GPP V2X
    ///   evaluation assumptions (TR 36.885 Annex A, reused by TR 37.885); 23 dBm + 3 dBi is
    ///   well inside the 33 dBm EIRP limit of ETSI EN 302 571 for the control channel.
    ///   Cable losses are assumed to be included (none added).
    /// - `sensitivity_dbm` −82: IEEE 802.11-2016 Table 17-18, minimum sensitivity at 10 MHz
    ///   channel spacing for 6 Mb/s (QPSK ½), the ITS-G5 default rate. A minimum requirement:
    ///   real chipsets do several dB better, so this is conservative.
    /// - `min_distance_m` 3: the 3GPP V2X evaluation convention (TR 36.885 Annex A: below
    ///   3 m the path loss at 3 m is used), assumed to carry over to TR 37.885.
    /// - `los_shadowing_db` 3, `nlos_shadowing_db` 4: TR 37.885 Table 6.2.1-1, urban V2V
    ///   (LOS and NLOSv 3 dB, NLOS 4 dB).
    /// - `blockage_mean_db` 5, `blockage_sigma_db` 4: TR 37.885 §6.2.1 NLOSv, the case of one
    ///   antenna at or below the blocker's height, which is the passenger-car case (antennas
    ///   and car blockers both 1.6 m). For a truck or bus blocker (both antennas below it)
    ///   TR 37.885 gives 9 dB and 4.5 dB. Truncated at 0 dB, as ns-3's implementation does.
    fn default() -> Self {
        Self {
            carrier_ghz: 5.9,
            tx_power_dbm: 23.0,
            tx_antenna_gain_dbi: 3.0,
            rx_antenna_gain_dbi: 3.0,
            sensitivity_dbm: -82.0,
            min_distance_m: 3.0,
            los_shadowing_db: 3.0,
            nlos_shadowing_db: 4.0,
            blockage_mean_db: 5.0,
            blockage_sigma_db: 4.0,
        }
    }
}

impl PathLossConfig {
    fn distance(&self, d: f64) -> f64 {
        let min = if self.min_distance_m > 0.0 {
            self.min_distance_m
        } else {
            3.0
        };
        d.max(min)
    }

    /// The median path loss (no shadowing, no blockage) in dB at `distance_m`.
    pub fn median_loss_db(&self, distance_m: f64, path: Path) -> f64 {
        let (d, f) = (self.distance(distance_m).log10(), self.carrier_ghz.log10());
        match path {
            Path::Los | Path::NlosVehicle => 38.77 + 16.7 * d + 18.2 * f,
            Path::NlosBuilding => 36.85 + 30.0 * d + 18.9 * f,
        }
    }

    /// The fade margin without shadowing: P_tx + G_tx + G_rx − PL − sensitivity, dB.
    pub fn margin_db(&self, distance_m: f64, path: Path) -> f64 {
        self.tx_power_dbm + self.tx_antenna_gain_dbi + self.rx_antenna_gain_dbi
            - self.median_loss_db(distance_m, path)
            - self.sensitivity_dbm
    }

    fn shadowing_db(&self, path: Path) -> f64 {
        sanitize_sigma(match path {
            Path::Los | Path::NlosVehicle => self.los_shadowing_db,
            Path::NlosBuilding => self.nlos_shadowing_db,
        })
    }

    /// The mean of the (untruncated) NLOSv blockage loss at `distance_m`, dB.
    fn blockage_mean(&self, distance_m: f64) -> f64 {
        let d = self.distance(distance_m).log10();
        self.blockage_mean_db + (15.0 * d - 41.0).max(0.0)
    }
}

/// Jitter added to the fixed latency; always ≥ 0. In TOML: `jitter = { kind = "none" }`,
/// `{ kind = "uniform", max_ms = 5.0 }`, `{ kind = "exponential", mean_ms = 2.0 }` or
/// `{ kind = "normal", sigma_ms = 1.0 }`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize, serde::Serialize, Default)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Jitter {
    /// No jitter.
    #[default]
    None,
    /// Uniform on [0, `max_ms`).
    Uniform {
        /// Upper end, ms.
        max_ms: f64,
    },
    /// Exponential with mean `mean_ms`.
    Exponential {
        /// Mean, ms.
        mean_ms: f64,
    },
    /// A zero-mean normal truncated at 0, i.e. half-normal |N(0, σ²)|: mean σ·sqrt(2/π),
    /// standard deviation σ·sqrt(1 − 2/π).
    Normal {
        /// σ of the underlying normal, ms.
        sigma_ms: f64,
    },
}

/// Latency of a received packet: `fixed_ms` + jitter.
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct Latency {
    /// The fixed part, ms (negative or NaN: 0).
    pub fixed_ms: f64,
    /// The random part.
    pub jitter: Jitter,
}

impl Default for Latency {
    /// Zero latency, no jitter: the ideal baseline (no source needed).
    fn default() -> Self {
        Self {
            fixed_ms: 0.0,
            jitter: Jitter::None,
        }
    }
}

/// A channel: how packets are lost, and how late the others arrive.
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct ChannelConfig {
    /// Delivery model.
    pub mode: Mode,
    /// Latency model.
    pub latency: Latency,
}

impl Default for ChannelConfig {
    /// Perfect delivery with zero latency: the ideal baseline (no source needed).
    fn default() -> Self {
        Self {
            mode: Mode::Perfect,
            latency: Latency::default(),
        }
    }
}

/// The fate of one packet.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Delivery {
    /// Not received.
    Lost,
    /// Received after `latency_us` microseconds (≥ 0).
    Received {
        /// Latency, µs.
        latency_us: i64,
    },
}

/// σ NaN, infinite or negative → 0 (deterministic).
fn sanitize_sigma(s: f64) -> f64 {
    if s.is_finite() && s > 0.0 {
        s
    } else {
        0.0
    }
}

/// Loss probability: clamped to [0, 1], NaN → 1.
fn sanitize_p(p: f64) -> f64 {
    if p.is_nan() {
        1.0
    } else {
        p.clamp(0.0, 1.0)
    }
}

/// Φ(x / σ), the probability that N(0, σ²) ≤ x; σ = 0 is the step at 0 (x = 0 counts as
/// received, matching the "≥ sensitivity" rule).
fn norm_cdf(x: f64, sigma: f64) -> f64 {
    if x.is_nan() {
        0.0
    } else if sigma == 0.0 {
        if x >= 0.0 {
            1.0
        } else {
            0.0
        }
    } else {
        0.5 * libm::erfc(-x / (sigma * core::f64::consts::SQRT_2))
    }
}

/// The probability that a packet is received, from the model's distributions (no draws):
/// Perfect 1; `Loss { p }` 1 − p; path loss Φ(margin / σ), for NLOSv integrated over the
/// truncated blockage loss (Simpson, 2 000 intervals over μ ± 10 σ_b).
///
/// A distance ≤ 0 or below the minimum is taken as the minimum distance; NaN gives 0; +∞
/// gives 0.
pub fn delivery_probability(cfg: &ChannelConfig, distance_m: f64, path: Path) -> f64 {
    match cfg.mode {
        Mode::Perfect => 1.0,
        Mode::Loss { p } => 1.0 - sanitize_p(p),
        Mode::PathLoss(pl) => {
            if distance_m.is_nan() {
                return 0.0;
            }
            let m = pl.margin_db(distance_m, path);
            let s = pl.shadowing_db(path);
            match path {
                Path::Los | Path::NlosBuilding => norm_cdf(m, s),
                Path::NlosVehicle => {
                    let (mu, sb) = (
                        pl.blockage_mean(distance_m),
                        sanitize_sigma(pl.blockage_sigma_db),
                    );
                    if sb == 0.0 || !mu.is_finite() {
                        return norm_cdf(m - mu.max(0.0), s);
                    }
                    // P(B' ≤ 0)·Φ(m/σ) + ∫₀^∞ φ_B(b)·Φ((m − b)/σ) db.
                    let mut p = norm_cdf(-mu, sb) * norm_cdf(m, s);
                    let (lo, hi) = ((mu - 10.0 * sb).max(0.0), (mu + 10.0 * sb).max(0.0));
                    if hi > lo {
                        const N: usize = 2000;
                        let h = (hi - lo) / N as f64;
                        let f = |b: f64| {
                            let z = (b - mu) / sb;
                            (-0.5 * z * z).exp() / (sb * (2.0 * core::f64::consts::PI).sqrt())
                                * norm_cdf(m - b, s)
                        };
                        let mut acc = f(lo) + f(hi);
                        for i in 1..N {
                            acc += f(lo + h * i as f64) * if i % 2 == 1 { 4.0 } else { 2.0 };
                        }
                        p += acc * h / 3.0;
                    }
                    p.clamp(0.0, 1.0)
                }
            }
        }
    }
}

/// One link's (or one receiver's) channel, with its own random streams.
#[derive(Clone, Debug)]
pub struct Channel {
    cfg: ChannelConfig,
    loss: Rng,
    latency: Rng,
}

impl Channel {
    /// A channel drawing from `rng` (the case's channel stream). Loss draws come from `rng`;
    /// latency draws from an independent sibling stream of it, so a change of the loss model
    /// leaves the latencies of the received packets unchanged and vice versa.
    ///
    /// Draws per [`transmit`](Self::transmit), whatever the outcome: `Loss` one uniform;
    /// `PathLoss` two standard normals (shadowing, blockage — the blockage one is drawn on
    /// every path); `Perfect` none; latency one draw of its jitter (none for `None`).
    pub fn new(cfg: &ChannelConfig, rng: Rng) -> Self {
        Self {
            cfg: *cfg,
            latency: sibling(&rng),
            loss: rng,
        }
    }

    /// The configuration in use.
    pub fn config(&self) -> &ChannelConfig {
        &self.cfg
    }

    /// Sends one packet over `distance_m` on `path`. Distances ≤ 0 are the minimum distance;
    /// a NaN or infinite distance loses the packet under `PathLoss` (and is ignored by
    /// `Perfect` and `Loss`).
    pub fn transmit(&mut self, distance_m: f64, path: Path) -> Delivery {
        let received = match self.cfg.mode {
            Mode::Perfect => true,
            Mode::Loss { p } => self.loss.random::<f64>() >= sanitize_p(p),
            Mode::PathLoss(pl) => {
                let z_shadow: f64 = StandardNormal.sample(&mut self.loss);
                let z_block: f64 = StandardNormal.sample(&mut self.loss);
                if distance_m.is_nan() {
                    false
                } else {
                    let mut loss = pl.shadowing_db(path) * z_shadow;
                    if path == Path::NlosVehicle {
                        let b = pl.blockage_mean(distance_m)
                            + sanitize_sigma(pl.blockage_sigma_db) * z_block;
                        loss += b.max(0.0);
                    }
                    // P_rx ≥ sensitivity ⇔ X (+ B) ≤ margin; NaN margins compare false.
                    loss <= pl.margin_db(distance_m, path)
                }
            }
        };
        let latency_us = self.latency_us();
        if received {
            Delivery::Received { latency_us }
        } else {
            Delivery::Lost
        }
    }

    /// Draws one latency, µs, rounded to nearest and saturating (never negative).
    fn latency_us(&mut self) -> i64 {
        let l = self.cfg.latency;
        let fixed = if l.fixed_ms > 0.0 { l.fixed_ms } else { 0.0 };
        let jitter = match l.jitter {
            Jitter::None => 0.0,
            Jitter::Uniform { max_ms } => self.latency.random::<f64>() * nonneg(max_ms),
            Jitter::Exponential { mean_ms } => {
                let e: f64 = Exp1.sample(&mut self.latency);
                e * nonneg(mean_ms)
            }
            Jitter::Normal { sigma_ms } => {
                let z: f64 = StandardNormal.sample(&mut self.latency);
                z.abs() * nonneg(sigma_ms)
            }
        };
        // `as` saturates and maps NaN to 0; the sum of non-negatives is ≥ 0 (or +∞).
        ((fixed + jitter) * 1000.0).round() as i64
    }
}

/// Negative or NaN → 0.
fn nonneg(x: f64) -> f64 {
    if x > 0.0 {
        x
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{stream, Stream};

    fn channel(cfg: ChannelConfig, seed: u64) -> Channel {
        Channel::new(&cfg, stream(seed, Stream::Channel))
    }

    fn path_loss() -> ChannelConfig {
        ChannelConfig {
            mode: Mode::PathLoss(PathLossConfig::default()),
            ..ChannelConfig::default()
        }
    }

    fn measured_pdr(cfg: ChannelConfig, d: f64, path: Path, n: usize) -> f64 {
        let mut c = channel(cfg, 17);
        let ok = (0..n)
            .filter(|_| matches!(c.transmit(d, path), Delivery::Received { .. }))
            .count();
        ok as f64 / n as f64
    }

    #[test]
    fn perfect_never_loses_zero_latency() {
        let mut c = channel(ChannelConfig::default(), 1);
        for d in [0.0, 10.0, 1e6, f64::NAN, -5.0] {
            for path in [Path::Los, Path::NlosBuilding, Path::NlosVehicle] {
                assert_eq!(c.transmit(d, path), Delivery::Received { latency_us: 0 });
                assert_eq!(
                    delivery_probability(&ChannelConfig::default(), d, path),
                    1.0
                );
            }
        }
    }

    #[test]
    fn fixed_loss_rate() {
        for p in [0.0, 0.1, 0.5, 0.9, 1.0] {
            let cfg = ChannelConfig {
                mode: Mode::Loss { p },
                ..ChannelConfig::default()
            };
            let got = measured_pdr(cfg, 50.0, Path::Los, 200_000);
            assert!((got - (1.0 - p)).abs() < 0.005, "p {p}: {got}");
            assert_eq!(delivery_probability(&cfg, 50.0, Path::Los), 1.0 - p);
        }
        let nan = ChannelConfig {
            mode: Mode::Loss { p: f64::NAN },
            ..ChannelConfig::default()
        };
        assert_eq!(measured_pdr(nan, 1.0, Path::Los, 100), 0.0);
        assert_eq!(delivery_probability(&nan, 1.0, Path::Los), 0.0);
    }

    #[test]
    fn path_loss_pdr_shape() {
        let cfg = path_loss();
        let mut prev = [1.0f64; 3];
        let mut d = 3.0;
        while d < 5000.0 {
            let p = [Path::Los, Path::NlosBuilding, Path::NlosVehicle]
                .map(|path| delivery_probability(&cfg, d, path));
            for i in 0..3 {
                assert!(p[i] <= prev[i] + 1e-12, "not decreasing at {d} m, path {i}");
            }
            assert!(
                p[1] <= p[0] && p[2] <= p[0],
                "NLOS above LOS at {d} m: {p:?}"
            );
            prev = p;
            d *= 1.05;
        }
        // Report the ranges the defaults give.
        for path in [Path::Los, Path::NlosBuilding, Path::NlosVehicle] {
            let range = |target: f64| {
                let (mut lo, mut hi) = (3.0f64, 1e5f64);
                for _ in 0..100 {
                    let mid = (lo * hi).sqrt();
                    if delivery_probability(&cfg, mid, path) > target {
                        lo = mid
                    } else {
                        hi = mid
                    }
                }
                lo
            };
            println!(
                "default path loss, {path:?}: PDR 90 % up to {:.0} m, 50 % at {:.0} m",
                range(0.9),
                range(0.5)
            );
        }
    }

    #[test]
    fn measured_pdr_matches_analytic() {
        let cfg = path_loss();
        for (path, ds) in [
            (Path::Los, [500.0, 2000.0, 3000.0, 4000.0]),
            (Path::NlosBuilding, [50.0, 80.0, 100.0, 130.0]),
            (Path::NlosVehicle, [300.0, 800.0, 1500.0, 2500.0]),
        ] {
            for d in ds {
                let want = delivery_probability(&cfg, d, path);
                let got = measured_pdr(cfg, d, path, 100_000);
                assert!(
                    (got - want).abs() < 0.007,
                    "{path:?} {d} m: {got} vs {want}"
                );
            }
        }
    }

    #[test]
    fn odd_distances() {
        let cfg = path_loss();
        for path in [Path::Los, Path::NlosBuilding, Path::NlosVehicle] {
            let at_min = delivery_probability(&cfg, 3.0, path);
            assert_eq!(delivery_probability(&cfg, 0.0, path), at_min);
            assert_eq!(delivery_probability(&cfg, -10.0, path), at_min);
            assert_eq!(delivery_probability(&cfg, f64::NAN, path), 0.0);
            assert_eq!(delivery_probability(&cfg, f64::INFINITY, path), 0.0);
            let mut c = channel(cfg, 3);
            assert_eq!(c.transmit(f64::NAN, path), Delivery::Lost);
            assert_eq!(c.transmit(f64::INFINITY, path), Delivery::Lost);
            // 0 m and −10 m are the 3 m minimum, a fade margin of 50 dB (NLOS 45 dB, NLOSv
            // 5 dB of blockage less) against σ of 3–4 dB: received, at the default zero latency.
            assert!(at_min > 1.0 - 1e-9, "{path:?}: {at_min}");
            assert_eq!(c.transmit(0.0, path), Delivery::Received { latency_us: 0 });
            assert_eq!(
                c.transmit(-10.0, path),
                Delivery::Received { latency_us: 0 }
            );
        }
    }

    /// A distance below the minimum draws exactly as the minimum does, and there the loss
    /// frequency is the analytic one. The minimum is put where about half the packets are
    /// lost, so that both outcomes occur and the distance matters.
    #[test]
    fn below_the_minimum_distance_is_the_minimum() {
        const N: usize = 20_000;
        for (path, min) in [
            (Path::Los, 3000.0),
            (Path::NlosBuilding, 100.0),
            (Path::NlosVehicle, 800.0),
        ] {
            let cfg = ChannelConfig {
                mode: Mode::PathLoss(PathLossConfig {
                    min_distance_m: min,
                    ..PathLossConfig::default()
                }),
                latency: Latency {
                    fixed_ms: 1.0,
                    jitter: Jitter::Uniform { max_ms: 2.0 },
                },
            };
            let p = delivery_probability(&cfg, min, path);
            assert!((0.2..0.8).contains(&p), "{path:?}: {p}");
            let draws = |d: f64| {
                let mut c = channel(cfg, 3);
                (0..N).map(|_| c.transmit(d, path)).collect::<Vec<_>>()
            };
            let at_min = draws(min);
            for d in [0.0, -10.0, min / 2.0] {
                assert!(draws(d) == at_min, "{path:?} at {d} m");
            }
            assert!(draws(min * 1.5) != at_min, "{path:?}: the distance matters");
            let latencies: Vec<i64> = at_min
                .iter()
                .filter_map(|d| match d {
                    Delivery::Received { latency_us } => Some(*latency_us),
                    Delivery::Lost => None,
                })
                .collect();
            // Within 5 σ of the binomial mean (a chance failure about once in 1.7 million).
            let (n, k) = (N as f64, latencies.len() as f64);
            let sigma = (n * p * (1.0 - p)).sqrt();
            assert!(
                (k - n * p).abs() < 5.0 * sigma,
                "{path:?}: {k} received of {n}, expected {:.0} ± {:.0}",
                n * p,
                5.0 * sigma
            );
            assert!(latencies.iter().all(|l| (1000..=3000).contains(l)));
        }
    }

    fn latency_stats(jitter: Jitter, fixed_ms: f64) -> (f64, f64, i64) {
        let cfg = ChannelConfig {
            latency: Latency { fixed_ms, jitter },
            ..ChannelConfig::default()
        };
        let mut c = channel(cfg, 5);
        let v: Vec<i64> = (0..200_000)
            .map(|_| match c.transmit(10.0, Path::Los) {
                Delivery::Received { latency_us } => latency_us,
                Delivery::Lost => unreachable!(),
            })
            .collect();
        let ms: Vec<f64> = v.iter().map(|&u| u as f64 / 1000.0).collect();
        let mean = ms.iter().sum::<f64>() / ms.len() as f64;
        let sd = (ms.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / ms.len() as f64).sqrt();
        (mean, sd, *v.iter().min().unwrap())
    }

    #[test]
    fn latency_distributions() {
        let close = |a: f64, b: f64| (a - b).abs() < 0.01 * b.max(1.0);
        let (m, s, min) = latency_stats(Jitter::None, 2.5);
        assert!(m == 2.5 && s == 0.0 && min == 2500);
        let (m, s, min) = latency_stats(Jitter::Uniform { max_ms: 10.0 }, 1.0);
        assert!(
            close(m, 6.0) && close(s, 10.0 / 12f64.sqrt()) && min >= 1000,
            "{m} {s}"
        );
        let (m, s, min) = latency_stats(Jitter::Exponential { mean_ms: 4.0 }, 0.0);
        assert!(close(m, 4.0) && close(s, 4.0) && min >= 0, "{m} {s}");
        let sigma = 3.0;
        let (m, s, min) = latency_stats(Jitter::Normal { sigma_ms: sigma }, 2.0);
        let hm = sigma * (2.0 / core::f64::consts::PI).sqrt();
        let hs = sigma * (1.0 - 2.0 / core::f64::consts::PI).sqrt();
        assert!(close(m, 2.0 + hm) && close(s, hs) && min >= 2000, "{m} {s}");
        // Nonsense parameters give 0 jitter and never a negative latency.
        let (m, _, min) = latency_stats(Jitter::Normal { sigma_ms: f64::NAN }, -4.0);
        assert!(m == 0.0 && min == 0);
    }

    #[test]
    fn loss_model_does_not_shift_latency_draws() {
        let lat = Latency {
            fixed_ms: 1.0,
            jitter: Jitter::Exponential { mean_ms: 3.0 },
        };
        let mut a = channel(
            ChannelConfig {
                mode: Mode::Perfect,
                latency: lat,
            },
            8,
        );
        let mut b = channel(
            ChannelConfig {
                mode: Mode::PathLoss(PathLossConfig::default()),
                latency: lat,
            },
            8,
        );
        let mut compared = 0;
        for _ in 0..2000 {
            let (x, y) = (a.transmit(3000.0, Path::Los), b.transmit(3000.0, Path::Los));
            if let Delivery::Received { .. } = y {
                assert_eq!(x, y);
                compared += 1;
            }
        }
        assert!(compared > 100);
    }

    #[test]
    fn deterministic_for_a_seed() {
        let cfg = ChannelConfig {
            mode: Mode::PathLoss(PathLossConfig::default()),
            latency: Latency {
                fixed_ms: 0.5,
                jitter: Jitter::Uniform { max_ms: 2.0 },
            },
        };
        let run = |seed| {
            let mut c = channel(cfg, seed);
            (0..500)
                .map(|i| c.transmit(f64::from(i) * 10.0, Path::NlosVehicle))
                .collect::<Vec<_>>()
        };
        assert_eq!(run(1), run(1));
        assert_ne!(run(1), run(2));
    }

    #[test]
    fn serde_reads_well() {
        let cfg: ChannelConfig = serde_json::from_str(
            r#"{"mode": {"kind": "path_loss", "tx_power_dbm": 20.0},
                "latency": {"fixed_ms": 1.5, "jitter": {"kind": "normal", "sigma_ms": 0.5}}}"#,
        )
        .unwrap();
        assert_eq!(
            cfg.mode,
            Mode::PathLoss(PathLossConfig {
                tx_power_dbm: 20.0,
                ..PathLossConfig::default()
            })
        );
        assert_eq!(cfg.latency.jitter, Jitter::Normal { sigma_ms: 0.5 });
        let cfg: ChannelConfig =
            serde_json::from_str(r#"{"mode": {"kind": "loss", "p": 0.2}}"#).unwrap();
        assert_eq!(
            (cfg.mode, cfg.latency),
            (Mode::Loss { p: 0.2 }, Latency::default())
        );
        let cfg: ChannelConfig = serde_json::from_str("{}").unwrap();
        assert_eq!(cfg, ChannelConfig::default());
        for bad in [
            r#"{"mode": {"kind": "loss", "p": 0.2, "q": 1}}"#,
            r#"{"mode": {"kind": "path_loss", "tx_power": 20.0}}"#,
            r#"{"mode": {"kind": "fading"}}"#,
            r#"{"latency": {"fixed": 1.0}}"#,
            r#"{"loss": 0.1}"#,
        ] {
            assert!(serde_json::from_str::<ChannelConfig>(bad).is_err(), "{bad}");
        }
        let back: ChannelConfig =
            serde_json::from_str(&serde_json::to_string(&path_loss()).unwrap()).unwrap();
        assert_eq!(back, path_loss());
    }

    proptest::proptest! {
        #[test]
        fn any_finite_input_is_sane(
            d in -1e6f64..1e7, p in -1f64..2.0, fixed in -10f64..1e3, j in -10f64..1e3,
            path in proptest::sample::select(vec![Path::Los, Path::NlosBuilding, Path::NlosVehicle]),
            kind in 0usize..3, jk in 0usize..4,
        ) {
            let mode = match kind {
                0 => Mode::Perfect,
                1 => Mode::Loss { p },
                _ => Mode::PathLoss(PathLossConfig::default()),
            };
            let jitter = match jk {
                0 => Jitter::None,
                1 => Jitter::Uniform { max_ms: j },
                2 => Jitter::Exponential { mean_ms: j },
                _ => Jitter::Normal { sigma_ms: j },
            };
            let cfg = ChannelConfig { mode, latency: Latency { fixed_ms: fixed, jitter } };
            let pdr = delivery_probability(&cfg, d, path);
            proptest::prop_assert!((0.0..=1.0).contains(&pdr));
            let mut c = channel(cfg, 1);
            for _ in 0..20 {
                if let Delivery::Received { latency_us } = c.transmit(d, path) {
                    proptest::prop_assert!(latency_us >= 0);
                }
            }
        }
    }
}
