//! `sil sweep`: any set of cases from a configuration file, one CSV row per case.

use crate::cli::{progress_bar, CliError, CliResult};
use serde::Serialize;
use sil::config::{Config, OpponentKind, Scalar, SystemConfig};
use sil::run::b2b::{reset_saturations, take_saturations};
use sil::run::{run_all, CaseResult, ConfigRun};
use sil::world::scenarios::sweep_cases;
use std::path::Path;

/// One CSV row of `sil sweep`.
#[derive(Debug, Serialize)]
pub struct SweepRow {
    /// Scenario number.
    pub scenario: u32,
    /// Opponent kind.
    pub opponent: &'static str,
    /// Ego speed (km/h).
    pub ego_kph: f64,
    /// Opponent speed (km/h).
    pub opp_kph: f64,
    /// Unbraked impact location (%).
    pub impact_pct: f64,
    /// System.
    pub system: &'static str,
    /// Stage 1's threshold (s), empty for AEB.
    pub ttc_threshold_s: Option<f64>,
    /// Sensor set.
    pub sensor_set: &'static str,
    /// Crashed.
    pub crashed: bool,
    /// Impact speed (km/h), empty when avoided.
    pub impact_kph: Option<f64>,
    /// Impact location along the opponent (%), empty when avoided.
    pub impact_location_pct: Option<f64>,
    /// Zone A/B/C, empty when avoided.
    pub zone: Option<String>,
    /// Sev. ego (%).
    pub sev_ego_pct: f64,
    /// Sev. opp (%).
    pub sev_opp_pct: f64,
    /// Stage 1's first trigger (s).
    pub partial_trigger_s: Option<f64>,
    /// Stage 2's first trigger (s).
    pub emergency_trigger_s: Option<f64>,
    /// End of the case (s).
    pub end_s: f64,
}

/// The CSV row of one result.
pub fn sweep_row(sys: &SystemConfig, r: &CaseResult) -> SweepRow {
    let o = &r.outcome;
    SweepRow {
        scenario: r.case.scenario.id,
        opponent: match r.case.scenario.opponent {
            OpponentKind::Car => "car",
            OpponentKind::Bicycle => "bicycle",
        },
        ego_kph: r.case.variation.ego_kph,
        opp_kph: r.case.variation.opp_kph,
        impact_pct: r.case.variation.impact_pct,
        system: sys.system.name(),
        ttc_threshold_s: sys.ttc_threshold_s,
        sensor_set: sys.sensor_set.name(),
        crashed: o.crashed(),
        impact_kph: o.contact.map(|c| c.ego_speed * 3.6),
        impact_location_pct: o.contact.map(|c| c.location * 100.0),
        zone: o.contact.map(|c| format!("{:?}", c.zone)),
        sev_ego_pct: o.sev_ego * 100.0,
        sev_opp_pct: o.sev_opp * 100.0,
        partial_trigger_s: o.partial_trigger_s,
        emergency_trigger_s: o.emergency_trigger_s,
        end_s: o.end_s,
    }
}

/// `sil sweep`, the controller in `scalar`.
pub fn sweep(config: &Path, out: &Path, scalar: Scalar, every_slot: bool) -> CliResult {
    let mut cfg = Config::load(config)?;
    cfg.scalar = scalar;
    if every_slot {
        cfg = cfg.every_slot();
    }
    reset_saturations();
    let systems = cfg
        .sweep
        .as_ref()
        .and_then(|s| s.configurations.clone())
        .unwrap_or_else(|| cfg.configurations.clone());
    let cases = sweep_cases(&cfg);
    let bar = progress_bar((cases.len() * systems.len()) as u64);
    let runs = run_all(&cfg, &systems, &cases, &|n| bar.inc(n))?;
    bar.finish_and_clear();
    write_rows(out, &runs).map_err(|e| CliError::csv(out, e))?;
    println!(
        "{} cases × {} configurations written to {}",
        cases.len(),
        systems.len(),
        out.display()
    );
    if scalar == Scalar::Fixed {
        let s = take_saturations();
        println!(
            "controller in fixed point (Q32.32): {} saturations {s:?}",
            s.total()
        );
    }
    Ok(())
}

/// Every result of every run, one CSV row each.
fn write_rows(out: &Path, runs: &[ConfigRun]) -> Result<(), csv::Error> {
    let mut w = csv::Writer::from_path(out)?;
    for run in runs {
        for r in &run.results {
            w.serialize(sweep_row(&run.sys, r))?;
        }
    }
    w.flush()?;
    Ok(())
}
