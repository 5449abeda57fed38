//! `sil false-activations`: the encounter families over every configuration, what each stage
//! did in them, in the paper's mode and the improved one, beside Table V in both.

use crate::cli::{progress_bar, CliError, CliResult};
use sil::config::Config;
use sil::engine::{run_harnesses, CaseResult, Harness};
use sil::link::v2x_feed::{load_profile, V2xSource};
use sil::model::config::SystemConfig;
use sil::model::scenarios::cases;
use sil::report::kpi::{aggregate, CaseKpi};
use sil::studies::families::bound::{seen_all, split, Seen};
use sil::studies::families::plot::false_activation_bars;
use sil::studies::families::report::{row, table, trade, trade_table, FamilyReport, FamilyRow};
use sil::studies::families::Family;
use std::path::Path;
use std::sync::Arc;
use v2x::profile::Profile;

/// The two modes: the paper's controller, and with the stop-aware prediction.
const MODES: [(&str, bool); 2] = [("paper", false), ("improved", true)];

/// The V2X of a run and its name in the rows: a profile, its GNSS σ replaced when given.
pub fn v2x_source(v2x: Option<&str>, sigma: Option<f64>) -> Result<(V2xSource, String), CliError> {
    source_of(load_profile(v2x.unwrap_or("ideal"))?, sigma)
}

/// The V2X of `profile` and its name in the rows, its GNSS σ replaced when given.
pub fn source_of(profile: Profile, sigma: Option<f64>) -> Result<(V2xSource, String), CliError> {
    match (profile.chain(), sigma) {
        (_, None) => Ok((V2xSource::of(&profile), profile.name)),
        (None, Some(_)) => Err(CliError::Usage(
            "--gnss-sigma-m needs a CAM-chain --v2x profile (etsi, urban or a file)",
        )),
        (Some(_), Some(s)) if !(0.0..=3.0).contains(&s) => Err(CliError::Usage(
            "--gnss-sigma-m: the GNSS σ per axis must be a number of metres in 0…3",
        )),
        (Some(c), Some(s)) => {
            let mut c = *c;
            c.gnss.sigma_m = s;
            Ok((
                V2xSource::Chain(Arc::new(c)),
                format!("{} (GNSS σ {s} m)", profile.name),
            ))
        }
    }
}

/// Runs every family of `config` (default: the shipped `config/families.toml`) and Table V
/// under the configurations of Table V, in both modes, the 2-stage systems with the V2X of
/// `v2x` (default `ideal`; `sigma` replaces a chain profile's GNSS σ); prints the tables,
/// writes the rows and the trade as JSON to `json`, draws the rows to `plot`.
pub fn false_activations(
    config: Option<&Path>,
    json: Option<&Path>,
    v2x: Option<&str>,
    sigma: Option<f64>,
    plot: Option<&Path>,
) -> CliResult {
    let base = match config {
        Some(p) => Config::load(p)?,
        None => Config::families_default(),
    };
    let (source, v2x_name) = v2x_source(v2x, sigma)?;
    let families = base.families.clone().ok_or(CliError::Usage(
        "the configuration has no [families] table: start from sil/config/families.toml",
    ))?;
    let systems = base.configurations.clone();
    let lists: Vec<_> = Family::ALL
        .iter()
        .map(|&f| (f, families.cases(&base, f)))
        .filter(|(_, c)| !c.is_empty())
        // Clutter stations exist only in a CAM chain: under the ideal V2X its cases would be
        // gap cases counted twice.
        .filter(|(f, _)| *f != Family::Clutter || source.chain().is_some())
        .collect();
    let table_v = cases(&base);
    let per_mode: usize = lists.iter().map(|(_, c)| c.len()).sum::<usize>() + table_v.len();
    let bar = progress_bar((2 * per_mode * systems.len()) as u64);
    // What the sources see of each yielding opponent from its braking onset on.
    let seen: Vec<Vec<Option<Seen>>> = lists
        .iter()
        .map(|(_, list)| seen_all(list, &base, &source))
        .collect();
    // The paper mode's results per family and configuration: its triggers decide what was
    // observable in time, in both modes.
    let mut paper: Vec<Vec<(SystemConfig, Vec<CaseResult>)>> = Vec::new();
    let mut rows: Vec<FamilyRow> = Vec::new();
    let mut trades = Vec::new();
    let mut kpis = Vec::new();
    for (mode, stop_aware) in MODES {
        let mut cfg = base.clone();
        cfg.controller.stop_aware = stop_aware;
        let harnesses = systems
            .iter()
            .map(|s| Ok(Harness::new(&cfg, *s)?.with_v2x(source.clone())))
            .collect::<Result<Vec<_>, CliError>>()?;
        for (f, (family, list)) in lists.iter().enumerate() {
            let runs = run_harnesses(&harnesses, list, &|n| bar.inc(n))?;
            if paper.len() <= f {
                paper.push(runs.iter().map(|r| (r.sys, r.results.clone())).collect());
            }
            for run in &runs {
                let mut r = row(
                    mode,
                    family.name(),
                    &run.sys,
                    &run.results,
                    cfg.world.slot_s,
                );
                let times: Vec<_> = seen[f]
                    .iter()
                    .map(|s| s.map(|s| s.stage_times(&cfg, &run.sys, &source)))
                    .collect();
                if let Some((_, p)) = paper[f].iter().find(|(s, _)| *s == run.sys) {
                    r.observable = Some(split(&run.sys, &run.results, p, &times));
                }
                r.v2x.clone_from(&v2x_name);
                if let Some(p) = v2x.filter(|_| v2x_name != "ideal") {
                    for w in &mut r.worst {
                        w.command.push_str(&format!(" --v2x {p}"));
                        if let Some(s) = sigma {
                            w.command.push_str(&format!(" --gnss-sigma-m {s}"));
                        }
                    }
                }
                rows.push(r);
            }
        }
        let runs = run_harnesses(&harnesses, &table_v, &|n| bar.inc(n))?;
        for run in &runs {
            let k: Vec<CaseKpi> = run.results.iter().map(CaseKpi::from).collect();
            kpis.push((mode, run.sys, aggregate(&k)));
        }
    }
    bar.finish_and_clear();
    // Paper beside improved, configuration by configuration.
    for sys in &systems {
        for (mode, _) in MODES {
            let mine: Vec<&FamilyRow> = rows
                .iter()
                .filter(|r| r.mode == mode && r.config() == *sys)
                .collect();
            if let Some((_, _, k)) = kpis.iter().find(|(m, s, _)| *m == mode && s == sys) {
                trades.push(trade(mode, sys, &mine, k));
            }
        }
    }
    println!("V2X of the 2-stage systems: {v2x_name}");
    print!("{}", table(&rows));
    println!(
        "\nthe trade, paper (p) beside improved (i): false activations over all families, Table V"
    );
    print!("{}", trade_table(&trades));
    println!(
        "\nEvery encounter is a near miss by construction: each activation is a false one. improved = [controller] stop_aware = true."
    );
    if let Some(path) = plot {
        false_activation_bars(&rows, path).map_err(|e| CliError::plot(path, e))?;
    }
    if let Some(path) = json {
        let text = serde_json::to_string_pretty(&FamilyReport {
            rows,
            trade: trades,
        })?;
        std::fs::write(path, text + "\n").map_err(|e| CliError::write(path, e))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The shipped families on two scenarios and two speeds, the clutter family included.
    fn small() -> std::path::PathBuf {
        let text = sil::studies::families::FAMILIES_TOML
            .replace("# scenarios = [1, 2, 21]", "scenarios = [2, 21]")
            .lines()
            .map(|l| match l {
                l if l.starts_with("car = ") => {
                    "car = { ego_kph = [40.0, 60.0], opp_kph = [30.0] }"
                }
                l if l.starts_with("bicycle = ") => {
                    "bicycle = { ego_kph = [40.0], opp_kph = [15.0] }"
                }
                l => l,
            })
            .collect::<Vec<_>>()
            .join("\n")
            // Table V, which the command runs beside the families, on a few variations only.
            + "\n[variations.car]\nopp_kph = [30.0]\nego_kph = [50.0]\nimpact_pct = [50.0]\n\
               [variations.bicycle]\nopp_kph = [15.0]\nego_kph = [40.0]\nimpact_pct = [50.0]\n";
        let p = std::env::temp_dir().join(format!("sil-fa-{}.toml", std::process::id()));
        std::fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn v2x_clutter_fires_only_stage_1_and_only_with_a_gnss_error() {
        let cfg = small();
        let json = cfg.with_extension("json");
        let rows = |v2x: Option<&str>, sigma: Option<f64>| {
            false_activations(Some(&cfg), Some(&json), v2x, sigma, None).unwrap();
            let r: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
            r["rows"].as_array().unwrap().clone()
        };
        let clutter = |rows: &[serde_json::Value], mode: &str| -> (u64, u64, u64) {
            rows.iter()
                .filter(|r| r["family"] == "v2x_clutter" && r["mode"] == mode)
                .fold((0, 0, 0), |(n, p, a), r| {
                    (
                        n + r["encounters"].as_u64().unwrap(),
                        p + r["partial_activations"].as_u64().unwrap(),
                        a + r["aeb_activations"].as_u64().unwrap(),
                    )
                })
        };
        let ideal = rows(None, None);
        // Every row is split by observability; without yielding every encounter is
        // observable, with it the observable activations are a part of all.
        for r in &ideal {
            let n = |k: &str| r[k].as_u64().unwrap();
            assert!(n("observable_encounters") <= n("encounters"), "{r}");
            assert!(n("observable_partial_activations") <= n("partial_activations"));
            assert!(n("observable_aeb_activations") <= n("aeb_activations"));
            if r["family"] != "yield" {
                assert_eq!(n("observable_encounters"), n("encounters"));
                assert_eq!(n("observable_aeb_encounters"), n("encounters"));
                assert_eq!(
                    n("observable_partial_activations"),
                    n("partial_activations")
                );
                assert_eq!(n("observable_aeb_activations"), n("aeb_activations"));
            }
        }
        let unobservable: u64 = ideal
            .iter()
            .filter(|r| r["family"] == "yield")
            .map(|r| {
                r["partial_activations"].as_u64().unwrap()
                    - r["observable_partial_activations"].as_u64().unwrap()
            })
            .sum();
        assert!(
            unobservable > 0,
            "stage 1 fires before some yielding brakes show"
        );
        // The parked-and-oncoming family runs under every V2X; its rows draw to the figure.
        let svg = cfg.with_extension("svg");
        false_activations(Some(&cfg), None, None, None, Some(&svg)).unwrap();
        let drawn = std::fs::read_to_string(&svg).unwrap();
        let _ = std::fs::remove_file(&svg);
        assert!(drawn.contains("parked_oncoming: stage 1 per 1,000 encounters"));
        let exact = rows(Some("etsi"), None);
        let urban = rows(Some("urban"), Some(3.0));
        let _ = std::fs::remove_file(&cfg);
        let _ = std::fs::remove_file(&json);
        assert!(urban.iter().all(|r| r["v2x"] == "urban (GNSS σ 3 m)"));
        // Scenario 2: 2 ego speeds × 2 gaps × 2 meeting times; the one-way 21: 2 ego speeds.
        for rows in [&ideal, &exact, &urban] {
            let po: Vec<_> = rows
                .iter()
                .filter(|r| r["family"] == "parked_oncoming")
                .collect();
            assert_eq!(po.len(), 2 * 12);
            assert!(po.iter().all(|r| r["encounters"] == 10));
        }
        // The ideal V2X has no clutter stations: the family is not run.
        assert_eq!(clutter(&ideal, "paper").0, 0);
        // 2 scenarios × 2 speeds × 2 PETs × 12 configurations.
        assert_eq!(clutter(&exact, "paper").0, 2 * 2 * 2 * 12);
        // Exact positions: the paper's mode lays standing cars across the lane, the improved
        // one along it.
        assert!(clutter(&exact, "paper").1 > 0);
        assert_eq!(clutter(&exact, "improved").1, 0);
        // A 3 m GNSS error puts parked cars in the lane for both modes; never the AEB.
        assert!(clutter(&urban, "improved").1 > 0);
        for rows in [&ideal, &exact, &urban] {
            assert_eq!(clutter(rows, "paper").2 + clutter(rows, "improved").2, 0);
        }
    }
}
