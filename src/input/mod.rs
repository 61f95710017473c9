//! Wheel and pedals (gilrs), keyboard, calibration profiles.
