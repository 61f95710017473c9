//! POMCPOW on Tiger: quality grows with the budget and reaches the optimum; searches are
//! deterministic from the seed.
//!
//! The full check (1000 episodes of 100 steps at 10 000 queries per step, 1e9 queries)
//! takes minutes; it is run with `influence-sim solve tiger --queries 10000 --episodes 1000`
//! (figures in docs/solver.md). Here 48 episodes keep the test to about a minute on 2 cores, and the
//! tolerance comes from their standard error, so a solver that is off by a few units still fails.

use influence_sim::cli::solve::mean_stderr;
use influence_sim::solver::belief::{BeliefConfig, FnSampler};
use influence_sim::solver::episode::{EpisodeSetup, episode_rngs, run_episode};
use influence_sim::solver::pomdp::SimRng;
use influence_sim::solver::tiger::{TIGER_OPTIMAL_VALUE, Tiger, TigerAction};
use influence_sim::solver::{Params, Pomcpow, RandomAction, RandomRollout, ZeroValue};
use rand::SeedableRng;
use rayon::prelude::*;

/// The CLI's Tiger settings: all three actions expanded, UCB 100, depth 20, zero leaf value.
fn tiger_params(queries: usize) -> Params {
    Params {
        tree_queries: queries,
        max_depth: Some(20),
        ucb: 100.0,
        action_widening: false,
        ..Params::default()
    }
}

fn returns(queries: usize, episodes: u64, seed: u64) -> Vec<f64> {
    let tiger = Tiger::default();
    let setup = EpisodeSetup {
        max_steps: 100,
        particles: 2000,
        belief: BeliefConfig::default(),
    };
    (0..episodes)
        .into_par_iter()
        .map(|e| {
            let mut planner =
                Pomcpow::new(&tiger, tiger_params(queries), ZeroValue, RandomAction).unwrap();
            let mut prior = |rng: &mut SimRng| tiger.initial_state(rng);
            let mut rngs = episode_rngs(seed, e);
            run_episode(&mut planner, &mut prior, &setup, &mut rngs)
                .unwrap()
                .discounted_return
        })
        .collect()
}

#[test]
fn tiger_return_reaches_the_optimum_and_grows_with_budget() {
    let (big, big_se) = mean_stderr(&returns(10_000, 48, 1));
    let (small, small_se) = mean_stderr(&returns(10, 48, 1));
    eprintln!(
        "tiger: 10000 queries {big:.2} +- {big_se:.2}; 10 queries {small:.2} +- {small_se:.2}"
    );
    assert!(
        (big - TIGER_OPTIMAL_VALUE).abs() <= 2.0 * big_se || big >= 18.5,
        "10 000 queries: {big:.2} +- {big_se:.2}, optimum {TIGER_OPTIMAL_VALUE}"
    );
    let diff_se = (big_se * big_se + small_se * small_se).sqrt();
    assert!(
        big - small > 3.0 * diff_se,
        "10 queries ({small:.2} +- {small_se:.2}) should be clearly worse"
    );
}

#[test]
fn same_seed_same_action_and_statistics() {
    let tiger = Tiger::default();
    let prior = FnSampler(|rng: &mut SimRng| tiger.initial_state(rng));
    let run = |seed| {
        let params = Params {
            tree_queries: 3000,
            max_depth: Some(10),
            ..Params::default()
        };
        let mut planner = Pomcpow::new(&tiger, params, RandomRollout, RandomAction).unwrap();
        let mut r = planner
            .search(&prior, &mut SimRng::seed_from_u64(seed))
            .unwrap();
        r.stats.search_time = 0.0;
        r
    };
    let a = run(42);
    let b = run(42);
    assert_eq!(a, b);
    assert_eq!(a.stats.queries, 3000);
    assert!(a.stats.max_depth_reached >= 2 && a.stats.max_depth_reached <= 10);
    assert!(a.root.iter().map(|r| r.visits as usize).sum::<usize>() == 3000);
    // A different seed gives a different tree (so the comparison above is not vacuous).
    assert_ne!(a.root, run(43).root);
}

#[test]
fn a_confident_belief_opens_the_safe_door() {
    use influence_sim::solver::belief::ParticleBelief;
    use influence_sim::solver::tiger::TigerState;
    let tiger = Tiger::default();
    let mut planner = Pomcpow::new(&tiger, tiger_params(5000), ZeroValue, RandomAction).unwrap();
    let mut rng = SimRng::seed_from_u64(9);
    let belief = |p_left: f64| {
        let parts = (0..1000).map(|i| {
            if (i as f64) < p_left * 1000.0 {
                TigerState::Left
            } else {
                TigerState::Right
            }
        });
        ParticleBelief::from_particles(parts.collect(), BeliefConfig::default()).unwrap()
    };
    assert_eq!(
        planner.search(&belief(0.5), &mut rng).unwrap().action,
        TigerAction::Listen
    );
    assert_eq!(
        planner.search(&belief(0.99), &mut rng).unwrap().action,
        TigerAction::OpenRight
    );
    assert_eq!(
        planner.search(&belief(0.01), &mut rng).unwrap().action,
        TigerAction::OpenLeft
    );
}
