//! Where new actions come from: the pluggable action generator of POMCPOW (POMCPOW.jl's
//! `next_action`). Continuous-action problems (driving controls, the simulation-2 toys) supply
//! their own generator; finite problems use [`RandomAction`].

use rand::Rng;

use super::tree::{BeliefNode, NodeBelief, Tree};
use crate::solver::belief::BeliefSampler;
use crate::solver::pomdp::{FiniteActions, Pomdp, SimRng};

/// What a generator may look at when it proposes an action at a belief node.
pub struct NodeContext<'a, S, A, O> {
    pub tree: &'a Tree<S, A, O>,
    pub node: BeliefNode,
    /// Steps from the root (0 at the root).
    pub depth: usize,
    /// The search's input belief (used at the root, whose node belief is empty).
    pub root_belief: &'a dyn BeliefSampler<S>,
}

impl<S: Clone, A, O> NodeContext<'_, S, A, O> {
    pub fn is_root(&self) -> bool {
        self.node == Tree::<S, A, O>::ROOT
    }

    /// Actions already tried at this node.
    pub fn tried_actions(&self) -> impl Iterator<Item = &A> {
        self.tree
            .children(self.node)
            .iter()
            .map(|&ha| self.tree.action(ha))
    }

    /// The node's weighted particles (`None` at the root: use [`Self::sample_state`]).
    pub fn particles(&self) -> Option<&NodeBelief<S>> {
        (!self.is_root()).then(|| self.tree.belief(self.node))
    }

    /// A state drawn from the node's belief (the root belief at the root).
    pub fn sample_state(&self, rng: &mut SimRng) -> S {
        match self.particles().and_then(|b| b.sample(rng)) {
            Some((s, _)) => s.clone(),
            None => self.root_belief.sample(rng),
        }
    }
}

/// Shorthand for a context over a problem's types.
pub type Context<'a, P> =
    NodeContext<'a, <P as Pomdp>::State, <P as Pomdp>::Action, <P as Pomdp>::Obs>;

/// Proposes actions for the tree.
pub trait ActionGenerator<P: Pomdp> {
    /// With action widening: one new candidate action at this node (it may equal a tried one;
    /// with `check_repeat_act` the solver then adds nothing).
    fn next_action(&mut self, pomdp: &P, node: &Context<'_, P>, rng: &mut SimRng) -> P::Action;

    /// Without action widening: every action to expand at the node's first visit. The default
    /// gives none, which makes the search return [`SearchError::NoActions`](super::SearchError).
    fn all_actions(&mut self, pomdp: &P, node: &Context<'_, P>, out: &mut Vec<P::Action>) {
        let _ = (pomdp, node, out);
    }
}

/// Uniformly random actions from a finite list (POMCPOW.jl's `RandomActionGenerator`).
#[derive(Clone, Copy, Debug, Default)]
pub struct RandomAction;

impl<P: FiniteActions> ActionGenerator<P> for RandomAction {
    fn next_action(&mut self, pomdp: &P, _node: &Context<'_, P>, rng: &mut SimRng) -> P::Action {
        let actions = pomdp.actions();
        actions[rng.random_range(0..actions.len())].clone()
    }

    fn all_actions(&mut self, pomdp: &P, _node: &Context<'_, P>, out: &mut Vec<P::Action>) {
        out.extend_from_slice(pomdp.actions());
    }
}

/// A closure as an action generator, for widening only:
/// `FnActions::new(|pomdp: &MyProblem, node, rng| sample_control(rng))`.
pub struct FnActions<F>(pub F);

impl<F> FnActions<F> {
    /// Use this rather than the tuple constructor: it tells the compiler the closure's full
    /// signature (a context of any lifetime), which it cannot infer from `FnActions(..)` alone.
    pub fn new<P: Pomdp>(f: F) -> Self
    where
        F: FnMut(&P, &Context<'_, P>, &mut SimRng) -> P::Action,
    {
        Self(f)
    }
}

impl<P, F> ActionGenerator<P> for FnActions<F>
where
    P: Pomdp,
    F: FnMut(&P, &Context<'_, P>, &mut SimRng) -> P::Action,
{
    fn next_action(&mut self, pomdp: &P, node: &Context<'_, P>, rng: &mut SimRng) -> P::Action {
        (self.0)(pomdp, node, rng)
    }
}
