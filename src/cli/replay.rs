//! `influence-sim replay`: re-simulate logged trials and verify them bit for bit.

use crate::replay::{self, Report};
use clap::Args;
use std::path::PathBuf;

#[derive(Args, Debug, Clone)]
pub struct ReplayArgs {
    /// A session folder (data/<study>/<participant>/<session-start>).
    pub session_dir: PathBuf,
    /// Play this trial back in the window (not implemented yet: it needs the GUI).
    #[arg(long)]
    pub watch: Option<usize>,
}

/// Verifies the session; prints the JSON [`Report`] on stdout (also when a trial mismatches) and
/// fails, so the exit status is non-zero, unless every value matched.
pub fn run(args: &ReplayArgs) -> anyhow::Result<()> {
    if args.watch.is_some() {
        eprintln!(
            "replay --watch (window playback) arrives with the GUI; until then run \
             `influence-sim replay {}` without --watch to verify the log",
            args.session_dir.display()
        );
        return Err(super::NotImplemented("replay --watch").into());
    }
    let report = replay::replay_session(&args.session_dir)?;
    println!("{}", serde_json::to_string(&report)?);
    verdict(&report)
}

fn verdict(report: &Report) -> anyhow::Result<()> {
    match &report.first_mismatch {
        None => Ok(()),
        Some(m) => Err(anyhow::anyhow!(
            "replay of {} does not match the log: {m}\n  The physics, the measures or the logger \
             changed since this session was recorded, or its files were edited. If the change \
             was deliberate and this is a golden log, regenerate the golden logs (docs/replay.md).",
            report.session_dir.display()
        )),
    }
}
