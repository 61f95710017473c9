//! Rule-based humans of simulation 2: z by the environment's rule phi (eq. I3), phi by the
//! long-term dynamics of [`crate::toys::adaptation`] (eq. I4), which depend on the robot.

use crate::toys::adaptation::{AdaptState, Adaptation, Switch};
use crate::toys::{Environment, RobotMemory, ToyKind};
use glam::DVec3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// What the human did at the end of an interaction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ToyResponse {
    /// The human's z for the next interaction.
    pub z_next: f64,
    /// The paper's success count for this interaction.
    pub success: bool,
    /// phi held during the interaction, and how it changed afterwards.
    pub phi: usize,
    pub switch: Switch,
}

/// A simulated human of a simulation-2 environment.
#[derive(Clone, Debug)]
pub struct ToyHuman {
    pub kind: ToyKind,
    pub adaptation: Adaptation,
    pub state: AdaptState,
    pub z: f64,
    rng: ChaCha8Rng,
}

impl ToyHuman {
    pub fn new(kind: ToyKind, adaptation: Adaptation, phi: usize, z: f64, seed: u64) -> Self {
        ToyHuman {
            kind,
            adaptation,
            state: AdaptState::new(phi),
            z,
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }

    pub fn env(&self) -> &'static dyn Environment {
        self.kind.env()
    }

    pub fn phi(&self) -> usize {
        self.state.phi as usize
    }

    pub fn phi_name(&self) -> &'static str {
        self.env().phi_names()[self.phi()]
    }

    /// The end of an interaction: the human sees where the robot ended (and remembers the
    /// interactions before, `memory`), picks its next z with its rule, and updates its rule.
    pub fn respond(&mut self, robot_final: DVec3, memory: &RobotMemory) -> ToyResponse {
        let env = self.env();
        let phi = self.phi();
        let z_next = env.next_z(phi, self.z, robot_final, memory);
        let success = env.success(robot_final, z_next);
        let n_phi = env.phi_names().len();
        let switch = self
            .state
            .update(&self.adaptation, n_phi, success, &mut self.rng);
        self.z = z_next;
        ToyResponse {
            z_next,
            success,
            phi,
            switch,
        }
    }
}
