//! `sil reproduce`: every configuration of Table V against the paper.

use crate::cli::{load_config, progress_bar, CliError, CliResult};
use sil::config::Scalar;
use sil::report::reproduce as run_reproduction;
use sil::report::{defaults_in_force, plot};
use sil::run::b2b::{reset_saturations, take_saturations};
use sil::world::scenarios::cases;
use std::path::Path;

/// `sil reproduce`: prints the tables and the defaults in force, writes the JSON and the
/// plot when asked. With `Scalar::Fixed` the controller computes in Q32.32 and its
/// saturations are printed.
pub fn reproduce(
    config: Option<&Path>,
    json: Option<&Path>,
    plot_to: Option<&Path>,
    can: bool,
    scalar: Scalar,
    every_slot: bool,
) -> CliResult {
    let mut cfg = load_config(config)?;
    cfg.scalar = scalar;
    if every_slot {
        cfg = cfg.every_slot();
    }
    reset_saturations();
    let passes = if can { 2 } else { 1 };
    let total = (cases(&cfg).len() * cfg.configurations.len() * passes) as u64;
    let bar = progress_bar(total);
    let report = run_reproduction(&cfg, can, &|n| bar.inc(n))?.report;
    bar.finish_and_clear();
    let saturations = take_saturations();
    if scalar == Scalar::Fixed {
        println!(
            "controller in fixed point (Q32.32): {} saturations {saturations:?}",
            saturations.total()
        );
    }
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
