//! `sil sweep`: any set of cases from a configuration file, one CSV row per case; with
//! `--shard K/N` the K-th of N parts of it (see `sil::run::shard`) and its manifest.

use crate::cli::{progress_bar, CliError, CliResult};
use serde::Serialize;
use sil::config::{Config, OpponentKind, Scalar, SystemConfig};
use sil::run::b2b::{reset_saturations, take_saturations};
use sil::run::shard::{row_costs, run_rows, shard_rows, Manifest, RowResult, Shard};
use sil::run::CaseResult;
use sil::world::scenarios::sweep_cases;
use std::path::{Path, PathBuf};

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

/// `sil sweep`: the whole sweep, or with `shard` its K-th of N and a manifest beside `out`
/// ([`manifest_path`]); the controller in `scalar`, every slot stepped with `every_slot`.
pub fn sweep(
    config: &Path,
    out: &Path,
    shard: Option<Shard>,
    scalar: Scalar,
    every_slot: bool,
) -> CliResult {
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
    let costs = row_costs(&cfg, &systems, &cases);
    let rows = shard_rows(&costs, shard.unwrap_or(Shard::WHOLE));
    if shard.is_some() {
        // A manifest left from an earlier run must not vouch for the CSV written now.
        let path = manifest_path(out);
        if path.exists() {
            std::fs::remove_file(&path).map_err(|e| CliError::write(&path, e))?;
        }
    }
    let bar = progress_bar(rows.len() as u64);
    let mut w = csv::Writer::from_path(out).map_err(|e| CliError::csv(out, e))?;
    // Block by block, so that memory stays bounded however many rows the sweep has.
    for start in rows.clone().step_by(BLOCK) {
        let block = start..(start + BLOCK).min(rows.end);
        let results = run_rows(&cfg, &systems, &cases, block, &|n| bar.inc(n))?;
        write_rows(&mut w, &systems, &results).map_err(|e| CliError::csv(out, e))?;
    }
    w.flush().map_err(|e| CliError::write(out, e))?;
    bar.finish_and_clear();
    match shard {
        None => println!(
            "{} cases × {} configurations written to {}",
            cases.len(),
            systems.len(),
            out.display()
        ),
        Some(s) => {
            let cost = costs[rows.clone()].iter().sum();
            let m = Manifest::new(&cfg, s, systems.len(), cases.len(), rows.clone(), cost);
            let path = manifest_path(out);
            let json = serde_json::to_string_pretty(&m)?;
            std::fs::write(&path, json + "\n").map_err(|e| CliError::write(&path, e))?;
            println!(
                "shard {s}: rows {}..{} of {} ({} cases × {} configurations) written to {}, manifest {}",
                rows.start,
                rows.end,
                costs.len(),
                cases.len(),
                systems.len(),
                out.display(),
                path.display()
            );
        }
    }
    if scalar == Scalar::Fixed {
        let s = take_saturations();
        println!(
            "controller in fixed point (Q32.32): {} saturations {s:?}",
            s.total()
        );
    }
    Ok(())
}

/// The manifest beside a shard's CSV `out`: `out.manifest.json`.
pub fn manifest_path(out: &Path) -> PathBuf {
    let mut name = out.as_os_str().to_owned();
    name.push(".manifest.json");
    PathBuf::from(name)
}

/// Rows run and written at a time: enough for thousands of parallel chunks, few enough that
/// the results held in memory stay small.
const BLOCK: usize = 1 << 16;

/// Results, one CSV row each, in row order (configuration-major).
fn write_rows(
    w: &mut csv::Writer<std::fs::File>,
    systems: &[SystemConfig],
    rows: &[RowResult],
) -> Result<(), csv::Error> {
    for r in rows {
        w.serialize(sweep_row(&systems[r.config], &r.result))?;
    }
    Ok(())
}
