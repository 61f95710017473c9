//! CARLO's two car models, integrated with the trapezoid rule for any dt.

use glam::DVec2;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Which of CARLO's car models integrates a car.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Model {
    /// Kinematic bicycle, l_r = l_f = half the car length; `steer` is the front wheel angle (rad).
    Bicycle,
    /// CARLO's point mass used in the paper's driving study; yaw rate = speed * `steer`.
    PointMass,
}

/// The fixed properties of one car.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct VehicleParams {
    pub model: Model,
    /// Length along the heading and width across it (CARLO's Car: 4 m x 2 m).
    pub length: f64,
    pub width: f64,
    /// CARLO's friction: a constant deceleration (bicycle) or a drag per unit speed (point mass).
    pub friction: f64,
    /// Speed limits; `min_speed` is 0 (no reverse) unless a scene allows reversing.
    pub min_speed: f64,
    pub max_speed: f64,
    /// Limits that inputs are clamped to.
    pub max_steer: f64,
    pub max_accel: f64,
    pub max_brake: f64,
}

impl Default for VehicleParams {
    fn default() -> Self {
        VehicleParams {
            model: Model::Bicycle,
            length: 4.0,
            width: 2.0,
            friction: 0.06,
            min_speed: 0.0,
            max_speed: 35.0,
            max_steer: 0.5,
            max_accel: 4.0,
            max_brake: 8.0,
        }
    }
}

/// The dynamic state of a car. `yaw_rate` and `accel` are the point-mass model's last derivatives
/// (the trapezoid rule needs them); the bicycle model keeps them for the record.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CarState {
    pub pos: DVec2,
    /// Heading, counter-clockwise from +x (rad).
    pub heading: f64,
    pub speed: f64,
    pub yaw_rate: f64,
    pub accel: f64,
}

impl CarState {
    pub fn new(pos: DVec2, heading: f64, speed: f64) -> Self {
        CarState {
            pos,
            heading,
            speed,
            yaw_rate: 0.0,
            accel: 0.0,
        }
    }

    pub fn velocity(&self) -> DVec2 {
        DVec2::from_angle(self.heading) * self.speed
    }

    pub fn is_finite(&self) -> bool {
        self.pos.is_finite()
            && self.heading.is_finite()
            && self.speed.is_finite()
            && self.yaw_rate.is_finite()
            && self.accel.is_finite()
    }
}

/// One car's inputs for one tick: steering and longitudinal acceleration (m/s^2, negative brakes).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Control {
    pub steer: f64,
    pub accel: f64,
}

#[derive(Debug, Error, PartialEq)]
pub enum InputError {
    #[error("{which} input is not a finite number ({value}); the step was refused")]
    NotFinite { which: &'static str, value: f64 },
}

impl Control {
    pub const ZERO: Control = Control {
        steer: 0.0,
        accel: 0.0,
    };

    pub fn new(steer: f64, accel: f64) -> Self {
        Control { steer, accel }
    }

    /// Refuses NaN or infinite inputs, so that they never reach the state.
    pub fn validate(self) -> Result<Control, InputError> {
        if !self.steer.is_finite() {
            return Err(InputError::NotFinite {
                which: "steering",
                value: self.steer,
            });
        }
        if !self.accel.is_finite() {
            return Err(InputError::NotFinite {
                which: "acceleration",
                value: self.accel,
            });
        }
        Ok(self)
    }

    /// For device input: a non-finite value becomes neutral (0) instead of an error.
    pub fn sanitized(self) -> Control {
        let fix = |x: f64| if x.is_finite() { x } else { 0.0 };
        Control {
            steer: fix(self.steer),
            accel: fix(self.accel),
        }
    }

    /// Clamps to the car's steering and pedal limits.
    pub fn clamped(self, p: &VehicleParams) -> Control {
        Control {
            steer: self.steer.clamp(-p.max_steer, p.max_steer),
            accel: self.accel.clamp(-p.max_brake, p.max_accel),
        }
    }
}

/// Advances one car by `dt` with an already validated and clamped control.
pub fn integrate(p: &VehicleParams, s: &CarState, u: Control, dt: f64) -> CarState {
    match p.model {
        Model::Bicycle => bicycle(p, s, u, dt),
        Model::PointMass => point_mass(p, s, u, dt),
    }
}

/// CARLO's kinematic bicycle: slip angle beta = atan(l_r / (l_f + l_r) tan(delta)) with
/// l_r = l_f, constant friction deceleration, trapezoid rule on speed for heading and position.
fn bicycle(p: &VehicleParams, s: &CarState, u: Control, dt: f64) -> CarState {
    let l_r = p.length / 2.0;
    let beta = (0.5 * u.steer.tan()).atan();
    let a = u.accel - p.friction;
    let v1 = (s.speed + a * dt).clamp(p.min_speed, p.max_speed);
    let v_mean = (s.speed + v1) / 2.0;
    let heading = s.heading + v_mean / l_r * beta.sin() * dt;
    let mean_heading = (s.heading + heading) / 2.0;
    let pos = s.pos + DVec2::from_angle(mean_heading + beta) * v_mean * dt;
    let yaw_rate = (heading - s.heading) / dt;
    CarState {
        pos,
        heading,
        speed: v1,
        yaw_rate,
        accel: (v1 - s.speed) / dt,
    }
}

/// CARLO's point mass: yaw rate v * delta, acceleration u - friction * v, each integrated with
/// the trapezoid rule from the previous tick's derivative; position from the mean velocity.
fn point_mass(p: &VehicleParams, s: &CarState, u: Control, dt: f64) -> CarState {
    let yaw_rate = s.speed * u.steer;
    let accel = u.accel - p.friction * s.speed;
    let heading = s.heading + (s.yaw_rate + yaw_rate) * dt / 2.0;
    let speed = (s.speed + (s.accel + accel) * dt / 2.0).clamp(p.min_speed, p.max_speed);
    let v0 = s.velocity();
    let v1 = DVec2::from_angle(heading) * speed;
    let pos = s.pos + (v0 + v1) * (dt / 2.0);
    CarState {
        pos,
        heading,
        speed,
        yaw_rate,
        accel,
    }
}
