//! Pedal gating: G29 pedals report nothing until first touched (docs/references.md, "Logitech
//! G29 on Linux"), so a trial may not start until every pedal has reported a value.

use super::axes::AxisCode;

pub const PEDALS: [AxisCode; 3] = [AxisCode::Throttle, AxisCode::Brake, AxisCode::Clutch];

#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PedalGate {
    required: Vec<AxisCode>,
    reported: Vec<AxisCode>,
}

impl PedalGate {
    pub fn new(required: &[AxisCode]) -> Self {
        PedalGate {
            required: required.to_vec(),
            reported: Vec::new(),
        }
    }

    pub fn report(&mut self, code: AxisCode) {
        if self.required.contains(&code) && !self.reported.contains(&code) {
            self.reported.push(code);
        }
    }

    pub fn is_open(&self) -> bool {
        self.required.iter().all(|c| self.reported.contains(c))
    }

    /// Pedals still to be touched, in the order they were required.
    pub fn missing(&self) -> Vec<AxisCode> {
        self.required
            .iter()
            .copied()
            .filter(|c| !self.reported.contains(c))
            .collect()
    }

    pub fn reset(&mut self) {
        self.reported.clear();
    }
}
