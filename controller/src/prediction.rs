//! Collision prediction: the first time two rectangles moving at constant velocity overlap.
//!
//! Closed form by separating axes: along each of the four edge normals the gap between the
//! projections changes linearly in time, so each axis admits overlap on one interval; the
//! rectangles overlap on the intersection of the four. Fixed cost per object, no sampling.

use crate::geometry::{MovingRect, Vec2};
use crate::scalar::Real;

/// Relative speeds along an axis below this are taken as zero (m/s).
const PARALLEL_EPS: f32 = 1.0e-6;

/// The first time in `[0, horizon]` at which `a` and `b` overlap (touching counts), if any.
///
/// ```
/// use controller::geometry::{MovingRect, Vec2};
/// use controller::prediction::first_overlap;
/// let ego = MovingRect {
///     center: Vec2::new(0.0_f32, -20.0), heading: Vec2::new(0.0, 1.0),
///     half_length: 2.3, half_width: 0.9, velocity: Vec2::new(0.0, 10.0),
/// };
/// // Standing 4.6 m × 1.8 m car across the ego's path, its near side 20 − 2.3 − 0.9 m ahead.
/// let obj = MovingRect {
///     center: Vec2::new(0.0, 0.0), heading: Vec2::new(1.0, 0.0),
///     half_length: 2.3, half_width: 0.9, velocity: Vec2::new(0.0, 0.0),
/// };
/// let ttc = first_overlap(&ego, &obj, 5.0).unwrap();
/// assert!((ttc - 1.68).abs() < 1e-5);
/// assert_eq!(first_overlap(&ego, &obj, 1.0), None);
/// ```
pub fn first_overlap<S: Real>(a: &MovingRect<S>, b: &MovingRect<S>, horizon: S) -> Option<S> {
    let d0 = b.center - a.center;
    let w = b.velocity - a.velocity;
    let axes: [Vec2<S>; 4] = [a.heading, a.heading.perp(), b.heading, b.heading.perp()];
    let mut enter = S::zero();
    let mut exit = horizon;
    for u in axes {
        let reach = a.half_extent_along(u) + b.half_extent_along(u);
        let (lo, hi) = axis_window(d0.dot(u), w.dot(u), reach)?;
        enter = enter.max(lo);
        exit = exit.min(hi);
        if enter > exit {
            return None;
        }
    }
    Some(enter)
}

/// The time window in which `|s0 + ws·t| ≤ reach`, unbounded when the motion along the axis is
/// nil, `None` when it never holds.
#[inline]
fn axis_window<S: Real>(s0: S, ws: S, reach: S) -> Option<(S, S)> {
    if ws.abs() < S::from_f32(PARALLEL_EPS) {
        return if s0.abs() <= reach {
            Some((S::from_f32(-1.0e6), S::from_f32(1.0e6)))
        } else {
            None
        };
    }
    let t1 = (-reach - s0) / ws;
    let t2 = (reach - s0) / ws;
    Some((t1.min(t2), t1.max(t2)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Corners of a rectangle at time t, in f64 for an independent check.
    fn corners(r: &MovingRect<f32>, t: f64) -> [(f64, f64); 4] {
        let cx = r.center.x as f64 + r.velocity.x as f64 * t;
        let cy = r.center.y as f64 + r.velocity.y as f64 * t;
        let (hx, hy) = (r.heading.x as f64, r.heading.y as f64);
        let (l, w) = (r.half_length as f64, r.half_width as f64);
        let mut out = [(0.0, 0.0); 4];
        for (k, (sl, sw)) in [(1.0, 1.0), (1.0, -1.0), (-1.0, -1.0), (-1.0, 1.0)]
            .iter()
            .enumerate()
        {
            out[k] = (
                cx + sl * l * hx - sw * w * hy,
                cy + sl * l * hy + sw * w * hx,
            );
        }
        out
    }

    fn cross(o: (f64, f64), a: (f64, f64), b: (f64, f64)) -> f64 {
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    }

    fn inside(p: (f64, f64), poly: &[(f64, f64); 4]) -> bool {
        (0..4).all(|k| cross(poly[k], poly[(k + 1) % 4], p) >= -1e-9)
            || (0..4).all(|k| cross(poly[k], poly[(k + 1) % 4], p) <= 1e-9)
    }

    fn segments_cross(p1: (f64, f64), p2: (f64, f64), q1: (f64, f64), q2: (f64, f64)) -> bool {
        let d1 = cross(q1, q2, p1);
        let d2 = cross(q1, q2, p2);
        let d3 = cross(p1, p2, q1);
        let d4 = cross(p1, p2, q2);
        d1 * d2 <= 0.0 && d3 * d4 <= 0.0
    }

    /// Overlap by corner containment and edge crossing: a different method than the SAT.
    fn overlap_at(a: &MovingRect<f32>, b: &MovingRect<f32>, t: f64) -> bool {
        let (ca, cb) = (corners(a, t), corners(b, t));
        ca.iter().any(|p| inside(*p, &cb))
            || cb.iter().any(|p| inside(*p, &ca))
            || (0..4).any(|i| {
                (0..4).any(|k| segments_cross(ca[i], ca[(i + 1) % 4], cb[k], cb[(k + 1) % 4]))
            })
    }

    fn unit(x: f32, y: f32) -> Vec2<f32> {
        let n = (x * x + y * y).sqrt();
        Vec2::new(x / n, y / n)
    }

    prop_compose! {
        fn moving_rect()(cx in -30.0f32..30.0, cy in -30.0f32..30.0,
                         hx in -1.0f32..1.0, hy in -1.0f32..1.0,
                         l in 0.3f32..3.0, w in 0.2f32..1.2,
                         vx in -15.0f32..15.0, vy in -15.0f32..15.0) -> MovingRect<f32> {
            let heading = if hx.abs() + hy.abs() < 0.05 { Vec2::new(1.0, 0.0) } else { unit(hx, hy) };
            MovingRect { center: Vec2::new(cx, cy), heading, half_length: l, half_width: w,
                         velocity: Vec2::new(vx, vy) }
        }
    }

    const HORIZON: f32 = 5.0;
    const DT: f64 = 1.0e-3;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(400))]

        /// Sampling the future every millisecond finds no overlap before the closed-form TTC,
        /// and finds one within a step after it unless the contact is a graze shorter than that.
        #[test]
        fn closed_form_matches_brute_force(a in moving_rect(), b in moving_rect()) {
            let ttc = first_overlap(&a, &b, HORIZON);
            let steps = (HORIZON as f64 / DT) as usize;
            let first_sampled = (0..=steps).map(|k| k as f64 * DT).find(|t| overlap_at(&a, &b, *t));
            match (ttc, first_sampled) {
                (None, Some(t)) => prop_assert!(false, "missed an overlap at {t}"),
                (Some(ttc), Some(t)) => {
                    prop_assert!(t + 1e-4 >= ttc as f64, "sampled {t} before closed form {ttc}");
                    prop_assert!(t - (ttc as f64) <= DT + 1e-4, "closed form {ttc} long before sampled {t}");
                }
                (Some(ttc), None) => {
                    // Only a graze: the rectangles touch at ttc (within float tolerance) but the
                    // contact ends before the next sample.
                    let grow = |r: &MovingRect<f32>| MovingRect { half_length: r.half_length + 2e-3,
                        half_width: r.half_width + 2e-3, ..*r };
                    prop_assert!(overlap_at(&grow(&a), &grow(&b), ttc as f64), "no contact at {ttc}");
                }
                (None, None) => {}
            }
        }

        #[test]
        fn overlap_now_is_ttc_zero(a in moving_rect()) {
            prop_assert_eq!(first_overlap(&a, &a, HORIZON), Some(0.0));
        }
    }

    #[test]
    fn diverging_objects_never_collide() {
        let a = MovingRect {
            center: Vec2::new(0.0, 0.0),
            heading: Vec2::new(1.0, 0.0),
            half_length: 2.0,
            half_width: 1.0,
            velocity: Vec2::new(-5.0, 0.0),
        };
        let b = MovingRect {
            center: Vec2::new(10.0, 0.0),
            velocity: Vec2::new(5.0, 0.0),
            ..a
        };
        assert_eq!(first_overlap(&a, &b, 5.0), None);
    }

    fn square(center: Vec2<f32>, velocity: Vec2<f32>) -> MovingRect<f32> {
        MovingRect {
            center,
            heading: Vec2::new(1.0, 0.0),
            half_length: 1.0,
            half_width: 1.0,
            velocity,
        }
    }

    #[test]
    fn corners_touching_for_an_instant_count_as_a_crash() {
        // Along x the squares overlap for t in [2, 6], along y for t in [6, 10]: only at t = 6,
        // when their corners meet at (−1, 1).
        let a = square(Vec2::new(0.0, 0.0), Vec2::zero());
        let b = square(Vec2::new(4.0, 8.0), Vec2::new(-1.0, -1.0));
        assert_eq!(first_overlap(&a, &b, 10.0), Some(6.0));
        assert_eq!(first_overlap(&a, &b, 5.9), None);
        let c = square(Vec2::new(4.0, 8.01), Vec2::new(-1.0, -1.0));
        assert_eq!(first_overlap(&a, &c, 10.0), None);
    }

    #[test]
    fn sides_touching_in_parallel_motion_count_as_a_crash_now() {
        let v = Vec2::new(5.0, 0.0);
        let a = square(Vec2::new(0.0, 0.0), v);
        assert_eq!(
            first_overlap(&a, &square(Vec2::new(1.0, 2.0), v), 5.0),
            Some(0.0)
        );
        assert_eq!(
            first_overlap(&a, &square(Vec2::new(1.0, -2.0), v), 5.0),
            Some(0.0)
        );
        assert_eq!(
            first_overlap(&a, &square(Vec2::new(1.0, 2.01), v), 5.0),
            None
        );
        // Closing at 1 m/s from 3 m apart along x: contact after 1 s, not before.
        let b = square(Vec2::new(3.0, 0.5), Vec2::new(4.0, 0.0));
        assert_eq!(first_overlap(&a, &b, 5.0), Some(1.0));
    }

    #[test]
    fn crossing_at_right_angles_hand_value() {
        // Ego north at 10 m/s, front 10 m before the crossing; opponent west at 10 m/s whose
        // front is at the ego's path edge when... both centres reach the origin at t = 1.23 s.
        let ego = MovingRect {
            center: Vec2::new(0.0, -12.3),
            heading: Vec2::new(0.0, 1.0),
            half_length: 2.3,
            half_width: 0.9,
            velocity: Vec2::new(0.0, 10.0),
        };
        let opp = MovingRect {
            center: Vec2::new(12.3, 0.0),
            heading: Vec2::new(-1.0, 0.0),
            ..ego
        };
        let opp = MovingRect {
            velocity: Vec2::new(-10.0, 0.0),
            ..opp
        };
        // Relative motion is diagonal; overlap begins when both gaps (12.3 − 3.2 each) close.
        let ttc = first_overlap(&ego, &opp, 5.0).unwrap();
        assert!((ttc - 0.91).abs() < 1e-5, "{ttc}");
    }

    #[cfg(feature = "fixed")]
    proptest! {
        #[test]
        fn fixed_point_agrees_with_f32(a in moving_rect(), b in moving_rect()) {
            use crate::scalar::Fixed;
            let fx = |r: &MovingRect<f32>| MovingRect {
                center: Vec2::from_f32(r.center), heading: Vec2::from_f32(r.heading),
                half_length: Fixed::from_f32(r.half_length), half_width: Fixed::from_f32(r.half_width),
                velocity: Vec2::from_f32(r.velocity) };
            let grow = |r: &MovingRect<f32>| MovingRect { half_length: r.half_length + 1e-3,
                half_width: r.half_width + 1e-3, ..*r };
            let h = Fixed::from_f32(HORIZON);
            let f = first_overlap(&a, &b, HORIZON);
            let q = first_overlap(&fx(&a), &fx(&b), h).map(|t| t.to_f32());
            match (f, q) {
                (Some(f), Some(q)) => prop_assert!((f - q).abs() < 1e-3, "f32 {f}, fixed {q}"),
                (None, None) => {}
                // A graze may flip between the representations, nothing more.
                (Some(_), None) => prop_assert!(first_overlap(&fx(&grow(&a)), &fx(&grow(&b)), h).is_some()),
                (None, Some(_)) => prop_assert!(first_overlap(&grow(&a), &grow(&b), HORIZON).is_some()),
            }
        }
    }
}
