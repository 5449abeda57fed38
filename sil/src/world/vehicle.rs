//! Vehicles: rectangles moved by the kinematic bicycle model.

use crate::config::VehicleShape;
use crate::world::geometry::{Rect, V2};

/// A vehicle's state; its reference point is the rectangle's centre.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Vehicle {
    /// Shape.
    pub shape: VehicleShape,
    /// Centre of the rectangle (local frame).
    pub center: V2,
    /// Unit heading.
    pub heading: V2,
    /// Speed (m/s, ≥ 0).
    pub speed: f64,
    /// Road-wheel steering angle (rad); 0 on the straight paths of the paper.
    pub steering: f64,
}

impl Vehicle {
    /// A vehicle driving straight.
    pub fn new(shape: VehicleShape, center: V2, heading: V2, speed: f64) -> Vehicle {
        Vehicle {
            shape,
            center,
            heading,
            speed,
            steering: 0.0,
        }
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
    pub fn behind_front(&self, d: f64) -> V2 {
        self.center + self.heading * (0.5 * self.shape.length_m - d)
    }

    /// Front-centre point.
    pub fn front_center(&self) -> V2 {
        self.behind_front(0.0)
    }

    /// Velocity over ground.
    pub fn velocity(&self) -> V2 {
        self.heading * self.speed
    }

    /// Moves `ds` metres along the path: kinematic bicycle about the centre (slip angle
    /// `β = atan(tan δ / 2)`), exact for straight driving, midpoint rule when steering.
    pub fn drive(&mut self, ds: f64) {
        if self.steering == 0.0 {
            self.center = self.center + self.heading * ds;
            return;
        }
        let tan_d = self.steering.tan();
        let beta = (0.5 * tan_d).atan();
        let dpsi = ds * beta.cos() * tan_d / self.shape.wheelbase_m;
        let mid = rotate(self.heading, 0.5 * dpsi + beta);
        self.center = self.center + mid * ds;
        self.heading = rotate(self.heading, dpsi);
    }
}

fn rotate(v: V2, angle: f64) -> V2 {
    let (s, c) = angle.sin_cos();
    V2::new(c * v.x - s * v.y, s * v.x + c * v.y)
}

#[cfg(test)]
mod tests {
    use super::*;

    const CAR: VehicleShape = VehicleShape {
        length_m: 4.6,
        width_m: 1.8,
        wheelbase_m: 2.7,
        antenna_behind_front_m: 3.75,
    };

    #[test]
    fn straight_driving_is_exact() {
        let mut v = Vehicle::new(CAR, V2::new(0.0, -10.0), V2::new(0.0, 1.0), 10.0);
        for _ in 0..100 {
            v.drive(0.1);
        }
        assert!((v.center.y - 0.0).abs() < 1e-12 && v.center.x == 0.0);
        assert_eq!(v.front_center(), V2::new(0.0, v.center.y + 2.3));
        assert!((v.behind_front(3.75).y - (v.center.y - 1.45)).abs() < 1e-12);
    }

    #[test]
    fn steering_drives_a_circle_of_the_bicycle_radius() {
        // Centre-point radius of the kinematic bicycle: L / (cos β · tan δ).
        let mut v = Vehicle::new(CAR, V2::new(0.0, 0.0), V2::new(1.0, 0.0), 5.0);
        v.steering = 0.2;
        let tan_d = 0.2_f64.tan();
        let radius = 2.7 / ((0.5 * tan_d).atan().cos() * tan_d);
        let circumference = 2.0 * std::f64::consts::PI * radius;
        for _ in 0..10_000 {
            v.drive(circumference / 10_000.0);
        }
        assert!(v.center.norm() < 1e-3, "back at the start: {:?}", v.center);
        assert!((v.heading.x - 1.0).abs() < 1e-9);
    }
}
