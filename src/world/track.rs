//! Following a route: pure-pursuit steering and proportional speed control.
//!
//! The low-level law every car uses to turn "drive this lane at this speed" into controls: the
//! planners' safe default, scripted practice cars, the paper's human model and the simulated
//! humans. It lives here, below all of them, so that none of them imports another for it.

use super::{CarState, Control, Model, Route, VehicleParams};
use glam::DVec2;

/// Where to drive: a route, a lateral offset from it (left positive) and a speed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Target {
    pub offset: f64,
    pub speed: f64,
}

/// Look-ahead distance of pure pursuit: longer when faster, so that lane changes are smooth.
pub fn lookahead(speed: f64) -> f64 {
    (6.0 + 0.6 * speed).clamp(6.0, 30.0)
}

/// Control that drives `car` along `route` at `target`.
pub fn track(p: &VehicleParams, car: &CarState, route: &Route, target: Target) -> Control {
    let (s, _) = route.project(car.pos);
    let (point, tangent) = route.at(s + lookahead(car.speed));
    let goal = point + tangent.perp() * target.offset;
    Control {
        steer: steer_towards(p, car, goal),
        accel: speed_control(p, car.speed, target.speed),
    }
    .clamped(p)
}

/// Pure pursuit: the curvature of the arc through the car's position that reaches `goal`.
pub fn steer_towards(p: &VehicleParams, car: &CarState, goal: DVec2) -> f64 {
    let to = goal - car.pos;
    let dist = to.length().max(1e-6);
    let alpha = DVec2::from_angle(car.heading).angle_to(to);
    let curvature = 2.0 * alpha.sin() / dist;
    match p.model {
        Model::PointMass => curvature,
        // Bicycle: front wheel angle for the curvature through the rear axle approximation.
        Model::Bicycle => (curvature * p.length).atan(),
    }
}

/// Proportional speed control towards `target` (m/s), within the car's pedal limits.
pub fn speed_control(p: &VehicleParams, speed: f64, target: f64) -> f64 {
    // Compensate the model's friction so that the car holds its speed at the target.
    (1.5 * (target - speed) + hold_speed_accel(p, speed)).clamp(-p.max_brake, p.max_accel)
}

/// The acceleration that cancels the car model's friction at `speed`.
pub fn hold_speed_accel(p: &VehicleParams, speed: f64) -> f64 {
    match p.model {
        Model::PointMass => p.friction * speed,
        Model::Bicycle => p.friction,
    }
}
