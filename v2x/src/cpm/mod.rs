//! The CPM as it goes on the air: ETSI TS 103 324 v2.1.1 (collective perception), UPER
//! (X.691 unaligned), through the generated CPM 2.1.1 types of the `c-its-parser` crate (data
//! elements of CDD 2.2.1, TS 102 894-2 v2.2.1).
//!
//! [`CpmFields`] holds what a roadside unit sends, as raw ETSI values in the standard's units
//! (the integers exactly as they go on the wire), like [`crate::cam::CamFields`]; [`encode`]
//! and [`decode`] turn it into bytes and back; [`CpmFields::flatten`] names every field the
//! way Python `asn1tools` shows the decoded CPM (its inner containers decoded too), for the
//! SIL's recording and the cross-check in `ci/cpm_asn1tools.py`.
//!
//! Fixed by the structure of our CPMs: the originating station is a roadside unit (the
//! `originatingRsuContainer`, without a map reference); no segmentation, no message rate
//! range, no perception region container; the reference position's altitude confidence is
//! unavailable; each sensor's perception region is one radial shape without a reference
//! point, vertical angles or confidence; a perceived object's position, velocity and
//! acceleration are 2-D cartesian (no z components), its angles only the z angle, its
//! classification at most one class, and `numberOfPerceivedObjects` is the number of objects
//! the CPM carries.
//!
//! The open type: each container of `cpmContainers` is a `WrappedCpmContainer` whose
//! `containerData` is the container UPER-encoded on its own (a complete encoding, padded to
//! whole octets), carried as an X.691 open type: a length determinant in octets, then the
//! octets. rasn 0.28 (c-its-parser's `Any`) encodes and decodes exactly that, and the bytes
//! equal Python `asn1tools`' (`asn1.rs` tests, `ci/cpm_asn1tools.py`); the codec encodes
//! each inner container itself and wraps it.
//!
//! One file per job:
//!
//! - `cpm/mod.rs` (this one): [`CpmFields`] and the types it holds, the errors, and the entry
//!   points [`encode`] and [`decode`] (ranges checked here, the rest delegated);
//! - `cpm/dictionary.rs`: the data dictionary: [`PROTOCOL_VERSION`], [`MESSAGE_ID_CPM`], the
//!   [`container_id`]s, [`sensor_type`], [`vehicle_sub_class`], [`pedestrian`],
//!   [`bicyclist`], every "unavailable" value, [`CpmFields::unavailable`],
//!   [`PerceivedObject::at`] and the ASN.1 range of every field;
//! - `cpm/asn1.rs`: the ASN.1 mapping: [`CpmFields`] to and from the types of `c-its-parser`
//!   (rasn), the inner containers wrapped in and taken out of their open types, UPER;
//! - `cpm/flat.rs`: [`CpmFields::flatten`], the field-by-field form of Python `asn1tools`;
//! - `cpm/uper_ext.rs`: a bit cursor that decodes one rasn value at a time and skips the
//!   extension additions rasn 0.28 leaves in place (in an extensible SEQUENCE that declares
//!   none: `ManagementContainer`, `SensorInformation`, `PerceivedObject`).
//!
//! The tests are with the code they test; the CPMs they share are in `cpm/fixtures.rs`.
//!
//! ```
//! use v2x::cpm::{self, sensor_type, vehicle_sub_class, CartesianPair, Classification};
//! use v2x::cpm::{CpmFields, ObjectClass, PerceivedObject, SensorInformation};
//!
//! // A roadside camera that sees a car 12.5 m east, 3 m south of it, going north at 10 m/s.
//! let mut f = CpmFields {
//!     reference_time: 700_000_000_000,
//!     latitude: 481_234_567,
//!     longitude: 115_678_901,
//!     ..CpmFields::unavailable(901)
//! };
//! f.sensors.push(SensorInformation {
//!     sensor_id: 1,
//!     sensor_type: sensor_type::MONOVIDEO,
//!     range: 500,
//!     opening_start: 3150,
//!     opening_end: 450,
//!     shadowing_applies: true,
//! }).unwrap();
//! f.objects.push(PerceivedObject {
//!     velocity: Some(CartesianPair { x: 0, x_confidence: 20, y: 1000, y_confidence: 20 }),
//!     classification: Some(Classification {
//!         class: ObjectClass::Vehicle(vehicle_sub_class::PASSENGER_CAR),
//!         confidence: 90,
//!     }),
//!     ..PerceivedObject::at(1, 1250, -300)
//! }).unwrap();
//! let bytes = cpm::encode(&f)?;
//! assert_eq!(cpm::decode(&bytes)?, f);
//! assert!(cpm::decode(&bytes[..bytes.len() - 1]).is_err());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use core::fmt;

mod asn1;
mod dictionary;
#[cfg(test)]
mod fixtures;
mod flat;
mod uper_ext;

pub use dictionary::{
    bicyclist, container_id, pedestrian, sensor_type, vehicle_sub_class,
    ACCELERATION_CONFIDENCE_UNAVAILABLE, ACCELERATION_UNAVAILABLE, ALTITUDE_UNAVAILABLE,
    ANGLE_CONFIDENCE_UNAVAILABLE, ANGLE_UNAVAILABLE, CONFIDENCE_LEVEL_UNAVAILABLE,
    COORDINATE_CONFIDENCE_UNAVAILABLE, HEADING_UNAVAILABLE, LATITUDE_UNAVAILABLE,
    LONGITUDE_UNAVAILABLE, MESSAGE_ID_CPM, OBJECT_DIMENSION_CONFIDENCE_UNAVAILABLE,
    OBJECT_DIMENSION_UNAVAILABLE, PROTOCOL_VERSION, SEMI_AXIS_UNAVAILABLE,
    SPEED_CONFIDENCE_UNAVAILABLE, TIMESTAMP_MAX, VELOCITY_UNAVAILABLE,
};

/// Perceived objects one CPM of ours carries at most (the ASN.1 allows 255; a bound of ours,
/// far above the few road users of a crossing). [`decode`] refuses more.
pub const MAX_PERCEIVED_OBJECTS: usize = 16;

/// Sensors one CPM of ours describes at most (the ASN.1 allows 128; a bound of ours).
/// [`decode`] refuses more.
pub const MAX_SENSORS: usize = 4;

/// What a CPM of ours carries: raw ETSI values, each exactly the integer on the wire
/// (ranges and units from TS 102 894-2 v2.2.1, the CDD; the structure from TS 103 324 v2.1.1
/// annex A). [`encode`] refuses anything outside the ASN.1 ranges given on each field;
/// [`decode`] gives only values inside them. The serde form has the field names here; the
/// ASN.1 view is [`CpmFields::flatten`].
#[derive(Clone, Debug, PartialEq, Eq, Hash, serde::Serialize)]
pub struct CpmFields {
    /// `header.protocolVersion`: [`PROTOCOL_VERSION`] (2), the only one accepted.
    pub protocol_version: u8,
    /// `header.messageId`: [`MESSAGE_ID_CPM`] (14), the only one accepted.
    pub message_id: u8,
    /// `header.stationId` (0..4294967295).
    pub station_id: u32,
    /// `payload.managementContainer.referenceTime`: TimestampIts, ms since 2004-01-01 UTC
    /// (0..4398046511103, [`TIMESTAMP_MAX`]), the time the positions refer to.
    pub reference_time: u64,
    /// `managementContainer.referencePosition.latitude`, 1e-7°, north positive,
    /// −900000000..900000001 ([`LATITUDE_UNAVAILABLE`]); the origin of the objects' x and y.
    pub latitude: i32,
    /// `referencePosition.longitude`, 1e-7°, east positive, −1800000000..1800000001
    /// ([`LONGITUDE_UNAVAILABLE`]).
    pub longitude: i32,
    /// `referencePosition.positionConfidenceEllipse.semiMajorConfidence` (the CDD's
    /// `PosConfidenceEllipse`, as in the CAM), cm at 95 %, 0..4095 (4094 out of range,
    /// [`SEMI_AXIS_UNAVAILABLE`]).
    pub semi_major_confidence: u16,
    /// `positionConfidenceEllipse.semiMinorConfidence`, cm, as the semi-major one.
    pub semi_minor_confidence: u16,
    /// `positionConfidenceEllipse.semiMajorOrientation` (HeadingValue), 0.1° from WGS84
    /// north, clockwise, 0..3601 ([`HEADING_UNAVAILABLE`]).
    pub semi_major_orientation: u16,
    /// `referencePosition.altitude.altitudeValue`, 0.01 m, −100000..800001
    /// ([`ALTITUDE_UNAVAILABLE`]); its `altitudeConfidence` is always `unavailable`.
    pub altitude_value: i32,
    /// The sensor information container (container id 3: sensor id, type, detection area),
    /// in the CPMs that carry it (TS 103 324 v2.1.1 §6.1.2.2: at least once per second);
    /// empty: the container is absent.
    pub sensors: heapless::Vec<SensorInformation, MAX_SENSORS>,
    /// The perceived object container's objects (container id 5, its
    /// `numberOfPerceivedObjects` their number); empty: the container is absent.
    pub objects: heapless::Vec<PerceivedObject, MAX_PERCEIVED_OBJECTS>,
}

/// One sensor of the sensor information container.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
pub struct SensorInformation {
    /// `sensorId` (Identifier1B, 0..255), unique within the CPM (TS 103 324 v2.1.1 annex A;
    /// not checked).
    pub sensor_id: u8,
    /// `sensorType` (CDD SensorType, 0..31): see [`sensor_type`].
    pub sensor_type: u8,
    /// The detection area, `perceptionRegionShape` as a `radial` `Shape` around the reference
    /// position: `range`, 0.1 m (StandardLength12b, 0..4095).
    pub range: u16,
    /// `horizontalOpeningAngleStart`, 0.1° (CartesianAngleValue, 0..3601), counter-clockwise
    /// from the x axis (east) of the reference position's frame.
    pub opening_start: u16,
    /// `horizontalOpeningAngleEnd`, 0.1°, as the start (the sector is swept
    /// counter-clockwise from the start to the end).
    pub opening_end: u16,
    /// `shadowingApplies`: objects behind others are not seen.
    pub shadowing_applies: bool,
}

/// One object of the perceived object container (CDD 2.2.1 PerceivedObject).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
pub struct PerceivedObject {
    /// `objectId` (Identifier2B, 0..65535); always present (the CPM's `PerceivedObjects`
    /// require it).
    pub object_id: u16,
    /// `measurementDeltaTime`, ms, the measurement's time minus the reference time
    /// (−2048..2047).
    pub measurement_delta_time: i16,
    /// `position.xCoordinate.value`, 0.01 m east of the reference position
    /// (CartesianCoordinateLarge, −131072..131071).
    pub x: i32,
    /// `position.xCoordinate.confidence`, 0.01 m at 95 % (CoordinateConfidence, 1..4096;
    /// [`COORDINATE_CONFIDENCE_UNAVAILABLE`]).
    pub x_confidence: u16,
    /// `position.yCoordinate.value`, 0.01 m north.
    pub y: i32,
    /// `position.yCoordinate.confidence`.
    pub y_confidence: u16,
    /// `velocity` as `cartesianVelocity` (x east, y north): value 0.01 m/s
    /// (VelocityComponentValue, −16383..16383), confidence 0.01 m/s (SpeedConfidence 1..127).
    pub velocity: Option<CartesianPair>,
    /// `acceleration` as `cartesianAcceleration`: value 0.1 m/s² (−160..161), confidence
    /// 0.1 m/s² (0..102).
    pub acceleration: Option<CartesianPair>,
    /// `angles.zAngle`: value 0.1° (CartesianAngleValue, 0..3601) counter-clockwise from x,
    /// confidence 0.1° (AngleConfidence 1..127).
    pub z_angle: Option<ValueConfidence>,
    /// `objectDimensionX` (length along the object's heading): 0.1 m (1..256), confidence
    /// 0.1 m (1..32).
    pub length: Option<ValueConfidence>,
    /// `objectDimensionY` (width).
    pub width: Option<ValueConfidence>,
    /// `objectAge`, ms (0..2047).
    pub object_age: Option<u16>,
    /// `objectPerceptionQuality` (0..15).
    pub perception_quality: Option<u8>,
    /// `classification`: one class with its confidence (ConfidenceLevel 1..101).
    pub classification: Option<Classification>,
}

/// A 2-D component pair with confidences: velocity (value 0.01 m/s, VelocityComponentValue
/// −16383..16383; confidence SpeedConfidence 1..127) or acceleration (value 0.1 m/s²
/// −160..161; confidence 0..102).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
pub struct CartesianPair {
    /// x (east) value.
    pub x: i32,
    /// x confidence.
    pub x_confidence: u16,
    /// y (north) value.
    pub y: i32,
    /// y confidence.
    pub y_confidence: u16,
}

/// A value and its confidence.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
pub struct ValueConfidence {
    /// The value.
    pub value: u16,
    /// Its confidence.
    pub confidence: u16,
}

/// An object's class (`ObjectClass` CHOICE) with its confidence.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
pub struct Classification {
    /// The class.
    pub class: ObjectClass,
    /// `confidence`, % (ConfidenceLevel, 1..101; 101 unavailable).
    pub confidence: u8,
}

/// The `ObjectClass` choices we send (one `ObjectClassWithConfidence` of
/// `classification`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
pub enum ObjectClass {
    /// `vehicleSubClass` (TrafficParticipantType restricted to unknown, passengerCar..tram
    /// and agricultural: see [`vehicle_sub_class`]).
    Vehicle(u8),
    /// `vruSubClass` `bicyclistAndLightVruVehicle` (VruSubProfileBicyclist, 0..15: see
    /// [`bicyclist`]).
    Bicyclist(u8),
    /// `vruSubClass` `pedestrian` (VruSubProfilePedestrian, 0..15: see [`pedestrian`]).
    Pedestrian(u8),
}

/// Why [`encode`] refused a CPM.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum EncodeError {
    /// A field is outside its ASN.1 range (the header's included: `protocolVersion` must be
    /// 2, `messageId` 14): its ASN.1 identifier or path (`"xVelocity"`,
    /// `"objectDimensionX.value"`).
    OutOfRange(&'static str),
    /// The UPER encoder refused (not expected once the ranges are checked).
    Codec,
}

impl fmt::Display for EncodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::OutOfRange(field) => write!(f, "{field} outside its ASN.1 range"),
            Self::Codec => f.write_str("the UPER encoder refused the CPM"),
        }
    }
}

impl std::error::Error for EncodeError {}

/// Why [`decode`] refused bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum DecodeError {
    /// Not UPER of a CPM 2.1.1: truncated, malformed, a CHOICE or enumeration index beyond the
    /// ones this version knows, a perceived object without its `objectId`, or an inner
    /// container that does not decode.
    Uper,
    /// A valid ITS PDU header or CPM, but one we do not take: its ASN.1 identifier
    /// (`"protocolVersion"` and `"messageId"` for another message or version,
    /// `"originatingVehicleContainer"`, `"perceivedObjects"` for more than
    /// [`MAX_PERCEIVED_OBJECTS`], …).
    Unsupported(&'static str),
    /// A value beyond its ASN.1 range that fits its UPER bits (a `vehicleSubClass` of 1..4,
    /// 12 or 13 fits the 4 bits of 0..14): the field's identifier, as
    /// [`EncodeError::OutOfRange`]. This guard keeps whatever `decode` returns encodable.
    OutOfRange(&'static str),
}

impl fmt::Display for DecodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Uper => f.write_str("not a UPER CPM 2.1.1 (truncated or malformed)"),
            Self::Unsupported(field) => write!(f, "{field}: a CPM we do not support"),
            Self::OutOfRange(field) => write!(f, "{field} outside its ASN.1 range"),
        }
    }
}

impl std::error::Error for DecodeError {}

/// The UPER encoding of `f`: a `CollectivePerceptionMessage` of TS 103 324 v2.1.1 with the
/// containers of [`CpmFields`]: the originating RSU container, then the sensor information
/// container when there are sensors, then the perceived object container when there are
/// objects, each inner container wrapped in its open type.
///
/// # Errors
/// [`EncodeError::OutOfRange`] for a value outside its ASN.1 range, the header's included.
pub fn encode(f: &CpmFields) -> Result<Vec<u8>, EncodeError> {
    if let Some(field) = f.out_of_range() {
        return Err(EncodeError::OutOfRange(field));
    }
    asn1::to_uper(f)
}

/// The fields of a UPER `CollectivePerceptionMessage` (TS 103 324 v2.1.1). Never panics and
/// allocates no more than the input's size bounds: anything else is an error.
///
/// Extension additions that a newer sender may put into the extensible SEQUENCEs we read
/// (`CpmPayload`, `ManagementContainer`, `OriginatingRsuContainer`, `SensorInformation`,
/// `PerceivedObjectContainer`, `PerceivedObject`) are skipped, and so are containers whose
/// `containerId` this version does not define (6..16: the object set `CpmContainers` is
/// extensible), as X.691 and the ASN.1 let a receiver of this version; a CHOICE alternative
/// from an extension is [`DecodeError::Uper`] to it. The containers may come in any order,
/// each at most once. Bytes after the encoding are ignored.
///
/// # Errors
/// [`DecodeError::Unsupported`] for another message or version and for a valid CPM that
/// [`CpmFields`] cannot hold (an originating vehicle, a perception region container, more
/// than [`MAX_SENSORS`] sensors or [`MAX_PERCEIVED_OBJECTS`] objects, an optional member we do
/// not send, …), otherwise [`DecodeError::Uper`] or [`DecodeError::OutOfRange`].
pub fn decode(bytes: &[u8]) -> Result<CpmFields, DecodeError> {
    let f = asn1::from_uper(bytes)?;
    match f.out_of_range() {
        Some(field) => Err(DecodeError::OutOfRange(field)),
        None => Ok(f),
    }
}

#[cfg(test)]
mod tests {
    use super::fixtures::{crossing, hex, lone_rsu, round_trip};
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn crossing_and_lone_rsu_round_trip() {
        round_trip(&crossing());
        round_trip(&lone_rsu());
        let mut sensors_only = crossing();
        sensors_only.objects.clear();
        round_trip(&sensors_only);
        let mut objects_only = crossing();
        objects_only.sensors.clear();
        round_trip(&objects_only);
    }

    #[test]
    fn encoded_size_is_plausible() {
        // Bits: the header 48, CpmPayload's extension bit 1, the management container 168
        // (extension and presence bits 3, referenceTime 42, referencePosition 123), the
        // container list 24 (its extension bit and 3-bit size, the 4-bit containerId, the
        // open type's length octet and its one octet): 241, 31 octets.
        assert_eq!(encode(&lone_rsu()).unwrap().len(), 31);
        let full = encode(&crossing()).unwrap().len();
        assert!((60..=120).contains(&full), "{full} bytes");
    }

    #[test]
    fn wrong_header_is_refused() {
        for (pv, id) in [(1, 14), (3, 14), (2, 2), (2, 0), (2, 255)] {
            let f = CpmFields {
                protocol_version: pv,
                message_id: id,
                ..crossing()
            };
            let field = if pv != PROTOCOL_VERSION {
                "protocolVersion"
            } else {
                "messageId"
            };
            assert_eq!(encode(&f), Err(EncodeError::OutOfRange(field)));
            // The same bytes with the header changed: protocolVersion and messageId are the
            // first two octets (INTEGER (0..255): one octet each in X.691).
            let mut bytes = encode(&crossing()).unwrap();
            bytes[0] = pv;
            bytes[1] = id;
            assert_eq!(decode(&bytes), Err(DecodeError::Unsupported(field)));
        }
    }

    #[test]
    fn every_truncation_is_an_error() {
        for f in [crossing(), lone_rsu()] {
            let bytes = encode(&f).unwrap();
            for len in 0..bytes.len() {
                assert!(decode(&bytes[..len]).is_err(), "{len} of {}", bytes.len());
            }
        }
    }

    #[test]
    fn out_of_range_fields_are_refused() {
        type Set = fn(&mut CpmFields);
        let cases: [(Set, &str); 32] = [
            (|f| f.reference_time = TIMESTAMP_MAX + 1, "referenceTime"),
            (|f| f.latitude = 900_000_002, "latitude"),
            (|f| f.latitude = -900_000_001, "latitude"),
            (|f| f.longitude = 1_800_000_002, "longitude"),
            (|f| f.semi_major_confidence = 4096, "semiMajorConfidence"),
            (|f| f.semi_minor_confidence = 4096, "semiMinorConfidence"),
            (|f| f.semi_major_orientation = 3602, "semiMajorOrientation"),
            (|f| f.altitude_value = -100_001, "altitudeValue"),
            (|f| f.sensors[0].sensor_type = 32, "sensorType"),
            (|f| f.sensors[1].range = 4096, "range"),
            (
                |f| f.sensors[0].opening_start = 3602,
                "horizontalOpeningAngleStart",
            ),
            (
                |f| f.sensors[1].opening_end = 3602,
                "horizontalOpeningAngleEnd",
            ),
            (
                |f| f.objects[0].measurement_delta_time = 2048,
                "measurementDeltaTime",
            ),
            (|f| f.objects[0].x = 131_072, "xCoordinate.value"),
            (|f| f.objects[1].x_confidence = 0, "xCoordinate.confidence"),
            (|f| f.objects[0].y = -131_073, "yCoordinate.value"),
            (
                |f| f.objects[1].y_confidence = 4097,
                "yCoordinate.confidence",
            ),
            (
                |f| f.objects[0].velocity.as_mut().unwrap().x = 16384,
                "xVelocity",
            ),
            (
                |f| f.objects[1].velocity.as_mut().unwrap().y_confidence = 0,
                "yVelocity",
            ),
            (
                |f| f.objects[0].acceleration.as_mut().unwrap().x = -161,
                "xAcceleration",
            ),
            (
                |f| f.objects[0].acceleration.as_mut().unwrap().y_confidence = 103,
                "yAcceleration",
            ),
            (
                |f| f.objects[0].z_angle.as_mut().unwrap().value = 3602,
                "zAngle.value",
            ),
            (
                |f| f.objects[0].z_angle.as_mut().unwrap().confidence = 0,
                "zAngle.confidence",
            ),
            (
                |f| f.objects[0].length.as_mut().unwrap().value = 257,
                "objectDimensionX.value",
            ),
            (
                |f| f.objects[0].length.as_mut().unwrap().confidence = 33,
                "objectDimensionX.confidence",
            ),
            (
                |f| f.objects[0].width.as_mut().unwrap().value = 0,
                "objectDimensionY.value",
            ),
            (|f| f.objects[0].object_age = Some(2048), "objectAge"),
            (
                |f| f.objects[0].perception_quality = Some(16),
                "objectPerceptionQuality",
            ),
            (
                |f| f.objects[0].classification.as_mut().unwrap().class = ObjectClass::Vehicle(3),
                "vehicleSubClass",
            ),
            (
                |f| {
                    f.objects[1].classification.as_mut().unwrap().class = ObjectClass::Bicyclist(16)
                },
                "bicyclistAndLightVruVehicle",
            ),
            (
                |f| {
                    f.objects[1].classification.as_mut().unwrap().class =
                        ObjectClass::Pedestrian(16)
                },
                "pedestrian",
            ),
            (
                |f| f.objects[1].classification.as_mut().unwrap().confidence = 0,
                "classification.confidence",
            ),
        ];
        for (set, field) in cases {
            let mut f = crossing();
            set(&mut f);
            assert_eq!(encode(&f), Err(EncodeError::OutOfRange(field)), "{field}");
        }
    }

    /// Every value `vehicleSubClass` allows round-trips; the others are refused both ways
    /// (on the wire they fit the 4 bits of 0..14, or not even those).
    #[test]
    fn vehicle_sub_classes() {
        let mut allowed = Vec::new();
        for v in 0..=u8::MAX {
            let mut f = crossing();
            f.objects[0].classification.as_mut().unwrap().class = ObjectClass::Vehicle(v);
            if vehicle_sub_class::allowed(v) {
                round_trip(&f);
                allowed.push(v);
            } else {
                assert_eq!(encode(&f), Err(EncodeError::OutOfRange("vehicleSubClass")));
            }
        }
        assert_eq!(allowed, [0, 5, 6, 7, 8, 9, 10, 11, 14]);
    }

    #[test]
    fn errors_display() {
        assert_eq!(
            EncodeError::OutOfRange("xVelocity").to_string(),
            "xVelocity outside its ASN.1 range"
        );
        assert_eq!(
            DecodeError::Unsupported("originatingVehicleContainer").to_string(),
            "originatingVehicleContainer: a CPM we do not support"
        );
        assert_eq!(
            DecodeError::Uper.to_string(),
            "not a UPER CPM 2.1.1 (truncated or malformed)"
        );
    }

    fn pair(
        value: core::ops::RangeInclusive<i32>,
        confidence: core::ops::RangeInclusive<u16>,
    ) -> impl Strategy<Value = CartesianPair> {
        (value.clone(), confidence.clone(), value, confidence).prop_map(
            |(x, x_confidence, y, y_confidence)| CartesianPair {
                x,
                x_confidence,
                y,
                y_confidence,
            },
        )
    }

    fn value_confidence(
        value: core::ops::RangeInclusive<u16>,
        confidence: core::ops::RangeInclusive<u16>,
    ) -> impl Strategy<Value = ValueConfidence> {
        (value, confidence).prop_map(|(value, confidence)| ValueConfidence { value, confidence })
    }

    fn class() -> impl Strategy<Value = ObjectClass> {
        prop_oneof![
            proptest::sample::select(&[0u8, 5, 6, 7, 8, 9, 10, 11, 14][..])
                .prop_map(ObjectClass::Vehicle),
            (0..=15u8).prop_map(ObjectClass::Bicyclist),
            (0..=15u8).prop_map(ObjectClass::Pedestrian),
        ]
    }

    prop_compose! {
        fn sensor()(
            sensor_id in any::<u8>(),
            sensor_type in 0..=31u8,
            range in 0..=4095u16,
            opening_start in 0..=3601u16,
            opening_end in 0..=3601u16,
            shadowing_applies in any::<bool>(),
        ) -> SensorInformation {
            SensorInformation {
                sensor_id,
                sensor_type,
                range,
                opening_start,
                opening_end,
                shadowing_applies,
            }
        }
    }

    prop_compose! {
        fn object()(
            object_id in any::<u16>(),
            measurement_delta_time in -2048..=2047i16,
            position in (-131_072..=131_071i32, 1..=4096u16, -131_072..=131_071i32, 1..=4096u16),
            velocity in proptest::option::of(pair(-16383..=16383, 1..=127)),
            acceleration in proptest::option::of(pair(-160..=161, 0..=102)),
            z_angle in proptest::option::of(value_confidence(0..=3601, 1..=127)),
            length in proptest::option::of(value_confidence(1..=256, 1..=32)),
            width in proptest::option::of(value_confidence(1..=256, 1..=32)),
            object_age in proptest::option::of(0..=2047u16),
            perception_quality in proptest::option::of(0..=15u8),
            classification in proptest::option::of((class(), 1..=101u8)
                .prop_map(|(class, confidence)| Classification { class, confidence })),
        ) -> PerceivedObject {
            PerceivedObject {
                object_id,
                measurement_delta_time,
                x: position.0,
                x_confidence: position.1,
                y: position.2,
                y_confidence: position.3,
                velocity,
                acceleration,
                z_angle,
                length,
                width,
                object_age,
                perception_quality,
                classification,
            }
        }
    }

    prop_compose! {
        fn in_range()(
            station_id in any::<u32>(),
            reference_time in 0..=TIMESTAMP_MAX,
            latitude in -900_000_000..=900_000_001i32,
            longitude in -1_800_000_000..=1_800_000_001i32,
            semi in (0..=4095u16, 0..=4095u16, 0..=3601u16),
            altitude_value in -100_000..=800_001i32,
            sensors in proptest::collection::vec(sensor(), 0..=MAX_SENSORS),
            objects in proptest::collection::vec(object(), 0..=MAX_PERCEIVED_OBJECTS),
        ) -> CpmFields {
            CpmFields {
                reference_time,
                latitude,
                longitude,
                semi_major_confidence: semi.0,
                semi_minor_confidence: semi.1,
                semi_major_orientation: semi.2,
                altitude_value,
                sensors: sensors.into_iter().collect(),
                objects: objects.into_iter().collect(),
                ..CpmFields::unavailable(station_id)
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2048))]

        #[test]
        fn in_range_fields_round_trip(f in in_range()) {
            let bytes = encode(&f).unwrap();
            prop_assert_eq!(decode(&bytes), Ok(f), "{}", hex(&bytes));
        }

        #[test]
        fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..128)) {
            let _ = decode(&bytes);
        }

        /// Random bytes behind a valid header reach past the header check; what is accepted
        /// encodes to a CPM that decodes the same.
        #[test]
        fn random_bytes_after_a_cpm_header_never_panic(
            tail in proptest::collection::vec(any::<u8>(), 0..160),
        ) {
            let mut bytes = vec![PROTOCOL_VERSION, MESSAGE_ID_CPM];
            bytes.extend(tail);
            if let Ok(f) = decode(&bytes) {
                prop_assert_eq!(decode(&encode(&f).unwrap()), Ok(f));
            }
        }

        /// One flipped bit of a valid CPM: an error or another valid CPM, never a panic.
        #[test]
        fn flipped_bits_never_panic(f in in_range(), bit in 0usize..8000) {
            let mut bytes = encode(&f).unwrap();
            let bit = bit % (bytes.len() * 8);
            bytes[bit / 8] ^= 0x80 >> (bit % 8);
            if let Ok(g) = decode(&bytes) {
                prop_assert_eq!(decode(&encode(&g).unwrap()), Ok(g));
            }
        }
    }
}
