//! Device events by evdev code (docs/references.md, "Logitech G29 on Linux"), independent of
//! gilrs. Written for Linux: gilrs on Windows and macOS packs other codes, which read as
//! [`AxisCode::Other`] (docs/gui.md, "Wheel and pedals").

/// evdev event type of absolute axes.
pub const EV_ABS: u32 = 3;
pub const ABS_X: u16 = 0x00;
pub const ABS_Y: u16 = 0x01;
pub const ABS_Z: u16 = 0x02;
pub const ABS_RZ: u16 = 0x05;

/// The G29's axes as Linux reports them: wheel ABS_X, clutch ABS_Y, throttle ABS_Z, brake ABS_RZ.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum AxisCode {
    Wheel,
    Throttle,
    Brake,
    Clutch,
    /// Any other axis, by its packed code (type << 16 | code), ignored by the wheel input.
    Other(u32),
}

impl AxisCode {
    /// From gilrs' packed code `(ev_type << 16) | ev_code` (gilrs `Code::into_u32` on Linux).
    pub fn from_packed(code: u32) -> AxisCode {
        if code >> 16 != EV_ABS {
            return AxisCode::Other(code);
        }
        match (code & 0xffff) as u16 {
            ABS_X => AxisCode::Wheel,
            ABS_Y => AxisCode::Clutch,
            ABS_Z => AxisCode::Throttle,
            ABS_RZ => AxisCode::Brake,
            _ => AxisCode::Other(code),
        }
    }

    pub fn packed(self) -> u32 {
        let abs = |c: u16| (EV_ABS << 16) | c as u32;
        match self {
            AxisCode::Wheel => abs(ABS_X),
            AxisCode::Clutch => abs(ABS_Y),
            AxisCode::Throttle => abs(ABS_Z),
            AxisCode::Brake => abs(ABS_RZ),
            AxisCode::Other(c) => c,
        }
    }
}

/// One event from a wheel-and-pedals device. Axis values are in gilrs' normalised units,
/// -1..1 over the axis' full evdev range (so a pedal at rest, evdev 255, reads +1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RawEvent {
    Axis { code: AxisCode, value: f32 },
    Connected,
    Disconnected,
}
