//! The windowed program: the event loop wiring world, planner thread, input, render and ui.
//!
//! [`window`] owns winit and wgpu; it hosts one [`activity::Activity`] (practice driving, the
//! calibration wizard, later the study manager's screens). [`drive`] is the trial state machine
//! (fixed-step physics, pauses, score) and [`robot`] the source of the autonomous car's controls,
//! where the planner thread plugs in. Both are free of winit and wgpu and tested directly.

pub mod activity;
pub mod clock;
pub mod drive;
pub mod interpolate;
pub mod key_gate;
pub mod lights;
pub mod pause;
pub mod robot;
pub mod study;
pub mod watch;
pub mod window;

pub use activity::{Activity, Calibrate, Practice};
pub use drive::Drive;
pub use robot::RobotSource;
pub use study::StudyApp;
pub use watch::Watch;
pub use window::{Options, Summary};
