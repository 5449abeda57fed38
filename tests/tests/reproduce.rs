//! The acceptance targets of the full reproduction of the paper's Table V (12 configurations
//! × 4175 cases): the direct run lands within ±2 points on avoided crashes and ±0.5 point on
//! each severity, and the three 2 s rows avoid every crash; the same run over CAN (the DBC's
//! quantisation) stays within 0.2 points of it on every KPI, and no frame is rejected or
//! lost; the fast run equals the slot-by-slot one exactly. The direct run is shared by the
//! tests. About 5 s (direct) + 15 s (slot by slot) + 60 s (CAN) of CPU;
//! ~40 s wall on 2 cores.
//!
//! Golden results: the direct report without its host timing ([`Report::golden_json`]) must
//! equal `tests/golden/reproduce.json` byte for byte, so any drift fails, even one the
//! paper's tolerance would let pass. After a change that is meant to move the results,
//! rewrite the file and commit it with the reason:
//!
//! ```text
//! BLESS=1 cargo test -p integration-tests --test reproduce golden
//! ```

use std::path::PathBuf;
use std::sync::OnceLock;

use sil::config::Config;
use sil::engine::{run_all_over, run_case, CaseResult, ConfigRun, Harness, Transport};
use sil::model::scenarios::cases;
use sil::report::timeline::Timeline;
use sil::report::{CanComparison, Report};
use sil::studies::reproduce::{reproduce, Reproduction};

/// The largest KPI difference over CAN that still counts as "not material" (points).
const CAN_TOLERANCE_PTS: f64 = 0.2;

fn config() -> Config {
    let mut cfg = Config::default();
    cfg.timing.enabled = false;
    cfg
}

/// The direct run of every configuration, as `sil reproduce` makes it, computed once.
fn direct() -> &'static Reproduction {
    static DIRECT: OnceLock<Reproduction> = OnceLock::new();
    DIRECT.get_or_init(|| reproduce(&config(), false, &|_| {}).expect("harness"))
}

#[test]
fn table_v_is_reproduced_within_tolerance() {
    let report = &direct().report;
    assert_eq!(report.rows.len(), 12);
    assert_eq!(report.cases_per_configuration, 4175);
    for row in &report.rows {
        assert!(row.paper.is_some(), "{}: not in Table V", row.label());
        if row.ttc_threshold_s == Some(2.0) {
            assert_eq!(row.crashes, 0, "{}: a 2 s row crashed", row.label());
            assert_eq!(row.avoided_pct, 100.0);
        }
        assert_eq!(row.capped, 0, "{}: a case hit the time cap", row.label());
        assert_eq!(row.per_scenario.len(), 35);
        let cases: usize = row.per_scenario.iter().map(|s| s.cases).sum();
        assert_eq!(cases, 4175);
    }
    assert!(
        report.all_within_tolerance(),
        "out of tolerance:\n{}",
        report.table()
    );
}

/// The committed golden report.
fn golden_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("golden/reproduce.json")
}

#[test]
fn golden_report_is_unchanged_to_the_last_bit() {
    let now = direct().report.golden_json();
    let path = golden_path();
    if std::env::var_os("BLESS").is_some_and(|v| v == "1") {
        std::fs::write(&path, &now).expect("write the golden file");
        return;
    }
    let golden = std::fs::read_to_string(&path).expect("the golden file");
    if now != golden {
        let first = now
            .lines()
            .zip(golden.lines())
            .position(|(a, b)| a != b)
            .unwrap_or(now.lines().count().min(golden.lines().count()));
        let line = |s: &str| s.lines().nth(first).unwrap_or("(none)").to_owned();
        panic!(
            "the report differs from {} from line {}: now `{}`, golden `{}`\n\
             (after an intended change: BLESS=1 cargo test -p integration-tests --test reproduce golden)",
            path.display(),
            first + 1,
            line(&now),
            line(&golden)
        );
    }
}

#[test]
fn over_can_every_row_stays_within_0_2_points_of_the_direct_run() {
    let Reproduction {
        report,
        direct: runs,
        ..
    } = direct();
    let cfg = config();
    let all = cases(&cfg);
    let can_runs =
        run_all_over(&cfg, &cfg.configurations, &all, Transport::Can, &|_| {}).expect("bus");
    let cmp = CanComparison::new(report, runs, &can_runs, 0.0);
    let table = cmp.table();
    assert_eq!(cmp.rows.len(), 12);
    for (row, run) in cmp.rows.iter().zip(&can_runs) {
        let d = [
            row.diff_avoided_pts,
            row.diff_sev_ego_pts,
            row.diff_sev_opp_pts,
        ];
        assert!(
            d.iter().all(|d| d.abs() <= CAN_TOLERANCE_PTS),
            "{} {:?}: {d:?}\n{table}",
            row.sensor_set,
            row.ttc_threshold_s
        );
        assert_eq!(row.bus.rejected_frames, 0, "{table}");
        assert_eq!(row.bus.lost, 0, "timeouts or lost objects\n{table}");
        // Every slot put its 7 fixed frames on the bus: the controller saw nothing else.
        assert!(row.bus.frames >= 7 * run.steps(), "{table}");
    }
    assert!(cmp.max_abs_diff_pts <= CAN_TOLERANCE_PTS, "{table}");
    assert!(cmp.buses_clean());
    assert_json_gains_only_can(report, &cmp);
}

/// `reproduce --can` adds `can` to the JSON and leaves the rest of its shape alone.
fn assert_json_gains_only_can(report: &Report, cmp: &CanComparison) {
    let parse = |r: &Report| -> serde_json::Value {
        serde_json::from_str(&r.to_json()).expect("valid JSON")
    };
    let plain = parse(report);
    assert!(plain.get("can").is_none());
    let mut with_can = report.clone();
    with_can.can = Some(cmp.clone());
    let mut v = parse(&with_can);
    assert_eq!(v["can"]["rows"].as_array().map(Vec::len), Some(12));
    let max = v["can"]["max_abs_diff_pts"].as_f64().expect("a number");
    assert!((max - cmp.max_abs_diff_pts).abs() < 1e-12, "{max}");
    assert_eq!(v["can"]["rows"][0]["bus"]["rejected_frames"], 0);
    v.as_object_mut().map(|o| o.remove("can"));
    assert_eq!(v, plain);
}

/// The fast run (one shared world per case while every controller idles, idle slots not
/// stepped) is exactly the slot-by-slot run: every outcome of all 50,100 cases equal to the
/// last bit (contact, trigger times, slots, end speed), and so every KPI.
#[test]
fn fast_forward_gives_exactly_the_slot_by_slot_results() {
    let fast = &direct().direct;
    let cfg = config().every_slot();
    let all = cases(&cfg);
    let slow =
        run_all_over(&cfg, &cfg.configurations, &all, Transport::Direct, &|_| {}).expect("harness");
    assert_eq!(fast.len(), slow.len());
    for (f, s) in fast.iter().zip(&slow) {
        assert_eq!(f.sys, s.sys);
        assert_eq!(f.results.len(), 4175);
        for (a, b) in f.results.iter().zip(&s.results) {
            assert_eq!(a, b, "{:?}", f.sys);
        }
    }
    assert_eq!(
        Report::new(&cfg, &slow, 0.0).golden_json(),
        direct().report.golden_json()
    );
}

/// `sil run`'s path (one configuration, watched by the timeline, every slot stepped) and
/// `reproduce`'s (cohorts of all configurations, idle slots skipped) are the same slot loop:
/// a seeded sample of Table V's cases gives identical outcomes (contact, trigger times, slots,
/// end speed) and identical KPIs both ways.
#[test]
fn sil_run_gives_exactly_what_reproduce_gave_for_a_sample_of_cases() {
    let cfg = config();
    let all = cases(&cfg);
    let fast = &direct().direct;
    assert_eq!(fast.len(), 12);
    // xorshift64, fixed seed: the same 97 cases on every machine.
    let mut x = 0x9E37_79B9_7F4A_7C15_u64;
    let mut sample: Vec<usize> = (0..97)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x % all.len() as u64) as usize
        })
        .collect();
    sample.sort_unstable();
    sample.dedup();
    assert!(sample.len() > 90, "{} distinct cases", sample.len());
    let mut watched_runs = Vec::new();
    let mut batch_runs = Vec::new();
    for run in fast {
        assert_eq!(run.results.len(), all.len());
        let h = Harness::new(&cfg, run.sys).expect("harness");
        let mut watched = Vec::new();
        let mut batch = Vec::new();
        for &i in &sample {
            let mut timeline = Timeline::default();
            let outcome = run_case(&h, &all[i], None, &mut timeline).expect("case");
            assert!(!timeline.events.is_empty(), "the timeline saw case {i}");
            let from_batch = run.results[i];
            assert_eq!(from_batch.case, all[i]);
            assert_eq!(outcome, from_batch.outcome, "{:?} case {i}", run.sys);
            watched.push(CaseResult {
                case: all[i],
                outcome,
            });
            batch.push(from_batch);
        }
        let empty = ConfigRun {
            sys: run.sys,
            results: Vec::new(),
            timing: run.timing.clone(),
        };
        watched_runs.push(ConfigRun {
            results: watched,
            ..empty.clone()
        });
        batch_runs.push(ConfigRun {
            results: batch,
            ..empty
        });
    }
    let triggered = batch_runs
        .iter()
        .flat_map(|r| &r.results)
        .filter(|r| {
            r.outcome.partial_trigger_s.is_some() || r.outcome.emergency_trigger_s.is_some()
        })
        .count();
    assert!(
        triggered > 100,
        "the sample brakes: {triggered} triggered cases"
    );
    assert_eq!(
        Report::new(&cfg, &watched_runs, 0.0).golden_json(),
        Report::new(&cfg, &batch_runs, 0.0).golden_json()
    );
}
