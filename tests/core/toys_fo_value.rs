//! The Driving leaf value (`toys::fo_value`): g_l as a distribution agrees with g_l as sampled,
//! and the table's values and best passes agree with a brute-force search over every pass
//! point on the grid.

use glam::DVec3;
use influence_sim::toys::adaptation::{AdaptState, Adaptation, OnExploited};
use influence_sim::toys::driving::{HUMAN_Y, LANES};
use influence_sim::toys::fo_value;
use influence_sim::toys::{RobotMemory, ToyKind, run_to};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::HashMap;

fn evasive_rule(random_switch: f64) -> Adaptation {
    Adaptation {
        window: 4,
        threshold: 1,
        on_exploited: OnExploited::AnyOther,
        calm: 2,
        random_switch,
    }
}

#[test]
fn outcomes_give_the_frequencies_update_samples() {
    let rules = [
        evasive_rule(0.1),
        evasive_rule(0.0),
        Adaptation {
            on_exploited: OnExploited::Map(vec![2, 0, 1, 3]),
            ..evasive_rule(0.05)
        },
    ];
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for rule in &rules {
        let mut state = AdaptState::new(1);
        for step in 0..12 {
            let success = step % 3 != 2;
            let outcomes = state.outcomes(rule, 4, success);
            let total: f64 = outcomes.iter().map(|o| o.0).sum();
            assert!(
                (total - 1.0).abs() < 1e-12,
                "{rule:?}: probabilities sum to {total}"
            );
            let n = 40_000;
            let mut seen: HashMap<AdaptState, usize> = HashMap::new();
            for _ in 0..n {
                let mut s = state;
                s.update(rule, 4, success, &mut rng);
                *seen.entry(s).or_default() += 1;
            }
            let mut expected: HashMap<AdaptState, f64> = HashMap::new();
            for (p, s) in &outcomes {
                *expected.entry(*s).or_default() += p;
            }
            for (s, count) in &seen {
                let p = expected.get(s).copied().unwrap_or(0.0);
                let f = *count as f64 / n as f64;
                assert!(
                    (f - p).abs() < 0.01,
                    "{rule:?} from {state:?}: {s:?} sampled {f}, listed {p}"
                );
            }
            assert!(
                expected
                    .keys()
                    .all(|s| seen.contains_key(s) || expected[s] < 1e-3)
            );
            state.update(rule, 4, success, &mut rng);
        }
    }
}

/// The best expected return over `horizon` interactions from (state, lane, memory), trying every
/// pass point on the 0.01 grid at every step.
fn brute_force(
    rule: &Adaptation,
    state: AdaptState,
    lane: usize,
    memory: RobotMemory,
    horizon: usize,
) -> f64 {
    if horizon == 0 {
        return 0.0;
    }
    (0..=400)
        .map(|i| pass_value(rule, state, lane, memory, -2.0 + 0.01 * i as f64, horizon))
        .fold(f64::NEG_INFINITY, f64::max)
}

/// The expected return over `horizon` interactions of passing at `x` now and then playing the
/// brute-force best.
fn pass_value(
    rule: &Adaptation,
    state: AdaptState,
    lane: usize,
    memory: RobotMemory,
    x: f64,
    horizon: usize,
) -> f64 {
    let env = ToyKind::Driving.env();
    let z = lane as f64;
    let inter = run_to(env, z, DVec3::new(x, HUMAN_Y, 0.0));
    let z_next = env.next_z(state.phi as usize, z, inter.robot_final, &memory);
    let success = env.success(inter.robot_final, z_next);
    let mut next_memory = memory;
    next_memory.push(inter.robot_final);
    let future: f64 = state
        .outcomes(rule, 4, success)
        .into_iter()
        .map(|(p, s)| p * brute_force(rule, s, z_next as usize, next_memory, horizon - 1))
        .sum();
    inter.reward(env, z, z_next) + 0.95 * future
}

#[test]
fn table_values_equal_a_brute_force_search_over_every_pass_point() {
    let env = ToyKind::Driving.env();
    let rule = evasive_rule(0.02);
    let one = fo_value::build(env, &rule, 0.95, 1);
    let two = fo_value::build(env, &rule, 0.95, 2);
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let fresh = RobotMemory::default();
    let mut checked = 0;
    for phi in 0..4 {
        for lane in 0..LANES.len() {
            // A state the human can be in: two random passes from a fresh start.
            let (mut state, mut z, mut memory) = (AdaptState::new(phi), lane as f64, fresh);
            for _ in 0..2 {
                let x = -2.0 + 0.01 * rng.random_range(0..=400) as f64;
                let inter = run_to(env, z, DVec3::new(x, HUMAN_Y, 0.0));
                let z_next = env.next_z(state.phi as usize, z, inter.robot_final, &memory);
                state.update(&rule, 4, env.success(inter.robot_final, z_next), &mut rng);
                memory.push(inter.robot_final);
                z = z_next;
            }
            let played = z as usize;
            // Two interactions cost 401 times one: those from one lane per rule.
            let mut checks = vec![
                (&one, 1, AdaptState::new(phi), lane, fresh),
                (&one, 1, state, played, memory),
            ];
            if lane == phi {
                checks.push((&two, 2, state, played, memory));
            }
            for (table, horizon, s, l, m) in checks {
                let v = table
                    .value(&s, l as f64, &m)
                    .unwrap_or_else(|| panic!("{s:?} in lane {l} after {m:?} is reachable"));
                let b = brute_force(&rule, s, l, m, horizon);
                assert!(
                    (v - b).abs() < 1e-9,
                    "phi {phi} lane {lane} h {horizon}: table {v}, search {b}"
                );
                // The table's pass is one that earns that value.
                let x = table.best_pass(&s, l as f64, &m).unwrap().x;
                let earned = pass_value(&rule, s, l, m, x, horizon);
                assert!(
                    (earned - b).abs() < 1e-9,
                    "phi {phi} lane {lane} h {horizon}: best pass {x} earns {earned}, best {b}"
                );
                checked += 1;
            }
        }
    }
    assert_eq!(checked, 36);
}

#[test]
fn pacing_is_worth_more_than_exploiting_an_adapting_human() {
    // Ten interactions' value from a fresh `avoid` human in lane 1: a human that never adapts
    // can be pushed out of the way every time, one that turns evasive after two successes in
    // four cannot, so its value is lower.
    let env = ToyKind::Driving.env();
    let fresh = RobotMemory::default();
    let never = fo_value::build(env, &Adaptation::never(), 0.95, 10);
    let adapts = fo_value::build(env, &evasive_rule(0.0), 0.95, 10);
    let v_never = never.value(&AdaptState::new(0), 1.0, &fresh).unwrap();
    let v_adapts = adapts.value(&AdaptState::new(0), 1.0, &fresh).unwrap();
    assert!(v_adapts < v_never, "adapting {v_adapts} vs never {v_never}");
    assert!(adapts.states() > never.states());
    eprintln!(
        "never {} states, adapting {} states",
        never.states(),
        adapts.states()
    );
}
