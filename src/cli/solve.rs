//! `influence-sim solve`: POMCPOW on the benchmark problems.

use clap::{Args, ValueEnum};

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Problem {
    Tiger,
    Lightdark,
}

#[derive(Args, Debug, Clone)]
pub struct SolveArgs {
    #[arg(value_enum)]
    pub problem: Problem,
    /// Tree queries per step (deterministic).
    #[arg(long, conflicts_with = "budget_ms")]
    pub queries: Option<usize>,
    /// Wall-clock budget per step in milliseconds.
    #[arg(long)]
    pub budget_ms: Option<f64>,
    #[arg(long, default_value_t = 100)]
    pub episodes: usize,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

pub fn run(_args: &SolveArgs) -> anyhow::Result<()> {
    Err(super::NotImplemented("solve").into())
}
