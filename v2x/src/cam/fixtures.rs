//! What the tests of the `cam` files share: two CAMs (a car at 50 km/h with the low-frequency
//! container, a cyclist without it), hex helpers and the round trip through [`encode`] and
//! [`decode`].

use super::{
    decode, encode, exterior_lights, station_type, CamFields, CurvatureCalculationMode,
    CurvatureConfidence, DriveDirection, LowFrequency, VehicleLengthConfidenceIndication,
    VehicleRole, YawRateConfidence,
};

pub(super) fn car_50_kph() -> CamFields {
    CamFields {
        station_id: 1001,
        generation_delta_time: 41_234,
        latitude: 481_234_567,
        longitude: 115_678_901,
        semi_major_confidence: 150,
        semi_minor_confidence: 100,
        semi_major_orientation: 900,
        heading_value: 900,
        heading_confidence: 10,
        speed_value: 1389, // 50 km/h
        speed_confidence: 10,
        drive_direction: DriveDirection::Forward,
        vehicle_length_value: 45,
        vehicle_length_confidence_indication: VehicleLengthConfidenceIndication::NoTrailerPresent,
        vehicle_width: 18,
        longitudinal_acceleration_value: -12,
        longitudinal_acceleration_confidence: 5,
        curvature_value: 0,
        curvature_confidence: CurvatureConfidence::OnePerMeter0_0001,
        curvature_calculation_mode: CurvatureCalculationMode::YawRateUsed,
        yaw_rate_value: 0,
        yaw_rate_confidence: YawRateConfidence::DegSec000_10,
        low_frequency: Some(LowFrequency {
            vehicle_role: VehicleRole::Default,
            exterior_lights: exterior_lights::LOW_BEAM_HEADLIGHTS_ON
                | exterior_lights::DAYTIME_RUNNING_LIGHTS_ON,
        }),
        ..CamFields::unavailable(0, station_type::PASSENGER_CAR)
    }
}

pub(super) fn cyclist() -> CamFields {
    CamFields {
        station_id: 2002,
        generation_delta_time: 65_535,
        latitude: -337_000_001,
        longitude: -1_512_000_002,
        semi_major_confidence: 500,
        semi_minor_confidence: 300,
        semi_major_orientation: 3599,
        heading_value: 2700,
        heading_confidence: 50,
        speed_value: 556, // 20 km/h
        speed_confidence: 20,
        drive_direction: DriveDirection::Forward,
        vehicle_length_value: 18,
        vehicle_length_confidence_indication: VehicleLengthConfidenceIndication::Unavailable,
        vehicle_width: 6,
        longitudinal_acceleration_value: 3,
        longitudinal_acceleration_confidence: 10,
        curvature_value: -50,
        curvature_confidence: CurvatureConfidence::OnePerMeter0_002,
        curvature_calculation_mode: CurvatureCalculationMode::YawRateNotUsed,
        yaw_rate_value: -1500,
        yaw_rate_confidence: YawRateConfidence::DegSec005_00,
        ..CamFields::unavailable(0, station_type::CYCLIST)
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

pub(super) fn round_trip(f: &CamFields) -> Vec<u8> {
    let bytes = encode(f).unwrap_or_else(|e| panic!("{f:?}: {e}"));
    assert_eq!(decode(&bytes), Ok(*f), "{}", hex(&bytes));
    bytes
}
