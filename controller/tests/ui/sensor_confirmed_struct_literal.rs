// A sensor-confirmed object cannot be assembled from parts outside the scene module: its
// fields are private, so V2X data cannot be dressed up as one.
use controller::geometry::MovingRect;
use controller::io::{ObjectClass, V2xObject};
use controller::scene::SensorConfirmed;

fn dress_up(o: &V2xObject, rect: MovingRect) -> SensorConfirmed {
    SensorConfirmed {
        id: o.id,
        class: ObjectClass::Car,
        rect,
    }
}

fn main() {}
