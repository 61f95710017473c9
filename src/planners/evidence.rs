//! Evidence about the human's role z from its observed actions: the per-tick likelihood
//! p(a_H | s, z) of the human model (eqs. I2, I5), accumulated over an interaction.
//!
//! The human is modelled as seeing the robot's last control ([`RobotExpectation::Repeat`]), as
//! the simulated humans do. Log-likelihoods are tempered (multiplied by `temper` < 1) because
//! consecutive actions of a driver are strongly correlated; counting every tick as independent
//! evidence would make the belief overconfident.

use super::lookahead::LookaheadCache;
use crate::influence::human::{HumanModel, RobotExpectation, Z};
use crate::world::{Control, State, World};

#[derive(Clone, Debug)]
pub struct Evidence {
    pub model: HumanModel,
    /// Exponent on each tick's likelihood.
    pub temper: f64,
    /// Use every n-th tick (1 = every tick): keeps headless runs cheap.
    pub every: usize,
    /// Tempered log-likelihood of each z over the current interaction, by [`Z::index`].
    pub log_lik: [f64; 2],
    cache: LookaheadCache,
    last_robot: Control,
    ticks: usize,
}

impl Evidence {
    pub fn new(model: HumanModel, temper: f64, every: usize) -> Self {
        Evidence {
            model,
            temper,
            every: every.max(1),
            log_lik: [0.0; 2],
            cache: LookaheadCache::default(),
            last_robot: Control::ZERO,
            ticks: 0,
        }
    }

    /// Starts a new interaction.
    pub fn reset(&mut self) {
        self.log_lik = [0.0; 2];
        self.last_robot = Control::ZERO;
        self.ticks = 0;
    }

    /// Takes one tick: the state before it, the human's and the robot's controls. Returns the
    /// tempered log-likelihood of this tick's human action under each z, when this tick is used.
    pub fn observe(
        &mut self,
        world: &World,
        prev: &State,
        human: Control,
        robot: Control,
    ) -> Option<[f64; 2]> {
        let seen = self.last_robot;
        self.last_robot = robot;
        self.ticks += 1;
        if !(self.ticks - 1).is_multiple_of(self.every) {
            return None;
        }
        let la = self.cache.get(world, self.model.step);
        let l = self
            .model
            .likelihood_in(&la, prev, human, &RobotExpectation::Repeat(seen));
        let ll = Z::ALL.map(|z| self.temper * l[z.index()].max(1e-300).ln());
        for z in Z::ALL {
            self.log_lik[z.index()] += ll[z.index()];
        }
        Some(ll)
    }

    /// log p(leader) - log p(follower) over the interaction so far.
    pub fn llr(&self) -> f64 {
        self.log_lik[Z::Leader.index()] - self.log_lik[Z::Follower.index()]
    }
}
