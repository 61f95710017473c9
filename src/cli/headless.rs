//! `influence-sim headless`: a whole protocol with a simulated participant.

use clap::Args;
use std::path::PathBuf;

#[derive(Args, Debug, Clone)]
pub struct HeadlessArgs {
    /// Study protocol (TOML).
    #[arg(long)]
    pub protocol: PathBuf,
    /// Participant ID.
    #[arg(long)]
    pub participant: String,
    /// Simulated human spec (TOML).
    #[arg(long)]
    pub human: PathBuf,
    /// Where session data is written.
    #[arg(long, default_value = "data")]
    pub out: PathBuf,
    /// Override the protocol's seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Use this planner for every block.
    #[arg(long)]
    pub planner: Option<String>,
}

pub fn run(_args: &HeadlessArgs) -> anyhow::Result<()> {
    Err(super::NotImplemented("headless").into())
}
