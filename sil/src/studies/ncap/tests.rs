//! Tests of the grid, its cases and its scoring.

use super::*;
use crate::model::config::SimConfig;
use crate::model::scenarios::ScenarioGeometry;
use crate::model::World;

#[test]
fn the_grid_has_the_protocols_25_standard_8_extended_and_16_excluded_cells() {
    assert_eq!(grid().count(), 49);
    assert_eq!(cells_in(Range::Standard), 25);
    assert_eq!(cells_in(Range::Extended), 8);
    assert_eq!(cells_in(Range::Excluded), 16);
    // The calculator's EXTENDED_RANGE_CELLS and CELL_REMOVAL_MAP, cell by cell.
    for (v, t, r) in [
        (20.0, 20.0, Range::Standard),
        (60.0, 60.0, Range::Standard),
        (20.0, 60.0, Range::Standard),
        (20.0, 70.0, Range::Extended),
        (30.0, 80.0, Range::Extended),
        (70.0, 20.0, Range::Extended),
        (80.0, 30.0, Range::Extended),
        (40.0, 70.0, Range::Excluded),
        (60.0, 80.0, Range::Excluded),
        (70.0, 40.0, Range::Excluded),
        (80.0, 80.0, Range::Excluded),
    ] {
        assert_eq!(range_of(v, t), r, "VUT {v} target {t}");
    }
}

#[test]
fn a_cells_share_is_its_ranges_points_over_its_cells() {
    assert!((cell_max_points(Range::Standard) - 0.24).abs() < 1e-12);
    assert!((cell_max_points(Range::Extended) - 0.09375).abs() < 1e-12);
    assert_eq!(cell_max_points(Range::Excluded), 0.0);
}

#[test]
fn an_avoided_cell_scores_its_full_share_an_impact_none() {
    // CCCscp is scored on avoidance: green only at an impact speed of 0, no partial credit
    // for a speed reduction.
    assert_eq!(cell_points(Range::Standard, true), 0.24);
    assert_eq!(cell_points(Range::Standard, false), 0.0);
    assert_eq!(cell_points(Range::Extended, true), 0.09375);
    assert_eq!(cell_points(Range::Extended, false), 0.0);
    assert_eq!(cell_points(Range::Excluded, true), 0.0);
    let sides = vec![
        SideResult {
            approach: Approach::Nearside,
            avoided: true,
            impact_speed_kph: 0.0,
        },
        SideResult {
            approach: Approach::Farside,
            avoided: false,
            impact_speed_kph: 12.5,
        },
    ];
    let sys = SystemConfig {
        sensor_set: SensorSet::Mid,
        system: System::Aeb,
        ttc_threshold_s: None,
    };
    let r = row(Layout::Unobstructed, &sys, 50.0, 40.0, sides.clone());
    assert!(!r.avoided, "a cell is avoided only from both sides");
    assert_eq!(r.impact_speed_kph, 12.5);
    assert_eq!(r.speed_reduction_kph, 37.5);
    assert_eq!(r.points, 0.0);
    assert_eq!(r.max_points, 0.24);
    let both: Vec<SideResult> = sides
        .iter()
        .map(|s| SideResult {
            avoided: true,
            impact_speed_kph: 0.0,
            ..*s
        })
        .collect();
    let r = row(Layout::Unobstructed, &sys, 50.0, 40.0, both);
    assert!(r.avoided);
    assert_eq!((r.points, r.speed_reduction_kph), (0.24, 50.0));
}

/// Rows of one configuration with `std` green standard cells and `ext` non-red extended ones.
fn synthetic(std: usize, ext: usize) -> Vec<Row> {
    let sys = SystemConfig {
        sensor_set: SensorSet::Mid,
        system: System::Aeb,
        ttc_threshold_s: None,
    };
    let (mut s, mut e) = (0, 0);
    grid()
        .map(|(v, t)| {
            let avoided = match range_of(v, t) {
                Range::Standard => {
                    s += 1;
                    s <= std
                }
                Range::Extended => {
                    e += 1;
                    e <= ext
                }
                Range::Excluded => true,
            };
            let side = SideResult {
                approach: Approach::Nearside,
                avoided,
                impact_speed_kph: if avoided { 0.0 } else { 10.0 },
            };
            row(Layout::Obstructed, &sys, v, t, vec![side])
        })
        .collect()
}

#[test]
fn the_score_is_6_over_25_per_green_cell_and_the_extended_ranges_band() {
    // (green standard, non-red extended) → (standard, extended) points.
    for (std, ext, want_std, want_ext) in [
        (25, 8, 6.0, 0.75),
        (24, 8, 5.76, 0.75),
        (0, 0, 0.0, 0.0),
        (13, 3, 3.12, 0.0),
        (13, 4, 3.12, 0.375),
        (13, 5, 3.12, 0.375),
        (13, 6, 3.12, 0.5625),
        (13, 7, 3.12, 0.5625),
    ] {
        let rows = synthetic(std, ext);
        let s = scores(&rows);
        assert_eq!(s.len(), 1);
        let s = &s[0];
        assert_eq!((s.standard_green, s.extended_green), (std, ext));
        assert_eq!(s.standard_points, round_half_up(want_std, 3), "{std} {ext}");
        assert_eq!(s.extended_points, round_half_up(want_ext, 3), "{std} {ext}");
        assert_eq!(s.points, round_half_up(want_std + want_ext, 3));
        assert_eq!(s.max_points, 6.75);
        assert_eq!(s.robustness_points_not_modelled, 0.75);
    }
}

#[test]
fn rounding_is_half_up_on_the_decimal_value() {
    assert_eq!(round_half_up(0.5625, 3), 0.563);
    assert_eq!(round_half_up(0.0005, 3), 0.001);
    assert_eq!(round_half_up(1.0004999, 3), 1.0);
    assert_eq!(round_half_up(5.759_999_999_999_9, 3), 5.76);
    assert_eq!(round_half_up(0.1 + 0.2, 1), 0.3);
    assert_eq!(round_half_up(2.675, 2), 2.68);
}

#[test]
fn the_layouts_are_an_open_crossing_and_the_papers_building() {
    let cfg = SimConfig::default();
    let o = &cfg.obstruction;
    for approach in Approach::ALL {
        let open = scenario(&cfg, Layout::Unobstructed, approach).unwrap();
        assert_eq!(open.obstruction, ObstructionKind::None);
        assert!(open.obstructions(o).is_empty());
        let built = scenario(&cfg, Layout::Obstructed, approach).unwrap();
        assert_eq!(built.obstruction, ObstructionKind::Building);
        assert_eq!(built.obstructions(o).len(), 1);
        assert_eq!(built.use_case, approach.use_case());
        assert_eq!(open.side(), built.side());
    }
    // The middle of the paper's building blocks (Table II), mirrored between the sides.
    let d = |a| {
        let s = scenario(&cfg, Layout::Obstructed, a).unwrap();
        (s.id, s.d_ego, s.d_opp)
    };
    assert_eq!(d(Approach::Nearside), (6, 3.75, 7.25));
    assert_eq!(d(Approach::Farside), (16, 7.25, 3.75));
    assert_eq!(Approach::Nearside.use_case(), UseCase::ScpRd);
    assert_eq!(Approach::Farside.use_case(), UseCase::ScpLd);
    let all = cases(&cfg).unwrap();
    assert_eq!(all.len(), 2 * 2 * 49);
    // Unbraked, the VUT's front centre meets the target's side 25 % along its length at the
    // contact time (§8.2.4.4): the target's centre is a quarter of its length, plus its
    // travel, past the VUT's path.
    let c = all[0].case;
    assert_eq!(c.variation.impact_pct, 25.0);
    let w = World::place(&c, &cfg);
    let t_c = cfg.world.contact_time_s;
    let quarter = 0.25 * cfg.vehicles.car.length_m;
    let want = c.scenario.side() * (quarter + c.variation.opp_kph / 3.6 * t_c);
    assert!(
        (w.opp.center.x - want).abs() < 1e-9,
        "{} {want}",
        w.opp.center.x
    );
}

#[test]
fn a_configuration_without_the_grids_needs_is_refused_naming_the_key() {
    let mut cfg = SimConfig::default();
    cfg.configurations
        .retain(|s| s.sensor_set != SensorSet::Mid);
    let e = systems(&cfg).unwrap_err().to_string();
    assert!(e.contains("configurations") && e.contains("mid"), "{e}");
    let mut cfg = SimConfig::default();
    cfg.scenarios
        .retain(|b| b.obstruction != ObstructionKind::Building);
    let e = cases(&cfg).unwrap_err().to_string();
    assert!(e.contains("scenarios") && e.contains("scenario 6"), "{e}");
}

#[test]
fn the_grid_runs_v2x_helps_most_behind_the_building_and_the_json_round_trips() {
    let cfg = SimConfig::default();
    let report = run(&cfg, &|_| {}).unwrap();
    let n_sys = systems(&cfg).unwrap().len();
    assert_eq!(n_sys, 4, "mid AEB and the 2-stage at 2, 1.5 and 1.25 s");
    assert_eq!(report.rows.len(), n_sys * 2 * 49);
    assert_eq!(report.scores.len(), n_sys * 2);
    let points = |layout: Layout, system: System, ttc: Option<f64>| {
        report
            .scores
            .iter()
            .find(|s| s.layout == layout && s.system == system && s.ttc_threshold_s == ttc)
            .map(|s| s.points)
            .unwrap()
    };
    for layout in Layout::ALL {
        let aeb = points(layout, System::Aeb, None);
        let two = points(layout, System::TwoStage, Some(2.0));
        assert!(two >= aeb, "{layout:?}: 2-stage {two} < AEB {aeb}");
    }
    let aeb_open = points(Layout::Unobstructed, System::Aeb, None);
    let aeb_built = points(Layout::Obstructed, System::Aeb, None);
    assert!(aeb_built <= aeb_open, "the building cannot help the AEB");
    for r in &report.rows {
        assert_eq!(r.approaches.len(), 2);
        assert_eq!(r.avoided, r.approaches.iter().all(|s| s.avoided));
        assert_eq!(r.avoided, r.impact_speed_kph == 0.0);
        assert!(r.impact_speed_kph <= r.vut_kph + 1e-9);
    }
    let text = serde_json::to_string(&report).unwrap();
    let back: NcapReport = serde_json::from_str(&text).unwrap();
    // serde_json parses floats to within an ulp (no `float_roundtrip`): the rest is exact.
    assert_eq!(back.scores, report.scores);
    assert_eq!(back.rows.len(), report.rows.len());
    for (b, r) in back.rows.iter().zip(&report.rows) {
        assert_eq!(
            (
                b.layout,
                b.system,
                b.range,
                b.avoided,
                b.vut_kph,
                b.target_kph
            ),
            (
                r.layout,
                r.system,
                r.range,
                r.avoided,
                r.vut_kph,
                r.target_kph
            )
        );
        assert!((b.impact_speed_kph - r.impact_speed_kph).abs() < 1e-9);
        assert_eq!(b.points, r.points);
    }
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["rows"][0]["layout"], "unobstructed");
    assert_eq!(v["rows"][0]["system"], "aeb");
    assert_eq!(v["rows"][0]["sensor_set"], "mid");
    assert!(v["rows"][0]["ttc_threshold_s"].is_null());
}
