//! A wheel-and-pedals device as the app sees it: raw events in, a filtered, calibrated
//! [`DriverInput`] out, with the pedal gate and the unplug state machine.

use super::DriverInput;
use super::axes::{AxisCode, RawEvent};
use super::calibration::Profile;
use super::device::{DeviceEvent, DeviceMonitor};
use super::filter::AxisFilter;
use super::gate::PedalGate;

/// Why the wheel cannot drive right now.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum WheelBlock {
    /// No device has ever been connected.
    Missing,
    /// The device was connected and has been unplugged.
    Unplugged,
    /// Connected, but these pedals have not reported yet.
    PedalsSilent(Vec<AxisCode>),
}

impl WheelBlock {
    /// The message shown to the participant.
    pub fn message(&self) -> String {
        match self {
            WheelBlock::Missing => "No wheel found. Plug in the wheel and pedals.".to_string(),
            WheelBlock::Unplugged => {
                "The wheel was disconnected. Plug it back in to continue.".to_string()
            }
            WheelBlock::PedalsSilent(p) => {
                let names: Vec<&str> = p.iter().map(|c| pedal_name(*c)).collect();
                format!(
                    "Press each pedal once and release it: {} not detected yet.",
                    names.join(", ")
                )
            }
        }
    }
}

pub fn pedal_name(c: AxisCode) -> &'static str {
    match c {
        AxisCode::Throttle => "throttle",
        AxisCode::Brake => "brake",
        AxisCode::Clutch => "clutch",
        AxisCode::Wheel => "wheel",
        AxisCode::Other(_) => "other axis",
    }
}

#[derive(Clone, Debug)]
pub struct WheelInput {
    pub profile: Profile,
    pub name: String,
    wheel: AxisFilter,
    throttle: AxisFilter,
    brake: AxisFilter,
    clutch: AxisFilter,
    gate: PedalGate,
    monitor: DeviceMonitor,
}

impl WheelInput {
    pub fn new(profile: Profile) -> Self {
        let required: &[AxisCode] = if profile.require_clutch {
            &super::gate::PEDALS
        } else {
            &super::gate::PEDALS[..2]
        };
        WheelInput {
            profile,
            name: "wheel".to_string(),
            wheel: AxisFilter::default(),
            throttle: AxisFilter::default(),
            brake: AxisFilter::default(),
            clutch: AxisFilter::default(),
            gate: PedalGate::new(required),
            monitor: DeviceMonitor::new(),
        }
    }

    /// Applies one event at session time `t`.
    pub fn handle(&mut self, t: f64, ev: RawEvent) {
        match ev {
            RawEvent::Connected => {
                if self.monitor.set_connected(t, true, &self.name) {
                    // A replugged device's pedals are silent again until touched.
                    self.forget_axes();
                }
            }
            RawEvent::Disconnected => {
                self.monitor.set_connected(t, false, &self.name);
                self.forget_axes();
            }
            RawEvent::Axis { code, value } => {
                let filter = match code {
                    AxisCode::Wheel => &mut self.wheel,
                    AxisCode::Throttle => &mut self.throttle,
                    AxisCode::Brake => &mut self.brake,
                    AxisCode::Clutch => &mut self.clutch,
                    AxisCode::Other(_) => return,
                };
                filter.feed(value);
                if filter.value().is_some() {
                    self.gate.report(code);
                }
            }
        }
    }

    fn forget_axes(&mut self) {
        for f in [
            &mut self.wheel,
            &mut self.throttle,
            &mut self.brake,
            &mut self.clutch,
        ] {
            f.reset();
        }
        self.gate.reset();
    }

    /// None when the wheel can drive; otherwise why not.
    pub fn block(&self) -> Option<WheelBlock> {
        if self.monitor.is_unplugged() {
            Some(WheelBlock::Unplugged)
        } else if !self.monitor.is_connected() {
            Some(WheelBlock::Missing)
        } else if !self.gate.is_open() {
            Some(WheelBlock::PedalsSilent(self.gate.missing()))
        } else {
            None
        }
    }

    pub fn is_connected(&self) -> bool {
        self.monitor.is_connected()
    }

    /// Was connected and is gone.
    pub fn is_unplugged(&self) -> bool {
        self.monitor.is_unplugged()
    }

    /// The current command; neutral for any axis that has not reported (a silent pedal is
    /// released, a silent wheel is centred).
    pub fn input(&self) -> DriverInput {
        if !self.monitor.is_connected() {
            return DriverInput::NEUTRAL;
        }
        let p = &self.profile;
        let steer = self.wheel.value().map_or(0.0, |v| p.steer(v));
        let throttle = self
            .throttle
            .value()
            .map_or(0.0, |v| p.pedal(&p.throttle, v));
        let brake = self.brake.value().map_or(0.0, |v| p.pedal(&p.brake, v));
        DriverInput {
            steer,
            throttle,
            brake,
        }
        .sanitized()
    }

    /// Raw (filtered) value of an axis, for the calibration wizard's live display.
    pub fn raw(&self, code: AxisCode) -> Option<f32> {
        match code {
            AxisCode::Wheel => self.wheel.value(),
            AxisCode::Throttle => self.throttle.value(),
            AxisCode::Brake => self.brake.value(),
            AxisCode::Clutch => self.clutch.value(),
            AxisCode::Other(_) => None,
        }
    }

    /// Non-finite values dropped so far, over all axes.
    pub fn rejected(&self) -> u64 {
        [&self.wheel, &self.throttle, &self.brake, &self.clutch]
            .iter()
            .map(|f| f.rejected())
            .sum()
    }

    pub fn drain_events(&mut self) -> Vec<DeviceEvent> {
        self.monitor.drain_events()
    }

    pub fn device_events(&self) -> &[DeviceEvent] {
        self.monitor.events()
    }
}
