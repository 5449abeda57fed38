//! `sil reproduce`: every configuration of Table V against the paper.

use crate::cli::{load_config, progress_bar, CliError, CliResult};
use sil::report::reproduce as run_reproduction;
use sil::report::{defaults_in_force, plot};
use sil::world::scenarios::cases;
use std::path::Path;

/// `sil reproduce`: prints the tables and the defaults in force, writes the JSON and the
/// plot when asked.
pub fn reproduce(
    config: Option<&Path>,
    json: Option<&Path>,
    plot_to: Option<&Path>,
    can: bool,
    every_slot: bool,
) -> CliResult {
    let mut cfg = load_config(config)?;
    if every_slot {
        cfg = cfg.every_slot();
    }
    let passes = if can { 2 } else { 1 };
    let total = (cases(&cfg).len() * cfg.configurations.len() * passes) as u64;
    let bar = progress_bar(total);
    let report = run_reproduction(&cfg, can, &|n| bar.inc(n))?.report;
    bar.finish_and_clear();
    println!("{}", report.table());
    if let Some(c) = &report.can {
        println!("{}", c.table());
    }
    println!("{}", report.timing_table());
    println!("{}", defaults_in_force(&cfg, &cfg.configurations));
    if let Some(p) = json {
        std::fs::write(p, report.to_json()).map_err(|e| CliError::write(p, e))?;
    }
    if let Some(p) = plot_to {
        plot::scenario_bars(&report, p).map_err(|e| CliError::plot(p, e))?;
    }
    Ok(())
}
