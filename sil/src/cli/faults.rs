//! `sil faults`: the fault sweep ([`sil::studies::faults`]) and its table.

use crate::cli::{progress_bar, CliError, CliResult};
use sil::config::Config;
use sil::model::scenarios::cases;
use sil::studies::faults::report::{encounters, run, systems, table};
use std::path::Path;

/// Runs the sweep of `config` (default: the shipped `config/faults.toml`), prints its table,
/// writes its rows to `json`; an error when a corrupted frame got through or the AEB fired
/// without a sensor object.
pub fn faults(config: Option<&Path>, json: Option<&Path>) -> CliResult {
    let cfg = match config {
        Some(p) => Config::load(p)?,
        None => Config::faults_default(),
    };
    let f = cfg.faults.clone().ok_or(CliError::Usage(
        "the configuration has no [faults] table: start from sil/config/faults.toml",
    ))?;
    let per_setting = (cases(&cfg).len()
        + encounters(&cfg, cfg.families.as_ref())
            .iter()
            .map(|(_, c)| c.len())
            .sum::<usize>())
        * systems(&cfg, &f).len();
    let bar = progress_bar((per_setting * f.settings().len()) as u64);
    let report = run(&cfg, &f, cfg.families.as_ref(), &|n| bar.inc(n))?;
    bar.finish_and_clear();
    print!("{}", table(&report.rows));
    println!(
        "\nΔ: avoided against the fault-free run; FA: false activations per 1,000 encounters \
         that must not brake; corrupted: frames with a flipped bit; Fault: cases in which the \
         controller reported FaultState Fault."
    );
    println!(
        "every corrupted frame rejected by the CRC: {}; no AEB without a sensor object: {}",
        report.every_corrupted_frame_rejected, report.no_aeb_without_sensor
    );
    if let Some(path) = json {
        let text = serde_json::to_string_pretty(&report)?;
        std::fs::write(path, text + "\n").map_err(|e| CliError::write(path, e))?;
    }
    if !(report.every_corrupted_frame_rejected && report.no_aeb_without_sensor) {
        return Err(CliError::Usage(
            "a corrupted frame got through or the AEB fired without a sensor object",
        ));
    }
    Ok(())
}
