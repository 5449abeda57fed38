//! KPIs and crash severity: per-case severities from logistic models of the impact speed
//! (an avoided crash counts 0), and both aggregations: avoided crashes pooled over all cases,
//! severities as the mean of scenario means (as the paper does) and pooled.

use crate::config::{Logistic, OpponentKind, SeverityConfig};
use crate::world::{Contact, Zone};
use serde::Serialize;

/// `1 / (1 + exp(a·v + b))` at `v_kph`.
///
/// ```
/// use sil::config::Logistic;
/// let bike = Logistic { a: -0.066, b: 2.64 };
/// assert!((sil::report::kpi::probability(&bike, 20.0) - 0.21082).abs() < 1e-4);
/// ```
pub fn probability(m: &Logistic, v_kph: f64) -> f64 {
    1.0 / (1.0 + (m.a * v_kph + m.b).exp())
}

/// Severity probabilities (ego occupants, opponent) of one case; an avoided crash counts 0.
pub fn severities(
    contact: Option<&Contact>,
    opponent: OpponentKind,
    models: &SeverityConfig,
) -> (f64, f64) {
    let Some(c) = contact else {
        return (0.0, 0.0);
    };
    let v = c.ego_speed * 3.6;
    match opponent {
        OpponentKind::Bicycle => (0.0, probability(&models.bicycle, v)),
        OpponentKind::Car => {
            let opp_model = match c.zone {
                Zone::B => &models.car_zone_b,
                Zone::A | Zone::C => &models.car_zone_ac,
            };
            (
                probability(&models.ego_front_car, v),
                probability(opp_model, v),
            )
        }
    }
}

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

/// KPIs of one scenario (means over its cases, in %).
#[derive(Clone, Debug, PartialEq, Serialize)]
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
    use crate::config::Config;

    fn contact(kph: f64, location: f64) -> Contact {
        Contact {
            time: 10.0,
            ego_speed: kph / 3.6,
            location,
            zone: Zone::of(location),
            ego_center: crate::world::geometry::Point2::origin(),
            opp_center: crate::world::geometry::Point2::origin(),
        }
    }

    #[test]
    fn the_models_meet_the_papers_anchors() {
        let m = Config::default().severity;
        let p = |l: &Logistic, v| probability(l, v);
        // Hand values: 1 / (1 + exp(a v + b)).
        assert!(
            (p(&m.bicycle, 60.0) - 1.0 / (1.0 + (-0.066_f64 * 60.0 + 2.64).exp())).abs() < 1e-15
        );
        assert!((p(&m.bicycle, 20.0) - 0.21082).abs() < 1e-4);
        assert!((p(&m.bicycle, 60.0) - 0.78918).abs() < 1e-4);
        assert!((p(&m.car_zone_b, 60.0) - 0.29943).abs() < 1e-4);
        assert!((p(&m.car_zone_ac, 60.0) - 0.15059).abs() < 1e-4);
        assert!((p(&m.ego_front_car, 20.0) - 0.04743).abs() < 1e-4);
    }

    #[test]
    fn severities_pick_the_model_by_opponent_and_zone() {
        let m = Config::default().severity;
        let (e, o) = severities(Some(&contact(60.0, 0.5)), OpponentKind::Car, &m);
        assert!((e - probability(&m.ego_front_car, 60.0)).abs() < 1e-12);
        assert!((o - probability(&m.car_zone_b, 60.0)).abs() < 1e-12);
        let (_, o) = severities(Some(&contact(60.0, 0.9)), OpponentKind::Car, &m);
        assert!((o - probability(&m.car_zone_ac, 60.0)).abs() < 1e-12);
        let (e, o) = severities(Some(&contact(20.0, 0.5)), OpponentKind::Bicycle, &m);
        assert_eq!(e, 0.0, "no ego severity against bicycles");
        assert!((o - 0.21082).abs() < 1e-4);
        assert_eq!(severities(None, OpponentKind::Car, &m), (0.0, 0.0));
    }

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
