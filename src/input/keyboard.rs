//! Keyboard driving (arrows and WASD) with smooth ramps instead of CARLO's bang-bang: holding a
//! key moves the command towards full at a fixed rate, releasing it returns to neutral faster.

use super::DriverInput;

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Keys {
    pub left: bool,
    pub right: bool,
    pub up: bool,
    pub down: bool,
}

/// Ramp rates in command units per second.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ramps {
    pub steer_in: f64,
    pub steer_out: f64,
    pub pedal_in: f64,
    pub pedal_out: f64,
}

impl Default for Ramps {
    fn default() -> Self {
        Ramps {
            steer_in: 1.6,
            steer_out: 3.0,
            pedal_in: 2.0,
            pedal_out: 4.0,
        }
    }
}

#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct KeyboardInput {
    pub keys: Keys,
    pub ramps: Ramps,
    state: DriverInput,
}

/// Moves `x` towards `target` by at most `rate * dt`.
fn approach(x: f64, target: f64, rate: f64, dt: f64) -> f64 {
    let step = rate * dt;
    if (target - x).abs() <= step {
        target
    } else {
        x + step * (target - x).signum()
    }
}

impl KeyboardInput {
    pub fn new() -> Self {
        Self::default()
    }

    /// Advances the ramps by `dt` seconds and returns the current command.
    pub fn update(&mut self, dt: f64) -> DriverInput {
        let dt = if dt.is_finite() {
            dt.clamp(0.0, 0.25)
        } else {
            0.0
        };
        let k = self.keys;
        let r = self.ramps;
        let steer_target = (k.left as i8 - k.right as i8) as f64;
        let s = self.state.steer;
        // Returning towards (or through) centre uses the faster rate.
        let rate = if steer_target == 0.0 || steer_target * s < 0.0 {
            r.steer_out
        } else {
            r.steer_in
        };
        self.state.steer = approach(s, steer_target, rate, dt);
        let pedal = |x: f64, held: bool| {
            if held {
                approach(x, 1.0, r.pedal_in, dt)
            } else {
                approach(x, 0.0, r.pedal_out, dt)
            }
        };
        self.state.throttle = pedal(self.state.throttle, k.up);
        self.state.brake = pedal(self.state.brake, k.down);
        self.state
    }

    pub fn current(&self) -> DriverInput {
        self.state
    }

    pub fn reset(&mut self) {
        self.state = DriverInput::NEUTRAL;
    }
}
