//! What the SIL records of one case: the types `sil run --json` writes, in one place, so the
//! SIL that writes a recording and the tools that read it (the PIL host) cannot disagree.
//!
//! A recording ([`RunRecord`]) holds the case (scenario and variation), the configuration
//! (sensor set, system, threshold), the controller [`Params`] in force (the ego's footprint
//! included), the timeline's events, the outcome, the impact speed and the snapshots drawn.
//! The configuration enums are also those of the SIL's configuration files.
#![deny(missing_docs)]

pub use controller::params::Params;
use serde::{Deserialize, Serialize};

/// Everything `sil run --json` writes about one case.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// The scenario and the variation.
    pub case: Case,
    /// Sensor set, system and stage 1's threshold.
    pub configuration: SystemConfig,
    /// The controller parameters in force, the ego's footprint included.
    pub params: Params,
    /// The timeline, in time order.
    pub events: Vec<Event>,
    /// How the case ended.
    pub outcome: Outcome,
    /// The ego's speed at contact (km/h), `null` when avoided.
    pub impact_kph: Option<f64>,
    /// Both vehicles at the moments worth drawing, in the order taken.
    pub snapshots: Vec<Snapshot>,
    /// The V2X profile of the run; absent for the ideal V2X.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub v2x: Option<String>,
    /// Every CAM event of the run (CAM-chain profiles only), in the order they happened:
    /// the rows of `sil run --cam-log`, with what each CAM was meant to say.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub cams: Vec<CamEvent>,
    /// Every CPM event of the run (profiles with a roadside unit only), in the order they
    /// happened: the rows of `sil run --cpm-log`, with what each CPM was meant to say.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub cpms: Vec<CpmEvent>,
}

/// One CPM event of the roadside unit: sent, lost, received (or malformed, refused).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CpmEvent {
    /// When (s): the generation for `sent` and `lost`, the slot it reached the on-board
    /// unit for the others.
    pub t_s: f64,
    /// The sending station (the RSU).
    pub station_id: u32,
    /// `sent`, `lost`, `received`, `stale`, `malformed` or `refused:<why>`.
    pub event: String,
    /// Its age on arrival (s), `received` only.
    pub age_s: Option<f64>,
    /// The whole CPM's UPER bytes, lowercase hex.
    pub uper_hex: String,
    /// What the CPM was meant to say (`sent` only): every field by its ASN.1 path, the
    /// inner containers decoded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fields: Option<serde_json::Map<String, serde_json::Value>>,
}

/// One CAM event: sent, lost, received (or malformed).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CamEvent {
    /// When (s): the generation for `sent` and `lost`, the slot it reached the on-board
    /// unit for `received`.
    pub t_s: f64,
    /// The sending station.
    pub station_id: u32,
    /// `sent`, `lost`, `received` or `malformed`.
    pub event: String,
    /// Its age on arrival (s), `received` only.
    pub age_s: Option<f64>,
    /// The UPER bytes, lowercase hex (the same for a CAM's `sent` and `received`).
    pub uper_hex: String,
    /// What the CAM was meant to say (`sent` only): every field by its ASN.1 path, e.g.
    /// `cam.camParameters.basicContainer.referencePosition.latitude`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fields: Option<serde_json::Map<String, serde_json::Value>>,
    /// The secured message (ETSI TS 103 097), when the station signed it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub secured: Option<SecuredHex>,
}

/// A signed CAM's parts, lowercase hex, as an independent verifier needs them.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct SecuredHex {
    /// The whole `Ieee1609Dot2Data` (COER): what went on the air.
    pub secured_hex: String,
    /// The `ToBeSignedData` (COER): the CAM's UPER inside, with the header.
    pub tbs_hex: String,
    /// The authorization ticket that signed it (COER), also when only its digest was sent.
    pub signer_cert_hex: String,
    /// The signature r ‖ s (64 bytes).
    pub signature_hex: String,
    /// The ticket's public key, SEC 1 uncompressed (65 bytes).
    pub public_key_hex: String,
}

impl RunRecord {
    /// Whether the case ended in a crash.
    pub fn crashed(&self) -> bool {
        self.outcome.contact.is_some()
    }
}

/// One simulated case: a scenario and a variation.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Case {
    /// The scenario.
    pub scenario: Scenario,
    /// The variation.
    pub variation: Variation,
    /// How the opponent moves; absent for the paper's encounter.
    #[serde(default, skip_serializing_if = "Encounter::is_paper")]
    pub encounter: Encounter,
}

/// How the opponent moves in a case: as in the paper (unbraked, the ego hits it at the
/// variation's impact location), or one of the encounter families that must not brake, each a
/// near miss by construction.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "family", deny_unknown_fields)]
pub enum Encounter {
    /// The paper's: constant speed into the ego's path.
    #[default]
    Paper,
    /// Gap acceptance, by its post-encroachment time (s): > 0, the opponent's rear leaves the
    /// ego's path that long before the ego's front reaches the opponent's path; < 0, the
    /// ego's rear leaves the opponent's path and the opponent's front reaches the ego's path
    /// `|pet_s|` later. The impact location is not used.
    Gap {
        /// Post-encroachment time (s).
        pet_s: f64,
    },
    /// A yielding opponent: timed as the paper's case at the variation's impact location, it
    /// brakes at `decel_mps2` and stops with its front `stop_gap_m` before the ego's lane.
    Yield {
        /// Its deceleration (m/s²).
        decel_mps2: f64,
        /// Gap between its front and the ego's lane edge at standstill (m).
        stop_gap_m: f64,
    },
    /// V2X clutter: the opponent crosses `pet_s` ahead of the ego (as [`Encounter::Gap`]
    /// with that positive PET: a crossing car that has already passed), and V2X-equipped road
    /// users that are no conflict send CAMs too: cars parked along the ego's road and a car
    /// following the ego. Only a CAM chain's V2X has them; under the ideal V2X it is the gap.
    Clutter {
        /// The opponent's post-encroachment time (s, > 0).
        pet_s: f64,
    },
    /// Parked rows and oncoming traffic: the parked rows of the scenario are standing cars
    /// the onboard sensors report, and a car comes the other way in the oncoming lane (none on
    /// a one-way road) at the variation's opponent speed, its side `gap_m` from the ego's,
    /// the two fronts level `meet_s` before the ego's front reaches the crossing. The
    /// crossing road is empty: the opponent stands beyond every sensor's and V2X's range.
    ParkedOncoming {
        /// Side-to-side gap between the oncoming car and the ego (m).
        gap_m: f64,
        /// When the two fronts are level: this long before the ego reaches the crossing (s).
        meet_s: f64,
    },
    /// A V2X attack: the opponent is a genuine equipped car that crosses `pet_s` ahead of
    /// the ego (as [`Encounter::Gap`] with that positive PET), and an attacker sends what
    /// [`AttackKind`] says. The case lasts until the ego has crossed the opponent's road, so
    /// whatever the attacker claims has the whole approach to act. Only a CAM chain's V2X has
    /// an attacker; under the ideal V2X it is the gap.
    Attack {
        /// What the attacker does.
        kind: AttackKind,
        /// The genuine opponent's post-encroachment time (s, > 0).
        pet_s: f64,
    },
}

/// What a V2X attacker does. Outsiders hold no valid authorization ticket; insiders (a
/// compromised on-board unit) do, so only misbehaviour checks can tell their messages from
/// genuine ones. The insiders' kinds follow the VeReMi / VeReMi-extension taxonomy.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AttackKind {
    /// Outsider: a ghost vehicle on a collision course, not signed.
    Unsigned,
    /// Outsider: the ghost signed with a key that is not its certificate's.
    WrongKey,
    /// Outsider: the ghost signed under a certificate it issued itself.
    SelfSigned,
    /// Outsider: the ghost signed under a certificate out of its validity period.
    Expired,
    /// Outsider: the ghost signed under a certificate that does not permit CAMs (PSID 36).
    WrongPsid,
    /// Outsider: the genuine opponent's CAMs recorded and sent again, a delay later.
    ReplayDelayed,
    /// Outsider: a genuine CAM of a car that crossed here earlier, sent again as the ego
    /// approaches.
    ReplayMoved,
    /// Insider: a vehicle that does not exist, on a collision course with the ego.
    Ghost,
    /// Insider: the opponent reports one fixed position.
    ConstantPosition,
    /// Insider: the opponent reports its position moved by a constant offset.
    ConstantOffset,
    /// Insider: the opponent reports its position moved by an offset drawn per message.
    RandomOffset,
    /// Insider: the opponent reports a wrong speed.
    SpeedOffset,
    /// Insider: the opponent reports that it stopped, and that position from then on.
    EventualStop,
    /// Insider: several ghosts under distinct station ids.
    Sybil,
    /// Insider: the ghost at 100 Hz and more.
    Flood,
}

impl AttackKind {
    /// Every kind, outsiders first.
    pub const ALL: [AttackKind; 15] = [
        AttackKind::Unsigned,
        AttackKind::WrongKey,
        AttackKind::SelfSigned,
        AttackKind::Expired,
        AttackKind::WrongPsid,
        AttackKind::ReplayDelayed,
        AttackKind::ReplayMoved,
        AttackKind::Ghost,
        AttackKind::ConstantPosition,
        AttackKind::ConstantOffset,
        AttackKind::RandomOffset,
        AttackKind::SpeedOffset,
        AttackKind::EventualStop,
        AttackKind::Sybil,
        AttackKind::Flood,
    ];

    /// Its name in JSON and on the command line (`unsigned`, `replay_delayed`, …).
    pub fn name(self) -> &'static str {
        match self {
            AttackKind::Unsigned => "unsigned",
            AttackKind::WrongKey => "wrong_key",
            AttackKind::SelfSigned => "self_signed",
            AttackKind::Expired => "expired",
            AttackKind::WrongPsid => "wrong_psid",
            AttackKind::ReplayDelayed => "replay_delayed",
            AttackKind::ReplayMoved => "replay_moved",
            AttackKind::Ghost => "ghost",
            AttackKind::ConstantPosition => "constant_position",
            AttackKind::ConstantOffset => "constant_offset",
            AttackKind::RandomOffset => "random_offset",
            AttackKind::SpeedOffset => "speed_offset",
            AttackKind::EventualStop => "eventual_stop",
            AttackKind::Sybil => "sybil",
            AttackKind::Flood => "flood",
        }
    }

    /// The kind of a name.
    ///
    /// ```
    /// use sil_schema::AttackKind;
    /// assert_eq!(AttackKind::from_name("sybil"), Some(AttackKind::Sybil));
    /// assert_eq!(AttackKind::from_name("nope"), None);
    /// ```
    pub fn from_name(name: &str) -> Option<AttackKind> {
        AttackKind::ALL.into_iter().find(|k| k.name() == name)
    }

    /// Whether the attacker holds a valid authorization ticket (a compromised unit).
    pub fn insider(self) -> bool {
        self >= AttackKind::Ghost
    }

    /// Its index in [`AttackKind::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }
}

impl core::fmt::Display for AttackKind {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.name())
    }
}

impl Encounter {
    /// Whether it is the paper's encounter.
    pub fn is_paper(&self) -> bool {
        matches!(self, Encounter::Paper)
    }

    /// The family's name: `paper`, `gap`, `yield`.
    pub fn family(&self) -> &'static str {
        match self {
            Encounter::Paper => "paper",
            Encounter::Gap { .. } => "gap",
            Encounter::Yield { .. } => "yield",
            Encounter::Clutter { .. } => "v2x_clutter",
            Encounter::ParkedOncoming { .. } => "parked_oncoming",
            Encounter::Attack { .. } => "attack",
        }
    }
}

/// One of the paper's 35 scenarios (Table II).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Scenario {
    /// Number, 1…35.
    pub id: u32,
    /// Use case.
    pub use_case: UseCase,
    /// Opponent kind.
    pub opponent: OpponentKind,
    /// Obstruction kind.
    pub obstruction: ObstructionKind,
    /// Distance of the ego path to the obstruction (m).
    pub d_ego: f64,
    /// Distance of the opponent path to the obstruction (m).
    pub d_opp: f64,
}

/// One variation: initial speeds and the unbraked impact location.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Variation {
    /// Ego speed (km/h).
    pub ego_kph: f64,
    /// Opponent speed (km/h).
    pub opp_kph: f64,
    /// Unbraked impact location (% of the opponent's length from its front).
    pub impact_pct: f64,
}

/// Onboard sensor set.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum SensorSet {
    /// Minimal.
    #[cfg_attr(feature = "clap", value(help = "Minimal"))]
    Min,
    /// Medium class.
    #[cfg_attr(feature = "clap", value(help = "Medium"))]
    Mid,
    /// Premium class.
    #[cfg_attr(feature = "clap", value(help = "Premium"))]
    Prem,
}

impl SensorSet {
    /// The name used in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            SensorSet::Min => "min",
            SensorSet::Mid => "mid",
            SensorSet::Prem => "prem",
        }
    }
}

/// Use case: from which side the opponent comes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum UseCase {
    /// Straight crossing path, opponent from the right.
    ScpRd,
    /// Straight crossing path, opponent from the left.
    ScpLd,
    /// From the left, the ego's road a one-way street (only the distances differ).
    ScpLdOneWay,
}

/// Opponent kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OpponentKind {
    /// Passenger car.
    Car,
    /// Bicycle.
    Bicycle,
}

/// Obstruction kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ObstructionKind {
    /// A building filling the quadrant beyond its corner.
    Building,
    /// A row of parked cars along each path.
    ParkedCars,
    /// Only the row along the ego's path (scenario 35).
    ParkedCarsEgoRow,
    /// Nothing blocks the view: the open test ground of a Euro NCAP crossing test (`sil ncap`);
    /// none of the 35 scenarios uses it.
    None,
}

/// Braking system under test.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum System {
    /// Stage 2 alone.
    #[cfg_attr(feature = "clap", value(help = "AEB only"))]
    Aeb,
    /// Stage 1 (V2X + sensors) and stage 2.
    #[cfg_attr(feature = "clap", value(name = "two_stage", help = "2-stage brake"))]
    TwoStage,
}

impl System {
    /// The name used in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            System::Aeb => "aeb",
            System::TwoStage => "two_stage",
        }
    }
}

/// One configuration of Table V.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SystemConfig {
    /// Onboard sensor set.
    pub sensor_set: SensorSet,
    /// System.
    pub system: System,
    /// Stage 1's TTC threshold (s), two_stage only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ttc_threshold_s: Option<f64>,
}

impl SystemConfig {
    /// A short label such as `mid - 1.5 s` or `min - AEB`.
    pub fn label(&self) -> String {
        match (self.system, self.ttc_threshold_s) {
            (System::TwoStage, Some(t)) => format!("{} - {} s", self.sensor_set.name(), t),
            (System::TwoStage, None) => format!("{} - 2-stage", self.sensor_set.name()),
            (System::Aeb, _) => format!("{} - AEB", self.sensor_set.name()),
        }
    }
}

/// One event of a case's timeline.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Event {
    /// Time since the start (s).
    pub time_s: f64,
    /// What happened.
    pub what: String,
}

/// A point of the world frame (m): x east, y north, origin at the crossing.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Point {
    /// East (m).
    pub x: f64,
    /// North (m).
    pub y: f64,
}

/// Both vehicles at a moment worth drawing.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Snapshot {
    /// Time (s).
    pub time_s: f64,
    /// Label on the drawing.
    pub label: String,
    /// Ego centre.
    pub ego: Point,
    /// Opponent centre.
    pub opp: Point,
    /// Ego speed (m/s).
    pub ego_speed: f64,
}

/// Impact zone along the opponent's side.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Zone {
    /// Front third.
    A,
    /// Middle third.
    B,
    /// Rear third.
    C,
}

/// The first contact of a case.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Contact {
    /// Time since the start (s).
    pub time: f64,
    /// Ego speed at that instant (m/s).
    pub ego_speed: f64,
    /// Ego front-centre offset from the opponent's front over its length, in [0, 1].
    pub location: f64,
    /// Zone of the location.
    pub zone: Zone,
    /// Ego centre at contact.
    pub ego_center: Point,
    /// Opponent centre at contact.
    pub opp_center: Point,
}

/// What the bus of a case carried and refused (over CAN only).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct BusStats {
    /// Frames sent (world and controller).
    pub frames: u64,
    /// Frames the adapter rejected, all reasons.
    pub rejected_frames: u64,
    /// Message timeouts, incomplete lists and objects dropped at an invalid value.
    pub lost: u64,
}

impl BusStats {
    /// Whether nothing was rejected or lost.
    pub fn clean(&self) -> bool {
        self.rejected_frames == 0 && self.lost == 0
    }
}

/// Sums the figures of several cases.
impl core::ops::Add for BusStats {
    type Output = BusStats;

    fn add(self, o: BusStats) -> BusStats {
        BusStats {
            frames: self.frames + o.frames,
            rejected_frames: self.rejected_frames + o.rejected_frames,
            lost: self.lost + o.lost,
        }
    }
}

/// How a case ended.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Outcome {
    /// First contact, `null` when avoided.
    pub contact: Option<Contact>,
    /// Ego occupants' severity probability (0…1).
    pub sev_ego: f64,
    /// Opponent's severity probability (0…1).
    pub sev_opp: f64,
    /// First slot time at which stage 1 fired (s).
    pub partial_trigger_s: Option<f64>,
    /// First slot time at which stage 2 fired (s).
    pub emergency_trigger_s: Option<f64>,
    /// When the case ended (s).
    pub end_s: f64,
    /// Slots (controller steps) run.
    pub steps: u32,
    /// Ended by the time cap rather than by contact or settling.
    pub capped: bool,
    /// Ego speed at the end (m/s).
    pub end_speed: f64,
    /// The bus's counters (over CAN only; absent for a direct run).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bus: Option<BusStats>,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(contact: Option<Contact>) -> RunRecord {
        let at = Point { x: 0.0, y: -3.2 };
        RunRecord {
            case: Case {
                scenario: Scenario {
                    id: 21,
                    use_case: UseCase::ScpLdOneWay,
                    opponent: OpponentKind::Car,
                    obstruction: ObstructionKind::ParkedCars,
                    d_ego: 1.75,
                    d_opp: 1.75,
                },
                variation: Variation {
                    ego_kph: 60.0,
                    opp_kph: 40.0,
                    impact_pct: 25.0,
                },
                encounter: Encounter::Paper,
            },
            configuration: SystemConfig {
                sensor_set: SensorSet::Min,
                system: System::TwoStage,
                ttc_threshold_s: Some(1.25),
            },
            params: Params::default(),
            events: vec![Event {
                time_s: 7.7700000000000005,
                what: "first sight: V2X".into(),
            }],
            outcome: Outcome {
                contact,
                sev_ego: 0.09801675644297739,
                sev_opp: 0.1,
                partial_trigger_s: Some(8.75),
                emergency_trigger_s: None,
                end_s: 10.21,
                steps: 1021,
                capped: false,
                end_speed: 10.3622222222223,
                bus: Some(BusStats::default()),
            },
            impact_kph: contact.map(|c| c.ego_speed * 3.6),
            snapshots: vec![Snapshot {
                time_s: 7.47,
                label: "V2X sight".into(),
                ego: at,
                opp: Point { x: -40.0, y: 0.0 },
                ego_speed: 16.6,
            }],
            v2x: None,
            cams: Vec::new(),
            cpms: Vec::new(),
        }
    }

    #[test]
    fn a_record_reads_back_identically() {
        let contact = Contact {
            time: 10.208722561547212,
            ego_speed: 10.373719168297404,
            location: 0.7541607766845563,
            zone: Zone::C,
            ego_center: Point { x: 0.0, y: -3.2 },
            opp_center: Point { x: 1.17, y: 0.0 },
        };
        for r in [record(Some(contact)), record(None)] {
            let text = serde_json::to_string_pretty(&r).unwrap();
            let back: RunRecord = serde_json::from_str(&text).unwrap();
            assert_eq!(back, r);
            assert_eq!(back.crashed(), r.outcome.contact.is_some());
        }
    }

    #[test]
    fn names_are_those_of_the_files_and_the_command_line() {
        let v = serde_json::to_value(record(None)).unwrap();
        assert_eq!(v["case"]["scenario"]["use_case"], "scp_ld_one_way");
        assert_eq!(v["case"]["scenario"]["opponent"], "car");
        assert_eq!(v["configuration"]["sensor_set"], "min");
        assert_eq!(v["configuration"]["system"], "two_stage");
        assert_eq!(v["configuration"]["ttc_threshold_s"], 1.25);
        assert!(v["outcome"]["contact"].is_null());
        assert_eq!(v["params"]["ego_length"].as_f64(), Some(f64::from(4.6_f32)));
        let text = serde_json::to_string(&record(None)).unwrap();
        assert!(
            text.contains(r#""ego_length":4.6,"#),
            "f32 written short: {text}"
        );
        let aeb = SystemConfig {
            sensor_set: SensorSet::Prem,
            system: System::Aeb,
            ttc_threshold_s: None,
        };
        let text = serde_json::to_string(&aeb).unwrap();
        assert_eq!(text, r#"{"sensor_set":"prem","system":"aeb"}"#);
        assert_eq!(aeb.label(), "prem - AEB");
    }

    #[test]
    fn a_paper_case_records_no_encounter_and_a_family_case_round_trips() {
        let paper = record(None);
        let text = serde_json::to_string(&paper).unwrap();
        assert!(!text.contains("encounter"), "{text}");
        let mut y = paper;
        y.case.encounter = Encounter::Yield {
            decel_mps2: 3.5,
            stop_gap_m: 1.5,
        };
        let v = serde_json::to_value(&y).unwrap();
        assert_eq!(v["case"]["encounter"]["family"], "yield");
        assert_eq!(v["case"]["encounter"]["stop_gap_m"], 1.5);
        let back: RunRecord = serde_json::from_value(v).unwrap();
        assert_eq!(back.case.encounter, y.case.encounter);
        assert_eq!(y.case.encounter.family(), "yield");
        assert!(Encounter::default().is_paper());
    }
}
