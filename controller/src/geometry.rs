//! Plane vectors and oriented rectangles. Directions are unit vectors, never angles.

use crate::scalar::Real;
use core::ops::{Add, Mul, Neg, Sub};
use serde::{Deserialize, Serialize};

/// A vector in the plane (metres, or metres per second).
///
/// ```
/// use controller::geometry::Vec2;
/// let a = Vec2::new(3.0_f32, 4.0);
/// assert_eq!(a.norm(), 5.0);
/// assert_eq!(a.dot(Vec2::new(1.0, 0.0)), 3.0);
/// assert_eq!(Vec2::new(1.0_f32, 0.0).perp(), Vec2::new(0.0, 1.0));
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Vec2<S = f32> {
    /// First component (east in the local frame, forward in the ego frame).
    pub x: S,
    /// Second component (north in the local frame, left in the ego frame).
    pub y: S,
}

impl<S: Real> Vec2<S> {
    /// A vector from its components.
    #[inline]
    pub const fn new(x: S, y: S) -> Self {
        Vec2 { x, y }
    }

    /// The zero vector.
    #[inline]
    pub fn zero() -> Self {
        Vec2::new(S::zero(), S::zero())
    }

    /// Dot product.
    #[inline]
    pub fn dot(self, o: Self) -> S {
        self.x * o.x + self.y * o.y
    }

    /// The vector turned by +90° (counter-clockwise).
    #[inline]
    pub fn perp(self) -> Self {
        Vec2::new(-self.y, self.x)
    }

    /// Squared length.
    #[inline]
    pub fn norm_sq(self) -> S {
        self.dot(self)
    }

    /// Length.
    #[inline]
    pub fn norm(self) -> S {
        self.norm_sq().sqrt()
    }

    /// Both components finite.
    #[inline]
    pub fn is_finite(self) -> bool {
        self.x.is_finite() && self.y.is_finite()
    }

    /// Rotates a body-frame vector into the frame in which `heading` (a unit vector) is given.
    #[inline]
    pub fn rotate_by(self, heading: Self) -> Self {
        heading * self.x + heading.perp() * self.y
    }

    /// Converts each component from `f32`.
    #[inline]
    pub fn from_f32(v: Vec2<f32>) -> Self {
        Vec2::new(S::from_f32(v.x), S::from_f32(v.y))
    }
}

impl<S: Real> Add for Vec2<S> {
    type Output = Self;
    #[inline]
    fn add(self, o: Self) -> Self {
        Vec2::new(self.x + o.x, self.y + o.y)
    }
}

impl<S: Real> Sub for Vec2<S> {
    type Output = Self;
    #[inline]
    fn sub(self, o: Self) -> Self {
        Vec2::new(self.x - o.x, self.y - o.y)
    }
}

impl<S: Real> Mul<S> for Vec2<S> {
    type Output = Self;
    #[inline]
    fn mul(self, k: S) -> Self {
        Vec2::new(self.x * k, self.y * k)
    }
}

impl<S: Real> Neg for Vec2<S> {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        Vec2::new(-self.x, -self.y)
    }
}

/// A rectangle moving at constant velocity: the shape collision prediction works on.
///
/// ```
/// use controller::geometry::{MovingRect, Vec2};
/// let car = MovingRect {
///     center: Vec2::new(0.0_f32, 0.0),
///     heading: Vec2::new(0.0, 1.0),
///     half_length: 2.3,
///     half_width: 0.9,
///     velocity: Vec2::new(0.0, 10.0),
/// };
/// assert_eq!(car.half_extent_along(Vec2::new(1.0, 0.0)), 0.9);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct MovingRect<S = f32> {
    /// Centre point (local frame, m).
    pub center: Vec2<S>,
    /// Unit vector along the length, pointing forward.
    pub heading: Vec2<S>,
    /// Half the length (m).
    pub half_length: S,
    /// Half the width (m).
    pub half_width: S,
    /// Velocity over ground (local frame, m/s).
    pub velocity: Vec2<S>,
}

impl<S: Real> MovingRect<S> {
    /// Half the extent of the rectangle's projection on the unit axis `u`.
    #[inline]
    pub fn half_extent_along(&self, u: Vec2<S>) -> S {
        self.half_length * self.heading.dot(u).abs()
            + self.half_width * self.heading.perp().dot(u).abs()
    }

    /// Front-centre point.
    #[inline]
    pub fn front_center(&self) -> Vec2<S> {
        self.center + self.heading * self.half_length
    }
}

/// Normalises `v` to unit length, or returns `None` when it is shorter than `min_norm`.
///
/// ```
/// use controller::geometry::{unit_or_none, Vec2};
/// assert_eq!(unit_or_none(Vec2::new(0.0_f32, 2.0), 0.1), Some(Vec2::new(0.0, 1.0)));
/// assert_eq!(unit_or_none(Vec2::new(0.0_f32, 0.01), 0.1), None);
/// ```
pub fn unit_or_none<S: Real>(v: Vec2<S>, min_norm: S) -> Option<Vec2<S>> {
    let n = v.norm();
    if n >= min_norm && n > S::zero() {
        Some(Vec2::new(v.x / n, v.y / n))
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_is_the_origin() {
        assert_eq!(Vec2::<f32>::zero(), Vec2::new(0.0, 0.0));
    }

    #[test]
    fn is_finite_needs_both_components_finite() {
        assert!(Vec2::new(1.0_f32, -2.0).is_finite());
        assert!(!Vec2::new(f32::NAN, 0.0).is_finite());
        assert!(!Vec2::new(0.0_f32, f32::NAN).is_finite());
        assert!(!Vec2::new(f32::INFINITY, 0.0).is_finite());
        assert!(!Vec2::new(0.0_f32, f32::NEG_INFINITY).is_finite());
        assert!(!Vec2::new(f32::NAN, f32::INFINITY).is_finite());
    }

    #[test]
    fn neg_negates_each_component() {
        assert_eq!(-Vec2::new(3.0_f32, -4.5), Vec2::new(-3.0, 4.5));
        assert_eq!(-Vec2::new(0.0_f32, 2.0), Vec2::new(0.0, -2.0));
        assert_eq!(-Vec2::new(-1.0_f32, 0.0), Vec2::new(1.0, 0.0));
    }

    #[test]
    fn front_center_is_half_a_length_ahead_along_the_heading() {
        let rect = MovingRect {
            center: Vec2::new(10.0_f32, -5.0),
            heading: Vec2::new(0.0, 1.0),
            half_length: 2.0,
            half_width: 0.75,
            velocity: Vec2::new(0.0, 3.0),
        };
        assert_eq!(rect.front_center(), Vec2::new(10.0, -3.0));
        let east = MovingRect {
            heading: Vec2::new(1.0, 0.0),
            ..rect
        };
        assert_eq!(east.front_center(), Vec2::new(12.0, -5.0));
    }

    #[test]
    fn unit_or_none_at_its_thresholds() {
        // Exactly `min_norm` long: still normalised.
        assert_eq!(
            unit_or_none(Vec2::new(0.0_f32, 0.5), 0.5),
            Some(Vec2::new(0.0, 1.0))
        );
        assert_eq!(unit_or_none(Vec2::new(0.0_f32, 0.5), 0.5001), None);
        // A zero vector never normalises, even with no minimum length.
        assert_eq!(unit_or_none(Vec2::<f32>::zero(), 0.0), None);
        assert_eq!(unit_or_none(Vec2::<f32>::zero(), -1.0), None);
        assert_eq!(
            unit_or_none(Vec2::new(-3.0_f32, 4.0), 0.0),
            Some(Vec2::new(-0.6, 0.8))
        );
    }
}
