//! The ASN.1 mapping: [`CamFields`] to and from the generated CAM 1.4.1 types of
//! `c-its-parser` (rasn), and those to and from UPER, for [`encode`](super::encode) and
//! [`decode`](super::decode). What a valid `CAM` may hold but [`CamFields`] does not (a special
//! vehicle container, the RSU high-frequency container, an optional high-frequency member, a
//! path history) is [`DecodeError::Unsupported`], never silently dropped.

use super::{
    uper_ext, AltitudeConfidence, CamFields, CurvatureCalculationMode, CurvatureConfidence,
    DecodeError, DriveDirection, EncodeError, LowFrequency, VehicleLengthConfidenceIndication,
    VehicleRole, YawRateConfidence,
};
use c_its_parser::standards::cam_1_4_1::cam_pdu_descriptions as asn;
use c_its_parser::standards::cdd_1_3_1_1::its_container as cdd;

/// The UPER encoding of `f`, whose header and ranges the caller has checked.
pub(super) fn to_uper(f: &CamFields) -> Result<Vec<u8>, EncodeError> {
    rasn::uper::encode(&f.to_asn()).map_err(|_| EncodeError::Codec)
}

/// `protocolVersion` and `messageID` of the ITS PDU header that `bytes` begin with.
pub(super) fn header(bytes: &[u8]) -> Result<(u8, u8), DecodeError> {
    let header: cdd::ItsPduHeader =
        rasn::uper::decode(bytes).map_err(|_| DecodeError::Malformed)?;
    Ok((header.protocol_version, header.message_id))
}

/// The fields of the UPER `CAM` in `bytes`, their ranges not checked (the caller does).
pub(super) fn from_uper(bytes: &[u8]) -> Result<CamFields, DecodeError> {
    CamFields::from_asn(&uper_ext::decode_cam(bytes)?)
}

impl CamFields {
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

#[cfg(test)]
mod tests {
    use super::super::fixtures::{car_50_kph, cyclist, hex, round_trip, unhex};
    use super::super::{decode, encode};
    use super::*;

    /// Python `asn1tools` (UPER, the crate's two .asn modules) encodings of `car_50_kph()` and
    /// `cyclist()`: the Rust encoder must give the same bytes.
    const CAR_ASN1TOOLS: &str =
        "0202000003e9a112405a4a7ef0ee45de16a12c0c8709b7743e00384122b68902c08a502bff21fff8811000";
    const CYCLIST_ASN1TOOLS: &str =
        "0202000007d2ffff002431d657e22550ffc3e8259c1fb7743e00a8c621161301182a8c53cd65e88900";

    #[test]
    fn encodings_equal_asn1tools() {
        assert_eq!(hex(&encode(&car_50_kph()).unwrap()), CAR_ASN1TOOLS);
        assert_eq!(hex(&encode(&cyclist()).unwrap()), CYCLIST_ASN1TOOLS);
        assert_eq!(decode(&unhex(CAR_ASN1TOOLS)), Ok(car_50_kph()));
        assert_eq!(decode(&unhex(CYCLIST_ASN1TOOLS)), Ok(cyclist()));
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
}
