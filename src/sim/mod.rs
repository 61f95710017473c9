//! The paper's simulations, headless: simulation 1 (Unified vs Stackelberg on the highway) and
//! simulation 2 (Unified vs Latent in Circle, Driving and Robot), with sharding for cluster job
//! arrays and merging of the shards.
//!
//! A run is a pure function of its configuration and seed: every (environment, human, method)
//! gets its own seed, humans run in parallel (rayon) and rows are collected in a fixed order,
//! so a parallel run, a serial run and a sharded-then-merged run write the same CSV.

pub mod output;
pub mod param_plots;
pub mod plots;
pub mod sim1;
pub mod sim2;
pub mod solve;
pub mod stats;

use anyhow::{Result, bail};
use serde::{Deserialize, Serialize};

/// One row of `interactions.csv`: one interaction of one human with one method.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Row {
    pub human: usize,
    pub method: String,
    pub environment: String,
    pub interaction: usize,
    /// The human's lane progress (m); blank where the environment has none.
    pub lane_progress: Option<f64>,
    /// Collision events; blank where the environment has none.
    pub collisions: Option<u32>,
    pub robot_reward: f64,
    /// 1 when the robot influenced the human as the paper counts it, else 0.
    pub success: u8,
    pub true_z: String,
    pub true_phi: String,
    /// The robot's belief in the human's true phi; blank for methods without a belief.
    pub belief_true_phi: Option<f64>,
}

/// `--shard i/n`: this job runs the humans h with h % n == i - 1 (i counts from 1, as Slurm's
/// `$SLURM_ARRAY_TASK_ID` usually does).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    pub const WHOLE: Shard = Shard { index: 1, count: 1 };

    pub fn parse(s: &str) -> Result<Shard> {
        let Some((i, n)) = s.split_once('/') else {
            bail!("--shard '{s}' is not of the form i/n (e.g. 3/10)");
        };
        let (Ok(index), Ok(count)) = (i.trim().parse::<usize>(), n.trim().parse::<usize>()) else {
            bail!("--shard '{s}': i and n must be whole numbers (e.g. 3/10)");
        };
        if count == 0 || index == 0 || index > count {
            bail!("--shard {index}/{count}: use 1 <= i <= n");
        }
        Ok(Shard { index, count })
    }

    pub fn has(&self, human: usize) -> bool {
        human % self.count == self.index - 1
    }
}

/// What a run (or a shard) was: written to `run.json` beside the CSV so that `merge` can check
/// that its inputs belong together.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunMeta {
    pub simulation: String,
    pub humans: usize,
    pub interactions: usize,
    pub seed: u64,
    pub shard: Shard,
    /// The human spec's text, so that shards run with different specs are not merged.
    pub human_spec: String,
    /// Solver budgets and other settings that change results.
    pub settings: serde_json::Value,
    pub elapsed_s: f64,
    /// The paper's method first, then its baseline.
    pub methods: Vec<String>,
    pub environments: Vec<String>,
}

/// Where a simulation reports how far it is (the command line shows a progress bar; tests and
/// library users need not show anything: [`NoProgress`]).
pub trait Progress: Sync {
    /// `jobs` jobs are about to run.
    fn start(&self, jobs: usize);
    /// One more job is done (called from any of rayon's threads).
    fn job_done(&self);
}

/// Reports nothing.
pub struct NoProgress;

impl Progress for NoProgress {
    fn start(&self, _: usize) {}
    fn job_done(&self) {}
}

/// Runs one job per human and method (and environment, in sim2), in parallel with rayon or one
/// after the other when `serial`, ticking `progress`; the rows come back in job order whichever
/// way they ran, which is what makes parallel, serial and sharded runs write the same CSV.
pub fn run_jobs<J: Sync>(
    jobs: &[J],
    serial: bool,
    progress: &dyn Progress,
    run: impl Fn(&J) -> Result<Vec<Row>> + Sync,
) -> Result<Vec<Row>> {
    use rayon::prelude::*;
    progress.start(jobs.len());
    let work = |job: &J| {
        let rows = run(job);
        progress.job_done();
        rows
    };
    let results: Vec<Result<Vec<Row>>> = if serial {
        jobs.iter().map(work).collect()
    } else {
        jobs.par_iter().map(work).collect()
    };
    let mut rows = Vec::new();
    for r in results {
        rows.extend(r?);
    }
    Ok(rows)
}
