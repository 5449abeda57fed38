//! The trade-off chart (`sil false-activations --trade`): one point per *setting* of the
//! controller — a mode (paper or improved) and some of its parameters changed — with Table
//! V's avoided crashes on one axis and the false activations per 1,000 encounters over every
//! family of `[families]` on the other, under each V2X of `[trade]`; the Pareto front per
//! V2X, and whether the shipped improved defaults lie on it.
//!
//! A setting runs one configuration: the 2-stage system of `[trade] sensor_set` (`mid`, the
//! set of the issue's goals) at the setting's stage-1 threshold. Its point is exactly the
//! `trade` row `sil false-activations` gives that configuration in that mode when the setting
//! changes nothing else ([`crate::studies::families::report::trade`] of the same rows).
//!
//! The axes are data: [`AXES`] names each parameter and how to read and set it; `[trade.axes]`
//! lists the values to sweep. A new parameter of the stop-aware mode is one line in [`AXES`]
//! (`stop_aware_axis!`) and one in `config/trade.toml`.

pub mod plot;

use crate::engine::{mode_params, run_harnesses, Harness, HarnessError};
use crate::link::v2x_feed::{load_profile, V2xSource};
use crate::model::config::{ConfigError, SensorSet, SimConfig, System, SystemConfig};
use crate::model::scenarios::cases;
use crate::report::kpi::{aggregate, CaseKpi};
use crate::report::names::Name;
use crate::studies::families::report::{row, trade, FamilyRow, Trade};
use crate::studies::families::FamiliesConfig;
use controller::params::Params;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// The shipped sweep (`config/trade.toml`), a `[trade]` section read on top of the families.
pub const TRADE_TOML: &str = include_str!("../../../config/trade.toml");

/// The paper's mode and the improved one, by their names in the rows.
pub const PAPER: Name = "paper";
/// The improved mode (`[controller] stop_aware = true`).
pub const IMPROVED: Name = "improved";

/// One parameter of the controller a sweep can change.
#[derive(Clone, Copy, Debug)]
pub struct Axis {
    /// Its key in `[trade.axes]` and in the JSON's `overrides`.
    pub key: &'static str,
    /// The field of [`Params`] it sets, as serde names it (`stop_aware.min_decel`): the one
    /// field a setter may change.
    pub field: &'static str,
    /// Whether only the improved mode reads it (the paper's mode has no point per value).
    pub improved_only: bool,
    /// Its value in `p`.
    pub get: fn(&Params) -> f32,
    /// Sets it in `p`.
    pub set: fn(&mut Params, f64),
}

/// The stage-1 threshold's axis: it also names the setting's configuration (`mid - 1.25 s`).
pub const TTC_AXIS: &str = "partial_ttc_s";

/// An improved-mode axis over `stop_aware.$field`: an `f32` (`real`) or a rule on (1) or
/// off (0) (`flag`); its key is the field's name, as `[trade.axes]` and the JSON have it.
macro_rules! stop_aware_axis {
    (real $field:ident) => {
        Axis {
            key: concat!("stop_aware.", stringify!($field)),
            field: concat!("stop_aware.", stringify!($field)),
            improved_only: true,
            get: |p| p.stop_aware.$field,
            set: |p, v| p.stop_aware.$field = v as f32,
        }
    };
    (flag $field:ident) => {
        Axis {
            key: concat!("stop_aware.", stringify!($field)),
            field: concat!("stop_aware.", stringify!($field)),
            improved_only: true,
            get: |p| f32::from(u8::from(p.stop_aware.$field)),
            set: |p, v| p.stop_aware.$field = v != 0.0,
        }
    };
}

/// Every parameter a sweep can change, in the order of the table and the JSON.
pub const AXES: &[Axis] = &[
    Axis {
        key: TTC_AXIS,
        field: "partial.ttc_threshold",
        improved_only: false,
        get: |p| p.partial.ttc_threshold,
        set: |p, v| p.partial.ttc_threshold = v as f32,
    },
    stop_aware_axis!(real min_decel),
    stop_aware_axis!(real corridor_margin),
    stop_aware_axis!(real confidence_scale),
    stop_aware_axis!(real min_existence),
    stop_aware_axis!(flag reported_accel),
    stop_aware_axis!(flag reported_heading),
    stop_aware_axis!(flag tracker_accel),
];

/// The axis of `key`.
///
/// ```
/// let a = sil::studies::trade::axis("stop_aware.min_decel").unwrap();
/// assert!(a.improved_only);
/// assert!(sil::studies::trade::axis("nope").is_none());
/// ```
pub fn axis(key: &str) -> Option<&'static Axis> {
    AXES.iter().find(|a| a.key == key)
}

/// An `f32` parameter as the shortest `f64` that prints like it (`0.3`, not
/// `0.30000001192092896`).
fn shortest(v: f32) -> f64 {
    v.to_string().parse().unwrap_or(f64::from(v))
}

/// The shipped default of `axis` ([`Params::default`]).
pub fn default_of(axis: &Axis) -> f64 {
    shortest((axis.get)(&Params::default()))
}

/// `[trade]`: the configuration each setting runs, the V2X profiles, and the axes' values.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RawTrade")]
pub struct TradeConfig {
    /// The sensor set of the one configuration a setting runs (2-stage).
    pub sensor_set: SensorSet,
    /// The V2X profiles of the 2-stage systems, one front each.
    pub v2x: Vec<String>,
    /// Every combination of the improved mode's axes instead of one axis at a time.
    pub grid: bool,
    /// The values of each axis swept, in [`AXES`]' order, keyed by [`Axis::key`].
    pub axes: BTreeMap<String, Vec<f64>>,
}

/// `[trade]` as written: the axes a (possibly nested) table of dotted keys.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTrade {
    sensor_set: SensorSet,
    v2x: Vec<String>,
    #[serde(default)]
    grid: bool,
    axes: toml::Table,
}

/// The keys of `table` as dotted paths (`stop_aware.min_decel`) with their values.
fn flatten(prefix: &str, table: toml::Table, out: &mut Vec<(String, toml::Value)>) {
    for (k, v) in table {
        let key = if prefix.is_empty() {
            k
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(t) => flatten(&key, t, out),
            v => out.push((key, v)),
        }
    }
}

impl TryFrom<RawTrade> for TradeConfig {
    type Error = String;
    fn try_from(raw: RawTrade) -> Result<TradeConfig, String> {
        let mut flat = Vec::new();
        flatten("", raw.axes, &mut flat);
        let mut axes = BTreeMap::new();
        for (key, value) in flat {
            if axis(&key).is_none() {
                return Err(format!(
                    "trade.axes.{key}: not an axis (the axes: {})",
                    AXES.iter().map(|a| a.key).collect::<Vec<_>>().join(", ")
                ));
            }
            let values: Vec<f64> = value
                .try_into()
                .map_err(|e| format!("trade.axes.{key}: a list of numbers ({e})"))?;
            axes.insert(key, values);
        }
        Ok(TradeConfig {
            sensor_set: raw.sensor_set,
            v2x: raw.v2x,
            grid: raw.grid,
            axes,
        })
    }
}

impl TradeConfig {
    /// The shipped sweep (`config/trade.toml`).
    ///
    /// ```
    /// let t = sil::studies::trade::TradeConfig::shipped();
    /// assert_eq!(t.v2x, ["ideal", "urban"]);
    /// assert!(t.axes.contains_key("partial_ttc_s"));
    /// ```
    pub fn shipped() -> TradeConfig {
        let mut table: toml::Table = TRADE_TOML.parse().expect("the shipped sweep is TOML");
        let section = table
            .remove("trade")
            .expect("the shipped sweep has [trade]");
        let t: TradeConfig = section.try_into().expect("the shipped sweep parses");
        t.check().expect("the shipped sweep is valid");
        t
    }

    /// The values of `axis` swept (none when it is not listed).
    pub fn values(&self, axis: &Axis) -> &[f64] {
        self.axes.get(axis.key).map_or(&[], Vec::as_slice)
    }

    /// Every value is one the controller accepts (its own [`Params::validate`], in the mode
    /// that reads it), at least one V2X profile and each loads, no list empty or with a value
    /// twice.
    pub fn check(&self) -> Result<(), ConfigError> {
        if self.v2x.is_empty() {
            return Err(ConfigError::Rule("trade.v2x: at least one V2X profile"));
        }
        for (i, name) in self.v2x.iter().enumerate() {
            load_profile(name).map_err(|e| ConfigError::Value {
                key: format!("trade.v2x[{i}]"),
                why: e.to_string(),
            })?;
        }
        for a in AXES {
            let values = self.values(a);
            if self.axes.contains_key(a.key) && values.is_empty() {
                return Err(ConfigError::Value {
                    key: format!("trade.axes.{}", a.key),
                    why: "an empty list (leave the axis out to keep its default)".to_owned(),
                });
            }
            for (i, &v) in values.iter().enumerate() {
                let key = format!("trade.axes.{}[{i}]", a.key);
                if values[..i].contains(&v) {
                    return Err(ConfigError::Value {
                        key,
                        why: format!("{v} is listed twice"),
                    });
                }
                let mut p = Params::default();
                p.stop_aware.enabled = a.improved_only;
                (a.set)(&mut p, v);
                p.validate::<f32>().map_err(|e| ConfigError::Value {
                    key,
                    why: format!("{v} is refused by the controller: {e}"),
                })?;
            }
        }
        Ok(())
    }

    /// The settings of the sweep: the paper's mode at each stage-1 threshold, the shipped
    /// improved defaults, then the improved mode with one axis changed at a time (or, with
    /// `grid`, every combination other than the defaults).
    pub fn settings(&self) -> Vec<Setting> {
        let one = |mode, overrides: Vec<(&'static str, f64)>| Setting { mode, overrides };
        let mut out: Vec<Setting> = Vec::new();
        let paper_axes: Vec<&Axis> = AXES.iter().filter(|a| !a.improved_only).collect();
        for s in combinations(self, &paper_axes) {
            out.push(one(PAPER, s));
        }
        if out.is_empty() {
            out.push(one(PAPER, Vec::new()));
        }
        out.push(one(IMPROVED, Vec::new()));
        let all: Vec<&Axis> = AXES.iter().collect();
        if self.grid {
            out.extend(
                combinations(self, &all)
                    .into_iter()
                    .map(|s| one(IMPROVED, s))
                    .filter(|s| !s.is_shipped()),
            );
        } else {
            for a in AXES {
                for &v in self.values(a) {
                    let s = one(IMPROVED, vec![(a.key, v)]);
                    if !s.is_shipped() {
                        out.push(s);
                    }
                }
            }
        }
        out
    }
}

/// Every combination of the listed values of `axes` (each one's value changed, the axes not
/// listed left out), the first axis varying slowest; none when no axis is listed.
fn combinations(t: &TradeConfig, axes: &[&Axis]) -> Vec<Vec<(&'static str, f64)>> {
    let listed: Vec<&&Axis> = axes.iter().filter(|a| !t.values(a).is_empty()).collect();
    if listed.is_empty() {
        return Vec::new();
    }
    let mut out: Vec<Vec<(&'static str, f64)>> = vec![Vec::new()];
    for a in listed {
        out = out
            .into_iter()
            .flat_map(|s| {
                t.values(a).iter().map(move |&v| {
                    let mut s = s.clone();
                    s.push((a.key, v));
                    s
                })
            })
            .collect();
    }
    out
}

/// A mode and the parameters it changes from the configuration's.
#[derive(Clone, Debug, PartialEq)]
pub struct Setting {
    /// [`PAPER`] or [`IMPROVED`].
    pub mode: Name,
    /// The axes changed and their values, in [`AXES`]' order.
    pub overrides: Vec<(&'static str, f64)>,
}

impl Setting {
    /// Its value of `axis`: the override, or the shipped default.
    pub fn value(&self, axis: &Axis) -> f64 {
        self.overrides
            .iter()
            .find(|(k, _)| *k == axis.key)
            .map_or_else(|| default_of(axis), |(_, v)| *v)
    }

    /// The improved mode with every axis at its shipped default.
    ///
    /// ```
    /// use sil::studies::trade::{Setting, IMPROVED, PAPER};
    /// assert!(Setting { mode: IMPROVED, overrides: vec![("partial_ttc_s", 1.5)] }.is_shipped());
    /// assert!(!Setting { mode: IMPROVED, overrides: vec![("partial_ttc_s", 2.0)] }.is_shipped());
    /// assert!(!Setting { mode: PAPER, overrides: vec![] }.is_shipped());
    /// ```
    pub fn is_shipped(&self) -> bool {
        self.mode == IMPROVED
            && self.overrides.iter().all(|(k, v)| {
                axis(k)
                    .is_some_and(|a| (*v as f32).to_bits() == (a.get)(&Params::default()).to_bits())
            })
    }

    /// The configuration it runs: the 2-stage system of `set` at its stage-1 threshold.
    pub fn system(&self, set: SensorSet) -> SystemConfig {
        SystemConfig {
            sensor_set: set,
            system: System::TwoStage,
            ttc_threshold_s: Some(self.value(&AXES[0])),
        }
    }

    /// The controller's parameters: [`Harness::new`]'s for its configuration in its mode,
    /// then each override.
    pub fn params(&self, cfg: &SimConfig, set: SensorSet) -> Params {
        let mut mode = cfg.clone();
        mode.controller.stop_aware = self.mode == IMPROVED;
        let mut p = mode_params(&mode, &self.system(set));
        for (k, v) in &self.overrides {
            if let Some(a) = axis(k) {
                (a.set)(&mut p, *v);
            }
        }
        p
    }

    /// Its overrides as the table shows them (`stop_aware.min_decel 0.5`), or `defaults`.
    pub fn label(&self) -> String {
        let changed: Vec<String> = self
            .overrides
            .iter()
            .filter(|(k, v)| {
                // The threshold is in the configuration's label; defaults are not changes.
                *k != TTC_AXIS && axis(k).is_some_and(|a| *v != default_of(a))
            })
            .map(|(k, v)| format!("{k} {v}"))
            .collect();
        if changed.is_empty() {
            "defaults".to_owned()
        } else {
            changed.join(", ")
        }
    }
}

/// One setting under one V2X.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TradePoint {
    /// The 2-stage systems' V2X profile.
    pub v2x: String,
    /// The axes the setting changes and their values.
    pub overrides: BTreeMap<String, f64>,
    /// Every axis its mode reads, at the value in force.
    pub values: BTreeMap<String, f64>,
    /// The improved mode at the shipped defaults.
    pub shipped: bool,
    /// No other point of the same V2X dominates it ([`front`]).
    pub on_front: bool,
    /// Its mode, configuration, false activations over every family and Table V's KPIs.
    #[serde(flatten)]
    pub trade: Trade,
}

/// The front of one V2X.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Front {
    /// The V2X profile.
    pub v2x: String,
    /// The points on it (indices into [`TradeReport::points`]), fewest false activations
    /// first.
    pub points: Vec<usize>,
    /// Whether the shipped improved defaults are on it.
    pub shipped_on_front: bool,
    /// The points that dominate the shipped defaults (empty when it is on the front).
    pub shipped_dominated_by: Vec<usize>,
}

/// The JSON of `sil false-activations --trade --json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TradeReport {
    /// The sensor set of every point's configuration.
    pub sensor_set: SensorSet,
    /// The false-activation measure of the front: `partial_per_1000` (stage 1 per 1,000
    /// encounters over every family); the AEB's is in every point beside it.
    pub measure: String,
    /// Every combination of the axes (`true`) or one axis at a time.
    pub grid: bool,
    /// The values swept per axis.
    pub axes: BTreeMap<String, Vec<f64>>,
    /// Every setting under every V2X, V2X by V2X in the order of `[trade] v2x`.
    pub points: Vec<TradePoint>,
    /// The front per V2X.
    pub fronts: Vec<Front>,
}

/// Whether `a` dominates `b`, each `(false activations, avoided %)`: at least as many avoided
/// and at most as many false activations, and strictly better in one of them (equal points
/// do not dominate each other: both stay on the front).
///
/// ```
/// use sil::studies::trade::dominates;
/// assert!(dominates((1.0, 90.0), (2.0, 90.0)));
/// assert!(!dominates((1.0, 90.0), (1.0, 90.0)));
/// assert!(!dominates((1.0, 80.0), (2.0, 90.0)));
/// ```
pub fn dominates(a: (f64, f64), b: (f64, f64)) -> bool {
    a.0 <= b.0 && a.1 >= b.1 && (a.0 < b.0 || a.1 > b.1)
}

/// Per point `(false activations, avoided %)`, whether it is on the Pareto front: no other
/// point dominates it ([`dominates`]).
///
/// ```
/// let on = sil::studies::trade::front(&[(1.0, 80.0), (2.0, 90.0), (2.0, 85.0)]);
/// assert_eq!(on, [true, true, false]);
/// ```
pub fn front(points: &[(f64, f64)]) -> Vec<bool> {
    points
        .iter()
        .map(|&p| !points.iter().any(|&q| dominates(q, p)))
        .collect()
}

/// The points of one V2X and its front: `on_front` set on each, the front's indices (offset
/// by `first`, the index of the first of them in the report) fewest false activations first.
fn mark_front(v2x: &str, points: &mut [TradePoint], first: usize) -> Front {
    let xy: Vec<(f64, f64)> = points
        .iter()
        .map(|p| (p.trade.partial_per_1000, p.trade.avoided_pct))
        .collect();
    let on = front(&xy);
    for (p, &o) in points.iter_mut().zip(&on) {
        p.on_front = o;
    }
    let mut idx: Vec<usize> = (0..points.len()).filter(|&i| on[i]).collect();
    idx.sort_by(|&a, &b| {
        xy[a]
            .0
            .total_cmp(&xy[b].0)
            .then(xy[a].1.total_cmp(&xy[b].1))
    });
    let shipped = points.iter().position(|p| p.shipped);
    let shipped_dominated_by = shipped.map_or_else(Vec::new, |s| {
        (0..points.len())
            .filter(|&q| dominates(xy[q], xy[s]))
            .map(|q| q + first)
            .collect()
    });
    Front {
        v2x: v2x.to_owned(),
        points: idx.into_iter().map(|i| i + first).collect(),
        shipped_on_front: shipped.is_some_and(|s| on[s]),
        shipped_dominated_by,
    }
}

/// The sweep under each V2X of `sources` (the source and its name in the rows): every setting
/// of `trade` as one harness of one batch per family and one for Table V (the engine's
/// cohorts share the worlds of settings whose brake requests agree), its family rows and
/// its trade row as `sil false-activations` makes them, then the front per V2X. `progress`
/// is called with the cases finished.
pub fn run(
    cfg: &SimConfig,
    families: &FamiliesConfig,
    trade_cfg: &TradeConfig,
    sources: &[(V2xSource, String)],
    progress: &(dyn Fn(u64) + Sync),
) -> Result<TradeReport, HarnessError> {
    let settings = trade_cfg.settings();
    let set = trade_cfg.sensor_set;
    let table_v = cases(cfg);
    let mut points = Vec::new();
    let mut fronts = Vec::new();
    for (source, name) in sources {
        let harnesses = settings
            .iter()
            .map(|s| {
                Ok(
                    Harness::with_params(cfg, s.system(set), s.params(cfg, set))?
                        .with_v2x(source.clone()),
                )
            })
            .collect::<Result<Vec<_>, HarnessError>>()?;
        let mut rows: Vec<Vec<FamilyRow>> = vec![Vec::new(); settings.len()];
        for (family, list) in families.runs(cfg, source.chain().is_some()) {
            let runs = run_harnesses(&harnesses, &list, progress)?;
            for ((run, s), r) in runs.iter().zip(&settings).zip(&mut rows) {
                r.push(row(
                    s.mode,
                    family.name(),
                    &run.sys,
                    &run.results,
                    cfg.world.slot_s,
                ));
            }
        }
        let runs = run_harnesses(&harnesses, &table_v, progress)?;
        let first = points.len();
        for ((run, s), r) in runs.iter().zip(&settings).zip(&rows) {
            let k: Vec<CaseKpi> = run.results.iter().map(CaseKpi::from).collect();
            let mine: Vec<&FamilyRow> = r.iter().collect();
            let values = AXES
                .iter()
                .filter(|a| s.mode == IMPROVED || !a.improved_only)
                .map(|a| (a.key.to_owned(), s.value(a)))
                .collect();
            points.push(TradePoint {
                v2x: name.clone(),
                overrides: s
                    .overrides
                    .iter()
                    .map(|(k, v)| ((*k).to_owned(), *v))
                    .collect(),
                values,
                shipped: s.is_shipped(),
                on_front: false,
                trade: trade(s.mode, &run.sys, &mine, &aggregate(&k)),
            });
        }
        fronts.push(mark_front(name, &mut points[first..], first));
    }
    Ok(TradeReport {
        sensor_set: set,
        measure: "partial_per_1000".to_owned(),
        grid: trade_cfg.grid,
        axes: trade_cfg.axes.clone(),
        points,
        fronts,
    })
}

/// Cases the sweep runs under `sources` (for a progress bar): every setting over the families
/// of each V2X and Table V.
pub fn case_count(
    cfg: &SimConfig,
    families: &FamiliesConfig,
    trade_cfg: &TradeConfig,
    sources: &[(V2xSource, String)],
) -> u64 {
    let n = trade_cfg.settings().len();
    let table_v = cases(cfg).len();
    sources
        .iter()
        .map(|(s, _)| {
            let fam: usize = families
                .runs(cfg, s.chain().is_some())
                .iter()
                .map(|(_, c)| c.len())
                .sum();
            (n * (fam + table_v)) as u64
        })
        .sum()
}

/// The table `sil false-activations --trade` prints: per V2X, a line per point (its mode,
/// configuration, what it changes, false activations, avoided %, on the front), then the
/// front and whether the shipped defaults lie on it.
pub fn trade_points_table(report: &TradeReport) -> String {
    let mut out = String::new();
    for f in &report.fronts {
        let _ = writeln!(
            out,
            "V2X {}: {} 2-stage, false activations over every family against Table V",
            f.v2x,
            report.sensor_set.name()
        );
        let _ = writeln!(
            out,
            "{:<8} {:<14} {:<40} | {:>10} | {:>13} | {:>9} | {:>9} | {:>5}",
            "mode",
            "configuration",
            "changes",
            "encounters",
            "stage 1 /1000",
            "AEB /1000",
            "avoided %",
            "front"
        );
        for (i, p) in report
            .points
            .iter()
            .enumerate()
            .filter(|(_, p)| p.v2x == f.v2x)
        {
            let t = &p.trade;
            let overrides: Vec<(&'static str, f64)> = AXES
                .iter()
                .filter_map(|a| p.overrides.get(a.key).map(|v| (a.key, *v)))
                .collect();
            let label = Setting {
                mode: t.mode,
                overrides,
            }
            .label();
            let label = if p.shipped {
                "shipped defaults".to_owned()
            } else {
                label
            };
            let _ = writeln!(
                out,
                "{:<8} {:<14} {:<40} | {:>10} | {:>13.2} | {:>9.2} | {:>9.2} | {:>5}  [{i}]",
                t.mode,
                t.configuration,
                label,
                t.encounters,
                t.partial_per_1000,
                t.aeb_per_1000,
                t.avoided_pct,
                if p.on_front { "yes" } else { "-" }
            );
        }
        let on: Vec<String> = f.points.iter().map(|i| format!("[{i}]")).collect();
        let _ = writeln!(
            out,
            "front (stage 1 /1000 up, avoided % up): {}",
            on.join(" → ")
        );
        if f.shipped_on_front {
            let _ = writeln!(out, "the shipped improved defaults are ON the front\n");
        } else {
            let by: Vec<String> = f
                .shipped_dominated_by
                .iter()
                .map(|i| format!("[{i}]"))
                .collect();
            let _ = writeln!(
                out,
                "the shipped improved defaults are NOT on the front: dominated by {}\n",
                by.join(", ")
            );
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_front_of_a_hand_made_set() {
        // (stage 1 per 1,000, avoided %).
        let pts = [
            (10.0, 90.0), // 0 on: fewest false activations at 90
            (20.0, 95.0), // 1 on
            (15.0, 89.0), // 2 dominated by 0
            (40.0, 99.0), // 3 on: most avoided
            (40.0, 98.0), // 4 dominated by 3 (same x, fewer avoided)
            (5.0, 70.0),  // 5 on: fewest false activations
            (50.0, 99.0), // 6 dominated by 3 (same y, more false)
            (30.0, 94.0), // 7 dominated by 1
        ];
        assert_eq!(
            front(&pts),
            [true, true, false, true, false, true, false, false]
        );
        assert!(front(&[]).is_empty());
        assert_eq!(front(&[(3.0, 1.0)]), [true]);
    }

    #[test]
    fn equal_points_do_not_dominate_each_other_and_ties_in_one_measure_do() {
        // Two settings with the same outcome both stay on the front.
        assert_eq!(front(&[(10.0, 90.0), (10.0, 90.0)]), [true, true]);
        // Equal avoided, more false activations: dominated; and the other way round.
        assert_eq!(front(&[(10.0, 90.0), (11.0, 90.0)]), [true, false]);
        assert_eq!(front(&[(10.0, 90.0), (10.0, 89.0)]), [true, false]);
        // A duplicate of a dominated point stays dominated.
        assert_eq!(
            front(&[(10.0, 90.0), (12.0, 80.0), (12.0, 80.0)]),
            [true, false, false]
        );
        assert!(!dominates((10.0, 90.0), (10.0, 90.0)));
        assert!(dominates((10.0, 90.0), (10.0, 89.999)));
        // The JSON's front: indices offset by the V2X's first point, fewest false first; the
        // shipped point and what dominates it.
        let point = |x: f64, y: f64, shipped: bool| TradePoint {
            v2x: "urban".to_owned(),
            overrides: BTreeMap::new(),
            values: BTreeMap::new(),
            shipped,
            on_front: false,
            trade: Trade {
                mode: IMPROVED,
                configuration: "mid - 1.5 s".to_owned(),
                encounters: 100,
                partial_per_1000: x,
                aeb_per_1000: 0.0,
                avoided_pct: y,
                sev_ego_pct: 0.0,
                sev_opp_pct: 0.0,
            },
        };
        let mut pts = vec![
            point(20.0, 95.0, false),
            point(30.0, 94.0, true),
            point(10.0, 90.0, false),
        ];
        let f = mark_front("urban", &mut pts, 3);
        assert_eq!(f.points, [5, 3]);
        assert!(!f.shipped_on_front);
        assert_eq!(f.shipped_dominated_by, [3]);
        assert_eq!(
            pts.iter().map(|p| p.on_front).collect::<Vec<_>>(),
            [true, false, true]
        );
        let report = TradeReport {
            sensor_set: SensorSet::Mid,
            measure: "partial_per_1000".to_owned(),
            grid: false,
            axes: BTreeMap::new(),
            points: pts,
            fronts: vec![Front {
                points: vec![2, 0],
                shipped_dominated_by: vec![0],
                ..f
            }],
        };
        let text = trade_points_table(&report);
        assert!(
            text.contains("NOT on the front: dominated by [0]"),
            "{text}"
        );
        assert!(text.contains("front (stage 1 /1000 up, avoided % up): [2] → [0]"));
        let json = serde_json::to_string(&report).unwrap();
        let back: TradeReport = serde_json::from_str(&json).unwrap();
        assert_eq!(back, report);
        let v: serde_json::Value = serde_json::from_str(&json).unwrap();
        assert_eq!(v["points"][1]["shipped"], true);
        assert_eq!(v["points"][1]["on_front"], false);
        assert_eq!(v["points"][1]["partial_per_1000"], 30.0);
    }

    /// Every leaf of `v` as (dotted path, value).
    fn leaves(prefix: &str, v: &serde_json::Value, out: &mut Vec<(String, serde_json::Value)>) {
        match v {
            serde_json::Value::Object(m) => {
                for (k, v) in m {
                    let p = if prefix.is_empty() {
                        k.clone()
                    } else {
                        format!("{prefix}.{k}")
                    };
                    leaves(&p, v, out);
                }
            }
            v => out.push((prefix.to_owned(), v.clone())),
        }
    }

    #[test]
    fn each_axis_setter_changes_exactly_its_parameter() {
        let base = Params::default();
        let before = {
            let mut l = Vec::new();
            leaves("", &serde_json::to_value(base).unwrap(), &mut l);
            l
        };
        assert!(before.len() > 20, "every parameter is a leaf");
        for a in AXES {
            let d = default_of(a);
            assert_eq!(d as f32, (a.get)(&base), "{}", a.key);
            // A switch (0/1) flips; a number moves by a quarter.
            let switch = a.key.ends_with("_accel") || a.key.ends_with("_heading");
            let v = if switch { 1.0 - d } else { d + 0.25 };
            let mut p = base;
            (a.set)(&mut p, v);
            assert_eq!((a.get)(&p), v as f32, "{}", a.key);
            let mut after = Vec::new();
            leaves("", &serde_json::to_value(p).unwrap(), &mut after);
            let changed: Vec<&str> = before
                .iter()
                .zip(&after)
                .filter(|(b, a)| b != a)
                .map(|(b, _)| b.0.as_str())
                .collect();
            assert_eq!(changed, [a.field], "{}", a.key);
            // Keys are unique.
            assert_eq!(AXES.iter().filter(|b| b.key == a.key).count(), 1);
        }
        assert_eq!(default_of(&AXES[0]), 1.5);
        assert_eq!(AXES[0].key, TTC_AXIS);
        assert_eq!(default_of(axis("stop_aware.corridor_margin").unwrap()), 0.0);
    }

    fn parse(text: &str) -> Result<TradeConfig, String> {
        let mut table: toml::Table = text.parse().map_err(|e| format!("{e}"))?;
        let t: TradeConfig = table
            .remove("trade")
            .ok_or("no [trade]")?
            .try_into()
            .map_err(|e: toml::de::Error| e.message().to_owned())?;
        t.check().map_err(|e| e.to_string())?;
        Ok(t)
    }

    #[test]
    fn the_section_reads_nested_and_dotted_axes_and_refuses_bad_ones() {
        let t = parse(
            "[trade]\nsensor_set = \"min\"\nv2x = [\"ideal\"]\n[trade.axes]\npartial_ttc_s = [1.25, 2.0]\nstop_aware.min_decel = [2.0]\n\"stop_aware.corridor_margin\" = [0.0, 0.5]\n",
        )
        .unwrap();
        assert_eq!(t.sensor_set, SensorSet::Min);
        assert!(!t.grid);
        assert_eq!(t.values(&AXES[0]), [1.25, 2.0]);
        assert_eq!(t.values(axis("stop_aware.min_decel").unwrap()), [2.0]);
        // One axis at a time: paper at each threshold, the defaults, then each value that is
        // not the default (0 m is).
        let s = t.settings();
        let shown: Vec<(Name, Vec<(&str, f64)>)> =
            s.iter().map(|s| (s.mode, s.overrides.clone())).collect();
        assert_eq!(
            shown,
            [
                (PAPER, vec![(TTC_AXIS, 1.25)]),
                (PAPER, vec![(TTC_AXIS, 2.0)]),
                (IMPROVED, vec![]),
                (IMPROVED, vec![(TTC_AXIS, 1.25)]),
                (IMPROVED, vec![(TTC_AXIS, 2.0)]),
                (IMPROVED, vec![("stop_aware.min_decel", 2.0)]),
                (IMPROVED, vec![("stop_aware.corridor_margin", 0.5)]),
            ]
        );
        assert_eq!(s.iter().filter(|s| s.is_shipped()).count(), 1);
        // The grid: 2 × 1 × 2 combinations, none of them the defaults (TTC 1.5 is not listed).
        let grid = TradeConfig {
            grid: true,
            ..t.clone()
        };
        let g = grid.settings();
        assert_eq!(g.len(), 2 + 1 + 4);
        assert!(g[3..].iter().all(|s| s.overrides.len() == 3));
        // The settings' parameters: the configuration's, in the mode, then the overrides.
        let cfg = SimConfig::default();
        let p = g[3].params(&cfg, SensorSet::Min);
        assert!(p.stop_aware.enabled);
        assert_eq!(
            (
                p.partial.ttc_threshold,
                p.stop_aware.min_decel,
                p.stop_aware.corridor_margin
            ),
            (1.25, 2.0, 0.0)
        );
        assert_eq!(g[3].system(SensorSet::Min).label(), "min - 1.25 s");
        let paper = s[1].params(&cfg, SensorSet::Mid);
        assert!(!paper.stop_aware.enabled);
        assert_eq!(paper.partial.ttc_threshold, 2.0);
        assert_eq!(s[6].label(), "stop_aware.corridor_margin 0.5");
        assert_eq!(s[3].label(), "defaults");
        // Refused: an unknown axis, a value the controller refuses, a duplicate, an empty
        // list, an unknown profile.
        let head = "[trade]\nsensor_set = \"mid\"\nv2x = [\"ideal\"]\n[trade.axes]\n";
        let err = parse(&format!("{head}stop_aware.nope = [1.0]\n")).unwrap_err();
        assert!(
            err.starts_with("trade.axes.stop_aware.nope: not an axis (the axes: partial_ttc_s, "),
            "{err}"
        );
        let err = parse(&format!("{head}stop_aware.min_decel = [1.0, 0.0]\n")).unwrap_err();
        assert!(
            err.starts_with(
                "invalid configuration: trade.axes.stop_aware.min_decel[1]: 0 is refused by the controller: stop_aware.min_decel outside (0, 15]"
            ),
            "{err}"
        );
        let err = parse(&format!("{head}partial_ttc_s = [1.5, 6.0]\n")).unwrap_err();
        assert!(
            err.contains("trade.axes.partial_ttc_s[1]: 6 is refused"),
            "{err}"
        );
        let err = parse(&format!("{head}partial_ttc_s = [1.5, 1.5]\n")).unwrap_err();
        assert!(
            err.ends_with("partial_ttc_s[1]: 1.5 is listed twice"),
            "{err}"
        );
        let err = parse(&format!("{head}partial_ttc_s = []\n")).unwrap_err();
        assert!(err.contains("an empty list"), "{err}");
        let err = parse("[trade]\nsensor_set = \"mid\"\nv2x = [\"nowhere\"]\n[trade.axes]\n")
            .unwrap_err();
        assert!(
            err.starts_with("invalid configuration: trade.v2x[0]:"),
            "{err}"
        );
        // The section is written with the configuration (dotted keys quoted) and reads back.
        let cfg = crate::config::Config::trade_default();
        let text = cfg.to_toml().unwrap();
        assert!(text.contains("\"stop_aware.min_decel\" = ["), "{text}");
        assert_eq!(crate::config::Config::from_toml(&text).unwrap(), cfg);
        assert_eq!(cfg.trade, Some(TradeConfig::shipped()));
        // Without a [trade], the written configuration is what it was.
        assert!(!crate::config::Config::families_default()
            .to_toml()
            .unwrap()
            .contains("[trade"));
        // The shipped sweep: paper at three thresholds, the defaults, 2 + 3 + 3 + 4 + 2 + 1 +
        // 1 + 1 more.
        let shipped = TradeConfig::shipped();
        assert_eq!(
            shipped.settings().len(),
            3 + 1 + 2 + 3 + 3 + 4 + 2 + 1 + 1 + 1
        );
        for a in AXES {
            assert!(
                shipped.values(a).contains(&default_of(a)),
                "{}: the shipped sweep is around the default",
                a.key
            );
        }
    }
}
