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

/// Particles per block of [`NodeBelief`]'s two-level search: one block's cumulative weights are
/// eight cache lines, scanned without a branch.
const BLOCK: usize = 64;

/// A belief node's weighted `(state, reward)` collection with running cumulative weights (kept
/// in their own dense array), so that a draw is a search: O(log n).
///
/// Every visit of a node adds a particle, so the beliefs near the root hold tens of thousands,
/// and a plain binary search over them was two thirds of a 100 000-query Tiger search (a cache
/// miss per halving). The search is in two levels instead: a binary search over the last
/// cumulative weight of each full block of [`BLOCK`] particles (small enough to stay in cache),
/// then a count within the one block. It finds the same index as a binary search of the whole
/// array (the weights are monotone), so results are bit for bit those of the plain search.
#[derive(Clone, Debug)]
pub struct NodeBelief<S> {
    items: Vec<(S, f64)>,
    cumulative: Vec<f64>,
    /// `cumulative[k * BLOCK + BLOCK - 1]` for every full block `k`.
    block_ends: Vec<f64>,
}

impl<S> Default for NodeBelief<S> {
    fn default() -> Self {
        Self {
            items: Vec::new(),
            cumulative: Vec::new(),
            block_ends: Vec::new(),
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
        if self.cumulative.len().is_multiple_of(BLOCK) {
            self.block_ends.push(cumulative);
        }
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
        self.block_ends.clear();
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
            self.first_above(u)
        } else if self.items.is_empty() {
            return None;
        } else {
            rng.random_range(0..self.items.len())
        };
        let (s, r) = &self.items[i.min(self.items.len() - 1)];
        Some((s, *r))
    }

    /// The first index whose cumulative weight exceeds `u` (`len` if none): the same as
    /// `cumulative.partition_point(|&c| c <= u)`, in two levels.
    fn first_above(&self, u: f64) -> usize {
        let start = self.block_ends.partition_point(|&c| c <= u) * BLOCK;
        let end = (start + BLOCK).min(self.cumulative.len());
        let below: usize = self.cumulative[start..end]
            .iter()
            .map(|&c| usize::from(c <= u))
            .sum();
        start + below
    }
}

/// The most elements an emptied inner array may keep allocated in the pools. A pooled array goes
/// to whichever node asks next, so without a cap every pooled array ratchets up to the largest
/// node it ever served: a 100 000-query Tiger search, whose tree holds about 25 MB, grew the
/// process to 2 GB and spent a sixth of its time in page faults.
const POOL_MAX_CAPACITY: usize = 64;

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
        self.ids.extend(
            v.drain(..)
                .filter(|x| x.capacity() <= POOL_MAX_CAPACITY)
                .map(|mut x| {
                    x.clear();
                    x
                }),
        );
    }

    fn keep_beliefs(&mut self, v: &mut Vec<NodeBelief<S>>) {
        self.beliefs.extend(
            v.drain(..)
                .filter(|b| b.items.capacity() <= POOL_MAX_CAPACITY)
                .map(|mut b| {
                    b.clear();
                    b
                }),
        );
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
        self.pools.keep_beliefs(&mut self.beliefs);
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

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// A node that grew large in one search does not keep its memory for the next: the pools only
    /// keep small arrays (issue 24: without the cap a Tiger run grew to 2 GB).
    #[test]
    fn clearing_the_tree_frees_large_node_arrays() {
        let mut tree: Tree<u8, u8, u8> = Tree::default();
        let mut small = tree.new_belief();
        small.push(1, 0.0, 1.0);
        let mut big = tree.new_belief();
        for _ in 0..10 * POOL_MAX_CAPACITY {
            big.push(2, 0.0, 1.0);
        }
        let (hs, hb) = (
            tree.push_belief_node(Some(1), small),
            tree.push_belief_node(Some(2), big),
        );
        let ha = tree.push_action_node(hs, 0, 0, 0.0);
        tree.generated[ha as usize].extend(std::iter::repeat_n(hb, 10 * POOL_MAX_CAPACITY));
        tree.clear();
        assert_eq!(
            tree.pools.beliefs.len(),
            2,
            "the root's and the small belief are kept"
        );
        assert!(
            tree.pools
                .beliefs
                .iter()
                .all(|b| b.items.capacity() <= POOL_MAX_CAPACITY)
        );
        assert!(
            tree.pools
                .ids
                .iter()
                .all(|v| v.capacity() <= POOL_MAX_CAPACITY)
        );
        assert_eq!(tree.n_belief_nodes(), 1, "a fresh root");
    }

    proptest! {
        /// The two-level search finds what a binary search of the whole array finds, for any
        /// weights (zeros make runs of equal cumulative weights) and any draw, including draws at
        /// and past the total.
        #[test]
        fn two_level_search_is_the_plain_binary_search(
            weights in prop::collection::vec(prop_oneof![Just(0.0), 0.0..10.0f64], 1..400),
            fractions in prop::collection::vec(0.0..1.2f64, 1..50),
        ) {
            let mut b = NodeBelief::default();
            for (i, &w) in weights.iter().enumerate() {
                b.push(i, 0.0, w);
            }
            let total = b.total_weight();
            let exact: Vec<f64> = b.cumulative.to_vec();
            for f in fractions {
                let u = f * total;
                prop_assert_eq!(b.first_above(u), exact.partition_point(|&c| c <= u));
            }
            for &c in &exact {
                prop_assert_eq!(b.first_above(c), exact.partition_point(|&x| x <= c));
            }
        }
    }
}
