//! `influence-sim repair`: rebuild what a damaged session folder lost (its manifest), when it
//! can be rebuilt exactly, and report the rest.

use crate::study::repair::{self, RepairOptions};
use clap::Args;
use std::path::PathBuf;

#[derive(Args, Debug, Clone)]
pub struct RepairArgs {
    /// A session folder (data/<study>/<participant>/<session-start>).
    pub session_dir: PathBuf,
    /// The protocol the session was run with (needed to rebuild a lost manifest.json).
    #[arg(long)]
    pub protocol: Option<PathBuf>,
    /// The --seed the session was started with, if any.
    #[arg(long)]
    pub seed: Option<u64>,
    /// The --planner the session was started with, if any.
    #[arg(long)]
    pub planner: Option<String>,
    /// Accept the session's files as they are now: start its hash chain (chain.csv) again from
    /// them. Logged in events.log as `rechained`, with every change the old chain found.
    #[arg(long)]
    pub rechain: bool,
}

/// Prints the JSON report; fails (exit 1) when damage is left that blocks a resume or replay.
pub fn run(args: &RepairArgs) -> anyhow::Result<()> {
    let report = repair::repair(&RepairOptions {
        session_dir: args.session_dir.clone(),
        protocol: args.protocol.clone(),
        seed: args.seed,
        planner: args.planner.clone(),
        rechain: args.rechain,
    })?;
    println!("{}", serde_json::to_string(&report)?);
    if !report.problems.is_empty() {
        anyhow::bail!(
            "{} still has damage that repair cannot rebuild:\n{}",
            args.session_dir.display(),
            report.problems.join("\n")
        );
    }
    Ok(())
}
