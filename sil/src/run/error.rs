//! Why a harness could not be made or a case not be run.

use brake_can_bridge::LinkError;
use controller::params::ParamError;
use std::error::Error;
use std::fmt;

/// Why a harness could not be made, or a case not be run.
#[derive(Clone, Debug, PartialEq)]
pub enum HarnessError {
    /// The controller refused the parameters of a configuration.
    Params {
        /// The configuration's label, e.g. `mid - 1.5 s`.
        configuration: String,
        /// The controller's reason.
        source: InvalidParams,
    },
    /// Over CAN, a slot's values did not fit the database.
    Bus {
        /// The scenario.
        scenario: u32,
        /// Ego speed (km/h).
        ego_kph: f64,
        /// Opponent speed (km/h).
        opp_kph: f64,
        /// Unbraked impact location (%).
        impact_pct: f64,
        /// The slot's time (s).
        time_s: f64,
        /// What the link refused.
        source: BusFailure,
    },
}

impl fmt::Display for HarnessError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            HarnessError::Params { configuration, .. } => {
                write!(f, "controller parameters for {configuration} are refused")
            }
            HarnessError::Bus {
                scenario,
                ego_kph,
                opp_kph,
                impact_pct,
                time_s,
                ..
            } => write!(
                f,
                "scenario {scenario} (ego {ego_kph} km/h, opponent {opp_kph} km/h, impact \
                 {impact_pct} %): the bus failed at {time_s:.2} s"
            ),
        }
    }
}

impl Error for HarnessError {
    fn source(&self) -> Option<&(dyn Error + 'static)> {
        match self {
            HarnessError::Params { source, .. } => Some(source),
            HarnessError::Bus { source, .. } => Some(source),
        }
    }
}

/// The controller's [`ParamError`] as an error with a message (the controller is `no_std`
/// and gives it neither).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct InvalidParams(pub ParamError);

impl fmt::Display for InvalidParams {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self.0 {
            ParamError::TtcThreshold => "a stage's TTC threshold is outside (0, horizon]",
            ParamError::Decel => "a deceleration is outside (0, 15] m/s²",
            ParamError::Jerk => "a jerk is outside (0, 500] m/s³",
            ParamError::ApplicationDelay => "an application delay is outside [0, 2] s",
            ParamError::StageOrder => "the partial brake is not gentler than the AEB",
            ParamError::CycleTime => "cycle time outside (0, 0.1] s",
            ParamError::Horizon => "horizon outside (0, 10] s",
            ParamError::TtcTolerance => "TTC tolerance outside [0, 0.01] s",
            ParamError::EgoSize => "ego dimensions outside (0, 20] m × (0, 5] m",
            ParamError::ObjectAge => "object age limits not positive and at most 5 s",
            ParamError::AssociationGate => "association gates not positive and finite",
            ParamError::Override => "override thresholds outside (0, 1] and (0, 50] rad/s",
            ParamError::Hold => {
                "release and hold times outside [0, 10] s, or standstill speed outside [0, 1] m/s"
            }
        })
    }
}

impl Error for InvalidParams {}

/// The CAN link's [`LinkError`] as an error with a message.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BusFailure(pub LinkError);

impl fmt::Display for BusFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            LinkError::Encode(e) => write!(f, "a value the database cannot carry ({e:?})"),
            LinkError::Rejected(r) => write!(f, "the receiver refused a frame ({r:?})"),
        }
    }
}

impl Error for BusFailure {}
