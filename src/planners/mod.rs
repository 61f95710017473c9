//! The driving planners (Stackelberg, Noise, One-Step, Latent, Unified) and the planner thread.
//!
//! Every planner answers the same question: given what the robot observes now, which short
//! sequence of robot controls should it execute? Planners are seeded and deterministic under a
//! count budget, and are chosen by name in protocols and on the command line.

use crate::influence::history::InteractionEvents;
use crate::world::{Control, State, World};
use serde::{Deserialize, Serialize};

/// What the robot observes when it plans: the full physical state s (eq. I1), the human's last
/// action, and the interaction index and history that the long-term dynamics depend on.
#[derive(Clone, Debug)]
pub struct Observation<'a> {
    pub state: State,
    pub last_human: Control,
    /// Index of the current interaction (0-based).
    pub interaction: usize,
    /// The events of the interactions before this one, oldest first.
    pub history: &'a [InteractionEvents],
}

/// Counters a planning call reports; deterministic (no wall time) so they can be logged.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PlanStats {
    /// Candidate plans, optimiser iterations or tree queries evaluated.
    pub iterations: u64,
    /// Deepest look-ahead reached (ticks or tree depth).
    pub depth: u32,
}

/// A short sequence of robot controls, one per physics tick from now on.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Plan {
    pub controls: Vec<Control>,
    pub stats: PlanStats,
}

/// The probability of one hypothesis about the human, e.g. ("phi=k3m6", 0.8).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Hypothesis {
    pub name: String,
    pub probability: f64,
}

pub trait Planner: Send {
    /// The name used in protocols and on the command line.
    fn name(&self) -> &'static str;

    /// Called before each interaction (trial) starts, with the events of all earlier ones.
    fn begin_interaction(&mut self, _world: &World, _history: &[InteractionEvents]) {}

    /// Called once per physics tick with what the robot saw the human do (for beliefs).
    fn observe(&mut self, _world: &World, _prev: &State, _human: Control, _robot: Control) {}

    /// Plans from the observation; must return at least one control.
    fn plan(&mut self, world: &World, obs: &Observation) -> Plan;

    /// Whether what [`Planner::observe`] learns carries over to later interactions (a belief over
    /// the human). A study session builds a fresh planner for every trial, so that a resumed
    /// session meets the same robot as an uninterrupted one; for such planners it first replays
    /// the logged ticks of the block's earlier trials through `begin_interaction` and `observe`.
    fn carries_belief(&self) -> bool {
        false
    }

    /// The robot's current belief over hypotheses about the human, if it keeps one.
    fn belief(&self) -> Vec<Hypothesis> {
        Vec::new()
    }

    /// Whether [`Planner::belief`] depends only on `begin_interaction` and `observe`, not on
    /// `plan`: replay then rebuilds it from the log without planning (`replay::belief`), for
    /// windowed sessions too. A planner whose belief moves when it plans says false, and its
    /// logged belief is checked only where replay re-plans (headless sessions).
    fn belief_from_observations(&self) -> bool {
        true
    }
}

pub mod candidates;
pub mod evidence;
pub mod hold_lane;
pub mod latent;
pub mod lookahead;
pub mod noise;
pub mod one_step;
pub mod params;
pub mod stackelberg;
pub mod unified;

/// A planner's name as the registry spells it: `one-step` and `one_step` (and `hold-lane`) are
/// the same planner everywhere (protocols, `headless --planner`, `run --robot`).
pub fn canonical_name(name: &str) -> String {
    name.trim().replace('-', "_")
}

/// Builds a planner by its protocol / command-line name, with its parameters (a TOML table from
/// the protocol; empty for defaults) and its seed.
pub fn build(name: &str, params: &toml::Table, seed: u64) -> anyhow::Result<Box<dyn Planner>> {
    match canonical_name(name).as_str() {
        "hold_lane" => {
            params::Params::new("hold_lane", params).finish()?;
            let _ = seed;
            Ok(Box::new(hold_lane::HoldLane::cruise()))
        }
        "stackelberg" => Ok(Box::new(stackelberg::Stackelberg::from_params(
            params, seed,
        )?)),
        "noise" => Ok(Box::new(noise::Noise::from_params(params, seed)?)),
        "latent" => Ok(Box::new(latent::Latent::from_params(params, seed)?)),
        "one_step" => Ok(Box::new(one_step::OneStep::from_params(params, seed)?)),
        "unified" => Ok(Box::new(unified::Unified::from_params(params, seed)?)),
        other => anyhow::bail!(
            "unknown planner '{other}': expected one of {}",
            NAMES.join(", ")
        ),
    }
}

/// Every planner name `build` accepts.
pub const NAMES: &[&str] = &[
    "hold_lane",
    "stackelberg",
    "noise",
    "one_step",
    "latent",
    "unified",
];
