//! The robot's model of a simulation-2 interaction, at the level of whole interactions: the
//! MOMDP that Unified and Latent plan over (eqs. I5, I6).
//!
//! Observed x: the human's z and the robot's memory of its last final positions. Latent y: the
//! human's rule phi with its adaptation state and the parameters of its long-term dynamics
//! (k, m, calm), which the robot does not know. An action is where the robot ends the
//! interaction (continuous); [`super::actions_to`] turns it into the T continuous actions. A
//! transition runs the T steps, applies g_s (the human's next z), adds the end reward (which in
//! Driving depends on that z) and applies g_l (the next phi). The observation is the next z.

use super::adaptation::{AdaptState, Adaptation, OnExploited};
use super::fo_value::{self, FoTable};
use super::{Environment, Interaction, RobotMemory, run_to};
use glam::DVec3;
use rand::Rng;
use std::collections::HashMap;
use std::sync::{Arc, Mutex};

/// The observed part of the augmented state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Observed {
    pub z: f64,
    pub memory: RobotMemory,
}

/// One hypothesis about the human: its rule and adaptation state, and which of the model's
/// long-term dynamics ([`ToyModel::rules`]) it follows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Hypothesis {
    pub state: AdaptState,
    pub rule: u16,
}

/// z rounded to an integer key, so that observations compare exactly.
pub fn z_key(z: f64) -> i64 {
    (z * 1e6).round() as i64
}

/// The robot's model of a human in one environment.
#[derive(Clone)]
pub struct ToyModel {
    pub env: &'static dyn Environment,
    /// The hypotheses about the long-term dynamics g_l; [`Adaptation::never`] among them for
    /// humans that never adapt.
    pub rules: Vec<Adaptation>,
    /// Likelihood of an observed z that the hypothesis did not predict (a human outside the
    /// model keeps the belief from collapsing).
    pub miss_likelihood: f64,
    pub discount: f64,
    /// The candidate end points' interactions per z, for [`Self::myopic_target`].
    pub myopic: MyopicCache,
    /// Fully observable value tables, where the environment has them (Driving) and the planner
    /// uses them as its leaf estimate; empty otherwise. Per hypothesis in `rules` by default;
    /// with a family too large for a table per member ([`Self::new_family`]), one per rule of
    /// the grid, each member using its nearest ([`leaf_proxy`]).
    pub fo_values: Vec<Arc<FoTable>>,
    /// Per hypothesis in `rules`, which of `fo_values` (and of `fo_rules`) is its leaf.
    fo_index: Vec<u16>,
    /// The rule each table was built for.
    fo_rules: Vec<Adaptation>,
}

/// The interactions of the rollout policy's candidate end points, by the z they start from:
/// they depend only on z and the end point, and rollouts ask for them at every step.
#[derive(Clone, Default)]
pub struct MyopicCache(Arc<Mutex<HashMap<i64, Arc<EndPoints>>>>);

/// Candidate end points with the interaction each gives.
type EndPoints = Vec<(DVec3, Interaction)>;

impl MyopicCache {
    fn get(&self, z: f64, compute: impl FnOnce() -> EndPoints) -> Arc<EndPoints> {
        let mut map = self.0.lock().unwrap_or_else(|e| e.into_inner());
        map.entry(z_key(z))
            .or_insert_with(|| Arc::new(compute()))
            .clone()
    }
}

/// What a model transition produced.
#[derive(Clone, Copy, Debug)]
pub struct ModelStep {
    pub x: Observed,
    pub y: Hypothesis,
    pub reward: f64,
    pub obs: i64,
}

impl ToyModel {
    /// A model of `env` with hypotheses `rules`. With `fo_leaf` and a Driving `env` it carries
    /// each hypothesis's value over `horizon` interactions (built once per process).
    pub fn new(
        env: &'static dyn Environment,
        rules: Vec<Adaptation>,
        miss_likelihood: f64,
        discount: f64,
        fo_leaf: Option<usize>,
    ) -> Self {
        let fo_rules = rules.clone();
        let fo_index = (0..rules.len() as u16).collect();
        Self::with_tables(
            env,
            rules,
            miss_likelihood,
            discount,
            fo_leaf,
            fo_rules,
            fo_index,
        )
    }

    /// A model of `env` over a large family of hypotheses (`rules`): where there are tables,
    /// one per rule of the grid ([`Self::unified_rules`]), and each member's leaf is the table
    /// of its nearest grid rule ([`leaf_proxy`]). A table for every member would take minutes
    /// and gigabytes (a 12-interaction memory alone has 4096 states per rule and lane).
    pub fn new_family(
        env: &'static dyn Environment,
        rules: Vec<Adaptation>,
        miss_likelihood: f64,
        discount: f64,
        fo_leaf: Option<usize>,
    ) -> Self {
        let grid = Self::unified_rules(0.02);
        let fo_index = rules
            .iter()
            .map(|r| {
                let p = leaf_proxy(r);
                grid.iter().position(|g| *g == p).unwrap_or(0) as u16
            })
            .collect();
        Self::with_tables(
            env,
            rules,
            miss_likelihood,
            discount,
            fo_leaf,
            grid,
            fo_index,
        )
    }

    fn with_tables(
        env: &'static dyn Environment,
        rules: Vec<Adaptation>,
        miss_likelihood: f64,
        discount: f64,
        fo_leaf: Option<usize>,
        fo_rules: Vec<Adaptation>,
        fo_index: Vec<u16>,
    ) -> Self {
        let fo_values = match fo_leaf {
            Some(horizon) if env.kind() == super::ToyKind::Driving => fo_rules
                .iter()
                .map(|rule| fo_value::table(env, rule, discount, horizon))
                .collect(),
            _ => Vec::new(),
        };
        ToyModel {
            env,
            rules,
            miss_likelihood,
            discount,
            myopic: Default::default(),
            fo_values,
            fo_index,
            fo_rules,
        }
    }

    /// The hypothesis's table and its state as that table's rule reads it, where the model has
    /// tables.
    fn fo_table(&self, y: &Hypothesis) -> Option<(&FoTable, AdaptState)> {
        let i = *self.fo_index.get(y.rule as usize)? as usize;
        let table = self.fo_values.get(i)?;
        Some((table, proxy_state(&y.state, &self.fo_rules[i])))
    }

    /// The leaf estimate's value of a state under its hypothesis, where there is a table.
    pub fn fo_value(&self, x: &Observed, y: &Hypothesis) -> Option<f64> {
        let (table, state) = self.fo_table(y)?;
        table.value(&state, x.z, &x.memory)
    }

    /// The end point of the best pass under the hypothesis's table, where there is one.
    pub fn fo_best_target(&self, x: &Observed, y: &Hypothesis) -> Option<DVec3> {
        let (table, state) = self.fo_table(y)?;
        table.best_pass(&state, x.z, &x.memory)
    }

    /// The hand-picked grid Unified held until 2026-12-21 (now `hypotheses = "grid"`; the
    /// default is the broad [`super::family::Family`]): windows m in {4, 6, 8}, thresholds
    /// k < m, evasive for 1 to 6 interactions (calm), exploited humans going to an unknown
    /// other rule, plus "never adapts"; every hypothesis also allows a small chance of a random
    /// switch. Its rules' value tables are the Driving leaf for every member of the family.
    pub fn unified_rules(random_switch: f64) -> Vec<Adaptation> {
        let mut rules = vec![Adaptation {
            random_switch,
            ..Adaptation::never()
        }];
        for window in [4usize, 6, 8] {
            for threshold in 1..window {
                for calm in 1usize..=6 {
                    rules.push(Adaptation {
                        window,
                        threshold,
                        on_exploited: OnExploited::AnyOther,
                        calm,
                        random_switch,
                    });
                }
            }
        }
        rules
    }

    pub fn n_phi(&self) -> usize {
        self.env.phi_names().len()
    }

    /// The z a hypothesis predicts after the robot ends at `robot_final`.
    pub fn predict_z(&self, x: &Observed, y: &Hypothesis, robot_final: DVec3) -> f64 {
        self.env
            .next_z(y.state.phi as usize, x.z, robot_final, &x.memory)
    }

    /// g_l for a hypothesis, given whether the interaction succeeded.
    pub fn next_latent<R: Rng + ?Sized>(
        &self,
        y: &Hypothesis,
        success: bool,
        rng: &mut R,
    ) -> Hypothesis {
        let mut next = *y;
        next.state
            .update(&self.rules[y.rule as usize], self.n_phi(), success, rng);
        next
    }

    /// One interaction under hypothesis `y` with the robot ending at `target`.
    pub fn step<R: Rng + ?Sized>(
        &self,
        x: &Observed,
        y: &Hypothesis,
        target: DVec3,
        rng: &mut R,
    ) -> ModelStep {
        let inter = run_to(self.env, x.z, target);
        let z_next = self.predict_z(x, y, inter.robot_final);
        let reward = inter.reward(self.env, x.z, z_next);
        let success = self.env.success(inter.robot_final, z_next);
        let mut memory = x.memory;
        memory.push(inter.robot_final);
        ModelStep {
            x: Observed { z: z_next, memory },
            y: self.next_latent(y, success, rng),
            reward,
            obs: z_key(z_next),
        }
    }

    /// The rollout policy: the end point that does best in this interaction alone under
    /// hypothesis `y` (the environment's default end point unless a candidate beats it). In
    /// Driving where the human merges depends on phi, so dodging the lane it starts in can drive
    /// into it; a rollout that did that would charge a crash for every `follow` human.
    pub fn myopic_target(&self, x: &Observed, y: &Hypothesis) -> DVec3 {
        if !self.env.end_reward_depends_on_response() {
            return self.env.default_target(x.z);
        }
        let ends = self.myopic.get(x.z, || {
            let default = self.env.default_target(x.z);
            std::iter::once(default)
                .chain(self.env.candidate_targets(x.z))
                .map(|t| (t, run_to(self.env, x.z, t)))
                .collect()
        });
        let value = |inter: &Interaction| {
            inter.reward(self.env, x.z, self.predict_z(x, y, inter.robot_final))
        };
        let (mut best, first) = ends[0];
        let mut best_value = value(&first);
        for (target, inter) in &ends[1..] {
            let v = value(inter);
            if v > best_value + 1e-9 {
                (best, best_value) = (*target, v);
            }
        }
        best
    }

    /// The likelihood of observing `z_next` after the robot ended at `robot_final`.
    pub fn likelihood(&self, x: &Observed, y: &Hypothesis, robot_final: DVec3, z_next: f64) -> f64 {
        if self.env.same_z(self.predict_z(x, y, robot_final), z_next) {
            1.0
        } else {
            self.miss_likelihood
        }
    }

    /// The prior: every rule phi and every hypothesis about g_l equally likely, not evasive,
    /// with an empty memory (the robot never starts from the true type).
    pub fn prior_sample<R: Rng + ?Sized>(&self, rng: &mut R) -> Hypothesis {
        Hypothesis {
            state: AdaptState::new(rng.random_range(0..self.n_phi())),
            rule: rng.random_range(0..self.rules.len()) as u16,
        }
    }

    /// Where to try ending the interaction: one of the environment's candidates, half the time
    /// exactly and half the time jittered. The exact ones are the cheapest ways to each outcome
    /// (straight on, just past the human); jitter alone made every plan pay for a little
    /// needless steering. Where the hypothesis `y` has a table, its best pass is one more
    /// candidate: the tree then holds each sampled hypothesis's own plan, not only passes near
    /// it (POMCPOW.jl lets `next_action` be any policy of the node's belief).
    pub fn sample_target<R: Rng + ?Sized>(
        &self,
        x: &Observed,
        y: &Hypothesis,
        rng: &mut R,
    ) -> DVec3 {
        let mut c = self.env.candidate_targets(x.z);
        c.push(self.env.default_target(x.z));
        c.extend(self.fo_best_target(x, y));
        let base = c[rng.random_range(0..c.len())];
        if rng.random_bool(0.5) {
            return base;
        }
        let scale = match self.env.kind() {
            super::ToyKind::Circle => 0.05,
            super::ToyKind::Driving => 0.25,
            super::ToyKind::Robot => 0.05,
        };
        let jitter = DVec3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        ) * scale;
        base + jitter
    }
}

/// The rule of the grid ([`ToyModel::unified_rules`]) whose value table stands in for `rule`'s
/// at the leaves of the search: the nearest window of 4, 6 and 8, the threshold that tolerates
/// the same share of successes, the evasion clamped to 1..=6 (0, never returning, to 6), the
/// grid's 2% random switches. Only the leaf uses it; the tree's transitions use `rule` itself.
pub fn leaf_proxy(rule: &Adaptation) -> Adaptation {
    if rule.threshold >= rule.window {
        return Adaptation {
            random_switch: 0.02,
            ..Adaptation::never()
        };
    }
    let window = match rule.window {
        0..=4 => 4,
        5..=6 => 6,
        _ => 8,
    };
    let share = (rule.threshold + 1) as f64 / rule.window as f64;
    let threshold = ((share * window as f64).round() as usize)
        .saturating_sub(1)
        .clamp(1, window - 1);
    let calm = if rule.calm == 0 { 6 } else { rule.calm.min(6) };
    Adaptation {
        window,
        threshold,
        on_exploited: OnExploited::AnyOther,
        calm,
        random_switch: 0.02,
    }
}

/// `state` as the proxy rule reads it: the memory it can hold, an evasion it has not ended.
fn proxy_state(state: &AdaptState, rule: &Adaptation) -> AdaptState {
    let window = rule.window.clamp(1, 32);
    let mut s = *state;
    if window < 32 {
        s.memory &= (1u32 << window) - 1;
    }
    s.remembered = s.remembered.min(window as u8);
    if s.home.is_some() && rule.calm > 0 {
        s.evasive_for = s.evasive_for.min(rule.calm as u8 - 1);
    }
    s
}

/// Latent's point estimate of phi from the interaction history, assuming phi never changed:
/// the rule that explains the most observed transitions (ties: the one that explained the most
/// recent transition, then the lowest index).
pub fn point_estimate(env: &dyn Environment, history: &[(Observed, DVec3, f64)]) -> usize {
    let n = env.phi_names().len();
    let mut score = vec![(0usize, 0usize); n];
    for (t, (x, robot_final, z_next)) in history.iter().enumerate() {
        for (phi, s) in score.iter_mut().enumerate() {
            if env.same_z(env.next_z(phi, x.z, *robot_final, &x.memory), *z_next) {
                s.0 += 1;
                s.1 = t + 1;
            }
        }
    }
    (0..n)
        .max_by(|&a, &b| score[a].cmp(&score[b]).then(b.cmp(&a)))
        .unwrap_or(0)
}
