//! The acceptance targets of the full reproduction of the paper's Table V (12 configurations
//! × 4175 cases): the direct run lands within ±2 points on avoided crashes and ±0.5 point on
//! each severity, and the three 2 s rows avoid every crash; the same run over CAN (the DBC's
//! quantisation) stays within 0.2 points of it on every KPI, and no frame is rejected or
//! lost. The direct run is shared by both tests. About 15 s (direct) + 60 s (CAN) of CPU in
//! release (CI runs `--release`); ~40 s wall on 2 cores.

use std::sync::OnceLock;

use sil::config::Config;
use sil::report::{CanComparison, Report, AVOIDED_TOLERANCE, SEVERITY_TOLERANCE};
use sil::run::{run_all, run_all_over, ConfigRun, Transport};
use sil::world::scenarios::cases;

/// The largest KPI difference over CAN that still counts as "not material" (points).
const CAN_TOLERANCE_PTS: f64 = 0.2;

fn config() -> Config {
    let mut cfg = Config::default();
    cfg.timing.enabled = false;
    cfg
}

/// The direct run of every configuration, computed once for both tests.
fn direct() -> &'static (Report, Vec<ConfigRun>) {
    static DIRECT: OnceLock<(Report, Vec<ConfigRun>)> = OnceLock::new();
    DIRECT.get_or_init(|| {
        let cfg = config();
        let all = cases(&cfg);
        assert_eq!(all.len(), 4175);
        let runs = run_all(&cfg, &cfg.configurations, &all, &|_| {}).expect("harness");
        (Report::new(&cfg, &runs, 0.0), runs)
    })
}

#[test]
fn table_v_is_reproduced_within_tolerance() {
    let (report, _) = direct();
    assert_eq!(report.rows.len(), 12);
    let mut failures = Vec::new();
    for row in &report.rows {
        let paper = row
            .paper
            .expect("every default configuration is in Table V");
        let d = [
            row.avoided_pct - paper.avoided_pct,
            row.sev_ego_pct - paper.sev_ego_pct,
            row.sev_opp_pct - paper.sev_opp_pct,
        ];
        if d[0].abs() > AVOIDED_TOLERANCE
            || d[1].abs() > SEVERITY_TOLERANCE
            || d[2].abs() > SEVERITY_TOLERANCE
        {
            failures.push(format!("{}: diffs {d:?}", row.label()));
        }
        if row.ttc_threshold_s == Some(2.0) {
            assert_eq!(row.crashes, 0, "{}: a 2 s row crashed", row.label());
            assert_eq!(row.avoided_pct, 100.0);
        }
        assert_eq!(row.capped, 0, "{}: a case hit the time cap", row.label());
        assert_eq!(row.per_scenario.len(), 35);
        let cases: usize = row.per_scenario.iter().map(|s| s.cases).sum();
        assert_eq!(cases, 4175);
    }
    assert!(failures.is_empty(), "out of tolerance:\n{}", report.table());
}

#[test]
fn over_can_every_row_stays_within_0_2_points_of_the_direct_run() {
    let (report, runs) = direct();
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
        let steps: u64 = run.results.iter().map(|r| u64::from(r.outcome.steps)).sum();
        assert!(row.bus.frames >= 7 * steps, "{table}");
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
