//! The figure of `sil ncap`: the CCCscp grid of every configuration in both layouts, coloured
//! as the protocol colours a cell (green avoided, red impact), with each cell's speed
//! reduction written in it.

use crate::report::plot::{PlotError, PlotResult};
use crate::studies::ncap::{Layout, NcapReport, Range, Row, Score, SPEEDS_KPH};
use plotters::prelude::*;
use std::path::Path;

/// The protocol's green (the calculator's `PredictionColor.GREEN`, RGB 0/153/51).
pub const GREEN: RGBColor = RGBColor(0, 153, 51);
/// The protocol's red (`PredictionColor.RED`, RGB 255/51/51).
pub const RED: RGBColor = RGBColor(255, 51, 51);
/// A cell outside the protocol's grid.
pub const EXCLUDED: RGBColor = RGBColor(215, 215, 215);

/// Size of one grid cell (px).
const CELL: i32 = 44;
/// Margin left of a grid (VUT labels) and above it (title, target labels) (px).
const LEFT: i32 = 60;
/// Height of a panel's title and column labels (px).
const TOP: i32 = 60;

/// The whole figure's drawing area.
type Area<'a> = DrawingArea<SVGBackend<'a>, plotters::coord::Shift>;

/// The colour a row is drawn in.
pub fn colour_of(row: &Row) -> RGBColor {
    match (row.range, row.avoided) {
        (Range::Excluded, _) => EXCLUDED,
        (_, true) => GREEN,
        (_, false) => RED,
    }
}

/// What a cell says: ✓ when avoided, else the speed reduction (km/h; one decimal below 1).
pub fn reduction_label(row: &Row) -> String {
    match (row.avoided, row.speed_reduction_kph) {
        (true, _) => "✓".to_string(),
        (false, d) if d < 1.0 => format!("−{d:.1}"),
        (false, d) => format!("−{d:.0}"),
    }
}

/// Whether `row` belongs to the panel of `score`.
fn in_panel(row: &Row, score: &Score) -> bool {
    row.layout == score.layout
        && row.system == score.system
        && row.sensor_set == score.sensor_set
        && row.ttc_threshold_s == score.ttc_threshold_s
}

/// The grid of `sil ncap`: a line of panels per layout, a panel per configuration (in the
/// order of the scores); in each panel the VUT speed down, the target speed across, each
/// cell green (avoided from both sides) or red (an impact) with its speed reduction (km/h),
/// excluded cells grey; the panel's title gives its points.
pub fn grid_svg(report: &NcapReport, path: &Path) -> PlotResult {
    let layouts: Vec<Layout> = Layout::ALL
        .into_iter()
        .filter(|l| report.scores.iter().any(|s| s.layout == *l))
        .collect();
    let per_line = report
        .scores
        .iter()
        .filter(|s| Some(&s.layout) == layouts.first())
        .count();
    if layouts.is_empty() || per_line == 0 {
        return Err(PlotError::NoRows);
    }
    let n = SPEEDS_KPH.len() as i32;
    let panel_w = LEFT + n * CELL + 20;
    let panel_h = TOP + n * CELL + 30;
    let width = (panel_w * per_line as i32) as u32;
    let height = (50 + panel_h * layouts.len() as i32 + 40) as u32;
    let root = SVGBackend::new(path, (width, height)).into_drawing_area();
    root.fill(&WHITE)?;
    let title = ("sans-serif", 16).into_font();
    root.draw(&Text::new(report.protocol.clone(), (10, 10), title))?;
    for (li, layout) in layouts.iter().enumerate() {
        let scores: Vec<&Score> = report
            .scores
            .iter()
            .filter(|s| s.layout == *layout)
            .collect();
        for (k, sc) in scores.iter().enumerate() {
            let x0 = panel_w * k as i32;
            let y0 = 50 + panel_h * li as i32;
            panel(&root, report, sc, (x0, y0))?;
        }
    }
    legend(&root, height as i32 - 30)?;
    root.present()?;
    Ok(())
}

/// One panel at `origin`: its title, its labels and its cells.
fn panel(root: &Area<'_>, report: &NcapReport, sc: &Score, origin: (i32, i32)) -> PlotResult {
    let (x0, y0) = origin;
    let font = ("sans-serif", 13).into_font();
    let small = ("sans-serif", 11).into_font();
    root.draw(&Text::new(
        format!("{} – {}", sc.layout.name(), sc.config().label()),
        (x0 + 8, y0),
        font.clone(),
    ))?;
    root.draw(&Text::new(
        format!("{:.3} / {:.2} points", sc.points, sc.max_points),
        (x0 + 8, y0 + 16),
        font.clone(),
    ))?;
    root.draw(&Text::new(
        "target km/h →".to_string(),
        (x0 + LEFT, y0 + 32),
        small.clone(),
    ))?;
    root.draw(&Text::new(
        "VUT ↓".to_string(),
        (x0 + 8, y0 + 32),
        small.clone(),
    ))?;
    for (j, t) in SPEEDS_KPH.iter().enumerate() {
        let x = x0 + LEFT + CELL * j as i32 + 12;
        root.draw(&Text::new(
            format!("{t:.0}"),
            (x, y0 + TOP - 14),
            small.clone(),
        ))?;
    }
    for (i, v) in SPEEDS_KPH.iter().enumerate() {
        let y = y0 + TOP + CELL * i as i32;
        root.draw(&Text::new(
            format!("{v:.0}"),
            (x0 + 30, y + 16),
            small.clone(),
        ))?;
        for (j, t) in SPEEDS_KPH.iter().enumerate() {
            let x = x0 + LEFT + CELL * j as i32;
            let cell = report
                .rows
                .iter()
                .find(|r| in_panel(r, sc) && r.vut_kph == *v && r.target_kph == *t);
            let Some(row) = cell else { continue };
            root.draw(&Rectangle::new(
                [(x, y), (x + CELL - 2, y + CELL - 2)],
                colour_of(row).filled(),
            ))?;
            let label = reduction_label(row);
            root.draw(&Text::new(label, (x + 8, y + 14), small.clone()))?;
        }
    }
    Ok(())
}

/// The colours' meaning along the bottom at height `y`.
fn legend(root: &Area<'_>, y: i32) -> PlotResult {
    let font = ("sans-serif", 13).into_font();
    let items = [
        (GREEN, "avoided from both sides (✓)"),
        (RED, "impact: −speed reduction (km/h), worse side"),
        (EXCLUDED, "not a cell of the protocol's grid"),
    ];
    for (k, (colour, text)) in items.iter().enumerate() {
        let x = 10 + 330 * k as i32;
        root.draw(&Rectangle::new([(x, y), (x + 14, y + 14)], colour.filled()))?;
        root.draw(&Text::new(text.to_string(), (x + 20, y), font.clone()))?;
    }
    Ok(())
}
