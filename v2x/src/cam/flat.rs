//! The asn1tools form of a CAM: [`CamFields::flatten`] names every field by its dotted ASN.1
//! path, valued as Python `asn1tools` decodes it. The SIL records its CAMs in this form, and
//! `ci/cam_asn1tools.py` compares it (through `examples/cam_decode.rs`) with asn1tools' own
//! decoding of the same bytes.

use super::CamFields;
use serde_json::{Map, Value};

impl CamFields {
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
}

#[cfg(test)]
mod tests {
    use super::super::fixtures::{car_50_kph, cyclist};
    use super::*;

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
}
