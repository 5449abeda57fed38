//! Plane geometry of the world in `f64`: vectors, oriented rectangles (contact by separating
//! axes), axis-aligned obstructions (line of sight by segment clipping) and sensor sectors.

use serde::Serialize;
use std::ops::{Add, Mul, Neg, Sub};

/// A point or vector of the local frame (x east, y north; m or m/s).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct V2 {
    /// East.
    pub x: f64,
    /// North.
    pub y: f64,
}

impl V2 {
    /// From components.
    pub const fn new(x: f64, y: f64) -> V2 {
        V2 { x, y }
    }

    /// Dot product.
    pub fn dot(self, o: V2) -> f64 {
        self.x * o.x + self.y * o.y
    }

    /// Turned +90°.
    pub fn perp(self) -> V2 {
        V2::new(-self.y, self.x)
    }

    /// Length.
    pub fn norm(self) -> f64 {
        self.dot(self).sqrt()
    }
}

impl From<V2> for sil_schema::Point {
    fn from(v: V2) -> sil_schema::Point {
        sil_schema::Point { x: v.x, y: v.y }
    }
}

impl Add for V2 {
    type Output = V2;
    fn add(self, o: V2) -> V2 {
        V2::new(self.x + o.x, self.y + o.y)
    }
}

impl Sub for V2 {
    type Output = V2;
    fn sub(self, o: V2) -> V2 {
        V2::new(self.x - o.x, self.y - o.y)
    }
}

impl Mul<f64> for V2 {
    type Output = V2;
    fn mul(self, k: f64) -> V2 {
        V2::new(self.x * k, self.y * k)
    }
}

impl Neg for V2 {
    type Output = V2;
    fn neg(self) -> V2 {
        V2::new(-self.x, -self.y)
    }
}

/// An oriented rectangle: a vehicle's footprint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rect {
    /// Centre.
    pub center: V2,
    /// Unit vector along the length, forward.
    pub heading: V2,
    /// Half length.
    pub half_length: f64,
    /// Half width.
    pub half_width: f64,
}

impl Rect {
    /// Half the extent of the projection on unit axis `u`.
    pub fn half_extent(&self, u: V2) -> f64 {
        self.half_length * self.heading.dot(u).abs()
            + self.half_width * self.heading.perp().dot(u).abs()
    }

    /// The four corners, counter-clockwise from front-left.
    pub fn corners(&self) -> [V2; 4] {
        let l = self.heading * self.half_length;
        let w = self.heading.perp() * self.half_width;
        let c = self.center;
        [c + l + w, c - l + w, c - l - w, c + l - w]
    }
}

/// Whether two rectangles overlap; touching counts (separating axes).
///
/// ```
/// use sil::world::geometry::{overlaps, Rect, V2};
/// let a = Rect { center: V2::new(0.0, 0.0), heading: V2::new(0.0, 1.0), half_length: 2.0, half_width: 1.0 };
/// let touching = Rect { center: V2::new(2.0, 0.0), ..a };
/// assert!(overlaps(&a, &touching));
/// assert!(!overlaps(&a, &Rect { center: V2::new(2.001, 0.0), ..a }));
/// ```
pub fn overlaps(a: &Rect, b: &Rect) -> bool {
    let d = b.center - a.center;
    [a.heading, a.heading.perp(), b.heading, b.heading.perp()]
        .into_iter()
        .all(|u| d.dot(u).abs() <= a.half_extent(u) + b.half_extent(u))
}

/// An axis-aligned rectangle: an obstruction (all obstructions are parallel to the paths).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Aabb {
    /// South-west corner.
    pub min: V2,
    /// North-east corner.
    pub max: V2,
}

impl Aabb {
    /// From two opposite corners in any order.
    pub fn from_corners(a: V2, b: V2) -> Aabb {
        Aabb {
            min: V2::new(a.x.min(b.x), a.y.min(b.y)),
            max: V2::new(a.x.max(b.x), a.y.max(b.y)),
        }
    }

    /// Whether the segment `p`–`q` meets the closed box (Liang–Barsky clipping): a line of
    /// sight that grazes an obstruction is blocked.
    ///
    /// ```
    /// use sil::world::geometry::{Aabb, V2};
    /// let b = Aabb::from_corners(V2::new(1.0, 1.0), V2::new(2.0, 2.0));
    /// assert!(b.blocks(V2::new(0.0, 0.0), V2::new(3.0, 3.0)));
    /// assert!(!b.blocks(V2::new(0.0, 0.0), V2::new(3.0, 0.9)));
    /// ```
    pub fn blocks(&self, p: V2, q: V2) -> bool {
        let d = q - p;
        let mut lo = 0.0_f64;
        let mut hi = 1.0_f64;
        let slabs = [
            (-d.x, p.x - self.min.x),
            (d.x, self.max.x - p.x),
            (-d.y, p.y - self.min.y),
            (d.y, self.max.y - p.y),
        ];
        for (den, num) in slabs {
            if den == 0.0 {
                if num < 0.0 {
                    return false;
                }
            } else {
                let r = num / den;
                if den < 0.0 {
                    lo = lo.max(r);
                } else {
                    hi = hi.min(r);
                }
                if lo > hi {
                    return false;
                }
            }
        }
        true
    }
}

/// A circular sector: a sensor's field of view.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sector {
    /// Apex.
    pub apex: V2,
    /// Unit vector of the centre line.
    pub heading: V2,
    /// Radius (m).
    pub range: f64,
    /// Cosine of half the opening angle (≤ −1 for a full circle).
    pub cos_half_angle: f64,
}

impl Sector {
    /// A sector from its opening angle in degrees.
    pub fn new(apex: V2, heading: V2, range: f64, angle_deg: f64) -> Sector {
        let half = (angle_deg * 0.5).to_radians();
        let cos_half_angle = if angle_deg >= 360.0 { -2.0 } else { half.cos() };
        Sector {
            apex,
            heading,
            range,
            cos_half_angle,
        }
    }

    /// Whether `p` lies in the closed sector.
    ///
    /// ```
    /// use sil::world::geometry::{Sector, V2};
    /// let s = Sector::new(V2::new(0.0, 0.0), V2::new(0.0, 1.0), 50.0, 90.0);
    /// assert!(s.contains(V2::new(10.0, 10.0 + 1e-9)));
    /// assert!(!s.contains(V2::new(10.0, 10.0 - 1e-6)));
    /// assert!(!s.contains(V2::new(0.0, 50.001)));
    /// ```
    pub fn contains(&self, p: V2) -> bool {
        let d = p - self.apex;
        let r2 = d.dot(d);
        // Range first, without a square root: most slots end here.
        r2 <= self.range * self.range && d.dot(self.heading) >= r2.sqrt() * self.cos_half_angle
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Dimensions exact in binary, so that touching is an exact tie.
    fn car(center: V2, heading: V2) -> Rect {
        Rect {
            center,
            heading,
            half_length: 2.25,
            half_width: 0.875,
        }
    }

    #[test]
    fn crossing_rectangles_touch_exactly_at_the_near_side() {
        let ego = car(V2::new(0.0, -3.125), V2::new(0.0, 1.0));
        let opp = car(V2::new(1.0, 0.0), V2::new(-1.0, 0.0));
        assert!(overlaps(&ego, &opp));
        let short = car(V2::new(0.0, -3.125 - 1e-9), V2::new(0.0, 1.0));
        assert!(!overlaps(&short, &opp));
    }

    #[test]
    fn rotated_rectangles_use_their_own_axes() {
        // A square turned 45°: its corner reaches sqrt(2) from its centre.
        let h = V2::new(1.0, 1.0) * (0.5_f64.sqrt());
        let a = Rect {
            center: V2::new(0.0, 0.0),
            heading: h,
            half_length: 1.0,
            half_width: 1.0,
        };
        let b = |x| Rect {
            center: V2::new(x, 0.0),
            heading: V2::new(1.0, 0.0),
            half_length: 0.5,
            half_width: 0.5,
        };
        assert!(overlaps(&a, &b(2.0_f64.sqrt() + 0.5 - 1e-9)));
        assert!(!overlaps(&a, &b(2.0_f64.sqrt() + 0.5 + 1e-6)));
    }

    #[test]
    fn line_of_sight_past_a_building_corner() {
        // Building beyond the corner (4, -7): the line from (0, -20) to (20, 0) passes the
        // corner's line x = 4 at y = -16, inside the building: hidden.
        let b = Aabb::from_corners(V2::new(4.0, -7.0), V2::new(1000.0, -1000.0));
        assert!(b.blocks(V2::new(0.0, -20.0), V2::new(20.0, 0.0)));
        // Through the corner point exactly: (0,-14) to (8, 0) meets x = 4 at y = -7: blocked
        // (grazing counts); a hair to the north-west of it is visible.
        assert!(b.blocks(V2::new(0.0, -14.0), V2::new(8.0, 0.0)));
        assert!(!b.blocks(V2::new(0.0, -14.0 + 1e-6), V2::new(8.0, 0.0)));
        // Parallel to a face, outside it.
        assert!(!b.blocks(V2::new(3.9, -20.0), V2::new(3.9, 0.0)));
    }

    #[test]
    fn full_circle_sector_sees_behind() {
        let s = Sector::new(V2::new(0.0, 0.0), V2::new(0.0, 1.0), 56.0, 360.0);
        assert!(s.contains(V2::new(0.0, -55.9)));
        assert!(!s.contains(V2::new(0.0, -56.1)));
        let wide = Sector::new(V2::new(0.0, 0.0), V2::new(0.0, 1.0), 50.0, 240.0);
        // 240°: everything up to 30° behind the lateral axis.
        let at = |deg: f64| V2::new(deg.to_radians().cos(), deg.to_radians().sin()) * 10.0;
        assert!(wide.contains(at(-29.9)));
        assert!(!wide.contains(at(-30.1)));
    }
}
