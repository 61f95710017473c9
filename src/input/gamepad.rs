//! The only gilrs-dependent input code: gilrs built with its default filters off (its radial
//! deadzone would make a pedal at rest read "half pressed"), axes identified by evdev code.

use super::EventSource;
use super::axes::{AxisCode, RawEvent};
use gilrs::{EventType, Gilrs, GilrsBuilder};

pub struct GilrsSource {
    gilrs: Gilrs,
    /// The device we drive with: the first that reported a wheel axis or was connected first.
    active: Option<gilrs::GamepadId>,
}

impl GilrsSource {
    pub fn new() -> anyhow::Result<Self> {
        let gilrs = GilrsBuilder::new()
            .with_default_filters(false)
            .set_update_state(false)
            .build()
            .map_err(|e| anyhow::anyhow!("could not open the game controller subsystem: {e}"))?;
        let active = gilrs.gamepads().next().map(|(id, _)| id);
        Ok(GilrsSource { gilrs, active })
    }

    /// Name of the active device, if one is connected.
    pub fn device_name(&self) -> Option<String> {
        let id = self.active?;
        self.gilrs
            .connected_gamepad(id)
            .map(|g| g.name().to_string())
    }

    /// Whether a device is already connected at start-up (gilrs reports those without events).
    pub fn initially_connected(&self) -> bool {
        self.active.is_some()
    }
}

impl EventSource for GilrsSource {
    fn poll(&mut self, now: f64, out: &mut Vec<(f64, RawEvent)>) {
        while let Some(ev) = self.gilrs.next_event() {
            if self.active.is_none() {
                self.active = Some(ev.id);
            }
            if Some(ev.id) != self.active {
                continue;
            }
            let raw = match ev.event {
                EventType::AxisChanged(_, value, code) => RawEvent::Axis {
                    code: AxisCode::from_packed(code.into_u32()),
                    value,
                },
                // gilrs may map an analogue axis to a trigger "button" with a 0..1 value.
                EventType::ButtonChanged(_, value, code)
                    if code.into_u32() >> 16 == super::axes::EV_ABS =>
                {
                    RawEvent::Axis {
                        code: AxisCode::from_packed(code.into_u32()),
                        value: value * 2.0 - 1.0,
                    }
                }
                EventType::Connected => RawEvent::Connected,
                EventType::Disconnected => RawEvent::Disconnected,
                _ => continue,
            };
            out.push((now, raw));
        }
    }
}
