//! A configuration prepared once for all its cases: the world configuration, the controller
//! parameters in force, its scalar, the sensors, the transport, and the slot counts derived
//! from them.

use crate::link::error::HarnessError;
use crate::link::v2x_feed::V2xSource;
use crate::model::config::{Scalar, SimConfig, System, SystemConfig, VehicleShape};
use crate::model::scenarios::Case;
use crate::model::sensors::Sensor;
use brake_can_bridge::fault::Fault;
use controller::params::{Params, ValidParams};
use controller::scalar::Fixed;
use std::sync::Arc;
use v2x::inject::Injection;

/// What connects the world and the controller.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Transport {
    /// `Inputs` and `Outputs` passed as values.
    #[default]
    Direct,
    /// Only CAN frames: the world encodes, the adapter decodes, the controller steps, its
    /// request is encoded and decoded by the brake system ([`brake_can_bridge::CanLink`]).
    Can,
}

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

/// The controller's parameters [`Harness::new`] gives `sys` under `cfg`: those of
/// [`controller_params`] in the configuration's mode (`[controller] stop_aware`) and with its
/// `max_object_age_s` (the ego's shape is set by the harness).
///
/// ```
/// use sil::config::{Config, SensorSet, System, SystemConfig};
/// let mut cfg = Config::default();
/// cfg.controller.stop_aware = true;
/// let sys = SystemConfig { sensor_set: SensorSet::Mid, system: System::TwoStage, ttc_threshold_s: Some(2.0) };
/// let p = sil::engine::mode_params(&cfg, &sys);
/// assert!(p.stop_aware.enabled);
/// assert_eq!(p.partial.ttc_threshold, 2.0);
/// ```
pub fn mode_params(cfg: &SimConfig, sys: &SystemConfig) -> Params {
    let mut p = controller_params(sys);
    if let Some(rules) = cfg.controller.improved {
        p.stop_aware = rules;
    }
    p.stop_aware.enabled = cfg.controller.stop_aware;
    if let Some(age) = cfg.controller.max_object_age_s {
        p.max_object_age = age as f32;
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

/// Everything a case of one configuration needs, prepared once.
///
/// The fields are private: every derived value (slot counts, sensors, the ego's shape in the
/// parameters) is computed from the configuration when the harness is made, and nothing can
/// change one without the others.
#[derive(Clone, Debug)]
pub struct Harness {
    cfg: SimConfig,
    sys: SystemConfig,
    params: ValidParams<f32>,
    params_fixed: ValidParams<Fixed>,
    scalar: Scalar,
    v2x: Sensor,
    onboard: Sensor,
    transport: Transport,
    /// The fault injected on the bus (over CAN only) and the seed its cases' seeds come from.
    fault: Option<(Fault, u64)>,
    v2x_source: V2xSource,
    /// Messages received as if from the air (`sil run --inject`), CAM chains only.
    injection: Option<Arc<Injection>>,
    slot_us: i64,
    v2x_delay: usize,
    sensor_delay: usize,
    dead_slots: usize,
    max_slots: usize,
}

impl Harness {
    /// Prepares a configuration with the controller parameters of [`controller_params`], in
    /// the configuration's mode (`[controller] stop_aware`).
    pub fn new(cfg: &SimConfig, sys: SystemConfig) -> Result<Harness, HarnessError> {
        Harness::with_params(cfg, sys, mode_params(cfg, &sys))
    }

    /// Prepares a configuration with explicit controller parameters (for experiments and
    /// tests; the reproduction uses [`Harness::new`]). The ego's shape is always the
    /// configuration's car.
    pub fn with_params(
        cfg: &SimConfig,
        sys: SystemConfig,
        params: Params,
    ) -> Result<Harness, HarnessError> {
        let refused = |e| HarnessError::Params {
            configuration: sys.label(),
            source: e,
        };
        let raw = with_ego_shape(params, &cfg.vehicles.car);
        let params = raw.validate::<f32>().map_err(refused)?;
        // The same checks on the same `f32` values: refused for one scalar, refused for both.
        let params_fixed = raw.validate::<Fixed>().map_err(refused)?;
        Ok(Harness {
            cfg: cfg.clone(),
            sys,
            params,
            params_fixed,
            scalar: cfg.scalar,
            v2x: Sensor::new(cfg.sensors.v2x),
            onboard: Sensor::new(*cfg.sensors.onboard(sys.sensor_set)),
            transport: Transport::Direct,
            fault: None,
            v2x_source: V2xSource::Ideal,
            injection: None,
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

    /// The same harness over CAN with `fault` injected on the vehicle's side of the bus
    /// (`brake_can_bridge::fault`); each case draws its own random choices from `seed` and
    /// the case ([`fault_seed`]).
    pub fn with_fault(mut self, fault: Fault, seed: u64) -> Harness {
        self.transport = Transport::Can;
        self.fault = Some((fault, seed));
        self
    }

    /// The injected fault and its seed, if any.
    pub fn fault(&self) -> Option<(Fault, u64)> {
        self.fault
    }

    /// The same harness, its controller computing in `scalar` (by default the
    /// configuration's, [`SimConfig::scalar`]).
    pub fn with_scalar(mut self, scalar: Scalar) -> Harness {
        self.scalar = scalar;
        self
    }

    /// The same harness, its controller given V2X from `source` (by default the paper's
    /// ideal V2X).
    pub fn with_v2x(mut self, source: V2xSource) -> Harness {
        self.v2x_source = source;
        self
    }

    /// Where its V2X comes from.
    pub fn v2x_source(&self) -> &V2xSource {
        &self.v2x_source
    }

    /// The same harness, its on-board unit also receiving `injection`'s messages at their
    /// times (under a CAM chain; the ideal V2X has no unit to receive them).
    pub fn with_injection(mut self, injection: Arc<Injection>) -> Harness {
        self.injection = Some(injection);
        self
    }

    /// The messages injected into its on-board unit, if any.
    pub fn injection(&self) -> Option<&Arc<Injection>> {
        self.injection.as_ref()
    }

    /// The controller's scalar.
    pub fn scalar(&self) -> Scalar {
        self.scalar
    }

    /// The controller parameters in force, in fixed point (the same values as
    /// [`Harness::params`]).
    pub fn params_fixed(&self) -> &ValidParams<Fixed> {
        &self.params_fixed
    }

    /// The world configuration.
    pub fn cfg(&self) -> &SimConfig {
        &self.cfg
    }

    /// The configuration under test.
    pub fn sys(&self) -> &SystemConfig {
        &self.sys
    }

    /// The controller parameters in force (validated, the ego's shape included).
    pub fn params(&self) -> &ValidParams<f32> {
        &self.params
    }

    /// The V2X "sensor".
    pub fn v2x(&self) -> &Sensor {
        &self.v2x
    }

    /// The onboard sensor set.
    pub fn onboard(&self) -> &Sensor {
        &self.onboard
    }

    /// Direct or over CAN.
    pub fn transport(&self) -> Transport {
        self.transport
    }

    /// Whether V2X reports reach the controller (the 2-stage system only, unless its V2X
    /// is off).
    pub fn uses_v2x(&self) -> bool {
        self.sys.system == System::TwoStage && self.v2x_source != V2xSource::Off
    }

    /// Whether its V2X is the ideal one (the delay line of the V2X sector's sightings).
    pub fn uses_ideal_v2x(&self) -> bool {
        self.uses_v2x() && self.v2x_source == V2xSource::Ideal
    }

    /// Slot length (µs), the controller's clock step.
    pub fn slot_us(&self) -> i64 {
        self.slot_us
    }

    /// The ideal V2X's detection delay (slots; the chain models its own latency).
    pub fn v2x_delay(&self) -> usize {
        self.v2x_delay
    }

    /// The onboard sensors' detection delay (slots).
    pub fn sensor_delay(&self) -> usize {
        self.sensor_delay
    }

    /// The brake's dead time (slots).
    pub fn dead_slots(&self) -> usize {
        self.dead_slots
    }

    /// The last slot of a case: the time cap (slots).
    pub fn max_slots(&self) -> usize {
        self.max_slots
    }
}

/// The seed of one case's faults: the harness's seed, the scenario, the variation and the
/// encounter (0 without a fault).
pub fn fault_seed(h: &Harness, case: &Case) -> u64 {
    let Some((_, base)) = h.fault() else {
        return 0;
    };
    v2x::rng::case_seed(base, &case_key(case))
}

/// What tells a case apart, for its seeds: the scenario, the variation's speeds and impact,
/// and the encounter by its printed form (every family and parameter, whatever families
/// exist).
pub fn case_key(case: &Case) -> [u64; 5] {
    let v = &case.variation;
    let encounter = format!("{:?}", case.encounter)
        .bytes()
        .fold(0xCBF2_9CE4_8422_2325u64, |h, b| {
            (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01B3)
        });
    [
        u64::from(case.scenario.id),
        v.ego_kph.to_bits(),
        v.opp_kph.to_bits(),
        v.impact_pct.to_bits(),
        encounter,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;
    use crate::config::{system_config, SensorSet};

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

    #[test]
    fn the_controller_is_told_the_worlds_car_and_the_defaults_agree() {
        let mut car = Config::default().vehicles.car;
        assert_eq!(with_ego_shape(Params::default(), &car), Params::default());
        car.length_m = 5.0;
        car.width_m = 2.0;
        let p = with_ego_shape(Params::default(), &car);
        assert_eq!((p.ego_length, p.ego_width), (5.0, 2.0));
    }

    #[test]
    fn derived_values_follow_the_configuration() {
        let mut cfg = Config::default();
        cfg.vehicles.car.length_m = 5.0;
        let sys = system_config(SensorSet::Min, System::Aeb, None);
        let h = Harness::new(&cfg, sys).unwrap();
        assert_eq!(h.params().params().ego_length, 5.0);
        assert_eq!(
            (h.v2x_delay(), h.sensor_delay(), h.dead_slots()),
            (30, 20, 12)
        );
        assert_eq!((h.slot_us(), h.max_slots()), (10_000, 2000));
        assert!(!h.uses_v2x());
        assert_eq!(h.transport(), Transport::Direct);
        assert_eq!(h.scalar(), Scalar::F32);
        assert_eq!(h.params_fixed().params(), h.params().params());
    }

    #[test]
    fn the_scalar_comes_from_the_configuration_unless_set() {
        let mut cfg = Config::default();
        let sys = system_config(SensorSet::Min, System::Aeb, None);
        cfg.scalar = Scalar::Fixed;
        let h = Harness::new(&cfg, sys).unwrap();
        assert_eq!(h.scalar(), Scalar::Fixed);
        assert_eq!(h.with_scalar(Scalar::F32).scalar(), Scalar::F32);
    }

    #[test]
    fn refused_parameters_name_the_configuration_and_the_parameter() {
        let cfg = Config::default();
        let sys = system_config(SensorSet::Mid, System::TwoStage, Some(1.5));
        let mut p = controller_params(&sys);
        p.horizon = -1.0;
        let e = Harness::with_params(&cfg, sys, p).unwrap_err();
        assert_eq!(
            e.to_string(),
            "controller parameters for mid - 1.5 s are refused"
        );
        let source = std::error::Error::source(&e).expect("the controller's reason");
        assert_eq!(source.to_string(), "horizon outside (0, 10] s");
    }
}
