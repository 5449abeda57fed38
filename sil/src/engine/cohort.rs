//! One case for several configurations at once. The world depends on a configuration only
//! through the brake requests its controller makes, so configurations whose requests have
//! been the same in every slot so far share one world: a *cohort*. It moves, checks contact
//! and senses once per slot for all its members; each member's controller reads its own
//! sources and is stepped (or skipped where it provably idles); when their requests differ,
//! the cohort splits and each part goes on with a copy of the world.
//!
//! Exact by construction: a member sees exactly the world, the reports and the brake a run
//! of its own would have (same operations on the same values, in the same order), so its
//! outcome is the same to the last bit. `tests/tests/reproduce.rs` checks every case against
//! the slot-by-slot run of each configuration alone.

use crate::engine::case::{advance_world, finish_outcome, link_failure, Outcome};
use crate::link::ecu::{Ctl, Ecu};
use crate::link::error::HarnessError;
use crate::link::harness::Harness;
use crate::link::inputs::{class_of, ego_state, sensor_message, v2x_message, OthersSeen};
use crate::link::timing::Histogram;
use crate::link::v2x_feed::{CaseChain, V2xList, V2xSource};
use crate::model::actuator::Actuator;
use crate::model::geometry::Aabb;
use crate::model::scenarios::Case;
use crate::model::sensors::Sensor;
use crate::model::World;
use controller::io::{Inputs, ObjectClass, SensorObject, V2xObject};
use controller::time::Instant;
use std::sync::Arc;
use v2x::profile::ChainConfig;

/// The configurations of one batch as the shared run needs them.
pub(crate) struct Shared<'h> {
    harnesses: &'h [Harness],
    /// The distinct onboard sensors, and each configuration's index into them.
    sensors: Vec<Sensor>,
    sensor_of: Vec<usize>,
    /// The distinct CAM chains, and each configuration's index into them (`None`: its V2X
    /// is ideal or off, or it has none).
    chains: Vec<Arc<ChainConfig>>,
    chain_of: Vec<Option<usize>>,
    /// Slots of history kept (the longer delay, plus the slot itself).
    ring: usize,
    /// A controller that never runs: whether a slot's ego state lets an idle controller with
    /// nothing delivered be skipped (`would_idle` does not read the parameters).
    probe: Ctl,
}

impl<'h> Shared<'h> {
    /// For `harnesses`, which must come from one world configuration and connect directly
    /// (`None` when there are none).
    pub(crate) fn new(harnesses: &'h [Harness]) -> Option<Shared<'h>> {
        let first = harnesses.first()?;
        let mut sensors: Vec<Sensor> = Vec::new();
        let mut sensor_of = Vec::with_capacity(harnesses.len());
        for h in harnesses {
            let i = sensors
                .iter()
                .position(|s| s == h.onboard())
                .unwrap_or_else(|| {
                    sensors.push(*h.onboard());
                    sensors.len() - 1
                });
            sensor_of.push(i);
        }
        let mut chains: Vec<Arc<ChainConfig>> = Vec::new();
        let chain_of = harnesses
            .iter()
            .map(|h| match h.v2x_source() {
                V2xSource::Chain(c) if h.uses_v2x() => {
                    Some(chains.iter().position(|d| **d == **c).unwrap_or_else(|| {
                        chains.push(c.clone());
                        chains.len() - 1
                    }))
                }
                _ => None,
            })
            .collect();
        Some(Shared {
            harnesses,
            sensors,
            sensor_of,
            chains,
            chain_of,
            ring: first.v2x_delay().max(first.sensor_delay()) + 1,
            probe: Ctl::new(first, first.scalar()),
        })
    }

    /// Runs `case` for every configuration; outcomes in the harnesses' order, each
    /// configuration's steps timed into its histogram (when given).
    pub(crate) fn run(
        &self,
        case: &Case,
        timers: &mut [Option<&mut Histogram>],
    ) -> Result<Vec<Outcome>, HarnessError> {
        let h0 = &self.harnesses[0];
        let cfg = h0.cfg();
        let members = self
            .harnesses
            .iter()
            .enumerate()
            .map(|(c, h)| Member::new(c, h))
            .collect();
        let world = World::place(case, cfg);
        let chains: Vec<CaseChain> = self
            .chains
            .iter()
            .map(|c| CaseChain::new(c, case, &world, cfg.world.slot_s))
            .collect();
        let first = Cohort {
            chain_out: vec![V2xList::new(); chains.len()],
            chains,
            world,
            act: Actuator::new(h0.dead_slots(), cfg.actuator.release_jerk_mps3),
            out: Outcome::start(h0.max_slots() as f64 * cfg.world.slot_s),
            sightings: Sightings::new(self.ring, self.sensors.len(), world.others.is_some()),
            members,
            next: 0,
        };
        let scene = Scene {
            case,
            obstructions: case.scenario.obstructions(&cfg.obstruction),
            class: class_of(case.scenario.opponent),
        };
        let mut outcomes: Vec<Option<Outcome>> = vec![None; self.harnesses.len()];
        let mut pending = vec![first];
        while let Some(mut cohort) = pending.pop() {
            cohort.run(self, &scene, timers, &mut pending)?;
            for m in &cohort.members {
                outcomes[m.c] = Some(m.outcome(&cohort, &scene, &self.harnesses[m.c]));
            }
        }
        Ok(outcomes.into_iter().flatten().collect())
    }
}

/// What does not change during a case.
struct Scene<'h> {
    case: &'h Case,
    obstructions: Vec<Aabb>,
    class: ObjectClass,
}

/// What every source saw over the delay line: V2X and each distinct onboard sensor.
#[derive(Clone, Debug)]
struct Sightings {
    v2x: Vec<Option<V2xObject<f32>>>,
    onboard: Vec<Option<SensorObject<f32>>>,
    sensors: usize,
    /// What they saw of the world's other road users, if it has some.
    others: Option<OthersSeen>,
}

impl Sightings {
    /// Room for at least `ring` slots: a power of two, so that a slot's place is a mask
    /// rather than a division.
    fn new(ring: usize, sensors: usize, others: bool) -> Sightings {
        let ring = ring.next_power_of_two();
        Sightings {
            v2x: vec![None; ring],
            onboard: vec![None; ring * sensors],
            sensors,
            others: others.then(|| OthersSeen::new(ring, sensors)),
        }
    }

    /// Slot `k`'s place in the ring.
    fn at(&self, k: usize) -> usize {
        k & (self.v2x.len() - 1)
    }

    fn v2x(&self, k: usize) -> Option<V2xObject<f32>> {
        self.v2x[self.at(k)]
    }

    fn onboard(&self, k: usize, s: usize) -> Option<SensorObject<f32>> {
        self.onboard[self.at(k) * self.sensors + s]
    }

    /// What each source delivers in slot `k` (what [`fill`] would put in the lists; the
    /// delays are the world's, the same for every configuration).
    fn delivered(&self, h: &Harness, k: usize) -> Delivered {
        let mut d = Delivered {
            v2x: k >= h.v2x_delay() && self.v2x(k - h.v2x_delay()).is_some(),
            onboard: [false; MAX_SENSORS],
        };
        if k >= h.sensor_delay() {
            let row = self.at(k - h.sensor_delay()) * self.sensors;
            for (s, seen) in d.onboard.iter_mut().enumerate().take(self.sensors) {
                *seen = self.onboard[row + s].is_some();
            }
        }
        if let Some(o) = &self.others {
            // Whether a member takes the ideal V2X is `Delivered::to`'s to say.
            d.v2x |= o.delivers(k, Some(h.v2x_delay()), usize::MAX, 0);
            for (s, seen) in d.onboard.iter_mut().enumerate().take(self.sensors) {
                *seen |= o.delivers(k, None, h.sensor_delay(), s);
            }
        }
        d
    }
}

/// One configuration in a cohort: its controller and its triggers so far.
struct Member {
    c: usize,
    ecu: Ecu,
    triggers: Outcome,
}

impl Member {
    fn new(c: usize, h: &Harness) -> Member {
        Member {
            c,
            // A shared run is a direct one: no bus, no fault, no seed.
            ecu: Ecu::new(h, 0),
            triggers: Outcome::start(0.0),
        }
    }

    /// Its outcome once its cohort has ended.
    fn outcome(&self, cohort: &Cohort, scene: &Scene<'_>, h: &Harness) -> Outcome {
        let mut out = cohort.out;
        out.partial_trigger_s = self.triggers.partial_trigger_s;
        out.emergency_trigger_s = self.triggers.emergency_trigger_s;
        out.partial_source = self.triggers.partial_source;
        out.braking_slots = self.triggers.braking_slots;
        finish_outcome(out, &cohort.world, scene.case, h)
    }
}

/// Configurations that share one world, from slot `next` on.
struct Cohort {
    world: World,
    act: Actuator,
    /// Contact, end and slot count, which the members share.
    out: Outcome,
    sightings: Sightings,
    /// Each distinct CAM chain of the shared run, and what its on-board unit delivers in the
    /// current slot.
    chains: Vec<CaseChain>,
    chain_out: Vec<V2xList>,
    members: Vec<Member>,
    next: usize,
}

impl Cohort {
    /// Runs to the case's end, or to a slot whose requests differ: then the members that
    /// asked for something else leave in new cohorts, pushed onto `pending`.
    fn run(
        &mut self,
        shared: &Shared<'_>,
        scene: &Scene<'_>,
        timers: &mut [Option<&mut Histogram>],
        pending: &mut Vec<Cohort>,
    ) -> Result<(), HarnessError> {
        let h0 = &shared.harnesses[0];
        let dt = h0.cfg().world.slot_s;
        let mut inputs = Inputs::<f32>::default();
        let mut requests: Vec<(f64, f64)> = Vec::with_capacity(self.members.len());
        let mut wanted = Wanted::of(&self.members, shared);
        for k in self.next..=h0.max_slots() {
            let t = k as f64 * dt;
            if k > 0 && advance_world(&mut self.world, &mut self.act, &mut self.out, t, dt) {
                return Ok(());
            }
            let stamp = Instant::from_micros(k as i64 * h0.slot_us());
            self.sense(shared, scene, &wanted, k, stamp);
            inputs.ego = ego_state(&self.world, self.act.decel());
            inputs.v2x.clear();
            inputs.sensor.clear();
            // The part of `Controller::would_idle` that is the same for every member: the
            // ego state and the (default) driver inputs, with no object.
            let ego_lets_idle = shared.probe.would_idle(&inputs);
            let delivered = self.sightings.delivered(h0, k);
            requests.clear();
            let mut all_same = true;
            for m in &mut self.members {
                let h = &shared.harnesses[m.c];
                let sensor = shared.sensor_of[m.c];
                // would_idle on this member's inputs, without building them: its stages idle,
                // nothing delivered from its sources, and the shared ego check.
                let chain = shared.chain_of[m.c].map(|i| &self.chain_out[i]);
                let idle = ego_lets_idle
                    && m.ecu.is_idle()
                    && chain.is_none_or(|l| l.is_empty())
                    && !delivered.to(h, sensor);
                let request = if idle {
                    m.ecu.idle_request()
                } else {
                    fill(&mut inputs, &self.sightings, h, sensor, k);
                    for o in chain.into_iter().flatten() {
                        let _ = inputs.v2x.push(*o);
                    }
                    let timer = timers.get_mut(m.c).and_then(|t| t.as_deref_mut());
                    let (outputs, request) = m
                        .ecu
                        .step(stamp, &inputs, timer, &mut |_| {})
                        .map_err(|e| link_failure(scene.case, t, e))?;
                    m.triggers.note_triggers(&outputs, t);
                    request
                };
                let r = (f64::from(request.target_decel), f64::from(request.jerk));
                all_same &= requests.first().is_none_or(|&first| same(first, r));
                requests.push(r);
            }
            self.out.steps += 1;
            if !all_same {
                self.split_off(&requests, k, pending);
                wanted = Wanted::of(&self.members, shared);
            }
            let (decel, jerk) = requests[0];
            self.act.request(decel, jerk);
        }
        Ok(())
    }

    /// What every source of the members sees of the opponent in slot `k`.
    fn sense(
        &mut self,
        shared: &Shared<'_>,
        scene: &Scene<'_>,
        wanted: &Wanted,
        k: usize,
        stamp: Instant,
    ) {
        let (w, obs, class) = (&self.world, &scene.obstructions[..], scene.class);
        let slot = self.sightings.at(k);
        let h0 = &shared.harnesses[0];
        for (i, chain) in self.chains.iter_mut().enumerate() {
            self.chain_out[i] = if wanted.chains[i] {
                chain.slot(stamp.micros(), w, obs)
            } else {
                V2xList::new()
            };
        }
        self.sightings.v2x[slot] = (wanted.ideal_v2x && h0.v2x().sees(&w.ego, &w.opp, obs))
            .then(|| v2x_message(w, stamp, class));
        let row = slot * self.sightings.sensors;
        for (s, sensor) in shared.sensors.iter().enumerate() {
            self.sightings.onboard[row + s] = (wanted.sensors[s]
                && sensor.sees(&w.ego, &w.opp, obs))
            .then(|| sensor_message(w, stamp, class));
        }
        if let (Some(seen), Some(others)) = (self.sightings.others.as_mut(), w.others.as_ref()) {
            let v2x = wanted.ideal_v2x.then(|| h0.v2x());
            seen.sense(k, stamp, w, others, v2x, &shared.sensors, &wanted.sensors);
        }
    }

    /// Moves the members whose request in slot `k` differs from the first member's into new
    /// cohorts (one per distinct request), which go on from slot `k + 1` with a copy of this
    /// world, each with its own request handed to its brake.
    fn split_off(&mut self, requests: &[(f64, f64)], k: usize, pending: &mut Vec<Cohort>) {
        let members = std::mem::take(&mut self.members);
        let mut groups: Vec<((f64, f64), Vec<Member>)> = Vec::new();
        for (m, &r) in members.into_iter().zip(requests) {
            match groups.iter_mut().find(|(g, _)| same(*g, r)) {
                Some((_, ms)) => ms.push(m),
                None => groups.push((r, vec![m])),
            }
        }
        let mut groups = groups.into_iter();
        if let Some((_, ms)) = groups.next() {
            self.members = ms;
        }
        for ((decel, jerk), ms) in groups {
            let mut act = self.act.clone();
            act.request(decel, jerk);
            pending.push(Cohort {
                world: self.world,
                act,
                out: self.out,
                sightings: self.sightings.clone(),
                chains: self.chains.clone(),
                chain_out: self.chain_out.clone(),
                members: ms,
                next: k + 1,
            });
        }
    }
}

/// Which sources a cohort's members read: worked out when its membership changes, not in
/// every slot (a sweep's cohort starts with hundreds of members and chains).
struct Wanted {
    ideal_v2x: bool,
    chains: Vec<bool>,
    sensors: Vec<bool>,
}

impl Wanted {
    fn of(members: &[Member], shared: &Shared<'_>) -> Wanted {
        let mut w = Wanted {
            ideal_v2x: false,
            chains: vec![false; shared.chains.len()],
            sensors: vec![false; shared.sensors.len()],
        };
        for m in members {
            w.ideal_v2x |= shared.harnesses[m.c].uses_ideal_v2x();
            if let Some(i) = shared.chain_of[m.c] {
                w.chains[i] = true;
            }
            w.sensors[shared.sensor_of[m.c]] = true;
        }
        w
    }
}

/// Two brake requests are the same to the last bit.
fn same(a: (f64, f64), b: (f64, f64)) -> bool {
    a.0.to_bits() == b.0.to_bits() && a.1.to_bits() == b.1.to_bits()
}

/// Which sources deliver an object in one slot: V2X, and each distinct onboard sensor (up to
/// [`MAX_SENSORS`]; beyond, a sensor counts as delivering, which only costs a step).
struct Delivered {
    v2x: bool,
    onboard: [bool; MAX_SENSORS],
}

/// Distinct onboard sensors whose deliveries are precomputed per slot (the paper has three).
const MAX_SENSORS: usize = 8;

impl Delivered {
    /// Whether a configuration with onboard sensor `sensor` is delivered an object.
    fn to(&self, h: &Harness, sensor: usize) -> bool {
        (h.uses_ideal_v2x() && self.v2x) || self.onboard.get(sensor).is_none_or(|&d| d)
    }
}

/// A member's inputs of slot `k`: the ego (already in `inputs`), and what its own sources saw
/// one delay ago, exactly as `Reports::fill` delivers them to a run of its own.
fn fill(inputs: &mut Inputs<f32>, seen: &Sightings, h: &Harness, sensor: usize, k: usize) {
    inputs.v2x.clear();
    inputs.sensor.clear();
    if h.uses_ideal_v2x() && k >= h.v2x_delay() {
        if let Some(m) = seen.v2x(k - h.v2x_delay()) {
            let _ = inputs.v2x.push(m);
        }
    }
    if k >= h.sensor_delay() {
        if let Some(m) = seen.onboard(k - h.sensor_delay(), sensor) {
            let _ = inputs.sensor.push(m);
        }
    }
    if let Some(o) = &seen.others {
        // An ideal V2X only: a chain's oncoming car comes with the chain's objects.
        let v2x_delay = if h.uses_ideal_v2x() {
            h.v2x_delay()
        } else {
            usize::MAX
        };
        o.deliver(inputs, k, v2x_delay, h.sensor_delay(), sensor);
    }
}
