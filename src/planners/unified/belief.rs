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
use crate::influence::human::{Phi, Rule, Z, g_s, sample_z};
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
    /// The broad family (issue 27): never adapts (follower 0.1, leader 0.05), no rule
    /// (`random`, 0.05), and every switch rule with a window m up to 12 and a threshold k below
    /// it, with or without a crash revert, counting either merge criterion (0.8: m uniform, k
    /// uniform below m, the two flags uniform). 315 rules, held by [`HumanBelief::exact`].
    pub fn family() -> Self {
        let mut rules = vec![
            (Rule::Fixed(Z::Follower), 0.1),
            (Rule::Fixed(Z::Leader), 0.05),
            (Rule::Random, 0.05),
        ];
        const MAX_WINDOW: usize = 12;
        for m in 1..=MAX_WINDOW {
            for k in 0..m {
                for crash_reverts in [true, false] {
                    for at_end in [false, true] {
                        let w = 0.8 / MAX_WINDOW as f64 / m as f64 / 4.0;
                        let rule = Rule::Switch {
                            k,
                            m,
                            crash_reverts,
                            at_end,
                        };
                        rules.push((rule, w));
                    }
                }
            }
        }
        Hypotheses { rules, slip: 0.05 }
    }

    /// The longest window any rule reads ([`Rule::window`]): how much history the search must
    /// carry for g_l to be exact.
    pub fn window(&self) -> usize {
        self.rules
            .iter()
            .map(|(r, _)| r.window())
            .max()
            .unwrap_or(0)
    }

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
        let phi = Phi::after(rule, history);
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
    /// What the search draws from. With [`Self::exact`], one weighted particle per (rule, z),
    /// rebuilt from the exact posterior after every update.
    pub particles: ParticleBelief<Latent>,
    /// Fraction of particles redrawn from the prior at each interaction boundary.
    pub reinvigorate: f64,
    pub rng: SimRng,
    exact: Option<ExactRules>,
}

/// The exact posterior over a list of rules. Given a rule, the role it prescribes is a function
/// of the observed history (g_l is deterministic), so the only hidden things are the rule and
/// this interaction's z: p(rule | past interactions) is a product over interactions of
/// `sum_z g_s(z | mode) L(z)`, and this interaction's evidence L(z) is shared by every rule. A
/// rule with little prior weight is found as soon as the history favours it, with nothing
/// left to which particles were drawn (the particle belief needs reinvigoration for that).
#[derive(Clone, Debug)]
struct ExactRules {
    /// log p(rule | completed interactions), up to a constant, in the hypotheses' order.
    log_w: Vec<f64>,
    /// The role each rule prescribes in this interaction.
    modes: Vec<Z>,
    /// This interaction's (tempered) log-likelihood of the observed actions, by [`Z::index`].
    ll: [f64; 2],
}

impl ExactRules {
    /// Every rule's phi now and its unnormalised p(rule, z) by [`Z::index`], in the
    /// hypotheses' order.
    fn weights<'a>(
        &'a self,
        hypotheses: &'a Hypotheses,
    ) -> impl Iterator<Item = (Phi, [f64; 2])> + 'a {
        let top = self.ll[0].max(self.ll[1]);
        let lz = self.ll.map(|l| (l - top).exp());
        let max_w = self.log_w.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let rules = hypotheses.rules.iter().zip(&self.log_w).zip(&self.modes);
        rules.map(move |(((rule, _), &lw), &mode)| {
            let phi = Phi { rule: *rule, mode };
            let pz = g_s(phi, hypotheses.slip);
            let w = (lw - max_w).exp();
            (phi, [w * pz[0] * lz[0], w * pz[1] * lz[1]])
        })
    }

    /// p(rule, z) as weighted particles for the search: one per rule of `hypotheses` and z.
    fn particles(&self, hypotheses: &Hypotheses) -> ParticleBelief<Latent> {
        let mut particles = Vec::with_capacity(2 * self.log_w.len());
        let mut weights = Vec::with_capacity(2 * self.log_w.len());
        for (phi, w) in self.weights(hypotheses) {
            for z in Z::ALL {
                particles.push(Latent { phi, z });
                weights.push(w[z.index()]);
            }
        }
        ParticleBelief::from_weighted(particles, weights, BeliefConfig::default())
            .expect("the hypotheses are not empty")
    }

    /// p(rule) for every rule, in the hypotheses' order: O(rules), where asking the particles
    /// rule by rule is O(rules^2) (the broad family's 315 rules: 200 000 tests per call, and the
    /// belief is reported after every plan).
    fn rule_probabilities(&self, hypotheses: &Hypotheses) -> Vec<(Rule, f64)> {
        let w: Vec<(Rule, f64)> = self
            .weights(hypotheses)
            .map(|(phi, w)| (phi.rule, w[0] + w[1]))
            .collect();
        let total: f64 = w.iter().map(|x| x.1).sum();
        w.into_iter().map(|(r, x)| (r, x / total)).collect()
    }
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
            exact: None,
        }
    }

    /// The exact belief over `hypotheses` (no particles drawn, no reinvigoration needed).
    pub fn exact(hypotheses: Hypotheses, rng: SimRng) -> Self {
        let exact = ExactRules {
            log_w: hypotheses.rules.iter().map(|(_, w)| w.ln()).collect(),
            modes: hypotheses
                .rules
                .iter()
                .map(|(r, _)| r.mode_after(&[]))
                .collect(),
            ll: [0.0; 2],
        };
        HumanBelief {
            particles: exact.particles(&hypotheses),
            hypotheses,
            reinvigorate: 0.0,
            rng,
            exact: Some(exact),
        }
    }

    /// After the exact posterior changed: the search's particles follow it.
    fn rebuild_from_exact(&mut self) {
        if let Some(e) = &self.exact {
            self.particles = e.particles(&self.hypotheses);
        }
    }

    /// Weights every particle by the likelihood of this tick's human action under its z
    /// (`log_lik` by [`Z::index`], already tempered).
    pub fn observe(&mut self, log_lik: [f64; 2], history: &[InteractionEvents]) {
        if let Some(e) = &mut self.exact {
            if log_lik.iter().all(|l| l.is_finite()) {
                e.ll = [e.ll[0] + log_lik[0], e.ll[1] + log_lik[1]];
                let top = e.ll[0].max(e.ll[1]);
                e.ll = e.ll.map(|l| l - top);
            }
            return self.rebuild_from_exact();
        }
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
        if let Some(e) = &mut self.exact {
            // The interaction just ended: each rule's weight times how well its prescribed role
            // explained that interaction's evidence; then each rule's role for the next one.
            let slip = self.hypotheses.slip;
            let lz = e.ll.map(f64::exp);
            for (((rule, _), lw), mode) in self
                .hypotheses
                .rules
                .iter()
                .zip(e.log_w.iter_mut())
                .zip(e.modes.iter_mut())
            {
                let pz = g_s(
                    Phi {
                        rule: *rule,
                        mode: *mode,
                    },
                    slip,
                );
                *lw += (pz[0] * lz[0] + pz[1] * lz[1]).ln();
                *mode = rule.mode_after(history);
            }
            let top = e.log_w.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            e.log_w.iter_mut().for_each(|w| *w -= top);
            e.ll = [0.0; 2];
            return self.rebuild_from_exact();
        }
        let h = self.hypotheses.clone();
        let slip = h.slip;
        self.particles.update_with(
            |y, rng| {
                let phi = Phi::after(y.phi.rule, history);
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
        if let Some(e) = &self.exact {
            return e.rule_probabilities(&self.hypotheses);
        }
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

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// The exact belief's p(rule), read straight off its weights, is what its particles (the
    /// search's input) hold for each rule.
    #[test]
    fn exact_rule_probabilities_are_the_particles() {
        let mut b = HumanBelief::exact(Hypotheses::family(), SimRng::seed_from_u64(1));
        let mut history = vec![];
        for i in 0..6 {
            for t in 0..5 {
                b.observe([-0.3 * t as f64, -0.1 * (i % 3) as f64], &history);
            }
            history.push(InteractionEvents {
                index: i,
                robot_first: i % 2 == 0,
                collision: i == 4,
                lane_progress: 0.0,
                robot_ahead_at_end: i % 3 == 0,
            });
            b.next_interaction(&history);
        }
        b.observe([-1.0, 0.0], &history);
        let fast = b.rule_probabilities();
        assert_eq!(fast.len(), b.hypotheses.rules.len());
        let total: f64 = fast.iter().map(|x| x.1).sum();
        assert!((total - 1.0).abs() < 1e-12, "{total}");
        for (rule, p) in fast {
            let q = b.particles.probability(|y| y.phi.rule == rule);
            assert!(
                (p - q).abs() < 1e-12,
                "{rule}: {p} against the particles' {q}"
            );
        }
    }
}
