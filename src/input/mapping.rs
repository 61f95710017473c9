//! From the driver's input to the world's control: steering authority scaled down with speed and
//! pedals to an acceleration.
//!
//! The scenes drive CARLO's point-mass car, whose `steer` is a curvature (1/m) clamped to
//! `max_steer` (0.1, a 10 m radius). At 25 m/s that curvature is a lateral acceleration of
//! 62 m/s^2, so a full-lock command at speed would spin the car. A full command therefore asks
//! for at most [`SteeringFeel::max_lateral_accel`] of lateral acceleration: the curvature limit is
//! min(max_steer, a_lat / v^2). At 25 m/s that is 0.0096 1/m with the default 6 m/s^2; below
//! about 7.7 m/s the car's own limit applies (tight turns at the intersection and roundabout).

use super::DriverInput;
use crate::world::{Control, Model, VehicleParams};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SteeringFeel {
    /// Lateral acceleration (m/s^2) of a full steering command at speed.
    pub max_lateral_accel: f64,
    /// Below this speed (m/s) the authority no longer grows (avoids dividing by ~0).
    pub min_speed: f64,
}

impl Default for SteeringFeel {
    fn default() -> Self {
        SteeringFeel {
            max_lateral_accel: 6.0,
            min_speed: 1.0,
        }
    }
}

impl SteeringFeel {
    /// A full steering command at `speed`: a curvature (1/m) for the point mass, a front-wheel
    /// angle (rad) for the bicycle, so that a wheel feels alike in both: the same lateral
    /// acceleration at most, and the car's own limit at low speed.
    pub fn authority(&self, car: &VehicleParams, speed: f64) -> f64 {
        let v = speed.abs().max(self.min_speed);
        let curvature = self.max_lateral_accel / (v * v);
        match car.model {
            Model::PointMass => car.max_steer.min(curvature),
            // The front-wheel angle that drives this curvature (as world::track steers).
            Model::Bicycle => car.max_steer.min((curvature * car.length).atan()),
        }
    }
}

/// The control for one tick. Throttle scales max_accel, brake max_brake; pressing both brakes
/// (the brake wins over the throttle by its larger limit).
pub fn to_control(
    input: DriverInput,
    car: &VehicleParams,
    speed: f64,
    feel: &SteeringFeel,
) -> Control {
    let d = input.sanitized();
    let steer = d.steer * feel.authority(car, speed);
    let accel = d.throttle * car.max_accel - d.brake * car.max_brake;
    Control::new(steer, accel).sanitized().clamped(car)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::{CarState, Model, World};

    /// A full turn of the wheel asks for the same lateral acceleration from either car model:
    /// a curvature for the point mass, the front-wheel angle that drives it for the bicycle.
    #[test]
    fn a_full_turn_feels_alike_on_the_point_mass_and_the_bicycle() {
        let feel = SteeringFeel::default();
        let point = World::from_kind(crate::world::SceneKind::Highway, 0.05)
            .scene
            .human_car;
        let bicycle = VehicleParams {
            model: Model::Bicycle,
            max_steer: 0.5,
            ..point
        };
        let full = DriverInput {
            steer: 1.0,
            throttle: 0.0,
            brake: 0.0,
        };
        let speed = 25.0;
        let yaw = |p: &VehicleParams| {
            let c = to_control(full, p, speed, &feel);
            let s = CarState::new(glam::DVec2::ZERO, 0.0, speed);
            let mut s2 = s;
            for _ in 0..20 {
                s2 = crate::world::vehicle::integrate(p, &s2, c, 0.05);
            }
            (s2.heading - s.heading) / 1.0
        };
        let (a, b) = (yaw(&point), yaw(&bicycle));
        assert!(a > 0.0 && b > 0.0, "{a} {b}");
        assert!(
            (a - b).abs() < 0.15 * a,
            "point mass {a:.4} rad/s, bicycle {b:.4} rad/s"
        );
    }
}
