//! The CAM as it goes on the air: ETSI EN 302 637-2 v1.4.1, UPER (X.691 unaligned), through
//! the generated CAM 1.4.1 types of the `c-its-parser` crate (data elements of the CDD,
//! TS 102 894-2 v1.3.1).
//!
//! [`CamFields`] holds what a station sends, as raw ETSI values in the standard's units (the
//! integers exactly as they go on the wire); [`encode`] and [`decode`] turn it into bytes and
//! back; [`CamFields::flatten`] names every field the way Python `asn1tools` shows the decoded
//! CAM, for the SIL's recording and the cross-check in `ci/cam_asn1tools.py`.
//!
//! ```
//! use v2x::cam::{self, station_type, CamFields};
//!
//! // A car at 50 km/h heading east; what its GNSS does not know stays unavailable.
//! let sent = CamFields {
//!     generation_delta_time: 1234,
//!     latitude: 481_234_567,
//!     longitude: 115_678_901,
//!     heading_value: 900,
//!     heading_confidence: 10,
//!     speed_value: 1389,
//!     speed_confidence: 10,
//!     ..CamFields::unavailable(42, station_type::PASSENGER_CAR)
//! };
//! let bytes = cam::encode(&sent)?;
//! assert_eq!(cam::decode(&bytes)?, sent);
//! assert!(cam::decode(&bytes[..bytes.len() - 1]).is_err());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use c_its_parser::standards::cam_1_4_1::cam_pdu_descriptions as asn;
use c_its_parser::standards::cdd_1_3_1_1::its_container as cdd;
use core::fmt;
use serde_json::{Map, Value};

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

/// Bits of `ExteriorLights` (CDD) in [`LowFrequency::exterior_lights`]: ASN.1 bit `n`
/// is `0x80 >> n`, as it goes on the wire (bit 0 first).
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

            fn to_cdd(self) -> cdd::$cdd {
                match self {
                    $(Self::$var => cdd::$cdd::$cv,)+
                }
            }

            // The wildcard is for the `#[non_exhaustive]` (extensible) ones.
            #[allow(unreachable_patterns)]
            fn from_cdd(v: cdd::$cdd) -> Option<Self> {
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
    /// `CurvatureCalculationMode` (CDD; extensible: a value beyond these fails [`decode`]).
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

/// What a CAM of ours carries: raw ETSI values in the standard's units, each exactly the
/// integer on the wire (ranges and units from TS 102 894-2 v1.3.1, the CDD; the structure
/// from EN 302 637-2 v1.4.1 annex B).
///
/// Fixed by the structure of our CAMs: the high-frequency container is always
/// `basicVehicleContainerHighFrequency` without its optional members, there is no special
/// vehicle container, and the low-frequency container, when present, has an empty
/// `pathHistory`. ENUMERATED values are the small enums of this module ([`DriveDirection`],
/// …; variant order = index on the wire). [`encode`] refuses anything outside the ASN.1
/// ranges given on each field; [`decode`] gives only values inside them. Its serde form
/// has the field names here and the enums' ASN.1 identifiers; the ASN.1 view is
/// [`CamFields::flatten`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
pub struct CamFields {
    /// `header.protocolVersion`: [`PROTOCOL_VERSION`] (2), the only one accepted.
    pub protocol_version: u8,
    /// `header.messageID`: [`MESSAGE_ID_CAM`] (2), the only one accepted.
    pub message_id: u8,
    /// `header.stationID` (CDD, 0..4294967295).
    pub station_id: u32,
    /// `generationDeltaTime`: TimestampIts of the reference position mod 65536, ms
    /// (EN 302 637-2 v1.4.1 annex B).
    pub generation_delta_time: u16,
    /// `stationType` (CDD, 0..255): see [`station_type`].
    pub station_type: u8,
    /// `referencePosition.latitude`, 1e-7° (the CDD's unit of 0.1 microdegree), north
    /// positive, −900000000..900000001 ([`LATITUDE_UNAVAILABLE`]).
    pub latitude: i32,
    /// `referencePosition.longitude`, 1e-7°, east positive, −1800000000..1800000001
    /// ([`LONGITUDE_UNAVAILABLE`]).
    pub longitude: i32,
    /// `positionConfidenceEllipse.semiMajorConfidence`, cm at 95 %, 0..4095 (4094 out of
    /// range, [`SEMI_AXIS_UNAVAILABLE`]).
    pub semi_major_confidence: u16,
    /// `positionConfidenceEllipse.semiMinorConfidence`, cm, as the semi-major one.
    pub semi_minor_confidence: u16,
    /// `positionConfidenceEllipse.semiMajorOrientation`, 0.1° from north, 0..3601 (3601
    /// unavailable).
    pub semi_major_orientation: u16,
    /// `altitude.altitudeValue`, 0.01 m above the WGS84 ellipsoid, −100000..800001
    /// ([`ALTITUDE_UNAVAILABLE`]).
    pub altitude_value: i32,
    /// `altitude.altitudeConfidence`; we send [`AltitudeConfidence::Unavailable`].
    pub altitude_confidence: AltitudeConfidence,
    /// `heading.headingValue`, 0.1° from WGS84 north, clockwise, 0..3601
    /// ([`HEADING_UNAVAILABLE`]).
    pub heading_value: u16,
    /// `heading.headingConfidence`, 0.1° at 95 %, 1..127 (126 out of range, 127 unavailable).
    pub heading_confidence: u8,
    /// `speed.speedValue`, 0.01 m/s, 0..16383 ([`SPEED_UNAVAILABLE`]).
    pub speed_value: u16,
    /// `speed.speedConfidence`, 0.01 m/s at 95 %, 1..127 (126 out of range, 127 unavailable).
    pub speed_confidence: u8,
    /// `driveDirection`.
    pub drive_direction: DriveDirection,
    /// `vehicleLength.vehicleLengthValue`, 0.1 m, 1..1023 (1022 out of range, 1023
    /// unavailable).
    pub vehicle_length_value: u16,
    /// `vehicleLength.vehicleLengthConfidenceIndication`.
    pub vehicle_length_confidence_indication: VehicleLengthConfidenceIndication,
    /// `vehicleWidth`, 0.1 m, 1..62 (61 out of range, 62 unavailable).
    pub vehicle_width: u8,
    /// `longitudinalAcceleration.longitudinalAccelerationValue`, 0.1 m/s², forward positive,
    /// −160..161 ([`ACCELERATION_UNAVAILABLE`]).
    pub longitudinal_acceleration_value: i16,
    /// `longitudinalAcceleration.longitudinalAccelerationConfidence`, 0.1 m/s² at 95 %,
    /// 0..102 (101 out of range, 102 unavailable).
    pub longitudinal_acceleration_confidence: u8,
    /// `curvature.curvatureValue`, 1/10000 m (the inverse radius), left positive,
    /// −1023..1023 ([`CURVATURE_UNAVAILABLE`]).
    pub curvature_value: i16,
    /// `curvature.curvatureConfidence`.
    pub curvature_confidence: CurvatureConfidence,
    /// `curvatureCalculationMode`.
    pub curvature_calculation_mode: CurvatureCalculationMode,
    /// `yawRate.yawRateValue`, 0.01 °/s, left (counter-clockwise) positive, −32766..32767
    /// ([`YAW_RATE_UNAVAILABLE`]).
    pub yaw_rate_value: i16,
    /// `yawRate.yawRateConfidence`.
    pub yaw_rate_confidence: YawRateConfidence,
    /// The `basicVehicleContainerLowFrequency`, in the CAMs that carry it (EN 302 637-2
    /// §6.1.3: in the first, then again once 500 ms have passed).
    pub low_frequency: Option<LowFrequency>,
}

/// The `basicVehicleContainerLowFrequency` of a [`CamFields`] (its `pathHistory` is empty).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
pub struct LowFrequency {
    /// `vehicleRole`; we send [`VehicleRole::Default`].
    pub vehicle_role: VehicleRole,
    /// `exteriorLights`, the 8-bit BIT STRING as one byte, ASN.1 bit 0 (lowBeamHeadlightsOn,
    /// the first on the wire) as the most significant bit: see [`exterior_lights`].
    pub exterior_lights: u8,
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

    /// Every field as a dotted path of ASN.1 identifiers from the root of `CAM`, with its
    /// value as Python `asn1tools` decodes it, flattened (`ci/cam_asn1tools.py` does the same
    /// to its decoding, and the two must be equal):
    ///
    /// - a SEQUENCE member adds its identifier (`header.stationID`); a CHOICE adds the
    ///   identifier of its alternative
    ///   (`cam.camParameters.highFrequencyContainer.basicVehicleContainerHighFrequency.speed.speedValue`);
    /// - INTEGER: a JSON number;
    /// - ENUMERATED: a JSON string, the ASN.1 identifier (`"forward"`, `"alt-000-01"`);
    /// - BIT STRING: a JSON string `"HEX/BITS"`: the bits padded with zeros to whole octets,
    ///   lowercase hex, then `/` and the number of bits (asn1tools' `(bytes, bits)`), e.g.
    ///   `"80/8"` for lowBeamHeadlightsOn alone;
    /// - SEQUENCE OF: an empty one is the JSON array `[]` (our `pathHistory`, always empty);
    ///   elements would be path segments `0`, `1`, …;
    /// - an absent OPTIONAL has no key.
    ///
    /// ```
    /// use v2x::cam::{station_type, CamFields};
    ///
    /// let map = CamFields::unavailable(7, station_type::CYCLIST).flatten();
    /// assert_eq!(map["header.stationID"], 7);
    /// assert_eq!(map["cam.camParameters.basicContainer.stationType"], 2);
    /// let hf = "cam.camParameters.highFrequencyContainer.basicVehicleContainerHighFrequency";
    /// assert_eq!(map[&format!("{hf}.driveDirection")], "unavailable");
    /// assert!(!map.keys().any(|k| k.contains("lowFrequencyContainer")));
    /// ```
    pub fn flatten(&self) -> Map<String, Value> {
        const BC: &str = "cam.camParameters.basicContainer";
        const RP: &str = "cam.camParameters.basicContainer.referencePosition";
        const HF: &str =
            "cam.camParameters.highFrequencyContainer.basicVehicleContainerHighFrequency";
        const LF: &str =
            "cam.camParameters.lowFrequencyContainer.basicVehicleContainerLowFrequency";
        let mut m = Map::new();
        let mut put = |path: String, v: Value| {
            m.insert(path, v);
        };
        let s = |name: &str| Value::String(name.to_owned());
        put(
            "header.protocolVersion".into(),
            self.protocol_version.into(),
        );
        put("header.messageID".into(), self.message_id.into());
        put("header.stationID".into(), self.station_id.into());
        put(
            "cam.generationDeltaTime".into(),
            self.generation_delta_time.into(),
        );
        put(format!("{BC}.stationType"), self.station_type.into());
        put(format!("{RP}.latitude"), self.latitude.into());
        put(format!("{RP}.longitude"), self.longitude.into());
        let pce = format!("{RP}.positionConfidenceEllipse");
        put(
            format!("{pce}.semiMajorConfidence"),
            self.semi_major_confidence.into(),
        );
        put(
            format!("{pce}.semiMinorConfidence"),
            self.semi_minor_confidence.into(),
        );
        put(
            format!("{pce}.semiMajorOrientation"),
            self.semi_major_orientation.into(),
        );
        put(
            format!("{RP}.altitude.altitudeValue"),
            self.altitude_value.into(),
        );
        put(
            format!("{RP}.altitude.altitudeConfidence"),
            s(self.altitude_confidence.asn1_name()),
        );
        put(
            format!("{HF}.heading.headingValue"),
            self.heading_value.into(),
        );
        put(
            format!("{HF}.heading.headingConfidence"),
            self.heading_confidence.into(),
        );
        put(format!("{HF}.speed.speedValue"), self.speed_value.into());
        put(
            format!("{HF}.speed.speedConfidence"),
            self.speed_confidence.into(),
        );
        put(
            format!("{HF}.driveDirection"),
            s(self.drive_direction.asn1_name()),
        );
        put(
            format!("{HF}.vehicleLength.vehicleLengthValue"),
            self.vehicle_length_value.into(),
        );
        put(
            format!("{HF}.vehicleLength.vehicleLengthConfidenceIndication"),
            s(self.vehicle_length_confidence_indication.asn1_name()),
        );
        put(format!("{HF}.vehicleWidth"), self.vehicle_width.into());
        let la = format!("{HF}.longitudinalAcceleration");
        put(
            format!("{la}.longitudinalAccelerationValue"),
            self.longitudinal_acceleration_value.into(),
        );
        put(
            format!("{la}.longitudinalAccelerationConfidence"),
            self.longitudinal_acceleration_confidence.into(),
        );
        put(
            format!("{HF}.curvature.curvatureValue"),
            self.curvature_value.into(),
        );
        put(
            format!("{HF}.curvature.curvatureConfidence"),
            s(self.curvature_confidence.asn1_name()),
        );
        put(
            format!("{HF}.curvatureCalculationMode"),
            s(self.curvature_calculation_mode.asn1_name()),
        );
        put(
            format!("{HF}.yawRate.yawRateValue"),
            self.yaw_rate_value.into(),
        );
        put(
            format!("{HF}.yawRate.yawRateConfidence"),
            s(self.yaw_rate_confidence.asn1_name()),
        );
        if let Some(lf) = &self.low_frequency {
            put(format!("{LF}.vehicleRole"), s(lf.vehicle_role.asn1_name()));
            put(
                format!("{LF}.exteriorLights"),
                Value::String(format!("{:02x}/8", lf.exterior_lights)),
            );
            put(format!("{LF}.pathHistory"), Value::Array(Vec::new()));
        }
        m
    }

    /// The ASN.1 identifier of the first field outside its range (CDD v1.3.1), if any.
    fn out_of_range(&self) -> Option<&'static str> {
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

    /// The c-its-parser CAM of these fields (in range: checked by the caller).
    fn to_asn(self) -> asn::CAM {
        let hf = asn::BasicVehicleContainerHighFrequency::new(
            cdd::Heading::new(
                cdd::HeadingValue(self.heading_value),
                cdd::HeadingConfidence(self.heading_confidence),
            ),
            cdd::Speed::new(
                cdd::SpeedValue(self.speed_value),
                cdd::SpeedConfidence(self.speed_confidence),
            ),
            self.drive_direction.to_cdd(),
            cdd::VehicleLength::new(
                cdd::VehicleLengthValue(self.vehicle_length_value),
                self.vehicle_length_confidence_indication.to_cdd(),
            ),
            cdd::VehicleWidth(self.vehicle_width),
            cdd::LongitudinalAcceleration::new(
                cdd::LongitudinalAccelerationValue(self.longitudinal_acceleration_value),
                cdd::AccelerationConfidence(self.longitudinal_acceleration_confidence),
            ),
            cdd::Curvature::new(
                cdd::CurvatureValue(self.curvature_value),
                self.curvature_confidence.to_cdd(),
            ),
            self.curvature_calculation_mode.to_cdd(),
            cdd::YawRate::new(
                cdd::YawRateValue(self.yaw_rate_value),
                self.yaw_rate_confidence.to_cdd(),
            ),
            None,
            None,
            None,
            None,
            None,
            None,
            None,
        );
        let lf = self.low_frequency.map(|lf| {
            let mut lights = cdd::ExteriorLights(Default::default());
            // rasn's FixedBitString<8> holds 8 bytes; the BIT STRING is the first one, Msb0.
            lights.0.data[0] = lf.exterior_lights;
            asn::LowFrequencyContainer::basicVehicleContainerLowFrequency(
                asn::BasicVehicleContainerLowFrequency::new(
                    lf.vehicle_role.to_cdd(),
                    lights,
                    cdd::PathHistory(Vec::new()),
                ),
            )
        });
        let basic = asn::BasicContainer::new(
            cdd::StationType(self.station_type),
            cdd::ReferencePosition::new(
                cdd::Latitude(self.latitude),
                cdd::Longitude(self.longitude),
                cdd::PosConfidenceEllipse::new(
                    cdd::SemiAxisLength(self.semi_major_confidence),
                    cdd::SemiAxisLength(self.semi_minor_confidence),
                    cdd::HeadingValue(self.semi_major_orientation),
                ),
                cdd::Altitude::new(
                    cdd::AltitudeValue(self.altitude_value),
                    self.altitude_confidence.to_cdd(),
                ),
            ),
        );
        asn::CAM::new(
            cdd::ItsPduHeader::new(
                self.protocol_version,
                self.message_id,
                cdd::StationID(self.station_id),
            ),
            asn::CoopAwareness::new(
                asn::GenerationDeltaTime(self.generation_delta_time),
                asn::CamParameters::new(
                    basic,
                    asn::HighFrequencyContainer::basicVehicleContainerHighFrequency(hf),
                    lf,
                    None,
                ),
            ),
        )
    }

    /// The fields of a decoded CAM, or what it has that [`CamFields`] cannot hold.
    fn from_asn(cam: &asn::CAM) -> Result<Self, DecodeError> {
        use DecodeError::Unsupported;
        let p = &cam.cam.cam_parameters;
        if p.special_vehicle_container.is_some() {
            return Err(Unsupported("specialVehicleContainer"));
        }
        let hf = match &p.high_frequency_container {
            asn::HighFrequencyContainer::basicVehicleContainerHighFrequency(hf) => hf,
            asn::HighFrequencyContainer::rsuContainerHighFrequency(_) => {
                return Err(Unsupported("rsuContainerHighFrequency"))
            }
            _ => return Err(Unsupported("highFrequencyContainer")),
        };
        let optional = [
            (hf.acceleration_control.is_some(), "accelerationControl"),
            (hf.lane_position.is_some(), "lanePosition"),
            (hf.steering_wheel_angle.is_some(), "steeringWheelAngle"),
            (hf.lateral_acceleration.is_some(), "lateralAcceleration"),
            (hf.vertical_acceleration.is_some(), "verticalAcceleration"),
            (hf.performance_class.is_some(), "performanceClass"),
            (hf.cen_dsrc_tolling_zone.is_some(), "cenDsrcTollingZone"),
        ];
        if let Some(&(_, name)) = optional.iter().find(|(present, _)| *present) {
            return Err(Unsupported(name));
        }
        let low_frequency = match &p.low_frequency_container {
            None => None,
            Some(asn::LowFrequencyContainer::basicVehicleContainerLowFrequency(lf)) => {
                if !lf.path_history.0.is_empty() {
                    return Err(Unsupported("pathHistory"));
                }
                Some(LowFrequency {
                    vehicle_role: VehicleRole::from_cdd(lf.vehicle_role)
                        .ok_or(Unsupported("vehicleRole"))?,
                    exterior_lights: lf.exterior_lights.0.data[0],
                })
            }
            Some(_) => return Err(Unsupported("lowFrequencyContainer")),
        };
        let b = &p.basic_container;
        let rp = &b.reference_position;
        let pce = &rp.position_confidence_ellipse;
        Ok(Self {
            protocol_version: cam.header.protocol_version,
            message_id: cam.header.message_id,
            station_id: cam.header.station_id.0,
            generation_delta_time: cam.cam.generation_delta_time.0,
            station_type: b.station_type.0,
            latitude: rp.latitude.0,
            longitude: rp.longitude.0,
            semi_major_confidence: pce.semi_major_confidence.0,
            semi_minor_confidence: pce.semi_minor_confidence.0,
            semi_major_orientation: pce.semi_major_orientation.0,
            altitude_value: rp.altitude.altitude_value.0,
            altitude_confidence: AltitudeConfidence::from_cdd(rp.altitude.altitude_confidence)
                .ok_or(Unsupported("altitudeConfidence"))?,
            heading_value: hf.heading.heading_value.0,
            heading_confidence: hf.heading.heading_confidence.0,
            speed_value: hf.speed.speed_value.0,
            speed_confidence: hf.speed.speed_confidence.0,
            drive_direction: DriveDirection::from_cdd(hf.drive_direction)
                .ok_or(Unsupported("driveDirection"))?,
            vehicle_length_value: hf.vehicle_length.vehicle_length_value.0,
            vehicle_length_confidence_indication: VehicleLengthConfidenceIndication::from_cdd(
                hf.vehicle_length.vehicle_length_confidence_indication,
            )
            .ok_or(Unsupported("vehicleLengthConfidenceIndication"))?,
            vehicle_width: hf.vehicle_width.0,
            longitudinal_acceleration_value: hf
                .longitudinal_acceleration
                .longitudinal_acceleration_value
                .0,
            longitudinal_acceleration_confidence: hf
                .longitudinal_acceleration
                .longitudinal_acceleration_confidence
                .0,
            curvature_value: hf.curvature.curvature_value.0,
            curvature_confidence: CurvatureConfidence::from_cdd(hf.curvature.curvature_confidence)
                .ok_or(Unsupported("curvatureConfidence"))?,
            curvature_calculation_mode: CurvatureCalculationMode::from_cdd(
                hf.curvature_calculation_mode,
            )
            .ok_or(Unsupported("curvatureCalculationMode"))?,
            yaw_rate_value: hf.yaw_rate.yaw_rate_value.0,
            yaw_rate_confidence: YawRateConfidence::from_cdd(hf.yaw_rate.yaw_rate_confidence)
                .ok_or(Unsupported("yawRateConfidence"))?,
            low_frequency,
        })
    }
}

/// Why [`encode`] refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum EncodeError {
    /// The header is not that of a CAM 1.4.1 ([`PROTOCOL_VERSION`], [`MESSAGE_ID_CAM`]).
    NotCam {
        /// `protocolVersion` given.
        protocol_version: u8,
        /// `messageID` given.
        message_id: u8,
    },
    /// A value outside its ASN.1 range: the field's ASN.1 identifier.
    OutOfRange(&'static str),
    /// The UPER encoder refused (not expected once the ranges are checked).
    Codec,
}

impl fmt::Display for EncodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NotCam {
                protocol_version,
                message_id,
            } => write!(
                f,
                "not a CAM 1.4.1 header: protocolVersion {protocol_version}, messageID {message_id}"
            ),
            Self::OutOfRange(field) => write!(f, "{field} outside its ASN.1 range"),
            Self::Codec => f.write_str("the UPER encoder refused the CAM"),
        }
    }
}

impl std::error::Error for EncodeError {}

/// Why [`decode`] refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum DecodeError {
    /// Not a UPER `CAM`: truncated, malformed, an enumeration or CHOICE index beyond the ones
    /// this version knows.
    Malformed,
    /// A valid ITS PDU header, but not that of a CAM 1.4.1 (another message or version).
    NotCam {
        /// `protocolVersion` received.
        protocol_version: u8,
        /// `messageID` received.
        message_id: u8,
    },
    /// A value beyond its ASN.1 range (UPER codes a range in whole bits, so e.g. a
    /// `headingValue` of 4000 fits its 12 bits): the field's ASN.1 identifier. The codec
    /// refuses those already (as `Malformed`); this guard keeps whatever `decode` returns
    /// encodable.
    OutOfRange(&'static str),
    /// A valid CAM with content that [`CamFields`] does not hold: its ASN.1 identifier.
    Unsupported(&'static str),
}

impl fmt::Display for DecodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Malformed => f.write_str("not a UPER CAM (truncated or malformed)"),
            Self::NotCam {
                protocol_version,
                message_id,
            } => write!(
                f,
                "not a CAM 1.4.1: protocolVersion {protocol_version}, messageID {message_id}"
            ),
            Self::OutOfRange(field) => write!(f, "{field} outside its ASN.1 range"),
            Self::Unsupported(field) => write!(f, "{field} present, which we do not support"),
        }
    }
}

impl std::error::Error for DecodeError {}

/// The UPER encoding of `f`: a `CAM` of EN 302 637-2 v1.4.1 with the containers of
/// [`CamFields`]: 41 bytes, 43 with the low-frequency container (every field we send has a
/// fixed width in UPER).
///
/// # Errors
/// [`EncodeError::NotCam`] unless the header is that of a CAM 1.4.1;
/// [`EncodeError::OutOfRange`] for a value outside its ASN.1 range.
pub fn encode(f: &CamFields) -> Result<Vec<u8>, EncodeError> {
    if f.protocol_version != PROTOCOL_VERSION || f.message_id != MESSAGE_ID_CAM {
        return Err(EncodeError::NotCam {
            protocol_version: f.protocol_version,
            message_id: f.message_id,
        });
    }
    if let Some(field) = f.out_of_range() {
        return Err(EncodeError::OutOfRange(field));
    }
    rasn::uper::encode(&f.to_asn()).map_err(|_| EncodeError::Codec)
}

/// The fields of a UPER `CAM` (EN 302 637-2 v1.4.1). Never panics: anything else is an error.
///
/// Extension additions that a newer sender may put into the extensible SEQUENCEs we read
/// (`CamParameters`, `BasicContainer`) are skipped, as X.691 lets a receiver of this version;
/// a CHOICE alternative or an enumeration value from an extension is
/// [`DecodeError::Malformed`] to it. Bytes after the encoding are ignored.
///
/// # Errors
/// [`DecodeError::NotCam`] for another message or version, [`DecodeError::Unsupported`] for
/// a valid CAM that [`CamFields`] cannot hold (e.g. a special vehicle container), otherwise
/// [`DecodeError::Malformed`] or [`DecodeError::OutOfRange`].
pub fn decode(bytes: &[u8]) -> Result<CamFields, DecodeError> {
    // The header first, so that another message reads as such rather than as malformed.
    let header: cdd::ItsPduHeader =
        rasn::uper::decode(bytes).map_err(|_| DecodeError::Malformed)?;
    if header.protocol_version != PROTOCOL_VERSION || header.message_id != MESSAGE_ID_CAM {
        return Err(DecodeError::NotCam {
            protocol_version: header.protocol_version,
            message_id: header.message_id,
        });
    }
    let cam: asn::CAM = match without_basic_container_extensions(bytes)? {
        None => rasn::uper::decode(bytes),
        // Exactly the bits that are left: padding them to octets again could stand in for
        // bits that a truncated input lacks.
        Some(bits) => rasn::Decode::decode(&mut rasn::uper::Decoder::<0, 0>::new(
            &bits,
            rasn::uper::de::DecoderOptions::unaligned(),
        )),
    }
    .map_err(|_| DecodeError::Malformed)?;
    let f = CamFields::from_asn(&cam)?;
    match f.out_of_range() {
        Some(field) => Err(DecodeError::OutOfRange(field)),
        None => Ok(f),
    }
}

/// Bit offsets in a UPER CAM: header (8 + 8 + 32) and generationDeltaTime (16), then
/// CamParameters' extension bit and its 2 presence bits, then BasicContainer's extension bit
/// and its root: stationType (8) and referencePosition (31 + 32 + 3 × 12 + 20 + 4), all of
/// fixed width in X.691 (constrained whole numbers).
const BASIC_EXTENSION_BIT: usize = 48 + 16 + 3;
const BASIC_ROOT_END: usize = BASIC_EXTENSION_BIT + 1 + 8 + 123;

/// rasn (0.28) skips the extension additions of an extensible SEQUENCE only where the type
/// declares some; BasicContainer declares none, so additions from a newer sender would shift
/// every bit after them. This drops them (X.691: a normally small length, the
/// presence bitmap, one open type each) and clears the bit; `None` when it is clear.
fn without_basic_container_extensions(
    bytes: &[u8],
) -> Result<Option<rasn::types::BitString>, DecodeError> {
    let bits = Bits(bytes);
    if bits.get(BASIC_EXTENSION_BIT) != Some(true) {
        return Ok(None);
    }
    let mut at = BASIC_ROOT_END;
    let additions = if bits.read(&mut at, 1)? == 0 {
        bits.read(&mut at, 6)? + 1
    } else {
        // Over 64 additions; a fragmented count (16K or more) is no CAM.
        bits.length(&mut at)?.ok_or(DecodeError::Malformed)?
    };
    let bitmap = at;
    at += additions;
    for i in 0..additions {
        if bits.get(bitmap + i).ok_or(DecodeError::Malformed)? {
            // The open type's octets, in fragments of 16K × m and a last whole length.
            loop {
                let (octets, last) = match bits.length(&mut at)? {
                    Some(n) => (n, true),
                    None => match bits.read(&mut at, 6)? {
                        m @ 1..=4 => (m * 16384, false),
                        _ => return Err(DecodeError::Malformed),
                    },
                };
                at = octets
                    .checked_mul(8)
                    .and_then(|n| n.checked_add(at))
                    .filter(|&end| end <= bytes.len() * 8)
                    .ok_or(DecodeError::Malformed)?;
                if last {
                    break;
                }
            }
        }
    }
    if at > bytes.len() * 8 {
        return Err(DecodeError::Malformed);
    }
    let mut out = rasn::types::BitString::from_slice(bytes);
    out.set(BASIC_EXTENSION_BIT, false);
    out.drain(BASIC_ROOT_END..at);
    Ok(Some(out))
}

/// An octet string read as bits, the first the most significant of octet 0 (X.691 order).
struct Bits<'a>(&'a [u8]);

impl Bits<'_> {
    fn get(&self, i: usize) -> Option<bool> {
        self.0.get(i / 8).map(|b| b & (0x80 >> (i % 8)) != 0)
    }

    /// `n` (≤ 16) bits from `*at` as an unsigned number.
    fn read(&self, at: &mut usize, n: usize) -> Result<usize, DecodeError> {
        let mut v = 0;
        for _ in 0..n {
            v = v << 1 | usize::from(self.get(*at).ok_or(DecodeError::Malformed)?);
            *at += 1;
        }
        Ok(v)
    }

    /// An unconstrained length determinant of X.691: `Some(n)`, or `None` for the
    /// `11` of a fragment (its 6-bit multiplier follows, unread).
    fn length(&self, at: &mut usize) -> Result<Option<usize>, DecodeError> {
        match self.read(at, 2)? {
            0 | 1 => {
                *at -= 1;
                Ok(Some(self.read(at, 7)?))
            }
            2 => Ok(Some(self.read(at, 14)?)),
            _ => Ok(None),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn car_50_kph() -> CamFields {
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
            vehicle_length_confidence_indication:
                VehicleLengthConfidenceIndication::NoTrailerPresent,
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

    fn cyclist() -> CamFields {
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

    /// Python `asn1tools` (UPER, the crate's two .asn modules) encodings of `car_50_kph()` and
    /// `cyclist()`: the Rust encoder must give the same bytes.
    const CAR_ASN1TOOLS: &str =
        "0202000003e9a112405a4a7ef0ee45de16a12c0c8709b7743e00384122b68902c08a502bff21fff8811000";
    const CYCLIST_ASN1TOOLS: &str =
        "0202000007d2ffff002431d657e22550ffc3e8259c1fb7743e00a8c621161301182a8c53cd65e88900";

    fn hex(bytes: &[u8]) -> String {
        bytes.iter().map(|b| format!("{b:02x}")).collect()
    }

    fn unhex(s: &str) -> Vec<u8> {
        (0..s.len())
            .step_by(2)
            .map(|i| u8::from_str_radix(&s[i..i + 2], 16).unwrap())
            .collect()
    }

    fn round_trip(f: &CamFields) -> Vec<u8> {
        let bytes = encode(f).unwrap_or_else(|e| panic!("{f:?}: {e}"));
        assert_eq!(decode(&bytes), Ok(*f), "{}", hex(&bytes));
        bytes
    }

    #[test]
    fn car_at_50_kph_round_trips() {
        round_trip(&car_50_kph());
        round_trip(&CamFields {
            low_frequency: None,
            ..car_50_kph()
        });
    }

    #[test]
    fn cyclist_round_trips() {
        round_trip(&cyclist());
    }

    #[test]
    fn encodings_equal_asn1tools() {
        assert_eq!(hex(&encode(&car_50_kph()).unwrap()), CAR_ASN1TOOLS);
        assert_eq!(hex(&encode(&cyclist()).unwrap()), CYCLIST_ASN1TOOLS);
        assert_eq!(decode(&unhex(CAR_ASN1TOOLS)), Ok(car_50_kph()));
        assert_eq!(decode(&unhex(CYCLIST_ASN1TOOLS)), Ok(cyclist()));
    }

    #[test]
    fn encoded_size_is_plausible() {
        let hf_only = encode(&cyclist()).unwrap().len();
        let with_lf = encode(&car_50_kph()).unwrap().len();
        // Header 6, generationDeltaTime 2, basic container ~14, HF container ~15 (+LF 2–3).
        assert!((30..=50).contains(&hf_only), "{hf_only} bytes");
        assert!((30..=50).contains(&with_lf), "{with_lf} bytes");
        assert!(with_lf > hf_only);
    }

    /// Every range at its ends, every enumeration value, every lights bit.
    #[test]
    fn extremes_round_trip() {
        let base = car_50_kph();
        let ends: [fn(&mut CamFields, bool); 21] = [
            |f, hi| f.station_id = if hi { u32::MAX } else { 0 },
            |f, hi| f.generation_delta_time = if hi { u16::MAX } else { 0 },
            |f, hi| f.station_type = if hi { u8::MAX } else { 0 },
            |f, hi| f.latitude = if hi { 900_000_001 } else { -900_000_000 },
            |f, hi| f.longitude = if hi { 1_800_000_001 } else { -1_800_000_000 },
            |f, hi| f.semi_major_confidence = if hi { 4095 } else { 0 },
            |f, hi| f.semi_minor_confidence = if hi { 4095 } else { 0 },
            |f, hi| f.semi_major_orientation = if hi { 3601 } else { 0 },
            |f, hi| f.altitude_value = if hi { 800_001 } else { -100_000 },
            |f, hi| f.heading_value = if hi { 3601 } else { 0 },
            |f, hi| f.heading_confidence = if hi { 127 } else { 1 },
            |f, hi| f.speed_value = if hi { 16383 } else { 0 },
            |f, hi| f.speed_confidence = if hi { 127 } else { 1 },
            |f, hi| f.vehicle_length_value = if hi { 1023 } else { 1 },
            |f, hi| f.vehicle_width = if hi { 62 } else { 1 },
            |f, hi| f.longitudinal_acceleration_value = if hi { 161 } else { -160 },
            |f, hi| f.longitudinal_acceleration_confidence = if hi { 102 } else { 0 },
            |f, hi| f.curvature_value = if hi { 1023 } else { -1023 },
            |f, hi| f.yaw_rate_value = if hi { 32767 } else { -32766 },
            |f, hi| {
                f.low_frequency = Some(LowFrequency {
                    vehicle_role: VehicleRole::Default,
                    exterior_lights: if hi { 0xff } else { 0 },
                })
            },
            |f, hi| f.low_frequency = if hi { f.low_frequency } else { None },
        ];
        let mut all_lo = base;
        let mut all_hi = base;
        for set in ends {
            for hi in [false, true] {
                let mut f = base;
                set(&mut f, hi);
                round_trip(&f);
            }
            set(&mut all_lo, false);
            set(&mut all_hi, true);
        }
        round_trip(&all_lo);
        round_trip(&all_hi);
        for bit in 0..8 {
            let mut f = base;
            f.low_frequency = Some(LowFrequency {
                vehicle_role: VehicleRole::Default,
                exterior_lights: 0x80 >> bit,
            });
            round_trip(&f);
        }
        macro_rules! every {
            ($($ty:ident => $field:ident),+) => {$(
                for &v in $ty::ALL {
                    round_trip(&CamFields { $field: v, ..base });
                }
            )+};
        }
        every!(
            AltitudeConfidence => altitude_confidence,
            DriveDirection => drive_direction,
            VehicleLengthConfidenceIndication => vehicle_length_confidence_indication,
            CurvatureConfidence => curvature_confidence,
            CurvatureCalculationMode => curvature_calculation_mode,
            YawRateConfidence => yaw_rate_confidence
        );
        for &vehicle_role in VehicleRole::ALL {
            round_trip(&CamFields {
                low_frequency: Some(LowFrequency {
                    vehicle_role,
                    exterior_lights: 0x5a,
                }),
                ..base
            });
        }
    }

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

    #[test]
    fn wrong_header_is_refused() {
        for (pv, id) in [(1, 2), (3, 2), (2, 1), (2, 0), (2, 255)] {
            let f = CamFields {
                protocol_version: pv,
                message_id: id,
                ..car_50_kph()
            };
            let not_cam = EncodeError::NotCam {
                protocol_version: pv,
                message_id: id,
            };
            assert_eq!(encode(&f), Err(not_cam));
            // The same bytes with the header changed: protocolVersion and messageID are the
            // first two octets (INTEGER (0..255): one octet each in X.691).
            let mut bytes = encode(&car_50_kph()).unwrap();
            bytes[0] = pv;
            bytes[1] = id;
            assert_eq!(
                decode(&bytes),
                Err(DecodeError::NotCam {
                    protocol_version: pv,
                    message_id: id,
                })
            );
        }
    }

    #[test]
    fn every_truncation_is_an_error() {
        for f in [car_50_kph(), cyclist()] {
            let bytes = encode(&f).unwrap();
            for len in 0..bytes.len() {
                assert!(decode(&bytes[..len]).is_err(), "{len} of {}", bytes.len());
            }
        }
    }

    /// Valid CAMs with what `CamFields` does not hold decode to `Unsupported`, not to a
    /// `CamFields` that silently drops it.
    #[test]
    fn unsupported_content_is_refused() {
        let base = car_50_kph().to_asn();
        fn params(cam: &mut asn::CAM) -> &mut asn::CamParameters {
            &mut cam.cam.cam_parameters
        }
        fn hf(cam: &mut asn::CAM) -> &mut asn::BasicVehicleContainerHighFrequency {
            match &mut cam.cam.cam_parameters.high_frequency_container {
                asn::HighFrequencyContainer::basicVehicleContainerHighFrequency(hf) => hf,
                _ => unreachable!(),
            }
        }
        let mut cases: Vec<(asn::CAM, &str)> = Vec::new();
        let mut c = base.clone();
        params(&mut c).special_vehicle_container =
            Some(asn::SpecialVehicleContainer::rescueContainer(
                asn::RescueContainer::new(cdd::LightBarSirenInUse(Default::default())),
            ));
        cases.push((c, "specialVehicleContainer"));
        let mut c = base.clone();
        params(&mut c).high_frequency_container =
            asn::HighFrequencyContainer::rsuContainerHighFrequency(
                asn::RSUContainerHighFrequency::new(None),
            );
        cases.push((c, "rsuContainerHighFrequency"));
        let mut c = base.clone();
        hf(&mut c).lane_position = Some(cdd::LanePosition(1));
        cases.push((c, "lanePosition"));
        let mut c = base.clone();
        hf(&mut c).performance_class = Some(cdd::PerformanceClass(1));
        cases.push((c, "performanceClass"));
        let mut c = base.clone();
        hf(&mut c).lateral_acceleration = Some(cdd::LateralAcceleration::new(
            cdd::LateralAccelerationValue(0),
            cdd::AccelerationConfidence(1),
        ));
        cases.push((c, "lateralAcceleration"));
        let mut c = base.clone();
        match &mut params(&mut c).low_frequency_container {
            Some(asn::LowFrequencyContainer::basicVehicleContainerLowFrequency(lf)) => {
                lf.path_history.0.push(cdd::PathPoint::new(
                    cdd::DeltaReferencePosition::new(
                        cdd::DeltaLatitude(10),
                        cdd::DeltaLongitude(-10),
                        cdd::DeltaAltitude(0),
                    ),
                    None,
                ))
            }
            _ => unreachable!(),
        }
        cases.push((c, "pathHistory"));
        for (cam, field) in cases {
            let bytes = rasn::uper::encode(&cam).unwrap();
            assert_eq!(decode(&bytes), Err(DecodeError::Unsupported(field)));
        }
    }

    /// Values that fit their UPER bits but not their ASN.1 range are refused, not returned.
    #[test]
    fn beyond_range_on_the_wire_is_refused() {
        let with_heading = |v| {
            encode(&CamFields {
                heading_value: v,
                ..cyclist()
            })
            .unwrap()
        };
        // headingValue 0..3601 is 12 bits; 3601 = 0xe11 has its top bit set, so the first
        // bit that differs from heading 0 is where the field starts.
        let (zero, max) = (with_heading(0), with_heading(3601));
        let start = (0..zero.len() * 8)
            .find(|&i| (zero[i / 8] ^ max[i / 8]) & (0x80 >> (i % 8)) != 0)
            .unwrap();
        let mut bytes = zero;
        for i in start..start + 12 {
            bytes[i / 8] |= 0x80 >> (i % 8);
        }
        // 4095 fits the 12 bits; it is no HeadingValue (rasn refuses it already).
        assert!(matches!(
            decode(&bytes),
            Err(DecodeError::Malformed | DecodeError::OutOfRange("headingValue"))
        ));
    }

    /// A newer sender's extension additions are skipped. Made by asn1tools from
    /// the CAM module with `futureBasic OCTET STRING OPTIONAL` added after BasicContainer's
    /// `...` and `futureThing INTEGER (0..1000) OPTIONAL, futureFlag BOOLEAN OPTIONAL` after
    /// CamParameters': the car with all three, the cyclist with `futureBasic` only (both
    /// `futureBasic = 'hello'`, `futureThing = 777`, `futureFlag = TRUE`).
    #[test]
    fn unknown_extension_additions_are_skipped() {
        let car = concat!(
            "0202000003e9a112d05a4a7ef0ee45de16a12c0c8709b7743e020c0ad0cad8d8de00384122b68902",
            "c08a502bff21fff88110001c0b09000600"
        );
        let cyclist_ext = concat!(
            "0202000007d2ffff102431d657e22550ffc3e8259c1fb7743e020c0ad0cad8d8de00a8c621161301",
            "182a8c53cd65e88900"
        );
        assert_eq!(decode(&unhex(car)), Ok(car_50_kph()));
        assert_eq!(decode(&unhex(cyclist_ext)), Ok(cyclist()));
        // Cut inside the additions: an error, not a shifted CAM.
        let bytes = unhex(cyclist_ext);
        for len in 25..bytes.len() {
            assert!(decode(&bytes[..len]).is_err(), "{len}");
        }
    }

    #[test]
    fn flatten_has_every_field_once() {
        let map = car_50_kph().flatten();
        assert_eq!(map.len(), 30);
        assert_eq!(map["header.protocolVersion"], 2);
        assert_eq!(map["header.messageID"], 2);
        assert_eq!(map["header.stationID"], 1001);
        assert_eq!(map["cam.generationDeltaTime"], 41_234);
        let rp = "cam.camParameters.basicContainer.referencePosition";
        assert_eq!(map[&format!("{rp}.latitude")], 481_234_567);
        assert_eq!(
            map[&format!("{rp}.altitude.altitudeConfidence")],
            "unavailable"
        );
        let hf = "cam.camParameters.highFrequencyContainer.basicVehicleContainerHighFrequency";
        assert_eq!(map[&format!("{hf}.heading.headingValue")], 900);
        assert_eq!(map[&format!("{hf}.driveDirection")], "forward");
        assert_eq!(
            map[&format!("{hf}.yawRate.yawRateConfidence")],
            "degSec-000-10"
        );
        let lf = "cam.camParameters.lowFrequencyContainer.basicVehicleContainerLowFrequency";
        assert_eq!(map[&format!("{lf}.exteriorLights")], "88/8");
        assert_eq!(map[&format!("{lf}.vehicleRole")], "default");
        assert_eq!(map[&format!("{lf}.pathHistory")], Value::Array(Vec::new()));
        assert_eq!(cyclist().flatten().len(), 27);
    }

    #[test]
    fn errors_display() {
        assert_eq!(
            EncodeError::OutOfRange("speedValue").to_string(),
            "speedValue outside its ASN.1 range"
        );
        assert_eq!(
            DecodeError::Unsupported("pathHistory").to_string(),
            "pathHistory present, which we do not support"
        );
    }

    fn enum_of<T: Copy + core::fmt::Debug + 'static>(
        all: &'static [T],
    ) -> impl Strategy<Value = T> {
        proptest::sample::select(all)
    }

    prop_compose! {
        fn in_range()(
            station_id in any::<u32>(),
            generation_delta_time in any::<u16>(),
            station_type in any::<u8>(),
            latitude in -900_000_000..=900_000_001i32,
            longitude in -1_800_000_000..=1_800_000_001i32,
            semi in (0..=4095u16, 0..=4095u16, 0..=3601u16),
            altitude_value in -100_000..=800_001i32,
            altitude_confidence in enum_of(AltitudeConfidence::ALL),
            heading in (0..=3601u16, 1..=127u8),
            speed in (0..=16383u16, 1..=127u8),
            drive_direction in enum_of(DriveDirection::ALL),
            length in (1..=1023u16, enum_of(VehicleLengthConfidenceIndication::ALL)),
            vehicle_width in 1..=62u8,
            acceleration in (-160..=161i16, 0..=102u8),
            curvature in (-1023..=1023i16, enum_of(CurvatureConfidence::ALL),
                enum_of(CurvatureCalculationMode::ALL)),
            yaw_rate in (-32766..=32767i16, enum_of(YawRateConfidence::ALL)),
            low_frequency in proptest::option::of(
                (enum_of(VehicleRole::ALL), any::<u8>())
                    .prop_map(|(vehicle_role, exterior_lights)| LowFrequency {
                        vehicle_role,
                        exterior_lights,
                    }),
            ),
        ) -> CamFields {
            CamFields {
                protocol_version: PROTOCOL_VERSION,
                message_id: MESSAGE_ID_CAM,
                station_id,
                generation_delta_time,
                station_type,
                latitude,
                longitude,
                semi_major_confidence: semi.0,
                semi_minor_confidence: semi.1,
                semi_major_orientation: semi.2,
                altitude_value,
                altitude_confidence,
                heading_value: heading.0,
                heading_confidence: heading.1,
                speed_value: speed.0,
                speed_confidence: speed.1,
                drive_direction,
                vehicle_length_value: length.0,
                vehicle_length_confidence_indication: length.1,
                vehicle_width,
                longitudinal_acceleration_value: acceleration.0,
                longitudinal_acceleration_confidence: acceleration.1,
                curvature_value: curvature.0,
                curvature_confidence: curvature.1,
                curvature_calculation_mode: curvature.2,
                yaw_rate_value: yaw_rate.0,
                yaw_rate_confidence: yaw_rate.1,
                low_frequency,
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(4096))]

        #[test]
        fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..64)) {
            let _ = decode(&bytes);
        }

        /// Random bytes behind a valid header reach past the header check.
        #[test]
        fn random_bytes_after_a_cam_header_never_panic(
            tail in proptest::collection::vec(any::<u8>(), 0..60),
        ) {
            let mut bytes = vec![PROTOCOL_VERSION, MESSAGE_ID_CAM];
            bytes.extend(tail);
            if let Ok(f) = decode(&bytes) {
                prop_assert_eq!(decode(&encode(&f).unwrap()), Ok(f));
            }
        }

        /// One flipped bit of a valid CAM: an error or another valid CAM, never a panic.
        #[test]
        fn flipped_bits_never_panic(f in in_range(), bit in 0usize..400) {
            let mut bytes = encode(&f).unwrap();
            let bit = bit % (bytes.len() * 8);
            bytes[bit / 8] ^= 0x80 >> (bit % 8);
            if let Ok(g) = decode(&bytes) {
                prop_assert_eq!(decode(&encode(&g).unwrap()), Ok(g));
            }
        }

        #[test]
        fn in_range_fields_round_trip(f in in_range()) {
            let bytes = encode(&f).unwrap();
            prop_assert!((30..=50).contains(&bytes.len()));
            prop_assert_eq!(decode(&bytes), Ok(f));
        }
    }
}
