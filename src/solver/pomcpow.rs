//! POMCPOW (Sunberg & Kochenderfer 2018, Algorithm 1), following POMCPOW.jl's `simulate`.
//!
//! One query draws a state from the root belief and runs [`Sim::simulate`] down the tree:
//! at a belief node, progressive widening may add an action (or, without action widening, all
//! actions are added at the first visit); MaxUCB picks an action node; if that node may still
//! widen on observations (`|C(ha)| <= k_o n^alpha_o`) a fresh `(s', o, r)` is generated and `o`
//! becomes a new child (or is merged into an equal one); otherwise only `(s', r)` is sampled.
//! The sampled `s'` is added to a child belief chosen in proportion to how often each child was
//! generated, weighted by `p(o_child | s, a, s')` (added to an equal particle's weight for a
//! problem that merges particles, [`Pomdp::merges_particles`]), and the recursion continues from
//! a state drawn from that child's weighted particles. A brand-new child ends the query with the
//! leaf estimate.

use rand::Rng;
use serde::Serialize;

use super::actions::{ActionGenerator, NodeContext};
use super::clock::{Clock, WallClock};
use super::leaf::LeafEstimate;
use super::params::{FinalCriterion, Params, ParamsError};
use super::tree::{ActionNode, ActionStats, BeliefNode, Tree};
use crate::solver::belief::BeliefSampler;
use crate::solver::pomdp::{Pomdp, SimRng};

/// What one search did.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SearchStats {
    /// Tree queries run (the budget, or fewer if the deadline came first).
    pub queries: usize,
    /// Deepest belief-node level a query reached in the tree (the root is level 0; rollouts
    /// below the tree are not counted).
    pub max_depth_reached: usize,
    /// The depth limit used: `min(max_depth, ceil(ln eps / ln gamma))`.
    pub depth_limit: usize,
    /// Steps the queries took inside the tree (belief nodes passed through, the root included;
    /// rollouts and leaf estimates not counted). Per query it grows with the budget, as the
    /// tree deepens: a fair cost figure is per tree step, not only per query.
    pub tree_steps: usize,
    /// Seconds of search by the planner's clock.
    pub search_time: f64,
    pub belief_nodes: usize,
    pub action_nodes: usize,
}

/// One child of the root: the action, its visit count and its Q estimate.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RootAction<A> {
    pub action: A,
    pub visits: u32,
    pub q: f64,
}

/// The answer of a search.
#[derive(Clone, Debug, PartialEq)]
pub struct SearchResult<A> {
    pub action: A,
    pub stats: SearchStats,
    /// Every root child in the order it was added.
    pub root: Vec<RootAction<A>>,
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum SearchError {
    #[error(transparent)]
    Params(#[from] ParamsError),
    #[error("every state drawn from the root belief is terminal: there is nothing to plan")]
    AllTerminal,
    #[error(
        "the action generator gave no actions; without action widening it must implement all_actions"
    )]
    NoActions,
}

/// The planner: a problem, the parameters, the two plug-ins and a clock. The tree is kept
/// between searches only to reuse its memory.
pub struct Pomcpow<P: Pomdp, E, G, C = WallClock> {
    pub pomdp: P,
    params: Params,
    pub leaf: E,
    pub actions: G,
    pub clock: C,
    depth_limit: usize,
    tree: Tree<P::State, P::Action, P::Obs>,
}

impl<P, E, G> Pomcpow<P, E, G, WallClock>
where
    P: Pomdp,
    E: LeafEstimate<P>,
    G: ActionGenerator<P>,
{
    /// Checks the parameters against the problem's discount.
    pub fn new(pomdp: P, params: Params, leaf: E, actions: G) -> Result<Self, ParamsError> {
        params.validate()?;
        let depth_limit = params.effective_depth(pomdp.discount())?;
        Ok(Self {
            pomdp,
            params,
            leaf,
            actions,
            clock: WallClock::default(),
            depth_limit,
            tree: Tree::default(),
        })
    }
}

impl<P, E, G, C> Pomcpow<P, E, G, C>
where
    P: Pomdp,
    E: LeafEstimate<P>,
    G: ActionGenerator<P>,
    C: Clock,
{
    /// The same planner reading time from `clock` (e.g. a [`TickClock`](super::clock::TickClock)).
    pub fn with_clock<C2: Clock>(self, clock: C2) -> Pomcpow<P, E, G, C2> {
        Pomcpow {
            pomdp: self.pomdp,
            params: self.params,
            leaf: self.leaf,
            actions: self.actions,
            clock,
            depth_limit: self.depth_limit,
            tree: self.tree,
        }
    }

    pub fn params(&self) -> &Params {
        &self.params
    }

    /// The tree of the last search.
    pub fn tree(&self) -> &Tree<P::State, P::Action, P::Obs> {
        &self.tree
    }

    /// Plans from `belief` with a fresh tree. All randomness comes from `rng`, so with a query
    /// budget the action and statistics (except the time) are a function of the rng state.
    pub fn search(
        &mut self,
        belief: &dyn BeliefSampler<P::State>,
        rng: &mut SimRng,
    ) -> Result<SearchResult<P::Action>, SearchError> {
        self.tree.clear();
        let mut sim = Sim {
            pomdp: &self.pomdp,
            params: &self.params,
            leaf: &mut self.leaf,
            actions: &mut self.actions,
            tree: &mut self.tree,
            root_belief: belief,
            gamma: self.pomdp.discount(),
            max_level: 0,
            tree_steps: 0,
            no_actions: false,
            merge: self.pomdp.merges_particles(),
        };
        let t0 = self.clock.now();
        let mut queries = 0;
        let mut all_terminal = true;
        while queries < self.params.tree_queries {
            queries += 1;
            let s = belief.sample(rng);
            if !sim.pomdp.is_terminal(&s) {
                all_terminal = false;
                sim.simulate(
                    Tree::<P::State, P::Action, P::Obs>::ROOT,
                    s,
                    self.depth_limit,
                    0,
                    rng,
                );
                if sim.no_actions {
                    return Err(SearchError::NoActions);
                }
            }
            if let Some(limit) = self.params.max_time
                && self.clock.now() - t0 >= limit
            {
                break;
            }
        }
        let search_time = self.clock.now() - t0;
        if all_terminal {
            return Err(SearchError::AllTerminal);
        }
        let (max_level, tree_steps) = (sim.max_level, sim.tree_steps);
        let best =
            select_final(&self.tree, self.params.final_criterion).ok_or(SearchError::NoActions)?;
        let root = self
            .tree
            .children(Tree::<P::State, P::Action, P::Obs>::ROOT)
            .iter()
            .map(|&ha| RootAction {
                action: self.tree.action(ha).clone(),
                visits: self.tree.visits(ha),
                q: self.tree.q(ha),
            })
            .collect();
        Ok(SearchResult {
            action: self.tree.action(best).clone(),
            stats: SearchStats {
                queries,
                max_depth_reached: max_level,
                depth_limit: self.depth_limit,
                tree_steps,
                search_time,
                belief_nodes: self.tree.n_belief_nodes(),
                action_nodes: self.tree.n_action_nodes(),
            },
            root,
        })
    }
}

/// The state of one search, with the planner's fields borrowed apart.
struct Sim<'a, P: Pomdp, E, G> {
    pomdp: &'a P,
    params: &'a Params,
    leaf: &'a mut E,
    actions: &'a mut G,
    tree: &'a mut Tree<P::State, P::Action, P::Obs>,
    root_belief: &'a dyn BeliefSampler<P::State>,
    gamma: f64,
    max_level: usize,
    tree_steps: usize,
    no_actions: bool,
    /// [`Pomdp::merges_particles`], asked once per search.
    merge: bool,
}

impl<P, E, G> Sim<'_, P, E, G>
where
    P: Pomdp,
    E: LeafEstimate<P>,
    G: ActionGenerator<P>,
{
    /// One step of a query from belief node `h` in state `s` with `d` steps left; returns the
    /// discounted return from here.
    fn simulate(
        &mut self,
        h: BeliefNode,
        s: P::State,
        d: usize,
        level: usize,
        rng: &mut SimRng,
    ) -> f64 {
        if self.pomdp.is_terminal(&s) {
            return 0.0;
        }
        if d == 0 {
            return match self.params.leaf_at_depth_limit {
                true => self.leaf.estimate(self.pomdp, &s, 0, rng),
                false => 0.0,
            };
        }
        self.max_level = self.max_level.max(level);
        self.tree_steps += 1;
        self.expand(h, level, rng);
        if self.tree.beliefs[h as usize].tried.is_empty() {
            self.no_actions = true;
            return 0.0;
        }
        let best = select_ucb(self.tree, h, self.params.ucb, rng);
        let a = self.tree.actions[best as usize].action.clone();

        let (sp, r, new_child) = self.sample_step(best, &s, &a, rng);
        let ret = match new_child {
            Some(_) => {
                let future = if self.pomdp.is_terminal(&sp) {
                    0.0
                } else {
                    self.leaf.estimate(self.pomdp, &sp, d - 1, rng)
                };
                r + self.gamma * future
            }
            None => {
                let rec = &self.tree.actions[best as usize];
                let hao = rec.generated(rng.random_range(0..rec.generated_len()));
                let child = &mut self.tree.beliefs[hao as usize];
                let o = child
                    .obs
                    .as_ref()
                    .expect("a non-root belief node has an observation");
                let w = self.pomdp.obs_weight(&s, &a, &sp, o);
                let belief = &mut child.belief;
                if self.merge {
                    let pomdp = self.pomdp;
                    belief.push_merging(sp, r, w, |a, b| pomdp.same_particle(a, b));
                } else {
                    belief.push(sp, r, w);
                }
                let (sp, r) = belief
                    .sample(rng)
                    .map(|(s, r)| (s.clone(), r))
                    .expect("just pushed");
                r + self.gamma * self.simulate(hao, sp, d - 1, level + 1, rng)
            }
        };

        let stats = &mut self.tree.stats[best as usize];
        stats.n += 1;
        if stats.v != f64::NEG_INFINITY {
            stats.v += (ret - stats.v) / stats.n as f64;
        }
        self.tree.beliefs[h as usize].total_n += 1;
        ret
    }

    /// Samples the step from action node `ha`. While the node may widen on observations the
    /// observation is generated too and becomes a child (merged into an equal one if the
    /// repeat check is on); `Some(child)` is returned only for a child created now.
    fn sample_step(
        &mut self,
        ha: ActionNode,
        s: &P::State,
        a: &P::Action,
        rng: &mut SimRng,
    ) -> (P::State, f64, Option<BeliefNode>) {
        let i = ha as usize;
        let rec = &self.tree.actions[i];
        let n_children = rec.obs_children().len() as f64;
        let limit = widening_limit(
            self.params.k_obs,
            self.tree.stats[i].n,
            self.params.alpha_obs,
        );
        if n_children > limit && rec.generated_len() != 0 {
            let (sp, r) = self.pomdp.transition(s, a, rng);
            return (sp, r, None);
        }
        let step = self.pomdp.generate(s, a, rng);
        if self.params.check_repeat_obs {
            let beliefs = &self.tree.beliefs;
            let same = self.tree.actions[i]
                .obs_children()
                .iter()
                .copied()
                .find(|&c| beliefs[c as usize].obs.as_ref() == Some(&step.obs));
            if let Some(hao) = same {
                self.tree.push_repeated_obs(ha, hao);
                return (step.next, step.reward, None);
            }
        }
        let w = self.pomdp.obs_weight(s, a, &step.next, &step.obs);
        let mut belief = self.tree.new_belief();
        belief.push(step.next.clone(), step.reward, w);
        let hao = self.tree.push_belief_node(Some(step.obs), belief);
        self.tree.push_new_obs_child(ha, hao);
        (step.next, step.reward, Some(hao))
    }

    /// Action progressive widening, or all actions at the first visit without it.
    fn expand(&mut self, h: BeliefNode, level: usize, rng: &mut SimRng) {
        let hi = h as usize;
        let p = self.params;
        if p.action_widening {
            let limit = widening_limit(p.k_action, self.tree.beliefs[hi].total_n, p.alpha_action);
            if self.tree.beliefs[hi].tried.len() as f64 > limit {
                return;
            }
            let ctx = NodeContext {
                tree: &*self.tree,
                node: h,
                depth: level,
                root_belief: self.root_belief,
            };
            let a = self.actions.next_action(self.pomdp, &ctx, rng);
            let repeated = p.check_repeat_act
                && self
                    .tree
                    .children(h)
                    .iter()
                    .any(|&c| self.tree.actions[c as usize].action == a);
            if !repeated {
                self.tree.push_action_node(h, a, p.init_n, p.init_q);
            }
        } else if self.tree.beliefs[hi].tried.is_empty() {
            let ctx = NodeContext {
                tree: &*self.tree,
                node: h,
                depth: level,
                root_belief: self.root_belief,
            };
            let mut all = Vec::new();
            self.actions.all_actions(self.pomdp, &ctx, &mut all);
            for a in all {
                self.tree.push_action_node(h, a, p.init_n, p.init_q);
            }
        }
    }
}

/// `k n^alpha`, the most children a node with `n` visits may have (the common alphas without
/// `powf`, which is a measurable part of a Tiger query).
fn widening_limit(k: f64, n: u32, alpha: f64) -> f64 {
    let n = n as f64;
    k * if alpha == 0.5 {
        n.sqrt()
    } else if alpha == 1.0 {
        n
    } else if alpha == 0.0 {
        1.0
    } else {
        n.powf(alpha)
    }
}

/// MaxUCB: `Q + c sqrt(ln N / n)`; an unvisited child is tried first once N > 1; ties are broken
/// uniformly at random (reservoir sampling, so no allocation).
fn select_ucb<S, A, O>(
    tree: &Tree<S, A, O>,
    h: BeliefNode,
    c: f64,
    rng: &mut SimRng,
) -> ActionNode {
    let node = &tree.beliefs[h as usize];
    let children = node.tried.as_slice();
    let ltn = (node.total_n as f64).ln();
    let mut best = children[0];
    let mut best_val = f64::NEG_INFINITY;
    let mut ties = 0u32;
    for &ha in children {
        let ActionStats { n, v } = tree.stats[ha as usize];
        let val = if n == 0 {
            if ltn <= 0.0 || c == 0.0 {
                v
            } else {
                f64::INFINITY
            }
        } else {
            v + c * (ltn.max(0.0) / n as f64).sqrt()
        };
        if val > best_val {
            best = ha;
            best_val = val;
            ties = 1;
        } else if val == best_val {
            ties += 1;
            if rng.random_range(0..ties) == 0 {
                best = ha;
            }
        }
    }
    best
}

/// The action to take. Unvisited children are passed over (their Q is only the initial value)
/// unless no child was visited. `None` for a root without children.
fn select_final<S, A, O>(tree: &Tree<S, A, O>, criterion: FinalCriterion) -> Option<ActionNode> {
    let children = tree.children(Tree::<S, A, O>::ROOT);
    let any_visited = children.iter().any(|&ha| tree.visits(ha) > 0);
    let candidates = children
        .iter()
        .copied()
        .filter(|&ha| !any_visited || tree.visits(ha) > 0);
    let key = |ha: ActionNode| match criterion {
        FinalCriterion::MaxQ => (tree.q(ha), 0.0),
        FinalCriterion::MaxVisits => (tree.visits(ha) as f64, tree.q(ha)),
    };
    candidates.reduce(|best, ha| if key(ha) >= key(best) { ha } else { best })
}
