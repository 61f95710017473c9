//! `influence-sim analyze`: the paper's statistics and figures from logged data.

use clap::Args;
use std::path::PathBuf;

#[derive(Args, Debug, Clone)]
pub struct AnalyzeArgs {
    /// A session folder, a study folder, or a `simulate` output folder.
    pub data_dir: PathBuf,
    /// Where stats.json, stats.csv, report.md and the plots go (default: DATA_DIR/analysis).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

pub fn run(_args: &AnalyzeArgs) -> anyhow::Result<()> {
    Err(super::NotImplemented("analyze").into())
}
