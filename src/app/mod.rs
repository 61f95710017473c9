//! The windowed program: the event loop wiring world, planner thread, input, render and ui.
