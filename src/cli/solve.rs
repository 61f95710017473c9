//! `influence-sim solve`: POMCPOW on the benchmark problems.
//!
//! Runs N episodes (in parallel over episodes; each episode has its own random streams, so the
//! numbers are the same with any thread count), shows a progress bar on stderr and prints one
//! JSON object on stdout.

use anyhow::{Context as _, bail};
use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use serde::Serialize;

use crate::solver::belief::BeliefConfig;
use crate::solver::episode::{EpisodeResult, EpisodeSetup, episode_rngs, run_episode};
use crate::solver::lightdark::{LIGHTDARK_MAX_STEPS, SimpleLightDark};
use crate::solver::pomdp::SimRng;
use crate::solver::tiger::{TIGER_OPTIMAL_VALUE, Tiger};
use crate::solver::{
    ActionGenerator, Clock, FinalCriterion, LeafEstimate, Params, Pomcpow, RandomAction,
    RandomRollout, ThreadCpuClock, ValueFunction, WallClock, ZeroValue,
};

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Problem {
    Tiger,
    Lightdark,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Criterion {
    MaxQ,
    MaxVisits,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ClockKind {
    Cpu,
    Wall,
}

/// The clock chosen on the command line.
#[derive(Clone, Copy, Debug)]
enum CliClock {
    Cpu(ThreadCpuClock),
    Wall(WallClock),
}

impl Clock for CliClock {
    fn now(&self) -> f64 {
        match self {
            CliClock::Cpu(c) => c.now(),
            CliClock::Wall(c) => c.now(),
        }
    }
}

/// The leaf estimate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Leaf {
    /// Random rollout to the depth limit.
    Rollout,
    /// The fully observable MDP's value (value iteration; lightdark only).
    Value,
    /// Zero.
    Zero,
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

/// The printed summary.
#[derive(Debug, Serialize)]
pub struct Summary {
    pub problem: Problem,
    pub episodes: usize,
    pub mean_return: f64,
    pub stderr: f64,
    /// Mean tree queries per planning step.
    pub queries_per_step: f64,
    /// Tree queries per second of search time, per core.
    pub sims_per_sec: f64,
    pub seed: u64,
    pub queries_budget: Option<usize>,
    pub budget_ms: Option<f64>,
    pub mean_steps: f64,
    pub max_depth_reached: usize,
    pub mean_tree_nodes_per_step: f64,
    pub all_ruled_out_updates: usize,
    pub min_ess: f64,
    pub reference_value: Option<f64>,
    pub leaf: Leaf,
    pub clock: ClockKind,
    pub particles: usize,
    pub threads: usize,
    pub wall_time_s: f64,
    pub search_time_s: f64,
    pub params: Params,
}

pub fn run(args: &SolveArgs) -> anyhow::Result<()> {
    let summary = solve(args, true)?;
    println!("{}", serde_json::to_string_pretty(&summary)?);
    Ok(())
}

/// Runs the episodes and summarises them (`progress` shows the bar on stderr).
pub fn solve(args: &SolveArgs, progress: bool) -> anyhow::Result<Summary> {
    if args.episodes == 0 {
        bail!("--episodes must be at least 1");
    }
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
    let setup = EpisodeSetup {
        max_steps: args.steps.unwrap_or(LIGHTDARK_MAX_STEPS),
        particles: args.particles,
        belief: BeliefConfig {
            resample_below_ess: args.resample_ess,
            reinvigorate_fraction: 0.0,
        },
    };
    let threads = args
        .threads
        .unwrap_or_else(rayon::current_num_threads)
        .max(1);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("could not start the worker threads")?;
    let bar = progress_bar(args.episodes, progress);
    let start = std::time::Instant::now();
    let (results, leaf, reference) = pool.install(|| match args.problem {
        Problem::Tiger => solve_tiger(args, &params, &setup, &bar),
        Problem::Lightdark => solve_lightdark(args, &params, &setup, &bar),
    })?;
    bar.finish_and_clear();
    Ok(summarise(
        args,
        params,
        leaf,
        reference,
        threads,
        start.elapsed().as_secs_f64(),
        &results,
    ))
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

type Solved = (Vec<EpisodeResult>, Leaf, Option<f64>);

fn solve_tiger(
    args: &SolveArgs,
    params: &Params,
    setup: &EpisodeSetup,
    bar: &ProgressBar,
) -> anyhow::Result<Solved> {
    let mut tiger = Tiger::default();
    if let Some(g) = args.discount {
        tiger.discount = g;
    }
    let leaf = args.leaf.unwrap_or(Leaf::Zero);
    let prior = |rng: &mut SimRng| tiger.initial_state(rng);
    let results = match leaf {
        Leaf::Rollout => episodes(args, &tiger, params, setup, bar, prior, || RandomRollout)?,
        Leaf::Zero => episodes(args, &tiger, params, setup, bar, prior, || ZeroValue)?,
        Leaf::Value => bail!("--leaf value is only available for lightdark; use rollout or zero"),
    };
    let reference = (args.discount.is_none()).then_some(TIGER_OPTIMAL_VALUE);
    Ok((results, leaf, reference))
}

fn solve_lightdark(
    args: &SolveArgs,
    params: &Params,
    setup: &EpisodeSetup,
    bar: &ProgressBar,
) -> anyhow::Result<Solved> {
    let mut ld = SimpleLightDark::default();
    if let Some(g) = args.discount {
        ld.discount = g;
    }
    let leaf = args.leaf.unwrap_or(Leaf::Value);
    let prior = |rng: &mut SimRng| ld.initial_state(rng);
    let results = match leaf {
        Leaf::Rollout => episodes(args, &ld, params, setup, bar, prior, || RandomRollout)?,
        Leaf::Zero => episodes(args, &ld, params, setup, bar, prior, || ZeroValue)?,
        Leaf::Value => {
            let values = ld.mdp_values();
            let values = &values;
            episodes(args, &ld, params, setup, bar, prior, || {
                ValueFunction(move |_: &&SimpleLightDark, s: &i32, _| values.value(*s))
            })?
        }
    };
    Ok((results, leaf, None))
}

/// Every episode in parallel, collected in episode order.
fn episodes<'p, P, E>(
    args: &SolveArgs,
    pomdp: &'p P,
    params: &Params,
    setup: &EpisodeSetup,
    bar: &ProgressBar,
    prior: impl Fn(&mut SimRng) -> P::State + Sync,
    leaf: impl Fn() -> E + Sync,
) -> anyhow::Result<Vec<EpisodeResult>>
where
    P: crate::solver::pomdp::FiniteActions + Sync,
    E: LeafEstimate<&'p P>,
    RandomAction: ActionGenerator<&'p P>,
{
    (0..args.episodes as u64)
        .into_par_iter()
        .map(|episode| {
            let clock = match args.clock {
                ClockKind::Cpu => CliClock::Cpu(ThreadCpuClock::default()),
                ClockKind::Wall => CliClock::Wall(WallClock::default()),
            };
            let mut planner =
                Pomcpow::new(pomdp, params.clone(), leaf(), RandomAction)?.with_clock(clock);
            let mut rngs = episode_rngs(args.seed, episode);
            let mut prior = |rng: &mut SimRng| prior(rng);
            let result = run_episode(&mut planner, &mut prior, setup, &mut rngs)
                .with_context(|| format!("episode {episode}"))?;
            bar.inc(1);
            Ok(result)
        })
        .collect()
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

fn summarise(
    args: &SolveArgs,
    params: Params,
    leaf: Leaf,
    reference: Option<f64>,
    threads: usize,
    wall: f64,
    results: &[EpisodeResult],
) -> Summary {
    let n = results.len() as f64;
    let returns: Vec<f64> = results.iter().map(|r| r.discounted_return).collect();
    let (mean, stderr) = mean_stderr(&returns);
    let steps: usize = results.iter().map(|r| r.steps).sum();
    let queries: usize = results.iter().map(|r| r.queries).sum();
    let search_time: f64 = results.iter().map(|r| r.search_time).sum();
    let nodes: usize = results.iter().map(|r| r.tree_nodes).sum();
    let per_step = |x: f64| if steps > 0 { x / steps as f64 } else { 0.0 };
    Summary {
        problem: args.problem,
        episodes: results.len(),
        mean_return: mean,
        stderr,
        queries_per_step: per_step(queries as f64),
        sims_per_sec: if search_time > 0.0 {
            queries as f64 / search_time
        } else {
            0.0
        },
        seed: args.seed,
        queries_budget: args
            .queries
            .or(args.budget_ms.is_none().then_some(params.tree_queries)),
        budget_ms: args.budget_ms,
        mean_steps: steps as f64 / n,
        max_depth_reached: results
            .iter()
            .map(|r| r.max_depth_reached)
            .max()
            .unwrap_or(0),
        mean_tree_nodes_per_step: per_step(nodes as f64),
        all_ruled_out_updates: results.iter().map(|r| r.all_ruled_out).sum(),
        min_ess: results
            .iter()
            .map(|r| r.min_ess)
            .fold(f64::INFINITY, f64::min),
        reference_value: reference,
        leaf,
        clock: args.clock,
        particles: args.particles,
        threads,
        wall_time_s: wall,
        search_time_s: search_time,
        params,
    }
}

/// Mean and standard error of the mean (0 for a single value).
pub fn mean_stderr(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    if x.is_empty() {
        return (0.0, 0.0);
    }
    let mean = x.iter().sum::<f64>() / n;
    if x.len() < 2 {
        return (mean, 0.0);
    }
    let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}
