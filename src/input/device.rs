//! The unplug state machine: a device that disappears mid-trial pauses the trial until it comes
//! back; every change is recorded (for the session's events.log).

/// A connection change, at session time `t` seconds.
#[derive(Clone, Debug, PartialEq)]
pub struct DeviceEvent {
    pub t: f64,
    pub connected: bool,
    pub name: String,
}

#[derive(Clone, Debug, Default)]
pub struct DeviceMonitor {
    connected: bool,
    /// Was connected at least once: a device never seen is "missing", not "unplugged".
    seen: bool,
    events: Vec<DeviceEvent>,
}

impl DeviceMonitor {
    pub fn new() -> Self {
        Self::default()
    }

    /// Records a connection change; repeated reports of the same state are not events.
    pub fn set_connected(&mut self, t: f64, connected: bool, name: &str) -> bool {
        if connected == self.connected {
            return false;
        }
        self.connected = connected;
        self.seen |= connected;
        self.events.push(DeviceEvent {
            t,
            connected,
            name: name.to_string(),
        });
        true
    }

    pub fn is_connected(&self) -> bool {
        self.connected
    }

    /// The device was there and is gone: the trial must pause.
    pub fn is_unplugged(&self) -> bool {
        self.seen && !self.connected
    }

    pub fn events(&self) -> &[DeviceEvent] {
        &self.events
    }

    /// Takes the recorded events (the app drains them into the event log).
    pub fn drain_events(&mut self) -> Vec<DeviceEvent> {
        std::mem::take(&mut self.events)
    }
}
