// A V2X object has no conversion into a sensor-confirmed object.
use controller::io::V2xObject;
use controller::scene::SensorConfirmed;

fn to_aeb(o: V2xObject) -> SensorConfirmed {
    SensorConfirmed::from(o)
}

fn main() {}
