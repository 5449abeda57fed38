//! Runs are deterministic: one worker thread and several give byte-identical report JSON
//! (host timing stripped, as it is the one thing measured rather than simulated).

use sil::config::Config;
use sil::engine::run_all;
use sil::model::scenarios::cases;
use sil::report::Report;

fn report_json(threads: usize) -> String {
    let mut cfg = Config::default();
    cfg.timing.enabled = false;
    // One scenario of each use case and opponent: every code path, a fraction of the time.
    let keep = [1, 11, 21, 31, 35];
    let subset: Vec<_> = cases(&cfg)
        .into_iter()
        .filter(|c| keep.contains(&c.scenario.id))
        .collect();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool");
    pool.install(|| {
        let runs = run_all(&cfg, &cfg.configurations, &subset, &|_| {}).expect("harness");
        Report::new(&cfg, &runs, 0.0).golden_json()
    })
}

#[test]
fn one_thread_and_many_give_byte_identical_json() {
    let one = report_json(1);
    let many = report_json(4);
    assert_eq!(one, many);
    // And the JSON has the documented shape.
    let v: serde_json::Value = serde_json::from_str(&one).expect("valid JSON");
    assert_eq!(v["cases_per_configuration"], 4 * 125 + 75);
    let row = &v["rows"][0];
    for key in [
        "sensor_set",
        "system",
        "ttc_threshold_s",
        "avoided_pct",
        "sev_ego_pct",
        "sev_opp_pct",
        "sev_ego_pooled_pct",
        "sev_opp_pooled_pct",
        "paper",
        "per_scenario",
    ] {
        assert!(row.get(key).is_some(), "missing {key}");
    }
    assert!(row["ttc_threshold_s"].is_null());
    assert_eq!(v["rows"][3]["ttc_threshold_s"], 2.0);
}

/// The fast run equals the slot-by-slot one for the fixed-point controller too (on a subset:
/// one scenario of each use case and opponent).
#[test]
fn fixed_point_fast_run_equals_the_slot_by_slot_one() {
    let mut cfg = Config::default();
    cfg.timing.enabled = false;
    cfg.scalar = sil::config::Scalar::Fixed;
    let keep = [1, 11, 21, 31, 35];
    let subset: Vec<_> = cases(&cfg)
        .into_iter()
        .filter(|c| keep.contains(&c.scenario.id))
        .collect();
    let fast = run_all(&cfg, &cfg.configurations, &subset, &|_| {}).expect("harness");
    let slow_cfg = cfg.clone().every_slot();
    let slow = run_all(&slow_cfg, &cfg.configurations, &subset, &|_| {}).expect("harness");
    assert_eq!(fast.len(), 12);
    assert_eq!(slow.len(), fast.len());
    for (f, s) in fast.iter().zip(&slow) {
        assert_eq!(f.results.len(), subset.len());
        assert_eq!(f.results, s.results, "{:?}", f.sys);
    }
}
