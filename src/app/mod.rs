//! The windowed program: the event loop wiring world, planner thread, input, render and ui.
//!
//! [`window`] owns winit and wgpu; it hosts one [`activity::Activity`] (practice driving, the
//! calibration wizard, the study manager's screens). [`drive`] is free practice's state machine
//! (fixed-step physics through the core's trial runner, pauses, score), free of winit and wgpu
//! and tested directly.

pub mod activity;
pub mod clock;
pub mod drive;
pub mod exit_note;
pub mod frame_phases;
pub mod frame_times;
pub mod interpolate;
pub mod key_gate;
pub mod lights;
pub mod operator_window;
mod paint;
pub mod pause;
pub mod study;
pub mod watch;
pub mod window;

pub use activity::{Activity, Calibrate, Practice};
pub use drive::Drive;
pub use study::StudyApp;
pub use watch::Watch;
pub use window::{Options, Summary};
