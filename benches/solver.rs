//! One POMCPOW search on Tiger (depth 10, as in the throughput target) and one on
//! SimpleLightDark with the paper's settings (throughput in tree queries), and the Driving leaf
//! value table of simulation 2's largest hypothesis (a full run builds 91 once, about 4 s).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use influence_sim::solver::belief::{BeliefConfig, ParticleBelief};
use influence_sim::solver::lightdark::SimpleLightDark;
use influence_sim::solver::pomdp::SimRng;
use influence_sim::solver::tiger::Tiger;
use influence_sim::solver::{
    Params, Pomcpow, RandomAction, RandomRollout, ValueFunction, ZeroValue,
};
use rand::SeedableRng;
use std::hint::black_box;

const QUERIES: usize = 10_000;

fn tiger(c: &mut Criterion) {
    let tiger = Tiger::default();
    let mut rng = SimRng::seed_from_u64(1);
    let mut prior = |rng: &mut SimRng| tiger.initial_state(rng);
    let belief =
        ParticleBelief::from_prior(10_000, &mut prior, BeliefConfig::default(), &mut rng).unwrap();
    let params = |_| Params {
        tree_queries: QUERIES,
        max_depth: Some(10),
        ucb: 100.0,
        action_widening: false,
        ..Params::default()
    };
    let mut group = c.benchmark_group("tiger");
    group.throughput(Throughput::Elements(QUERIES as u64));
    let mut zero = Pomcpow::new(&tiger, params(()), ZeroValue, RandomAction).unwrap();
    group.bench_function("search_10k_queries_depth10_zero_leaf", |b| {
        b.iter(|| black_box(zero.search(&belief, &mut rng).unwrap().action))
    });
    let mut rollout = Pomcpow::new(&tiger, params(()), RandomRollout, RandomAction).unwrap();
    group.bench_function("search_10k_queries_depth10_random_rollout", |b| {
        b.iter(|| black_box(rollout.search(&belief, &mut rng).unwrap().action))
    });
    group.finish();
}

/// Queries per second against queries per step (issue 24): one search from the uniform prior at
/// each budget, so the tree, and each query's path through it, grows with the budget. The 1M
/// budget takes several seconds a search; criterion's minimum of 10 samples is used throughout.
fn tiger_scaling(c: &mut Criterion) {
    let tiger = Tiger::default();
    let mut rng = SimRng::seed_from_u64(3);
    let mut prior = |rng: &mut SimRng| tiger.initial_state(rng);
    let belief =
        ParticleBelief::from_prior(10_000, &mut prior, BeliefConfig::default(), &mut rng).unwrap();
    let mut group = c.benchmark_group("tiger_scaling");
    group.sample_size(10);
    for queries in [1_000, 10_000, 100_000, 1_000_000] {
        let params = Params {
            tree_queries: queries,
            max_depth: Some(10),
            ucb: 100.0,
            action_widening: false,
            ..Params::default()
        };
        let mut planner = Pomcpow::new(&tiger, params, ZeroValue, RandomAction).unwrap();
        group.throughput(Throughput::Elements(queries as u64));
        group.bench_function(format!("depth10_zero_leaf_{queries}_queries"), |b| {
            b.iter(|| black_box(planner.search(&belief, &mut rng).unwrap().action))
        });
    }
    group.finish();
}

fn lightdark(c: &mut Criterion) {
    let ld = SimpleLightDark::default();
    let values = ld.mdp_values();
    let mut rng = SimRng::seed_from_u64(2);
    let mut prior = |rng: &mut SimRng| ld.initial_state(rng);
    let belief =
        ParticleBelief::from_prior(10_000, &mut prior, BeliefConfig::default(), &mut rng).unwrap();
    let params = Params {
        tree_queries: QUERIES,
        max_depth: Some(20),
        ucb: 90.0,
        action_widening: false,
        k_obs: 5.0,
        alpha_obs: 1.0 / 15.0,
        check_repeat_obs: false,
        ..Params::default()
    };
    let leaf = ValueFunction::new(|_: &&SimpleLightDark, s: &i32, _| values.value(*s));
    let mut planner = Pomcpow::new(&ld, params, leaf, RandomAction).unwrap();
    let mut group = c.benchmark_group("lightdark");
    group.throughput(Throughput::Elements(QUERIES as u64));
    group.bench_function("search_10k_queries_paper_settings", |b| {
        b.iter(|| black_box(planner.search(&belief, &mut rng).unwrap().action))
    });
    group.finish();
}

fn driving_value_table(c: &mut Criterion) {
    use influence_sim::toys::{ToyKind, fo_value, model::ToyModel};
    let rules = ToyModel::unified_rules(0.02);
    let largest = rules
        .iter()
        .max_by_key(|r| (r.window, r.threshold, r.calm))
        .expect("the grid is not empty");
    let mut group = c.benchmark_group("toys");
    group.sample_size(10);
    group.bench_function("driving_value_table_window8_threshold7_calm6", |b| {
        b.iter(|| black_box(fo_value::build(ToyKind::Driving.env(), largest, 0.95, 20).states()))
    });
    group.finish();
}

/// One interaction's update of Unified's exact belief over the broad family (sim2, Robot): the
/// cost the family adds per interaction, beside the search's.
fn family_belief_update(c: &mut Criterion) {
    use influence_sim::toys::family::{ExactBelief, Family};
    let family = Family::broad();
    let mut belief = ExactBelief::new(&family, 4);
    // A history with switches in it, so the belief is spread over many states.
    let pattern = [
        true, true, false, true, true, true, false, false, true, true,
    ];
    for (i, &s) in pattern.iter().cycle().take(60).enumerate() {
        let lik = if i % 7 == 6 {
            [1.0, 1e-3, 1e-3, 1.0]
        } else {
            [1.0, 1e-3, 1.0, 1e-3]
        };
        belief.update(&lik, s);
    }
    let mut group = c.benchmark_group("toys");
    group.sample_size(20);
    group.bench_function("family_exact_belief_update_4060_rules", |b| {
        b.iter(|| {
            let mut next = belief.clone();
            black_box(next.update(&[1.0, 1e-3, 1.0, 1e-3], true))
        })
    });
    group.finish();
    eprintln!(
        "family belief support: {} (rule, state) entries",
        belief.support()
    );
}

criterion_group!(
    benches,
    family_belief_update,
    tiger,
    tiger_scaling,
    lightdark,
    driving_value_table
);
criterion_main!(benches);
