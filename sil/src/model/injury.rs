//! Injury risk: the probability of a severe injury from logistic models of the impact speed,
//! per road user and, for a car opponent, per impact zone (the paper's models; their
//! coefficients live in the configuration's `[severity]` table).

use crate::model::config::{Logistic, OpponentKind, SeverityConfig};
use crate::model::{Contact, Zone};

/// `1 / (1 + exp(a·v + b))` at `v_kph`.
///
/// ```
/// use sil::config::Logistic;
/// let bike = Logistic { a: -0.066, b: 2.64 };
/// assert!((sil::model::injury::probability(&bike, 20.0) - 0.21082).abs() < 1e-4);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;

    fn contact(kph: f64, location: f64) -> Contact {
        Contact {
            time: 10.0,
            ego_speed: kph / 3.6,
            location,
            zone: crate::model::zone_of(location),
            ego_center: sil_schema::Point::default(),
            opp_center: sil_schema::Point::default(),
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
}
