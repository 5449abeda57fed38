// Stage 2 decides over sensor-confirmed objects only: stage 1's tracks, which may come from
// V2X, are not accepted.
use controller::decision::{emergency_brake, StageEvaluation};
use controller::geometry::MovingRect;
use controller::params::ValidParams;
use controller::scene::Track;

fn aeb_on_tracks(ego: &MovingRect, tracks: &[Track], p: &ValidParams) -> StageEvaluation {
    emergency_brake(ego, 10.0, tracks, p)
}

fn main() {}
