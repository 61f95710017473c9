//! The robot's side of simulation 2: the planner interface, and Unified and Latent built on the
//! POMCPOW solver.

use super::{RobotMemory, T};
use glam::DVec3;

/// What the robot knows at the start of an interaction: the state (the human's z is observed, as
/// in the paper's implementation) and its memory of where it ended before.
#[derive(Clone, Copy, Debug)]
pub struct ToyObservation {
    pub interaction: usize,
    pub z: f64,
    pub memory: RobotMemory,
}

/// What the robot saw of one finished interaction.
#[derive(Clone, Copy, Debug)]
pub struct ToyStep {
    pub z: f64,
    /// The robot's memory before this interaction (what the human's rule could use).
    pub memory: RobotMemory,
    pub robot_final: DVec3,
    pub z_next: f64,
    pub success: bool,
}

/// A simulation-2 robot.
pub trait ToyPlanner: Send {
    fn name(&self) -> &'static str;
    /// The T actions of the coming interaction.
    fn plan(&mut self, obs: &ToyObservation) -> [DVec3; T];
    /// The interaction's outcome, for the belief.
    fn observe(&mut self, step: &ToyStep);
    /// The robot's belief that the human's rule is `phi` now; `None` without a belief.
    fn belief_in(&self, phi: usize) -> Option<f64>;
}
