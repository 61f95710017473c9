//! `influence-sim replay`: re-simulate logged trials and verify them bit for bit.

use clap::Args;
use std::path::PathBuf;

#[derive(Args, Debug, Clone)]
pub struct ReplayArgs {
    /// A session folder (data/<study>/<participant>/<session-start>).
    pub session_dir: PathBuf,
    /// Play this trial back in the window.
    #[arg(long)]
    pub watch: Option<usize>,
}

pub fn run(_args: &ReplayArgs) -> anyhow::Result<()> {
    Err(super::NotImplemented("replay").into())
}
