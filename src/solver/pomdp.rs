//! Generative models for POMDPs and MOMDPs (observed part kept apart from the latent part).
//!
//! The solver (`crate::solver`) and the particle belief (`super::belief`) only ever *sample* a
//! model, the way POMDPs.jl's `@gen(:sp, :o, :r)` does, and ask for the likelihood of an
//! observation. Nothing needs transition or observation matrices, so the same code plans over
//! Tiger's two states, SimpleLightDark's integers, or a driving state with a latent human type.
//!
//! * [`Pomdp`]: the generative model `(s, a) -> (s', o, r)` with [`Pomdp::obs_weight`] giving
//!   `p(o | s, a, s')` (a probability for discrete observations, a density for continuous ones).
//! * [`FiniteActions`]: a problem whose action set is a short list (needed by the default action
//!   generator and by random rollouts; continuous problems plug in their own generator instead).
//! * [`Momdp`]: a mixed-observability model whose state is `(x, y)` with `x` observed and `y`
//!   latent (the paper's augmented state with x = s and y = (z, phi), eqs. I5-I6). Beliefs only
//!   hold particles over `y`; [`AsPomdp`] turns a MOMDP into a POMDP over the full state so that
//!   the solver can search it.
//!
//! Randomness always comes from a caller-supplied [`SimRng`] so that a run is a pure function of
//! its seed.

use rand_chacha::ChaCha8Rng;

/// The one random number generator of the core: explicitly seeded, reproducible across machines.
pub type SimRng = ChaCha8Rng;

/// One sampled transition: the next state, the observation emitted on arriving there, and the
/// reward of the transition.
#[derive(Clone, Debug, PartialEq)]
pub struct Step<S, O> {
    pub next: S,
    pub obs: O,
    pub reward: f64,
}

/// A POMDP given as a generative model.
///
/// Contract (what the solver and the belief rely on):
/// * [`generate`](Pomdp::generate) draws `(s', o, r)` from `T(s' | s, a) Z(o | a, s')` using only
///   `rng` for randomness (same rng state, same result). It is never called on a terminal `s`.
/// * [`obs_weight`](Pomdp::obs_weight) returns `p(o | s, a, s')`, finite and `>= 0`. It must be
///   consistent with `generate` (POMCPOW weights the particles of a belief node with it, and the
///   particle filter weights its particles with it). Zero means "impossible"; a density may be
///   larger than one.
/// * [`is_terminal`](Pomdp::is_terminal): no reward is collected after a terminal state.
/// * [`discount`](Pomdp::discount) in `(0, 1]`; with 1 the solver needs an explicit max depth.
///
/// `Action` and `Obs` compare with `PartialEq` so that the solver can merge repeated actions and
/// repeated observations in its tree (the checks can be switched off for continuous spaces,
/// where repeats never happen and comparing is wasted work).
pub trait Pomdp {
    type State: Clone;
    type Action: Clone + PartialEq;
    type Obs: Clone + PartialEq;

    /// Sample `(s', o, r)` from state `s` under action `a`.
    fn generate(
        &self,
        s: &Self::State,
        a: &Self::Action,
        rng: &mut SimRng,
    ) -> Step<Self::State, Self::Obs>;

    /// Sample only `(s', r)`. Override when drawing the observation costs something; the default
    /// calls [`generate`](Pomdp::generate) and drops the observation. Used for rollouts, the
    /// particle filter and POMCPOW's steps that cannot widen on observations.
    fn transition(
        &self,
        s: &Self::State,
        a: &Self::Action,
        rng: &mut SimRng,
    ) -> (Self::State, f64) {
        let step = self.generate(s, a, rng);
        (step.next, step.reward)
    }

    /// The likelihood `p(o | s, a, s')` of observing `o` after the transition `s -a-> s'`.
    fn obs_weight(&self, s: &Self::State, a: &Self::Action, sp: &Self::State, o: &Self::Obs)
    -> f64;

    /// Whether `s` ends the episode.
    fn is_terminal(&self, s: &Self::State) -> bool;

    /// The discount factor gamma.
    fn discount(&self) -> f64;

    /// Whether POMCPOW may merge a node's equal particles ([`same_particle`](Pomdp::same_particle)).
    /// Off by default, so a continuous problem (where particles never repeat) pays nothing for
    /// the check and its results stay what they were.
    fn merges_particles(&self) -> bool {
        false
    }

    /// Whether two states are one particle: a node's particle `(s, r)` pushed onto an equal one
    /// (equal state and `==` reward) adds its weight to it instead of making a new entry, which
    /// leaves the distribution drawn from unchanged. Only asked when
    /// [`merges_particles`](Pomdp::merges_particles) is true; worth it for a few discrete
    /// states (Tiger's belief nodes hold a handful of distinct `(s', r)`, one per visit
    /// otherwise).
    fn same_particle(&self, _a: &Self::State, _b: &Self::State) -> bool {
        false
    }
}

/// A problem with a finite, state-independent list of actions.
pub trait FiniteActions: Pomdp {
    fn actions(&self) -> &[Self::Action];
}

/// A reference to a model is a model: lets a planner borrow a problem it does not own.
impl<P: Pomdp + ?Sized> Pomdp for &P {
    type State = P::State;
    type Action = P::Action;
    type Obs = P::Obs;

    fn generate(
        &self,
        s: &Self::State,
        a: &Self::Action,
        rng: &mut SimRng,
    ) -> Step<Self::State, Self::Obs> {
        (**self).generate(s, a, rng)
    }
    fn transition(
        &self,
        s: &Self::State,
        a: &Self::Action,
        rng: &mut SimRng,
    ) -> (Self::State, f64) {
        (**self).transition(s, a, rng)
    }
    fn obs_weight(
        &self,
        s: &Self::State,
        a: &Self::Action,
        sp: &Self::State,
        o: &Self::Obs,
    ) -> f64 {
        (**self).obs_weight(s, a, sp, o)
    }
    fn is_terminal(&self, s: &Self::State) -> bool {
        (**self).is_terminal(s)
    }
    fn discount(&self) -> f64 {
        (**self).discount()
    }
    fn merges_particles(&self) -> bool {
        (**self).merges_particles()
    }
    fn same_particle(&self, a: &Self::State, b: &Self::State) -> bool {
        (**self).same_particle(a, b)
    }
}

impl<P: FiniteActions + ?Sized> FiniteActions for &P {
    fn actions(&self) -> &[Self::Action] {
        (**self).actions()
    }
}

/// The state of a MOMDP: `x` is observed (the driving state s), `y` is latent (the human's
/// (z, phi)). Eq. I5-I6 of the paper write it x = (s, z, phi).
#[derive(Clone, Debug, PartialEq)]
pub struct MomdpState<X, Y> {
    pub x: X,
    pub y: Y,
}

/// One sampled MOMDP transition.
#[derive(Clone, Debug, PartialEq)]
pub struct MomdpStep<X, Y, O> {
    pub x: X,
    pub y: Y,
    pub obs: O,
    pub reward: f64,
}

/// A mixed-observability MDP: the state is `(x, y)` with `x` seen exactly after every step and
/// `y` hidden.
///
/// Contract:
/// * [`generate`](Momdp::generate) samples `(x', y', o, r)` (for planning).
/// * [`latent_transition`](Momdp::latent_transition) samples `y'` given that `x'` *was observed*
///   (for the belief update: g_s and g_l of the paper may depend on how the step or the
///   interaction turned out, which is then known).
/// * [`obs_weight`](Momdp::obs_weight) is the likelihood `p(x', o | x, y, a, y')` of what was
///   seen. For a human whose action is part of `x'`, this is the human model's likelihood of that
///   action under the hypothesis `y` (e.g. a Boltzmann density), not a 0/1 delta, so that the
///   tree's and the filter's particles keep usable weights.
/// * The solver plans over the full state through [`AsPomdp`], whose observation is `Obs`; for
///   the tree to keep different `x'` apart, `Obs` should carry what the robot observes of `x'`.
pub trait Momdp {
    type Observed: Clone;
    type Latent: Clone;
    type Action: Clone + PartialEq;
    type Obs: Clone + PartialEq;

    fn generate(
        &self,
        x: &Self::Observed,
        y: &Self::Latent,
        a: &Self::Action,
        rng: &mut SimRng,
    ) -> MomdpStep<Self::Observed, Self::Latent, Self::Obs>;

    fn latent_transition(
        &self,
        x: &Self::Observed,
        y: &Self::Latent,
        a: &Self::Action,
        x_next: &Self::Observed,
        rng: &mut SimRng,
    ) -> Self::Latent;

    #[allow(clippy::too_many_arguments)]
    fn obs_weight(
        &self,
        x: &Self::Observed,
        y: &Self::Latent,
        a: &Self::Action,
        x_next: &Self::Observed,
        y_next: &Self::Latent,
        o: &Self::Obs,
    ) -> f64;

    fn is_terminal(&self, x: &Self::Observed, y: &Self::Latent) -> bool;

    fn discount(&self) -> f64;
}

/// A MOMDP seen as a POMDP over `MomdpState { x, y }`, for the solver.
#[derive(Clone, Debug)]
pub struct AsPomdp<M>(pub M);

impl<M: Momdp> Pomdp for AsPomdp<M> {
    type State = MomdpState<M::Observed, M::Latent>;
    type Action = M::Action;
    type Obs = M::Obs;

    fn generate(
        &self,
        s: &Self::State,
        a: &Self::Action,
        rng: &mut SimRng,
    ) -> Step<Self::State, Self::Obs> {
        let step = self.0.generate(&s.x, &s.y, a, rng);
        Step {
            next: MomdpState {
                x: step.x,
                y: step.y,
            },
            obs: step.obs,
            reward: step.reward,
        }
    }

    fn obs_weight(
        &self,
        s: &Self::State,
        a: &Self::Action,
        sp: &Self::State,
        o: &Self::Obs,
    ) -> f64 {
        self.0.obs_weight(&s.x, &s.y, a, &sp.x, &sp.y, o)
    }

    fn is_terminal(&self, s: &Self::State) -> bool {
        self.0.is_terminal(&s.x, &s.y)
    }

    fn discount(&self) -> f64 {
        self.0.discount()
    }
}
