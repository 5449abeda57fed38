//! Back to back: the fixed-point controller beside the `f32` one on every case.
//!
//! Each case runs twice. The `f32` run drives the world, and a shadow `Controller<Fixed>`
//! steps on exactly the inputs the `f32` controller read in every slot (through `step_f32`,
//! over CAN the adapter's decoded inputs), so the outputs of the two differ only by the
//! arithmetic: per cycle, the largest differences in TTC, x_stop and x_crash. Then the fixed
//! controller runs the case on its own ([`Scalar::Fixed`]), driving its own world, for its
//! outcome and KPIs. Every saturation of either fixed-point controller is counted
//! (`controller::scalar::saturation`, per thread: a case runs on one thread).

use crate::engine::batch::chunk_len;
use crate::engine::case::{NoObserver, Observer, Outcome, SlotView};
use crate::engine::run_case;
use crate::link::error::HarnessError;
use crate::link::harness::Harness;
use crate::link::harness::Transport;
use crate::model::config::{Scalar, SimConfig, SystemConfig};
use crate::model::scenarios::Case;
use controller::io::{CriticalObject, Outputs};
use controller::scalar::saturation::{self, Saturations};
use controller::scalar::Fixed;
use controller::time::Instant;
use controller::Controller;
use rayon::prelude::*;
use serde::Serialize;

/// Per-cycle differences of the fixed-point outputs from the `f32` outputs on the same inputs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct CycleDiffs {
    /// Cycles compared.
    pub cycles: u64,
    /// Largest |ΔTTC| of the critical object, when both found the same one (s).
    pub max_ttc_s: f64,
    /// Largest |Δx_stop| of either stage (m).
    pub max_x_stop_m: f64,
    /// Largest |Δx_crash| of the critical object, when both found the same one (m).
    pub max_x_crash_m: f64,
    /// Cycles in which one found a critical object and the other none or another.
    pub critical_differs: u64,
    /// … of which the one found has its TTC at the prediction horizon (within 1 ms): an
    /// overlap that begins at the end of the window is found on one side of the rounding.
    pub critical_differs_at_horizon: u64,
    /// Cycles in which a stage's trigger condition held in one and not in the other.
    pub triggered_differs: u64,
}

impl CycleDiffs {
    /// Notes one cycle: `reference` from `f32`, `fixed` converted to `f32`, with the
    /// prediction horizon `horizon_s`.
    pub fn note(&mut self, reference: &Outputs<f32>, fixed: &Outputs<f32>, horizon_s: f32) {
        let (r, q) = (&reference.diagnostics, &fixed.diagnostics);
        let d = |a: f32, b: f32| (f64::from(a) - f64::from(b)).abs();
        self.cycles += 1;
        self.max_x_stop_m = self
            .max_x_stop_m
            .max(d(r.partial.x_stop, q.partial.x_stop))
            .max(d(r.emergency.x_stop, q.emergency.x_stop));
        match (r.critical, q.critical) {
            (Some(a), Some(b)) if a.id == b.id => {
                self.max_ttc_s = self.max_ttc_s.max(d(a.ttc, b.ttc));
                self.max_x_crash_m = self.max_x_crash_m.max(d(a.x_crash, b.x_crash));
            }
            (None, None) => {}
            (a, b) => {
                self.critical_differs += 1;
                let at_horizon = |c: Option<CriticalObject<f32>>| {
                    c.is_none_or(|c| (c.ttc - horizon_s).abs() <= 1.0e-3)
                };
                if a.is_some() != b.is_some() && at_horizon(a) && at_horizon(b) {
                    self.critical_differs_at_horizon += 1;
                }
            }
        }
        if r.partial.triggered != q.partial.triggered
            || r.emergency.triggered != q.emergency.triggered
        {
            self.triggered_differs += 1;
        }
    }

    /// Both cases' differences together.
    pub fn merge(&mut self, o: &CycleDiffs) {
        self.cycles += o.cycles;
        self.max_ttc_s = self.max_ttc_s.max(o.max_ttc_s);
        self.max_x_stop_m = self.max_x_stop_m.max(o.max_x_stop_m);
        self.max_x_crash_m = self.max_x_crash_m.max(o.max_x_crash_m);
        self.critical_differs += o.critical_differs;
        self.critical_differs_at_horizon += o.critical_differs_at_horizon;
        self.triggered_differs += o.triggered_differs;
    }
}

/// The shadow: a fixed-point controller stepped on what the `f32` one read.
struct Shadow {
    ctl: Controller<Fixed>,
    slot_us: i64,
    horizon_s: f32,
    diffs: CycleDiffs,
}

impl Observer for Shadow {
    fn slot(&mut self, view: &SlotView<'_>) {
        let now = Instant::from_micros(view.k as i64 * self.slot_us);
        let fixed = self.ctl.step_f32(now, view.inputs).to_f32();
        self.diffs.note(view.outputs, &fixed, self.horizon_s);
    }
}

/// One case back to back.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct B2bCase {
    /// The case.
    pub case: Case,
    /// Its outcome with the `f32` controller.
    pub f32: Outcome,
    /// Its outcome with the fixed-point controller driving its own world.
    pub fixed: Outcome,
    /// The shadow's per-cycle differences on the `f32` run's inputs.
    pub cycles: CycleDiffs,
    /// Saturations of the shadow and of the fixed-point run.
    pub saturations: Saturations,
}

impl B2bCase {
    /// Whether crash or no crash differs.
    pub fn outcome_differs(&self) -> bool {
        self.f32.crashed() != self.fixed.crashed()
    }

    /// Whether either stage's first trigger differs (in time, or fired in one run only).
    pub fn trigger_differs(&self) -> bool {
        self.f32.partial_trigger_s != self.fixed.partial_trigger_s
            || self.f32.emergency_trigger_s != self.fixed.emergency_trigger_s
    }

    /// The largest difference of a first trigger that both runs had, in slots of `slot_s`.
    pub fn trigger_shift_slots(&self, slot_s: f64) -> Option<u64> {
        let shift = |a: Option<f64>, b: Option<f64>| match (a, b) {
            (Some(a), Some(b)) => Some(((a - b).abs() / slot_s).round() as u64),
            _ => None,
        };
        let p = shift(self.f32.partial_trigger_s, self.fixed.partial_trigger_s);
        let e = shift(self.f32.emergency_trigger_s, self.fixed.emergency_trigger_s);
        p.max(e)
    }

    /// Whether a stage fired in one run and not in the other.
    pub fn fired_in_one_only(&self) -> bool {
        self.f32.partial_trigger_s.is_some() != self.fixed.partial_trigger_s.is_some()
            || self.f32.emergency_trigger_s.is_some() != self.fixed.emergency_trigger_s.is_some()
    }
}

/// All cases of one configuration back to back.
#[derive(Clone, Debug)]
pub struct B2bRun {
    /// The configuration.
    pub sys: SystemConfig,
    /// Per case, in input order.
    pub cases: Vec<B2bCase>,
}

/// One case back to back on `f32` and fixed-point harnesses of the same configuration.
pub fn run_case_b2b(
    reference: &Harness,
    fixed: &Harness,
    case: &Case,
) -> Result<B2bCase, HarnessError> {
    saturation::take();
    let mut shadow = Shadow {
        ctl: Controller::new(*reference.params_fixed()),
        slot_us: reference.slot_us(),
        horizon_s: reference.params().params().horizon,
        diffs: CycleDiffs::default(),
    };
    let f32_outcome = run_case(reference, case, None, &mut shadow)?;
    let fixed_outcome = run_case(fixed, case, None, &mut NoObserver)?;
    Ok(B2bCase {
        case: *case,
        f32: f32_outcome,
        fixed: fixed_outcome,
        cycles: shadow.diffs,
        saturations: saturation::take(),
    })
}

/// Every case of every configuration back to back, in parallel; results in input order.
/// `progress` is called once per finished chunk with the number of cases in it.
pub fn run_all_b2b(
    cfg: &SimConfig,
    systems: &[SystemConfig],
    cases: &[Case],
    transport: Transport,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<Vec<B2bRun>, HarnessError> {
    let mut untimed = cfg.clone();
    untimed.timing.enabled = false;
    let pairs: Vec<(Harness, Harness)> = systems
        .iter()
        .map(|s| {
            let h = Harness::new(&untimed, *s)?.over(transport);
            Ok((
                h.clone().with_scalar(Scalar::F32),
                h.with_scalar(Scalar::Fixed),
            ))
        })
        .collect::<Result<_, HarnessError>>()?;
    let units: Vec<(usize, &[Case])> = (0..pairs.len())
        .flat_map(|i| cases.chunks(chunk_len(cases.len())).map(move |c| (i, c)))
        .collect();
    let done: Vec<(usize, Vec<B2bCase>)> = units
        .par_iter()
        .map(|&(i, chunk)| {
            let (r, q) = &pairs[i];
            let out = chunk
                .iter()
                .map(|c| run_case_b2b(r, q, c))
                .collect::<Result<Vec<_>, _>>()?;
            progress(chunk.len() as u64);
            Ok((i, out))
        })
        .collect::<Result<_, HarnessError>>()?;
    let mut runs: Vec<B2bRun> = systems
        .iter()
        .map(|s| B2bRun {
            sys: *s,
            cases: Vec::with_capacity(cases.len()),
        })
        .collect();
    for (i, out) in done {
        runs[i].cases.extend(out);
    }
    Ok(runs)
}

/// Clears the saturation counters of every thread of the pool and of this one.
pub fn reset_saturations() {
    rayon::broadcast(|_| saturation::take());
    saturation::take();
}

/// The saturations counted on every thread of the pool and on this one since the last
/// [`reset_saturations`], and the counters cleared.
pub fn take_saturations() -> Saturations {
    rayon::broadcast(|_| saturation::take())
        .into_iter()
        .fold(saturation::take(), |a, b| a + b)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;
    use crate::config::{system_config, SensorSet, System};
    use crate::model::scenarios::{paper_case, Variation};

    fn case(cfg: &Config, scenario: u32, ego: f64, opp: f64, impact: f64) -> Case {
        let v = Variation {
            ego_kph: ego,
            opp_kph: opp,
            impact_pct: impact,
        };
        paper_case(cfg, scenario, v).unwrap()
    }

    #[test]
    fn a_case_back_to_back_has_the_same_outcome_and_sub_millimetre_differences() {
        let cfg = Config::default();
        let sys = system_config(SensorSet::Mid, System::TwoStage, Some(1.5));
        let h = Harness::new(&cfg, sys).unwrap();
        let c = case(&cfg, 2, 50.0, 30.0, 50.0);
        let b = run_case_b2b(&h, &h.clone().with_scalar(Scalar::Fixed), &c).unwrap();
        // The f32 run is the ordinary one (see case.rs: stage 1 at 8.5 s).
        assert_eq!(b.f32.partial_trigger_s, Some(8.5));
        assert_eq!(b.fixed.partial_trigger_s, Some(8.5));
        assert!(!b.outcome_differs() && !b.trigger_differs());
        assert_eq!(b.trigger_shift_slots(0.01), Some(0));
        assert_eq!(u64::from(b.f32.steps), b.cycles.cycles);
        assert!(
            b.cycles.max_x_stop_m > 0.0,
            "f32 and Q32.32 round differently"
        );
        assert!(b.cycles.max_x_stop_m < 1e-3, "{:?}", b.cycles);
        assert!(b.cycles.max_ttc_s < 1e-4, "{:?}", b.cycles);
        assert!(b.cycles.max_x_crash_m < 1e-3, "{:?}", b.cycles);
        assert_eq!(b.cycles.critical_differs, 0);
        assert_eq!(b.saturations, Saturations::ZERO);
    }

    #[test]
    fn the_fixed_point_controller_over_can_agrees_with_it_direct() {
        let cfg = Config::default();
        let sys = system_config(SensorSet::Min, System::TwoStage, Some(1.25));
        let fixed = Harness::new(&cfg, sys).unwrap().with_scalar(Scalar::Fixed);
        let c = case(&cfg, 2, 50.0, 30.0, 50.0);
        let direct = run_case(&fixed, &c, None, &mut NoObserver).unwrap();
        let can = run_case(
            &fixed.clone().over(Transport::Can),
            &c,
            None,
            &mut NoObserver,
        )
        .unwrap();
        let bus = can.bus.expect("over CAN");
        assert!(bus.clean(), "{bus:?}");
        assert_eq!(can.crashed(), direct.crashed());
        assert_eq!(can.partial_trigger_s, direct.partial_trigger_s);
        assert!(direct.partial_trigger_s.is_some());
        // And it is the f32 controller's result over CAN.
        let f32_can = run_case(
            &fixed.clone().with_scalar(Scalar::F32).over(Transport::Can),
            &c,
            None,
            &mut NoObserver,
        )
        .unwrap();
        assert_eq!(f32_can.partial_trigger_s, can.partial_trigger_s);
        assert_eq!(f32_can.emergency_trigger_s, can.emergency_trigger_s);
    }

    #[test]
    fn cycle_differences_take_the_largest_and_count_mismatches() {
        let mut a = Outputs {
            request: controller::io::BrakeRequest::none(),
            diagnostics: controller::io::Diagnostics::default(),
        };
        a.diagnostics.partial.x_stop = 10.0;
        let mut b = a;
        b.diagnostics.partial.x_stop = 10.5;
        let mut d = CycleDiffs::default();
        d.note(&a, &b, 5.0);
        b.diagnostics.emergency.triggered = true;
        d.note(&a, &a, 5.0);
        d.note(&a, &b, 5.0);
        assert_eq!(d.cycles, 3);
        assert_eq!(d.max_x_stop_m, 0.5);
        assert_eq!(d.triggered_differs, 1);
        // A critical object in one only: at the horizon, or not.
        let mut c = a;
        c.diagnostics.critical = Some(CriticalObject {
            id: 3,
            sources: controller::io::Sources {
                v2x: true,
                sensor: false,
            },
            class: controller::io::ObjectClass::Car,
            ttc: 5.0,
            x_crash: 50.0,
        });
        d.note(&a, &c, 5.0);
        d.note(&c, &a, 6.0);
        let mut e2 = c;
        if let Some(k) = e2.diagnostics.critical.as_mut() {
            k.ttc = 4.75;
            k.x_crash = 47.0;
        }
        d.note(&c, &e2, 5.0);
        assert_eq!((d.critical_differs, d.critical_differs_at_horizon), (2, 1));
        assert_eq!((d.max_ttc_s, d.max_x_crash_m), (0.25, 3.0));
        assert_eq!(d.cycles, 6);
        let mut e = CycleDiffs {
            max_ttc_s: 0.25,
            critical_differs: 2,
            ..CycleDiffs::default()
        };
        e.merge(&d);
        assert_eq!((e.cycles, e.max_ttc_s, e.max_x_stop_m), (6, 0.25, 0.5));
        assert_eq!((e.critical_differs, e.triggered_differs), (4, 1));
        assert_eq!(e.critical_differs_at_horizon, 1);
    }

    #[test]
    fn saturations_are_summed_over_the_threads_of_the_pool() {
        // A pool of its own: no other test's cases run on its threads.
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        let total = pool.install(|| {
            reset_saturations();
            (0..100).into_par_iter().for_each(|_| {
                let _ = Fixed::MAX + Fixed::MAX;
            });
            let _ = Fixed::MIN - Fixed::MAX;
            take_saturations()
        });
        assert_eq!((total.add, total.sub, total.total()), (100, 1, 101));
        assert_eq!(pool.install(take_saturations).total(), 0, "taken");
    }
}
