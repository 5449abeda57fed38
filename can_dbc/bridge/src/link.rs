//! The whole bus of one SIL slot in two calls: world → frames → adapter → `Inputs`, and
//! `Outputs` → frames → the brake system's request. Every frame is handed to a sink on the
//! way (for `--candump`), in transmission order.

use crate::actuator::{self, Command};
use crate::adapter::{Adapter, AdapterConfig, RejectCounters, RejectReason};
use crate::encode::{OutputEncoder, VehicleEncoder};
use crate::fault::{Fault, FaultStats, Injector};
use crate::frame::CanFrame;
use crate::signal::RangeError;
use controller::io::{BrakeRequest, Inputs, Outputs};
use controller::time::Instant;

/// Why a slot could not go over the bus.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LinkError {
    /// A value the database cannot carry (e.g. an object id above 254).
    Encode(RangeError),
    /// A frame the receiver refused (a bug, since the sender is ours).
    Rejected(RejectReason),
}

impl core::fmt::Display for LinkError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            LinkError::Encode(_) => write!(f, "a value the CAN database cannot carry"),
            LinkError::Rejected(_) => write!(f, "a frame of the link was rejected by its receiver"),
        }
    }
}

impl core::error::Error for LinkError {
    fn source(&self) -> Option<&(dyn core::error::Error + 'static)> {
        match self {
            LinkError::Encode(e) => Some(e),
            LinkError::Rejected(e) => Some(e),
        }
    }
}

/// Vehicle encoders, the controller's adapter and output encoder, and the brake receiver.
///
/// ```
/// use brake_can_bridge::link::CanLink;
/// use brake_can_bridge::AdapterConfig;
/// use controller::{Controller, io::Inputs, params::Params, time::Instant};
///
/// let mut link = CanLink::new(AdapterConfig::default());
/// let mut ctl = Controller::new(Params::default().validate().unwrap());
/// let mut log = Vec::new();
/// let now = Instant::from_millis(0);
/// let mut world = Inputs::default();
/// world.ego.speed = 10.0;
/// let inputs = link.inputs(now, &world, |f| log.push(*f)).unwrap();
/// let out = ctl.step(now, &inputs);
/// let request = link.request(now, &out, |f| log.push(*f)).unwrap();
/// assert_eq!(request, out.request);
/// assert_eq!(log.len(), 7, "5 input frames, BrakeRequest, ControllerStatus");
/// ```
pub struct CanLink {
    vehicle: VehicleEncoder,
    adapter: Adapter,
    tx: OutputEncoder,
    brake: actuator::Receiver,
    /// The fault injector between the vehicle and the adapter, if any.
    faults: Option<Injector>,
}

impl CanLink {
    /// A link whose receivers time out after `cfg.timeout_cycles` missed cycles.
    pub fn new(cfg: AdapterConfig) -> Self {
        CanLink {
            vehicle: VehicleEncoder::new(),
            adapter: Adapter::new(cfg),
            tx: OutputEncoder::new(),
            brake: actuator::Receiver::new(cfg.timeout_cycles),
            faults: None,
        }
    }

    /// A link whose vehicle side is broken by `fault` ([`crate::fault`]), its random choices
    /// from `seed`. Frames the adapter rejects are then expected: they are counted
    /// ([`CanLink::counters`]), not errors.
    ///
    /// ```
    /// use brake_can_bridge::{fault::Fault, AdapterConfig, CanLink};
    /// use controller::{io::Inputs, time::Instant};
    /// let mut link = CanLink::with_faults(AdapterConfig::default(), Fault::BitFlip { p: 1.0 }, 1);
    /// let read = link.inputs(Instant::from_millis(0), &Inputs::default(), |_| ()).unwrap();
    /// assert!(read.timeouts.sensor, "every frame corrupted: nothing arrives");
    /// let flipped = link.fault_stats().unwrap().flipped;
    /// assert_eq!(u64::from(link.counters().crc), u64::from(flipped));
    /// ```
    pub fn with_faults(cfg: AdapterConfig, fault: Fault, seed: u64) -> Self {
        CanLink {
            faults: Some(Injector::new(fault, seed)),
            ..CanLink::new(cfg)
        }
    }

    /// What the fault injector did (`None` without one).
    pub fn fault_stats(&self) -> Option<&FaultStats> {
        self.faults.as_ref().map(Injector::stats)
    }

    /// Encodes the world's view of slot `now`, passes every frame to `sink` and the adapter,
    /// and returns what the controller reads.
    pub fn inputs(
        &mut self,
        now: Instant,
        world: &Inputs,
        mut sink: impl FnMut(&CanFrame),
    ) -> Result<Inputs, LinkError> {
        let Some(injector) = self.faults.as_mut() else {
            let frames = self
                .vehicle
                .encode_cycle(now, world)
                .map_err(LinkError::Encode)?;
            for f in &frames {
                sink(f);
                self.adapter.receive(now, f).map_err(LinkError::Rejected)?;
            }
            return Ok(self.adapter.inputs(now));
        };
        let mut seen = world.clone();
        injector.world(now, &mut seen);
        let frames = self
            .vehicle
            .encode_cycle(now, &seen)
            .map_err(LinkError::Encode)?;
        let adapter = &mut self.adapter;
        injector.pass(now, &frames, |f| {
            sink(f);
            // Counted by the adapter; expected under faults.
            let _ = adapter.receive(now, f);
        });
        Ok(self.adapter.inputs(now))
    }

    /// Encodes the step's outputs, passes both frames to `sink`, and returns the request as
    /// the brake system decodes it.
    pub fn request(
        &mut self,
        now: Instant,
        outputs: &Outputs,
        mut sink: impl FnMut(&CanFrame),
    ) -> Result<BrakeRequest, LinkError> {
        let fault = self.adapter.fault_state(now);
        let frames = self.tx.encode(outputs, fault).map_err(LinkError::Encode)?;
        sink(&frames.brake_request);
        sink(&frames.status);
        let cmd: Command = self
            .brake
            .receive(now, &frames.brake_request)
            .map_err(LinkError::Rejected)?;
        match self.faults.as_mut() {
            Some(inj) => {
                inj.observe_request(now, cmd.request.level);
                Ok(if inj.actuator_answers(now, cmd.request.level) {
                    cmd.request
                } else {
                    BrakeRequest::none()
                })
            }
            None => Ok(cmd.request),
        }
    }

    /// The adapter's rejection counters.
    pub fn counters(&self) -> &RejectCounters {
        self.adapter.counters()
    }
}
