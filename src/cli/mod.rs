//! The command line: one module per subcommand, each with its clap arguments and its `run`.
//!
//! `main.rs` only parses and dispatches; every subcommand's work is in the library.

pub mod analyze;
pub mod calibrate;
pub mod headless;
pub mod repair;
pub mod replay;
pub mod run;
pub mod simulate;
pub mod solve;
pub mod sweep;
