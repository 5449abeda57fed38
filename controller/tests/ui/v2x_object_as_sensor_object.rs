// The only constructor of a sensor-confirmed object takes a sensor object, not a V2X one.
use controller::io::{EgoState, V2xObject};
use controller::params::ValidParams;
use controller::scene::{Rejection, SensorConfirmed};
use controller::time::Instant;

fn to_aeb(
    o: &V2xObject,
    ego: &EgoState,
    now: Instant,
    p: &ValidParams,
) -> Result<SensorConfirmed, Rejection> {
    SensorConfirmed::from_sensor(o, ego, now, p)
}

fn main() {}
