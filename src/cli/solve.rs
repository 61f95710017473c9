//! `influence-sim solve`: POMCPOW on the benchmark problems.
//!
//! Runs N episodes (in parallel over episodes; each episode has its own random streams, so the
//! numbers are the same with any thread count), shows a progress bar on stderr and prints one
//! JSON object on stdout.

use anyhow::{Context as _, bail};
use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};

use crate::sim::solve::{self as experiment, Experiment};
pub use crate::sim::solve::{ClockKind, Leaf, Problem, Summary};
use crate::solver::belief::BeliefConfig;
use crate::solver::episode::EpisodeSetup;
use crate::solver::lightdark::LIGHTDARK_MAX_STEPS;
use crate::solver::{FinalCriterion, Params};

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Criterion {
    MaxQ,
    MaxVisits,
}

#[derive(Args, Debug, Clone)]
pub struct SolveArgs {
    #[arg(value_enum)]
    pub problem: Problem,
    /// Tree queries per step (deterministic). Default 1000 unless --budget-ms is given.
    #[arg(long, conflicts_with = "budget_ms")]
    pub queries: Option<usize>,
    /// Wall-clock budget per step in milliseconds (not reproducible: depends on the machine).
    #[arg(long)]
    pub budget_ms: Option<f64>,
    #[arg(long, default_value_t = 100)]
    pub episodes: usize,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Steps per episode (both problems: 100).
    #[arg(long)]
    pub steps: Option<usize>,
    /// Maximum search depth [tiger: 20; lightdark: 20, the paper's].
    #[arg(long)]
    pub depth: Option<usize>,
    /// Depth from the discount: ceil(ln eps / ln gamma).
    #[arg(long, default_value_t = 0.01)]
    pub eps: f64,
    /// UCB exploration constant [tiger: 100; lightdark: 90, the paper's].
    #[arg(long)]
    pub ucb: Option<f64>,
    #[arg(long, default_value_t = 10.0)]
    pub k_action: f64,
    #[arg(long, default_value_t = 0.5)]
    pub alpha_action: f64,
    /// Observation widening k [tiger: 10; lightdark: 5, the paper's].
    #[arg(long)]
    pub k_obs: Option<f64>,
    /// Observation widening alpha [tiger: 0.5; lightdark: 1/15, the paper's].
    #[arg(long)]
    pub alpha_obs: Option<f64>,
    /// Widen on actions (both problems default to expanding every action at once).
    #[arg(long, conflicts_with = "no_action_widening")]
    pub action_widening: bool,
    /// Expand every action at a node's first visit (the default for both problems).
    #[arg(long)]
    pub no_action_widening: bool,
    /// Final action choice.
    #[arg(long, value_enum, default_value_t = Criterion::MaxQ)]
    pub criterion: Criterion,
    /// Do not merge equal observations into one tree node.
    #[arg(long)]
    pub no_check_repeat_obs: bool,
    /// Do not merge equal actions proposed by action widening.
    #[arg(long)]
    pub no_check_repeat_act: bool,
    /// Leaf estimate [tiger: zero (random rollouts mislead it); lightdark: value].
    #[arg(long, value_enum)]
    pub leaf: Option<Leaf>,
    /// Particles in the belief of every episode.
    #[arg(long, default_value_t = 10_000)]
    pub particles: usize,
    /// Resample when the effective sample size falls below this fraction of the particles.
    #[arg(long, default_value_t = 0.5)]
    pub resample_ess: f64,
    /// Override the problem's discount (0.95 for both).
    #[arg(long)]
    pub discount: Option<f64>,
    /// What --budget-ms and sims_per_sec are measured in: the searching thread's CPU time
    /// (honest "per core" figures on a shared machine) or wall-clock time.
    #[arg(long, value_enum, default_value_t = ClockKind::Cpu)]
    pub clock: ClockKind,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
}

pub fn run(args: &SolveArgs) -> anyhow::Result<()> {
    let summary = solve(args, true)?;
    println!("{}", serde_json::to_string_pretty(&summary)?);
    Ok(())
}

/// Runs the episodes and summarises them (`progress` shows the bar on stderr).
pub fn solve(args: &SolveArgs, progress: bool) -> anyhow::Result<Summary> {
    if args.particles == 0 {
        bail!("--particles must be at least 1");
    }
    if let Some(b) = args.budget_ms
        && !(b > 0.0 && b.is_finite())
    {
        bail!("--budget-ms must be a positive number of milliseconds, got {b}");
    }
    if let Some(g) = args.discount
        && !(g > 0.0 && g < 1.0)
    {
        bail!("--discount must be in (0, 1), got {g}");
    }
    let params = params_for(args);
    params.validate().context("invalid solver parameters")?;
    let e = Experiment {
        problem: args.problem,
        setup: EpisodeSetup {
            max_steps: args.steps.unwrap_or(LIGHTDARK_MAX_STEPS),
            particles: args.particles,
            belief: BeliefConfig {
                resample_below_ess: args.resample_ess,
                reinvigorate_fraction: 0.0,
            },
        },
        leaf: args.leaf,
        discount: args.discount,
        episodes: args.episodes,
        seed: args.seed,
        clock: args.clock,
        threads: args
            .threads
            .unwrap_or_else(rayon::current_num_threads)
            .max(1),
        queries_budget: args
            .queries
            .or(args.budget_ms.is_none().then_some(params.tree_queries)),
        budget_ms: args.budget_ms,
        params,
    };
    let bar = progress_bar(args.episodes, progress);
    let summary = experiment::run(&e, &|| bar.inc(1));
    bar.finish_and_clear();
    summary
}

fn params_for(args: &SolveArgs) -> Params {
    let lightdark = args.problem == Problem::Lightdark;
    let mut p = Params {
        tree_queries: args.queries.unwrap_or(if args.budget_ms.is_some() {
            usize::MAX
        } else {
            1000
        }),
        max_time: args.budget_ms.map(|ms| ms / 1000.0),
        max_depth: Some(args.depth.unwrap_or(20)),
        eps: args.eps,
        ucb: args.ucb.unwrap_or(if lightdark { 90.0 } else { 100.0 }),
        k_action: args.k_action,
        alpha_action: args.alpha_action,
        k_obs: args.k_obs.unwrap_or(if lightdark { 5.0 } else { 10.0 }),
        alpha_obs: args
            .alpha_obs
            .unwrap_or(if lightdark { 1.0 / 15.0 } else { 0.5 }),
        action_widening: args.action_widening,
        check_repeat_obs: !args.no_check_repeat_obs,
        check_repeat_act: !args.no_check_repeat_act,
        final_criterion: match args.criterion {
            Criterion::MaxQ => FinalCriterion::MaxQ,
            Criterion::MaxVisits => FinalCriterion::MaxVisits,
        },
        ..Params::default()
    };
    if lightdark && !args.no_check_repeat_obs {
        // Continuous observations never repeat: comparing them is wasted work (as in the paper's setup).
        p.check_repeat_obs = false;
    }
    p
}

fn progress_bar(n: usize, show: bool) -> ProgressBar {
    if !show {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(n as u64);
    if let Ok(style) =
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} episodes, eta {eta}")
    {
        bar.set_style(style.progress_chars("=> "));
    }
    bar
}
