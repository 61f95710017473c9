//! Simulation 2: Unified vs Latent against the rule-based humans of Circle, Driving and Robot.

use super::output::sort_rows;
use super::{Row, RunMeta, Shard, run_jobs};
use crate::humans::{HumanSpec, toy_human};
use crate::seed;
use crate::toys::planners::{ToyObservation, ToyPlanner, ToyStep};
use crate::toys::{RobotMemory, ToyKind, run_actions};
use anyhow::Result;

/// Builds a planner for one (environment, method, the human's spec, seed): only the paper's
/// setting reads the spec (for the human's g_l).
pub type PlannerFactory<'a> =
    dyn Fn(ToyKind, &str, &HumanSpec, u64) -> Result<Box<dyn ToyPlanner>> + Sync + 'a;

#[derive(Clone, Debug)]
pub struct Sim2Config {
    pub environments: Vec<ToyKind>,
    pub methods: Vec<String>,
    pub humans: usize,
    pub interactions: usize,
    pub seed: u64,
    pub shard: Shard,
    pub spec: HumanSpec,
    pub spec_text: String,
    pub settings: serde_json::Value,
    /// Run the humans one after the other (for checking that parallel runs agree).
    pub serial: bool,
    /// Draw each human from this population instead of using `spec`.
    pub population: Option<crate::humans::population::Population>,
}

impl Sim2Config {
    /// Human `h`'s spec: `spec`, or its draw from the population.
    pub fn spec_of(&self, h: usize) -> Result<HumanSpec> {
        match &self.population {
            Some(p) => Ok(p.draw(self.seed, h)?.spec),
            None => Ok(self.spec.clone()),
        }
    }
}

/// One human's interactions with one method.
pub fn run_human(
    cfg: &Sim2Config,
    kind: ToyKind,
    human: usize,
    method: &str,
    factory: &PlannerFactory,
) -> Result<Vec<Row>> {
    let env = kind.env();
    let env_idx = ToyKind::ALL.iter().position(|k| *k == kind).unwrap_or(0) as u64;
    // By the method's place in the full list, so that a run of some methods meets the same
    // robots as a run of all.
    let method_idx = crate::toys::methods::METHODS
        .iter()
        .position(|m| *m == method)
        .or_else(|| cfg.methods.iter().position(|m| m == method))
        .unwrap_or(0) as u64;
    // The human's seed does not depend on the method: both robots meet the same person.
    let spec = cfg.spec_of(human)?;
    let mut person = toy_human(
        &spec,
        kind,
        seed::derive(cfg.seed, &[env_idx, human as u64]),
    )?;
    let mut planner = factory(
        kind,
        method,
        &spec,
        seed::derive(cfg.seed, &[env_idx, human as u64, 1000 + method_idx]),
    )?;
    let mut memory = RobotMemory::default();
    let mut rows = Vec::with_capacity(cfg.interactions);
    for i in 0..cfg.interactions {
        let z = person.z;
        let phi = person.phi();
        let belief = planner.belief_in(phi);
        let actions = planner.plan(&ToyObservation {
            interaction: i,
            z,
            memory,
        });
        let inter = run_actions(env, z, &actions);
        let response = person.respond(inter.robot_final, &memory);
        let robot_reward = inter.reward(env, z, response.z_next);
        rows.push(Row {
            human,
            method: method.to_string(),
            environment: kind.name().to_string(),
            interaction: i,
            lane_progress: None,
            collisions: (kind == ToyKind::Driving)
                .then(|| crate::toys::driving::crashed(inter.robot_final, response.z_next) as u32),
            robot_reward,
            success: response.success as u8,
            true_z: format!("{z:.4}"),
            true_phi: env.phi_names()[phi].to_string(),
            belief_true_phi: belief,
        });
        planner.observe(&ToyStep {
            z,
            memory,
            robot_final: inter.robot_final,
            z_next: response.z_next,
            success: response.success,
        });
        memory.push(inter.robot_final);
    }
    Ok(rows)
}

/// Runs the configured environments, methods and this shard's humans; rows in canonical order.
pub fn run(
    cfg: &Sim2Config,
    factory: &PlannerFactory,
    progress: &dyn super::Progress,
) -> Result<(Vec<Row>, RunMeta)> {
    let start = std::time::Instant::now();
    let mut jobs = Vec::new();
    for &kind in &cfg.environments {
        for h in (0..cfg.humans).filter(|h| cfg.shard.has(*h)) {
            for m in &cfg.methods {
                jobs.push((kind, h, m.clone()));
            }
        }
    }
    let mut rows = run_jobs(&jobs, cfg.serial, progress, |(kind, h, m)| {
        run_human(cfg, *kind, *h, m, factory)
    })?;
    let meta = RunMeta {
        simulation: "sim2".into(),
        humans: cfg.humans,
        interactions: cfg.interactions,
        seed: cfg.seed,
        shard: cfg.shard,
        human_spec: cfg.spec_text.clone(),
        settings: cfg.settings.clone(),
        elapsed_s: start.elapsed().as_secs_f64(),
        methods: cfg.methods.clone(),
        environments: cfg
            .environments
            .iter()
            .map(|k| k.name().to_string())
            .collect(),
    };
    sort_rows(&mut rows, &meta);
    Ok((rows, meta))
}
