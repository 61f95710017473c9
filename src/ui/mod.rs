//! egui: HUD, launcher, operator panel, surveys, calibration wizard.
