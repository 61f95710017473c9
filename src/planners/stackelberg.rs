//! Stackelberg (eqs. E2, E3): the robot plays first and the human best-responds, statically.
//!
//! a_R* = argmax_{a_R} R_R(s0, a_R, g(s0, a_R)) with g(s0, a_R) = argmax_{a_H} R_H(s0, a_R, a_H).
//! Both maximisations are over finite candidate sets (robot: [`super::candidates`], human: the
//! human model's intents), so the nested argmax is exact over them: every robot candidate gets the
//! human's best response by enumeration, and the robot takes the candidate whose response gives it
//! the highest R_R. phi is constant and known ("plays second"), so the MOMDP reduces to an MDP.

use super::candidates::{CandidateConfig, intent_controls, robot_candidates};
use super::lookahead::LookaheadCache;
use super::params::Params;
use super::{Observation, Plan, PlanStats, Planner};
use crate::influence::human::{
    HumanModel, Intent, Lookahead, Outcome, Policy, RobotExpectation, Shaping, Z, robot_ahead,
    rollout, yielding,
};
use crate::world::{Control, State, World};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Settings shared by the planners built on the nested problem.
#[derive(Clone, Debug, PartialEq)]
pub struct NestedConfig {
    /// Look-ahead horizon of both players (s).
    pub horizon: f64,
    /// Look-ahead step (s).
    pub step: f64,
    /// Ticks of controls each plan carries (the thread runs them until the next plan).
    pub plan_ticks: usize,
    pub candidates: CandidateConfig,
    pub human: HumanModel,
    pub shaping: Shaping,
}

impl Default for NestedConfig {
    fn default() -> Self {
        NestedConfig {
            horizon: 4.0,
            step: 0.2,
            plan_ticks: 20,
            candidates: CandidateConfig::default(),
            human: HumanModel::default(),
            shaping: Shaping::default(),
        }
    }
}

impl NestedConfig {
    /// Reads `horizon`, `step`, `plan_ticks`, `samples`, `accels`, `beta` (the human model's
    /// rationality) from a protocol table.
    pub fn from_params(p: &Params) -> anyhow::Result<Self> {
        let d = NestedConfig::default();
        let mut human = d.human.clone();
        human.beta = p.f64_min("beta", human.beta, 0.0)?;
        human.horizon = p.f64_range("human_horizon", human.horizon, 0.05, 20.0)?;
        Ok(NestedConfig {
            horizon: p.f64_range("horizon", d.horizon, 0.05, 20.0)?,
            step: p.f64_range("step", d.step, 0.01, 5.0)?,
            plan_ticks: p.usize_max("plan_ticks", d.plan_ticks, 1000)?.max(1),
            candidates: CandidateConfig {
                accels: p.f64_list("accels", &d.candidates.accels)?,
                samples: p.usize_max("samples", d.candidates.samples, 1000)?,
                accel_range: d.candidates.accel_range,
            },
            human,
            shaping: d.shaping,
        })
    }
}

/// The solution of the nested problem over given candidate sets.
#[derive(Clone, Debug, PartialEq)]
pub struct Nested {
    /// For each robot candidate: the index of the human's best response.
    pub responses: Vec<usize>,
    /// For each robot candidate: the outcome against that response.
    pub outcomes: Vec<Outcome>,
    /// Index of the robot's best candidate.
    pub best: usize,
    /// Rollouts evaluated.
    pub rollouts: u64,
}

/// Enumerates the nested argmax: human best response per robot candidate, robot best candidate.
/// Ties go to the first candidate, so the answer is deterministic.
pub fn solve_nested(
    la: &Lookahead,
    state: &State,
    robot: &[Intent],
    human: &[Intent],
    steps: usize,
    shaping: &Shaping,
) -> Nested {
    let mut responses = Vec::with_capacity(robot.len());
    let mut outcomes = Vec::with_capacity(robot.len());
    let scene = &la.world.scene;
    // A follower sees the robot's plan (eq. E3): a robot ahead that commits to blocking gets the
    // lane, and the follower chooses among the manoeuvres that stay in its own lane.
    let kept = yielding(human.to_vec(), scene, state);
    let ahead = robot_ahead(scene, state);
    let mut rollouts = 0;
    for &r in robot {
        let rp = Policy::Intent(r);
        let mut best: Option<(usize, Outcome)> = None;
        for (j, &h) in human.iter().enumerate() {
            if r.block && ahead && !kept.contains(&h) {
                continue;
            }
            rollouts += 1;
            let o = rollout(la, state, &Policy::Intent(h), &rp, steps, shaping);
            if best.as_ref().is_none_or(|(_, b)| o.human > b.human) {
                best = Some((j, o));
            }
        }
        let (j, o) = best.expect("at least one human candidate");
        responses.push(j);
        outcomes.push(o);
    }
    let best = argmax(outcomes.iter().map(|o| o.robot));
    Nested {
        responses,
        outcomes,
        best,
        rollouts,
    }
}

/// Outcomes of each robot candidate against each role of the human: `[follower, leader]`.
/// The follower best-responds to each robot candidate (it sees the plan, eq. I7); the leader
/// plays `leader` whatever the robot does (it expects the robot to respond).
pub fn evaluate_roles(
    la: &Lookahead,
    state: &State,
    robot: &[Intent],
    human: &[Intent],
    leader: Intent,
    steps: usize,
    shaping: &Shaping,
) -> (Nested, Vec<Outcome>) {
    let nested = solve_nested(la, state, robot, human, steps, shaping);
    let lp = Policy::Intent(leader);
    let vs_leader = robot
        .iter()
        .map(|&r| rollout(la, state, &lp, &Policy::Intent(r), steps, shaping))
        .collect();
    (nested, vs_leader)
}

/// Index of the first maximum.
pub fn argmax(values: impl Iterator<Item = f64>) -> usize {
    let mut best = (0, f64::NEG_INFINITY);
    for (i, v) in values.enumerate() {
        if v > best.1 {
            best = (i, v);
        }
    }
    best.0
}

/// Each robot candidate's outcome against a follower and against a leader.
#[derive(Clone, Debug)]
pub struct RoleEvaluation {
    pub robot: Vec<Intent>,
    pub vs_follower: Vec<Outcome>,
    pub vs_leader: Vec<Outcome>,
    pub rollouts: u64,
}

impl RoleEvaluation {
    pub fn outcome(&self, i: usize, z: Z) -> &Outcome {
        match z {
            Z::Follower => &self.vs_follower[i],
            Z::Leader => &self.vs_leader[i],
        }
    }

    /// Expected R_R of candidate `i` under a belief over z (by [`Z::index`]).
    pub fn expected(&self, i: usize, pz: [f64; 2]) -> f64 {
        pz[0] * self.vs_follower[i].robot + pz[1] * self.vs_leader[i].robot
    }
}

/// The Stackelberg planner.
pub struct Stackelberg {
    pub config: NestedConfig,
    rng: ChaCha8Rng,
    cache: LookaheadCache,
    /// The last chosen intent and the tick it was chosen at (offered again next call).
    previous: Option<(Intent, u32)>,
    /// The last solve, for planners built on this one.
    pub last: Option<(Vec<Intent>, Nested)>,
}

impl Stackelberg {
    pub fn new(config: NestedConfig, seed: u64) -> Self {
        Stackelberg {
            config,
            rng: ChaCha8Rng::seed_from_u64(seed),
            cache: LookaheadCache::default(),
            previous: None,
            last: None,
        }
    }

    pub fn from_params(params: &toml::Table, seed: u64) -> anyhow::Result<Self> {
        let p = Params::new("stackelberg", params);
        let config = NestedConfig::from_params(&p)?;
        p.finish()?;
        Ok(Stackelberg::new(config, seed))
    }

    /// The robot candidates for this call (grid, random samples, previous plan).
    pub fn candidates(&mut self, world: &World, state: &State) -> Vec<Intent> {
        let previous = self
            .previous
            .map(|(i, t)| i.advanced(state.tick.saturating_sub(t) as f64 * world.dt));
        robot_candidates(
            world.scene.kind,
            &self.config.candidates,
            self.config.horizon,
            previous,
            &mut self.rng,
        )
    }

    /// The human's intent as a leader: its most probable manoeuvre when it expects the robot to
    /// respond to it, seeing the robot's last control.
    pub fn leader_intent(&mut self, world: &World, state: &State, robot_last: Control) -> Intent {
        let la = self.cache.get(world, self.config.human.step);
        self.config
            .human
            .action_distribution_in(&la, state, Z::Leader, &RobotExpectation::Repeat(robot_last))
            .best()
            .intent
    }

    /// Robot candidates with their outcomes against each role (see [`evaluate_roles`]).
    pub fn evaluate(
        &mut self,
        world: &World,
        state: &State,
        robot_last: Control,
    ) -> RoleEvaluation {
        let leader = self.leader_intent(world, state, robot_last);
        let robot = self.candidates(world, state);
        let human = self.config.human.intents(world.scene.kind);
        let la = self.cache.get(world, self.config.step);
        let steps = la.steps(self.config.horizon);
        let (nested, vs_leader) = evaluate_roles(
            &la,
            state,
            &robot,
            &human,
            leader,
            steps,
            &self.config.shaping,
        );
        RoleEvaluation {
            rollouts: nested.rollouts + robot.len() as u64 + human.len() as u64 * 3,
            robot,
            vs_follower: nested.outcomes,
            vs_leader,
        }
    }

    /// Remembers the chosen intent (offered again on the next call) and turns it into a plan.
    pub fn commit(
        &mut self,
        world: &World,
        state: &State,
        intent: Intent,
        iterations: u64,
    ) -> Plan {
        self.previous = Some((intent, state.tick));
        Plan {
            controls: intent_controls(world, state, intent, self.config.plan_ticks),
            stats: PlanStats {
                iterations,
                depth: (self.config.horizon / self.config.step).round() as u32,
            },
        }
    }

    /// Solves the nested problem over this call's candidates, without committing to a choice.
    pub fn solve_all(&mut self, world: &World, state: &State) -> (Vec<Intent>, Nested) {
        let robot = self.candidates(world, state);
        let human = self.config.human.intents(world.scene.kind);
        let la = self.cache.get(world, self.config.step);
        let steps = la.steps(self.config.horizon);
        let nested = solve_nested(&la, state, &robot, &human, steps, &self.config.shaping);
        (robot, nested)
    }

    /// Solves the nested problem at `state` and returns the chosen intent.
    pub fn solve(&mut self, world: &World, state: &State) -> (Intent, Nested) {
        let (robot, nested) = self.solve_all(world, state);
        let chosen = robot[nested.best];
        self.previous = Some((chosen, state.tick));
        self.last = Some((robot, nested.clone()));
        (chosen, nested)
    }
}

impl Planner for Stackelberg {
    fn name(&self) -> &'static str {
        "stackelberg"
    }

    fn begin_interaction(
        &mut self,
        _world: &World,
        _history: &[crate::influence::history::InteractionEvents],
    ) {
        self.previous = None;
    }

    fn plan(&mut self, world: &World, obs: &Observation) -> Plan {
        let (intent, nested) = self.solve(world, &obs.state);
        Plan {
            controls: intent_controls(world, &obs.state, intent, self.config.plan_ticks),
            stats: PlanStats {
                iterations: nested.rollouts,
                depth: (self.config.horizon / self.config.step).round() as u32,
            },
        }
    }
}
