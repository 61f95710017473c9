//! POMCPOW on SimpleLightDark with the paper's settings, and the value iteration of its fully
//! observable MDP.

use influence_sim::analysis::stats::describe::describe;

/// Mean and standard error of the mean.
fn mean_stderr(x: &[f64]) -> (f64, f64) {
    let d = describe(x);
    (d.mean, d.se)
}
use influence_sim::solver::belief::BeliefConfig;
use influence_sim::solver::episode::{EpisodeSetup, episode_rngs, run_episode};
use influence_sim::solver::lightdark::{LIGHTDARK_MAX_STEPS, SimpleLightDark};
use influence_sim::solver::pomdp::SimRng;
use influence_sim::solver::{Params, Pomcpow, RandomAction, ValueFunction};
use rayon::prelude::*;

/// Fewest moves of +-1 and +-10 (clamped to [-60, 60]) from s to the origin, by breadth-first
/// search from the origin backwards (the moves are symmetric except at the clamp, so search
/// forwards from every start instead).
fn moves_to_origin(s: i32) -> i32 {
    let mut dist = std::collections::BTreeMap::from([(s, 0)]);
    let mut frontier = vec![s];
    while !dist.contains_key(&0) {
        let mut next = Vec::new();
        for x in frontier {
            for a in [-10, -1, 1, 10] {
                let y = (x + a).clamp(-60, 60);
                if !dist.contains_key(&y) {
                    dist.insert(y, dist[&x] + 1);
                    next.push(y);
                }
            }
        }
        frontier = next;
    }
    dist[&0]
}

#[test]
fn value_iteration_matches_the_shortest_path_value() {
    let ld = SimpleLightDark::default();
    let v = ld.mdp_values();
    assert!(
        v.table.residual < 1e-9,
        "converged: residual {}",
        v.table.residual
    );
    let g: f64 = 0.95;
    for s in -60..=60 {
        let k = moves_to_origin(s);
        // k moves at -1 each, then stop at the origin for +100.
        let exact = -(1.0 - g.powi(k)) / (1.0 - g) + g.powi(k) * 100.0;
        assert!(
            (v.value(s) - exact).abs() < 1e-6,
            "V({s}) = {} but {k} moves give {exact}",
            v.value(s)
        );
    }
    assert_eq!(v.value(ld.terminal_state()), 0.0);
    assert_eq!(v.value(0), 100.0);
}

/// The paper's POMCPOW settings with a query budget.
fn paper_params(queries: usize) -> Params {
    Params {
        tree_queries: queries,
        max_depth: Some(20),
        ucb: 90.0,
        action_widening: false,
        k_obs: 5.0,
        alpha_obs: 1.0 / 15.0,
        check_repeat_obs: false,
        ..Params::default()
    }
}

#[test]
fn lightdark_mean_return_at_least_50_over_1000_episodes() {
    let ld = SimpleLightDark::default();
    let values = ld.mdp_values();
    let setup = EpisodeSetup {
        max_steps: LIGHTDARK_MAX_STEPS,
        particles: 10_000,
        belief: BeliefConfig::default(),
    };
    let returns: Vec<f64> = (0..1000u64)
        .into_par_iter()
        .map(|e| {
            let leaf = ValueFunction(|_: &&SimpleLightDark, s: &i32, _| values.value(*s));
            let mut planner = Pomcpow::new(&ld, paper_params(QUERIES), leaf, RandomAction).unwrap();
            let mut prior = |rng: &mut SimRng| ld.initial_state(rng);
            let mut rngs = episode_rngs(7, e);
            run_episode(&mut planner, &mut prior, &setup, &mut rngs)
                .unwrap()
                .discounted_return
        })
        .collect();
    let (mean, se) = mean_stderr(&returns);
    eprintln!("lightdark, {QUERIES} queries/step: {mean:.2} +- {se:.2}");
    assert!(
        mean >= 50.0,
        "mean discounted return {mean:.2} +- {se:.2} (paper: 56.11 +- 0.56)"
    );
}

/// The paper used 1 s per step (POMCPOW.jl: tens of thousands of queries or more); 10 000
/// queries keep 1000 episodes to about half a minute on 2 cores. `influence-sim solve lightdark
/// --budget-ms 100` gives the full-budget figure.
const QUERIES: usize = 10_000;
