//! Wheel and pedals (gilrs), keyboard, calibration profiles.
//!
//! Everything except [`gamepad`] is plain Rust without gilrs, so the maths (calibration, response
//! curves, pedal gating, the unplug state machine, filtering) is tested with the scripted
//! [`virtual_device::VirtualDevice`] instead of hardware.
//!
//! The pipeline for one tick: raw events (gilrs or virtual) -> [`wheel::WheelInput`] (filter,
//! calibrate, curve, gate, unplug monitor) -> [`DriverInput`] -> [`mapping::to_control`] (speed-scaled
//! steering authority, pedals to m/s^2) -> [`crate::world::Control`].

pub mod axes;
pub mod calibration;
pub mod curves;
pub mod device;
pub mod filter;
pub mod gamepad;
pub mod gate;
pub mod hub;
pub mod keyboard;
pub mod mapping;
pub mod virtual_device;
pub mod wheel;
pub mod wizard;

pub use axes::{AxisCode, RawEvent};
pub use calibration::Profile;
pub use curves::ResponseCurve;
pub use mapping::{SteeringFeel, to_control};

/// What the driver asks for, device-independent: steering in [-1, 1] (positive = left, like the
/// world's curvature), throttle and brake in [0, 1] (0 = released).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DriverInput {
    pub steer: f64,
    pub throttle: f64,
    pub brake: f64,
}

impl DriverInput {
    pub const NEUTRAL: DriverInput = DriverInput {
        steer: 0.0,
        throttle: 0.0,
        brake: 0.0,
    };

    /// Clamps into range and replaces non-finite values by neutral ones, so that nothing a device
    /// sends can reach the physics as NaN.
    pub fn sanitized(self) -> DriverInput {
        let fix = |x: f64, lo: f64, hi: f64| if x.is_finite() { x.clamp(lo, hi) } else { 0.0 };
        DriverInput {
            steer: fix(self.steer, -1.0, 1.0),
            throttle: fix(self.throttle, 0.0, 1.0),
            brake: fix(self.brake, 0.0, 1.0),
        }
    }
}

/// Something that produces wheel events: gilrs ([`gamepad::GilrsSource`]) or a script
/// ([`virtual_device::VirtualDevice`]). Events come with their session time.
pub trait EventSource {
    /// Appends every event that happened up to session time `now`.
    fn poll(&mut self, now: f64, out: &mut Vec<(f64, RawEvent)>);
}
