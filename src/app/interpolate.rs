//! Interpolation between two physics states for drawing (never fed back into the physics).

use crate::world::CarState;
use std::f64::consts::{PI, TAU};

/// The car a fraction `t` (0..1) of the way from `a` to `b`; the heading takes the short way round.
pub fn lerp_car(a: &CarState, b: &CarState, t: f64) -> CarState {
    let t = t.clamp(0.0, 1.0);
    let dh = (b.heading - a.heading + PI).rem_euclid(TAU) - PI;
    CarState {
        pos: a.pos.lerp(b.pos, t),
        heading: a.heading + dh * t,
        speed: a.speed + (b.speed - a.speed) * t,
        yaw_rate: b.yaw_rate,
        accel: b.accel,
    }
}
