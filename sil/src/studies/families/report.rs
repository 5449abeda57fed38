//! What the controller did in the encounters that must not brake: per family and
//! configuration, how often each stage fired, stage 1 by source, how long and how much it
//! braked, whether braking caused a contact, and the worst cases as `sil run` commands.

use crate::engine::CaseResult;
use crate::model::config::{SensorSet, System, SystemConfig};
use crate::model::scenarios::{Case, Encounter};
use crate::report::names::{self, Name};
use crate::studies::families::bound::Observable;
use crate::studies::families::Family;
use serde::{Deserialize, Deserializer, Serialize};
use std::fmt::Write as _;

/// The cases shown per row, worst first (largest speed lost).
pub const WORST_SHOWN: usize = 3;

/// The modes a row is run in: `paper` (the paper's controller) and `improved` (with the
/// stop-aware prediction).
pub const MODES: [&str; 2] = ["paper", "improved"];

/// The family of a row over every family at once (the fault sweep's rows).
pub const ALL_FAMILIES: &str = "all";

/// A mode's name read back: one of [`MODES`].
fn mode_name<'de, D: Deserializer<'de>>(d: D) -> Result<Name, D::Error> {
    names::one_of(d, MODES, "mode")
}

/// A family's name read back: one of [`Family::ALL`]'s, or [`ALL_FAMILIES`].
fn family_name<'de, D: Deserializer<'de>>(d: D) -> Result<Name, D::Error> {
    let known = Family::ALL.map(Family::name);
    names::one_of(d, known.into_iter().chain([ALL_FAMILIES]), "family")
}

/// Stage 1's activations by where its critical object came from when it first fired.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct BySource {
    /// V2X only.
    pub v2x: u64,
    /// Onboard sensors only.
    pub sensor: u64,
    /// Both (a fused track).
    pub fused: u64,
}

/// One case of a row, to replay.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Worst {
    /// Ego speed lost (km/h).
    pub speed_lost_kph: f64,
    /// Time braked (s).
    pub brake_s: f64,
    /// The `sil run` command that replays it.
    pub command: String,
}

/// One family × configuration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FamilyRow {
    /// `paper`: the paper's controller; `improved`: with the stop-aware prediction.
    #[serde(deserialize_with = "mode_name")]
    pub mode: Name,
    /// `gap`, `yield`.
    #[serde(deserialize_with = "family_name")]
    pub family: Name,
    /// The 2-stage systems' V2X profile (`ideal`, `urban`, `urban (GNSS σ 0.5 m)`, …).
    pub v2x: String,
    /// `min`, `mid`, `prem`.
    pub sensor_set: SensorSet,
    /// `aeb`, `two_stage`.
    pub system: System,
    /// Stage 1's threshold (s), `null` for the AEB alone.
    pub ttc_threshold_s: Option<f64>,
    /// Encounters run.
    pub encounters: u64,
    /// Encounters in which stage 1 fired.
    pub partial_activations: u64,
    /// Encounters in which the AEB fired.
    pub aeb_activations: u64,
    /// Stage 1's activations per 1,000 encounters.
    pub partial_per_1000: f64,
    /// The AEB's activations per 1,000 encounters.
    pub aeb_per_1000: f64,
    /// Stage 1's activations by source.
    pub partial_by_source: BySource,
    /// Encounters that ended in contact (only braking can cause one: unbraked, none does).
    pub contacts: u64,
    /// Mean time braked over the encounters with an activation (s).
    pub mean_brake_s: Option<f64>,
    /// Mean ego speed lost over the encounters with an activation (km/h).
    pub mean_speed_lost_kph: Option<f64>,
    /// The worst encounters, most speed lost first.
    pub worst: Vec<Worst>,
    /// The activations among the encounters whose braking was observable by the paper
    /// mode's trigger ([`crate::studies::families::bound`]; every encounter of a family
    /// without yielding); absent where it was not computed (the fault sweep's rows).
    #[serde(flatten, default, skip_serializing_if = "Option::is_none")]
    pub observable: Option<Observable>,
}

impl FamilyRow {
    /// The row's configuration (its label is Table V's).
    pub fn config(&self) -> SystemConfig {
        SystemConfig {
            sensor_set: self.sensor_set,
            system: self.system,
            ttc_threshold_s: self.ttc_threshold_s,
        }
    }
}

/// The `sil run` command of one case under `sys` (in the improved mode, run it with a
/// `--config` that sets `[controller] stop_aware = true`).
pub fn replay_command(case: &Case, sys: &SystemConfig) -> String {
    let v = &case.variation;
    let encounter = match case.encounter {
        Encounter::Paper => "paper".to_owned(),
        Encounter::Gap { pet_s } => format!("gap:{pet_s}"),
        Encounter::Yield {
            decel_mps2,
            stop_gap_m,
        } => format!("yield:{decel_mps2}:{stop_gap_m}"),
        Encounter::Clutter { pet_s } => format!("clutter:{pet_s}"),
        Encounter::ParkedOncoming { gap_m, meet_s } => format!("parked_oncoming:{gap_m}:{meet_s}"),
        Encounter::Attack { kind, pet_s } => format!("attack:{}:{pet_s}", kind.name()),
    };
    let mut cmd = format!(
        "sil run --scenario {} --ego-kph {} --opp-kph {} --impact-pct {} --encounter {encounter} --sensor {} --system {}",
        case.scenario.id,
        v.ego_kph,
        v.opp_kph,
        v.impact_pct,
        sys.sensor_set.name(),
        sys.system.name()
    );
    if let (System::TwoStage, Some(t)) = (sys.system, sys.ttc_threshold_s) {
        let _ = write!(cmd, " --ttc {t}");
    }
    cmd
}

/// The row of `family` under `sys` in `mode` from its results; `slot_s` is the slot length.
pub fn row(
    mode: &'static str,
    family: &'static str,
    sys: &SystemConfig,
    results: &[CaseResult],
    slot_s: f64,
) -> FamilyRow {
    let n = results.len() as u64;
    let mut by = BySource::default();
    let (mut partial, mut aeb, mut contacts) = (0u64, 0u64, 0u64);
    let mut activated: Vec<(f64, f64, &CaseResult)> = Vec::new();
    for r in results {
        let o = &r.outcome;
        if o.partial_trigger_s.is_some() {
            partial += 1;
            match o.partial_source.map(|s| (s.v2x, s.sensor)) {
                Some((true, true)) => by.fused += 1,
                Some((false, true)) => by.sensor += 1,
                _ => by.v2x += 1,
            }
        }
        aeb += u64::from(o.emergency_trigger_s.is_some());
        contacts += u64::from(o.crashed());
        if o.partial_trigger_s.is_some() || o.emergency_trigger_s.is_some() {
            let lost = (r.case.variation.ego_kph / 3.6 - o.end_speed).max(0.0) * 3.6;
            activated.push((lost, f64::from(o.braking_slots) * slot_s, r));
        }
    }
    let mean = |f: &dyn Fn(&(f64, f64, &CaseResult)) -> f64| {
        (!activated.is_empty())
            .then(|| activated.iter().map(f).sum::<f64>() / activated.len() as f64)
    };
    let mean_speed_lost_kph = mean(&|a| a.0);
    let mean_brake_s = mean(&|a| a.1);
    activated.sort_by(|a, b| b.0.total_cmp(&a.0));
    let per_1000 = |k: u64| {
        if n == 0 {
            0.0
        } else {
            1000.0 * k as f64 / n as f64
        }
    };
    FamilyRow {
        mode,
        family,
        v2x: "ideal".to_owned(),
        sensor_set: sys.sensor_set,
        system: sys.system,
        ttc_threshold_s: sys.ttc_threshold_s,
        encounters: n,
        partial_activations: partial,
        aeb_activations: aeb,
        partial_per_1000: per_1000(partial),
        aeb_per_1000: per_1000(aeb),
        partial_by_source: by,
        contacts,
        mean_brake_s,
        mean_speed_lost_kph,
        worst: activated
            .iter()
            .take(WORST_SHOWN)
            .map(|(lost, brake_s, r)| Worst {
                speed_lost_kph: *lost,
                brake_s: *brake_s,
                command: replay_command(&r.case, sys),
            })
            .collect(),
        observable: None,
    }
}

/// One configuration's side of the trade in one mode: its false activations over all
/// families and its Table V KPIs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Trade {
    /// `paper` or `improved`.
    #[serde(deserialize_with = "mode_name")]
    pub mode: Name,
    /// Table V's label (`min - 1.5 s`).
    pub configuration: String,
    /// Encounters over all families.
    pub encounters: u64,
    /// Stage 1's false activations per 1,000 encounters.
    pub partial_per_1000: f64,
    /// The AEB's false activations per 1,000 encounters.
    pub aeb_per_1000: f64,
    /// Table V: avoided crashes (%).
    pub avoided_pct: f64,
    /// Table V: ego severity (%, mean of scenario means).
    pub sev_ego_pct: f64,
    /// Table V: opponent severity (%).
    pub sev_opp_pct: f64,
}

/// The trade row of `sys` in `mode`: `rows` are its family rows, `table_v` its Table V KPIs.
pub fn trade(
    mode: &'static str,
    sys: &SystemConfig,
    rows: &[&FamilyRow],
    table_v: &crate::report::kpi::Aggregate,
) -> Trade {
    let n: u64 = rows.iter().map(|r| r.encounters).sum();
    let per_1000 = |k: u64| {
        if n == 0 {
            0.0
        } else {
            1000.0 * k as f64 / n as f64
        }
    };
    Trade {
        mode,
        configuration: sys.label(),
        encounters: n,
        partial_per_1000: per_1000(rows.iter().map(|r| r.partial_activations).sum()),
        aeb_per_1000: per_1000(rows.iter().map(|r| r.aeb_activations).sum()),
        avoided_pct: table_v.avoided_pct,
        sev_ego_pct: table_v.sev_ego_pct,
        sev_opp_pct: table_v.sev_opp_pct,
    }
}

/// Both sides of the trade, paper mode beside improved mode, a line per configuration
/// (`trades` in pairs: paper, improved).
pub fn trade_table(trades: &[Trade]) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{:<14} | {:>17} | {:>17} | {:>15} | {:>13} | {:>13}",
        "configuration",
        "stage 1 /1000 p/i",
        "AEB /1000 p/i",
        "avoided % p/i",
        "sev. ego p/i",
        "sev. opp p/i"
    );
    for pair in trades.chunks(2) {
        let [p, i] = pair else { continue };
        let _ = writeln!(
            out,
            "{:<14} | {:>8.2} {:>8.2} | {:>8.2} {:>8.2} | {:>7.2} {:>7.2} | {:>6.2} {:>6.2} | {:>6.2} {:>6.2}",
            p.configuration,
            p.partial_per_1000,
            i.partial_per_1000,
            p.aeb_per_1000,
            i.aeb_per_1000,
            p.avoided_pct,
            i.avoided_pct,
            p.sev_ego_pct,
            i.sev_ego_pct,
            p.sev_opp_pct,
            i.sev_opp_pct
        );
    }
    out
}

/// The JSON of `sil false-activations --json`.
#[derive(Debug, Serialize, Deserialize)]
pub struct FamilyReport {
    /// Every mode × family × configuration.
    pub rows: Vec<FamilyRow>,
    /// Per mode and configuration, the false activations beside Table V.
    pub trade: Vec<Trade>,
}

/// The second line of a yielding row: its activations split into observable (the braking
/// was observable by the paper mode's trigger) and unobservable ones (the family's floor).
fn observable_line(r: &FamilyRow) -> Option<String> {
    let o = r.observable.as_ref().filter(|_| r.family == "yield")?;
    Some(format!(
        "{:<8} {:<6} {:<14} |   observable: {:>5} enc. (AEB {:>5}) | stage 1 {:>5} ({:.2} /1000), unobservable {:>5} | AEB {:>5} ({:.2} /1000), unobservable {:>5}",
        "",
        "",
        "",
        o.observable_encounters,
        o.observable_aeb_encounters,
        o.observable_partial_activations,
        o.observable_partial_per_1000,
        r.partial_activations.saturating_sub(o.observable_partial_activations),
        o.observable_aeb_activations,
        o.observable_aeb_per_1000,
        r.aeb_activations.saturating_sub(o.observable_aeb_activations)
    ))
}

/// The table `sil false-activations` prints, one line per row, then each row's worst case.
pub fn table(rows: &[FamilyRow]) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{:<8} {:<6} {:<14} | {:>10} | {:>8} {:>8} | {:>8} {:>8} | {:>16} | {:>8} | {:>7} {:>8}",
        "mode",
        "family",
        "configuration",
        "encounters",
        "stage 1",
        "/1000",
        "AEB",
        "/1000",
        "v2x/sensor/fused",
        "contacts",
        "brake s",
        "lost kph"
    );
    for r in rows {
        let label = r.config().label();
        let f = |v: Option<f64>| v.map_or("-".to_owned(), |x| format!("{x:.2}"));
        let _ = writeln!(
            out,
            "{:<8} {:<6} {:<14} | {:>10} | {:>8} {:>8.2} | {:>8} {:>8.2} | {:>16} | {:>8} | {:>7} {:>8}",
            r.mode,
            r.family,
            label,
            r.encounters,
            r.partial_activations,
            r.partial_per_1000,
            r.aeb_activations,
            r.aeb_per_1000,
            format!(
                "{}/{}/{}",
                r.partial_by_source.v2x, r.partial_by_source.sensor, r.partial_by_source.fused
            ),
            r.contacts,
            f(r.mean_brake_s),
            f(r.mean_speed_lost_kph)
        );
        if let Some(line) = observable_line(r) {
            let _ = writeln!(out, "{line}");
        }
    }
    let worst: Vec<&FamilyRow> = rows.iter().filter(|r| !r.worst.is_empty()).collect();
    if !worst.is_empty() {
        let _ = writeln!(out, "\nworst encounter per row (speed lost, time braked):");
        for r in worst {
            let w = &r.worst[0];
            let _ = writeln!(
                out,
                "{:<8} {:<6} {:<14} {:>6.2} km/h {:>5.2} s  {}",
                r.mode,
                r.family,
                r.config().label(),
                w.speed_lost_kph,
                w.brake_s,
                w.command
            );
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{SensorSet, System};
    use crate::engine::run_all;
    use crate::studies::families::Family;

    #[test]
    fn rows_count_activations_sources_and_worst_cases() {
        let mut cfg = crate::config::Config::families_default();
        let fam = cfg.families.as_mut().unwrap();
        fam.scenarios = Some(vec![1]);
        fam.car.ego_kph = vec![60.0];
        fam.car.opp_kph = vec![30.0];
        let fam = fam.clone();
        let two_stage = SystemConfig {
            sensor_set: SensorSet::Mid,
            system: System::TwoStage,
            ttc_threshold_s: Some(2.0),
        };
        let aeb = SystemConfig {
            system: System::Aeb,
            ttc_threshold_s: None,
            ..two_stage
        };
        let cases = fam.cases(&cfg, Family::Yield);
        assert_eq!(cases.len(), 9);
        let runs = run_all(&cfg, &[two_stage, aeb], &cases, &|_| {}).unwrap();
        let r = row(
            "paper",
            "yield",
            &two_stage,
            &runs[0].results,
            cfg.world.slot_s,
        );
        assert_eq!((r.mode, r.family, r.encounters), ("paper", "yield", 9));
        let fired = runs[0]
            .results
            .iter()
            .filter(|c| c.outcome.partial_trigger_s.is_some())
            .count() as u64;
        assert_eq!(r.partial_activations, fired);
        let s = r.partial_by_source;
        assert_eq!(s.v2x + s.sensor + s.fused, fired);
        assert!((r.partial_per_1000 - 1000.0 * fired as f64 / 9.0).abs() < 1e-9);
        assert!(r.worst.len() <= WORST_SHOWN);
        assert!(r
            .worst
            .windows(2)
            .all(|w| w[0].speed_lost_kph >= w[1].speed_lost_kph));
        assert!(fired > 0, "yielding opponents at 2 s fire stage 1");
        let w = r.worst.first().expect("a worst case among the activations");
        assert!(w.command.contains("--encounter yield:") && w.command.ends_with("--ttc 2"));
        let a = row("paper", "yield", &aeb, &runs[1].results, cfg.world.slot_s);
        assert_eq!(a.partial_activations, 0, "the AEB alone has no stage 1");
        assert_eq!(a.ttc_threshold_s, None);
        let json = serde_json::to_value(FamilyReport {
            rows: vec![r, a],
            trade: Vec::new(),
        })
        .unwrap();
        for key in [
            "mode",
            "family",
            "sensor_set",
            "system",
            "ttc_threshold_s",
            "encounters",
            "partial_activations",
            "aeb_activations",
        ] {
            assert!(json["rows"][0].get(key).is_some(), "{key}");
        }
        assert!(json["rows"][1]["ttc_threshold_s"].is_null());
        assert!(table(&[]).starts_with("mode     family"));
        // The trade: false activations over the rows given, Table V beside them.
        let kpi = crate::report::kpi::aggregate(&[]);
        let none: Vec<&FamilyRow> = Vec::new();
        let t = trade("paper", &two_stage, &none, &kpi);
        assert_eq!(
            (t.encounters, t.partial_per_1000, t.configuration.as_str()),
            (0, 0.0, "mid - 2 s")
        );
        let r2 = row(
            "improved",
            "yield",
            &two_stage,
            &runs[0].results,
            cfg.world.slot_s,
        );
        let t = trade("improved", &two_stage, &[&r2, &r2], &kpi);
        assert_eq!(t.encounters, 18);
        assert!((t.partial_per_1000 - r2.partial_per_1000).abs() < 1e-9);
        let text = trade_table(&[t.clone(), t]);
        assert_eq!(text.lines().count(), 2, "{text}");
        // Without the split a row's JSON has no new field; with it, the same text plus the
        // split's fields.
        let plain = serde_json::to_string_pretty(&r2).unwrap();
        assert!(!plain.contains("observable"));
        let mut split = r2.clone();
        split.observable = Some(Observable {
            observable_encounters: 7,
            observable_aeb_encounters: 8,
            observable_partial_activations: 1,
            observable_aeb_activations: 0,
            observable_partial_per_1000: 1000.0 / 7.0,
            observable_aeb_per_1000: 0.0,
        });
        let with = serde_json::to_string_pretty(&split).unwrap();
        // Line by line, apart from the comma the last old field gains.
        let bare = |t: &str| -> Vec<String> {
            t.lines()
                .filter(|l| !l.trim_start().starts_with("\"observable_"))
                .map(|l| l.trim_end_matches(',').to_owned())
                .collect()
        };
        assert_eq!(bare(&with), bare(&plain));
        assert!(with.len() > plain.len() + 100);
        let back: FamilyRow = serde_json::from_str(&with).unwrap();
        assert_eq!(back, split);
        let back: FamilyRow = serde_json::from_str(&plain).unwrap();
        assert_eq!(back, r2);
        // The yielding row's second line: observable and unobservable activations.
        split.worst.clear();
        let lines = table(&[split.clone()]);
        assert_eq!(lines.lines().count(), 3, "{lines}");
        let second = lines.lines().nth(2).unwrap();
        assert!(
            second.contains("observable:     7 enc. (AEB     8)"),
            "{second}"
        );
        let unobs = r2.partial_activations - 1;
        assert!(
            second.contains(&format!("unobservable {unobs:>5} | AEB")),
            "{second}"
        );
    }
}
