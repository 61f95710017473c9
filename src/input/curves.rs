//! Steering and pedal response curves: linear by default, CARLA's as an option
//! (docs/references.md, "Other simulators").

use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ResponseCurve {
    #[default]
    Linear,
    /// CARLA's manual_control_steeringwheel: steering tan(1.1 x), pedals
    /// 1.6 + (2.05 log10(-0.7 x + 1.4) - 1.2) / 0.92 with x = +1 released.
    Carla,
}

impl ResponseCurve {
    /// Steering: calibrated wheel position in [-1, 1] to a command in [-1, 1]; odd in x.
    pub fn steer(self, x: f64) -> f64 {
        let x = x.clamp(-1.0, 1.0);
        match self {
            ResponseCurve::Linear => x,
            ResponseCurve::Carla => (1.1 * x).tan().clamp(-1.0, 1.0),
        }
    }

    /// Pedal: calibrated travel in [0, 1] (0 = released) to a command in [0, 1].
    pub fn pedal(self, p: f64) -> f64 {
        let p = p.clamp(0.0, 1.0);
        match self {
            ResponseCurve::Linear => p,
            ResponseCurve::Carla => {
                // CARLA's axis convention: +1 released, -1 fully pressed.
                let x = 1.0 - 2.0 * p;
                (1.6 + (2.05 * (-0.7 * x + 1.4).log10() - 1.2) / 0.92).clamp(0.0, 1.0)
            }
        }
    }
}
