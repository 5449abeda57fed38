//! Plane geometry of the world in `f64`: oriented rectangles (contact by separating axes),
//! axis-aligned obstructions (line of sight by segment clipping) and sensor sectors.
//!
//! Points, vectors, headings and poses are `nalgebra`'s ([`Point2`], [`Vector2`],
//! [`UnitComplex`], [`nalgebra::Isometry2`]); only the intersection tests are our own. The
//! no_std controller does not use nalgebra: it keeps its own `Vec2`, generic over the scalar,
//! so that the same code runs in `f32` and in the firmware's fixed point.
//!
//! Bit for bit: every result here is the one of the former hand-written vector code (the same
//! products summed in the same order; nalgebra's `dot` of two `Vector2` is `x·x' + y·y'`, and
//! `UnitComplex` rotates `(x, y)` to `(re·x − im·y, im·x + re·y)`).
//!
//! `parry2d-f64` (0.31) was measured against [`overlaps`] and [`Aabb::blocks`] and not
//! adopted. Outcomes were the same, bit for bit: on 10⁶ world-like calls of each, on 2·10⁴
//! contact and sight boundaries found by bisection, and, swapped into the world, on every row
//! of a sweep of all 50,100 cases. Speed was not: per call its cuboid–cuboid test took about
//! 54 ns against our 19 ns, its AABB ray cast 49 ns and its AABB–segment test 51 ns against
//! our 32 ns, and `sil reproduce` took 5.85 s against 4.56 s (medians of 5 alternated runs).
//! It also works in `glam` types, not nalgebra's.

pub use nalgebra::{Isometry2, Point2, UnitComplex, Vector2};
use serde::{Serialize, Serializer};

/// A heading's unit vector `(cos ψ, sin ψ)`, exactly as the rotation holds it.
pub fn direction(h: &UnitComplex<f64>) -> Vector2<f64> {
    Vector2::new(h.re, h.im)
}

/// `v` turned +90°, exactly (no rounding: a swap and a sign).
pub fn perp(v: &Vector2<f64>) -> Vector2<f64> {
    Vector2::new(-v.y, v.x)
}

/// The heading of unit vector `(x, y)` (not normalised: the caller passes a unit vector).
pub fn heading(x: f64, y: f64) -> UnitComplex<f64> {
    UnitComplex::from_cos_sin_unchecked(x, y)
}

/// A point as a recording holds it: `{"x": …, "y": …}`.
pub fn point(p: &Point2<f64>) -> sil_schema::Point {
    sil_schema::Point { x: p.x, y: p.y }
}

/// Serialises a point as `{"x": …, "y": …}` (the shape of the recordings), not as nalgebra's
/// array.
pub fn serialize_point<S: Serializer>(p: &Point2<f64>, s: S) -> Result<S::Ok, S::Error> {
    point(p).serialize(s)
}

/// An oriented rectangle: a vehicle's footprint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rect {
    /// Centre.
    pub center: Point2<f64>,
    /// Heading of the length, forward.
    pub heading: UnitComplex<f64>,
    /// Half length.
    pub half_length: f64,
    /// Half width.
    pub half_width: f64,
}

impl Rect {
    /// Half the extent of the projection on unit axis `u`.
    pub fn half_extent(&self, u: &Vector2<f64>) -> f64 {
        let h = direction(&self.heading);
        self.half_length * h.dot(u).abs() + self.half_width * perp(&h).dot(u).abs()
    }

    /// The four corners, counter-clockwise from front-left.
    pub fn corners(&self) -> [Point2<f64>; 4] {
        let h = direction(&self.heading);
        let l = h * self.half_length;
        let w = perp(&h) * self.half_width;
        let c = self.center;
        [c + l + w, c - l + w, c - l - w, c + l - w]
    }
}

/// Whether two rectangles overlap; touching counts (separating axes).
///
/// ```
/// use sil::model::geometry::{heading, overlaps, Point2, Rect};
/// let a = Rect { center: Point2::new(0.0, 0.0), heading: heading(0.0, 1.0), half_length: 2.0, half_width: 1.0 };
/// let touching = Rect { center: Point2::new(2.0, 0.0), ..a };
/// assert!(overlaps(&a, &touching));
/// assert!(!overlaps(&a, &Rect { center: Point2::new(2.001, 0.0), ..a }));
/// ```
pub fn overlaps(a: &Rect, b: &Rect) -> bool {
    let d = b.center - a.center;
    let (ha, hb) = (direction(&a.heading), direction(&b.heading));
    [ha, perp(&ha), hb, perp(&hb)]
        .iter()
        .all(|u| d.dot(u).abs() <= a.half_extent(u) + b.half_extent(u))
}

/// An axis-aligned rectangle: an obstruction (all obstructions are parallel to the paths).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Aabb {
    /// South-west corner.
    #[serde(serialize_with = "serialize_point")]
    pub min: Point2<f64>,
    /// North-east corner.
    #[serde(serialize_with = "serialize_point")]
    pub max: Point2<f64>,
}

impl Aabb {
    /// From two opposite corners in any order.
    pub fn from_corners(a: Point2<f64>, b: Point2<f64>) -> Aabb {
        Aabb {
            min: Point2::new(a.x.min(b.x), a.y.min(b.y)),
            max: Point2::new(a.x.max(b.x), a.y.max(b.y)),
        }
    }

    /// Whether the segment `p`–`q` meets the closed box (Liang–Barsky clipping): a line of
    /// sight that grazes an obstruction is blocked.
    ///
    /// ```
    /// use sil::model::geometry::{Aabb, Point2};
    /// let b = Aabb::from_corners(Point2::new(1.0, 1.0), Point2::new(2.0, 2.0));
    /// assert!(b.blocks(&Point2::new(0.0, 0.0), &Point2::new(3.0, 3.0)));
    /// assert!(!b.blocks(&Point2::new(0.0, 0.0), &Point2::new(3.0, 0.9)));
    /// ```
    pub fn blocks(&self, p: &Point2<f64>, q: &Point2<f64>) -> bool {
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
    pub apex: Point2<f64>,
    /// Heading of the centre line.
    pub heading: UnitComplex<f64>,
    /// Radius (m).
    pub range: f64,
    /// Cosine of half the opening angle (≤ −1 for a full circle).
    pub cos_half_angle: f64,
}

impl Sector {
    /// A sector from its opening angle in degrees.
    pub fn new(apex: Point2<f64>, heading: UnitComplex<f64>, range: f64, angle_deg: f64) -> Sector {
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
    /// use sil::model::geometry::{heading, Point2, Sector};
    /// let s = Sector::new(Point2::new(0.0, 0.0), heading(0.0, 1.0), 50.0, 90.0);
    /// assert!(s.contains(&Point2::new(10.0, 10.0 + 1e-9)));
    /// assert!(!s.contains(&Point2::new(10.0, 10.0 - 1e-6)));
    /// assert!(!s.contains(&Point2::new(0.0, 50.001)));
    /// ```
    pub fn contains(&self, p: &Point2<f64>) -> bool {
        let d = p - self.apex;
        let r2 = d.dot(&d);
        // Range first, without a square root: most slots end here.
        r2 <= self.range * self.range
            && d.dot(&direction(&self.heading)) >= r2.sqrt() * self.cos_half_angle
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Dimensions exact in binary, so that touching is an exact tie.
    fn car(center: Point2<f64>, heading: UnitComplex<f64>) -> Rect {
        Rect {
            center,
            heading,
            half_length: 2.25,
            half_width: 0.875,
        }
    }

    #[test]
    fn crossing_rectangles_touch_exactly_at_the_near_side() {
        let ego = car(Point2::new(0.0, -3.125), heading(0.0, 1.0));
        let opp = car(Point2::new(1.0, 0.0), heading(-1.0, 0.0));
        assert!(overlaps(&ego, &opp));
        let short = car(Point2::new(0.0, -3.125 - 1e-9), heading(0.0, 1.0));
        assert!(!overlaps(&short, &opp));
    }

    #[test]
    fn rotated_rectangles_use_their_own_axes() {
        // A square turned 45°: its corner reaches sqrt(2) from its centre.
        let s = 0.5_f64.sqrt();
        let a = Rect {
            center: Point2::new(0.0, 0.0),
            heading: heading(s, s),
            half_length: 1.0,
            half_width: 1.0,
        };
        let b = |x| Rect {
            center: Point2::new(x, 0.0),
            heading: heading(1.0, 0.0),
            half_length: 0.5,
            half_width: 0.5,
        };
        assert!(overlaps(&a, &b(2.0_f64.sqrt() + 0.5 - 1e-9)));
        assert!(!overlaps(&a, &b(2.0_f64.sqrt() + 0.5 + 1e-6)));
    }

    #[test]
    fn line_of_sight_past_a_building_corner() {
        let p = Point2::new;
        // Building beyond the corner (4, -7): the line from (0, -20) to (20, 0) passes the
        // corner's line x = 4 at y = -16, inside the building: hidden.
        let b = Aabb::from_corners(p(4.0, -7.0), p(1000.0, -1000.0));
        assert!(b.blocks(&p(0.0, -20.0), &p(20.0, 0.0)));
        // Through the corner point exactly: (0,-14) to (8, 0) meets x = 4 at y = -7: blocked
        // (grazing counts); a hair to the north-west of it is visible.
        assert!(b.blocks(&p(0.0, -14.0), &p(8.0, 0.0)));
        assert!(!b.blocks(&p(0.0, -14.0 + 1e-6), &p(8.0, 0.0)));
        // Parallel to a face, outside it.
        assert!(!b.blocks(&p(3.9, -20.0), &p(3.9, 0.0)));
    }

    #[test]
    fn full_circle_sector_sees_behind() {
        let o = Point2::origin();
        let s = Sector::new(o, heading(0.0, 1.0), 56.0, 360.0);
        assert!(s.contains(&Point2::new(0.0, -55.9)));
        assert!(!s.contains(&Point2::new(0.0, -56.1)));
        let wide = Sector::new(o, heading(0.0, 1.0), 50.0, 240.0);
        // 240°: everything up to 30° behind the lateral axis.
        let at = |deg: f64| {
            let r: f64 = deg.to_radians();
            Point2::new(r.cos(), r.sin()) * 10.0
        };
        assert!(wide.contains(&at(-29.9)));
        assert!(!wide.contains(&at(-30.1)));
    }

    #[test]
    fn headings_and_points_keep_their_bits_and_their_json_shape() {
        let h = heading(-1.0, 0.0);
        assert_eq!(direction(&h).x.to_bits(), (-1.0_f64).to_bits());
        assert_eq!(direction(&h).y.to_bits(), 0.0_f64.to_bits());
        assert_eq!(perp(&Vector2::new(0.0, 1.0)), Vector2::new(-1.0, 0.0));
        let b = Aabb::from_corners(Point2::new(2.0, -1.5), Point2::new(-3.0, 4.0));
        assert_eq!(
            serde_json::to_string(&b).unwrap(),
            r#"{"min":{"x":-3.0,"y":-1.5},"max":{"x":2.0,"y":4.0}}"#
        );
    }
}
