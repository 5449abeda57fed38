//! The CAM as it goes on the air: ETSI EN 302 637-2 v1.4.1, UPER (X.691 unaligned), through
//! the generated CAM 1.4.1 types of the `c-its-parser` crate (data elements of the CDD,
//! TS 102 894-2 v1.3.1).
//!
//! [`CamFields`] holds what a station sends, as raw ETSI values in the standard's units (the
//! integers exactly as they go on the wire); [`encode`] and [`decode`] turn it into bytes and
//! back; [`CamFields::flatten`] names every field the way Python `asn1tools` shows the decoded
//! CAM, for the SIL's recording and the cross-check in `ci/cam_asn1tools.py`.
//!
//! One file per job:
//!
//! - `cam/mod.rs` (this one): [`CamFields`] and [`LowFrequency`], the errors, and the entry
//!   points [`encode`] and [`decode`] (header and ranges checked here, the rest delegated);
//! - `cam/dictionary.rs`: the data dictionary: [`PROTOCOL_VERSION`], [`MESSAGE_ID_CAM`], every
//!   "unavailable" value ([`LATITUDE_UNAVAILABLE`], …), [`station_type`], [`exterior_lights`],
//!   the ENUMERATED types ([`DriveDirection`], …), [`CamFields::unavailable`] and the ASN.1
//!   range of every field (the units and ranges are documented on the fields of [`CamFields`]);
//! - `cam/asn1.rs`: the ASN.1 mapping: [`CamFields`] to and from the `CAM` type of
//!   `c-its-parser` (rasn), and that to and from UPER;
//! - `cam/flat.rs`: [`CamFields::flatten`], the field-by-field form of Python `asn1tools` that
//!   `ci/cam_asn1tools.py` and `examples/cam_decode.rs` compare;
//! - `cam/uper_ext.rs`: a workaround: rasn 0.28 does not skip the extension additions of a
//!   SEQUENCE that declares none, so [`decode`] cuts those of `BasicContainer` out first.
//!
//! The tests are with the code they test; the CAMs they share are in `cam/fixtures.rs`.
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

use core::fmt;

mod asn1;
mod dictionary;
#[cfg(test)]
mod fixtures;
mod flat;
mod uper_ext;

pub use dictionary::{
    exterior_lights, station_type, AltitudeConfidence, CurvatureCalculationMode,
    CurvatureConfidence, DriveDirection, VehicleLengthConfidenceIndication, VehicleRole,
    YawRateConfidence, ACCELERATION_CONFIDENCE_UNAVAILABLE, ACCELERATION_UNAVAILABLE,
    ALTITUDE_UNAVAILABLE, CONFIDENCE_UNAVAILABLE, CURVATURE_UNAVAILABLE, HEADING_UNAVAILABLE,
    LATITUDE_UNAVAILABLE, LONGITUDE_UNAVAILABLE, MESSAGE_ID_CAM, PROTOCOL_VERSION,
    SEMI_AXIS_UNAVAILABLE, SPEED_UNAVAILABLE, VEHICLE_LENGTH_UNAVAILABLE,
    VEHICLE_WIDTH_UNAVAILABLE, YAW_RATE_UNAVAILABLE,
};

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
    asn1::to_uper(f)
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
    let (protocol_version, message_id) = asn1::header(bytes)?;
    if protocol_version != PROTOCOL_VERSION || message_id != MESSAGE_ID_CAM {
        return Err(DecodeError::NotCam {
            protocol_version,
            message_id,
        });
    }
    let f = asn1::from_uper(bytes)?;
    match f.out_of_range() {
        Some(field) => Err(DecodeError::OutOfRange(field)),
        None => Ok(f),
    }
}

#[cfg(test)]
mod tests {
    use super::fixtures::{car_50_kph, cyclist, round_trip};
    use super::*;
    use proptest::prelude::*;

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
    fn encoded_size_is_plausible() {
        let hf_only = encode(&cyclist()).unwrap().len();
        let with_lf = encode(&car_50_kph()).unwrap().len();
        // Header 6, generationDeltaTime 2, basic container ~14, HF container ~15 (+LF 2–3).
        assert!((30..=50).contains(&hf_only), "{hf_only} bytes");
        assert!((30..=50).contains(&with_lf), "{with_lf} bytes");
        assert!(with_lf > hf_only);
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

    /// A flipped bit of a field that fills its bits (stationID, generationDeltaTime,
    /// stationType) gives another valid CAM with that field alone changed, so
    /// `flipped_bits_never_panic` does reach its `Ok` case; one of protocolVersion or messageID
    /// gives another message.
    #[test]
    fn a_flipped_bit_of_a_full_width_field_changes_that_field() {
        let f = car_50_kph();
        let bytes = encode(&f).unwrap();
        let flipped = |bit: usize| {
            let mut b = bytes.clone();
            b[bit / 8] ^= 0x80 >> (bit % 8);
            decode(&b)
        };
        // X.691 offsets: the header's 8 + 8 + 32 bits, generationDeltaTime's 16, then three
        // bits (CamParameters' extension and presence bits, BasicContainer's extension bit).
        for i in 0..32 {
            let station_id = f.station_id ^ (0x8000_0000 >> i);
            assert_eq!(flipped(16 + i), Ok(CamFields { station_id, ..f }), "{i}");
        }
        for i in 0..16 {
            let generation_delta_time = f.generation_delta_time ^ (0x8000 >> i);
            let want = CamFields {
                generation_delta_time,
                ..f
            };
            assert_eq!(flipped(48 + i), Ok(want), "{i}");
        }
        for i in 0..8 {
            let station_type = f.station_type ^ (0x80 >> i);
            assert_eq!(flipped(68 + i), Ok(CamFields { station_type, ..f }), "{i}");
            let not_cam = |protocol_version, message_id| {
                Err(DecodeError::NotCam {
                    protocol_version,
                    message_id,
                })
            };
            let bit = 0x80 >> i;
            assert_eq!(flipped(i), not_cam(PROTOCOL_VERSION ^ bit, MESSAGE_ID_CAM));
            assert_eq!(
                flipped(8 + i),
                not_cam(PROTOCOL_VERSION, MESSAGE_ID_CAM ^ bit)
            );
        }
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

        /// Random bytes behind a valid header reach past the header check. Nearly all are
        /// refused (the seven presence bits of the high-frequency container alone must all be
        /// clear), so the round trip of what is accepted rests on `flipped_bits_never_panic`
        /// and the fuzz target.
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
