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
//! - **The health is reported every cycle** ([`Faults`], [`Health`], the brake request's
//!   `FaultState`): `Fault` when the AEB is unavailable (no ego state, no sensor list) or the
//!   actuator does not answer, `Degraded` when stage 1 is reduced (no V2X list, no usable
//!   driver inputs), `Ok` otherwise. The warning lamp is on while the health is `Fault`
//!   ([`crate::io::Outputs::warning_lamp`]).
//!
//! What the controller cannot detect: a sender that keeps transmitting a plausible but frozen
//! value (e.g. the ego speed stuck at its last value with a valid CRC and counter) looks like
//! a constant value; only a second source could tell.
//!
//! [`FailSafe::lost_input_hold`]: crate::params::FailSafe::lost_input_hold
//! [`FailSafe::actuator_min_share`]: crate::params::FailSafe::actuator_min_share
//! [`FailSafe::actuator_response_time`]: crate::params::FailSafe::actuator_response_time
//! [`Faults`]: crate::io::Faults
//! [`Health`]: crate::io::Health

use crate::scalar::Real;
use crate::time::Instant;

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
}
