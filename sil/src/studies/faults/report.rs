//! The fault sweep's run and its rows: per fault setting and configuration, Table V's avoided
//! share and severities, the false activations over the encounter families, and what the bus
//! and the controller made of the fault (frames corrupted and rejected, cases reported as
//! `Fault`, AEB triggers without a sensor object).

use crate::engine::{run_harnesses, CaseResult, Harness, HarnessError};
use crate::model::config::{SensorSet, SimConfig, System, SystemConfig};
use crate::model::scenarios::{cases, Case};
use crate::report::kpi::{aggregate, CaseKpi};
use crate::report::names::{self, Name};
use crate::studies::families::{report::row, FamiliesConfig, Family};
use crate::studies::faults::{FaultsConfig, Setting};
use serde::{Deserialize, Deserializer, Serialize};
use std::fmt::Write as _;

/// One fault setting × configuration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FaultRow {
    /// The setting's label (`drop 10 %`, `silence sensor_list 500 ms`, `none`).
    pub fault: String,
    /// Its kind (`none`, `drop`, …: one of [`KINDS`]).
    #[serde(deserialize_with = "kind_name")]
    pub kind: Name,
    /// Its message, if any.
    #[serde(deserialize_with = "message_name")]
    pub message: Option<Name>,
    /// Its probability or duration (ms), if any.
    pub value: Option<f64>,
    /// `min`, `mid`, `prem`.
    pub sensor_set: SensorSet,
    /// `aeb`, `two_stage`.
    pub system: System,
    /// Stage 1's threshold (s), `null` for the AEB alone.
    pub ttc_threshold_s: Option<f64>,
    /// Table V's cases run.
    pub cases: usize,
    /// Avoided crashes (%), as Table V.
    pub avoided_pct: f64,
    /// Mean ego / opponent severity (%), as Table V.
    pub sev_ego_pct: f64,
    /// See `sev_ego_pct`.
    pub sev_opp_pct: f64,
    /// Encounters that must not brake, over all families run.
    pub encounters: u64,
    /// Encounters in which stage 1 / the AEB fired.
    pub partial_activations: u64,
    /// See `partial_activations`.
    pub aeb_activations: u64,
    /// Stage 1's / the AEB's activations per 1,000 encounters.
    pub partial_per_1000: f64,
    /// See `partial_per_1000`.
    pub aeb_per_1000: f64,
    /// Frames the vehicle sent, over all cases.
    pub frames: u64,
    /// Frames the injector corrupted (bit flips).
    pub corrupted: u64,
    /// Frames the adapter rejected for their CRC.
    pub crc_rejected: u64,
    /// Frames the adapter rejected for any reason.
    pub rejected: u64,
    /// Cases (Table V and encounters) in which the controller reported `Fault` at least once.
    pub cases_with_fault_state: u64,
    /// Cycles in which the AEB triggered without a sensor object from the bus (must be 0).
    pub aeb_without_sensor: u64,
    /// The most state changes of the driver's warning lamp within any 1 s of one case, over
    /// every case (Table V and encounters).
    #[serde(default)]
    pub lamp_changes_worst_1s: u64,
    /// Cases whose ego speed froze (the `frozen_speed` fault, from the first brake request).
    #[serde(default)]
    pub speed_frozen_cases: u64,
    /// Of those, the cases in which the true speed left the frozen value (by 0.01 m/s, one
    /// step of `EgoMotion.Speed`) before the case ended.
    #[serde(default)]
    pub speed_departed_cases: u64,
    /// Of those, the cases in which the controller reported the speed implausible.
    #[serde(default)]
    pub speed_detected_cases: u64,
    /// The longest and the mean time (ms) from the freeze to its report, over the cases
    /// that reported it; `null` without one.
    #[serde(default)]
    pub speed_detection_max_ms: Option<f64>,
    /// See `speed_detection_max_ms`.
    #[serde(default)]
    pub speed_detection_mean_ms: Option<f64>,
    /// The longest time (ms) from the true speed's departure from the frozen value to the
    /// report; `null` without one.
    #[serde(default)]
    pub speed_detection_after_departure_max_ms: Option<f64>,
}

impl FaultRow {
    /// The row's configuration (its label is Table V's).
    pub fn config(&self) -> SystemConfig {
        SystemConfig {
            sensor_set: self.sensor_set,
            system: self.system,
            ttc_threshold_s: self.ttc_threshold_s,
        }
    }
}

/// The kinds of fault a setting may be of ([`Setting::kind`]).
pub const KINDS: [&str; 9] = [
    "none",
    "drop",
    "delay",
    "duplicate",
    "bit_flip",
    "silence",
    "frozen_counter",
    "frozen_speed",
    "actuator_dead",
];

/// A kind read back: one of [`KINDS`].
fn kind_name<'de, D: Deserializer<'de>>(d: D) -> Result<Name, D::Error> {
    names::one_of(d, KINDS, "fault kind")
}

/// A message read back: `null` or the name of one of the injector's messages.
fn message_name<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Name>, D::Error> {
    match Option::<String>::deserialize(d)? {
        None => Ok(None),
        Some(name) => match crate::studies::faults::message(&name) {
            Some(m) => Ok(Some(m.name())),
            None => Err(serde::de::Error::custom(format!(
                "`{name}` is not a message of the fault injector"
            ))),
        },
    }
}

/// The whole sweep's report.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FaultReport {
    /// Every row, the fault-free run first.
    pub rows: Vec<FaultRow>,
    /// Whether every corrupted frame was rejected by the CRC and no AEB fired without a
    /// sensor object, over the whole sweep.
    pub every_corrupted_frame_rejected: bool,
    /// See `every_corrupted_frame_rejected`.
    pub no_aeb_without_sensor: bool,
}

/// The configurations the sweep runs: those of `cfg` on the sweep's sensor sets.
pub fn systems(cfg: &SimConfig, f: &FaultsConfig) -> Vec<SystemConfig> {
    cfg.configurations
        .iter()
        .filter(|s| f.sensor_sets.contains(&s.sensor_set))
        .copied()
        .collect()
}

/// The encounters the sweep runs: every family of `cfg` but the V2X clutter (it needs a CAM
/// chain; the sweep's V2X is the paper's ideal one).
pub fn encounters(cfg: &SimConfig, families: Option<&FamiliesConfig>) -> Vec<(Family, Vec<Case>)> {
    let Some(families) = families else {
        return Vec::new();
    };
    Family::ALL
        .iter()
        .filter(|f| **f != Family::Clutter)
        .map(|&f| (f, families.cases(cfg, f)))
        .filter(|(_, c)| !c.is_empty())
        .collect()
}

/// Runs every setting of `f` over Table V's cases of `cfg` and the encounters of `families`;
/// `progress` is told of every case done.
pub fn run(
    cfg: &SimConfig,
    f: &FaultsConfig,
    families: Option<&FamiliesConfig>,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<FaultReport, HarnessError> {
    let systems = systems(cfg, f);
    let table_v = cases(cfg);
    let families = encounters(cfg, families);
    let mut rows = Vec::new();
    for setting in f.settings() {
        let harnesses = systems
            .iter()
            .map(|s| Ok(Harness::new(cfg, *s)?.with_fault(setting.fault, f.seed)))
            .collect::<Result<Vec<_>, HarnessError>>()?;
        let paper = run_harnesses(&harnesses, &table_v, progress)?;
        let mut fam: Vec<Vec<CaseResult>> = vec![Vec::new(); systems.len()];
        for (_, list) in &families {
            for (i, r) in run_harnesses(&harnesses, list, progress)?
                .into_iter()
                .enumerate()
            {
                fam[i].extend(r.results);
            }
        }
        for ((sys, run), encounters) in systems.iter().zip(&paper).zip(&fam) {
            rows.push(row_of(&setting, sys, &run.results, encounters, cfg));
        }
    }
    let every_corrupted_frame_rejected = rows.iter().all(|r| r.corrupted == r.crc_rejected);
    let no_aeb_without_sensor = rows.iter().all(|r| r.aeb_without_sensor == 0);
    Ok(FaultReport {
        rows,
        every_corrupted_frame_rejected,
        no_aeb_without_sensor,
    })
}

fn row_of(
    setting: &Setting,
    sys: &SystemConfig,
    paper: &[CaseResult],
    encounters: &[CaseResult],
    cfg: &SimConfig,
) -> FaultRow {
    let k: Vec<CaseKpi> = paper.iter().map(CaseKpi::from).collect();
    let a = aggregate(&k);
    let fa = row("paper", "all", sys, encounters, cfg.world.slot_s);
    let mut r = FaultRow {
        fault: setting.label(),
        kind: setting.kind,
        message: setting.message.map(|m| m.name()),
        value: setting.value,
        sensor_set: sys.sensor_set,
        system: sys.system,
        ttc_threshold_s: sys.ttc_threshold_s,
        cases: paper.len(),
        avoided_pct: a.avoided_pct,
        sev_ego_pct: a.sev_ego_pct,
        sev_opp_pct: a.sev_opp_pct,
        encounters: fa.encounters,
        partial_activations: fa.partial_activations,
        aeb_activations: fa.aeb_activations,
        partial_per_1000: fa.partial_per_1000,
        aeb_per_1000: fa.aeb_per_1000,
        frames: 0,
        corrupted: 0,
        crc_rejected: 0,
        rejected: 0,
        cases_with_fault_state: 0,
        aeb_without_sensor: 0,
        lamp_changes_worst_1s: 0,
        speed_frozen_cases: 0,
        speed_departed_cases: 0,
        speed_detected_cases: 0,
        speed_detection_max_ms: None,
        speed_detection_mean_ms: None,
        speed_detection_after_departure_max_ms: None,
    };
    let ms = |from: controller::time::Instant, to: controller::time::Instant| {
        (to.micros() - from.micros()) as f64 / 1000.0
    };
    let mut latencies = Vec::new();
    for f in paper
        .iter()
        .chain(encounters)
        .filter_map(|c| c.outcome.faults)
    {
        r.frames += u64::from(f.injected.frames);
        r.corrupted += u64::from(f.injected.flipped);
        r.crc_rejected += u64::from(f.crc_rejected);
        r.rejected += u64::from(f.rejected);
        r.cases_with_fault_state += u64::from(f.fault_cycles > 0);
        r.aeb_without_sensor += u64::from(f.aeb_without_sensor);
        r.lamp_changes_worst_1s = r
            .lamp_changes_worst_1s
            .max(u64::from(f.lamp_changes_worst_1s));
        let s = f.speed;
        let Some(frozen) = s.frozen else {
            continue;
        };
        r.speed_frozen_cases += 1;
        r.speed_departed_cases += u64::from(s.departed.is_some());
        if let Some(detected) = s.detected {
            r.speed_detected_cases += 1;
            latencies.push(ms(frozen, detected));
            if let Some(departed) = s.departed {
                let after = ms(departed, detected);
                r.speed_detection_after_departure_max_ms = Some(
                    r.speed_detection_after_departure_max_ms
                        .map_or(after, |m| m.max(after)),
                );
            }
        }
    }
    if !latencies.is_empty() {
        r.speed_detection_max_ms = latencies.iter().copied().reduce(f64::max);
        r.speed_detection_mean_ms = Some(latencies.iter().sum::<f64>() / latencies.len() as f64);
    }
    r
}

/// The rows as a table: avoided (and its change against the fault-free run of the same
/// configuration), false activations per 1,000, what the bus rejected.
pub fn table(rows: &[FaultRow]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{:<32} {:<6} {:>7} {:>8} {:>8} {:>8} {:>8} {:>10} {:>10} {:>8} {:>7} {:>9}",
        "fault",
        "config",
        "ttc",
        "avoided",
        "Δ",
        "FA st1",
        "FA AEB",
        "corrupted",
        "rejected",
        "Fault",
        "lamp/s",
        "found ms"
    );
    for r in rows {
        let clean = rows.iter().find(|c| {
            c.kind == "none"
                && c.sensor_set == r.sensor_set
                && c.system == r.system
                && c.ttc_threshold_s == r.ttc_threshold_s
        });
        let delta = clean.map_or(0.0, |c| r.avoided_pct - c.avoided_pct);
        let ttc = r
            .ttc_threshold_s
            .map_or("AEB".to_owned(), |t| format!("{t} s"));
        let _ = writeln!(
            s,
            "{:<32} {:<6} {:>7} {:>8.2} {:>+8.2} {:>8.1} {:>8.1} {:>10} {:>10} {:>8} {:>7} {:>9}",
            r.fault,
            r.sensor_set.name(),
            ttc,
            r.avoided_pct,
            delta,
            r.partial_per_1000,
            r.aeb_per_1000,
            r.corrupted,
            r.rejected,
            r.cases_with_fault_state,
            r.lamp_changes_worst_1s,
            r.speed_detection_max_ms
                .map_or("-".to_owned(), |m| format!("{m:.0}"))
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;
    use crate::studies::faults::FAULTS_TOML;

    /// The shipped sweep on two scenarios and a few speeds, with four of its faults.
    fn small() -> Config {
        let text = FAULTS_TOML
            .lines()
            .map(|l| match l {
                l if l.starts_with("car = ") => "car = { ego_kph = [40.0], opp_kph = [30.0] }",
                l if l.starts_with("bicycle = ") => {
                    "bicycle = { ego_kph = [40.0], opp_kph = [15.0] }"
                }
                l if l.starts_with("[families]") => "[families]\nscenarios = [2, 21]",
                l => l,
            })
            .collect::<Vec<_>>()
            .join("\n")
            + "\n[variations.car]\nopp_kph = [30.0]\nego_kph = [30.0, 50.0]\nimpact_pct = [25.0, 50.0]\n\
               [variations.bicycle]\nopp_kph = [15.0]\nego_kph = [40.0]\nimpact_pct = [50.0]\n";
        let mut cfg = Config::from_toml(&text).unwrap();
        let f = cfg.faults.as_mut().unwrap();
        f.drop_p.clear();
        f.delay_p.clear();
        f.duplicate_p.clear();
        f.bit_flip_p = vec![0.1];
        f.silence_ms = vec![2000];
        f.silence_messages = vec!["sensor_list".into(), "ego_motion".into()];
        f.frozen_counter.clear();
        f.frozen_speed = false;
        f.actuator_dead = true;
        cfg
    }

    #[test]
    fn the_shipped_sweep_has_every_kind_and_no_other() {
        let cfg = Config::from_toml(FAULTS_TOML).unwrap();
        let mut kinds: Vec<&str> = cfg
            .faults
            .unwrap()
            .settings()
            .iter()
            .map(|s| s.kind)
            .collect();
        kinds.dedup();
        assert_eq!(kinds, KINDS);
    }

    #[test]
    fn a_row_reads_back_as_written_and_an_unknown_kind_is_named() {
        let row = FaultRow {
            fault: "silence sensor_list 500 ms".into(),
            kind: "silence",
            message: Some("sensor_list"),
            value: Some(500.0),
            sensor_set: SensorSet::Mid,
            system: System::TwoStage,
            ttc_threshold_s: Some(1.5),
            cases: 3,
            avoided_pct: 50.0,
            sev_ego_pct: 1.0,
            sev_opp_pct: 2.0,
            encounters: 4,
            partial_activations: 1,
            aeb_activations: 0,
            partial_per_1000: 250.0,
            aeb_per_1000: 0.0,
            frames: 9,
            corrupted: 0,
            crc_rejected: 0,
            rejected: 0,
            cases_with_fault_state: 0,
            aeb_without_sensor: 0,
            lamp_changes_worst_1s: 2,
            speed_frozen_cases: 3,
            speed_departed_cases: 3,
            speed_detected_cases: 2,
            speed_detection_max_ms: Some(310.0),
            speed_detection_mean_ms: Some(300.0),
            speed_detection_after_departure_max_ms: Some(180.0),
        };
        let text = serde_json::to_string(&row).unwrap();
        assert_eq!(serde_json::from_str::<FaultRow>(&text).unwrap(), row);
        let bad = text.replace("\"silence\"", "\"melt\"");
        let e = serde_json::from_str::<FaultRow>(&bad).unwrap_err();
        assert!(e.to_string().contains("`melt` is not a fault kind"), "{e}");
        let bad = text.replace("\"sensor_list\"", "\"radio\"");
        let e = serde_json::from_str::<FaultRow>(&bad).unwrap_err();
        assert!(e.to_string().contains("`radio` is not a message"), "{e}");
    }

    #[test]
    fn each_fault_costs_what_the_fail_safe_rules_say_and_no_corrupted_frame_gets_through() {
        let cfg = small();
        let f = cfg.faults.clone().unwrap();
        let report = run(&cfg, &f, cfg.families.as_ref(), &|_| ()).unwrap();
        let rows = |fault: &str| -> Vec<&FaultRow> {
            report.rows.iter().filter(|r| r.fault == fault).collect()
        };
        let aeb = |fault: &str| {
            *rows(fault)
                .iter()
                .find(|r| r.system == System::Aeb)
                .unwrap()
        };
        assert_eq!(
            report.rows.len(),
            5 * 4,
            "5 settings × the mid set's 4 configurations"
        );
        assert!(report.every_corrupted_frame_rejected && report.no_aeb_without_sensor);
        for r in rows("none") {
            assert_eq!((r.rejected, r.cases_with_fault_state), (0, 0), "{r:?}");
            assert!(r.encounters > 0 && r.frames > 0);
        }
        let flips = rows("bit_flip 10 %");
        assert!(flips
            .iter()
            .all(|r| r.corrupted > 0 && r.corrupted == r.crc_rejected));
        // A braking AEB holds through a 2 s loss of its sensor list or of the ego state: the
        // AEB alone avoids what it avoids without the fault.
        let clean = aeb("none").avoided_pct;
        assert!(clean > 0.0);
        assert_eq!(aeb("silence sensor_list 2000 ms").avoided_pct, clean);
        assert_eq!(aeb("silence ego_motion 2000 ms").avoided_pct, clean);
        // A dead actuator avoids nothing, and the controller says so.
        for r in rows("actuator_dead") {
            assert_eq!(r.avoided_pct, 0.0, "{r:?}");
            assert!(r.cases_with_fault_state > 0);
        }
    }
}
