//! What runs are turned into: KPIs and severities ([`kpi`]), the reproduction report (our
//! Table V beside the paper's, per-scenario KPIs, step timing), the timeline of one case
//! ([`timeline`]), the SVG drawings ([`plot`]) and the fixed-point controller back to back
//! with the `f32` one ([`b2b`]); the HTML primitives of the report pages ([`html`]) and the
//! page of one case ([`case_page`], `sil run --html`).

pub mod attribution;
pub mod case_page;
pub mod drawing;
pub mod html;
pub mod kpi;
pub mod names;
pub mod plot;
pub mod timeline;

use crate::engine::{BusStats, ConfigRun};
use crate::link::timing::{Histogram, TimingSummary};
use crate::model::config::{ConfigError, SensorSet, SimConfig, System, SystemConfig};
use crate::report::kpi::{aggregate, ScenarioKpi};
use crate::report::names::Name;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

/// Tolerance of the acceptance target on avoided crashes (points).
pub const AVOIDED_TOLERANCE: f64 = 2.0;
/// Tolerance of the acceptance target on each severity (points).
pub const SEVERITY_TOLERANCE: f64 = 0.5;

/// The paper's KPIs of one configuration.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PaperKpi {
    /// Avoided crashes (%).
    pub avoided_pct: f64,
    /// Sev. ego (%).
    pub sev_ego_pct: f64,
    /// Sev. opp (%).
    pub sev_opp_pct: f64,
}

/// The paper's Table V (shared reference `table5_paper.csv`), keyed by configuration.
const PAPER: [(SensorSet, Option<f64>, PaperKpi); 12] = {
    const fn k(avoided_pct: f64, sev_ego_pct: f64, sev_opp_pct: f64) -> PaperKpi {
        PaperKpi {
            avoided_pct,
            sev_ego_pct,
            sev_opp_pct,
        }
    }
    use SensorSet::{Mid, Min, Prem};
    [
        (Min, None, k(38.97, 5.74, 7.84)),
        (Mid, None, k(61.75, 3.45, 4.90)),
        (Prem, None, k(64.48, 3.34, 4.70)),
        (Min, Some(2.0), k(100.0, 0.0, 0.0)),
        (Mid, Some(2.0), k(100.0, 0.0, 0.0)),
        (Prem, Some(2.0), k(100.0, 0.0, 0.0)),
        (Min, Some(1.5), k(96.83, 0.16, 0.30)),
        (Mid, Some(1.5), k(98.87, 0.05, 0.09)),
        (Prem, Some(1.5), k(98.87, 0.05, 0.09)),
        (Min, Some(1.25), k(87.47, 0.80, 1.38)),
        (Mid, Some(1.25), k(92.41, 0.46, 0.78)),
        (Prem, Some(1.25), k(92.41, 0.46, 0.78)),
    ]
};

/// The paper's figures for a configuration, if Table V has it.
pub fn paper_kpi(sys: &SystemConfig) -> Option<PaperKpi> {
    let ttc = match sys.system {
        System::Aeb => None,
        System::TwoStage => sys.ttc_threshold_s,
    };
    PAPER
        .iter()
        .find(|(s, t, _)| *s == sys.sensor_set && *t == ttc)
        .map(|(_, _, k)| *k)
}

/// One row of the report.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// Onboard sensor set.
    #[serde(deserialize_with = "crate::report::names::sensor_set")]
    pub sensor_set: Name,
    /// System.
    #[serde(deserialize_with = "crate::report::names::system")]
    pub system: Name,
    /// Stage 1's threshold (s), `null` for AEB.
    pub ttc_threshold_s: Option<f64>,
    /// Avoided crashes, pooled (%).
    pub avoided_pct: f64,
    /// Sev. ego, mean of scenario means (%).
    pub sev_ego_pct: f64,
    /// Sev. opp, mean of scenario means (%).
    pub sev_opp_pct: f64,
    /// Sev. ego pooled over cases (%).
    pub sev_ego_pooled_pct: f64,
    /// Sev. opp pooled over cases (%).
    pub sev_opp_pooled_pct: f64,
    /// Crashes (count).
    pub crashes: usize,
    /// Cases cut off by the time cap (count; 0 expected).
    pub capped: usize,
    /// The paper's figures.
    pub paper: Option<PaperKpi>,
    /// Per scenario.
    pub per_scenario: Vec<ScenarioKpi>,
    /// Step timing of this configuration (absent when timing is off or stripped).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub timing: Option<TimingSummary>,
}

impl Row {
    /// Whether the row meets the acceptance target (true when the paper has no figures).
    pub fn within_tolerance(&self) -> bool {
        self.paper.is_none_or(|p| {
            (self.avoided_pct - p.avoided_pct).abs() <= AVOIDED_TOLERANCE
                && (self.sev_ego_pct - p.sev_ego_pct).abs() <= SEVERITY_TOLERANCE
                && (self.sev_opp_pct - p.sev_opp_pct).abs() <= SEVERITY_TOLERANCE
        })
    }

    /// The configuration's label.
    pub fn label(&self) -> String {
        match self.ttc_threshold_s {
            Some(t) => format!("{} - {} s", self.sensor_set, t),
            None => format!("{} - AEB", self.sensor_set),
        }
    }
}

/// Timing over all configurations.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct OverallTiming {
    /// Wall time of the whole run (s).
    pub wall_s: f64,
    /// Steps timed.
    pub steps: u64,
    /// Median (ns).
    pub step_ns_p50: u64,
    /// 99th percentile (ns).
    pub step_ns_p99: u64,
    /// Longest (ns).
    pub step_ns_max: u64,
    /// Budget (ns).
    pub budget_ns: u64,
    /// Steps over the budget.
    pub budget_violations: u64,
    /// Slots simulated (each a controller cycle, stepped or skipped as idle).
    pub simulated_steps: u64,
    /// Wall time per simulated slot, the whole world included (ns).
    pub wall_ns_per_step: f64,
    /// Controller steps run: the simulated slots less those skipped as idle (counted while
    /// steps are timed; 0 with timing off).
    pub stepped: u64,
    /// One step in this many was timed.
    pub sample_every: u64,
    /// Worker threads.
    pub threads: usize,
}

/// The whole report of `sil reproduce`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Report {
    /// Cases per configuration.
    pub cases_per_configuration: usize,
    /// One row per configuration.
    pub rows: Vec<Row>,
    /// Step timing (absent when stripped).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub timing: Option<OverallTiming>,
    /// The same configurations over CAN, against this direct run (`reproduce --can` only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub can: Option<CanComparison>,
    /// The V2X profile of the 2-stage rows (`reproduce --v2x` only; absent: the ideal V2X).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub v2x: Option<String>,
    /// Every 2-stage case with and without V2X (`reproduce --v2x` with attribution only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub attribution: Option<crate::report::attribution::Attribution>,
}

/// One configuration over CAN: its KPIs and their differences to the direct run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CanRow {
    /// Onboard sensor set.
    #[serde(deserialize_with = "crate::report::names::sensor_set")]
    pub sensor_set: Name,
    /// System.
    #[serde(deserialize_with = "crate::report::names::system")]
    pub system: Name,
    /// Stage 1's threshold (s), `null` for AEB.
    pub ttc_threshold_s: Option<f64>,
    /// Avoided crashes over CAN (%).
    pub avoided_pct: f64,
    /// Sev. ego over CAN (%).
    pub sev_ego_pct: f64,
    /// Sev. opp over CAN (%).
    pub sev_opp_pct: f64,
    /// CAN − direct, avoided crashes (points).
    pub diff_avoided_pts: f64,
    /// CAN − direct, sev. ego (points).
    pub diff_sev_ego_pts: f64,
    /// CAN − direct, sev. opp (points).
    pub diff_sev_opp_pts: f64,
    /// The largest of the three, absolute (points).
    pub max_abs_diff_pts: f64,
    /// Cases whose outcome (crash or not) differs from the direct run.
    pub cases_flipped: usize,
    /// The bus over all cases of the configuration.
    pub bus: BusStats,
}

impl CanRow {
    fn label(&self) -> String {
        match self.ttc_threshold_s {
            Some(t) => format!("{} - {} s", self.sensor_set, t),
            None => format!("{} - AEB", self.sensor_set),
        }
    }
}

/// `reproduce --can`: every configuration over the bus against the direct run, to show
/// that the database's quantisation does not change the results materially.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CanComparison {
    /// The largest absolute KPI difference of any row (points).
    pub max_abs_diff_pts: f64,
    /// Wall time of the CAN run (s; absent when stripped).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wall_s: Option<f64>,
    /// One row per configuration, in the direct report's order.
    pub rows: Vec<CanRow>,
}

impl CanComparison {
    /// Compares the CAN runs (same configurations and cases, same order) with the direct
    /// report and its runs.
    pub fn new(
        direct: &Report,
        direct_runs: &[ConfigRun],
        can_runs: &[ConfigRun],
        wall_s: f64,
    ) -> Self {
        let rows: Vec<CanRow> = direct
            .rows
            .iter()
            .zip(direct_runs)
            .zip(can_runs)
            .map(|((d, dr), cr)| can_row(d, dr, cr))
            .collect();
        CanComparison {
            max_abs_diff_pts: rows.iter().map(|r| r.max_abs_diff_pts).fold(0.0, f64::max),
            wall_s: Some(wall_s),
            rows,
        }
    }

    /// Whether no frame was rejected and nothing lost on any bus.
    pub fn buses_clean(&self) -> bool {
        self.rows.iter().all(|r| r.bus.clean())
    }

    /// The table: per configuration, the KPIs over CAN and their differences to direct.
    pub fn table(&self) -> String {
        let mut s =
            String::from("Over CAN (DBC quantisation) vs direct, CAN − direct in points:\n");
        let _ = writeln!(
            s,
            "{:<13} | {:>15} | {:>15} | {:>15} | {:>7} | {:>9} | {:>8} | {:>4}",
            "config", "avoided", "sev. ego", "sev. opp", "max |Δ|", "flipped", "frames", "rej."
        );
        for r in &self.rows {
            let _ = writeln!(
                s,
                "{:<13} | {:>6.2} {:>+8.3} | {:>6.2} {:>+8.3} | {:>6.2} {:>+8.3} | {:>7.3} | {:>9} | {:>7.1}M | {:>4}",
                r.label(),
                r.avoided_pct,
                r.diff_avoided_pts,
                r.sev_ego_pct,
                r.diff_sev_ego_pts,
                r.sev_opp_pct,
                r.diff_sev_opp_pts,
                r.max_abs_diff_pts,
                r.cases_flipped,
                r.bus.frames as f64 / 1e6,
                r.bus.rejected_frames + r.bus.lost
            );
        }
        let _ = writeln!(s, "largest difference: {:.3} points", self.max_abs_diff_pts);
        if let Some(w) = self.wall_s {
            let _ = writeln!(s, "CAN run wall {w:.2} s");
        }
        s
    }
}

fn can_row(direct: &Row, direct_run: &ConfigRun, can_run: &ConfigRun) -> CanRow {
    let can = row_of(can_run, false);
    let diffs = [
        can.avoided_pct - direct.avoided_pct,
        can.sev_ego_pct - direct.sev_ego_pct,
        can.sev_opp_pct - direct.sev_opp_pct,
    ];
    let flipped = direct_run
        .results
        .iter()
        .zip(&can_run.results)
        .filter(|(d, c)| d.outcome.crashed() != c.outcome.crashed())
        .count();
    CanRow {
        sensor_set: can.sensor_set,
        system: can.system,
        ttc_threshold_s: can.ttc_threshold_s,
        avoided_pct: can.avoided_pct,
        sev_ego_pct: can.sev_ego_pct,
        sev_opp_pct: can.sev_opp_pct,
        diff_avoided_pts: diffs[0],
        diff_sev_ego_pts: diffs[1],
        diff_sev_opp_pts: diffs[2],
        max_abs_diff_pts: diffs.iter().map(|d| d.abs()).fold(0.0, f64::max),
        cases_flipped: flipped,
        bus: can_run.bus().unwrap_or_default(),
    }
}

pub(crate) fn row_of(run: &ConfigRun, timed: bool) -> Row {
    let kpis: Vec<_> = run.results.iter().map(kpi::CaseKpi::from).collect();
    let a = aggregate(&kpis);
    Row {
        sensor_set: run.sys.sensor_set.name(),
        system: run.sys.system.name(),
        ttc_threshold_s: match run.sys.system {
            System::Aeb => None,
            System::TwoStage => run.sys.ttc_threshold_s,
        },
        avoided_pct: a.avoided_pct,
        sev_ego_pct: a.sev_ego_pct,
        sev_opp_pct: a.sev_opp_pct,
        sev_ego_pooled_pct: a.sev_ego_pooled_pct,
        sev_opp_pooled_pct: a.sev_opp_pooled_pct,
        crashes: kpis.iter().filter(|k| k.crashed).count(),
        capped: run.results.iter().filter(|r| r.outcome.capped).count(),
        paper: paper_kpi(&run.sys),
        per_scenario: a.per_scenario,
        timing: timed.then(|| run.timing.summary()),
    }
}

impl Report {
    /// Builds the report from the runs (in their order) and the wall time.
    pub fn new(cfg: &SimConfig, runs: &[ConfigRun], wall_s: f64) -> Report {
        let timed = cfg.timing.enabled;
        let mut all = Histogram::sampling(cfg.timing.budget_ns, cfg.timing.sample_every);
        for r in runs {
            all.merge(&r.timing);
        }
        let s = all.summary();
        let simulated: u64 = runs
            .iter()
            .flat_map(|r| r.results.iter())
            .map(|r| u64::from(r.outcome.steps))
            .sum();
        Report {
            cases_per_configuration: runs.first().map_or(0, |r| r.results.len()),
            rows: runs.iter().map(|r| row_of(r, timed)).collect(),
            timing: Some(OverallTiming {
                wall_s,
                steps: s.steps,
                step_ns_p50: s.step_ns_p50,
                step_ns_p99: s.step_ns_p99,
                step_ns_max: s.step_ns_max,
                budget_ns: s.budget_ns,
                budget_violations: s.budget_violations,
                simulated_steps: simulated,
                stepped: s.stepped,
                sample_every: s.sample_every,
                wall_ns_per_step: if simulated > 0 {
                    wall_s * 1e9 / simulated as f64
                } else {
                    0.0
                },
                threads: rayon::current_num_threads(),
            }),
            can: None,
            v2x: None,
            attribution: None,
        }
    }

    /// The report without anything measured on the host: the same bytes for any run.
    pub fn without_timing(&self) -> Report {
        let mut r = self.clone();
        r.timing = None;
        if let Some(c) = &mut r.can {
            c.wall_s = None;
        }
        for row in &mut r.rows {
            row.timing = None;
        }
        r
    }

    /// As pretty JSON (what `sil reproduce --json` writes).
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// The golden form of the report: [`Report::without_timing`] (every `timing` member and
    /// the CAN run's wall time dropped), keys sorted, one space of indent, no final newline.
    /// The same bytes for every run of the same code and configuration, and the form of the
    /// committed golden file.
    pub fn golden_json(&self) -> String {
        let value = serde_json::to_value(self.without_timing()).unwrap_or_default();
        canonical_json(&value)
    }

    /// Whether every row meets the acceptance target.
    pub fn all_within_tolerance(&self) -> bool {
        self.rows.iter().all(Row::within_tolerance)
    }

    /// The table: ours, the paper's, the difference, per KPI.
    pub fn table(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "Table V, {} cases per configuration (ours / paper / diff, %; sev. = mean of scenario means)",
            self.cases_per_configuration
        );
        let _ = writeln!(
            s,
            "{:<13} | {:>22} | {:>19} | {:>19} | {:>13} | {:<3}",
            "config", "avoided crashes", "sev. ego", "sev. opp", "pooled e/o", "tol"
        );
        let _ = writeln!(s, "{}", "-".repeat(104));
        for r in &self.rows {
            let _ = writeln!(s, "{}", row_line(r));
        }
        if let Some(p) = self.v2x.as_deref().filter(|p| *p != "ideal") {
            let _ = writeln!(
                s,
                "(2-stage rows under V2X profile {p}: `tol` compares with the paper's ideal V2X, \
                 OUT is the difference V2X as it arrives makes)"
            );
        }
        if let Some(t) = &self.timing {
            let _ = writeln!(
                s,
                "\nwall {:.2} s on {} threads, {} simulated slots ({:.1} ns wall per slot), \
                 {} controller steps",
                t.wall_s, t.threads, t.simulated_steps, t.wall_ns_per_step, t.stepped
            );
        }
        s
    }

    /// The timing budget table, per configuration and overall.
    pub fn timing_table(&self) -> String {
        let mut s = String::new();
        let Some(t) = &self.timing else {
            return s;
        };
        let _ = writeln!(
            s,
            "controller step on the host, budget {} ns, one step in {} timed:\n{:<13} | {:>10} | {:>8} | {:>8} | {:>9} | {:>10}",
            t.budget_ns, t.sample_every, "config", "steps", "p50 ns", "p99 ns", "max ns", "violations"
        );
        for r in &self.rows {
            if let Some(x) = &r.timing {
                let _ = writeln!(
                    s,
                    "{:<13} | {:>10} | {:>8} | {:>8} | {:>9} | {:>10}",
                    r.label(),
                    x.steps,
                    x.step_ns_p50,
                    x.step_ns_p99,
                    x.step_ns_max,
                    x.budget_violations
                );
            }
        }
        let _ = writeln!(
            s,
            "{:<13} | {:>10} | {:>8} | {:>8} | {:>9} | {:>10}",
            "all", t.steps, t.step_ns_p50, t.step_ns_p99, t.step_ns_max, t.budget_violations
        );
        s
    }
}

/// A JSON value with every object's keys sorted, one space of indent per level and no final
/// newline (what Python's `json.dumps(v, indent=1, sort_keys=True)` writes for ASCII text).
pub fn canonical_json(value: &serde_json::Value) -> String {
    use serde::Serialize as _;
    let sorted = sort_keys(value);
    let mut out = Vec::new();
    let fmt = serde_json::ser::PrettyFormatter::with_indent(b" ");
    let mut ser = serde_json::Serializer::with_formatter(&mut out, fmt);
    match sorted.serialize(&mut ser) {
        Ok(()) => String::from_utf8(out).unwrap_or_default(),
        Err(_) => String::new(),
    }
}

/// The value with the members of every object in key order (whatever map serde_json uses).
fn sort_keys(value: &serde_json::Value) -> serde_json::Value {
    match value {
        serde_json::Value::Object(map) => {
            let mut keys: Vec<&String> = map.keys().collect();
            keys.sort();
            serde_json::Value::Object(
                keys.into_iter()
                    .map(|k| (k.clone(), sort_keys(&map[k])))
                    .collect(),
            )
        }
        serde_json::Value::Array(items) => {
            serde_json::Value::Array(items.iter().map(sort_keys).collect())
        }
        other => other.clone(),
    }
}

fn triple(ours: f64, paper: Option<f64>, width: usize) -> String {
    match paper {
        Some(p) => format!("{ours:>6.2} {p:>6.2} {:>+w$.2}", ours - p, w = width),
        None => format!("{ours:>6.2} {:>6} {:>w$}", "-", "-", w = width),
    }
}

fn row_line(r: &Row) -> String {
    let p = r.paper;
    format!(
        "{:<13} | {} | {} | {} | {:>5.2} / {:>5.2} | {}",
        r.label(),
        triple(r.avoided_pct, p.map(|p| p.avoided_pct), 8),
        triple(r.sev_ego_pct, p.map(|p| p.sev_ego_pct), 5),
        triple(r.sev_opp_pct, p.map(|p| p.sev_opp_pct), 5),
        r.sev_ego_pooled_pct,
        r.sev_opp_pooled_pct,
        if r.within_tolerance() { "ok" } else { "OUT" }
    )
}

/// The defaults in force: the SIL configuration (without its scenario and configuration
/// lists, which the table shows) and the controller's parameters per system.
pub fn defaults_in_force(cfg: &SimConfig, systems: &[SystemConfig]) -> Result<String, ConfigError> {
    let mut shown = cfg.clone();
    shown.scenarios.clear();
    shown.configurations.clear();
    let mut s = String::from("SIL defaults in force (config/default.toml; none calibrated):\n");
    for line in shown.to_toml()?.lines() {
        if line != "scenarios = []" && line != "configurations = []" {
            s.push_str(line);
            s.push('\n');
        }
    }
    let _ = writeln!(
        s,
        "scenarios: {} blocks; configurations: {}",
        cfg.scenarios.len(),
        systems.len()
    );
    let _ = writeln!(
        s,
        "\ncontroller parameters: its defaults, except ego_length / ego_width = the car above, \
         partial.enabled = false for aeb rows and partial.ttc_threshold = the row's threshold \
         for two_stage rows:\n{}",
        toml::to_string(&controller::params::Params::default()).map_err(ConfigError::Write)?
    );
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(avoided_pct: f64, sev_ego_pct: f64, sev_opp_pct: f64) -> Row {
        let sys = SystemConfig {
            sensor_set: SensorSet::Mid,
            system: System::TwoStage,
            ttc_threshold_s: Some(1.25),
        };
        Row {
            sensor_set: "mid",
            system: "two_stage",
            ttc_threshold_s: Some(1.25),
            avoided_pct,
            sev_ego_pct,
            sev_opp_pct,
            sev_ego_pooled_pct: 0.0,
            sev_opp_pooled_pct: 0.0,
            crashes: 0,
            capped: 0,
            paper: paper_kpi(&sys),
            per_scenario: Vec::new(),
            timing: None,
        }
    }

    #[test]
    fn golden_json_sorts_keys_and_drops_timing() {
        let mut r = Report {
            cases_per_configuration: 1,
            rows: vec![row(92.41, 0.46, 0.78)],
            timing: Some(OverallTiming::default()),
            can: None,
            v2x: None,
            attribution: None,
        };
        r.rows[0].timing = Some(TimingSummary::default());
        let g = r.golden_json();
        assert!(!g.contains("timing") && !g.ends_with('\n'), "{g}");
        assert!(g.starts_with("{\n \"cases_per_configuration\": 1,\n \"rows\": [\n  {\n   \"avoided_pct\": 92.41,"), "{g}");
        let v: serde_json::Value = serde_json::from_str(&g).unwrap();
        assert_eq!(canonical_json(&v), g, "canonical twice is canonical once");
    }

    #[test]
    fn paper_values_are_found_by_configuration() {
        let min_aeb = SystemConfig {
            sensor_set: SensorSet::Min,
            system: System::Aeb,
            ttc_threshold_s: None,
        };
        assert_eq!(paper_kpi(&min_aeb).unwrap().avoided_pct, 38.97);
        let odd = SystemConfig {
            ttc_threshold_s: Some(1.75),
            system: System::TwoStage,
            ..min_aeb
        };
        assert_eq!(paper_kpi(&odd), None);
    }

    #[test]
    fn tolerance_is_two_points_and_half_a_point() {
        // Paper: 92.41, 0.46, 0.78.
        assert!(row(94.40, 0.95, 0.29).within_tolerance());
        assert!(!row(94.42, 0.46, 0.78).within_tolerance());
        assert!(!row(92.41, 0.97, 0.78).within_tolerance());
        // The opponent's severity has the same half point: 0.78 ± 0.5.
        assert!(row(92.41, 0.46, 1.27).within_tolerance());
        assert!(!row(92.41, 0.46, 1.29).within_tolerance());
        assert!(!row(92.41, 0.46, 0.27).within_tolerance());
        assert!(row(92.41, 0.46, 0.78).label() == "mid - 1.25 s");
    }
}
