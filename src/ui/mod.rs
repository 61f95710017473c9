//! egui: HUD, launcher, operator panel, surveys, calibration wizard.
//!
//! Screens take plain data (no world or device types) so that the study manager's screens can be
//! added beside them.

pub mod calibration;
pub mod fonts;
pub mod hud;
pub mod operator;
pub mod questions;
pub mod study;
pub mod watch;

pub use hud::{HudInfo, draw_hud};
