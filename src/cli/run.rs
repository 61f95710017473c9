//! `influence-sim run` (and the bare `influence-sim`): the windowed program.

use crate::world::SceneKind;
use clap::{Args, ValueEnum};
use std::path::PathBuf;

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum InputChoice {
    Auto,
    Wheel,
    Keyboard,
}

#[derive(Args, Debug, Clone)]
pub struct RunArgs {
    /// Study protocol (TOML); the launcher's default is study_protocols/demo.toml.
    #[arg(long)]
    pub protocol: Option<PathBuf>,
    /// Participant ID (letters, digits, '-' and '_').
    #[arg(long)]
    pub participant: Option<String>,
    /// Free practice driving, without a protocol.
    #[arg(long)]
    pub practice: bool,
    /// Scene for practice mode.
    #[arg(long, value_enum, default_value = "highway")]
    pub scene: SceneKind,
    /// Add an autonomous car with this planner in practice mode.
    #[arg(long)]
    pub robot: Option<String>,
    /// Input device.
    #[arg(long, value_enum, default_value = "auto")]
    pub input: InputChoice,
    /// Where session data is written.
    #[arg(long, default_value = "data")]
    pub out: PathBuf,
    /// Write the window's frame as a PNG (with --exit-after).
    #[arg(long)]
    pub screenshot: Option<PathBuf>,
    /// Exit after this many seconds (for screenshots and tests).
    #[arg(long)]
    pub exit_after: Option<f64>,
}

pub fn run(_args: &RunArgs) -> anyhow::Result<()> {
    Err(super::NotImplemented("run").into())
}

/// The bare `influence-sim`: the launcher with the default protocol.
pub fn launcher() -> anyhow::Result<()> {
    Err(super::NotImplemented("(launcher)").into())
}
