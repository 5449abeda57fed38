//! The back-to-back report of `sil b2b`: per configuration the fixed-point controller's KPIs
//! beside the `f32` controller's, the cases whose outcome or trigger differs, the largest
//! per-cycle differences of TTC, x_stop and x_crash on the same inputs, and the saturations.

use crate::engine::{CaseResult, ConfigRun};
use crate::link::timing::Histogram;
use crate::model::config::SimConfig;
use crate::report::{row_of, Row};
use crate::studies::b2b::run::{B2bCase, B2bRun, CycleDiffs};
use controller::scalar::saturation::Saturations;
use serde::Serialize;
use std::fmt::Write as _;

/// Goal: every KPI of the fixed-point run within this of the `f32` run (points).
pub const KPI_GOAL_PTS: f64 = 0.05;
/// Goal: at least this share of cases identical in outcome (%).
pub const IDENTICAL_GOAL_PCT: f64 = 99.9;

/// The three KPIs of one run of one configuration (%).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Kpis {
    /// Avoided crashes, pooled.
    pub avoided_pct: f64,
    /// Sev. ego, mean of scenario means.
    pub sev_ego_pct: f64,
    /// Sev. opp, mean of scenario means.
    pub sev_opp_pct: f64,
}

impl From<&Row> for Kpis {
    fn from(r: &Row) -> Kpis {
        Kpis {
            avoided_pct: r.avoided_pct,
            sev_ego_pct: r.sev_ego_pct,
            sev_opp_pct: r.sev_opp_pct,
        }
    }
}

/// One configuration back to back.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct B2bRow {
    /// The configuration's label.
    pub configuration: String,
    /// The `f32` controller's KPIs.
    pub f32: Kpis,
    /// The fixed-point controller's KPIs.
    pub fixed: Kpis,
    /// fixed − f32, per KPI (points): avoided, sev. ego, sev. opp.
    pub diff_pts: [f64; 3],
    /// The largest of the three, absolute (points).
    pub max_abs_diff_pts: f64,
    /// Cases whose outcome (crash or not) differs.
    pub outcome_differs: usize,
    /// Cases whose first trigger of either stage differs (in time, or fired in one only).
    pub trigger_differs: usize,
    /// … of which a stage fired in one run only.
    pub fired_in_one_only: usize,
    /// The largest shift of a first trigger both runs had (slots).
    pub max_trigger_shift_slots: u64,
    /// The shadow's per-cycle differences over all cases.
    pub cycles: CycleDiffs,
    /// Saturations of both fixed-point controllers over all cases.
    pub saturations: Saturations,
}

/// One case whose outcome or trigger differs, for the reader to look at.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DifferingCase {
    /// The configuration's label.
    pub configuration: String,
    /// The case and both results.
    #[serde(flatten)]
    pub case: B2bCase,
}

/// The whole back-to-back report.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct B2bReport {
    /// Cases per configuration.
    pub cases_per_configuration: usize,
    /// Over CAN (`true`) or direct.
    pub can: bool,
    /// One row per configuration.
    pub rows: Vec<B2bRow>,
    /// The largest KPI difference of any row (points).
    pub max_abs_diff_pts: f64,
    /// Cases whose outcome differs, over all configurations.
    pub outcome_differs: usize,
    /// Cases identical in outcome (%).
    pub outcome_identical_pct: f64,
    /// Cases whose trigger differs, over all configurations.
    pub trigger_differs: usize,
    /// The per-cycle differences over everything.
    pub cycles: CycleDiffs,
    /// All saturations.
    pub saturations: Saturations,
    /// Every case whose outcome or trigger differs.
    pub differing: Vec<DifferingCase>,
    /// Wall time (s; absent when stripped).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wall_s: Option<f64>,
}

/// The runs of one configuration as the Table V report takes them.
fn config_run(cfg: &SimConfig, run: &B2bRun, fixed: bool) -> ConfigRun {
    ConfigRun {
        sys: run.sys,
        results: run
            .cases
            .iter()
            .map(|c| CaseResult {
                case: c.case,
                outcome: if fixed { c.fixed } else { c.f32 },
            })
            .collect(),
        timing: Histogram::new(cfg.timing.budget_ns),
    }
}

fn b2b_row(cfg: &SimConfig, run: &B2bRun) -> B2bRow {
    let f = row_of(&config_run(cfg, run, false), false);
    let q = row_of(&config_run(cfg, run, true), false);
    let diff_pts = [
        q.avoided_pct - f.avoided_pct,
        q.sev_ego_pct - f.sev_ego_pct,
        q.sev_opp_pct - f.sev_opp_pct,
    ];
    let mut cycles = CycleDiffs::default();
    let mut saturations = Saturations::ZERO;
    for c in &run.cases {
        cycles.merge(&c.cycles);
        saturations = saturations + c.saturations;
    }
    let slot_s = cfg.world.slot_s;
    B2bRow {
        configuration: f.label(),
        f32: Kpis::from(&f),
        fixed: Kpis::from(&q),
        diff_pts,
        max_abs_diff_pts: diff_pts.iter().map(|d| d.abs()).fold(0.0, f64::max),
        outcome_differs: run.cases.iter().filter(|c| c.outcome_differs()).count(),
        trigger_differs: run.cases.iter().filter(|c| c.trigger_differs()).count(),
        fired_in_one_only: run.cases.iter().filter(|c| c.fired_in_one_only()).count(),
        max_trigger_shift_slots: run
            .cases
            .iter()
            .filter_map(|c| c.trigger_shift_slots(slot_s))
            .max()
            .unwrap_or(0),
        cycles,
        saturations,
    }
}

impl B2bReport {
    /// The report of the back-to-back runs (one per configuration, same cases) and their
    /// wall time.
    pub fn new(cfg: &SimConfig, runs: &[B2bRun], can: bool, wall_s: f64) -> B2bReport {
        let rows: Vec<B2bRow> = runs.iter().map(|r| b2b_row(cfg, r)).collect();
        let total: usize = runs.iter().map(|r| r.cases.len()).sum();
        let outcome_differs = rows.iter().map(|r| r.outcome_differs).sum();
        let mut cycles = CycleDiffs::default();
        let mut saturations = Saturations::ZERO;
        for r in &rows {
            cycles.merge(&r.cycles);
            saturations = saturations + r.saturations;
        }
        let differing = rows
            .iter()
            .zip(runs)
            .flat_map(|(row, run)| {
                run.cases
                    .iter()
                    .filter(|c| c.outcome_differs() || c.trigger_differs())
                    .map(|c| DifferingCase {
                        configuration: row.configuration.clone(),
                        case: *c,
                    })
            })
            .collect();
        B2bReport {
            cases_per_configuration: runs.first().map_or(0, |r| r.cases.len()),
            can,
            max_abs_diff_pts: rows.iter().map(|r| r.max_abs_diff_pts).fold(0.0, f64::max),
            outcome_differs,
            outcome_identical_pct: if total > 0 {
                100.0 * (total - outcome_differs) as f64 / total as f64
            } else {
                100.0
            },
            trigger_differs: rows.iter().map(|r| r.trigger_differs).sum(),
            cycles,
            saturations,
            rows,
            differing,
            wall_s: Some(wall_s),
        }
    }

    /// Whether the goals hold: every KPI within [`KPI_GOAL_PTS`], at least
    /// [`IDENTICAL_GOAL_PCT`] of the cases identical in outcome, no saturation.
    pub fn meets_goals(&self) -> bool {
        self.max_abs_diff_pts <= KPI_GOAL_PTS
            && self.outcome_identical_pct >= IDENTICAL_GOAL_PCT
            && self.saturations.total() == 0
    }

    /// The report without its wall time: the same bytes for every run.
    pub fn without_timing(&self) -> B2bReport {
        B2bReport {
            wall_s: None,
            ..self.clone()
        }
    }

    /// As pretty JSON (what `sil b2b --json` writes).
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// The table, the totals against the goals, and the differing cases (at most `list`).
    pub fn table(&self, list: usize) -> String {
        let mut s = format!(
            "Back to back: Controller<Fixed> (Q32.32) vs Controller<f32>, {} cases per configuration{}\n\
             KPIs f32 / fixed−f32 (points); outcome≠: crash differs; trigger≠: first trigger \
             differs (max shift, slots); per-cycle max |Δ| on the f32 run's inputs\n",
            self.cases_per_configuration,
            if self.can { ", over CAN" } else { "" }
        );
        let _ = writeln!(
            s,
            "{:<13} | {:>15} | {:>15} | {:>15} | {:>8} | {:>12} | {:>9} | {:>9} | {:>9} | {:>4}",
            "config",
            "avoided",
            "sev. ego",
            "sev. opp",
            "outcome≠",
            "trigger≠",
            "ΔTTC s",
            "Δx_stop m",
            "Δx_crash",
            "sat."
        );
        let _ = writeln!(s, "{}", "-".repeat(132));
        for r in &self.rows {
            let _ = writeln!(
                s,
                "{:<13} | {:>6.2} {:>+8.3} | {:>6.2} {:>+8.3} | {:>6.2} {:>+8.3} | {:>8} | {:>6} ({:>3}) | {:>9.2e} | {:>9.2e} | {:>9.2e} | {:>4}",
                r.configuration,
                r.f32.avoided_pct,
                r.diff_pts[0],
                r.f32.sev_ego_pct,
                r.diff_pts[1],
                r.f32.sev_opp_pct,
                r.diff_pts[2],
                r.outcome_differs,
                r.trigger_differs,
                r.max_trigger_shift_slots,
                r.cycles.max_ttc_s,
                r.cycles.max_x_stop_m,
                r.cycles.max_x_crash_m,
                r.saturations.total()
            );
        }
        let total = self.cases_per_configuration * self.rows.len();
        let _ = writeln!(
            s,
            "largest KPI difference {:.3} points (goal ≤ {KPI_GOAL_PTS}); {} of {total} cases differ \
             in outcome, {:.3} % identical (goal ≥ {IDENTICAL_GOAL_PCT} %); {} differ in a trigger; \
             {} cycles compared, {} with a different trigger condition, {} with a different critical \
             object ({} of them at the prediction horizon); {} saturations (goal 0)",
            self.max_abs_diff_pts,
            self.outcome_differs,
            self.outcome_identical_pct,
            self.trigger_differs,
            self.cycles.cycles,
            self.cycles.triggered_differs,
            self.cycles.critical_differs,
            self.cycles.critical_differs_at_horizon,
            self.saturations.total()
        );
        let _ = writeln!(
            s,
            "goals {}",
            if self.meets_goals() { "met" } else { "NOT met" }
        );
        if let Some(w) = self.wall_s {
            let _ = writeln!(s, "wall {w:.2} s");
        }
        if !self.differing.is_empty() {
            let _ = writeln!(
                s,
                "\ndiffering cases (configuration, scenario, ego/opp km/h, impact %: crash, stage 1 / stage 2 first trigger s, f32 → fixed):"
            );
        }
        let t = |v: Option<f64>| v.map_or_else(|| "-".to_string(), |v| format!("{v:.2}"));
        for d in self.differing.iter().take(list) {
            let (c, f, q) = (&d.case.case, &d.case.f32, &d.case.fixed);
            let _ = writeln!(
                s,
                "  {:<13} #{:<2} {:>3}/{:<3} {:>3}%: {} {}/{} → {} {}/{}",
                d.configuration,
                c.scenario.id,
                c.variation.ego_kph,
                c.variation.opp_kph,
                c.variation.impact_pct,
                if f.crashed() { "crash" } else { "avoid" },
                t(f.partial_trigger_s),
                t(f.emergency_trigger_s),
                if q.crashed() { "crash" } else { "avoid" },
                t(q.partial_trigger_s),
                t(q.emergency_trigger_s),
            );
        }
        if self.differing.len() > list {
            let _ = writeln!(
                s,
                "  … {} more (JSON: differing)",
                self.differing.len() - list
            );
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;
    use crate::config::{system_config, Scalar, SensorSet, System};
    use crate::engine::Transport;
    use crate::model::scenarios::cases;
    use crate::studies::b2b::run::run_all_b2b;

    #[test]
    fn the_report_of_one_scenario_back_to_back() {
        let cfg = Config::default();
        let sys = [
            system_config(SensorSet::Min, System::Aeb, None),
            system_config(SensorSet::Min, System::TwoStage, Some(1.25)),
        ];
        let all: Vec<_> = cases(&cfg)
            .into_iter()
            .filter(|c| c.scenario.id == 2)
            .collect();
        let runs = run_all_b2b(&cfg, &sys, &all, Transport::Direct, &|_| {}).unwrap();
        let r = B2bReport::new(&cfg, &runs, false, 1.0);
        assert_eq!(r.cases_per_configuration, all.len());
        assert_eq!(r.rows.len(), 2);
        assert_eq!(r.rows[0].configuration, "min - AEB");
        // The f32 column is the ordinary run's.
        let plain = crate::engine::run_all(&cfg, &sys, &all, &|_| {}).unwrap();
        let row = row_of(&plain[1], false);
        assert_eq!(r.rows[1].f32, Kpis::from(&row));
        assert_eq!(r.saturations, Saturations::ZERO);
        assert!(r.cycles.cycles > 0);
        assert!(r.cycles.max_x_stop_m < 1e-3, "{:?}", r.cycles);
        assert_eq!(
            r.outcome_differs,
            r.differing
                .iter()
                .filter(|d| d.case.outcome_differs())
                .count()
        );
        // Measured: no case of Table V differs (README, Fixed point); these are 2 × 119 of them.
        assert_eq!((r.outcome_differs, r.trigger_differs), (0, 0));
        assert!(r.differing.is_empty());
        assert_eq!(r.outcome_identical_pct, 100.0);
        assert_eq!(r.max_abs_diff_pts, 0.0);
        assert!(r.meets_goals());
        // Below f32's own rounding of the values (ulp 3.8e-6 m at 16–32 m).
        assert!(r.cycles.max_ttc_s < 1e-5, "{:?}", r.cycles);
        assert!(r.cycles.max_x_crash_m < 1e-5, "{:?}", r.cycles);
        let text = r.table(5);
        assert!(text.contains("min - 1.25 s"), "{text}");
        assert!(text.contains("saturations (goal 0)"), "{text}");
        let json: serde_json::Value = serde_json::from_str(&r.without_timing().to_json()).unwrap();
        assert!(json.get("wall_s").is_none());
        assert_eq!(json["rows"].as_array().map(Vec::len), Some(2));
        // The fixed column is the fixed-point harness's own run.
        let mut fixed_cfg = cfg.clone();
        fixed_cfg.scalar = Scalar::Fixed;
        let fixed = crate::engine::run_all(&fixed_cfg, &sys, &all, &|_| {}).unwrap();
        assert_eq!(r.rows[0].fixed, Kpis::from(&row_of(&fixed[0], false)));
    }
}
