//! The data dictionary of our CPMs (TS 103 324 v2.1.1 and its CDD, TS 102 894-2 v2.2.1): the
//! header values, the container ids, the `SensorType`, `TrafficParticipantType` and VRU
//! sub-profile values, every "unavailable" value, the starting points
//! [`CpmFields::unavailable`] and [`PerceivedObject::at`], and the ASN.1 range of every field,
//! which [`encode`](super::encode) and [`decode`](super::decode) check. The unit and range of
//! each field are documented on [`CpmFields`] and the types it holds. The public items are
//! re-exported by [`crate::cpm`].

use super::{CartesianPair, Classification, CpmFields, ObjectClass, PerceivedObject};

/// `ItsPduHeader.protocolVersion` of a CPM 2.1.1 (TS 103 324 v2.1.1 annex A: the header is
/// constrained to `protocolVersion (2)`).
pub const PROTOCOL_VERSION: u8 = 2;
/// `ItsPduHeader.messageId` of a CPM (CDD 2.2.1 MessageId: `cpm(14)`).
pub const MESSAGE_ID_CPM: u8 = 14;

/// `CpmContainerId` values (TS 103 324 v2.1.1 annex A, `CpmContainers`): what each
/// `WrappedCpmContainer` of `cpmContainers` holds.
pub mod container_id {
    /// originatingVehicleContainer (1): refused by [`decode`](super::super::decode), our
    /// CPMs come from a roadside unit.
    pub const ORIGINATING_VEHICLE: u8 = 1;
    /// originatingRsuContainer (2): in every CPM of ours, empty (no `mapReference`).
    pub const ORIGINATING_RSU: u8 = 2;
    /// sensorInformationContainer (3): when [`CpmFields::sensors`](super::CpmFields::sensors)
    /// is not empty.
    pub const SENSOR_INFORMATION: u8 = 3;
    /// perceptionRegionContainer (4): refused by [`decode`](super::super::decode).
    pub const PERCEPTION_REGION: u8 = 4;
    /// perceivedObjectContainer (5): when [`CpmFields::objects`](super::CpmFields::objects)
    /// is not empty.
    pub const PERCEIVED_OBJECTS: u8 = 5;
}

/// `SensorType` values (CDD 2.2.1, 0..31), the raw integers of
/// [`SensorInformation::sensor_type`](super::SensorInformation::sensor_type).
pub mod sensor_type {
    /// undefined (0)
    pub const UNDEFINED: u8 = 0;
    /// radar (1)
    pub const RADAR: u8 = 1;
    /// lidar (2)
    pub const LIDAR: u8 = 2;
    /// monovideo (3): a single camera.
    pub const MONOVIDEO: u8 = 3;
    /// stereovision (4)
    pub const STEREOVISION: u8 = 4;
    /// nightvision (5)
    pub const NIGHTVISION: u8 = 5;
    /// ultrasonic (6)
    pub const ULTRASONIC: u8 = 6;
    /// pmd (7): photonic mixing device.
    pub const PMD: u8 = 7;
    /// inductionLoop (8)
    pub const INDUCTION_LOOP: u8 = 8;
    /// sphericalCamera (9)
    pub const SPHERICAL_CAMERA: u8 = 9;
    /// uwb (10): ultra-wideband.
    pub const UWB: u8 = 10;
    /// acoustic (11)
    pub const ACOUSTIC: u8 = 11;
    /// localAggregation (12): a fusion of the station's own sensors.
    pub const LOCAL_AGGREGATION: u8 = 12;
    /// itsAggregation (13): a fusion that includes V2X information.
    pub const ITS_AGGREGATION: u8 = 13;
    /// The largest value the ASN.1 allows (`SensorType ::= INTEGER (0..31)`).
    pub const MAX: u8 = 31;
}

/// `TrafficParticipantType` values (CDD 2.2.1) that `ObjectClass.vehicleSubClass` allows
/// (`unknown | passengerCar..tram | agricultural`), for [`ObjectClass::Vehicle`].
pub mod vehicle_sub_class {
    /// unknown (0)
    pub const UNKNOWN: u8 = 0;
    /// passengerCar (5)
    pub const PASSENGER_CAR: u8 = 5;
    /// bus (6)
    pub const BUS: u8 = 6;
    /// lightTruck (7)
    pub const LIGHT_TRUCK: u8 = 7;
    /// heavyTruck (8)
    pub const HEAVY_TRUCK: u8 = 8;
    /// trailer (9)
    pub const TRAILER: u8 = 9;
    /// specialVehicle (10)
    pub const SPECIAL_VEHICLE: u8 = 10;
    /// tram (11)
    pub const TRAM: u8 = 11;
    /// agricultural (14)
    pub const AGRICULTURAL: u8 = 14;

    /// Whether `v` is one of the values above (the constraint of `vehicleSubClass`; UPER
    /// codes it in the 4 bits of 0..14, so 1..4, 12 and 13 fit the bits but not the type).
    pub const fn allowed(v: u8) -> bool {
        matches!(v, UNKNOWN | PASSENGER_CAR..=TRAM | AGRICULTURAL)
    }
}

/// `VruSubProfilePedestrian` values (CDD 2.2.1, 0..15), for [`ObjectClass::Pedestrian`].
pub mod pedestrian {
    /// unavailable (0)
    pub const UNAVAILABLE: u8 = 0;
    /// ordinary-pedestrian (1)
    pub const ORDINARY_PEDESTRIAN: u8 = 1;
    /// road-worker (2)
    pub const ROAD_WORKER: u8 = 2;
    /// first-responder (3)
    pub const FIRST_RESPONDER: u8 = 3;
}

/// `VruSubProfileBicyclist` values (CDD 2.2.1, 0..15), for [`ObjectClass::Bicyclist`].
pub mod bicyclist {
    /// unavailable (0)
    pub const UNAVAILABLE: u8 = 0;
    /// bicyclist (1)
    pub const BICYCLIST: u8 = 1;
    /// wheelchair-user (2)
    pub const WHEELCHAIR_USER: u8 = 2;
    /// horse-and-rider (3)
    pub const HORSE_AND_RIDER: u8 = 3;
    /// rollerskater (4)
    pub const ROLLERSKATER: u8 = 4;
    /// e-scooter (5)
    pub const E_SCOOTER: u8 = 5;
    /// personal-transporter (6)
    pub const PERSONAL_TRANSPORTER: u8 = 6;
    /// pedelec (7)
    pub const PEDELEC: u8 = 7;
    /// speed-pedelec (8)
    pub const SPEED_PEDELEC: u8 = 8;
    /// roadbike (9)
    pub const ROADBIKE: u8 = 9;
    /// childrensbike (10)
    pub const CHILDRENSBIKE: u8 = 10;
}

/// `TimestampIts` at its largest (CDD 2.2.1: 0..4398046511103 ms, 42 bits).
pub const TIMESTAMP_MAX: u64 = 4_398_046_511_103;
/// `Latitude` unavailable (CDD 2.2.1; 1e-7°, −900000000..900000001).
pub const LATITUDE_UNAVAILABLE: i32 = 900_000_001;
/// `Longitude` unavailable (CDD 2.2.1; 1e-7°, −1800000000..1800000001).
pub const LONGITUDE_UNAVAILABLE: i32 = 1_800_000_001;
/// `SemiAxisLength` unavailable (CDD 2.2.1; cm, 0..4095; 4094 out of range).
pub const SEMI_AXIS_UNAVAILABLE: u16 = 4095;
/// `HeadingValue` unavailable (CDD 2.2.1; 0.1° from WGS84 north, 0..3601): the
/// `semiMajorOrientation` of the reference position's `PosConfidenceEllipse`.
pub const HEADING_UNAVAILABLE: u16 = 3601;
/// `AltitudeValue` unavailable (CDD 2.2.1; 0.01 m, −100000..800001).
pub const ALTITUDE_UNAVAILABLE: i32 = 800_001;
/// `CoordinateConfidence` unavailable (CDD 2.2.1; 0.01 m, 1..4096; 4095 out of range).
pub const COORDINATE_CONFIDENCE_UNAVAILABLE: u16 = 4096;
/// `VelocityComponentValue` unavailable (CDD 2.2.1; 0.01 m/s, −16383..16383).
pub const VELOCITY_UNAVAILABLE: i32 = 16383;
/// `SpeedConfidence` unavailable (CDD 2.2.1; 0.01 m/s, 1..127; 126 out of range).
pub const SPEED_CONFIDENCE_UNAVAILABLE: u16 = 127;
/// `AccelerationValue` unavailable (CDD 2.2.1; 0.1 m/s², −160..161).
pub const ACCELERATION_UNAVAILABLE: i32 = 161;
/// `AccelerationConfidence` unavailable (CDD 2.2.1; 0.1 m/s², 0..102; 101 out of range).
pub const ACCELERATION_CONFIDENCE_UNAVAILABLE: u16 = 102;
/// `CartesianAngleValue` unavailable (CDD 2.2.1; 0.1°, 0..3601; 3600 valueNotUsed).
pub const ANGLE_UNAVAILABLE: u16 = 3601;
/// `AngleConfidence` unavailable (CDD 2.2.1; 0.1°, 1..127; 126 out of range).
pub const ANGLE_CONFIDENCE_UNAVAILABLE: u16 = 127;
/// `ObjectDimensionValue` unavailable (CDD 2.2.1; 0.1 m, 1..256; 255 out of range).
pub const OBJECT_DIMENSION_UNAVAILABLE: u16 = 256;
/// `ObjectDimensionConfidence` unavailable (CDD 2.2.1; 0.1 m, 1..32; 31 out of range).
pub const OBJECT_DIMENSION_CONFIDENCE_UNAVAILABLE: u16 = 32;
/// `ConfidenceLevel` unavailable (CDD 2.2.1; %, 1..101).
pub const CONFIDENCE_LEVEL_UNAVAILABLE: u8 = 101;

impl CpmFields {
    /// A CPM of the roadside unit `station_id` at reference time 0 with every position
    /// value unavailable, no sensor and no object: the starting point to fill in.
    ///
    /// ```
    /// use v2x::cpm::{self, CpmFields, LATITUDE_UNAVAILABLE};
    ///
    /// let f = CpmFields::unavailable(901);
    /// assert_eq!(f.latitude, LATITUDE_UNAVAILABLE);
    /// assert!(f.sensors.is_empty() && f.objects.is_empty());
    /// assert_eq!(cpm::decode(&cpm::encode(&f)?)?, f);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn unavailable(station_id: u32) -> Self {
        Self {
            protocol_version: PROTOCOL_VERSION,
            message_id: MESSAGE_ID_CPM,
            station_id,
            reference_time: 0,
            latitude: LATITUDE_UNAVAILABLE,
            longitude: LONGITUDE_UNAVAILABLE,
            semi_major_confidence: SEMI_AXIS_UNAVAILABLE,
            semi_minor_confidence: SEMI_AXIS_UNAVAILABLE,
            semi_major_orientation: HEADING_UNAVAILABLE,
            altitude_value: ALTITUDE_UNAVAILABLE,
            sensors: heapless::Vec::new(),
            objects: heapless::Vec::new(),
        }
    }

    /// The ASN.1 identifier of the first field outside its range, if any (the header's
    /// values included: the CPM's ASN.1 constrains them to 2 and 14).
    pub(super) fn out_of_range(&self) -> Option<&'static str> {
        let checks = [
            (self.protocol_version == PROTOCOL_VERSION, "protocolVersion"),
            (self.message_id == MESSAGE_ID_CPM, "messageId"),
            (self.reference_time <= TIMESTAMP_MAX, "referenceTime"),
            (
                (-900_000_000..=LATITUDE_UNAVAILABLE).contains(&self.latitude),
                "latitude",
            ),
            (
                (-1_800_000_000..=LONGITUDE_UNAVAILABLE).contains(&self.longitude),
                "longitude",
            ),
            (
                self.semi_major_confidence <= SEMI_AXIS_UNAVAILABLE,
                "semiMajorConfidence",
            ),
            (
                self.semi_minor_confidence <= SEMI_AXIS_UNAVAILABLE,
                "semiMinorConfidence",
            ),
            (
                self.semi_major_orientation <= HEADING_UNAVAILABLE,
                "semiMajorOrientation",
            ),
            (
                (-100_000..=ALTITUDE_UNAVAILABLE).contains(&self.altitude_value),
                "altitudeValue",
            ),
        ];
        if let Some(&(_, name)) = checks.iter().find(|(ok, _)| !ok) {
            return Some(name);
        }
        for s in &self.sensors {
            let checks = [
                (s.sensor_type <= sensor_type::MAX, "sensorType"),
                (s.range <= 4095, "range"),
                (
                    s.opening_start <= ANGLE_UNAVAILABLE,
                    "horizontalOpeningAngleStart",
                ),
                (
                    s.opening_end <= ANGLE_UNAVAILABLE,
                    "horizontalOpeningAngleEnd",
                ),
            ];
            if let Some(&(_, name)) = checks.iter().find(|(ok, _)| !ok) {
                return Some(name);
            }
        }
        self.objects.iter().find_map(PerceivedObject::out_of_range)
    }
}

impl PerceivedObject {
    /// The object `object_id` measured at the reference time at (`x`, `y`) (0.01 m east and
    /// north of the reference position) with unavailable position confidences and none of
    /// the optional members: the starting point to fill in.
    ///
    /// ```
    /// use v2x::cpm::{PerceivedObject, COORDINATE_CONFIDENCE_UNAVAILABLE};
    ///
    /// let o = PerceivedObject::at(7, 1250, -300);
    /// assert_eq!((o.x, o.y, o.measurement_delta_time), (1250, -300, 0));
    /// assert_eq!(o.x_confidence, COORDINATE_CONFIDENCE_UNAVAILABLE);
    /// assert!(o.velocity.is_none() && o.classification.is_none());
    /// ```
    pub fn at(object_id: u16, x: i32, y: i32) -> Self {
        Self {
            object_id,
            measurement_delta_time: 0,
            x,
            x_confidence: COORDINATE_CONFIDENCE_UNAVAILABLE,
            y,
            y_confidence: COORDINATE_CONFIDENCE_UNAVAILABLE,
            velocity: None,
            acceleration: None,
            z_angle: None,
            length: None,
            width: None,
            object_age: None,
            perception_quality: None,
            classification: None,
        }
    }

    /// The ASN.1 path (from the `PerceivedObject`) of the first member outside its range.
    fn out_of_range(&self) -> Option<&'static str> {
        let coordinate = -131_072..=131_071;
        let coordinate_confidence = 1..=COORDINATE_CONFIDENCE_UNAVAILABLE;
        let mut checks = vec![
            (
                (-2048..=2047).contains(&self.measurement_delta_time),
                "measurementDeltaTime",
            ),
            (coordinate.contains(&self.x), "xCoordinate.value"),
            (
                coordinate_confidence.contains(&self.x_confidence),
                "xCoordinate.confidence",
            ),
            (coordinate.contains(&self.y), "yCoordinate.value"),
            (
                coordinate_confidence.contains(&self.y_confidence),
                "yCoordinate.confidence",
            ),
        ];
        if let Some(v) = &self.velocity {
            let (x, y) = pair_in(
                v,
                -VELOCITY_UNAVAILABLE..=VELOCITY_UNAVAILABLE,
                1..=SPEED_CONFIDENCE_UNAVAILABLE,
            );
            checks.extend([(x, "xVelocity"), (y, "yVelocity")]);
        }
        if let Some(a) = &self.acceleration {
            let (x, y) = pair_in(
                a,
                -160..=ACCELERATION_UNAVAILABLE,
                0..=ACCELERATION_CONFIDENCE_UNAVAILABLE,
            );
            checks.extend([(x, "xAcceleration"), (y, "yAcceleration")]);
        }
        if let Some(z) = &self.z_angle {
            checks.extend([
                (z.value <= ANGLE_UNAVAILABLE, "zAngle.value"),
                (
                    (1..=ANGLE_CONFIDENCE_UNAVAILABLE).contains(&z.confidence),
                    "zAngle.confidence",
                ),
            ]);
        }
        for (d, value, confidence) in [
            (
                &self.length,
                "objectDimensionX.value",
                "objectDimensionX.confidence",
            ),
            (
                &self.width,
                "objectDimensionY.value",
                "objectDimensionY.confidence",
            ),
        ] {
            if let Some(d) = d {
                checks.extend([
                    ((1..=OBJECT_DIMENSION_UNAVAILABLE).contains(&d.value), value),
                    (
                        (1..=OBJECT_DIMENSION_CONFIDENCE_UNAVAILABLE).contains(&d.confidence),
                        confidence,
                    ),
                ]);
            }
        }
        if let Some(age) = self.object_age {
            checks.push((age <= 2047, "objectAge"));
        }
        if let Some(q) = self.perception_quality {
            checks.push((q <= 15, "objectPerceptionQuality"));
        }
        if let Some(c) = &self.classification {
            checks.extend([c.class.in_range(), c.confidence_in_range()]);
        }
        checks.into_iter().find(|(ok, _)| !ok).map(|(_, name)| name)
    }
}

/// Whether the x and the y component of `p` are each in range (value and confidence).
fn pair_in(
    p: &CartesianPair,
    value: core::ops::RangeInclusive<i32>,
    confidence: core::ops::RangeInclusive<u16>,
) -> (bool, bool) {
    (
        value.contains(&p.x) && confidence.contains(&p.x_confidence),
        value.contains(&p.y) && confidence.contains(&p.y_confidence),
    )
}

impl ObjectClass {
    /// Whether the sub-class is one its ASN.1 type allows, and the alternative's identifier.
    fn in_range(&self) -> (bool, &'static str) {
        match *self {
            Self::Vehicle(v) => (vehicle_sub_class::allowed(v), "vehicleSubClass"),
            Self::Bicyclist(v) => (v <= 15, "bicyclistAndLightVruVehicle"),
            Self::Pedestrian(v) => (v <= 15, "pedestrian"),
        }
    }
}

impl Classification {
    fn confidence_in_range(&self) -> (bool, &'static str) {
        (
            (1..=CONFIDENCE_LEVEL_UNAVAILABLE).contains(&self.confidence),
            "classification.confidence",
        )
    }
}
