//! The Tiger problem: two doors, a tiger behind one.

use rand::Rng;
use serde::Serialize;

use crate::solver::pomdp::{FiniteActions, Pomdp, SimRng, Step};

/// Where the tiger is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
pub enum TigerState {
    Left,
    Right,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
pub enum TigerAction {
    Listen,
    OpenLeft,
    OpenRight,
}

/// Which side the tiger was heard on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
pub enum TigerObs {
    Left,
    Right,
}

/// Listening costs 1 and is right with probability 0.85; opening the tiger's door costs 100,
/// the other door pays 10, and either door resets the tiger uniformly with an uninformative
/// observation. No terminal state; discount 0.95. Optimal V*(uniform) = 19.371.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Tiger {
    pub discount: f64,
    pub listen_accuracy: f64,
    pub listen_reward: f64,
    pub tiger_reward: f64,
    pub escape_reward: f64,
}

impl Default for Tiger {
    fn default() -> Self {
        Self {
            discount: 0.95,
            listen_accuracy: 0.85,
            listen_reward: -1.0,
            tiger_reward: -100.0,
            escape_reward: 10.0,
        }
    }
}

/// The optimal discounted value from the uniform belief (exact alpha-vector value iteration).
pub const TIGER_OPTIMAL_VALUE: f64 = 19.371;

const ACTIONS: [TigerAction; 3] = [
    TigerAction::Listen,
    TigerAction::OpenLeft,
    TigerAction::OpenRight,
];

impl Tiger {
    /// The uniform initial state (also the state after a door is opened).
    pub fn initial_state(&self, rng: &mut SimRng) -> TigerState {
        if rng.random::<bool>() {
            TigerState::Left
        } else {
            TigerState::Right
        }
    }

    fn reward(&self, s: TigerState, a: TigerAction) -> f64 {
        match (a, s) {
            (TigerAction::Listen, _) => self.listen_reward,
            (TigerAction::OpenLeft, TigerState::Left)
            | (TigerAction::OpenRight, TigerState::Right) => self.tiger_reward,
            _ => self.escape_reward,
        }
    }

    /// The exact Bayes update of `p = P(tiger left)` after `a` and `o`.
    pub fn exact_update(&self, p_left: f64, a: TigerAction, o: TigerObs) -> f64 {
        if a != TigerAction::Listen {
            return 0.5;
        }
        let q = self.listen_accuracy;
        let (l, r) = match o {
            TigerObs::Left => (q, 1.0 - q),
            TigerObs::Right => (1.0 - q, q),
        };
        l * p_left / (l * p_left + r * (1.0 - p_left))
    }
}

impl Pomdp for Tiger {
    type State = TigerState;
    type Action = TigerAction;
    type Obs = TigerObs;

    fn generate(
        &self,
        s: &TigerState,
        a: &TigerAction,
        rng: &mut SimRng,
    ) -> Step<TigerState, TigerObs> {
        let (next, reward) = self.transition(s, a, rng);
        let heard_left = if *a == TigerAction::Listen {
            (next == TigerState::Left) == rng.random_bool(self.listen_accuracy)
        } else {
            rng.random::<bool>()
        };
        let obs = if heard_left {
            TigerObs::Left
        } else {
            TigerObs::Right
        };
        Step { next, obs, reward }
    }

    fn transition(&self, s: &TigerState, a: &TigerAction, rng: &mut SimRng) -> (TigerState, f64) {
        let reward = self.reward(*s, *a);
        let next = if *a == TigerAction::Listen {
            *s
        } else {
            self.initial_state(rng)
        };
        (next, reward)
    }

    fn obs_weight(&self, _s: &TigerState, a: &TigerAction, sp: &TigerState, o: &TigerObs) -> f64 {
        if *a != TigerAction::Listen {
            return 0.5;
        }
        let correct = matches!(
            (sp, o),
            (TigerState::Left, TigerObs::Left) | (TigerState::Right, TigerObs::Right)
        );
        if correct {
            self.listen_accuracy
        } else {
            1.0 - self.listen_accuracy
        }
    }

    fn is_terminal(&self, _s: &TigerState) -> bool {
        false
    }

    fn discount(&self) -> f64 {
        self.discount
    }

    /// Two states: a belief node's particles are a few distinct `(s', r)`, merged.
    fn merges_particles(&self) -> bool {
        true
    }

    fn same_particle(&self, a: &TigerState, b: &TigerState) -> bool {
        a == b
    }
}

impl FiniteActions for Tiger {
    fn actions(&self) -> &[TigerAction] {
        &ACTIONS
    }
}
