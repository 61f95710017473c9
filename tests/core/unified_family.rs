//! Simulation 1's Unified with the broad family of rules and the exact belief over it
//! (`hypotheses = "family"`, src/planners/unified/belief.rs): it agrees with a large particle
//! belief, and it finds a driver whose rule the default grid does not hold.

use influence_sim::influence::history::InteractionEvents;
use influence_sim::influence::human::{Rule, Z};
use influence_sim::planners::unified::belief::{HumanBelief, Hypotheses};
use influence_sim::solver::pomdp::SimRng;
use rand::{Rng, SeedableRng};

/// Feeds `interactions` interactions of a driver with `truth` to `belief`: random merges
/// (either criterion) and rare crashes, and per interaction 20 ticks of evidence that lean
/// towards the role the driver's rule prescribes (log-likelihood 0 for it, -0.1 for the
/// other, as a tempered Boltzmann driver gives).
fn feed(belief: &mut HumanBelief, truth: Rule, interactions: usize, seed: u64) {
    let mut rng = SimRng::seed_from_u64(seed);
    let mut history: Vec<InteractionEvents> = Vec::new();
    for index in 0..interactions {
        belief.next_interaction(&history);
        let z = truth.mode_after(&history);
        let lean = match z {
            Z::Follower => [0.0, -0.1],
            Z::Leader => [-0.1, 0.0],
        };
        for _ in 0..20 {
            belief.observe(lean, &history);
        }
        history.push(InteractionEvents {
            index,
            robot_first: rng.random_bool(0.5),
            collision: rng.random_bool(0.05),
            lane_progress: 0.0,
            robot_ahead_at_end: rng.random_bool(0.5),
        });
    }
    belief.next_interaction(&history);
}

fn p_rule(belief: &HumanBelief, rule: Rule) -> f64 {
    belief
        .rule_probabilities()
        .into_iter()
        .find(|(r, _)| *r == rule)
        .map_or(0.0, |(_, p)| p)
}

/// On the default grid's seventeen rules, the exact belief and 20 000 particles (no
/// reinvigoration) agree on every rule's probability.
#[test]
fn the_exact_belief_agrees_with_many_particles() {
    let truth = Rule::PAPER;
    let mut exact = HumanBelief::exact(Hypotheses::default(), SimRng::seed_from_u64(1));
    let mut particles =
        HumanBelief::new(Hypotheses::default(), 20_000, 0.0, SimRng::seed_from_u64(2));
    feed(&mut exact, truth, 15, 5);
    feed(&mut particles, truth, 15, 5);
    let e = exact.rule_probabilities();
    let p = particles.rule_probabilities();
    let worst = e
        .iter()
        .zip(&p)
        .map(|((_, a), (_, b))| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(worst < 0.03, "exact {e:?}\nparticles {p:?}");
}

/// A driver with a window of 11 and a threshold of 6 who counts the robot ahead at the end and
/// reverts after a crash (none of the grid's seventeen rules) is found by the family's exact
/// belief within 150 interactions.
#[test]
fn a_driver_outside_the_grid_is_found() {
    let truth = Rule::Switch {
        k: 6,
        m: 11,
        crash_reverts: true,
        at_end: true,
    };
    let mut b = HumanBelief::exact(Hypotheses::family(), SimRng::seed_from_u64(3));
    feed(&mut b, truth, 150, 8);
    let p = p_rule(&b, truth);
    assert!(p > 0.5, "P(true rule) = {p:.3}");
}
