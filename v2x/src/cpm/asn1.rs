//! The ASN.1 mapping: [`CpmFields`] to and from the generated CPM 2.1.1 types of
//! `c-its-parser` (rasn), the inner containers in and out of the open type
//! `WrappedCpmContainer.containerData`, and UPER, for [`encode`](super::encode) and
//! [`decode`](super::decode).
//!
//! The open type: rasn 0.28 encodes c-its-parser's `Any` as X.691 wants an open type (a
//! length determinant in octets, then the octets) and decodes it so; what goes in is the inner
//! container's own complete UPER encoding, made here with rasn. The result equals what Python
//! `asn1tools` makes of the same CPM (`encodings_equal_asn1tools` below).
//!
//! Decoding goes one piece at a time ([`Cursor`]) so that unknown extension additions are
//! skipped where rasn would not, and so that the lists are bounded before rasn decodes their
//! elements. What a valid CPM may hold but [`CpmFields`] does not (an originating vehicle, a
//! segmentation info, a polar velocity, a second class, …) is [`DecodeError::Unsupported`],
//! never silently dropped.

use super::uper_ext::Cursor;
use super::{
    container_id, CartesianPair, Classification, CpmFields, DecodeError, EncodeError, ObjectClass,
    PerceivedObject, SensorInformation, ValueConfidence, MAX_PERCEIVED_OBJECTS, MAX_SENSORS,
    MESSAGE_ID_CPM, PROTOCOL_VERSION,
};
use c_its_parser::standards::cdd_2_2_1::etsi_its_cdd as cdd;
use c_its_parser::standards::cpm_2_1_1::cpm_originating_station_containers as osc;
use c_its_parser::standards::cpm_2_1_1::cpm_pdu_descriptions as pdu;
use c_its_parser::standards::cpm_2_1_1::cpm_perceived_object_container as poc;
use c_its_parser::standards::cpm_2_1_1::cpm_sensor_information_container as sic;

/// The UPER encoding of `f`, whose ranges the caller has checked.
pub(super) fn to_uper(f: &CpmFields) -> Result<Vec<u8>, EncodeError> {
    rasn::uper::encode(&f.to_asn()?).map_err(|_| EncodeError::Codec)
}

/// The fields of the UPER CPM in `bytes`, their ranges not checked (the caller does).
pub(super) fn from_uper(bytes: &[u8]) -> Result<CpmFields, DecodeError> {
    let mut at = Cursor::new(bytes);
    // The header first, so that another message reads as such rather than as malformed.
    let header: cdd::ItsPduHeader = at.take()?;
    if header.protocol_version.0 != PROTOCOL_VERSION {
        return Err(DecodeError::Unsupported("protocolVersion"));
    }
    if header.message_id.0 != MESSAGE_ID_CPM {
        return Err(DecodeError::Unsupported("messageId"));
    }
    // CpmPayload's extension bit: its additions would follow cpmContainers, the last member
    // of the message, and are not read.
    at.bit()?;
    let management: pdu::ManagementContainer = at.take_extensible()?;
    let containers: pdu::WrappedCpmContainers = at.take()?;
    let mut f = CpmFields::unavailable(header.station_id.0);
    management_from_asn(&management, &mut f)?;
    let mut seen = [false; 17];
    for c in &containers.0 {
        let id = c.container_id.0;
        let seen = seen.get_mut(usize::from(id)).ok_or(DecodeError::Uper)?;
        if *seen {
            return Err(DecodeError::Unsupported("containerId"));
        }
        *seen = true;
        let data = c.container_data.as_bytes();
        match id {
            container_id::ORIGINATING_VEHICLE => {
                return Err(DecodeError::Unsupported("originatingVehicleContainer"))
            }
            container_id::ORIGINATING_RSU => rsu_from_uper(data)?,
            container_id::SENSOR_INFORMATION => f.sensors = sensors_from_uper(data)?,
            container_id::PERCEPTION_REGION => {
                return Err(DecodeError::Unsupported("perceptionRegionContainer"))
            }
            container_id::PERCEIVED_OBJECTS => f.objects = objects_from_uper(data)?,
            // A container of a later version (CpmContainers is extensible): skipped.
            _ => {}
        }
    }
    if seen.get(usize::from(container_id::ORIGINATING_RSU)) != Some(&true) {
        return Err(DecodeError::Unsupported("originatingRsuContainer"));
    }
    Ok(f)
}

/// The reference time and position, or what the management container has that
/// [`CpmFields`] cannot hold.
fn management_from_asn(m: &pdu::ManagementContainer, f: &mut CpmFields) -> Result<(), DecodeError> {
    use DecodeError::Unsupported;
    if m.segmentation_info.is_some() {
        return Err(Unsupported("segmentationInfo"));
    }
    if m.message_rate_range.is_some() {
        return Err(Unsupported("messageRateRange"));
    }
    let rp = &m.reference_position;
    if rp.altitude.altitude_confidence != cdd::AltitudeConfidence::unavailable {
        return Err(Unsupported("altitudeConfidence"));
    }
    let pce = &rp.position_confidence_ellipse;
    f.reference_time = m.reference_time.0;
    f.latitude = rp.latitude.0;
    f.longitude = rp.longitude.0;
    f.semi_major_confidence = pce.semi_major_confidence.0;
    f.semi_minor_confidence = pce.semi_minor_confidence.0;
    f.semi_major_orientation = pce.semi_major_orientation.0;
    f.altitude_value = rp.altitude.altitude_value.0;
    Ok(())
}

/// The originating RSU container's open type: empty, or what we do not hold. Its extension
/// additions, if any, end the open type and are not read.
fn rsu_from_uper(data: &[u8]) -> Result<(), DecodeError> {
    let rsu: osc::OriginatingRsuContainer = Cursor::new(data).take()?;
    match rsu.map_reference {
        None => Ok(()),
        Some(_) => Err(DecodeError::Unsupported("mapReference")),
    }
}

/// The sensors of a sensor information container's open type.
fn sensors_from_uper(
    data: &[u8],
) -> Result<heapless::Vec<SensorInformation, MAX_SENSORS>, DecodeError> {
    let mut at = Cursor::new(data);
    // SEQUENCE SIZE (1..128, ...) OF: the size's extension bit (set: more than 128), then
    // the number less 1 in 7 bits.
    if at.bit()? {
        return Err(DecodeError::Unsupported("sensorInformationContainer"));
    }
    let n = at.read(7)? + 1;
    if n > MAX_SENSORS {
        return Err(DecodeError::Unsupported("sensorInformationContainer"));
    }
    let mut sensors = heapless::Vec::new();
    for _ in 0..n {
        let s = sensor_from_asn(&at.take_extensible()?)?;
        sensors
            .push(s)
            .map_err(|_| DecodeError::Unsupported("sensorInformationContainer"))?;
    }
    Ok(sensors)
}

/// The objects of a perceived object container's open type.
fn objects_from_uper(
    data: &[u8],
) -> Result<heapless::Vec<PerceivedObject, MAX_PERCEIVED_OBJECTS>, DecodeError> {
    use DecodeError::Unsupported;
    let mut at = Cursor::new(data);
    // PerceivedObjectContainer's extension bit (its additions would end the open type), then
    // numberOfPerceivedObjects (CardinalNumber1B, 8 bits), then PerceivedObjects: SEQUENCE
    // SIZE (0..255, ...) OF, the size's extension bit and the number in 8 bits.
    at.bit()?;
    let number_of_perceived_objects = at.read(8)?;
    if at.bit()? {
        return Err(Unsupported("perceivedObjects"));
    }
    let n = at.read(8)?;
    if n == 0 || n > MAX_PERCEIVED_OBJECTS {
        return Err(Unsupported("perceivedObjects"));
    }
    let mut objects = heapless::Vec::new();
    for _ in 0..n {
        // What we do not hold is refused before rasn decodes it (its own extensions could
        // make it fail): the object's extension bit, then its 14 presence bits.
        const OPTIONAL: [Option<&str>; 14] = [
            None, // objectId
            None, // velocity
            None, // acceleration
            None, // angles
            Some("zAngularVelocity"),
            Some("lowerTriangularCorrelationMatrices"),
            Some("objectDimensionZ"),
            None, // objectDimensionY
            None, // objectDimensionX
            None, // objectAge
            None, // objectPerceptionQuality
            Some("sensorIdList"),
            None, // classification
            Some("mapPosition"),
        ];
        for (i, name) in OPTIONAL.iter().enumerate() {
            if let Some(name) = name {
                if at.peek(1 + i)? {
                    return Err(Unsupported(name));
                }
            }
        }
        let o = object_from_asn(&at.take_extensible()?)?;
        objects
            .push(o)
            .map_err(|_| Unsupported("perceivedObjects"))?;
    }
    if number_of_perceived_objects != n {
        return Err(Unsupported("numberOfPerceivedObjects"));
    }
    Ok(objects)
}

/// One sensor, or what it has that [`SensorInformation`] cannot hold.
fn sensor_from_asn(s: &sic::SensorInformation) -> Result<SensorInformation, DecodeError> {
    use DecodeError::Unsupported;
    if s.perception_region_confidence.is_some() {
        return Err(Unsupported("perceptionRegionConfidence"));
    }
    let r = match &s.perception_region_shape {
        Some(cdd::Shape::radial(r)) => r,
        _ => return Err(Unsupported("perceptionRegionShape")),
    };
    if r.shape_reference_point.is_some() {
        return Err(Unsupported("shapeReferencePoint"));
    }
    if r.vertical_opening_angle_start.is_some() || r.vertical_opening_angle_end.is_some() {
        return Err(Unsupported("verticalOpeningAngleStart"));
    }
    Ok(SensorInformation {
        sensor_id: s.sensor_id.0,
        sensor_type: s.sensor_type.0,
        range: r.range.0,
        opening_start: r.horizontal_opening_angle_start.0,
        opening_end: r.horizontal_opening_angle_end.0,
        shadowing_applies: s.shadowing_applies,
    })
}

/// One object, or what it has that [`PerceivedObject`] cannot hold.
fn object_from_asn(o: &cdd::PerceivedObject) -> Result<PerceivedObject, DecodeError> {
    use DecodeError::Unsupported;
    let optional = [
        (o.z_angular_velocity.is_some(), "zAngularVelocity"),
        (
            o.lower_triangular_correlation_matrices.is_some(),
            "lowerTriangularCorrelationMatrices",
        ),
        (o.object_dimension_z.is_some(), "objectDimensionZ"),
        (o.sensor_id_list.is_some(), "sensorIdList"),
        (o.map_position.is_some(), "mapPosition"),
        (o.position.z_coordinate.is_some(), "zCoordinate"),
    ];
    if let Some(&(_, name)) = optional.iter().find(|(present, _)| *present) {
        return Err(Unsupported(name));
    }
    // `PerceivedObjects` of the CPM: `objectId PRESENT`.
    let object_id = o.object_id.as_ref().ok_or(DecodeError::Uper)?.0;
    let velocity = match &o.velocity {
        None => None,
        Some(cdd::Velocity3dWithConfidence::cartesianVelocity(v)) => {
            if v.z_velocity.is_some() {
                return Err(Unsupported("zVelocity"));
            }
            Some(CartesianPair {
                x: v.x_velocity.value.0.into(),
                x_confidence: v.x_velocity.confidence.0.into(),
                y: v.y_velocity.value.0.into(),
                y_confidence: v.y_velocity.confidence.0.into(),
            })
        }
        Some(cdd::Velocity3dWithConfidence::polarVelocity(_)) => {
            return Err(Unsupported("polarVelocity"))
        }
    };
    let acceleration = match &o.acceleration {
        None => None,
        Some(cdd::Acceleration3dWithConfidence::cartesianAcceleration(a)) => {
            if a.z_acceleration.is_some() {
                return Err(Unsupported("zAcceleration"));
            }
            Some(CartesianPair {
                x: a.x_acceleration.value.0.into(),
                x_confidence: a.x_acceleration.confidence.0.into(),
                y: a.y_acceleration.value.0.into(),
                y_confidence: a.y_acceleration.confidence.0.into(),
            })
        }
        Some(cdd::Acceleration3dWithConfidence::polarAcceleration(_)) => {
            return Err(Unsupported("polarAcceleration"))
        }
    };
    let z_angle = match &o.angles {
        None => None,
        Some(a) if a.y_angle.is_some() => return Err(Unsupported("yAngle")),
        Some(a) if a.x_angle.is_some() => return Err(Unsupported("xAngle")),
        Some(a) => Some(ValueConfidence {
            value: a.z_angle.value.0,
            confidence: a.z_angle.confidence.0.into(),
        }),
    };
    let dimension = |d: &Option<cdd::ObjectDimension>| {
        d.as_ref().map(|d| ValueConfidence {
            value: d.value.0,
            confidence: d.confidence.0.into(),
        })
    };
    let object_age = match &o.object_age {
        None => None,
        Some(age) => Some(u16::try_from(age.0).map_err(|_| DecodeError::OutOfRange("objectAge"))?),
    };
    let classification = match &o.classification {
        None => None,
        Some(c) => match c.0.as_slice() {
            [one] => Some(Classification {
                class: class_from_asn(&one.object_class)?,
                confidence: one.confidence.0,
            }),
            _ => return Err(Unsupported("classification")),
        },
    };
    Ok(PerceivedObject {
        object_id,
        measurement_delta_time: o.measurement_delta_time.0,
        x: o.position.x_coordinate.value.0,
        x_confidence: o.position.x_coordinate.confidence.0,
        y: o.position.y_coordinate.value.0,
        y_confidence: o.position.y_coordinate.confidence.0,
        velocity,
        acceleration,
        z_angle,
        length: dimension(&o.object_dimension_x),
        width: dimension(&o.object_dimension_y),
        object_age,
        perception_quality: o.object_perception_quality.as_ref().map(|q| q.0),
        classification,
    })
}

/// The class, or the alternative we do not send.
fn class_from_asn(c: &cdd::ObjectClass) -> Result<ObjectClass, DecodeError> {
    use cdd::VruProfileAndSubprofile as Vru;
    use DecodeError::Unsupported;
    match c {
        cdd::ObjectClass::vehicleSubClass(t) => Ok(ObjectClass::Vehicle(t.0)),
        cdd::ObjectClass::vruSubClass(Vru::pedestrian(p)) => Ok(ObjectClass::Pedestrian(p.0)),
        cdd::ObjectClass::vruSubClass(Vru::bicyclistAndLightVruVehicle(b)) => {
            Ok(ObjectClass::Bicyclist(b.0))
        }
        cdd::ObjectClass::vruSubClass(Vru::motorcyclist(_)) => Err(Unsupported("motorcyclist")),
        cdd::ObjectClass::vruSubClass(Vru::animal(_)) => Err(Unsupported("animal")),
        cdd::ObjectClass::vruSubClass(_) => Err(Unsupported("vruSubClass")),
        cdd::ObjectClass::groupSubClass(_) => Err(Unsupported("groupSubClass")),
        cdd::ObjectClass::otherSubClass(_) => Err(Unsupported("otherSubClass")),
        _ => Err(Unsupported("objectClass")),
    }
}

/// `v` in the narrower integer of a c-its-parser type; the caller checked the range, so this
/// fails only if a range check is missing.
fn narrow<T: TryFrom<U>, U>(v: U, field: &'static str) -> Result<T, EncodeError> {
    T::try_from(v).map_err(|_| EncodeError::OutOfRange(field))
}

/// An inner container's own UPER encoding in the open type of a `WrappedCpmContainer`.
fn wrap<T: rasn::Encode>(id: u8, container: &T) -> Result<pdu::WrappedCpmContainer, EncodeError> {
    let data = rasn::uper::encode(container).map_err(|_| EncodeError::Codec)?;
    Ok(pdu::WrappedCpmContainer::new(
        pdu::CpmContainerId(id),
        rasn::types::Any::new(data),
    ))
}

impl CpmFields {
    /// The c-its-parser CPM of these fields (in range: checked by the caller), each inner
    /// container encoded into its open type.
    fn to_asn(&self) -> Result<pdu::CollectivePerceptionMessage, EncodeError> {
        let mut containers = vec![wrap(
            container_id::ORIGINATING_RSU,
            &osc::OriginatingRsuContainer::new(None),
        )?];
        if !self.sensors.is_empty() {
            let sensors = self
                .sensors
                .iter()
                .copied()
                .map(SensorInformation::to_asn)
                .collect();
            containers.push(wrap(
                container_id::SENSOR_INFORMATION,
                &sic::SensorInformationContainer(sensors),
            )?);
        }
        if !self.objects.is_empty() {
            let objects = self
                .objects
                .iter()
                .copied()
                .map(PerceivedObject::to_asn)
                .collect::<Result<_, _>>()?;
            let number = narrow(self.objects.len(), "numberOfPerceivedObjects")?;
            containers.push(wrap(
                container_id::PERCEIVED_OBJECTS,
                &poc::PerceivedObjectContainer::new(
                    cdd::CardinalNumber1B(number),
                    poc::PerceivedObjects(objects),
                ),
            )?);
        }
        let management = pdu::ManagementContainer::new(
            cdd::TimestampIts(self.reference_time),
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
                    cdd::AltitudeConfidence::unavailable,
                ),
            ),
            None,
            None,
        );
        Ok(pdu::CollectivePerceptionMessage::new(
            cdd::ItsPduHeader::new(
                cdd::OrdinalNumber1B(self.protocol_version),
                cdd::MessageId(self.message_id),
                cdd::StationId(self.station_id),
            ),
            pdu::CpmPayload::new(
                management,
                pdu::ConstraintWrappedCpmContainers(pdu::WrappedCpmContainers(containers)),
            ),
        ))
    }
}

impl SensorInformation {
    fn to_asn(self) -> sic::SensorInformation {
        sic::SensorInformation::new(
            cdd::Identifier1B(self.sensor_id),
            cdd::SensorType(self.sensor_type),
            Some(cdd::Shape::radial(cdd::RadialShape::new(
                None,
                cdd::StandardLength12b(self.range),
                cdd::CartesianAngleValue(self.opening_start),
                cdd::CartesianAngleValue(self.opening_end),
                None,
                None,
            ))),
            None,
            self.shadowing_applies,
        )
    }
}

impl CartesianPair {
    fn to_velocity(self) -> Result<cdd::Velocity3dWithConfidence, EncodeError> {
        let component = |value: i32, confidence: u16| -> Result<_, EncodeError> {
            Ok(cdd::VelocityComponent::new(
                cdd::VelocityComponentValue(narrow(value, "xVelocity")?),
                cdd::SpeedConfidence(narrow(confidence, "xVelocity")?),
            ))
        };
        Ok(cdd::Velocity3dWithConfidence::cartesianVelocity(
            cdd::VelocityCartesian::new(
                component(self.x, self.x_confidence)?,
                component(self.y, self.y_confidence)?,
                None,
            ),
        ))
    }

    fn to_acceleration(self) -> Result<cdd::Acceleration3dWithConfidence, EncodeError> {
        let component = |value: i32, confidence: u16| -> Result<_, EncodeError> {
            Ok(cdd::AccelerationComponent::new(
                cdd::AccelerationValue(narrow(value, "xAcceleration")?),
                cdd::AccelerationConfidence(narrow(confidence, "xAcceleration")?),
            ))
        };
        Ok(cdd::Acceleration3dWithConfidence::cartesianAcceleration(
            cdd::AccelerationCartesian::new(
                component(self.x, self.x_confidence)?,
                component(self.y, self.y_confidence)?,
                None,
            ),
        ))
    }
}

impl ValueConfidence {
    fn to_dimension(self) -> Result<cdd::ObjectDimension, EncodeError> {
        Ok(cdd::ObjectDimension::new(
            cdd::ObjectDimensionValue(self.value),
            cdd::ObjectDimensionConfidence(narrow(self.confidence, "objectDimension")?),
        ))
    }
}

impl ObjectClass {
    fn to_asn(self) -> cdd::ObjectClass {
        use cdd::VruProfileAndSubprofile as Vru;
        match self {
            Self::Vehicle(v) => cdd::ObjectClass::vehicleSubClass(cdd::TrafficParticipantType(v)),
            Self::Bicyclist(v) => cdd::ObjectClass::vruSubClass(Vru::bicyclistAndLightVruVehicle(
                cdd::VruSubProfileBicyclist(v),
            )),
            Self::Pedestrian(v) => {
                cdd::ObjectClass::vruSubClass(Vru::pedestrian(cdd::VruSubProfilePedestrian(v)))
            }
        }
    }
}

impl PerceivedObject {
    fn to_asn(self) -> Result<cdd::PerceivedObject, EncodeError> {
        let coordinate = |value: i32, confidence: u16| {
            cdd::CartesianCoordinateWithConfidence::new(
                cdd::CartesianCoordinateLarge(value),
                cdd::CoordinateConfidence(confidence),
            )
        };
        let angles = match self.z_angle {
            None => None,
            Some(z) => Some(cdd::EulerAnglesWithConfidence::new(
                cdd::CartesianAngle::new(
                    cdd::CartesianAngleValue(z.value),
                    cdd::AngleConfidence(narrow(z.confidence, "zAngle.confidence")?),
                ),
                None,
                None,
            )),
        };
        let classification = self.classification.map(|c| {
            cdd::ObjectClassDescription(vec![cdd::ObjectClassWithConfidence::new(
                c.class.to_asn(),
                cdd::ConfidenceLevel(c.confidence),
            )])
        });
        Ok(cdd::PerceivedObject::new(
            Some(cdd::Identifier2B(self.object_id)),
            cdd::DeltaTimeMilliSecondSigned(self.measurement_delta_time),
            cdd::CartesianPosition3dWithConfidence::new(
                coordinate(self.x, self.x_confidence),
                coordinate(self.y, self.y_confidence),
                None,
            ),
            self.velocity.map(CartesianPair::to_velocity).transpose()?,
            self.acceleration
                .map(CartesianPair::to_acceleration)
                .transpose()?,
            angles,
            None,
            None,
            None,
            self.width.map(ValueConfidence::to_dimension).transpose()?,
            self.length.map(ValueConfidence::to_dimension).transpose()?,
            self.object_age
                .map(|a| Ok(cdd::DeltaTimeMilliSecondSigned(narrow(a, "objectAge")?)))
                .transpose()?,
            self.perception_quality.map(cdd::ObjectPerceptionQuality),
            None,
            classification,
            None,
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::super::fixtures::{crossing, hex, lone_rsu, round_trip, unhex};
    use super::super::{decode, encode};
    use super::*;

    /// Python `asn1tools` (UPER, the crate's two .asn modules, each inner container encoded
    /// into its open type) encodings of `crossing()` and `lone_rsu()`: the Rust encoder must
    /// give the same bytes.
    const CROSSING_ASN1TOOLS: &str = concat!(
        "020e000003850268b18901ee929fbc3b917785a80a0078e1128e0790808010800a011a03208cac4ea071",
        "20fff000e1021c80804f1e80031e20ff51018c139c09f3fff3aea493ca00a94105461d110960aee600b6",
        "58017fffc001f8f8fff7f973ffe84564dfff93048e4000"
    );
    const LONE_RSU_ASN1TOOLS: &str =
        "020e000003850268b18901ee929fbc3b917785a80a0078e1128e0780808000";

    #[test]
    fn encodings_equal_asn1tools() {
        assert_eq!(hex(&encode(&crossing()).unwrap()), CROSSING_ASN1TOOLS);
        assert_eq!(hex(&encode(&lone_rsu()).unwrap()), LONE_RSU_ASN1TOOLS);
        assert_eq!(decode(&unhex(CROSSING_ASN1TOOLS)), Ok(crossing()));
        assert_eq!(decode(&unhex(LONE_RSU_ASN1TOOLS)), Ok(lone_rsu()));
    }

    /// The open type as X.691 has it: the RSU container (2 bits: its extension bit and the
    /// presence bit of mapReference, padded to one octet 00) goes as a length octet 01 and
    /// that octet, after the 4-bit containerId (2 − 1 = 0001).
    #[test]
    fn the_open_type_is_a_length_and_the_inner_octets() {
        let cpm = lone_rsu().to_asn().unwrap();
        let wrapped = &cpm.payload.cpm_containers.0 .0;
        assert_eq!(wrapped.len(), 1);
        assert_eq!(wrapped[0].container_data.as_bytes(), [0x00]);
        // The list from bit 217 on (after the header, CpmPayload's extension bit and the
        // management container): its size's extension bit 0, size − 1 000, containerId − 1
        // 0001, the open type's length 00000001 and its octet 00000000; then padding.
        let bytes = unhex(LONE_RSU_ASN1TOOLS);
        let tail: Vec<bool> = (217..241)
            .map(|i| bytes[i / 8] & (0x80 >> (i % 8)) != 0)
            .collect();
        let want = "000000010000000100000000";
        let got: String = tail.iter().map(|&b| if b { '1' } else { '0' }).collect();
        assert_eq!(got, want);
    }

    /// Every range at its ends round-trips.
    #[test]
    fn extremes_round_trip() {
        let base = crossing();
        let ends: [fn(&mut CpmFields, bool); 16] = [
            |f, hi| f.station_id = if hi { u32::MAX } else { 0 },
            |f, hi| f.reference_time = if hi { super::super::TIMESTAMP_MAX } else { 0 },
            |f, hi| f.latitude = if hi { 900_000_001 } else { -900_000_000 },
            |f, hi| f.longitude = if hi { 1_800_000_001 } else { -1_800_000_000 },
            |f, hi| f.semi_major_confidence = if hi { 4095 } else { 0 },
            |f, hi| f.semi_major_orientation = if hi { 3601 } else { 0 },
            |f, hi| f.altitude_value = if hi { 800_001 } else { -100_000 },
            |f, hi| f.sensors[0].sensor_type = if hi { 31 } else { 0 },
            |f, hi| f.sensors[0].range = if hi { 4095 } else { 0 },
            |f, hi| f.sensors[0].opening_start = if hi { 3601 } else { 0 },
            |f, hi| f.objects[0].measurement_delta_time = if hi { 2047 } else { -2048 },
            |f, hi| f.objects[0].x = if hi { 131_071 } else { -131_072 },
            |f, hi| f.objects[0].y_confidence = if hi { 4096 } else { 1 },
            |f, hi| {
                let v = f.objects[0].velocity.as_mut().unwrap();
                (v.x, v.y_confidence) = if hi { (16383, 127) } else { (-16383, 1) };
            },
            |f, hi| {
                let a = f.objects[0].acceleration.as_mut().unwrap();
                (a.y, a.x_confidence) = if hi { (161, 102) } else { (-160, 0) };
            },
            |f, hi| {
                let o = &mut f.objects[0];
                o.object_age = Some(if hi { 2047 } else { 0 });
                o.perception_quality = Some(if hi { 15 } else { 0 });
                o.length = Some(ValueConfidence {
                    value: if hi { 256 } else { 1 },
                    confidence: if hi { 32 } else { 1 },
                });
            },
        ];
        let (mut all_lo, mut all_hi) = (base.clone(), base.clone());
        for set in ends {
            for hi in [false, true] {
                let mut f = base.clone();
                set(&mut f, hi);
                round_trip(&f);
            }
            set(&mut all_lo, false);
            set(&mut all_hi, true);
        }
        round_trip(&all_lo);
        round_trip(&all_hi);
        // The most of everything.
        let mut full = base.clone();
        while full.sensors.push(base.sensors[1]).is_ok() {}
        while full.objects.push(base.objects[0]).is_ok() {}
        let bytes = round_trip(&full);
        assert!(bytes.len() > 16 * 20, "{} bytes", bytes.len());
    }

    /// The CPM of `crossing()` with its container list replaced, encoded by rasn.
    fn with_containers(containers: Vec<pdu::WrappedCpmContainer>) -> Vec<u8> {
        let mut cpm = crossing().to_asn().unwrap();
        cpm.payload.cpm_containers =
            pdu::ConstraintWrappedCpmContainers(pdu::WrappedCpmContainers(containers));
        rasn::uper::encode(&cpm).unwrap()
    }

    fn containers() -> Vec<pdu::WrappedCpmContainer> {
        crossing().to_asn().unwrap().payload.cpm_containers.0 .0
    }

    fn objects_container(objects: Vec<cdd::PerceivedObject>) -> pdu::WrappedCpmContainer {
        let n = cdd::CardinalNumber1B(objects.len() as u8);
        wrap(
            container_id::PERCEIVED_OBJECTS,
            &poc::PerceivedObjectContainer::new(n, poc::PerceivedObjects(objects)),
        )
        .unwrap()
    }

    fn car() -> cdd::PerceivedObject {
        crossing().objects[0].to_asn().unwrap()
    }

    /// Valid CPMs with what `CpmFields` does not hold decode to `Unsupported`, not to a
    /// `CpmFields` that silently drops it (ci/cpm_asn1tools.py makes these and more with
    /// asn1tools).
    #[test]
    fn unsupported_content_is_refused() {
        let mut cases: Vec<(Vec<u8>, DecodeError)> = Vec::new();
        let unsupported = DecodeError::Unsupported;
        let mut c = containers();
        c[0] = wrap(
            container_id::ORIGINATING_VEHICLE,
            &osc::OriginatingVehicleContainer::new(
                cdd::Wgs84Angle::new(cdd::Wgs84AngleValue(900), cdd::Wgs84AngleConfidence(10)),
                None,
                None,
                None,
            ),
        )
        .unwrap();
        cases.push((
            with_containers(c),
            unsupported("originatingVehicleContainer"),
        ));
        cases.push((
            with_containers(containers()[1..].to_vec()),
            unsupported("originatingRsuContainer"),
        ));
        let mut c = containers();
        c.push(c[1].clone());
        cases.push((with_containers(c), unsupported("containerId")));
        let mut c = containers();
        c[0] = wrap(
            container_id::ORIGINATING_RSU,
            &osc::OriginatingRsuContainer::new(Some(cdd::MapReference::intersection(
                cdd::IntersectionReferenceId::new(None, cdd::Identifier2B(7)),
            ))),
        )
        .unwrap();
        cases.push((with_containers(c), unsupported("mapReference")));
        // Objects.
        let mut o = car();
        o.object_id = None;
        cases.push((
            with_containers(vec![containers()[0].clone(), objects_container(vec![o])]),
            DecodeError::Uper,
        ));
        let mut o = car();
        o.object_dimension_z = Some(cdd::ObjectDimension::new(
            cdd::ObjectDimensionValue(15),
            cdd::ObjectDimensionConfidence(1),
        ));
        cases.push((
            with_containers(vec![containers()[0].clone(), objects_container(vec![o])]),
            unsupported("objectDimensionZ"),
        ));
        let mut o = car();
        o.position.z_coordinate = Some(cdd::CartesianCoordinateWithConfidence::new(
            cdd::CartesianCoordinateLarge(0),
            cdd::CoordinateConfidence(1),
        ));
        cases.push((
            with_containers(vec![containers()[0].clone(), objects_container(vec![o])]),
            unsupported("zCoordinate"),
        ));
        let mut o = car();
        if let Some(c) = &mut o.classification {
            c.0.push(c.0[0].clone());
        }
        cases.push((
            with_containers(vec![containers()[0].clone(), objects_container(vec![o])]),
            unsupported("classification"),
        ));
        let mut o = car();
        o.classification = Some(cdd::ObjectClassDescription(vec![
            cdd::ObjectClassWithConfidence::new(
                cdd::ObjectClass::vehicleSubClass(cdd::TrafficParticipantType(12)),
                cdd::ConfidenceLevel(50),
            ),
        ]));
        cases.push((
            with_containers(vec![containers()[0].clone(), objects_container(vec![o])]),
            DecodeError::OutOfRange("vehicleSubClass"),
        ));
        cases.push((
            with_containers(vec![
                containers()[0].clone(),
                objects_container(vec![car(); MAX_PERCEIVED_OBJECTS + 1]),
            ]),
            unsupported("perceivedObjects"),
        ));
        cases.push((
            with_containers(vec![containers()[0].clone(), objects_container(vec![])]),
            unsupported("perceivedObjects"),
        ));
        let mismatch = wrap(
            container_id::PERCEIVED_OBJECTS,
            &poc::PerceivedObjectContainer::new(
                cdd::CardinalNumber1B(2),
                poc::PerceivedObjects(vec![car()]),
            ),
        )
        .unwrap();
        cases.push((
            with_containers(vec![containers()[0].clone(), mismatch]),
            unsupported("numberOfPerceivedObjects"),
        ));
        // Sensors.
        let sensor = crossing().sensors[0].to_asn();
        let sensors = |s: Vec<sic::SensorInformation>| {
            wrap(
                container_id::SENSOR_INFORMATION,
                &sic::SensorInformationContainer(s),
            )
            .unwrap()
        };
        cases.push((
            with_containers(vec![
                containers()[0].clone(),
                sensors(vec![sensor.clone(); MAX_SENSORS + 1]),
            ]),
            unsupported("sensorInformationContainer"),
        ));
        let mut s = sensor.clone();
        s.perception_region_confidence = Some(cdd::ConfidenceLevel(90));
        cases.push((
            with_containers(vec![containers()[0].clone(), sensors(vec![s])]),
            unsupported("perceptionRegionConfidence"),
        ));
        let mut s = sensor.clone();
        s.perception_region_shape = None;
        cases.push((
            with_containers(vec![containers()[0].clone(), sensors(vec![s])]),
            unsupported("perceptionRegionShape"),
        ));
        for (bytes, want) in cases {
            assert_eq!(decode(&bytes), Err(want), "{}", hex(&bytes));
        }
    }

    /// A container of a later version (an id this one does not define) is skipped, wherever
    /// it stands.
    #[test]
    fn unknown_containers_are_skipped() {
        for at in 0..=3 {
            let mut c = containers();
            c.insert(
                at,
                pdu::WrappedCpmContainer::new(
                    pdu::CpmContainerId(9),
                    rasn::types::Any::new(vec![0xde, 0xad]),
                ),
            );
            assert_eq!(decode(&with_containers(c)), Ok(crossing()), "at {at}");
        }
        // The known ones in another order: the same CPM.
        let mut c = containers();
        c.reverse();
        assert_eq!(decode(&with_containers(c)), Ok(crossing()));
    }
}
