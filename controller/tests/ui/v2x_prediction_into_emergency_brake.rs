// The AEB's decision over predictions takes only `ConfirmedPrediction`s, which only a
// `SensorConfirmed` object makes: a V2X object's predicted crash cannot be handed to it.
use controller::decision::{emergency_brake_predicted, ConfirmedPrediction};
use controller::params::ValidParams;

fn brake_on_v2x(ttc: Option<f32>, p: &ValidParams) -> bool {
    let forged = ConfirmedPrediction { id: 1, ttc };
    emergency_brake_predicted(10.0, &[forged], p).triggered
}

fn main() {}
