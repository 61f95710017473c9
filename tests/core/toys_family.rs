//! Unified's broad family of g_l hypotheses and its exact belief (src/toys/family.rs), against
//! real simulated humans whose rules the old grid did not hold (windows 4/6/8, evasive for 1-6,
//! no rule that never returns).

use influence_sim::humans::rule_based::ToyHuman;
use influence_sim::toys::adaptation::{Adaptation, OnExploited};
use influence_sim::toys::family::{ExactBelief, Family};
use influence_sim::toys::{RobotMemory, ToyKind, run_to};
use rand::{Rng, SeedableRng};

/// Runs `interactions` of a robot that ends at a random candidate end point, the belief
/// updated as Unified updates it; returns the belief.
fn observe(kind: ToyKind, truth: Adaptation, interactions: usize, seed: u64) -> ExactBelief {
    let env = kind.env();
    let n_phi = env.phi_names().len();
    let mut belief = ExactBelief::new(&Family::broad(), n_phi);
    let mut human = ToyHuman::new(kind, truth, 0, 1.0, seed);
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let mut memory = RobotMemory::default();
    for _ in 0..interactions {
        let z = human.z;
        let mut targets = env.candidate_targets(z);
        targets.push(env.default_target(z));
        let target = targets[rng.random_range(0..targets.len())];
        let robot_final = run_to(env, z, target).robot_final;
        let response = human.respond(robot_final, &memory);
        let likelihood: Vec<f64> = (0..n_phi)
            .map(|phi| {
                let predicted = env.next_z(phi, z, robot_final, &memory);
                if env.same_z(predicted, response.z_next) {
                    1.0
                } else {
                    1e-3
                }
            })
            .collect();
        belief.update(&likelihood, response.success);
        memory.push(robot_final);
    }
    belief
}

fn human(window: usize, threshold: usize, calm: usize) -> Adaptation {
    Adaptation {
        window,
        threshold,
        // Robot: follow_side <-> contrary_side, as the shipped humans.
        on_exploited: OnExploited::Map(vec![1, 0, 2, 3]),
        calm,
        random_switch: 0.0,
    }
}

/// A human far outside the old grid (an 11-interaction memory, evasive for 9) is found. After
/// 200 interactions of this robot its threshold and evasion length are known but windows 6 to
/// 11 still predict the same switches (measured: 0.23 down to 0.12, the prior's 1/m order);
/// after 600 most of the belief is on its own rule, whose window, threshold and evasion held 1/1806 of the prior.
#[test]
fn a_human_outside_the_old_grid_is_found() {
    let truth = human(11, 5, 9);
    let b = observe(ToyKind::Robot, truth.clone(), 600, 4);
    let exact = b.probability_rule(|r| r.window == 11 && r.threshold == 5 && r.calm == 9);
    let near = b.probability_rule(|r| {
        r.window.abs_diff(11) <= 1 && r.threshold.abs_diff(5) <= 1 && r.calm.abs_diff(9) <= 1
    });
    let grid = b.probability_rule(|r| [4, 6, 8].contains(&r.window) && (1..=6).contains(&r.calm));
    assert!(
        exact > 0.9 && near > 0.95 && grid < 0.05,
        "true rule {exact:.3}, within one {near:.3}, the old grid {grid:.3}"
    );
}

/// A human who never comes back from evasion (calm 0) is told apart from one who does.
#[test]
fn a_human_who_never_returns_is_told_apart() {
    let b = observe(ToyKind::Robot, human(5, 2, 0), 200, 9);
    let never_returns = b.probability_rule(|r| r.calm == 0 && r.window < usize::MAX);
    let adapts = b.probability_rule(|r| r.threshold < r.window);
    assert!(
        never_returns > 0.9 && adapts > 0.99,
        "calm 0: {never_returns:.3}; adaptive rules: {adapts:.3}"
    );
}
