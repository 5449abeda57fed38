//! `sil rsu`: the collective-perception study. A roadside unit (RSU) at each scenario's
//! crossing sees the road users, equipped or not, and sends CPMs (ETSI TS 103 324) to the
//! ego's on-board unit; the opponent sends CAMs (EN 302 637-2) when it is equipped.
//!
//! **The table.** Table V's cases for the medium set's 2-stage configurations (1.5 s and
//! 1.25 s by default) under each source of V2X, at each penetration rate (the probability
//! that the opponent is equipped, drawn per case from the case seed, so the same cases are
//! equipped under every source):
//!
//! - CAM only: the profile with its RSU off (`urban-rsu` less its RSU is `urban`);
//! - CPM only: the profile with no road user sending CAMs (`cams = false`: at any
//!   penetration the same V2X, the rows show it);
//! - CAM + CPM: the profile as it is (`urban-rsu`);
//!
//! and, for reference, the same configurations without V2X and the medium set's AEB.
//!
//! **Attribution by source.** Every case of a 2-stage configuration at a penetration (1 and
//! 0.5 by default) under CAM + CPM, CAM only, CPM only and no V2X (the same case and seed),
//! classed by its four outcomes ([`SourceClass`]): which source avoided it, and the harms
//! (crashed with both sources though one alone or no V2X avoided it), each listed.
//!
//! Every run is in one [`run_harnesses`] call: the configurations of a case share its world
//! until their brake requests differ.

pub mod plot;

use crate::engine::{run_harnesses, ConfigRun, Harness, HarnessError};
use crate::link::v2x_feed::V2xSource;
use crate::model::config::{system_config, SensorSet, SimConfig, System, SystemConfig};
use crate::model::scenarios::Case;
use crate::report::attribution::{SourceAttributionRow, SourceRuns};
use crate::report::kpi::{aggregate, CaseKpi};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::sync::Arc;
use v2x::profile::ChainConfig;

/// A source of V2X.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Source {
    /// The opponent's CAMs (when it is equipped), no RSU.
    #[serde(rename = "cam")]
    Cam,
    /// The RSU's CPMs, no CAMs from anyone.
    #[serde(rename = "cpm")]
    Cpm,
    /// Both.
    #[serde(rename = "cam+cpm")]
    CamCpm,
    /// No V2X at all.
    #[serde(rename = "none")]
    None,
}

impl Source {
    /// The sources with V2X, in the table's order.
    pub const V2X: [Source; 3] = [Source::Cam, Source::Cpm, Source::CamCpm];

    /// Its name in the JSON (`cam`, `cpm`, `cam+cpm`, `none`).
    pub fn name(self) -> &'static str {
        match self {
            Source::Cam => "cam",
            Source::Cpm => "cpm",
            Source::CamCpm => "cam+cpm",
            Source::None => "none",
        }
    }

    /// Its name in the tables and on the figure.
    pub fn label(self) -> &'static str {
        match self {
            Source::Cam => "CAM only",
            Source::Cpm => "CPM only",
            Source::CamCpm => "CAM + CPM",
            Source::None => "no V2X",
        }
    }

    /// The V2X of this source from `base` (a profile with an RSU, `urban-rsu`), the
    /// opponent equipped with probability `penetration`.
    ///
    /// ```
    /// use sil::link::v2x_feed::{load_profile, V2xSource};
    /// use sil::studies::rsu::Source;
    /// let base = *load_profile("urban-rsu").unwrap().chain().unwrap();
    /// let cpm = Source::Cpm.v2x(&base, 0.5);
    /// let c = cpm.chain().unwrap();
    /// assert!(!c.cams && c.rsu.enabled && c.penetration == 0.5);
    /// assert!(!Source::Cam.v2x(&base, 1.0).chain().unwrap().rsu.enabled);
    /// assert_eq!(Source::None.v2x(&base, 1.0), V2xSource::Off);
    /// ```
    pub fn v2x(self, base: &ChainConfig, penetration: f64) -> V2xSource {
        let mut c = *base;
        c.penetration = penetration;
        match self {
            Source::Cam => c.rsu.enabled = false,
            Source::Cpm => c.cams = false,
            Source::CamCpm => {}
            Source::None => return V2xSource::Off,
        }
        V2xSource::Chain(Arc::new(c))
    }
}

/// What `sil rsu` runs.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// The medium set's 2-stage thresholds (s).
    pub thresholds: Vec<f64>,
    /// The penetration rates of the table.
    pub penetrations: Vec<f64>,
    /// The penetration rates of the attribution by source (run for the table too).
    pub attribution: Vec<f64>,
    /// Whether the medium set's AEB row is run, for reference.
    pub aeb: bool,
}

impl Default for Plan {
    /// The issue's: 1.5 s and 1.25 s, penetration 0 / 0.5 / 1, attribution at 1 and 0.5,
    /// the AEB row.
    fn default() -> Plan {
        Plan {
            thresholds: vec![1.5, 1.25],
            penetrations: vec![0.0, 0.5, 1.0],
            attribution: vec![1.0, 0.5],
            aeb: true,
        }
    }
}

impl Plan {
    /// The penetration rates run: the table's, then the attribution's not among them.
    pub fn run_penetrations(&self) -> Vec<f64> {
        let mut out = self.penetrations.clone();
        for p in &self.attribution {
            if !out.contains(p) {
                out.push(*p);
            }
        }
        out
    }

    /// The medium set's 2-stage configurations.
    pub fn two_stage(&self) -> Vec<SystemConfig> {
        self.thresholds
            .iter()
            .map(|&t| system_config(SensorSet::Mid, System::TwoStage, Some(t)))
            .collect()
    }

    /// Every run: (source, penetration, configuration), in the order of the rows: the AEB,
    /// then per configuration its run without V2X and each source at each penetration.
    pub fn runs(&self) -> Vec<(Source, Option<f64>, SystemConfig)> {
        let mut out = Vec::new();
        if self.aeb {
            out.push((
                Source::None,
                None,
                system_config(SensorSet::Mid, System::Aeb, None),
            ));
        }
        let pens = self.run_penetrations();
        for sys in self.two_stage() {
            out.push((Source::None, None, sys));
            for source in Source::V2X {
                for &p in &pens {
                    out.push((source, Some(p), sys));
                }
            }
        }
        out
    }

    /// How many case runs [`run`] makes over `cases` cases.
    pub fn case_runs(&self, cases: usize) -> u64 {
        (self.runs().len() * cases) as u64
    }
}

/// One row of the table: a configuration under one source at one penetration rate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RsuRow {
    /// The source of V2X.
    pub source: Source,
    /// The probability that the opponent is equipped (`null` without V2X).
    pub penetration: Option<f64>,
    /// The sensor set.
    pub sensor_set: SensorSet,
    /// The system.
    pub system: System,
    /// Stage 1's threshold (s), `null` for the AEB.
    pub ttc_threshold_s: Option<f64>,
    /// Avoided crashes, pooled (%), as Table V.
    pub avoided_pct: f64,
    /// Sev. ego, mean of scenario means (%), as Table V.
    pub sev_ego_pct: f64,
    /// Sev. opp, mean of scenario means (%), as Table V.
    pub sev_opp_pct: f64,
    /// Cases avoided.
    pub avoided: u32,
    /// Cases run.
    pub cases: u32,
}

impl RsuRow {
    /// The row of `run` under `source` at `penetration`.
    pub fn new(source: Source, penetration: Option<f64>, run: &ConfigRun) -> RsuRow {
        let k: Vec<CaseKpi> = run.results.iter().map(CaseKpi::from).collect();
        let a = aggregate(&k);
        RsuRow {
            source,
            penetration,
            sensor_set: run.sys.sensor_set,
            system: run.sys.system,
            ttc_threshold_s: run.sys.ttc_threshold_s,
            avoided_pct: a.avoided_pct,
            sev_ego_pct: a.sev_ego_pct,
            sev_opp_pct: a.sev_opp_pct,
            avoided: k.iter().filter(|c| !c.crashed).count() as u32,
            cases: k.len() as u32,
        }
    }

    /// Its configuration.
    pub fn sys(&self) -> SystemConfig {
        SystemConfig {
            sensor_set: self.sensor_set,
            system: self.system,
            ttc_threshold_s: self.ttc_threshold_s,
        }
    }
}

/// The report of `sil rsu`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RsuReport {
    /// The profile the sources come from (`urban-rsu`).
    pub v2x: String,
    /// The table, in the order of [`Plan::runs`].
    pub rows: Vec<RsuRow>,
    /// The attribution by source: per penetration of the plan's attribution, per 2-stage
    /// configuration.
    pub attribution: Vec<SourceAttributionRow>,
}

/// The harnesses of [`Plan::runs`], the sources' V2X from `base`.
pub fn harnesses(
    cfg: &SimConfig,
    base: &ChainConfig,
    plan: &Plan,
) -> Result<Vec<Harness>, HarnessError> {
    plan.runs()
        .into_iter()
        .map(|(source, p, sys)| {
            Ok(Harness::new(cfg, sys)?.with_v2x(source.v2x(base, p.unwrap_or(0.0))))
        })
        .collect()
}

/// Runs the plan over `cases` (Table V's: [`crate::model::scenarios::cases`]) with the
/// sources of `base` (named `name`), in one call so that the runs of a case share its world;
/// `progress` counts case runs.
pub fn run(
    cfg: &SimConfig,
    (name, base): (&str, &ChainConfig),
    plan: &Plan,
    cases: &[Case],
    progress: &(dyn Fn(u64) + Sync),
) -> Result<RsuReport, HarnessError> {
    let hs = harnesses(cfg, base, plan)?;
    let runs = run_harnesses(&hs, cases, progress)?;
    Ok(report(name, plan, &runs))
}

/// The report of the runs of [`Plan::runs`], in its order.
pub fn report(name: &str, plan: &Plan, runs: &[ConfigRun]) -> RsuReport {
    let keys = plan.runs();
    let rows: Vec<RsuRow> = keys
        .iter()
        .zip(runs)
        .map(|((s, p, _), run)| RsuRow::new(*s, *p, run))
        .collect();
    let find = |source: Source, p: Option<f64>, sys: &SystemConfig| {
        keys.iter()
            .zip(runs)
            .find(|((s, q, c), _)| *s == source && *q == p && c == sys)
            .map(|(_, r)| r)
    };
    let mut attribution = Vec::new();
    for &p in &plan.attribution {
        for sys in plan.two_stage() {
            let four = (
                find(Source::CamCpm, Some(p), &sys),
                find(Source::Cam, Some(p), &sys),
                find(Source::Cpm, Some(p), &sys),
                find(Source::None, None, &sys),
            );
            if let (Some(cam_cpm), Some(cam), Some(cpm), Some(none)) = four {
                let runs = SourceRuns {
                    cam_cpm,
                    cam,
                    cpm,
                    none,
                };
                attribution.push(SourceAttributionRow::new(runs, p));
            }
        }
    }
    RsuReport {
        v2x: name.to_owned(),
        rows,
        attribution,
    }
}

/// A number of the tables: `-` when absent.
fn opt(x: Option<f64>) -> String {
    x.map_or_else(|| "-".to_owned(), |v| format!("{v}"))
}

impl RsuReport {
    /// The JSON `sil rsu --json` writes.
    pub fn to_json(&self) -> String {
        // Plain data: serialising cannot fail.
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// The 2-stage configurations of the rows, in their order.
    pub fn two_stage(&self) -> Vec<SystemConfig> {
        let mut out: Vec<SystemConfig> = Vec::new();
        for r in &self.rows {
            if r.system == System::TwoStage && !out.contains(&r.sys()) {
                out.push(r.sys());
            }
        }
        out
    }

    /// The row of `sys` under `source` at `penetration`, if run.
    pub fn row(
        &self,
        source: Source,
        penetration: Option<f64>,
        sys: &SystemConfig,
    ) -> Option<&RsuRow> {
        self.rows
            .iter()
            .find(|r| r.source == source && r.penetration == penetration && r.sys() == *sys)
    }

    /// The table (markdown): per source and penetration, each 2-stage configuration's avoided
    /// %, sev. ego % and sev. opp %; the rows without V2X and the AEB's below.
    pub fn table(&self) -> String {
        let systems = self.two_stage();
        let mut t = format!(
            "Collective perception (sources from V2X profile {}): avoided % / sev. ego % / sev. opp % \
             (Table V's aggregation), {} cases per row\n| source | penetration |",
            self.v2x,
            self.rows.first().map_or(0, |r| r.cases)
        );
        for s in &systems {
            let _ = write!(t, " {} |", s.label());
        }
        t.push_str("\n|---|---|");
        t.push_str(&"---|".repeat(systems.len()));
        t.push('\n');
        let mut keys: Vec<(Source, Option<f64>)> = Vec::new();
        for r in self.rows.iter().filter(|r| r.source != Source::None) {
            if !keys.contains(&(r.source, r.penetration)) {
                keys.push((r.source, r.penetration));
            }
        }
        keys.sort_by_key(|(s, _)| Source::V2X.iter().position(|x| x == s));
        keys.push((Source::None, None));
        for (source, p) in keys {
            let _ = write!(t, "| {} | {} |", source.label(), opt(p));
            for s in &systems {
                match self.row(source, p, s) {
                    Some(r) => {
                        let _ = write!(
                            t,
                            " {:.2} / {:.2} / {:.2} |",
                            r.avoided_pct, r.sev_ego_pct, r.sev_opp_pct
                        );
                    }
                    None => t.push_str(" - |"),
                }
            }
            t.push('\n');
        }
        for r in self.rows.iter().filter(|r| r.system == System::Aeb) {
            let _ = writeln!(
                t,
                "{} (no V2X): {:.2} / {:.2} / {:.2}",
                r.sys().label(),
                r.avoided_pct,
                r.sev_ego_pct,
                r.sev_opp_pct
            );
        }
        t
    }

    /// The attribution by source (markdown), and every harmed case.
    pub fn attribution_table(&self) -> String {
        let mut t = format!(
            "Attribution by source (V2X profile {}): every case under CAM + CPM, CAM only, CPM only and no V2X\n\
             | configuration | penetration | avoided without V2X | thanks to CAM | thanks to CPM | thanks to either | \
             thanks to both together | crashed either way | crashed because a source was added | \
             crashed only with V2X | cases |\n|---|---|---|---|---|---|---|---|---|---|---|\n",
            self.v2x
        );
        for r in &self.attribution {
            let c = &r.total;
            let _ = writeln!(
                t,
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                r.configuration,
                r.penetration,
                c.avoided_without_v2x,
                c.thanks_to_cam,
                c.thanks_to_cpm,
                c.thanks_to_either,
                c.thanks_to_both_together,
                c.crashed_either_way,
                c.crashed_because_source_added,
                c.crashed_only_with_v2x,
                c.total()
            );
        }
        let harm: u32 = self
            .attribution
            .iter()
            .map(|r| r.total.source_added_harm)
            .sum();
        let _ = writeln!(
            t,
            "crashed with CAM + CPM but avoided with CAM only or CPM only (goal 0): {harm}"
        );
        let word = |crashed: bool| if crashed { "crashed" } else { "avoided" };
        for r in &self.attribution {
            for h in &r.harmed {
                let (c, k) = (&h.case, &h.crashed);
                let _ = writeln!(
                    t,
                    "  {} at penetration {}: scenario {}, ego {} km/h, opponent {} km/h, impact {} %: \
                     crashed with CAM + CPM, CAM only {}, CPM only {}, no V2X {}",
                    r.configuration,
                    r.penetration,
                    c.scenario,
                    c.ego_kph,
                    c.opp_kph,
                    c.impact_pct,
                    word(k.cam),
                    word(k.cpm),
                    word(k.none)
                );
            }
        }
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;
    use crate::link::v2x_feed::load_profile;
    use crate::model::scenarios::cases;
    use crate::report::attribution::Attribution;

    fn base(name: &str) -> ChainConfig {
        *load_profile(name).unwrap().chain().unwrap()
    }

    fn sample(cfg: &SimConfig) -> Vec<Case> {
        let all = cases(cfg);
        assert_eq!(all.len(), 4175, "Table V's cases");
        all.into_iter().step_by(41).collect()
    }

    #[test]
    fn the_plan_counts_its_runs_first() {
        let plan = Plan::default();
        // The AEB; per threshold, no V2X and 3 sources × 3 penetrations.
        assert_eq!(plan.runs().len(), 1 + 2 * (1 + 3 * 3));
        assert_eq!(plan.case_runs(4175), 21 * 4175);
        assert_eq!(plan.run_penetrations(), vec![0.0, 0.5, 1.0]);
        let odd = Plan {
            penetrations: vec![0.0],
            attribution: vec![1.0],
            aeb: false,
            thresholds: vec![1.25],
        };
        assert_eq!(odd.run_penetrations(), vec![0.0, 1.0]);
        assert_eq!(odd.runs().len(), 1 + 3 * 2);
        let (s, p, sys) = odd.runs()[1];
        assert_eq!(
            (s, p, sys.ttc_threshold_s),
            (Source::Cam, Some(0.0), Some(1.25))
        );
    }

    #[test]
    fn the_shipped_rsu_sweep_parses_with_the_issues_axes() {
        let cfg = Config::from_toml(include_str!("../../../config/sweep_rsu.toml")).unwrap();
        let sweep = cfg.sweep.clone().unwrap();
        let few = sweep.cases(&cfg);
        // Car scenarios: 2 ego speeds × opponent 40 km/h × 5 impacts; bicycles: × 3 impacts.
        let all = crate::model::scenarios::scenarios(&cfg);
        let bikes = all
            .iter()
            .filter(|s| s.opponent == crate::model::config::OpponentKind::Bicycle)
            .count();
        assert_eq!(few.len(), 10 * (all.len() - bikes) + 6 * bikes);
        assert!(few.len() > 300 && few.len() < 400, "{}", few.len());
        let v = sweep.v2x.unwrap();
        assert_eq!(v.profile, "rsu-only");
        assert_eq!(v.rsu_sigma_m, [0.1, 0.3, 0.5, 1.0, 1.5, 2.0, 3.0]);
        assert_eq!(v.rsu_detection_p, [0.5, 0.7, 0.8, 0.9, 0.95, 0.99]);
        assert_eq!(v.rsu_latency_s, [0.05, 0.1, 0.2, 0.3, 0.5, 0.8]);
        let columns = v.columns(&sweep.configurations.unwrap()).unwrap();
        assert_eq!(columns.len(), 2 * (7 + 6 + 6) * 2);
        assert!(columns.iter().all(|c| {
            let chain = c.source.chain().unwrap();
            chain.rsu.enabled && chain.penetration == 0.0
        }));
    }

    /// The study over a sample of Table V with the sources of `base`.
    fn sampled(base: &ChainConfig, plan: &Plan) -> (Vec<Case>, Vec<ConfigRun>, RsuReport) {
        let cfg = Config::default();
        let few = sample(&cfg);
        let hs = harnesses(&cfg, base, plan).unwrap();
        let runs = run_harnesses(&hs, &few, &|_| {}).unwrap();
        assert_eq!(runs.len(), plan.runs().len());
        let r = report("test", plan, &runs);
        (few, runs, r)
    }

    #[test]
    fn at_penetration_0_the_rsu_avoids_crashes_no_cam_can() {
        // Nobody is equipped: CAMs give nothing, the RSU sees the opponent anyway.
        let plan = Plan {
            thresholds: vec![1.25],
            penetrations: vec![0.0],
            attribution: vec![0.0],
            aeb: false,
        };
        let (few, _, r) = sampled(&base("urban-rsu"), &plan);
        let a = &r.attribution[0];
        let c = &a.total;
        assert_eq!(c.total() as usize, few.len());
        assert_eq!(c.avoided_cam, c.avoided_none, "no CAM at penetration 0");
        assert_eq!((c.thanks_to_cam, c.thanks_to_either), (0, 0));
        assert!(c.thanks_to_cpm >= 5, "{}", r.attribution_table());
        assert!(c.avoided_cpm >= c.avoided_none + 5, "{}", r.table());
        assert_eq!(c.source_added_harm, 0, "{}", r.attribution_table());
    }

    /// The RSU off: CPM only is no V2X, CAM + CPM is CAM only (the RSU-less chain runs now,
    /// whatever the RSU's bodies do).
    #[test]
    fn with_the_rsu_off_cpm_only_is_no_v2x_and_the_classes_add_up() {
        let mut b = base("urban-rsu");
        b.rsu.enabled = false;
        let plan = Plan::default();
        let (few, runs, r) = sampled(&b, &plan);
        let n = few.len() as u32;
        assert_eq!(n, 102);
        assert_eq!(r.rows.len(), 21);
        assert!(r.rows.iter().all(|row| row.cases == n));
        let keys = plan.runs();
        let run_of = |s: Source, p: Option<f64>, t: f64| {
            keys.iter()
                .zip(&runs)
                .find(|((s0, p0, c), _)| *s0 == s && *p0 == p && c.ttc_threshold_s == Some(t))
                .map(|(_, r)| r)
                .unwrap()
        };
        for t in plan.thresholds.clone() {
            let none = run_of(Source::None, None, t);
            for p in [0.0, 0.5, 1.0] {
                let cpm = run_of(Source::Cpm, Some(p), t);
                for (a, b) in cpm.results.iter().zip(&none.results) {
                    assert_eq!(a.case, b.case);
                    assert_eq!(a.outcome.end, b.outcome.end, "{:?}", a.case);
                }
                let both = run_of(Source::CamCpm, Some(p), t);
                let cam = run_of(Source::Cam, Some(p), t);
                assert_eq!(both.results, cam.results);
            }
            // CAMs at penetration 0 are no V2X; at 1 they avoid more.
            let sys = system_config(SensorSet::Mid, System::TwoStage, Some(t));
            let avoided = |s, p| r.row(s, p, &sys).unwrap().avoided;
            assert_eq!(avoided(Source::Cam, Some(0.0)), avoided(Source::None, None));
            assert!(
                avoided(Source::Cam, Some(1.0)) > avoided(Source::None, None) + 10,
                "{}",
                r.table()
            );
        }
        assert_eq!(r.attribution.len(), 4);
        for a in &r.attribution {
            let c = &a.total;
            assert_eq!(c.total(), n);
            // Nothing comes from CPMs when there are none.
            assert_eq!(
                (
                    c.thanks_to_cpm,
                    c.thanks_to_either,
                    c.thanks_to_both_together
                ),
                (0, 0, 0)
            );
            assert!(c.thanks_to_cam > 0, "{}", r.attribution_table());
            let sys = system_config(SensorSet::Mid, System::TwoStage, a.ttc_threshold_s);
            let p = Some(a.penetration);
            let avoided = |s, p| r.row(s, p, &sys).unwrap().avoided;
            // The classes agree with the table's avoided counts.
            assert_eq!(c.avoided_cam_cpm, avoided(Source::CamCpm, p));
            assert_eq!(c.avoided_cam, avoided(Source::Cam, p));
            assert_eq!(c.avoided_cpm, avoided(Source::Cpm, p));
            assert_eq!(c.avoided_none, avoided(Source::None, None));
            assert_eq!(
                c.avoided_without_v2x
                    + c.thanks_to_cam
                    + c.thanks_to_cpm
                    + c.thanks_to_either
                    + c.thanks_to_both_together,
                c.avoided_cam_cpm
            );
            assert_eq!(
                c.avoided_without_v2x + c.crashed_only_with_v2x,
                c.avoided_none
            );
            // And refine the attribution of `reproduce --v2x` (both sources against none).
            let with = run_of(Source::CamCpm, p, a.ttc_threshold_s.unwrap());
            let without = run_of(Source::None, None, a.ttc_threshold_s.unwrap());
            let two = Attribution::new(
                "x",
                std::slice::from_ref(with),
                std::slice::from_ref(without),
            );
            assert_eq!(two.rows[0].total, c.with_and_without());
            assert_eq!(
                a.harmed.len() as u32,
                c.crashed_only_with_v2x + c.crashed_because_source_added
            );
        }
        // Half the opponents equipped avoid fewer than all of them.
        let full = &r.attribution[0];
        let half = &r.attribution[2];
        assert_eq!((full.penetration, half.penetration), (1.0, 0.5));
        assert!(half.total.avoided_cam < full.total.avoided_cam);
        let json = r.to_json();
        let back: RsuReport = serde_json::from_str(&json).unwrap();
        assert_eq!(back, r);
        assert!(json.contains("\"source\": \"cam+cpm\""), "{json}");
    }
}
