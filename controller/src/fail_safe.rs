//! What the controller does when its inputs or its actuator fail.
//!
//! The rules, in the order a failure meets them:
//!
//! - **Every input is checked where it enters** (the CAN adapter: CRC, alive counter, ranges,
//!   timeouts; the step: finiteness, ranges, age). A rejected frame changes nothing; a message
//!   that stays away longer than its timeout arrives as NaN (ego state, driver inputs) or as a
//!   timed-out list ([`crate::io::Timeouts`]), never as stale values.
//! - **No intervention starts on what is not known.** Without a usable ego state neither stage
//!   can trigger; without the sensor list the AEB cannot; without the V2X list stage 1 still
//!   triggers on sensor objects.
//! - **An AEB that is braking does not release because its input vanished.** It triggered on
//!   a sensor-confirmed crash prediction; losing the sensor list or the ego state mid-
//!   intervention is no evidence that the threat has gone, and releasing into the crash is
//!   the worst outcome. While either is lost the AEB takes its threat as still present, for up
//!   to [`FailSafe::lost_input_hold`] (3 s: a stop from 80 km/h); then, if still lost, it
//!   releases after the usual release time. With the ego state usable, standstill ends the
//!   intervention as usual (hold, then release). One lost frame cannot release it: the adapter's
//!   timeout is three cycles and the release time 0.5 s on top.
//! - **Stage 1 is held only through a lost ego state.** It is QM and may act on V2X data
//!   alone: when its objects disappear (V2X or sensor list lost) a partial brake without
//!   evidence must not go on, and it releases after the release time, as when the threat
//!   clears — the AEB remains the safety net. A lost ego state is different: the objects are
//!   still reported, only nothing can be predicted, and the AEB cannot take over either; so
//!   stage 1 holds as the AEB does, for up to the same time. The driver can override stage 1
//!   throughout (the driver inputs are a message of their own).
//! - **The brake actuator is watched.** While a stage brakes above standstill, an ego that
//!   decelerates by less than [`FailSafe::actuator_min_share`] of the request for
//!   [`FailSafe::actuator_response_time`] means the actuator is not answering: the fault is
//!   latched until [`crate::Controller::reset`] (a new ignition cycle). The request stays out —
//!   the brake may recover, and a backup path may act on it.
//! - **The ego speed is checked against the ego's own acceleration.** While the speed is used
//!   for a decision (an object in either list, or a stage braking), each cycle compares the
//!   speed's change since a reference cycle with the integral of the reported longitudinal
//!   acceleration since then (trapezoids over the cycles' times), the speed kept at or above
//!   zero: a difference above [`FailSafe::speed_check_speed_tolerance`] plus
//!   [`FailSafe::speed_check_accel_tolerance`] × the reference's age is implausible. Two
//!   references, renewed in turn every half [`FailSafe::speed_check_window`], keep the age
//!   below the window; a cycle without a usable ego state, or more than 0.1 s after the last
//!   one, starts them anew; with nothing to decide on the check rests (its references are
//!   dropped, so an idle cycle changes nothing). An implausible speed is latched until
//!   [`crate::Controller::reset`] (`Faults::ego_speed`): a speed once seen stuck cannot be
//!   shown healthy again by a constant speed, which a frozen one also is. While it is
//!   latched it is **reported, and the controller goes on deciding on the speed**: the
//!   fault bit, `Health::Fault` and the lamp tell the driver and the vehicle that the AEB
//!   works on a doubtful speed. A speed found frozen while the ego brakes is higher than the
//!   true one, so the predictions err early, on the safe side; taking the ego state as lost
//!   instead (no trigger after the detection) cost 13–19 points of avoided crashes at
//!   1.25–1.5 s in the fault sweep. What is not mended: a frozen speed never reaches
//!   standstill, so a braking stage holds until its threat is gone. The
//!   yaw rate is not used: the SIL reports none (0), and its kinematic relation to the speed
//!   and the steering angle needs the wheelbase, which the controller is not given.
//! - **The health is reported every cycle** ([`Faults`], [`Health`], the brake request's
//!   `FaultState`): `Fault` when the AEB is unavailable (no ego state, no sensor list) or
//!   works on an implausible ego speed or the actuator does not answer, `Degraded` when stage 1 is
//!   reduced (no V2X list, no usable driver inputs), `Ok` otherwise. The warning lamp is on
//!   while the health is `Fault` ([`crate::io::Outputs::warning_lamp`]).
//! - **What is reported is qualified.** Each fault of a cycle's checks
//!   ([`crate::io::Diagnostics::raw_faults`], what the behaviour above acts on) is reported
//!   ([`crate::io::Diagnostics::faults`]) once it has held in every cycle for
//!   [`FailSafe::fault_qualification_time`], and cleared once it has been absent in every
//!   cycle for [`FailSafe::fault_dequalification_time`]: AUTOSAR DEM's time-based
//!   debouncing, so that a fault flickering under frame loss neither blinks the lamp nor
//!   toggles `FaultState`. Latched faults (the actuator, the ego speed) are reported as they
//!   latch: their checks debounce themselves (the actuator's response time, the speed's
//!   tolerance; DEM's monitor-internal debouncing), and they never clear.
//!
//! What the controller cannot detect: a sender that keeps transmitting a plausible but frozen
//! value looks like a constant value. The speed check sees a frozen speed only once the true
//! speed departs from it with an acceleration reported (it does within a few hundred
//! milliseconds of a brake request that the brake answers); a frozen speed of an ego that
//! keeps its speed is the true one, and a frozen acceleration as well as speed agrees with
//! itself.
//!
//! [`FailSafe::lost_input_hold`]: crate::params::FailSafe::lost_input_hold
//! [`FailSafe::actuator_min_share`]: crate::params::FailSafe::actuator_min_share
//! [`FailSafe::actuator_response_time`]: crate::params::FailSafe::actuator_response_time
//! [`FailSafe::speed_check_speed_tolerance`]: crate::params::FailSafe::speed_check_speed_tolerance
//! [`FailSafe::speed_check_accel_tolerance`]: crate::params::FailSafe::speed_check_accel_tolerance
//! [`FailSafe::speed_check_window`]: crate::params::FailSafe::speed_check_window
//! [`FailSafe::fault_qualification_time`]: crate::params::FailSafe::fault_qualification_time
//! [`FailSafe::fault_dequalification_time`]: crate::params::FailSafe::fault_dequalification_time
//! [`Faults`]: crate::io::Faults
//! [`Health`]: crate::io::Health

use crate::io::Faults;
use crate::scalar::Real;
use crate::time::Instant;

/// Microseconds from `since` to `now` (0 if `now` is earlier).
fn elapsed_us(since: Instant, now: Instant) -> i64 {
    now.micros().saturating_sub(since.micros()).max(0)
}

/// The time-based debouncing of one fault: what is reported, and since when the checks
/// have disagreed with it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct Debounce {
    reported: bool,
    since: Option<Instant>,
}

impl Debounce {
    /// The report at `now` given this cycle's check `raw`: it follows `raw` once `raw` has
    /// differed from it in every cycle for `qualify_us` (to failed) or `dequalify_us` (to
    /// passed).
    pub(crate) fn update(
        &mut self,
        raw: bool,
        now: Instant,
        qualify_us: i64,
        dequalify_us: i64,
    ) -> bool {
        if raw == self.reported {
            self.since = None;
            return self.reported;
        }
        let since = *self.since.get_or_insert(now);
        let needed = if raw { qualify_us } else { dequalify_us };
        if elapsed_us(since, now) >= needed {
            self.reported = raw;
            self.since = None;
        }
        self.reported
    }

    /// Whether a cycle whose check gives `raw` leaves it as it is.
    pub(crate) fn settled(&self, raw: bool) -> bool {
        self.since.is_none() && self.reported == raw
    }
}

/// The qualification of every fault that is not latched ([`Faults`] without the actuator
/// and the ego speed, which are reported as they latch).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct Qualifier {
    ego: Debounce,
    sensor: Debounce,
    v2x: Debounce,
    driver: Debounce,
}

impl Qualifier {
    /// The faults to report at `now` for this cycle's checks `raw`.
    pub(crate) fn qualify(
        &mut self,
        raw: &Faults,
        now: Instant,
        qualify_us: i64,
        dequalify_us: i64,
    ) -> Faults {
        let q = |d: &mut Debounce, r| d.update(r, now, qualify_us, dequalify_us);
        Faults {
            ego: q(&mut self.ego, raw.ego),
            sensor: q(&mut self.sensor, raw.sensor),
            v2x: q(&mut self.v2x, raw.v2x),
            driver: q(&mut self.driver, raw.driver),
            actuator: raw.actuator,
            ego_speed: raw.ego_speed,
        }
    }

    /// Whether a cycle whose checks give `raw` leaves every fault as it is.
    pub(crate) fn settled(&self, raw: &Faults) -> bool {
        self.ego.settled(raw.ego)
            && self.sensor.settled(raw.sensor)
            && self.v2x.settled(raw.v2x)
            && self.driver.settled(raw.driver)
    }
}

/// A reference of the speed check: its cycle, the speed then, and the integral of the
/// reported acceleration since.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Reference<S> {
    since: Instant,
    speed: S,
    integral: S,
}

/// The ego speed's plausibility check against the reported acceleration (see the module
/// documentation). Bounded state: two references and the last sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct SpeedCheck<S> {
    /// The last cycle's time and acceleration.
    last: Option<(Instant, S)>,
    refs: [Option<Reference<S>>; 2],
    /// The speed was implausible (latched).
    pub(crate) failed: bool,
}

/// The speed check's parameters, in the step's scalar and in microseconds.
#[derive(Clone, Copy, Debug)]
pub(crate) struct SpeedTolerance<S> {
    pub(crate) window_us: i64,
    pub(crate) speed: S,
    pub(crate) accel: S,
}

/// The longest gap between two cycles the check integrates over (µs): ten cycles; a longer
/// one starts it anew.
const MAX_GAP_US: i64 = 100_000;

impl<S: Real> Default for SpeedCheck<S> {
    fn default() -> Self {
        SpeedCheck {
            last: None,
            refs: [None, None],
            failed: false,
        }
    }
}

impl<S: Real> SpeedCheck<S> {
    /// Whether it holds nothing but its latch (an idle cycle leaves it so).
    pub(crate) fn rests(&self) -> bool {
        self.last.is_none() && self.refs == [None, None]
    }

    /// Drops the references and the last sample, keeps the latch.
    pub(crate) fn rest(&mut self) {
        self.last = None;
        self.refs = [None, None];
    }

    /// Advances the check by the cycle at `now`: the ego's `(speed, accel)` (`None` when
    /// unusable). Returns whether the speed is implausible (latched).
    pub(crate) fn observe(
        &mut self,
        ego: Option<(S, S)>,
        now: Instant,
        tol: &SpeedTolerance<S>,
    ) -> bool {
        let Some((speed, accel)) = ego else {
            self.rest();
            return self.failed;
        };
        let to_s = |us: i64| S::from_f32(us as f32 * 1.0e-6);
        match self.last {
            Some((t, a)) if now > t && elapsed_us(t, now) <= MAX_GAP_US => {
                let step = (a + accel) * S::from_f32(0.5) * to_s(elapsed_us(t, now));
                for r in self.refs.iter_mut().flatten() {
                    r.integral = r.integral + step;
                }
            }
            _ => self.refs = [None, None],
        }
        self.last = Some((now, accel));
        for r in self.refs.iter().flatten() {
            let expected = (r.speed + r.integral).max(S::zero());
            let allowed = tol.speed + tol.accel * to_s(elapsed_us(r.since, now));
            if (speed - expected).abs() > allowed {
                self.failed = true;
            }
        }
        // Renew: a reference at the window's age starts again here; the second one begins
        // half a window after the first, so that the two stay half a window apart.
        let fresh = Some(Reference {
            since: now,
            speed,
            integral: S::zero(),
        });
        let [first, second] = &mut self.refs;
        match first {
            None => *first = fresh,
            Some(r) => {
                let age = elapsed_us(r.since, now);
                if second.is_none() && age >= tol.window_us / 2 {
                    *second = fresh;
                }
                if age >= tol.window_us {
                    *first = fresh;
                }
            }
        }
        if let Some(r) = second {
            if elapsed_us(r.since, now) >= tol.window_us {
                *second = fresh;
            }
        }
        self.failed
    }
}

/// How long an active AEB has been blind (its sensor list or the ego state lost).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct LossHold {
    since: Option<Instant>,
}

impl LossHold {
    /// Whether the AEB's threat is to be taken as present at `now`: it is braking and blind,
    /// and has been blind for less than `hold_us`. Forgets the loss as soon as either ends.
    pub(crate) fn holds(&mut self, braking: bool, blind: bool, now: Instant, hold_us: i64) -> bool {
        if !(braking && blind) {
            self.since = None;
            return false;
        }
        let since = *self.since.get_or_insert(now);
        now.micros().saturating_sub(since.micros()) < hold_us
    }
}

/// Watches that the ego decelerates when a stage brakes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct ActuatorMonitor {
    /// First cycle of the current run of cycles without a response.
    since: Option<Instant>,
    /// The actuator did not answer (latched).
    pub(crate) failed: bool,
}

/// One cycle of what the monitor needs: whether a stage brakes (not at standstill) and what
/// it asks for, and what the ego does (`None` without a usable ego state).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Response<S> {
    pub(crate) braking: bool,
    pub(crate) target_decel: S,
    /// Ego speed and longitudinal acceleration.
    pub(crate) ego: Option<(S, S)>,
}

impl ActuatorMonitor {
    /// Advances the monitor by the cycle at `now`.
    pub(crate) fn observe<S: Real>(
        &mut self,
        r: Response<S>,
        standstill_speed: S,
        min_share: S,
        response_us: i64,
        now: Instant,
    ) {
        let unanswered = match (r.braking, r.ego) {
            (true, Some((speed, accel))) => {
                speed > standstill_speed && -accel < min_share * r.target_decel
            }
            _ => false,
        };
        if !unanswered {
            self.since = None;
            return;
        }
        let since = *self.since.get_or_insert(now);
        if now.micros().saturating_sub(since.micros()) >= response_us {
            self.failed = true;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ms(v: i64) -> Instant {
        Instant::from_millis(v)
    }

    #[test]
    fn a_loss_holds_for_the_hold_time_and_is_forgotten_when_it_ends() {
        let mut h = LossHold::default();
        assert!(h.holds(true, true, ms(100), 3_000_000));
        assert!(h.holds(true, true, ms(3090), 3_000_000));
        assert!(!h.holds(true, true, ms(3100), 3_000_000), "3 s blind");
        assert!(!h.holds(true, false, ms(3110), 3_000_000));
        assert!(
            h.holds(true, true, ms(3120), 3_000_000),
            "a new loss starts anew"
        );
        assert!(
            !h.holds(false, true, ms(3130), 3_000_000),
            "not braking: nothing to hold"
        );
        assert_eq!(h, LossHold::default());
    }

    #[test]
    fn an_actuator_fails_only_after_the_response_time_without_deceleration() {
        let mut m = ActuatorMonitor::default();
        let none = |braking, accel| Response {
            braking,
            target_decel: 4.0_f32,
            ego: Some((10.0, accel)),
        };
        let step = |m: &mut ActuatorMonitor, r, t| m.observe(r, 0.05, 0.25, 500_000, ms(t));
        step(&mut m, none(true, 0.0), 0);
        step(&mut m, none(true, -0.9), 490);
        assert!(!m.failed, "490 ms");
        step(&mut m, none(true, -1.0), 495);
        assert!(!m.failed, "1 m/s² is a quarter of 4: an answer");
        step(&mut m, none(true, 0.0), 500);
        step(&mut m, none(true, 0.0), 990);
        assert!(!m.failed, "the run restarted at 500 ms");
        step(&mut m, none(true, 0.0), 1000);
        assert!(m.failed);
        step(&mut m, none(false, 0.0), 1010);
        assert!(m.failed, "latched");
    }

    #[test]
    fn standstill_and_an_unknown_ego_are_no_evidence_against_the_actuator() {
        let mut m = ActuatorMonitor::default();
        for t in (0..2000).step_by(10) {
            let at_rest = Response {
                braking: true,
                target_decel: 9.0_f32,
                ego: Some((0.0, 0.0)),
            };
            m.observe(at_rest, 0.05, 0.25, 500_000, ms(t));
            let unknown = Response {
                ego: None,
                ..at_rest
            };
            m.observe(unknown, 0.05, 0.25, 500_000, ms(t + 5));
        }
        assert!(!m.failed);
    }

    /// A fault qualifies after exactly the qualification time of faulty cycles and clears
    /// after exactly the dequalification time of clean ones; an interruption starts anew.
    #[test]
    fn a_fault_is_reported_after_its_qualification_time_and_cleared_after_its_dequalification_time()
    {
        let (q, dq) = (100_000, 1_000_000);
        let mut d = Debounce::default();
        for t in (0..100).step_by(10) {
            assert!(!d.update(true, ms(t), q, dq), "{t} ms faulty: not yet");
        }
        assert!(d.update(true, ms(100), q, dq), "100 ms faulty: reported");
        for t in (200..1200).step_by(10) {
            assert!(d.update(false, ms(t), q, dq), "{t} ms: still reported");
        }
        assert!(!d.update(false, ms(1200), q, dq), "1 s clean: cleared");
        assert!(d.settled(false));
        // Flicker: a clean cycle restarts the qualification.
        let mut d = Debounce::default();
        for t in (0..60).step_by(10) {
            assert!(!d.update(true, ms(t), q, dq));
        }
        assert!(!d.update(false, ms(60), q, dq));
        for t in (70..170).step_by(10) {
            assert!(!d.update(true, ms(t), q, dq), "{t} ms");
        }
        assert!(d.update(true, ms(170), q, dq));
        // A faulty cycle while clearing restarts the dequalification.
        assert!(d.update(false, ms(180), q, dq));
        assert!(d.update(true, ms(900), q, dq));
        assert!(d.update(false, ms(910), q, dq));
        assert!(d.update(false, ms(1900), q, dq), "990 ms clean since 910");
        assert!(!d.update(false, ms(1910), q, dq));
        // Zero times report each cycle as it is.
        let mut d = Debounce::default();
        assert!(d.update(true, ms(0), 0, 0));
        assert!(!d.update(false, ms(10), 0, 0));
    }

    #[test]
    fn the_qualifier_passes_latched_faults_at_once_and_debounces_the_others() {
        let mut q = Qualifier::default();
        let raw = Faults {
            sensor: true,
            actuator: true,
            ego_speed: true,
            ..Faults::default()
        };
        let got = q.qualify(&raw, ms(0), 100_000, 1_000_000);
        assert_eq!(
            got,
            Faults {
                actuator: true,
                ego_speed: true,
                ..Faults::default()
            }
        );
        assert!(!q.settled(&raw) && !q.settled(&Faults::default()));
        assert_eq!(q.qualify(&raw, ms(100), 100_000, 1_000_000), raw);
        assert!(q.settled(&raw));
    }

    /// The speed check's default tolerance, in `S`.
    fn tolerance<S: Real>() -> SpeedTolerance<S> {
        let f = crate::params::FailSafe::default();
        SpeedTolerance {
            window_us: (f.speed_check_window as f64 * 1.0e6) as i64,
            speed: S::from_f32(f.speed_check_speed_tolerance),
            accel: S::from_f32(f.speed_check_accel_tolerance),
        }
    }

    /// A brake to `decel` (m/s²) at 45 m/s³ after the SIL's 0.12 s dead time, requested at
    /// 1 s, from `v0` (m/s): the reported speed and acceleration of each 10 ms cycle to 6 s,
    /// as `EgoMotion` carries them (0.01 m/s, 0.01 m/s²), the acceleration with `bias`
    /// (m/s²) and `lag` cycles late; the speed frozen from the request on when `frozen`.
    fn braking(v0: f32, decel: f32, bias: f32, lag: usize, frozen: bool) -> Vec<(i64, f32, f32)> {
        let q = |v: f32, r: f32| (v / r).round() * r;
        let (dt, jerk) = (0.01_f32, 45.0_f32);
        let mut v = v0;
        let mut a = 0.0_f32;
        let mut out = Vec::new();
        let mut accels = Vec::new();
        for k in 0..600_i64 {
            let t = k as f32 * dt;
            if k > 0 {
                let target = if t >= 1.12 { decel } else { 0.0 };
                let next = (a + jerk * dt).min(target);
                let (a0, a1) = (a, if v > 0.0 { next } else { 0.0 });
                v = (v - (a0 + a1) * 0.5 * dt).max(0.0);
                a = a1;
            }
            accels.push(if v > 0.0 { -a } else { 0.0 });
            let reported_a = accels[accels.len().saturating_sub(1 + lag)];
            out.push((k * 10, q(v, 0.01), q(reported_a + bias, 0.01)));
        }
        if frozen {
            let at = out[100].1;
            for s in out.iter_mut().skip(100) {
                s.1 = at;
            }
        }
        out
    }

    /// The first time (ms) the check fires on `samples`, if it does.
    fn fires<S: Real>(samples: &[(i64, f32, f32)]) -> Option<i64> {
        let mut c = SpeedCheck::<S>::default();
        let tol = tolerance::<S>();
        samples.iter().find_map(|&(t, v, a)| {
            c.observe(Some((S::from_f32(v), S::from_f32(a))), ms(t), &tol)
                .then_some(t)
        })
    }

    #[test]
    fn a_speed_frozen_at_a_brake_request_is_found_within_half_a_second() {
        for (decel, within) in [(4.0, 400), (9.0, 350)] {
            let t = fires::<f32>(&braking(14.0, decel, 0.0, 0, true));
            let t = t.expect("found");
            assert!((1000..1000 + within).contains(&t), "{decel} m/s²: {t} ms");
            #[cfg(feature = "fixed")]
            assert_eq!(
                fires::<crate::scalar::Fixed>(&braking(14.0, decel, 0.0, 0, true)),
                Some(t)
            );
        }
        // Frozen at constant speed (no brake): the frozen value is the true one.
        let mut still = braking(14.0, 4.0, 0.0, 0, false);
        still.truncate(100);
        assert_eq!(fires::<f32>(&still), None);
    }

    #[test]
    fn a_gap_or_a_rest_starts_the_check_anew_and_the_latch_stays() {
        let tol = tolerance::<f32>();
        let mut c = SpeedCheck::<f32>::default();
        assert!(!c.observe(Some((10.0, 0.0)), ms(0), &tol));
        assert!(!c.observe(None, ms(10), &tol));
        assert!(c.rests());
        // A jump after the gap is not compared with the speed before it.
        assert!(!c.observe(Some((5.0, 0.0)), ms(20), &tol));
        assert!(!c.observe(Some((5.0, 0.0)), ms(200), &tol), "170 ms gap");
        assert!(!c.observe(Some((5.0, 0.0)), ms(210), &tol));
        assert!(c.observe(Some((4.0, 0.0)), ms(220), &tol), "1 m/s in 10 ms");
        c.rest();
        assert!(c.rests() && c.failed);
    }

    proptest::proptest! {
        /// A genuine brake (any deceleration the parameters allow, from 10 to 100 km/h, an
        /// acceleration bias within the 5 % grade, one cycle of lag or none) never fires it;
        /// a speed frozen at the request of a partial brake or an AEB is found within 0.5 s.
        #[test]
        fn a_genuine_brake_never_fires_the_speed_check_and_a_frozen_speed_does(
            v0 in 2.8f32..27.8,
            decel in 0.5f32..15.0,
            bias in -0.45f32..0.45,
            lag in 0usize..2,
        ) {
            proptest::prop_assert_eq!(fires::<f32>(&braking(v0, decel, bias, lag, false)), None);
            #[cfg(feature = "fixed")]
            proptest::prop_assert_eq!(
                fires::<crate::scalar::Fixed>(&braking(v0, decel, bias, lag, false)),
                None
            );
            let strong = decel.max(4.0);
            let t = fires::<f32>(&braking(v0, strong, bias, lag, true));
            proptest::prop_assert!(t.is_some_and(|t| (1000..1500).contains(&t)), "{:?}", t);
        }
    }
}
