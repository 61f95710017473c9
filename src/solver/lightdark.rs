//! SimpleLightDark (the "Light Dark" of the POMCPOW paper, POMDPModels.jl's
//! `SimpleLightDark`): find the origin on an integer line, where the observations are only
//! precise near the light at 10, then stop there.

use rand::Rng;
use rand_distr::StandardNormal;
use serde::Serialize;

use super::value_iteration::{ValueTable, value_iteration};
use crate::solver::pomdp::{FiniteActions, Pomdp, SimRng, Step};

/// Integer states `-radius..=radius`, plus `radius + 1` for "stopped" (terminal).
/// Actions {-10, -1, 0, 1, 10}: 0 stops (+100 at the origin, -100 elsewhere), others move by `a`
/// (clamped) for -1. Observation `o ~ Normal(s', |s' - light| + 0.0001)`. Discount 0.95.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SimpleLightDark {
    pub discount: f64,
    pub correct_reward: f64,
    pub incorrect_reward: f64,
    pub move_reward: f64,
    pub light: i32,
    pub radius: i32,
}

impl Default for SimpleLightDark {
    fn default() -> Self {
        Self {
            discount: 0.95,
            correct_reward: 100.0,
            incorrect_reward: -100.0,
            move_reward: -1.0,
            light: 10,
            radius: 60,
        }
    }
}

const ACTIONS: [i32; 5] = [-10, -1, 0, 1, 10];

/// Episodes are cut after this many steps (as in POMDPModels.jl's benchmark).
pub const LIGHTDARK_MAX_STEPS: usize = 100;

impl SimpleLightDark {
    /// Uniform on `-radius/2..=radius/2` (-30..30).
    pub fn initial_state(&self, rng: &mut SimRng) -> i32 {
        rng.random_range(-self.radius / 2..=self.radius / 2)
    }

    pub fn terminal_state(&self) -> i32 {
        self.radius + 1
    }

    fn next_state(&self, s: i32, a: i32) -> i32 {
        if a == 0 {
            self.terminal_state()
        } else {
            (s + a).clamp(-self.radius, self.radius)
        }
    }

    fn reward(&self, s: i32, a: i32) -> f64 {
        match (a, s) {
            (0, 0) => self.correct_reward,
            (0, _) => self.incorrect_reward,
            _ => self.move_reward,
        }
    }

    fn obs_sd(&self, sp: i32) -> f64 {
        (sp - self.light).abs() as f64 + 0.0001
    }

    /// Value iteration on the fully observable MDP (the paper's leaf estimate for POMCPOW).
    pub fn mdp_values(&self) -> MdpValue {
        let lo = -self.radius;
        let n = (2 * self.radius + 2) as usize;
        let index = |s: i32| (s - lo) as usize;
        let table = value_iteration(
            n,
            ACTIONS.len(),
            self.discount,
            |i| i + 1 == n,
            |i, ai, out| {
                let s = i as i32 + lo;
                let a = ACTIONS[ai];
                out.push((1.0, index(self.next_state(s, a)), self.reward(s, a)));
            },
            1e-12,
            10_000,
        );
        MdpValue { lo, table }
    }
}

/// The fully observable value V(s) of SimpleLightDark.
#[derive(Clone, Debug)]
pub struct MdpValue {
    lo: i32,
    pub table: ValueTable,
}

impl MdpValue {
    pub fn value(&self, s: i32) -> f64 {
        let i = s - self.lo;
        if i < 0 {
            0.0
        } else {
            self.table.values.get(i as usize).copied().unwrap_or(0.0)
        }
    }
}

impl Pomdp for SimpleLightDark {
    type State = i32;
    type Action = i32;
    type Obs = f64;

    fn generate(&self, s: &i32, a: &i32, rng: &mut SimRng) -> Step<i32, f64> {
        let next = self.next_state(*s, *a);
        let z: f64 = rng.sample(StandardNormal);
        Step {
            next,
            obs: next as f64 + self.obs_sd(next) * z,
            reward: self.reward(*s, *a),
        }
    }

    fn transition(&self, s: &i32, a: &i32, _rng: &mut SimRng) -> (i32, f64) {
        (self.next_state(*s, *a), self.reward(*s, *a))
    }

    fn obs_weight(&self, _s: &i32, _a: &i32, sp: &i32, o: &f64) -> f64 {
        let sd = self.obs_sd(*sp);
        let z = (o - *sp as f64) / sd;
        (-0.5 * z * z).exp() / (sd * (2.0 * std::f64::consts::PI).sqrt())
    }

    fn is_terminal(&self, s: &i32) -> bool {
        s.abs() > self.radius
    }

    fn discount(&self) -> f64 {
        self.discount
    }
}

impl FiniteActions for SimpleLightDark {
    fn actions(&self) -> &[i32] {
        &ACTIONS
    }
}
