//! Noise (eq. user2): Stackelberg's plan with zero-mean Gaussian noise on every step's control,
//! a_R^t = a_R^{*,t} + eps^t, eps^t ~ N(0, Sigma). Sigma is the protocol's covariance over
//! (steer, accel); the noise has its own seeded stream, so the underlying plan is exactly
//! Stackelberg's for the same seed.

use super::params::Params;
use super::stackelberg::{NestedConfig, Stackelberg};
use super::{Observation, Plan, Planner};
use crate::influence::history::InteractionEvents;
use crate::world::World;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

pub struct Noise {
    pub inner: Stackelberg,
    /// Lower-triangular Cholesky factor of Sigma.
    chol: [[f64; 2]; 2],
    rng: ChaCha8Rng,
}

impl Noise {
    /// `steer_sd` (curvature 1/m), `accel_sd` (m/s^2) and their correlation.
    pub fn new(
        config: NestedConfig,
        steer_sd: f64,
        accel_sd: f64,
        correlation: f64,
        seed: u64,
    ) -> Self {
        let rho = correlation.clamp(-1.0, 1.0);
        Noise {
            inner: Stackelberg::new(config, seed),
            chol: [
                [steer_sd, 0.0],
                [rho * accel_sd, accel_sd * (1.0 - rho * rho).sqrt()],
            ],
            rng: ChaCha8Rng::seed_from_u64(seed ^ 0x6e6f_6973_6521),
        }
    }

    /// Params: those of Stackelberg, plus `steer_sd` (default 0.01), `accel_sd` (default 1.0)
    /// and `correlation` (default 0).
    pub fn from_params(params: &toml::Table, seed: u64) -> anyhow::Result<Self> {
        let p = Params::new("noise", params);
        let config = NestedConfig::from_params(&p)?;
        let steer_sd = p.f64_min("steer_sd", 0.01, 0.0)?;
        let accel_sd = p.f64_min("accel_sd", 1.0, 0.0)?;
        let corr = p.f64("correlation", 0.0)?;
        if !(-1.0..=1.0).contains(&corr) {
            anyhow::bail!(
                "planner 'noise': parameter 'correlation' must be in [-1, 1], got {corr}"
            );
        }
        p.finish()?;
        Ok(Noise::new(config, steer_sd, accel_sd, corr, seed))
    }

    /// Sigma = L L^T.
    pub fn covariance(&self) -> [[f64; 2]; 2] {
        let l = self.chol;
        [
            [l[0][0] * l[0][0], l[0][0] * l[1][0]],
            [l[0][0] * l[1][0], l[1][0] * l[1][0] + l[1][1] * l[1][1]],
        ]
    }
}

impl Planner for Noise {
    fn name(&self) -> &'static str {
        "noise"
    }

    fn begin_interaction(&mut self, world: &World, history: &[InteractionEvents]) {
        self.inner.begin_interaction(world, history);
    }

    fn plan(&mut self, world: &World, obs: &Observation) -> Plan {
        let mut plan = self.inner.plan(world, obs);
        let l = self.chol;
        for u in &mut plan.controls {
            let n0: f64 = StandardNormal.sample(&mut self.rng);
            let n1: f64 = StandardNormal.sample(&mut self.rng);
            u.steer += l[0][0] * n0;
            u.accel += l[1][0] * n0 + l[1][1] * n1;
        }
        plan
    }
}
