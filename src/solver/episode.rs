//! Running a planner in closed loop on a POMDP: the true state evolves with the model, the
//! planner sees only observations through a particle belief. Shared by `influence-sim solve` and
//! the tests.

use rand::SeedableRng;
use serde::Serialize;

use super::actions::ActionGenerator;
use super::clock::Clock;
use super::leaf::LeafEstimate;
use super::pomcpow::{Pomcpow, SearchError};
use crate::solver::belief::{BeliefConfig, BeliefError, ParticleBelief};
use crate::solver::pomdp::{Pomdp, SimRng};

/// The episode's length and belief.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct EpisodeSetup {
    pub max_steps: usize,
    pub particles: usize,
    pub belief: BeliefConfig,
}

/// What one episode gave.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct EpisodeResult {
    pub discounted_return: f64,
    pub steps: usize,
    /// Tree queries summed over the steps.
    pub queries: usize,
    /// Search seconds summed over the steps.
    pub search_time: f64,
    pub max_depth_reached: usize,
    /// Steps inside the tree, summed over the steps' searches.
    pub tree_steps: usize,
    /// Belief plus action nodes, summed over the steps.
    pub tree_nodes: usize,
    /// Updates in which every particle was ruled out.
    pub all_ruled_out: usize,
    pub min_ess: f64,
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum EpisodeError {
    #[error(transparent)]
    Belief(#[from] BeliefError),
    #[error(transparent)]
    Search(#[from] SearchError),
}

/// The three independent random streams of episode `episode` under run seed `seed`
/// (environment, belief, solver), so that an episode's result does not depend on which thread
/// ran it or on the other episodes.
pub fn episode_rngs(seed: u64, episode: u64) -> [SimRng; 3] {
    std::array::from_fn(|k| {
        let mut rng = SimRng::seed_from_u64(seed);
        rng.set_stream(episode * 3 + k as u64);
        rng
    })
}

/// One episode: the true initial state and the belief's particles come from `prior`; each step
/// the planner searches from the belief, the action is applied to the true state, and the belief
/// is updated with the observation. Stops at a terminal state or after `max_steps`.
pub fn run_episode<P, E, G, C>(
    planner: &mut Pomcpow<P, E, G, C>,
    prior: &mut dyn FnMut(&mut SimRng) -> P::State,
    setup: &EpisodeSetup,
    rngs: &mut [SimRng; 3],
) -> Result<EpisodeResult, EpisodeError>
where
    P: Pomdp,
    E: LeafEstimate<P>,
    G: ActionGenerator<P>,
    C: Clock,
{
    let [env_rng, belief_rng, solver_rng] = rngs;
    let mut s = prior(env_rng);
    let mut belief = ParticleBelief::from_prior(setup.particles, prior, setup.belief, belief_rng)?;
    let gamma = planner.pomdp.discount();
    let mut out = EpisodeResult {
        min_ess: setup.particles as f64,
        ..Default::default()
    };
    let mut disc = 1.0;
    for _ in 0..setup.max_steps {
        if planner.pomdp.is_terminal(&s) {
            break;
        }
        let result = planner.search(&belief, solver_rng)?;
        let st = &result.stats;
        out.queries += st.queries;
        out.search_time += st.search_time;
        out.max_depth_reached = out.max_depth_reached.max(st.max_depth_reached);
        out.tree_steps += st.tree_steps;
        out.tree_nodes += st.belief_nodes + st.action_nodes;

        let step = planner.pomdp.generate(&s, &result.action, env_rng);
        out.discounted_return += disc * step.reward;
        disc *= gamma;
        out.steps += 1;
        let upd = belief.update(&planner.pomdp, &result.action, &step.obs, prior, belief_rng);
        out.all_ruled_out += upd.all_ruled_out as usize;
        if !upd.all_ruled_out {
            out.min_ess = out.min_ess.min(upd.ess);
        }
        s = step.next;
    }
    Ok(out)
}
