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
use crate::world::{Control, VehicleParams};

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
    /// Curvature (1/m) of a full steering command at `speed`.
    pub fn authority(&self, car: &VehicleParams, speed: f64) -> f64 {
        let v = speed.abs().max(self.min_speed);
        car.max_steer.min(self.max_lateral_accel / (v * v))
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
