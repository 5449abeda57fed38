//! `sil b2b`: the fixed-point controller back to back with the `f32` one on every case of
//! Table V.

use crate::cli::{load_config, progress_bar, CliError, CliResult};
use sil::engine::Transport;
use sil::model::scenarios::cases;
use sil::studies::b2b::report::B2bReport;
use sil::studies::b2b::run::run_all_b2b;
use std::path::Path;

/// `sil b2b`: prints the table and at most `list` differing cases, writes the JSON.
pub fn b2b(config: Option<&Path>, json: Option<&Path>, can: bool, list: usize) -> CliResult {
    let cfg = load_config(config)?;
    let all = cases(&cfg);
    let bar = progress_bar((all.len() * cfg.configurations.len()) as u64);
    let transport = if can {
        Transport::Can
    } else {
        Transport::Direct
    };
    let start = std::time::Instant::now();
    let runs = run_all_b2b(&cfg, &cfg.configurations, &all, transport, &|n| bar.inc(n))?;
    let wall = start.elapsed().as_secs_f64();
    bar.finish_and_clear();
    let report = B2bReport::new(&cfg, &runs, can, wall);
    println!("{}", report.table(list));
    if let Some(p) = json {
        std::fs::write(p, report.to_json()).map_err(|e| CliError::write(p, e))?;
    }
    Ok(())
}
