//! Filtering of raw axis values: nothing non-finite or out of range gets through, and
//! sub-resolution jitter does not make the value flicker.

/// Holds an axis' last accepted value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisFilter {
    value: Option<f32>,
    /// Changes smaller than this are jitter (gilrs units; the G29 pedals' resolution is 2/256).
    jitter: f32,
    rejected: u64,
}

impl Default for AxisFilter {
    fn default() -> Self {
        AxisFilter::new(0.5 / 256.0)
    }
}

impl AxisFilter {
    pub fn new(jitter: f32) -> Self {
        AxisFilter {
            value: None,
            jitter,
            rejected: 0,
        }
    }

    /// Feeds one raw value; returns whether it was accepted. Non-finite values are dropped (the
    /// last good value is kept), values outside -1..1 are clamped.
    pub fn feed(&mut self, raw: f32) -> bool {
        if !raw.is_finite() {
            self.rejected += 1;
            return false;
        }
        let v = raw.clamp(-1.0, 1.0);
        match self.value {
            Some(old) if (v - old).abs() < self.jitter && v.abs() < 1.0 => false,
            _ => {
                self.value = Some(v);
                true
            }
        }
    }

    /// The last accepted value; None until the axis has reported anything.
    pub fn value(&self) -> Option<f32> {
        self.value
    }

    /// How many non-finite values were dropped.
    pub fn rejected(&self) -> u64 {
        self.rejected
    }

    /// Forget the value (after the device was unplugged, its axes must report again).
    pub fn reset(&mut self) {
        self.value = None;
    }
}
