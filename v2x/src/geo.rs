//! WGS84 ↔ the scenario's local frame (x = east, y = north, metres).
//!
//! The local frame is the tangent plane (ENU) at an anchor on the WGS84 ellipsoid (height 0).
//! Every point is taken on the ellipsoid (height 0): `to_local` maps it through ECEF to the
//! anchor's east/north axes and drops the up component (a point 200 m away lies ~3 mm below
//! the plane); `to_wgs84` is the exact inverse of that map on the ellipsoid. Exact WGS84
//! constants (NIMA TR8350.2, 3rd ed., Table 3.1): a = 6 378 137 m, 1/f = 298.257 223 563.
//!
//! Meant for scenario extents (hundreds of metres, a few km at most); beyond a few hundred
//! km the tangent plane stops being a sensible map, though nothing panics.

/// WGS84 semi-major axis, metres.
const A: f64 = 6_378_137.0;
/// WGS84 flattening.
const F: f64 = 1.0 / 298.257_223_563;
/// First eccentricity squared, e² = f(2 − f).
const E2: f64 = F * (2.0 - F);

/// The CAM's `Latitude` "unavailable" (TS 102 894-2: 900000001, in 0.1 µdeg).
pub const LATITUDE_UNAVAILABLE: i32 = 900_000_001;
/// The CAM's `Longitude` "unavailable" (TS 102 894-2: 1800000001, in 0.1 µdeg).
pub const LONGITUDE_UNAVAILABLE: i32 = 1_800_000_001;

/// Geodetic (radians, height in metres) to ECEF (metres).
fn geodetic_to_ecef(lat: f64, lon: f64, h: f64) -> [f64; 3] {
    let (sl, cl) = lat.sin_cos();
    let (so, co) = lon.sin_cos();
    let n = A / (1.0 - E2 * sl * sl).sqrt();
    [
        (n + h) * cl * co,
        (n + h) * cl * so,
        (n * (1.0 - E2) + h) * sl,
    ]
}

/// ECEF (metres) to geodetic latitude and longitude (radians) by the fixed-point iteration
/// tan φ = (z + e²·N(φ)·sin φ) / p, started from the spherical-height guess
/// tan φ = z / (p(1 − e²)). Near the surface it contracts by a factor ≈ e² per step, so ten
/// steps are far more than the ~4 needed for 1e-15 rad; on the polar axis (p = 0) it gives
/// ±90° at once.
fn ecef_to_geodetic(p: [f64; 3]) -> (f64, f64) {
    let [x, y, z] = p;
    let rho = x.hypot(y);
    let mut lat = z.atan2(rho * (1.0 - E2));
    for _ in 0..10 {
        let s = lat.sin();
        let n = A / (1.0 - E2 * s * s).sqrt();
        let next = (z + E2 * n * s).atan2(rho);
        let done = (next - lat).abs() < 1e-15;
        lat = next;
        if done {
            break;
        }
    }
    (lat, y.atan2(x))
}

/// Wraps degrees of longitude to [−180, 180).
fn wrap_lon_deg(lon: f64) -> f64 {
    let w = (lon + 180.0).rem_euclid(360.0) - 180.0;
    // rem_euclid can return 360.0 itself for tiny negative inputs.
    if w >= 180.0 {
        w - 360.0
    } else {
        w
    }
}

/// A local tangent-plane frame (x = east, y = north, metres) anchored at a point of the WGS84
/// ellipsoid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LocalFrame {
    lat0_deg: f64,
    lon0_deg: f64,
    origin: [f64; 3],
    /// Rows: the east, north and up unit vectors of the anchor in ECEF.
    axes: [[f64; 3]; 3],
}

impl LocalFrame {
    /// A frame anchored at (`lat_deg`, `lon_deg`), height 0. Latitude is clamped to
    /// [−90, 90]; longitude is taken modulo 360. With a non-finite anchor every conversion
    /// returns NaN.
    pub fn new(lat_deg: f64, lon_deg: f64) -> Self {
        let lat0_deg = lat_deg.clamp(-90.0, 90.0);
        let lon0_deg = wrap_lon_deg(lon_deg);
        let (lat, lon) = (lat0_deg.to_radians(), lon0_deg.to_radians());
        let (sl, cl) = lat.sin_cos();
        let (so, co) = lon.sin_cos();
        Self {
            lat0_deg,
            lon0_deg,
            origin: geodetic_to_ecef(lat, lon, 0.0),
            axes: [
                [-so, co, 0.0],
                [-sl * co, -sl * so, cl],
                [cl * co, cl * so, sl],
            ],
        }
    }

    /// The anchor (latitude, longitude) in degrees, as used (clamped / wrapped).
    pub fn anchor(&self) -> (f64, f64) {
        (self.lat0_deg, self.lon0_deg)
    }

    /// The (east, north) in metres of the ellipsoid point (`lat_deg`, `lon_deg`): ECEF, then
    /// the anchor's east and north axes; the up component is dropped. NaN in → NaN out.
    pub fn to_local(&self, lat_deg: f64, lon_deg: f64) -> (f64, f64) {
        let p = geodetic_to_ecef(lat_deg.to_radians(), lon_deg.to_radians(), 0.0);
        let d = [
            p[0] - self.origin[0],
            p[1] - self.origin[1],
            p[2] - self.origin[2],
        ];
        let dot = |r: [f64; 3]| r[0] * d[0] + r[1] * d[1] + r[2] * d[2];
        (dot(self.axes[0]), dot(self.axes[1]))
    }

    /// The ellipsoid point (latitude, longitude in [−180, 180)) in degrees whose
    /// [`to_local`](Self::to_local) is (`east_m`, `north_m`).
    ///
    /// A first guess takes the tangent-plane point through ECEF to geodetic (the iteration
    /// above); Newton steps on `to_local`, with the Jacobian approximated by
    /// the local radii (meridian M, prime vertical N·cos φ), then remove the ~d²/2R height of
    /// the plane above the ellipsoid. Within a few km each step gains ~5 orders of magnitude;
    /// at most 8 are taken, stopping below 10 nm. NaN in → NaN out.
    pub fn to_wgs84(&self, east_m: f64, north_m: f64) -> (f64, f64) {
        let [e, n, _] = self.axes;
        let p = [
            self.origin[0] + east_m * e[0] + north_m * n[0],
            self.origin[1] + east_m * e[1] + north_m * n[1],
            self.origin[2] + east_m * e[2] + north_m * n[2],
        ];
        let (mut lat, mut lon) = ecef_to_geodetic(p);
        for _ in 0..8 {
            let (ge, gn) = self.to_local(lat.to_degrees(), lon.to_degrees());
            let (re, rn) = (east_m - ge, north_m - gn);
            if !(re.abs() > 1e-8 || rn.abs() > 1e-8) {
                break;
            }
            let s = lat.sin();
            let w = 1.0 - E2 * s * s;
            let m = A * (1.0 - E2) / (w * w.sqrt());
            let nn = A / w.sqrt();
            lat += rn / m;
            // At a pole the east residual cannot be fixed by longitude; leave it.
            let c = lat.cos() * nn;
            if c.abs() > 1e-3 {
                lon += re / c;
            }
        }
        (lat.to_degrees(), wrap_lon_deg(lon.to_degrees()))
    }
}

/// Latitude and longitude in degrees to the CAM's units of 0.1 µdeg (1e-7°), rounded to
/// nearest. Latitude is clamped to [−90, 90] and longitude wrapped to [−180, 180); a
/// non-finite value gives [`LATITUDE_UNAVAILABLE`] / [`LONGITUDE_UNAVAILABLE`].
pub fn to_cam_units(lat_deg: f64, lon_deg: f64) -> (i32, i32) {
    let lat = if lat_deg.is_finite() {
        (lat_deg.clamp(-90.0, 90.0) * 1e7).round() as i32
    } else {
        LATITUDE_UNAVAILABLE
    };
    let lon = if lon_deg.is_finite() {
        (wrap_lon_deg(lon_deg) * 1e7).round() as i32
    } else {
        LONGITUDE_UNAVAILABLE
    };
    (lat, lon)
}

/// The inverse of [`to_cam_units`]: degrees from 0.1 µdeg. "Unavailable" or out-of-range
/// values give NaN for that coordinate.
pub fn from_cam_units(lat: i32, lon: i32) -> (f64, f64) {
    let lat = if (-900_000_000..=900_000_000).contains(&lat) {
        f64::from(lat) / 1e7
    } else {
        f64::NAN
    };
    let lon = if (-1_800_000_000..=1_800_000_000).contains(&lon) {
        f64::from(lon) / 1e7
    } else {
        f64::NAN
    };
    (lat, lon)
}

#[cfg(test)]
mod tests {
    use super::*;
    use geographiclib_rs::{Geodesic, InverseGeodesic};

    /// Stuttgart, and a point at 60° N where a degree of longitude is half as long.
    const ANCHORS: [(f64, f64); 2] = [(48.7758, 9.1829), (60.1699, 24.9384)];

    /// Points of a disc of radius 200 m: a 5 m grid plus the rim every degree.
    fn disc() -> Vec<(f64, f64)> {
        let mut v = Vec::new();
        for i in -40..=40 {
            for j in -40..=40 {
                let (e, n) = (f64::from(i) * 5.0, f64::from(j) * 5.0);
                if e.hypot(n) <= 200.0 {
                    v.push((e, n));
                }
            }
        }
        for k in 0..360 {
            let a = f64::from(k).to_radians();
            v.push((200.0 * a.sin(), 200.0 * a.cos()));
        }
        v
    }

    #[test]
    fn round_trip_below_a_millimetre() {
        for (lat0, lon0) in ANCHORS {
            let f = LocalFrame::new(lat0, lon0);
            let mut max = 0.0f64;
            for (e, n) in disc() {
                let (lat, lon) = f.to_wgs84(e, n);
                let (e2, n2) = f.to_local(lat, lon);
                max = max.max((e2 - e).hypot(n2 - n));
            }
            println!("round trip at {lat0}° N: max error {max:.3e} m");
            assert!(max < 1e-3, "{max}");
            assert!(max < 1e-7, "{max}");
        }
    }

    #[test]
    fn agrees_with_geographiclib_geodesic() {
        let g = Geodesic::wgs84();
        for (lat0, lon0) in ANCHORS {
            let f = LocalFrame::new(lat0, lon0);
            let (mut max_pos, mut max_dist) = (0.0f64, 0.0f64);
            for (e, n) in disc() {
                let (lat, lon) = f.to_wgs84(e, n);
                let (s12, azi1, _, _): (f64, f64, f64, f64) = g.inverse(lat0, lon0, lat, lon);
                let (re, rn) = (s12 * azi1.to_radians().sin(), s12 * azi1.to_radians().cos());
                max_pos = max_pos.max((re - e).hypot(rn - n));
                max_dist = max_dist.max((s12 - e.hypot(n)).abs());
            }
            println!(
                "vs geographiclib at {lat0}° N within 200 m: max position difference \
                 {max_pos:.3e} m, max distance difference {max_dist:.3e} m"
            );
            assert!(max_pos < 0.01 && max_dist < 0.01);
        }
    }

    #[test]
    fn cam_quantisation_chain_below_a_centimetre() {
        for (lat0, lon0) in ANCHORS {
            let f = LocalFrame::new(lat0, lon0);
            let mut max = 0.0f64;
            for (e, n) in disc() {
                let (lat, lon) = f.to_wgs84(e, n);
                let (qi, qo) = to_cam_units(lat, lon);
                let (lat, lon) = from_cam_units(qi, qo);
                let (e2, n2) = f.to_local(lat, lon);
                max = max.max((e2 - e).hypot(n2 - n));
            }
            // The bound is half a step in each axis: 0.5e-7° of latitude (~5.6 mm) and of
            // longitude (~3.7 mm at 48.8° N, ~2.8 mm at 60° N).
            let half_lat = 0.5e-7_f64.to_radians() * 6_367_000.0;
            let half_lon = 0.5e-7_f64.to_radians() * 6_390_000.0 * lat0.to_radians().cos();
            println!(
                "local → WGS84 → 1e-7° → WGS84 → local at {lat0}° N: max error {max:.4e} m \
                 (bound {:.4e} m)",
                half_lat.hypot(half_lon)
            );
            assert!(max < 0.01, "{max}");
            assert!(max <= half_lat.hypot(half_lon) * 1.01, "{max}");
        }
    }

    #[test]
    fn anchor_maps_to_origin_and_axes_point_right() {
        let f = LocalFrame::new(48.7758, 9.1829);
        let (e, n) = f.to_local(48.7758, 9.1829);
        assert!(e.abs() < 1e-9 && n.abs() < 1e-9);
        let (lat, lon) = f.to_wgs84(0.0, 100.0);
        assert!(lat > 48.7758 && (lon - 9.1829).abs() < 1e-9);
        let (lat, lon) = f.to_wgs84(100.0, 0.0);
        assert!(lon > 9.1829 && (lat - 48.7758).abs() < 1e-6);
    }

    #[test]
    fn cam_units_edges() {
        assert_eq!(
            to_cam_units(48.77580004, 9.18289996),
            (487_758_000, 91_829_000)
        );
        assert_eq!(
            to_cam_units(f64::NAN, f64::INFINITY),
            (LATITUDE_UNAVAILABLE, LONGITUDE_UNAVAILABLE)
        );
        assert_eq!(to_cam_units(95.0, 190.0), (900_000_000, -1_700_000_000));
        assert_eq!(to_cam_units(-90.0, -180.0), (-900_000_000, -1_800_000_000));
        let (a, b) = from_cam_units(LATITUDE_UNAVAILABLE, LONGITUDE_UNAVAILABLE);
        assert!(a.is_nan() && b.is_nan());
        assert_eq!(from_cam_units(487_758_000, 91_829_000), (48.7758, 9.1829));
    }

    #[test]
    fn non_finite_and_extreme_inputs_do_not_panic() {
        let f = LocalFrame::new(48.7758, 9.1829);
        let (e, n) = f.to_local(f64::NAN, 9.0);
        assert!(e.is_nan() && n.is_nan());
        let (lat, lon) = f.to_wgs84(f64::NAN, 0.0);
        assert!(lat.is_nan() || lon.is_nan());
        let _ = f.to_wgs84(1e7, -1e7);
        let _ = f.to_wgs84(f64::INFINITY, 0.0);
        let pole = LocalFrame::new(90.0, 0.0);
        let (lat, lon) = pole.to_wgs84(10.0, 10.0);
        let (e, n) = pole.to_local(lat, lon);
        assert!(
            (e - 10.0).abs() < 1e-6 && (n - 10.0).abs() < 1e-6,
            "{e} {n}"
        );
        assert_eq!(LocalFrame::new(100.0, 370.0).anchor(), (90.0, 10.0));
    }

    proptest::proptest! {
        #[test]
        fn round_trip_anywhere(
            lat0 in -85f64..85.0, lon0 in -180f64..180.0,
            e in -200f64..200.0, n in -200f64..200.0,
        ) {
            let f = LocalFrame::new(lat0, lon0);
            let (lat, lon) = f.to_wgs84(e, n);
            let (e2, n2) = f.to_local(lat, lon);
            proptest::prop_assert!((e2 - e).hypot(n2 - n) < 1e-6);
        }
    }
}
