//! The acceptance target: the full reproduction of the paper's Table V (12 configurations ×
//! 4175 cases) lands within ±2 points on avoided crashes and ±0.5 point on each severity, and
//! the three 2 s rows avoid every crash. About 15 s of CPU in release (CI runs `--release`).

use sil::config::Config;
use sil::report::{Report, AVOIDED_TOLERANCE, SEVERITY_TOLERANCE};
use sil::runner::run_all;
use sil::scenarios::cases;

#[test]
fn table_v_is_reproduced_within_tolerance() {
    let mut cfg = Config::default();
    cfg.timing.enabled = false;
    let all = cases(&cfg);
    assert_eq!(all.len(), 4175);
    let runs = run_all(&cfg, &cfg.configurations, &all, &|_| {}).expect("harness");
    let report = Report::new(&cfg, &runs, 0.0);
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
