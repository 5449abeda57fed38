//! The controller as the world sees it: called directly, or only through CAN frames, and
//! the bus counters of a case.

use crate::run::case::Observer;
use crate::run::harness::Harness;
use crate::run::timing::Histogram;
use brake_can_bridge::{AdapterConfig, CanFrame, CanLink, LinkError, RejectCounters};
use controller::io::{BrakeRequest, Inputs, Outputs};
use controller::time::Instant;
use controller::Controller;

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

/// The controller and, over CAN, the link that is then its only connection to the world.
pub(crate) struct Ecu {
    ctl: Controller<f32>,
    link: Option<CanLink>,
    /// What the adapter decoded in the last slot (over CAN).
    read: Inputs<f32>,
    frames: u64,
}

impl Ecu {
    pub(crate) fn new(h: &Harness) -> Ecu {
        Ecu {
            ctl: Controller::new(*h.params()),
            link: (h.transport() == Transport::Can).then(|| CanLink::new(AdapterConfig::default())),
            read: Inputs::default(),
            frames: 0,
        }
    }

    /// One slot: the controller's outputs for the world's `inputs`, and the request as the
    /// brake system receives it. Every frame goes to the observer.
    pub(crate) fn step<O: Observer>(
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

    /// Whether stepping on the world's `inputs` provably changes nothing
    /// ([`Controller::would_idle`]); never over CAN, whose frames are counted.
    pub(crate) fn would_idle(&self, inputs: &Inputs<f32>) -> bool {
        self.link.is_none() && self.ctl.would_idle(inputs)
    }

    /// Whether both stages are idle (the controller's part of `would_idle` that does not
    /// read the inputs); never over CAN.
    pub(crate) fn is_idle(&self) -> bool {
        use controller::manager::Phase;
        self.link.is_none() && self.ctl.phases() == (Phase::Idle, Phase::Idle)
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

/// One controller step, timed on the host when a histogram is given and this step is one of
/// its sample.
fn timed_step(
    ctl: &mut Controller<f32>,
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
