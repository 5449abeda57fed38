//! The trade-off chart of `sil false-activations --trade --plot`: a panel per V2X, avoided
//! crashes (Table V, %) over stage 1's false activations per 1,000 encounters, a marker per
//! setting (paper: circle, improved: triangle), the Pareto front as a line, the shipped
//! improved defaults ringed and labelled, every point numbered as in the table.

use crate::report::plot::{PlotError, PlotResult};
use crate::studies::families::plot::MODE_COLOURS;
use crate::studies::trade::{TradeReport, IMPROVED, PAPER};
use plotters::prelude::*;
use std::path::Path;

/// The front's line colour.
pub const FRONT_COLOUR: RGBColor = RGBColor(60, 60, 60);

/// The colour of `mode` (those of the false-activation bars).
fn colour(mode: &str) -> RGBColor {
    MODE_COLOURS
        .iter()
        .find(|(m, _)| *m == mode)
        .map_or(BLACK, |(_, c)| *c)
}

/// Draws `report` to `path` (SVG), one panel per front, side by side.
pub fn trade_chart(report: &TradeReport, path: &Path) -> PlotResult {
    if report.points.is_empty() {
        return Err(PlotError::NoRows);
    }
    let n = report.fronts.len().max(1);
    let root = SVGBackend::new(path, (620 * n as u32, 560)).into_drawing_area();
    root.fill(&WHITE)?;
    let (header, body) = root.split_vertically(40);
    let style = ("sans-serif", 15).into_font();
    let swatch = |x: i32, mode: &str| -> Result<(), PlotError> {
        let c = colour(mode);
        if mode == PAPER {
            header.draw(&Circle::new((x + 7, 21), 6, c.filled()))?;
        } else {
            header.draw(&TriangleMarker::new((x + 7, 21), 8, c.filled()))?;
        }
        header.draw(&Text::new(
            format!("{mode} mode"),
            (x + 20, 13),
            style.clone(),
        ))?;
        Ok(())
    };
    swatch(60, PAPER)?;
    swatch(220, IMPROVED)?;
    header.draw(&PathElement::new(
        vec![(400, 21), (430, 21)],
        FRONT_COLOUR.stroke_width(2),
    ))?;
    header.draw(&Text::new("Pareto front", (436, 13), style.clone()))?;
    header.draw(&Circle::new((580, 21), 9, BLACK.stroke_width(2)))?;
    header.draw(&Text::new(
        format!(
            "shipped improved defaults; {} 2-stage, [i] as in the table",
            report.sensor_set.name()
        ),
        (596, 13),
        style,
    ))?;
    let panels = body.split_evenly((1, n));
    for (f, panel) in report.fronts.iter().zip(panels.iter()) {
        let mine: Vec<(usize, &crate::studies::trade::TradePoint)> = report
            .points
            .iter()
            .enumerate()
            .filter(|(_, p)| p.v2x == f.v2x)
            .collect();
        let xs = mine.iter().map(|(_, p)| p.trade.partial_per_1000);
        let ys = mine.iter().map(|(_, p)| p.trade.avoided_pct);
        let x_top = xs.fold(1.0_f64, f64::max) * 1.12;
        let (y_lo, y_hi) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), y| {
            (lo.min(y), hi.max(y))
        });
        let pad = ((y_hi - y_lo) * 0.12).max(0.5);
        let mut chart = ChartBuilder::on(panel)
            .caption(format!("V2X {}", f.v2x), ("sans-serif", 17))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(56)
            .build_cartesian_2d(0.0_f64..x_top, (y_lo - pad)..(y_hi + pad).min(100.5))?;
        chart
            .configure_mesh()
            .x_desc("stage 1 false activations per 1,000 encounters (all families)")
            .y_desc("Table V avoided crashes (%)")
            .draw()?;
        let on_front: Vec<(f64, f64)> = f
            .points
            .iter()
            .filter_map(|&i| report.points.get(i))
            .map(|p| (p.trade.partial_per_1000, p.trade.avoided_pct))
            .collect();
        chart.draw_series(LineSeries::new(on_front, FRONT_COLOUR.stroke_width(2)))?;
        for (i, p) in &mine {
            let at = (p.trade.partial_per_1000, p.trade.avoided_pct);
            let c = colour(p.trade.mode);
            if p.trade.mode == PAPER {
                chart.draw_series(std::iter::once(Circle::new(at, 5, c.filled())))?;
            } else {
                chart.draw_series(std::iter::once(TriangleMarker::new(at, 7, c.filled())))?;
            }
            let label = if p.shipped {
                chart.draw_series(std::iter::once(Circle::new(at, 10, BLACK.stroke_width(2))))?;
                format!("[{i}] shipped")
            } else {
                format!("[{i}]")
            };
            let size = if p.shipped { 14 } else { 11 };
            chart.draw_series(std::iter::once(Text::new(
                label,
                at,
                ("sans-serif", size).into_font(),
            )))?;
        }
    }
    root.present()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::config::SensorSet;
    use crate::studies::families::report::Trade;
    use crate::studies::trade::{Front, TradePoint};
    use std::collections::BTreeMap;

    fn point(v2x: &str, mode: &'static str, x: f64, y: f64, shipped: bool) -> TradePoint {
        TradePoint {
            v2x: v2x.to_owned(),
            overrides: BTreeMap::new(),
            values: BTreeMap::new(),
            shipped,
            on_front: false,
            trade: Trade {
                mode,
                configuration: "mid - 1.5 s".to_owned(),
                encounters: 10,
                partial_per_1000: x,
                aeb_per_1000: 0.0,
                avoided_pct: y,
                sev_ego_pct: 0.0,
                sev_opp_pct: 0.0,
            },
        }
    }

    #[test]
    fn the_chart_has_a_marker_per_point_a_front_per_v2x_and_the_shipped_label() {
        let points = vec![
            point("ideal", PAPER, 200.0, 92.0, false),
            point("ideal", IMPROVED, 100.0, 92.5, true),
            point("ideal", IMPROVED, 150.0, 91.0, false),
            point("urban", PAPER, 300.0, 88.0, false),
            point("urban", IMPROVED, 250.0, 89.0, true),
        ];
        let fronts = vec![
            Front {
                v2x: "ideal".to_owned(),
                points: vec![1],
                shipped_on_front: true,
                shipped_dominated_by: vec![],
            },
            Front {
                v2x: "urban".to_owned(),
                points: vec![4],
                shipped_on_front: true,
                shipped_dominated_by: vec![],
            },
        ];
        let report = TradeReport {
            sensor_set: SensorSet::Mid,
            measure: "partial_per_1000".to_owned(),
            grid: false,
            axes: BTreeMap::new(),
            points,
            fronts,
        };
        let path = std::env::temp_dir().join(format!("sil-trade-plot-{}.svg", std::process::id()));
        trade_chart(&report, &path).unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        let _ = std::fs::remove_file(&path);
        let fill = |c: RGBColor| format!("fill=\"#{:02X}{:02X}{:02X}\"", c.0, c.1, c.2);
        // Paper: 2 points + the legend's circle; improved: 3 triangles + the legend's.
        let paper = fill(colour(PAPER));
        let circles = svg
            .split("<circle")
            .skip(1)
            .filter(|c| c[..c.find("/>").unwrap_or(c.len())].contains(&paper))
            .count();
        assert_eq!(circles, 2 + 1);
        let improved = fill(colour(IMPROVED));
        let triangles = svg
            .split("<polygon")
            .skip(1)
            .filter(|c| c[..c.find("/>").unwrap_or(c.len())].contains(&improved))
            .count();
        assert_eq!(triangles, 3 + 1);
        for label in [
            "V2X ideal",
            "V2X urban",
            "[1] shipped",
            "[4] shipped",
            "[2]",
            "Pareto front",
            "stage 1 false activations per 1,000 encounters (all families)",
            "Table V avoided crashes (%)",
        ] {
            assert!(svg.contains(label), "{label}");
        }
        // Self-contained: nothing outside the file.
        assert!(!svg.contains("href"));
        let empty = TradeReport {
            points: Vec::new(),
            ..report
        };
        assert!(matches!(trade_chart(&empty, &path), Err(PlotError::NoRows)));
    }
}
