//! `sil sweep`: any set of cases from a configuration file, one CSV row per case; with
//! `--shard K/N` the K-th of N parts of it (see `sil::studies::shard`) and its manifest.

use crate::cli::{progress_bar, CliError, CliResult};
use serde::Serialize;
use sil::config::{Config, OpponentKind, Scalar, SystemConfig};
use sil::engine::{CaseResult, Harness};
use sil::model::scenarios::Case;
use sil::studies::b2b::run::{reset_saturations, take_saturations};
use sil::studies::curves::{self, Tally};
use sil::studies::shard::{
    case_costs, rows_of_cases, run_harness_rows_of_cases, shard_cases, Manifest, Shard,
};
use sil::studies::sweep::Column;
use std::io::Write;
use std::ops::Range;
use std::path::{Path, PathBuf};

/// One CSV row of `sil sweep`.
#[derive(Debug, Serialize)]
pub struct SweepRow {
    /// Scenario number.
    pub scenario: u32,
    /// Opponent kind.
    pub opponent: &'static str,
    /// Ego speed (km/h).
    pub ego_kph: f64,
    /// Opponent speed (km/h).
    pub opp_kph: f64,
    /// Unbraked impact location (%).
    pub impact_pct: f64,
    /// System.
    pub system: &'static str,
    /// Stage 1's threshold (s), empty for AEB.
    pub ttc_threshold_s: Option<f64>,
    /// Sensor set.
    pub sensor_set: &'static str,
    /// Crashed.
    pub crashed: bool,
    /// Impact speed (km/h), empty when avoided.
    pub impact_kph: Option<f64>,
    /// Impact location along the opponent (%), empty when avoided.
    pub impact_location_pct: Option<f64>,
    /// Zone A/B/C, empty when avoided.
    pub zone: Option<String>,
    /// Sev. ego (%).
    pub sev_ego_pct: f64,
    /// Sev. opp (%).
    pub sev_opp_pct: f64,
    /// Stage 1's first trigger (s).
    pub partial_trigger_s: Option<f64>,
    /// Stage 2's first trigger (s).
    pub emergency_trigger_s: Option<f64>,
    /// End of the case (s).
    pub end_s: f64,
    /// The V2X profile (V2X sweeps only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub v2x_profile: Option<String>,
    /// The V2X axis varied (`loss_p`, `latency_s`, `gnss_sigma_m`, `penetration`; `none`
    /// for AEB rows).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub v2x_axis: Option<&'static str>,
    /// Its value.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub v2x_value: Option<f64>,
    /// The seed index.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub seed: Option<u32>,
}

/// The CSV row of one result (of a V2X sweep's `column`).
pub fn sweep_row(sys: &SystemConfig, column: Option<&Column>, r: &CaseResult) -> SweepRow {
    let o = &r.outcome;
    SweepRow {
        scenario: r.case.scenario.id,
        opponent: match r.case.scenario.opponent {
            OpponentKind::Car => "car",
            OpponentKind::Bicycle => "bicycle",
        },
        ego_kph: r.case.variation.ego_kph,
        opp_kph: r.case.variation.opp_kph,
        impact_pct: r.case.variation.impact_pct,
        system: sys.system.name(),
        ttc_threshold_s: sys.ttc_threshold_s,
        sensor_set: sys.sensor_set.name(),
        crashed: o.crashed(),
        impact_kph: o.contact.map(|c| c.ego_speed * 3.6),
        impact_location_pct: o.contact.map(|c| c.location * 100.0),
        zone: o.contact.map(|c| format!("{:?}", c.zone)),
        sev_ego_pct: o.sev_ego * 100.0,
        sev_opp_pct: o.sev_opp * 100.0,
        partial_trigger_s: o.partial_trigger_s,
        emergency_trigger_s: o.emergency_trigger_s,
        end_s: o.end_s,
        v2x_profile: column.map(|c| c.profile.clone()),
        v2x_axis: column.map(|c| c.axis),
        v2x_value: column.map(|c| c.value),
        seed: column.map(|c| c.seed),
    }
}

/// `sil sweep`: the whole sweep, or with `shard` its K-th of N and a manifest beside `out`
/// ([`manifest_path`]); the controller in `scalar`, every slot stepped with `every_slot`.
pub fn sweep(
    config: &Path,
    out: &Path,
    shard: Option<Shard>,
    scalar: Scalar,
    every_slot: bool,
    plot: Option<&Path>,
) -> CliResult {
    let mut cfg = Config::load(config)?;
    cfg.scalar = scalar;
    if every_slot {
        cfg = cfg.every_slot();
    }
    reset_saturations();
    let systems = cfg
        .sweep
        .as_ref()
        .and_then(|s| s.configurations.clone())
        .unwrap_or_else(|| cfg.configurations.clone());
    let columns = match cfg.sweep.as_ref().and_then(|s| s.v2x.as_ref()) {
        Some(v) => Some(v.columns(&systems).map_err(CliError::SweepV2x)?),
        None => None,
    };
    let harnesses = match &columns {
        Some(cols) => cols
            .iter()
            .map(|c| Ok(Harness::new(&cfg, c.sys)?.with_v2x(c.source.clone())))
            .collect::<Result<Vec<_>, CliError>>()?,
        None => systems
            .iter()
            .map(|s| Harness::new(&cfg, *s))
            .collect::<Result<Vec<_>, _>>()?,
    };
    if plot.is_some() && (columns.is_none() || shard.is_some()) {
        return Err(CliError::Usage(
            "--plot draws the benefit curves of a whole sweep with V2X axes ([sweep.v2x]), not of a shard",
        ));
    }
    let cases = cfg.sweep_or_all().cases(&cfg);
    let costs = case_costs(&cfg, &cases);
    let mine = shard_cases(&costs, shard.unwrap_or(Shard::WHOLE));
    let rows = rows_of_cases(mine.clone(), harnesses.len(), cases.len());
    if shard.is_some() {
        // A manifest left from an earlier run must not vouch for the CSV written now.
        let path = manifest_path(out);
        if path.exists() {
            std::fs::remove_file(&path).map_err(|e| CliError::write(&path, e))?;
        }
    }
    let bar = progress_bar(rows.iter().map(|r| r.len() as u64).sum());
    let sweep = Sweep {
        harnesses: &harnesses,
        columns: columns.as_deref(),
        cases: &cases,
    };
    let mut tally = plot.map(|_| Tally::default());
    write_sweep(out, &sweep, mine.clone(), &mut tally, &|n| bar.inc(n))?;
    bar.finish_and_clear();
    if let (Some(p), Some(t), Some(cols)) = (plot, &tally, &columns) {
        let cs = curves::curves(t, cols);
        curves::draw(&cs, p).map_err(|e| CliError::plot(p, e))?;
        let json = p.with_extension("json");
        std::fs::write(&json, serde_json::to_string_pretty(&cs)? + "\n")
            .map_err(|e| CliError::write(&json, e))?;
        println!(
            "benefit curves drawn to {}, values in {}",
            p.display(),
            json.display()
        );
    }
    match shard {
        None => println!(
            "{} cases × {} configurations written to {}",
            cases.len(),
            harnesses.len(),
            out.display()
        ),
        Some(s) => {
            let cost = costs[mine.clone()].iter().sum::<u64>() * harnesses.len() as u64;
            let m = Manifest::new(cfg.hash()?, s, harnesses.len(), cases.len(), &rows, cost);
            let path = manifest_path(out);
            let json = serde_json::to_string_pretty(&m)?;
            std::fs::write(&path, json + "\n").map_err(|e| CliError::write(&path, e))?;
            println!(
                "shard {s}: cases {}..{} of {} × {} configurations ({} rows) written to {}, manifest {}",
                mine.start,
                mine.end,
                cases.len(),
                harnesses.len(),
                m.rows,
                out.display(),
                path.display()
            );
        }
    }
    if scalar == Scalar::Fixed {
        let s = take_saturations();
        println!(
            "controller in fixed point (Q32.32): {} saturations {s:?}",
            s.total()
        );
    }
    Ok(())
}

/// `sil sweep --distribution D`: every combination of the distribution's parameter values on
/// its scenario file (or `xosc`), run for the configuration's systems, rows as `sil sweep`'s.
/// Every combination must imply the same contact time (it is the configuration's).
pub fn sweep_distribution(
    distribution: &Path,
    xosc: Option<&Path>,
    config: Option<&Path>,
    out: &Path,
    scalar: Scalar,
    every_slot: bool,
) -> CliResult {
    let mut cfg = crate::cli::load_config(config)?;
    cfg.scalar = scalar;
    if every_slot {
        cfg = cfg.every_slot();
    }
    let text =
        std::fs::read_to_string(distribution).map_err(|e| CliError::read(distribution, e))?;
    let dist = sil::model::openscenario::import::distribution(&text).map_err(|source| {
        CliError::OpenScenario {
            path: distribution.to_owned(),
            source,
        }
    })?;
    let scenario_file = match xosc {
        Some(p) => p.to_owned(),
        None => distribution
            .parent()
            .unwrap_or(Path::new("."))
            .join(&dist.scenario_file),
    };
    let mut cases = Vec::new();
    let mut contact = None;
    for values in dist.combinations() {
        let mut c = cfg.clone();
        cases.push(crate::cli::export::import_case(
            &mut c,
            &scenario_file,
            &values,
        )?);
        let t = c.world.contact_time_s;
        if contact.is_some_and(|t0| t0 != t) {
            return Err(CliError::Usage(
                "the distribution's cases imply different contact times: one sweep runs one world.contact_time_s",
            ));
        }
        contact = Some(t);
    }
    if let Some(t) = contact {
        cfg.sim.world.contact_time_s = t;
    }
    let systems = cfg
        .sweep
        .as_ref()
        .and_then(|s| s.configurations.clone())
        .unwrap_or_else(|| cfg.configurations.clone());
    let harnesses = systems
        .iter()
        .map(|s| Harness::new(&cfg, *s))
        .collect::<Result<Vec<_>, _>>()?;
    let bar = progress_bar((cases.len() * harnesses.len()) as u64);
    let sweep = Sweep {
        harnesses: &harnesses,
        columns: None,
        cases: &cases,
    };
    write_sweep(out, &sweep, 0..cases.len(), &mut None, &|n| bar.inc(n))?;
    bar.finish_and_clear();
    println!(
        "{} cases of {} × {} configurations written to {}",
        cases.len(),
        scenario_file.display(),
        harnesses.len(),
        out.display()
    );
    Ok(())
}

/// The manifest beside a shard's CSV `out`: `out.manifest.json`.
pub fn manifest_path(out: &Path) -> PathBuf {
    let mut name = out.as_os_str().to_owned();
    name.push(".manifest.json");
    PathBuf::from(name)
}

/// Rows run at a time: enough for thousands of parallel chunks, few enough that the results
/// held in memory stay small.
const BLOCK: usize = 1 << 16;

/// Runs cases `mine` for every configuration and writes their rows to `out` in row order
/// (configuration-major), in blocks of cases: each case runs once for all configurations
/// (the shared run; blocks of rows, configuration-major, would hold one or two configurations
/// each: 1.8 × the CPU time, measured on a campaign of 657,972 rows). The rows of the first
/// configuration go to `out` as they come, those of each further one to a spill file beside
/// it (`out.config-K.part`), appended in order at the end: memory stays bounded by the
/// block, and the file is byte for byte the one a row-by-row writer makes.
fn write_sweep(
    out: &Path,
    sweep: &Sweep<'_>,
    mine: Range<usize>,
    tally: &mut Option<Tally>,
    progress: &(dyn Fn(u64) + Sync),
) -> CliResult {
    let spills: Vec<PathBuf> = (1..sweep.harnesses.len())
        .map(|k| spill_path(out, k))
        .collect();
    let result = write_blocks(out, &spills, sweep, mine, tally, progress);
    for path in &spills {
        // Best effort: a spill left behind by a failure is named after the output.
        let _ = std::fs::remove_file(path);
    }
    result
}

/// [`write_sweep`]'s work, spill files already named.
fn write_blocks(
    out: &Path,
    spills: &[PathBuf],
    sweep: &Sweep<'_>,
    mine: Range<usize>,
    tally: &mut Option<Tally>,
    progress: &(dyn Fn(u64) + Sync),
) -> CliResult {
    let (harnesses, cases) = (sweep.harnesses, sweep.cases);
    let all_rows = 0..harnesses.len() * cases.len();
    let mut main = csv::Writer::from_path(out).map_err(|e| CliError::csv(out, e))?;
    let mut rest = spills
        .iter()
        .map(|p| {
            csv::WriterBuilder::new()
                .has_headers(false)
                .from_path(p)
                .map_err(|e| CliError::csv(p, e))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let per_block = (BLOCK / harnesses.len().max(1)).max(1);
    for start in mine.clone().step_by(per_block) {
        let block = start..(start + per_block).min(mine.end);
        let results =
            run_harness_rows_of_cases(harnesses, cases, all_rows.clone(), block, progress)?;
        for r in &results {
            let column = sweep.columns.map(|c| &c[r.config]);
            if let Some(t) = tally.as_mut() {
                t.add(r.config, &r.result);
            }
            let row = sweep_row(harnesses[r.config].sys(), column, &r.result);
            match r.config {
                0 => main.serialize(row).map_err(|e| CliError::csv(out, e))?,
                k => {
                    let p = &spills[k - 1];
                    rest[k - 1]
                        .serialize(row)
                        .map_err(|e| CliError::csv(p, e))?
                }
            }
        }
    }
    main.flush().map_err(|e| CliError::write(out, e))?;
    let mut file = main
        .into_inner()
        .map_err(|e| CliError::write(out, e.into_error()))?;
    for (w, p) in rest.into_iter().zip(spills) {
        w.into_inner()
            .map_err(|e| CliError::write(p, e.into_error()))?;
        let mut part = std::fs::File::open(p).map_err(|e| CliError::write(p, e))?;
        std::io::copy(&mut part, &mut file).map_err(|e| CliError::write(out, e))?;
    }
    file.flush().map_err(|e| CliError::write(out, e))?;
    Ok(())
}

/// What a sweep runs: one column of rows per harness (a configuration, or with V2X axes a
/// configuration at one axis value and seed), over the cases.
struct Sweep<'a> {
    harnesses: &'a [Harness],
    columns: Option<&'a [Column]>,
    cases: &'a [Case],
}

/// The spill file of configuration `config` beside `out`.
fn spill_path(out: &Path, config: usize) -> PathBuf {
    let mut name = out.as_os_str().to_owned();
    name.push(format!(".config-{config}.part"));
    PathBuf::from(name)
}

#[cfg(test)]
mod v2x_tests {
    use super::*;

    #[test]
    fn a_v2x_sweep_writes_a_row_per_case_column_and_seed_and_its_curves() {
        let d = std::env::temp_dir().join(format!("sil-v2x-sweep-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        let (out, svg) = (d.join("v2x.csv"), d.join("v2x.svg"));
        let config = Path::new(env!("CARGO_MANIFEST_DIR")).join("config/sweep_v2x_test.toml");
        sweep(&config, &out, None, Scalar::F32, false, Some(&svg)).unwrap();
        let mut rows = csv::Reader::from_path(&out).unwrap();
        let header: Vec<String> = rows.headers().unwrap().iter().map(str::to_owned).collect();
        let records: Vec<csv::StringRecord> = rows.records().map(Result::unwrap).collect();
        let curves: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(svg.with_extension("json")).unwrap())
                .unwrap();
        assert!(std::fs::metadata(&svg).unwrap().len() > 1000);
        let _ = std::fs::remove_dir_all(&d);
        assert_eq!(
            header[header.len() - 4..],
            ["v2x_profile", "v2x_axis", "v2x_value", "seed"]
        );
        // 20 cases; AEB: one column per seed (2); 2-stage: 4 axes × 2 values × 2 seeds.
        assert_eq!(records.len(), 20 * (2 + 16));
        let col = |name: &str| header.iter().position(|h| h == name).unwrap();
        let (axis, value, crashed) = (col("v2x_axis"), col("v2x_value"), col("crashed"));
        let crashes = |a: &str, v: &str| {
            records
                .iter()
                .filter(|r| &r[axis] == a && &r[value] == v)
                .filter(|r| &r[crashed] == "true")
                .count()
        };
        // Nobody equipped is no V2X: more crashes than everyone equipped; a 90 % loss
        // likewise against none.
        assert!(crashes("penetration", "0.0") > crashes("penetration", "1.0"));
        assert!(crashes("loss_p", "0.9") > crashes("loss_p", "0.0"));
        // Unequipped opponents send nothing: the seeds do not matter.
        let curves = curves.as_array().unwrap();
        assert_eq!(
            curves.len(),
            4,
            "one curve per axis for the one 2-stage configuration"
        );
        let pen = curves.iter().find(|c| c["axis"] == "penetration").unwrap();
        assert_eq!(pen["points"][0]["ci95"][0], 0.0);
        assert_eq!(pen["points"][0]["seeds"], 2);
    }
}
