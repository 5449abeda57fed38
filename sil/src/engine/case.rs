//! What a case ends with ([`Outcome`]), what an observer is shown of it ([`SlotView`],
//! [`Observer`]), and the steps of a slot that do not depend on how many configurations share
//! it (the world's motion and contact, the severities at the end). The slot loop itself is
//! `engine::cohort`'s; [`crate::engine::run_case`] runs one case of one configuration there.

use crate::link::ecu::FaultOutcome;
use crate::link::error::HarnessError;
use crate::link::harness::Harness;
use crate::model::actuator::{Actuator, Command};
use crate::model::injury;
use crate::model::scenarios::Case;
use crate::model::World;
use brake_can_bridge::{CanFrame, LinkError};
use controller::io::{BrakeLevel, Inputs, Outputs, Sources};
use controller::time::Instant;
use serde::Serialize;

/// What one case ended with: how it ended, as a recording holds it ([`sil_schema::Outcome`],
/// read through this type's `Deref`), and what the studies count besides.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Outcome {
    /// Contact, severities, trigger times, end, slots, bus counters.
    #[serde(flatten)]
    pub end: sil_schema::Outcome,
    /// Steps whose request was a brake (either stage): the time braked, in slots.
    pub braking_slots: u32,
    /// The sources of the critical object in the step stage 1 first fired (V2X, sensors or
    /// both): what a false activation is blamed on.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub partial_source: Option<Sources>,
    /// What an injected fault did (over a faulty link only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub faults: Option<FaultOutcome>,
    /// Stations the defences distrusted (the on-board unit's misbehaviour checks and this
    /// configuration's sensor cross-check; with the checks only).
    #[serde(skip_serializing_if = "is_zero")]
    pub distrusted: u32,
}

fn is_zero(n: &u32) -> bool {
    *n == 0
}

impl std::ops::Deref for Outcome {
    type Target = sil_schema::Outcome;
    fn deref(&self) -> &sil_schema::Outcome {
        &self.end
    }
}

impl std::ops::DerefMut for Outcome {
    fn deref_mut(&mut self) -> &mut sil_schema::Outcome {
        &mut self.end
    }
}

impl Outcome {
    /// Whether it crashed.
    pub fn crashed(&self) -> bool {
        self.contact.is_some()
    }

    /// Nothing happened yet; the end is the time cap until contact or settling.
    pub(super) fn start(end_s: f64) -> Outcome {
        Outcome {
            end: sil_schema::Outcome {
                contact: None,
                sev_ego: 0.0,
                sev_opp: 0.0,
                partial_trigger_s: None,
                emergency_trigger_s: None,
                end_s,
                steps: 0,
                capped: true,
                end_speed: 0.0,
                bus: None,
            },
            braking_slots: 0,
            partial_source: None,
            faults: None,
            distrusted: 0,
        }
    }

    /// The case ended at `t` (contact or settled), before the cap.
    fn end_at(&mut self, t: f64) {
        self.end_s = t;
        self.capped = false;
    }

    /// Notes the first trigger of each stage.
    pub(super) fn note_triggers(&mut self, outputs: &Outputs<f32>, t: f64) {
        let d = &outputs.diagnostics;
        if d.partial.triggered && self.partial_trigger_s.is_none() {
            self.partial_trigger_s = Some(t);
            self.partial_source = d.critical.map(|c| c.sources);
        }
        if outputs.request.level != BrakeLevel::None {
            self.braking_slots += 1;
        }
        if d.emergency.triggered && self.emergency_trigger_s.is_none() {
            self.emergency_trigger_s = Some(t);
        }
    }
}

/// What an observer sees of one slot (after the controller step).
pub struct SlotView<'a> {
    /// Slot number.
    pub k: usize,
    /// Its time (s).
    pub time: f64,
    /// Slot length (s).
    pub slot_s: f64,
    /// Both vehicles.
    pub world: &'a World,
    /// V2X saw the opponent in this slot.
    pub seen_v2x: bool,
    /// The onboard set saw it in this slot.
    pub seen_sensor: bool,
    /// What the controller received.
    pub inputs: &'a Inputs<f32>,
    /// What it answered.
    pub outputs: &'a Outputs<f32>,
    /// Current brake deceleration (m/s²).
    pub decel: f64,
    /// The actuator command in force.
    pub in_force: Command,
}

/// Watches a case slot by slot (the timeline of `sil run`); the batch run uses
/// [`NoObserver`].
pub trait Observer {
    /// One slot.
    fn slot(&mut self, view: &SlotView<'_>);

    /// Whether it must see every slot (the default). An observer that does not lets the case
    /// skip slots in which the controller idles (`Controller::would_idle`): they are then not
    /// shown to it.
    fn every_slot(&self) -> bool {
        true
    }

    /// One frame on the bus (over CAN only), in transmission order: the world's frames of
    /// slot `now`, then the controller's `BrakeRequest` and `ControllerStatus`.
    fn frame(&mut self, _now: Instant, _frame: &CanFrame) {}

    /// One CAM event of the V2X chain (chain profiles only), as it happens.
    fn cam(&mut self, _event: &v2x::radio::Event) {}

    /// One CPM event of the roadside unit (profiles with one only), as it happens.
    fn cpm(&mut self, _event: &v2x::radio::Event) {}

    /// Whether it wants the CAM events (they are kept only then).
    fn wants_cams(&self) -> bool {
        false
    }

    /// Whether it watches at all: [`NoObserver`] does not, so a run copies nothing for it.
    fn watches(&self) -> bool {
        true
    }
}

/// Watches nothing.
pub struct NoObserver;

impl Observer for NoObserver {
    fn slot(&mut self, _: &SlotView<'_>) {}

    fn every_slot(&self) -> bool {
        false
    }

    fn watches(&self) -> bool {
        false
    }
}

/// Moves `world` over the slot that ends at `t` under the brake `act`; whether the case
/// ended there (contact, refined within the slot, or settled), noted in `out`.
pub(super) fn advance_world(
    world: &mut World,
    act: &mut Actuator,
    out: &mut Outcome,
    t: f64,
    dt: f64,
) -> bool {
    let motion = act.advance(world.ego.speed, dt);
    let start = *world;
    world.advance(&motion, dt);
    if world.in_contact() {
        out.contact = Some(World::refine_contact(&start, &motion, t - dt, dt));
        out.end_at(t);
        return true;
    }
    if world.settled() {
        out.end_at(t);
        return true;
    }
    false
}

/// `out` completed from the final `world`: end speed and severities.
pub(super) fn finish_outcome(mut out: Outcome, world: &World, case: &Case, h: &Harness) -> Outcome {
    out.end_speed = world.ego.speed;
    let (e, o) = injury::severities(
        out.contact.as_ref(),
        case.scenario.opponent,
        &h.cfg().severity,
    );
    out.sev_ego = e;
    out.sev_opp = o;
    out
}

pub(super) fn link_failure(case: &Case, t: f64, e: LinkError) -> HarnessError {
    let v = &case.variation;
    HarnessError::Bus {
        scenario: case.scenario.id,
        ego_kph: v.ego_kph,
        opp_kph: v.opp_kph,
        impact_pct: v.impact_pct,
        time_s: t,
        source: e,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{system_config, Config, SensorSet, System, SystemConfig};
    use crate::engine::run_case;
    use crate::link::harness::controller_params;
    use crate::link::harness::Transport;
    use crate::model::scenarios::{cases, paper_case, Variation};

    fn one(scenario: u32, ego: f64, opp: f64, impact: f64, sys: SystemConfig) -> Outcome {
        let cfg = Config::default();
        let v = Variation {
            ego_kph: ego,
            opp_kph: opp,
            impact_pct: impact,
        };
        let case = paper_case(&cfg, scenario, v).unwrap();
        run_case(
            &Harness::new(&cfg, sys).unwrap(),
            &case,
            None,
            &mut NoObserver,
        )
        .unwrap()
    }

    #[test]
    fn without_braking_every_case_crashes_as_placed_through_the_whole_loop() {
        let cfg = Config::default();
        let sys = system_config(SensorSet::Prem, System::TwoStage, Some(2.0));
        let mut never = controller_params(&sys);
        never.partial.enabled = false;
        never.emergency.enabled = false;
        let h = Harness::with_params(&cfg, sys, never).unwrap();
        for case in cases(&cfg) {
            let o = run_case(&h, &case, None, &mut NoObserver).unwrap();
            let c = o.contact.unwrap_or_else(|| panic!("no crash: {case:?}"));
            let v = &case.variation;
            assert!((c.time - 10.0).abs() < 1e-9, "{case:?}: {c:?}");
            assert!(
                (c.ego_speed - v.ego_kph / 3.6).abs() < 1e-12,
                "{case:?}: {c:?}"
            );
            assert!(
                (c.location - v.impact_pct / 100.0).abs() < 0.01,
                "{case:?}: {c:?}"
            );
            assert_eq!(o.partial_trigger_s, None);
        }
    }

    #[test]
    fn a_late_sight_aeb_mitigates_and_v2x_avoids() {
        // Scenario 2, ego 50 km/h, opponent 30 km/h, 50 %: the medium set sees the opponent
        // at 9.02 s, the report arrives 0.2 s later and the AEB fires at once: too late.
        let aeb = one(
            2,
            50.0,
            30.0,
            50.0,
            system_config(SensorSet::Mid, System::Aeb, None),
        );
        assert_eq!(aeb.emergency_trigger_s, Some(9.22));
        assert_eq!(aeb.partial_trigger_s, None);
        let c = aeb.contact.expect("crash");
        assert!(c.ego_speed * 3.6 > 20.0 && c.ego_speed * 3.6 < 50.0);
        // With V2X the partial brake fires at TTC = 1.5 s exactly (unbraked contact at 10 s).
        let two = one(
            2,
            50.0,
            30.0,
            50.0,
            system_config(SensorSet::Mid, System::TwoStage, Some(1.5)),
        );
        assert_eq!(two.partial_trigger_s, Some(8.5));
        assert!(two.contact.is_none());
        assert!(!two.capped);
    }

    /// Frames as the observer is given them, per slot time.
    #[derive(Default)]
    struct Frames(Vec<(Instant, u32)>);

    impl Observer for Frames {
        fn slot(&mut self, _: &SlotView<'_>) {}
        fn frame(&mut self, now: Instant, f: &CanFrame) {
            self.0.push((now, f.raw_id()));
        }
    }

    #[test]
    fn over_can_each_slot_sends_the_world_then_request_and_status_at_the_slot_time() {
        let cfg = Config::default();
        let sys = system_config(SensorSet::Mid, System::TwoStage, Some(1.5));
        let case = cases(&cfg)
            .into_iter()
            .find(|c| c.scenario.id == 2)
            .unwrap();
        let h = Harness::new(&cfg, sys).unwrap().over(Transport::Can);
        let mut seen = Frames::default();
        let out = run_case(&h, &case, None, &mut seen).unwrap();
        let bus = out.bus.expect("over CAN");
        assert!(bus.clean(), "{bus:?}");
        assert_eq!(bus.frames, seen.0.len() as u64);
        let mut slots = 0;
        for slot in seen.0.chunk_by(|a, b| a.0 == b.0) {
            let ids: Vec<u32> = slot.iter().map(|f| f.1).collect();
            assert_eq!(ids[..3], [0x110, 0x111, 0x120], "{ids:x?}");
            assert_eq!(ids[ids.len() - 2..], [0x100, 0x400], "{ids:x?}");
            let count = |id| ids.iter().filter(|&&i| i == id).count();
            let (v2x, sensor) = (count(0x301), count(0x201));
            assert_eq!(
                [count(0x302), count(0x303), count(0x304)],
                [v2x; 3],
                "A, B, C and D per V2X object: {ids:x?}"
            );
            assert_eq!(
                [count(0x202), count(0x203)],
                [sensor; 2],
                "A, B and C per sensor object: {ids:x?}"
            );
            assert_eq!(ids.len(), 7 + 4 * v2x + 3 * sensor, "{ids:x?}");
            assert_eq!(slot[0].0.micros(), slots * 10_000);
            slots += 1;
        }
        assert_eq!(slots, i64::from(out.steps));
        assert!(
            seen.0.iter().any(|f| f.1 == 0x301),
            "V2X objects on the bus"
        );
        let direct = run_case(
            &Harness::new(&cfg, sys).unwrap(),
            &case,
            None,
            &mut NoObserver,
        );
        assert_eq!(direct.unwrap().bus, None);
    }
}
