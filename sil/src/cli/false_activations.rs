//! `sil false-activations`: the encounter families over every configuration, what each stage
//! did in them.

use crate::cli::{progress_bar, CliError, CliResult};
use sil::config::Config;
use sil::families::report::{row, table, Report};
use sil::families::{default_config, Family};
use sil::run::run_all;
use std::path::Path;

/// Runs every family of `config` (default: the shipped `config/families.toml`) under the
/// configurations of Table V; prints the table, writes the rows as JSON to `json`.
pub fn false_activations(config: Option<&Path>, json: Option<&Path>) -> CliResult {
    let cfg = match config {
        Some(p) => Config::load(p)?,
        None => default_config(),
    };
    let families = cfg.families.clone().ok_or(CliError::Usage(
        "the configuration has no [families] table: start from sil/config/families.toml",
    ))?;
    let systems = cfg.configurations.clone();
    let cases: Vec<_> = Family::ALL
        .iter()
        .map(|&f| (f, families.cases(&cfg, f)))
        .collect();
    let total: usize = cases.iter().map(|(_, c)| c.len() * systems.len()).sum();
    let bar = progress_bar(total as u64);
    let mut rows = Vec::new();
    for (family, list) in &cases {
        let runs = run_all(&cfg, &systems, list, &|n| bar.inc(n))?;
        for run in &runs {
            rows.push(row(family.name(), &run.sys, &run.results, cfg.world.slot_s));
        }
    }
    bar.finish_and_clear();
    print!("{}", table(&rows));
    println!(
        "\nmode: paper (the paper's controller; an improved mode is not built yet). Every encounter is a near miss by construction: each activation is a false one."
    );
    if let Some(path) = json {
        let text = serde_json::to_string_pretty(&Report { rows })?;
        std::fs::write(path, text + "\n").map_err(|e| CliError::write(path, e))?;
    }
    Ok(())
}
