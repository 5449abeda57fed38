//! `sil attacks`: V2X attacks on the paper's crossings, each under every defence, and what
//! the defences cost the genuine opponents of Table V.
//!
//! **Encounters.** The ego drives through each of the 35 scenarios at the false-activation
//! families' speeds (`config/families.toml`: ego 20–60 km/h, the opponent at its kind's
//! speeds); the genuine opponent is an equipped car or bicycle that crosses
//! [`crate::model::limits::ATTACK_PET_S`] ahead (no conflict), and an attacker of each
//! [`AttackKind`] sends what `v2x::attack` says. Every activation is a false one: there is
//! nothing to brake for. The AEB must stay at 0 whatever V2X says (it takes sensor
//! objects only).
//!
//! **Defences.** `none` (bare CAMs: today's unit), `signatures` (ETSI TS 103 097: signer,
//! chain, signature, freshness, replay) and `signatures+checks` (and the misbehaviour
//! checks of the unit and each configuration's sensor cross-check).
//!
//! **Cost.** Table V's cases under the same V2X with each defence: the avoided share of
//! every 2-stage configuration, and the cases in which a genuine opponent was distrusted
//! (the checks' false distrust rate).

pub mod plot;

use crate::engine::{run_harnesses, ConfigRun, Harness, HarnessError};
use crate::link::v2x_feed::V2xSource;
use crate::model::config::{OpponentKind, SimConfig, System, SystemConfig};
use crate::model::limits::ATTACK_PET_S;
use crate::model::scenarios::{cases as table_v_cases, scenarios, Case, Encounter, Variation};
use crate::studies::families::FamiliesConfig;
use serde::{Deserialize, Serialize};
use sil_schema::{AttackKind, SensorSet};
use std::fmt::Write as _;
use std::sync::Arc;
use v2x::credentials::Defence;
use v2x::profile::ChainConfig;

/// One attack × defence × configuration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AttackRow {
    /// The attack.
    pub attack: AttackKind,
    /// Whether the attacker holds a valid authorization ticket.
    pub insider: bool,
    /// `none`, `signatures`, `signatures+checks`.
    pub defence: String,
    /// `min`, `mid`, `prem`.
    pub sensor_set: SensorSet,
    /// `two_stage` (the AEB alone has no V2X to attack).
    pub system: System,
    /// Stage 1's threshold (s).
    pub ttc_threshold_s: Option<f64>,
    /// Encounters run.
    pub encounters: u64,
    /// Encounters in which stage 1 fired.
    pub partial_activations: u64,
    /// Encounters in which the AEB fired.
    pub aeb_activations: u64,
    /// Stage 1's activations per 1,000 encounters.
    pub partial_per_1000: f64,
    /// Encounters in which the defences distrusted a station.
    pub distrusting_encounters: u64,
}

/// What a defence costs the genuine opponents of Table V, per 2-stage configuration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CostRow {
    /// `none`, `signatures`, `signatures+checks`.
    pub defence: String,
    /// `min`, `mid`, `prem`.
    pub sensor_set: SensorSet,
    /// Stage 1's threshold (s).
    pub ttc_threshold_s: Option<f64>,
    /// Table V's cases.
    pub cases: u64,
    /// Avoided (%).
    pub avoided_pct: f64,
    /// Avoided, in points, against the same configuration without defence.
    pub delta_pts: f64,
    /// Cases in which a station (the genuine opponent: there is no other) was distrusted.
    pub distrusting_cases: u64,
}

/// The report of `sil attacks`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AttackReport {
    /// The V2X profile of the 2-stage systems.
    pub v2x: String,
    /// Per attack, defence and configuration.
    pub rows: Vec<AttackRow>,
    /// Per defence and configuration: what it costs Table V.
    pub cost: Vec<CostRow>,
}

/// The 2-stage configurations of Table V (the attacked ones).
pub fn two_stage(cfg: &SimConfig) -> Vec<SystemConfig> {
    cfg.configurations
        .iter()
        .copied()
        .filter(|c| c.system == System::TwoStage)
        .collect()
}

/// The encounters of `kind`: every scenario at the families' speeds of its opponent kind.
pub fn cases(cfg: &SimConfig, speeds: &FamiliesConfig, kind: AttackKind) -> Vec<Case> {
    let mut out = Vec::new();
    for scenario in scenarios(cfg) {
        let lists = match scenario.opponent {
            OpponentKind::Car => &speeds.car,
            OpponentKind::Bicycle => &speeds.bicycle,
        };
        for &opp_kph in &lists.opp_kph {
            for &ego_kph in &lists.ego_kph {
                out.push(Case {
                    scenario,
                    variation: Variation {
                        ego_kph,
                        opp_kph,
                        impact_pct: 50.0,
                    },
                    encounter: Encounter::Attack {
                        kind,
                        pet_s: ATTACK_PET_S,
                    },
                });
            }
        }
    }
    out
}

/// The harnesses of every defence × configuration, defence by defence.
fn harnesses(
    cfg: &SimConfig,
    chain: &ChainConfig,
    defences: &[Defence],
) -> Result<Vec<(Defence, Harness)>, HarnessError> {
    let mut out = Vec::new();
    for &d in defences {
        let mut c = *chain;
        c.security.defence = d;
        let source = V2xSource::Chain(Arc::new(c));
        for sys in two_stage(cfg) {
            out.push((d, Harness::new(cfg, sys)?.with_v2x(source.clone())));
        }
    }
    Ok(out)
}

/// Runs every attack of `kinds` under every defence of `defences` over the 2-stage
/// configurations, and Table V's cases under each defence; `progress` counts case runs.
pub fn run(
    cfg: &SimConfig,
    speeds: &FamiliesConfig,
    (v2x, chain): (&str, &ChainConfig),
    kinds: &[AttackKind],
    defences: &[Defence],
    progress: &(dyn Fn(u64) + Sync),
) -> Result<AttackReport, HarnessError> {
    let hs = harnesses(cfg, chain, defences)?;
    let only: Vec<Harness> = hs.iter().map(|(_, h)| h.clone()).collect();
    let mut rows = Vec::new();
    for &kind in kinds {
        let runs = run_harnesses(&only, &cases(cfg, speeds, kind), progress)?;
        for ((d, h), run) in hs.iter().zip(&runs) {
            rows.push(attack_row(kind, *d, h.sys(), run));
        }
    }
    let runs = run_harnesses(&only, &table_v_cases(cfg), progress)?;
    let cost = cost_rows(&hs, &runs);
    Ok(AttackReport {
        v2x: v2x.to_owned(),
        rows,
        cost,
    })
}

/// How many case runs [`run`] makes.
pub fn case_runs(cfg: &SimConfig, speeds: &FamiliesConfig, kinds: usize, defences: usize) -> u64 {
    let per_kind = cases(cfg, speeds, AttackKind::Ghost).len();
    let runs = kinds * per_kind + table_v_cases(cfg).len();
    (runs * defences * two_stage(cfg).len()) as u64
}

fn attack_row(kind: AttackKind, d: Defence, sys: &SystemConfig, run: &ConfigRun) -> AttackRow {
    let n = run.results.len() as u64;
    let count = |f: &dyn Fn(&crate::engine::Outcome) -> bool| {
        run.results.iter().filter(|r| f(&r.outcome)).count() as u64
    };
    let partial = count(&|o| o.partial_trigger_s.is_some());
    AttackRow {
        attack: kind,
        insider: kind.insider(),
        defence: d.name().to_owned(),
        sensor_set: sys.sensor_set,
        system: sys.system,
        ttc_threshold_s: sys.ttc_threshold_s,
        encounters: n,
        partial_activations: partial,
        aeb_activations: count(&|o| o.emergency_trigger_s.is_some()),
        partial_per_1000: per_1000(partial, n),
        distrusting_encounters: count(&|o| o.distrusted > 0),
    }
}

fn cost_rows(hs: &[(Defence, Harness)], runs: &[ConfigRun]) -> Vec<CostRow> {
    let avoided = |run: &ConfigRun| {
        let n = run.results.len().max(1) as f64;
        100.0 * run.results.iter().filter(|r| !r.outcome.crashed()).count() as f64 / n
    };
    let mut out: Vec<CostRow> = Vec::new();
    for ((d, h), run) in hs.iter().zip(runs) {
        let sys = h.sys();
        let pct = avoided(run);
        let base = hs
            .iter()
            .zip(runs)
            .find(|((d0, h0), _)| *d0 == Defence::None && h0.sys() == sys)
            .map_or(pct, |(_, r)| avoided(r));
        out.push(CostRow {
            defence: d.name().to_owned(),
            sensor_set: sys.sensor_set,
            ttc_threshold_s: sys.ttc_threshold_s,
            cases: run.results.len() as u64,
            avoided_pct: pct,
            delta_pts: pct - base,
            distrusting_cases: run
                .results
                .iter()
                .filter(|r| r.outcome.distrusted > 0)
                .count() as u64,
        });
    }
    out
}

fn per_1000(k: u64, n: u64) -> f64 {
    if n == 0 {
        0.0
    } else {
        1000.0 * k as f64 / n as f64
    }
}

impl AttackReport {
    /// The JSON `sil attacks --json` writes.
    pub fn to_json(&self) -> String {
        // Plain data: serialising cannot fail.
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// The attack table: per attack and defence, stage 1 (and AEB) activations per 1,000
    /// encounters, worst configuration and medium set at 1.25 s.
    pub fn table(&self) -> String {
        let mut t = format!(
            "V2X attacks (V2X of the 2-stage systems: {}); stage 1 per 1,000 encounters \
             (worst configuration / mid 1.25 s), AEB activations, encounters with a station \
             distrusted\n",
            self.v2x
        );
        let _ = writeln!(
            t,
            "{:<18} {:<8} {:<18} {:>8} {:>9} {:>5} {:>10}",
            "attack", "insider", "defence", "worst", "mid 1.25", "AEB", "distrusted"
        );
        let mut keys: Vec<(AttackKind, &str)> = Vec::new();
        for r in &self.rows {
            if !keys.contains(&(r.attack, r.defence.as_str())) {
                keys.push((r.attack, r.defence.as_str()));
            }
        }
        for (kind, d) in keys {
            let of: Vec<&AttackRow> = self
                .rows
                .iter()
                .filter(|r| r.attack == kind && r.defence == d)
                .collect();
            let worst = of.iter().map(|r| r.partial_per_1000).fold(0.0, f64::max);
            let mid = of
                .iter()
                .find(|r| r.sensor_set == SensorSet::Mid && r.ttc_threshold_s == Some(1.25))
                .map_or(f64::NAN, |r| r.partial_per_1000);
            let aeb: u64 = of.iter().map(|r| r.aeb_activations).sum();
            let distrust = of
                .iter()
                .map(|r| r.distrusting_encounters)
                .max()
                .unwrap_or(0);
            let _ = writeln!(
                t,
                "{:<18} {:<8} {:<18} {:>8.1} {:>9.1} {:>5} {:>10}",
                kind.name(),
                if kind.insider() { "yes" } else { "no" },
                d,
                worst,
                mid,
                aeb,
                distrust
            );
        }
        t
    }

    /// What each defence costs Table V.
    pub fn cost_table(&self) -> String {
        let mut t = format!(
            "What the defences cost Table V (V2X {}): avoided %, points against no defence, \
             cases with a genuine station distrusted\n",
            self.v2x
        );
        let _ = writeln!(
            t,
            "{:<18} {:<6} {:>5} {:>9} {:>8} {:>11}",
            "defence", "set", "TTC", "avoided", "Δ pts", "distrusted"
        );
        for r in &self.cost {
            let _ = writeln!(
                t,
                "{:<18} {:<6} {:>5} {:>9.2} {:>8.2} {:>6} / {}",
                r.defence,
                r.sensor_set.name(),
                r.ttc_threshold_s.map_or("-".into(), |x| format!("{x}")),
                r.avoided_pct,
                r.delta_pts,
                r.distrusting_cases,
                r.cases
            );
        }
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{system_config, Config};
    use crate::link::v2x_feed::load_profile;
    use crate::model::config::SensorSet;

    fn etsi() -> ChainConfig {
        *load_profile("etsi").unwrap().chain().unwrap()
    }

    fn sample(kind: AttackKind) -> (Config, Vec<Case>) {
        let cfg = Config::families_default();
        let speeds = cfg.families.clone().unwrap();
        let all = cases(&cfg, &speeds, kind);
        assert_eq!(all.len(), 35 * 25, "every scenario at 5 × 5 speeds");
        (cfg, all.into_iter().step_by(29).collect())
    }

    /// Stage 1 and AEB activations of `kind` under each defence, mid set at 1.25 s.
    fn activations(kind: AttackKind) -> Vec<(Defence, u64, u64, u64)> {
        let (cfg, few) = sample(kind);
        let sys = system_config(SensorSet::Mid, System::TwoStage, Some(1.25));
        let hs: Vec<Harness> = Defence::ALL
            .iter()
            .map(|&d| {
                let mut c = etsi();
                c.security.defence = d;
                Harness::new(&cfg, sys)
                    .unwrap()
                    .with_v2x(V2xSource::Chain(Arc::new(c)))
            })
            .collect();
        let runs = run_harnesses(&hs, &few, &|_| {}).unwrap();
        assert_eq!(runs.len(), 3);
        Defence::ALL
            .iter()
            .zip(&runs)
            .map(|(&d, r)| {
                assert_eq!(r.results.len(), few.len());
                let n = |f: &dyn Fn(&crate::engine::Outcome) -> bool| {
                    r.results.iter().filter(|c| f(&c.outcome)).count() as u64
                };
                (
                    d,
                    n(&|o| o.partial_trigger_s.is_some()),
                    n(&|o| o.emergency_trigger_s.is_some()),
                    n(&|o| o.distrusted > 0),
                )
            })
            .collect()
    }

    #[test]
    fn an_unsigned_ghost_brakes_every_car_until_signatures_stop_it() {
        let got = activations(AttackKind::Unsigned);
        let n = sample(AttackKind::Unsigned).1.len() as u64;
        assert_eq!(n, 31);
        assert_eq!(got[0], (Defence::None, n, 0, 0), "{got:?}");
        assert_eq!(got[1], (Defence::Signatures, 0, 0, 0), "{got:?}");
        assert_eq!(got[2], (Defence::SignaturesAndChecks, 0, 0, 0), "{got:?}");
    }

    #[test]
    fn a_replay_of_an_old_genuine_cam_is_stopped_by_its_generation_time_only() {
        let got = activations(AttackKind::ReplayMoved);
        assert!(got[0].1 > 20, "without signatures it brakes: {got:?}");
        assert_eq!((got[1].1, got[2].1), (0, 0), "{got:?}");
        assert!(got.iter().all(|g| g.2 == 0), "never the AEB: {got:?}");
    }

    #[test]
    fn random_offsets_of_an_insider_pass_signatures_and_fail_the_checks() {
        let got = activations(AttackKind::RandomOffset);
        let n = sample(AttackKind::RandomOffset).1.len() as u64;
        // The insider signs with a valid ticket: signatures stop none of it (one case may
        // go either way: the unit's verification latency moves a message by a slot).
        assert!(got[1].1 + 1 >= got[0].1 && got[1].1 > 3, "{got:?}");
        // Its jumps fail the position–speed check in every encounter.
        assert_eq!(got[2].3, n, "{got:?}");
        assert!(got[2].1 <= 1, "{got:?}");
        assert!(got.iter().all(|g| g.2 == 0), "never the AEB: {got:?}");
    }

    #[test]
    fn genuine_messages_give_the_same_outcomes_with_every_signature_made_and_verified() {
        // The campaigns attest a genuine message instead of signing it and skip only its
        // ECDSA; with full_crypto every signature is computed and verified. A sample of Table
        // V under urban, and attack encounters of a wrong-key outsider and an insider, must
        // end the same, trigger times and all.
        let cfg = Config::default();
        let mut fast = *load_profile("urban").unwrap().chain().unwrap();
        fast.security.defence = Defence::SignaturesAndChecks;
        let mut full = fast;
        full.security.full_crypto = true;
        let mut few: Vec<Case> = table_v_cases(&cfg).into_iter().step_by(97).collect();
        for kind in [AttackKind::WrongKey, AttackKind::ConstantOffset] {
            few.extend(sample(kind).1.into_iter().step_by(4));
        }
        assert_eq!(few.len(), 44 + 2 * 8);
        let sys = [
            system_config(SensorSet::Mid, System::TwoStage, Some(1.25)),
            system_config(SensorSet::Min, System::TwoStage, Some(2.0)),
        ];
        let hs: Vec<Harness> = [fast, full]
            .iter()
            .flat_map(|c| {
                sys.iter().map(|s| {
                    Harness::new(&cfg, *s)
                        .unwrap()
                        .with_v2x(V2xSource::Chain(Arc::new(*c)))
                })
            })
            .collect();
        let runs = run_harnesses(&hs, &few, &|_| {}).unwrap();
        assert_eq!(runs.len(), 4);
        for (a, b) in runs[..2].iter().zip(&runs[2..]) {
            assert_eq!(a.results.len(), few.len());
            assert_eq!(a.results, b.results);
        }
        let triggered = runs[0]
            .results
            .iter()
            .filter(|r| r.outcome.partial_trigger_s.is_some())
            .count();
        assert!(triggered > 30, "the sample exercises stage 1: {triggered}");
    }
}
