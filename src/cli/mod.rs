//! The command line: one module per subcommand, each with its clap arguments and its `run`.
//!
//! `main.rs` only parses and dispatches; every subcommand's work is in the library.

pub mod analyze;
pub mod calibrate;
pub mod check;
pub mod headless;
pub mod repair;
pub mod replay;
pub mod run;
pub mod simulate;
pub mod solve;
pub mod sweep;

/// A flag that does not apply to what was asked for: the program exits with status 2, as for
/// clap's own usage errors, instead of running with the flag ignored.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct UsageError(pub String);
