//! The robot's belief over the human's latent (z, phi) (eqs. I5, I6): a weighted particle set
//! (the solver's [`ParticleBelief`]) over [`Latent`] = (rule, mode, z).
//!
//! - **Prior** ([`Hypotheses::default`]): never the true values. The robot only knows a list of
//!   candidate rules with prior weights: the human never adapts (follower 0.2, leader 0.1), follows
//!   a Switch{k, m} rule (0.6, split evenly over seven (k, m, revert) combinations, each counting
//!   either the robot getting in front at any time or being ahead at the end), or follows no
//!   rule at all (`random`, 0.1: the broad "other" hypothesis). z starts from g_s of each rule's
//!   initial mode.
//! - **Every tick**: each particle is weighted by the human model's likelihood of the observed
//!   human action under its z (tempered, see [`crate::planners::evidence`]).
//! - **Between interactions**: each particle's mode is recomputed by g_l from the history, and its
//!   next z drawn from g_s (with a small slip probability); the weight carries over, so a rule
//!   whose predicted roles kept disagreeing with the evidence loses weight. A small fraction of
//!   particles is redrawn from the prior (reinvigoration), so the belief never locks onto a wrong
//!   rule for good, and a human who follows none of the rules ends up on `random` rather than on
//!   a wrong rule.

use crate::influence::history::InteractionEvents;
use crate::influence::human::{Phi, Rule, Z, g_l, sample_z};
use crate::planners::Hypothesis;
use crate::solver::belief::{BeliefConfig, ParticleBelief};
use crate::solver::pomdp::SimRng;
use rand::Rng;

/// The latent part of the augmented state: phi = (rule, mode) and z.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Latent {
    pub phi: Phi,
    pub z: Z,
}

/// The hypothesis set and its prior weights.
#[derive(Clone, Debug, PartialEq)]
pub struct Hypotheses {
    pub rules: Vec<(Rule, f64)>,
    /// Probability that the human plays the other role than its rule prescribes (g_s).
    pub slip: f64,
}

impl Default for Hypotheses {
    fn default() -> Self {
        let mut rules = vec![
            (Rule::Fixed(Z::Follower), 0.2),
            (Rule::Fixed(Z::Leader), 0.1),
            (Rule::Random, 0.1),
        ];
        let switches = [
            (1, 3, true),
            (2, 4, true),
            (3, 6, true),
            (2, 6, true),
            (1, 3, false),
            (2, 4, false),
            (3, 6, false),
        ];
        for at_end in [false, true] {
            for (k, m, crash_reverts) in switches {
                rules.push((
                    Rule::Switch {
                        k,
                        m,
                        crash_reverts,
                        at_end,
                    },
                    0.6 / (2 * switches.len()) as f64,
                ));
            }
        }
        Hypotheses { rules, slip: 0.05 }
    }
}

impl Hypotheses {
    /// Equal prior weight over the given rules.
    pub fn uniform(rules: Vec<Rule>, slip: f64) -> Self {
        let w = 1.0 / rules.len() as f64;
        Hypotheses {
            rules: rules.into_iter().map(|r| (r, w)).collect(),
            slip,
        }
    }

    /// Draws a latent state for the interaction after `history`.
    pub fn sample(&self, history: &[InteractionEvents], rng: &mut SimRng) -> Latent {
        let total: f64 = self.rules.iter().map(|r| r.1).sum();
        let mut x = rng.random::<f64>() * total;
        let mut rule = self.rules[self.rules.len() - 1].0;
        for &(r, w) in &self.rules {
            if x < w {
                rule = r;
                break;
            }
            x -= w;
        }
        let phi = g_l(Phi::initial(rule), history);
        Latent {
            phi,
            z: sample_z(phi, self.slip, rng),
        }
    }
}

/// The particle belief with its prior, for the Unified planner.
#[derive(Clone, Debug)]
pub struct HumanBelief {
    pub hypotheses: Hypotheses,
    pub particles: ParticleBelief<Latent>,
    /// Fraction of particles redrawn from the prior at each interaction boundary.
    pub reinvigorate: f64,
    pub rng: SimRng,
}

impl HumanBelief {
    pub fn new(hypotheses: Hypotheses, n: usize, reinvigorate: f64, mut rng: SimRng) -> Self {
        let config = BeliefConfig {
            resample_below_ess: 0.3,
            reinvigorate_fraction: 0.0,
        };
        let h = hypotheses.clone();
        let particles =
            ParticleBelief::from_prior(n.max(1), &mut |r| h.sample(&[], r), config, &mut rng)
                .expect("at least one particle");
        HumanBelief {
            hypotheses,
            particles,
            reinvigorate,
            rng,
        }
    }

    /// Weights every particle by the likelihood of this tick's human action under its z
    /// (`log_lik` by [`Z::index`], already tempered).
    pub fn observe(&mut self, log_lik: [f64; 2], history: &[InteractionEvents]) {
        let m = log_lik[0].max(log_lik[1]);
        let lik = log_lik.map(|l| (l - m).exp());
        let h = self.hypotheses.clone();
        self.particles.update_with(
            |y, _| (*y, lik[y.z.index()]),
            &mut |r| h.sample(history, r),
            &mut self.rng,
        );
    }

    /// Carries the belief into the interaction after `history`: g_l then g_s for every particle,
    /// and reinvigoration from the prior.
    pub fn next_interaction(&mut self, history: &[InteractionEvents]) {
        let h = self.hypotheses.clone();
        let slip = h.slip;
        self.particles.update_with(
            |y, rng| {
                let phi = g_l(y.phi, history);
                (
                    Latent {
                        phi,
                        z: sample_z(phi, slip, rng),
                    },
                    1.0,
                )
            },
            &mut |r| h.sample(history, r),
            &mut self.rng,
        );
        let n = self.particles.len();
        let k = (self.reinvigorate * n as f64).round() as usize;
        if k > 0 {
            // Rebuild with k prior draws in place of low-weight mass: resample to n - k, add k.
            let mut drawn: Vec<Latent> = (0..n - k)
                .map(|_| {
                    use crate::solver::belief::BeliefSampler;
                    self.particles.sample(&mut self.rng)
                })
                .collect();
            for _ in 0..k {
                drawn.push(h.sample(history, &mut self.rng));
            }
            self.particles = ParticleBelief::from_particles(
                drawn,
                BeliefConfig {
                    resample_below_ess: 0.3,
                    reinvigorate_fraction: 0.0,
                },
            )
            .expect("non-empty");
        }
    }

    /// P(z) for the current interaction, by [`Z::index`].
    pub fn pz(&self) -> [f64; 2] {
        let l = self.particles.probability(|y| y.z == Z::Leader);
        [1.0 - l, l]
    }

    /// P(rule) for every rule of the hypothesis set, in its order.
    pub fn rule_probabilities(&self) -> Vec<(Rule, f64)> {
        self.hypotheses
            .rules
            .iter()
            .map(|&(r, _)| (r, self.particles.probability(|y| y.phi.rule == r)))
            .collect()
    }

    /// The belief for logging: every rule, then z.
    pub fn hypotheses(&self) -> Vec<Hypothesis> {
        let mut out: Vec<Hypothesis> = self
            .rule_probabilities()
            .into_iter()
            .map(|(r, p)| Hypothesis {
                name: format!("phi={r}"),
                probability: p,
            })
            .collect();
        let pz = self.pz();
        for z in Z::ALL {
            out.push(Hypothesis {
                name: format!("z={}", z.name()),
                probability: pz[z.index()],
            });
        }
        out
    }
}
