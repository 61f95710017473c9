//! A generic POMCPOW solver and its benchmark problems (Tiger, SimpleLightDark).
//!
//! Build a planner from a [`Pomdp`](crate::solver::pomdp::Pomdp), [`Params`], a
//! [`LeafEstimate`] and an [`ActionGenerator`], then call [`Pomcpow::search`] with a belief
//! (anything implementing [`BeliefSampler`](crate::solver::belief::BeliefSampler)) and a
//! seeded rng:
//!
//! ```
//! use influence_sim::solver::{Params, Pomcpow, RandomAction, RandomRollout, tiger::Tiger};
//! use influence_sim::solver::belief::FnSampler;
//! use influence_sim::solver::pomdp::SimRng;
//! use rand::SeedableRng;
//!
//! let tiger = Tiger::default();
//! let params = Params { tree_queries: 500, max_depth: Some(10), action_widening: false, ..Params::default() };
//! let mut planner = Pomcpow::new(tiger.clone(), params, RandomRollout, RandomAction).unwrap();
//! let prior = FnSampler(|rng: &mut SimRng| tiger.initial_state(rng));
//! let result = planner.search(&prior, &mut SimRng::seed_from_u64(7)).unwrap();
//! assert_eq!(result.stats.queries, 500);
//! ```

pub mod actions;
pub mod belief;
pub mod clock;
pub mod episode;
pub mod leaf;
pub mod lightdark;
pub mod params;
pub mod pomcpow;
pub mod pomdp;
pub mod tiger;
pub mod tree;
pub mod value_iteration;

pub use actions::{ActionGenerator, FnActions, NodeContext, RandomAction};
pub use clock::{Clock, ThreadCpuClock, TickClock, WallClock};
pub use leaf::{LeafEstimate, RandomRollout, RolloutPolicy, ValueFunction, ZeroValue};
pub use params::{FinalCriterion, Params, ParamsError};
pub use pomcpow::{Pomcpow, RootAction, SearchError, SearchResult, SearchStats};
pub use tree::{NodeBelief, Tree};
