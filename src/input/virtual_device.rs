//! A virtual wheel that plays a scripted sequence of events, so that calibration, gating, the
//! unplug pause and filtering are tested without hardware.

use super::EventSource;
use super::axes::{AxisCode, RawEvent};

/// A scripted event at time `t` (seconds from the start of the script).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scripted {
    pub t: f64,
    pub event: RawEvent,
}

#[derive(Clone, Debug, Default)]
pub struct VirtualDevice {
    script: Vec<Scripted>,
    next: usize,
}

impl VirtualDevice {
    /// Events are played in time order (stable for equal times).
    pub fn new(mut script: Vec<Scripted>) -> Self {
        script.sort_by(|a, b| a.t.total_cmp(&b.t));
        VirtualDevice { script, next: 0 }
    }

    pub fn builder() -> ScriptBuilder {
        ScriptBuilder::default()
    }

    pub fn is_done(&self) -> bool {
        self.next >= self.script.len()
    }
}

impl EventSource for VirtualDevice {
    fn poll(&mut self, now: f64, out: &mut Vec<(f64, RawEvent)>) {
        while let Some(s) = self.script.get(self.next) {
            if s.t > now {
                break;
            }
            out.push((s.t, s.event));
            self.next += 1;
        }
    }
}

/// Builds scripts in evdev units (wheel 0..65535, pedals 0..255 with 255 released), converted to
/// gilrs' normalised values as gilrs does it.
#[derive(Clone, Debug, Default)]
pub struct ScriptBuilder {
    script: Vec<Scripted>,
}

/// gilrs' normalisation of an evdev value over [0, max] (odd ranges are centred, as in gilrs).
pub fn normalise(value: i32, max: i32) -> f32 {
    let (mut range, mut v) = (max as f32, value as f32);
    if max % 2 == 1 {
        range += 1.0;
        v += 1.0;
    }
    (v / range * 2.0 - 1.0).clamp(-1.0, 1.0)
}

impl ScriptBuilder {
    pub fn connect(mut self, t: f64) -> Self {
        self.script.push(Scripted {
            t,
            event: RawEvent::Connected,
        });
        self
    }

    pub fn disconnect(mut self, t: f64) -> Self {
        self.script.push(Scripted {
            t,
            event: RawEvent::Disconnected,
        });
        self
    }

    /// A raw normalised value, which may be NaN (to test the filters).
    pub fn axis(mut self, t: f64, code: AxisCode, value: f32) -> Self {
        self.script.push(Scripted {
            t,
            event: RawEvent::Axis { code, value },
        });
        self
    }

    /// Wheel position in evdev units, 0..65535.
    pub fn wheel(self, t: f64, evdev: i32) -> Self {
        self.axis(t, AxisCode::Wheel, normalise(evdev, 65535))
    }

    /// Pedal position in evdev units, 0..255 (255 = released).
    pub fn pedal(self, t: f64, code: AxisCode, evdev: i32) -> Self {
        self.axis(t, code, normalise(evdev, 255))
    }

    pub fn build(self) -> VirtualDevice {
        VirtualDevice::new(self.script)
    }
}
