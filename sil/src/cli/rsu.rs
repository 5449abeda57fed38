//! `sil rsu`: the collective-perception study ([`sil::studies::rsu`]): Table V's cases of
//! the medium set under CAM only, CPM only and CAM + CPM at each penetration rate, the
//! attribution by source, the JSON and the figure.

use crate::cli::{progress_bar, CliError, CliResult};
use sil::config::Config;
use sil::link::v2x_feed::load_profile;
use sil::model::scenarios::cases;
use sil::studies::rsu::plot::rsu_bars;
use sil::studies::rsu::{run, Plan};

/// The arguments of `sil rsu`.
#[derive(Debug, clap::Args)]
pub struct RsuArgs {
    /// The profile the sources come from: a CAM-chain profile with a roadside unit
    /// (`urban-rsu`, the default, or a file). CAM only is it with its RSU off, CPM only is it
    /// with no road user sending CAMs, CAM + CPM is it as it is.
    #[arg(long, value_name = "PROFILE", default_value = "urban-rsu")]
    pub v2x: String,
    /// Only every Nth case of Table V (a quick look; the default runs all 4,175).
    #[arg(long, value_name = "N", default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    pub every: u32,
    /// Write the table's rows and the attribution (with every harmed case) as JSON.
    #[arg(long, value_name = "F")]
    pub json: Option<std::path::PathBuf>,
    /// Draw the table: per configuration and KPI, a bar per source at each penetration rate,
    /// no V2X as a dashed line (SVG).
    #[arg(long, value_name = "F.svg")]
    pub plot: Option<std::path::PathBuf>,
}

/// Runs `sil rsu`.
pub fn rsu(args: &RsuArgs) -> CliResult {
    let profile = load_profile(&args.v2x)?;
    let chain = *profile.chain().ok_or(CliError::Usage(
        "sil rsu needs a CAM-chain --v2x profile with a roadside unit (urban-rsu or a file): the ideal V2X has neither CAMs nor CPMs",
    ))?;
    if !chain.rsu.enabled {
        return Err(CliError::Usage(
            "sil rsu needs a --v2x profile whose roadside unit is on ([chain.rsu] enabled = true, as in urban-rsu): without it CPM only would be no V2X",
        ));
    }
    let cfg = Config::default();
    let all: Vec<_> = cases(&cfg)
        .into_iter()
        .step_by(args.every as usize)
        .collect();
    let plan = Plan::default();
    let bar = progress_bar(plan.case_runs(all.len()));
    let start = std::time::Instant::now();
    let report = run(&cfg, (&profile.name, &chain), &plan, &all, &|k| bar.inc(k))?;
    let wall = start.elapsed().as_secs_f64();
    bar.finish_and_clear();
    print!("{}", report.table());
    println!();
    print!("{}", report.attribution_table());
    println!(
        "\n{} case runs ({} cases × {} runs) in {wall:.1} s",
        plan.case_runs(all.len()),
        all.len(),
        plan.runs().len()
    );
    if let Some(p) = &args.json {
        std::fs::write(p, report.to_json() + "\n").map_err(|e| CliError::write(p, e))?;
    }
    if let Some(p) = &args.plot {
        rsu_bars(&report, p).map_err(|e| CliError::plot(p, e))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cli::tests::parse;
    use crate::cli::Command;
    use sil::studies::rsu::RsuReport;

    #[test]
    fn sil_rsu_parses_its_arguments_and_refuses_a_profile_without_rsu() {
        match parse(&["rsu"]).unwrap().command {
            Command::Rsu(a) => {
                assert_eq!((a.v2x.as_str(), a.every), ("urban-rsu", 1));
                assert!(a.json.is_none() && a.plot.is_none());
            }
            c => panic!("{c:?}"),
        }
        assert!(parse(&["rsu", "--every", "0"]).is_err());
        for (profile, says) in [
            ("ideal", "needs a CAM-chain --v2x profile"),
            ("urban", "whose roadside unit is on"),
        ] {
            let Command::Rsu(a) = parse(&["rsu", "--v2x", profile]).unwrap().command else {
                panic!("not rsu");
            };
            let e = rsu(&a).unwrap_err().report();
            assert!(e.contains(says), "{profile}: {e}");
        }
    }

    #[test]
    fn sil_rsu_writes_the_json_and_the_figure() {
        let d = std::env::temp_dir().join(format!("sil-rsu-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        let (json, svg) = (d.join("rsu.json"), d.join("rsu.svg"));
        let args = [
            "rsu",
            "--every",
            "167",
            "--json",
            json.to_str().unwrap(),
            "--plot",
            svg.to_str().unwrap(),
        ];
        let Command::Rsu(a) = parse(&args).unwrap().command else {
            panic!("not rsu");
        };
        rsu(&a).unwrap();
        let report: RsuReport =
            serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
        assert_eq!(report.v2x, "urban-rsu");
        assert_eq!(report.rows.len(), 21);
        assert!(report.rows.iter().all(|r| r.cases == 25), "4175 / 167");
        assert_eq!(report.attribution.len(), 4);
        let drawing = std::fs::read_to_string(&svg).unwrap();
        for title in [
            "mid - 1.5 s: avoided crashes (%)",
            "mid - 1.25 s: sev. opp (%)",
            "CPM only",
        ] {
            assert!(drawing.contains(title), "{title}");
        }
        std::fs::remove_dir_all(&d).unwrap();
    }
}
