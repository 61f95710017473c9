//! The POMCPOW search tree as flat arrays with integer indices (POMCPOW.jl's `POMCPOWTree`).
//!
//! Two kinds of node alternate: *belief nodes* `h` (a history ending in an observation; node 0 is
//! the root) and *action nodes* `ha` (a history ending in an action). A belief node other than
//! the root carries a [`NodeBelief`]: the weighted `(s', r)` pairs that reached it, each weighted
//! by the likelihood of the node's observation.

use rand::Rng;

use crate::solver::pomdp::SimRng;

/// Index of a belief (observation) node.
pub type BeliefNode = u32;
/// Index of an action node.
pub type ActionNode = u32;

/// A belief node's weighted `(state, reward)` collection with running cumulative weights (kept
/// in their own dense array), so that a draw is a binary search: O(log n).
#[derive(Clone, Debug)]
pub struct NodeBelief<S> {
    items: Vec<(S, f64)>,
    cumulative: Vec<f64>,
}

impl<S> Default for NodeBelief<S> {
    fn default() -> Self {
        Self {
            items: Vec::new(),
            cumulative: Vec::new(),
        }
    }
}

impl<S> NodeBelief<S> {
    /// Adds `(state, reward)` with weight `w` (negative or NaN weights count as zero).
    pub fn push(&mut self, state: S, reward: f64, w: f64) {
        let w = if w > 0.0 { w.min(f64::MAX / 4.0) } else { 0.0 };
        let cumulative = self.total_weight() + w;
        self.items.push((state, reward));
        self.cumulative.push(cumulative);
    }

    pub fn total_weight(&self) -> f64 {
        self.cumulative.last().copied().unwrap_or(0.0)
    }

    pub fn len(&self) -> usize {
        self.items.len()
    }

    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }

    fn clear(&mut self) {
        self.items.clear();
        self.cumulative.clear();
    }

    /// `(state, reward, weight)` of every particle.
    pub fn iter(&self) -> impl Iterator<Item = (&S, f64, f64)> {
        let mut prev = 0.0;
        self.items
            .iter()
            .zip(&self.cumulative)
            .map(move |((s, r), &c)| {
                let w = c - prev;
                prev = c;
                (s, *r, w)
            })
    }

    /// Draws a particle in proportion to its weight; uniformly if every weight is zero (an
    /// observation density that underflowed). `None` only for an empty belief.
    pub fn sample(&self, rng: &mut SimRng) -> Option<(&S, f64)> {
        let total = self.total_weight();
        let i = if total > 0.0 {
            let u = rng.random::<f64>() * total;
            self.cumulative.partition_point(|&c| c <= u)
        } else if self.items.is_empty() {
            return None;
        } else {
            rng.random_range(0..self.items.len())
        };
        let (s, r) = &self.items[i.min(self.items.len() - 1)];
        Some((s, *r))
    }
}

/// Emptied inner arrays kept from earlier searches, so that a search allocates little.
#[derive(Clone, Debug)]
struct Pools<S> {
    ids: Vec<Vec<u32>>,
    beliefs: Vec<NodeBelief<S>>,
}

impl<S> Pools<S> {
    fn ids(&mut self) -> Vec<u32> {
        self.ids.pop().unwrap_or_default()
    }

    fn keep_ids(&mut self, v: &mut Vec<Vec<u32>>) {
        self.ids.extend(v.drain(..).map(|mut x| {
            x.clear();
            x
        }));
    }
}

/// The tree. Fields are indexed by [`BeliefNode`] or [`ActionNode`].
#[derive(Clone, Debug)]
pub struct Tree<S, A, O> {
    // belief nodes
    pub(crate) total_n: Vec<u32>,
    pub(crate) tried: Vec<Vec<ActionNode>>,
    pub(crate) o_labels: Vec<Option<O>>,
    pub(crate) beliefs: Vec<NodeBelief<S>>,
    // action nodes
    pub(crate) n: Vec<u32>,
    pub(crate) v: Vec<f64>,
    pub(crate) a_labels: Vec<A>,
    pub(crate) obs_children: Vec<Vec<BeliefNode>>,
    pub(crate) generated: Vec<Vec<BeliefNode>>,
    pools: Pools<S>,
}

impl<S, A, O> Default for Tree<S, A, O> {
    fn default() -> Self {
        let mut t = Self {
            total_n: Vec::new(),
            tried: Vec::new(),
            o_labels: Vec::new(),
            beliefs: Vec::new(),
            n: Vec::new(),
            v: Vec::new(),
            a_labels: Vec::new(),
            obs_children: Vec::new(),
            generated: Vec::new(),
            pools: Pools {
                ids: Vec::new(),
                beliefs: Vec::new(),
            },
        };
        t.push_belief_node(None, NodeBelief::default());
        t
    }
}

impl<S, A, O> Tree<S, A, O> {
    pub const ROOT: BeliefNode = 0;

    /// Empties the tree down to a fresh root, keeping the outer arrays' capacity.
    pub fn clear(&mut self) {
        self.total_n.clear();
        self.o_labels.clear();
        self.n.clear();
        self.v.clear();
        self.a_labels.clear();
        self.pools.keep_ids(&mut self.tried);
        self.pools.keep_ids(&mut self.obs_children);
        self.pools.keep_ids(&mut self.generated);
        self.pools
            .beliefs
            .extend(self.beliefs.drain(..).map(|mut b| {
                b.clear();
                b
            }));
        self.push_belief_node(None, NodeBelief::default());
    }

    /// A new belief node; its belief (from [`Self::new_belief`]) already holds its first particle.
    pub(crate) fn push_belief_node(&mut self, o: Option<O>, belief: NodeBelief<S>) -> BeliefNode {
        self.total_n.push(0);
        let tried = self.pools.ids();
        self.tried.push(tried);
        self.o_labels.push(o);
        self.beliefs.push(belief);
        (self.total_n.len() - 1) as BeliefNode
    }

    pub(crate) fn push_action_node(
        &mut self,
        h: BeliefNode,
        a: A,
        init_n: u32,
        init_q: f64,
    ) -> ActionNode {
        let ha = self.n.len() as ActionNode;
        self.n.push(init_n);
        self.v.push(init_q);
        self.a_labels.push(a);
        let (c, g) = (self.pools.ids(), self.pools.ids());
        self.obs_children.push(c);
        self.generated.push(g);
        self.tried[h as usize].push(ha);
        ha
    }

    /// An empty node belief, reusing memory from earlier searches.
    pub(crate) fn new_belief(&mut self) -> NodeBelief<S> {
        self.pools.beliefs.pop().unwrap_or_default()
    }

    pub fn n_belief_nodes(&self) -> usize {
        self.total_n.len()
    }

    pub fn n_action_nodes(&self) -> usize {
        self.n.len()
    }

    /// Visits of belief node `h` (N in the widening rule).
    pub fn belief_visits(&self, h: BeliefNode) -> u32 {
        self.total_n[h as usize]
    }

    /// The action children of belief node `h`, in the order they were added.
    pub fn children(&self, h: BeliefNode) -> &[ActionNode] {
        &self.tried[h as usize]
    }

    /// The observation of belief node `h` (`None` for the root).
    pub fn obs(&self, h: BeliefNode) -> Option<&O> {
        self.o_labels[h as usize].as_ref()
    }

    /// The particles of belief node `h` (empty for the root, whose belief is the search's input).
    pub fn belief(&self, h: BeliefNode) -> &NodeBelief<S> {
        &self.beliefs[h as usize]
    }

    pub fn action(&self, ha: ActionNode) -> &A {
        &self.a_labels[ha as usize]
    }

    pub fn visits(&self, ha: ActionNode) -> u32 {
        self.n[ha as usize]
    }

    pub fn q(&self, ha: ActionNode) -> f64 {
        self.v[ha as usize]
    }

    /// The distinct observation children of action node `ha`.
    pub fn obs_children(&self, ha: ActionNode) -> &[BeliefNode] {
        &self.obs_children[ha as usize]
    }
}
