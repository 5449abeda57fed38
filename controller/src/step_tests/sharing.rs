//! The many-configuration step ([`crate::perception`]): one perception shared by controllers
//! of one key gives each of them exactly (bit for bit: outputs and state) what its own step
//! gives, in `f32` and in fixed point; a controller of another key, or in the stop-aware mode,
//! steps by itself and still gets its own step's result.

use super::*;
use crate::params::StageParams;
use crate::perception::step_all;
use crate::scalar::Real;

/// Cycles of one scenario: 3.5 s, through the crash time and a standstill.
const CYCLES: usize = 350;

/// A car crossing the ego's path, known over V2X from the start and by the sensors from
/// `sensor_from`; the ego stops at `stop_at`. `flags` disturb single cycles (timeouts, a
/// NaN ego, the driver, a stale report), `noise` adds other objects for a while.
#[derive(Clone, Debug)]
struct Scenario {
    v_ego: f32,
    v_opp: f32,
    /// When the two would meet (s).
    t_crash: f32,
    lateral: f32,
    /// The V2X report's error: position (m, north), velocity (m/s, north).
    v2x_error: (f32, f32),
    accel: f32,
    sensor_from: usize,
    stop_at: usize,
    flags: Vec<u8>,
    noise: Vec<((V2xObject, i64), usize, bool)>,
}

impl Scenario {
    /// The wire inputs of cycle `k`.
    fn inputs(&self, k: usize) -> Inputs {
        let now = ms(k as i64 * CYCLE_MS);
        let t = k as f32 * 0.01;
        let f = self.flags.get(k).copied().unwrap_or(0);
        let mut ego = ego_north(-self.v_ego * (self.t_crash - t), self.v_ego);
        if k >= self.stop_at {
            ego.speed = 0.0;
        } else {
            ego.accel = self.accel;
        }
        if f % 37 == 2 {
            ego.speed = f32::NAN;
        }
        let opp = Vec2::new(self.v_opp * (self.t_crash - t) + self.lateral, 0.0);
        let vel = Vec2::new(-self.v_opp, 0.0);
        let stamp = match f % 47 {
            5 => ms(k as i64 * CYCLE_MS - 2000),
            6 => Instant::from_micros(now.micros() + 5000),
            _ => now,
        };
        let (dp, dv) = self.v2x_error;
        let reported = (opp + Vec2::new(0.0, dp), vel + Vec2::new(0.0, dv));
        let mut v2x = vec![v2x_at(9, stamp, reported.0, reported.1)];
        let mut sensor = Vec::new();
        if k >= self.sensor_from {
            sensor.push(sensor_at(4, now, &ego, opp, vel));
        }
        for ((o, age), from, by_sensor) in &self.noise {
            if (*from..from + 40).contains(&k) {
                let stamp = ms(k as i64 * CYCLE_MS - age);
                let o = V2xObject {
                    timestamp: stamp,
                    ..*o
                };
                if *by_sensor {
                    sensor.push(sensor_at(o.id + 20, stamp, &ego, o.position, o.velocity));
                } else {
                    v2x.push(o);
                }
            }
        }
        let mut i = inputs(ego, &v2x, &sensor);
        i.timeouts.sensor = f % 29 == 0;
        i.timeouts.v2x = f % 31 == 1;
        if f % 41 == 3 {
            i.driver.accelerator = 0.5;
        }
        if f % 43 == 4 {
            i.driver.steering_wheel_rate = f32::NAN;
        }
        i
    }
}

prop_compose! {
    fn scenario()(v_ego in 5.0f32..20.0, v_opp in 3.0f32..12.0, t_crash in 1.5f32..3.0,
                  lateral in -3.0f32..3.0, v2x_error in (0.0f32..2.4, 0.0f32..2.9),
                  accel in prop_oneof![Just(0.0f32), Just(-4.0), Just(-9.0)],
                  sensor_from in 0usize..300, stop_at in 200usize..400,
                  flags in proptest::collection::vec(any::<u8>(), CYCLES),
                  noise in proptest::collection::vec((any_v2x(), 0usize..CYCLES, any::<bool>()), 0..4))
                  -> Scenario {
        Scenario { v_ego, v_opp, t_crash, lateral, v2x_error, accel, sensor_from, stop_at, flags,
                   noise }
    }
}

prop_compose! {
    /// A configuration: the decision's own parameters drawn (stage thresholds, availability,
    /// decelerations, jerk, delay, override, hold and fail-safe times), the perception's the
    /// defaults.
    fn decision_params()((partial_on, aeb_on) in (prop_oneof![4 => Just(true), 1 => Just(false)],
                                                   prop_oneof![5 => Just(true), 1 => Just(false)]),
                         (t1, t2) in (0.5f32..2.0, 0.5f32..2.0),
                         (d1, d2, jerk, delay) in (2.0f32..6.0, 6.0f32..10.0, 20.0f32..60.0, 0.0f32..0.3),
                         (acc, rate) in (0.05f32..0.9, 1.0f32..10.0),
                         (release, hold, still) in (0.0f32..1.0, 0.0f32..2.0, 0.0f32..0.5),
                         (lost, response, share) in (0.0f32..4.0, 0.1f32..1.0, 0.05f32..1.0),
                         (cycle, tolerance) in (prop_oneof![Just(0.01f32), Just(0.02)],
                                                prop_oneof![Just(1.0e-6f32), Just(0.0)]))
                         -> Params {
        let stage = |enabled, ttc_threshold, decel| StageParams {
            enabled, ttc_threshold, decel, jerk, application_delay: delay,
        };
        let mut p = Params {
            partial: stage(partial_on, t1, d1),
            emergency: stage(aeb_on, t2, d2),
            cycle_time: cycle,
            ttc_tolerance: tolerance,
            override_accelerator: acc,
            override_steering_rate: rate,
            release_after_threat_absent: release,
            standstill_hold: hold,
            standstill_speed: still,
            ..Params::default()
        };
        p.fail_safe.lost_input_hold = lost;
        p.fail_safe.actuator_response_time = response;
        p.fail_safe.actuator_min_share = share;
        p
    }
}

/// The changes of a perception parameter (each changes the key, and what the scenarios'
/// inputs show), and the stop-aware mode (no key) where it is built.
const PERCEPTION_CHANGES: [fn(&mut Params); 8] = [
    |p| p.horizon = 2.0,
    |p| p.max_object_age = 0.15,
    |p| p.max_future_skew = 0.01,
    |p| p.association_gate_position = 1.0,
    |p| p.association_gate_velocity = 1.0,
    |p| p.ego_length = 4.0,
    |p| p.ego_width = 2.0,
    |p| p.stop_aware.enabled = cfg!(feature = "stop-aware"),
];

prop_compose! {
    /// Two to four configurations; one in three also changes a perception parameter. Their
    /// stages move as they drew, or (as in the paper's Table V: the same stopping distances,
    /// thresholds and availability their own) as the first one's, or only decelerate like it
    /// (`motion` 2), or also jerk like it (3).
    fn configurations()(params in proptest::collection::vec(
                            (decision_params(), prop_oneof![
                                2 => Just(None),
                                1 => (0..PERCEPTION_CHANGES.len()).prop_map(Some)]),
                            2..=4),
                        motion in 0u8..4) -> Vec<Params> {
        let first = params[0].0;
        params.into_iter().map(|(mut p, change)| {
            let like = |s: StageParams, f: StageParams| StageParams {
                decel: f.decel,
                jerk: if motion != 2 { f.jerk } else { s.jerk },
                application_delay: if motion == 1 { f.application_delay } else { s.application_delay },
                ..s
            };
            if motion != 0 {
                p.partial = like(p.partial, first.partial);
                p.emergency = like(p.emergency, first.emergency);
            }
            if let Some(f) = change.and_then(|i| PERCEPTION_CHANGES.get(i)) {
                f(&mut p);
            }
            p
        }).collect()
    }
}

/// Per configuration: whether it shares the first one's perception.
fn sharers<S: Real>(ctls: &[Controller<S>]) -> Vec<bool> {
    let first = ctls.first().and_then(Controller::sharing_key);
    ctls.iter()
        .map(|c| first.is_some() && c.sharing_key() == first)
        .collect()
}

/// Steps `params`' controllers through `s`, once each on its own and once on the first
/// one's perception; every output and state must be the same (their `Debug`, which shows
/// every bit but a NaN's payload). Returns the shared steps and the brake levels seen.
fn f32_shared_equals_alone(
    params: &[Params],
    s: &Scenario,
) -> Result<(usize, [usize; 3]), TestCaseError> {
    let make = || -> Vec<Controller> {
        params
            .iter()
            .map(|p| Controller::new(p.validate().unwrap()))
            .collect()
    };
    let (mut shared, mut alone) = (make(), make());
    let sharing = sharers(&shared);
    let (mut steps, mut levels) = (0, [0; 3]);
    for k in 0..CYCLES {
        let now = ms(k as i64 * CYCLE_MS);
        let wire = s.inputs(k);
        let perception = shared[0].perceive(now, &wire);
        for ((a, b), &shares) in shared.iter_mut().zip(alone.iter_mut()).zip(&sharing) {
            prop_assert_eq!(a.shares(&perception), shares);
            steps += usize::from(shares);
            let x = a.step_perceived(&perception);
            let y = b.step(now, &wire);
            prop_assert_eq!(format!("{x:?}"), format!("{y:?}"), "cycle {}", k);
            prop_assert_eq!(format!("{a:?}"), format!("{b:?}"), "cycle {}", k);
            levels[x.request.level as usize] += 1;
        }
    }
    Ok((steps, levels))
}

/// [`f32_shared_equals_alone`] through the `f32` boundary (`perceive_checked` against
/// `step_f32`), in the scalar `S`.
fn checked_shared_equals_alone<S: Real>(
    params: &[Params],
    s: &Scenario,
) -> Result<usize, TestCaseError> {
    let make = || -> Vec<Controller<S>> {
        params
            .iter()
            .map(|p| Controller::new(p.validate().unwrap()))
            .collect()
    };
    let (mut shared, mut alone) = (make(), make());
    let sharing = sharers(&shared);
    let mut steps = 0;
    for k in 0..CYCLES {
        let now = ms(k as i64 * CYCLE_MS);
        let wire = s.inputs(k);
        let checked = CheckedInputs::<S>::from_f32(&wire);
        let perception = shared[0].perceive_checked(now, &checked);
        for ((a, b), &shares) in shared.iter_mut().zip(alone.iter_mut()).zip(&sharing) {
            prop_assert_eq!(a.shares(&perception), shares);
            steps += usize::from(shares);
            let x = a.step_perceived(&perception);
            let y = b.step_f32(now, &wire);
            prop_assert_eq!(format!("{x:?}"), format!("{y:?}"), "cycle {}", k);
            prop_assert_eq!(format!("{a:?}"), format!("{b:?}"), "cycle {}", k);
        }
    }
    Ok(steps)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    /// Configurations of one key decide on one perception exactly as each alone; one of
    /// another key (or stop-aware) falls back to its own step, exactly too.
    #[test]
    fn a_shared_perception_gives_every_controller_its_own_step(
        params in configurations(), s in scenario(),
    ) {
        let (steps, _) = f32_shared_equals_alone(&params, &s)?;
        let keys = sharers(&params.iter().map(|p| Controller::<f32>::new(p.validate().unwrap()))
            .collect::<Vec<_>>()).iter().filter(|&&b| b).count();
        prop_assert_eq!(steps, keys * CYCLES);
    }

    /// The same at the `f32` boundary (`perceive_checked`, `step_f32`), in `f32`.
    #[test]
    fn a_shared_checked_perception_gives_every_controller_its_own_step(
        params in configurations(), s in scenario(),
    ) {
        checked_shared_equals_alone::<f32>(&params, &s)?;
    }
}

#[cfg(feature = "fixed")]
proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    /// The same in fixed point, on wire inputs converted once.
    #[test]
    fn a_shared_perception_gives_every_fixed_point_controller_its_own_step(
        params in configurations(), s in scenario(),
    ) {
        checked_shared_equals_alone::<crate::scalar::Fixed>(&params, &s)?;
    }
}

/// The scenario of the properties brakes in both stages, and the four configurations of one
/// sensor set in the paper's Table V (the AEB, the 2-stage system at three thresholds) share
/// every step.
#[test]
fn table_v_configurations_share_every_step_and_brake_as_alone() {
    let s = Scenario {
        v_ego: 12.0,
        v_opp: 9.0,
        t_crash: 3.0,
        lateral: 0.0,
        v2x_error: (0.0, 0.0),
        accel: 0.0,
        sensor_from: 240,
        stop_at: 330,
        flags: vec![7; CYCLES],
        noise: Vec::new(),
    };
    let aeb = Params {
        partial: StageParams {
            enabled: false,
            ..StageParams::partial_brake(1.5)
        },
        ..Params::default()
    };
    let two_stage = |t| Params {
        partial: StageParams::partial_brake(t),
        ..Params::default()
    };
    let params = [aeb, two_stage(2.0), two_stage(1.5), two_stage(1.25)];
    let (steps, levels) = f32_shared_equals_alone(&params, &s).unwrap();
    assert_eq!(steps, 4 * CYCLES);
    assert!(
        levels[BrakeLevel::Partial as usize] > 0 && levels[BrakeLevel::Emergency as usize] > 0,
        "both stages exercised: {levels:?}"
    );
}

/// A controller of another key is handed a perception it does not share: it steps by itself.
#[test]
fn another_key_steps_by_itself() {
    let ego = ego_north(0.0, 10.0);
    let car = v2x_at(1, ms(0), standing_car_ahead(&ego, 18.0), Vec2::zero());
    let i = inputs(ego, &[car], &[]);
    let long = controller_with(|_| {});
    let mut short = controller_with(|p| p.horizon = 1.5);
    let perception = long.perceive(ms(0), &i);
    assert!(!short.shares(&perception));
    let out = short.step_perceived(&perception);
    // Its own horizon: the crash 1.8 s ahead is beyond it (not for the perception's).
    assert!(!out.diagnostics.partial.threat);
    assert_eq!(out, controller_with(|p| p.horizon = 1.5).step(ms(0), &i));
    let mut same = controller_with(|_| {});
    assert!(same.step_perceived(&perception).diagnostics.partial.threat);
}

/// `step_all` perceives once per run of one key, and gives each controller its own step.
#[test]
fn step_all_perceives_once_per_run_of_a_key() {
    let ego = ego_north(0.0, 10.0);
    let pos = standing_car_ahead(&ego, 12.0);
    let i = inputs(
        ego,
        &[v2x_at(1, ms(0), pos, Vec2::zero())],
        &[sensor_at(2, ms(0), &ego, pos, Vec2::zero())],
    );
    let params = [
        |_: &mut Params| {},
        |p: &mut Params| p.partial.ttc_threshold = 2.0,
        |p: &mut Params| p.ego_width = 2.0,
        |p: &mut Params| p.ego_width = 2.0,
        |_: &mut Params| {},
    ];
    let mut ctls: Vec<Controller> = params.iter().map(|f| controller_with(f)).collect();
    let mut outs = Vec::new();
    let made = step_all(&mut ctls, ms(0), &i, |k, o| outs.push((k, *o)));
    assert_eq!(made, 3);
    assert_eq!(outs.len(), 5);
    for ((k, out), f) in outs.iter().zip(params.iter()) {
        assert_eq!(*out, controller_with(f).step(ms(0), &i), "controller {k}");
    }
    assert_eq!(outs[1].1.request.level, BrakeLevel::Partial);
}

/// A busy cycle: V2X and sensor objects, some associated, one stale, one NaN, more than the
/// track list holds.
fn busy_inputs() -> Inputs {
    let ego = ego_north(0.0, 12.0);
    let mut v2x = Vec::new();
    let mut sensor = Vec::new();
    for k in 0..MAX_V2X_OBJECTS {
        let pos = Vec2::new(-10.0 + 3.0 * k as f32, 8.0 + 4.0 * k as f32);
        let vel = Vec2::new(if k % 2 == 0 { 6.0 } else { -6.0 }, 0.0);
        v2x.push(v2x_at(
            k as u16 + 1,
            ms(1000 - 100 * (k as i64 % 3)),
            pos,
            vel,
        ));
        if k % 3 == 0 {
            let near = pos + Vec2::new(0.5, 0.5);
            sensor.push(sensor_at(k as u16 + 50, ms(980), &ego, near, vel));
        }
    }
    sensor.push(sensor_at(
        90,
        ms(500),
        &ego,
        Vec2::new(1.0, 20.0),
        Vec2::zero(),
    ));
    v2x[7].position.x = f32::NAN;
    inputs(ego, &v2x, &sensor)
}

/// The key is exactly the perception's parameters: each of them changes it, and none of the
/// others does — nor does any of the others change what is perceived.
#[test]
fn the_key_holds_exactly_the_perception_parameters() {
    // Destructured whole: a parameter added later must be placed on one side here.
    let Params {
        partial: _,
        emergency: _,
        cycle_time: _,
        horizon: _,
        ttc_tolerance: _,
        ego_length: _,
        ego_width: _,
        max_object_age: _,
        max_future_skew: _,
        association_gate_position: _,
        association_gate_velocity: _,
        override_accelerator: _,
        override_steering_rate: _,
        release_after_threat_absent: _,
        standstill_speed: _,
        standstill_hold: _,
        stop_aware: _,
        fail_safe: _,
    } = Params::default();
    let decision_only: [fn(&mut Params); 19] = [
        |p| p.partial.enabled = false,
        |p| p.partial.ttc_threshold = 2.0,
        |p| p.partial.decel = 3.0,
        |p| p.partial.jerk = 30.0,
        |p| p.partial.application_delay = 0.2,
        |p| p.emergency.enabled = false,
        |p| p.emergency.ttc_threshold = 1.0,
        |p| p.emergency.decel = 8.0,
        |p| p.cycle_time = 0.02,
        |p| p.ttc_tolerance = 0.0,
        |p| p.override_accelerator = 0.3,
        |p| p.override_steering_rate = 2.0,
        |p| p.release_after_threat_absent = 0.2,
        |p| p.standstill_speed = 0.2,
        |p| p.standstill_hold = 2.0,
        |p| p.stop_aware.min_decel = 2.0,
        |p| p.fail_safe.lost_input_hold = 1.0,
        |p| p.fail_safe.actuator_response_time = 0.2,
        |p| p.fail_safe.actuator_min_share = 0.5,
    ];
    let i = busy_inputs();
    // What is found, but the perceiving controller's own stopping distances (which a
    // controller of other stage motions does not take, `Found::stop_of`).
    let found = |ctl: &Controller| {
        let mut found = ctl.perceive(ms(1000), &i).found().clone();
        assert_eq!(found.tracks.len(), MAX_TRACKS);
        found.stops = [None, None];
        format!("{found:?}")
    };
    let base = controller_with(|_| {});
    assert!(found(&base).contains("ttc: Some("));
    for f in decision_only {
        let other = controller_with(f);
        assert_eq!(other.sharing_key(), base.sharing_key());
        assert_eq!(found(&other), found(&base));
    }
    for f in &PERCEPTION_CHANGES[..7] {
        assert_ne!(controller_with(f).sharing_key(), base.sharing_key());
    }
    #[cfg(feature = "stop-aware")]
    assert_eq!(
        controller_with(|p| p.stop_aware.enabled = true).sharing_key(),
        None
    );
}
