//! KPIs: per-case results (severities from [`crate::model::injury`]; an avoided crash
//! counts 0) and both aggregations: avoided crashes pooled over all cases, severities as the
//! mean of scenario means (as the paper does) and pooled.

use crate::engine::CaseResult;
use serde::{Deserialize, Serialize};

/// What aggregation needs of one case.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct CaseKpi {
    /// Scenario number.
    pub scenario: u32,
    /// Whether it crashed.
    pub crashed: bool,
    /// Ego occupants' severity probability (0…1).
    pub sev_ego: f64,
    /// Opponent's severity probability (0…1).
    pub sev_opp: f64,
}

impl From<&CaseResult> for CaseKpi {
    fn from(r: &CaseResult) -> CaseKpi {
        CaseKpi {
            scenario: r.case.scenario.id,
            crashed: r.outcome.crashed(),
            sev_ego: r.outcome.sev_ego,
            sev_opp: r.outcome.sev_opp,
        }
    }
}

/// KPIs of one scenario (means over its cases, in %).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ScenarioKpi {
    /// Scenario number.
    pub scenario: u32,
    /// Number of cases.
    pub cases: usize,
    /// Avoided crashes (%).
    pub avoided_pct: f64,
    /// Mean ego severity (%).
    pub sev_ego_pct: f64,
    /// Mean opponent severity (%).
    pub sev_opp_pct: f64,
}

/// KPIs of one configuration.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Aggregate {
    /// Number of cases.
    pub cases: usize,
    /// Avoided crashes over all cases pooled (%), as the paper does.
    pub avoided_pct: f64,
    /// Mean over scenarios of each scenario's mean ego severity (%), as the paper does.
    pub sev_ego_pct: f64,
    /// Mean over scenarios of each scenario's mean opponent severity (%), as the paper does.
    pub sev_opp_pct: f64,
    /// Ego severity pooled over all cases (%).
    pub sev_ego_pooled_pct: f64,
    /// Opponent severity pooled over all cases (%).
    pub sev_opp_pooled_pct: f64,
    /// Per scenario, in the order the scenarios first appear.
    pub per_scenario: Vec<ScenarioKpi>,
}

/// Mean of `f` over `cases`, in %.
fn mean_pct(cases: &[CaseKpi], f: impl Fn(&CaseKpi) -> f64) -> f64 {
    if cases.is_empty() {
        return 0.0;
    }
    100.0 * cases.iter().map(f).sum::<f64>() / cases.len() as f64
}

fn scenario_kpi(scenario: u32, cases: &[CaseKpi]) -> ScenarioKpi {
    ScenarioKpi {
        scenario,
        cases: cases.len(),
        avoided_pct: mean_pct(cases, |c| if c.crashed { 0.0 } else { 1.0 }),
        sev_ego_pct: mean_pct(cases, |c| c.sev_ego),
        sev_opp_pct: mean_pct(cases, |c| c.sev_opp),
    }
}

/// Both aggregations over the cases of one configuration, summed in the given order.
pub fn aggregate(cases: &[CaseKpi]) -> Aggregate {
    let mut order: Vec<u32> = Vec::new();
    for c in cases {
        if !order.contains(&c.scenario) {
            order.push(c.scenario);
        }
    }
    let per_scenario: Vec<ScenarioKpi> = order
        .iter()
        .map(|&s| {
            let mine: Vec<CaseKpi> = cases.iter().filter(|c| c.scenario == s).copied().collect();
            scenario_kpi(s, &mine)
        })
        .collect();
    let n = per_scenario.len().max(1) as f64;
    Aggregate {
        cases: cases.len(),
        avoided_pct: mean_pct(cases, |c| if c.crashed { 0.0 } else { 1.0 }),
        sev_ego_pct: per_scenario.iter().map(|s| s.sev_ego_pct).sum::<f64>() / n,
        sev_opp_pct: per_scenario.iter().map(|s| s.sev_opp_pct).sum::<f64>() / n,
        sev_ego_pooled_pct: mean_pct(cases, |c| c.sev_ego),
        sev_opp_pooled_pct: mean_pct(cases, |c| c.sev_opp),
        per_scenario,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_aggregation_weights_scenarios_equally_pooled_weights_cases() {
        // Scenario 1: 4 cases, one crash with (0.2, 0.4). Scenario 2: 1 case, crash (0.6, 0.8).
        let k = |scenario, crashed, sev_ego, sev_opp| CaseKpi {
            scenario,
            crashed,
            sev_ego,
            sev_opp,
        };
        let cases = [
            k(1, false, 0.0, 0.0),
            k(1, true, 0.2, 0.4),
            k(1, false, 0.0, 0.0),
            k(1, false, 0.0, 0.0),
            k(2, true, 0.6, 0.8),
        ];
        let a = aggregate(&cases);
        assert_eq!(a.cases, 5);
        assert!((a.avoided_pct - 60.0).abs() < 1e-12, "3 of 5 pooled");
        // Scenario means: ego 5 % and 60 % → 32.5 %; opp 10 % and 80 % → 45 %.
        assert!((a.sev_ego_pct - 32.5).abs() < 1e-12);
        assert!((a.sev_opp_pct - 45.0).abs() < 1e-12);
        // Pooled: ego 0.8 / 5 = 16 %; opp 1.2 / 5 = 24 %.
        assert!((a.sev_ego_pooled_pct - 16.0).abs() < 1e-12);
        assert!((a.sev_opp_pooled_pct - 24.0).abs() < 1e-12);
        assert_eq!(a.per_scenario[0].avoided_pct, 75.0);
        assert_eq!(a.per_scenario[1].cases, 1);
    }
}
