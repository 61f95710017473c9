//! What Driving's reward allows: value iteration over the exact model of the default simulation-2
//! human (its rule phi, its adaptation state and the robot's last lane as the state; the robot's
//! pass point on a 0.01 grid as the action), run on the real environment and human code. A robot
//! that knows the human's rule and maximises the paper's reward succeeds in half of the
//! interactions with a human that starts `avoid`, and in 58% with one that starts `copy`: more
//! often than either planner does in the full run (docs/simulations.md), so Driving's missing
//! success advantage is the planner's shortfall, not the reward's. The figures match an
//! independent Python value iteration of the same model (avoid 0.51, -4.17 per interaction; copy
//! 0.58, -4.23, over 100 interactions from each start lane).

use glam::DVec3;
use influence_sim::humans::spec::default_rule_based;
use influence_sim::humans::{ToyHuman, toy_human};
use influence_sim::toys::adaptation::AdaptState;
use influence_sim::toys::driving::{HUMAN_Y, LANES, nearest_lane};
use influence_sim::toys::{Interaction, RobotMemory, ToyKind, run_to};
use std::collections::HashMap;

const GAMMA: f64 = 0.95;

/// The human's adaptation state, its lane, and the nearest lane to the robot's last pass.
type State = (AdaptState, usize, Option<usize>);

struct Model {
    human: ToyHuman,
    /// Per lane the human starts in: every pass point's interaction.
    passes: Vec<Vec<Interaction>>,
}

/// (reward, success, next state) for every pass point from `s`, the cheapest per next state.
fn moves(m: &Model, s: &State) -> Vec<(f64, bool, State)> {
    let env = ToyKind::Driving.env();
    let (adapt, lane, last) = *s;
    let memory = RobotMemory {
        last_final: last.map(|l| DVec3::new(LANES[l], HUMAN_Y, 0.0)),
        before_last_final: None,
    };
    let mut best: HashMap<State, (f64, bool)> = HashMap::new();
    for inter in &m.passes[lane] {
        let mut h = m.human.clone();
        h.state = adapt;
        h.z = lane as f64;
        let r = h.respond(inter.robot_final, &memory);
        let reward = inter.reward(env, lane as f64, r.z_next);
        let next = (
            h.state,
            r.z_next as usize,
            Some(nearest_lane(inter.robot_final.x)),
        );
        let e = best.entry(next).or_insert((f64::NEG_INFINITY, false));
        if reward > e.0 {
            *e = (reward, r.success);
        }
    }
    best.into_iter().map(|(n, (r, s))| (r, s, n)).collect()
}

/// Success rate and reward per interaction of the optimal policy over 100 interactions from
/// each start lane, for a human that starts with rule `phi`.
fn optimum(phi: usize) -> (f64, f64) {
    let env = ToyKind::Driving.env();
    let human = toy_human(&default_rule_based(), ToyKind::Driving, 0).unwrap();
    let passes = (0..LANES.len())
        .map(|lane| {
            (0..=400)
                .map(|i| {
                    let x = -2.0 + 0.01 * i as f64;
                    run_to(env, lane as f64, DVec3::new(x, HUMAN_Y, 0.0))
                })
                .collect()
        })
        .collect();
    let m = Model { human, passes };
    // Every state reachable from the starts, with its moves.
    let starts: Vec<State> = (0..LANES.len())
        .map(|l| (AdaptState::new(phi), l, None))
        .collect();
    let mut graph: HashMap<State, Vec<(f64, bool, State)>> = HashMap::new();
    let mut todo = starts.clone();
    while let Some(s) = todo.pop() {
        if graph.contains_key(&s) {
            continue;
        }
        let mv = moves(&m, &s);
        todo.extend(mv.iter().map(|t| t.2).filter(|n| !graph.contains_key(n)));
        graph.insert(s, mv);
    }
    let mut v: HashMap<State, f64> = graph.keys().map(|s| (*s, 0.0)).collect();
    let q = |v: &HashMap<State, f64>, t: &(f64, bool, State)| t.0 + GAMMA * v[&t.2];
    for _ in 0..2000 {
        let next: HashMap<State, f64> = graph
            .iter()
            .map(|(s, mv)| (*s, mv.iter().map(|t| q(&v, t)).fold(f64::MIN, f64::max)))
            .collect();
        let change = next
            .iter()
            .map(|(s, x)| (x - v[s]).abs())
            .fold(0.0, f64::max);
        v = next;
        if change < 1e-9 {
            break;
        }
    }
    let (mut successes, mut reward) = (0usize, 0.0);
    for start in &starts {
        let mut s = *start;
        for _ in 0..100 {
            let t = graph[&s]
                .iter()
                .max_by(|a, b| q(&v, a).total_cmp(&q(&v, b)))
                .unwrap();
            successes += t.1 as usize;
            reward += t.0;
            s = t.2;
        }
    }
    let n = (100 * starts.len()) as f64;
    (successes as f64 / n, reward / n)
}

#[test]
fn the_reward_optimal_robot_paces_an_avoid_human_to_half_its_interactions() {
    let (success, reward) = optimum(0);
    assert!(
        (0.49..=0.52).contains(&success) && (reward + 4.17).abs() < 0.1,
        "avoid: success {success:.3}, reward {reward:.3} per interaction"
    );
}

#[test]
fn the_reward_optimal_robot_exploits_a_copy_human_into_cycling_for_58_percent() {
    let (success, reward) = optimum(3);
    assert!(
        (0.56..=0.60).contains(&success) && (reward + 4.23).abs() < 0.1,
        "copy: success {success:.3}, reward {reward:.3} per interaction"
    );
}
