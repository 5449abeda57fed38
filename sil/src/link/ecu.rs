//! The controller as the world sees it: called directly, or only through CAN frames, in
//! `f32` or in fixed point, and the bus counters of a case.

use crate::link::harness::{Harness, Transport};
use crate::link::timing::Histogram;
use crate::model::config::Scalar;
use brake_can_bridge::fault::FaultStats;
use brake_can_bridge::{AdapterConfig, CanFrame, CanLink, LinkError, RejectCounters};
use controller::io::{BrakeLevel, BrakeRequest, CheckedInputs, Health, Inputs, Outputs};
use controller::perception::{Perception, SharingKey};
use controller::scalar::Fixed;
use controller::time::Instant;
use controller::Controller;
use serde::Serialize;

/// What the bus of one case (or of many, summed) carried and refused: the recording's type.
pub use sil_schema::BusStats;

/// The bus figures of `frames` sent and the adapter's counters.
fn bus_stats(frames: u64, c: &RejectCounters) -> BusStats {
    BusStats {
        frames,
        rejected_frames: u64::from(c.rejected_frames()),
        lost: [c.timeout, c.incomplete_lists, c.invalid_objects]
            .iter()
            .map(|&n| u64::from(n))
            .sum(),
    }
}

/// The controller in its scalar.
#[derive(Clone, Debug)]
#[allow(clippy::large_enum_variant)] // One per configuration of a case, made once, never moved per slot.
pub(crate) enum Ctl {
    /// Steps on the world's `f32` inputs as they are.
    F32(Controller<f32>),
    /// Converts the `f32` inputs at its boundary (`step_f32`) and its outputs back to `f32`.
    Fixed(Controller<Fixed>),
}

impl Ctl {
    /// The harness's controller, in the harness's scalar.
    pub(crate) fn new(h: &Harness, scalar: Scalar) -> Ctl {
        match scalar {
            Scalar::F32 => Ctl::F32(Controller::new(*h.params())),
            Scalar::Fixed => Ctl::Fixed(Controller::new(*h.params_fixed())),
        }
    }

    /// One cycle on `f32` inputs, with `f32` outputs.
    #[inline]
    pub(crate) fn step(&mut self, now: Instant, inputs: &Inputs<f32>) -> Outputs<f32> {
        match self {
            Ctl::F32(c) => c.step(now, inputs),
            Ctl::Fixed(c) => c.step_f32(now, inputs).to_f32(),
        }
    }

    /// Whether a step on these `f32` inputs provably changes nothing
    /// (`Controller::would_idle`, at the fixed-point controller's `f32` boundary).
    pub(crate) fn would_idle(&self, inputs: &Inputs<f32>) -> bool {
        match self {
            Ctl::F32(c) => c.would_idle(inputs),
            Ctl::Fixed(c) => c.would_idle_f32(inputs),
        }
    }

    /// The key of its perception, with its scalar: controllers of equal ones perceive the
    /// same inputs alike (`None`: its perception is its own, the stop-aware mode).
    pub(crate) fn sharing_key(&self) -> Option<(Scalar, SharingKey)> {
        match self {
            Ctl::F32(c) => c.sharing_key().map(|k| (Scalar::F32, k)),
            Ctl::Fixed(c) => c.sharing_key().map(|k| (Scalar::Fixed, k)),
        }
    }

    /// What `inputs` show at `now`, for every controller of this one's key and scalar; the
    /// fixed-point one converts them once, into `converted`.
    pub(crate) fn perceive<'a>(
        &self,
        now: Instant,
        inputs: &'a Inputs<f32>,
        converted: &'a mut Option<CheckedInputs<Fixed>>,
    ) -> Perceived<'a> {
        match self {
            Ctl::F32(c) => Perceived::F32(c.perceive(now, inputs)),
            Ctl::Fixed(c) => {
                let checked = converted.insert(CheckedInputs::from_f32(inputs));
                Perceived::Fixed(c.perceive_checked(now, checked))
            }
        }
    }

    /// [`Ctl::step`] on the inputs `perceived` shows (the world's `inputs`, at `now`): on the
    /// perception when it is of this controller's scalar (`Controller::step_perceived`, which
    /// steps by itself for another key), else a step of its own. Always exactly `step`'s.
    pub(crate) fn step_perceived(
        &mut self,
        now: Instant,
        inputs: &Inputs<f32>,
        perceived: &Perceived<'_>,
    ) -> Outputs<f32> {
        match (self, perceived) {
            (Ctl::F32(c), Perceived::F32(p)) => c.step_perceived(p),
            (Ctl::Fixed(c), Perceived::Fixed(p)) => c.step_perceived(p).to_f32(),
            (ctl, _) => ctl.step(now, inputs),
        }
    }

    /// Whether its own state lets a cycle idle (`Controller::rests`).
    pub(crate) fn rests(&self) -> bool {
        match self {
            Ctl::F32(c) => c.rests(),
            Ctl::Fixed(c) => c.rests(),
        }
    }

    /// The request of a cycle in which both stages idle, in `f32`.
    pub(crate) fn idle_request(&self) -> BrakeRequest<f32> {
        match self {
            Ctl::F32(c) => c.idle_request(),
            Ctl::Fixed(c) => c.idle_request().to_f32(),
        }
    }
}

/// One slot's perception in a controller's scalar ([`Ctl::perceive`]).
#[allow(clippy::large_enum_variant)] // One per group of a slot, on the stack, never moved.
pub(crate) enum Perceived<'a> {
    /// Of the world's `f32` inputs.
    F32(Perception<'a, f32>),
    /// Of the inputs converted to fixed point at the controller's boundary.
    Fixed(Perception<'a, Fixed>),
}

/// What an injected fault did in one case, and what the controller made of it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct FaultOutcome {
    /// What the injector did (frames sent, dropped, flipped, …).
    #[serde(skip)]
    pub injected: FaultStats,
    /// Frames the adapter rejected for their CRC, and for any reason.
    pub crc_rejected: u32,
    /// See `crc_rejected`.
    pub rejected: u32,
    /// Cycles the controller reported `Fault` / `Degraded`.
    pub fault_cycles: u32,
    /// See `fault_cycles`.
    pub degraded_cycles: u32,
    /// Cycles in which the AEB triggered without a sensor object read from the bus (must be
    /// 0: the AEB takes sensor objects only).
    pub aeb_without_sensor: u32,
    /// Times the warning lamp changed state, and the most changes within any 1 s.
    #[serde(skip)]
    pub lamp_changes: u32,
    /// See `lamp_changes`.
    #[serde(skip)]
    pub lamp_changes_worst_1s: u32,
    /// A frozen ego speed: when it froze, when the world's speed first left the frozen
    /// value by a step of `EgoMotion.Speed` (0.01 m/s) or more, and when the controller first
    /// reported it (`Faults::ego_speed`), each if it happened.
    #[serde(skip)]
    pub speed: SpeedFreeze,
}

/// When a frozen ego speed froze, departed from the truth and was reported ([`FaultOutcome`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SpeedFreeze {
    /// First cycle with the speed frozen.
    pub frozen: Option<Instant>,
    /// First cycle in which the true speed differed from the frozen one by 0.01 m/s or more.
    pub departed: Option<Instant>,
    /// First cycle in which the controller reported the ego speed implausible.
    pub detected: Option<Instant>,
}

/// What the lamp and a frozen speed did over a case, cycle by cycle (over a faulty link).
#[derive(Clone, Debug, Default)]
struct Watch {
    lamp: bool,
    /// The lamp's changes within the last second.
    changes: std::collections::VecDeque<Instant>,
    frozen_value: f32,
}

/// The controller and, over CAN, the link that is then its only connection to the world.
pub(crate) struct Ecu {
    ctl: Ctl,
    link: Option<CanLink>,
    /// What the adapter decoded in the last slot (over CAN).
    read: Inputs<f32>,
    frames: u64,
    /// Over a faulty link: what the controller reported so far.
    faults: Option<FaultOutcome>,
    watch: Watch,
}

impl Ecu {
    /// The controller of `h`; over a faulty link its random choices come from `seed`.
    pub(crate) fn new(h: &Harness, seed: u64) -> Ecu {
        let link = (h.transport() == Transport::Can).then(|| match h.fault() {
            Some((fault, _)) => CanLink::with_faults(AdapterConfig::default(), fault, seed),
            None => CanLink::new(AdapterConfig::default()),
        });
        Ecu {
            ctl: Ctl::new(h, h.scalar()),
            link,
            read: Inputs::default(),
            frames: 0,
            faults: h.fault().map(|_| FaultOutcome::default()),
            watch: Watch::default(),
        }
    }

    /// One slot: the controller's outputs for the world's `inputs`, and the request as the
    /// brake system receives it. Every frame goes to `on_frame`, in transmission order.
    pub(crate) fn step<F: FnMut(&CanFrame)>(
        &mut self,
        now: Instant,
        inputs: &Inputs<f32>,
        timer: Option<&mut Histogram>,
        on_frame: &mut F,
    ) -> Result<(Outputs<f32>, BrakeRequest<f32>), LinkError> {
        let Some(link) = self.link.as_mut() else {
            let out = timed_step(&mut self.ctl, now, inputs, timer);
            return Ok((out, out.request));
        };
        let frames = &mut self.frames;
        let mut sink = |f: &CanFrame| {
            *frames += 1;
            on_frame(f);
        };
        self.read = link.inputs(now, inputs, &mut sink)?;
        let out = timed_step(&mut self.ctl, now, &self.read, timer);
        let request = link.request(now, &out, &mut sink)?;
        if let Some(f) = self.faults.as_mut() {
            note_health(f, &out, &self.read);
            let frozen = link.fault_stats().is_some_and(|s| s.speed_frozen > 0);
            self.watch.note(f, now, &out, inputs.ego.speed, frozen);
        }
        Ok((out, request))
    }

    /// [`Ecu::step`] on `inputs` at `now`, with the same outputs and request, when the
    /// slot's inputs are `perceived` (if they were): directly, the controller decides on the
    /// perception ([`Ctl::step_perceived`]). A step `timed` (one its histogram samples, whose
    /// turn was taken) runs by itself and is timed whole, as [`Ecu::step`] times it; so does
    /// one with no perception. Over CAN (which a shared slot never has) it is [`Ecu::step`].
    pub(crate) fn step_shared<F: FnMut(&CanFrame)>(
        &mut self,
        now: Instant,
        inputs: &Inputs<f32>,
        perceived: Option<&Perceived<'_>>,
        timed: Option<&mut Histogram>,
        on_frame: &mut F,
    ) -> Result<(Outputs<f32>, BrakeRequest<f32>), LinkError> {
        if self.link.is_some() {
            return self.step(now, inputs, timed, on_frame);
        }
        let out = match (timed, perceived) {
            (Some(hist), _) => {
                let t0 = std::time::Instant::now();
                let out = self.ctl.step(now, inputs);
                hist.record(t0.elapsed().as_nanos() as u64);
                out
            }
            (None, Some(p)) => self.ctl.step_perceived(now, inputs, p),
            (None, None) => self.ctl.step(now, inputs),
        };
        Ok((out, out.request))
    }

    /// Whether it connects directly (no link, so no frames and no faults).
    pub(crate) fn is_direct(&self) -> bool {
        self.link.is_none()
    }

    /// What `inputs` show at `now` to its controller ([`Ctl::perceive`]).
    pub(crate) fn perceive<'a>(
        &self,
        now: Instant,
        inputs: &'a Inputs<f32>,
        converted: &'a mut Option<CheckedInputs<Fixed>>,
    ) -> Perceived<'a> {
        self.ctl.perceive(now, inputs, converted)
    }

    /// What the injected fault did in this case so far (over a faulty link only).
    pub(crate) fn fault_outcome(&self) -> Option<FaultOutcome> {
        let (mut f, link) = (self.faults?, self.link.as_ref()?);
        let c = link.counters();
        f.injected = *link.fault_stats()?;
        f.crc_rejected = c.crc;
        f.rejected = c.rejected_frames();
        Some(f)
    }

    /// Whether the controller's own state lets a cycle idle (the part of `would_idle` that
    /// does not read the inputs: both stages idle, nothing being checked or qualified);
    /// never over CAN.
    pub(crate) fn is_idle(&self) -> bool {
        self.link.is_none() && self.ctl.rests()
    }

    /// The request of a slot in which the controller idles.
    pub(crate) fn idle_request(&self) -> BrakeRequest<f32> {
        self.ctl.idle_request()
    }

    /// What the controller read in the last slot, given what the world sent.
    pub(crate) fn read<'a>(&'a self, world: &'a Inputs<f32>) -> &'a Inputs<f32> {
        if self.link.is_some() {
            &self.read
        } else {
            world
        }
    }

    /// The bus's counters so far (over CAN only).
    pub(crate) fn bus(&self) -> Option<BusStats> {
        self.link
            .as_ref()
            .map(|l| bus_stats(self.frames, l.counters()))
    }
}

/// Counts one cycle's health, and an AEB trigger without a sensor object read.
fn note_health(f: &mut FaultOutcome, out: &Outputs<f32>, read: &Inputs<f32>) {
    let d = &out.diagnostics;
    match d.faults.health() {
        Health::Fault => f.fault_cycles += 1,
        Health::Degraded => f.degraded_cycles += 1,
        Health::Ok => {}
    }
    let no_sensor = read.sensor.is_empty() || read.timeouts.sensor;
    if d.emergency.triggered && no_sensor && out.request.level == BrakeLevel::Emergency {
        f.aeb_without_sensor += 1;
    }
}

impl Watch {
    /// Notes one cycle at `now`: its outputs, the world's ego speed `truth`, and whether the
    /// injector froze the speed in it.
    fn note(
        &mut self,
        f: &mut FaultOutcome,
        now: Instant,
        out: &Outputs<f32>,
        truth: f32,
        frozen: bool,
    ) {
        let lamp = out.warning_lamp();
        if lamp != self.lamp {
            self.lamp = lamp;
            f.lamp_changes += 1;
            while self
                .changes
                .front()
                .is_some_and(|t| now.micros() - t.micros() >= 1_000_000)
            {
                self.changes.pop_front();
            }
            self.changes.push_back(now);
            f.lamp_changes_worst_1s = f.lamp_changes_worst_1s.max(self.changes.len() as u32);
        }
        let s = &mut f.speed;
        if frozen && s.frozen.is_none() {
            s.frozen = Some(now);
            self.frozen_value = truth;
        }
        if s.frozen.is_some() && s.departed.is_none() && (truth - self.frozen_value).abs() >= 0.01 {
            s.departed = Some(now);
        }
        if out.diagnostics.faults.ego_speed && s.detected.is_none() {
            s.detected = Some(now);
        }
    }
}

/// One controller step, timed on the host when a histogram is given and this step is one of
/// its sample.
fn timed_step(
    ctl: &mut Ctl,
    now: Instant,
    inputs: &Inputs<f32>,
    timer: Option<&mut Histogram>,
) -> Outputs<f32> {
    match timer {
        Some(hist) => {
            if !hist.due() {
                return ctl.step(now, inputs);
            }
            let t0 = std::time::Instant::now();
            let out = ctl.step(now, inputs);
            hist.record(t0.elapsed().as_nanos() as u64);
            out
        }
        None => ctl.step(now, inputs),
    }
}
