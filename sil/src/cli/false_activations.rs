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
use sil::studies::trade::plot::trade_chart;
use sil::studies::trade::{case_count, run, trade_points_table, TradeConfig};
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
    let lists = families.runs(&base, source.chain().is_some());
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

/// `sil false-activations --trade`: the families of `config` (default: the shipped ones) and
/// its `[trade]` (default: the shipped `config/trade.toml`), every setting under each V2X of
/// the sweep; prints the points and the fronts, writes them as JSON to `json`, draws the
/// chart to `plot`.
pub fn trade_chart_run(
    config: Option<&Path>,
    json: Option<&Path>,
    plot: Option<&Path>,
) -> CliResult {
    let base = match config {
        Some(p) => Config::load(p)?,
        None => Config::trade_default(),
    };
    let families = base.families.clone().ok_or(CliError::Usage(
        "the configuration has no [families] table: start from sil/config/families.toml",
    ))?;
    let sweep = base.trade.clone().unwrap_or_else(TradeConfig::shipped);
    let sources = sweep
        .v2x
        .iter()
        .map(|p| v2x_source(Some(p), None))
        .collect::<Result<Vec<_>, CliError>>()?;
    let bar = progress_bar(case_count(&base, &families, &sweep, &sources));
    let started = std::time::Instant::now();
    let report = run(&base, &families, &sweep, &sources, &|n| bar.inc(n))?;
    bar.finish_and_clear();
    print!("{}", trade_points_table(&report));
    println!(
        "{} settings × {} V2X in {:.1} s. Every encounter is a near miss: each activation is a false one. The front: no other point has at least as many avoided and at most as many stage-1 false activations, one of them strictly.",
        sweep.settings().len(),
        sources.len(),
        started.elapsed().as_secs_f64()
    );
    if let Some(path) = plot {
        trade_chart(&report, path).map_err(|e| CliError::plot(path, e))?;
    }
    if let Some(path) = json {
        let text = serde_json::to_string_pretty(&report)?;
        std::fs::write(path, text + "\n").map_err(|e| CliError::write(path, e))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The shipped families on two scenarios and two speeds, the clutter family included.
    fn small(tag: &str) -> std::path::PathBuf {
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
        let p = std::env::temp_dir().join(format!("sil-fa-{tag}-{}.toml", std::process::id()));
        std::fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn the_trade_points_are_the_false_activation_trade_rows_of_their_settings() {
        let families = small("trade");
        let text = std::fs::read_to_string(&families).unwrap()
            + "\n[trade]\nsensor_set = \"mid\"\nv2x = [\"ideal\", \"urban\"]\n[trade.axes]\n\
               partial_ttc_s = [1.5, 2.0]\nstop_aware.min_decel = [1.0, 2.5]\n";
        let cfg = families.with_extension("trade.toml");
        std::fs::write(&cfg, text).unwrap();
        let json = cfg.with_extension("trade.json");
        let svg = cfg.with_extension("trade.svg");
        trade_chart_run(Some(&cfg), Some(&json), Some(&svg)).unwrap();
        let report: sil::studies::trade::TradeReport =
            serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
        let drawn = std::fs::read_to_string(&svg).unwrap();
        assert!(drawn.contains("V2X urban") && drawn.contains("shipped"));
        // Paper at 1.5 and 2 s, the shipped defaults, improved at 2 s and at 2.5 m/s².
        assert_eq!(report.points.len(), 2 * 5);
        assert_eq!(report.fronts.len(), 2);
        for (f, v2x) in report.fronts.iter().zip(["ideal", "urban"]) {
            assert_eq!(f.v2x, v2x);
            false_activations(Some(&families), Some(&json), Some(v2x), None, None).unwrap();
            let fa: FamilyReport =
                serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
            let row = |mode: &str, label: &str| {
                fa.trade
                    .iter()
                    .find(|t| t.mode == mode && t.configuration == label)
                    .unwrap()
                    .clone()
            };
            let mine: Vec<&sil::studies::trade::TradePoint> =
                report.points.iter().filter(|p| p.v2x == v2x).collect();
            assert_eq!(mine.len(), 5);
            // The paper's mode at the default threshold is its trade row, to the bit; so are
            // the others that change only the threshold.
            assert_eq!(mine[0].trade, row("paper", "mid - 1.5 s"), "{v2x}");
            assert_eq!(mine[1].trade, row("paper", "mid - 2 s"), "{v2x}");
            assert_eq!(mine[2].trade, row("improved", "mid - 1.5 s"), "{v2x}");
            assert_eq!(mine[3].trade, row("improved", "mid - 2 s"), "{v2x}");
            assert!(mine[2].shipped && mine.iter().filter(|p| p.shipped).count() == 1);
            assert_eq!(mine[4].overrides["stop_aware.min_decel"], 2.5);
            assert_eq!(mine[4].values["stop_aware.corridor_margin"], 0.0);
            assert!(!mine[0].values.contains_key("stop_aware.min_decel"));
            // The front as the points say, and the shipped point's place on it.
            let xy: Vec<(f64, f64)> = mine
                .iter()
                .map(|p| (p.trade.partial_per_1000, p.trade.avoided_pct))
                .collect();
            let on = sil::studies::trade::front(&xy);
            assert_eq!(mine.iter().map(|p| p.on_front).collect::<Vec<_>>(), on);
            assert_eq!(f.shipped_on_front, on[2]);
            assert_eq!(f.points.len(), on.iter().filter(|o| **o).count());
            // The AEB's false activations are the families' over every encounter.
            let aeb: u64 = fa
                .rows
                .iter()
                .filter(|r| r.mode == "paper" && r.config().label() == "mid - 1.5 s")
                .map(|r| r.aeb_activations)
                .sum();
            let n = mine[0].trade.encounters as f64;
            assert!((mine[0].trade.aeb_per_1000 - 1000.0 * aeb as f64 / n).abs() < 1e-9);
        }
        for f in [&families, &cfg, &json, &svg] {
            let _ = std::fs::remove_file(f);
        }
    }

    #[test]
    fn v2x_clutter_fires_only_stage_1_and_only_with_a_gnss_error() {
        let cfg = small("clutter");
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
