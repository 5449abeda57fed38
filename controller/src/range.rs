//! Range analysis of the step in fixed point: how large every intermediate can get for the
//! inputs the controller accepts, what resolution the decision needs, and whether Q32.32
//! ([`crate::scalar::Fixed`]) or a 32-bit format is enough. Documentation, backed by the tests
//! at the end of this file (run with `--features saturation-count`, which counts every
//! saturation: `scalar::saturation`).
//!
//! # Headline
//!
//! - **Tightest intermediate:** the squared distance between a sensor object and a V2X object
//!   in association (`scene::associate`, `d2`): at most 26,317² ≈ 6.93·10⁸ m² by the bounds
//!   below (the largest reachable, 25,942 m apart, is 6.73·10⁸ m²) against Q32.32's
//!   2³¹ ≈ 2.15·10⁹, a margin of ×3.1 (1.6 bits). Next, the squared distance of a track from
//!   the ego at capacity (`scene::insert_nearest`): 24,642² ≈ 6.07·10⁸ m² (×3.5).
//! - **The one intermediate that can saturate on accepted inputs:** the separating-axis
//!   quotient `t = (±reach − s0) / w` (`prediction::axis_window`), when an object more than
//!   2.1 km away moves within 1.15·10⁻⁵ m/s of parallel to an axis (|w| ≥ 10⁻⁶ m/s by
//!   `PARALLEL_EPS`, |numerator| ≤ 24,672 m, so |t| ≤ 2.5·10¹⁰ s). It is harmless: the
//!   saturated quotient keeps its sign and is only compared with `[0, horizon]`, so the window
//!   and the decision are those of `f32` (test
//!   `a_far_object_moving_almost_parallel_saturates_the_axis_quotient_harmlessly`). The SIL
//!   counts it like any other saturation; in the 50,100 cases of Table V it never happens
//!   (README, *Fixed point*).
//! - **Resolution:** Q32.32's step 2⁻³² ≈ 2.3·10⁻¹⁰ is finer than `f32`'s ulp for every
//!   magnitude above 2⁻⁹ ≈ 0.002, so every distance (m), time (s) and speed (m/s) the decision
//!   compares is held at least as finely as in the `f32` controller.
//! - **A 32-bit format (Q16.16) is not enough for the step as written:** eight intermediates
//!   overflow ±32,768 with accepted inputs (three of them whatever the inputs, being constants
//!   or parameter products), and two constants round to zero (table below).
//!
//! # Accepted inputs
//!
//! What the step uses after its checks (`lib.rs` `valid_ego`, `scene.rs` `check_fields`,
//! `check_age`, `params.rs` `validate`); anything else is rejected and counted, and only the
//! conversion of an out-of-range `f32` (beyond ±2³¹) and the checks themselves see it.
//!
//! | quantity | limit |
//! |---|---|
//! | ego position, each component | ≤ 10⁴ m (norm ≤ 14,142 m) |
//! | ego heading | norm in [0.9, 1.1], normalised to 1 |
//! | ego speed, \|accel\| | ≤ 100 m/s, ≤ 30 m/s² |
//! | V2X position (local frame) | norm ≤ 10⁴ m |
//! | V2X velocity | norm ≤ 100 m/s |
//! | sensor position (ego frame) | norm ≤ 300 m |
//! | sensor velocity (ego frame, relative) | norm ≤ 200 m/s; over ground after compensation ≤ 100 m/s |
//! | object length × width | ≤ 30 m × 5 m; ego ≤ 20 m × 5 m |
//! | object age | [0, `max_object_age`] ≤ 5 s |
//! | horizon, TTC thresholds | ≤ 10 s |
//! | decel, jerk, application delay | (0, 15] m/s², (0, 500] m/s³, [0, 2] s |
//!
//! # Every intermediate, at its largest
//!
//! | block | intermediate | largest magnitude | Q32.32 margin | Q16.16 (±32,768, step 1.5·10⁻⁵) |
//! |---|---|---|---|---|
//! | ego check | heading norm² | 1.21 | — | fits |
//! | V2X check | position norm² (`check_bound`, computed when \|x\|, \|y\| ≤ 10⁴) | 2·10⁸ m² | ×10.7 | **overflows** |
//! | V2X check | limit² `l·l` (constant) | 10⁸ m² | ×21 | **overflows, always** |
//! | V2X age | `position + velocity·age` | 10,500 m | ×2·10⁵ | fits |
//! | sensor check | position, velocity norm² | 1.8·10⁵ m², 8·10⁴ m²/s² | ×10⁴ | **overflows** |
//! | sensor age | `0.5·accel·age²` | 375 m | large | fits |
//! | sensor age | relative position, velocity | 1,675 m (bound; 1,300 m reachable with the over-ground check), 350 m/s | large | fits |
//! | sensor age | centre in the local frame | 15,817 m | ×1.4·10⁵ | fits |
//! | sensor check | over-ground velocity norm² (≤ 100 m/s per component) | 2·10⁴ m²/s² | large | fits |
//! | headings | `unit_or_none` quotient (norm ≥ 0.3 m/s) | 1 | large | fits |
//! | association | **`d2`, centre distance²** | **6.93·10⁸ m²** | **×3.1** | **overflows** |
//! | association | velocity difference² | 4·10⁴ m²/s² | large | **overflows** |
//! | capacity | distance² from the ego | 6.07·10⁸ m² | ×3.5 | **overflows** |
//! | prediction | centre difference, projection `s0` | 24,642 m | ×8.7·10⁴ | fits |
//! | prediction | relative velocity, projection `w` | 200 m/s | large | fits |
//! | prediction | `reach` (sum of half extents) | 30 m | large | fits |
//! | prediction | **quotient `(±reach − s0)/w`** | **2.5·10¹⁰ s (saturates, harmless)** | **none** | saturates |
//! | prediction | parallel window (constant) | 10⁶ s | ×2,147 | **overflows, always** |
//! | decision | `a·a`, `a·a·a`, `2j` | 225, 3,375, 1,000 | large | fits |
//! | decision | `24·j·j` | 6·10⁶ (48,600 at the default 45 m/s³) | ×358 | **overflows, also at the default** |
//! | decision | `v·v` | 10⁴ m²/s² | ×2·10⁵ | fits |
//! | decision | `x_stop` (v ≥ a²/2j: ≤ 1.67·v²/a + v·δ) | 1,266 m at 100 m/s, 4 m/s² | ×1.7·10⁶ | fits |
//! | decision | `x_crash = v·TTC`, `v·T_cycle` | 1,000 m, 10 m | large | fits |
//!
//! The stopping distance stays in range for any validated parameters with a ≥ 10⁻⁵ m/s² and
//! j ≥ 10⁻⁷ m/s³: the validation's open lower bounds admit smaller values, which would
//! saturate (`v²/2a`, `2v/j`); no brake is calibrated like that.
//!
//! # Resolution the decision needs
//!
//! The decision is sampled every 10 ms, in which the ego travels up to 1 m: a trigger moves by
//! a cycle only when `x_crash − v·T_cycle − x_stop` or `TTC − T̄` changes sign, so what
//! matters is that the fixed-point values are no coarser than the `f32` ones the results are
//! reproduced with. Q32.32 holds every value at 2.3·10⁻¹⁰ absolute; `f32` at 6·10⁻⁸ relative,
//! i.e. 6·10⁻⁶ m at 100 m and 6·10⁻⁴ m at 10 km. Rounding in fixed point is at most one step
//! per operation, times the other factor of a product: the heading's rounding times a 24.6 km
//! projection is 6·10⁻⁶ m, still below `f32`'s rounding of that coordinate. The constants
//! keep their meaning: `PARALLEL_EPS` = 10⁻⁶ m/s is 4,295 steps, `ttc_tolerance` = 10⁻⁶ s
//! likewise, `cycle_time` = 0.01 s is off by 2·10⁻¹⁰ s. Where the two runs differ at all, it is
//! a comparison whose two sides are within `f32`'s rounding of each other (README, *Fixed
//! point*, explains the differing cases).
//!
//! # Would a 32-bit format be enough?
//!
//! Not for the step as written. In Q16.16 (range ±32,768, step 1.5·10⁻⁵):
//!
//! - **Overflow:** the squared distances (association `d2` up to 6.93·10⁸ m², capacity,
//!   `check_bound`'s norms and its `10⁴·10⁴` limit), the velocity difference² (4·10⁴), the
//!   parallel window's 10⁶ s and the stopping distance's `24·j²` (48,600 at the default jerk).
//!   The last three overflow whatever the inputs.
//! - **Resolution:** `PARALLEL_EPS` and `ttc_tolerance` (10⁻⁶) round to zero; the step's own
//!   1.5·10⁻⁵ is fine for positions (relative to the ego, 1.5·10⁻⁵ m), times and speeds.
//! - **Ego-relative positions** alone do not save it: relative positions fit (≤ 26,317 m <
//!   32,768) but their squares need 30 integer bits, and the association gate (2.5 m, i.e.
//!   6.25 m²) needs about 7 fractional bits more: 37 bits for the one quantity.
//! - **What would:** mixed formats and a rewritten step: positions relative to the ego in
//!   Q16.16; a relevance cut of objects beyond `horizon · 200 m/s` = 2 km (they cannot be met
//!   within the horizon), so squared distances fit Q23.9 (4.2·10⁶ m², step 0.002 m²); the
//!   axis window tested as `|num| ≤ horizon·|w|` before dividing; `a³/(24j²)` as
//!   `(a/j)²·a/24`; the constants rescaled. That changes `scene`, `prediction` and `decision`,
//!   and the results for objects beyond 2 km; it is not done here. Q32.32 needs 64-bit
//!   multiplies and a 128/64 divide, which a Cortex-M0 does in software; what that costs on
//!   the target is measured with the firmware (`firmware/README.md`).

#[cfg(all(test, feature = "saturation-count"))]
mod tests {
    use crate::geometry::Vec2;
    use crate::io::{BrakeLevel, EgoState, Inputs, ObjectClass, SensorObject, V2xObject};
    use crate::params::{Params, StageParams};
    use crate::scalar::saturation::{take, Saturations};
    use crate::scalar::Fixed;
    use crate::time::Instant;
    use crate::Controller;

    /// Parameters at the validation's upper limits where they widen the ranges.
    fn wide_params() -> Params {
        Params {
            partial: StageParams {
                ttc_threshold: 10.0,
                decel: 1.0,
                jerk: 1.0,
                application_delay: 2.0,
                enabled: true,
            },
            emergency: StageParams {
                ttc_threshold: 10.0,
                decel: 15.0,
                jerk: 500.0,
                application_delay: 2.0,
                enabled: true,
            },
            horizon: 10.0,
            ego_length: 20.0,
            ego_width: 5.0,
            max_object_age: 5.0,
            max_future_skew: 5.0,
            association_gate_position: 100.0,
            association_gate_velocity: 100.0,
            ..Params::default()
        }
    }

    fn unit(x: f32, y: f32) -> Vec2 {
        let n = (x * x + y * y).sqrt();
        Vec2::new(x / n, y / n)
    }

    /// One cycle in both scalars; the fixed one's saturations.
    fn both(params: &Params, inputs: &Inputs) -> (BrakeLevel, BrakeLevel, u8, Saturations) {
        let now = Instant::from_millis(10_000);
        let mut f = Controller::<f32>::new(params.validate().unwrap());
        let mut q = Controller::<Fixed>::new(params.validate().unwrap());
        take();
        let out = q.step_f32(now, inputs);
        let sat = take();
        let reference = f.step(now, inputs);
        (
            reference.request.level,
            out.request.level,
            out.diagnostics.tracks,
            sat,
        )
    }

    /// Every corner of the accepted ranges at once: ego at the corners of its 10 km box at
    /// full speed and acceleration, 8 V2X objects at 10 km the other way, 8 sensor objects at
    /// 300 m, the largest sizes and the oldest age. Nothing saturates, and the objects are used.
    #[test]
    fn the_corners_of_the_accepted_inputs_do_not_saturate() {
        let now_ms = 10_000;
        let mut cycles = 0;
        let mut used = 0;
        for params in [Params::default(), wide_params()] {
            let age_ms = (params.max_object_age * 1000.0) as i64;
            for (ex, ey) in [(1.0, 1.0), (-1.0, 1.0), (1.0, -1.0), (-1.0, -1.0)] {
                for heading in [
                    unit(1.0, 0.0),
                    unit(-1.0, -1.0),
                    unit(ex, ey),
                    unit(-ex, ey),
                ] {
                    for (speed, accel) in [(100.0, 30.0), (100.0, -30.0), (0.0, 0.0)] {
                        let mut inputs = Inputs {
                            ego: EgoState {
                                position: Vec2::new(1.0e4 * ex, 1.0e4 * ey),
                                heading: heading * 1.09,
                                speed,
                                accel,
                                yaw_rate: 5.0,
                                steering_angle: 1.5,
                            },
                            ..Inputs::default()
                        };
                        for k in 0..8u16 {
                            let dir = unit(
                                [1.0, 0.0, -1.0, 0.7][k as usize % 4],
                                [0.0, 1.0, 0.3, -0.7][k as usize % 4],
                            );
                            let far = Vec2::new(-ex, -ey);
                            let _ = inputs.v2x.push(V2xObject {
                                id: k,
                                timestamp: Instant::from_millis(now_ms - age_ms * i64::from(k % 2)),
                                position: unit(far.x, far.y) * 9_999.0,
                                velocity: dir * 100.0,
                                length: 30.0,
                                width: 5.0,
                                class: ObjectClass::Truck,
                                motion: Default::default(),
                                confidence: Default::default(),
                                origin: Default::default(),
                            });
                            let _ = inputs.sensor.push(SensorObject {
                                id: 100 + k,
                                timestamp: Instant::from_millis(now_ms - age_ms * i64::from(k % 2)),
                                position: dir * 300.0,
                                velocity: unit(-dir.x, -dir.y) * 200.0,
                                length: 30.0,
                                width: 5.0,
                                class: ObjectClass::Car,
                                accel: None,
                                existence: None,
                            });
                        }
                        let (_, _, tracks, sat) = both(&params, &inputs);
                        assert_eq!(sat, Saturations::ZERO, "{params:?} {inputs:?}");
                        used += usize::from(tracks);
                        cycles += 1;
                    }
                }
            }
        }
        assert_eq!(cycles, 96);
        // Every cycle fills the 8 tracks: the objects passed the checks, so their
        // intermediates ran, and the capacity's distances too.
        assert_eq!(used, 96 * 8);
    }

    /// The tightest intermediate at its largest reachable: the ego at its box's corner
    /// driving towards the origin at 100 m/s, a sensor object seen 5 s ago 300 m behind it and
    /// falling back at 199 m/s relative (1,295 m behind now), a V2X object 10.5 km from the
    /// origin the other way: 25,937 m apart, `d2` = 6.7·10⁸ m², within range.
    #[test]
    fn the_association_distance_at_its_largest_does_not_saturate() {
        let params = wide_params();
        let mut inputs = Inputs {
            ego: EgoState {
                position: Vec2::new(1.0e4, 1.0e4),
                heading: unit(-1.0, -1.0),
                speed: 100.0,
                accel: 0.0,
                yaw_rate: 0.0,
                steering_angle: 0.0,
            },
            ..Inputs::default()
        };
        let old = Instant::from_millis(5_000);
        let _ = inputs.v2x.push(V2xObject {
            id: 1,
            timestamp: old,
            position: unit(-1.0, -1.0) * 9_999.0,
            velocity: unit(-1.0, -1.0) * 99.9,
            length: 30.0,
            width: 5.0,
            class: ObjectClass::Truck,
            motion: Default::default(),
            confidence: Default::default(),
            origin: Default::default(),
        });
        let _ = inputs.sensor.push(SensorObject {
            id: 2,
            timestamp: old,
            position: Vec2::new(-300.0, 0.0),
            velocity: Vec2::new(-199.0, 0.0),
            length: 30.0,
            width: 5.0,
            class: ObjectClass::Car,
            accel: None,
            existence: None,
        });
        let (f, q, tracks, sat) = both(&params, &inputs);
        assert_eq!(sat, Saturations::ZERO);
        assert_eq!(tracks, 2, "both objects used, not associated");
        assert_eq!(f, q);
    }

    /// The one saturation accepted inputs can cause: an object 9 km away closing at 2 µm/s
    /// makes the separating-axis quotient 4.5·10⁹ s, beyond ±2³¹. It saturates with its sign,
    /// the window stays beyond the horizon, and the decision is `f32`'s.
    #[test]
    fn a_far_object_moving_almost_parallel_saturates_the_axis_quotient_harmlessly() {
        let params = Params::default();
        let mut inputs = Inputs::default();
        inputs.ego.heading = Vec2::new(1.0, 0.0);
        let _ = inputs.v2x.push(V2xObject {
            id: 1,
            timestamp: Instant::from_millis(10_000),
            position: Vec2::new(9_000.0, 0.0),
            velocity: Vec2::new(-2.0e-6, 0.0),
            length: 4.6,
            width: 1.8,
            class: ObjectClass::Car,
            motion: Default::default(),
            confidence: Default::default(),
            origin: Default::default(),
        });
        let (f, q, tracks, sat) = both(&params, &inputs);
        assert_eq!(tracks, 1);
        assert_eq!(
            sat,
            Saturations {
                div: 2,
                ..Saturations::ZERO
            }
        );
        assert_eq!((f, q), (BrakeLevel::None, BrakeLevel::None));
    }

    /// Deliberately out of range: values beyond ±2³¹ saturate in the conversion (counted) and
    /// are rejected as out of range, as in `f32`.
    #[test]
    fn out_of_range_inputs_saturate_in_the_conversion_and_are_rejected() {
        let mut inputs = Inputs::default();
        let _ = inputs.v2x.push(V2xObject {
            id: 1,
            timestamp: Instant::from_millis(10_000),
            position: Vec2::new(3.0e9, -3.0e9),
            velocity: Vec2::new(0.0, 0.0),
            length: 4.6,
            width: 1.8,
            class: ObjectClass::Car,
            motion: Default::default(),
            confidence: Default::default(),
            origin: Default::default(),
        });
        inputs.ego.position = Vec2::new(5.0e9, 0.0);
        let now = Instant::from_millis(10_000);
        let mut q = Controller::<Fixed>::new(Params::default().validate().unwrap());
        let mut f = Controller::<f32>::new(Params::default().validate().unwrap());
        take();
        let out = q.step_f32(now, &inputs);
        let sat = take();
        assert_eq!(sat.from_f32, 3);
        assert_eq!(
            out.diagnostics.counters,
            f.step(now, &inputs).diagnostics.counters
        );
        assert_eq!(out.diagnostics.counters.ego_invalid, 1);
    }
}
