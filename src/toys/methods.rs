//! Unified and Latent for the simulation-2 environments, built on the POMCPOW solver.

use super::actions_to;
use super::adaptation::{AdaptState, Adaptation};
use super::family::{ExactBelief, Family};
use super::model::{Hypothesis, Observed, ToyModel, point_estimate, z_key};
use super::planners::{ToyObservation, ToyPlanner, ToyStep};
use super::{T, ToyKind};
use crate::solver::belief::{BeliefConfig, FnSampler, ParticleBelief};
use crate::solver::leaf::{LeafEstimate, rollout};
use crate::solver::pomdp::{Pomdp, SimRng, Step};
use crate::solver::{FnActions, Params, Pomcpow};
use glam::DVec3;
use rand::SeedableRng;
use serde::{Deserialize, Serialize};

/// The augmented state x = (s, z, phi) at the interaction level (eq. I5).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ToyState {
    pub x: Observed,
    pub y: Hypothesis,
}

/// The MOMDP over whole interactions as the solver sees it: actions are where the robot ends
/// the interaction, observations the human's next z.
#[derive(Clone)]
pub struct InteractionPomdp(pub ToyModel);

impl Pomdp for InteractionPomdp {
    type State = ToyState;
    type Action = DVec3;
    type Obs = i64;

    fn generate(&self, s: &ToyState, a: &DVec3, rng: &mut SimRng) -> Step<ToyState, i64> {
        let step = self.0.step(&s.x, &s.y, *a, rng);
        Step {
            next: ToyState {
                x: step.x,
                y: step.y,
            },
            obs: step.obs,
            reward: step.reward,
        }
    }

    fn obs_weight(&self, _s: &ToyState, _a: &DVec3, sp: &ToyState, o: &i64) -> f64 {
        if z_key(sp.x.z) == *o {
            1.0
        } else {
            self.0.miss_likelihood
        }
    }

    fn is_terminal(&self, _s: &ToyState) -> bool {
        false
    }

    fn discount(&self) -> f64 {
        self.0.discount
    }
}

/// Solver and belief settings shared by Unified and Latent (the same budget for both).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ToyPlannerConfig {
    /// POMCPOW tree queries per interaction.
    pub queries: usize,
    /// Interactions of look-ahead where the leaf is a rollout (the tree and its rollouts
    /// together).
    pub depth: usize,
    /// Depth of the tree where the leaf is a value table (Driving with `leaf = "value"`); the
    /// table looks `leaf_horizon` interactions further. Deeper trees average more of the
    /// search's exploring play into each action's value: in Driving, Unified's mean reward was
    /// best at 2 of depths 1, 2, 3, 5 and 10 (docs/simulations.md).
    pub value_depth: usize,
    /// Discount per interaction.
    pub discount: f64,
    pub ucb: f64,
    pub k_action: f64,
    pub alpha_action: f64,
    pub k_obs: f64,
    pub alpha_obs: f64,
    /// Unified's particles over (phi, adaptation state, g_l hypothesis).
    pub particles: usize,
    /// Fraction of particles redrawn from the prior at every update.
    pub reinvigorate: f64,
    /// Unified's model: chance per interaction of a switch no rule explains.
    pub model_random_switch: f64,
    /// Likelihood of a z the hypothesis did not predict.
    pub miss_likelihood: f64,
    /// What a new leaf of the search is worth.
    pub leaf: ToyLeaf,
    /// Interactions the leaf value counts (with `leaf = "value"`), wherever the leaf is: with
    /// discount 0.95, the 21st interaction weighs 0.36 of the first.
    pub leaf_horizon: usize,
    /// Unified's hypotheses about g_l (our setting).
    pub hypotheses: ToyHypotheses,
}

/// What Unified (our setting) believes the human's long-term dynamics may be.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ToyHypotheses {
    /// The broad family ([`super::family::Family::broad`]: every window up to 12, every
    /// threshold below it, evasion 0-12, random switches 0-10%) with the exact belief over it.
    Family,
    /// The hand-picked grid of 91 ([`ToyModel::unified_rules`]) with a particle belief: the
    /// default until 2026-12-21, kept to compare.
    Grid,
}

/// The leaf estimate of the simulation-2 search.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum ToyLeaf {
    /// Driving: the hypothesis's fully observable value over `leaf_horizon` interactions
    /// ([`super::fo_value`]); Circle and Robot, whose z is continuous: the myopic rollout.
    Value,
    /// Everywhere: the myopic rollout (the best single interaction under the particle's
    /// hypothesis, repeated to the search's depth).
    Rollout,
}

impl Default for ToyPlannerConfig {
    fn default() -> Self {
        ToyPlannerConfig {
            queries: 800,
            depth: 10,
            value_depth: 2,
            discount: 0.95,
            ucb: 100.0,
            k_action: 2.0,
            alpha_action: 0.35,
            k_obs: 3.0,
            alpha_obs: 0.3,
            particles: 2000,
            reinvigorate: 0.01,
            model_random_switch: 0.02,
            miss_likelihood: 1e-3,
            leaf: ToyLeaf::Value,
            leaf_horizon: 20,
            hypotheses: ToyHypotheses::Family,
        }
    }
}

impl ToyPlannerConfig {
    /// The robot's model of `kind` with hypotheses `rules` under these settings.
    fn model(&self, kind: ToyKind, rules: Vec<Adaptation>) -> ToyModel {
        ToyModel::new(
            kind.env(),
            rules,
            self.miss_likelihood,
            self.discount,
            self.leaf_horizon(),
        )
    }

    fn leaf_horizon(&self) -> Option<usize> {
        (self.leaf == ToyLeaf::Value).then_some(self.leaf_horizon)
    }

    /// The solver's settings; `value_leaf` when the model has value tables.
    fn params(&self, value_leaf: bool) -> Params {
        Params {
            tree_queries: self.queries,
            max_depth: Some(if value_leaf {
                self.value_depth
            } else {
                self.depth
            }),
            ucb: self.ucb,
            k_action: self.k_action,
            alpha_action: self.alpha_action,
            k_obs: self.k_obs,
            alpha_obs: self.alpha_obs,
            check_repeat_act: true,
            leaf_at_depth_limit: true,
            ..Params::default()
        }
    }
}

/// The hypothesis's table value where the model has one (at new leaves and where a query
/// reaches the tree's depth limit, so that every return counts the same future), else the
/// myopic rollout over the interactions left. With tables the rollout is only for a particle
/// whose state its own hypothesis cannot reach (a human that did something the hypothesis
/// does not predict): 72 of 1.6 million leaves in a 10-human Driving run.
struct ToyLeafEstimate;

impl LeafEstimate<&InteractionPomdp> for ToyLeafEstimate {
    fn estimate(
        &mut self,
        p: &&InteractionPomdp,
        s: &ToyState,
        steps: usize,
        rng: &mut SimRng,
    ) -> f64 {
        if let Some(v) = p.0.fo_value(&s.x, &s.y) {
            return v;
        }
        rollout(p, s, steps, rng, |p, s, _| p.0.myopic_target(&s.x, &s.y))
    }
}

/// Plans one interaction with POMCPOW from states drawn by `draw`.
fn search(
    pomdp: &InteractionPomdp,
    cfg: &ToyPlannerConfig,
    draw: &dyn Fn(&mut SimRng) -> ToyState,
    rng: &mut SimRng,
) -> DVec3 {
    let env = pomdp.0.env;
    let actions = FnActions(
        |p: &&InteractionPomdp,
         node: &crate::solver::actions::Context<'_, &InteractionPomdp>,
         rng: &mut SimRng| {
            let s = node.sample_state(rng);
            p.0.sample_target(&s.x, &s.y, rng)
        },
    );
    let leaf = ToyLeafEstimate;
    let mut planner = match Pomcpow::new(
        pomdp,
        cfg.params(!pomdp.0.fo_values.is_empty()),
        leaf,
        actions,
    ) {
        Ok(p) => p,
        Err(_) => return env.candidate_targets(0.0)[0],
    };
    let sampler = FnSampler(draw);
    match planner.search(&sampler, rng) {
        Ok(r) => r.action,
        // Only with an invalid configuration: fall back to the first candidate.
        Err(_) => {
            let s = draw(rng);
            env.candidate_targets(s.x.z)[0]
        }
    }
}

/// Unified: a belief over (phi, its adaptation state, its long-term dynamics), updated from
/// every observed z, and POMCPOW over the MOMDP whose transitions include g_l, so that the plan
/// accounts for how this interaction changes phi later.
pub struct Unified {
    name: &'static str,
    pomdp: InteractionPomdp,
    cfg: ToyPlannerConfig,
    belief: ToyBelief,
    rng: SimRng,
}

/// Unified's belief: particles over a few hypotheses, or exact over the broad family.
enum ToyBelief {
    Particles(ParticleBelief<Hypothesis>),
    Exact(ExactBelief),
}

impl Unified {
    /// Our setting: g_l unknown, a member of the broad family (or of the old grid, with
    /// `hypotheses = "grid"`).
    pub fn new(kind: ToyKind, cfg: ToyPlannerConfig, seed: u64) -> anyhow::Result<Self> {
        match cfg.hypotheses {
            ToyHypotheses::Grid => {
                let rules = ToyModel::unified_rules(cfg.model_random_switch);
                Self::with_rules("unified", kind, cfg, rules, seed)
            }
            ToyHypotheses::Family => Ok(Self::with_family(kind, cfg, seed)),
        }
    }

    fn with_family(kind: ToyKind, cfg: ToyPlannerConfig, seed: u64) -> Self {
        let family = Family::broad();
        let model = ToyModel::new_family(
            kind.env(),
            family.rules.clone(),
            cfg.miss_likelihood,
            cfg.discount,
            cfg.leaf_horizon(),
        );
        let belief = ToyBelief::Exact(ExactBelief::new(&family, model.n_phi()));
        Unified {
            name: "unified",
            pomdp: InteractionPomdp(model),
            cfg,
            belief,
            rng: SimRng::seed_from_u64(seed),
        }
    }

    /// The paper's setting: the robot knows the human's g_l (`known`, exactly the simulated
    /// human's, random switches included) and is uncertain only about phi and its adaptation
    /// state, which start from the same prior as in [`Self::new`].
    pub fn known_gl(
        kind: ToyKind,
        cfg: ToyPlannerConfig,
        known: Adaptation,
        seed: u64,
    ) -> anyhow::Result<Self> {
        Self::with_rules(UNIFIED_KNOWN_GL, kind, cfg, vec![known], seed)
    }

    fn with_rules(
        name: &'static str,
        kind: ToyKind,
        cfg: ToyPlannerConfig,
        rules: Vec<Adaptation>,
        seed: u64,
    ) -> anyhow::Result<Self> {
        let model = cfg.model(kind, rules);
        let mut rng = SimRng::seed_from_u64(seed);
        let m = model.clone();
        let belief = ParticleBelief::from_prior(
            cfg.particles.max(1),
            &mut |rng| m.prior_sample(rng),
            BeliefConfig {
                resample_below_ess: 0.5,
                reinvigorate_fraction: cfg.reinvigorate,
            },
            &mut rng,
        )?;
        Ok(Unified {
            name,
            pomdp: InteractionPomdp(model),
            cfg,
            belief: ToyBelief::Particles(belief),
            rng,
        })
    }

    /// Probability of the hypotheses about g_l that `pick` selects.
    pub fn belief_in_rule(&self, pick: impl Fn(&Adaptation) -> bool) -> f64 {
        let rules = &self.pomdp.0.rules;
        match &self.belief {
            ToyBelief::Particles(b) => b.probability(|y| pick(&rules[y.rule as usize])),
            ToyBelief::Exact(b) => b.probability_rule(pick),
        }
    }
}

impl ToyPlanner for Unified {
    fn name(&self) -> &'static str {
        self.name
    }

    fn plan(&mut self, obs: &ToyObservation) -> [DVec3; T] {
        let x = Observed {
            z: obs.z,
            memory: obs.memory,
        };
        let belief = &self.belief;
        let draw = |rng: &mut SimRng| {
            use crate::solver::belief::BeliefSampler;
            let y = match belief {
                ToyBelief::Particles(b) => b.sample(rng),
                ToyBelief::Exact(b) => {
                    let (rule, state) = b.sample(rng);
                    Hypothesis {
                        state,
                        rule: rule as u16,
                    }
                }
            };
            ToyState { x, y }
        };
        let target = search(&self.pomdp, &self.cfg, &draw, &mut self.rng);
        actions_to(self.pomdp.0.env, obs.z, target)
    }

    fn observe(&mut self, step: &ToyStep) {
        let model = &self.pomdp.0;
        let x = Observed {
            z: step.z,
            memory: step.memory,
        };
        match &mut self.belief {
            ToyBelief::Particles(b) => {
                b.update_with(
                    |y, rng| {
                        let lik = model.likelihood(&x, y, step.robot_final, step.z_next);
                        (model.next_latent(y, step.success, rng), lik)
                    },
                    &mut |rng| model.prior_sample(rng),
                    &mut self.rng,
                );
            }
            ToyBelief::Exact(b) => {
                let lik: Vec<f64> = (0..model.n_phi())
                    .map(|phi| {
                        let y = Hypothesis {
                            state: AdaptState::new(phi),
                            rule: 0,
                        };
                        model.likelihood(&x, &y, step.robot_final, step.z_next)
                    })
                    .collect();
                b.update(&lik, step.success);
            }
        }
    }

    fn belief_in(&self, phi: usize) -> Option<f64> {
        Some(match &self.belief {
            ToyBelief::Particles(b) => b.probability(|y| y.state.phi as usize == phi),
            ToyBelief::Exact(b) => b.probability_phi(phi),
        })
    }
}

/// Latent (eq. E4, QMDP): a point estimate of phi from the history under the assumption that it
/// never changes, and the same POMCPOW planner over a model without g_l.
pub struct Latent {
    pomdp: InteractionPomdp,
    cfg: ToyPlannerConfig,
    history: Vec<(Observed, DVec3, f64)>,
    phi_hat: usize,
    rng: SimRng,
}

impl Latent {
    pub fn new(kind: ToyKind, cfg: ToyPlannerConfig, seed: u64) -> Self {
        let model = cfg.model(kind, vec![Adaptation::never()]);
        Latent {
            pomdp: InteractionPomdp(model),
            cfg,
            history: Vec::new(),
            phi_hat: 0,
            rng: SimRng::seed_from_u64(seed),
        }
    }

    pub fn estimate(&self) -> usize {
        self.phi_hat
    }
}

impl ToyPlanner for Latent {
    fn name(&self) -> &'static str {
        "latent"
    }

    fn plan(&mut self, obs: &ToyObservation) -> [DVec3; T] {
        let state = ToyState {
            x: Observed {
                z: obs.z,
                memory: obs.memory,
            },
            y: Hypothesis {
                state: AdaptState::new(self.phi_hat),
                rule: 0,
            },
        };
        let target = search(&self.pomdp, &self.cfg, &|_| state, &mut self.rng);
        actions_to(self.pomdp.0.env, obs.z, target)
    }

    fn observe(&mut self, step: &ToyStep) {
        self.history.push((
            Observed {
                z: step.z,
                memory: step.memory,
            },
            step.robot_final,
            step.z_next,
        ));
        self.phi_hat = point_estimate(self.pomdp.0.env, &self.history);
    }

    fn belief_in(&self, phi: usize) -> Option<f64> {
        Some(if phi == self.phi_hat { 1.0 } else { 0.0 })
    }
}

/// Unified in the paper's setting (g_l known), by name.
pub const UNIFIED_KNOWN_GL: &str = "unified_known_gl";

/// The simulation-2 methods by name. Latent, second, is the baseline each other method is
/// tested against.
pub const METHODS: &[&str] = &["unified", "latent", UNIFIED_KNOWN_GL];

/// The planner `method` for environment `kind`; `true_gl` is the simulated human's long-term
/// dynamics in `kind` ([`crate::humans::toy_params`]), which only the paper's setting knows.
pub fn build(
    kind: ToyKind,
    method: &str,
    cfg: &ToyPlannerConfig,
    true_gl: &Adaptation,
    seed: u64,
) -> anyhow::Result<Box<dyn ToyPlanner>> {
    match method {
        "unified" => Ok(Box::new(Unified::new(kind, cfg.clone(), seed)?)),
        "latent" => Ok(Box::new(Latent::new(kind, cfg.clone(), seed))),
        UNIFIED_KNOWN_GL => Ok(Box::new(Unified::known_gl(
            kind,
            cfg.clone(),
            true_gl.clone(),
            seed,
        )?)),
        other => anyhow::bail!(
            "unknown simulation-2 method '{other}': expected one of {}",
            METHODS.join(", ")
        ),
    }
}
