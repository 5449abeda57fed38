//! The data dictionary of our CAMs (EN 302 637-2 v1.4.1 and its CDD, TS 102 894-2 v1.3.1):
//! the header values, every "unavailable" value, the `StationType` and `ExteriorLights`
//! values, the ENUMERATED types with their ASN.1 identifiers (each table also names the
//! `c-its-parser` value of every variant, so the mapping cannot miss one), the all-unavailable
//! starting point [`CamFields::unavailable`], and the ASN.1 range of every field, which
//! [`encode`](super::encode) and [`decode`](super::decode) check. The unit and range of each
//! field are documented on [`CamFields`]. The public items are re-exported by [`crate::cam`].

use super::CamFields;
use c_its_parser::standards::cdd_1_3_1_1::its_container as cdd;

/// `ItsPduHeader.protocolVersion` of EN 302 637-2 v1.4.1 (its `ItsPduHeader` is CDD v1.3.1's).
pub const PROTOCOL_VERSION: u8 = 2;
/// `ItsPduHeader.messageID` of a CAM (`cam(2)`, CDD).
pub const MESSAGE_ID_CAM: u8 = 2;

/// `Latitude` unavailable (CDD; 1e-7°, −900000000..900000001).
pub const LATITUDE_UNAVAILABLE: i32 = 900_000_001;
/// `Longitude` unavailable (CDD; 1e-7°, −1800000000..1800000001).
pub const LONGITUDE_UNAVAILABLE: i32 = 1_800_000_001;
/// `AltitudeValue` unavailable (CDD; 0.01 m, −100000..800001).
pub const ALTITUDE_UNAVAILABLE: i32 = 800_001;
/// `SemiAxisLength` unavailable (CDD; cm, 0..4095; 4094 is out of range).
pub const SEMI_AXIS_UNAVAILABLE: u16 = 4095;
/// `HeadingValue` unavailable (CDD; 0.1° from WGS84 north, clockwise, 0..3601).
pub const HEADING_UNAVAILABLE: u16 = 3601;
/// `HeadingConfidence`, `SpeedConfidence` unavailable (CDD; 1..127).
pub const CONFIDENCE_UNAVAILABLE: u8 = 127;
/// `SpeedValue` unavailable (CDD; 0.01 m/s, 0..16383).
pub const SPEED_UNAVAILABLE: u16 = 16383;
/// `VehicleLengthValue` unavailable (CDD; 0.1 m, 1..1023).
pub const VEHICLE_LENGTH_UNAVAILABLE: u16 = 1023;
/// `VehicleWidth` unavailable (CDD; 0.1 m, 1..62).
pub const VEHICLE_WIDTH_UNAVAILABLE: u8 = 62;
/// `LongitudinalAccelerationValue` unavailable (CDD; 0.1 m/s², −160..161).
pub const ACCELERATION_UNAVAILABLE: i16 = 161;
/// `AccelerationConfidence` unavailable (CDD; 0.1 m/s², 0..102).
pub const ACCELERATION_CONFIDENCE_UNAVAILABLE: u8 = 102;
/// `CurvatureValue` unavailable (CDD; 1/10000 m, −1023..1023).
pub const CURVATURE_UNAVAILABLE: i16 = 1023;
/// `YawRateValue` unavailable (CDD; 0.01°/s, −32766..32767).
pub const YAW_RATE_UNAVAILABLE: i16 = 32767;

/// `StationType` values (CDD), the raw integers of [`CamFields::station_type`].
pub mod station_type {
    /// unknown(0)
    pub const UNKNOWN: u8 = 0;
    /// pedestrian(1)
    pub const PEDESTRIAN: u8 = 1;
    /// cyclist(2)
    pub const CYCLIST: u8 = 2;
    /// moped(3)
    pub const MOPED: u8 = 3;
    /// motorcycle(4)
    pub const MOTORCYCLE: u8 = 4;
    /// passengerCar(5)
    pub const PASSENGER_CAR: u8 = 5;
    /// bus(6)
    pub const BUS: u8 = 6;
    /// lightTruck(7)
    pub const LIGHT_TRUCK: u8 = 7;
    /// heavyTruck(8)
    pub const HEAVY_TRUCK: u8 = 8;
    /// trailer(9)
    pub const TRAILER: u8 = 9;
    /// specialVehicles(10)
    pub const SPECIAL_VEHICLES: u8 = 10;
    /// tram(11)
    pub const TRAM: u8 = 11;
    /// roadSideUnit(15)
    pub const ROAD_SIDE_UNIT: u8 = 15;
}

/// Bits of `ExteriorLights` (CDD) in
/// [`LowFrequency::exterior_lights`](super::LowFrequency::exterior_lights): ASN.1 bit `n` is
/// `0x80 >> n`, as it goes on the wire (bit 0 first).
pub mod exterior_lights {
    /// lowBeamHeadlightsOn (0)
    pub const LOW_BEAM_HEADLIGHTS_ON: u8 = 0x80;
    /// highBeamHeadlightsOn (1)
    pub const HIGH_BEAM_HEADLIGHTS_ON: u8 = 0x40;
    /// leftTurnSignalOn (2)
    pub const LEFT_TURN_SIGNAL_ON: u8 = 0x20;
    /// rightTurnSignalOn (3)
    pub const RIGHT_TURN_SIGNAL_ON: u8 = 0x10;
    /// daytimeRunningLightsOn (4)
    pub const DAYTIME_RUNNING_LIGHTS_ON: u8 = 0x08;
    /// reverseLightOn (5)
    pub const REVERSE_LIGHT_ON: u8 = 0x04;
    /// fogLightOn (6)
    pub const FOG_LIGHT_ON: u8 = 0x02;
    /// parkingLightsOn (7)
    pub const PARKING_LIGHTS_ON: u8 = 0x01;
}

/// An ETSI ENUMERATED as a Rust enum: the variants in the order of the enumeration (so the
/// discriminant is the index on the wire), serialized by their ASN.1 identifiers.
macro_rules! etsi_enum {
    (
        $(#[$meta:meta])*
        $name:ident => $cdd:ident {
            $( $(#[$vmeta:meta])* $var:ident = $asn1:literal => $cv:ident, )+
        }
    ) => {
        $(#[$meta])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
        pub enum $name {
            $( $(#[$vmeta])* #[serde(rename = $asn1)] $var, )+
        }

        impl $name {
            /// Every value, in the order of the enumeration.
            pub const ALL: &'static [Self] = &[$(Self::$var),+];

            /// The ASN.1 identifier, as `asn1tools` and [`CamFields::flatten`] write it.
            pub const fn asn1_name(self) -> &'static str {
                match self {
                    $(Self::$var => $asn1,)+
                }
            }

            pub(super) fn to_cdd(self) -> cdd::$cdd {
                match self {
                    $(Self::$var => cdd::$cdd::$cv,)+
                }
            }

            // The wildcard is for the `#[non_exhaustive]` (extensible) ones.
            #[allow(unreachable_patterns)]
            pub(super) fn from_cdd(v: cdd::$cdd) -> Option<Self> {
                match v {
                    $(cdd::$cdd::$cv => Some(Self::$var),)+
                    _ => None,
                }
            }
        }
    };
}

etsi_enum! {
    /// `AltitudeConfidence` (CDD): the altitude's accuracy at 95 %.
    AltitudeConfidence => AltitudeConfidence {
        /// alt-000-01: within 1 cm.
        Cm1 = "alt-000-01" => alt_000_01,
        /// alt-000-02: within 2 cm.
        Cm2 = "alt-000-02" => alt_000_02,
        /// alt-000-05: within 5 cm.
        Cm5 = "alt-000-05" => alt_000_05,
        /// alt-000-10: within 10 cm.
        Cm10 = "alt-000-10" => alt_000_10,
        /// alt-000-20: within 20 cm.
        Cm20 = "alt-000-20" => alt_000_20,
        /// alt-000-50: within 50 cm.
        Cm50 = "alt-000-50" => alt_000_50,
        /// alt-001-00: within 1 m.
        M1 = "alt-001-00" => alt_001_00,
        /// alt-002-00: within 2 m.
        M2 = "alt-002-00" => alt_002_00,
        /// alt-005-00: within 5 m.
        M5 = "alt-005-00" => alt_005_00,
        /// alt-010-00: within 10 m.
        M10 = "alt-010-00" => alt_010_00,
        /// alt-020-00: within 20 m.
        M20 = "alt-020-00" => alt_020_00,
        /// alt-050-00: within 50 m.
        M50 = "alt-050-00" => alt_050_00,
        /// alt-100-00: within 100 m.
        M100 = "alt-100-00" => alt_100_00,
        /// alt-200-00: within 200 m.
        M200 = "alt-200-00" => alt_200_00,
        /// outOfRange: worse than 200 m.
        OutOfRange = "outOfRange" => outOfRange,
        /// unavailable (what we send).
        Unavailable = "unavailable" => unavailable,
    }
}

etsi_enum! {
    /// `DriveDirection` (CDD).
    DriveDirection => DriveDirection {
        /// forward
        Forward = "forward" => forward,
        /// backward
        Backward = "backward" => backward,
        /// unavailable
        Unavailable = "unavailable" => unavailable,
    }
}

etsi_enum! {
    /// `VehicleLengthConfidenceIndication` (CDD): whether a trailer is in the length.
    VehicleLengthConfidenceIndication => VehicleLengthConfidenceIndication {
        /// noTrailerPresent
        NoTrailerPresent = "noTrailerPresent" => noTrailerPresent,
        /// trailerPresentWithKnownLength
        TrailerPresentWithKnownLength = "trailerPresentWithKnownLength" => trailerPresentWithKnownLength,
        /// trailerPresentWithUnknownLength
        TrailerPresentWithUnknownLength = "trailerPresentWithUnknownLength" => trailerPresentWithUnknownLength,
        /// trailerPresenceIsUnknown
        TrailerPresenceIsUnknown = "trailerPresenceIsUnknown" => trailerPresenceIsUnknown,
        /// unavailable
        Unavailable = "unavailable" => unavailable,
    }
}

etsi_enum! {
    /// `CurvatureConfidence` (CDD): the curvature's accuracy at 95 %, in 1/m.
    CurvatureConfidence => CurvatureConfidence {
        /// onePerMeter-0-00002: within 0.00002 /m.
        OnePerMeter0_00002 = "onePerMeter-0-00002" => onePerMeter_0_00002,
        /// onePerMeter-0-0001: within 0.0001 /m.
        OnePerMeter0_0001 = "onePerMeter-0-0001" => onePerMeter_0_0001,
        /// onePerMeter-0-0005: within 0.0005 /m.
        OnePerMeter0_0005 = "onePerMeter-0-0005" => onePerMeter_0_0005,
        /// onePerMeter-0-002: within 0.002 /m.
        OnePerMeter0_002 = "onePerMeter-0-002" => onePerMeter_0_002,
        /// onePerMeter-0-01: within 0.01 /m.
        OnePerMeter0_01 = "onePerMeter-0-01" => onePerMeter_0_01,
        /// onePerMeter-0-1: within 0.1 /m.
        OnePerMeter0_1 = "onePerMeter-0-1" => onePerMeter_0_1,
        /// outOfRange
        OutOfRange = "outOfRange" => outOfRange,
        /// unavailable
        Unavailable = "unavailable" => unavailable,
    }
}

etsi_enum! {
    /// `CurvatureCalculationMode` (CDD; extensible: a value beyond these fails
    /// [`decode`](super::decode)).
    CurvatureCalculationMode => CurvatureCalculationMode {
        /// yawRateUsed
        YawRateUsed = "yawRateUsed" => yawRateUsed,
        /// yawRateNotUsed
        YawRateNotUsed = "yawRateNotUsed" => yawRateNotUsed,
        /// unavailable
        Unavailable = "unavailable" => unavailable,
    }
}

etsi_enum! {
    /// `YawRateConfidence` (CDD): the yaw rate's accuracy at 95 %, in °/s.
    YawRateConfidence => YawRateConfidence {
        /// degSec-000-01: within 0.01 °/s.
        DegSec000_01 = "degSec-000-01" => degSec_000_01,
        /// degSec-000-05: within 0.05 °/s.
        DegSec000_05 = "degSec-000-05" => degSec_000_05,
        /// degSec-000-10: within 0.1 °/s.
        DegSec000_10 = "degSec-000-10" => degSec_000_10,
        /// degSec-001-00: within 1 °/s.
        DegSec001_00 = "degSec-001-00" => degSec_001_00,
        /// degSec-005-00: within 5 °/s.
        DegSec005_00 = "degSec-005-00" => degSec_005_00,
        /// degSec-010-00: within 10 °/s.
        DegSec010_00 = "degSec-010-00" => degSec_010_00,
        /// degSec-100-00: within 100 °/s.
        DegSec100_00 = "degSec-100-00" => degSec_100_00,
        /// outOfRange
        OutOfRange = "outOfRange" => outOfRange,
        /// unavailable
        Unavailable = "unavailable" => unavailable,
    }
}

etsi_enum! {
    /// `VehicleRole` (CDD).
    VehicleRole => VehicleRole {
        /// default: none of the others (what we send).
        Default = "default" => default,
        /// publicTransport
        PublicTransport = "publicTransport" => publicTransport,
        /// specialTransport
        SpecialTransport = "specialTransport" => specialTransport,
        /// dangerousGoods
        DangerousGoods = "dangerousGoods" => dangerousGoods,
        /// roadWork
        RoadWork = "roadWork" => roadWork,
        /// rescue
        Rescue = "rescue" => rescue,
        /// emergency
        Emergency = "emergency" => emergency,
        /// safetyCar
        SafetyCar = "safetyCar" => safetyCar,
        /// agriculture
        Agriculture = "agriculture" => agriculture,
        /// commercial
        Commercial = "commercial" => commercial,
        /// military
        Military = "military" => military,
        /// roadOperator
        RoadOperator = "roadOperator" => roadOperator,
        /// taxi
        Taxi = "taxi" => taxi,
        /// reserved1
        Reserved1 = "reserved1" => reserved1,
        /// reserved2
        Reserved2 = "reserved2" => reserved2,
        /// reserved3
        Reserved3 = "reserved3" => reserved3,
    }
}

impl CamFields {
    /// A CAM of `station_id` with every value that has an "unavailable" in the CDD set to
    /// it, generationDeltaTime 0 and no low-frequency container: the starting point of a
    /// sender's fields, with `..CamFields::unavailable(id, station_type::PASSENGER_CAR)`.
    pub const fn unavailable(station_id: u32, station_type: u8) -> Self {
        Self {
            protocol_version: PROTOCOL_VERSION,
            message_id: MESSAGE_ID_CAM,
            station_id,
            generation_delta_time: 0,
            station_type,
            latitude: LATITUDE_UNAVAILABLE,
            longitude: LONGITUDE_UNAVAILABLE,
            semi_major_confidence: SEMI_AXIS_UNAVAILABLE,
            semi_minor_confidence: SEMI_AXIS_UNAVAILABLE,
            semi_major_orientation: HEADING_UNAVAILABLE,
            altitude_value: ALTITUDE_UNAVAILABLE,
            altitude_confidence: AltitudeConfidence::Unavailable,
            heading_value: HEADING_UNAVAILABLE,
            heading_confidence: CONFIDENCE_UNAVAILABLE,
            speed_value: SPEED_UNAVAILABLE,
            speed_confidence: CONFIDENCE_UNAVAILABLE,
            drive_direction: DriveDirection::Unavailable,
            vehicle_length_value: VEHICLE_LENGTH_UNAVAILABLE,
            vehicle_length_confidence_indication: VehicleLengthConfidenceIndication::Unavailable,
            vehicle_width: VEHICLE_WIDTH_UNAVAILABLE,
            longitudinal_acceleration_value: ACCELERATION_UNAVAILABLE,
            longitudinal_acceleration_confidence: ACCELERATION_CONFIDENCE_UNAVAILABLE,
            curvature_value: CURVATURE_UNAVAILABLE,
            curvature_confidence: CurvatureConfidence::Unavailable,
            curvature_calculation_mode: CurvatureCalculationMode::Unavailable,
            yaw_rate_value: YAW_RATE_UNAVAILABLE,
            yaw_rate_confidence: YawRateConfidence::Unavailable,
            low_frequency: None,
        }
    }

    /// The ASN.1 identifier of the first field outside its range (CDD v1.3.1), if any.
    pub(super) fn out_of_range(&self) -> Option<&'static str> {
        fn within<T: PartialOrd>(v: T, lo: T, hi: T) -> bool {
            lo <= v && v <= hi
        }
        // stationID, generationDeltaTime, stationType, exteriorLights fill their Rust types.
        let checks = [
            (within(self.latitude, -900_000_000, 900_000_001), "latitude"),
            (
                within(self.longitude, -1_800_000_000, 1_800_000_001),
                "longitude",
            ),
            (self.semi_major_confidence <= 4095, "semiMajorConfidence"),
            (self.semi_minor_confidence <= 4095, "semiMinorConfidence"),
            (self.semi_major_orientation <= 3601, "semiMajorOrientation"),
            (
                within(self.altitude_value, -100_000, 800_001),
                "altitudeValue",
            ),
            (self.heading_value <= 3601, "headingValue"),
            (within(self.heading_confidence, 1, 127), "headingConfidence"),
            (self.speed_value <= 16383, "speedValue"),
            (within(self.speed_confidence, 1, 127), "speedConfidence"),
            (
                within(self.vehicle_length_value, 1, 1023),
                "vehicleLengthValue",
            ),
            (within(self.vehicle_width, 1, 62), "vehicleWidth"),
            (
                within(self.longitudinal_acceleration_value, -160, 161),
                "longitudinalAccelerationValue",
            ),
            (
                self.longitudinal_acceleration_confidence <= 102,
                "longitudinalAccelerationConfidence",
            ),
            (within(self.curvature_value, -1023, 1023), "curvatureValue"),
            (within(self.yaw_rate_value, -32766, 32767), "yawRateValue"),
        ];
        checks.iter().find(|(ok, _)| !ok).map(|&(_, name)| name)
    }
}

#[cfg(test)]
mod tests {
    use super::super::fixtures::car_50_kph;
    use super::super::{encode, EncodeError};
    use super::*;

    #[test]
    fn out_of_range_is_refused() {
        let base = car_50_kph();
        type Set = fn(&mut CamFields);
        let cases: [(Set, &str); 28] = [
            (|f| f.latitude = -900_000_001, "latitude"),
            (|f| f.latitude = 900_000_002, "latitude"),
            (|f| f.longitude = -1_800_000_001, "longitude"),
            (|f| f.longitude = 1_800_000_002, "longitude"),
            (|f| f.semi_major_confidence = 4096, "semiMajorConfidence"),
            (
                |f| f.semi_minor_confidence = u16::MAX,
                "semiMinorConfidence",
            ),
            (|f| f.semi_major_orientation = 3602, "semiMajorOrientation"),
            (|f| f.altitude_value = -100_001, "altitudeValue"),
            (|f| f.altitude_value = 800_002, "altitudeValue"),
            (|f| f.heading_value = 3602, "headingValue"),
            (|f| f.heading_confidence = 0, "headingConfidence"),
            (|f| f.heading_confidence = 128, "headingConfidence"),
            (|f| f.speed_value = 16384, "speedValue"),
            (|f| f.speed_confidence = 0, "speedConfidence"),
            (|f| f.speed_confidence = 128, "speedConfidence"),
            (|f| f.vehicle_length_value = 0, "vehicleLengthValue"),
            (|f| f.vehicle_length_value = 1024, "vehicleLengthValue"),
            (|f| f.vehicle_width = 0, "vehicleWidth"),
            (|f| f.vehicle_width = 63, "vehicleWidth"),
            (
                |f| f.longitudinal_acceleration_value = -161,
                "longitudinalAccelerationValue",
            ),
            (
                |f| f.longitudinal_acceleration_value = 162,
                "longitudinalAccelerationValue",
            ),
            (
                |f| f.longitudinal_acceleration_confidence = 103,
                "longitudinalAccelerationConfidence",
            ),
            (|f| f.curvature_value = -1024, "curvatureValue"),
            (|f| f.curvature_value = 1024, "curvatureValue"),
            (|f| f.yaw_rate_value = -32767, "yawRateValue"),
            (|f| f.yaw_rate_value = i16::MIN, "yawRateValue"),
            (|f| f.curvature_value = i16::MAX, "curvatureValue"),
            (|f| f.latitude = i32::MIN, "latitude"),
        ];
        for (set, field) in cases {
            let mut f = base;
            set(&mut f);
            assert_eq!(encode(&f), Err(EncodeError::OutOfRange(field)), "{f:?}");
        }
    }
}
