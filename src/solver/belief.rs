//! Weighted particle beliefs with Bayesian update, low-variance resampling and reinvigoration.
//!
//! [`ParticleBelief`] is a sequential importance resampling (bootstrap) filter: each particle is
//! pushed through the generative model and reweighted by the likelihood of what was observed,
//! `w_i' ∝ w_i p(o | s_i, a, s_i')`. When the effective sample size falls below a fraction of the
//! particle count, the particles are resampled with the low-variance (systematic) scheme.
//!
//! When no particle can explain the observation (every weight is zero, or the model returned
//! NaN), the belief does not divide by zero: it *reinvigorates*, replacing every particle by a
//! fresh draw from the caller's prior, and says so in the returned [`UpdateStats`]. A fraction of
//! particles can also be reinvigorated on every update so that a belief over human types stays
//! spread when the human follows none of the hypotheses (issue 6).
//!
//! [`MomdpBelief`] keeps the observed part `x` of a MOMDP state exact and holds particles only
//! over the latent part `y`.

use rand::Rng;
use serde::Serialize;

use super::pomdp::{Momdp, MomdpState, Pomdp, SimRng};

/// Something states can be drawn from: a particle set, an analytic prior, a MOMDP belief. The
/// solver's root belief is one of these.
pub trait BeliefSampler<S> {
    fn sample(&self, rng: &mut SimRng) -> S;
}

/// A closure as a [`BeliefSampler`] (e.g. a problem's initial-state distribution).
pub struct FnSampler<F>(pub F);

impl<S, F: Fn(&mut SimRng) -> S> BeliefSampler<S> for FnSampler<F> {
    fn sample(&self, rng: &mut SimRng) -> S {
        (self.0)(rng)
    }
}

/// When to resample and how much to reinvigorate.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct BeliefConfig {
    /// Resample when ESS < `resample_below_ess * n`. 1.0 resamples at every update (a plain
    /// bootstrap filter), 0.0 never resamples.
    pub resample_below_ess: f64,
    /// Fraction of particles replaced by prior draws at every update (0 = only when every
    /// particle is ruled out).
    pub reinvigorate_fraction: f64,
}

impl Default for BeliefConfig {
    fn default() -> Self {
        Self {
            resample_below_ess: 0.5,
            reinvigorate_fraction: 0.0,
        }
    }
}

/// What one update did. Never contains NaN.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct UpdateStats {
    /// Effective sample size right after reweighting (before any resampling), in `[0, n]`.
    pub ess: f64,
    /// `sum_i w_i p(o | ...)` with the previous weights normalised: the predictive probability
    /// (or density) of the observation under the belief. Zero when every particle was ruled out.
    pub obs_likelihood: f64,
    pub resampled: bool,
    /// Every particle had zero likelihood (or the model returned NaN): the belief was rebuilt
    /// from the prior.
    pub all_ruled_out: bool,
    /// How many particles were replaced by prior draws.
    pub reinvigorated: usize,
    /// Likelihoods that were NaN, negative or infinite and were treated as zero (a model bug).
    pub invalid_weights: usize,
}

/// A weighted particle set `{(s_i, w_i)}` with `sum w_i = 1`.
#[derive(Clone, Debug)]
pub struct ParticleBelief<S> {
    particles: Vec<S>,
    weights: Vec<f64>,
    cumulative: Vec<f64>,
    /// All weights equal (after resampling): draws need no search.
    uniform: bool,
    config: BeliefConfig,
}

impl<S: Clone> ParticleBelief<S> {
    /// Equally weighted particles. Errors on an empty set.
    pub fn from_particles(particles: Vec<S>, config: BeliefConfig) -> Result<Self, BeliefError> {
        if particles.is_empty() {
            return Err(BeliefError::Empty);
        }
        let w = 1.0 / particles.len() as f64;
        let weights = vec![w; particles.len()];
        let mut b = Self {
            particles,
            weights,
            cumulative: Vec::new(),
            uniform: true,
            config,
        };
        b.rebuild_cumulative();
        Ok(b)
    }

    /// Particles with the given (unnormalised, non-negative) weights; equal weights if they sum
    /// to zero. Errors on an empty set.
    pub fn from_weighted(
        particles: Vec<S>,
        weights: Vec<f64>,
        config: BeliefConfig,
    ) -> Result<Self, BeliefError> {
        let mut b = Self::from_particles(particles, config)?;
        let total: f64 = weights.iter().filter(|w| w.is_finite() && **w > 0.0).sum();
        if weights.len() == b.particles.len() && total > 0.0 {
            b.weights = weights
                .iter()
                .map(|&w| {
                    if w.is_finite() && w > 0.0 {
                        w / total
                    } else {
                        0.0
                    }
                })
                .collect();
            b.rebuild_cumulative();
        }
        Ok(b)
    }

    /// `n` draws from `prior`, equally weighted.
    pub fn from_prior(
        n: usize,
        prior: &mut dyn FnMut(&mut SimRng) -> S,
        config: BeliefConfig,
        rng: &mut SimRng,
    ) -> Result<Self, BeliefError> {
        let particles = (0..n).map(|_| prior(rng)).collect();
        Self::from_particles(particles, config)
    }

    pub fn len(&self) -> usize {
        self.particles.len()
    }

    pub fn is_empty(&self) -> bool {
        self.particles.is_empty()
    }

    pub fn particles(&self) -> &[S] {
        &self.particles
    }

    /// Normalised weights, in the order of [`particles`](Self::particles).
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    pub fn iter(&self) -> impl Iterator<Item = (&S, f64)> {
        self.particles.iter().zip(self.weights.iter().copied())
    }

    /// Effective sample size `1 / sum w_i^2` of the current weights.
    pub fn ess(&self) -> f64 {
        ess(&self.weights)
    }

    /// Probability of an event under the belief.
    pub fn probability(&self, event: impl Fn(&S) -> bool) -> f64 {
        self.iter().filter(|(s, _)| event(s)).map(|(_, w)| w).sum()
    }

    /// Expectation of a function under the belief.
    pub fn expectation(&self, f: impl Fn(&S) -> f64) -> f64 {
        self.iter().map(|(s, w)| w * f(s)).sum()
    }

    /// Bayesian update after taking `a` and observing `o` in a POMDP (bootstrap filter).
    pub fn update<P>(
        &mut self,
        pomdp: &P,
        a: &P::Action,
        o: &P::Obs,
        prior: &mut dyn FnMut(&mut SimRng) -> S,
        rng: &mut SimRng,
    ) -> UpdateStats
    where
        P: Pomdp<State = S>,
    {
        self.update_with(
            |s, rng| {
                let (sp, _) = pomdp.transition(s, a, rng);
                let w = pomdp.obs_weight(s, a, &sp, o);
                (sp, w)
            },
            prior,
            rng,
        )
    }

    /// The general update: `propagate(s_i)` returns `(s_i', likelihood_i)`; the new weight is
    /// `w_i * likelihood_i`, then normalisation, all-ruled-out handling, resampling and
    /// reinvigoration as configured.
    pub fn update_with(
        &mut self,
        mut propagate: impl FnMut(&S, &mut SimRng) -> (S, f64),
        prior: &mut dyn FnMut(&mut SimRng) -> S,
        rng: &mut SimRng,
    ) -> UpdateStats {
        let n = self.particles.len();
        let cap = f64::MAX / (n as f64 + 1.0);
        let mut stats = UpdateStats::default();
        let mut total = 0.0;
        for i in 0..n {
            let (sp, lik) = propagate(&self.particles[i], rng);
            let lik = if lik.is_finite() && lik >= 0.0 {
                lik.min(cap)
            } else {
                stats.invalid_weights += 1;
                0.0
            };
            self.particles[i] = sp;
            self.weights[i] *= lik;
            total += self.weights[i];
        }
        if !(total > 0.0 && total.is_finite()) {
            self.reinvigorate_all(prior, rng);
            stats.all_ruled_out = true;
            stats.reinvigorated = n;
            return stats;
        }
        stats.obs_likelihood = total;
        self.weights.iter_mut().for_each(|w| *w /= total);
        stats.ess = ess(&self.weights);
        if stats.ess < self.config.resample_below_ess * n as f64 {
            self.resample_low_variance(rng);
            stats.resampled = true;
        }
        stats.reinvigorated = self.reinvigorate_some(prior, rng);
        self.rebuild_cumulative();
        stats
    }

    /// Low-variance (systematic) resampling to the same number of equally weighted particles:
    /// one uniform draw, then `n` evenly spaced pointers into the cumulative weights.
    pub fn resample_low_variance(&mut self, rng: &mut SimRng) {
        let n = self.particles.len();
        let step = 1.0 / n as f64;
        let mut u = rng.random::<f64>() * step;
        let mut i = 0;
        let mut c = self.weights[0];
        let mut out = Vec::with_capacity(n);
        for _ in 0..n {
            while u > c && i + 1 < n {
                i += 1;
                c += self.weights[i];
            }
            out.push(self.particles[i].clone());
            u += step;
        }
        self.particles = out;
        self.weights.iter_mut().for_each(|w| *w = step);
        self.rebuild_cumulative();
    }

    fn reinvigorate_all(&mut self, prior: &mut dyn FnMut(&mut SimRng) -> S, rng: &mut SimRng) {
        let n = self.particles.len();
        for p in self.particles.iter_mut() {
            *p = prior(rng);
        }
        self.weights.iter_mut().for_each(|w| *w = 1.0 / n as f64);
        self.rebuild_cumulative();
    }

    /// Replace `reinvigorate_fraction * n` random particles by prior draws, each with weight
    /// `1/n`, and renormalise.
    fn reinvigorate_some(
        &mut self,
        prior: &mut dyn FnMut(&mut SimRng) -> S,
        rng: &mut SimRng,
    ) -> usize {
        let n = self.particles.len();
        let k = (self.config.reinvigorate_fraction.clamp(0.0, 1.0) * n as f64).floor() as usize;
        if k == 0 {
            return 0;
        }
        for _ in 0..k {
            let i = rng.random_range(0..n);
            self.particles[i] = prior(rng);
            self.weights[i] = 1.0 / n as f64;
        }
        let total: f64 = self.weights.iter().sum();
        self.weights.iter_mut().for_each(|w| *w /= total);
        k
    }

    fn rebuild_cumulative(&mut self) {
        let w0 = self.weights[0];
        self.uniform = self.weights.iter().all(|&w| w == w0);
        self.cumulative.clear();
        let mut c = 0.0;
        for w in &self.weights {
            c += w;
            self.cumulative.push(c);
        }
    }
}

impl<S: Clone> BeliefSampler<S> for ParticleBelief<S> {
    /// O(log n): binary search of a uniform draw in the cumulative weights.
    fn sample(&self, rng: &mut SimRng) -> S {
        if self.uniform {
            return self.particles[rng.random_range(0..self.particles.len())].clone();
        }
        let total = *self.cumulative.last().unwrap_or(&0.0);
        let u = rng.random::<f64>() * total;
        let i = self.cumulative.partition_point(|&c| c <= u);
        self.particles[i.min(self.particles.len() - 1)].clone()
    }
}

/// `1 / sum w_i^2` for normalised weights (0 for an all-zero vector, never NaN).
pub fn ess(weights: &[f64]) -> f64 {
    let total: f64 = weights.iter().sum();
    let sq: f64 = weights.iter().map(|w| w * w).sum();
    if total > 0.0 && sq > 0.0 {
        total * total / sq
    } else {
        0.0
    }
}

/// A MOMDP belief: the observed part `x` exactly, particles over the latent part `y`.
#[derive(Clone, Debug)]
pub struct MomdpBelief<X, Y> {
    pub x: X,
    pub latent: ParticleBelief<Y>,
}

impl<X: Clone, Y: Clone> MomdpBelief<X, Y> {
    /// After taking `a` from `self.x`, the robot saw `x_next` and `o`: move every latent particle
    /// with [`Momdp::latent_transition`], weight it by [`Momdp::obs_weight`], and set `x = x_next`.
    pub fn update<M>(
        &mut self,
        momdp: &M,
        a: &M::Action,
        x_next: &X,
        o: &M::Obs,
        prior: &mut dyn FnMut(&mut SimRng) -> Y,
        rng: &mut SimRng,
    ) -> UpdateStats
    where
        M: Momdp<Observed = X, Latent = Y>,
    {
        let x = &self.x;
        let stats = self.latent.update_with(
            |y, rng| {
                let yp = momdp.latent_transition(x, y, a, x_next, rng);
                let w = momdp.obs_weight(x, y, a, x_next, &yp, o);
                (yp, w)
            },
            prior,
            rng,
        );
        self.x = x_next.clone();
        stats
    }
}

impl<X: Clone, Y: Clone> BeliefSampler<MomdpState<X, Y>> for MomdpBelief<X, Y> {
    fn sample(&self, rng: &mut SimRng) -> MomdpState<X, Y> {
        MomdpState {
            x: self.x.clone(),
            y: self.latent.sample(rng),
        }
    }
}

#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum BeliefError {
    #[error("a particle belief needs at least one particle (use --particles 1 or more)")]
    Empty,
}
