//! `influence-sim simulate`: the paper's simulations, headless.

use clap::{Args, ValueEnum};
use std::path::PathBuf;

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Simulation {
    /// Unified vs Stackelberg against the role-switching driver on the highway.
    Sim1,
    /// Unified vs Latent in Circle, Driving and Robot.
    Sim2,
    /// Merge the outputs of `--shard` runs.
    Merge,
}

#[derive(Args, Debug, Clone)]
pub struct SimulateArgs {
    #[arg(value_enum)]
    pub which: Simulation,
    /// Number of simulated humans (default: 10 for sim1, 50 for sim2).
    #[arg(long)]
    pub humans: Option<usize>,
    /// Interactions per human.
    #[arg(long, default_value_t = 100)]
    pub interactions: usize,
    /// Output folder.
    #[arg(long, default_value = "sim_out")]
    pub out: PathBuf,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Run only shard i of n (e.g. 3/10), for cluster job arrays.
    #[arg(long)]
    pub shard: Option<String>,
    /// Simulated human spec (TOML) instead of the default.
    #[arg(long)]
    pub human: Option<PathBuf>,
    /// For `merge`: the shard output folders.
    #[arg(long, num_args = 1..)]
    pub inputs: Vec<PathBuf>,
}

pub fn run(_args: &SimulateArgs) -> anyhow::Result<()> {
    Err(super::NotImplemented("simulate").into())
}
