//! Fixed-step physics under a variable display rate: real time accumulates, physics consumes it
//! in steps of dt, and the remainder gives the interpolation factor between the last two states.

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FixedStep {
    pub dt: f64,
    acc: f64,
    /// At most this many steps per frame: after a stall, catch up a little, then drop time
    /// rather than spiral.
    pub max_steps: u32,
}

impl FixedStep {
    pub fn new(dt: f64) -> Self {
        FixedStep {
            dt,
            acc: 0.0,
            max_steps: 5,
        }
    }

    /// Adds `elapsed` seconds of real time; returns how many physics steps to run now.
    pub fn advance(&mut self, elapsed: f64) -> u32 {
        if elapsed.is_finite() && elapsed > 0.0 {
            self.acc += elapsed;
        }
        let mut n = 0;
        while self.acc >= self.dt && n < self.max_steps {
            self.acc -= self.dt;
            n += 1;
        }
        if n == self.max_steps && self.acc >= self.dt {
            self.acc %= self.dt;
        }
        n
    }

    /// How far (0..1) real time is between the previous and the current physics state.
    pub fn alpha(&self) -> f64 {
        (self.acc / self.dt).clamp(0.0, 1.0)
    }

    /// Forget accumulated time (after a pause, so that nothing is caught up).
    pub fn reset(&mut self) {
        self.acc = 0.0;
    }
}
