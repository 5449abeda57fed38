//! The figure of `sil false-activations`: stage 1 and AEB activations per 1,000 encounters,
//! per family and configuration, the paper's mode beside the improved one.

use crate::model::config::SystemConfig;
use crate::report::plot::{PlotError, PlotResult};
use crate::studies::families::report::FamilyRow;
use plotters::prelude::*;
use std::path::Path;

/// The two modes of `sil false-activations` and their bars' colours.
pub const MODE_COLOURS: [(&str, RGBColor); 2] = [
    ("paper", RGBColor(40, 90, 160)),
    ("improved", RGBColor(230, 130, 30)),
];

/// A configuration's short label on the x axis: `mid AEB`, `prem 1.25 s`.
fn config_label(set: &str, ttc: Option<f64>) -> String {
    match ttc {
        Some(t) => format!("{set} {t} s"),
        None => format!("{set} AEB"),
    }
}

/// The false activations of `sil false-activations`: a line of two panels per family (stage 1
/// and the AEB, per 1,000 encounters), in each a pair of bars per configuration, the paper's
/// mode beside the improved one. Families and configurations in the order of `rows`.
pub fn false_activation_bars(rows: &[FamilyRow], path: &Path) -> PlotResult {
    let mut families: Vec<&str> = Vec::new();
    let mut configs: Vec<SystemConfig> = Vec::new();
    for r in rows {
        if !families.contains(&r.family) {
            families.push(r.family);
        }
        let c = r.config();
        if !configs.contains(&c) {
            configs.push(c);
        }
    }
    if families.is_empty() {
        return Err(PlotError::NoRows);
    }
    let v2x = &rows[0].v2x;
    let root = SVGBackend::new(path, (1400, 40 + 300 * families.len() as u32)).into_drawing_area();
    root.fill(&WHITE)?;
    let (header, body) = root.split_vertically(40);
    let style = ("sans-serif", 15).into_font();
    for (k, (mode, colour)) in MODE_COLOURS.iter().enumerate() {
        let x = 60 + 200 * k as i32;
        header.draw(&Rectangle::new([(x, 14), (x + 14, 28)], colour.filled()))?;
        header.draw(&Text::new(
            format!("{mode} mode"),
            (x + 20, 13),
            style.clone(),
        ))?;
    }
    header.draw(&Text::new(
        format!("V2X of the 2-stage systems: {v2x}"),
        (480, 13),
        style,
    ))?;
    let n = configs.len();
    let lines = body.split_evenly((families.len(), 2));
    type Value = fn(&FamilyRow) -> f64;
    let stages: [(&str, Value); 2] = [
        ("stage 1", |r| r.partial_per_1000),
        ("AEB", |r| r.aeb_per_1000),
    ];
    for (f, family) in families.iter().enumerate() {
        for (p, (stage, value)) in stages.iter().enumerate() {
            let of = |mode: &str, c: &SystemConfig| {
                rows.iter()
                    .find(|r| r.family == *family && r.mode == mode && r.config() == *c)
            };
            let top = rows
                .iter()
                .filter(|r| r.family == *family)
                .map(value)
                .fold(1.0_f64, f64::max)
                * 1.1;
            let mut chart = ChartBuilder::on(&lines[2 * f + p])
                .caption(
                    format!("{family}: {stage} per 1,000 encounters"),
                    ("sans-serif", 17),
                )
                .margin(8)
                .x_label_area_size(28)
                .y_label_area_size(48)
                .build_cartesian_2d(0.5_f64..(n as f64 + 0.5), 0.0_f64..top)?;
            chart
                .configure_mesh()
                .x_labels(n.max(1))
                .x_label_formatter(&|x| {
                    let i = x.round() as usize;
                    configs
                        .get(i.wrapping_sub(1))
                        .map_or_else(String::new, |c| {
                            config_label(c.sensor_set.name(), c.ttc_threshold_s)
                        })
                })
                .x_label_style(("sans-serif", 11))
                .y_desc("per 1,000")
                .disable_x_mesh()
                .draw()?;
            for (k, (mode, colour)) in MODE_COLOURS.iter().enumerate() {
                let colour = *colour;
                chart.draw_series(configs.iter().enumerate().filter_map(|(i, c)| {
                    let r = of(mode, c)?;
                    let x0 = i as f64 + 1.0 - 0.4 + 0.4 * k as f64;
                    Some(Rectangle::new(
                        [(x0, 0.0), (x0 + 0.4, value(r))],
                        colour.filled(),
                    ))
                }))?;
            }
        }
    }
    root.present()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::config::{SensorSet, System};
    use crate::studies::families::report::BySource;

    fn row(
        mode: &'static str,
        family: &'static str,
        ttc: Option<f64>,
        partial: u64,
        aeb: u64,
    ) -> FamilyRow {
        FamilyRow {
            mode,
            family,
            v2x: "ideal".to_owned(),
            sensor_set: SensorSet::Mid,
            system: if ttc.is_some() {
                System::TwoStage
            } else {
                System::Aeb
            },
            ttc_threshold_s: ttc,
            encounters: 200,
            partial_activations: partial,
            aeb_activations: aeb,
            partial_per_1000: 5.0 * partial as f64,
            aeb_per_1000: 5.0 * aeb as f64,
            partial_by_source: BySource::default(),
            contacts: 0,
            mean_brake_s: None,
            mean_speed_lost_kph: None,
            worst: Vec::new(),
            observable: None,
        }
    }

    /// The `<rect …>` elements filled with `c`.
    fn rects(svg: &str, c: RGBColor) -> Vec<&str> {
        let fill = format!("fill=\"#{:02X}{:02X}{:02X}\"", c.0, c.1, c.2);
        svg.split("<rect")
            .skip(1)
            .map(|r| &r[..r.find("/>").unwrap_or(r.len())])
            .filter(|r| r.contains(&fill))
            .collect()
    }

    #[test]
    fn false_activations_draw_a_bar_per_row_and_stage_with_zero_height_for_none() {
        let mut rows = Vec::new();
        for family in ["yield", "parked_oncoming"] {
            for mode in ["paper", "improved"] {
                let k = if family == "yield" { 40 } else { 0 };
                rows.push(row(mode, family, None, 0, k));
                rows.push(row(mode, family, Some(1.5), k + 20, k / 2));
            }
        }
        let path = std::env::temp_dir().join(format!("sil-fa-plot-{}.svg", std::process::id()));
        false_activation_bars(&rows, &path).unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        let _ = std::fs::remove_file(&path);
        for (mode, colour) in MODE_COLOURS {
            let bars = rects(&svg, colour);
            // Per mode: 2 families × 2 configurations × 2 stages, and the legend's swatch.
            assert_eq!(bars.len(), 8 + 1, "{mode}");
            // parked_oncoming's AEB row has no activation: a bar of no height.
            assert!(
                bars.iter().any(|b| b.contains("height=\"0\"")),
                "{mode}: {bars:?}"
            );
            assert!(svg.contains(&format!("{mode} mode")));
        }
        for label in [
            "yield: stage 1 per 1,000 encounters",
            "parked_oncoming: AEB per 1,000 encounters",
            "mid AEB",
            "mid 1.5 s",
            "V2X of the 2-stage systems: ideal",
        ] {
            assert!(svg.contains(label), "{label}");
        }
        assert!(matches!(
            false_activation_bars(&[], &path),
            Err(PlotError::NoRows)
        ));
    }
}
