//! Latent (eq. E4, QMDP): a point estimate of z and of a *constant* phi, planning as if both were
//! known and fixed.
//!
//! phi is taken to be constant (no g_l, eq. I4 reduced to phi' = phi): the human is assumed to
//! play the same role in every interaction, with some frequency. Latent learns that frequency
//! from the roles it inferred in all past interactions (a Beta(1, 1) count, no forgetting, since a
//! constant rule never changes), so its estimate converges to a constant rule and lags when the
//! human's rule changes. Within an interaction, z-hat is the most probable role given that prior
//! and this interaction's evidence ([`super::evidence`]); the robot then plans against that role
//! as if it were certain (QMDP: no information gathering): against a follower it solves
//! Stackelberg's nested problem, against a leader it best-responds to the leader's predicted
//! manoeuvre.

use super::evidence::Evidence;
use super::params::Params;
use super::stackelberg::{NestedConfig, Stackelberg, argmax};
use super::{Hypothesis, Observation, Plan, Planner};
use crate::influence::history::InteractionEvents;
use crate::influence::human::{Rule, Z};
use crate::world::{Control, State, World};

pub struct Latent {
    pub inner: Stackelberg,
    pub evidence: Evidence,
    /// The role inferred for each finished interaction (None: no decisive evidence).
    pub inferred: Vec<Option<Z>>,
    /// |log-likelihood ratio| an interaction needs for its role to count.
    pub threshold: f64,
    observed: usize,
    last_robot: Control,
}

impl Latent {
    pub fn new(config: NestedConfig, temper: f64, every: usize, threshold: f64, seed: u64) -> Self {
        let evidence = Evidence::new(config.human.clone(), temper, every);
        Latent {
            inner: Stackelberg::new(config, seed),
            evidence,
            inferred: vec![],
            threshold,
            observed: 0,
            last_robot: Control::ZERO,
        }
    }

    /// Params: those of Stackelberg, plus `temper` (0.2), `observe_every` (1) and `threshold`
    /// (2.0).
    pub fn from_params(params: &toml::Table, seed: u64) -> anyhow::Result<Self> {
        let p = Params::new("latent", params);
        let config = NestedConfig::from_params(&p)?;
        let temper = p.f64_min("temper", 0.2, 0.0)?;
        let every = p.usize("observe_every", 1)?;
        let threshold = p.f64_min("threshold", 2.0, 0.0)?;
        p.finish()?;
        Ok(Latent::new(config, temper, every, threshold, seed))
    }

    /// Estimated probability that the human plays leader in an interaction (the constant phi).
    pub fn p_leader(&self) -> f64 {
        let n = self.inferred.iter().flatten().count() as f64;
        let leaders = self
            .inferred
            .iter()
            .flatten()
            .filter(|z| **z == Z::Leader)
            .count() as f64;
        (1.0 + leaders) / (2.0 + n)
    }

    /// The point estimate of the constant rule phi.
    pub fn phi_hat(&self) -> Rule {
        Rule::Fixed(if self.p_leader() > 0.5 {
            Z::Leader
        } else {
            Z::Follower
        })
    }

    /// P(leader) for this interaction: the constant-phi prior updated with this interaction's
    /// evidence.
    pub fn pz_leader(&self) -> f64 {
        let p = self.p_leader();
        let logit = (p / (1.0 - p)).ln() + self.evidence.llr();
        1.0 / (1.0 + (-logit).exp())
    }

    /// The point estimate z-hat.
    pub fn z_hat(&self) -> Z {
        if self.pz_leader() > 0.5 {
            Z::Leader
        } else {
            Z::Follower
        }
    }

    /// Closes the interaction whose evidence is held.
    fn close_interaction(&mut self) {
        if self.observed > 0 {
            let llr = self.evidence.llr();
            self.inferred.push(if llr > self.threshold {
                Some(Z::Leader)
            } else if llr < -self.threshold {
                Some(Z::Follower)
            } else {
                None
            });
        }
        self.evidence.reset();
        self.observed = 0;
        self.last_robot = Control::ZERO;
    }
}

impl Planner for Latent {
    fn name(&self) -> &'static str {
        "latent"
    }

    fn begin_interaction(&mut self, world: &World, history: &[InteractionEvents]) {
        self.close_interaction();
        self.inner.begin_interaction(world, history);
    }

    fn carries_belief(&self) -> bool {
        true
    }

    fn observe(&mut self, world: &World, prev: &State, human: Control, robot: Control) {
        self.evidence.observe(world, prev, human, robot);
        self.observed += 1;
        self.last_robot = robot;
    }

    fn plan(&mut self, world: &World, obs: &Observation) -> Plan {
        let z = self.z_hat();
        let eval = self.inner.evaluate(world, &obs.state, self.last_robot);
        let best = argmax((0..eval.robot.len()).map(|i| eval.outcome(i, z).robot));
        self.inner
            .commit(world, &obs.state, eval.robot[best], eval.rollouts)
    }

    fn belief(&self) -> Vec<Hypothesis> {
        let p = self.p_leader();
        let pz = self.pz_leader();
        vec![
            Hypothesis {
                name: "phi=fixed:follower".into(),
                probability: 1.0 - p,
            },
            Hypothesis {
                name: "phi=fixed:leader".into(),
                probability: p,
            },
            Hypothesis {
                name: "z=follower".into(),
                probability: 1.0 - pz,
            },
            Hypothesis {
                name: "z=leader".into(),
                probability: pz,
            },
        ]
    }
}
