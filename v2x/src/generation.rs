//! When a station sends a CAM: the generation rules of ETSI EN 302 637-2 v1.4.1 §6.1.3.
//!
//! Times are `i64` milliseconds of the scenario clock, passed in by the caller.
//!
//! Follows Artery's `CaService::checkTriggeringConditions` (riebl/artery), which implements
//! the same clause:
//! - at each check (every T_CheckCamGen), if at least T_GenCam_DCC has elapsed since the
//!   last CAM and the heading, position or speed changed by more than its threshold since
//!   that CAM, send one and set T_GenCam := the elapsed time; reset the low-dynamics counter;
//! - else, if at least T_GenCam has elapsed, send one; after N_GenCam consecutive such
//!   time-triggered CAMs, set T_GenCam := T_GenCamMax (the counter is not reset by that,
//!   only by a dynamics trigger, as in Artery);
//! - the low-frequency container goes into the first CAM and then into a CAM when at least
//!   500 ms have passed since the last CAM that carried it; T_GenCam starts at T_GenCamMax.
//!
//! Where this differs from Artery:
//! - the first check always sends a CAM ([`Trigger::First`]); Artery instead starts with a
//!   "last CAM" at activation time and default-initialised last values;
//! - the heading delta is the shortest angular difference (359° → 1° is 2°); Artery takes
//!   the plain absolute difference, so crossing north triggers;
//! - T_GenCam after a dynamics trigger is clamped to [T_GenCamMin, T_GenCamMax]; Artery only
//!   clamps above (its elapsed time is never below T_GenCamDcc ≥ T_GenCamMin anyway);
//! - T_GenCam_DCC is a configured constant (no DCC scheduler), clamped to
//!   [T_GenCamMin, T_GenCamMax] as Artery's `genCamDcc` clamps its DCC value;
//! - checks run on their own grid (`first_check + n·T_CheckCamGen`), not on the
//!   middleware's update events.

/// CAM generation parameters, milliseconds and SI units.
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct GenerationConfig {
    /// T_CheckCamGen: the period of the rule checks, ms (≤ T_GenCamMin per §6.1.3;
    /// values < 1 are taken as 1).
    pub check_interval_ms: i64,
    /// T_GenCamMin, ms.
    pub gen_cam_min_ms: i64,
    /// T_GenCamMax, ms.
    pub gen_cam_max_ms: i64,
    /// T_GenCam_DCC: the minimum time between CAMs imposed by congestion control, ms.
    pub gen_cam_dcc_ms: i64,
    /// Heading change that triggers a CAM, degrees (strictly more than this).
    pub heading_delta_deg: f64,
    /// Position change that triggers a CAM, metres (strictly more than this).
    pub position_delta_m: f64,
    /// Speed change that triggers a CAM, m/s (strictly more than this).
    pub speed_delta_mps: f64,
    /// N_GenCam: consecutive time-triggered CAMs after which T_GenCam := T_GenCamMax.
    pub n_gen_cam: u32,
    /// Minimum time between CAMs carrying the low-frequency container, ms.
    pub low_frequency_interval_ms: i64,
}

impl Default for GenerationConfig {
    /// All from ETSI EN 302 637-2 v1.4.1 §6.1.3 (generation and low-frequency container
    /// rules): T_GenCamMin 100 ms, T_GenCamMax 1000 ms, heading 4°, position 4 m,
    /// speed 0.5 m/s, N_GenCam 3, low-frequency container every ≥ 500 ms.
    /// T_CheckCamGen 100 ms: the largest the clause allows (≤ T_GenCamMin), and the
    /// middleware update interval Artery usually runs with. T_GenCam_DCC 100 ms: T_GenCamMin, i.e. no DCC
    /// restriction (the uncongested channel; Artery's value with `withDccRestriction` off).
    fn default() -> Self {
        Self {
            check_interval_ms: 100,
            gen_cam_min_ms: 100,
            gen_cam_max_ms: 1000,
            gen_cam_dcc_ms: 100,
            heading_delta_deg: 4.0,
            position_delta_m: 4.0,
            speed_delta_mps: 0.5,
            n_gen_cam: 3,
            low_frequency_interval_ms: 500,
        }
    }
}

/// What the station believes about itself (its GNSS fix), used for the deltas.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Kinematics {
    /// Position (east, north) in the scenario frame, metres.
    pub position: [f64; 2],
    /// ETSI heading, degrees (0 = north, clockwise); any real value, compared modulo 360.
    pub heading_deg: f64,
    /// Speed, m/s.
    pub speed_mps: f64,
}

/// Why a CAM was sent.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Trigger {
    /// The first check after activation.
    First,
    /// Heading changed by more than the threshold.
    Heading,
    /// Position changed by more than the threshold.
    Position,
    /// Speed changed by more than the threshold.
    Speed,
    /// T_GenCam elapsed without a dynamics trigger.
    Time,
}

/// A CAM to send.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Generated {
    /// The check instant at which it was generated, ms. The kinematics it was decided on are
    /// those passed to that [`CamGenerator::poll`] (sampled at `now_ms`, which is at most
    /// one caller slot later when the check phase is off the caller's slot grid).
    pub at_ms: i64,
    /// Why.
    pub trigger: Trigger,
    /// Whether it carries the low-frequency container.
    pub low_frequency: bool,
}

/// The CAM generation state machine of one station.
#[derive(Clone, Debug)]
pub struct CamGenerator {
    cfg: GenerationConfig,
    next_check_ms: i64,
    last: Option<(i64, Kinematics)>,
    last_low_frequency_ms: Option<i64>,
    t_gen_cam_ms: i64,
    low_dynamics_count: u32,
}

/// Shortest angular difference in degrees, in [0, 180]; NaN if either is not finite.
fn heading_delta(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(360.0);
    d.min(360.0 - d)
}

impl CamGenerator {
    /// A generator whose first check is at `first_check_ms` (the SIL draws a phase in
    /// [0, check interval) so that stations are not synchronised with the scenario).
    /// Inconsistent timing parameters are made consistent rather than rejected: check
    /// interval ≥ 1, T_GenCamMin ≥ 0, T_GenCamMax ≥ T_GenCamMin, T_GenCam_DCC within
    /// [T_GenCamMin, T_GenCamMax]. NaN thresholds never trigger.
    pub fn new(cfg: GenerationConfig, first_check_ms: i64) -> Self {
        let mut cfg = cfg;
        cfg.check_interval_ms = cfg.check_interval_ms.max(1);
        cfg.gen_cam_min_ms = cfg.gen_cam_min_ms.max(0);
        cfg.gen_cam_max_ms = cfg.gen_cam_max_ms.max(cfg.gen_cam_min_ms);
        cfg.gen_cam_dcc_ms = cfg
            .gen_cam_dcc_ms
            .clamp(cfg.gen_cam_min_ms, cfg.gen_cam_max_ms);
        Self {
            cfg,
            next_check_ms: first_check_ms,
            last: None,
            last_low_frequency_ms: None,
            t_gen_cam_ms: cfg.gen_cam_max_ms,
            low_dynamics_count: 0,
        }
    }

    /// The configuration in use (after the consistency fixes of [`new`](Self::new)).
    pub fn config(&self) -> &GenerationConfig {
        &self.cfg
    }

    /// The current T_GenCam, ms.
    pub fn t_gen_cam_ms(&self) -> i64 {
        self.t_gen_cam_ms
    }

    /// The next check instant, ms.
    pub fn next_check_ms(&self) -> i64 {
        self.next_check_ms
    }

    /// Called with non-decreasing `now_ms` and the station's kinematics at `now_ms`. If one or
    /// more check instants are due (≤ now), the rules are evaluated **once**, at the latest
    /// of them, with `k`; earlier due instants are skipped, not replayed, because only the
    /// kinematics of `now` are known. The SIL calls this every 10 ms slot, so with a check
    /// interval ≥ the slot no instant is ever skipped. An earlier `now_ms` than a previous
    /// call finds no check due and returns `None`.
    pub fn poll(&mut self, now_ms: i64, k: &Kinematics) -> Option<Generated> {
        if now_ms < self.next_check_ms {
            return None;
        }
        let interval = i128::from(self.cfg.check_interval_ms);
        let behind = i128::from(now_ms) - i128::from(self.next_check_ms);
        let at = i128::from(self.next_check_ms) + behind / interval * interval;
        // at ≤ now_ms fits i64; the next one saturates at the end of time.
        let at = at as i64;
        self.next_check_ms = at.saturating_add(self.cfg.check_interval_ms);
        self.check(at, k)
    }

    /// The rules of §6.1.3 at check instant `at`.
    fn check(&mut self, at: i64, k: &Kinematics) -> Option<Generated> {
        let trigger = match self.last {
            None => Trigger::First,
            Some((last_ms, last_k)) => {
                let elapsed = at.saturating_sub(last_ms);
                if elapsed < self.cfg.gen_cam_dcc_ms {
                    return None;
                }
                let c = &self.cfg;
                let dp =
                    (k.position[0] - last_k.position[0]).hypot(k.position[1] - last_k.position[1]);
                let dynamics =
                    if heading_delta(k.heading_deg, last_k.heading_deg) > c.heading_delta_deg {
                        Some(Trigger::Heading)
                    } else if dp > c.position_delta_m {
                        Some(Trigger::Position)
                    } else if (k.speed_mps - last_k.speed_mps).abs() > c.speed_delta_mps {
                        Some(Trigger::Speed)
                    } else {
                        None
                    };
                match dynamics {
                    Some(t) => {
                        self.t_gen_cam_ms = elapsed.clamp(c.gen_cam_min_ms, c.gen_cam_max_ms);
                        self.low_dynamics_count = 0;
                        t
                    }
                    None if elapsed >= self.t_gen_cam_ms => {
                        self.low_dynamics_count = self.low_dynamics_count.saturating_add(1);
                        if self.low_dynamics_count >= c.n_gen_cam {
                            self.t_gen_cam_ms = c.gen_cam_max_ms;
                        }
                        Trigger::Time
                    }
                    None => return None,
                }
            }
        };
        let low_frequency = match self.last_low_frequency_ms {
            None => true,
            Some(t) => at.saturating_sub(t) >= self.cfg.low_frequency_interval_ms,
        };
        if low_frequency {
            self.last_low_frequency_ms = Some(at);
        }
        self.last = Some((at, *k));
        Some(Generated {
            at_ms: at,
            trigger,
            low_frequency,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Runs a generator from 0 to `end_ms` in 10 ms slots (as the SIL does), the kinematics a
    /// function of the slot time in seconds.
    fn run(first_check_ms: i64, end_ms: i64, f: impl Fn(f64) -> Kinematics) -> Vec<Generated> {
        let mut g = CamGenerator::new(GenerationConfig::default(), first_check_ms);
        (0..=end_ms / 10)
            .filter_map(|i| g.poll(i * 10, &f(i as f64 * 0.01)))
            .collect()
    }

    fn straight(v: f64) -> impl Fn(f64) -> Kinematics {
        move |t| Kinematics {
            position: [0.0, v * t],
            heading_deg: 0.0,
            speed_mps: v,
        }
    }

    fn times(g: &[Generated]) -> Vec<i64> {
        g.iter().map(|g| g.at_ms).collect()
    }

    #[test]
    fn straight_40_kmh_every_400_ms() {
        // 40 km/h = 11.11 m/s: 4 m takes 0.36 s, so the first check with more than 4 m is
        // the 4th (4.44 m; the 3rd has 3.33 m): every 400 ms, all position-triggered. The
        // checks fall at 37 + 100 n and are evaluated at the slots 40 + 100 n.
        let g = run(37, 10_000, straight(40.0 / 3.6));
        let want: Vec<i64> = (0..=24).map(|n| 37 + 400 * n).collect();
        assert_eq!(times(&g), want);
        assert_eq!(g[0].trigger, Trigger::First);
        assert!(g[1..].iter().all(|g| g.trigger == Trigger::Position));
    }

    #[test]
    fn straight_60_kmh_every_300_ms() {
        // 60 km/h = 16.67 m/s: 2 checks give 3.33 m, 3 give 5.0 m > 4 m: every 300 ms.
        let g = run(0, 10_000, straight(60.0 / 3.6));
        let want: Vec<i64> = (0..=33).map(|n| 300 * n).collect();
        assert_eq!(times(&g), want);
        assert!(g[1..].iter().all(|g| g.trigger == Trigger::Position));
    }

    #[test]
    fn low_frequency_container_every_500_ms_or_more() {
        for v in [40.0, 60.0] {
            let g = run(0, 10_000, straight(v / 3.6));
            let lf: Vec<i64> = g
                .iter()
                .filter(|g| g.low_frequency)
                .map(|g| g.at_ms)
                .collect();
            // 300 ms CAMs: 0, 600, 1200 … 9600 (300 < 500 ≤ 600); 400 ms CAMs: 0, 800, 1600 …
            // 9600 (the one at 10 000 is 400 ms after it).
            let (step, n) = if v == 40.0 { (800, 13) } else { (600, 17) };
            assert_eq!(lf, (0..n).map(|i| i * step).collect::<Vec<i64>>());
            // Every CAM without it is less than 500 ms after the last one with it.
            let mut last = 0;
            for c in &g {
                if c.low_frequency {
                    last = c.at_ms;
                } else {
                    assert!(c.at_ms - last < 500);
                }
            }
        }
        // A standing car (1 s CAMs) carries it every time.
        let g = run(0, 10_000, |_| Kinematics::default());
        assert_eq!(times(&g), (0..=10).map(|n| n * 1000).collect::<Vec<_>>());
        assert!(g.iter().all(|g| g.low_frequency));
    }

    #[test]
    fn turn_triggers_on_heading() {
        // 30°/s at 2 m/s from 350° (crossing north): 3° per check, so 6° > 4° after two
        // checks: every 200 ms; 0.4 m per 200 ms is far from the position threshold.
        let g = run(0, 5_000, |t| Kinematics {
            position: [2.0 * t, 0.0],
            heading_deg: (350.0 + 30.0 * t) % 360.0,
            speed_mps: 2.0,
        });
        let want: Vec<i64> = (0..=25).map(|n| 200 * n).collect();
        assert_eq!(times(&g), want);
        assert!(g[1..].iter().all(|g| g.trigger == Trigger::Heading));
    }

    #[test]
    fn heading_wrap_is_not_a_change() {
        // Oscillating ±1° around north: raw differences of 358° must not trigger.
        let g = run(0, 3_000, |t| Kinematics {
            heading_deg: if (t * 10.0).round() as i64 % 2 == 0 {
                359.0
            } else {
                1.0
            },
            ..Kinematics::default()
        });
        assert_eq!(times(&g), vec![0, 1000, 2000, 3000]);
        assert!(g[1..].iter().all(|g| g.trigger == Trigger::Time));
    }

    #[test]
    fn slow_acceleration_triggers_on_speed() {
        // 0.7 m/s² from standstill: +0.07 m/s per check, > 0.5 m/s after 8 checks (0.56);
        // position 0.35 t² moves at most 2.0 m between these CAMs up to 4 s.
        let g = run(0, 4_000, |t| Kinematics {
            position: [0.0, 0.35 * t * t],
            heading_deg: 0.0,
            speed_mps: 0.7 * t,
        });
        assert_eq!(times(&g), vec![0, 800, 1600, 2400, 3200, 4000]);
        assert!(g[1..].iter().all(|g| g.trigger == Trigger::Speed));
    }

    #[test]
    fn stop_falls_back_to_one_second() {
        // 60 km/h until 1 s, then braking at 3 m/s² to a stop at 6.556 s.
        let v0 = 60.0 / 3.6;
        let k = move |t: f64| {
            let (p, v) = if t <= 1.0 {
                (v0 * t, v0)
            } else {
                let tb = (t - 1.0).min(v0 / 3.0);
                (v0 + v0 * tb - 1.5 * tb * tb, v0 - 3.0 * tb)
            };
            Kinematics {
                position: [0.0, p],
                heading_deg: 0.0,
                speed_mps: v.max(0.0),
            }
        };
        let mut gen = CamGenerator::new(GenerationConfig::default(), 0);
        let mut got = Vec::new();
        for i in 0..=1200 {
            if let Some(c) = gen.poll(i * 10, &k(i as f64 * 0.01)) {
                got.push((c.at_ms, c.trigger, gen.t_gen_cam_ms()));
            }
        }
        use Trigger::*;
        // Cruise: position every 300 ms. At 1.2 s both position (4.94 m since 0.9 s) and
        // speed (0.6 m/s) have changed; position is checked first. Then −0.3 m/s per check:
        // speed every 200 ms (0.6 > 0.5 m/s, while only ~3.2 m are covered) down to 6.4 s
        // (0.47 m/s). At 6.6 s the car stands: 0.47 m/s and 4 cm of change trigger nothing,
        // so T_GenCam = 200 ms (the last dynamics interval) sends by time at 6.6, 6.8, 7.0;
        // after those N_GenCam = 3, T_GenCam = 1000 ms: 8.0, 9.0, 10.0, 11.0, 12.0 s.
        let mut want = vec![
            (0, First, 1000),
            (300, Position, 300),
            (600, Position, 300),
            (900, Position, 300),
            (1200, Position, 300),
        ];
        want.extend((0..=25).map(|n| (1400 + 200 * n, Speed, 200)));
        want.extend([
            (6600, Time, 200),
            (6800, Time, 200),
            (7000, Time, 1000),
            (8000, Time, 1000),
            (9000, Time, 1000),
            (10_000, Time, 1000),
            (11_000, Time, 1000),
            (12_000, Time, 1000),
        ]);
        assert_eq!(got, want);
    }

    #[test]
    fn dcc_limits_the_rate() {
        // T_GenCam_DCC 300 ms: a fast car (16.7 m/s, > 4 m per 300 ms) is held to 300 ms even
        // at 30 m/s, where 200 ms would otherwise trigger.
        let cfg = GenerationConfig {
            gen_cam_dcc_ms: 300,
            ..GenerationConfig::default()
        };
        let mut g = CamGenerator::new(cfg, 0);
        let f = straight(30.0);
        let t: Vec<i64> = (0..=300)
            .filter_map(|i| g.poll(i * 10, &f(i as f64 * 0.01)))
            .map(|c| c.at_ms)
            .collect();
        assert_eq!(t, (0..=10).map(|n| n * 300).collect::<Vec<_>>());
    }

    #[test]
    fn evaluates_at_most_one_check_per_poll() {
        let mut g = CamGenerator::new(GenerationConfig::default(), 50);
        let k = Kinematics::default();
        assert_eq!(g.poll(49, &k), None);
        assert_eq!(g.poll(50, &k).map(|c| c.at_ms), Some(50));
        assert_eq!(g.poll(60, &k), None);
        // Skipping 1 s: one evaluation, at the latest due instant 1050.
        let c = g.poll(1_099, &k).unwrap();
        assert_eq!((c.at_ms, c.trigger), (1050, Trigger::Time));
        assert_eq!(g.next_check_ms(), 1150);
        // Time going backwards: nothing due.
        assert_eq!(g.poll(0, &k), None);
    }

    #[test]
    fn odd_inputs_do_not_panic() {
        let cfg = GenerationConfig {
            check_interval_ms: 0,
            gen_cam_min_ms: -5,
            gen_cam_max_ms: -10,
            gen_cam_dcc_ms: i64::MAX,
            heading_delta_deg: f64::NAN,
            position_delta_m: f64::NAN,
            speed_delta_mps: f64::NAN,
            n_gen_cam: 0,
            low_frequency_interval_ms: i64::MIN,
        };
        for first in [i64::MIN, -1, 0, i64::MAX] {
            let mut g = CamGenerator::new(cfg, first);
            for now in [i64::MIN, -7, 0, 5, 1_000_000, i64::MAX - 1, i64::MAX] {
                for v in [f64::NAN, f64::INFINITY, -1e300, 0.0] {
                    let _ = g.poll(
                        now,
                        &Kinematics {
                            position: [v, 0.0],
                            heading_deg: v,
                            speed_mps: v,
                        },
                    );
                }
            }
        }
        // Non-finite kinematics: NaN never triggers a dynamics rule, so time rules.
        let g = run(0, 3_000, |_| Kinematics {
            position: [f64::NAN; 2],
            heading_deg: f64::NAN,
            speed_mps: f64::NAN,
        });
        assert_eq!(times(&g), vec![0, 1000, 2000, 3000]);
    }

    #[test]
    fn serde_defaults() {
        let c: GenerationConfig = serde_json::from_str(r#"{"gen_cam_dcc_ms": 200}"#).unwrap();
        assert_eq!(
            c,
            GenerationConfig {
                gen_cam_dcc_ms: 200,
                ..GenerationConfig::default()
            }
        );
        assert!(serde_json::from_str::<GenerationConfig>(r#"{"t_gen": 1}"#).is_err());
    }

    proptest::proptest! {
        /// Whatever the kinematics, CAMs polled every slot are ≥ T_GenCam_DCC and
        /// ≤ T_GenCamMax (+ one check interval of phase) apart.
        #[test]
        fn intervals_stay_within_bounds(
            phase in 0i64..100,
            ks in proptest::collection::vec(
                (-1e4f64..1e4, -1e4f64..1e4, -720f64..720.0, -50f64..50.0), 1..60),
        ) {
            let mut g = CamGenerator::new(GenerationConfig::default(), phase);
            let mut last: Option<i64> = None;
            let mut n = 0;
            for i in 0..1500i64 {
                let (x, y, h, v) = ks[(i as usize / 25) % ks.len()];
                let k = Kinematics { position: [x, y], heading_deg: h, speed_mps: v };
                if let Some(c) = g.poll(i * 10, &k) {
                    if let Some(l) = last {
                        proptest::prop_assert!((100..=1000).contains(&(c.at_ms - l)));
                    }
                    last = Some(c.at_ms);
                    n += 1;
                }
            }
            // The first by 100 ms, then at most 1 s apart up to 14.99 s: 15 at least.
            proptest::prop_assert!(n >= 15, "{n} CAMs");
        }
    }
}
