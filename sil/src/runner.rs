//! Runs cases: the slot loop that drives the controller through its public API (directly,
//! or only through CAN frames), and the parallel run of whole configurations with results
//! combined in a fixed order.

use crate::actuator::{Actuator, Command};
use crate::config::{Config, OpponentKind, SensorSet, System, SystemConfig, VehicleShape};
use crate::geometry::{Aabb, V2};
use crate::kpi::{self, CaseKpi};
use crate::scenarios::Case;
use crate::sensors::{to_body, Sensor};
use crate::timing::Histogram;
use crate::world::{Contact, World};
use brake_can_bridge::{AdapterConfig, CanFrame, CanLink, LinkError, RejectCounters};
use controller::geometry::Vec2;
use controller::io::{
    BrakeRequest, EgoState, Inputs, ObjectClass, Outputs, SensorObject, V2xObject,
};
use controller::params::{Params, ValidParams};
use controller::time::Instant;
use controller::Controller;
use rayon::prelude::*;
use serde::Serialize;

/// Id of the opponent in the V2X list (its station id).
pub const V2X_ID: u16 = 100;
/// Id of the opponent in the sensor list (the fusion unit's track id).
pub const SENSOR_ID: u16 = 1;

/// The controller's parameters for a configuration: its defaults, with only stage 1's
/// threshold set and stage 1 disabled for `aeb` (the ego's shape is set by the harness).
pub fn controller_params(sys: &SystemConfig) -> Params {
    let mut p = Params::default();
    match sys.system {
        System::Aeb => p.partial.enabled = false,
        System::TwoStage => {
            if let Some(t) = sys.ttc_threshold_s {
                p.partial.ttc_threshold = t as f32;
            }
        }
    }
    p
}

/// The ego's footprint as the controller is told it: the world's car, so the two cannot
/// diverge.
pub fn with_ego_shape(mut p: Params, car: &VehicleShape) -> Params {
    p.ego_length = car.length_m as f32;
    p.ego_width = car.width_m as f32;
    p
}

/// What connects the world and the controller.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Transport {
    /// `Inputs` and `Outputs` passed as values.
    #[default]
    Direct,
    /// Only CAN frames: the world encodes, the adapter decodes, the controller steps, its
    /// request is encoded and decoded by the brake system ([`CanLink`]).
    Can,
}

/// Everything a case of one configuration needs, prepared once.
#[derive(Clone, Debug)]
pub struct Harness {
    /// The world configuration.
    pub cfg: Config,
    /// The configuration under test.
    pub sys: SystemConfig,
    /// Controller parameters in force.
    pub params: ValidParams<f32>,
    /// The V2X "sensor".
    pub v2x: Sensor,
    /// The onboard sensor set.
    pub onboard: Sensor,
    /// Direct or over CAN.
    pub transport: Transport,
    slot_us: i64,
    v2x_delay: usize,
    sensor_delay: usize,
    dead_slots: usize,
    max_slots: usize,
}

/// Why a harness could not be made, or a case not be run.
#[derive(Debug)]
pub struct HarnessError(pub String);

impl std::fmt::Display for HarnessError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for HarnessError {}

impl Harness {
    /// Prepares a configuration.
    pub fn new(cfg: &Config, sys: SystemConfig) -> Result<Harness, HarnessError> {
        Harness::with_params(cfg, sys, controller_params(&sys))
    }

    /// Prepares a configuration with explicit controller parameters (for experiments and
    /// tests; the reproduction uses [`Harness::new`]). The ego's shape is always the
    /// configuration's car.
    pub fn with_params(
        cfg: &Config,
        sys: SystemConfig,
        params: Params,
    ) -> Result<Harness, HarnessError> {
        let params = with_ego_shape(params, &cfg.vehicles.car);
        let params = params.validate::<f32>().map_err(|e| {
            HarnessError(format!("controller parameters for {}: {e:?}", sys.label()))
        })?;
        Ok(Harness {
            cfg: cfg.clone(),
            sys,
            params,
            v2x: Sensor::new(cfg.sensors.v2x),
            onboard: Sensor::new(*cfg.sensors.onboard(sys.sensor_set)),
            transport: Transport::Direct,
            slot_us: (cfg.world.slot_s * 1e6).round() as i64,
            v2x_delay: cfg.slots(cfg.delays.v2x_s),
            sensor_delay: cfg.slots(cfg.delays.sensor_s),
            dead_slots: cfg.slots(cfg.actuator.dead_time_s),
            max_slots: cfg.slots(cfg.world.max_time_s),
        })
    }

    /// The same harness, connected by `transport`.
    pub fn over(mut self, transport: Transport) -> Harness {
        self.transport = transport;
        self
    }

    fn uses_v2x(&self) -> bool {
        self.sys.system == System::TwoStage
    }
}

/// What one case ended with.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Outcome {
    /// First contact, if any.
    pub contact: Option<Contact>,
    /// Ego occupants' severity probability (0…1).
    pub sev_ego: f64,
    /// Opponent's severity probability (0…1).
    pub sev_opp: f64,
    /// First slot time at which stage 1 fired (s).
    pub partial_trigger_s: Option<f64>,
    /// First slot time at which stage 2 fired (s).
    pub emergency_trigger_s: Option<f64>,
    /// When the case ended (s).
    pub end_s: f64,
    /// Slots (controller steps) run.
    pub steps: u32,
    /// Ended by the time cap rather than by contact or settling.
    pub capped: bool,
    /// Ego speed at the end (m/s).
    pub end_speed: f64,
    /// The bus's counters (over CAN only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bus: Option<BusStats>,
}

/// What the bus of one case (or of many, summed) carried and refused.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct BusStats {
    /// Frames sent (world and controller).
    pub frames: u64,
    /// Frames the adapter rejected, all reasons.
    pub rejected_frames: u64,
    /// Message timeouts, incomplete lists and objects dropped at an invalid value.
    pub lost: u64,
}

impl std::ops::Add for BusStats {
    type Output = BusStats;

    fn add(self, o: BusStats) -> BusStats {
        BusStats {
            frames: self.frames + o.frames,
            rejected_frames: self.rejected_frames + o.rejected_frames,
            lost: self.lost + o.lost,
        }
    }
}

impl BusStats {
    fn of(frames: u64, c: &RejectCounters) -> BusStats {
        BusStats {
            frames,
            rejected_frames: u64::from(c.rejected_frames()),
            lost: [c.timeout, c.incomplete_lists, c.invalid_objects]
                .iter()
                .map(|&n| u64::from(n))
                .sum(),
        }
    }

    /// Whether nothing was rejected or lost.
    pub fn clean(&self) -> bool {
        self.rejected_frames == 0 && self.lost == 0
    }
}

impl Outcome {
    /// Whether it crashed.
    pub fn crashed(&self) -> bool {
        self.contact.is_some()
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

/// Watches a case slot by slot (the `run` timeline); the batch run uses [`NoObserver`].
pub trait Observer {
    /// One slot.
    fn slot(&mut self, view: &SlotView<'_>);

    /// One frame on the bus (over CAN only), in transmission order: the world's frames of
    /// slot `now`, then the controller's `BrakeRequest` and `ControllerStatus`.
    fn frame(&mut self, _now: Instant, _frame: &CanFrame) {}
}

/// Watches nothing.
pub struct NoObserver;

impl Observer for NoObserver {
    fn slot(&mut self, _: &SlotView<'_>) {}
}

/// The reports of one slot, kept until their delay has passed.
#[derive(Clone, Copy, Debug, Default)]
struct Seen {
    v2x: Option<V2xObject<f32>>,
    sensor: Option<SensorObject<f32>>,
}

fn v32(v: V2) -> Vec2<f32> {
    Vec2::new(v.x as f32, v.y as f32)
}

fn class_of(kind: OpponentKind) -> ObjectClass {
    match kind {
        OpponentKind::Car => ObjectClass::Car,
        OpponentKind::Bicycle => ObjectClass::Bicycle,
    }
}

/// The V2X message of the opponent's true state at `stamp`.
fn v2x_message(w: &World, stamp: Instant, class: ObjectClass) -> V2xObject<f32> {
    V2xObject {
        id: V2X_ID,
        timestamp: stamp,
        position: v32(w.opp.center),
        velocity: v32(w.opp.velocity()),
        length: w.opp.shape.length_m as f32,
        width: w.opp.shape.width_m as f32,
        class,
    }
}

/// The sensor message: the opponent relative to the ego's centre, in the ego's body frame.
fn sensor_message(w: &World, stamp: Instant, class: ObjectClass) -> SensorObject<f32> {
    let h = w.ego.heading;
    SensorObject {
        id: SENSOR_ID,
        timestamp: stamp,
        position: v32(to_body(w.opp.center - w.ego.center, h)),
        velocity: v32(to_body(w.opp.velocity() - w.ego.velocity(), h)),
        length: w.opp.shape.length_m as f32,
        width: w.opp.shape.width_m as f32,
        class,
    }
}

/// The ego state the controller reads: the brake's deceleration while moving.
fn ego_state(w: &World, decel: f64) -> EgoState<f32> {
    let accel = if w.ego.speed > 0.0 { -decel } else { 0.0 };
    EgoState {
        position: v32(w.ego.center),
        heading: v32(w.ego.heading),
        speed: w.ego.speed as f32,
        accel: accel as f32,
        yaw_rate: 0.0,
        steering_angle: w.ego.steering as f32,
    }
}

/// The controller and, over CAN, the link that is then its only connection to the world.
struct Ecu {
    ctl: Controller<f32>,
    link: Option<CanLink>,
    /// What the adapter decoded in the last slot (over CAN).
    read: Inputs<f32>,
    frames: u64,
}

impl Ecu {
    fn new(h: &Harness) -> Ecu {
        Ecu {
            ctl: Controller::new(h.params),
            link: (h.transport == Transport::Can).then(|| CanLink::new(AdapterConfig::default())),
            read: Inputs::default(),
            frames: 0,
        }
    }

    /// One slot: the controller's outputs for the world's `inputs`, and the request as the
    /// brake system receives it. Every frame goes to the observer.
    fn step<O: Observer>(
        &mut self,
        now: Instant,
        inputs: &Inputs<f32>,
        timer: Option<&mut Histogram>,
        observer: &mut O,
    ) -> Result<(Outputs<f32>, BrakeRequest<f32>), LinkError> {
        let Some(link) = self.link.as_mut() else {
            let out = timed_step(&mut self.ctl, now, inputs, timer);
            return Ok((out, out.request));
        };
        let frames = &mut self.frames;
        let mut sink = |f: &CanFrame| {
            *frames += 1;
            observer.frame(now, f);
        };
        self.read = link.inputs(now, inputs, &mut sink)?;
        let out = timed_step(&mut self.ctl, now, &self.read, timer);
        let request = link.request(now, &out, &mut sink)?;
        Ok((out, request))
    }

    /// What the controller read in the last slot, given what the world sent.
    fn read<'a>(&'a self, world: &'a Inputs<f32>) -> &'a Inputs<f32> {
        if self.link.is_some() {
            &self.read
        } else {
            world
        }
    }

    fn bus(&self) -> Option<BusStats> {
        self.link
            .as_ref()
            .map(|l| BusStats::of(self.frames, l.counters()))
    }
}

/// Runs one case to its end, timing every controller step into `timer` (when given).
/// Fails only over CAN, when a slot's values do not fit the database.
pub fn run_case<O: Observer>(
    h: &Harness,
    case: &Case,
    mut timer: Option<&mut Histogram>,
    observer: &mut O,
) -> Result<Outcome, HarnessError> {
    let cfg = &h.cfg;
    let dt = cfg.world.slot_s;
    let obstructions: Vec<Aabb> = case.scenario.obstructions(&cfg.obstruction);
    let class = class_of(case.scenario.opponent);
    let mut world = World::place(case, cfg);
    let mut act = Actuator::new(h.dead_slots, cfg.actuator.release_jerk_mps3);
    let mut ecu = Ecu::new(h);
    let ring_len = h.v2x_delay.max(h.sensor_delay) + 1;
    let mut ring = vec![Seen::default(); ring_len];
    let mut inputs = Inputs::default();
    let mut out = Outcome {
        contact: None,
        sev_ego: 0.0,
        sev_opp: 0.0,
        partial_trigger_s: None,
        emergency_trigger_s: None,
        end_s: h.max_slots as f64 * dt,
        steps: 0,
        capped: true,
        end_speed: 0.0,
        bus: None,
    };
    for k in 0..=h.max_slots {
        let t = k as f64 * dt;
        if k > 0 {
            let motion = act.advance(world.ego.speed, dt);
            let start = world;
            world.advance(&motion, dt);
            if world.in_contact() {
                out.contact = Some(World::refine_contact(&start, &motion, t - dt, dt));
                out.end_s = t;
                out.capped = false;
                break;
            }
            if world.settled() {
                out.end_s = t;
                out.capped = false;
                break;
            }
        }
        let stamp = Instant::from_micros(k as i64 * h.slot_us);
        let seen_v2x = h.uses_v2x() && h.v2x.sees(&world.ego, &world.opp, &obstructions);
        let seen_sensor = h.onboard.sees(&world.ego, &world.opp, &obstructions);
        ring[k % ring_len] = Seen {
            v2x: seen_v2x.then(|| v2x_message(&world, stamp, class)),
            sensor: seen_sensor.then(|| sensor_message(&world, stamp, class)),
        };
        fill_inputs(&mut inputs, &ring, k, h, &world, act.decel());
        let (outputs, request) = ecu
            .step(stamp, &inputs, timer.as_deref_mut(), observer)
            .map_err(|e| link_failure(case, t, e))?;
        out.steps += 1;
        let d = &outputs.diagnostics;
        if d.partial.triggered && out.partial_trigger_s.is_none() {
            out.partial_trigger_s = Some(t);
        }
        if d.emergency.triggered && out.emergency_trigger_s.is_none() {
            out.emergency_trigger_s = Some(t);
        }
        act.request(f64::from(request.target_decel), f64::from(request.jerk));
        observer.slot(&SlotView {
            k,
            time: t,
            slot_s: dt,
            world: &world,
            seen_v2x,
            seen_sensor,
            inputs: ecu.read(&inputs),
            outputs: &outputs,
            decel: act.decel(),
            in_force: act.in_force(),
        });
    }
    out.end_speed = world.ego.speed;
    out.bus = ecu.bus();
    let (e, o) = kpi::severities(out.contact.as_ref(), case.scenario.opponent, &cfg.severity);
    out.sev_ego = e;
    out.sev_opp = o;
    Ok(out)
}

fn link_failure(case: &Case, t: f64, e: LinkError) -> HarnessError {
    let v = &case.variation;
    HarnessError(format!(
        "scenario {} (ego {} km/h, opponent {} km/h, impact {} %): the bus failed at {t:.2} s: {e:?}",
        case.scenario.id, v.ego_kph, v.opp_kph, v.impact_pct
    ))
}

/// This slot's inputs: the ego now, and what was seen one delay ago.
fn fill_inputs(
    inputs: &mut Inputs<f32>,
    ring: &[Seen],
    k: usize,
    h: &Harness,
    w: &World,
    decel: f64,
) {
    let n = ring.len();
    inputs.ego = ego_state(w, decel);
    inputs.v2x.clear();
    inputs.sensor.clear();
    if k >= h.v2x_delay {
        if let Some(m) = ring[(k - h.v2x_delay) % n].v2x {
            let _ = inputs.v2x.push(m);
        }
    }
    if k >= h.sensor_delay {
        if let Some(m) = ring[(k - h.sensor_delay) % n].sensor {
            let _ = inputs.sensor.push(m);
        }
    }
}

/// One controller step, timed on the host when a histogram is given.
fn timed_step(
    ctl: &mut Controller<f32>,
    now: Instant,
    inputs: &Inputs<f32>,
    timer: Option<&mut Histogram>,
) -> Outputs<f32> {
    match timer {
        Some(hist) => {
            let t0 = std::time::Instant::now();
            let out = ctl.step(now, inputs);
            hist.record(t0.elapsed().as_nanos() as u64);
            out
        }
        None => ctl.step(now, inputs),
    }
}

/// One case's result as the batch keeps it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct CaseResult {
    /// The case.
    pub case: Case,
    /// Its outcome.
    pub outcome: Outcome,
}

impl CaseResult {
    /// What aggregation needs.
    pub fn kpi(&self) -> CaseKpi {
        CaseKpi {
            scenario: self.case.scenario.id,
            crashed: self.outcome.crashed(),
            sev_ego: self.outcome.sev_ego,
            sev_opp: self.outcome.sev_opp,
        }
    }
}

/// The results of one configuration, in case order, and its step timing.
#[derive(Clone, Debug)]
pub struct ConfigRun {
    /// The configuration.
    pub sys: SystemConfig,
    /// Per case, in the order of the input.
    pub results: Vec<CaseResult>,
    /// Step durations.
    pub timing: Histogram,
}

impl ConfigRun {
    /// The bus counters summed over all cases (`None` for a direct run).
    pub fn bus(&self) -> Option<BusStats> {
        self.results
            .iter()
            .filter_map(|r| r.outcome.bus)
            .reduce(std::ops::Add::add)
    }
}

/// Cases per unit of parallel work: large enough that merging histograms is cheap.
const CHUNK: usize = 25;

/// Runs every case of every configuration in parallel; results come back in input order,
/// so they are the same for any thread count. `progress` is called once per finished chunk
/// with the number of cases in it.
pub fn run_all(
    cfg: &Config,
    systems: &[SystemConfig],
    cases: &[Case],
    progress: &(dyn Fn(u64) + Sync),
) -> Result<Vec<ConfigRun>, HarnessError> {
    run_all_over(cfg, systems, cases, Transport::Direct, progress)
}

/// [`run_all`], connected by `transport`.
pub fn run_all_over(
    cfg: &Config,
    systems: &[SystemConfig],
    cases: &[Case],
    transport: Transport,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<Vec<ConfigRun>, HarnessError> {
    let harnesses: Vec<Harness> = systems
        .iter()
        .map(|s| Harness::new(cfg, *s).map(|h| h.over(transport)))
        .collect::<Result<_, _>>()?;
    let budget = cfg.timing.budget_ns;
    let timed = cfg.timing.enabled;
    let units: Vec<(usize, &[Case])> = (0..harnesses.len())
        .flat_map(|i| cases.chunks(CHUNK).map(move |c| (i, c)))
        .collect();
    let done: Vec<(usize, Vec<CaseResult>, Histogram)> = units
        .par_iter()
        .map(|&(i, chunk)| {
            let mut hist = Histogram::new(budget);
            let results = chunk
                .iter()
                .map(|case| {
                    let outcome = run_case(
                        &harnesses[i],
                        case,
                        timed.then_some(&mut hist),
                        &mut NoObserver,
                    )?;
                    Ok(CaseResult {
                        case: *case,
                        outcome,
                    })
                })
                .collect::<Result<_, HarnessError>>()?;
            progress(chunk.len() as u64);
            Ok((i, results, hist))
        })
        .collect::<Result<_, HarnessError>>()?;
    let mut runs: Vec<ConfigRun> = systems
        .iter()
        .map(|s| ConfigRun {
            sys: *s,
            results: Vec::with_capacity(cases.len()),
            timing: Histogram::new(budget),
        })
        .collect();
    for (i, results, hist) in done {
        runs[i].results.extend(results);
        runs[i].timing.merge(&hist);
    }
    Ok(runs)
}

/// A configuration from the command line's words.
pub fn system_config(sensor: SensorSet, system: System, ttc: Option<f64>) -> SystemConfig {
    SystemConfig {
        sensor_set: sensor,
        system,
        ttc_threshold_s: match system {
            System::Aeb => None,
            System::TwoStage => Some(ttc.unwrap_or(1.5)),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{Config, SensorSet, System};
    use crate::scenarios::{cases, Scenario, Variation};
    use crate::vehicle::Vehicle;

    fn world() -> World {
        let car = Config::default().vehicles.car;
        World {
            ego: Vehicle::new(car, V2::new(0.0, -20.0), V2::new(0.0, 1.0), 10.0),
            opp: Vehicle::new(car, V2::new(20.0, 0.0), V2::new(-1.0, 0.0), 10.0),
        }
    }

    #[test]
    fn sensor_message_is_relative_in_the_body_frame() {
        let m = sensor_message(&world(), Instant::from_millis(70), ObjectClass::Car);
        // 20 m ahead, 20 m to the right (east); relative velocity 10 m/s towards the ego
        // and 10 m/s to its left (westward).
        assert_eq!(m.position, Vec2::new(20.0, -20.0));
        assert_eq!(m.velocity, Vec2::new(-10.0, 10.0));
        assert_eq!(m.timestamp, Instant::from_millis(70));
        let v = v2x_message(&world(), Instant::from_millis(70), ObjectClass::Car);
        assert_eq!(
            (v.position, v.velocity),
            (Vec2::new(20.0, 0.0), Vec2::new(-10.0, 0.0))
        );
    }

    #[test]
    fn ego_reports_the_brake_as_negative_acceleration_while_moving() {
        let mut w = world();
        assert_eq!(ego_state(&w, 4.0).accel, -4.0);
        w.ego.speed = 0.0;
        assert_eq!(
            ego_state(&w, 4.0).accel,
            0.0,
            "a stopped car does not decelerate"
        );
    }

    #[test]
    fn aeb_disables_stage_1_and_two_stage_sets_only_its_threshold() {
        let aeb = controller_params(&system_config(SensorSet::Mid, System::Aeb, None));
        assert!(!aeb.partial.enabled);
        let two = controller_params(&system_config(SensorSet::Mid, System::TwoStage, Some(2.0)));
        assert!(two.partial.enabled);
        assert_eq!(two.partial.ttc_threshold, 2.0);
        let mut expected = Params::default();
        expected.partial.ttc_threshold = 2.0;
        assert_eq!(
            two, expected,
            "nothing else of the controller's defaults changes"
        );
    }

    fn one(scenario: u32, ego: f64, opp: f64, impact: f64, sys: SystemConfig) -> Outcome {
        let cfg = Config::default();
        let sc: Scenario = cases(&cfg)
            .into_iter()
            .find(|c| c.scenario.id == scenario)
            .map(|c| c.scenario)
            .unwrap();
        let case = Case {
            scenario: sc,
            variation: Variation {
                ego_kph: ego,
                opp_kph: opp,
                impact_pct: impact,
            },
        };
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
            assert_eq!((ids.len() - 7) % 2, 0, "A and B per object: {ids:x?}");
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

    #[test]
    fn the_controller_is_told_the_worlds_car_and_the_defaults_agree() {
        let mut car = Config::default().vehicles.car;
        assert_eq!(with_ego_shape(Params::default(), &car), Params::default());
        car.length_m = 5.0;
        car.width_m = 2.0;
        let p = with_ego_shape(Params::default(), &car);
        assert_eq!((p.ego_length, p.ego_width), (5.0, 2.0));
    }
}
