//! What the tests of the `cpm` files share: two CPMs (a roadside unit at a crossing with two
//! sensors, a car with every member we send and a cyclist; the same unit with no sensor and
//! no object), hex helpers and the round trip through [`encode`] and [`decode`].

use super::{
    bicyclist, decode, encode, sensor_type, vehicle_sub_class, CartesianPair, Classification,
    CpmFields, ObjectClass, PerceivedObject, SensorInformation, ValueConfidence,
};

/// A roadside unit at a crossing: a camera and a lidar, a car coming from the north at
/// 50 km/h (every member we send) and a cyclist going east (a few).
pub(super) fn crossing() -> CpmFields {
    let mut f = CpmFields {
        reference_time: 662_169_600_123, // 2024-12-25 00:00:00.123, leap seconds aside
        latitude: 481_234_567,
        longitude: 115_678_901,
        semi_major_confidence: 20,
        semi_minor_confidence: 15,
        semi_major_orientation: 450,
        altitude_value: 52_000,
        ..CpmFields::unavailable(901)
    };
    f.sensors
        .extend_from_slice(&[
            SensorInformation {
                sensor_id: 1,
                sensor_type: sensor_type::MONOVIDEO,
                range: 800,
                opening_start: 2250,
                opening_end: 3150,
                shadowing_applies: true,
            },
            SensorInformation {
                sensor_id: 7,
                sensor_type: sensor_type::LIDAR,
                range: 4095,
                opening_start: 0,
                opening_end: 3600,
                shadowing_applies: false,
            },
        ])
        .unwrap();
    f.objects
        .extend_from_slice(&[
            PerceivedObject {
                object_id: 12,
                measurement_delta_time: -120,
                x: -350,
                x_confidence: 50,
                y: 2510,
                y_confidence: 80,
                velocity: Some(CartesianPair {
                    x: 0,
                    x_confidence: 30,
                    y: -1389,
                    y_confidence: 40,
                }),
                acceleration: Some(CartesianPair {
                    x: 0,
                    x_confidence: 5,
                    y: -12,
                    y_confidence: 8,
                }),
                z_angle: Some(ValueConfidence {
                    value: 2700,
                    confidence: 30,
                }),
                length: Some(ValueConfidence {
                    value: 45,
                    confidence: 3,
                }),
                width: Some(ValueConfidence {
                    value: 18,
                    confidence: 2,
                }),
                object_age: Some(1500),
                perception_quality: Some(12),
                classification: Some(Classification {
                    class: ObjectClass::Vehicle(vehicle_sub_class::PASSENGER_CAR),
                    confidence: 90,
                }),
            },
            PerceivedObject {
                velocity: Some(CartesianPair {
                    x: 556,
                    x_confidence: 20,
                    y: 0,
                    y_confidence: 20,
                }),
                classification: Some(Classification {
                    class: ObjectClass::Bicyclist(bicyclist::BICYCLIST),
                    confidence: 101,
                }),
                ..PerceivedObject::at(65_535, -1800, -420)
            },
        ])
        .unwrap();
    f
}

/// The same unit with nothing to tell: the originating RSU container alone.
pub(super) fn lone_rsu() -> CpmFields {
    CpmFields {
        sensors: heapless::Vec::new(),
        objects: heapless::Vec::new(),
        ..crossing()
    }
}

pub(super) fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

pub(super) fn unhex(s: &str) -> Vec<u8> {
    (0..s.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&s[i..i + 2], 16).unwrap())
        .collect()
}

pub(super) fn round_trip(f: &CpmFields) -> Vec<u8> {
    let bytes = encode(f).unwrap_or_else(|e| panic!("{f:?}: {e}"));
    assert_eq!(decode(&bytes).as_ref(), Ok(f), "{}", hex(&bytes));
    bytes
}
