//! `sil ncap`: the Euro NCAP CCCscp grid ([`sil::studies::ncap`]), its scores, its JSON and
//! its coloured grid.

use crate::cli::{load_config, progress_bar, CliError, CliResult};
use sil::studies::ncap::plot::grid_svg;
use sil::studies::ncap::{cases, run, systems, table, NcapError};
use std::path::Path;

/// Runs the grid of the medium set's configurations of `config` (default: the shipped
/// defaults) in both layouts, prints the scores, writes the rows and scores to `json` and the
/// grid to `svg`.
pub fn ncap(config: Option<&Path>, json: Option<&Path>, svg: Option<&Path>) -> CliResult {
    let cfg = load_config(config)?;
    let n = cases(&cfg).map_err(cli_error)?.len() * systems(&cfg).map_err(cli_error)?.len();
    let bar = progress_bar(n as u64);
    let report = run(&cfg, &|k| bar.inc(k)).map_err(cli_error)?;
    bar.finish_and_clear();
    print!("{}", table(&report));
    println!(
        "{} cases in {:.2} s; points: standard + extended range (the robustness layer's 0.75 is not modelled)",
        n, report.wall_s
    );
    if let Some(path) = json {
        let text = serde_json::to_string_pretty(&report)?;
        std::fs::write(path, text + "\n").map_err(|e| CliError::write(path, e))?;
    }
    if let Some(path) = svg {
        grid_svg(&report, path).map_err(|e| CliError::plot(path, e))?;
    }
    Ok(())
}

/// The command line's error of a grid that cannot be run.
pub(crate) fn cli_error(e: NcapError) -> CliError {
    match e {
        NcapError::Config(e) => CliError::Config(e),
        NcapError::Harness(e) => CliError::Harness(e),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cli::{Cli, Command};
    use clap::Parser;
    use sil::studies::ncap::NcapReport;

    #[test]
    fn sil_ncap_parses_and_writes_the_json_and_the_grid() {
        let cli = Cli::try_parse_from(["sil", "ncap", "--json", "g.json", "--svg", "g.svg"]);
        match cli.map(|c| c.command) {
            Ok(Command::Ncap { config, json, svg }) => {
                assert!(config.is_none());
                assert_eq!(json.as_deref(), Some(Path::new("g.json")));
                assert_eq!(svg.as_deref(), Some(Path::new("g.svg")));
            }
            other => panic!("{other:?}"),
        }
        let d = std::env::temp_dir().join(format!("sil-ncap-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        let (json, svg) = (d.join("ncap.json"), d.join("ncap.svg"));
        ncap(None, Some(&json), Some(&svg)).unwrap();
        let report: NcapReport =
            serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
        assert_eq!(report.scores.len(), 8);
        let drawing = std::fs::read_to_string(&svg).unwrap();
        for s in &report.scores {
            let title = format!("{:.3} / {:.2} points", s.points, s.max_points);
            assert!(drawing.contains(&title), "{title}");
        }
        std::fs::remove_dir_all(&d).unwrap();
    }
}
