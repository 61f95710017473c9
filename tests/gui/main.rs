//! The tests that open a window or a GPU device (skipped without a display unless
//! INFLUENCE_SIM_REQUIRE_DISPLAY=1), in one binary. The keyboard walk-through is kept in its own
//! binary (tests/gui_session.rs): it types into a window it finds by name, so it must not run
//! beside these windows.

#[cfg(feature = "gui")]
#[path = "../window_common/mod.rs"]
mod window_common;

mod gui_input;
mod gui_window;
mod practice_robot;
mod render_offscreen;
mod replay_watch;
