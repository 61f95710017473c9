//! Unified: the paper's MOMDP over x = (s, z, phi) (eqs. I5, I6), with a real belief over the
//! human's latent (z, phi), planning across interactions with POMCPOW.
//!
//! Two levels (see docs/unified.md):
//! 1. **Interaction level**, once per interaction: POMCPOW ([`crate::solver::Pomcpow`]) searches
//!    the interaction-level MOMDP ([`momdp::InteractionModel`]) several interactions deep from the
//!    current belief, with the long-term dynamics g_l in its transitions, and picks this
//!    interaction's robot style (merge in front / hold back).
//! 2. **Within the interaction**, every planning call: the robot's candidate manoeuvres that fit
//!    the style are scored by their expected R_R under the current belief over z (follower:
//!    nested best response as in Stackelberg; leader: its predicted manoeuvre), and the best is
//!    carried out.
//!
//! The belief ([`belief::HumanBelief`]) is updated every tick from the observed human action and
//! carried across interactions by g_l and g_s.

pub mod belief;
pub mod momdp;
pub mod table;

use super::evidence::Evidence;
use super::params::Params;
use super::stackelberg::{NestedConfig, Stackelberg};
use super::{Hypothesis, Observation, Plan, Planner};
use crate::influence::history::InteractionEvents;
use crate::influence::human::Rule;
use crate::solver::actions::Context;
use crate::solver::belief::MomdpBelief;
use crate::solver::pomdp::{AsPomdp, MomdpState, SimRng};
use crate::solver::{ActionGenerator, Params as SolverParams, Pomcpow, RolloutPolicy};
use crate::world::{Control, RewardWeights, Scene, State, World};
use belief::{HumanBelief, Hypotheses};
use momdp::{InteractionModel, Observed, OutcomeTable, Style, informed_style};
use rand::SeedableRng;

/// Unified's settings (protocol parameters in brackets, defaults in [`UnifiedConfig::default`]).
#[derive(Clone, Debug, PartialEq)]
pub struct UnifiedConfig {
    pub nested: NestedConfig,
    /// POMCPOW tree queries per interaction-level search [`queries`].
    pub queries: usize,
    /// Interactions of look-ahead [`depth`].
    pub depth: usize,
    /// Discount per interaction [`discount`].
    pub discount: f64,
    /// Particles of the belief [`particles`].
    pub particles: usize,
    /// Fraction of particles redrawn from the prior per interaction [`reinvigorate`].
    pub reinvigorate: f64,
    /// Exponent on each tick's likelihood [`temper`], and use every n-th tick [`observe_every`].
    pub temper: f64,
    pub observe_every: usize,
    /// Length of an interaction (s) for the outcome table [`interaction_seconds`]; the default is
    /// the driving study's 10 s trials (simulation 1 passes its 12 s).
    pub interaction_seconds: f64,
    /// How often the simulated human re-decides in the outcome table (s).
    pub human_period: f64,
    /// Plays of each outcome-table cell with the human's manoeuvres drawn from pi_H, besides
    /// the play with its most probable ones [`table_samples`]; 0 (the default) plays only that.
    pub table_samples: usize,
    /// P(the role is read right by the end of the interaction) after merge / hold back /
    /// merge then yield.
    pub reveal: [f64; 3],
    /// Seconds before the interaction's end at which a merge-then-yield robot lets the human by
    /// [`yield_seconds`]; the interaction's length is `interaction_seconds`.
    pub yield_seconds: f64,
    /// The hypotheses and prior [`rules`, `slip`].
    pub hypotheses: Hypotheses,
    /// Hold the exact posterior over the hypotheses instead of particles: the default, with the
    /// broad family ([`Hypotheses::family`]); `hypotheses = "grid"` or a `rules` list use
    /// `particles` particles instead.
    pub exact_belief: bool,
}

impl Default for UnifiedConfig {
    fn default() -> Self {
        UnifiedConfig {
            nested: NestedConfig::default(),
            queries: 10_000,
            depth: 8,
            discount: 0.95,
            particles: 500,
            reinvigorate: 0.02,
            temper: 0.2,
            observe_every: 1,
            interaction_seconds: 10.0,
            human_period: 0.4,
            table_samples: 0,
            reveal: [0.9, 0.6, 0.9],
            yield_seconds: 6.0,
            hypotheses: Hypotheses::family(),
            exact_belief: true,
        }
    }
}

impl UnifiedConfig {
    /// The outcome table of an interaction from `state` with this configuration's timing
    /// ([`table::outcome_table`]).
    fn outcome_table(
        &self,
        planner: &mut Stackelberg,
        world: &World,
        state: &State,
        (last_robot, pz): (Control, [f64; 2]),
        rng: &mut SimRng,
    ) -> OutcomeTable {
        let timing = [
            self.interaction_seconds,
            self.human_period,
            self.yield_seconds,
        ];
        let n = self.table_samples;
        table::outcome_table(planner, world, state, last_robot, pz, timing, n, rng)
    }

    pub fn from_params(p: &Params) -> anyhow::Result<Self> {
        let d = UnifiedConfig::default();
        let nested = NestedConfig::from_params(p)?;
        let slip = p.f64("slip", d.hypotheses.slip)?;
        if !(0.0..=1.0).contains(&slip) {
            anyhow::bail!("planner 'unified': parameter 'slip' must be in [0, 1], got {slip}");
        }
        let rules = p.str_list("rules")?;
        if rules.is_some() && p.has("hypotheses") {
            anyhow::bail!(
                "planner 'unified': give either 'rules' (a list of rule names) or 'hypotheses' \
                 (\"family\" or \"grid\"), not both"
            );
        }
        // The broad family by default (issue 27); the grid and a rule list are particle beliefs.
        let family = rules.is_none() && p.choice("hypotheses", &["family", "grid"])? == "family";
        let hypotheses = match rules {
            None if family => Hypotheses {
                slip,
                ..Hypotheses::family()
            },
            None => Hypotheses {
                slip,
                ..Hypotheses::default()
            },
            Some(names) => {
                let rules = names
                    .iter()
                    .map(|n| {
                        Rule::parse(n).map_err(|e| {
                            anyhow::anyhow!("planner 'unified': parameter 'rules': {e}")
                        })
                    })
                    .collect::<anyhow::Result<Vec<_>>>()?;
                Hypotheses::uniform(rules, slip)
            }
        };
        let reinvigorate = p.f64("reinvigorate", d.reinvigorate)?;
        if !(0.0..1.0).contains(&reinvigorate) {
            anyhow::bail!(
                "planner 'unified': parameter 'reinvigorate' must be in [0, 1), got {reinvigorate}"
            );
        }
        let discount = p.f64("discount", d.discount)?;
        if !(discount > 0.0 && discount < 1.0) {
            anyhow::bail!(
                "planner 'unified': parameter 'discount' must be in (0, 1), got {discount}"
            );
        }
        Ok(UnifiedConfig {
            nested,
            queries: p.usize_max("queries", d.queries, 200_000)?.max(1),
            depth: p.usize_max("depth", d.depth, 50)?.max(1),
            discount,
            particles: p.usize_max("particles", d.particles, 100_000)?.max(1),
            reinvigorate,
            temper: p.f64_min("temper", d.temper, 0.0)?,
            observe_every: p.usize_max("observe_every", d.observe_every, 1000)?,
            interaction_seconds: p.f64_range(
                "interaction_seconds",
                d.interaction_seconds,
                0.1,
                600.0,
            )?,
            human_period: d.human_period,
            table_samples: p.usize_max("table_samples", d.table_samples, 64)?,
            reveal: d.reveal,
            yield_seconds: p.f64_range("yield_seconds", d.yield_seconds, 0.0, 600.0)?,
            hypotheses,
            exact_belief: family,
        })
    }
}

/// Seed of the planner that fills the later interactions' tables: fixed, so that the tables
/// are a function of the scene alone.
const LATER_TABLE_SEED: u64 = 0x1a7e5;

/// The belief over z (follower, leader) under which the later tables' manoeuvres are chosen:
/// the robot plays each style as it would against a follower, the role it means to keep, and
/// a leader's cell shows what a leader does to that plan. Two other choices failed. Under the
/// robot's current belief, an uncertain start of an interaction picked compromise manoeuvres
/// that did about equally against either role, so later interactions looked as if the role did
/// not matter and the search merged freely: that taught 2 of the 10 simulation-1 drivers of
/// seed 1 to lead (traced on driver 2, interactions 4-6). Choosing each cell's manoeuvre
/// knowing its role made a leader look cheap at the intersection, where giving way to a known
/// leader costs little (the intersection test in tests/core/unified_behaviour.rs failed).
const LATER_PZ: [f64; 2] = [1.0, 0.0];

/// What the later tables depend on; they are recomputed only when it changes.
#[derive(Clone, Debug, PartialEq)]
struct LaterKey {
    scene: Scene,
    dt: f64,
    weights: RewardWeights,
    starts: Vec<State>,
    nested: NestedConfig,
    /// Interaction length, human re-decision period, yield time.
    seconds: [f64; 3],
    table_samples: usize,
}

/// Start states sampled for the later interactions' tables.
const LATER_STARTS: usize = 4;

/// What the last interaction-level search found.
#[derive(Clone, Debug, PartialEq)]
pub struct StyleSearch {
    pub table: OutcomeTable,
    /// The tables of the later interactions ([`InteractionModel::future`]).
    pub future: Vec<OutcomeTable>,
    pub style: Style,
    /// Q estimate of each style at the root, by [`Style::index`] (NaN when not tried).
    pub q: [f64; 3],
    pub queries: usize,
    pub depth_reached: usize,
}

/// Expands both styles at every node.
struct StyleActions;

impl ActionGenerator<AsPomdp<InteractionModel>> for StyleActions {
    fn next_action(
        &mut self,
        _p: &AsPomdp<InteractionModel>,
        _n: &Context<'_, AsPomdp<InteractionModel>>,
        _r: &mut SimRng,
    ) -> Style {
        Style::Merge
    }
    fn all_actions(
        &mut self,
        _p: &AsPomdp<InteractionModel>,
        _n: &Context<'_, AsPomdp<InteractionModel>>,
        out: &mut Vec<Style>,
    ) {
        out.extend_from_slice(&Style::ALL);
    }
}

pub struct Unified {
    pub config: UnifiedConfig,
    pub inner: Stackelberg,
    pub evidence: Evidence,
    pub belief: HumanBelief,
    history: Vec<InteractionEvents>,
    style: Option<Style>,
    pub last_search: Option<StyleSearch>,
    later: Option<(LaterKey, Vec<OutcomeTable>)>,
    rng: SimRng,
    /// Draws the human's manoeuvres of the outcome tables' sampled plays.
    table_rng: SimRng,
    last_robot: Control,
}

impl Unified {
    pub fn new(config: UnifiedConfig, seed: u64) -> Self {
        let rng = SimRng::seed_from_u64(seed ^ 0xbe11ef);
        let belief = if config.exact_belief {
            HumanBelief::exact(config.hypotheses.clone(), rng)
        } else {
            HumanBelief::new(
                config.hypotheses.clone(),
                config.particles,
                config.reinvigorate,
                rng,
            )
        };
        Unified {
            inner: Stackelberg::new(config.nested.clone(), seed),
            evidence: Evidence::new(
                config.nested.human.clone(),
                config.temper,
                config.observe_every,
            ),
            belief,
            history: vec![],
            style: None,
            last_search: None,
            later: None,
            rng: SimRng::seed_from_u64(seed ^ 0x5ea7c4),
            table_rng: SimRng::seed_from_u64(seed ^ 0x7ab1e5),
            last_robot: Control::ZERO,
            config,
        }
    }

    /// Params: those of Stackelberg plus `queries`, `depth`, `discount`, `particles`,
    /// `reinvigorate`, `temper`, `observe_every`, `interaction_seconds` (the trial's length: set
    /// it to the protocol's steps x dt), `yield_seconds`, `rules` (a list of rule names, uniform
    /// prior, held by particles), `hypotheses` (`family`, the default: the broad family with the
    /// exact belief; or `grid`: the earlier hand-picked rules, held by particles), `slip` and
    /// `table_samples` (plays of each outcome-table cell with the human drawn from pi_H).
    pub fn from_params(params: &toml::Table, seed: u64) -> anyhow::Result<Self> {
        let p = Params::new("unified", params);
        let config = UnifiedConfig::from_params(&p)?;
        p.finish()?;
        Ok(Unified::new(config, seed))
    }

    /// This interaction's style, once chosen.
    pub fn style(&self) -> Option<Style> {
        self.style
    }

    /// Runs the interaction-level search from `state` (the start of the interaction) and the
    /// current belief; sets and returns the style.
    pub fn choose_style(&mut self, world: &World, state: &State) -> StyleSearch {
        let pz = self.belief.pz();
        let table = self.config.outcome_table(
            &mut self.inner,
            world,
            state,
            (self.last_robot, pz),
            &mut self.table_rng,
        );
        let future = self.later_tables(world, state);
        let search = self.search_styles(table, future);
        self.style = Some(search.style);
        self.last_search = Some(search.clone());
        search
    }

    /// The later interactions' tables ([`InteractionModel::future`]): from [`LATER_STARTS`]
    /// start states drawn with a fixed seed (or from the nominal start alone when this
    /// interaction starts there: a study block without jitter), each style's manoeuvre chosen
    /// under [`LATER_PZ`]. They depend only on the scene and the configuration, so they are
    /// computed once and reused while those stay the same.
    fn later_tables(&mut self, world: &World, state: &State) -> Vec<OutcomeTable> {
        let nominal = world.start::<SimRng>(None);
        let jittered = (state.human, state.robot) != (nominal.human, nominal.robot);
        let mut rng = SimRng::seed_from_u64(LATER_TABLE_SEED);
        let starts: Vec<State> = if jittered {
            (0..LATER_STARTS)
                .map(|_| world.start(Some(&mut rng)))
                .collect()
        } else {
            vec![nominal]
        };
        let key = LaterKey {
            scene: world.scene.clone(),
            dt: world.dt,
            weights: world.weights,
            starts,
            nested: self.config.nested.clone(),
            seconds: [
                self.config.interaction_seconds,
                self.config.human_period,
                self.config.yield_seconds,
            ],
            table_samples: self.config.table_samples,
        };
        if let Some((k, tables)) = &self.later
            && *k == key
        {
            return tables.clone();
        }
        let mut fresh = Stackelberg::new(key.nested.clone(), LATER_TABLE_SEED);
        let mut draws = SimRng::seed_from_u64(LATER_TABLE_SEED ^ 0xd4a5);
        let c = &self.config;
        let tables: Vec<OutcomeTable> = key
            .starts
            .iter()
            .map(|s| c.outcome_table(&mut fresh, world, s, (Control::ZERO, LATER_PZ), &mut draws))
            .collect();
        self.later = Some((key, tables.clone()));
        tables
    }

    /// POMCPOW over the interaction-level MOMDP: `table` for this interaction, `future` for the
    /// later ones ([`InteractionModel::future`]).
    pub fn search_styles(&mut self, table: OutcomeTable, future: Vec<OutcomeTable>) -> StyleSearch {
        let span = future.iter().fold(table.span(), |m, t| m.max(t.span()));
        let keep = self.config.hypotheses.window().max(1);
        let model = InteractionModel {
            table: table.clone(),
            future: future.clone(),
            hypotheses: self.config.hypotheses.clone(),
            reveal: self.config.reveal,
            discount: self.config.discount,
            keep,
        };
        let params = SolverParams {
            tree_queries: self.config.queries,
            max_depth: Some(self.config.depth),
            ucb: span,
            action_widening: false,
            k_obs: 4.0,
            alpha_obs: 0.5,
            ..SolverParams::default()
        };
        let leaf = RolloutPolicy(
            |p: &AsPomdp<InteractionModel>,
             s: &MomdpState<Observed, belief::Latent>,
             _: &mut SimRng| { informed_style(&p.0, &s.x, &s.y) },
        );
        let mut solver = Pomcpow::new(AsPomdp(model), params, leaf, StyleActions)
            .expect("valid POMCPOW parameters");
        let start = self.history.len().saturating_sub(keep);
        let root = MomdpBelief {
            x: Observed {
                history: self.history[start..].to_vec(),
                played: 0,
                start: 0,
            },
            latent: self.belief.particles.clone(),
        };
        let result = solver
            .search(&root, &mut self.rng)
            .expect("the interaction-level MOMDP has actions and no terminal states");
        let mut q = [f64::NAN; 3];
        for r in &result.root {
            q[r.action.index()] = r.q;
        }
        StyleSearch {
            table,
            future,
            style: result.action,
            q,
            queries: result.stats.queries,
            depth_reached: result.stats.max_depth_reached,
        }
    }
}

impl Planner for Unified {
    fn name(&self) -> &'static str {
        "unified"
    }

    fn begin_interaction(&mut self, world: &World, history: &[InteractionEvents]) {
        self.history = history.to_vec();
        self.belief.next_interaction(history);
        self.evidence.reset();
        self.inner.begin_interaction(world, history);
        self.style = None;
        self.last_robot = Control::ZERO;
    }

    fn carries_belief(&self) -> bool {
        true
    }

    fn observe(&mut self, world: &World, prev: &State, human: Control, robot: Control) {
        if let Some(ll) = self.evidence.observe(world, prev, human, robot) {
            self.belief.observe(ll, &self.history);
        }
        self.last_robot = robot;
    }

    fn plan(&mut self, world: &World, obs: &Observation) -> Plan {
        let mut iterations = 0;
        let style = match self.style {
            Some(s) => s,
            None => {
                let search = self.choose_style(world, &obs.state);
                iterations += search.queries as u64;
                search.style
            }
        };
        let elapsed = obs.state.tick as f64 * world.dt;
        let yield_from = self.config.interaction_seconds - self.config.yield_seconds;
        if style == Style::MergeThenYield && elapsed >= yield_from {
            let intent = table::yield_intent(&world.scene, &obs.state);
            return self.inner.commit(world, &obs.state, intent, iterations);
        }
        let eval = self.inner.evaluate(world, &obs.state, self.last_robot);
        let best = table::best_for_style(world.scene.kind, &eval, style, self.belief.pz());
        self.inner.commit(
            world,
            &obs.state,
            eval.robot[best],
            iterations + eval.rollouts,
        )
    }

    fn belief(&self) -> Vec<Hypothesis> {
        self.belief.hypotheses()
    }
}
