//! SVG drawings (plotters): the per-scenario comparison and the crossing seen from above.

use crate::engine::Harness;
use crate::model::config::{SensorSet, SensorSpec, SimConfig, System};
use crate::model::geometry::{Aabb, Point2};
use crate::model::scenarios::Case;
use crate::model::scenarios::ScenarioGeometry;
use crate::model::vehicle::Vehicle;
use crate::model::{opponent_shape, World};
pub use crate::report::drawing::{PlotError, PlotResult};
use crate::report::timeline::{CamMark, Snapshot};
use crate::report::{Report, Row};
use plotters::prelude::*;
use std::ops::Range;
use std::path::Path;

/// The CAM events at their antennas: sent (blue ring), lost (red cross), received (green
/// dot, at the ego), those outside the view left out.
fn draw_cams<DB: DrawingBackend>(
    chart: &mut ChartContext<
        '_,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    cams: &[CamMark],
    xr: &Range<f64>,
    yr: &Range<f64>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    use v2x::radio::EventKind;
    let inside = |m: &&CamMark| xr.contains(&m.at.x) && yr.contains(&m.at.y);
    let of = |k: EventKind| cams.iter().filter(move |m| m.kind == k).filter(inside);
    chart.draw_series(
        of(EventKind::Sent).map(|m| Circle::new((m.at.x, m.at.y), 4, BLUE.stroke_width(1))),
    )?;
    chart.draw_series(
        of(EventKind::Lost).map(|m| Cross::new((m.at.x, m.at.y), 4, RED.stroke_width(2))),
    )?;
    chart.draw_series(
        of(EventKind::Received).map(|m| Circle::new((m.at.x, m.at.y), 2, GREEN.filled())),
    )?;
    Ok(())
}

/// The four systems of the paper's figure, medium set: label, TTC threshold, colour.
const SERIES: [(&str, Option<f64>, RGBColor); 4] = [
    ("AEB only", None, RGBColor(40, 40, 40)),
    ("2-stage 2 s", Some(2.0), RGBColor(0, 110, 40)),
    ("2-stage 1.5 s", Some(1.5), RGBColor(60, 170, 90)),
    ("2-stage 1.25 s", Some(1.25), RGBColor(150, 215, 160)),
];

fn mid_row(report: &Report, ttc: Option<f64>) -> Option<&Row> {
    let system = match ttc {
        None => System::Aeb.name(),
        Some(_) => System::TwoStage.name(),
    };
    report.rows.iter().find(|r| {
        r.sensor_set == SensorSet::Mid.name() && r.system == system && r.ttc_threshold_s == ttc
    })
}

/// One panel of grouped bars: per scenario, one bar per series.
fn bar_panel(
    area: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    title: &str,
    rows: &[(&str, &Row, RGBColor)],
    value: fn(&crate::report::kpi::ScenarioKpi) -> f64,
) -> PlotResult {
    let n = rows.first().map_or(0, |r| r.1.per_scenario.len());
    let top = rows
        .iter()
        .flat_map(|r| r.1.per_scenario.iter().map(value))
        .fold(1.0_f64, f64::max)
        * 1.05;
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 18))
        .margin(8)
        .x_label_area_size(28)
        .y_label_area_size(44)
        .build_cartesian_2d(0.5_f64..(n as f64 + 0.5), 0.0_f64..top)?;
    chart
        .configure_mesh()
        .x_labels(n.max(1))
        .x_label_formatter(&|x| format!("{}", x.round() as i64))
        .y_desc("%")
        .disable_x_mesh()
        .draw()?;
    let width = 0.8 / rows.len().max(1) as f64;
    for (k, (_, row, colour)) in rows.iter().enumerate() {
        let offset = -0.4 + width * k as f64;
        let colour = *colour;
        chart.draw_series(row.per_scenario.iter().enumerate().map(|(i, s)| {
            let x0 = i as f64 + 1.0 + offset;
            Rectangle::new([(x0, 0.0), (x0 + width, value(s))], colour.filled())
        }))?;
    }
    Ok(())
}

/// One legend for all three panels, in a strip above them, so it never hides a bar.
fn legend_strip(
    area: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    rows: &[(&str, &Row, RGBColor)],
) -> PlotResult {
    let style = ("sans-serif", 15).into_font();
    for (k, (label, _, colour)) in rows.iter().enumerate() {
        let x = 60 + 200 * k as i32;
        area.draw(&Rectangle::new([(x, 14), (x + 14, 28)], colour.filled()))?;
        area.draw(&Text::new(label.to_string(), (x + 20, 13), style.clone()))?;
    }
    Ok(())
}

/// Grouped bars per scenario (medium set, AEB only and the three 2-stage thresholds):
/// avoided crashes, sev. ego and sev. opp, as in the paper's scenario figure.
pub fn scenario_bars(report: &Report, path: &Path) -> PlotResult {
    let rows: Vec<(&str, &Row, RGBColor)> = SERIES
        .iter()
        .filter_map(|(label, ttc, c)| mid_row(report, *ttc).map(|r| (*label, r, *c)))
        .collect();
    if rows.is_empty() {
        return Err(PlotError::NoMediumRows);
    }
    let root = SVGBackend::new(path, (1400, 1040)).into_drawing_area();
    root.fill(&WHITE)?;
    let (header, body) = root.split_vertically(40);
    legend_strip(&header, &rows)?;
    let panels = body.split_evenly((3, 1));
    bar_panel(
        &panels[0],
        "avoided crashes per scenario (medium sensor set)",
        &rows,
        |s| s.avoided_pct,
    )?;
    bar_panel(&panels[1], "sev. ego per scenario", &rows, |s| {
        s.sev_ego_pct
    })?;
    bar_panel(&panels[2], "sev. opp per scenario", &rows, |s| {
        s.sev_opp_pct
    })?;
    root.present()?;
    Ok(())
}

/// The polygon of a sensor sector on the ego (arc in 2° steps).
fn sector_polygon(spec: &SensorSpec, ego: &Vehicle) -> Vec<(f64, f64)> {
    let apex = ego.behind_front(spec.mount_m);
    let base = ego.heading.angle();
    let half = (spec.angle_deg * 0.5).to_radians();
    let steps = (spec.angle_deg / 2.0).ceil().max(2.0) as usize;
    let mut pts = vec![(apex.x, apex.y)];
    for i in 0..=steps {
        let a = base - half + 2.0 * half * i as f64 / steps as f64;
        pts.push((
            apex.x + spec.range_m * a.cos(),
            apex.y + spec.range_m * a.sin(),
        ));
    }
    pts
}

fn corners(v: &Vehicle) -> Vec<(f64, f64)> {
    v.rect().corners().iter().map(|c| (c.x, c.y)).collect()
}

/// The view: every snapshot with a margin, clipped to a neighbourhood of the crossing.
fn view(snaps: &[Snapshot]) -> (Range<f64>, Range<f64>) {
    let mut lo = Point2::<f64>::new(-15.0, -25.0);
    let mut hi = Point2::<f64>::new(15.0, 10.0);
    for snap in snaps {
        for p in [&snap.ego, &snap.opp] {
            lo = Point2::new(lo.x.min(p.x - 6.0), lo.y.min(p.y - 6.0));
            hi = Point2::new(hi.x.max(p.x + 6.0), hi.y.max(p.y + 6.0));
        }
    }
    let clip = 80.0;
    (
        lo.x.max(-clip)..hi.x.min(clip),
        lo.y.max(-clip)..hi.y.min(clip),
    )
}

fn clip_box(b: &Aabb, xr: &Range<f64>, yr: &Range<f64>) -> [(f64, f64); 2] {
    [
        (b.min.x.max(xr.start), b.min.y.max(yr.start)),
        (b.max.x.min(xr.end), b.max.y.min(yr.end)),
    ]
}

/// The crossing from above: obstructions, both paths, the sensor sectors where each source
/// first saw the opponent, and both vehicles at every snapshot (first sight, triggers,
/// contact or closest approach).
pub fn crossing(
    cfg: &SimConfig,
    h: &Harness,
    case: &Case,
    snaps: &[Snapshot],
    cams: &[CamMark],
    path: &Path,
) -> PlotResult {
    let (xr, yr) = view(snaps);
    let scale = 1000.0 / (xr.end - xr.start).max(yr.end - yr.start);
    let size = (
        ((xr.end - xr.start) * scale) as u32 + 80,
        ((yr.end - yr.start) * scale) as u32 + 80,
    );
    let root = SVGBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE)?;
    let title = format!(
        "scenario {}: ego {} km/h, opponent {} km/h, impact {} %, {}",
        case.scenario.id,
        case.variation.ego_kph,
        case.variation.opp_kph,
        case.variation.impact_pct,
        h.sys().label()
    );
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 16))
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(40)
        .build_cartesian_2d(xr.clone(), yr.clone())?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("x east (m)")
        .y_desc("y north (m)")
        .draw()?;
    for b in case.scenario.obstructions(&cfg.obstruction) {
        let grey = RGBColor(170, 170, 170).filled();
        chart.draw_series([Rectangle::new(clip_box(&b, &xr, &yr), grey)])?;
    }
    let path_style = BLUE.mix(0.5).stroke_width(1);
    chart.draw_series(LineSeries::new(
        [(0.0, yr.start), (0.0, yr.end)],
        path_style,
    ))?;
    chart.draw_series(LineSeries::new(
        [(xr.start, 0.0), (xr.end, 0.0)],
        path_style,
    ))?;
    let start = World::place(case, cfg);
    let at = |label: &str| snaps.iter().find(|s| s.label == label);
    if let Some(s) = at("sensor sight") {
        let ego = Vehicle {
            center: Point2::new(s.ego.x, s.ego.y),
            ..start.ego
        };
        let onboard = cfg.sensors.onboard(h.sys().sensor_set);
        let fill = RGBColor(255, 165, 0).mix(0.15);
        chart.draw_series([Polygon::new(sector_polygon(onboard, &ego), fill)])?;
    }
    if let Some(s) = at("V2X sight") {
        let ego = Vehicle {
            center: Point2::new(s.ego.x, s.ego.y),
            ..start.ego
        };
        let fill = BLUE.mix(0.05);
        chart.draw_series([Polygon::new(sector_polygon(&cfg.sensors.v2x, &ego), fill)])?;
    }
    let opp_shape = opponent_shape(cfg, case.scenario.opponent);
    for (k, s) in snaps.iter().enumerate() {
        let ego = Vehicle {
            center: Point2::new(s.ego.x, s.ego.y),
            ..start.ego
        };
        let opp = Vehicle {
            center: Point2::new(s.opp.x, s.opp.y),
            shape: opp_shape,
            ..start.opp
        };
        chart.draw_series([Polygon::new(corners(&ego), RED.mix(0.5))])?;
        chart.draw_series([Polygon::new(corners(&opp), GREEN.mix(0.5))])?;
        let label = format!("{} {:.2} s", s.label, s.time_s);
        let font = ("sans-serif", 12);
        chart.draw_series([Text::new(label.clone(), (s.ego.x + 1.2, s.ego.y), font)])?;
        // Staggered: the opponent's snapshots bunch up near the crossing.
        let lift = 1.5 + 1.8 * (k % 4) as f64;
        chart.draw_series([Text::new(label, (s.opp.x - 2.0, s.opp.y + lift), font)])?;
    }
    draw_cams(&mut chart, cams, &xr, &yr)?;
    root.present()?;
    Ok(())
}
