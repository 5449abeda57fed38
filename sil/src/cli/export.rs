//! `sil export`: a case as an OpenSCENARIO file and its OpenDRIVE road network, or every
//! scenario as a parameterised file with the distribution of the paper's variations.

use crate::cli::{load_config, CliError, CliResult, ExportArgs};
use sil::config::Config;
use sil::model::openscenario::import::import;
use sil::model::openscenario::xosc::{case_files, distribution_document};
use sil::model::scenarios::{self, Case, Variation};
use std::path::{Path, PathBuf};

/// `sil export`.
pub fn export(args: &ExportArgs) -> CliResult {
    let cfg = load_config(args.config.as_deref())?;
    if let Some(dir) = &args.catalogue {
        return catalogue(&cfg, dir);
    }
    let (Some(out), Some(id), Some(ego_kph), Some(opp_kph), Some(impact_pct)) = (
        args.out.as_deref(),
        args.scenario,
        args.ego_kph,
        args.opp_kph,
        args.impact_pct,
    ) else {
        return Err(CliError::Usage(
            "sil export needs --out, --scenario, --ego-kph, --opp-kph and --impact-pct, or --catalogue DIR",
        ));
    };
    let variation = Variation {
        ego_kph,
        opp_kph,
        impact_pct,
    };
    let case = scenarios::paper_case(&cfg, id, variation).ok_or(CliError::NoScenario(id))?;
    let case = Case {
        encounter: args.encounter,
        ..case
    };
    let xodr = out.with_extension("xodr");
    write_case(&cfg, &case, out, &xodr)?;
    println!("wrote {} and {}", out.display(), xodr.display());
    Ok(())
}

/// The file name of `p` (for a reference from a file beside it).
fn file_name(p: &Path) -> String {
    p.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}

fn write(p: &Path, text: &str) -> CliResult {
    std::fs::write(p, text).map_err(|e| CliError::write(p, e))
}

fn write_case(cfg: &Config, case: &Case, xosc: &Path, xodr: &Path) -> CliResult {
    let files = case_files(case, cfg, &file_name(xodr));
    write(xosc, &files.xosc)?;
    write(xodr, &files.xodr)
}

/// Every scenario: `scenario_NN.xosc` (parameterised, its defaults the first variation),
/// `scenario_NN.xodr` and `scenario_NN_variations.xosc` (the distribution).
fn catalogue(cfg: &Config, dir: &Path) -> CliResult {
    std::fs::create_dir_all(dir).map_err(|e| CliError::write(dir, e))?;
    let mut n = 0;
    for sc in scenarios::scenarios(cfg) {
        let lists = scenarios::lists(cfg, sc.opponent);
        let Some(first) = scenarios::variations(lists).into_iter().next() else {
            continue;
        };
        let case = Case {
            scenario: sc,
            variation: first,
            encounter: Default::default(),
        };
        let stem = format!("scenario_{:02}", sc.id);
        let xosc: PathBuf = dir.join(format!("{stem}.xosc"));
        write_case(cfg, &case, &xosc, &dir.join(format!("{stem}.xodr")))?;
        let dist = distribution_document(lists, &file_name(&xosc)).document();
        write(&dir.join(format!("{stem}_variations.xosc")), &dist)?;
        n += 1;
    }
    println!(
        "wrote {n} scenarios (scenario_NN.xosc, .xodr, _variations.xosc) to {}",
        dir.display()
    );
    Ok(())
}

/// The case of the OpenSCENARIO file `path`, its declared parameters overridden by
/// `overrides`; sets `cfg`'s contact time to the one the file's start positions imply.
pub(crate) fn import_case(
    cfg: &mut Config,
    path: &Path,
    overrides: &[(String, f64)],
) -> Result<Case, CliError> {
    let text = std::fs::read_to_string(path).map_err(|e| CliError::read(path, e))?;
    let got = import(&text, cfg, overrides).map_err(|source| CliError::OpenScenario {
        path: path.to_owned(),
        source,
    })?;
    if got.contact_time_s >= cfg.world.max_time_s {
        return Err(CliError::Usage(
            "the --xosc file's start positions imply a contact time at or beyond world.max_time_s: raise it with --config",
        ));
    }
    cfg.sim.world.contact_time_s = got.contact_time_s;
    Ok(got.case)
}
