//! The figure of `sil rsu`: per 2-stage configuration (a row) and KPI (a column: avoided %,
//! sev. ego %, sev. opp %), one group of bars per penetration rate, a bar per source, and
//! the configuration without V2X as a dashed line.

use crate::report::plot::{PlotError, PlotResult};
use crate::studies::rsu::{RsuReport, Source};
use plotters::prelude::*;
use std::path::Path;

/// The sources with V2X and their bars' colours.
pub const SOURCE_COLOURS: [(Source, RGBColor); 3] = [
    (Source::Cam, RGBColor(70, 120, 200)),
    (Source::Cpm, RGBColor(240, 160, 40)),
    (Source::CamCpm, RGBColor(40, 140, 80)),
];

/// The KPIs drawn: title and value of a row.
type Kpi = (&'static str, fn(&crate::studies::rsu::RsuRow) -> f64);

const KPIS: [Kpi; 3] = [
    ("avoided crashes (%)", |r| r.avoided_pct),
    ("sev. ego (%)", |r| r.sev_ego_pct),
    ("sev. opp (%)", |r| r.sev_opp_pct),
];

/// Draws the report's table to `path` (SVG).
pub fn rsu_bars(report: &RsuReport, path: &Path) -> PlotResult {
    let systems = report.two_stage();
    if systems.is_empty() {
        return Err(PlotError::NoMediumRows);
    }
    let mut pens: Vec<f64> = Vec::new();
    for r in &report.rows {
        if let Some(p) = r.penetration {
            if !pens.contains(&p) {
                pens.push(p);
            }
        }
    }
    pens.sort_by(f64::total_cmp);
    let root = SVGBackend::new(path, (1350, 60 + 330 * systems.len() as u32)).into_drawing_area();
    root.fill(&WHITE)?;
    let (header, body) = root.split_vertically(40);
    let style = ("sans-serif", 15).into_font();
    for (k, (s, colour)) in SOURCE_COLOURS.iter().enumerate() {
        let x = 60 + 180 * k as i32;
        header.draw(&Rectangle::new([(x, 14), (x + 14, 28)], colour.filled()))?;
        header.draw(&Text::new(s.label(), (x + 20, 13), style.clone()))?;
    }
    let x = 60 + 180 * SOURCE_COLOURS.len() as i32;
    header.draw(&PathElement::new(
        vec![(x, 21), (x + 24, 21)],
        BLACK.stroke_width(2),
    ))?;
    header.draw(&Text::new(
        format!("no V2X    (sources from V2X profile {})", report.v2x),
        (x + 30, 13),
        style,
    ))?;
    let cells = body.split_evenly((systems.len(), KPIS.len()));
    let n = pens.len();
    let w = 0.8 / SOURCE_COLOURS.len() as f64;
    for (i, sys) in systems.iter().enumerate() {
        for (j, (title, value)) in KPIS.iter().enumerate() {
            let of = |s: Source, p: Option<f64>| report.row(s, p, sys).map(value);
            let mut hi = of(Source::None, None).unwrap_or(0.0);
            for &p in &pens {
                for (s, _) in SOURCE_COLOURS {
                    hi = hi.max(of(s, Some(p)).unwrap_or(0.0));
                }
            }
            let top = if j == 0 { 100.0 } else { (hi * 1.15).max(0.5) };
            let mut chart = ChartBuilder::on(&cells[i * KPIS.len() + j])
                .caption(format!("{}: {title}", sys.label()), ("sans-serif", 15))
                .margin(8)
                .x_label_area_size(34)
                .y_label_area_size(44)
                .build_cartesian_2d(0.5_f64..(n as f64 + 0.5), 0.0_f64..top)?;
            chart
                .configure_mesh()
                .x_labels(n)
                .x_label_formatter(&|x| {
                    let k = x.round() as usize;
                    pens.get(k.wrapping_sub(1))
                        .map_or_else(String::new, |p| format!("{p}"))
                })
                .x_desc("penetration rate")
                .disable_x_mesh()
                .draw()?;
            for (k, (s, colour)) in SOURCE_COLOURS.iter().enumerate() {
                let colour = *colour;
                chart.draw_series(pens.iter().enumerate().filter_map(|(g, p)| {
                    let v = of(*s, Some(*p))?;
                    let x0 = g as f64 + 1.0 - 0.4 + w * k as f64;
                    Some(Rectangle::new([(x0, 0.0), (x0 + w, v)], colour.filled()))
                }))?;
            }
            if let Some(v) = of(Source::None, None) {
                chart.draw_series(DashedLineSeries::new(
                    [(0.5, v), (n as f64 + 0.5, v)],
                    6,
                    4,
                    BLACK.stroke_width(2),
                ))?;
            }
        }
    }
    root.present()?;
    Ok(())
}
