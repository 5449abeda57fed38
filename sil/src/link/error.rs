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
        source: ParamError,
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
        source: LinkError,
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
