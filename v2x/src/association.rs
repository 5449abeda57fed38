//! Which reports are the same road user: pure functions on [`Report`]s, the state one source
//! measured (a CAM station's own, or a roadside unit's perceived object of a CPM), for the
//! on-board unit ([`crate::receiver`]).
//!
//! - **The ego** ([`ego_score`]): a roadside unit reports the ego too. A perceived object is
//!   the ego when, at its measurement time, its position lies within the position gate of the
//!   ego's centre *and* its velocity within the velocity gate of the ego's (and, both moving,
//!   in the same direction within [`Gates::max_angle_deg`]); of the objects of one CPM at most
//!   the one with the smallest score is the ego.
//! - **Two reports of one road user** ([`same_road_user`]): propagated to the newer of their
//!   measurement times, their positions agree within a χ² gate built from both confidences,
//!   their velocities agree, their classes are compatible.
//! - **Which state wins** ([`winner`], [`velocity_winner`]): the position of the one with the
//!   smaller position variance at the newer measurement time (the older one pays its velocity
//!   uncertainty over its age), with it its measurement time; the velocity of the one with
//!   the smaller velocity σ (a CAM's speed and heading, an RSU's position).
//!
//! The gates are χ² gates of 2 degrees of freedom at 99 % (quantile −2 ln 0.01 = 9.2103) on
//! the sum of the reports' covariances plus a floor: the floor is the radius the gate keeps
//! when both confidences are zero (it covers what the confidences do not state: the reference
//! point moved to the centre, quantisation, acceleration between the two times).
//!
//! ```
//! use controller::io::ObjectClass;
//! use v2x::association::{cov_of_axes, same_road_user, Gates, Report};
//! let cam = Report {
//!     t_us: 1_000_000,
//!     position: [10.0, 0.0],
//!     position_cov: Some(cov_of_axes(1.0, 1.0)),
//!     velocity: Some([-10.0, 0.0]),
//!     velocity_sigma: 0.2,
//!     class: ObjectClass::Car,
//! };
//! // The roadside unit saw it 0.1 s earlier, 1 m further east: the same car.
//! let cpm = Report { t_us: 900_000, position: [11.0, 0.2], ..cam };
//! assert!(same_road_user(&cam, &cpm, &Gates::default()).is_some());
//! // One moving north at the same place is another road user.
//! let north = Report { velocity: Some([0.0, 10.0]), ..cpm };
//! assert!(same_road_user(&cam, &north, &Gates::default()).is_none());
//! ```

use controller::io::ObjectClass;

/// The χ² quantile of 2 degrees of freedom at 99 %: −2 ln 0.01 (the gates' probability:
/// a true pair falls outside with 1 %).
pub const CHI2_2DOF_99: f64 = 9.210_340_371_976_184;

/// The 95 % radius of a 2-D normal, in σ: √(−2 ln 0.05) (a CAM's confidence ellipse is the
/// 95 % ellipse, CDD TS 102 894-2 PosConfidenceEllipse; as [`crate::gnss`] fills it).
pub const ELLIPSE_95_SIGMAS: f64 = 2.447_746_830_680_816;

/// The two-sided 95 % quantile of a 1-D normal, in σ (a CPM's per-coordinate and velocity
/// confidences are 95 %, CDD 2.2.1 CoordinateConfidence, SpeedConfidence).
pub const AXIS_95_SIGMAS: f64 = 1.959_963_984_540_054;

/// A 2×2 covariance (m² or (m/s)²), rows east, north.
pub type Cov = [[f64; 2]; 2];

/// A road user's state as one source measured it, in the scenario's frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Report {
    /// Measurement time (SIL µs).
    pub t_us: i64,
    /// The road user's centre (east, north; m).
    pub position: [f64; 2],
    /// The position's covariance; `None`: the source states no usable confidence (such a
    /// report is never associated with another).
    pub position_cov: Option<Cov>,
    /// Velocity over ground (east, north; m/s); `None`: not reported.
    pub velocity: Option<[f64; 2]>,
    /// The velocity's σ per axis (m/s).
    pub velocity_sigma: f64,
    /// Class.
    pub class: ObjectClass,
}

impl Report {
    /// The report propagated to `t_us` at constant velocity: the position moves by v·Δt, its
    /// covariance grows by (σ_v·Δt)² per axis (no velocity: it stays, and grows by nothing).
    pub fn at(&self, t_us: i64) -> Report {
        let dt = t_us.saturating_sub(self.t_us) as f64 * 1e-6;
        let Some(v) = self.velocity else {
            return Report { t_us, ..*self };
        };
        let grow = (self.velocity_sigma * dt).powi(2);
        Report {
            t_us,
            position: [self.position[0] + v[0] * dt, self.position[1] + v[1] * dt],
            position_cov: self.position_cov.map(|c| add(c, diag(grow))),
            ..*self
        }
    }

    /// The trace of the position covariance (m²): the report's position variance; `None`
    /// without a usable confidence.
    pub fn variance(&self) -> Option<f64> {
        self.position_cov.map(|c| c[0][0] + c[1][1])
    }
}

/// The gates' parameters (each default an assumption, argued in its field's comment).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gates {
    /// The position gate's floor (m): its radius with zero confidences. Default 1.0 m:
    /// ASSUMPTION, above what the confidences leave out (the CAM's centre is its reference
    /// point moved half a length back along a heading with a few degrees of error, 0.1 m;
    /// a camera's box centre against the true centre, a few decimetres; 1 cm quantisation)
    /// and below the closest two road users on the crossing's perpendicular roads can come
    /// (1.8 m: [`ego_score`]).
    pub position_floor_m: f64,
    /// The velocity gate's floor (m/s). Default 0.5 m/s: ASSUMPTION, a tracker's velocity
    /// lag and the ego's interpolated state; below the slowest crossing opponent's speed
    /// (5 km/h = 1.39 m/s, the paper's slowest cyclist).
    pub velocity_floor_mps: f64,
    /// The largest acceleration a road user keeps between the two measurement times
    /// (m/s²): the velocity gate widens by it × Δt and the position gate by ½ × it × Δt².
    /// Default 6 m/s²: ASSUMPTION, a firm brake of a passenger car (0.6 g; an emergency
    /// brake reaches ~9 m/s², but rarely within the 0.1–0.3 s between a CAM and a CPM).
    pub accel_mps2: f64,
    /// Below this speed (m/s) a velocity has no direction to compare. Default 2 m/s:
    /// ASSUMPTION, where a 0.3 m/s velocity σ (a roadside sensor's) turns the direction by
    /// 8.5° (1 σ).
    pub moving_mps: f64,
    /// The largest angle (°) between the velocities of two moving reports of one road user.
    /// Default 45°: the crossing's roads are perpendicular (90°), oncoming traffic is at
    /// 180°; a heading σ of 3° (a roadside tracker's) and 8.5° at 2 m/s stay far inside.
    pub max_angle_deg: f64,
}

impl Default for Gates {
    fn default() -> Gates {
        Gates {
            position_floor_m: 1.0,
            velocity_floor_mps: 0.5,
            accel_mps2: 6.0,
            moving_mps: 2.0,
            max_angle_deg: 45.0,
        }
    }
}

fn diag(v: f64) -> Cov {
    [[v, 0.0], [0.0, v]]
}

fn add(a: Cov, b: Cov) -> Cov {
    [
        [a[0][0] + b[0][0], a[0][1] + b[0][1]],
        [a[1][0] + b[1][0], a[1][1] + b[1][1]],
    ]
}

/// The covariance of a 95 % confidence ellipse (a CAM's `PosConfidenceEllipse`): semi-axes
/// in m, the major axis's orientation in degrees clockwise from north.
///
/// ```
/// let c = v2x::association::cov_of_ellipse(2.447_746_830_680_816, 2.447_746_830_680_816, 0.0);
/// assert!((c[0][0] - 1.0).abs() < 1e-12 && (c[1][1] - 1.0).abs() < 1e-12);
/// ```
pub fn cov_of_ellipse(semi_major_m: f64, semi_minor_m: f64, orientation_deg: f64) -> Cov {
    let (a, b) = (
        semi_major_m / ELLIPSE_95_SIGMAS,
        semi_minor_m / ELLIPSE_95_SIGMAS,
    );
    // The major axis's unit vector (east, north) at `orientation_deg` clockwise from north.
    let (s, c) = orientation_deg.to_radians().sin_cos();
    let (u, w) = ([s, c], [c, -s]);
    let (a2, b2) = (a * a, b * b);
    [
        [
            a2 * u[0] * u[0] + b2 * w[0] * w[0],
            a2 * u[0] * u[1] + b2 * w[0] * w[1],
        ],
        [
            a2 * u[1] * u[0] + b2 * w[1] * w[0],
            a2 * u[1] * u[1] + b2 * w[1] * w[1],
        ],
    ]
}

/// The covariance of 95 % per-axis confidences (a CPM object's x and y confidences, m).
///
/// ```
/// let c = v2x::association::cov_of_axes(1.959_963_984_540_054, 0.0);
/// assert!((c[0][0] - 1.0).abs() < 1e-12 && c[1][1] == 0.0);
/// ```
pub fn cov_of_axes(x_m: f64, y_m: f64) -> Cov {
    let (sx, sy) = (x_m / AXIS_95_SIGMAS, y_m / AXIS_95_SIGMAS);
    [[sx * sx, 0.0], [0.0, sy * sy]]
}

/// dᵀ C⁻¹ d, with C the covariance plus the floor's isotropic variance
/// ((floor)² / [`CHI2_2DOF_99`], so that a zero covariance gates at exactly `floor_m`), if it
/// is within [`CHI2_2DOF_99`].
pub fn gate(d: [f64; 2], cov: Cov, floor_m: f64) -> Option<f64> {
    let c = add(cov, diag(floor_m * floor_m / CHI2_2DOF_99));
    let det = c[0][0] * c[1][1] - c[0][1] * c[1][0];
    if !det.is_finite() || det <= 0.0 {
        return None;
    }
    let m =
        (c[1][1] * d[0] * d[0] - (c[0][1] + c[1][0]) * d[0] * d[1] + c[0][0] * d[1] * d[1]) / det;
    (m.is_finite() && m <= CHI2_2DOF_99).then_some(m)
}

fn norm(v: [f64; 2]) -> f64 {
    v[0].hypot(v[1])
}

/// Whether two velocities (σ per axis each, measured `dt_s` apart) can be one road user's:
/// their difference within the χ² gate of both σ plus the floor and `accel × dt`; both moving
/// faster than [`Gates::moving_mps`], their directions within [`Gates::max_angle_deg`].
/// A missing velocity agrees with anything (there is nothing to compare).
pub fn velocities_agree(
    a: Option<[f64; 2]>,
    sigma_a: f64,
    b: Option<[f64; 2]>,
    sigma_b: f64,
    dt_s: f64,
    g: &Gates,
) -> bool {
    let (Some(a), Some(b)) = (a, b) else {
        return true;
    };
    let floor = g.velocity_floor_mps + g.accel_mps2 * dt_s.abs();
    let d = [a[0] - b[0], a[1] - b[1]];
    if gate(d, diag(sigma_a * sigma_a + sigma_b * sigma_b), floor).is_none() {
        return false;
    }
    let (na, nb) = (norm(a), norm(b));
    if na < g.moving_mps || nb < g.moving_mps {
        return true;
    }
    let cos = (a[0] * b[0] + a[1] * b[1]) / (na * nb);
    cos >= g.max_angle_deg.to_radians().cos()
}

/// Whether two classes can be one road user's: equal, either unknown, or both of one group
/// a sensor confuses (car and truck by size; bicycle and motorcycle, two-wheelers).
pub fn classes_compatible(a: ObjectClass, b: ObjectClass) -> bool {
    use ObjectClass::*;
    matches!(
        (a, b),
        (Unknown, _)
            | (_, Unknown)
            | (Car | Truck, Car | Truck)
            | (Bicycle | Motorcycle, Bicycle | Motorcycle)
            | (Pedestrian, Pedestrian)
    )
}

/// Whether `a` and `b` are one road user: propagated to the newer of their measurement
/// times, positions within the χ² gate of both covariances (plus the floor and the
/// acceleration's ½·a·Δt²), velocities agreeing ([`velocities_agree`]), classes compatible.
/// Its score (the Mahalanobis distance², smaller is closer) if so.
pub fn same_road_user(a: &Report, b: &Report, g: &Gates) -> Option<f64> {
    if !classes_compatible(a.class, b.class) {
        return None;
    }
    let t = a.t_us.max(b.t_us);
    let dt = a.t_us.abs_diff(b.t_us) as f64 * 1e-6;
    if !velocities_agree(
        a.velocity,
        a.velocity_sigma,
        b.velocity,
        b.velocity_sigma,
        dt,
        g,
    ) {
        return None;
    }
    let (pa, pb) = (a.at(t), b.at(t));
    let cov = add(pa.position_cov?, pb.position_cov?);
    let d = [
        pa.position[0] - pb.position[0],
        pa.position[1] - pb.position[1],
    ];
    gate(d, cov, g.position_floor_m + 0.5 * g.accel_mps2 * dt * dt)
}

/// Which of two reports of one road user the controller is handed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Winner {
    /// The first.
    First,
    /// The second.
    Second,
}

/// The report whose position variance is smaller at the newer of the two measurement times
/// (the older one propagated there: its variance grows by its velocity σ² × age²); a tie,
/// or no confidence on either side, goes to the first (the caller passes the CAM first: the
/// road user's own state). A report without a confidence loses against one with.
pub fn winner(first: &Report, second: &Report) -> Winner {
    let t = first.t_us.max(second.t_us);
    match (first.at(t).variance(), second.at(t).variance()) {
        (Some(a), Some(b)) if b < a => Winner::Second,
        (None, Some(_)) => Winner::Second,
        _ => Winner::First,
    }
}

/// The report whose velocity is the more precise (the smaller velocity σ; a report without a
/// velocity loses; a tie goes to the first). The fused object takes its position from
/// [`winner`] and its velocity from this: over a few hundred milliseconds of prediction the
/// velocity's error moves the predicted crash more than a metre of position error does.
///
/// ```
/// use v2x::association::{velocity_winner, Report, Winner};
/// use controller::io::ObjectClass;
/// let cam = Report { t_us: 0, position: [0.0, 0.0], position_cov: None,
///     velocity: Some([5.0, 0.0]), velocity_sigma: 0.1, class: ObjectClass::Car };
/// let cpm = Report { velocity_sigma: 0.3, ..cam };
/// assert_eq!(velocity_winner(&cam, &cpm), Winner::First);
/// assert_eq!(velocity_winner(&cpm, &cam), Winner::Second);
/// ```
pub fn velocity_winner(first: &Report, second: &Report) -> Winner {
    match (first.velocity, second.velocity) {
        (Some(_), Some(_)) if second.velocity_sigma < first.velocity_sigma => Winner::Second,
        (None, Some(_)) => Winner::Second,
        _ => Winner::First,
    }
}

/// The ego's state at a perceived object's measurement time: its centre and, when the unit
/// is told it, its velocity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ego {
    /// The ego's centre (east, north; m).
    pub position: [f64; 2],
    /// Its velocity (m/s), if known.
    pub velocity: Option<[f64; 2]>,
}

/// Whether a perceived object `o` is the ego, and its score (smaller is closer) if it is:
/// its position within the χ² gate of its own covariance plus the floor (the ego's state is
/// the SIL's truth: ASSUMPTION, a real unit adds its own positioning error), and its velocity
/// agreeing with the ego's ([`velocities_agree`], the ego's σ 0, no time between them).
/// Without the object's confidence the floor alone gates; without either velocity, position
/// alone.
///
/// Why the crossing opponent is not taken for the ego: the two drive on perpendicular roads,
/// so their velocities differ by √(v_ego² + v_opp²) ≥ 1.39 m/s (the paper's slowest opponent,
/// a cyclist at 5 km/h), beyond the velocity gate (√(χ²·σ_v² + floor²) = 1.04 m/s at a
/// roadside sensor's σ_v of 0.3 m/s), and, both moving faster than 2 m/s, their directions
/// differ by 90° > 45°. Two boxes that do not overlap, one along each road, keep their centres
/// ≥ min((w_ego + l_opp)/2, (l_ego + w_opp)/2) apart: 1.8 m for the 4.6 × 1.8 m ego and a
/// 1.8 × 0.6 m cyclist, 3.2 m for a car. And of one CPM only the closest candidate is the ego.
pub fn ego_score(o: &Report, ego: &Ego, g: &Gates) -> Option<f64> {
    if !velocities_agree(o.velocity, o.velocity_sigma, ego.velocity, 0.0, 0.0, g) {
        return None;
    }
    let d = [
        o.position[0] - ego.position[0],
        o.position[1] - ego.position[1],
    ];
    gate(
        d,
        o.position_cov.unwrap_or([[0.0; 2]; 2]),
        g.position_floor_m,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn car(t_us: i64, position: [f64; 2], velocity: [f64; 2], sigma_m: f64) -> Report {
        Report {
            t_us,
            position,
            position_cov: Some(diag(sigma_m * sigma_m)),
            velocity: Some(velocity),
            velocity_sigma: 0.3,
            class: ObjectClass::Car,
        }
    }

    #[test]
    fn the_gate_is_the_99_percent_quantile_and_the_floor_its_radius_at_zero_confidence() {
        // σ = 1 m per axis: the gate's radius is √9.21 = 3.035 m (plus a negligible floor).
        let g = |d: f64| gate([d, 0.0], diag(1.0), 0.0);
        assert!(g(3.03).is_some() && g(3.04).is_none());
        // Zero covariance: exactly the floor.
        let f = |d: f64| gate([0.0, d], diag(0.0), 1.0);
        assert!(f(0.999).is_some() && f(1.001).is_none());
        // The score is the Mahalanobis distance².
        assert!((gate([2.0, 0.0], diag(4.0), 0.0).unwrap() - 1.0).abs() < 1e-12);
        // A singular or non-finite covariance gates nothing.
        assert_eq!(gate([0.0, 0.0], diag(0.0), 0.0), None);
        assert_eq!(gate([0.0, 0.0], diag(f64::NAN), 1.0), None);
    }

    #[test]
    fn an_ellipse_stretches_the_gate_along_its_major_axis() {
        // 95 % semi-axes 4.9 m (σ 2 m) east–west (orientation 90°), 0.49 m (σ 0.2 m)
        // north–south.
        let c = cov_of_ellipse(2.0 * ELLIPSE_95_SIGMAS, 0.2 * ELLIPSE_95_SIGMAS, 90.0);
        assert!((c[0][0] - 4.0).abs() < 1e-9 && (c[1][1] - 0.04).abs() < 1e-9);
        assert!(gate([5.0, 0.0], c, 0.0).is_some());
        assert!(gate([0.0, 1.0], c, 0.0).is_none());
        // Rotated to 45°: the covariance is symmetric with equal diagonal.
        let r = cov_of_ellipse(2.0 * ELLIPSE_95_SIGMAS, 0.2 * ELLIPSE_95_SIGMAS, 45.0);
        assert!((r[0][0] - r[1][1]).abs() < 1e-9 && (r[0][1] - 1.98).abs() < 1e-9);
        assert!(gate([3.0, 3.0], r, 0.0).is_some() && gate([1.0, -1.0], r, 0.0).is_none());
    }

    #[test]
    fn propagation_moves_the_position_and_grows_the_variance() {
        let r = car(0, [0.0, 0.0], [10.0, -2.0], 0.5).at(500_000);
        assert_eq!(r.position, [5.0, -1.0]);
        let c = r.position_cov.unwrap();
        assert!((c[0][0] - (0.25 + 0.15f64.powi(2))).abs() < 1e-12);
    }

    #[test]
    fn one_car_seen_twice_is_one_road_user_and_its_neighbours_are_not() {
        let g = Gates::default();
        let cam = car(1_000_000, [10.0, 0.0], [-10.0, 0.0], 1.5);
        // The RSU's measurement 150 ms earlier, 0.5 m off: propagated it agrees.
        let cpm = car(850_000, [12.0, 0.4], [-9.8, 0.1], 0.4);
        assert!(same_road_user(&cam, &cpm, &g).is_some());
        assert!(same_road_user(&cpm, &cam, &g).is_some(), "symmetric");
        // 7 m apart at the same time is outside the gate of σ 1.5 m and 0.4 m (radius 4.8 m).
        let far = car(1_000_000, [17.0, 0.0], [-10.0, 0.0], 0.4);
        assert!(same_road_user(&cam, &far, &g).is_none());
        // Perpendicular, at the same place: another road user.
        let crossing = car(1_000_000, [10.0, 0.0], [0.0, 10.0], 0.4);
        assert!(same_road_user(&cam, &crossing, &g).is_none());
        // Oncoming.
        let oncoming = car(1_000_000, [10.0, 0.0], [10.0, 0.0], 0.4);
        assert!(same_road_user(&cam, &oncoming, &g).is_none());
        // A pedestrian is no car.
        let walker = Report {
            class: ObjectClass::Pedestrian,
            ..cpm
        };
        assert!(same_road_user(&cam, &walker, &g).is_none());
        // No confidence: never associated.
        let blind = Report {
            position_cov: None,
            ..cpm
        };
        assert!(same_road_user(&cam, &blind, &g).is_none());
    }

    #[test]
    fn classes_of_one_group_are_compatible() {
        use ObjectClass::*;
        assert!(classes_compatible(Car, Truck) && classes_compatible(Unknown, Pedestrian));
        assert!(classes_compatible(Bicycle, Motorcycle));
        assert!(!classes_compatible(Car, Bicycle) && !classes_compatible(Pedestrian, Car));
    }

    #[test]
    fn the_smaller_variance_at_the_newer_time_wins() {
        // The CAM (σ 1.5 m) now, the CPM (σ 0.4 m) 150 ms old: 0.16 + 0.045² < 2.25.
        let cam = car(1_000_000, [10.0, 0.0], [-10.0, 0.0], 1.5);
        let cpm = car(850_000, [11.5, 0.0], [-10.0, 0.0], 0.4);
        assert_eq!(winner(&cam, &cpm), Winner::Second);
        // A CPM 5 s old with a poor velocity pays σ_v × age: 0.4² + (2 × 5)² > 1.5².
        let old = Report {
            t_us: -4_000_000,
            velocity_sigma: 2.0,
            ..cpm
        };
        assert_eq!(winner(&cam, &old), Winner::First);
        // A tie goes to the first.
        assert_eq!(winner(&cam, &cam), Winner::First);
        let blind = Report {
            position_cov: None,
            ..cam
        };
        assert_eq!(winner(&blind, &cpm), Winner::Second);
        assert_eq!(winner(&cpm, &blind), Winner::First);
    }

    #[test]
    fn the_ego_is_recognised_and_the_crossing_cyclist_is_not() {
        let g = Gates::default();
        // The ego drives north at 20 km/h; the RSU sees it 0.5 m off with σ 0.6 m.
        let ego = Ego {
            position: [0.0, -10.0],
            velocity: Some([0.0, 5.56]),
        };
        let seen = Report {
            velocity: Some([0.1, 5.3]),
            ..car(0, [0.3, -10.4], [0.0; 2], 0.6)
        };
        assert!(ego_score(&seen, &ego, &g).is_some());
        // The cyclist at 5 km/h riding west, its centre 1.8 m from the ego's, both stated
        // exactly where they are: the velocities differ by 5.7 m/s at 90°.
        let cyclist = Report {
            class: ObjectClass::Bicycle,
            velocity: Some([-1.39, 0.0]),
            ..car(0, [1.8, -10.0], [0.0; 2], 0.6)
        };
        assert!(ego_score(&cyclist, &ego, &g).is_none());
        // The ego stands (after its brake): the cyclist's 1.39 m/s is outside 1.04 m/s.
        let still = Ego {
            velocity: Some([0.0, 0.0]),
            ..ego
        };
        assert!(ego_score(&cyclist, &still, &g).is_none());
        let parked = Report {
            velocity: Some([0.0, 0.0]),
            ..seen
        };
        assert!(ego_score(&parked, &still, &g).is_some());
        // Far off (σ 0.6 m: radius ≈ 2 m): not the ego, even at its velocity.
        let away = Report {
            position: [0.0, -13.0],
            ..seen
        };
        assert!(ego_score(&away, &ego, &g).is_none());
        // Without velocities, position alone.
        let vague = Report {
            velocity: None,
            ..cyclist
        };
        assert!(ego_score(&vague, &ego, &g).is_some());
    }

    #[test]
    fn velocities_agree_in_magnitude_and_direction() {
        let g = Gates::default();
        let v = |a, b| velocities_agree(Some(a), 0.3, Some(b), 0.3, 0.0, &g);
        assert!(v([10.0, 0.0], [9.5, 0.5]));
        assert!(!v([10.0, 0.0], [7.0, 0.0]), "3 m/s apart");
        // Poor velocities (σ 1 m/s): the magnitudes agree, the directions decide.
        let poor = |a, b| velocities_agree(Some(a), 1.0, Some(b), 1.0, 0.0, &g);
        assert!(!poor([3.0, 0.0], [0.0, 3.0]), "90° apart, both moving");
        assert!(poor([3.0, 0.0], [2.6, 1.5]), "30° apart");
        assert!(v([0.5, 0.0], [0.0, 0.5]), "slow: no direction");
        // 0.2 s apart under 6 m/s²: 1.2 m/s more.
        assert!(velocities_agree(
            Some([10.0, 0.0]),
            0.3,
            Some([8.5, 0.0]),
            0.3,
            0.2,
            &g
        ));
        assert!(velocities_agree(None, 0.0, Some([1.0, 0.0]), 0.3, 0.0, &g));
    }
}
