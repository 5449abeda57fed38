//! The improved mode's use of what objects report beyond their state: the stated
//! acceleration, the heading of a standing V2X object, the V2X position confidence and the
//! sensor tracker's existence probability.

use super::*;
use crate::io::{Confidence, Ellipse, ReportedMotion};
use crate::params::ParamError;
use crate::scene::v2x_rect;

/// A crossing car heading west at 8 m/s whose front would meet the ego's (10 m/s) in 1.2 s,
/// 12 m ahead, at constant velocity; braking at `accel` = −4 m/s² it stops 8 m later, its
/// centre 4.8 m east of the path, clear of the corridor (3.5 m). The largest stage reached in
/// two reports of the same velocity 100 ms apart, each stating `accel`: only the statement
/// can tell that it brakes (`reported_accel`, `tracker_accel` as given).
fn stated_braking(
    aware: bool,
    (v2x, tracker): (bool, bool),
    sensor: bool,
    accel: f32,
) -> BrakeLevel {
    let mut c = controller_with(|p| {
        p.stop_aware.enabled = aware;
        p.stop_aware.reported_accel = v2x;
        p.stop_aware.tracker_accel = tracker;
    });
    let mut worst = BrakeLevel::None;
    for k in 0..2i64 {
        let now = ms(k * 100);
        let ego = ego_north(-7.2 + k as f32, 10.0);
        let (pos, vel) = (Vec2::new(12.8, 8.0), Vec2::new(-8.0, 0.0));
        let i = if sensor {
            let mut s = sensor_at(2, now, &ego, pos, vel);
            s.accel = Some(accel);
            inputs(ego, &[], &[s])
        } else {
            let mut v = v2x_at(1, now, pos, vel);
            v.motion.accel = Some(accel);
            inputs(ego, &[v], &[])
        };
        worst = worst.max(c.step(now, &i).request.level);
    }
    worst
}

#[test]
fn a_stated_braking_clears_a_car_that_stops_short_of_the_path_in_the_improved_mode_only() {
    for sensor in [false, true] {
        let case = format!("sensor {sensor}");
        let (on, off) = ((true, true), (false, false));
        assert_ne!(
            stated_braking(false, on, sensor, -4.0),
            BrakeLevel::None,
            "paper, {case}"
        );
        // Without the stated acceleration the two equal velocities say "not braking".
        assert_ne!(
            stated_braking(true, off, sensor, -4.0),
            BrakeLevel::None,
            "{case}"
        );
        assert_eq!(
            stated_braking(true, on, sensor, -4.0),
            BrakeLevel::None,
            "{case}"
        );
        // A stated acceleration beyond the CAM's range is not believed.
        assert_ne!(
            stated_braking(true, on, sensor, -40.0),
            BrakeLevel::None,
            "{case}"
        );
    }
}

#[test]
fn a_v2x_report_of_braking_does_not_suppress_the_aeb_on_the_same_car() {
    let mut c = controller_with(|p| p.stop_aware.enabled = true);
    let ego = ego_north(0.0, 10.0);
    let pos = standing_car_ahead(&ego, 7.0);
    // The V2X report claims a hard braking; the sensors see the car standing in the path.
    let mut level = BrakeLevel::None;
    for k in 0..3 {
        let mut v = v2x_at(1, ms(k * 10), pos, Vec2::new(-0.05, 0.0));
        v.motion.accel = Some(-9.0);
        let s = sensor_at(2, ms(k * 10), &ego, pos, Vec2::zero());
        level = level.max(c.step(ms(k * 10), &inputs(ego, &[v], &[s])).request.level);
    }
    assert_eq!(level, BrakeLevel::Emergency);
}

fn improved(f: impl FnOnce(&mut Params)) -> crate::params::ValidParams<f32> {
    let mut p = Params::default();
    p.stop_aware.enabled = true;
    f(&mut p);
    p.validate().unwrap()
}

#[test]
fn a_standing_v2x_car_lies_along_the_heading_it_reports() {
    let mut car = v2x_at(1, ms(0), Vec2::new(5.0, 20.0), Vec2::zero());
    let north = Vec2::new(0.0, 1.0);
    car.motion = ReportedMotion {
        heading: Some(north),
        ..ReportedMotion::UNKNOWN
    };
    let on = improved(|p| p.stop_aware.reported_heading = true);
    assert_eq!(v2x_rect(&car, ms(0), &on).unwrap().heading, north);
    // Not in the paper's mode, nor with the rule off: east, the paper's orientation.
    let east = Vec2::new(1.0, 0.0);
    let paper = Params::default().validate().unwrap();
    assert_eq!(v2x_rect(&car, ms(0), &paper).unwrap().heading, east);
    let off = improved(|p| p.stop_aware.reported_heading = false);
    assert_eq!(v2x_rect(&car, ms(0), &off).unwrap().heading, east);
    // A moving car keeps the direction of its velocity.
    car.velocity = Vec2::new(-8.0, 0.0);
    let r = v2x_rect(&car, ms(0), &on).unwrap();
    assert_eq!(r.heading, Vec2::new(-1.0, 0.0));
}

#[test]
fn the_confidence_scale_grows_or_shrinks_the_rectangle_by_the_ellipse_along_each_axis() {
    let mut car = v2x_at(1, ms(0), Vec2::new(5.0, 20.0), Vec2::new(-8.0, 0.0));
    // 95 %: 2 m along north (across the car heading west), 1 m along east.
    car.confidence = Confidence {
        position: Some(Ellipse {
            semi_major: 2.0,
            semi_minor: 1.0,
            major_axis: Vec2::new(0.0, 1.0),
        }),
        ..Confidence::UNKNOWN
    };
    let halves = |scale: f32| {
        let r = v2x_rect(
            &car,
            ms(0),
            &improved(|p| p.stop_aware.confidence_scale = scale),
        )
        .unwrap();
        (r.half_length, r.half_width)
    };
    assert_eq!(halves(0.0), (2.3, 0.9));
    let (l, w) = halves(0.5);
    assert!((l - 2.8).abs() < 1e-6 && (w - 1.9).abs() < 1e-6, "{l} {w}");
    let (l, w) = halves(-1.0);
    assert!((l - 1.3).abs() < 1e-6, "{l}");
    assert_eq!(w, crate::params::StopAware::MIN_HALF_EXTENT);
    // The paper's mode takes the rectangle as reported.
    let paper = Params::default().validate().unwrap();
    let r = v2x_rect(&car, ms(0), &paper).unwrap();
    assert_eq!((r.half_length, r.half_width), (2.3, 0.9));
}

#[test]
fn an_unconfirmed_sensor_object_is_no_threat_until_its_existence_passes_the_threshold() {
    let run = |existence: Option<f32>, min: f32| {
        let mut c = controller_with(|p| {
            p.stop_aware.enabled = true;
            p.stop_aware.min_existence = min;
        });
        let ego = ego_north(0.0, 10.0);
        let mut level = BrakeLevel::None;
        for k in 0..3 {
            let now = ms(k * 10);
            let mut s = sensor_at(2, now, &ego, standing_car_ahead(&ego, 7.0), Vec2::zero());
            s.existence = existence;
            level = level.max(c.step(now, &inputs(ego, &[], &[s])).request.level);
        }
        level
    };
    assert_eq!(run(Some(0.6), 0.7), BrakeLevel::None);
    assert_eq!(run(Some(0.7), 0.7), BrakeLevel::Emergency);
    assert_eq!(
        run(None, 0.7),
        BrakeLevel::Emergency,
        "no stated probability: it counts"
    );
    assert_eq!(run(Some(0.1), 0.0), BrakeLevel::Emergency, "the rule off");
}

#[test]
fn the_new_rules_are_validated() {
    let bad = |f: fn(&mut Params)| {
        let mut p = Params::default();
        f(&mut p);
        p.validate::<f32>().unwrap_err()
    };
    assert_eq!(
        bad(|p| p.stop_aware.confidence_scale = 1.5),
        ParamError::StopAware
    );
    assert_eq!(
        bad(|p| p.stop_aware.min_existence = -0.1),
        ParamError::StopAware
    );
    assert_eq!(
        bad(|p| p.stop_aware.min_existence = f32::NAN),
        ParamError::StopAware
    );
}

#[test]
fn each_source_has_its_own_switch_for_the_stated_acceleration() {
    // The V2X switch alone: a V2X report's statement counts, a sensor's does not.
    let v2x_only = (true, false);
    assert_eq!(
        stated_braking(true, v2x_only, false, -4.0),
        BrakeLevel::None
    );
    assert_ne!(stated_braking(true, v2x_only, true, -4.0), BrakeLevel::None);
}
