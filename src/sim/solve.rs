//! Many closed-loop episodes of POMCPOW on a benchmark problem (Tiger, SimpleLightDark), run in
//! parallel over episodes and summarised (with the analysis's statistics, which is why this
//! lives beside the simulations and not in the solver): what `influence-sim solve` prints and what the
//! solver's reproduction of the POMCPOW paper's numbers is checked against. Each episode has its
//! own random streams ([`episode_rngs`]), so the numbers are the same with any thread count.

use anyhow::{Context as _, bail};
use clap::ValueEnum;
use rayon::prelude::*;
use serde::Serialize;

use crate::solver::episode::{EpisodeResult, EpisodeSetup, episode_rngs, run_episode};
use crate::solver::lightdark::SimpleLightDark;
use crate::solver::pomdp::SimRng;
use crate::solver::tiger::{TIGER_OPTIMAL_VALUE, Tiger};
use crate::solver::{
    ActionGenerator, Clock, LeafEstimate, Params, Pomcpow, RandomAction, RandomRollout,
    ThreadCpuClock, ValueFunction, WallClock, ZeroValue,
};

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Problem {
    Tiger,
    Lightdark,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ClockKind {
    Cpu,
    Wall,
}

/// The clock chosen for the run.
#[derive(Clone, Copy, Debug)]
enum EpisodeClock {
    Cpu(ThreadCpuClock),
    Wall(WallClock),
}

impl Clock for EpisodeClock {
    fn now(&self) -> f64 {
        match self {
            EpisodeClock::Cpu(c) => c.now(),
            EpisodeClock::Wall(c) => c.now(),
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

/// What to run: the problem, the solver's parameters and budgets, the episodes.
#[derive(Clone, Debug)]
pub struct Experiment {
    pub problem: Problem,
    pub params: Params,
    pub setup: EpisodeSetup,
    /// Default: zero for Tiger (random rollouts mislead it), the MDP value for LightDark.
    pub leaf: Option<Leaf>,
    /// Override of the problem's discount.
    pub discount: Option<f64>,
    pub episodes: usize,
    pub seed: u64,
    pub clock: ClockKind,
    /// Worker threads.
    pub threads: usize,
    /// The tree-query budget asked for, and the time budget (ms), as reported.
    pub queries_budget: Option<usize>,
    pub budget_ms: Option<f64>,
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
    /// Steps inside the tree per query: deeper trees make each query longer (docs/solver.md).
    pub tree_steps_per_query: f64,
    /// Steps inside the tree per second of search time, per core.
    pub tree_steps_per_sec: f64,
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

/// Runs the episodes and summarises them; `on_episode` is called as each one finishes (from the
/// worker threads).
pub fn run(e: &Experiment, on_episode: &(dyn Fn() + Sync)) -> anyhow::Result<Summary> {
    if e.episodes == 0 {
        bail!("--episodes must be at least 1");
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(e.threads.max(1))
        .build()
        .context("could not start the worker threads")?;
    let start = std::time::Instant::now();
    let (results, leaf, reference) = pool.install(|| match e.problem {
        Problem::Tiger => solve_tiger(e, on_episode),
        Problem::Lightdark => solve_lightdark(e, on_episode),
    })?;
    Ok(summarise(
        e,
        leaf,
        reference,
        start.elapsed().as_secs_f64(),
        &results,
    ))
}

type Solved = (Vec<EpisodeResult>, Leaf, Option<f64>);

fn solve_tiger(e: &Experiment, bar: &(dyn Fn() + Sync)) -> anyhow::Result<Solved> {
    let mut tiger = Tiger::default();
    if let Some(g) = e.discount {
        tiger.discount = g;
    }
    let leaf = e.leaf.unwrap_or(Leaf::Zero);
    let prior = |rng: &mut SimRng| tiger.initial_state(rng);
    let results = match leaf {
        Leaf::Rollout => episodes(e, &tiger, bar, prior, || RandomRollout)?,
        Leaf::Zero => episodes(e, &tiger, bar, prior, || ZeroValue)?,
        Leaf::Value => bail!("--leaf value is only available for lightdark; use rollout or zero"),
    };
    let reference = (e.discount.is_none()).then_some(TIGER_OPTIMAL_VALUE);
    Ok((results, leaf, reference))
}

fn solve_lightdark(e: &Experiment, bar: &(dyn Fn() + Sync)) -> anyhow::Result<Solved> {
    let mut ld = SimpleLightDark::default();
    if let Some(g) = e.discount {
        ld.discount = g;
    }
    let leaf = e.leaf.unwrap_or(Leaf::Value);
    let prior = |rng: &mut SimRng| ld.initial_state(rng);
    let results = match leaf {
        Leaf::Rollout => episodes(e, &ld, bar, prior, || RandomRollout)?,
        Leaf::Zero => episodes(e, &ld, bar, prior, || ZeroValue)?,
        Leaf::Value => {
            let values = ld.mdp_values();
            let values = &values;
            episodes(e, &ld, bar, prior, || {
                ValueFunction(move |_: &&SimpleLightDark, s: &i32, _| values.value(*s))
            })?
        }
    };
    Ok((results, leaf, None))
}

/// Every episode in parallel, collected in episode order.
fn episodes<'p, P, E>(
    e: &Experiment,
    pomdp: &'p P,
    bar: &(dyn Fn() + Sync),
    prior: impl Fn(&mut SimRng) -> P::State + Sync,
    leaf: impl Fn() -> E + Sync,
) -> anyhow::Result<Vec<EpisodeResult>>
where
    P: crate::solver::pomdp::FiniteActions + Sync,
    E: LeafEstimate<&'p P>,
    RandomAction: ActionGenerator<&'p P>,
{
    (0..e.episodes as u64)
        .into_par_iter()
        .map(|episode| {
            let clock = match e.clock {
                ClockKind::Cpu => EpisodeClock::Cpu(ThreadCpuClock::default()),
                ClockKind::Wall => EpisodeClock::Wall(WallClock::default()),
            };
            let mut planner =
                Pomcpow::new(pomdp, e.params.clone(), leaf(), RandomAction)?.with_clock(clock);
            let mut rngs = episode_rngs(e.seed, episode);
            let mut prior = |rng: &mut SimRng| prior(rng);
            let result = run_episode(&mut planner, &mut prior, &e.setup, &mut rngs)
                .with_context(|| format!("episode {episode}"))?;
            bar();
            Ok(result)
        })
        .collect()
}

fn summarise(
    e: &Experiment,
    leaf: Leaf,
    reference: Option<f64>,
    wall: f64,
    results: &[EpisodeResult],
) -> Summary {
    let n = results.len() as f64;
    let returns: Vec<f64> = results.iter().map(|r| r.discounted_return).collect();
    let d = crate::analysis::stats::describe::describe(&returns);
    // One episode has no spread to report: 0, not NaN (which JSON cannot hold).
    let (mean, stderr) = (d.mean, if d.n < 2 { 0.0 } else { d.se });
    let steps: usize = results.iter().map(|r| r.steps).sum();
    let queries: usize = results.iter().map(|r| r.queries).sum();
    let search_time: f64 = results.iter().map(|r| r.search_time).sum();
    let tree_steps: usize = results.iter().map(|r| r.tree_steps).sum();
    let rate = |count: usize| {
        if search_time > 0.0 {
            count as f64 / search_time
        } else {
            0.0
        }
    };
    let nodes: usize = results.iter().map(|r| r.tree_nodes).sum();
    let per_step = |x: f64| if steps > 0 { x / steps as f64 } else { 0.0 };
    Summary {
        problem: e.problem,
        episodes: results.len(),
        mean_return: mean,
        stderr,
        queries_per_step: per_step(queries as f64),
        sims_per_sec: rate(queries),
        tree_steps_per_query: if queries > 0 {
            tree_steps as f64 / queries as f64
        } else {
            0.0
        },
        tree_steps_per_sec: rate(tree_steps),
        seed: e.seed,
        queries_budget: e.queries_budget,
        budget_ms: e.budget_ms,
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
        clock: e.clock,
        particles: e.setup.particles,
        threads: e.threads.max(1),
        wall_time_s: wall,
        search_time_s: search_time,
        params: e.params.clone(),
    }
}
