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
    Control {
        steer: steer_along(p, car, route, s, target.offset),
        accel: speed_control(p, car.speed, target.speed),
    }
    .clamped(p)
}

/// Steering that drives `car`, whose projection on `route` is at arc length `s`, along the route
/// at lateral `offset` (left positive): pure pursuit of the point one look-ahead further on,
/// with the route's curvature fed forward where it bends.
///
/// Pure pursuit alone starts a bend half a look-ahead early and cuts it (on the roundabout's
/// entry it put the robot on the marker ring). So where the look-ahead reaches a curved piece,
/// the route's own curvature is added and what pure pursuit would command to a car exactly on
/// the route is taken away: a car on the line follows it exactly, and pure pursuit is left to
/// correct errors. On straight routes the law is plain pure pursuit, unchanged to the bit.
pub fn steer_along(p: &VehicleParams, car: &CarState, route: &Route, s: f64, offset: f64) -> f64 {
    let ahead = lookahead(car.speed);
    let (point, tangent) = route.at(s + ahead);
    let goal = point + tangent.perp() * offset;
    let mut curvature = pursuit_curvature(car.pos, car.heading, goal);
    if route.bends_within(s, s + ahead) {
        let (here, along) = route.at(s);
        let ideal = pursuit_curvature(here + along.perp() * offset, along.to_angle(), goal);
        curvature += route.curvature(s, offset) - ideal;
    }
    steer_for(p, curvature)
}

/// Pure pursuit: the curvature of the arc from `pos` with `heading` that reaches `goal`.
fn pursuit_curvature(pos: DVec2, heading: f64, goal: DVec2) -> f64 {
    let to = goal - pos;
    let dist = to.length().max(1e-6);
    let alpha = DVec2::from_angle(heading).angle_to(to);
    2.0 * alpha.sin() / dist
}

/// The model's steering input for a path `curvature` (1/m, left positive).
fn steer_for(p: &VehicleParams, curvature: f64) -> f64 {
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
