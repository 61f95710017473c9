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

/// The most entries a belief scans for an equal particle in [`NodeBelief::push_merging`]; past
/// that it appends. Bounds the scan for a problem that merges but has many distinct particles.
const MERGE_MAX: usize = 8;
const _: () = assert!(
    MERGE_MAX < BLOCK,
    "a merge updates cumulative weights, not block ends"
);

/// A belief node's weighted `(state, reward)` collection with running cumulative weights (kept
/// in their own dense array), so that a draw is a search: O(log n).
///
/// An entry is one particle, or with [`push_merging`](Self::push_merging) (problems with a few
/// discrete states, such as Tiger) all the equal particles pushed while the node had at most
/// [`MERGE_MAX`] entries, with their weights summed.
///
/// Without merging every visit of a node adds a particle, so the beliefs near the root hold
/// tens of thousands, and a plain binary search over them was two thirds of a 100 000-query
/// Tiger search (a cache miss per halving). The search is in two levels instead: a binary
/// search over the last cumulative weight of each full block of [`BLOCK`] particles (small
/// enough to stay in cache), then a count within the one block. It finds the same index as a binary search of the whole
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

    /// [`push`](Self::push), but adds the weight to an equal entry (`same` states, `==` rewards)
    /// if there is one among at most [`MERGE_MAX`] entries: the same distribution to draw from
    /// (an entry is drawn with probability weight / total) in a tiny array. Not while the total
    /// stays zero, so that the uniform draw of an all-zero belief is still over the particles.
    pub fn push_merging(&mut self, state: S, reward: f64, w: f64, same: impl Fn(&S, &S) -> bool) {
        let w = if w > 0.0 { w.min(f64::MAX / 4.0) } else { 0.0 };
        if self.items.len() <= MERGE_MAX && self.total_weight() + w > 0.0 {
            let equal = |(s, r): &(S, f64)| *r == reward && same(s, &state);
            if let Some(k) = self.items.iter().position(equal) {
                self.cumulative[k..].iter_mut().for_each(|c| *c += w);
                return;
            }
        }
        self.push(state, reward, w);
    }

    pub fn total_weight(&self) -> f64 {
        self.cumulative.last().copied().unwrap_or(0.0)
    }

    /// Entries: particles, or distinct particles for a merging problem.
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

    /// `(state, reward, weight)` of every entry.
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

/// Node ids a list holds in place before it moves to the heap.
const INLINE_IDS: usize = 6;

/// A node's list of child ids: up to [`INLINE_IDS`] of them in place (no heap array, so no
/// cache line of its own), the rest on the heap. A node has few children in the common setups
/// (Tiger's 3 actions and 2 observations, Light Dark's 5 actions and about 6 observations).
#[derive(Clone, Debug)]
pub(crate) enum IdList {
    Inline { len: u8, ids: [u32; INLINE_IDS] },
    Heap(Vec<u32>),
}

impl Default for IdList {
    fn default() -> Self {
        Self::Inline {
            len: 0,
            ids: [0; INLINE_IDS],
        }
    }
}

impl IdList {
    pub(crate) fn as_slice(&self) -> &[u32] {
        match self {
            Self::Inline { len, ids } => &ids[..*len as usize],
            Self::Heap(v) => v,
        }
    }

    pub(crate) fn len(&self) -> usize {
        match self {
            Self::Inline { len, .. } => *len as usize,
            Self::Heap(v) => v.len(),
        }
    }

    pub(crate) fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Appends `id`; a full inline list moves to `spare` (an emptied pooled array).
    fn push(&mut self, id: u32, pools: &mut Vec<Vec<u32>>) {
        match self {
            Self::Inline { len, ids } if (*len as usize) < INLINE_IDS => {
                ids[*len as usize] = id;
                *len += 1;
            }
            Self::Inline { ids, .. } => {
                let mut v = pools.pop().unwrap_or_default();
                v.extend_from_slice(ids);
                v.push(id);
                *self = Self::Heap(v);
            }
            Self::Heap(v) => v.push(id),
        }
    }

    /// Gives a heap array back to the pool.
    fn recycle(self, pools: &mut Pools) {
        if let Self::Heap(v) = self {
            pools.keep(v);
        }
    }
}

/// Emptied arrays kept from earlier searches, so that a search allocates little.
#[derive(Clone, Debug, Default)]
struct Pools {
    ids: Vec<Vec<u32>>,
}

impl Pools {
    fn keep(&mut self, mut v: Vec<u32>) {
        if v.capacity() > 0 && v.capacity() <= POOL_MAX_CAPACITY {
            v.clear();
            self.ids.push(v);
        }
    }
}

/// A belief node: its visit count, its action children, its observation and its particles, in
/// one record of two cache lines (they are read together at every step through the node).
#[derive(Clone, Debug)]
#[repr(C, align(64))]
pub(crate) struct BeliefRecord<S, O> {
    /// Visits (N in the widening rule).
    pub(crate) total_n: u32,
    /// Action children in the order they were added.
    pub(crate) tried: IdList,
    /// `None` for the root.
    pub(crate) obs: Option<O>,
    /// Empty for the root, whose belief is the search's input.
    pub(crate) belief: NodeBelief<S>,
}

/// An action node's counters, apart from the rest of its record so that MaxUCB's scan over a
/// node's (consecutive) children reads one or two cache lines.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ActionStats {
    pub(crate) v: f64,
    pub(crate) n: u32,
}

/// An action node's action and observation children (one cache line for small actions).
#[derive(Clone, Debug)]
#[repr(C, align(64))]
pub(crate) struct ActionRecord<A> {
    /// Distinct observation children, in the order they were made.
    obs_children: IdList,
    /// The children in the order they were generated (a child once per generation), when it
    /// differs from `obs_children`: empty until an observation repeats, since until then every
    /// generation made a new child (always so without the repeat check).
    generated: Vec<u32>,
    repeated: bool,
    pub(crate) action: A,
}

impl<A> ActionRecord<A> {
    /// How many observations were generated (children counted once per generation).
    pub(crate) fn generated_len(&self) -> usize {
        if self.repeated {
            self.generated.len()
        } else {
            self.obs_children.len()
        }
    }

    /// The `k`-th generated observation's child.
    pub(crate) fn generated(&self, k: usize) -> BeliefNode {
        if self.repeated {
            self.generated[k]
        } else {
            self.obs_children.as_slice()[k]
        }
    }

    pub(crate) fn obs_children(&self) -> &[BeliefNode] {
        self.obs_children.as_slice()
    }
}

/// The tree: belief and action node records indexed by [`BeliefNode`] and [`ActionNode`].
#[derive(Clone, Debug)]
pub struct Tree<S, A, O> {
    pub(crate) beliefs: Vec<BeliefRecord<S, O>>,
    pub(crate) stats: Vec<ActionStats>,
    pub(crate) actions: Vec<ActionRecord<A>>,
    pools: Pools,
    belief_pool: Vec<NodeBelief<S>>,
}

impl<S, A, O> Default for Tree<S, A, O> {
    fn default() -> Self {
        let mut t = Self {
            beliefs: Vec::new(),
            stats: Vec::new(),
            actions: Vec::new(),
            pools: Pools::default(),
            belief_pool: Vec::new(),
        };
        t.push_belief_node(None, NodeBelief::default());
        t
    }
}

impl<S, A, O> Tree<S, A, O> {
    pub const ROOT: BeliefNode = 0;

    /// Empties the tree down to a fresh root, keeping the outer arrays' capacity.
    pub fn clear(&mut self) {
        for rec in self.beliefs.drain(..) {
            rec.tried.recycle(&mut self.pools);
            let mut b = rec.belief;
            if b.items.capacity() <= POOL_MAX_CAPACITY {
                b.clear();
                self.belief_pool.push(b);
            }
        }
        self.stats.clear();
        for rec in self.actions.drain(..) {
            rec.obs_children.recycle(&mut self.pools);
            self.pools.keep(rec.generated);
        }
        self.push_belief_node(None, NodeBelief::default());
    }

    /// A new belief node; its belief (from [`Self::new_belief`]) already holds its first particle.
    pub(crate) fn push_belief_node(&mut self, o: Option<O>, belief: NodeBelief<S>) -> BeliefNode {
        self.beliefs.push(BeliefRecord {
            total_n: 0,
            tried: IdList::default(),
            obs: o,
            belief,
        });
        (self.beliefs.len() - 1) as BeliefNode
    }

    pub(crate) fn push_action_node(
        &mut self,
        h: BeliefNode,
        a: A,
        init_n: u32,
        init_q: f64,
    ) -> ActionNode {
        let ha = self.stats.len() as ActionNode;
        self.stats.push(ActionStats {
            v: init_q,
            n: init_n,
        });
        self.actions.push(ActionRecord {
            obs_children: IdList::default(),
            generated: Vec::new(),
            repeated: false,
            action: a,
        });
        self.beliefs[h as usize].tried.push(ha, &mut self.pools.ids);
        ha
    }

    /// Records a generated observation that made the new child `hao` of `ha`.
    pub(crate) fn push_new_obs_child(&mut self, ha: ActionNode, hao: BeliefNode) {
        let rec = &mut self.actions[ha as usize];
        rec.obs_children.push(hao, &mut self.pools.ids);
        if rec.repeated {
            rec.generated.push(hao);
        }
    }

    /// Records a generated observation equal to that of `ha`'s existing child `hao`.
    pub(crate) fn push_repeated_obs(&mut self, ha: ActionNode, hao: BeliefNode) {
        let rec = &mut self.actions[ha as usize];
        if !rec.repeated {
            rec.repeated = true;
            rec.generated = self.pools.ids.pop().unwrap_or_default();
            rec.generated.extend_from_slice(rec.obs_children.as_slice());
        }
        rec.generated.push(hao);
    }

    /// An empty node belief, reusing memory from earlier searches.
    pub(crate) fn new_belief(&mut self) -> NodeBelief<S> {
        self.belief_pool.pop().unwrap_or_default()
    }

    pub fn n_belief_nodes(&self) -> usize {
        self.beliefs.len()
    }

    pub fn n_action_nodes(&self) -> usize {
        self.stats.len()
    }

    /// Visits of belief node `h` (N in the widening rule).
    pub fn belief_visits(&self, h: BeliefNode) -> u32 {
        self.beliefs[h as usize].total_n
    }

    /// The action children of belief node `h`, in the order they were added.
    pub fn children(&self, h: BeliefNode) -> &[ActionNode] {
        self.beliefs[h as usize].tried.as_slice()
    }

    /// The observation of belief node `h` (`None` for the root).
    pub fn obs(&self, h: BeliefNode) -> Option<&O> {
        self.beliefs[h as usize].obs.as_ref()
    }

    /// The particles of belief node `h` (empty for the root, whose belief is the search's input).
    pub fn belief(&self, h: BeliefNode) -> &NodeBelief<S> {
        &self.beliefs[h as usize].belief
    }

    pub fn action(&self, ha: ActionNode) -> &A {
        &self.actions[ha as usize].action
    }

    pub fn visits(&self, ha: ActionNode) -> u32 {
        self.stats[ha as usize].n
    }

    pub fn q(&self, ha: ActionNode) -> f64 {
        self.stats[ha as usize].v
    }

    /// The distinct observation children of action node `ha`.
    pub fn obs_children(&self, ha: ActionNode) -> &[BeliefNode] {
        self.actions[ha as usize].obs_children()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use rand::Rng;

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
        tree.push_new_obs_child(ha, hb);
        for _ in 0..10 * POOL_MAX_CAPACITY {
            tree.push_repeated_obs(ha, hb);
        }
        assert_eq!(
            tree.actions[ha as usize].generated_len(),
            10 * POOL_MAX_CAPACITY + 1
        );
        tree.clear();
        assert_eq!(
            tree.belief_pool.len(),
            2,
            "the root's and the small belief are kept"
        );
        assert!(
            tree.belief_pool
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

    /// Child lists read back what was pushed, in place and after moving to the heap, and an
    /// action node's generated sequence is its children until an observation repeats.
    #[test]
    fn child_lists_keep_their_order() {
        let mut tree: Tree<u8, u8, u8> = Tree::default();
        let actions: Vec<ActionNode> = (0..3 * INLINE_IDS as u8)
            .map(|a| tree.push_action_node(Tree::<u8, u8, u8>::ROOT, a, 0, 0.0))
            .collect();
        assert_eq!(tree.children(Tree::<u8, u8, u8>::ROOT), &actions[..]);
        let ha = actions[1];
        let mut expect = Vec::new();
        for k in 0..2 * INLINE_IDS as u8 {
            let b = tree.new_belief();
            let hao = tree.push_belief_node(Some(k), b);
            tree.push_new_obs_child(ha, hao);
            expect.push(hao);
            if k % 3 == 2 {
                tree.push_repeated_obs(ha, expect[0]);
                expect.push(expect[0]);
            }
            let rec = &tree.actions[ha as usize];
            let got: Vec<BeliefNode> = (0..rec.generated_len()).map(|i| rec.generated(i)).collect();
            assert_eq!(got, expect);
        }
        let children: Vec<BeliefNode> = (1..=2 * INLINE_IDS as u32).collect();
        assert_eq!(tree.obs_children(ha), &children[..]);
        assert_eq!(tree.obs_children(actions[0]), &[] as &[BeliefNode]);
    }

    /// Probability mass of each distinct `(state, reward)` of a belief, and its entry count.
    fn masses(b: &NodeBelief<u8>) -> std::collections::BTreeMap<(u8, u64), f64> {
        let mut m = std::collections::BTreeMap::new();
        for (s, r, w) in b.iter() {
            *m.entry((*s, r.to_bits())).or_insert(0.0) += w / b.total_weight();
        }
        m
    }

    /// The plain and the merging belief of the same pushes.
    fn both(pushes: &[(u8, f64, f64)]) -> (NodeBelief<u8>, NodeBelief<u8>) {
        let (mut plain, mut merged) = (NodeBelief::default(), NodeBelief::default());
        for &(s, r, w) in pushes {
            plain.push(s, r, w);
            merged.push_merging(s, r, w, |a, b| a == b);
        }
        (plain, merged)
    }

    /// Draws from a merging belief (four states, two rewards, so at most eight entries) follow
    /// the plain belief's probabilities: a chi-square test on 200 000 draws with a fixed seed.
    #[test]
    fn merged_draws_follow_the_plain_probabilities() {
        use rand::SeedableRng;
        let mut rng = SimRng::seed_from_u64(7);
        let pushes: Vec<(u8, f64, f64)> = (0..5000)
            .map(|_| {
                let s = rng.random_range(0..4u8);
                let r = if rng.random::<bool>() { -1.0 } else { 10.0 };
                (s, r, rng.random::<f64>() * f64::from(s + 1))
            })
            .collect();
        let (plain, merged) = both(&pushes);
        assert_eq!((plain.len(), merged.len()), (5000, 8));
        let expect = masses(&plain);
        let draws = 200_000;
        let mut counts = std::collections::BTreeMap::new();
        for _ in 0..draws {
            let (s, r) = merged.sample(&mut rng).unwrap();
            *counts.entry((*s, r.to_bits())).or_insert(0usize) += 1;
        }
        let chi2: f64 = expect
            .iter()
            .map(|(k, p)| {
                let e = p * draws as f64;
                (counts.get(k).copied().unwrap_or(0) as f64 - e).powi(2) / e
            })
            .sum();
        // 7 degrees of freedom: P(chi2 > 24.3) = 0.001.
        assert!(
            chi2 < 24.3,
            "chi2 {chi2}, counts {counts:?}, expect {expect:?}"
        );
    }

    /// Past [`MERGE_MAX`] entries a merging belief appends, and a belief whose weights are all
    /// zero keeps every particle (its draw is uniform over them, as without merging).
    #[test]
    fn merging_is_bounded_and_keeps_zero_weight_particles() {
        let mut pushes: Vec<(u8, f64, f64)> = (0..40).map(|i| ((i % 8) as u8, 0.0, 1.0)).collect();
        let (_, merged) = both(&pushes);
        assert_eq!(merged.len(), MERGE_MAX);
        pushes.extend([(8, 0.0, 1.0), (8, 0.0, 1.0), (0, 0.0, 1.0)]);
        let (_, merged) = both(&pushes);
        assert_eq!(
            merged.len(),
            MERGE_MAX + 3,
            "no merging past MERGE_MAX entries"
        );
        let (plain, merged) = both(&[(1, 0.0, 0.0), (1, 0.0, 0.0), (2, 0.0, -1.0)]);
        assert_eq!((plain.len(), merged.len()), (3, 3));
        let (_, merged) = both(&[(1, 0.0, 0.0), (1, 0.0, 0.0), (1, 0.0, 2.0), (1, 0.0, 0.0)]);
        assert_eq!(merged.len(), 2, "merged once the total is positive");
    }

    proptest! {
        /// Merging leaves every distinct `(state, reward)`'s probability mass as it was, for any
        /// pushes (zero weights included), and never adds entries.
        #[test]
        fn merging_keeps_the_probabilities(
            pushes in prop::collection::vec(
                (0..5u8, prop_oneof![Just(-1.0), Just(10.0)], prop_oneof![Just(0.0), 0.0..10.0f64]),
                1..300,
            ),
        ) {
            let (plain, merged) = both(&pushes);
            prop_assert!(merged.len() <= plain.len());
            let total = plain.total_weight();
            prop_assert!((merged.total_weight() - total).abs() <= 1e-12 * total);
            if total == 0.0 {
                prop_assert_eq!(merged.len(), plain.len());
            } else {
                let (want, got) = (masses(&plain), masses(&merged));
                prop_assert_eq!(want.len(), got.len());
                for (k, p) in &want {
                    prop_assert!((got[k] - p).abs() <= 1e-12, "{:?}: {} vs {}", k, got[k], p);
                }
            }
        }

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
