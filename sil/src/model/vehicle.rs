//! Vehicles: rectangles moved by the kinematic bicycle model.

use crate::model::config::VehicleShape;
use crate::model::geometry::{direction, Isometry2, Point2, Rect, UnitComplex, Vector2};

/// A vehicle's state; its reference point is the rectangle's centre.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Vehicle {
    /// Shape.
    pub shape: VehicleShape,
    /// Centre of the rectangle (local frame).
    pub center: Point2<f64>,
    /// Heading.
    pub heading: UnitComplex<f64>,
    /// Speed (m/s, ≥ 0).
    pub speed: f64,
    /// Road-wheel steering angle (rad); 0 on the straight paths of the paper.
    pub steering: f64,
}

impl Vehicle {
    /// A vehicle driving straight.
    pub fn new(
        shape: VehicleShape,
        center: Point2<f64>,
        heading: UnitComplex<f64>,
        speed: f64,
    ) -> Vehicle {
        Vehicle {
            shape,
            center,
            heading,
            speed,
            steering: 0.0,
        }
    }

    /// Its pose: the body frame (x forward, y left, origin at the centre) in the local frame.
    pub fn pose(&self) -> Isometry2<f64> {
        Isometry2::from_parts(self.center.coords.into(), self.heading)
    }

    /// Its footprint.
    pub fn rect(&self) -> Rect {
        Rect {
            center: self.center,
            heading: self.heading,
            half_length: 0.5 * self.shape.length_m,
            half_width: 0.5 * self.shape.width_m,
        }
    }

    /// The point on the centre line `d` metres behind the front bumper.
    pub fn behind_front(&self, d: f64) -> Point2<f64> {
        self.center + direction(&self.heading) * (0.5 * self.shape.length_m - d)
    }

    /// Front-centre point.
    pub fn front_center(&self) -> Point2<f64> {
        self.behind_front(0.0)
    }

    /// Velocity over ground.
    pub fn velocity(&self) -> Vector2<f64> {
        direction(&self.heading) * self.speed
    }

    /// Moves `ds` metres along the path: kinematic bicycle about the centre (slip angle
    /// `β = atan(tan δ / 2)`), exact for straight driving, midpoint rule when steering.
    pub fn drive(&mut self, ds: f64) {
        if self.steering == 0.0 {
            self.center += direction(&self.heading) * ds;
            return;
        }
        let tan_d = self.steering.tan();
        let beta = (0.5 * tan_d).atan();
        let dpsi = ds * beta.cos() * tan_d / self.shape.wheelbase_m;
        let mid = UnitComplex::new(0.5 * dpsi + beta) * self.heading;
        self.center += direction(&mid) * ds;
        self.heading = UnitComplex::new(dpsi) * self.heading;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::geometry::heading;

    const CAR: VehicleShape = VehicleShape {
        length_m: 4.6,
        width_m: 1.8,
        wheelbase_m: 2.7,
        antenna_behind_front_m: 3.75,
    };

    #[test]
    fn straight_driving_is_exact() {
        let mut v = Vehicle::new(CAR, Point2::new(0.0, -10.0), heading(0.0, 1.0), 10.0);
        for _ in 0..100 {
            v.drive(0.1);
        }
        assert!((v.center.y - 0.0).abs() < 1e-12 && v.center.x == 0.0);
        assert_eq!(v.front_center(), Point2::new(0.0, v.center.y + 2.3));
        assert!((v.behind_front(3.75).y - (v.center.y - 1.45)).abs() < 1e-12);
    }

    #[test]
    fn steering_drives_a_circle_of_the_bicycle_radius() {
        // Centre-point radius of the kinematic bicycle: L / (cos β · tan δ).
        let mut v = Vehicle::new(CAR, Point2::origin(), heading(1.0, 0.0), 5.0);
        v.steering = 0.2;
        let tan_d = 0.2_f64.tan();
        let radius = 2.7 / ((0.5 * tan_d).atan().cos() * tan_d);
        let circumference = 2.0 * std::f64::consts::PI * radius;
        for _ in 0..10_000 {
            v.drive(circumference / 10_000.0);
        }
        assert!(
            v.center.coords.norm() < 1e-3,
            "back at the start: {:?}",
            v.center
        );
        assert!((v.heading.re - 1.0).abs() < 1e-9);
    }

    #[test]
    fn body_frame_of_a_northbound_ego() {
        // North is forward, west is left.
        let v = Vehicle::new(CAR, Point2::new(0.0, -20.0), heading(0.0, 1.0), 10.0);
        let body = v.pose();
        assert_eq!(
            body.inverse_transform_point(&Point2::new(0.0, -15.0)),
            Point2::new(5.0, 0.0)
        );
        assert_eq!(
            body.inverse_transform_vector(&Vector2::new(-3.0, 0.0)),
            Vector2::new(0.0, 3.0)
        );
    }
}
