//! Simulation 1: Unified vs Stackelberg against the role-switching Stackelberg driver on the
//! highway (paper section 6.1): repeated interactions of T ticks from jittered starts with the
//! robot ahead; the driver turns leader once the robot merged in front of it too often.

use super::output::sort_rows;
use super::{Row, RunMeta, Shard, run_jobs};
use crate::humans::HumanDriver;
use crate::humans::RoleSwitchingDriver;
use crate::humans::spec::RoleSwitchingSpec;
use crate::influence::history::InteractionEvents;
use crate::planners::{self, Hypothesis};
use crate::seed;
use crate::trial::{RobotDriver, Trial, TrialSpec};
use crate::world::{SceneKind, World};
use anyhow::{Result, bail};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

/// The methods of simulation 1: the paper's first, then its baseline.
pub const METHODS: [&str; 2] = ["unified", "stackelberg"];

/// Counts that fix the run's cost and results (written to run.json).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Sim1Settings {
    /// Physics step (s).
    pub dt: f64,
    /// Ticks per interaction (T).
    pub ticks: usize,
    /// The robot replans every this many ticks and executes the plan in between.
    pub plan_every: usize,
    /// How far (m) the robot starts ahead of the human (before jitter): the paper's robot
    /// starts in front; 25 m leaves it room to merge in front of a human who starts faster.
    pub robot_lead: f64,
    /// Unified's planner parameters beyond the defaults (`simulate --param`).
    #[serde(skip_serializing_if = "toml::Table::is_empty")]
    pub unified_params: toml::Table,
}

impl Default for Sim1Settings {
    fn default() -> Self {
        Sim1Settings {
            dt: 0.1,
            ticks: 120,
            plan_every: 5,
            robot_lead: 25.0,
            unified_params: toml::Table::new(),
        }
    }
}

#[derive(Clone, Debug)]
pub struct Sim1Config {
    pub methods: Vec<String>,
    pub humans: usize,
    pub interactions: usize,
    pub seed: u64,
    pub shard: Shard,
    pub spec: RoleSwitchingSpec,
    pub spec_text: String,
    pub settings: Sim1Settings,
    /// Run the humans one after the other (for checking that parallel runs agree).
    pub serial: bool,
    /// Draw each human from this population instead of using `spec`.
    pub population: Option<crate::humans::population::Population>,
}

impl Sim1Config {
    /// Human `h`'s spec: `spec`, or its draw from the population.
    pub fn spec_of(&self, h: usize) -> Result<RoleSwitchingSpec> {
        let Some(p) = &self.population else {
            return Ok(self.spec.clone());
        };
        match p.draw(self.seed, h)?.spec {
            crate::humans::HumanSpec::RoleSwitching(s) => Ok(s),
            other => anyhow::bail!(
                "simulation 1 needs a role_switching population; this one draws {} humans",
                other.kind()
            ),
        }
    }
}

fn belief_in(b: &[Hypothesis], phi: &str) -> Option<f64> {
    if b.is_empty() {
        return None;
    }
    let name = format!("phi={phi}");
    Some(
        b.iter()
            .find(|h| h.name == name)
            .map_or(0.0, |h| h.probability),
    )
}

/// One human's interactions with one method.
pub fn run_human(cfg: &Sim1Config, human: usize, method: &str) -> Result<Vec<Row>> {
    let st = &cfg.settings;
    let mut world = World::from_kind(SceneKind::Highway, st.dt);
    world.scene.robot_start.along = world.scene.human_start.along + st.robot_lead;
    let method_idx = cfg.methods.iter().position(|m| m == method).unwrap_or(0) as u64;
    // The human (and the starts) do not depend on the method: both robots meet the same person.
    let spec = cfg.spec_of(human)?;
    let mut driver = RoleSwitchingDriver::new(&spec, seed::derive(cfg.seed, &[human as u64]));
    let mut starts = ChaCha8Rng::seed_from_u64(seed::derive(cfg.seed, &[human as u64, 1]));
    // Unified plans whole interactions: tell it how long one is.
    let mut params = toml::Table::new();
    if method == "unified" {
        params = st.unified_params.clone();
        params.insert(
            "interaction_seconds".into(),
            toml::Value::Float(st.ticks as f64 * st.dt),
        );
    }
    let planner = planners::build(
        method,
        &params,
        seed::derive(cfg.seed, &[human as u64, 1000 + method_idx]),
    )?;
    let mut robot = RobotDriver::sync(planner, world.clone(), st.plan_every as u32);
    let mut history: Vec<InteractionEvents> = Vec::with_capacity(cfg.interactions);
    let mut rows = Vec::with_capacity(cfg.interactions);
    for i in 0..cfg.interactions {
        driver.begin_interaction(&world, &history);
        let (true_z, true_phi) = driver.truth();
        let start = world.start(Some(&mut starts));
        let spec = TrialSpec {
            steps: st.ticks as u32,
            interaction: i,
            ends_early: false,
        };
        let mut trial = Trial::start(world.clone(), start, spec, history.clone(), robot);
        loop {
            let uh = driver.act(&trial.world, trial.state(), trial.last_robot());
            if trial.tick(uh).is_some() {
                break;
            }
        }
        if trial.overruns() > 0 {
            bail!("planner {method} failed in interaction {i} of human {human}");
        }
        let (events, m) = (trial.events(), *trial.measures());
        robot = trial.into_robot();
        rows.push(Row {
            human,
            method: method.to_string(),
            environment: "highway".into(),
            interaction: i,
            lane_progress: Some(events.lane_progress),
            collisions: Some(m.collisions),
            robot_reward: m.robot_reward,
            success: events.robot_first as u8,
            true_z,
            belief_true_phi: belief_in(&robot.belief(), &true_phi),
            true_phi,
        });
        history.push(events);
    }
    Ok(rows)
}

/// Runs both methods for this shard's humans; rows in canonical order.
pub fn run(cfg: &Sim1Config, progress: &dyn super::Progress) -> Result<(Vec<Row>, RunMeta)> {
    let start = std::time::Instant::now();
    let jobs: Vec<(usize, String)> = (0..cfg.humans)
        .filter(|h| cfg.shard.has(*h))
        .flat_map(|h| cfg.methods.iter().map(move |m| (h, m.clone())))
        .collect();
    let mut rows = run_jobs(&jobs, cfg.serial, progress, |(h, m)| run_human(cfg, *h, m))?;
    let meta = RunMeta {
        simulation: "sim1".into(),
        humans: cfg.humans,
        interactions: cfg.interactions,
        seed: cfg.seed,
        shard: cfg.shard,
        human_spec: cfg.spec_text.clone(),
        settings: serde_json::to_value(&cfg.settings)?,
        elapsed_s: start.elapsed().as_secs_f64(),
        methods: cfg.methods.clone(),
        environments: vec!["highway".into()],
    };
    sort_rows(&mut rows, &meta);
    Ok((rows, meta))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::output;

    fn cfg(serial: bool, seed: u64) -> Sim1Config {
        Sim1Config {
            methods: METHODS.iter().map(|m| m.to_string()).collect(),
            humans: 2,
            interactions: 3,
            seed,
            shard: Shard::WHOLE,
            spec: RoleSwitchingSpec::default(),
            spec_text: String::new(),
            settings: Sim1Settings::default(),
            serial,
            population: None,
        }
    }

    #[test]
    fn sim1_is_deterministic_for_a_seed_parallel_or_serial_and_writes_the_files() {
        let pb = super::super::NoProgress;
        let (a, meta) = run(&cfg(false, 5), &pb).unwrap();
        let (b, _) = run(&cfg(true, 5), &pb).unwrap();
        assert_eq!(a.len(), 2 * 2 * 3);
        assert_eq!(a, b, "parallel and serial runs differ");
        let (c, _) = run(&cfg(true, 6), &pb).unwrap();
        assert_ne!(a, c, "another seed gives the same run");
        assert!(a.iter().all(|r| r.lane_progress.unwrap() > 0.0));
        assert!(
            a.iter()
                .filter(|r| r.method == "unified")
                .all(|r| r.belief_true_phi.is_some())
        );
        let dir = tempfile::tempdir().unwrap();
        let summary = output::write_run(dir.path(), &a, &meta).unwrap().unwrap();
        assert!(summary.environments.contains_key("highway"));
        for f in [output::CSV_NAME, output::SUMMARY_NAME, output::META_NAME] {
            assert!(dir.path().join(f).exists(), "{f} not written");
        }
        assert_eq!(
            output::read_csv(&dir.path().join(output::CSV_NAME)).unwrap(),
            a
        );
    }
}
