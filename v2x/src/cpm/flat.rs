//! The asn1tools form of a CPM: [`CpmFields::flatten`] names every field by its dotted ASN.1
//! path, valued as Python `asn1tools` decodes it, the inner containers of the open types
//! decoded too. The SIL records its CPMs in this form, and `ci/cpm_asn1tools.py` compares it
//! (through `examples/cpm_decode.rs`) with asn1tools' own decoding of the same bytes.

use super::{
    container_id, CartesianPair, CpmFields, ObjectClass, PerceivedObject, ValueConfidence,
};
use serde_json::{Map, Value};

impl CpmFields {
    /// Every field as a dotted path of ASN.1 identifiers from the root of
    /// `CollectivePerceptionMessage`, with its value as Python `asn1tools` decodes it,
    /// flattened (`ci/cpm_asn1tools.py` does the same to its decoding, and the two must be
    /// equal):
    ///
    /// - a SEQUENCE member adds its identifier (`header.stationId`); a CHOICE adds the
    ///   identifier of its alternative (`…perceptionRegionShape.radial.range`); an element of
    ///   a SEQUENCE OF adds its index (`payload.cpmContainers.0.containerId`);
    /// - an open type (`containerData`) holds the inner container as asn1tools decodes it
    ///   from the octets by the `containerId` (the container type of TS 103 324 annex A);
    /// - INTEGER: a JSON number; BOOLEAN: `true` / `false`; ENUMERATED: a JSON string, the
    ///   ASN.1 identifier (`"unavailable"`);
    /// - an empty SEQUENCE (our originating RSU container) is the JSON object `{}`;
    /// - an absent OPTIONAL has no key.
    ///
    /// The containers are listed as [`encode`](super::encode) puts them: the originating RSU
    /// container, then the sensor information container, then the perceived object container.
    ///
    /// ```
    /// use v2x::cpm::{CpmFields, PerceivedObject};
    ///
    /// let mut f = CpmFields::unavailable(901);
    /// f.objects.push(PerceivedObject::at(3, 100, -200)).unwrap();
    /// let map = f.flatten();
    /// assert_eq!(map["header.messageId"], 14);
    /// assert_eq!(map["payload.cpmContainers.0.containerId"], 2);
    /// assert_eq!(map["payload.cpmContainers.0.containerData"], serde_json::json!({}));
    /// let o = "payload.cpmContainers.1.containerData.perceivedObjects.0";
    /// assert_eq!(map[&format!("{o}.objectId")], 3);
    /// assert_eq!(map[&format!("{o}.position.yCoordinate.value")], -200);
    /// assert!(!map.keys().any(|k| k.contains("velocity")));
    /// ```
    pub fn flatten(&self) -> Map<String, Value> {
        const MC: &str = "payload.managementContainer";
        const RP: &str = "payload.managementContainer.referencePosition";
        let mut m = Map::new();
        let mut put = |path: String, v: Value| {
            m.insert(path, v);
        };
        put(
            "header.protocolVersion".into(),
            self.protocol_version.into(),
        );
        put("header.messageId".into(), self.message_id.into());
        put("header.stationId".into(), self.station_id.into());
        put(format!("{MC}.referenceTime"), self.reference_time.into());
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
            Value::String("unavailable".into()),
        );
        let mut index = 0;
        let mut container = |id: u8, put: &mut dyn FnMut(String, Value)| {
            let c = format!("payload.cpmContainers.{index}");
            index += 1;
            put(format!("{c}.containerId"), id.into());
            format!("{c}.containerData")
        };
        let data = container(container_id::ORIGINATING_RSU, &mut put);
        put(data, Value::Object(Map::new()));
        if !self.sensors.is_empty() {
            let data = container(container_id::SENSOR_INFORMATION, &mut put);
            for (i, s) in self.sensors.iter().enumerate() {
                let p = format!("{data}.{i}");
                put(format!("{p}.sensorId"), s.sensor_id.into());
                put(format!("{p}.sensorType"), s.sensor_type.into());
                let r = format!("{p}.perceptionRegionShape.radial");
                put(format!("{r}.range"), s.range.into());
                put(
                    format!("{r}.horizontalOpeningAngleStart"),
                    s.opening_start.into(),
                );
                put(
                    format!("{r}.horizontalOpeningAngleEnd"),
                    s.opening_end.into(),
                );
                put(format!("{p}.shadowingApplies"), s.shadowing_applies.into());
            }
        }
        if !self.objects.is_empty() {
            let data = container(container_id::PERCEIVED_OBJECTS, &mut put);
            put(
                format!("{data}.numberOfPerceivedObjects"),
                self.objects.len().into(),
            );
            for (i, o) in self.objects.iter().enumerate() {
                o.flatten_into(&format!("{data}.perceivedObjects.{i}"), &mut put);
            }
        }
        m
    }
}

impl PerceivedObject {
    /// The object's members under `p`.
    fn flatten_into(&self, p: &str, put: &mut dyn FnMut(String, Value)) {
        put(format!("{p}.objectId"), self.object_id.into());
        put(
            format!("{p}.measurementDeltaTime"),
            self.measurement_delta_time.into(),
        );
        let pos = format!("{p}.position");
        put(format!("{pos}.xCoordinate.value"), self.x.into());
        put(
            format!("{pos}.xCoordinate.confidence"),
            self.x_confidence.into(),
        );
        put(format!("{pos}.yCoordinate.value"), self.y.into());
        put(
            format!("{pos}.yCoordinate.confidence"),
            self.y_confidence.into(),
        );
        let mut pair = |path: String, axis: &str, v: &CartesianPair| {
            put(format!("{path}.x{axis}.value"), v.x.into());
            put(format!("{path}.x{axis}.confidence"), v.x_confidence.into());
            put(format!("{path}.y{axis}.value"), v.y.into());
            put(format!("{path}.y{axis}.confidence"), v.y_confidence.into());
        };
        if let Some(v) = &self.velocity {
            pair(format!("{p}.velocity.cartesianVelocity"), "Velocity", v);
        }
        if let Some(a) = &self.acceleration {
            pair(
                format!("{p}.acceleration.cartesianAcceleration"),
                "Acceleration",
                a,
            );
        }
        let mut value_confidence = |path: String, v: &ValueConfidence| {
            put(format!("{path}.value"), v.value.into());
            put(format!("{path}.confidence"), v.confidence.into());
        };
        if let Some(z) = &self.z_angle {
            value_confidence(format!("{p}.angles.zAngle"), z);
        }
        if let Some(w) = &self.width {
            value_confidence(format!("{p}.objectDimensionY"), w);
        }
        if let Some(l) = &self.length {
            value_confidence(format!("{p}.objectDimensionX"), l);
        }
        if let Some(age) = self.object_age {
            put(format!("{p}.objectAge"), age.into());
        }
        if let Some(q) = self.perception_quality {
            put(format!("{p}.objectPerceptionQuality"), q.into());
        }
        if let Some(c) = &self.classification {
            let class = format!("{p}.classification.0.objectClass");
            let (alternative, v) = match c.class {
                ObjectClass::Vehicle(v) => ("vehicleSubClass".to_owned(), v),
                ObjectClass::Bicyclist(v) => {
                    ("vruSubClass.bicyclistAndLightVruVehicle".to_owned(), v)
                }
                ObjectClass::Pedestrian(v) => ("vruSubClass.pedestrian".to_owned(), v),
            };
            put(format!("{class}.{alternative}"), v.into());
            put(
                format!("{p}.classification.0.confidence"),
                c.confidence.into(),
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::fixtures::{crossing, lone_rsu};
    use super::*;

    #[test]
    fn flatten_has_every_field_once() {
        let f = crossing();
        let map = f.flatten();
        // Header 3, management 8, the RSU container 2 (its id, its empty data), sensors 1 (the
        // id) + 2 × 6, objects 2 (the id, numberOfPerceivedObjects) + the car's 24 (every
        // member we send) + the cyclist's 12.
        assert_eq!(map.len(), 3 + 8 + 2 + 1 + 12 + 2 + 24 + 12, "{map:#?}");
        assert_eq!(map["header.protocolVersion"], 2);
        assert_eq!(map["header.stationId"], 901);
        let rp = "payload.managementContainer.referencePosition";
        assert_eq!(map[&format!("{rp}.latitude")], f.latitude);
        assert_eq!(
            map[&format!("{rp}.altitude.altitudeConfidence")],
            "unavailable"
        );
        assert_eq!(map["payload.cpmContainers.1.containerId"], 3);
        let s = "payload.cpmContainers.1.containerData.1";
        assert_eq!(map[&format!("{s}.sensorType")], 2);
        assert_eq!(
            map[&format!("{s}.perceptionRegionShape.radial.horizontalOpeningAngleEnd")],
            f.sensors[1].opening_end
        );
        assert_eq!(map[&format!("{s}.shadowingApplies")], false);
        assert_eq!(map["payload.cpmContainers.2.containerId"], 5);
        let objects = "payload.cpmContainers.2.containerData";
        assert_eq!(map[&format!("{objects}.numberOfPerceivedObjects")], 2);
        let o = format!("{objects}.perceivedObjects.0");
        assert_eq!(
            map[&format!("{o}.velocity.cartesianVelocity.yVelocity.value")],
            -1389
        );
        assert_eq!(
            map[&format!("{o}.acceleration.cartesianAcceleration.xAcceleration.confidence")],
            5
        );
        assert_eq!(map[&format!("{o}.objectDimensionX.value")], 45);
        assert_eq!(map[&format!("{o}.objectDimensionY.value")], 18);
        assert_eq!(
            map[&format!("{o}.classification.0.objectClass.vehicleSubClass")],
            5
        );
        let o = format!("{objects}.perceivedObjects.1");
        assert_eq!(
            map[&format!(
                "{o}.classification.0.objectClass.vruSubClass.bicyclistAndLightVruVehicle"
            )],
            1
        );
        let rsu = lone_rsu().flatten();
        assert_eq!(rsu.len(), 3 + 8 + 2);
        assert_eq!(
            rsu["payload.cpmContainers.0.containerData"],
            Value::Object(Map::new())
        );
    }
}
