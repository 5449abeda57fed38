//! One case for several configurations at once. The world depends on a configuration only
//! through the brake requests its controller makes, so configurations whose requests have
//! been the same in every slot so far share one world: a *cohort*. It moves, checks contact
//! and senses once per slot for all its members; each member's controller reads its own
//! sources and is stepped (or skipped where it provably idles); when their requests differ,
//! the cohort splits and each part goes on with a copy of the world.
//!
//! This is the one slot loop of the SIL: `sil run` ([`crate::engine::run_case`]) is a cohort
//! of one configuration, watched by an observer; `reproduce` and `sweep` run cohorts of many.
//! Exact by construction: a member sees exactly the world, the reports and the brake a run
//! of its own would have (same operations on the same values, in the same order), so its
//! outcome is the same to the last bit. `tests/tests/reproduce.rs` checks every case against
//! the slot-by-slot run of each configuration alone, and a sample of them against `sil run`'s
//! path.
//!
//! Members that read the same inputs in a slot also share their controllers' perception
//! (`controller::perception`): the inputs are filled once, the scene understood and every
//! object predicted once, and each controller decides on that by itself, exactly as its own
//! step would. Inputs are the same when the members connect directly, run no sensor
//! cross-check, have controllers of one perception key and scalar, and read the same
//! delivering sources: the same onboard sensor (or none delivers an object to either), the
//! same V2X (the ideal one, the same CAM chain, or none delivers).

use crate::engine::case::{
    advance_world, finish_outcome, link_failure, NoObserver, Observer, Outcome, SlotView,
};
use crate::link::crosscheck::{known_occluders, EgoCrossCheck};
use crate::link::ecu::{Ctl, Ecu};
use crate::link::error::HarnessError;
use crate::link::harness::Transport;
use crate::link::harness::{fault_seed, Harness};
use crate::link::inputs::{
    class_of, ego_state, fill, sensor_message, v2x_message, Delivered, Sightings,
};
use crate::link::timing::Histogram;
use crate::link::tracker::{tracker_seed, Tracks};
use crate::link::v2x_feed::{CaseChain, V2xList, V2xSource};
use crate::model::actuator::Actuator;
use crate::model::geometry::Aabb;
use crate::model::scenarios::Case;
use crate::model::scenarios::ScenarioGeometry;
use crate::model::sensors::Sensor;
use crate::model::World;
use controller::io::{CheckedInputs, Inputs, ObjectClass, Outputs};
use controller::scalar::Fixed;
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
    /// Each configuration's perception class, of which there are `classes`: configurations
    /// of one class that read the same delivering sources in a slot share one perception
    /// (`None`: it perceives alone; over CAN, with its sensor cross-check, or stop-aware).
    class_of: Vec<Option<usize>>,
    classes: usize,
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
        harnesses
            .first()
            .map(|first| Shared::with_first(first, harnesses))
    }

    /// For the one configuration `h` (which may connect over CAN, or with faults).
    pub(crate) fn one(h: &'h Harness) -> Shared<'h> {
        Shared::with_first(h, std::slice::from_ref(h))
    }

    fn with_first(first: &'h Harness, harnesses: &'h [Harness]) -> Shared<'h> {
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
        let mut keys = Vec::new();
        let class_of = harnesses
            .iter()
            .map(|h| {
                let direct = h.transport() == Transport::Direct && h.fault().is_none();
                if !direct || runs_crosscheck(h) {
                    return None;
                }
                let key = Ctl::new(h, h.scalar()).sharing_key()?;
                Some(keys.iter().position(|k| *k == key).unwrap_or_else(|| {
                    keys.push(key);
                    keys.len() - 1
                }))
            })
            .collect();
        Shared {
            harnesses,
            sensors,
            sensor_of,
            chains,
            chain_of,
            class_of,
            classes: keys.len(),
            ring: first.v2x_delay().max(first.sensor_delay()) + 1,
            probe: Ctl::new(first, first.scalar()),
        }
    }

    /// Runs `case` for every configuration; outcomes in the harnesses' order, each
    /// configuration's steps timed into its histogram (when given). Slots in which a
    /// controller provably idles are skipped.
    pub(crate) fn run(
        &self,
        case: &Case,
        timers: &mut [Option<&mut Histogram>],
    ) -> Result<Vec<Outcome>, HarnessError> {
        self.run_watched(case, timers, &mut NoObserver, true)
    }

    /// The cohort of every configuration at the start of `case`, whose obstructions are
    /// `obstructions` (CAM events logged when `log_cams`).
    fn first_cohort(&self, case: &Case, obstructions: &[Aabb], log_cams: bool) -> Cohort {
        let h0 = &self.harnesses[0];
        let cfg = h0.cfg();
        let members = self
            .harnesses
            .iter()
            .enumerate()
            .map(|(c, h)| Member::new(c, h, fault_seed(h, case)))
            .collect();
        let world = World::place(case, cfg);
        let chains: Vec<CaseChain> = self
            .chains
            .iter()
            .map(|c| {
                let mut chain =
                    CaseChain::new(c, case, &world, obstructions, cfg.world.slot_s, log_cams);
                if let Some(injection) = h0.injection() {
                    chain = chain.injecting(injection.clone());
                }
                if log_cams {
                    chain.logging()
                } else {
                    chain
                }
            })
            .collect();
        Cohort {
            chain_out: vec![V2xList::new(); chains.len()],
            chains,
            world,
            act: Actuator::new(h0.dead_slots(), cfg.actuator.release_jerk_mps3),
            out: Outcome::start(h0.max_slots() as f64 * cfg.world.slot_s),
            sightings: Sightings::new(self.ring, self.tracks_of(case), world.others.is_some()),
            members,
            next: 0,
        }
    }

    /// A new tracker for each distinct onboard sensor in `case`.
    fn tracks_of(&self, case: &Case) -> Vec<Tracks> {
        let seed = tracker_seed(&self.harnesses[0].cfg().tracker, case);
        self.sensors
            .iter()
            .map(|s| Tracks::new(seed, &s.spec))
            .collect()
    }

    /// [`Shared::run`], the first configuration watched by `observer` (its slots, frames and
    /// CAM events); slots are skipped only when `fast_forward` says so.
    pub(crate) fn run_watched<O: Observer>(
        &self,
        case: &Case,
        timers: &mut [Option<&mut Histogram>],
        observer: &mut O,
        fast_forward: bool,
    ) -> Result<Vec<Outcome>, HarnessError> {
        let h0 = &self.harnesses[0];
        let cfg = h0.cfg();
        let obstructions = case.scenario.obstructions(&cfg.obstruction);
        let first = self.first_cohort(case, &obstructions, observer.wants_cams());
        let scene = Scene {
            case,
            obstructions,
            // Only a configuration with the sensor cross-check reads them.
            occluders: if first.members.iter().any(|m| m.crosscheck.is_some()) {
                known_occluders(case, cfg, &first.world)
            } else {
                Vec::new()
            },
            class: class_of(case.scenario.opponent),
        };
        let mut outcomes: Vec<Option<Outcome>> = vec![None; self.harnesses.len()];
        let mut pending = vec![first];
        while let Some(mut cohort) = pending.pop() {
            let watch = Watch {
                observer: &mut *observer,
                fast_forward,
            };
            cohort.run(self, &scene, timers, &mut pending, watch)?;
            for m in &cohort.members {
                let chain = self.chain_of[m.c];
                outcomes[m.c] = Some(m.outcome(&cohort, &scene, &self.harnesses[m.c], chain));
            }
        }
        Ok(outcomes.into_iter().flatten().collect())
    }
}

/// Runs one case to its end, timing the controller steps into `timer` (when given; one in
/// its `sample_every`). Unless the configuration or the observer asks for every slot, slots
/// in which the controller provably idles are not stepped (the outcome is the same).
/// Fails only over CAN, when a slot's values do not fit the database.
pub fn run_case<O: Observer>(
    h: &Harness,
    case: &Case,
    timer: Option<&mut Histogram>,
    observer: &mut O,
) -> Result<Outcome, HarnessError> {
    let fast_forward = !h.cfg().stepping.every_slot && !observer.every_slot();
    let alone = Shared::one(h);
    let mut timers = [timer];
    let outcomes = alone.run_watched(case, &mut timers, observer, fast_forward)?;
    Ok(outcomes
        .into_iter()
        .next()
        .expect("a run of one configuration has one outcome"))
}

/// What does not change during a case.
struct Scene<'h> {
    case: &'h Case,
    obstructions: Vec<Aabb>,
    /// What the ego's map knows blocks its sensors (for the sensor cross-check).
    occluders: Vec<Aabb>,
    class: ObjectClass,
}

/// What the watched configuration answered in a slot, and what it was told (as its
/// controller decoded it, over CAN).
type Watched = (Outputs<f32>, Inputs<f32>);

/// Who watches the first configuration, and whether idle slots may be skipped.
struct Watch<'o, O> {
    observer: &'o mut O,
    fast_forward: bool,
}

/// One configuration in a cohort: its controller and its triggers so far.
struct Member {
    c: usize,
    ecu: Ecu,
    triggers: Outcome,
    /// Its sensor cross-check, when its V2X runs the misbehaviour checks.
    crosscheck: Option<EgoCrossCheck>,
}

impl Member {
    fn new(c: usize, h: &Harness, fault_seed: u64) -> Member {
        Member {
            c,
            ecu: Ecu::new(h, fault_seed),
            triggers: Outcome::start(0.0),
            crosscheck: runs_crosscheck(h).then(EgoCrossCheck::new),
        }
    }

    /// Its outcome once its cohort has ended.
    fn outcome(
        &self,
        cohort: &Cohort,
        scene: &Scene<'_>,
        h: &Harness,
        chain: Option<usize>,
    ) -> Outcome {
        let mut out = cohort.out;
        let by_unit = chain
            .and_then(|i| cohort.chains.get(i))
            .map_or(0, CaseChain::distrusted);
        out.distrusted = by_unit + self.crosscheck.as_ref().map_or(0, EgoCrossCheck::flagged);
        out.partial_trigger_s = self.triggers.partial_trigger_s;
        out.emergency_trigger_s = self.triggers.emergency_trigger_s;
        out.partial_source = self.triggers.partial_source;
        out.braking_slots = self.triggers.braking_slots;
        out.bus = self.ecu.bus();
        out.faults = self.ecu.fault_outcome();
        finish_outcome(out, &cohort.world, scene.case, h)
    }
}

/// Whether configuration `h` runs the sensor cross-check (its V2X runs the misbehaviour
/// checks).
fn runs_crosscheck(h: &Harness) -> bool {
    h.uses_v2x()
        && h.v2x_source()
            .chain()
            .is_some_and(|c| c.security.defence.checks())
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
    fn run<O: Observer>(
        &mut self,
        shared: &Shared<'_>,
        scene: &Scene<'_>,
        timers: &mut [Option<&mut Histogram>],
        pending: &mut Vec<Cohort>,
        mut watch: Watch<'_, O>,
    ) -> Result<(), HarnessError> {
        let h0 = &shared.harnesses[0];
        let dt = h0.cfg().world.slot_s;
        let mut inputs = Inputs::<f32>::default();
        let mut requests: Vec<(f64, f64)> = Vec::with_capacity(self.members.len());
        let mut plan = Plan::new(shared, &self.members);
        let mut wanted = Wanted::of(&self.members, shared);
        for k in self.next..=h0.max_slots() {
            let t = k as f64 * dt;
            if k > 0 && advance_world(&mut self.world, &mut self.act, &mut self.out, t, dt) {
                return Ok(());
            }
            let stamp = Instant::from_micros(k as i64 * h0.slot_us());
            self.sense(shared, scene, &wanted, k, stamp);
            if watch.observer.wants_cams() {
                self.show_cams(watch.observer);
            }
            let watched = self.slot(
                shared,
                scene,
                (&mut inputs, &mut requests, &mut plan),
                (k, t, stamp),
                timers,
                &mut watch,
            )?;
            self.out.steps += 1;
            if requests.iter().any(|&r| !same(requests[0], r)) {
                self.split_off(&requests, k, pending);
                wanted = Wanted::of(&self.members, shared);
                plan = Plan::new(shared, &self.members);
            }
            let (decel, jerk) = requests[0];
            self.act.request(decel, jerk);
            if let Some((outputs, read)) = watched {
                self.show_slot(shared, k, t, dt, &outputs, &read, watch.observer);
            }
        }
        Ok(())
    }

    /// The slot step: every member's controller reads its own sources of slot `k` and is
    /// stepped (or, where it provably idles, skipped); members that read the same inputs
    /// share one perception of them. Their requests go into `requests`, in member order.
    /// Returns what the watched member (the first configuration) was told and answered, when
    /// it was stepped and someone watches.
    fn slot<O: Observer>(
        &mut self,
        shared: &Shared<'_>,
        scene: &Scene<'_>,
        (inputs, requests, plan): (&mut Inputs<f32>, &mut Vec<(f64, f64)>, &mut Plan),
        (k, t, stamp): (usize, f64, Instant),
        timers: &mut [Option<&mut Histogram>],
        watch: &mut Watch<'_, O>,
    ) -> Result<Option<Watched>, HarnessError> {
        let h0 = &shared.harnesses[0];
        inputs.ego = ego_state(&self.world, self.act.decel());
        inputs.v2x.clear();
        inputs.sensor.clear();
        // The part of `Controller::would_idle` that is the same for every member: the ego
        // state and the (default) driver inputs, with no object.
        let ego_lets_idle = watch.fast_forward && shared.probe.would_idle(inputs);
        let delivered = self.sightings.delivered(h0, k);
        let quiet = ego_lets_idle
            && !delivered.anything(shared.sensors.len())
            && self.chain_out.iter().all(|l| l.is_empty());
        if quiet && !plan.busy {
            // Nothing delivered and every member idle: every one would idle.
            requests.clear();
            requests.extend_from_slice(&plan.idle);
            return Ok(None);
        }
        plan.make(self, &delivered, ego_lets_idle, quiet);
        let observer = &mut *watch.observer;
        let mut watched = None;
        requests.clear();
        requests.resize(self.members.len(), (0.0, 0.0));
        for i in 0..self.members.len() {
            let request = match plan.how[i] {
                How::Follows => continue,
                How::Idles => {
                    requests[i] = plan.idle[i];
                    continue;
                }
                How::Alone => {
                    let m = &mut self.members[i];
                    let h = &shared.harnesses[m.c];
                    let sensor = shared.sensor_of[m.c];
                    let chain = shared.chain_of[m.c].map(|i| &self.chain_out[i]);
                    fill(inputs, &self.sightings, h, sensor, k);
                    for o in chain.into_iter().flatten() {
                        let _ = inputs.v2x.push(*o);
                    }
                    if let Some(x) = m.crosscheck.as_mut() {
                        let view = (
                            &shared.sensors[sensor],
                            &self.world.ego,
                            &scene.occluders[..],
                        );
                        let failed = x.filter(&mut inputs.v2x, &inputs.sensor, view, stamp);
                        if m.c == 0 && observer.wants_cams() {
                            for id in failed {
                                observer.cam(&sensor_mismatch(stamp, id));
                            }
                        }
                    }
                    let timer = timers.get_mut(m.c).and_then(|t| t.as_deref_mut());
                    let watching = m.c == 0 && observer.watches();
                    let (outputs, request) = m
                        .ecu
                        .step(stamp, inputs, timer, &mut |f| {
                            if watching {
                                observer.frame(stamp, f);
                            }
                        })
                        .map_err(|e| link_failure(scene.case, t, e))?;
                    m.triggers.note_triggers(&outputs, t);
                    if watching {
                        watched = Some((outputs, m.ecu.read(inputs).clone()));
                    }
                    request
                }
                How::Leads => {
                    // The group's inputs are the leader's: every member's are the same.
                    let m = &self.members[i];
                    let h = &shared.harnesses[m.c];
                    fill(inputs, &self.sightings, h, shared.sensor_of[m.c], k);
                    let chain = shared.chain_of[m.c].map(|i| &self.chain_out[i]);
                    for o in chain.into_iter().flatten() {
                        let _ = inputs.v2x.push(*o);
                    }
                    // Each member's timer samples its own steps, whole: a member whose step is
                    // timed in this slot steps by itself; the others share one perception
                    // (none is made when every one is timed).
                    let mut all_due = true;
                    let mut j = i;
                    while j != END {
                        let timer = timers.get_mut(self.members[j].c);
                        plan.due[j] = timer
                            .and_then(|t| t.as_deref_mut())
                            .is_some_and(|h| h.due());
                        all_due &= plan.due[j];
                        j = plan.next[j];
                    }
                    let mut converted: Option<CheckedInputs<Fixed>> = None;
                    let perceived =
                        (!all_due).then(|| m.ecu.perceive(stamp, inputs, &mut converted));
                    let mut j = i;
                    while j != END {
                        let m = &mut self.members[j];
                        let timed = match timers.get_mut(m.c) {
                            Some(Some(h)) if plan.due[j] => Some(&mut **h),
                            _ => None,
                        };
                        let (outputs, request) = m
                            .ecu
                            .step_shared(stamp, inputs, perceived.as_ref(), timed, &mut |_| {})
                            .map_err(|e| link_failure(scene.case, t, e))?;
                        m.triggers.note_triggers(&outputs, t);
                        if m.c == 0 && observer.watches() {
                            watched = Some((outputs, inputs.clone()));
                        }
                        requests[j] = (f64::from(request.target_decel), f64::from(request.jerk));
                        j = plan.next[j];
                    }
                    continue;
                }
            };
            requests[i] = (f64::from(request.target_decel), f64::from(request.jerk));
        }
        plan.busy = self.members.iter().any(|m| !m.ecu.is_idle());
        Ok(watched)
    }

    /// Shows the observer the CAM events of the slot just sensed (kept only when it wants
    /// them).
    fn show_cams<O: Observer>(&mut self, observer: &mut O) {
        for chain in &mut self.chains {
            for e in chain.take_events() {
                observer.cam(&e);
            }
            for e in chain.take_cpm_events() {
                observer.cpm(&e);
            }
        }
    }

    /// Shows the observer slot `k` of the watched member, once its request is in force.
    #[allow(clippy::too_many_arguments)] // The parts of one view, each from its own place.
    fn show_slot<O: Observer>(
        &self,
        shared: &Shared<'_>,
        k: usize,
        t: f64,
        dt: f64,
        outputs: &Outputs<f32>,
        read: &Inputs<f32>,
        observer: &mut O,
    ) {
        let slot = self.sightings.at(k);
        let seen_v2x = match shared.chain_of[0] {
            Some(i) => !self.chain_out[i].is_empty(),
            None => self.sightings.v2x[slot].is_some(),
        };
        let seen_sensor =
            self.sightings.onboard[slot * self.sightings.sensors + shared.sensor_of[0]].is_some();
        observer.slot(&SlotView {
            k,
            time: t,
            slot_s: dt,
            world: &self.world,
            seen_v2x,
            seen_sensor,
            inputs: read,
            outputs,
            decel: self.act.decel(),
            in_force: self.act.in_force(),
        });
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
        let (tracker, dt) = (&h0.cfg().tracker, h0.cfg().world.slot_s);
        let truth = w.opp_accel();
        let sightings = &mut self.sightings;
        for (s, sensor) in shared.sensors.iter().enumerate() {
            sightings.onboard[row + s] = (wanted.sensors[s] && sensor.sees(&w.ego, &w.opp, obs))
                .then(|| {
                    let m = sensor_message(w, stamp, class);
                    sightings.tracks[s].report(tracker, k, dt, truth, m)
                });
        }
        if let (Some(seen), Some(others)) = (sightings.others.as_mut(), w.others.as_ref()) {
            let v2x = wanted.ideal_v2x.then(|| h0.v2x());
            seen.sense(
                (k, stamp, dt),
                w,
                others,
                v2x,
                &shared.sensors,
                &wanted.sensors,
                (&mut sightings.tracks, tracker),
            );
        }
        for t in &mut sightings.tracks {
            t.end_slot();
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

/// The end of a group's list of members ([`Plan::next`]).
const END: usize = usize::MAX;

/// How a member is stepped in a slot.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum How {
    /// It provably idles: not stepped, the idle request.
    Idles,
    /// Stepped on inputs of its own.
    Alone,
    /// The first of a group that reads the same inputs: fills them, perceives them, and
    /// steps every member of its group on that perception.
    Leads,
    /// A later member of a group, stepped by its leader.
    Follows,
}

/// How each member of a cohort is stepped in one slot, worked out before any is: which
/// idle, which step alone, and the groups of those that read the same inputs. Made when the
/// cohort's membership changes and reused, so that a slot allocates nothing.
struct Plan {
    /// Per member, what the plan reads of it that does not change.
    members: Vec<Profile>,
    /// Per member, its request in a slot in which it idles (`Ecu::idle_request`, which reads
    /// only the parameters).
    idle: Vec<(f64, f64)>,
    /// Whether some member's stages may not both be idle (as after the last slot stepped;
    /// `true` before the first).
    busy: bool,
    /// Per member.
    how: Vec<How>,
    /// Per member: the next member of its group ([`END`] for the last).
    next: Vec<usize>,
    /// Per member: whether its step is timed in this slot (set by its group's leader).
    due: Vec<bool>,
    /// Per group key ([`Plan::key`]): its first and last member in this slot.
    groups: Vec<(usize, usize)>,
    /// The keys in use in this slot.
    used: Vec<usize>,
    /// V2X keys (none, the ideal one, each chain) and sensor keys (none, each sensor).
    v2x_keys: usize,
    sensor_keys: usize,
}

/// What the plan reads of a member that does not change in a case.
#[derive(Clone, Copy, Debug)]
struct Profile {
    sensor: usize,
    chain: Option<usize>,
    ideal_v2x: bool,
    /// Its perception class, when it connects directly ([`Shared::class_of`]).
    class: Option<usize>,
}

impl Plan {
    fn new(shared: &Shared<'_>, members: &[Member]) -> Plan {
        let v2x_keys = shared.chains.len() + 2;
        let sensor_keys = shared.sensors.len() + 1;
        let n = members.len();
        let idle = members
            .iter()
            .map(|m| {
                let idle = m.ecu.idle_request();
                (f64::from(idle.target_decel), f64::from(idle.jerk))
            })
            .collect();
        let members = members
            .iter()
            .map(|m| Profile {
                sensor: shared.sensor_of[m.c],
                chain: shared.chain_of[m.c],
                ideal_v2x: shared.harnesses[m.c].uses_ideal_v2x(),
                class: shared.class_of[m.c].filter(|_| m.ecu.is_direct()),
            })
            .collect();
        Plan {
            members,
            idle,
            busy: true,
            how: vec![How::Alone; n],
            next: vec![END; n],
            due: vec![false; n],
            groups: vec![(END, END); shared.classes * v2x_keys * sensor_keys],
            used: Vec::new(),
            v2x_keys,
            sensor_keys,
        }
    }

    /// The group key of a member of perception class `class`: its class, what it reads over
    /// V2X (0: nothing delivered; 1: the ideal V2X's; 2 + i: chain `i`'s) and from its
    /// onboard sensor (0: nothing delivered; 1 + s: sensor `s`'s). Members of one key read
    /// the same inputs: the ego state is the world's, the driver's and the timeouts the
    /// defaults of a direct link, and each list is its source's in this slot (empty when it
    /// delivers nothing, whichever source it is).
    fn key(&self, class: usize, v2x: usize, sensor: usize) -> usize {
        (class * self.v2x_keys + v2x) * self.sensor_keys + sensor
    }

    /// Plans a slot of `cohort`, whose sources deliver `delivered`; the ego state lets idle
    /// members be skipped when `ego_lets_idle`, and `quiet` says that it does and nothing is
    /// delivered to anyone (then only a member whose stages are not idle steps).
    fn make(&mut self, cohort: &Cohort, delivered: &Delivered, ego_lets_idle: bool, quiet: bool) {
        let chain_delivers = |c: Option<usize>| {
            c.and_then(|c| cohort.chain_out.get(c))
                .is_some_and(|l| !l.is_empty())
        };
        for (i, (m, f)) in cohort.members.iter().zip(&self.members).enumerate() {
            self.how[i] = How::Alone;
            let chain = f.chain.is_some() && chain_delivers(f.chain);
            // would_idle on this member's inputs, without building them: its stages idle,
            // nothing delivered from its sources, and the shared ego check.
            let idles = if quiet {
                m.ecu.is_idle()
            } else {
                ego_lets_idle
                    && m.ecu.is_idle()
                    && !chain
                    && !(f.ideal_v2x && delivered.ideal_v2x())
                    && !delivered.sensor(f.sensor)
            };
            if idles {
                self.how[i] = How::Idles;
                continue;
            }
            let Some(class) = f.class else {
                continue;
            };
            let v2x = match f.chain {
                Some(c) if chain => 2 + c,
                None if f.ideal_v2x && delivered.ideal_v2x() => 1,
                _ => 0,
            };
            let seen = if delivered.sensor(f.sensor) {
                1 + f.sensor
            } else {
                0
            };
            let key = self.key(class, v2x, seen);
            let Some(group) = self.groups.get_mut(key) else {
                continue;
            };
            self.next[i] = END;
            if group.0 == END {
                *group = (i, i);
                self.used.push(key);
                self.how[i] = How::Leads;
            } else {
                self.next[group.1] = i;
                group.1 = i;
                self.how[i] = How::Follows;
            }
        }
        for key in self.used.drain(..) {
            if let Some(group) = self.groups.get_mut(key) {
                // A group of one steps alone, as it would without groups.
                if group.0 == group.1 {
                    self.how[group.0] = How::Alone;
                }
                *group = (END, END);
            }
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

/// The timeline's event of a station the watched configuration's sensor cross-check
/// distrusted.
fn sensor_mismatch(at: Instant, id: u16) -> v2x::radio::Event {
    v2x::radio::Event {
        t_us: at.micros(),
        station_id: u32::from(id),
        kind: v2x::radio::EventKind::Refused,
        age_us: None,
        bytes: Vec::new(),
        why: Some(v2x::misbehaviour::Check::SensorMismatch.name()),
        secured: None,
        fields: None,
        cpm: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;
    use crate::link::harness::controller_params;
    use crate::model::config::{Scalar, SimConfig};
    use crate::model::scenarios::cases;

    /// The paper's Table V configurations, in its order (the AEB for min, mid, prem, then the
    /// 2-stage system at 2.0, 1.5 and 1.25 s for each).
    fn table_v() -> (SimConfig, Vec<Harness>) {
        let cfg = Config::default().sim;
        let hs = cfg
            .configurations
            .iter()
            .map(|s| Harness::new(&cfg, *s).unwrap())
            .collect();
        (cfg, hs)
    }

    /// Slot `k` of the first cohort of a case planned: the ideal V2X delivering when `v2x`,
    /// the onboard sensors of `seen` delivering; idle members skipped when `ego_lets_idle`.
    fn plan(shared: &Shared<'_>, v2x: bool, seen: &[usize], ego_lets_idle: bool) -> Plan {
        let cfg = shared.harnesses[0].cfg();
        let case = cases(cfg)[0];
        let obstructions = case.scenario.obstructions(&cfg.obstruction);
        let mut cohort = shared.first_cohort(&case, &obstructions, false);
        let h0 = &shared.harnesses[0];
        let k = 100;
        let stamp = Instant::from_millis(0);
        let w = cohort.world;
        let slot = cohort.sightings.at(k - h0.v2x_delay());
        cohort.sightings.v2x[slot] = v2x.then(|| v2x_message(&w, stamp, ObjectClass::Car));
        let row = cohort.sightings.at(k - h0.sensor_delay()) * cohort.sightings.sensors;
        for &s in seen {
            cohort.sightings.onboard[row + s] = Some(sensor_message(&w, stamp, ObjectClass::Car));
        }
        let delivered = cohort.sightings.delivered(h0, k);
        let mut plan = Plan::new(shared, &cohort.members);
        plan.make(&cohort, &delivered, ego_lets_idle, false);
        plan
    }

    /// The members of the group led by `leader`, in order.
    fn group(plan: &Plan, leader: usize) -> Vec<usize> {
        let mut out = vec![leader];
        while let Some(&next) = out.last().and_then(|&j| plan.next.get(j)) {
            if next == END {
                break;
            }
            out.push(next);
        }
        out
    }

    #[test]
    fn members_that_read_the_same_inputs_share_one_perception() {
        use How::*;
        let (_, hs) = table_v();
        let shared = Shared::new(&hs).unwrap();
        let min = shared.sensor_of[0];
        // The ideal V2X and the min sensor deliver: each threshold of the 2-stage system with
        // the min sensor reads V2X and sensor, those with mid or prem V2X alone (their sensors
        // see nothing), the AEB with min its sensor alone; the AEB with mid or prem idles.
        let p = plan(&shared, true, &[min], true);
        assert_eq!(
            p.how,
            [
                Alone, Idles, Idles, Leads, Leads, Follows, Follows, Follows, Follows, Follows,
                Follows, Follows
            ]
        );
        assert_eq!(group(&p, 3), [3, 6, 9]);
        assert_eq!(group(&p, 4), [4, 5, 7, 8, 10, 11]);
        // Every sensor delivers: one group per sensor for the 2-stage system, and the AEB
        // alone for each (it reads no V2X).
        let p = plan(&shared, true, &[0, 1, 2], true);
        assert_eq!(p.how[..3], [Alone, Alone, Alone]);
        assert_eq!(
            (group(&p, 3), group(&p, 4), group(&p, 5)),
            (vec![3, 6, 9], vec![4, 7, 10], vec![5, 8, 11])
        );
        // Nothing delivered and no idling (an unusable ego, say): all read the same.
        let p = plan(&shared, false, &[], false);
        assert_eq!(group(&p, 0), (0..12).collect::<Vec<_>>());
        // Nothing delivered and the ego lets them idle: all idle.
        let p = plan(&shared, false, &[], true);
        assert!(p.how.iter().all(|&h| h == Idles));
    }

    #[test]
    fn only_members_of_one_scalar_and_key_share_and_never_over_can() {
        use How::*;
        let (cfg, hs) = table_v();
        let sys = *hs[3].sys();
        let mut aware = controller_params(&sys);
        aware.stop_aware.enabled = true;
        let mixed = vec![
            hs[3].clone(),
            hs[3].clone().with_scalar(Scalar::Fixed),
            Harness::with_params(&cfg, sys, aware).unwrap(),
            hs[6].clone(),
            hs[6].clone().with_scalar(Scalar::Fixed),
            hs[9].clone().over(Transport::Can),
        ];
        let shared = Shared::new(&mixed).unwrap();
        let p = plan(&shared, true, &[shared.sensor_of[0]], true);
        assert_eq!(p.how, [Leads, Leads, Alone, Follows, Follows, Alone]);
        assert_eq!((group(&p, 0), group(&p, 1)), (vec![0, 3], vec![1, 4]));
    }

    /// Shared perceptions change no outcome: every case of a sample, for configurations of
    /// both scalars, the stop-aware mode, no V2X and the paper's, run together and each alone.
    #[test]
    fn shared_runs_give_every_configuration_its_own_outcome() {
        let (cfg, mut hs) = table_v();
        let sys = *hs[4].sys();
        let mut aware = controller_params(&sys);
        aware.stop_aware.enabled = true;
        hs.push(hs[3].clone().with_scalar(Scalar::Fixed));
        hs.push(hs[7].clone().with_scalar(Scalar::Fixed));
        hs.push(hs[5].clone().with_v2x(V2xSource::Off));
        hs.push(Harness::with_params(&cfg, sys, aware).unwrap());
        let shared = Shared::new(&hs).unwrap();
        let all = cases(&cfg);
        let mut braked = 0;
        for case in all.iter().step_by(997) {
            let mut timers: Vec<Option<&mut Histogram>> = hs.iter().map(|_| None).collect();
            let together = shared.run(case, &mut timers).unwrap();
            for (h, out) in hs.iter().zip(&together) {
                let alone = run_case(h, case, None, &mut NoObserver).unwrap();
                assert_eq!(format!("{out:?}"), format!("{alone:?}"), "{:?}", h.sys());
                braked += usize::from(out.braking_slots > 0);
            }
        }
        assert!(braked > 50, "the sample brakes: {braked}");
    }
}
