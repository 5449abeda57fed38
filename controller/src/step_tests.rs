//! Tests of the whole step: triggering, hold and release, override, bad input.

use crate::geometry::Vec2;
use crate::io::*;
use crate::manager::Phase;
use crate::params::Params;
use crate::time::Instant;
use crate::{Controller, MAX_SENSOR_OBJECTS, MAX_TRACKS, MAX_V2X_OBJECTS};
use proptest::prelude::*;

#[cfg(feature = "stop-aware")]
mod reported;
mod sharing;

const CYCLE_MS: i64 = 10;

fn controller_with(f: impl FnOnce(&mut Params)) -> Controller {
    let mut p = Params::default();
    f(&mut p);
    Controller::new(p.validate().unwrap())
}

fn ms(v: i64) -> Instant {
    Instant::from_millis(v)
}

/// Ego at `y` on the x = 0 line, driving north.
fn ego_north(y: f32, speed: f32) -> EgoState {
    EgoState {
        position: Vec2::new(0.0, y),
        heading: Vec2::new(0.0, 1.0),
        speed,
        ..EgoState::default()
    }
}

/// A car standing across the ego's path with its near side `gap` metres ahead of the ego's front.
fn standing_car_ahead(ego: &EgoState, gap: f32) -> Vec2<f32> {
    Vec2::new(0.0, ego.position.y + 2.3 + gap + 0.9)
}

fn v2x_at(id: u16, stamp: Instant, position: Vec2<f32>, velocity: Vec2<f32>) -> V2xObject {
    V2xObject {
        id,
        timestamp: stamp,
        position,
        velocity,
        length: 4.6,
        width: 1.8,
        class: ObjectClass::Car,
        motion: Default::default(),
        confidence: Default::default(),
        origin: Default::default(),
    }
}

/// A sensor object at a local position, converted to the ego frame of an ego heading north.
fn sensor_at(
    id: u16,
    stamp: Instant,
    ego: &EgoState,
    position: Vec2<f32>,
    velocity: Vec2<f32>,
) -> SensorObject {
    let rel = position - ego.position;
    let rel_v = velocity - ego.velocity();
    // Ego frame for heading north: x forward = north, y left = west.
    SensorObject {
        id,
        timestamp: stamp,
        position: Vec2::new(rel.y, -rel.x),
        velocity: Vec2::new(rel_v.y, -rel_v.x),
        length: 4.6,
        width: 1.8,
        class: ObjectClass::Car,
        accel: None,
        existence: None,
    }
}

fn inputs(ego: EgoState, v2x: &[V2xObject], sensor: &[SensorObject]) -> Inputs {
    let mut i = Inputs {
        ego,
        ..Inputs::default()
    };
    for o in v2x {
        i.v2x.push(*o).unwrap();
    }
    for o in sensor {
        i.sensor.push(*o).unwrap();
    }
    i
}

// --- triggering -------------------------------------------------------------------------------

#[test]
fn partial_brake_fires_from_a_v2x_only_object() {
    let mut ctl = controller_with(|_| {});
    let ego = ego_north(0.0, 10.0);
    let car = v2x_at(1, ms(0), standing_car_ahead(&ego, 12.0), Vec2::zero());
    let out = ctl.step(ms(0), &inputs(ego, &[car], &[]));
    assert_eq!(
        out.request,
        BrakeRequest {
            level: BrakeLevel::Partial,
            target_decel: 4.0,
            jerk: 45.0
        }
    );
    let crit = out.diagnostics.critical.unwrap();
    assert_eq!(
        (crit.id, crit.sources),
        (
            1,
            Sources {
                v2x: true,
                sensor: false
            }
        )
    );
    assert!((crit.ttc - 1.2).abs() < 1e-5);
    assert!((crit.x_crash - 12.0).abs() < 1e-4);
    let partial = out.diagnostics.partial;
    assert!(partial.triggered && partial.threat && partial.active);
    assert!(partial.ttc_condition && partial.distance_condition);
    assert!(
        (partial.x_stop - 14.1431).abs() < 1e-3,
        "{}",
        partial.x_stop
    );
    assert!(!out.diagnostics.emergency.threat && !out.diagnostics.emergency.triggered);
}

#[test]
fn a_braking_stage_never_would_idle_even_on_an_empty_scene() {
    for (sensor, level) in [(false, BrakeLevel::Partial), (true, BrakeLevel::Emergency)] {
        // The AEB alone (stage 1 off) when the sensor sees it: each phase is checked.
        let mut ctl = controller_with(|p| p.partial.enabled = !sensor);
        let ego = ego_north(0.0, 10.0);
        let pos = standing_car_ahead(&ego, 5.0);
        let i = if sensor {
            inputs(ego, &[], &[sensor_at(5, ms(0), &ego, pos, Vec2::zero())])
        } else {
            inputs(ego, &[v2x_at(1, ms(0), pos, Vec2::zero())], &[])
        };
        assert_eq!(ctl.step(ms(0), &i).request.level, level);
        let empty = inputs(ego, &[], &[]);
        assert!(!ctl.would_idle(&empty), "{level:?} is braking");
        assert_eq!(ctl.step(ms(10), &empty).request.level, level, "held");
    }
}

#[test]
fn aeb_fires_from_a_sensor_object_and_overrides_a_running_partial_brake() {
    let mut ctl = controller_with(|p| p.partial.ttc_threshold = 2.0);
    // 10 m/s, car 14 m ahead: stage 1 (x_stop 14.1 m, TTC 1.4 s) fires, stage 2 (x_stop 7.7 m) not.
    let mut ego = ego_north(0.0, 10.0);
    let pos = standing_car_ahead(&ego, 14.0);
    let out = ctl.step(
        ms(0),
        &inputs(ego, &[v2x_at(1, ms(0), pos, Vec2::zero())], &[]),
    );
    assert_eq!(out.request.level, BrakeLevel::Partial);
    // 0.7 s later the sensors see it 7 m ahead: the AEB takes over.
    ego.position.y += 7.0;
    let now = ms(700);
    let sensor = sensor_at(5, now, &ego, pos, Vec2::zero());
    let out = ctl.step(
        now,
        &inputs(ego, &[v2x_at(1, now, pos, Vec2::zero())], &[sensor]),
    );
    assert_eq!(
        out.request,
        BrakeRequest {
            level: BrakeLevel::Emergency,
            target_decel: 9.0,
            jerk: 45.0
        }
    );
    assert!(
        out.diagnostics.partial.active,
        "stage 1 keeps running underneath"
    );
    let crit = out.diagnostics.critical.unwrap();
    assert_eq!(
        (crit.id, crit.sources),
        (
            5,
            Sources {
                v2x: true,
                sensor: true
            }
        ),
        "fused track"
    );
}

#[test]
fn ttc_exactly_at_the_threshold_triggers() {
    // Stage 1 with T̄ = 1.25 s at 10 m/s: gap 12.5 m gives TTC = 1.25 s; x_stop (14.1 m) allows.
    let fires = |gap: f32| {
        let mut ctl = controller_with(|p| p.partial.ttc_threshold = 1.25);
        let ego = ego_north(0.0, 10.0);
        let out = ctl.step(
            ms(0),
            &inputs(
                ego,
                &[v2x_at(
                    1,
                    ms(0),
                    standing_car_ahead(&ego, gap),
                    Vec2::zero(),
                )],
                &[],
            ),
        );
        assert!(out.diagnostics.partial.distance_condition);
        out.diagnostics.partial.triggered
    };
    assert!(fires(12.5), "TTC = T̄ is inclusive");
    assert!(!fires(12.51), "TTC 1.251 s > T̄");
}

/// Drives the ego at constant speed towards a standing car seen by the sensors, and returns the
/// time of the first AEB request.
fn first_aeb_trigger_ms(gap0: f32, speed: f32) -> i64 {
    let mut ctl = controller_with(|p| p.partial.enabled = false);
    let ego0 = ego_north(0.0, speed);
    // A standing sensor object has no heading of its own: it is taken as parallel to the ego.
    let car = Vec2::new(0.0, 2.3 + gap0 + 2.3);
    for k in 0..500 {
        let now = ms(k * CYCLE_MS);
        let mut ego = ego0;
        ego.position.y += speed * (k * CYCLE_MS) as f32 / 1000.0;
        let out = ctl.step(
            now,
            &inputs(ego, &[], &[sensor_at(1, now, &ego, car, Vec2::zero())]),
        );
        if out.request.level == BrakeLevel::Emergency {
            return k * CYCLE_MS;
        }
    }
    panic!("the AEB never fired");
}

#[test]
fn sampled_decision_triggers_in_the_cycle_before_the_last_moment() {
    // At 15 m/s the AEB needs x_stop = 15.785 m. The last moment to stop short is when the gap
    // equals x_stop; put it 4 ms after a cycle boundary (t* = 0.104 s). Checked literally the
    // condition would first hold at 0.11 s, too late; anticipating one cycle it holds at 0.10 s.
    let speed = 15.0;
    let x_stop = crate::decision::stopping_distance(speed, 9.0, 45.0, 0.12);
    assert!((x_stop - 15.785).abs() < 1e-3);
    let t_star = 0.104;
    let gap0 = x_stop + speed * t_star;
    assert_eq!(first_aeb_trigger_ms(gap0, speed), 100);
    // Falling just before a boundary (t* = 0.099 s) it triggers at 0.09 s.
    assert_eq!(first_aeb_trigger_ms(x_stop + speed * 0.099, speed), 90);
}

// --- hold, release, override ------------------------------------------------------------------

#[test]
fn brake_holds_while_the_threat_lasts_and_releases_half_a_second_after_it() {
    let mut ctl = controller_with(|_| {});
    let ego = ego_north(0.0, 10.0);
    let car = v2x_at(1, ms(0), standing_car_ahead(&ego, 12.0), Vec2::zero());
    assert_eq!(
        ctl.step(ms(0), &inputs(ego, &[car], &[])).request.level,
        BrakeLevel::Partial
    );
    // Threat gone (the object vanished): held for 0.5 s.
    for k in 1..50 {
        let out = ctl.step(ms(k * CYCLE_MS), &inputs(ego, &[], &[]));
        assert_eq!(
            out.request.level,
            BrakeLevel::Partial,
            "released early at {k}"
        );
    }
    assert_eq!(
        ctl.step(ms(500), &inputs(ego, &[], &[])).request.level,
        BrakeLevel::None
    );
}

#[test]
fn standstill_holds_one_second_then_releases() {
    let mut ctl = controller_with(|_| {});
    let ego = ego_north(0.0, 10.0);
    let pos = standing_car_ahead(&ego, 12.0);
    assert_eq!(
        ctl.step(
            ms(0),
            &inputs(ego, &[v2x_at(1, ms(0), pos, Vec2::zero())], &[])
        )
        .request
        .level,
        BrakeLevel::Partial
    );
    let stopped = ego_north(9.0, 0.0);
    let at = |t: i64| inputs(stopped, &[v2x_at(1, ms(t), pos, Vec2::zero())], &[]);
    assert_eq!(
        ctl.step(ms(2000), &at(2000)).request.level,
        BrakeLevel::Partial
    );
    assert_eq!(ctl.phases().0, Phase::StandstillHold { since: ms(2000) });
    assert_eq!(
        ctl.step(ms(2990), &at(2990)).request.level,
        BrakeLevel::Partial
    );
    assert_eq!(
        ctl.step(ms(3000), &at(3000)).request.level,
        BrakeLevel::None
    );
    assert_eq!(
        ctl.step(ms(3010), &at(3010)).request.level,
        BrakeLevel::None,
        "stays released at standstill"
    );
}

#[test]
fn accelerator_or_evasive_steering_cancels_stage_1_but_not_the_aeb() {
    for driver in [
        DriverInputs {
            accelerator: 0.5,
            ..DriverInputs::default()
        },
        DriverInputs {
            steering_wheel_rate: 4.0,
            ..DriverInputs::default()
        },
    ] {
        let mut ctl = controller_with(|_| {});
        let ego = ego_north(0.0, 10.0);
        let pos = standing_car_ahead(&ego, 12.0);
        let v2x = [v2x_at(1, ms(0), pos, Vec2::zero())];
        assert_eq!(
            ctl.step(ms(0), &inputs(ego, &v2x, &[])).request.level,
            BrakeLevel::Partial
        );
        let mut i = inputs(ego, &v2x, &[]);
        i.driver = driver;
        let out = ctl.step(ms(10), &i);
        assert!(out.diagnostics.driver_override);
        assert_eq!(out.request.level, BrakeLevel::None);
        // Pedal released, threat still there: stage 1 stays cancelled.
        assert_eq!(
            ctl.step(ms(20), &inputs(ego, &v2x, &[])).request.level,
            BrakeLevel::None
        );
        // The AEB is not the driver's to cancel.
        let near = ego_north(0.0, 10.0);
        let pos = standing_car_ahead(&near, 5.0);
        let mut i = inputs(near, &[], &[sensor_at(2, ms(30), &near, pos, Vec2::zero())]);
        i.driver = driver;
        assert_eq!(ctl.step(ms(30), &i).request.level, BrakeLevel::Emergency);
    }
}

// --- bad input --------------------------------------------------------------------------------

/// One step with a single threatening object altered by `bad`; returns the outputs.
fn step_with_bad_v2x(bad: impl Fn(&mut V2xObject)) -> Outputs {
    let mut ctl = controller_with(|_| {});
    let ego = ego_north(0.0, 10.0);
    let mut car = v2x_at(1, ms(1000), standing_car_ahead(&ego, 12.0), Vec2::zero());
    bad(&mut car);
    ctl.step(ms(1000), &inputs(ego, &[car], &[]))
}

fn step_with_bad_sensor(bad: impl Fn(&mut SensorObject)) -> Outputs {
    let mut ctl = controller_with(|_| {});
    let ego = ego_north(0.0, 10.0);
    let mut obj = sensor_at(
        1,
        ms(1000),
        &ego,
        standing_car_ahead(&ego, 5.0),
        Vec2::zero(),
    );
    bad(&mut obj);
    ctl.step(ms(1000), &inputs(ego, &[], &[obj]))
}

fn assert_rejected(out: &Outputs, counter: fn(&Counters) -> u32) {
    assert_eq!(out.request.level, BrakeLevel::None);
    assert_eq!(out.diagnostics.critical, None);
    assert_eq!(counter(&out.diagnostics.counters), 1);
    assert_eq!(out.diagnostics.counters.total_rejected(), 1);
}

#[test]
fn the_unaltered_fixtures_do_brake() {
    assert_eq!(step_with_bad_v2x(|_| {}).request.level, BrakeLevel::Partial);
    assert_eq!(
        step_with_bad_sensor(|_| {}).request.level,
        BrakeLevel::Emergency
    );
}

#[test]
fn non_finite_objects_are_rejected_and_counted() {
    assert_rejected(&step_with_bad_v2x(|o| o.position.x = f32::NAN), |c| {
        c.non_finite
    });
    assert_rejected(&step_with_bad_v2x(|o| o.velocity.y = f32::INFINITY), |c| {
        c.non_finite
    });
    assert_rejected(&step_with_bad_sensor(|o| o.width = f32::NAN), |c| {
        c.non_finite
    });
    assert_rejected(
        &step_with_bad_sensor(|o| o.position.y = f32::NEG_INFINITY),
        |c| c.non_finite,
    );
}

#[test]
fn out_of_range_objects_are_rejected_and_counted() {
    assert_rejected(&step_with_bad_v2x(|o| o.length = 0.0), |c| c.out_of_range);
    assert_rejected(&step_with_bad_v2x(|o| o.width = 7.0), |c| c.out_of_range);
    assert_rejected(&step_with_bad_v2x(|o| o.velocity.x = 150.0), |c| {
        c.out_of_range
    });
    assert_rejected(&step_with_bad_v2x(|o| o.position.y = 2.0e4), |c| {
        c.out_of_range
    });
    assert_rejected(&step_with_bad_sensor(|o| o.position.x = 400.0), |c| {
        c.out_of_range
    });
    assert_rejected(&step_with_bad_sensor(|o| o.length = -4.6), |c| {
        c.out_of_range
    });
}

#[test]
fn stale_and_future_objects_are_rejected_and_counted() {
    assert_rejected(&step_with_bad_v2x(|o| o.timestamp = ms(-1)), |c| c.stale);
    assert_rejected(&step_with_bad_sensor(|o| o.timestamp = ms(-1)), |c| c.stale);
    assert_rejected(&step_with_bad_v2x(|o| o.timestamp = ms(1002)), |c| c.future);
    // A timestamp within the skew tolerance is fine.
    assert_eq!(
        step_with_bad_v2x(|o| o.timestamp = Instant::from_micros(1_000_500))
            .request
            .level,
        BrakeLevel::Partial
    );
}

#[test]
fn duplicate_ids_reject_every_object_sharing_the_id() {
    let mut ctl = controller_with(|_| {});
    let ego = ego_north(0.0, 10.0);
    let a = v2x_at(3, ms(0), standing_car_ahead(&ego, 12.0), Vec2::zero());
    let b = v2x_at(3, ms(0), Vec2::new(30.0, 30.0), Vec2::zero());
    let out = ctl.step(ms(0), &inputs(ego, &[a, b], &[]));
    assert_eq!(out.request.level, BrakeLevel::None);
    assert_eq!(out.diagnostics.counters.duplicate_id, 2);
    assert_eq!(out.diagnostics.tracks, 0);
}

#[test]
fn invalid_ego_state_blocks_triggering_and_is_counted() {
    for bad in [
        |e: &mut EgoState| e.speed = f32::NAN,
        |e: &mut EgoState| e.speed = -1.0,
        |e: &mut EgoState| e.heading = Vec2::new(0.0, 0.5),
        |e: &mut EgoState| e.accel = 100.0,
    ] {
        let mut ctl = controller_with(|_| {});
        let mut ego = ego_north(0.0, 10.0);
        let car = v2x_at(1, ms(0), standing_car_ahead(&ego, 12.0), Vec2::zero());
        bad(&mut ego);
        let out = ctl.step(ms(0), &inputs(ego, &[car], &[]));
        assert_eq!(out.request.level, BrakeLevel::None);
        assert_eq!(out.diagnostics.counters.ego_invalid, 1);
        assert_eq!(out.diagnostics.critical, None);
    }
}

#[test]
fn implausible_driver_input_is_counted_and_does_not_override() {
    let mut ctl = controller_with(|_| {});
    let ego = ego_north(0.0, 10.0);
    let mut i = inputs(
        ego,
        &[v2x_at(
            1,
            ms(0),
            standing_car_ahead(&ego, 12.0),
            Vec2::zero(),
        )],
        &[],
    );
    i.driver.accelerator = 7.0;
    let out = ctl.step(ms(0), &i);
    assert_eq!(out.request.level, BrakeLevel::Partial);
    assert_eq!(out.diagnostics.counters.driver_invalid, 1);
    assert!(!out.diagnostics.driver_override);
}

#[test]
fn full_lists_keep_the_nearest_objects_and_count_the_rest() {
    let mut ctl = controller_with(|_| {});
    let ego = ego_north(0.0, 10.0);
    // 8 far sensor objects and 8 V2X objects, one of them the near threat: 16 candidates for 8
    // tracks. The far ones beyond it go, the threat stays.
    let far: heapless::Vec<SensorObject, MAX_SENSOR_OBJECTS> = (0..MAX_SENSOR_OBJECTS as u16)
        .map(|k| {
            sensor_at(
                k,
                ms(0),
                &ego,
                Vec2::new(-40.0 - f32::from(k), 60.0),
                Vec2::zero(),
            )
        })
        .collect();
    let mut v2x: heapless::Vec<V2xObject, MAX_V2X_OBJECTS> = (0..MAX_V2X_OBJECTS as u16 - 1)
        .map(|k| {
            v2x_at(
                100 + k,
                ms(0),
                Vec2::new(50.0 + f32::from(k), 80.0),
                Vec2::zero(),
            )
        })
        .collect();
    v2x.push(v2x_at(
        200,
        ms(0),
        standing_car_ahead(&ego, 12.0),
        Vec2::zero(),
    ))
    .unwrap();
    let out = ctl.step(
        ms(0),
        &Inputs {
            ego,
            driver: DriverInputs::default(),
            v2x,
            sensor: far,
            timeouts: Default::default(),
        },
    );
    assert_eq!(out.diagnostics.tracks as usize, MAX_TRACKS);
    assert_eq!(out.diagnostics.sensor_objects as usize, MAX_SENSOR_OBJECTS);
    assert_eq!(out.diagnostics.counters.dropped_at_capacity, 8);
    assert_eq!(out.diagnostics.critical.map(|c| c.id), Some(200));
    assert_eq!(out.request.level, BrakeLevel::Partial);
}

#[test]
fn every_ego_bound_is_inclusive_and_checked_on_its_own() {
    let base = ego_north(0.0, 10.0);
    type Edit = fn(&mut EgoState);
    let accepted: [Edit; 12] = [
        |e| e.speed = 0.0,
        |e| e.speed = 100.0,
        |e| e.accel = 30.0,
        |e| e.accel = -30.0,
        |e| e.yaw_rate = 5.0,
        |e| e.yaw_rate = -5.0,
        |e| e.steering_angle = 1.5,
        |e| e.steering_angle = -1.5,
        |e| e.position = Vec2::new(10_000.0, -10_000.0),
        |e| e.position = Vec2::new(-10_000.0, 10_000.0),
        |e| e.heading = Vec2::new(0.0, 0.95),
        |e| e.heading = Vec2::new(0.0, 1.05),
    ];
    for (k, edit) in accepted.iter().enumerate() {
        let mut e = base;
        edit(&mut e);
        let valid = crate::valid_ego(&e).unwrap_or_else(|| panic!("case {k} rejected"));
        assert!(
            (valid.heading.y - 1.0).abs() < 1e-6,
            "case {k}: heading normalised"
        );
        assert_eq!(valid.heading.x, 0.0);
        assert_eq!((valid.speed, valid.position), (e.speed, e.position));
    }
    let rejected: [Edit; 22] = [
        |e| e.speed = 100.01,
        |e| e.speed = -0.01,
        |e| e.accel = 30.01,
        |e| e.accel = -30.01,
        |e| e.yaw_rate = 5.01,
        |e| e.yaw_rate = -5.01,
        |e| e.steering_angle = 1.51,
        |e| e.steering_angle = -1.51,
        |e| e.position.x = 10_000.5,
        |e| e.position.x = -10_000.5,
        |e| e.position.y = 10_000.5,
        |e| e.position.y = -10_000.5,
        |e| e.heading = Vec2::new(0.0, 0.85),
        |e| e.heading = Vec2::new(0.0, 1.15),
        |e| e.position.x = f32::NAN,
        |e| e.position.y = f32::INFINITY,
        |e| e.heading.x = f32::NAN,
        |e| e.heading.y = f32::NEG_INFINITY,
        |e| e.speed = f32::INFINITY,
        |e| e.accel = f32::NAN,
        |e| e.yaw_rate = f32::NAN,
        |e| e.steering_angle = f32::NAN,
    ];
    for (k, edit) in rejected.iter().enumerate() {
        let mut e = base;
        edit(&mut e);
        assert_eq!(crate::valid_ego(&e), None, "case {k} accepted: {e:?}");
    }
}

#[test]
fn a_heading_of_near_unit_length_is_normalised_before_prediction() {
    let run = |heading: Vec2<f32>| {
        let mut ctl = controller_with(|_| {});
        let ego = EgoState {
            heading,
            ..ego_north(0.0, 10.0)
        };
        let car = v2x_at(1, ms(0), standing_car_ahead(&ego, 12.0), Vec2::zero());
        ctl.step(ms(0), &inputs(ego, &[car], &[]))
            .diagnostics
            .critical
            .unwrap()
    };
    let unit = run(Vec2::new(0.0, 1.0));
    let long = run(Vec2::new(0.0, 1.05));
    assert!((unit.ttc - 1.2).abs() < 1e-5);
    assert!(
        (long.ttc - unit.ttc).abs() < 1e-5,
        "{} vs {}",
        long.ttc,
        unit.ttc
    );
}

#[test]
fn reset_returns_to_the_initial_state_and_clears_the_counters() {
    let mut ctl = controller_with(|_| {});
    let ego = ego_north(0.0, 10.0);
    let car = v2x_at(1, ms(0), standing_car_ahead(&ego, 12.0), Vec2::zero());
    let mut bad = car;
    bad.id = 2;
    bad.length = f32::NAN;
    let out = ctl.step(ms(0), &inputs(ego, &[car, bad], &[]));
    assert_eq!(out.request.level, BrakeLevel::Partial);
    assert_eq!(out.diagnostics.counters.non_finite, 1);
    ctl.reset();
    assert_eq!(ctl.phases(), (Phase::Idle, Phase::Idle));
    let out = ctl.step(ms(10), &inputs(ego, &[], &[]));
    assert_eq!(out.request.level, BrakeLevel::None, "no hold after a reset");
    assert_eq!(out.diagnostics.counters, Counters::default());
}

#[test]
fn the_critical_object_is_the_earliest_crash_of_either_stage() {
    // A V2X-only car 12 m ahead (TTC 1.2 s) and a sensor object farther ahead (TTC 2.2 s): the
    // V2X one is critical.
    let mut ctl = controller_with(|_| {});
    let ego = ego_north(0.0, 10.0);
    let near = v2x_at(1, ms(0), standing_car_ahead(&ego, 12.0), Vec2::zero());
    let far = sensor_at(
        7,
        ms(0),
        &ego,
        Vec2::new(0.0, 2.3 + 22.0 + 2.3),
        Vec2::zero(),
    );
    let out = ctl.step(ms(0), &inputs(ego, &[near], &[far]));
    let crit = out.diagnostics.critical.unwrap();
    assert_eq!(crit.id, 1);
    assert!((crit.ttc - 1.2).abs() < 1e-5);
    assert!(out.diagnostics.emergency.threat);
}

#[test]
fn a_sensor_object_dropped_from_a_full_track_list_can_still_be_critical() {
    // Eight V2X cars nearer than a sensor object fill the track list, so the sensor object's
    // track is the farthest and is dropped; it is still stage 2's and crashes first.
    let mut ctl = controller_with(|_| {});
    let ego = ego_north(0.0, 10.0);
    let mut v2x: heapless::Vec<V2xObject, MAX_V2X_OBJECTS> = (0..MAX_V2X_OBJECTS as u16 - 1)
        .map(|k| {
            v2x_at(
                100 + k,
                ms(0),
                Vec2::new(12.0, 5.0 + 4.0 * f32::from(k)),
                Vec2::zero(),
            )
        })
        .collect();
    // On the path 40 m ahead: a crash, but later than the sensor object's.
    v2x.push(v2x_at(200, ms(0), Vec2::new(0.0, 40.0), Vec2::zero()))
        .unwrap();
    // 60 m ahead, oncoming at 40 m/s: closing at 50 m/s over a 55.4 m gap.
    let oncoming = sensor_at(9, ms(0), &ego, Vec2::new(0.0, 60.0), Vec2::new(0.0, -40.0));
    let out = ctl.step(
        ms(0),
        &Inputs {
            ego,
            driver: DriverInputs::default(),
            v2x,
            sensor: heapless::Vec::from_slice(&[oncoming]).unwrap(),
            timeouts: Default::default(),
        },
    );
    assert_eq!(out.diagnostics.counters.dropped_at_capacity, 1);
    assert_eq!(out.diagnostics.tracks as usize, MAX_TRACKS);
    assert_eq!(out.diagnostics.sensor_objects, 1);
    let crit = out.diagnostics.critical.unwrap();
    assert_eq!(
        (crit.id, crit.sources),
        (
            9,
            Sources {
                v2x: false,
                sensor: true
            }
        )
    );
    assert!((crit.ttc - 55.4 / 50.0).abs() < 1e-4, "{}", crit.ttc);
    assert!(
        (crit.x_crash - 10.0 * 55.4 / 50.0).abs() < 1e-3,
        "{}",
        crit.x_crash
    );
}

// --- properties -------------------------------------------------------------------------------

fn any_f32() -> impl Strategy<Value = f32> {
    prop_oneof![
        8 => -60.0f32..60.0,
        1 => Just(f32::NAN),
        1 => Just(f32::INFINITY),
        1 => any::<f32>(),
    ]
}

prop_compose! {
    fn any_v2x()(id in 0u16..6, age_ms in -5i64..400, px in any_f32(), py in any_f32(),
                 vx in any_f32(), vy in any_f32(), l in 0.5f32..6.0, w in 0.5f32..2.5) -> (V2xObject, i64) {
        (V2xObject { id, timestamp: ms(0), position: Vec2::new(px, py), velocity: Vec2::new(vx, vy),
                     length: l, width: w, class: ObjectClass::Car, motion: Default::default(), confidence: Default::default(), origin: Default::default(), }, age_ms)
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// However V2X objects move, with no sensor object the AEB never threatens nor fires.
    #[test]
    fn aeb_never_fires_from_v2x_only_objects(
        speed in 0.0f32..30.0,
        objs in proptest::collection::vec(any_v2x(), 0..=MAX_V2X_OBJECTS),
        cycles in 1usize..20,
    ) {
        let mut ctl = controller_with(|p| p.partial.ttc_threshold = 2.0);
        for k in 0..cycles as i64 {
            let now = ms(1000 + k * CYCLE_MS);
            let ego = ego_north(speed * k as f32 * 0.01, speed);
            let mut i = inputs(ego, &[], &[]);
            for (o, age) in &objs {
                let _ = i.v2x.push(V2xObject { timestamp: ms(1000 + k * CYCLE_MS - age), ..*o });
            }
            let out = ctl.step(now, &i);
            prop_assert_ne!(out.request.level, BrakeLevel::Emergency);
            prop_assert!(!out.diagnostics.emergency.threat && !out.diagnostics.emergency.triggered);
        }
    }

    /// `would_idle` is the exact condition under which a step changes nothing: whenever it
    /// holds, stepping leaves phases and counters as they were, triggers nothing and requests
    /// `idle_request`. With an object in a list, or a stage braking, it never holds.
    #[test]
    fn a_step_that_would_idle_changes_nothing(
        speed in any_f32(), px in any_f32(), accel in any_f32(), pedal in any_f32(),
        rate in any_f32(),
        (hx, hy) in prop_oneof![3 => Just((0.0f32, 1.0f32)), 1 => (any_f32(), any_f32())],
        warmup in proptest::collection::vec((any_v2x(), any::<bool>()), 0..3),
    ) {
        let mut ctl = controller_with(|p| p.partial.ttc_threshold = 2.0);
        // Some history first: objects may have left counters or a braking stage behind.
        let ego0 = ego_north(0.0, 15.0);
        for (k, ((o, age), by_sensor)) in warmup.iter().enumerate() {
            let now = ms(1000 + k as i64 * CYCLE_MS);
            let stamp = ms(1000 + k as i64 * CYCLE_MS - age);
            let o = V2xObject { timestamp: stamp, ..*o };
            let i = if *by_sensor {
                inputs(ego0, &[], &[sensor_at(o.id, stamp, &ego0, o.position, o.velocity)])
            } else {
                inputs(ego0, &[o], &[])
            };
            ctl.step(now, &i);
        }
        let mut i = inputs(EgoState {
            position: Vec2::new(px, 0.0),
            heading: Vec2::new(hx, hy),
            speed,
            accel,
            ..EgoState::default()
        }, &[], &[]);
        i.driver = DriverInputs { accelerator: pedal.abs().min(1.0), brake_pedal: 0.0, steering_wheel_rate: rate };
        let before = format!("{ctl:?}");
        let idle = ctl.would_idle(&i);
        let request = ctl.idle_request();
        let out = ctl.step(ms(2000), &i);
        if idle {
            prop_assert_eq!(format!("{ctl:?}"), before);
            prop_assert_eq!(out.request, request);
            prop_assert!(!out.diagnostics.partial.triggered && !out.diagnostics.emergency.triggered);
        }
        let car = v2x_at(7, ms(2000), Vec2::new(0.0, 20.0), Vec2::new(0.0, 0.0));
        let seen = sensor_at(8, ms(2000), &ego0, Vec2::new(0.0, 20.0), Vec2::new(0.0, 0.0));
        // Idle phases are not enough: a fault of the step (implausible driver inputs) is
        // still being qualified.
        if ctl.rests() {
            prop_assert!(ctl.phases() == (Phase::Idle, Phase::Idle));
            prop_assert!(ctl.would_idle(&inputs(ego0, &[], &[])));
            prop_assert!(!ctl.would_idle(&inputs(ego0, &[car], &[])));
            prop_assert!(!ctl.would_idle(&inputs(ego0, &[], &[seen])));
        } else {
            prop_assert!(!ctl.would_idle(&inputs(ego0, &[], &[])));
        }
    }

    /// With no objects, a usable ego and a still driver, an idle controller always would idle.
    #[test]
    fn an_empty_scene_would_idle(speed in 0.0f32..60.0, y in -1000.0f32..1000.0) {
        let ctl = controller_with(|_| {});
        prop_assert!(ctl.would_idle(&inputs(ego_north(y, speed), &[], &[])));
    }

    /// Reusing the AEB's predictions for stage 1's sensor tracks gives exactly the evaluation
    /// of predicting every track and object anew (every field, to the last bit).
    #[test]
    fn shared_predictions_give_exactly_the_separate_evaluations(
        v2x in proptest::collection::vec(any_v2x(), 0..=MAX_V2X_OBJECTS),
        sensor in proptest::collection::vec(any_v2x(), 0..=MAX_SENSOR_OBJECTS),
        speed in 0.0f32..30.0,
    ) {
        use crate::decision::*;
        let p = Params::default().validate::<f32>().unwrap();
        let ego = ego_north(0.0, speed);
        let now = ms(1000);
        let v: Vec<V2xObject> = v2x.iter().map(|(o, age)| V2xObject { timestamp: ms(1000 - age), ..*o }).collect();
        // Sensor objects where some V2X objects are, so that tracks associate.
        let s: Vec<SensorObject> = sensor.iter().map(|(o, age)| {
            sensor_at(o.id, ms(1000 - age), &ego, o.position, o.velocity)
        }).collect();
        let mut counters = Counters::default();
        let scene = crate::scene::understand(now, &ego, &v, &s, &p, &mut counters);
        let rect = crate::geometry::MovingRect {
            center: ego.position, heading: ego.heading, half_length: p.ego_half_length,
            half_width: p.ego_half_width, velocity: ego.velocity(),
        };
        let predicted: Vec<ConfirmedPrediction> =
            scene.confirmed.iter().map(|c| ConfirmedPrediction::of(&rect, c, &p)).collect();
        prop_assert_eq!(
            partial_brake_reusing(&rect, speed, &scene.tracks, &predicted, &p),
            partial_brake(&rect, speed, &scene.tracks, &p)
        );
        prop_assert_eq!(
            emergency_brake_predicted(speed, &predicted, &p),
            emergency_brake(&rect, speed, &scene.confirmed, &p)
        );
    }

    /// Arbitrary input never panics, and objects that are all invalid never cause a request.
    #[test]
    fn invalid_objects_alone_never_brake(
        speed in any_f32(), hx in any_f32(), hy in any_f32(),
        px in any_f32(), l in any_f32(),
    ) {
        let mut ctl = controller_with(|_| {});
        let ego = EgoState { position: Vec2::zero(), heading: Vec2::new(hx, hy), speed, ..EgoState::default() };
        // Every object is broken in a way the step must reject: NaN, non-positive length, or stale.
        let length = if l > 0.0 && l <= 30.0 { -l } else { l };
        let objs = [
            v2x_at(1, ms(0), Vec2::new(px, f32::NAN), Vec2::zero()),
            V2xObject { length, ..v2x_at(2, ms(0), Vec2::new(px, 5.0), Vec2::zero()) },
            v2x_at(3, ms(-5000), Vec2::new(0.0, 10.0), Vec2::zero()),
        ];
        let out = ctl.step(ms(0), &inputs(ego, &objs, &[]));
        prop_assert_eq!(out.request.level, BrakeLevel::None);
        prop_assert_eq!(out.diagnostics.tracks, 0);
    }
}

// --- the f32 boundary -------------------------------------------------------------------------

#[test]
fn checked_f32_inputs_give_exactly_what_the_plain_step_gives() {
    let mut plain = controller_with(|_| {});
    let mut checked = controller_with(|_| {});
    let ego = ego_north(0.0, 10.0);
    let pos = standing_car_ahead(&ego, 5.0);
    let mut bad = v2x_at(2, ms(0), Vec2::new(f32::NAN, 3.0), Vec2::zero());
    bad.width = f32::INFINITY;
    let mut i = inputs(
        ego,
        &[v2x_at(1, ms(0), pos, Vec2::zero()), bad],
        &[sensor_at(3, ms(0), &ego, pos, Vec2::zero())],
    );
    i.driver.brake_pedal = f32::NAN;
    let a = plain.step(ms(0), &i);
    let b = checked.step_f32(ms(0), &i);
    assert_eq!(a, b);
    assert_eq!(a.request.level, BrakeLevel::Emergency);
    assert_eq!(
        (
            a.diagnostics.counters.non_finite,
            a.diagnostics.counters.driver_invalid
        ),
        (1, 1)
    );
    let record = *CheckedInputs::<f32>::from_f32(&i).non_finite();
    let mut expected = NonFinite {
        driver: true,
        ..NonFinite::default()
    };
    expected.v2x[1] = true;
    assert_eq!(record, expected);
}

#[test]
fn a_recorded_non_finite_input_is_rejected_even_when_its_value_looks_fine() {
    // What a fixed-point conversion does to a NaN: the value is usable, only the record says no.
    let ego = ego_north(0.0, 10.0);
    let pos = standing_car_ahead(&ego, 5.0);
    let clean = inputs(
        ego,
        &[v2x_at(1, ms(0), pos, Vec2::zero())],
        &[sensor_at(3, ms(0), &ego, pos, Vec2::zero())],
    );
    let run = |mark: fn(&mut NonFinite)| {
        let mut ctl = controller_with(|_| {});
        let mut checked = CheckedInputs::<f32>::from_f32(&clean);
        mark(&mut checked.non_finite);
        ctl.step_checked(ms(0), &checked)
    };
    let out = run(|_| {});
    assert_eq!(out.request.level, BrakeLevel::Emergency);
    assert_eq!(out.diagnostics.counters, Counters::default());

    let out = run(|n| n.ego = true);
    assert_eq!(out.request.level, BrakeLevel::None);
    assert_eq!(out.diagnostics.counters.ego_invalid, 1);
    assert_eq!(
        out.diagnostics.counters.total_rejected(),
        0,
        "nothing evaluated"
    );

    let out = run(|n| n.sensor[0] = true);
    assert_eq!(
        out.request.level,
        BrakeLevel::Partial,
        "the V2X copy still brakes"
    );
    assert_eq!(out.diagnostics.counters.non_finite, 1);
    assert_eq!(out.diagnostics.sensor_objects, 0);

    let out = run(|n| n.v2x[0] = true);
    assert_eq!(out.request.level, BrakeLevel::Emergency);
    assert_eq!(out.diagnostics.counters.non_finite, 1);
    assert_eq!(out.diagnostics.tracks, 1);
}

#[test]
fn a_recorded_non_finite_driver_input_never_overrides() {
    let ego = ego_north(0.0, 10.0);
    let car = v2x_at(1, ms(0), standing_car_ahead(&ego, 12.0), Vec2::zero());
    let mut i = inputs(ego, &[car], &[]);
    i.driver.accelerator = 0.5;
    let mut ctl = controller_with(|_| {});
    let out = ctl.step(ms(0), &i);
    assert!(out.diagnostics.driver_override);
    assert_eq!(out.request.level, BrakeLevel::None);

    let mut checked = CheckedInputs::<f32>::from_f32(&i);
    checked.non_finite.driver = true;
    let mut ctl = controller_with(|_| {});
    let out = ctl.step_checked(ms(0), &checked);
    assert!(!out.diagnostics.driver_override);
    assert_eq!(out.diagnostics.counters.driver_invalid, 1);
    assert_eq!(out.request.level, BrakeLevel::Partial);
}

// --- fixed point ------------------------------------------------------------------------------

#[cfg(feature = "fixed")]
mod fixed_point {
    use super::*;
    use crate::scalar::{Fixed, Real};

    /// Values as they may come off the wire: a quarter-metre grid (exact in both scalars, so the
    /// range checks agree to the bit), out-of-range magnitudes, and every kind of non-finite.
    /// Subnormals are left out: below the fixed-point resolution a size becomes zero and is out
    /// of range there, which is a matter of resolution, not of NaN handling.
    fn wire_f32() -> impl Strategy<Value = f32> {
        prop_oneof![
            8 => (-480i32..480).prop_map(|k| k as f32 * 0.25),
            1 => prop_oneof![Just(150.0f32), Just(-400.0), Just(2.0e4), Just(-1.0e12)],
            1 => prop_oneof![Just(f32::MAX), Just(-f32::MAX)],
            1 => Just(f32::NAN),
            1 => Just(-f32::NAN),
            1 => Just(f32::INFINITY),
            1 => Just(f32::NEG_INFINITY),
        ]
    }

    /// A size: mostly plausible, sometimes anything `wire_f32` gives.
    fn wire_size() -> impl Strategy<Value = f32> {
        prop_oneof![4 => (1i32..24).prop_map(|k| k as f32 * 0.25), 1 => wire_f32()]
    }

    prop_compose! {
        fn wire_v2x()(id in 0u16..6, age_ms in -5i64..1200, px in wire_f32(), py in wire_f32(),
                      vx in wire_f32(), vy in wire_f32(), l in wire_size(), w in wire_size())
                      -> (V2xObject, i64) {
            (V2xObject { id, timestamp: ms(0), position: Vec2::new(px, py),
                         velocity: Vec2::new(vx, vy), length: l, width: w, class: ObjectClass::Car, motion: Default::default(), confidence: Default::default(), origin: Default::default(), },
             age_ms)
        }
    }

    prop_compose! {
        fn wire_sensor()(id in 0u16..6, age_ms in -5i64..1200, px in wire_f32(), py in wire_f32(),
                         vx in wire_f32(), vy in wire_f32(), l in wire_size(), w in wire_size())
                         -> (SensorObject, i64) {
            (SensorObject { id, timestamp: ms(0), position: Vec2::new(px, py),
                            velocity: Vec2::new(vx, vy), length: l, width: w, class: ObjectClass::Car, accel: None, existence: None, },
             age_ms)
        }
    }

    prop_compose! {
        /// Headings whose normalisation is exact; the rest of the ego state from the wire.
        fn wire_ego()(heading in prop_oneof![
                          4 => prop_oneof![Just((0.0f32, 1.0f32)), Just((1.0, 0.0)), Just((0.0, -1.0))],
                          1 => (wire_f32(), wire_f32())],
                      speed in prop_oneof![4 => (0i32..120).prop_map(|k| k as f32 * 0.25), 1 => wire_f32()],
                      accel in prop_oneof![4 => Just(0.0f32), 1 => wire_f32()],
                      yaw_rate in prop_oneof![4 => Just(0.0f32), 1 => wire_f32()],
                      steering in prop_oneof![4 => Just(0.0f32), 1 => wire_f32()],
                      py in wire_f32()) -> EgoState {
            EgoState { position: Vec2::new(0.0, py), heading: Vec2::new(heading.0, heading.1), speed,
                       accel, yaw_rate, steering_angle: steering }
        }
    }

    prop_compose! {
        fn wire_driver()(accelerator in prop_oneof![3 => Just(0.0f32), 1 => Just(0.5), 1 => wire_f32()],
                         brake_pedal in prop_oneof![3 => Just(0.0f32), 1 => wire_f32()],
                         rate in prop_oneof![3 => Just(0.0f32), 1 => Just(4.0), 1 => wire_f32()])
                         -> DriverInputs {
            DriverInputs { accelerator, brake_pedal, steering_wheel_rate: rate }
        }
    }

    /// The wire inputs of one cycle (object timestamps relative to its time `now`).
    fn wire_inputs(
        now: Instant,
        ego: EgoState,
        driver: DriverInputs,
        v2x: &[(V2xObject, i64)],
        sensor: &[(SensorObject, i64)],
    ) -> Inputs {
        let mut i = Inputs {
            ego,
            driver,
            ..Inputs::default()
        };
        let at = |age: i64| Instant::from_micros(now.micros() - age * 1000);
        for (o, age) in v2x {
            let _ = i.v2x.push(V2xObject {
                timestamp: at(*age),
                ..*o
            });
        }
        for (o, age) in sensor {
            let _ = i.sensor.push(SensorObject {
                timestamp: at(*age),
                ..*o
            });
        }
        i
    }

    /// A crossing car seen over V2X from the start and by the sensors late: both scalars give
    /// the same request in every cycle.
    #[test]
    fn fixed_point_controller_brakes_like_the_f32_one() {
        let mut p = Params::default();
        p.partial.ttc_threshold = 1.25;
        let mut c32: Controller = Controller::new(p.validate().unwrap());
        let mut cfx: Controller<Fixed> = Controller::new(p.validate().unwrap());
        let (v_ego, v_opp) = (12.0_f32, 9.0_f32);
        let mut levels = [0usize; 3];
        for k in 0..300 {
            let t = k as f32 * 0.01;
            let now = ms(k * CYCLE_MS);
            let ego = ego_north(-36.0 + v_ego * t, v_ego);
            let opp = Vec2::new(27.0 - v_opp * t, 0.0);
            let vel = Vec2::new(-v_opp, 0.0);
            let sensor = if opp.x < 8.0 {
                vec![sensor_at(4, now, &ego, opp, vel)]
            } else {
                vec![]
            };
            let i = inputs(ego, &[v2x_at(9, now, opp, vel)], &sensor);
            let a = c32.step(now, &i);
            let b = cfx.step_f32(now, &i);
            assert_eq!(a.request.level, b.request.level, "cycle {k}");
            levels[a.request.level as usize] += 1;
        }
        assert!(
            levels[1] > 0 && levels[2] > 0,
            "both stages exercised: {levels:?}"
        );
    }

    #[test]
    fn a_nan_object_is_counted_as_non_finite_in_fixed_point_too() {
        let ego = ego_north(0.0, 10.0);
        let mut obj = sensor_at(1, ms(0), &ego, standing_car_ahead(&ego, 5.0), Vec2::zero());
        obj.position.x = f32::NAN;
        let i = inputs(ego, &[], &[obj]);
        let mut cfx: Controller<Fixed> = Controller::new(Params::default().validate().unwrap());
        let out = cfx.step_f32(ms(0), &i);
        assert_eq!(out.diagnostics.counters.non_finite, 1);
        assert_eq!(out.request.level, BrakeLevel::None);
        // Converted by hand, the NaN is a zero and the object is taken as real: the boundary
        // matters.
        let lossy = CheckedInputs::<Fixed>::from_f32(&i);
        let mut cfx: Controller<Fixed> = Controller::new(Params::default().validate().unwrap());
        let out = cfx.step(ms(0), lossy.inputs());
        assert_eq!(out.diagnostics.counters.non_finite, 0);
        assert_eq!(lossy.inputs().sensor[0].position.x, Fixed::zero());
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]

        /// `would_idle_f32` is exact for the fixed-point controller on wire inputs: whenever
        /// it holds, `step_f32` changes nothing and requests `idle_request`.
        #[test]
        fn fixed_point_would_idle_f32_changes_nothing(
            ego in wire_ego(),
            driver in wire_driver(),
        ) {
            let mut cfx: Controller<Fixed> =
                Controller::new(Params::default().validate().unwrap());
            let now = ms(1000);
            let i = wire_inputs(now, ego, driver, &[], &[]);
            let before = format!("{cfx:?}");
            let idle = cfx.would_idle_f32(&i);
            let request = cfx.idle_request();
            let out = cfx.step_f32(now, &i);
            if idle {
                prop_assert_eq!(format!("{cfx:?}"), before);
                prop_assert_eq!(out.request, request);
            }
        }

        /// On the same wire inputs, NaN and infinities included, the fixed-point controller
        /// does not panic, rejects and counts exactly what the f32 one does, and never lets
        /// the AEB act without a sensor object.
        #[test]
        fn fixed_point_rejects_exactly_what_f32_rejects(
            egos in proptest::collection::vec(wire_ego(), 1..6),
            driver in wire_driver(),
            v2x in proptest::collection::vec(wire_v2x(), 0..=MAX_V2X_OBJECTS),
            sensor in proptest::collection::vec(wire_sensor(), 0..=MAX_SENSOR_OBJECTS),
            with_sensor in any::<bool>(),
        ) {
            let p = Params::default();
            let mut c32: Controller = Controller::new(p.validate().unwrap());
            let mut cfx: Controller<Fixed> = Controller::new(p.validate().unwrap());
            let sensor = if with_sensor { &sensor[..] } else { &[] };
            for (k, ego) in egos.iter().enumerate() {
                let now = ms(1000 + k as i64 * CYCLE_MS);
                let i = wire_inputs(now, *ego, driver, &v2x, sensor);
                let a = c32.step(now, &i);
                let b = cfx.step_f32(now, &i);
                prop_assert_eq!(a.diagnostics.counters, b.diagnostics.counters, "cycle {}", k);
                prop_assert_eq!(a.diagnostics.tracks, b.diagnostics.tracks);
                prop_assert_eq!(a.diagnostics.sensor_objects, b.diagnostics.sensor_objects);
                prop_assert_eq!(a.diagnostics.driver_override, b.diagnostics.driver_override);
                if sensor.is_empty() {
                    let (e32, efx) = (a.diagnostics.emergency, b.diagnostics.emergency);
                    prop_assert!(!e32.threat && !e32.triggered && !e32.active);
                    prop_assert!(!efx.threat && !efx.triggered && !efx.active);
                    prop_assert_ne!(a.request.level, BrakeLevel::Emergency);
                    prop_assert_ne!(b.request.level, BrakeLevel::Emergency);
                }
            }
        }
    }
}

// --- the stop-aware mode ----------------------------------------------------------------------

#[cfg(feature = "stop-aware")]
/// A crossing car braking to a stop beside the ego's path, reported over V2X and by the
/// sensors every cycle once in sight: the largest stage either controller reached (0 none,
/// 1 partial, 2 AEB), paper mode then stop-aware.
fn yielding(brake_at_s: f32, decel: f32, threshold: f32, seen_from_s: f32) -> (u8, u8) {
    let mut paper = controller_with(|p| p.partial.ttc_threshold = threshold);
    let mut aware = controller_with(|p| {
        p.partial.ttc_threshold = threshold;
        p.stop_aware.enabled = true;
    });
    let (v0, v_ego, arrive) = (8.0f32, 15.0f32, 4.0f32);
    let mut worst = (0u8, 0u8);
    let level = |l: BrakeLevel| l as u8;
    for k in 0..400i64 {
        let t = k as f32 * 0.01;
        let tb = (t - brake_at_s).max(0.0);
        let v = (v0 - decel * tb).max(0.0);
        let braked = if v > 0.0 {
            v0 * tb - 0.5 * decel * tb * tb
        } else {
            v0 * v0 / (2.0 * decel)
        };
        let x = v0 * arrive - v0 * t.min(brake_at_s) - braked;
        let ego = ego_north(-v_ego * arrive + v_ego * t, v_ego);
        let (pos, vel) = (Vec2::new(x, 0.0), Vec2::new(-v, 0.0));
        let now = ms(k * CYCLE_MS);
        // Hidden (behind a building) until `seen_from_s`.
        let i = if t < seen_from_s {
            inputs(ego, &[], &[])
        } else {
            inputs(
                ego,
                &[v2x_at(1, now, pos, vel)],
                &[sensor_at(2, now, &ego, pos, vel)],
            )
        };
        worst.0 = worst.0.max(level(paper.step(now, &i).request.level));
        worst.1 = worst.1.max(level(aware.step(now, &i).request.level));
    }
    worst
}

#[test]
#[cfg(feature = "stop-aware")]
fn a_car_braking_to_a_stop_beside_the_path_fires_the_paper_mode_only() {
    let mut paper_fired = 0;
    for brake_at in [0.5f32, 1.0, 1.5, 2.0, 2.5] {
        for decel in [2.0f32, 3.5, 5.0] {
            for threshold in [1.25f32, 1.5, 2.0] {
                // First seen when it is already braking (out of the occlusion 0.1 s later).
                let (paper, aware) = yielding(brake_at, decel, threshold, brake_at + 0.1);
                let case = format!("{brake_at} s, {decel} m/s², {threshold} s");
                // Where its centre stops: beside the path (clear of the corridor, 2.3 + 0.9 +
                // 0.3 m) or in it, a real conflict the stop-aware mode must brake for as well.
                let stop_x = 32.0 - 8.0 * brake_at - 64.0 / (2.0 * decel);
                if stop_x > 3.5 {
                    assert_eq!(aware, 0, "stop-aware fired: {case}");
                    paper_fired += usize::from(paper > 0);
                } else {
                    // In the path: the stop-aware mode brakes too, a cycle later at most.
                    assert_eq!(aware, paper, "stopping in the path: {case}");
                }
            }
        }
    }
    assert!(
        paper_fired > 0,
        "the paper mode never fired: the test shows nothing"
    );
}

#[cfg(feature = "stop-aware")]
proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// Objects at constant velocity: the stop-aware mode decides exactly as the paper's, one
    /// cycle later (it waits for each object's second report), so exactly as a paper
    /// controller that first sees them in the second cycle.
    #[test]
    fn stop_aware_changes_nothing_at_constant_velocity(
        objs in proptest::collection::vec(any_v2x(), 0..=4),
        speed in 0.0f32..30.0,
        cycles in 1usize..30,
    ) {
        let mut paper = controller_with(|p| p.partial.ttc_threshold = 2.0);
        let mut aware = controller_with(|p| {
            p.partial.ttc_threshold = 2.0;
            p.stop_aware.enabled = true;
        });
        for k in 0..cycles as i64 {
            let now = ms(1000 + k * CYCLE_MS);
            let ego = ego_north(speed * k as f32 * 0.01, speed);
            let mut v2x = Vec::new();
            let mut sensor = Vec::new();
            for (o, _) in &objs {
                // Moved on at its constant velocity, reported fresh each cycle.
                let p = o.position + o.velocity * (k as f32 * 0.01);
                v2x.push(V2xObject { timestamp: now, position: p, ..*o });
                sensor.push(sensor_at(o.id + 10, now, &ego, p, o.velocity));
            }
            let i = inputs(ego, &v2x, &sensor);
            let first = inputs(ego, &[], &[]);
            let a = paper.step(now, if k == 0 { &first } else { &i });
            let b = aware.step(now, &i);
            prop_assert_eq!(a.request, b.request);
            prop_assert_eq!(a.diagnostics.partial.triggered, b.diagnostics.partial.triggered);
            prop_assert_eq!(a.diagnostics.emergency.triggered, b.diagnostics.emergency.triggered);
        }
    }
}

#[test]
#[cfg(feature = "stop-aware")]
fn a_parked_car_beside_the_lane_is_no_threat_in_the_stop_aware_mode_only() {
    // A standing car reported over V2X alone, its centre 2.85 m east of the ego's path
    // (parked at the kerb, 1.05 m clear of the ego's side) and 30 m ahead. The V2X list has
    // no heading: the paper's mode lays it east–west, across the lane, and brakes for it.
    let run = |aware: bool| {
        let mut c = controller_with(|p| p.stop_aware.enabled = aware);
        let mut worst = 0u8;
        for k in 0..250i64 {
            let t = k as f32 * 0.01;
            let ego = ego_north(-30.0 + 12.0 * t, 12.0);
            let now = ms(k * CYCLE_MS);
            let parked = v2x_at(7, now, Vec2::new(2.85, 0.0), Vec2::new(0.0, 0.0));
            let i = inputs(ego, &[parked], &[]);
            worst = worst.max(c.step(now, &i).request.level as u8);
        }
        worst
    };
    assert_eq!(run(false), BrakeLevel::Partial as u8);
    assert_eq!(run(true), BrakeLevel::None as u8);
}

// --- fail-safe ---------------------------------------------------------------------------------

/// An AEB braking on a sensor car 7 m ahead of an ego at 10 m/s (it decelerates as asked).
/// The ego keeps reporting 10 m/s at −9 m/s², which the speed check rightly finds
/// implausible: its tolerance is widened out of the way of the loss rules tested here.
fn braking_aeb() -> (Controller, EgoState) {
    let mut ctl = controller_with(|p| {
        p.fail_safe.speed_check_speed_tolerance = 5.0;
        p.fail_safe.speed_check_accel_tolerance = 5.0;
    });
    let mut ego = ego_north(0.0, 10.0);
    ego.accel = -9.0;
    let pos = standing_car_ahead(&ego, 7.0);
    let car = sensor_at(5, ms(0), &ego, pos, Vec2::zero());
    let out = ctl.step(ms(0), &inputs(ego, &[], &[car]));
    assert_eq!(out.request.level, BrakeLevel::Emergency);
    assert_eq!(out.diagnostics.faults.health(), Health::Ok);
    (ctl, ego)
}

/// The cycle at which the request first falls below the AEB, stepping `cycle` from 10 ms on.
fn aeb_released_at(ctl: &mut Controller, cycle: impl Fn(i64) -> Inputs) -> Option<i64> {
    (1..1000).map(|k| k * CYCLE_MS).find(|&t| {
        let out = ctl.step(ms(t), &cycle(t));
        out.request.level != BrakeLevel::Emergency
    })
}

#[test]
fn an_empty_sensor_list_releases_the_aeb_after_the_release_time_but_a_lost_one_holds_it() {
    let (mut ctl, ego) = braking_aeb();
    assert_eq!(
        aeb_released_at(&mut ctl, |_| inputs(ego, &[], &[])),
        Some(500),
        "an empty list: the threat has gone"
    );
    let (mut ctl, ego) = braking_aeb();
    let lost = |_| Inputs {
        timeouts: Timeouts {
            sensor: true,
            v2x: false,
        },
        ..inputs(ego, &[], &[])
    };
    let out = ctl.step(ms(10), &lost(10));
    assert_eq!(out.diagnostics.raw_faults.health(), Health::Fault);
    assert_eq!(
        out.diagnostics.faults.health(),
        Health::Ok,
        "not yet qualified"
    );
    assert!(out.warning_lamp(), "the request is out");
    // Blind from 10 ms: held 3 s, then the 0.5 s release time.
    assert_eq!(aeb_released_at(&mut ctl, lost), Some(3500));
}

#[test]
fn the_aeb_holds_through_a_short_loss_and_releases_on_evidence_after_it() {
    let (mut ctl, ego) = braking_aeb();
    let cycle = |t: i64| {
        let mut i = inputs(ego, &[], &[]);
        // Sensor list lost from 10 to 1000 ms, then back (and empty: the car has gone).
        i.timeouts.sensor = t < 1000;
        i
    };
    assert_eq!(aeb_released_at(&mut ctl, cycle), Some(1490));
}

#[test]
fn an_unusable_ego_state_holds_either_braking_stage_but_a_lost_v2x_list_does_not() {
    let (mut ctl, ego) = braking_aeb();
    let no_ego = |_| {
        let mut e = ego;
        e.speed = f32::NAN;
        inputs(e, &[], &[])
    };
    let out = ctl.step(ms(10), &no_ego(10));
    assert!(out.diagnostics.raw_faults.ego && !out.diagnostics.faults.ego && out.warning_lamp());
    assert_eq!(aeb_released_at(&mut ctl, no_ego), Some(3500));

    let mut ctl = controller_with(|_| {});
    let car = v2x_at(1, ms(0), standing_car_ahead(&ego, 12.0), Vec2::zero());
    assert_eq!(
        ctl.step(ms(0), &inputs(ego, &[car], &[])).request.level,
        BrakeLevel::Partial
    );
    let released = (1..1000)
        .map(|k| k * CYCLE_MS)
        .find(|&t| ctl.step(ms(t), &no_ego(t)).request.level == BrakeLevel::None);
    assert_eq!(
        released,
        Some(3500),
        "stage 1 held 3 s, then the release time"
    );
    // The driver still overrides it.
    let mut ctl = controller_with(|_| {});
    ctl.step(ms(0), &inputs(ego, &[car], &[]));
    let mut pedal = no_ego(10);
    pedal.driver.accelerator = 0.5;
    assert_eq!(ctl.step(ms(10), &pedal).request.level, BrakeLevel::None);
}

#[test]
fn stage_1_losing_v2x_releases_after_the_release_time_and_reports_degraded() {
    let mut ctl = controller_with(|_| {});
    let ego = ego_north(0.0, 10.0);
    let car = v2x_at(1, ms(0), standing_car_ahead(&ego, 12.0), Vec2::zero());
    assert_eq!(
        ctl.step(ms(0), &inputs(ego, &[car], &[])).request.level,
        BrakeLevel::Partial
    );
    // The V2X list times out; its last object would still be a threat: it is ignored.
    let lost = |t: i64| {
        let car = v2x_at(1, ms(t), standing_car_ahead(&ego, 12.0), Vec2::zero());
        let mut i = inputs(ego, &[car], &[]);
        i.timeouts.v2x = true;
        i
    };
    for k in 1..50 {
        let out = ctl.step(ms(k * CYCLE_MS), &lost(k * CYCLE_MS));
        assert_eq!(out.request.level, BrakeLevel::Partial, "early at {k}");
        assert_eq!(out.diagnostics.raw_faults.health(), Health::Degraded);
        // Lost from 10 ms on: reported once lost for the 0.1 s qualification time.
        let reported = if k >= 11 {
            Health::Degraded
        } else {
            Health::Ok
        };
        assert_eq!(out.diagnostics.faults.health(), reported, "at {k}");
        assert!(
            !out.diagnostics.partial.threat,
            "a timed-out list is ignored"
        );
    }
    assert_eq!(
        ctl.step(ms(500), &lost(500)).request.level,
        BrakeLevel::None
    );
}

#[test]
fn a_timed_out_sensor_list_never_triggers_the_aeb() {
    let mut ctl = controller_with(|_| {});
    let ego = ego_north(0.0, 10.0);
    let car = sensor_at(5, ms(0), &ego, standing_car_ahead(&ego, 7.0), Vec2::zero());
    let mut i = inputs(ego, &[], &[car]);
    i.timeouts.sensor = true;
    let out = ctl.step(ms(0), &i);
    assert_eq!(out.request.level, BrakeLevel::None);
    assert_eq!(out.diagnostics.sensor_objects, 0);
}

#[test]
fn a_brake_that_does_not_answer_is_latched_as_a_fault_and_the_request_stays() {
    let (mut ctl, mut ego) = braking_aeb();
    ego.accel = 0.0; // the brake does not act
    let pos = standing_car_ahead(&ego, 7.0);
    let mut first_fault = None;
    for k in 1..80 {
        let t = k * CYCLE_MS;
        let car = sensor_at(5, ms(t), &ego, pos, Vec2::zero());
        let out = ctl.step(ms(t), &inputs(ego, &[], &[car]));
        assert_eq!(out.request.level, BrakeLevel::Emergency);
        if out.diagnostics.faults.actuator && first_fault.is_none() {
            first_fault = Some(t);
            assert!(out.warning_lamp());
            assert_eq!(out.diagnostics.faults.health(), Health::Fault);
        }
    }
    // Unanswered from 10 ms: 0.5 s later.
    assert_eq!(first_fault, Some(510));
    let quiet = ctl.step(ms(5000), &inputs(ego_north(0.0, 10.0), &[], &[]));
    assert!(quiet.diagnostics.faults.actuator, "latched");
    ctl.reset();
    let out = ctl.step(ms(5010), &inputs(ego_north(0.0, 10.0), &[], &[]));
    assert!(!out.diagnostics.faults.actuator, "until reset");
}

#[test]
fn a_decelerating_ego_keeps_the_actuator_healthy() {
    let (mut ctl, ego) = braking_aeb();
    let pos = standing_car_ahead(&ego, 7.0);
    for k in 1..200 {
        let t = k * CYCLE_MS;
        let car = sensor_at(5, ms(t), &ego, pos, Vec2::zero());
        let out = ctl.step(ms(t), &inputs(ego, &[], &[car]));
        assert!(!out.diagnostics.faults.actuator);
    }
}

#[test]
fn a_lost_list_is_reported_after_the_qualification_time_and_cleared_after_the_dequalification_time()
{
    let mut ctl = controller_with(|_| {});
    let ego = ego_north(0.0, 10.0);
    let at = |ctl: &mut Controller, t: i64, lost: bool| {
        let mut i = inputs(ego, &[], &[]);
        i.timeouts.sensor = lost;
        let out = ctl.step(ms(t), &i);
        assert_eq!(out.diagnostics.raw_faults.sensor, lost, "raw at {t} ms");
        (out.diagnostics.faults.sensor, out.warning_lamp())
    };
    // One lost cycle in five (a list flickering under frame loss): never reported.
    for k in 0..200 {
        assert_eq!(at(&mut ctl, k * CYCLE_MS, k % 5 == 0), (false, false));
    }
    // Lost from 2000 ms: reported at 2100 ms, not before.
    for t in (2000..2100).step_by(10) {
        assert_eq!(at(&mut ctl, t, true), (false, false), "{t} ms");
    }
    assert_eq!(at(&mut ctl, 2100, true), (true, true));
    // Back from 2500 ms: cleared at 3500 ms, not before.
    for t in (2110..2500).step_by(10) {
        assert_eq!(at(&mut ctl, t, true), (true, true));
    }
    for t in (2500..3500).step_by(10) {
        assert_eq!(at(&mut ctl, t, false), (true, true), "{t} ms");
    }
    // The fault cleared; the lamp is held a dequalification time after its last term.
    assert_eq!(at(&mut ctl, 3500, false), (false, true));
    for t in (3510..4490).step_by(10) {
        assert_eq!(at(&mut ctl, t, false), (false, true), "{t} ms");
    }
    assert_eq!(at(&mut ctl, 4490, false), (false, false));
    assert!(ctl.rests());
}

#[test]
fn a_speed_frozen_while_braking_is_latched_and_reported_while_the_aeb_brakes_on() {
    let mut ctl = controller_with(|_| {});
    let mut ego = ego_north(0.0, 10.0);
    let pos = standing_car_ahead(&ego, 7.0);
    let car = |t: i64, ego: &EgoState| sensor_at(5, ms(t), ego, pos, Vec2::zero());
    let out = ctl.step(ms(0), &inputs(ego, &[], &[car(0, &ego)]));
    assert_eq!(out.request.level, BrakeLevel::Emergency);
    // The ego decelerates at 9 m/s² but its speed stays at 10 m/s.
    ego.accel = -9.0;
    let found = (1..100).map(|k| k * CYCLE_MS).find(|&t| {
        let out = ctl.step(ms(t), &inputs(ego, &[], &[car(t, &ego)]));
        assert_eq!(out.request.level, BrakeLevel::Emergency, "{t} ms");
        out.diagnostics.faults.ego_speed
    });
    // 9 m/s² against 0.4 m/s + 0.5 m/s² × age: more than 0.4 m/s after 50 ms.
    assert_eq!(found, Some(60));
    let out = ctl.step(ms(70), &inputs(ego, &[], &[car(70, &ego)]));
    assert!(out.diagnostics.faults.ego_speed && out.diagnostics.faults.health() == Health::Fault);
    // Reported, not acted on: the AEB goes on braking for the car ahead.
    assert!(out.diagnostics.emergency.threat && out.request.level == BrakeLevel::Emergency);
    ctl.reset();
    assert!(ctl.rests());
}

#[test]
fn the_lamp_goes_on_at_once_and_off_a_dequalification_time_after_its_last_term() {
    let mut ctl = controller_with(|_| {});
    let ego = ego_north(0.0, 10.0);
    let lamp = |ctl: &mut Controller, t: i64, lost: bool| {
        let mut i = inputs(ego, &[], &[]);
        i.timeouts.sensor = lost;
        ctl.step(ms(t), &i).warning_lamp()
    };
    // The sensor list lost from 0 to 190 ms: reported (and the lamp on) from 100 ms.
    let on: Vec<bool> = (0..20)
        .map(|k| lamp(&mut ctl, k * CYCLE_MS, true))
        .collect();
    assert!(!on[9] && on[10], "{on:?}");
    // Back from 200 ms: the fault clears at 1,200 ms (1 s absent), the lamp 1 s after its
    // last term (1,190 ms).
    let off = (20..300)
        .map(|k| k * CYCLE_MS)
        .find(|&t| !lamp(&mut ctl, t, false));
    assert_eq!(off, Some(2190));
    assert!(ctl.rests());
}
