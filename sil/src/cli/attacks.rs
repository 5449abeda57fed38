//! `sil attacks`: V2X attacks on the paper's crossings under every defence
//! ([`sil::studies::attacks`]), what the defences cost Table V, the JSON and the figure.

use crate::cli::{progress_bar, CliError, CliResult};
use sil::config::Config;
use sil::link::v2x_feed::load_profile;
use sil::schema::AttackKind;
use sil::studies::attacks::plot::attack_bars;
use sil::studies::attacks::{case_runs, run};
use v2x::credentials::Defence;

/// The arguments of `sil attacks`.
#[derive(Debug, clap::Args)]
pub struct AttacksArgs {
    /// The 2-stage systems' V2X: a CAM-chain profile (`etsi`, the default: every message
    /// arrives, the worst case for the ego; `urban`; or a file).
    #[arg(long, value_name = "PROFILE", default_value = "etsi")]
    pub v2x: String,
    /// Only these attacks (comma-separated names; default: all 15).
    #[arg(long, value_name = "KINDS", value_delimiter = ',', value_parser = crate::cli::attack_kind)]
    pub only: Vec<AttackKind>,
    /// Only these defences (comma-separated: none, signatures, signatures+checks; default: all).
    #[arg(long, value_name = "D", value_delimiter = ',', value_parser = sil::link::v2x_feed::parse_defence)]
    pub defences: Vec<Defence>,
    /// Write the rows and the cost as JSON.
    #[arg(long, value_name = "F")]
    pub json: Option<std::path::PathBuf>,
    /// Draw stage 1's activations per attack and defence (SVG).
    #[arg(long, value_name = "F.svg")]
    pub plot: Option<std::path::PathBuf>,
}

/// Runs `sil attacks`.
pub fn attacks(args: &AttacksArgs) -> CliResult {
    let profile = load_profile(&args.v2x)?;
    let chain = *profile.chain().ok_or(CliError::Usage(
        "sil attacks needs a CAM-chain --v2x profile (etsi, urban or a file): the ideal V2X has no on-board unit",
    ))?;
    let cfg = Config::families_default();
    let speeds = cfg.families.clone().ok_or(CliError::Usage(
        "the shipped families configuration has no [families] table",
    ))?;
    let kinds = if args.only.is_empty() {
        AttackKind::ALL.to_vec()
    } else {
        args.only.clone()
    };
    let defences = if args.defences.is_empty() {
        Defence::ALL.to_vec()
    } else {
        args.defences.clone()
    };
    let bar = progress_bar(case_runs(&cfg, &speeds, kinds.len(), defences.len()));
    let report = run(
        &cfg,
        &speeds,
        (&profile.name, &chain),
        &kinds,
        &defences,
        &|k| bar.inc(k),
    )?;
    bar.finish_and_clear();
    print!("{}", report.table());
    println!();
    print!("{}", report.cost_table());
    if let Some(p) = &args.json {
        std::fs::write(p, report.to_json() + "\n").map_err(|e| CliError::write(p, e))?;
    }
    if let Some(p) = &args.plot {
        attack_bars(&report, p).map_err(|e| CliError::plot(p, e))?;
    }
    Ok(())
}
