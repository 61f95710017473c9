//! The calibration wizard as a state machine (the egui screen only draws it): centre and locks of
//! the wheel, then rest and fully pressed values of each pedal.

use super::axes::{AxisCode, RawEvent};
use super::calibration::{PedalCalibration, Profile, WheelCalibration};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Step {
    /// Turn the wheel to both locks, then back to centre, then confirm.
    Wheel,
    /// Press this pedal fully, release it, then confirm.
    Pedal(AxisCode),
    Done,
}

#[derive(Clone, Debug)]
pub struct CalibrationWizard {
    pub step: Step,
    profile: Profile,
    current: Option<f32>,
    min: f32,
    max: f32,
    pub error: Option<String>,
}

const STEPS: [Step; 4] = [
    Step::Wheel,
    Step::Pedal(AxisCode::Throttle),
    Step::Pedal(AxisCode::Brake),
    Step::Pedal(AxisCode::Clutch),
];

/// Smallest travel (gilrs units) accepted as a real lock-to-lock or pedal stroke.
const MIN_TRAVEL: f32 = 0.5;

impl CalibrationWizard {
    /// Starts from `base` (keeps its preferences: curves, steering range).
    pub fn new(base: Profile) -> Self {
        CalibrationWizard {
            step: Step::Wheel,
            profile: base,
            current: None,
            min: f32::INFINITY,
            max: f32::NEG_INFINITY,
            error: None,
        }
    }

    fn code(&self) -> Option<AxisCode> {
        match self.step {
            Step::Wheel => Some(AxisCode::Wheel),
            Step::Pedal(c) => Some(c),
            Step::Done => None,
        }
    }

    /// The instruction for the current step.
    pub fn instruction(&self) -> &'static str {
        match self.step {
            Step::Wheel => {
                "Turn the wheel fully left, then fully right, then back to the centre. \
                 Let go of it and press Enter."
            }
            Step::Pedal(AxisCode::Throttle) => {
                "Press the THROTTLE (right pedal) all the way down, release it, then press Enter."
            }
            Step::Pedal(AxisCode::Brake) => {
                "Press the BRAKE (middle pedal) all the way down, release it, then press Enter."
            }
            Step::Pedal(_) => {
                "Press the CLUTCH (left pedal) all the way down, release it, then press Enter."
            }
            Step::Done => "Calibration complete.",
        }
    }

    /// Live value, and the range seen so far, of the axis being calibrated.
    pub fn live(&self) -> (Option<f32>, f32, f32) {
        (self.current, self.min, self.max)
    }

    pub fn handle(&mut self, ev: RawEvent) {
        if let RawEvent::Axis { code, value } = ev
            && Some(code) == self.code()
            && value.is_finite()
        {
            let v = value.clamp(-1.0, 1.0);
            self.current = Some(v);
            self.min = self.min.min(v);
            self.max = self.max.max(v);
        }
    }

    /// Confirms the current step; on bad data stays on it with [`Self::error`] set.
    pub fn confirm(&mut self) {
        let Some(now) = self.current else {
            self.error = Some("Nothing received from this axis yet: move it.".into());
            return;
        };
        if self.max - self.min < MIN_TRAVEL {
            self.error = Some("That was a very short movement: go all the way, then back.".into());
            return;
        }
        match self.step {
            Step::Wheel => {
                self.profile.wheel = WheelCalibration {
                    centre: now,
                    left: self.min,
                    right: self.max,
                    lock_to_lock_deg: self.profile.wheel.lock_to_lock_deg,
                }
            }
            Step::Pedal(code) => {
                // Rest is where the pedal is now (released); pressed is the far end of travel.
                let pressed = if (self.min - now).abs() > (self.max - now).abs() {
                    self.min
                } else {
                    self.max
                };
                let old = self.pedal_mut(code);
                *old = PedalCalibration {
                    rest: now,
                    pressed,
                    deadzone: old.deadzone,
                };
            }
            Step::Done => return,
        }
        self.error = None;
        self.advance();
    }

    fn pedal_mut(&mut self, code: AxisCode) -> &mut PedalCalibration {
        match code {
            AxisCode::Brake => &mut self.profile.brake,
            AxisCode::Clutch => &mut self.profile.clutch,
            _ => &mut self.profile.throttle,
        }
    }

    fn advance(&mut self) {
        let i = STEPS
            .iter()
            .position(|s| *s == self.step)
            .unwrap_or(STEPS.len());
        self.step = STEPS.get(i + 1).copied().unwrap_or(Step::Done);
        self.current = None;
        self.min = f32::INFINITY;
        self.max = f32::NEG_INFINITY;
    }

    pub fn is_done(&self) -> bool {
        self.step == Step::Done
    }

    /// The profile calibrated so far.
    pub fn profile(&self) -> &Profile {
        &self.profile
    }
}
