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

#[cfg(test)]
mod tests {
    use crate::cli::tests::parse;
    use crate::cli::Command;

    #[test]
    fn run_takes_a_case_or_an_xosc_file_not_both() {
        let Command::Run(a) = parse(&[
            "run", "--xosc", "f.xosc", "--sensor", "min", "--system", "aeb",
        ])
        .expect("--xosc alone")
        .command
        else {
            panic!("not run");
        };
        assert_eq!(a.xosc.as_deref(), Some(std::path::Path::new("f.xosc")));
        assert_eq!(a.scenario, None);
        let both = [
            "run",
            "--xosc",
            "f.xosc",
            "--scenario",
            "2",
            "--sensor",
            "min",
            "--system",
            "aeb",
        ];
        let e = parse(&both).expect_err("both").to_string();
        assert!(e.contains("--scenario") && e.contains("--xosc"), "{e}");
        let neither = parse(&["run", "--sensor", "min", "--system", "aeb"]).expect_err("neither");
        assert!(neither.to_string().contains("--scenario"), "{neither}");
    }

    #[test]
    fn export_takes_a_case_or_a_catalogue() {
        assert!(parse(&["export", "--catalogue", "dir"]).is_ok());
        let case = [
            "export",
            "--scenario",
            "2",
            "--ego-kph",
            "50",
            "--opp-kph",
            "30",
            "--impact-pct",
            "25",
            "--out",
            "c.xosc",
        ];
        assert!(parse(&case).is_ok());
        let e = parse(&["export", "--scenario", "2", "--out", "c.xosc"]).expect_err("incomplete");
        assert!(e.to_string().contains("--ego-kph"), "{e}");
    }

    #[test]
    fn sweep_takes_a_distribution_instead_of_a_config() {
        assert!(parse(&["sweep", "--distribution", "d.xosc", "--out", "o.csv"]).is_ok());
        assert!(parse(&["sweep", "--xosc", "f.xosc", "--out", "o.csv"]).is_err());
        let shard = [
            "sweep",
            "--distribution",
            "d.xosc",
            "--out",
            "o.csv",
            "--shard",
            "1/2",
        ];
        assert!(parse(&shard).is_err(), "no shards of a distribution");
        assert!(parse(&["sweep", "--config", "c.toml", "--out", "o.csv"]).is_ok());
    }

    #[test]
    fn a_sweep_over_the_catalogue_and_its_distribution_is_the_sweep_of_its_table() {
        let dir = std::env::temp_dir().join(format!("sil-export-test-{}", std::process::id()));
        let cfg = sil::config::Config::default();
        super::catalogue(&cfg, &dir).expect("catalogue");
        let table = dir.join("s31.toml");
        std::fs::write(
            &table,
            "[sweep]\nscenarios = [31]\nopp_kph = [5.0, 10.0, 15.0, 20.0, 25.0]\n\
             ego_kph = [20.0, 30.0, 40.0, 50.0, 60.0]\nimpact_pct = [0.0, 50.0, 100.0]\n",
        )
        .expect("write");
        let (a, b) = (dir.join("a.csv"), dir.join("b.csv"));
        let f32 = sil::config::Scalar::F32;
        crate::cli::sweep::sweep(&table, &a, None, f32, false, None).expect("table sweep");
        let dist = dir.join("scenario_31_variations.xosc");
        crate::cli::sweep::sweep_distribution(&dist, None, None, &b, f32, false)
            .expect("distribution sweep");
        let (a, b) = (std::fs::read(&a).expect("a"), std::fs::read(&b).expect("b"));
        let _ = std::fs::remove_dir_all(&dir);
        assert_eq!(a.iter().filter(|&&c| c == b'\n').count(), 1 + 75 * 12);
        assert!(a == b, "the same rows, byte for byte");
    }
}
