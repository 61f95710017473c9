//! The value of a new leaf: random rollout, a rollout policy, or a value function (POMCPOW.jl's
//! `estimate_value`).

use rand::Rng;

use crate::solver::pomdp::{FiniteActions, Pomdp, SimRng};

/// Estimates the discounted return from state `s` with `steps` steps left in the search.
pub trait LeafEstimate<P: Pomdp> {
    fn estimate(&mut self, pomdp: &P, s: &P::State, steps: usize, rng: &mut SimRng) -> f64;
}

/// Zero for every leaf.
#[derive(Clone, Copy, Debug, Default)]
pub struct ZeroValue;

impl<P: Pomdp> LeafEstimate<P> for ZeroValue {
    fn estimate(&mut self, _: &P, _: &P::State, _: usize, _: &mut SimRng) -> f64 {
        0.0
    }
}

/// Discounted return of following `policy` for `steps` steps or until a terminal state.
pub fn rollout<P: Pomdp>(
    pomdp: &P,
    s: &P::State,
    steps: usize,
    rng: &mut SimRng,
    mut policy: impl FnMut(&P, &P::State, &mut SimRng) -> P::Action,
) -> f64 {
    let gamma = pomdp.discount();
    let mut s = s.clone();
    let (mut total, mut disc) = (0.0, 1.0);
    for _ in 0..steps {
        if pomdp.is_terminal(&s) {
            break;
        }
        let a = policy(pomdp, &s, rng);
        let (sp, r) = pomdp.transition(&s, &a, rng);
        total += disc * r;
        disc *= gamma;
        s = sp;
    }
    total
}

/// Rollout with uniformly random actions (POMCPOW.jl's default `RolloutEstimator(RandomSolver())`).
#[derive(Clone, Copy, Debug, Default)]
pub struct RandomRollout;

impl<P: FiniteActions> LeafEstimate<P> for RandomRollout {
    fn estimate(&mut self, pomdp: &P, s: &P::State, steps: usize, rng: &mut SimRng) -> f64 {
        rollout(pomdp, s, steps, rng, |p, _, rng| {
            let actions = p.actions();
            actions[rng.random_range(0..actions.len())].clone()
        })
    }
}

/// Rollout with a given policy `FnMut(&P, &State, &mut SimRng) -> Action`.
pub struct RolloutPolicy<F>(pub F);

impl<F> RolloutPolicy<F> {
    /// Fixes the closure's signature for type inference.
    pub fn new<P: Pomdp>(f: F) -> Self
    where
        F: FnMut(&P, &P::State, &mut SimRng) -> P::Action,
    {
        Self(f)
    }
}

impl<P, F> LeafEstimate<P> for RolloutPolicy<F>
where
    P: Pomdp,
    F: FnMut(&P, &P::State, &mut SimRng) -> P::Action,
{
    fn estimate(&mut self, pomdp: &P, s: &P::State, steps: usize, rng: &mut SimRng) -> f64 {
        rollout(pomdp, s, steps, rng, &mut self.0)
    }
}

/// A value function `FnMut(&P, &State, steps_left) -> f64` (e.g. the fully observable MDP's value,
/// POMCPOW.jl's `FOValue`).
pub struct ValueFunction<F>(pub F);

impl<F> ValueFunction<F> {
    /// Fixes the closure's signature for type inference.
    pub fn new<P: Pomdp>(f: F) -> Self
    where
        F: FnMut(&P, &P::State, usize) -> f64,
    {
        Self(f)
    }
}

impl<P, F> LeafEstimate<P> for ValueFunction<F>
where
    P: Pomdp,
    F: FnMut(&P, &P::State, usize) -> f64,
{
    fn estimate(&mut self, pomdp: &P, s: &P::State, steps: usize, _: &mut SimRng) -> f64 {
        (self.0)(pomdp, s, steps)
    }
}
