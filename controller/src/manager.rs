//! Intervention manager: each stage's hold-and-release state, AEB priority, one request out.
//!
//! A triggered stage holds until its threat has been absent for the release time, or until
//! standstill (then it holds for the standstill time and releases), or, for stage 1, until
//! the driver overrides. After an override stage 1 stays off until the threat has cleared;
//! after a standstill release a stage stays off until the ego moves again.

use crate::io::{BrakeLevel, BrakeRequest};
use crate::params::StageScalars;
use crate::scalar::Real;
use crate::time::Instant;

/// Where one stage stands.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Phase {
    /// Not braking; may trigger.
    #[default]
    Idle,
    /// Braking; the threat was last seen at the given time.
    Braking {
        /// Last cycle with a threat.
        threat_seen: Instant,
    },
    /// At standstill since the given time, still braking.
    StandstillHold {
        /// First cycle at standstill.
        since: Instant,
    },
    /// Cancelled by the driver; may not trigger until the threat has cleared.
    Overridden {
        /// Last cycle with a threat.
        threat_seen: Instant,
    },
    /// Released at standstill; may not trigger until the ego moves.
    Parked,
}

impl Phase {
    /// Whether the stage requests braking in this phase.
    pub fn is_braking(self) -> bool {
        matches!(self, Phase::Braking { .. } | Phase::StandstillHold { .. })
    }
}

/// What the manager needs to know of one stage in one cycle.
#[derive(Clone, Copy, Debug)]
pub struct StageInput {
    /// The trigger conditions fired.
    pub triggered: bool,
    /// A crash is predicted within the horizon.
    pub threat: bool,
    /// The driver overrides this stage (always `false` for the AEB).
    pub overridden: bool,
}

/// The manager's timing rules, in microseconds.
#[derive(Clone, Copy, Debug)]
pub struct HoldRules {
    /// Release after the threat has been absent this long.
    pub release_us: i64,
    /// Hold this long at standstill.
    pub standstill_hold_us: i64,
}

/// Advances one stage's phase by one cycle.
///
/// ```
/// use controller::manager::{advance, HoldRules, Phase, StageInput};
/// use controller::time::Instant;
/// let rules = HoldRules { release_us: 500_000, standstill_hold_us: 1_000_000 };
/// let fire = StageInput { triggered: true, threat: true, overridden: false };
/// let t0 = Instant::from_millis(0);
/// let p = advance(Phase::Idle, fire, false, t0, &rules);
/// assert_eq!(p, Phase::Braking { threat_seen: t0 });
/// let quiet = StageInput { triggered: false, threat: false, overridden: false };
/// assert!(advance(p, quiet, false, Instant::from_millis(490), &rules).is_braking());
/// assert_eq!(advance(p, quiet, false, Instant::from_millis(500), &rules), Phase::Idle);
/// ```
pub fn advance(
    phase: Phase,
    input: StageInput,
    standstill: bool,
    now: Instant,
    rules: &HoldRules,
) -> Phase {
    let elapsed = |t: Instant| now.micros().saturating_sub(t.micros());
    match phase {
        Phase::Idle if input.triggered && !input.overridden => {
            if standstill {
                Phase::StandstillHold { since: now }
            } else {
                Phase::Braking { threat_seen: now }
            }
        }
        Phase::Idle => Phase::Idle,
        Phase::Braking { .. } | Phase::StandstillHold { .. } if input.overridden => {
            Phase::Overridden { threat_seen: now }
        }
        Phase::Braking { .. } if standstill => Phase::StandstillHold { since: now },
        Phase::Braking { .. } if input.threat => Phase::Braking { threat_seen: now },
        Phase::Braking { threat_seen } if elapsed(threat_seen) >= rules.release_us => Phase::Idle,
        Phase::Braking { .. } => phase,
        Phase::StandstillHold { since } if elapsed(since) >= rules.standstill_hold_us => {
            Phase::Parked
        }
        Phase::StandstillHold { .. } => phase,
        Phase::Overridden { .. } if input.threat => Phase::Overridden { threat_seen: now },
        Phase::Overridden { threat_seen } if elapsed(threat_seen) >= rules.release_us => {
            Phase::Idle
        }
        Phase::Overridden { .. } => phase,
        Phase::Parked if standstill => Phase::Parked,
        Phase::Parked => Phase::Idle,
    }
}

/// The single brake request: the AEB has priority over the partial brake.
///
/// ```
/// use controller::io::BrakeLevel;
/// use controller::manager::{arbitrate, Phase};
/// use controller::params::Params;
/// use controller::time::Instant;
/// let p = Params::default().validate::<f32>().unwrap();
/// let braking = Phase::Braking { threat_seen: Instant::from_millis(0) };
/// let r = arbitrate(braking, braking, &p);
/// assert_eq!((r.level, r.target_decel), (BrakeLevel::Emergency, 9.0));
/// ```
pub fn arbitrate<S: Real>(
    partial: Phase,
    emergency: Phase,
    params: &crate::params::ValidParams<S>,
) -> BrakeRequest<S> {
    let request = |level, stage: &StageScalars<S>| BrakeRequest {
        level,
        target_decel: stage.decel,
        jerk: stage.jerk,
    };
    if emergency.is_braking() {
        request(BrakeLevel::Emergency, &params.emergency)
    } else if partial.is_braking() {
        request(BrakeLevel::Partial, &params.partial)
    } else {
        BrakeRequest::none()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const RULES: HoldRules = HoldRules {
        release_us: 500_000,
        standstill_hold_us: 1_000_000,
    };
    const FIRE: StageInput = StageInput {
        triggered: true,
        threat: true,
        overridden: false,
    };
    const THREAT: StageInput = StageInput {
        triggered: false,
        threat: true,
        overridden: false,
    };
    const QUIET: StageInput = StageInput {
        triggered: false,
        threat: false,
        overridden: false,
    };
    const VETO: StageInput = StageInput {
        triggered: true,
        threat: true,
        overridden: true,
    };

    fn ms(v: i64) -> Instant {
        Instant::from_millis(v)
    }

    #[test]
    fn threat_keeps_the_brake_on_and_absence_releases_it() {
        let mut p = advance(Phase::Idle, FIRE, false, ms(0), &RULES);
        p = advance(p, THREAT, false, ms(300), &RULES);
        p = advance(p, QUIET, false, ms(790), &RULES);
        assert!(p.is_braking(), "only 490 ms without threat");
        p = advance(p, QUIET, false, ms(800), &RULES);
        assert_eq!(p, Phase::Idle);
    }

    #[test]
    fn standstill_holds_one_second_then_parks_until_moving() {
        let mut p = advance(Phase::Idle, FIRE, false, ms(0), &RULES);
        p = advance(p, THREAT, true, ms(2000), &RULES);
        assert_eq!(p, Phase::StandstillHold { since: ms(2000) });
        p = advance(p, FIRE, true, ms(2990), &RULES);
        assert!(p.is_braking());
        p = advance(p, FIRE, true, ms(3000), &RULES);
        assert_eq!(p, Phase::Parked);
        assert_eq!(
            advance(p, FIRE, true, ms(3010), &RULES),
            Phase::Parked,
            "no retrigger at standstill"
        );
        assert_eq!(advance(p, FIRE, false, ms(3020), &RULES), Phase::Idle);
    }

    #[test]
    fn override_cancels_and_blocks_until_the_threat_clears() {
        let p = advance(Phase::Idle, FIRE, false, ms(0), &RULES);
        let p = advance(p, VETO, false, ms(100), &RULES);
        assert_eq!(
            p,
            Phase::Overridden {
                threat_seen: ms(100)
            }
        );
        // The driver lets go of the pedal but the threat persists: stays off.
        let p = advance(p, FIRE, false, ms(200), &RULES);
        assert!(!p.is_braking());
        let p = advance(p, QUIET, false, ms(700), &RULES);
        assert_eq!(p, Phase::Idle);
        assert_eq!(
            advance(Phase::Idle, VETO, false, ms(0), &RULES),
            Phase::Idle,
            "no trigger while overridden"
        );
    }

    #[test]
    fn an_overridden_stage_counts_the_release_time_from_the_last_threat() {
        let p = Phase::Overridden {
            threat_seen: ms(100),
        };
        let p = advance(p, THREAT, false, ms(300), &RULES);
        assert_eq!(
            p,
            Phase::Overridden {
                threat_seen: ms(300)
            }
        );
        let p = advance(p, QUIET, false, ms(700), &RULES);
        assert_eq!(
            p,
            Phase::Overridden {
                threat_seen: ms(300)
            },
            "only 400 ms without threat"
        );
        assert_eq!(advance(p, QUIET, false, ms(800), &RULES), Phase::Idle);
    }

    #[test]
    fn standstill_at_the_trigger_holds_at_once_and_an_override_cancels_the_hold() {
        let p = advance(Phase::Idle, FIRE, true, ms(0), &RULES);
        assert_eq!(p, Phase::StandstillHold { since: ms(0) });
        assert_eq!(
            advance(p, VETO, true, ms(10), &RULES),
            Phase::Overridden {
                threat_seen: ms(10)
            }
        );
        assert_eq!(
            advance(Phase::Idle, QUIET, false, ms(0), &RULES),
            Phase::Idle
        );
    }

    #[test]
    fn the_aeb_has_priority_and_the_request_carries_the_stage_parameters() {
        let p = crate::params::Params::default().validate::<f32>().unwrap();
        let braking = Phase::Braking { threat_seen: ms(0) };
        let hold = Phase::StandstillHold { since: ms(0) };
        let partial = arbitrate(braking, Phase::Idle, &p);
        assert_eq!(
            (partial.level, partial.target_decel, partial.jerk),
            (BrakeLevel::Partial, 4.0, 45.0)
        );
        let aeb = arbitrate(Phase::Parked, hold, &p);
        assert_eq!(
            (aeb.level, aeb.target_decel, aeb.jerk),
            (BrakeLevel::Emergency, 9.0, 45.0)
        );
        assert_eq!(
            arbitrate(Phase::Parked, Phase::Idle, &p),
            BrakeRequest::none()
        );
        for idle in [
            Phase::Idle,
            Phase::Parked,
            Phase::Overridden { threat_seen: ms(0) },
        ] {
            assert!(!idle.is_braking());
        }
        assert!(braking.is_braking() && hold.is_braking());
    }
}
