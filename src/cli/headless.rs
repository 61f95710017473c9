//! `influence-sim headless`: a whole protocol with a simulated participant.

use crate::study::headless::{self, HeadlessOptions};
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
    /// Simulated human: the built-in `lane_keeper`, a spec file with kind = "lane_keeper", or
    /// simulation 1's role-switching driver (e.g. humans/role_switching.toml).
    #[arg(long)]
    pub human: String,
    /// Where session data is written; an unfinished session of the participant here is resumed.
    #[arg(long, default_value = "data")]
    pub out: PathBuf,
    /// Override the protocol's seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Use this planner for every block.
    #[arg(long)]
    pub planner: Option<String>,
}

/// Runs the session and prints a JSON summary on stdout.
pub fn run(args: &HeadlessArgs) -> anyhow::Result<()> {
    let report = headless::run(&HeadlessOptions {
        protocol: args.protocol.clone(),
        participant: args.participant.clone(),
        human: args.human.clone(),
        out: args.out.clone(),
        seed: args.seed,
        planner: args.planner.clone(),
    })?;
    println!("{}", serde_json::to_string(&report)?);
    Ok(())
}
