//! Unified's broad family of long-term dynamics g_l for simulation 2, and the exact Bayesian
//! belief over it (issue 27 item 2).
//!
//! The hand-picked grid ([`super::model::ToyModel::unified_rules`]: windows 4/6/8, evasive for
//! 1-6) held the shipped humans and few others. The family holds every window m up to
//! [`MAX_WINDOW`], every threshold k below it, every evasion length up to [`MAX_CALM`] (0: the
//! human never returns), several rates of random switches, and "never adapts"; exploited humans
//! go to an unknown other rule (each other rule equally likely, so a human with a fixed evasive
//! rule is covered in the support, though not as a member of its own).
//!
//! **Why exact, not particles.** With particles over 4 000 rules, a rule not drawn at the start
//! can only be found by rejuvenation (the issue suggests MCMC moves over the rule's parameters
//! given the history). But given the rule, g_l is a small hidden Markov model: the successes
//! are observed, so the human's memory is fixed by how long ago it last forgot, and the hidden
//! state is only (phi, the rule to return to, interactions since it last forgot), at most 260
//! values. So the belief keeps, for every rule of the family, the forward probabilities
//! (alpha) of those states: p(rule, state | history) exactly, for every member at every
//! interaction. A rule with little prior weight is found as soon as the history favours it,
//! with nothing left to the luck of a draw.

use super::adaptation::{AdaptState, Adaptation, OnExploited};
use rand::Rng;

/// The longest memory (m) in the family.
pub const MAX_WINDOW: usize = 12;
/// The longest evasion (calm) in the family; 0 (never returns) is in it too.
pub const MAX_CALM: usize = 12;
/// Chances per interaction of a switch no rule explains, one hypothesis each.
pub const RANDOM_SWITCH: [f64; 4] = [0.0, 0.02, 0.05, 0.1];
/// Prior probability that the human never adapts (split over [`RANDOM_SWITCH`]).
pub const P_NEVER: f64 = 0.05;

/// Values of "interactions since the human last forgot" that matter: the memory holds at most
/// `MAX_WINDOW` of them and an evasion lasts at most `MAX_CALM`.
const SINCE: usize = if MAX_WINDOW > MAX_CALM {
    MAX_WINDOW
} else {
    MAX_CALM
} + 1;

/// The family's rules with their prior probabilities.
#[derive(Clone, Debug)]
pub struct Family {
    pub rules: Vec<Adaptation>,
    pub prior: Vec<f64>,
}

impl Family {
    /// The broad family. Prior: never adapts with [`P_NEVER`]; otherwise the window uniform on
    /// 1..=12, the threshold uniform below it, the evasion length uniform on 0..=12 and the
    /// random-switch rate uniform over [`RANDOM_SWITCH`]. No member is favoured for being a
    /// shipped human's.
    pub fn broad() -> Family {
        let mut rules = Vec::new();
        let mut prior = Vec::new();
        let n_rs = RANDOM_SWITCH.len() as f64;
        for random_switch in RANDOM_SWITCH {
            rules.push(Adaptation {
                random_switch,
                ..Adaptation::never()
            });
            prior.push(P_NEVER / n_rs);
        }
        for window in 1..=MAX_WINDOW {
            for threshold in 0..window {
                for calm in 0..=MAX_CALM {
                    for random_switch in RANDOM_SWITCH {
                        rules.push(Adaptation {
                            window,
                            threshold,
                            on_exploited: OnExploited::AnyOther,
                            calm,
                            random_switch,
                        });
                        let p = 1.0 / MAX_WINDOW as f64 / window as f64 / (MAX_CALM + 1) as f64;
                        prior.push((1.0 - P_NEVER) * p / n_rs);
                    }
                }
            }
        }
        Family { rules, prior }
    }
}

/// p(rule, adaptation state | history) for every rule of a family, updated exactly after each
/// interaction (the forward algorithm of each rule's hidden Markov model).
#[derive(Clone, Debug)]
pub struct ExactBelief {
    rules: Vec<Adaptation>,
    n_phi: usize,
    /// Successes of past interactions, newest in bit 0 (the memory of every state is a suffix).
    outcomes: u64,
    /// Per rule, its hidden states ([`Slot`] index) with non-zero probability.
    alpha: Vec<Vec<(u16, f64)>>,
    /// p(phi) now, kept with `alpha`.
    phi: Vec<f64>,
    /// Every (rule, slot) of `alpha` with its cumulative probability, for draws.
    entries: Vec<(u16, u16)>,
    cumulative: Vec<f64>,
}

/// A hidden state as the belief stores it: phi, the rule to return to (0: none, else phi + 1)
/// and the interactions since the human last forgot.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Slot {
    phi: usize,
    home: usize,
    since: usize,
}

impl ExactBelief {
    /// The prior: each rule with its weight, phi uniform, not evasive, nothing remembered.
    pub fn new(family: &Family, n_phi: usize) -> Self {
        let total: f64 = family.prior.iter().sum();
        let alpha = family
            .prior
            .iter()
            .map(|w| {
                (0..n_phi)
                    .map(|phi| {
                        let slot = Slot {
                            phi,
                            home: 0,
                            since: 0,
                        };
                        (index(slot, n_phi) as u16, w / total / n_phi as f64)
                    })
                    .collect()
            })
            .collect();
        let mut b = ExactBelief {
            rules: family.rules.clone(),
            n_phi,
            outcomes: 0,
            alpha,
            phi: Vec::new(),
            entries: Vec::new(),
            cumulative: Vec::new(),
        };
        b.rebuild_draws();
        b
    }

    fn slots(&self) -> usize {
        self.n_phi * (self.n_phi + 1) * SINCE
    }

    /// The adaptation state a slot stands for under `rule`, given the observed successes.
    fn state(&self, slot: Slot, rule: &Adaptation) -> AdaptState {
        let remembered = slot.since.min(rule.window.clamp(1, 32));
        let mask = (1u64 << remembered) - 1;
        AdaptState {
            phi: slot.phi as u8,
            home: (slot.home > 0).then(|| (slot.home - 1) as u8),
            memory: (self.outcomes & mask) as u32,
            remembered: remembered as u8,
            evasive_for: if slot.home > 0 { slot.since as u8 } else { 0 },
        }
    }

    /// After an interaction: `likelihood[phi]` is the probability of the observed z under rule
    /// phi, `success` whether the robot succeeded (observed). Returns the predictive probability
    /// of the observation; when it is zero (nothing in the family explains it) the belief is
    /// only moved by g_l, as if every phi had explained it.
    pub fn update(&mut self, likelihood: &[f64], success: bool) -> f64 {
        let n_phi = self.n_phi;
        let mut dense = vec![0.0; self.slots()];
        let mut touched: Vec<u16> = Vec::new();
        let mut next = Vec::with_capacity(self.alpha.len());
        let mut total = 0.0;
        for (rule, alpha) in self.rules.iter().zip(&self.alpha) {
            for &(i, a) in alpha {
                let slot = slot(i as usize, n_phi);
                let w = a * likelihood.get(slot.phi).copied().unwrap_or(0.0);
                if w == 0.0 {
                    continue;
                }
                total += w;
                let state = self.state(slot, rule);
                state.for_each_outcome(rule, n_phi, success, |p, s| {
                    let j = index(slot_of(&s), n_phi);
                    if dense[j] == 0.0 {
                        touched.push(j as u16);
                    }
                    dense[j] += w * p;
                });
            }
            // Slots in index order, so that the belief does not depend on the order of g_l's
            // outcomes.
            touched.sort_unstable();
            let states: Vec<(u16, f64)> = touched
                .drain(..)
                .map(|j| (j, std::mem::take(&mut dense[j as usize])))
                .filter(|(_, a)| *a != 0.0)
                .collect();
            next.push(states);
        }
        if !(total > 0.0 && total.is_finite()) {
            let uniform = vec![1.0; n_phi];
            self.update(&uniform, success);
            return 0.0;
        }
        for states in next.iter_mut() {
            states.iter_mut().for_each(|(_, a)| *a /= total);
        }
        self.alpha = next;
        self.outcomes = (self.outcomes << 1) | success as u64;
        self.rebuild_draws();
        total
    }

    fn rebuild_draws(&mut self) {
        self.entries.clear();
        self.cumulative.clear();
        self.phi = vec![0.0; self.n_phi];
        let mut c = 0.0;
        for (r, states) in self.alpha.iter().enumerate() {
            for &(i, a) in states {
                c += a;
                self.entries.push((r as u16, i));
                self.cumulative.push(c);
                self.phi[slot(i as usize, self.n_phi).phi] += a;
            }
        }
    }

    /// A (rule index, adaptation state) drawn from the belief.
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> (usize, AdaptState) {
        let total = *self.cumulative.last().unwrap_or(&0.0);
        let u = rng.random::<f64>() * total;
        let k = self
            .cumulative
            .partition_point(|&c| c <= u)
            .min(self.entries.len().saturating_sub(1));
        let (r, i) = self.entries.get(k).copied().unwrap_or((0, 0));
        let r = r as usize;
        (r, self.state(slot(i as usize, self.n_phi), &self.rules[r]))
    }

    /// Probability that the human's rule now is `phi`.
    pub fn probability_phi(&self, phi: usize) -> f64 {
        self.phi.get(phi).copied().unwrap_or(0.0)
    }

    /// Probability of the rules `pick` selects.
    pub fn probability_rule(&self, pick: impl Fn(&Adaptation) -> bool) -> f64 {
        self.rules
            .iter()
            .zip(&self.alpha)
            .filter(|(rule, _)| pick(rule))
            .map(|(_, states)| states.iter().map(|(_, a)| a).sum::<f64>())
            .sum()
    }

    /// Non-zero (rule, state) entries: how much the belief still spreads over.
    pub fn support(&self) -> usize {
        self.entries.len()
    }
}

fn index(s: Slot, n_phi: usize) -> usize {
    (s.phi * (n_phi + 1) + s.home) * SINCE + s.since
}

fn slot(i: usize, n_phi: usize) -> Slot {
    let since = i % SINCE;
    let rest = i / SINCE;
    Slot {
        phi: rest / (n_phi + 1),
        home: rest % (n_phi + 1),
        since,
    }
}

/// The slot of a state g_l produced: its memory is the suffix of the observed successes since
/// it last forgot, so `remembered` (or, while evasive, `evasive_for`) says which.
fn slot_of(s: &AdaptState) -> Slot {
    let since = match s.home {
        Some(_) => s.evasive_for as usize,
        None => s.remembered as usize,
    };
    Slot {
        phi: s.phi as usize,
        home: s.home.map_or(0, |h| h as usize + 1),
        since: since.min(SINCE - 1),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn slots_round_trip() {
        for i in 0..4 * 5 * SINCE {
            assert_eq!(index(slot(i, 4), 4), i);
        }
    }

    #[test]
    fn the_prior_sums_to_one_and_holds_every_window_and_threshold() {
        let f = Family::broad();
        assert!((f.prior.iter().sum::<f64>() - 1.0).abs() < 1e-9);
        for m in 1..=MAX_WINDOW {
            for k in 0..m {
                assert!(f.rules.iter().any(|r| r.window == m && r.threshold == k));
            }
        }
    }

    /// The belief's states are the states g_l itself reaches: a particle run of one rule through
    /// a history gives the state frequencies the exact belief gives (up to sampling noise).
    #[test]
    fn the_exact_belief_matches_sampling_g_l() {
        let rule = Adaptation {
            window: 3,
            threshold: 1,
            on_exploited: OnExploited::AnyOther,
            calm: 2,
            random_switch: 0.1,
        };
        let family = Family {
            rules: vec![rule.clone()],
            prior: vec![1.0],
        };
        let n_phi = 4;
        let mut exact = ExactBelief::new(&family, n_phi);
        let mut rng = rand::rngs::StdRng::seed_from_u64(3);
        let mut particles: Vec<AdaptState> =
            (0..40_000).map(|i| AdaptState::new(i % n_phi)).collect();
        let successes = [true, true, false, true, true, true, false, false, true];
        for &s in &successes {
            exact.update(&[1.0; 4], s);
            for p in particles.iter_mut() {
                p.update(&rule, n_phi, s, &mut rng);
            }
        }
        for phi in 0..n_phi {
            let sampled =
                particles.iter().filter(|p| p.phi as usize == phi).count() as f64 / 40_000.0;
            assert!(
                (exact.probability_phi(phi) - sampled).abs() < 0.01,
                "phi {phi}: exact {} sampled {sampled}",
                exact.probability_phi(phi)
            );
        }
        // Draws reproduce real states: each drawn state is one some particle is in.
        for _ in 0..200 {
            let (_, s) = exact.sample(&mut rng);
            assert!(particles.contains(&s), "{s:?} is not a state g_l reaches");
        }
    }
}
