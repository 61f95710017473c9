//! The input the app drives with: the keyboard, a wheel, or (auto) the wheel when one is
//! connected and the keyboard otherwise.

use super::axes::RawEvent;
use super::calibration::Profile;
use super::keyboard::KeyboardInput;
use super::wheel::{WheelBlock, WheelInput};
use super::{DriverInput, EventSource};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InputMode {
    Auto,
    Wheel,
    Keyboard,
}

pub struct InputHub {
    pub mode: InputMode,
    pub keyboard: KeyboardInput,
    pub wheel: WheelInput,
    sources: Vec<Box<dyn EventSource>>,
    pending: Vec<(f64, RawEvent)>,
    /// Every raw event of the last update, for screens that show live values (calibration).
    pub last_events: Vec<RawEvent>,
}

impl InputHub {
    pub fn new(mode: InputMode, profile: Profile) -> Self {
        InputHub {
            mode,
            keyboard: KeyboardInput::new(),
            wheel: WheelInput::new(profile),
            sources: Vec::new(),
            pending: Vec::new(),
            last_events: Vec::new(),
        }
    }

    pub fn add_source(&mut self, s: Box<dyn EventSource>) {
        self.sources.push(s);
    }

    /// Polls the devices and advances the keyboard ramps by `dt`.
    pub fn update(&mut self, now: f64, dt: f64) {
        self.pending.clear();
        for s in &mut self.sources {
            s.poll(now, &mut self.pending);
        }
        self.last_events.clear();
        for &(t, ev) in &self.pending {
            self.wheel.handle(t, ev);
            self.last_events.push(ev);
        }
        self.keyboard.update(dt);
    }

    /// Whether the wheel is the device in use.
    pub fn uses_wheel(&self) -> bool {
        match self.mode {
            InputMode::Wheel => true,
            InputMode::Keyboard => false,
            // Once a wheel has been seen, a disconnect pauses rather than silently switching.
            InputMode::Auto => self.wheel.is_connected() || self.wheel.is_unplugged(),
        }
    }

    /// Why driving is blocked (None: ready).
    pub fn block(&self) -> Option<WheelBlock> {
        if self.uses_wheel() {
            self.wheel.block()
        } else {
            None
        }
    }

    pub fn input(&self) -> DriverInput {
        if self.uses_wheel() {
            self.wheel.input()
        } else {
            self.keyboard.current()
        }
    }

    pub fn device_label(&self) -> &'static str {
        if self.uses_wheel() {
            "wheel"
        } else {
            "keyboard"
        }
    }
}
