//! The command line: one module per subcommand, each with its clap arguments and its `run`.
//!
//! `main.rs` only parses and dispatches; every subcommand's work is in the library.

pub mod analyze;
pub mod calibrate;
pub mod headless;
pub mod replay;
pub mod run;
pub mod simulate;
pub mod solve;

use std::fmt;

/// A subcommand whose issue has not landed yet. The binary exits with status 2 on it rather than
/// pretending to work.
#[derive(Debug)]
pub struct NotImplemented(pub &'static str);

impl fmt::Display for NotImplemented {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "`influence-sim {}` is not implemented yet", self.0)
    }
}

impl std::error::Error for NotImplemented {}

/// Exit status for an error: 2 for "not implemented yet", 1 otherwise.
pub fn exit_code(err: &anyhow::Error) -> i32 {
    if err.downcast_ref::<NotImplemented>().is_some() {
        2
    } else {
        1
    }
}
