//! Benefit curves of a V2X sweep: per configuration and axis, the avoided crashes and both
//! severities at each value, mean and 95 % interval over the seeds; and their drawing.

use crate::engine::CaseResult;
use crate::model::config::{SensorSet, System};
use crate::report::names::Name;
use crate::studies::sweep::{Axis, Column};
use plotters::prelude::*;
use serde::{Deserialize, Deserializer, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// Sums of one column's results in one scenario.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Sums {
    cases: u32,
    crashed: u32,
    sev_ego: f64,
    sev_opp: f64,
}

/// What a sweep's rows add up to, column by column (fed as the rows come).
#[derive(Clone, Debug, Default)]
pub struct Tally {
    /// Per column, per scenario.
    sums: BTreeMap<(usize, u32), Sums>,
}

impl Tally {
    /// One row: column `column`'s result.
    pub fn add(&mut self, column: usize, r: &CaseResult) {
        let s = self.sums.entry((column, r.case.scenario.id)).or_default();
        s.cases += 1;
        s.crashed += u32::from(r.outcome.crashed());
        s.sev_ego += r.outcome.sev_ego;
        s.sev_opp += r.outcome.sev_opp;
    }

    /// A column's KPIs as Table V aggregates them: avoided % over all its cases, severities
    /// the mean of the scenario means (%).
    fn kpis(&self, column: usize) -> Option<[f64; 3]> {
        let per: Vec<&Sums> = self
            .sums
            .range((column, 0)..=(column, u32::MAX))
            .map(|(_, s)| s)
            .collect();
        if per.is_empty() {
            return None;
        }
        let cases: u32 = per.iter().map(|s| s.cases).sum();
        let crashed: u32 = per.iter().map(|s| s.crashed).sum();
        let n = per.len() as f64;
        let mean = |f: fn(&Sums) -> f64| {
            100.0 * per.iter().map(|s| f(s) / f64::from(s.cases)).sum::<f64>() / n
        };
        Some([
            100.0 * f64::from(cases - crashed) / f64::from(cases),
            mean(|s| s.sev_ego),
            mean(|s| s.sev_opp),
        ])
    }
}

/// One point of a curve: an axis value, over the seeds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Point {
    /// The axis value.
    pub value: f64,
    /// Seeds.
    pub seeds: usize,
    /// Mean over the seeds: avoided %, sev. ego %, sev. opp %.
    pub mean: [f64; 3],
    /// Half width of the 95 % interval of the mean (Student t; 0 for one seed).
    pub ci95: [f64; 3],
}

/// A configuration's curve along one axis.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Curve {
    /// The configuration (`mid - 1.5 s`).
    pub configuration: String,
    /// The axis.
    #[serde(deserialize_with = "axis_name")]
    pub axis: Name,
    /// Its points, by value.
    pub points: Vec<Point>,
}

/// An axis's name read back: one of [`Axis::ALL`]'s.
fn axis_name<'de, D: Deserializer<'de>>(d: D) -> Result<Name, D::Error> {
    crate::report::names::one_of(d, Axis::ALL.map(Axis::name), "sweep axis")
}

/// Each axis value's (by its bits) KPIs, one per seed.
type BySeed = BTreeMap<u64, Vec<[f64; 3]>>;

/// The curves of every 2-stage configuration of `columns`.
pub fn curves(tally: &Tally, columns: &[Column]) -> Vec<Curve> {
    let mut groups: BTreeMap<(String, &'static str), BySeed> = BTreeMap::new();
    for (i, c) in columns.iter().enumerate() {
        if c.sys.system != System::TwoStage {
            continue;
        }
        if let Some(k) = tally.kpis(i) {
            groups
                .entry((c.sys.label(), c.axis))
                .or_default()
                .entry(c.value.to_bits())
                .or_default()
                .push(k);
        }
    }
    let mut out: Vec<Curve> = groups
        .into_iter()
        .map(|((configuration, axis), by_value)| {
            let mut points: Vec<Point> = by_value
                .into_iter()
                .map(|(bits, ks)| point(f64::from_bits(bits), &ks))
                .collect();
            points.sort_by(|a, b| a.value.total_cmp(&b.value));
            Curve {
                configuration,
                axis,
                points,
            }
        })
        .collect();
    out.sort_by_key(|c| Axis::ALL.iter().position(|a| a.name() == c.axis));
    out
}

fn point(value: f64, ks: &[[f64; 3]]) -> Point {
    let n = ks.len();
    let mut mean = [0.0; 3];
    let mut ci95 = [0.0; 3];
    for j in 0..3 {
        let m = ks.iter().map(|k| k[j]).sum::<f64>() / n as f64;
        mean[j] = m;
        if n > 1 {
            let var = ks.iter().map(|k| (k[j] - m).powi(2)).sum::<f64>() / (n - 1) as f64;
            ci95[j] = t975(n - 1) * (var / n as f64).sqrt();
        }
    }
    Point {
        value,
        seeds: n,
        mean,
        ci95,
    }
}

/// The 97.5 % quantile of Student's t with `dof` degrees of freedom (table to 30, then the
/// normal's 1.96 approached).
fn t975(dof: usize) -> f64 {
    const T: [f64; 30] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160,
        2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056,
        2.052, 2.048, 2.045, 2.042,
    ];
    match dof {
        0 => f64::NAN,
        d if d <= 30 => T[d - 1],
        d => 1.96 + 2.4 / d as f64,
    }
}

/// Axis labels on the drawing.
fn axis_label(axis: &str) -> &'static str {
    match axis {
        "loss_p" => "loss probability",
        "latency_s" => "latency (s)",
        "gnss_sigma_m" => "GNSS σ (m)",
        "rsu" => "roadside unit (0 off, 1 on)",
        "rsu_sigma_m" => "RSU sensor σ (m)",
        "rsu_detection_p" => "RSU detection probability",
        "rsu_latency_s" => "RSU latency (s)",
        _ => "penetration rate",
    }
}

/// Draws the curves of the medium sensor set (every 2-stage threshold in the sweep): a row
/// per axis, a column per KPI, mean with its 95 % interval as error bars.
pub fn draw(curves: &[Curve], path: &Path) -> Result<(), crate::report::plot::PlotError> {
    let mid = SensorSet::Mid.name();
    let shown: Vec<&Curve> = curves
        .iter()
        .filter(|c| c.configuration.starts_with(mid))
        .collect();
    let axes: Vec<&str> = Axis::ALL
        .iter()
        .map(|a| a.name())
        .filter(|a| shown.iter().any(|c| c.axis == *a))
        .collect();
    let root = SVGBackend::new(path, (1200, 300 * axes.len().max(1) as u32)).into_drawing_area();
    root.fill(&WHITE)?;
    let cells = root.split_evenly((axes.len().max(1), 3));
    let kpis = ["avoided crashes (%)", "sev. ego (%)", "sev. opp (%)"];
    let mut configs: Vec<&str> = shown.iter().map(|c| c.configuration.as_str()).collect();
    configs.dedup();
    let colours = [BLUE, RED, GREEN, MAGENTA, CYAN, BLACK];
    for (r, axis) in axes.iter().enumerate() {
        for (j, kpi) in kpis.iter().enumerate() {
            let on: Vec<&&Curve> = shown.iter().filter(|c| c.axis == *axis).collect();
            let pts = on.iter().flat_map(|c| c.points.iter());
            let (mut lo, mut hi) = (f64::MAX, f64::MIN);
            let (mut x0, mut x1) = (f64::MAX, f64::MIN);
            for p in pts {
                lo = lo.min(p.mean[j] - p.ci95[j]);
                hi = hi.max(p.mean[j] + p.ci95[j]);
                x0 = x0.min(p.value);
                x1 = x1.max(p.value);
            }
            if lo > hi {
                continue;
            }
            let pad = ((hi - lo) * 0.1).max(0.1);
            let xpad = ((x1 - x0) * 0.05).max(0.01);
            let mut chart = ChartBuilder::on(&cells[r * 3 + j])
                .caption(format!("{kpi} vs {}", axis_label(axis)), ("sans-serif", 14))
                .margin(8)
                .x_label_area_size(30)
                .y_label_area_size(45)
                .build_cartesian_2d(x0 - xpad..x1 + xpad, lo - pad..hi + pad)?;
            chart
                .configure_mesh()
                .x_desc(axis_label(axis))
                .light_line_style(WHITE)
                .draw()?;
            for c in on {
                let k = configs
                    .iter()
                    .position(|n| *n == c.configuration)
                    .unwrap_or(0);
                let colour = colours[k % colours.len()];
                chart
                    .draw_series(LineSeries::new(
                        c.points.iter().map(|p| (p.value, p.mean[j])),
                        colour.stroke_width(2),
                    ))?
                    .label(c.configuration.clone())
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 16, y)], colour.stroke_width(2))
                    });
                chart.draw_series(c.points.iter().map(|p| {
                    ErrorBar::new_vertical(
                        p.value,
                        p.mean[j] - p.ci95[j],
                        p.mean[j],
                        p.mean[j] + p.ci95[j],
                        colour.filled(),
                        6,
                    )
                }))?;
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .draw()?;
        }
    }
    root.present()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_interval_is_students_over_the_seeds() {
        let ks = [[90.0, 1.0, 2.0], [92.0, 1.0, 2.0], [94.0, 1.0, 2.0]];
        let p = point(0.5, &ks);
        assert_eq!(p.mean, [92.0, 1.0, 2.0]);
        // s = 2, n = 3: 4.303 · 2 / √3.
        assert!((p.ci95[0] - 4.303 * 2.0 / 3f64.sqrt()).abs() < 1e-12);
        assert_eq!(p.ci95[1], 0.0);
        assert_eq!(point(0.0, &ks[..1]).ci95, [0.0; 3]);
        assert!(t975(1000) > 1.96 && t975(1000) < 1.97);
    }
}
