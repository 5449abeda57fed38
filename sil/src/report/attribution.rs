//! Which crashes V2X avoids: every 2-stage case run twice, with its V2X and without any
//! (same case, same seed, same everything else), and classed by the two outcomes.

use crate::engine::ConfigRun;
use crate::model::config::{SensorSet, System, SystemConfig};
use crate::report::drawing::PlotError;
use crate::report::names::Name;
use plotters::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

/// A case by its two outcomes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Class {
    /// Avoided with V2X, crashed without it: V2X's own benefit.
    AvoidedOnlyWithV2x,
    /// Avoided with and without V2X.
    AvoidedEitherWay,
    /// Crashed with and without V2X.
    CrashedEitherWay,
    /// Crashed with V2X, avoided without it: harm done by V2X (expected never).
    CrashedOnlyWithV2x,
}

impl Class {
    /// The class of a case crashed (or not) with and without V2X.
    pub fn of(crashed_with: bool, crashed_without: bool) -> Class {
        match (crashed_with, crashed_without) {
            (false, true) => Class::AvoidedOnlyWithV2x,
            (false, false) => Class::AvoidedEitherWay,
            (true, true) => Class::CrashedEitherWay,
            (true, false) => Class::CrashedOnlyWithV2x,
        }
    }
}

/// Cases per class.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Counts {
    /// Avoided only with V2X.
    pub avoided_only_with_v2x: u32,
    /// Avoided either way.
    pub avoided_either_way: u32,
    /// Crashed either way.
    pub crashed_either_way: u32,
    /// Crashed only with V2X (must be 0).
    pub crashed_only_with_v2x: u32,
}

impl Counts {
    fn add(&mut self, c: Class) {
        match c {
            Class::AvoidedOnlyWithV2x => self.avoided_only_with_v2x += 1,
            Class::AvoidedEitherWay => self.avoided_either_way += 1,
            Class::CrashedEitherWay => self.crashed_either_way += 1,
            Class::CrashedOnlyWithV2x => self.crashed_only_with_v2x += 1,
        }
    }

    /// Cases counted.
    pub fn total(&self) -> u32 {
        self.avoided_only_with_v2x
            + self.avoided_either_way
            + self.crashed_either_way
            + self.crashed_only_with_v2x
    }
}

/// A case that crashed only with V2X, to look at.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Harmed {
    /// Scenario.
    pub scenario: u32,
    /// Ego speed (km/h).
    pub ego_kph: f64,
    /// Opponent speed (km/h).
    pub opp_kph: f64,
    /// Impact location (%).
    pub impact_pct: f64,
}

/// One 2-stage configuration's attribution.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AttributionRow {
    /// Its label (`mid - 1.5 s`).
    pub configuration: String,
    /// Its sensor set.
    #[serde(deserialize_with = "crate::report::names::sensor_set")]
    pub sensor_set: Name,
    /// Stage 1's threshold (s).
    pub ttc_threshold_s: Option<f64>,
    /// Over all its cases.
    pub total: Counts,
    /// Per scenario (by number).
    pub per_scenario: BTreeMap<u32, Counts>,
    /// The cases that crashed only with V2X (at most [`MAX_HARMED`]).
    pub crashed_only_with_v2x: Vec<Harmed>,
}

/// Cases that crashed only with V2X listed per configuration at most.
pub const MAX_HARMED: usize = 20;

/// The attribution of one run: a row per 2-stage configuration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Attribution {
    /// The V2X profile of the runs with V2X.
    pub profile: String,
    /// One per 2-stage configuration, in the run's order.
    pub rows: Vec<AttributionRow>,
}

/// The 2-stage configurations of `systems`: the ones that get a twin without V2X.
pub fn two_stage(systems: &[SystemConfig]) -> Vec<SystemConfig> {
    systems
        .iter()
        .filter(|s| s.system == System::TwoStage)
        .copied()
        .collect()
}

impl Attribution {
    /// Classes every case of each 2-stage run in `with` against the run of the same
    /// configuration in `without` (the twins, in the order of [`two_stage`]); the cases must be
    /// the same, in the same order.
    pub fn new(profile: &str, with: &[ConfigRun], without: &[ConfigRun]) -> Attribution {
        let rows = with
            .iter()
            .filter(|r| r.sys.system == System::TwoStage)
            .zip(without)
            .map(|(w, wo)| row(w, wo))
            .collect();
        Attribution {
            profile: profile.to_owned(),
            rows,
        }
    }

    /// Cases that crashed only with V2X, over all rows.
    pub fn harmed(&self) -> u32 {
        self.rows
            .iter()
            .map(|r| r.total.crashed_only_with_v2x)
            .sum()
    }

    /// The table `sil reproduce` prints.
    pub fn table(&self) -> String {
        let mut s = format!(
            "Attribution under V2X profile {}: every 2-stage case run with and without V2X\n\
             | configuration | avoided only with V2X | avoided either way | crashed either way | crashed only with V2X |\n\
             |---|---|---|---|---|\n",
            self.profile
        );
        for r in &self.rows {
            let t = &r.total;
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} |",
                r.configuration,
                t.avoided_only_with_v2x,
                t.avoided_either_way,
                t.crashed_either_way,
                t.crashed_only_with_v2x
            );
        }
        let harmed = self.harmed();
        if harmed > 0 {
            let _ = writeln!(
                s,
                "{harmed} cases crashed only with V2X (listed in the JSON, `attribution.rows[].crashed_only_with_v2x`)"
            );
        }
        s
    }
}

impl Attribution {
    /// The rows of the medium sensor set (the README's and the drawing's).
    pub fn medium_rows(&self) -> impl Iterator<Item = &AttributionRow> {
        self.rows
            .iter()
            .filter(|r| r.sensor_set == SensorSet::Mid.name())
    }

    /// Per scenario, the medium set's rows: cases avoided only with V2X / crashed either way
    /// / crashed only with V2X.
    pub fn scenario_table(&self) -> String {
        let rows: Vec<&AttributionRow> = self.medium_rows().collect();
        let mut s = String::from("Attribution per scenario (medium set): avoided only with V2X / crashed either way / crashed only with V2X\n| scenario |");
        for r in &rows {
            let _ = write!(s, " {} |", r.configuration);
        }
        s.push_str("\n|---|");
        s.push_str(&"---|".repeat(rows.len()));
        s.push('\n');
        let ids: Vec<u32> = rows
            .first()
            .map(|r| r.per_scenario.keys().copied().collect())
            .unwrap_or_default();
        for id in ids {
            let _ = write!(s, "| {id} |");
            for r in &rows {
                let c = r.per_scenario.get(&id).copied().unwrap_or_default();
                let _ = write!(
                    s,
                    " {} / {} / {} |",
                    c.avoided_only_with_v2x, c.crashed_either_way, c.crashed_only_with_v2x
                );
            }
            s.push('\n');
        }
        s
    }

    /// Draws the medium set's rows per scenario as stacked bars of the four classes (% of
    /// the scenario's cases), one panel per row.
    pub fn draw(&self, path: &Path) -> Result<(), PlotError> {
        let rows: Vec<&AttributionRow> = self.medium_rows().collect();
        if rows.is_empty() {
            return Err(PlotError::NoMediumRows);
        }
        let root = SVGBackend::new(path, (1100, 320 * rows.len() as u32)).into_drawing_area();
        root.fill(&WHITE)?;
        let panels = root.split_evenly((rows.len(), 1));
        let classes: [ClassBar; 4] = [
            ("avoided only with V2X", RGBColor(46, 139, 87), |c| {
                c.avoided_only_with_v2x
            }),
            ("avoided either way", RGBColor(170, 200, 230), |c| {
                c.avoided_either_way
            }),
            ("crashed either way", RGBColor(200, 200, 200), |c| {
                c.crashed_either_way
            }),
            ("crashed only with V2X", RGBColor(220, 20, 60), |c| {
                c.crashed_only_with_v2x
            }),
        ];
        for (panel, r) in panels.iter().zip(&rows) {
            let n = r.per_scenario.len();
            let mut chart = ChartBuilder::on(panel)
                .caption(
                    format!(
                        "{} under V2X profile {}: cases per scenario",
                        r.configuration, self.profile
                    ),
                    ("sans-serif", 15),
                )
                .margin(8)
                .x_label_area_size(28)
                .y_label_area_size(45)
                .build_cartesian_2d(-0.5..n as f64 - 0.5, 0.0..125.0)?;
            chart
                .configure_mesh()
                .disable_x_mesh()
                .x_labels(n.min(35))
                .x_label_formatter(&|x| {
                    r.per_scenario
                        .keys()
                        .nth(x.round().max(0.0) as usize)
                        .map(|id| id.to_string())
                        .unwrap_or_default()
                })
                .y_desc("% of the scenario's cases")
                .draw()?;
            for (k, (name, colour, count)) in classes.iter().enumerate() {
                let bars = r.per_scenario.values().enumerate().map(|(i, c)| {
                    let total = f64::from(c.total().max(1));
                    let below: u32 = classes[..k].iter().map(|(_, _, f)| f(c)).sum();
                    let lo = 100.0 * f64::from(below) / total;
                    let hi = lo + 100.0 * f64::from(count(c)) / total;
                    Rectangle::new(
                        [(i as f64 + 0.1, lo), (i as f64 + 0.9, hi)],
                        colour.filled(),
                    )
                });
                let colour = *colour;
                chart.draw_series(bars)?.label(*name).legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 12, y + 5)], colour.filled())
                });
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .draw()?;
        }
        root.present()?;
        Ok(())
    }
}

/// A class on the drawing: its name, colour and count.
type ClassBar = (&'static str, RGBColor, fn(&Counts) -> u32);

fn row(with: &ConfigRun, without: &ConfigRun) -> AttributionRow {
    debug_assert_eq!(with.sys, without.sys);
    let mut total = Counts::default();
    let mut per_scenario: BTreeMap<u32, Counts> = BTreeMap::new();
    let mut harmed = Vec::new();
    for (a, b) in with.results.iter().zip(&without.results) {
        debug_assert_eq!(a.case, b.case);
        let class = Class::of(a.outcome.crashed(), b.outcome.crashed());
        total.add(class);
        per_scenario
            .entry(a.case.scenario.id)
            .or_default()
            .add(class);
        if class == Class::CrashedOnlyWithV2x && harmed.len() < MAX_HARMED {
            let v = &a.case.variation;
            harmed.push(Harmed {
                scenario: a.case.scenario.id,
                ego_kph: v.ego_kph,
                opp_kph: v.opp_kph,
                impact_pct: v.impact_pct,
            });
        }
    }
    AttributionRow {
        configuration: with.sys.label(),
        sensor_set: with.sys.sensor_set.name(),
        ttc_threshold_s: with.sys.ttc_threshold_s,
        total,
        per_scenario,
        crashed_only_with_v2x: harmed,
    }
}

/// What each source of V2X did for a case: the outcomes of its configuration with CAMs and
/// CPMs, with CAMs only, with CPMs only and without V2X (same case, same seed), as the
/// attribution by source of `sil rsu` runs them. A refinement of [`Class`]: the cases
/// avoided only with V2X are split by the source that was needed, and the cases that
/// crashed either way by whether one source alone would have avoided them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SourceClass {
    /// Avoided with both sources and without V2X.
    AvoidedWithoutV2x,
    /// Avoided with both and with CAMs alone, not with CPMs alone (crashed without V2X).
    ThanksToCam,
    /// Avoided with both and with CPMs alone, not with CAMs alone (crashed without V2X).
    ThanksToCpm,
    /// Avoided with both and with each source alone (crashed without V2X).
    ThanksToEither,
    /// Avoided only with both sources together (crashed with each alone and without V2X).
    ThanksToBothTogether,
    /// Crashed with both, with each alone and without V2X.
    CrashedEitherWay,
    /// Crashed with both and without V2X, but avoided with CAMs alone or with CPMs alone:
    /// adding the other source made it crash (expected never).
    CrashedBecauseSourceAdded,
    /// Crashed with both, avoided without V2X: harm done by V2X (expected never; it is
    /// [`Class::CrashedOnlyWithV2x`]).
    CrashedOnlyWithV2x,
}

/// Whether a case crashed under each source: both, CAMs only, CPMs only, no V2X.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Crashed {
    /// With CAMs and CPMs.
    pub cam_cpm: bool,
    /// With CAMs only.
    pub cam: bool,
    /// With CPMs only.
    pub cpm: bool,
    /// Without V2X.
    pub none: bool,
}

impl Crashed {
    /// Whether a source added to the other made the case crash: crashed with both, avoided
    /// with CAMs alone or with CPMs alone (whatever it did without V2X).
    pub fn source_added_harm(&self) -> bool {
        self.cam_cpm && !(self.cam && self.cpm)
    }
}

impl SourceClass {
    /// The class of a case by its four outcomes.
    ///
    /// ```
    /// use sil::report::attribution::{Crashed, SourceClass};
    /// let c = Crashed { cam_cpm: false, cam: true, cpm: false, none: true };
    /// assert_eq!(SourceClass::of(c), SourceClass::ThanksToCpm);
    /// ```
    pub fn of(c: Crashed) -> SourceClass {
        match Class::of(c.cam_cpm, c.none) {
            Class::AvoidedEitherWay => SourceClass::AvoidedWithoutV2x,
            Class::CrashedOnlyWithV2x => SourceClass::CrashedOnlyWithV2x,
            Class::AvoidedOnlyWithV2x => match (c.cam, c.cpm) {
                (false, true) => SourceClass::ThanksToCam,
                (true, false) => SourceClass::ThanksToCpm,
                (false, false) => SourceClass::ThanksToEither,
                (true, true) => SourceClass::ThanksToBothTogether,
            },
            Class::CrashedEitherWay => {
                if c.cam && c.cpm {
                    SourceClass::CrashedEitherWay
                } else {
                    SourceClass::CrashedBecauseSourceAdded
                }
            }
        }
    }
}

/// Cases per [`SourceClass`], and the avoided cases of each source (the table's counts).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct SourceCounts {
    /// Avoided with both and without V2X.
    pub avoided_without_v2x: u32,
    /// Avoided thanks to the CAMs.
    pub thanks_to_cam: u32,
    /// Avoided thanks to the CPMs.
    pub thanks_to_cpm: u32,
    /// Avoided thanks to either source (each alone avoids it).
    pub thanks_to_either: u32,
    /// Avoided only with both sources together.
    pub thanks_to_both_together: u32,
    /// Crashed with every source and without V2X.
    pub crashed_either_way: u32,
    /// Crashed with both and without V2X, avoided with one source alone (must be 0).
    pub crashed_because_source_added: u32,
    /// Crashed with both, avoided without V2X (must be 0).
    pub crashed_only_with_v2x: u32,
    /// Crashed with both, avoided with CAMs alone or with CPMs alone, whatever it did
    /// without V2X: the harm of adding a source (must be 0; not a class, it overlaps
    /// `crashed_because_source_added` and `crashed_only_with_v2x`).
    pub source_added_harm: u32,
    /// Cases avoided with CAMs and CPMs …
    pub avoided_cam_cpm: u32,
    /// … with CAMs only …
    pub avoided_cam: u32,
    /// … with CPMs only …
    pub avoided_cpm: u32,
    /// … and without V2X.
    pub avoided_none: u32,
}

impl SourceCounts {
    /// Counts one case.
    pub fn add(&mut self, c: Crashed) {
        match SourceClass::of(c) {
            SourceClass::AvoidedWithoutV2x => self.avoided_without_v2x += 1,
            SourceClass::ThanksToCam => self.thanks_to_cam += 1,
            SourceClass::ThanksToCpm => self.thanks_to_cpm += 1,
            SourceClass::ThanksToEither => self.thanks_to_either += 1,
            SourceClass::ThanksToBothTogether => self.thanks_to_both_together += 1,
            SourceClass::CrashedEitherWay => self.crashed_either_way += 1,
            SourceClass::CrashedBecauseSourceAdded => self.crashed_because_source_added += 1,
            SourceClass::CrashedOnlyWithV2x => self.crashed_only_with_v2x += 1,
        }
        self.source_added_harm += u32::from(c.source_added_harm());
        self.avoided_cam_cpm += u32::from(!c.cam_cpm);
        self.avoided_cam += u32::from(!c.cam);
        self.avoided_cpm += u32::from(!c.cpm);
        self.avoided_none += u32::from(!c.none);
    }

    /// Cases counted (the sum of the classes).
    pub fn total(&self) -> u32 {
        self.avoided_without_v2x
            + self.thanks_to_cam
            + self.thanks_to_cpm
            + self.thanks_to_either
            + self.thanks_to_both_together
            + self.crashed_either_way
            + self.crashed_because_source_added
            + self.crashed_only_with_v2x
    }

    /// The same cases in the classes of [`Attribution`] (both sources against no V2X).
    pub fn with_and_without(&self) -> Counts {
        Counts {
            avoided_only_with_v2x: self.thanks_to_cam
                + self.thanks_to_cpm
                + self.thanks_to_either
                + self.thanks_to_both_together,
            avoided_either_way: self.avoided_without_v2x,
            crashed_either_way: self.crashed_either_way + self.crashed_because_source_added,
            crashed_only_with_v2x: self.crashed_only_with_v2x,
        }
    }
}

/// A case that crashed with both sources but not with one of them alone or not without V2X,
/// to look at.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SourceHarmed {
    /// The case.
    #[serde(flatten)]
    pub case: Harmed,
    /// Its outcomes under each source.
    pub crashed: Crashed,
}

/// One configuration's attribution by source, at one penetration rate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SourceAttributionRow {
    /// Its label (`mid - 1.5 s`).
    pub configuration: String,
    /// Its sensor set.
    pub sensor_set: SensorSet,
    /// Stage 1's threshold (s).
    pub ttc_threshold_s: Option<f64>,
    /// The probability that the opponent is equipped (sends CAMs).
    pub penetration: f64,
    /// Over all its cases.
    pub total: SourceCounts,
    /// Every case that crashed with both sources and was avoided with one alone or without
    /// V2X (goal: none).
    pub harmed: Vec<SourceHarmed>,
}

/// The runs of one configuration under each source, the same cases in the same order.
#[derive(Clone, Copy, Debug)]
pub struct SourceRuns<'a> {
    /// With CAMs and CPMs.
    pub cam_cpm: &'a ConfigRun,
    /// With CAMs only.
    pub cam: &'a ConfigRun,
    /// With CPMs only.
    pub cpm: &'a ConfigRun,
    /// Without V2X.
    pub none: &'a ConfigRun,
}

impl SourceAttributionRow {
    /// Classes every case of `runs` (one configuration's, at `penetration`).
    pub fn new(runs: SourceRuns<'_>, penetration: f64) -> SourceAttributionRow {
        let sys = runs.cam_cpm.sys;
        let mut total = SourceCounts::default();
        let mut harmed = Vec::new();
        let all = runs
            .cam_cpm
            .results
            .iter()
            .zip(&runs.cam.results)
            .zip(&runs.cpm.results)
            .zip(&runs.none.results);
        for (((b, c), p), n) in all {
            debug_assert!(b.case == c.case && b.case == p.case && b.case == n.case);
            let crashed = Crashed {
                cam_cpm: b.outcome.crashed(),
                cam: c.outcome.crashed(),
                cpm: p.outcome.crashed(),
                none: n.outcome.crashed(),
            };
            total.add(crashed);
            if crashed.cam_cpm && !(crashed.cam && crashed.cpm && crashed.none) {
                let v = &b.case.variation;
                harmed.push(SourceHarmed {
                    case: Harmed {
                        scenario: b.case.scenario.id,
                        ego_kph: v.ego_kph,
                        opp_kph: v.opp_kph,
                        impact_pct: v.impact_pct,
                    },
                    crashed,
                });
            }
        }
        SourceAttributionRow {
            configuration: sys.label(),
            sensor_set: sys.sensor_set,
            ttc_threshold_s: sys.ttc_threshold_s,
            penetration,
            total,
            harmed,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn classes_follow_the_two_outcomes() {
        assert_eq!(Class::of(false, true), Class::AvoidedOnlyWithV2x);
        assert_eq!(Class::of(false, false), Class::AvoidedEitherWay);
        assert_eq!(Class::of(true, true), Class::CrashedEitherWay);
        assert_eq!(Class::of(true, false), Class::CrashedOnlyWithV2x);
        let mut c = Counts::default();
        for class in [
            Class::AvoidedOnlyWithV2x,
            Class::AvoidedOnlyWithV2x,
            Class::CrashedEitherWay,
        ] {
            c.add(class);
        }
        assert_eq!(
            (c.avoided_only_with_v2x, c.crashed_either_way, c.total()),
            (2, 1, 3)
        );
    }

    #[test]
    fn source_classes_refine_the_two_outcomes_and_sum_to_the_cases() {
        let k = |cam_cpm, cam, cpm, none| Crashed {
            cam_cpm,
            cam,
            cpm,
            none,
        };
        use SourceClass as S;
        let expected = [
            (k(false, false, false, false), S::AvoidedWithoutV2x),
            (k(false, true, true, false), S::AvoidedWithoutV2x),
            (k(false, false, true, true), S::ThanksToCam),
            (k(false, true, false, true), S::ThanksToCpm),
            (k(false, false, false, true), S::ThanksToEither),
            (k(false, true, true, true), S::ThanksToBothTogether),
            (k(true, true, true, true), S::CrashedEitherWay),
            (k(true, false, true, true), S::CrashedBecauseSourceAdded),
            (k(true, true, false, true), S::CrashedBecauseSourceAdded),
            (k(true, true, true, false), S::CrashedOnlyWithV2x),
            (k(true, false, true, false), S::CrashedOnlyWithV2x),
        ];
        let mut counts = SourceCounts::default();
        let mut two = Counts::default();
        for (c, class) in expected {
            assert_eq!(SourceClass::of(c), class, "{c:?}");
            counts.add(c);
            two.add(Class::of(c.cam_cpm, c.none));
        }
        assert_eq!(counts.total(), 11);
        assert_eq!(counts.with_and_without(), two);
        // Adding a source harmed the two crashed-because cases and the last one (avoided
        // with CAMs alone, and without V2X).
        assert_eq!(counts.source_added_harm, 3);
        assert_eq!(
            (
                counts.avoided_cam_cpm,
                counts.avoided_cam,
                counts.avoided_cpm,
                counts.avoided_none
            ),
            (6, 5, 4, 4)
        );
    }
}
