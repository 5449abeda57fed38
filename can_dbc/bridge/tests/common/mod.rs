//! Helpers shared by the bridge's integration tests.

use controller::io::{SensorObject, V2xObject};

/// The road user of `o` as the onboard sensors report it: the same id, stamp, kinematics, size
/// and class, without a tracker's details.
pub fn seen_by_sensors(o: &V2xObject) -> SensorObject {
    SensorObject {
        id: o.id,
        timestamp: o.timestamp,
        position: o.position,
        velocity: o.velocity,
        length: o.length,
        width: o.width,
        class: o.class,
        accel: None,
        existence: None,
    }
}
